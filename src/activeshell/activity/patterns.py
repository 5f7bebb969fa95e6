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
from pydantic import Field, PrivateAttr, field_validator

from activeshell.errors import ParameterError
from activeshell.formula import Formula, checked_setting
from activeshell.geometry.symmetry import CellSymmetry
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

    #: whether the pattern changes with time (then :meth:`at` gives it at a time)
    time_dependent: ClassVar[bool] = False

    def at(self, time: float) -> ActivityPattern:
        """The pattern at ``time``: itself unless it depends on time."""
        return self

    @property
    def settings(self) -> dict:
        """The settings (every field but ``kind``) as plain values."""
        return self.model_dump(mode="json", exclude={"kind"})


#: kind -> pattern class; a new pattern needs only its class and ``@register``
ACTIVITY_KINDS: dict[str, type[ActivityPattern]] = {}
#: what fixed the set of kinds (empty: kinds may still be registered)
_KINDS_FIXED_BY: list[str] = []


def register(cls: type[ActivityPattern]) -> type[ActivityPattern]:
    """Make ``cls`` (whose ``kind`` field is a one-value Literal) an activity kind.

    A kind is registered once (a second class of the same kind is refused, rather than
    replacing the first), and before :mod:`activeshell.io.config` builds the configuration's
    ``[activity]`` section from the registered kinds when it is first imported: a kind
    registered later could not be read from a file, so it is refused too."""
    kind = cls.model_fields["kind"].default
    if not isinstance(kind, str):
        raise ParameterError(f"{cls.__qualname__} needs a kind: a field "
                             "kind: Literal['name'] = 'name'")
    known = ACTIVITY_KINDS.get(kind)
    if known is cls:
        return cls
    if known is not None:
        raise ParameterError(f"activity kind {kind!r} is registered already "
                             f"({known.__module__}.{known.__qualname__}); give "
                             f"{cls.__qualname__} a kind of its own")
    if _KINDS_FIXED_BY:
        raise ParameterError(
            f"activity kind {kind!r} is registered after {_KINDS_FIXED_BY[0]} built the "
            "[activity] section of the configuration file from the kinds known then, so no "
            "file could use it: register it before that module is first imported")
    ACTIVITY_KINDS[kind] = cls
    return cls


def fix_kinds(by: str) -> dict[str, type[ActivityPattern]]:
    """The registered kinds, from now on the only ones (``by`` names what built on them)."""
    if not _KINDS_FIXED_BY:
        _KINDS_FIXED_BY.append(by)
    return dict(ACTIVITY_KINDS)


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


@register
class FormulaActivity(ActivityPattern):
    """ζ as a formula of the position ``x, y, z`` about ``center`` and of the time ``t``, in
    the sandbox of the volume formulas (:mod:`activeshell.formula`): a band that moves or
    switches on, a polar cap, a measured map fitted by a formula. Evaluated at the time of
    each solve (the step's end under the two-step scheme, whose solve stands there)."""

    kind: Literal["formula"] = "formula"
    formula: str = Field("1", description="ζ(x, y, z, t), e.g. "
                         "'1 + 19*(1 - exp(-t))*exp(-z**2/0.045)'")
    center: Vector | None = Field(
        None, description="the origin of x, y, z (None: the initial cell's centroid in a run, "
        "the origin in Python)")
    _time: float = PrivateAttr(0.0)
    _parsed: Formula | None = PrivateAttr(None)

    @field_validator("formula")
    @classmethod
    def _parses(cls, v: str) -> str:
        return checked_setting(v, FORMULA_VARIABLES)

    def model_post_init(self, context) -> None:
        self._parsed = Formula(self.formula, FORMULA_VARIABLES)

    @property
    def time_dependent(self) -> bool:  # type: ignore[override]
        return "t" in self._parsed.names

    @property
    def time(self) -> float:
        """The time the pattern is evaluated at."""
        return self._time

    def at(self, time: float) -> FormulaActivity:
        if not self.time_dependent:
            return self
        out = self.model_copy()
        out._time = float(time)
        return out

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        rel = x - np.asarray(self.center if self.center is not None else (0.0, 0.0, 0.0))
        value = self._parsed(x=rel[:, 0], y=rel[:, 1], z=rel[:, 2], t=self._time)
        zeta = np.broadcast_to(np.asarray(value, dtype=float), (x.shape[0],)).copy()
        if not np.all(np.isfinite(zeta)):
            bad = int(np.flatnonzero(~np.isfinite(zeta))[0])
            raise ParameterError(
                f"activity.formula {self.formula!r} is not finite at (x, y, z) = "
                f"{tuple(float(v) for v in np.round(rel[bad], 6))}, t = {self._time:g}")
        return zeta


#: the variables an activity formula may use
FORMULA_VARIABLES = ("x", "y", "z", "t")

#: the times a symmetry check samples a time-dependent pattern at
SYMMETRY_CHECK_TIMES = (0.0, 0.37, 1.0, 2.9, 10.0, 31.0)


def sample_times(activity: ActivityPattern, t_end: float | None = None
                 ) -> tuple[float, ...]:
    """The times to check a property of ``activity`` at, within ``[0, t_end]`` (t_end among
    them): 0 alone if it does not change."""
    if not activity.time_dependent:
        return (0.0,)
    if t_end is None:
        return SYMMETRY_CHECK_TIMES
    return (*(t for t in SYMMETRY_CHECK_TIMES if t < t_end), float(t_end))


def check_symmetric(activity: ActivityPattern, points: np.ndarray, symmetry: CellSymmetry,
                    t_end: float | None = None, name: str | None = None) -> None:
    """``activity`` has the cell's ``symmetry`` on its ``points (n, 3)`` (at several times up
    to ``t_end`` if it changes), else a one-line :class:`ParameterError` naming it (``name``;
    default ``activity.formula`` or the pattern itself) and where it fails: an axisymmetric
    cell cannot carry a pattern that changes about the z axis, and on a mirrored cell each
    image carries the pattern of the simulated part, so a pattern that does not fit the
    planes (an axis or centre off them) would silently become another one (two bands,
    patches at the poles)."""
    if not symmetry.reduced:
        return
    name = name or ("activity.formula" if isinstance(activity, FormulaActivity)
                    else f"the activity {activity!r}")
    for t in sample_times(activity, t_end):
        found = symmetry.asymmetry(activity.at(t), points)
        if found is None:
            continue
        where = tuple(float(v) for v in np.round(found.point, 4))
        if found.axial:
            raise ParameterError(
                f"{name} must be symmetric about the z axis for shape = 'axisymmetric': it "
                f"changes by {found.gap:.3g} of its largest value under a rotation about z, "
                f"e.g. at (x, y, z) = {where}, t = {t:g}")
        when = f" at t = {t:g}" if activity.time_dependent else ""
        raise ParameterError(
            f"{name} is not symmetric about {found.image()} that closes this cell (it "
            f"differs by up to {found.gap:.3g} of its largest value on its image{when}), so "
            "the whole cell would carry another pattern; put the pattern's axis and centre on "
            "the planes, or simulate the whole cell")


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
