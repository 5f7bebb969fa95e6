"""TOML run configuration validated into typed settings, with messages that name the key.

Sections: ``[model] [geometry] [material] [activity] [volume] [time] [output] [numerics]
[remeshing] [stop]``. Every setting
has a default (documented in docs/configuration.md); unknown keys, wrong types, out-of-range
values and unparsable formulas are rejected with :class:`ConfigError`, one line per problem::

    time.dt: must be > 0 (got -0.1)
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from activeshell.activity import ACTIVITY_KINDS
from activeshell.errors import ActiveShellError, ParameterError
from activeshell.io.formula import Formula
from activeshell.model.parameters import Terms


class ConfigError(ActiveShellError, ValueError):
    """The configuration is invalid; the message lists every problem by key."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_numbers_as_strings(cls, value, info):
        """Strict types: ``dt = "0.05"`` is a string, not a number (TOML says so)."""
        field = cls.model_fields[info.field_name]
        if isinstance(value, str) and not _accepts_str(field.annotation):
            raise ValueError(f"must be a number, not the string {value!r} (write it without "
                             "quotes)")
        if isinstance(value, (list, tuple)) and any(isinstance(v, str) for v in value) and \
                not _accepts_str(field.annotation, items=True):
            raise ValueError(f"must be a list of numbers, got {list(value)!r} (write the "
                             "numbers without quotes)")
        return value


def _accepts_str(annotation, items: bool = False) -> bool:
    """Whether a type admits strings (str, a Literal of strings, or a union with one); with
    ``items``, whether the items of a list or tuple type do."""
    import types
    import typing

    def admits(tp) -> bool:
        origin = typing.get_origin(tp)
        if items and origin in (list, tuple):
            return any(admits_scalar(a) for a in typing.get_args(tp))
        if origin in (typing.Union, types.UnionType):
            return any(admits(a) for a in typing.get_args(tp))
        return not items and admits_scalar(tp)

    def admits_scalar(tp) -> bool:
        if tp is str:
            return True
        origin = typing.get_origin(tp)
        if origin is Literal:
            return any(isinstance(a, str) for a in typing.get_args(tp))
        if origin in (typing.Union, types.UnionType):
            return any(admits_scalar(a) for a in typing.get_args(tp))
        return False

    return admits(annotation)


class ModelConfig(_Section):
    formulation: Literal["rayleighian", "virtual_power"] = Field(
        "rayleighian", description="force balance: minimise the Rayleighian (the paper's "
        "summary and its figures) or the virtual-power weak form eq:weak_form; docs/model.md §2")


class GeometryConfig(_Section):
    shape: Literal["sphere", "eighth_sphere", "ellipsoid", "flat_patch", "file"] = "sphere"
    radius: float = Field(1.0, gt=0, description="sphere radius")
    h: float = Field(0.05, gt=0, description="mesh size")
    semi_axes: tuple[float, float, float] = (1.2, 1.0, 0.8)
    size: tuple[float, float] = Field((1.0, 1.0), description="flat patch side lengths")
    path: str | None = Field(None, description="mesh file for shape = 'file'")
    symmetry: list[Literal["x", "y", "z"]] = Field(
        default_factory=list, description="mirror planes through 0 for shape = 'file'")
    noise: float = Field(0.0, ge=0, lt=0.1, description="random normal displacement of the "
                         "initial nodes, relative to the cell size (seeds buckling)")
    seed: int = Field(0, description="random seed of the noise")

    @model_validator(mode="after")
    def _check(self):
        if self.shape == "file" and not self.path:
            raise ValueError("shape = 'file' needs geometry.path")
        if self.shape != "file" and self.path:
            raise ValueError(f"geometry.path is only used with shape = 'file' (shape is "
                             f"{self.shape!r})")
        if min(self.semi_axes) <= 0 or min(self.size) <= 0:
            raise ValueError("semi_axes and size must be positive")
        return self


