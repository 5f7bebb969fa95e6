"""Regenerate the screenshots of ``activeshell plot`` and ``activeshell render`` shown in
docs/running.md.

    python benchmarks/running_figures.py            # from a small cytokinesis run (eighth
                                                    # sphere, h = 0.1; about 30 s)
    python benchmarks/running_figures.py --studies  # the "after" pictures of each study
                                                    # (three axisymmetric examples at their
                                                    # own settings, the 3D hypo-osmotic shock
                                                    # at h = 0.05; about 1.5 min)

The study pictures are shrunk to 1000 pixels wide (renders) or 900 (plots) and reduced to a
256-colour palette, to keep the repository small.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from activeshell.cli import main as cli

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
EXAMPLES = ROOT / "examples"
EXAMPLE = EXAMPLES / "cytokinesis_eighth.toml"

#: study -> (example, settings, render options)
STUDIES = {
    "plates": ("plate_compression_axisymmetric", [],
               ["--field", "contact_pressure", "--view", "oblique", "--cmap", "YlOrRd"]),
    "eggshell": ("cytokinesis_eggshell_axisymmetric", [], []),
    "regulator": ("self_organised_ring_axisymmetric", [], ["--field", "c"]),
    "hypo": ("hypo_osmotic_eighth", ["geometry.h=0.05"],
             ["--field", "velocity", "--view", "oblique", "--cmap", "magma"]),
}


def shrink(path: Path, width: int) -> None:
    """Scale the picture at ``path`` to ``width`` pixels wide and a 256-colour palette."""
    from PIL import Image

    with Image.open(path) as picture:
        picture = picture.convert("RGB")
        height = round(picture.height * width / picture.width)
        small = picture.resize((width, height), Image.Resampling.LANCZOS)
    small.quantize(256, dither=Image.Dither.FLOYDSTEINBERG).save(path, optimize=True)


def _run(example: Path, out: Path, sets: list[str]) -> None:
    args = ["run", str(example), "--out", str(out), "--quiet"]
    for s in sets:
        args += ["--set", s]
    assert cli(args) == 0


def running() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "cyto"
        _run(EXAMPLE, run, ["geometry.h=0.1", "remeshing.hmin=0.02", "time.t_end=1.5",
                            "output.fields_every=10"])
        assert cli(["plot", str(run), "--out", str(FIGURES / "running_plot.png")]) == 0
        assert cli(["render", str(run), "--field", "thickness", "--times", "0,0.5,1,1.5",
                    "--out", str(FIGURES / "running_render.png")]) == 0
        assert cli(["render", str(run), "--field", "velocity", "--times", "0.5,1.5",
                    "--out", str(FIGURES / "running_render_velocity.png")]) == 0


def studies() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, (example, sets, options) in STUDIES.items():
            run = Path(tmp) / name
            _run(EXAMPLES / f"{example}.toml", run, sets)
            picture = FIGURES / f"study_{name}_{'velocity' if name == 'hypo' else 'render'}" \
                "_after.png"
            assert cli(["render", str(run), *options, "--out", str(picture)]) == 0
            shrink(picture, 1000)
            if name != "hypo":
                plot = FIGURES / f"study_{name}_plot_after.png"
                assert cli(["plot", str(run), "--out", str(plot)]) == 0
                shrink(plot, 900)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--studies", action="store_true",
                        help="the pictures of each study instead of the cytokinesis run's")
    args = parser.parse_args()
    FIGURES.mkdir(parents=True, exist_ok=True)
    studies() if args.studies else running()


if __name__ == "__main__":
    main()
