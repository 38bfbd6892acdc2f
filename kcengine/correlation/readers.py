"""Readers of measurement files as physical rigs write them: the channels as found, before any map.

Each reader returns a :class:`RawFile`: every channel's name and unit (None when the file gives
none), and the samples of the channels ``wanted`` asks for (the others are only listed, so a file
with hundreds of channels costs what the mapped ones cost).

- CSV: optional comment lines (``#``), a names row, a units row, then one row per sample; comma,
  semicolon or tab separated (the names row decides; with semicolons a comma in any data cell makes
  the comma the decimal mark, as Excel writes CSV where the comma is one). A unit cell may be blank or
  bracketed (``[mm]``). Empty cells after the last name (a trailing delimiter) belong to no channel and
  are not read; a row with fewer cells than names, or a value beyond the last name, is refused (row named).
- MATLAB .mat v4/v5/v7 (scipy.io): one variable per channel, a vector, or a struct as SPMM exports
  write it (first field the samples, a second scalar field the channel's set-up value). Scalars,
  texts and matrices are not channels. v7.3 (HDF5) needs h5py, which kcrig does not install: a clear
  error says how to save the file instead.
- ASAM MDF4 (asammdf): every channel of every channel group, physical values, with its group's master
  as its time base.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import KcrigError

__all__ = ["MeasurementFileError", "RawChannel", "RawFile", "read_csv_file", "read_mat_file", "read_mdf_file"]

Wanted = Callable[[str], bool]


class MeasurementFileError(KcrigError, ValueError):
    """A measurement file that cannot be read as asked.

    Fields: ``path`` (the file), ``where`` (row, column, variable or channel concerned; '' for the
    file as a whole), ``expected`` and ``got``. The message reads ``measurement file '<path>':
    <where>: expected <expected>, got <got>``.
    """

    _fields = ("path", "where", "expected", "got")

    def __init__(self, path: str | Path, where: str, expected: str, got: str) -> None:
        self.path = str(path)
        self.where = where
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        where = f" {self.where}:" if self.where else ":"
        return f"measurement file '{self.path}'{where} expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


@dataclass(frozen=True)
class RawChannel:
    """A channel as the file holds it: ``samples`` None when it was not wanted, ``time_base`` the index
    of its time base in :attr:`RawFile.time_bases` (None: the file's rows, i.e. its time channel),
    ``setup_value`` what it read at set-up when the file says (SPMM .mat structs), ``where`` its place
    in the file for messages (``column 7``, ``variable 'X'``, ``group 0 channel 3``)."""

    name: str
    unit: str | None
    where: str
    samples: np.ndarray | None = None
    time_base: int | None = None
    setup_value: float | None = None


@dataclass
class RawFile:
    """The channels of one file, in file order, and the time bases of a file that has its own (MDF4)."""

    path: Path
    format: str
    channels: list[RawChannel]
    time_bases: list[np.ndarray] = field(default_factory=list)


# ---------------------------------------------------------------------------------------------- CSV
def _delimiter(line: str) -> str:
    counts = {d: line.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] else ","


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _rows(data: bytes) -> Iterator[tuple[int, bytes, int]]:
    """The rows that are neither blank nor comments, one at a time: (line number, the row stripped,
    the byte offset after it); lazily, so the first few cost nothing of a large file."""
    pos = 0
    lineno = 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        line = data[pos:end].strip()
        lineno += 1
        pos = end + 1
        if line and not line.startswith(b"#"):
            yield lineno, line, pos


def _head_rows(path: Path, data: bytes) -> tuple[list[tuple[int, str]], int]:
    """The first two rows, as (line number, text), and the byte offset after them (where the data
    rows start)."""
    head: list[tuple[int, str]] = []
    pos = 0
    for lineno, line, after in _rows(data):
        try:
            head.append((lineno, line.decode("utf-8")))
        except UnicodeDecodeError as exc:
            raise MeasurementFileError(path, f"row {lineno}", "UTF-8 text", str(exc)) from None
        pos = after
        if len(head) == 2:
            break
    return head, pos


def read_csv_file(path: Path, wanted: Wanted) -> RawFile:
    """Read a CSV measurement (names row, units row, data; see the module docstring)."""
    data = path.read_bytes().removeprefix(b"\xef\xbb\xbf")
    head, start = _head_rows(path, data)
    if not head:
        raise MeasurementFileError(path, "", "a names row, a units row and data rows", "no rows")
    (names_row, names_text), *rest = head
    sep = _delimiter(names_text)
    names = [n.strip() for n in next(csv.reader([names_text], delimiter=sep))]
    while names and not names[-1]:  # a trailing delimiter, as spreadsheet exports write it
        names.pop()
    if not rest:
        raise MeasurementFileError(
            path, f"row {names_row + 1}", "a units row under the names row (mm, deg, N, ...)", "the end of the file"
        )
    units_row, units_text = rest[0]
    units = [u.strip() for u in next(csv.reader([units_text], delimiter=sep))]
    while len(units) > len(names) and not units[-1]:
        units.pop()
    if any(units) and all(_is_number(u) for u in units if u):
        raise MeasurementFileError(
            path,
            f"row {units_row}",
            "a units row under the names row (mm, deg, N, ...; a blank cell for a channel without one)",
            f"numbers ({', '.join(units[:4])}{', ...' if len(units) > 4 else ''}): the units row is missing",
        )
    if len(units) > len(names):
        raise MeasurementFileError(path, f"row {units_row}", f"at most {len(names)} units (one per name)", f"{len(units)}")
    for col, name in enumerate(names, start=1):
        if not name:
            raise MeasurementFileError(path, f"row {names_row}, column {col}", "a channel name", "a blank cell")
    units += [""] * (len(names) - len(units))
    columns = [col for col, name in enumerate(names) if wanted(name)]
    table = _csv_data(path, data[start:], sep, len(names), names, columns, units_row)
    return RawFile(
        path,
        "csv",
        [
            RawChannel(
                name=name,
                unit=unit or None,
                where=f"column {col + 1}",
                samples=table.get(col),
            )
            for col, (name, unit) in enumerate(zip(names, units))
        ],
    )


def _csv_data(
    path: Path, body: bytes, sep: str, width: int, names: list[str], columns: list[int], skipped: int
) -> dict[int, np.ndarray]:
    """The data rows' ``columns`` (indexes) as float arrays; only those are parsed."""
    import pandas as pd

    if not columns:
        return {}
    if not body or body.isspace():
        return {col: np.empty(0) for col in columns}
    # Spaces around numbers are skipped by the float parser itself (skipinitialspace costs a third more).
    # Semicolons separate the cells where a comma is the decimal mark (Excel's CSV in much of Europe):
    # there a comma can be nothing else.
    options: dict[str, Any] = dict(
        sep=sep, header=None, names=range(width), usecols=columns, comment="#", skip_blank_lines=True, engine="c",
        low_memory=False, decimal="," if sep == ";" and b"," in _COMMENT_LINES.sub(b"", body) else ".",
    )
    _check_row_widths(path, body, sep, width, skipped)
    try:
        frame = pd.read_csv(io.BytesIO(body), dtype=np.float64, **options)
        table = frame.to_numpy(dtype=np.float64)  # one block: the columns are views of it
        return {col: table[:, j] for j, col in enumerate(frame.columns)}
    except (pd.errors.ParserError, ValueError, TypeError):
        pass  # find the cell at fault (the slow way, on the error path only)
    try:
        frame = pd.read_csv(io.BytesIO(body), dtype=str, na_filter=False, **options)
    except (pd.errors.ParserError, ValueError) as exc:
        raise MeasurementFileError(path, "data rows", f"at most {width} cells a row (one per name)", str(exc)) from None
    for col in columns:
        text = frame[col].str.strip()
        values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=np.float64)
        bad = np.isnan(values) & ~text.isin(["", "nan", "NaN", "NAN", "inf", "-inf", "Inf", "-Inf"]).to_numpy()
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            line = _data_line(body, row) + skipped
            raise MeasurementFileError(
                path, f"row {line}, column {col + 1} ({names[col]!r})", "a number", repr(frame[col].iat[row])
            )
    raise MeasurementFileError(path, "data rows", "numbers", "rows pandas cannot read as numbers")


