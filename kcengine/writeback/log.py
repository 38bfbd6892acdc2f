"""The Log sheet: one timestamped line per event of each run (start, settings' defaults, each test's
outcome, the file written), appended below the lines of earlier runs."""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from dataclasses import dataclass

from .plan import Cells, CellValue, PageSetup, SheetSpec

__all__ = ["LOG_HEADER", "LOG_SHEET", "LogLine", "log_sheet", "read_log"]

LOG_SHEET = "Log"
LOG_HEADER = ("Time", "Level", "Message")
"""Row 1 of the Log sheet: how the flow knows a Log sheet as its own."""


@dataclass(frozen=True)
class LogLine:
    """One line of the Log sheet."""

    time: _dt.datetime | str | None
    level: str
    message: str


def read_log(rows: Sequence[Sequence[CellValue]] | None) -> list[LogLine]:
    """The lines of an existing Log sheet (its values from A1; the header row skipped)."""
    out = []
    for i, row in enumerate(rows or ()):
        if i == 0 or not row or all(v is None for v in row):
            continue
        cells = list(row) + [None] * 3
        out.append(LogLine(cells[0], str(cells[1] or ""), str(cells[2] or "")))  # type: ignore[arg-type]
    return out


def log_sheet(lines: Sequence[LogLine]) -> SheetSpec:
    """The Log sheet holding ``lines`` (the earlier ones first)."""
    body: list[list[CellValue]] = [[x.time, x.level, x.message] for x in lines]
    styles = ["header", *("failed" if x.level == "error" else "" for x in lines)]
    return SheetSpec(
        name=LOG_SHEET,
        blocks=(Cells(1, 1, [list(LOG_HEADER), *body], styles=styles, number_format=""),),
        freeze=(2, 1),
        column_widths={1: 19, 2: 8, 3: 120},
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, title_rows=(1, 1), header_text="kcrig log"),
    )
