"""Parameter sweeps and threshold search on Dask (``activeshell sweep``).

Each variant is a full run (its own run directory) executed by a Dask worker — a local cluster by
default, or an existing scheduler given by address. A failed run is a row with its error, never a
crashed sweep. Results: ``sweep.csv`` (one row per run, :mod:`activeshell.io.sweep_table`) and
``bifurcation.png`` (final furrow radius against the swept parameter) or, over two parameters,
``phase_diagram.png`` (:mod:`activeshell.analysis.sweep_plots`).
"""

from __future__ import annotations

import copy
import itertools
import json
import shutil
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from activeshell.analysis.sweep_plots import plot_bifurcation, plot_phase_diagram
from activeshell.enums import Criterion, Outcome
from activeshell.errors import ActiveShellError, RunDirectoryError
from activeshell.extras import require
from activeshell.io.atomic import atomic_write_text
from activeshell.io.config import ConfigError, apply_override, parse_config, read_config_data
from activeshell.io.lock import DirectoryLock
from activeshell.io.sweep_table import write_table
from activeshell.simulation import Simulation


def parse_values(spec: str) -> tuple[str, list[float]]:
    """``"activity.overactivity=2,5,10"`` or ``"...=2:20:7"`` (start:stop:count, inclusive)."""
    key, sep, raw = spec.partition("=")
    if not sep or "." not in key:
        raise ConfigError(f"--param {spec!r} must look like section.key=v1,v2,... or "
                          "section.key=start:stop:count")
    try:
        if ":" in raw:
            start, stop, count = raw.split(":")
            values = np.linspace(float(start), float(stop), int(count)).tolist()
        else:
            values = [float(v) for v in raw.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"--param {spec!r}: values must be numbers") from None
    if not values:
        raise ConfigError(f"--param {spec!r} has no values")
    return key.strip(), values


def variant_config(config_data: dict, overrides: dict[str, float], name: str):
    """The validated configuration of one variant (ConfigError names the variant)."""
    data = copy.deepcopy(config_data)
    for key, value in overrides.items():
        apply_override(data, f"{key}={value!r}")
    data.setdefault("output", {})["progress"] = False
    settings = ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    return parse_config(data, source=f"variant {name} ({settings})")


