"""The nodal inputs of a solve and their checks: a number or one value per node, finite; a
positive thickness; a finite volume rate; a thickness thinner than the surface is curved."""

from __future__ import annotations

from typing import Any

import numpy as np

from activeshell.activity import ActivityPattern
from activeshell.errors import ParameterError
from activeshell.model.constitutive import max_principal_curvature

#: a number (uniform) or one value per node
Nodal = float | np.ndarray
#: nodal activity, or a pattern evaluated at the nodes
Activity = float | np.ndarray | ActivityPattern


def nodal_field(name: str, value: Nodal, mesh: Any) -> np.ndarray:
    """``value`` (a number or nodal values) as a checked array of ``mesh.n_nodes`` values."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(mesh.n_nodes, float(arr))
    if arr.shape != (mesh.n_nodes,):
        raise ParameterError(f"{name} must be a number or an array of {mesh.n_nodes} nodal "
                             f"values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} contains NaN or infinite values")
    return arr


def nodal_thickness(thickness: Nodal, mesh: Any) -> np.ndarray:
    """The nodal thickness, checked finite and positive."""
    T_nodes = nodal_field("thickness", thickness, mesh)
    if np.any(T_nodes <= 0):
        raise ParameterError(f"thickness must be positive; min is {T_nodes.min():g}")
    return T_nodes


def check_volume_rate(volume_rate: float | None) -> None:
    """Reject a non-finite imposed dV/dt (None: no volume constraint)."""
    if volume_rate is not None and not np.isfinite(volume_rate):
        raise ParameterError(f"volume_rate must be finite, got {volume_rate!r}")


def check_thin(T: np.ndarray, H: np.ndarray, G: np.ndarray, strict: bool) -> float:
    """Max of T κ_max; with ``strict``, reject a thickness not smaller than the local radius of
    curvature (T κ >= 1). In a time loop (not strict) a fold or a furrow may get there locally:
    the run goes on, warns once, and the time series reports the value."""
    kappa = max_principal_curvature(H, G)
    ratio = T * kappa
    worst = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[worst] >= 1.0 and strict:
        raise ParameterError(
            f"thickness T = {T[worst]:.4g} is not smaller than the local radius of curvature "
            f"1/κ = {1.0 / kappa[worst]:.4g} (element {worst[0]}); the thin-shell laws need T < R")
    return float(ratio[worst])