_COMMENT_LINES = re.compile(rb"(?m)^[ \t]*#.*$")
"""Comment lines, taken out before the decimal comma is looked for (any data cell's comma decides it:
a first row of whole numbers, ``0;0;0`` at t = 0, has none)."""

_BLANK = np.zeros(256, dtype=bool)
_BLANK[[ord(" "), ord("\t"), ord("\r"), ord("\n")]] = True


def _check_row_widths(path: Path, body: bytes, sep: str, width: int, skipped: int) -> None:
    """Every data row has a cell per name: a shorter row is refused (its missing cells are not NaN),
    and so is a row with a value beyond the last name (empty cells there, a trailing delimiter, are
    let through). Counted on the bytes (numpy), so a large file costs a few passes over its text."""
    a = np.frombuffer(body, dtype=np.uint8)
    if not a.size:
        return
    newlines = np.flatnonzero(a == 10)
    starts = np.concatenate(([0], newlines + 1))
    ends = np.concatenate((newlines, [a.size]))
    keep = starts < ends
    starts, ends = starts[keep], ends[keep]
    is_sep = a == ord(sep)
    content = ~(_BLANK[a] | is_sep)
    filled = _per_line(content | is_sep, starts, ends) > 0  # not a blank line
    # Comment lines: '#' first (or after blanks, looked at one by one: rare).
    comment = a[starts] == ord("#")
    for k in np.flatnonzero(filled & _BLANK[a[starts]]):
        comment[k] = body[starts[k] : ends[k]].lstrip().startswith(b"#")
    rows = np.flatnonzero(filled & ~comment)
    if not rows.size:
        return
    starts, ends = starts[rows], ends[rows]
    cells = _per_line(is_sep, starts, ends) + 1
    short = np.flatnonzero(cells < width)
    extra = np.flatnonzero(cells > width)
    if extra.size:
        # The position of each such row's width-th separator: values after it belong to no name.
        positions = np.flatnonzero(is_sep)
        before = np.searchsorted(positions, starts[extra])
        cut = positions[before + width - 1]
        beyond = _per_line(content, cut, ends[extra])
        extra = extra[beyond > 0]
    bad = np.union1d(short, extra)
    if bad.size:
        k = int(bad[0])
        line = int(np.searchsorted(newlines, starts[k], side="right")) + 1 + skipped
        raise MeasurementFileError(path, f"row {line}", f"{width} cells (one per name)",
                                   f"{int(cells[k])}" + (" with a value beyond the last name" if cells[k] > width else ""))


