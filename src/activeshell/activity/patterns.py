"""Activity patterns ζ(x): uniform, and the Gaussian band of eq:cytokinesis_activity_signal.

Each kind is one :class:`ActivityPattern` subclass, registered with :func:`register`: its fields
are its settings (defaults and bounds declared once), and the configuration's ``[activity]``
section is the union of the registered kinds, told apart by ``kind``. :func:`make_activity`
builds one from keyword settings and rejects unknown kinds or settings with a message that names
them.
"""

from __future__ import annotations

import difflib
import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator

from activeshell.errors import ParameterError
from activeshell.settings import Settings

Vector = tuple[float, float, float]


class ActivityPattern(Settings):
    """An activity field: ``pattern(points (n, 3)) -> ζ (n,)``; the fields are its settings."""

    error_prefix: ClassVar[str] = "activity."
    kind: str

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return self.evaluate(np.asarray(points, dtype=float))

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @property
    def settings(self) -> dict:
        """The settings (every field but ``kind``) as plain values."""
        return self.model_dump(mode="json", exclude={"kind"})


#: kind -> pattern class; a new pattern needs only its class and ``@register``
ACTIVITY_KINDS: dict[str, type[ActivityPattern]] = {}


def register(cls: type[ActivityPattern]) -> type[ActivityPattern]:
    """Make ``cls`` (whose ``kind`` field is a one-value Literal) an activity kind."""
    ACTIVITY_KINDS[cls.model_fields["kind"].default] = cls
    return cls


@register
class Uniform(ActivityPattern):
    """ζ = ζ0 everywhere."""

    kind: Literal["uniform"] = "uniform"
    basal: float = Field(1.0, description="ζ0, basal active tension")

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        return np.full(x.shape[0], self.basal)


@register
class GaussianBand(ActivityPattern):
    """ζ = ζ0 + (δζ - ζ0) exp(-s²/(2w²)), s the signed distance to the plane through ``center``
    with normal ``axis`` (the division axis) — eq:cytokinesis_activity_signal."""

    kind: Literal["gaussian_band"] = "gaussian_band"
    basal: float = Field(1.0, description="ζ0, basal active tension")
    overactivity: float = Field(20.0, description="δζ, peak of the band")
    width: float = Field(0.15, gt=0, description="w, band width")
    axis: Vector = Field((0.0, 0.0, 1.0), description="band-plane normal")
    center: Vector | None = Field(
        None, description="a point of the band plane (None: the initial cell's centroid in a "
        "run, the origin in Python)")

    @field_validator("axis")
    @classmethod
    def _axis(cls, v):
        if math.hypot(*v) == 0:
            raise ValueError("must be a non-zero vector")
        return v

    @property
    def normal(self) -> np.ndarray:
        n = np.asarray(self.axis, dtype=float)
        return n / np.linalg.norm(n)

    @property
    def origin(self) -> np.ndarray:
        return np.asarray(self.center if self.center is not None else (0.0, 0.0, 0.0))

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        s = (x - self.origin) @ self.normal
        return self.basal + (self.overactivity - self.basal) * np.exp(
            -0.5 * (s / self.width) ** 2)


def make_activity(kind: str = "uniform", **settings) -> ActivityPattern:
    """Build the activity ``kind`` with its settings; unknown names raise ParameterError."""
    if kind not in ACTIVITY_KINDS:
        close = difflib.get_close_matches(str(kind), ACTIVITY_KINDS, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ParameterError(
            f"unknown activity kind {kind!r}; known kinds: {', '.join(ACTIVITY_KINDS)}.{hint}")
    cls = ACTIVITY_KINDS[kind]
    allowed = set(cls.model_fields) - {"kind"}
    unknown = set(settings) - allowed
    if unknown:
        raise ParameterError(f"unknown setting(s) {sorted(unknown)} for activity kind {kind!r}; "
                             f"allowed: {sorted(allowed)}")
    return cls(**settings)
