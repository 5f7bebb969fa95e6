"""The crashes a new user met: each is now one line naming the problem and exit code 2 from
the command line, with nothing half-made on disk (or, where the input is fine, no crash)."""

import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from activeshell.cli import main
from activeshell.errors import ParameterError
from activeshell.formula import Formula
from activeshell.geometry.meridian import _self_crossing, ellipse_meridian, profile_meridian
from activeshell.io.results import read_timeseries

#: a short axisymmetric run (about a second)
QUICK = ["geometry.h=0.05", "time.t_end=0.2", "output.fields_every=1",
         "output.checkpoint_every=1"]


def _error(capsys) -> str:
    """What a refused command prints: one line, ``activeshell: error: ...`` (a configuration's
    problem is worded on a second line after its key, as every configuration error is), with
    no traceback and nothing else on stderr."""
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and lines[0].startswith("activeshell: error:"), err[:2000]
    assert len(lines) == 1 or (len(lines) == 2 and "invalid configuration" in lines[0]), \
        err[:2000]
    return " ".join(lines)


def _formula_config(tmp_path: Path, formula: str) -> Path:
    """The axisymmetric cytokinesis example with its band written as ``formula``."""
    data = tomllib.loads(Path("examples/cytokinesis_axisymmetric.toml").read_text())
    data["activity"] = {"kind": "formula", "formula": formula}
    path = tmp_path / "formula.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def _with(*sets: str) -> list[str]:
    return [arg for s in sets for arg in ("--set", s)]


def test_plot_of_a_run_whose_activity_is_a_formula(tmp_path, capsys):
    # it raised AttributeError: 'FormulaActivity' object has no attribute 'basal'
    config = _formula_config(tmp_path, "1 + 19*exp(-0.5*(z/0.15)**2)")
    out = tmp_path / "run"
    assert main(["run", str(config), "--out", str(out), "--quiet", *_with(*QUICK)]) == 0
    assert main(["plot", str(out)]) == 0
    assert (out / "timeseries.png").exists()


@pytest.mark.parametrize("terms", [1000, 50_000])
def test_a_formula_of_many_terms_is_refused_by_its_size(tmp_path, capsys, terms):
    # RecursionError before: the parser and the checker recurse once per term
    config = _formula_config(tmp_path, "+".join(["z"] * terms))
    out = tmp_path / "run"
    assert main(["run", str(config), "--out", str(out), "--quiet"]) == 2
    line = _error(capsys)
    assert "activity.formula" in line
    assert re.search(r"longer than \d+ characters|nested deeper than \d+", line), line
    assert len(line) < 400, "the message must not echo the whole formula"
    assert not out.exists()


@pytest.mark.parametrize("formula", ["9**9**9**9", "10**400", "1 + 10**400*z"])
@pytest.mark.parametrize("key", ["activity.formula", "material.initial_thickness"])
def test_a_formula_that_overflows_is_refused_with_the_formula_named(tmp_path, capsys,
                                                                   formula, key):
    # OverflowError before: Python's float power raises where numpy's gives inf
    config = _formula_config(tmp_path, "1")
    out = tmp_path / "run"
    assert main(["run", str(config), "--out", str(out), "--quiet",
                 *_with(f'{key}="{formula}"')]) == 2
    line = _error(capsys)
    assert key in line and formula in line, line
    assert "overflow" in line or "not finite" in line, line
    assert not out.exists()


def test_formulas_are_bounded_in_size_and_depth():
    # the bounds in the Python API too, by name; formulas within them still work
    from activeshell.formula import MAX_DEPTH, MAX_LENGTH

    with pytest.raises(ParameterError, match=rf"longer than {MAX_LENGTH} characters"):
        Formula("+".join(["t"] * MAX_LENGTH))
    with pytest.raises(ParameterError, match=rf"nested deeper than {MAX_DEPTH}"):
        Formula("-" * (MAX_DEPTH + 1) + "t")
    assert Formula("(" * 150 + "t" + ")" * 150)(t=2.0) == 2.0   # brackets nest nothing
    assert Formula("+".join(["t"] * (MAX_DEPTH - 2)))(t=1.0) == MAX_DEPTH - 2


@pytest.mark.parametrize("text, part", [("10**400", "10**400"), ("9**9**9**9", "9**9**9**9"),
                                        ("t + exp(1000)", "exp(1000)"),
                                        ("1e400 * t", "1e400"), ("1" + "0" * 400, "1" + "0" * 59)])
def test_a_part_of_a_formula_beyond_the_largest_float_is_refused_when_it_is_read(text, part):
    with pytest.raises(ParameterError, match=re.escape(part)) as info:
        Formula(text)
    assert "beyond the largest float" in str(info.value)


