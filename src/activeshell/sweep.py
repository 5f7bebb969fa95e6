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
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from activeshell.analysis.sweep_plots import plot_bifurcation, plot_phase_diagram
from activeshell.enums import Criterion, Outcome
from activeshell.errors import ActiveShellError, RunDirectoryError
from activeshell.extras import require
from activeshell.formula import quoted
from activeshell.io.atomic import atomic_write_text
from activeshell.io.config import ConfigError, apply_override, parse_config, read_config_data
from activeshell.io.lock import DirectoryLock
from activeshell.io.rounding import round_time
from activeshell.io.sweep_table import write_table
from activeshell.simulation import Simulation, resume


def parse_values(spec: str) -> tuple[str, list[float]]:
    """``"activity.overactivity=2,5,10"`` or ``"...=2:20:7"`` (start:stop:count, inclusive)."""
    key, sep, raw = spec.partition("=")
    if not sep or "." not in key:
        raise ConfigError(f"--param {quoted(spec)} must look like section.key=v1,v2,... or "
                          "section.key=start:stop:count")
    try:
        if ":" in raw:
            start, stop, count = raw.split(":")
            values = np.linspace(float(start), float(stop), int(count)).tolist()
        else:
            values = [float(v) for v in raw.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"--param {quoted(spec)}: values must be numbers") from None
    if not values:
        raise ConfigError(f"--param {quoted(spec)} has no values")
    return key.strip(), values


def variant_config(config_data: dict, overrides: dict[str, float], name: str):
    """The validated configuration of one variant (ConfigError names the variant)."""
    data = copy.deepcopy(config_data)
    for key, value in overrides.items():
        apply_override(data, f"{key}={value!r}")
    data.setdefault("output", {})["progress"] = False
    settings = ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    return parse_config(data, source=f"variant {name} ({settings})")


@dataclass(frozen=True)
class Extension:
    """A run that ends with one of ``outcomes`` (a furrow still open at t_end) is resumed
    once, to the later end time ``t_end``; it stops there or at its own stop rules."""

    t_end: float
    outcomes: tuple[Outcome, ...] = (Outcome.OPEN_AT_T_END,)


#: one run of a sweep: base configuration data, the swept values, its run directory, and
#: whether it is extended when it ends open
Job = tuple[dict, dict[str, float], str, Extension | None]


