"""How times are written out: rounded to 12 significant digits.

The run keeps each time as the exact sum of its steps, whose float carries rounding noise in
its last digits (fifteen steps of 0.02 sum to 0.30000000000000004). Every file and message
that shows a simulated time (the time series' ``time`` and ``dt``, the fields' index, a
sweep's table) rounds it to 12 significant digits, well above that noise and below any
step a run takes.
"""

from __future__ import annotations

#: significant digits a time is written with
TIME_DIGITS = 12


def round_time(t: float) -> float:
    """``t`` rounded to :data:`TIME_DIGITS` significant digits (0.30000000000000004 -> 0.3)."""
    return float(f"{float(t):.{TIME_DIGITS}g}")
