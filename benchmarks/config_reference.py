"""Regenerate docs/configuration.md from the configuration models (defaults and constraints)."""

from pathlib import Path

from activeshell.io.config import Config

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


def main() -> None:
    lines = [HEADER]
    for section, field in Config.model_fields.items():
        model = field.annotation
        lines.append(f"## [{section}]\n\n| key | default | constraint / meaning |\n|---|---|---|")
        for key, f in model.model_fields.items():
            default = f.get_default(call_default_factory=True)
            notes = [_constraint(m) for m in f.metadata]
            ann = (getattr(f.annotation, "__name__", None) if isinstance(f.annotation, type)
                   else str(f.annotation)).replace("typing.", "").replace("|", "or")
            if f.description:
                notes.append(f.description)
            lines.append(f"| `{key}` | `{default!r}` | {ann}; {'; '.join(notes)} |")
        lines.append("")
    Path("docs/configuration.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
