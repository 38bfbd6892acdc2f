"""A worksheet's saved values read from its part: numbers, shared and inline strings, booleans,
dates (numbers in a date format), errors and the saved results of formulas."""

from __future__ import annotations

import datetime as _dt
import io
import re

from lxml import etree

from ...spec.workbook import _text_of, date_style_indices  # one reader of string items and date formats
from ..plan import CellValue
from .package import MAIN_NS, Package
from .workbook_xml import column_number

_M = f"{{{MAIN_NS}}}"
_REF = re.compile(r"([A-Z]+)([0-9]+)$")
_EPOCHS = {False: _dt.datetime(1899, 12, 30), True: _dt.datetime(1904, 1, 1)}


def shared_strings(package: Package, part: str | None) -> list[str]:
    """The book's shared strings, by index."""
    if part is None or part not in package:
        return []
    return [_text_of(si) for si in package.xml(part).iterfind(_M + "si")]


def date_styles(package: Package, part: str | None) -> frozenset[int]:
    """The cell formats (``s`` indices) whose number format shows a date or a time."""
    if part is None or part not in package:
        return frozenset()
    return frozenset(date_style_indices(package.read(part)))


def _number(text: str) -> float | int:
    # as openpyxl reads numbers: an integer unless written with a point or an exponent
    return float(text) if ("." in text or "e" in text or "E" in text) else int(text)


def read_values(package: Package, part: str, strings: list[str], dates: frozenset[int], date1904: bool,
                sheet: str = "", rows: int | None = None) -> list[list[CellValue]]:
    """The sheet's cells from A1 to its last used row and column, row by row, as saved values; with
    ``rows``, only the rows up to that one (the reading stops there)."""
    cells: dict[int, dict[int, CellValue]] = {}
    row_no = 0
    epoch = _EPOCHS[date1904]
    source = io.BytesIO(package.read(part)) if rows is None else package.open(part)
    for _, row in etree.iterparse(source, events=("end",), tag=_M + "row", huge_tree=True):
        row_no = int(row.get("r", row_no + 1))
        if rows is not None and row_no > rows:
            break
        values: dict[int, CellValue] = {}
        col = 0
        for c in row.iterfind(_M + "c"):
            ref = c.get("r")
            if ref is None:
                col += 1
            else:
                found = _REF.match(ref)
                if found is None:
                    raise ValueError(f"sheet {sheet!r}: cell reference {ref!r} in row {row_no} is not a cell")
                col = column_number(found.group(1))
            kind = c.get("t", "n")
            value: CellValue
            if kind == "inlineStr":
                inline = c.find(_M + "is")
                value = None if inline is None else _text_of(inline)
            else:
                text = c.findtext(_M + "v")
                if text is None or text == "":
                    value = None
                elif kind == "n":
                    value = _number(text)
                    if int(c.get("s", "0")) in dates:
                        value = epoch + _dt.timedelta(days=float(value))
                elif kind == "s":
                    value = strings[int(text)]
                elif kind == "b":
                    value = text.strip() in ("1", "true")
                elif kind == "d":
                    value = _dt.datetime.fromisoformat(text)
                else:  # "str" (a formula's text result), "e" (an error such as #N/A)
                    value = text
            if value is not None:
                values[col] = value
        if values:
            cells[row_no] = values
        row.clear()
    source.close()
    if not cells:
        return []
    width = max(max(v) for v in cells.values())
    return [[cells.get(i, {}).get(j) for j in range(1, width + 1)] for i in range(1, max(cells) + 1)]
