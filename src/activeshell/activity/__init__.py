"""Spatial patterns of the active tension ζ, registered by kind."""

from activeshell.activity.patterns import (
    ACTIVITY_KINDS,
    ActivityPattern,
    GaussianBand,
    Uniform,
    make_activity,
    register,
)

__all__ = ["ACTIVITY_KINDS", "ActivityPattern", "GaussianBand", "Uniform", "make_activity",
           "register"]