def test_a_formula_overflows_at_run_time_as_numpy_does():
    # a value of the variables that overflows gives inf, for a scalar as for an array, and the
    # caller's finiteness check names the formula and where (the test above it, through the
    # command line); an overflow inside that resolves (a steep switch) gives its finite value
    assert np.isinf(Formula("t**400")(t=10.0))
    assert np.isinf(Formula("t**400")(t=np.array([10.0]))).all()
    assert Formula("1/(1 + exp(-1000*(t - 2)))")(t=0.0) == 0.0


def test_the_self_crossing_check_of_a_fine_meridian_is_not_quadratic():
    # geometry.h = 1e-5 on the meridian: 157,080 elements. The pairwise test allocated
    # (n²/2 pairs) 92 GiB; the sweep over neighbouring segments takes well under a second
    fine = ellipse_meridian(1.0, 1.0, 157_080, mirrored=False)
    assert fine.n_nodes == 314_161
    profile = np.column_stack([np.sin(np.linspace(0, np.pi, 300_001)),
                               np.cos(np.linspace(0, np.pi, 300_001))])
    profile[0, 0] = profile[-1, 0] = 0.0
    assert profile_meridian(profile, 1000).n_elements == 1000


def _brute_force_crossing(nodes: np.ndarray) -> bool:
    """The pairwise test the check replaced (O(n²)): the reference on small curves."""
    a, b = nodes[:-1], nodes[1:]
    for i in range(len(a)):
        for j in range(i + 2, len(a)):
            r, s, qp = b[i] - a[i], b[j] - a[j], a[j] - a[i]
            den = r[0] * s[1] - r[1] * s[0]
            if den == 0:
                continue
            t = (qp[0] * s[1] - qp[1] * s[0]) / den
            u = (qp[0] * r[1] - qp[1] * r[0]) / den
            if 0 < t < 1 and 0 < u < 1:
                return True
    return False


def test_the_self_crossing_check_agrees_with_the_pairwise_test():
    # random walks (many cross themselves, some do not), and curves with one long segment
    # among short ones (the candidate search must still find a crossing of the long one)
    rng = np.random.default_rng(3)
    answers = []
    for _ in range(300):
        n = int(rng.integers(4, 40))
        nodes = np.cumsum(rng.normal(size=(n, 2)) * rng.uniform(0.05, 1.0, size=(n, 1)), axis=0)
        answers.append(_self_crossing(nodes))
        assert answers[-1] == _brute_force_crossing(nodes), nodes.tolist()
    assert 30 < sum(answers) < 270   # both answers were tested
    long_one = np.array([[0.0, 0.0], [10.0, 0.0], *[[9.5 - 0.01 * k, 0.5 - 0.0203 * k]
                                                    for k in range(60)]])
    assert _self_crossing(long_one) and _brute_force_crossing(long_one)


def _run_with_checkpoints(tmp_path: Path) -> Path:
    out = tmp_path / "run"
    assert main(["run", "examples/cytokinesis_axisymmetric.toml", "--out", str(out),
                 "--quiet", *_with(*QUICK, "time.adaptive=false", "time.dt=0.02")]) == 0
    return out


def test_resume_from_a_damaged_checkpoint_falls_back_to_the_one_before(tmp_path, capsys):
    # BadZipFile before. The run is cut back to an earlier checkpoint and goes on from there:
    # its time series is the uninterrupted one (the same steps from the same state)
    out = _run_with_checkpoints(tmp_path)
    reference = read_timeseries(out)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (out / "manifest.json").write_text(json.dumps(manifest))
    older, newest = sorted((out / "checkpoints").glob("step_*.npz"))
    newest.write_bytes(newest.read_bytes()[:100])   # cut short, as by a full disk
    capsys.readouterr()
    assert main(["resume", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"{newest.name} is damaged" in printed and f"from {older.name}" in printed, printed
    resumed = read_timeseries(out)
    assert list(resumed) == list(reference)
    for key in set(reference) - {"wall_time"}:   # bit for bit, but the seconds each step took
        assert np.array_equal(resumed[key], reference[key], equal_nan=True), key
    with np.load(newest) as d:   # dropped, and written again when the run got there
        assert int(d["step"]) == int(newest.stem.split("_")[1])


def test_resume_with_every_checkpoint_damaged_names_them_and_changes_nothing(tmp_path,
                                                                             capsys):
    out = _run_with_checkpoints(tmp_path)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (out / "manifest.json").write_text(json.dumps(manifest))
    for path in (out / "checkpoints").glob("step_*.npz"):
        path.write_bytes(b"not a checkpoint")
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(["resume", str(out), "--quiet"]) == 2
    line = _error(capsys)
    for path in (out / "checkpoints").glob("step_*.npz"):
        assert path.name in line, line
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
