"""Observers of the time loop (:class:`activeshell.solver.time_loop.Observer`): the run directory,
the progress bar, user callbacks, the thin-shell warning and the rows of the summary."""

from __future__ import annotations

import time
import warnings

from activeshell.activity import ActivityPattern
from activeshell.enums import RunStatus
from activeshell.io.config import OutputConfig
from activeshell.io.run import RunDirectory
from activeshell.model.regulator import Regulator
from activeshell.solver.cells import CellKind
from activeshell.solver.record import StepRecord
from activeshell.solver.solve.timing import timed_phase
from activeshell.solver.state import State
from activeshell.solver.time_loop import Observer


class RowCollector(Observer):
    """Keeps every row (as a dict) for the run's summary."""

    def __init__(self) -> None:
        self.rows: list[dict] = []

    def recorded(self, record: StepRecord) -> None:
        self.rows.append(record.row.as_dict())


class Callbacks(Observer):
    """Calls ``callback(record, row)`` after every step."""

    def __init__(self, callback) -> None:
        self.callback = callback

    def recorded(self, record: StepRecord) -> None:
        self.callback(record, record.row.as_dict())


class ThinShellWarning(Observer):
    """Warns once when the cortex gets as thick as the local radius of curvature (T·κ >= 1)."""

    def __init__(self) -> None:
        self.warned = False

    def recorded(self, record: StepRecord) -> None:
        ratio = record.row.thickness_curvature_max
        if ratio >= 1.0 and not self.warned:
            self.warned = True
            warnings.warn(f"T·κ = {ratio:.3g} >= 1: the cortex is thicker than the local "
                          "radius of curvature, outside the thin-shell regime (warned once; the "
                          "time series reports thickness_curvature_max)", stacklevel=2)


class Progress(Observer):
    """A tqdm bar over simulated time showing Δt, volume and pressure (no-op if disabled)."""

    def __init__(self, t_end: float, t0: float, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, initial=t0, unit="t", unit_scale=False,
                            bar_format="{l_bar}{bar}| t={n:.3f}/{total:.3f} [{elapsed}<"
                                       "{remaining}]{postfix}")  # tqdm puts ", " before it

    def advanced(self, state: State, record: StepRecord) -> None:
        if self.bar is not None:
            row = record.row
            self.bar.set_postfix_str(f"dt={row.dt:.3g} V={row.volume:.4f} "
                                     f"P={row.pressure:.4g}", refresh=False)
            self.bar.update(record.snapshot.dt)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class RunWriter(Observer):
    """Writes a run directory: a row per step, fields and checkpoints at their intervals, the
    manifest at every checkpoint and on every way a run can end.

    The ``cell`` gives the dof count, the checkpoint arrays and the output frame (with the
    ``activity`` pattern evaluated on it); ``info`` goes into the manifest."""

    def __init__(self, run_dir: RunDirectory, output: OutputConfig, cell: CellKind,
                 activity: ActivityPattern, info: dict, regulator: Regulator | None = None
                 ) -> None:
        self.run = run_dir
        self.output = output
        self.cell = cell
        self.activity = activity
        self.regulator = regulator
        self.info = info
        self.written: set[int] = set()
        self.start = time.perf_counter()
        self.output_time: dict[str, float] = {}

    def started(self, state: State) -> None:
        self.start = time.perf_counter()
        self.run.manifest["n_dofs"] = self.cell.n_dofs(state.mesh)
        self.run.manifest.update(self.info)

    def recorded(self, record: StepRecord) -> None:
        self.run.add_timings(record.timings)
        with timed_phase(self.output_time, "output"):
            self.run.append_row(record.row.as_dict())
            every, step = self.output.fields_every, record.state.step
            if every and (step % every == 0 or record.stop is not None):
                self._fields(record)
        self._flush_output_time()

    def timed(self, timings: dict[str, float]) -> None:
        self.run.add_timings(timings)

    def advanced(self, state: State, record: StepRecord) -> None:
        every = self.output.checkpoint_every
        if every and state.step % every == 0:
            with timed_phase(self.output_time, "output"):
                self.run.save_checkpoint(state, self.cell)
                self.run.manifest["steps"] = state.step
                self.run.write_manifest()

    def _flush_output_time(self) -> None:
        self.run.add_timings(self.output_time)
        self.output_time.clear()

    def finished(self, state: State, record: StepRecord) -> None:
        self.run.save_checkpoint(state, self.cell)
        self.run.manifest.update({"status": str(record.stop.status),
                                  "stop_reason": str(record.stop), "steps": state.step,
                                  "final_time": state.time})
        self._close_manifest()

    def interrupted(self, state: State) -> None:
        self.run.save_checkpoint(state, self.cell)
        self.run.manifest["status"] = str(RunStatus.INTERRUPTED)
        self.run.manifest["steps"] = state.step
        self._close_manifest()

    def failed(self, error: Exception, record: StepRecord | None) -> None:
        if record is not None and record.state.step not in self.written:
            try:  # the last solved state, to see what broke
                self._fields(record)
            except Exception:  # noqa: BLE001 - the original error matters more
                pass
        self.run.manifest["status"] = str(RunStatus.FAILED)
        self.run.manifest["error"] = f"{type(error).__name__}: {error}"
        self.run.write_manifest()

    def close(self) -> None:
        self.run.release()

    def _fields(self, record: StepRecord) -> None:
        state, snap, res = record.state, record.snapshot, record.result
        nodal = {"velocity": res.velocity, "thickness": state.thickness,
                 "mean_curvature": snap.mean_curvature, "divergence": snap.divergence}
        pattern = self.activity.at(state.time)
        if state.regulator is not None:  # the activity at the frame's state: ζ_pattern + δζ g(c)
            nodal["c"] = state.regulator
            nodal["activity"] = self.regulator.activity(
                pattern(self.cell.points(state.mesh)), state.regulator)
        frame = self.cell.frame(state.mesh, nodal, res.densities, pattern)
        self.run.fields.write(state.step, state.time, frame.nodes, frame.triangles,
                              frame.node_fields, frame.cell_fields, frame.planes)
        self.written.add(record.state.step)

    def _close_manifest(self) -> None:
        m = self.run.manifest
        m["wall_time"] = m.get("wall_time", 0.0) + time.perf_counter() - self.start
        self.run.write_manifest()
