"""Spatial patterns of the active tension ζ, registered by kind."""

from activeshell.activity.patterns import ACTIVITY_KINDS, Activity, make_activity

__all__ = ["ACTIVITY_KINDS", "Activity", "make_activity"]
