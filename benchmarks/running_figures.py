"""Regenerate the screenshots of ``activeshell plot`` and ``activeshell render`` shown in
docs/running.md, from a small cytokinesis run (eighth sphere, h = 0.1; about 30 s).

    python benchmarks/running_figures.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from activeshell.cli import main as cli

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cytokinesis_eighth.toml"


def main() -> None:
    FIGURES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "cyto"
        sets = ["geometry.h=0.1", "remeshing.hmin=0.02", "time.t_end=1.5",
                "output.fields_every=10"]
        args = ["run", str(EXAMPLE), "--out", str(run), "--quiet"]
        for s in sets:
            args += ["--set", s]
        assert cli(args) == 0
        assert cli(["plot", str(run), "--out", str(FIGURES / "running_plot.png")]) == 0
        assert cli(["render", str(run), "--field", "thickness", "--times", "0,0.5,1,1.5",
                    "--out", str(FIGURES / "running_render.png")]) == 0
        assert cli(["render", str(run), "--field", "velocity", "--times", "0.5,1.5",
                    "--out", str(FIGURES / "running_render_velocity.png")]) == 0


if __name__ == "__main__":
    main()
