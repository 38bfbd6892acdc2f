"""The channel map: which channel of a measurement file is which kcrig channel, in what unit and sign.

A map is a table with one row per measured channel (a CSV file, ``workbooks/channel_map_spmm.csv``
for SPMM-style names, or the ``Channel map`` sheet of a workbook), columns in any order::

    measured_name,measured_unit,kcrig_channel,sign,offset,note
    Time,s,time,1,0,the file's time base
    FrontLHwheeltoeindeg,deg,FL toe,1,0,
    FrontLHwheelForceZN,N,FL Fz,1,0,absolute load
    FLHForceRollCentreHeightmm,mm,ignore,,,derived by the rig's software

- ``measured_name``: the channel's name in the file (matched exactly, else ignoring case).
- ``measured_unit``: the unit of the file's values where the file gives none (MATLAB files); a
  file that gives one (a CSV units row, an MDF4 channel's unit) is taken at its word, and the map's
  unit must then be of the same kind (a length for a length: mm in the map, m in the file is read
  as m). Blank: the file's unit, which the file must then give.
- ``kcrig_channel``: a kcrig channel by number or name (``4``, ``FL toe``, ``FrontLHwheeltoeindeg``:
  anything ``kcengine/channels.csv`` knows it by), ``time`` for the time base, or ``ignore`` for a
  channel known and not wanted (it is then neither listed as unmapped nor read).
- ``sign``: 1 (blank) or -1, where the file counts the other way than ISO 8855 / kcrig.
- ``offset``: what the file reads when the kcrig channel reads 0, in the row's measured unit (the
  file's when blank; blank offset: 0).
- ``note``: free text.

``kcrig value = sign * convert(measured value - offset)`` from the measured unit to the kcrig
channel's. Two rows may name the same kcrig channel (spellings of two rigs); a file that holds both
is refused. Header names ignore case, spaces and underscores (``Measured name`` is
``measured_name``); lines whose first cell starts with ``#`` are comments. Every problem raises
:class:`ChannelMapError` naming the file (and sheet), row and column.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..channels import CHANNELS, Channel
from ..errors import ChannelError, KcrigError
from .units import Unit, UnitError, conversion, parse_unit

__all__ = [
    "COLUMNS",
    "MAP_SHEET",
    "SPMM_MAP_NAME",
    "ChannelMap",
    "ChannelMapError",
    "MapEntry",
    "load_channel_map",
    "parse_channel_map",
    "read_channel_map_csv",
    "read_channel_map_sheet",
    "spmm_channel_map",
    "spmm_map_path",
    "workbook_channel_map",
]

COLUMNS = ("measured_name", "measured_unit", "kcrig_channel", "sign", "offset", "note")
"""The map's columns; the first three are required, the others may be left out."""
_REQUIRED = COLUMNS[:3]
MAP_SHEET = "Channel map"
"""The workbook sheet that holds a map (same columns, headers in its first row)."""
SPMM_MAP_NAME = "channel_map_spmm.csv"
TIME = "time"
IGNORE = "ignore"


class ChannelMapError(KcrigError, ValueError):
    """A channel map that cannot be used.

    Fields: ``source`` (the map file or workbook), ``sheet`` (None for a CSV file), ``row``
    (1-based line or sheet row, None for the map as a whole), ``column`` (header name or None),
    ``expected`` and ``got``.
    """

    _fields = ("source", "sheet", "row", "column", "expected", "got")

    def __init__(
        self, source: str, sheet: str | None, row: int | None, column: str | None, expected: str, got: str
    ) -> None:
        self.source = str(source)
        self.sheet = sheet
        self.row = row
        self.column = column
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        where = [f"channel map '{self.source}'"]
        if self.sheet:
            where.append(f"sheet '{self.sheet}'")
        if self.row is not None:
            where.append(f"row {self.row}")
        if self.column:
            where.append(f"column '{self.column}'")
        return f"{', '.join(where)}: expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


