"""Every code block of docs/running.md runs: the shell commands through the command line (in
a fresh folder holding the bundled examples, in the page's order, each must exit 0), with
coarse meshes and short end times added after the page's own settings so that the suite stays
fast; the Python blocks as written, as one session. The bisection block runs as written,
among the slow tests: the bracket it prints must hold δζ_c = 17.47 (docs/paper.md §3.1), or
say it is indeterminate."""

import json
import re
import shlex
from pathlib import Path

import pytest

from activeshell.cli import main

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "running.md"
#: settings added to a command on each configuration (after the page's own: the last wins)
COARSE = {"hypo_osmotic_eighth": ["geometry.h=0.3", "time.t_end=0.5", "time.dt=0.25",
                                  "output.fields_every=8"],
          "cytokinesis_division_axisymmetric": ["geometry.h=0.05", "time.t_end=0.5"],
          "cytokinesis_axisymmetric": ["geometry.h=0.05", "time.t_end=0.5"]}
#: the threshold of division of the shipped division example (docs/paper.md §3.1)
THRESHOLD = 17.47


def _blocks() -> list[tuple[str, str]]:
    """(language, text) of each fenced code block of the page, in order."""
    return re.findall(r"```(\w+)\n(.*?)```", PAGE.read_text(encoding="utf-8"), flags=re.S)


def _commands(text: str) -> list[list[str]]:
    """The command lines of a shell block, without ``activeshell`` and comments."""
    return [shlex.split(line, comments=True)[1:] for line in text.splitlines()
            if line.strip() and not line.lstrip().startswith("#")]


def _is_bisection(args: list[str]) -> bool:
    return args[:1] == ["sweep"] and "--bisect" in args


def _coarse(args: list[str]) -> list[str]:
    """``args`` with the coarse settings of its configuration, if it names one."""
    if args[0] not in ("run", "check", "sweep"):
        return args
    extra = COARSE[Path(args[1]).stem]
    return [*args, *(a for s in extra for a in ("--set", s))]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A fresh folder with the bundled examples, as a clone of the repository has them."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_page_has_the_blocks_this_test_runs():
    languages = [language for language, _ in _blocks()]
    assert set(languages) == {"bash", "python"} and languages.count("python") >= 3
    bisections = [args for lang, text in _blocks() if lang == "bash"
                  for args in _commands(text) if _is_bisection(args)]
    assert len(bisections) == 1   # the slow test's
    for lang, text in _blocks():
        for args in _commands(text) if lang == "bash" else []:
            if args[0] in ("run", "check", "sweep"):
                assert Path(args[1]).stem in COARSE, args   # every config has its coarse form


def test_every_code_block_of_the_page_runs(folder, capsys):
    session: dict = {}   # the Python blocks read as one session, each using the ones before
    for language, text in _blocks():
        if language == "bash":
            for args in _commands(text):
                if _is_bisection(args):
                    continue   # test_the_documented_bisection_gives_the_threshold
                code = main(_coarse(args))
                assert code == 0, (args, capsys.readouterr().err[-2000:])
        else:
            exec(compile(text, str(PAGE), "exec"), session)
    # what the blocks made, as the page says
    assert (folder / "mycase" / "hypo_osmotic.toml").exists()
    for name in ("timeseries.png", "timeseries.pdf", "render_thickness.png",
                 "render_velocity.png", "thickness.gif"):
        assert (folder / "runs" / "hypo" / name).exists(), name
    manifest = json.loads((folder / "runs" / "hypo" / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["resumed"][-1]["t_end"] == 8
    assert (folder / "runs" / "hypo_python" / "timeseries.csv").exists()
    assert (folder / "sweeps" / "bands" / "bifurcation_thickness_max.png").exists()


@pytest.mark.slow
def test_the_documented_bisection_gives_the_threshold(folder, capsys):
    # the division example at its own settings: minutes on two workers
    (args,) = [args for lang, text in _blocks() if lang == "bash"
               for args in _commands(text) if _is_bisection(args)]
    code = main(args)
    out = capsys.readouterr()
    bracket = json.loads((folder / "sweeps" / "threshold" / "bracket.json").read_text())
    if code == 0:
        assert bracket["complete"] and bracket["low"] < THRESHOLD <= bracket["high"], bracket
    else:
        assert code == 1 and not bracket["complete"] and bracket["indeterminate"] >= 1
        assert "indeterminate" in out.err
