"""The channel sheet of a test run (named by its test number, ``T4.1``): every sample of every
channel, as the CSV result file holds them.

Layout (rows)::

    1  title: test number and name, vehicle, when it ran
    2  Channel no  | 1 | 2 | ...        the channel table's numbers (kcengine/channels.csv)
    3  time        | FL wheel centre x  the channel names, as in the CSV result file
    4  s           | mm | ...           units (file units: mm, deg, N, N.m)
    5  Set-up offset | 12.5 | ...       the set-up offset in the channel unit (blank: none)
    6... samples, one row each; column A the time

Values are the result's channels in their file units (:class:`~kcengine.results.result.KCResult`
holds them so; the CSV writer writes the same numbers). A test swept by a hub load (hub Fx, ...)
gets that load as an extra column after the channels, marked ``input`` in the channel row: the hub
clamp's force is an input of the rig, not a channel, and its charts plot against it.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass

import numpy as np

from ..analysis.plot_set import hub_inputs
from ..results.result import KCResult
from ..spec.kctest import KCTest
from .plan import Cells, Numbers, PageSetup, SheetSpec

__all__ = ["CHANNEL_MARK", "FIRST_DATA_ROW", "HEADER", "TIME_FORMAT", "VALUE_FORMAT", "ChannelColumns",
           "channel_columns", "channel_sheet", "sheet_name"]

TITLE_ROW = 1
NUMBER_ROW, NAME_ROW, UNIT_ROW, OFFSET_ROW = 2, 3, 4, 5
FIRST_DATA_ROW = 6
CHANNEL_MARK = "kcrig channel sheet"
"""The mark (:attr:`~kcengine.writeback.plan.SheetSpec.mark`) a channel sheet is written with."""
HEADER = ("Channel no", "time", "s", "Set-up offset")
"""Column A of rows 2-5 of every channel sheet (what tells a channel sheet written before marks)."""
TIME_FORMAT, VALUE_FORMAT = "0.000", "0.0000"
"""How the time and the channels' values show (the cells hold every digit)."""


def sheet_name(test_no: str) -> str:
    """The channel sheet's name for a test number (``4.1`` -> ``T4.1``)."""
    return f"T{test_no}"


@dataclass(frozen=True)
class ChannelColumns:
    """Where each quantity is on a channel sheet: name -> 1-based column (``time`` is 1), plus the
    first and last data rows."""

    sheet: str
    column: dict[str, int]
    first_row: int
    last_row: int


def _offset(value: float | None) -> float | None:
    """A set-up offset as a cell: blank when there is none or it is NaN (the axes never locked)."""
    return None if value is None or not np.isfinite(value) else float(value)


def channel_columns(result: KCResult, test: KCTest) -> ChannelColumns:
    """The columns of the channel sheet :func:`channel_sheet` writes for ``result``."""
    column = {"time": 1}
    for j, ch in enumerate(result.channels):
        column[ch.name] = j + 2
    for k, (name, _, _) in enumerate(hub_inputs(result, test)):
        column[name] = len(result.channels) + 2 + k
    return ChannelColumns(sheet_name(test.test_no), column, FIRST_DATA_ROW, FIRST_DATA_ROW + len(result.time) - 1)


def channel_sheet(result: KCResult, test: KCTest, ran_at: _dt.datetime) -> SheetSpec:
    """The channel sheet of ``result`` (the run of ``test``)."""
    inputs = hub_inputs(result, test)
    name = sheet_name(test.test_no)
    numbers: list[object] = [HEADER[0], *(ch.number for ch in result.channels), *("input" for _ in inputs)]
    names: list[object] = [HEADER[1], *(ch.name for ch in result.channels), *(n for n, _, _ in inputs)]
    units: list[object] = [HEADER[2], *(ch.unit for ch in result.channels), *(u for _, u, _ in inputs)]
    offsets: list[object] = [HEADER[3], *(_offset(result.setup_offsets.get(ch.name)) for ch in result.channels)]
    vehicle = result.vehicle_name or "(unnamed vehicle)"
    title = f"Test {test.test_no}: {test.name}  |  vehicle: {vehicle}  |  ran {ran_at:%Y-%m-%d %H:%M}"
    data = np.column_stack([result.data, *(v for _, _, v in inputs)]) if inputs else result.data
    # Shown to 4 decimals (the time to 3); the cells hold every digit, as the CSV file does. The format
    # on every cell costs ~20 % more sheet XML and a few % of the commit's CPU (benchmarks/
    # bench_workbook.py), but General would show the solver's round-off (-2.2204460492503E-13 where
    # 0.0000 is meant) and a different number of digits in every cell.
    widths = {j + 1: max(11.0, min(30.0, len(str(text)) + 2.0)) for j, text in enumerate(names)}
    return SheetSpec(
        name=name,
        blocks=(
            Cells(TITLE_ROW, 1, [[title]], styles=["title"]),
            Cells(NUMBER_ROW, 1, [numbers, names, units], styles=["header", "header", "unit"]),
            Cells(OFFSET_ROW, 1, [offsets], styles=["note"], number_format="0.000"),
            Numbers(FIRST_DATA_ROW, 1, np.asarray(result.time, dtype=float)[:, None], number_format=TIME_FORMAT),
            Numbers(FIRST_DATA_ROW, 2, data, number_format=VALUE_FORMAT),
        ),
        freeze=(FIRST_DATA_ROW, 2),
        column_widths={**widths, 1: 13.0},
        # One page wide like every written sheet (issue 10); the header rows and the time repeat on each page.
        page=PageSetup(
            landscape=True, fit_width=1, fit_height=0, title_rows=(NUMBER_ROW, OFFSET_ROW),
            title_cols=(1, 1), header_text=f"Test {test.test_no} {test.name}",
        ),
        tab_color="4472C4",
        mark=CHANNEL_MARK,
    )