@dataclass(frozen=True)
class MapEntry:
    """One row of a channel map.

    ``role`` is ``"channel"`` (``channel`` is the kcrig channel), ``"time"`` or ``"ignore"``
    (``channel`` None). ``measured_unit`` '' means the unit the file gives.
    """

    measured_name: str
    measured_unit: str
    role: str
    channel: Channel | None
    sign: float
    offset: float
    note: str
    row: int

    @property
    def target_unit(self) -> str:
        """The unit kcrig wants: the channel's, ``s`` for time, '' for an ignored channel."""
        if self.channel is not None:
            return self.channel.unit
        return "s" if self.role == TIME else ""

    @property
    def target(self) -> str:
        """The kcrig side in words: ``4 (FL toe)``, ``time`` or ``ignore``."""
        return f"{self.channel.number} ({self.channel.name})" if self.channel is not None else self.role

    def convert(self, values: np.ndarray, unit: Unit) -> np.ndarray:
        """Measured values in ``unit`` as the kcrig channel's values (sign, offset and unit applied).

        The offset is in the row's ``measured_unit`` (in ``unit`` when that is blank)."""
        offset = self.offset
        if self.measured_unit and offset:
            to_file, shift = conversion(self.measured_unit, unit, self.measured_name)
            offset = offset * to_file + shift
        scale, shift = conversion(unit, self.target_unit, self.measured_name)
        # sign * ((v - offset) * scale + shift) as one multiply-add (most rows: none at all)
        gain, bias = self.sign * scale, self.sign * (shift - offset * scale)
        values = np.asarray(values, dtype=np.float64)
        if gain == 1.0 and bias == 0.0:
            return values
        return values * gain + bias


class ChannelMap(Sequence[MapEntry]):
    """The rows of a channel map, looked up by measured name (exactly, else ignoring case)."""

    def __init__(self, entries: Iterable[MapEntry], source: str = "", sheet: str | None = None) -> None:
        self._entries = tuple(entries)
        self.source = str(source)
        self.sheet = sheet
        self._exact = {e.measured_name: e for e in self._entries}
        self._folded = {e.measured_name.casefold(): e for e in self._entries}

    def __getitem__(self, index: Any) -> Any:
        return self._entries[index]

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self) -> Iterator[MapEntry]:
        return iter(self._entries)

    def __repr__(self) -> str:
        where = f"{self.source}" + (f" [{self.sheet}]" if self.sheet else "")
        return f"ChannelMap({where!r}, {len(self)} rows)"

    @property
    def label(self) -> str:
        """The map's source for messages and metadata: the file, with the sheet when from a workbook."""
        return f"{self.source} [{self.sheet}]" if self.sheet else self.source

    def find(self, measured_name: str) -> MapEntry | None:
        """The row for a measured channel name, None when the map does not know it."""
        name = measured_name.strip()
        return self._exact.get(name) or self._folded.get(name.casefold())

    @property
    def channels(self) -> tuple[Channel, ...]:
        """The kcrig channels the map names, in number order, each once."""
        found = {e.channel.number: e.channel for e in self._entries if e.channel is not None}
        return tuple(found[n] for n in sorted(found))

    def entries_for(self, channel: Channel) -> tuple[MapEntry, ...]:
        """The rows that feed a kcrig channel (usually one)."""
        return tuple(e for e in self._entries if e.channel is not None and e.channel.number == channel.number)

    @property
    def time_entries(self) -> tuple[MapEntry, ...]:
        """The rows naming the time base."""
        return tuple(e for e in self._entries if e.role == TIME)


# ---------------------------------------------------------------------------------------------- parsing
def _header_key(text: object) -> str:
    key = str(text if text is not None else "").strip()
    if "[" in key:  # "Offset [measured unit]"
        key = key.split("[", 1)[0]
    return "_".join(key.replace("-", " ").replace("_", " ").casefold().split())


