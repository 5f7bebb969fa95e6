"""When a run ends before ``t_end``: the ``[stop]`` section's rules on each time-series row."""

from __future__ import annotations

from pydantic import Field

from activeshell.enums import RunStatus, StopReason
from activeshell.settings import Settings
from activeshell.solver.record import StepRow


class StopRule(Settings):
    """When a run ends before ``t_end``."""

    furrow_radius_below: float | None = Field(
        None, gt=0, description=f"division: stop (status '{RunStatus.DIVIDED}') when the furrow "
        "radius falls below this (the paper's criterion is 3 T0 = 0.06); it must be below the "
        "initial furrow radius")
    furrow_stall_rate: float | None = Field(
        None, gt=0, description=f"stop (status '{RunStatus.STALLED}') when the furrow radius "
        "changes slower than this, |dr/dt| below it (per unit time): an open furrow that has "
        "reached its steady radius, below the threshold of division. Just above the threshold "
        "a furrow passes a bottleneck where it slows to a rate proportional to the distance "
        "to the threshold, so a larger value counts some dividing runs as stalled "
        "(docs/paper.md §3.1)")
    furrow_stall_after: float = Field(
        0.0, ge=0, description="the stall rule applies only from this time on: a furrow that "
        "starts at rest (a regulator seeded at noise level, which takes a while to form a "
        "ring) is not stalled before it has begun")
    thickness_curvature_above: float | None = Field(
        None, gt=0, description=f"stop (status '{RunStatus.LEFT_THIN_SHELL_REGIME}') when max "
        "T·κ exceeds "
        "this; None: where the passive laws stop being dissipative, T·κ = 3/2 (rayleighian, "
        "paper coupling, or any coupling with numerics.cross_curvature_limit) or 3/4 "
        "(virtual_power with the symmetric coupling), docs/model.md §7.1")

    def reason(self, row: StepRow, dissipative_limit: float) -> StopReason | None:
        """Why the run stops at ``row`` (None: it goes on)."""
        reason = None
        if self.furrow_radius_below is not None and row.furrow_radius < self.furrow_radius_below:
            reason = StopReason.FURROW_CLOSED
        elif (self.furrow_stall_rate is not None and row.time >= self.furrow_stall_after
              and abs(row.furrow_rate) < self.furrow_stall_rate):
            reason = StopReason.FURROW_STALLED
        limit = self.thickness_curvature_above or dissipative_limit
        if row.thickness_curvature_max > limit:
            reason = StopReason.THIN_SHELL_LIMIT
        return reason
