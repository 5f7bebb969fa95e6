"""Physical parameters and the switches of every constitutive term."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from activeshell.errors import ParameterError


@dataclass(frozen=True)
class Material:
    """Cortex parameters, non-dimensional as in the paper's Table (appendix "Numerical values").

    ``viscosity`` μ, ``depolymerization`` k_d, ``polymerization`` v_p (speed), the shear
    penalty constant k_pen of ``eq:phi``, and ``thickness_diffusion`` D — an optional surface
    diffusion ``D ∇²T`` added to eq:thickness (not in the paper; 0 by default). It gives the
    thickness instability of a contractile band (ζ > 4μk_d) a finite width ~ sqrt(D/σ); see
    docs/model.md §7.
    """

    viscosity: float = 1.0
    depolymerization: float = 4.0
    polymerization: float = 0.08
    shear_penalty: float = 1.0e2  # from the k_pen study in docs/validation.md
    thickness_diffusion: float = 0.0

    def __post_init__(self) -> None:
        for name, low, strict in (("viscosity", 0.0, True), ("depolymerization", 0.0, False),
                                  ("polymerization", 0.0, False), ("shear_penalty", 0.0, True),
                                  ("thickness_diffusion", 0.0, False)):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"{name} must be a finite number, got {value!r}")
            if value < low or (strict and value == low):
                rel = ">" if strict else ">="
                raise ParameterError(f"{name} must be {rel} {low}, got {value}")

    def steady_thickness(self, radius: float) -> float:
        """Steady thickness on a sphere with no flow, ``T0 = R v_p / (k_d R - v_p)`` (eq:ode_T)."""
        denom = self.depolymerization * radius - self.polymerization
        if denom <= 0:
            raise ParameterError(
                f"no steady thickness: k_d R = {self.depolymerization * radius} <= v_p")
        return radius * self.polymerization / denom


COUPLINGS = ("paper", "symmetric")
FORMULATIONS = ("rayleighian", "virtual_power")


@dataclass(frozen=True)
class Terms:
    """Which terms of the composite laws (eq:N_composite, eq:M_composite) are included, and how
    the force balance is built from them.

    ``formulation`` (docs/model.md §2):

    * ``"rayleighian"`` (default, the paper's "Summary of the main equations" and
      eq:discr-Rayleighian): (U, ω) minimise R = ∫(N:Δ + M:Ω + φ_shear) dA. Its stationarity is
      ``(D + Dᵀ) E + σ_act = P g``: the passive stresses count twice against the active and
      turnover ones, the operator is symmetric (SPD without rigid modes) and the cross term
      needs no coupling choice.
    * ``"virtual_power"``: eq:weak_form, ``D E + σ_act = P g``. ``coupling`` then selects how the
      T³ cross term ``μT³/12 C:Ω`` enters: ``"paper"`` (default) keeps the composite laws exactly
      (it appears in N only; the operator is non-symmetric); ``"symmetric"`` adds the transposed
      term ``μT³/12 Cᵀ:Δ`` to M so that the operator is symmetric.
    """

    stretching: bool = True            # 4 μ T A:Δ                     in N
    bending: bool = True               # μ T³/3 A:Ω                    in M
    cross: bool = True                 # μ T³/12 C:Ω                   in N
    shear_penalty: bool = True         # k_pen μ T a^{αβ} γ_α γ_β        eq:phi
    turnover_tension: bool = True      # 2 μ T (k_d - v_p/T) a         in N
    contractility: bool = True         # T ζ 𝒬                         in N
    turnover_curvature_tension: bool = True  # μ T³/12 B (k_d - v_p/T) in N
    active_curvature_tension: bool = True    # T³/12 ζ D_s:Q           in N
    turnover_moment: bool = True       # μ T³/12 (6H a + 4b)(k_d - v_p/T) in M
    active_moment: bool = True         # T³/12 ζ D_b:Q                 in M
    formulation: str = "rayleighian"
    coupling: str | None = None        # virtual_power only; None means "paper"
    # None: the cross modulus exactly as in eq:N_composite. A number c: where T·κ_max > c the
    # curvature entering C is scaled down to T·κ_max = c. The composite laws are asymptotic in
    # T·κ and stop being dissipative at T·κ = 3/4 (symmetric) / 3/2 (paper, rayleighian) —
    # docs/model.md §7.1
    cross_curvature_limit: float | None = None

    def __post_init__(self) -> None:
        if self.formulation not in FORMULATIONS:
            raise ParameterError(f"unknown formulation {self.formulation!r}; choose one of "
                                 f"{', '.join(FORMULATIONS)}")
        if self.coupling is not None:
            if self.formulation == "rayleighian":
                raise ParameterError(
                    "coupling has no meaning under the rayleighian formulation: its Hessian "
                    "is the symmetric part of the composite laws, so the cross term enters N "
                    "and M alike; use formulation = 'virtual_power' to choose a coupling")
            if self.coupling not in COUPLINGS:
                raise ParameterError(
                    f"unknown coupling {self.coupling!r}; choose one of {', '.join(COUPLINGS)}")
        c = self.cross_curvature_limit
        if c is not None and not (isinstance(c, (int, float)) and math.isfinite(c) and c > 0):
            raise ParameterError(f"cross_curvature_limit must be a number > 0 or None, got {c!r}")

    @classmethod
    def switch_names(cls) -> tuple[str, ...]:
        """The on/off switches (every field but the formulation options)."""
        return tuple(f.name for f in fields(cls)
                     if f.name not in ("formulation", "coupling", "cross_curvature_limit"))

    @classmethod
    def only(cls, *names: str, **kwargs) -> Terms:
        """All terms off except ``names`` (handy for isolating one term in a diagnostic)."""
        switches = dict.fromkeys(cls.switch_names(), False)
        for name in names:
            if name not in switches:
                raise ParameterError(f"unknown term {name!r}; terms are {', '.join(switches)}")
            switches[name] = True
        return cls(**switches, **kwargs)

    @property
    def rayleighian(self) -> bool:
        return self.formulation == "rayleighian"

    @property
    def cross_coupling(self) -> str:
        """How the cross modulus enters the constitutive laws: ``"paper"`` (N only) or
        ``"symmetric"`` (N and, transposed, M)."""
        return self.coupling or "paper"

    @property
    def passive_weight(self) -> float:
        """How many times the passive stresses count against the active ones (2 or 1)."""
        return 2.0 if self.rayleighian else 1.0

    @property
    def symmetric(self) -> bool:
        """True when the assembled operator is symmetric."""
        return self.rayleighian or self.cross_coupling == "symmetric" or not self.cross

    @property
    def dissipative_limit(self) -> float:
        """T·κ_max up to which the passive laws are dissipative (docs/model.md §7.1): 3/4 with
        the symmetrised coupling, else 3/2 (also with a cross-curvature cap, which keeps the laws
        dissipative but not the shell theory valid); without the cross term, at any curvature."""
        if not self.cross:
            return math.inf
        if self.cross_coupling == "symmetric" and self.cross_curvature_limit is None:
            return 0.75
        return 1.5