class MaterialConfig(_Section):
    viscosity: float = Field(1.0, gt=0, description="μ, cortex shear viscosity")
    depolymerization: float = Field(4.0, ge=0, description="k_d, bulk depolymerisation rate")
    polymerization: float = Field(0.08, ge=0, description="v_p, polymerisation speed")
    thickness_diffusion: float = Field(
        0.0, ge=0, description="D, surface diffusion of the thickness (not in the paper; "
        "gives the band's thickness instability a width ~ sqrt(D/σ), docs/model.md §7.2)")
    initial_thickness: float | str | None = Field(
        None, description="number, formula in x, y, z, or None for the steady thickness")

    @field_validator("initial_thickness")
    @classmethod
    def _thickness(cls, v):
        if isinstance(v, str):
            try:
                Formula(v, ("x", "y", "z"))
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
        elif v is not None and not v > 0:
            raise ValueError(f"must be > 0 (got {v})")
        return v


class ActivityConfig(_Section):
    kind: str = Field("uniform", description="uniform or gaussian_band")
    basal: float = Field(1.0, description="ζ0, basal active tension")
    overactivity: float = Field(20.0, description="δζ, peak of the band")
    width: float = Field(0.15, gt=0, description="w, band width")
    axis: tuple[float, float, float] = Field((0.0, 0.0, 1.0), description="band-plane normal")
    center: tuple[float, float, float] | None = Field(
        None, description="a point of the band plane (None: the initial cell's centroid)")

    @field_validator("kind")
    @classmethod
    def _kind(cls, v):
        if v not in ACTIVITY_KINDS:
            import difflib

            close = difflib.get_close_matches(v, ACTIVITY_KINDS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"unknown activity kind {v!r} (known: {', '.join(ACTIVITY_KINDS)})"
                             f"{hint}")
        return v

    @field_validator("axis")
    @classmethod
    def _axis(cls, v):
        if math.hypot(*v) == 0:
            raise ValueError("must be a non-zero vector")
        return v

    def settings(self) -> dict:
        if self.kind == "uniform":
            return {"basal": self.basal}
        return {"basal": self.basal, "overactivity": self.overactivity, "width": self.width,
                "axis": self.axis, "center": self.center or (0.0, 0.0, 0.0)}


class VolumeConfig(_Section):
    mode: Literal["conserved", "rate", "normal_velocity", "target", "none"] = "conserved"
    formula: str | None = Field(None, description="function of t for rate/normal_velocity/target")

    @model_validator(mode="after")
    def _check(self):
        if self.mode in ("rate", "normal_velocity", "target"):
            if self.formula is None:
                raise ValueError(f"mode {self.mode!r} needs volume.formula (a function of t)")
            try:
                Formula(self.formula, ("t",))
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
        elif self.formula is not None:
            raise ValueError(f"mode {self.mode!r} takes no formula")
        return self


class TimeConfig(_Section):
    dt: float = Field(0.02, gt=0, description="time step (maximum step if adaptive)")
    t_end: float = Field(1.0, gt=0)
    adaptive: bool = Field(False, description="limit dt by cfl and max_thickness_change")
    cfl: float = Field(0.25, gt=0, le=1.0, description="max |U_a - U_b| dt / |x_a - x_b| over "
                       "half-edges (adaptive)")
    tension_cfl: float = Field(1.0, gt=0, description="dt / tension relaxation time, the "
                               "explicit surface update's stability limit (adaptive; "
                               "docs/model.md §7.3)")
    max_thickness_change: float = Field(0.05, gt=0, lt=1.0,
                                        description="max relative thickness change per step")
    dt_min: float = Field(1e-6, gt=0)
    thickness_scheme: Literal["semi_implicit", "exponential"] = Field(
        "semi_implicit", description="eq:thickness_discrete, or its exact exponential form")

    @model_validator(mode="after")
    def _check(self):
        if self.dt > self.t_end:
            raise ValueError(f"dt = {self.dt} is larger than t_end = {self.t_end}")
        return self


class OutputConfig(_Section):
    fields_every: int = Field(10, ge=0, description="write fields every N steps (0: never)")
    checkpoint_every: int = Field(10, ge=0, description="checkpoint every M steps (0: never)")
    progress: bool = Field(True, description="progress bar")


