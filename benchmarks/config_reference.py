"""Regenerate docs/configuration.md from the configuration models (defaults and constraints)."""

from enum import Enum
from pathlib import Path

from activeshell.activity import ACTIVITY_KINDS
from activeshell.io.config import Config

ACTIVITY = """## [activity]

One of the registered activity kinds, chosen by `kind` (default `"uniform"`); each kind has its
own keys, and a key of another kind is refused with the kind it belongs to.
"""

HEADER = """# Configuration reference

A run is described by a TOML file with the sections below; every key is optional and takes the
default shown. Unknown keys, wrong types, out-of-range values and unparsable formulas are rejected
with a message naming the key. Override any setting on the command line with
`--set section.key=value` (the value is read as TOML: `--set activity.axis=[0,1,0]`).
Formulas accept numbers, the named variables, `+ - * / **`, `pi`, `e` and the functions
exp, log, sqrt, sin, cos, tan, tanh, sinh, cosh, abs, arctan, minimum, maximum.

"""


def _constraint(m) -> str:
    for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if getattr(m, attr, None) is not None:
            return f"{sym} {getattr(m, attr)}"
    return str(m)


def _table(title: str, model) -> list[str]:
    lines = [f"{title}\n\n| key | default | constraint / meaning |\n|---|---|---|"]
    for key, f in model.model_fields.items():
        default = f.get_default(call_default_factory=True)
        if isinstance(default, Enum):
            default = default.value
        notes = [_constraint(m) for m in f.metadata]
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, Enum):
            ann = " or ".join(repr(e.value) for e in ann)
        else:
            ann = (getattr(ann, "__name__", None) if isinstance(ann, type) else str(ann))
            ann = ann.replace("typing.", "").replace("|", "or")
            ann = ann.replace("activeshell.enums.", "")
        if f.description:
            notes.append(f.description)
        lines.append(f"| `{key}` | `{default!r}` | {ann}; {'; '.join(notes)} |")
    return [*lines, ""]


def main() -> None:
    lines = [HEADER]
    for section, field in Config.model_fields.items():
        if section == "activity":
            lines.append(ACTIVITY)
            for kind, cls in ACTIVITY_KINDS.items():
                lines += _table(f"### kind = \"{kind}\"", cls)
            continue
        lines += _table(f"## [{section}]", field.annotation)
    Path("docs/configuration.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
