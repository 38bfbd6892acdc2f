"""The workbook's side of a correlation: a test run with a measurement (its row's Measurement cell)
gets a compare sheet, ``T4.1 compare``, and the book a **Compare** sheet listing every compared
metric of every test.

``T4.1 compare``::

    Test 4.1: Bounce ...: measured (bounce.mat) against simulated
    <how the two were aligned: excitation, shift, rates, cycles compared>
    Metric | Location | Unit | Measured | Simulated | Delta | Delta % | Band | Flag      (one row per metric)
    Channel | Unit | RMS error | Max error | Gradient measured | ... | Hysteresis simulated
    native charts: the test's standard plots, the simulated series from its channel sheet T4.1,
    the measured ones from this sheet's data block (columns from AA on: the measured quantities
    the plots use, over the compared cycles, their time moved onto the simulation's clock)

Compare: a title, then one row per metric of every compared test (earlier tests' rows kept, a test
compared again replaces its rows; read back from the sheet), the out-of-band ones flagged ``OUT`` and
styled ``failed``; each test number links to its compare sheet.
"""

from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.plot_set import quantity, standard_plots
from ..correlation.compare import Comparison
from ..spec.kctest import KCTest
from .channel_sheet import ChannelColumns, sheet_name
from .plan import Cells, CellValue, Chart, Link, Numbers, PageSetup, Series, SheetSpec
from .summary import finite_number

__all__ = ["COMPARE_HEADER", "COMPARE_MARK", "COMPARE_SHEET", "COMPARE_TITLE", "CompareRow", "compare_rows",
           "compare_sheet", "compare_sheet_name", "read_compare", "test_compare_sheet"]

COMPARE_SHEET = "Compare"
COMPARE_TITLE = "K&C correlation: measured against simulated"
"""Cell A1 of the Compare sheet: how the flow knows the sheet as its own."""
COMPARE_MARK = "kcrig compare sheet"
COMPARE_HEADER = ("Test", "Metric", "Location", "Unit", "Measured", "Simulated", "Delta", "Delta %", "Band", "Flag",
                  "Measurement", "Compared at")
_METRIC_HEADER = ("Metric", "Location", "Unit", "Measured", "Simulated", "Delta", "Delta %", "Band", "Flag")
_CHANNEL_HEADER = ("Channel", "Unit", "RMS error", "Max error", "Gradient measured", "Gradient simulated",
                   "Gradient unit", "Hysteresis measured", "Hysteresis simulated")
_FIRST_ROW = 3
_DATA_COL = 27
"""Column AA: the measured data block of a compare sheet, right of its tables and charts."""
_CHART_W_CM, _CHART_H_CM, _ROWS_PER_CHART, _COLS_PER_CHART = 16.0, 9.0, 21, 10


def compare_sheet_name(test_no: str) -> str:
    """The compare sheet's name for a test number (``4.1`` -> ``T4.1 compare``)."""
    return f"{sheet_name(test_no)} compare"


@dataclass(frozen=True)
class CompareRow:
    """One row of the Compare sheet: a metric of a compared test at one location."""

    test: str
    metric: str
    location: str
    unit: str
    measured: float | None
    simulated: float | None
    delta: float | None
    delta_pct: float | None
    band: str
    flag: str
    measurement: str
    compared_at: _dt.datetime | str | None


def compare_rows(comparison: Comparison, measurement: str, at: _dt.datetime) -> list[CompareRow]:
    """The Compare sheet's rows of one comparison; ``measurement``: the file as the row names it."""
    return [CompareRow(m.test, m.metric, m.location, m.unit, finite_number(m.measured), finite_number(m.simulated), finite_number(m.delta),
                       finite_number(m.delta_pct), m.band.describe(m.unit) if m.band is not None else "", m.flag,
                       measurement, at)
            for m in comparison.metrics]


