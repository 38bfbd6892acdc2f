"""One cell's value as worksheet XML: its type attribute and text (numbers, inline strings, booleans, dates).

Text goes in as an inline string, so that the book's shared-strings part (which the user's sheets
index into) is never rewritten. Numbers are written as ``repr(float)``: the shortest text that
reads back to the same double.
"""

from __future__ import annotations

import datetime as _dt
import math
import numbers
import re
from xml.sax.saxutils import escape

import numpy as np

from ..plan import CellValue

MAX_TEXT = 32767
"""The most characters a cell holds in Excel."""
_EPOCH_1900 = _dt.datetime(1899, 12, 30)
_EPOCH_1904 = _dt.datetime(1904, 1, 1)
_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def excel_serial(value: _dt.datetime | _dt.date, date1904: bool = False) -> float:
    """A time stamp as Excel's day number (days since the book's epoch, time of day as the fraction)."""
    if not isinstance(value, _dt.datetime):
        value = _dt.datetime(value.year, value.month, value.day)
    if value.tzinfo is not None:
        value = value.replace(tzinfo=None)
    delta = value - (_EPOCH_1904 if date1904 else _EPOCH_1900)
    return delta.days + delta.seconds / 86400 + delta.microseconds / 86400e6


def number_text(x: float | int) -> str:
    """A finite number as cell text that reads back to the same value (ints as ints)."""
    if isinstance(x, numbers.Integral):
        return str(int(x))
    return repr(float(x))


def xml_text(text: str) -> str:
    """Text escaped for an element's content; characters XML cannot hold written as Excel does (_xHHHH_)."""
    text = _ILLEGAL.sub(lambda m: f"_x{ord(m.group()):04X}_", text)
    return escape(text)


def encode(value: CellValue) -> tuple[str, str] | None:
    """(type attribute, inner XML) of a cell holding ``value``; None for an empty cell (None, NaN, ±inf).

    A time stamp comes back as a number with type "d!" (the caller gives it a date format and
    converts it with :func:`excel_serial`).
    """
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return "b", f"<v>{int(value)}</v>"
    if isinstance(value, numbers.Real):
        if not isinstance(value, numbers.Integral) and not math.isfinite(value):
            return None
        return "", f"<v>{number_text(value)}</v>"
    if isinstance(value, (_dt.datetime, _dt.date)):
        return "d!", ""
    if isinstance(value, str):
        if len(value) > MAX_TEXT:
            raise ValueError(f"a text of at most {MAX_TEXT} characters (Excel's limit), got {len(value)}")
        space = ' xml:space="preserve"' if value != value.strip() or "\n" in value else ""
        return "inlineStr", f"<is><t{space}>{xml_text(value)}</t></is>"
    raise TypeError(f"a cell value must be text, a number, True/False, a datetime or None, got {type(value).__name__}")