def run_variant(config_data: dict, overrides: dict[str, float], out_dir: str) -> dict:
    """Run one variant to its end; always returns a row (with ``error`` set on failure)."""
    row = {"run": Path(out_dir).name, "run_dir": out_dir, **overrides,
           "final_furrow_radius": float("nan"), "divided": False,
           "outcome": "", "division_time": float("nan"), "final_time": float("nan"),
           "stop_reason": "",
           "steps": 0, "wall_time": 0.0, "error": ""}
    start = time.perf_counter()
    try:
        config = variant_config(config_data, overrides, Path(out_dir).name)
        summary = Simulation(config).run(out_dir, progress=False, overwrite=True)
        last = summary.rows[-1]
        outcome = summary.stop_reason.outcome
        divided = outcome is Outcome.DIVIDED
        row.update(final_furrow_radius=last["furrow_radius"], divided=divided,
                   division_time=last["time"] if divided else float("nan"),
                   final_time=last["time"], stop_reason=str(summary.stop_reason),
                   outcome=str(outcome), steps=summary.steps)
    except Exception as exc:  # a failed run is a row, not a crashed sweep
        row["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["wall_time"] = time.perf_counter() - start
    return row


def describe_row(row: dict, keys: list[str]) -> str:
    """One line for a finished run, as printed while the sweep goes on."""
    settings = ", ".join(f"{k} = {row[k]:g}" for k in keys)
    if row["error"]:
        return f"{row['run']} ({settings}): FAILED: {row['error']}"
    return (f"{row['run']} ({settings}): {row['outcome']} at t = {row['final_time']:.4g}, "
            f"furrow radius {row['final_furrow_radius']:.4f}, {row['wall_time']:.0f} s")


#: seconds to wait for an existing Dask scheduler to answer
CONNECT_TIMEOUT = "10s"


@dataclass
class Engine:
    """A Dask client: a local cluster of ``workers`` processes, or an existing scheduler."""

    scheduler: str | None = None
    workers: int = 2

    def __enter__(self):
        require("sweep")
        from distributed import Client, LocalCluster

        if self.scheduler:
            self.cluster = None
            try:
                self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, ValueError, TypeError) as exc:
                raise ActiveShellError(f"cannot use the Dask scheduler {self.scheduler!r}: "
                                       f"{exc} (an address looks like tcp://host:8786)") from None
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                        processes=True, dashboard_address=":0",  # any free port
                                        env={"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
            self.client = Client(self.cluster)
        return self

    def map(self, jobs: list[tuple[dict, dict, str]], keys: list[str] | None = None,
            progress: bool = True) -> list[dict]:
        """Run the jobs; each row is printed as it completes, under a bar over runs.
        Returns the rows in the order of ``jobs``."""
        from distributed import as_completed
        from tqdm import tqdm

        futures = [self.client.submit(run_variant, *job, pure=False) for job in jobs]
        order = {f.key: i for i, f in enumerate(futures)}
        rows: list[dict | None] = [None] * len(futures)
        keys = keys if keys is not None else []
        with tqdm(total=len(futures), unit="run", disable=not progress) as bar:
            for future in as_completed(futures):
                row = future.result()
                rows[order[future.key]] = row
                bar.write(describe_row(row, keys or list(jobs[order[future.key]][1])))
                bar.update(1)
        return rows

    def __exit__(self, *exc) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _load(config_path: str | Path, sets: list[str]) -> dict:
    """Base configuration data of every variant, validated once up front (a mistake in a
    --set is blamed on --set)."""
    data = read_config_data(config_path, sets)
    parse_config(data, f"{config_path} with --set {' '.join(sets)}" if sets else
                 str(config_path))
    return data


def _check_variants(jobs: list[tuple[dict, dict, str]]) -> None:
    """Validate every variant before Dask starts: a misspelled key or a bad value stops the
    sweep with the variant's name instead of failing every run."""
    for data, overrides, out_dir in jobs:
        variant_config(data, overrides, Path(out_dir).name)


@contextmanager
def claimed(out: Path, names: set[str]):
    """Hold the sweep directory's lock while the sweep runs, after removing the run folders
    of an earlier sweep there that the new table will not list (``names``: the run folders
    it will write; a bisection rebuilds its table, so it keeps none). A folder that is not a
    run directory, or a run another process is writing, stops the sweep instead."""
    with DirectoryLock(out, "sweep"):
        stale = sorted(p for p in out.glob("run_*") if p.is_dir() and p.name not in names)
        for path in stale:
            if not (path / "manifest.json").exists():
                raise RunDirectoryError(f"{path} is in the way of the sweep and is not a run "
                                        "directory; move it, or use another --out")
            with DirectoryLock(path):
                shutil.rmtree(path)
        if stale:
            print(f"removed {len(stale)} run folder(s) of an earlier sweep in {out}")
        yield


def sweep(config_path: str | Path, params: list[str], out: str | Path, sets: list[str] = (),
          scheduler: str | None = None, workers: int = 2, progress: bool = True) -> list[dict]:
    """Run the Cartesian product of ``params`` values; writes sweep.csv and bifurcation.png."""
    data = _load(config_path, list(sets))
    grid = [parse_values(p) for p in params]
    if not grid:
        raise ConfigError("sweep needs at least one --param")
    keys = [k for k, _ in grid]
    out = Path(out)
    jobs = []
    for i, combo in enumerate(itertools.product(*(v for _, v in grid))):
        jobs.append((data, dict(zip(keys, combo, strict=True)), str(out / f"run_{i:03d}")))
    _check_variants(jobs)
    with claimed(out, {Path(j[2]).name for j in jobs}), Engine(scheduler, workers) as engine:
        rows = engine.map(jobs, keys, progress)
    write_table(out / "sweep.csv", rows, keys)
    if len(keys) == 1:
        plot_bifurcation(out / "bifurcation.png", rows, keys[0], data)
    elif len(keys) == 2:
        plot_phase_diagram(out / "phase_diagram.png", rows, keys, data)
    return rows


def bisect(config_path: str | Path, param: str, out: str | Path, sets: list[str] = (),
           tol: float = 0.5, scheduler: str | None = None, workers: int = 2,
           criterion: Criterion | str = Criterion.DIVIDED) -> tuple[float, float, list[dict]]:
    """Locate the value of ``param`` (given as ``key=low:high``) above which division completes
    (``criterion="divided"``) or the run stops before t_end (``"stopped_early"``: it divides or
    reaches the thin-shell limit).

    Each round evaluates ``workers`` interior points in parallel and keeps the bracket between
    the last value below and the first value above. Returns ``(low, high, rows)`` with
    ``high - low <= tol``.
    """
    try:
        criterion = Criterion(criterion)
    except ValueError:
        raise ConfigError(f"unknown bisection criterion {criterion!r}; choose one of "
                          f"{', '.join(Criterion)}") from None
    above = criterion.outcomes
    data = _load(config_path, list(sets))
    key, sep, raw = param.partition("=")
    try:
        low, high = (float(v) for v in raw.split(":"))
    except ValueError:
        raise ConfigError(f"--bisect {param!r} must look like section.key=low:high") from None
    if not low < high:
        raise ConfigError(f"--bisect {param!r}: the range must go from low to high "
                          f"({low:g} is not below {high:g})")
    if not tol > 0:
        raise ConfigError(f"--tol must be positive (got {tol:g})")
    out = Path(out)
    ends_jobs = [(data, {key: low}, str(out / "run_000")),
                 (data, {key: high}, str(out / "run_001"))]
    _check_variants(ends_jobs)
    rows: list[dict] = []
    with claimed(out, set()), Engine(scheduler, workers) as engine:
        ends = engine.map(ends_jobs, [key])
        rows += ends
        if ends[0]["outcome"] in above or ends[1]["outcome"] not in above:
            write_table(out / "sweep.csv", rows, [key])
            raise ActiveShellError(
                f"{key} = {low} must end below the threshold and {high} above it for "
                f"criterion '{criterion}' (outcomes: {ends[0]['outcome'] or ends[0]['error']}, "
                f"{ends[1]['outcome'] or ends[1]['error']})")
        search = _Search(engine, data, key, workers, out, above)
        while high - low > tol:
            low, high = _bisection_round(search, low, high, rows)
    write_table(out / "sweep.csv", rows, [key])
    atomic_write_text(out / "bracket.json", json.dumps(
        {"key": key, "low": low, "high": high, "tol": tol, "criterion": str(criterion),
         "meaning": f"{key} = low ends below the threshold, high above it"}, indent=2))
    plot_bifurcation(out / "bifurcation.png", rows, key, data)
    return low, high, rows


@dataclass(frozen=True)
class _Search:
    """What every round of a bisection shares: the engine, the base configuration, the swept
    key, the points per round (one per worker), the sweep folder and the outcomes that count
    as above the threshold."""

    engine: Engine
    data: dict
    key: str
    workers: int
    out: Path
    above: tuple


def _bisection_round(search: _Search, low: float, high: float, rows: list[dict]
                     ) -> tuple[float, float]:
    """Run ``search.workers`` points inside (low, high); the narrower bracket. Appends the
    rows."""
    key, out = search.key, search.out
    points = np.linspace(low, high, search.workers + 2)[1:-1]
    start = len(rows)
    jobs = [(search.data, {key: float(p)}, str(out / f"run_{start + i:03d}"))
            for i, p in enumerate(points)]
    results = search.engine.map(jobs, [key])
    rows += results
    for p, r in zip(points, results, strict=True):
        if r["error"]:
            raise ActiveShellError(f"run at {key} = {p} failed: {r['error']}")
    done = [p for p, r in zip(points, results, strict=True) if r["outcome"] in search.above]
    fail = [p for p, r in zip(points, results, strict=True)
            if r["outcome"] not in search.above]
    high = min(done, default=high)
    return max([f for f in fail if f < high], default=low), high
