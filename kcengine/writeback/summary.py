"""The Summary sheet (the K&C metrics of every test run in the book) and the Metrics sheet (their
definitions, from the registry :data:`kcengine.analysis.metrics.METRICS`, the one source of truth
that docs/metrics.md describes).

Summary layout: a title row, then one part per axle, each printed on a page of its own (a page
break after the front part)::

    Front axle
    Metric | Unit | FL | FR | Axle | Total | Test | Vehicle | Ran at
    bump steer | deg/m | -3.1 | -3.1 |  |  | 4.1 | compact car | 2026-...
    ...
    Rear axle
    Metric | Unit | RL | RR | Axle | Total | Test | ...

A metric goes to the part of each axle it has a value for; its vehicle total (roll stiffness of
both axles, pitch stiffness) is in the front part only, so that each value is on the sheet once. Each metric name links to its definition row on the Metrics sheet.
Rows of tests run before and not run again stay (read back from the sheet); a test run again
replaces its rows.
"""

from __future__ import annotations

import datetime as _dt
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ..analysis.metrics import METRICS
from .plan import Cells, CellValue, Link, PageSetup, SheetSpec

__all__ = ["METRICS_HEADER", "METRICS_SHEET", "SUMMARY_SHEET", "SUMMARY_TITLE", "SummaryRow", "finite_number", "metrics_sheet", "read_summary", "rows_of", "summary_sheet"]

SUMMARY_SHEET = "Summary"
METRICS_SHEET = "Metrics"
_PARTS = {"F": ("Front axle", "FL", "FR"), "R": ("Rear axle", "RL", "RR")}
_HEADER = ("Metric", "Unit", "{left}", "{right}", "Axle", "Total", "Test", "Vehicle", "Ran at")
_FIRST_ROW = 3
"""The first part's title row (row 1: the sheet's title, row 2: a note)."""
SUMMARY_TITLE = "K&C summary"
"""Cell A1 of the Summary sheet: how the flow knows a Summary sheet as its own."""
METRICS_HEADER = ("Metric", "Unit", "Location", "Definition", "Sign convention")


@dataclass(frozen=True)
class SummaryRow:
    """One line of the Summary sheet: a metric of a test on one axle."""

    axle: str
    metric: str
    unit: str
    left: float | None
    right: float | None
    axle_value: float | None
    total: float | None
    test: str
    vehicle: str
    ran_at: _dt.datetime | str | None


def finite_number(value: object) -> float | None:
    """A cell's value as a finite number, None for anything else (blank, text, NaN, inf)."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def rows_of(test: str, metrics: Iterable[Mapping[str, object]], vehicle: str, ran_at: _dt.datetime) -> list[SummaryRow]:
    """The Summary rows of one test from its metrics table's records (``suite_metrics``: metric,
    location, value, unit), per axle in registry order."""
    values: dict[str, dict[str, float | None]] = {}
    units: dict[str, str] = {}
    for record in metrics:
        name = str(record["metric"])
        values.setdefault(name, {})[str(record["location"])] = finite_number(record["value"])
        units[name] = str(record["unit"])
    out = []
    for axle, (_, left, right) in _PARTS.items():
        for name, by_location in values.items():
            has_axle = any(k in by_location for k in (left, right, axle))
            total_only = axle == "F" and not any(k in by_location for k in ("FL", "FR", "RL", "RR", "F", "R"))
            if not (has_axle or total_only):
                continue
            out.append(SummaryRow(axle, name, units[name], by_location.get(left), by_location.get(right),
                                  by_location.get(axle), by_location.get("total") if axle == "F" else None,
                                  test, vehicle, ran_at))
    return out


def read_summary(rows: Sequence[Sequence[CellValue]] | None) -> list[SummaryRow]:
    """The metric rows of a Summary sheet this module wrote (its values, row by row from A1)."""
    out: list[SummaryRow] = []
    axle = None
    titles = {title: key for key, (title, _, _) in _PARTS.items()}
    for row in rows or ():
        cells = list(row) + [None] * (len(_HEADER) - len(row))
        first = cells[0]
        if isinstance(first, str) and first in titles:
            axle = titles[first]
            continue
        if axle is None or first is None or first == "Metric" or cells[6] is None:
            continue
        out.append(SummaryRow(axle, str(first), str(cells[1] or ""), finite_number(cells[2]), finite_number(cells[3]), finite_number(cells[4]),
                              finite_number(cells[5]), str(cells[6]), str(cells[7] or ""), cells[8]))  # type: ignore[arg-type]
    return out


def _test_key(test: str) -> tuple[int, ...]:
    return tuple(int(p) for p in re.findall(r"\d+", test))


def _metric_rows() -> dict[str, int]:
    """Metric name -> its row on the Metrics sheet."""
    return {name: k + 2 for k, name in enumerate(METRICS)}


def summary_sheet(rows: Sequence[SummaryRow]) -> SheetSpec:
    """The Summary sheet of ``rows`` (kept and new), each part sorted by test number, then registry order."""
    order = {name: k for k, name in enumerate(METRICS)}
    where = _metric_rows()
    blocks: list[Cells] = [
        Cells(1, 1, [[SUMMARY_TITLE]], styles=["title"]),
        Cells(2, 1, [["Metric definitions and sign conventions: click a metric name (sheet Metrics); "
                      "values in the units shown, blank where the metric has no value there."]], styles=["note"]),
    ]
    links: list[Link] = []
    breaks: list[int] = []
    r = _FIRST_ROW
    for axle, (title, left, right) in _PARTS.items():
        part = sorted((x for x in rows if x.axle == axle),
                      key=lambda x: (_test_key(x.test), order.get(x.metric, len(order)), x.metric))
        if axle != "F":
            breaks.append(r - 1)
        header = [h.format(left=left, right=right) for h in _HEADER]
        blocks.append(Cells(r, 1, [[title], header], styles=["title", "header"]))
        body = [[x.metric, x.unit, x.left, x.right, x.axle_value, x.total, x.test, x.vehicle] for x in part]
        if body:  # values to 4 decimals; the time its own block, so that it keeps a date format
            blocks.append(Cells(r + 2, 1, body, number_format="0.0000"))
            blocks.append(Cells(r + 2, 9, [[x.ran_at] for x in part], number_format="yyyy-mm-dd hh:mm"))
        for k, x in enumerate(part):
            if x.metric in where:
                links.append(Link(r + 2 + k, 1, f"'{METRICS_SHEET}'!A{where[x.metric]}", "definition"))
        r += 2 + len(part) + 1
    return SheetSpec(
        name=SUMMARY_SHEET,
        blocks=tuple(blocks),
        freeze=(_FIRST_ROW, 3),
        column_widths={1: 44, 2: 10, 3: 12, 4: 12, 5: 12, 6: 12, 7: 8, 8: 26, 9: 17},
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, title_rows=(1, 2), header_text=SUMMARY_TITLE),
        links=tuple(links),
        row_breaks=tuple(breaks),
        tab_color="C00000",
    )


def metrics_sheet() -> SheetSpec:
    """The Metrics sheet: every metric of the registry with its unit, location, definition and sign."""
    body = [[m.name, m.unit, m.location, m.description, m.sign] for m in METRICS.values()]
    return SheetSpec(
        name=METRICS_SHEET,
        blocks=(Cells(1, 1, [list(METRICS_HEADER), *body],
                      styles=["header", *[""] * len(body)]),),
        freeze=(2, 2),
        column_widths={1: 44, 2: 10, 3: 9, 4: 110, 5: 60},
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, title_rows=(1, 1), header_text="K&C metric definitions"),
    )