class RemeshingConfig(_Section):
    every: int = Field(0, ge=0, description="remesh every N steps (0: only on the quality bound)")
    hausd: float = Field(0.002, gt=0, description="MMG Hausdorff distance")
    hsiz: float | None = Field(None, gt=0, description="target size (default geometry.h)")
    hgrad: float = Field(1.3, ge=1.0, description="MMG size gradation")
    min_quality: float = Field(0.0, ge=0, lt=1.0,
                               description="remesh when the worst triangle quality is below")
    points_per_radius: float = Field(0.0, ge=0, description="refine where curved: size <= "
                                     "1/(points_per_radius κ) (0: uniform size)")
    hmin: float | None = Field(None, gt=0, description="smallest size (default hsiz/4)")


class StopConfig(_Section):
    furrow_radius_below: float | None = Field(None, gt=0, description="stop when the furrow "
                                              "radius falls below this")
    thickness_curvature_above: float | None = Field(
        None, gt=0, description="stop (status 'left_thin_shell_regime') when max T·κ exceeds "
        "this; None: where the passive laws stop being dissipative, T·κ = 3/2 (rayleighian, "
        "paper coupling, or any coupling with numerics.cross_curvature_limit) or 3/4 "
        "(virtual_power with the symmetric coupling), "
        "docs/model.md §7.1")


class NumericsConfig(_Section):
    shear_penalty: float = Field(100.0, gt=0, description="k_pen of eq:phi")
    coupling: Literal["paper", "symmetric"] | None = Field(
        None, description="T³ cross term under the virtual_power formulation: the paper's "
        "laws, or symmetrised (None: paper); not allowed under the rayleighian")
    solver: Literal["auto", "pardiso", "scipy"] = Field("auto", description="linear solver")
    quadrature_degree: Literal[4, 5] = 4
    terms_off: list[str] = Field(default_factory=list, description="constitutive terms to drop")
    cross_curvature_limit: float | None = Field(
        None, gt=0, description="cap on T·κ in the T³ cross modulus (None: exact laws); keeps "
        "the passive laws dissipative where the cortex is thicker than the shell theory "
        "allows (dissipative for T·κ < 1.5 paper / 0.75 symmetric, docs/model.md §7)")

    @field_validator("terms_off")
    @classmethod
    def _terms(cls, v):
        names = set(Terms.switch_names())
        bad = [t for t in v if t not in names]
        if bad:
            raise ValueError(f"unknown term(s) {bad}; terms are {sorted(names)}")
        return v


