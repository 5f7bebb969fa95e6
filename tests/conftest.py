"""Shared meshes (built once per session) and the paper's Table parameters."""

import csv
import functools
import os

if "PYTEST_XDIST_WORKER" in os.environ:
    # one process per core (pytest -n): each keeps to one BLAS / MKL / numba thread, so the
    # workers do not oversubscribe the cores (set before numpy, MKL and numba load)
    for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                 "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import pytest

import activeshell as ash

PAPER = ash.Material(viscosity=1.0, depolymerization=4.0, polymerization=0.08)

#: the cytokinesis examples' time stepping before they took the BDF2 step (docs/model.md §7.7):
#: the paper's explicit first-order update, adaptive under the tension limit. Tests whose
#: figures were measured under it, or that check a property of that update, set it back
EXPLICIT_ADAPTIVE = ["time.dt=0.02", "time.adaptive=true", "time.tension_cfl=0.5",
                     'time.geometry_update="explicit"', 'time.implicit_tension="active"',
                     'time.scheme="euler"', 'time.thickness_scheme="exponential"']


@functools.cache
def sphere_mesh(h: float, radius: float = 1.0):
    return ash.sphere(radius=radius, h=h)


@functools.cache
def eighth_mesh(h: float, radius: float = 1.0):
    return ash.eighth_sphere(radius=radius, h=h)


@pytest.fixture(scope="session")
def paper_material():
    return PAPER


def cos_mode_amplitude(mesh, nodal) -> float:
    """The L2 amplitude of the mode cos(πx) in a nodal P2 field on a flat patch (the
    flat-sheet instability tests, docs/model.md §6 and §9.1)."""
    import numpy as np

    from activeshell.fem.element_geometry import element_geometry

    geo = element_geometry(mesh)
    values = np.einsum("qa,ea->eq", geo.p2, nodal[mesh.triangles])
    mode = np.cos(np.pi * geo.points[..., 0])
    return float((values * mode * geo.weights).sum() / (mode * mode * geo.weights).sum())


def cos_mode_growth_rate(cfg, field: str) -> float:
    """The growth rate of the mode cos(πx) of the state's nodal ``field`` ("thickness",
    "regulator") over a run of ``cfg`` on a flat patch: the slope of log|amplitude| in time."""
    import numpy as np

    from activeshell.simulation import Simulation

    times, amplitudes = [], []

    def record(rec, row):
        amplitudes.append(cos_mode_amplitude(rec.state.mesh, getattr(rec.state, field)))
        times.append(rec.state.time)

    Simulation(cfg).run(None, callbacks=(record,), progress=False)
    return float(np.polyfit(times, np.log(np.abs(amplitudes)), 1)[0])


def interrupted_and_resumed(config: str, sets: list[str], step: int, out):
    """Run ``config`` with ``sets`` into ``out``, interrupt it (Ctrl-C) when step ``step`` is
    recorded, resume it: ``(summary of the resumed run, rows of its timeseries.csv)``."""
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation, resume

    def interrupt(rec, row):
        if rec.state.step == step:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        Simulation(load_config(config, sets)).run(out, callbacks=(interrupt,), progress=False)
    summary = resume(out, progress=False)
    with (out / "timeseries.csv").open() as f:
        return summary, [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