def run_variant(config_data: dict, overrides: dict[str, float], out_dir: str,
                extension: Extension | None = None) -> dict:
    """Run one variant to its end (and on to ``extension.t_end`` if it ends with one of its
    outcomes); always returns a row (with ``error`` set on failure). Warnings are collected
    into the row (``warnings``), to be printed as one line each with the run's."""
    row = {"run": Path(out_dir).name, "run_dir": out_dir, **overrides,
           "final_furrow_radius": float("nan"), "divided": False,
           "outcome": "", "division_time": float("nan"), "final_time": float("nan"),
           "stop_reason": "",
           "steps": 0, "wall_time": 0.0, "error": "", "extended_to": None, "warnings": []}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            config = variant_config(config_data, overrides, Path(out_dir).name)
            summary = Simulation(config).run(out_dir, progress=False, overwrite=True)
            if (extension is not None and summary.stop_reason.outcome in extension.outcomes
                    and extension.t_end > config.time.t_end):
                summary = resume(out_dir, progress=False, t_end=extension.t_end)
                row["extended_to"] = extension.t_end
            last = summary.rows[-1]
            outcome = summary.stop_reason.outcome
            divided = outcome is Outcome.DIVIDED
            row.update(final_furrow_radius=last["furrow_radius"], divided=divided,
                       division_time=round_time(last["time"]) if divided else float("nan"),
                       final_time=round_time(last["time"]),
                       stop_reason=str(summary.stop_reason), outcome=str(outcome),
                       steps=summary.steps)
        except Exception as exc:  # a failed run is a row, not a crashed sweep
            row["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["warnings"] = list(dict.fromkeys(str(w.message) for w in caught))
    row["wall_time"] = time.perf_counter() - start
    return row


def describe_row(row: dict, keys: list[str]) -> str:
    """The line printed for a finished run while the sweep goes on (and one more line for
    each warning it gave)."""
    settings = ", ".join(f"{k} = {row[k]:g}" for k in keys)
    if row["error"]:
        text = f"{row['run']} ({settings}): FAILED: {row['error']}"
    else:
        extended = (f" (extended to t_end = {row['extended_to']:g})"
                    if row.get("extended_to") else "")
        text = (f"{row['run']} ({settings}): {row['outcome']} at t = {row['final_time']:.4g}"
                f"{extended}, furrow radius {row['final_furrow_radius']:.4f}, "
                f"{row['wall_time']:.0f} s")
    return "\n".join([text, *(f"  {row['run']}: warning: {w}" for w in row.get("warnings", ()))])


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

    def map(self, jobs: list[Job], keys: list[str] | None = None,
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


def _check_variants(jobs: list[Job]) -> None:
    """Validate every variant before Dask starts: a misspelled key or a bad value stops the
    sweep with the variant's name instead of failing every run."""
    for data, overrides, out_dir, _ in jobs:
        variant_config(data, overrides, Path(out_dir).name)


@contextmanager
def claimed(out: Path, names: set[str]):
    """Hold the sweep directory's lock while the sweep runs, after removing the run folders
    of an earlier sweep there that the new table will not list (``names``: the run folders
    it will write; a bisection rebuilds its table, so it keeps none). A folder that is not a
    run directory, or a run another process is writing, stops the sweep instead."""
    if (out / "manifest.json").exists():
        raise RunDirectoryError(f"{out} is a run directory; write the sweep elsewhere (a "
                                "sweep's runs go into run_* folders of its own directory)")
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
          scheduler: str | None = None, workers: int = 2, progress: bool = True,
          extend_to: float | None = None) -> list[dict]:
    """Run the Cartesian product of ``params`` values; writes sweep.csv and bifurcation.png.
    With ``extend_to``, a run whose furrow is still open at its t_end goes on to that later
    end time."""
    data = _load(config_path, list(sets))
    extension = _extension(extend_to, data, (Outcome.OPEN_AT_T_END,))
    grid = [parse_values(p) for p in params]
    if not grid:
        raise ConfigError("sweep needs at least one --param")
    keys = [k for k, _ in grid]
    out = Path(out)
    jobs = []
    for i, combo in enumerate(itertools.product(*(v for _, v in grid))):
        jobs.append((data, dict(zip(keys, combo, strict=True)), str(out / f"run_{i:03d}"),
                     extension))
    _check_variants(jobs)
    with claimed(out, {Path(j[2]).name for j in jobs}), Engine(scheduler, workers) as engine:
        rows = engine.map(jobs, keys, progress)
    write_table(out / "sweep.csv", rows, keys)
    if len(keys) == 1:
        plot_bifurcation(out / "bifurcation.png", rows, keys[0], data)
    elif len(keys) == 2:
        plot_phase_diagram(out / "phase_diagram.png", rows, keys, data)
    return rows


@dataclass
class Bracket:
    """What a bisection found: the threshold lies in ``(low, high]``, from runs whose outcome
    is definite (``low`` ends below, ``high`` above). ``indeterminate`` are the runs whose
    outcome says neither (a furrow still open at t_end); the bisection stops when one of
    them lies inside the bracket, so ``complete`` (the bracket within ``tol``) may be False."""

    key: str
    low: float
    high: float
    tol: float
    rows: list[dict]
    indeterminate: list[dict]
    criterion: Criterion

    @property
    def complete(self) -> bool:
        return bool(self.high - self.low <= self.tol)

    @property
    def inside(self) -> list[dict]:
        """The indeterminate runs inside the bracket (they stopped the bisection)."""
        return [r for r in self.indeterminate if self.low < r[self.key] < self.high]

    def summary(self) -> str:
        """The final line: the bracket, the runs and how many were indeterminate."""
        return (f"threshold between {self.low:g} and {self.high:g} ({len(self.rows)} runs, "
                f"{len(self.indeterminate)} indeterminate)")

    def why_incomplete(self, out: Path) -> str:
        """Why the bracket is wider than ``tol``, and what would narrow it."""
        names = ", ".join(f"{r['run']} ({self.key} = {r[self.key]:g}: {r['outcome']} at "
                          f"t = {r['final_time']:g}, furrow radius "
                          f"{r['final_furrow_radius']:.3g})" for r in self.inside)
        first = self.inside[0] if self.inside else self.indeterminate[0]
        later = 2 * float(first["final_time"])
        return (f"the bracket ({self.low:g}, {self.high:g}] is wider than --tol {self.tol:g} "
                f"and indeterminate: {names} may still divide, so it is not known on which "
                f"side of the threshold it lies; rerun with --extend-to T (runs that end open "
                f"go on to the later t_end T), or extend it alone: activeshell resume "
                f"{out / first['run']} --set time.t_end={later:g}")

    def to_json(self) -> str:
        return json.dumps(
            {"key": self.key, "low": self.low, "high": self.high, "tol": self.tol,
             "criterion": str(self.criterion), "complete": self.complete,
             "runs": len(self.rows), "indeterminate": len(self.indeterminate),
             "indeterminate_runs": [{"run": r["run"], "value": r[self.key],
                                     "outcome": r["outcome"], "final_time": r["final_time"],
                                     "final_furrow_radius": r["final_furrow_radius"]}
                                    for r in self.indeterminate],
             "meaning": f"{self.key} = low ends below the threshold, high above it; an "
                        "indeterminate run narrows nothing"}, indent=2)


def _side(row: dict, criterion: Criterion) -> str:
    """``above``, ``below`` or ``indeterminate``: where a run's outcome puts its value."""
    outcome = Outcome(row["outcome"])
    if outcome in criterion.indeterminate:
        return "indeterminate"
    return "above" if outcome in criterion.outcomes else "below"


def _extension(extend_to: float | None, data: dict,
               outcomes: tuple[Outcome, ...]) -> Extension | None:
    """The extension of the runs ending with ``outcomes``, checked against the t_end of the
    base configuration (None without ``extend_to``)."""
    if extend_to is None:
        return None
    t_end = parse_config(data).time.t_end
    if not extend_to > t_end:
        raise ConfigError(f"--extend-to {extend_to:g} does not extend the runs: their "
                          f"time.t_end is {t_end:g}")
    return Extension(float(extend_to), outcomes) if outcomes else None


def bisect(config_path: str | Path, param: str, out: str | Path, sets: list[str] = (),
           tol: float = 0.5, criterion: Criterion | str = Criterion.DIVIDED,
           extend_to: float | None = None, engine: Engine | None = None) -> Bracket:
    """Locate the value of ``param`` (given as ``key=low:high``) above which division completes
    (``criterion="divided"``) or the run stops before t_end (``"stopped_early"``: it divides or
    reaches the thin-shell limit).

    ``engine`` is the Dask cluster to use (default: a local one of two workers); each round
    evaluates one interior point per worker in parallel and keeps the bracket between the
    last value below and the first value above. A run whose outcome is indeterminate (a
    furrow still open at t_end, under ``divided``) narrows nothing: with ``extend_to`` it is
    resumed once to that later t_end first; if it is still indeterminate and inside the
    bracket, the bisection stops there (the returned bracket is then not ``complete``).
    Writes sweep.csv, bracket.json and bifurcation.png.
    """
    try:
        criterion = Criterion(criterion)
    except ValueError:
        raise ConfigError(f"unknown bisection criterion {criterion!r}; choose one of "
                          f"{', '.join(Criterion)}") from None
    data = _load(config_path, list(sets))
    key, sep, raw = param.partition("=")
    try:
        low, high = (float(v) for v in raw.split(":"))
    except ValueError:
        raise ConfigError(f"--bisect {quoted(param)} must look like section.key=low:high") from None
    if not low < high:
        raise ConfigError(f"--bisect {quoted(param)}: the range must go from low to high "
                          f"({low:g} is not below {high:g})")
    if not tol > 1e-9 * max(abs(low), abs(high)):   # a bracket cannot narrow below that
        raise ConfigError(f"--tol must be positive and above 1e-9 of the range's ends "
                          f"(got {tol:g})")
    if extend_to is not None and not criterion.indeterminate:
        raise ConfigError(f"--extend-to does nothing under --criterion {criterion}: a run that "
                          "reaches t_end has not stopped early, which is an answer")
    extension = _extension(extend_to, data, criterion.indeterminate)
    out = Path(out)
    ends_jobs = [(data, {key: low}, str(out / "run_000"), extension),
                 (data, {key: high}, str(out / "run_001"), extension)]
    _check_variants(ends_jobs)
    rows: list[dict] = []
    engine = engine or Engine()
    with claimed(out, set()), engine:
        ends = engine.map(ends_jobs, [key])
        rows += ends
        sides = [_side(r, criterion) if not r["error"] else "failed" for r in ends]
        if sides != ["below", "above"]:
            write_table(out / "sweep.csv", rows, [key])
            said = ", ".join(f"{r[key]:g}: {r['outcome'] or r['error']}"
                             + (" (indeterminate)" if side == "indeterminate" else "")
                             for r, side in zip(ends, sides, strict=True))
            raise ActiveShellError(
                f"{key} = {low:g} must end below the threshold and {high:g} above it for "
                f"criterion '{criterion}' (outcomes: {said})")
        bracket = Bracket(key, low, high, tol, rows, [], criterion)
        while not bracket.complete and not bracket.inside:
            _bisection_round(engine, data, bracket, out, extension)
    write_table(out / "sweep.csv", rows, [key])
    atomic_write_text(out / "bracket.json", bracket.to_json())
    plot_bifurcation(out / "bifurcation.png", rows, key, data)
    return bracket


def _bisection_round(engine: Engine, data: dict, bracket: Bracket, out: Path,
                     extension: Extension | None) -> None:
    """Run one point per worker inside the bracket and narrow it by their definite outcomes;
    the rows and the indeterminate ones are added to ``bracket``."""
    key, rows = bracket.key, bracket.rows
    points = np.linspace(bracket.low, bracket.high, engine.workers + 2)[1:-1].tolist()
    start = len(rows)
    jobs = [(data, {key: p}, str(out / f"run_{start + i:03d}"), extension)
            for i, p in enumerate(points)]
    results = engine.map(jobs, [key])
    rows += results
    for p, r in zip(points, results, strict=True):
        if r["error"]:
            raise ActiveShellError(f"run at {key} = {p} failed: {r['error']}")
    sides = [_side(r, bracket.criterion) for r in results]
    bracket.indeterminate += [r for r, side in zip(results, sides, strict=True)
                              if side == "indeterminate"]
    done = [p for p, side in zip(points, sides, strict=True) if side == "above"]
    fail = [p for p, side in zip(points, sides, strict=True) if side == "below"]
    bracket.high = min(done, default=bracket.high)
    bracket.low = max([f for f in fail if f < bracket.high], default=bracket.low)