def read_compare(rows: Sequence[Sequence[CellValue]] | None) -> list[CompareRow]:
    """The metric rows of a Compare sheet this module wrote (its values, row by row from A1)."""
    out: list[CompareRow] = []
    if not rows or not rows[0] or rows[0][0] != COMPARE_TITLE:
        return out
    for row in rows[_FIRST_ROW:]:
        cells = list(row) + [None] * (len(COMPARE_HEADER) - len(row))
        if cells[0] is None or cells[1] is None:
            continue
        out.append(CompareRow(str(cells[0]), str(cells[1]), str(cells[2] or ""), str(cells[3] or ""), finite_number(cells[4]),
                              finite_number(cells[5]), finite_number(cells[6]), finite_number(cells[7]), str(cells[8] or ""),
                              str(cells[9] or ""), str(cells[10] or ""), cells[11]))  # type: ignore[arg-type]
    return out


def _test_key(test: str) -> tuple[int, ...]:
    return tuple(int(p) for p in re.findall(r"\d+", test))


def compare_sheet(rows: Sequence[CompareRow]) -> SheetSpec:
    """The Compare sheet of ``rows`` (kept and new), sorted by test number, each test's rows in the
    comparison's order; out-of-band rows styled ``failed``."""
    ordered = sorted(enumerate(rows), key=lambda kr: (_test_key(kr[1].test), kr[0]))
    body = [[r.test, r.metric, r.location, r.unit, r.measured, r.simulated, r.delta, r.delta_pct, r.band, r.flag,
             r.measurement] for _, r in ordered]
    styles = [["failed" if r.flag == "OUT" else ""] * 11 for _, r in ordered]
    blocks: list[Cells] = [
        Cells(1, 1, [[COMPARE_TITLE]], styles=["title"]),
        Cells(2, 1, [["Delta = simulated - measured, in the unit shown; Delta % of the measured value. OUT: outside "
                      "the band (the Tolerances sheet, else kcrig's defaults). Click a test number for its overlays."]],
              styles=["note"]),
        Cells(_FIRST_ROW, 1, [list(COMPARE_HEADER)], styles=["header"]),
    ]
    if body:
        blocks.append(Cells(_FIRST_ROW + 1, 1, body, styles=styles, number_format="0.0000"))
        blocks.append(Cells(_FIRST_ROW + 1, 12, [[r.compared_at] for _, r in ordered], number_format="yyyy-mm-dd hh:mm"))
    links = [Link(_FIRST_ROW + 1 + k, 1, f"'{compare_sheet_name(r.test)}'!A1", "overlays")
             for k, (_, r) in enumerate(ordered)]
    return SheetSpec(
        name=COMPARE_SHEET,
        blocks=tuple(blocks),
        freeze=(_FIRST_ROW + 1, 3),
        column_widths={1: 8, 2: 40, 3: 9, 4: 9, 5: 12, 6: 12, 7: 12, 8: 9, 9: 22, 10: 7, 11: 36, 12: 17},
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, title_rows=(_FIRST_ROW, _FIRST_ROW),
                       header_text=COMPARE_TITLE),
        links=tuple(links),
        tab_color="7030A0",
        mark=COMPARE_MARK,
    )


def _measured_block(comparison: Comparison, test: KCTest) -> tuple[list[str], list[str], np.ndarray]:
    """(names, units, samples) of the measured data block: time (on the simulation's clock) and every
    quantity the standard plots use, over the compared cycles."""
    alignment = comparison.alignment
    measured = alignment.measured
    lo, hi = alignment.window
    tol = 1e-9 * max(1.0, abs(hi))
    clock = measured.time - alignment.shift
    keep = (clock >= lo - tol) & (clock <= hi + tol)
    names, units, columns = ["time"], ["s"], [clock[keep]]
    unit_of = {ch.name: ch.unit for ch in measured.channels}
    for plot in standard_plots(test):
        for line in plot.lines:
            for name in (line.x, line.y):
                if name in names:
                    continue
                values = quantity(measured, test, name)
                if values is None:
                    continue
                names.append(name)
                units.append(unit_of.get(name, ""))
                columns.append(np.asarray(values, dtype=float)[keep])
    return names, units, np.column_stack(columns)


