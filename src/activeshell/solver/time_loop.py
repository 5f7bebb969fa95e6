"""The time loop: a :class:`~activeshell.solver.stepper.Stepper` driven to the end of a run,
with transforms (remeshing) and observers (output, progress, checkpoints) around it.

The loop itself keeps no state but the current :class:`State`; what is written, shown or
checkpointed is the observers' business, so the same loop runs a bare computation, a run
directory, or a sweep worker.
"""

from __future__ import annotations

import time
from typing import Protocol

from activeshell.solver.record import StepRecord
from activeshell.solver.state import State
from activeshell.solver.stepper import Stepper


class Transform(Protocol):
    """Replaces the state between two steps when ``due`` (e.g. a new mesh)."""

    name: str

    def due(self, state: State, record: StepRecord) -> bool: ...

    def apply(self, state: State, record: StepRecord) -> State: ...


class Observer:
    """Watches a run. Every method is optional; the loop calls them in this order:
    ``started``, then per step ``recorded`` (and, unless the run stops there, ``timed`` for
    each transform applied, then ``advanced``), and at the end one of ``finished``,
    ``interrupted`` or ``failed``, then ``close``."""

    def started(self, state: State) -> None:
        """Before the first step (``state`` may be a resumed one)."""

    def recorded(self, record: StepRecord) -> None:
        """A step was solved and measured; ``record.state`` is the state it started from."""

    def timed(self, timings: dict[str, float]) -> None:
        """Wall time of the transforms between two steps."""

    def advanced(self, state: State, record: StepRecord) -> None:
        """``state`` is the next one, after the update and any transforms."""

    def finished(self, state: State, record: StepRecord) -> None:
        """The run ended as ``record.stop`` says; ``state`` is the last state."""

    def interrupted(self, state: State) -> None:
        """Ctrl-C: ``state`` is the last complete state (a resume restarts from it)."""

    def failed(self, error: Exception, record: StepRecord | None) -> None:
        """An error escaped a step; ``record`` is the last one recorded (None: none yet)."""

    def close(self) -> None:
        """Always called last."""


def run_loop(stepper: Stepper, state: State, transforms: tuple[Transform, ...] = (),
             observers: tuple[Observer, ...] = ()) -> tuple[State, StepRecord]:
    """Step from ``state`` until a record says stop; returns the last state and record."""
    for o in observers:
        o.started(state)
    record = None
    try:
        while True:
            following, record = stepper.step(state)
            for o in observers:
                o.recorded(record)
            if record.stop is not None:
                break
            state = _transform(following, record, transforms, observers)
            for o in observers:
                o.advanced(state, record)
    except KeyboardInterrupt:
        for o in observers:
            o.interrupted(state)
        raise
    except Exception as exc:
        for o in observers:
            o.failed(exc, record)
        raise
    else:
        for o in observers:
            o.finished(state, record)
    finally:
        for o in observers:
            o.close()
    return state, record


def _transform(state: State, record: StepRecord, transforms, observers) -> State:
    for t in transforms:
        if t.due(state, record):
            t0 = time.perf_counter()
            state = t.apply(state, record)
            for o in observers:
                o.timed({t.name: time.perf_counter() - t0})
    return state
