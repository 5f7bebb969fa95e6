"""A sweep's table, ``sweep.csv``: one row per run, the swept values first."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from activeshell.io.atomic import atomic_write_text

TABLE_COLUMNS = ["run", "final_furrow_radius", "divided", "outcome", "division_time",
                 "final_time", "stop_reason", "steps", "wall_time", "run_dir", "error"]


def write_table(path: Path, rows: list[dict], keys: list[str]) -> None:
    """``sweep.csv``: one row per run, sorted by the swept values (CSV quoting by the csv
    module: a field with a comma, a quote or a line break is quoted, its quotes doubled)."""
    columns = [*keys, *TABLE_COLUMNS]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in sorted(rows, key=lambda r: tuple(r.get(k, 0.0) for k in keys)):
        writer.writerow([_cell(r.get(c, "")) for c in columns])
    atomic_write_text(path, buf.getvalue())


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def read_table(path: str | Path) -> list[dict]:
    """The rows of a ``sweep.csv`` as dicts of strings."""
    with Path(path).open(newline="") as f:
        return list(csv.DictReader(f))