class Config(_Section):
    model: ModelConfig = Field(default_factory=ModelConfig)
    geometry: GeometryConfig = Field(default_factory=GeometryConfig)
    material: MaterialConfig = Field(default_factory=MaterialConfig)
    activity: ActivityConfig = Field(default_factory=ActivityConfig)
    volume: VolumeConfig = Field(default_factory=VolumeConfig)
    time: TimeConfig = Field(default_factory=TimeConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    numerics: NumericsConfig = Field(default_factory=NumericsConfig)
    remeshing: RemeshingConfig = Field(default_factory=RemeshingConfig)
    stop: StopConfig = Field(default_factory=StopConfig)

    @model_validator(mode="after")
    def _cross_checks(self):
        T0 = self.material.initial_thickness
        g = self.geometry
        if isinstance(T0, float) and g.shape in ("sphere", "eighth_sphere") and T0 >= g.radius:
            raise ValueError(f"material.initial_thickness = {T0} must be smaller than the "
                             f"radius {g.radius} (thin shell)")
        kd = self.material.depolymerization
        if kd > 0 and self.time.dt * kd > 1.0:
            raise ValueError(f"time.dt = {self.time.dt} is too large: it exceeds the turnover "
                             f"time 1/k_d = {1 / kd:g}")
        if self.numerics.coupling is not None and self.model.formulation == "rayleighian":
            raise ValueError(
                "numerics.coupling has no meaning under model.formulation = 'rayleighian' (its "
                "Hessian is the symmetric part of the laws, so the cross term needs no coupling "
                "choice); remove it, or set model.formulation = 'virtual_power'")
        if g.shape == "flat_patch" and self.volume.mode != "none":
            raise ValueError("a flat patch encloses no volume: set volume.mode = 'none'")
        return self

    def to_toml(self) -> str:
        """The resolved configuration (every default filled in) as TOML text."""
        return _dump_toml(self.model_dump(mode="json"))


def _format_errors(exc: ValidationError) -> str:
    lines = []
    for err in exc.errors():
        parts = [str(p) for p in err["loc"] if not str(p).startswith("function-after")]
        loc = ".".join(parts)
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = ("unknown section" if len(parts) == 1 else "unknown key") + _suggest(parts)
        elif err["type"] in ("greater_than", "greater_than_equal", "less_than",
                             "less_than_equal"):
            msg = msg.replace("Input should be", "must be")
        if ("input" in err and err["type"] != "extra_forbidden" and "(got" not in msg
                and not isinstance(err["input"], dict) and "not the string" not in msg):
            msg += f" (got {_plain(err['input'])})"
        lines.append(f"{loc or 'config'}: {msg}")
    return "\n".join(lines)


def _plain(value) -> str:
    """A value as the user wrote it (no numpy reprs such as np.int64(0))."""
    if hasattr(value, "item") and not isinstance(value, (list, tuple, dict, str)):
        value = value.item()
    return repr(value)


def _suggest(parts: list[str]) -> str:
    """``; did you mean 'x'?`` for a misspelled section or key, else nothing."""
    import difflib

    if len(parts) == 1:
        names = list(Config.model_fields)
    else:
        section = Config.model_fields.get(parts[0])
        if section is None or len(parts) != 2:
            return ""
        names = list(section.annotation.model_fields)
    close = difflib.get_close_matches(parts[-1], names, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def parse_config(data: dict, source: str = "config") -> Config:
    """Validate a dict (from TOML) into :class:`Config`; raises ConfigError naming each key."""
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"invalid configuration ({source}):\n{_format_errors(exc)}") from None


def read_config_data(path: str | Path, overrides: list[str] | None = None) -> dict:
    """The raw TOML data of ``path`` with ``key=value`` overrides applied (not yet validated)."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"configuration file not found: {path}")
    if not path.is_file():
        raise ConfigError(f"{path} is a directory, not a configuration file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(f"{path} is not a text file (expected a TOML configuration)") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path} is not valid TOML: {exc}") from None
    _resolve_paths(data, path.parent)
    for item in overrides or []:
        apply_override(data, item)
    _resolve_paths(data, Path.cwd())
    return data


def load_config(path: str | Path, overrides: list[str] | None = None) -> Config:
    """Read a TOML file, apply ``key=value`` overrides (``time.t_end=0.5``), validate.

    The file is validated on its own first, so a mistake is blamed on the file or on the
    ``--set`` that introduced it. A relative ``geometry.path`` is taken relative to the
    file's folder."""
    config = parse_config(read_config_data(path), str(path))
    if overrides:
        config = parse_config(read_config_data(path, overrides),
                              f"--set {' '.join(overrides)}")
    return config


def _resolve_paths(data: dict, base: Path) -> None:
    """Make a relative ``geometry.path`` absolute against ``base``."""
    geometry = data.get("geometry")
    if isinstance(geometry, dict) and isinstance(geometry.get("path"), str):
        path = Path(geometry["path"]).expanduser()
        if not path.is_absolute():
            geometry["path"] = str((base / path).resolve())


def apply_override(data: dict, item: str) -> None:
    """Set ``section.key=value`` in ``data``; the value is read as TOML (else as a string)."""
    key, sep, raw = item.partition("=")
    parts = key.strip().split(".")
    if not sep or len(parts) != 2 or not all(parts):
        raise ConfigError(f"override {item!r} must look like section.key=value")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
        if "," in value and _all_numbers(value.split(",")):
            raise ConfigError(f"--set {item!r}: write a list in TOML brackets, "
                              f"{key.strip()}=[{value}]") from None
    section = data.setdefault(parts[0], {})
    if not isinstance(section, dict):
        raise ConfigError(f"override {item!r}: {parts[0]!r} is not a section")
    section[parts[1]] = value


def _all_numbers(items: list[str]) -> bool:
    try:
        [float(x) for x in items]
    except ValueError:
        return False
    return True


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def _dump_toml(data: dict) -> str:
    out = []
    for section, values in data.items():
        out.append(f"[{section}]")
        for key, value in values.items():
            if value is not None:
                out.append(f"{key} = {_toml_value(value)}")
        out.append("")
    return "\n".join(out)
