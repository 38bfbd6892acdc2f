"""Tolerance bands of the K&C metrics when a measurement is compared with its simulation.

A band has an absolute part (in the metric's unit) and/or a relative part (a fraction of the measured
value); a metric is within it when ``|simulated - measured| <= max(abs, rel * |measured|)``, the wider of
the two (the absolute part is a floor for values near zero). The defaults, one row per metric with the
reason, are ``kcengine/data/tolerances.csv``; a CSV file or the sheet ``Tolerances`` of a workbook with the
columns ``metric``, ``location``, ``abs``, ``rel`` overrides them row by row (:func:`read_bands`).

``metric`` is a name of :data:`kcengine.analysis.metrics.METRICS`, or the base name of a compliance metric
without its load case (``lateral force toe`` covers ``lateral force toe (in phase)`` and the other three),
or ``*`` for every metric no row names. ``location`` is a corner (FL, FR, RL, RR), an axle (F, R),
``total``, or blank for every location. ``rel`` is a fraction (0.1) or a text with a percent sign (``10 %``;
an Excel cell formatted as a percentage holds the fraction). The most specific row wins: the metric's
own name before its base name before ``*``, and at each a row for the location before a blank one.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..analysis.metrics import LOAD_CASES, METRICS
from ..spec.layout import TestSpecError

__all__ = ["ANY_METRIC", "SHEET", "Band", "Bands", "ToleranceError", "bands_from_sheet", "default_bands", "read_bands"]

SHEET = "Tolerances"
"""The workbook sheet that holds tolerance bands."""

ANY_METRIC = "*"
"""The metric name of the band for metrics no other row names."""

COLUMNS = ("metric", "location", "abs", "rel")
LOCATIONS = ("FL", "FR", "RL", "RR", "F", "R", "total")
_CASE_SUFFIXES = tuple(f" ({case})" for case in LOAD_CASES)


class ToleranceError(TestSpecError):
    """A tolerance table that cannot be used: the fields and wording of :class:`TestSpecError` (the sheet
    ``Tolerances`` is one of the test-spec workbook's, or a CSV file named as the sheet), so that a bad
    cell is named the same way wherever it is: ``workbook``, ``sheet``, ``row``, ``column`` (its heading),
    ``cell`` (e.g. ``D5``), ``expected`` and ``got``."""


@dataclass(frozen=True)
class Band:
    """The band of one metric at one location (``""``: every location); ``abs`` in the metric's unit,
    ``rel`` a fraction of the measured value; None where not given. ``source``: where it was read."""

    metric: str
    location: str
    abs: float | None
    rel: float | None
    source: str = ""

    def allowed(self, measured: float) -> float:
        """The largest |simulated - measured| within the band for this measured value."""
        parts = [self.abs or 0.0]
        if self.rel is not None and math.isfinite(measured):
            parts.append(self.rel * abs(measured))
        return max(parts)

    def describe(self, unit: str = "") -> str:
        """``+-0.5 deg/m or 10 %`` (the wider)."""
        parts = []
        if self.abs is not None:
            parts.append(f"+-{self.abs:g} {unit}".rstrip())
        if self.rel is not None:
            parts.append(f"{100.0 * self.rel:g} %")
        return " or ".join(parts)


def base_name(metric: str) -> str:
    """A compliance metric's name without its load case (``lateral force toe (in phase)`` -> ``lateral force toe``)."""
    for suffix in _CASE_SUFFIXES:
        if metric.endswith(suffix):
            return metric[: -len(suffix)]
    return metric


_BASE_NAMES = frozenset(base_name(m) for m in METRICS)


class Bands(Mapping[tuple[str, str], Band]):
    """Bands by (metric, location); :meth:`band_for` finds the one that applies (module docstring)."""

    def __init__(self, bands: Iterable[Band] = ()) -> None:
        self._bands: dict[tuple[str, str], Band] = {}
        for band in bands:
            self._bands[(band.metric, band.location)] = band

    def __getitem__(self, key: tuple[str, str]) -> Band:
        return self._bands[key]

    def __iter__(self) -> Iterator[tuple[str, str]]:
        return iter(self._bands)

    def __len__(self) -> int:
        return len(self._bands)

    def band_for(self, metric: str, location: str) -> Band | None:
        """The band of ``metric`` at ``location``: the most specific row, None when none applies."""
        for name in (metric, base_name(metric), ANY_METRIC):
            for loc in (location, ""):
                band = self._bands.get((name, loc))
                if band is not None:
                    return band
        return None

    def overridden_by(self, other: Iterable[Band]) -> Bands:
        """These bands with the rows of ``other`` in place of (or beside) theirs."""
        return Bands([*self._bands.values(), *other])


def _error(source: str, sheet: str | None, row: int | None, column: str | None, expected: str, got: str,
           cell: str | None = None) -> ToleranceError:
    """The error of a cell: of a workbook's sheet, or of a CSV file (named as the sheet)."""
    if sheet is None:
        return ToleranceError(source, row, column, expected, got, cell=cell)
    return ToleranceError(sheet, row, column, expected, got, workbook=source, cell=cell)


def _parse_number(text: Any, what: str, *, percent: bool) -> float | None:
    """A cell's number (None when blank); raises ValueError naming what was expected."""
    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    if isinstance(text, bool):
        raise ValueError(what)
    scale = 1.0
    if isinstance(text, str):
        s = text.strip()
        if percent and s.endswith("%"):
            s, scale = s[:-1].strip(), 0.01
        try:
            value = float(s) * scale
        except ValueError:
            raise ValueError(what) from None
    elif isinstance(text, (int, float)):
        value = float(text)
    else:
        raise ValueError(what)
    if not math.isfinite(value) or value < 0:
        raise ValueError(what)
    if percent and scale == 1.0 and value > 1.0:
        raise ValueError(what + " (a plain number is a fraction: 0.1 or '10 %' for ten percent)")
    return value


def _rows_to_bands(rows: Sequence[tuple[int, Mapping[str, Any]]], source: str, sheet: str | None,
                   headings: Mapping[str, str], cell: Callable[[str, int], str | None]) -> list[Band]:
    """Bands from (row number, values by column key) pairs; errors name the row, the column's heading and
    (in a sheet) the cell, ``cell(key, row)``."""
    bands: list[Band] = []
    seen: dict[tuple[str, str], int] = {}
    for number, values in rows:
        def fail(key: str, expected: str, got: str, row: int = number) -> ToleranceError:
            return _error(source, sheet, row, headings[key], expected, got, cell(key, row))

        if all(v is None or (isinstance(v, str) and not v.strip()) for v in values.values()):
            continue
        metric = str(values.get("metric") or "").strip()
        if metric != ANY_METRIC and metric not in METRICS and metric not in _BASE_NAMES:
            close = difflib.get_close_matches(metric, sorted(_BASE_NAMES | set(METRICS)), n=3)
            raise fail("metric", "a metric name of kcengine.analysis.metrics.METRICS (or its name without the load "
                       "case, or * for every other metric)" + (f"; close: {', '.join(close)}" if close else ""),
                       repr(metric) if metric else "a blank cell")
        location = str(values.get("location") or "").strip()
        if location and location not in LOCATIONS:
            raise fail("location", f"blank (every location) or one of {', '.join(LOCATIONS)}", repr(location))
        parsed = {}
        for key, what, percent in (("abs", "a number >= 0 in the metric's unit, or blank", False),
                                   ("rel", "a fraction >= 0 and <= 1 (0.1 = 10 %), a text like '10 %', or blank",
                                    True)):
            try:
                parsed[key] = _parse_number(values.get(key), what, percent=percent)
            except ValueError as exc:
                raise fail(key, str(exc), repr(values.get(key))) from None
        if parsed["abs"] is None and parsed["rel"] is None:
            raise fail("abs", f"an absolute or a relative band (or both) for {metric}",
                       f"both '{headings['abs']}' and '{headings['rel']}' blank")
        key = (metric, location)
        if key in seen:
            raise fail("metric", f"one row per metric and location ({metric}, {location or 'every location'} "
                       f"is on row {seen[key]} already)", "a second row")
        seen[key] = number
        where = f"{source}" + (f" sheet {sheet}" if sheet else "") + f" row {number}"
        bands.append(Band(metric, location, parsed["abs"], parsed["rel"], where))
    return bands


def _header(cells: Sequence[Any], source: str, sheet: str | None, row: int) -> dict[str, int]:
    """Column key -> index from a header row; a heading may carry a unit (``abs [unit]``)."""
    found: dict[str, int] = {}
    for j, cell in enumerate(cells):
        word = str(cell or "").strip().split(" ")[0].split("[")[0].lower()
        if word in COLUMNS and word not in found:
            found[word] = j
    missing = [c for c in COLUMNS if c not in found]
    if missing:
        got = ", ".join(repr(str(c)) for c in cells if c is not None) or "an empty row"
        raise _error(source, sheet, row, None,
                             f"a header row with the columns {', '.join(COLUMNS)} (missing: {', '.join(missing)})", got)
    return found


def _table(lines: Sequence[Sequence[Any]], source: str, sheet: str | None,
           first_row: int = 1) -> list[Band]:
    """Bands from a table's rows (header first); row numbers count from ``first_row``."""
    if not lines:
        raise _error(source, sheet, None, None, f"a header row with the columns {', '.join(COLUMNS)}",
                             "an empty table")
    index = _header(lines[0], source, sheet, first_row)
    headings = {k: str(lines[0][j]).strip() for k, j in index.items()}
    rows = [(n, {k: (line[j] if j < len(line) else None) for k, j in index.items()})
            for n, line in enumerate(lines[1:], first_row + 1)]

    def cell(key: str, row: int) -> str | None:
        if sheet is None:
            return None
        from openpyxl.utils import get_column_letter

        return f"{get_column_letter(index[key] + 1)}{row}"

    return _rows_to_bands(rows, source, sheet, headings, cell)


def _csv_lines(text: str) -> tuple[list[list[str]], int]:
    """The CSV's rows after its leading comment lines (``#``), and the file row of the first."""
    lines = text.splitlines()
    skip = 0
    while skip < len(lines) and lines[skip].lstrip().startswith("#"):
        skip += 1
    return list(csv.reader(io.StringIO("\n".join(lines[skip:])))), skip + 1


def default_bands() -> Bands:
    """The documented defaults (``kcengine/data/tolerances.csv``)."""
    text = resources.files("kcengine").joinpath("data", "tolerances.csv").read_text(encoding="utf-8")
    lines, first = _csv_lines(text)
    return Bands(_table(lines, "kcengine/data/tolerances.csv", None, first))


def read_bands(path: str | os.PathLike[str], *, defaults: Bands | None = None) -> Bands:
    """Bands from a CSV file or the sheet ``Tolerances`` of a workbook (.xlsx, .xlsm), over ``defaults``
    (default :func:`default_bands`): each row replaces the default of its metric and location.

    Raises :class:`ToleranceError` naming the file, sheet, row and column of a bad cell.
    """
    path = Path(path)
    base = default_bands() if defaults is None else defaults
    suffix = path.suffix.lower()
    if suffix == ".csv":
        lines, first = _csv_lines(path.read_text(encoding="utf-8-sig"))
        return base.overridden_by(_table(lines, str(path), None, first))
    if suffix in (".xlsx", ".xlsm"):
        return base.overridden_by(_sheet_bands(path))
    raise _error(str(path), None, None, None, "a .csv file or a workbook (.xlsx, .xlsm) with a sheet "
                         f"'{SHEET}'", repr(path.suffix) if path.suffix else "no suffix")


def bands_from_sheet(rows: Sequence[Sequence[Any]], book: str, *, defaults: Bands | None = None) -> Bands:
    """Bands from the values of a workbook's ``Tolerances`` sheet (row by row from A1, as a workbook
    adapter reads them), over ``defaults`` (default :func:`default_bands`); ``book`` names the workbook
    in errors."""
    base = default_bands() if defaults is None else defaults
    return base.overridden_by(_table([list(r) for r in rows], book, SHEET))


def _sheet_bands(path: Path) -> list[Band]:
    from openpyxl import load_workbook

    try:
        book = load_workbook(path, read_only=True, data_only=True)
    except (OSError, ValueError, KeyError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise _error(str(path), None, None, None, "a workbook openpyxl can read", str(exc)) from None
    try:
        if SHEET not in book.sheetnames:
            raise _error(str(path), SHEET, None, None, f"a sheet '{SHEET}'",
                                 "the sheets " + ", ".join(repr(s) for s in book.sheetnames))
        lines = [list(r) for r in book[SHEET].iter_rows(values_only=True)]
    finally:
        book.close()
    return _table(lines, str(path), SHEET)