def _cell_text(value: object) -> str:
    """A cell as text: numbers from a sheet as a person would type them (4.0 -> '4')."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value).strip()


def parse_channel_map(
    rows: Iterable[tuple[int, Sequence[object]]], source: str, sheet: str | None = None
) -> ChannelMap:
    """A map from its rows: ``(row number, cells)``, the first the header. Comment rows (first cell
    starting with ``#``) and blank rows are skipped. Raises :class:`ChannelMapError`."""

    def fail(row: int | None, column: str | None, expected: str, got: str) -> ChannelMapError:
        return ChannelMapError(source, sheet, row, column, expected, got)

    header: dict[str, int] | None = None
    header_row = 0
    entries: list[MapEntry] = []
    names: dict[str, MapEntry] = {}
    for rowno, raw_cells in rows:
        cells = [_cell_text(c) for c in raw_cells]
        if not any(cells) or cells[0].startswith("#"):
            continue
        if header is None:
            header, header_row = _read_header(cells, rowno, fail), rowno
            continue

        cell = {key: cells[i] if i < len(cells) else "" for key, i in header.items()}
        name = cell["measured_name"]
        if not name:
            raise fail(rowno, "measured_name", "the measured channel's name", "a blank cell")
        folded = name.casefold()
        if folded in names:
            first = names[folded]
            raise fail(
                rowno,
                "measured_name",
                "each measured channel once",
                f"{name!r} again (row {first.row} has {first.measured_name!r})",
            )
        entry = _entry(name, cell, rowno, fail)
        names[folded] = entry
        entries.append(entry)
    if header is None:
        raise fail(None, None, "a header row (" + ", ".join(COLUMNS) + ") and one row per channel", "no rows")
    if not entries:
        raise fail(header_row, None, "one row per measured channel under the header", "none")
    return ChannelMap(entries, source=source, sheet=sheet)


def _read_header(cells: list[str], rowno: int, fail: Any) -> dict[str, int]:
    header: dict[str, int] = {}
    for index, text in enumerate(cells):
        if not text:
            continue
        key = _header_key(text)
        if key not in COLUMNS:
            raise fail(rowno, text, "a column of the channel map (" + ", ".join(COLUMNS) + ")", repr(text))
        if key in header:
            raise fail(rowno, text, "each column once", f"{text!r} twice")
        header[key] = index
    absent = [key for key in _REQUIRED if key not in header]
    if absent:
        raise fail(rowno, absent[0], "the columns " + ", ".join(_REQUIRED), "no " + ", ".join(absent))
    return header


def _entry(name: str, cell: dict[str, str], rowno: int, fail: Any) -> MapEntry:
    target = cell["kcrig_channel"]
    role = "channel"
    channel: Channel | None = None
    if not target:
        raise fail(rowno, "kcrig_channel", f"a kcrig channel number or name, '{TIME}' or '{IGNORE}'", "a blank cell")
    if target.casefold() in (TIME, IGNORE):
        role = target.casefold()
    else:
        try:
            channel = CHANNELS.lookup(target)
        except ChannelError as exc:
            near = f"; close matches: {', '.join(exc.close_matches)}" if exc.close_matches else ""
            raise fail(
                rowno,
                "kcrig_channel",
                f"a channel of kcengine/channels.csv (number or name), '{TIME}' or '{IGNORE}'",
                f"{target!r}, which the channel table does not have{near}",
            ) from None

    unit = cell["measured_unit"]
    if unit and role != IGNORE:
        want = channel.unit if channel is not None else "s"
        try:
            conversion(parse_unit(unit, name), want, name)
        except UnitError as exc:
            raise fail(rowno, "measured_unit", exc.expected, exc.got) from None

    sign_text = cell.get("sign", "")
    signs = {"": 1.0, "1": 1.0, "+1": 1.0, "+": 1.0, "1.0": 1.0, "-1": -1.0, "-": -1.0, "-1.0": -1.0}
    if sign_text not in signs:
        raise fail(rowno, "sign", "1 or -1 (blank: 1)", repr(sign_text))

    offset_text = cell.get("offset", "")
    try:
        offset = float(offset_text) if offset_text else 0.0
    except ValueError:
        offset = math.nan
    if not math.isfinite(offset):
        raise fail(rowno, "offset", "a finite number in the measured unit (blank: 0)", repr(offset_text))
    return MapEntry(
        measured_name=name,
        measured_unit=unit,
        role=role,
        channel=channel,
        sign=signs[sign_text],
        offset=offset,
        note=cell.get("note", ""),
        row=rowno,
    )


# ---------------------------------------------------------------------------------------------- files
def read_channel_map_csv(path: str | os.PathLike[str]) -> ChannelMap:
    """Read a channel map CSV file (UTF-8, a byte-order mark allowed)."""
    path = Path(path)
    if not path.is_file():
        raise ChannelMapError(str(path), None, None, None, "an existing channel map file", "no such file")
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            rows = list(enumerate(csv.reader(f), start=1))
    except UnicodeDecodeError as exc:
        raise ChannelMapError(str(path), None, None, None, "a UTF-8 text file", f"{exc}") from None
    return parse_channel_map(rows, str(path))


def _sheet_rows(path: Path, sheet: str) -> list[tuple[int, tuple[object, ...]]] | None:
    """The rows of a workbook's sheet (numbered from 1), None when the book has no such sheet."""
    from openpyxl import load_workbook

    if not path.is_file():
        raise ChannelMapError(str(path), sheet, None, None, "an existing .xlsx workbook", "no such file")
    try:
        wb = load_workbook(path, read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises zipfile / KeyError / InvalidFileException
        raise ChannelMapError(str(path), sheet, None, None, "an .xlsx workbook", f"{type(exc).__name__}: {exc}") from None
    try:
        if sheet not in wb.sheetnames:
            return None
        return list(enumerate(wb[sheet].iter_rows(values_only=True), start=1))
    finally:
        wb.close()


def read_channel_map_sheet(workbook: str | os.PathLike[str], sheet: str = MAP_SHEET) -> ChannelMap:
    """Read the channel map on a workbook's sheet (headers in the first non-blank row)."""
    path = Path(workbook)
    rows = _sheet_rows(path, sheet)
    if rows is None:
        from openpyxl import load_workbook

        wb = load_workbook(path, read_only=True)
        names = wb.sheetnames
        wb.close()
        raise ChannelMapError(
            str(path), None, None, None, f"a sheet named '{sheet}'", "sheets " + ", ".join(repr(s) for s in names)
        )
    return parse_channel_map(rows, str(path), sheet=sheet)


def workbook_channel_map(workbook: str | os.PathLike[str], sheet: str = MAP_SHEET) -> ChannelMap | None:
    """The map on a workbook's ``Channel map`` sheet, None when the book has no such sheet (the
    caller then uses another map, e.g. :func:`spmm_channel_map`)."""
    path = Path(workbook)
    rows = _sheet_rows(path, sheet)
    return None if rows is None else parse_channel_map(rows, str(path), sheet=sheet)


def load_channel_map(source: str | os.PathLike[str] | ChannelMap) -> ChannelMap:
    """A map from a CSV file, or from the ``Channel map`` sheet of an .xlsx/.xlsm workbook (by suffix)."""
    if isinstance(source, ChannelMap):
        return source
    path = Path(source)
    if path.suffix.lower() in (".xlsx", ".xlsm"):
        return read_channel_map_sheet(path)
    return read_channel_map_csv(path)


def spmm_map_path() -> Path:
    """``workbooks/channel_map_spmm.csv`` (of the checkout, or the copy installed with kcengine)."""
    from ..spec.layout import default_workbook

    return default_workbook().parent / SPMM_MAP_NAME


@lru_cache(maxsize=1)
def spmm_channel_map() -> ChannelMap:
    """The map shipped for SPMM-style channel names (``workbooks/channel_map_spmm.csv``)."""
    return read_channel_map_csv(spmm_map_path())
