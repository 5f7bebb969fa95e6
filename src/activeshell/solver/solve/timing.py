"""Wall time per phase of a solve or a step, summed into a ``{phase: seconds}`` dict."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def timed_phase(timings: dict[str, float] | None, phase: str) -> Iterator[None]:
    """Add the wall time of the block to ``timings[phase]`` (nothing if ``timings`` is None)."""
    t0 = time.perf_counter()
    yield
    if timings is not None:
        timings[phase] = timings.get(phase, 0.0) + time.perf_counter() - t0