def _place(k: int, first_row: int) -> tuple[int, int]:
    return first_row + (k // 2) * _ROWS_PER_CHART, 1 + (k % 2) * _COLS_PER_CHART


def _overlay_charts(test: KCTest, simulated: ChannelColumns, measured: ChannelColumns, first_row: int) -> tuple[Chart, ...]:
    charts = []
    for plot in standard_plots(test):
        series = []
        for line in plot.lines:
            for cols, suffix in ((simulated, "sim"), (measured, "meas")):
                if line.x in cols.column and line.y in cols.column:
                    series.append(Series(f"{line.label} {suffix}", cols.sheet, cols.column[line.x],
                                         cols.column[line.y], cols.first_row, cols.last_row))
        if series:
            row, col = _place(len(charts), first_row)
            charts.append(Chart(plot.title, plot.x_title, plot.y_title, tuple(series), row, col, _CHART_W_CM,
                                _CHART_H_CM))
    return tuple(charts)


def test_compare_sheet(comparison: Comparison, test: KCTest, simulated: ChannelColumns, measurement: str) -> SheetSpec:
    """The compare sheet of one test: metrics and channels tables, overlay charts, measured data.
    ``simulated``: where the test's channel sheet holds each quantity (:func:`channel_columns`)."""
    alignment = comparison.alignment
    title = f"Test {test.test_no}: {test.name}: measured ({measurement}) against simulated"
    metric_rows = [[m.metric, m.location, m.unit, finite_number(m.measured), finite_number(m.simulated), finite_number(m.delta),
                    finite_number(m.delta_pct), m.band.describe(m.unit) if m.band is not None else "", m.flag]
                   for m in comparison.metrics]
    metric_styles = [["failed" if m.flag == "OUT" else ""] * len(_METRIC_HEADER) for m in comparison.metrics]
    channel_rows = [[c.channel, c.unit, finite_number(c.rms_error), finite_number(c.max_error), finite_number(c.gradient_measured),
                     finite_number(c.gradient_simulated), c.gradient_unit, finite_number(c.hysteresis_measured),
                     finite_number(c.hysteresis_simulated)] for c in comparison.channels]
    r = 4
    blocks: list[Cells | Numbers] = [
        Cells(1, 1, [[title]], styles=["title"]),
        Cells(2, 1, [[" ".join(alignment.describe().split())]], styles=["note"]),
        Cells(r, 1, [list(_METRIC_HEADER)], styles=["header"]),
    ]
    if metric_rows:
        blocks.append(Cells(r + 1, 1, metric_rows, styles=metric_styles, number_format="0.0000"))
    r += 1 + len(metric_rows) + 1
    blocks.append(Cells(r, 1, [list(_CHANNEL_HEADER)], styles=["header"]))
    if channel_rows:
        blocks.append(Cells(r + 1, 1, channel_rows, number_format="0.0000"))
    r += 1 + len(channel_rows) + 2
    names, units, data = _measured_block(comparison, test)
    name = compare_sheet_name(test.test_no)
    blocks.append(Cells(1, _DATA_COL, [["Measured, over the compared cycles (time on the simulation's clock)"]],
                        styles=["note"]))
    blocks.append(Cells(2, _DATA_COL, [names, units], styles=["header", "unit"]))
    blocks.append(Numbers(4, _DATA_COL, data, number_format="0.0000"))
    measured_cols = ChannelColumns(name, {n: _DATA_COL + j for j, n in enumerate(names)}, 4, 4 + len(data) - 1)
    charts = _overlay_charts(test, simulated, measured_cols, r)
    return SheetSpec(
        name=name,
        blocks=tuple(blocks),
        freeze=(5, 2),
        column_widths={1: 40, 2: 9, 3: 9, 4: 12, 5: 12, 6: 12, 7: 12, 8: 22, 9: 7},
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, header_text=f"Test {test.test_no} {test.name}"),
        charts=charts,
        tab_color="7030A0",
        mark=COMPARE_MARK,
    )

