"""Activity patterns ζ(x): uniform, and the Gaussian band of eq:cytokinesis_activity_signal.

Each kind is registered once; :func:`make_activity` builds one from keyword settings and rejects
unknown kinds or settings with a message that names them.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from activeshell.errors import ParameterError

ActivityFn = Callable[[np.ndarray], np.ndarray]
ACTIVITY_KINDS: dict[str, Callable[..., Activity]] = {}


@dataclass(frozen=True)
class Activity:
    """An activity field: ``kind``, its settings, and ``evaluate(points (n, 3)) -> ζ (n,)``."""

    kind: str
    settings: dict
    evaluate: ActivityFn

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return self.evaluate(np.asarray(points, dtype=float))


def register(name: str):
    def deco(factory):
        ACTIVITY_KINDS[name] = factory
        return factory
    return deco


def _number(name: str, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"activity.{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ParameterError(f"activity.{name} must be > 0, got {value}")
    return float(value)


@register("uniform")
def uniform(basal: float = 1.0) -> Activity:
    """ζ = ζ0 everywhere."""
    z0 = _number("basal", basal)
    return Activity("uniform", {"basal": z0}, lambda x: np.full(x.shape[0], z0))


@register("gaussian_band")
def gaussian_band(basal: float = 1.0, overactivity: float = 20.0, width: float = 0.15,
                  axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0)) -> Activity:
    """ζ = ζ0 + (δζ - ζ0) exp(-s²/(2w²)), s the signed distance to the plane through ``center``
    with normal ``axis`` (the division axis) — eq:cytokinesis_activity_signal."""
    z0 = _number("basal", basal)
    dz = _number("overactivity", overactivity)
    w = _number("width", width, positive=True)
    n = np.asarray(axis, dtype=float)
    c = np.asarray(center, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
        raise ParameterError(f"activity.axis must be a non-zero 3-vector, got {axis!r}")
    if c.shape != (3,):
        raise ParameterError(f"activity.center must be a 3-vector, got {center!r}")
    n = n / np.linalg.norm(n)

    def evaluate(x: np.ndarray) -> np.ndarray:
        s = (x - c) @ n
        return z0 + (dz - z0) * np.exp(-0.5 * (s / w) ** 2)

    settings = {"basal": z0, "overactivity": dz, "width": w, "axis": n.tolist(),
                "center": c.tolist()}
    return Activity("gaussian_band", settings, evaluate)


def make_activity(kind: str = "uniform", **settings) -> Activity:
    """Build the activity ``kind`` with its settings; unknown names raise ParameterError."""
    if kind not in ACTIVITY_KINDS:
        close = difflib.get_close_matches(str(kind), ACTIVITY_KINDS, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ParameterError(
            f"unknown activity kind {kind!r}; known kinds: {', '.join(ACTIVITY_KINDS)}.{hint}")
    factory = ACTIVITY_KINDS[kind]
    import inspect

    allowed = set(inspect.signature(factory).parameters)
    unknown = set(settings) - allowed
    if unknown:
        raise ParameterError(f"unknown setting(s) {sorted(unknown)} for activity kind {kind!r}; "
                             f"allowed: {sorted(allowed)}")
    return factory(**settings)