def _per_line(mask: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The count of ``mask`` in each [start, end) (one cumulative sum)."""
    total = np.concatenate(([0], np.cumsum(mask, dtype=np.int64)))
    return total[ends] - total[starts]


def _data_line(body: bytes, data_row: int) -> int:
    """The 1-based line (within ``body``) of the ``data_row``-th data row, for messages only."""
    for seen, (lineno, _, _) in enumerate(_rows(body)):
        if seen == data_row:
            return lineno
    return data_row + 1


# ---------------------------------------------------------------------------------------------- MATLAB
def _vector(value: Any) -> np.ndarray | None:
    """A numeric vector of at least two samples (any orientation), else None."""
    if not isinstance(value, np.ndarray) or value.dtype.kind not in "biuf" or value.size < 2:
        return None
    if sum(1 for n in value.shape if n > 1) != 1:
        return None
    return value.astype(np.float64).reshape(-1)


def _scalar(value: Any) -> float | None:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf" and value.size == 1:
        return float(value.reshape(-1)[0])
    if isinstance(value, np.generic) and value.dtype.kind in "biuf":
        return float(value)
    return None


def read_mat_file(path: Path, wanted: Wanted) -> RawFile:
    """Read a MATLAB measurement (see the module docstring)."""
    from scipy.io import loadmat

    try:
        content = loadmat(path, squeeze_me=True, struct_as_record=False, chars_as_strings=True)
    except NotImplementedError:
        raise MeasurementFileError(
            path,
            "",
            "a MATLAB v4, v5 or v7 file (v7.3 is HDF5 and needs h5py, which kcrig does not install)",
            "a v7.3 file: save it again in MATLAB with save(name, '-v7'), or install h5py",
        ) from None
    except Exception as exc:  # scipy raises MatReadError, ValueError, TypeError ... on foreign bytes
        raise MeasurementFileError(path, "", "a MATLAB .mat file", f"a file scipy cannot read: {exc}") from None
    channels: list[RawChannel] = []
    for name, value in content.items():
        if name.startswith("__"):
            continue
        samples = _vector(value)
        setup: float | None = None
        if samples is None and hasattr(value, "_fieldnames") and value._fieldnames:
            fields = [getattr(value, f) for f in value._fieldnames]
            samples = _vector(fields[0])
            setup = _scalar(fields[1]) if len(fields) > 1 else None
        if samples is None:
            continue  # a scalar, a text, a matrix: not a channel
        channels.append(
            RawChannel(
                name=name,
                unit=None,
                where=f"variable {name!r}",
                samples=samples if wanted(name) else None,
                setup_value=setup,
            )
        )
    return RawFile(path, "mat", channels)


# ---------------------------------------------------------------------------------------------- MDF4
def read_mdf_file(path: Path, wanted: Wanted, mdf: Any) -> RawFile:
    """Read the channels of an open asammdf ``MDF`` (the caller opened it to tell kcrig's own files).

    The wanted channels are fetched in one ``select`` (asammdf reads each group's records once)."""
    listed: list[tuple[int, int, str, str | None]] = []
    for gi, group in enumerate(mdf.groups):
        master = mdf.masters_db.get(gi)
        listed += [(gi, ci, ch.name, ch.unit or None) for ci, ch in enumerate(group.channels) if ci != master]
    chosen = [item for item in listed if wanted(item[2])]
    signals = mdf.select([(None, gi, ci) for gi, ci, _, _ in chosen]) if chosen else []
    fetched = {(gi, ci): signal for (gi, ci, _, _), signal in zip(chosen, signals)}
    bases: list[np.ndarray] = []
    base_of: dict[int, int] = {}
    channels: list[RawChannel] = []
    for gi, ci, name, unit in listed:
        where = f"group {gi} channel {ci}"
        signal = fetched.get((gi, ci))
        if signal is None:
            channels.append(RawChannel(name, unit, where))
            continue
        if np.asarray(signal.samples).dtype.kind not in "biuf":
            raise MeasurementFileError(
                path, f"channel {name!r} ({where})", "numbers", f"samples of type {signal.samples.dtype}"
            )
        if gi not in base_of:
            base_of[gi] = len(bases)
            bases.append(np.asarray(signal.timestamps, dtype=np.float64))
        channels.append(
            RawChannel(name, unit, where, samples=np.asarray(signal.samples, dtype=np.float64), time_base=base_of[gi])
        )
    return RawFile(path, "mdf4", channels, bases)
