"""A light start: the command line loads none of the numerical stack until a command needs it,
and a command whose optional extra is missing says in one line which one to install."""

import subprocess
import sys

import pytest

from activeshell.cli import main

#: what ``import activeshell.cli`` and ``activeshell --help`` must not load
HEAVY = ("scipy", "numpy", "pydantic", "matplotlib", "pyvista", "dask", "gmsh", "h5py")

STARTUP = """
import sys, time
t0 = time.perf_counter()
import activeshell.cli
try:
    activeshell.cli.main(["--help"])
except SystemExit:
    pass
seconds = time.perf_counter() - t0
heavy = sorted({m.split(".")[0] for m in sys.modules} & set(sys.argv[1:]))
print(seconds, *heavy, file=sys.stderr)
"""


def _startup() -> tuple[float, list[str]]:
    """Seconds from ``import activeshell.cli`` to the end of ``--help`` in a fresh process, and
    the heavy packages it loaded."""
    err = subprocess.run([sys.executable, "-c", STARTUP, *HEAVY], capture_output=True,
                         text=True, check=True).stderr.split()
    return float(err[0]), err[1:]


def test_the_command_line_starts_without_the_numerical_stack():
    # Measured in a fresh process, from the import of the command line to the end of --help
    # (the interpreter's own start is not the package's): 0.05-0.11 s a run on 2 cores shared
    # at a load of 8, where importing the numerical stack took over a second. Bound 0.2 s (the
    # figure asked of the whole command) on the best of five runs, so that a busy machine does
    # not fail it; and none of HEAVY is loaded in any run.
    runs = [_startup() for _ in range(5)]
    assert all(loaded == [] for _, loaded in runs), runs
    assert min(seconds for seconds, _ in runs) <= 0.2, runs


@pytest.mark.parametrize(("command", "extra", "module"), [
    (["render", "no_such_run"], "render", "pyvista"),
    (["sweep", "no_such_config.toml", "--param", "time.dt=0.1"], "sweep", "distributed"),
])
def test_a_command_without_its_extra_says_which_to_install(monkeypatch, capsys, command,
                                                           extra, module):
    # the module is made unimportable in this process; the command stops before anything else
    # (the run directory or config it names does not exist) with one line and exit code 2
    monkeypatch.setitem(sys.modules, module, None)
    assert main(command) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"activeshell: error: activeshell {extra} needs {module}, which is not installed: "
        f"pip install 'activeshell[{extra}]'"]
