"""A result file's number text made on two CPUs: segments in pairs (rows of a CSV file, columns of an
XML one), the second of each pair by a helper thread while the first is made and written by the caller.

The C number text (``numtext.c``, ~20 ns a value) is most of what writing a result file costs, and a
file is often written while the other CPU idles (one test through the CLI). ctypes releases the GIL for
each C call, so the helper's text is made beside the caller's. Each segment is made as a new call of
:func:`kcengine.native.format_rows` (its first row formatted in full, as the one-pass text does whenever a
value differs from the row above), so the bytes are those of one pass. Measured on this 2-core machine,
idle, test 4.1 (6021 x 176 values): 26.1 -> 16.5 ms, +9 % CPU; with the other CPU busy it gains nothing
and costs that CPU, so a pool worker (a process per CPU) does not use it (:func:`set_text_cpus`).

Memory: one segment's text at a time (about :data:`SEGMENT_BYTES`, or a few columns) besides the
caller's own buffer.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Iterator, Sequence

import numpy as np

__all__ = ["MIN_VALUES", "SEGMENT_BYTES", "format_text_on_two_cpus", "set_text_cpus", "text_cpus", "wanted"]

MIN_VALUES = 200_000
"""Values a table needs before its text is split (below it a thread's start costs more than it saves)."""

SEGMENT_BYTES = 4 << 20
"""Text of one segment, about (its rows are sized by the table's width)."""

_CPUS: list[int | None] = [None]


def set_text_cpus(cpus: int | None) -> None:
    """How many CPUs this process may use for one file's text (None: those it may run on)."""
    _CPUS[0] = None if cpus is None else max(1, int(cpus))


def text_cpus() -> int:
    """The CPUs :func:`set_text_cpus` gave, else ``KCRIG_TEXT_CPUS``, else those this process may run on."""
    if _CPUS[0] is not None:
        return _CPUS[0]
    if os.environ.get("KCRIG_TEXT_CPUS", "").isdigit():
        return max(1, int(os.environ["KCRIG_TEXT_CPUS"]))
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def wanted(values: int) -> bool:
    """Whether a table of ``values`` numbers is worth making on two CPUs here."""
    return values >= MIN_VALUES and text_cpus() >= 2


def _make(lib: ctypes.CDLL, first_column: np.ndarray, table: np.ndarray, made: list[bytes],
          failed: list[BaseException]) -> None:
    """The helper's segment: its text into ``made`` (copies), or its error into ``failed``."""
    from . import format_rows

    try:
        made.extend(bytes(chunk) for chunk in format_rows(lib, first_column, table))
    except BaseException as exc:  # noqa: BLE001 -- raised again in the caller's thread, in order
        failed.append(exc)


def format_text_on_two_cpus(lib: ctypes.CDLL, first_column: np.ndarray, table: np.ndarray
                            ) -> Iterator[bytes | memoryview]:
    """The text of :func:`kcengine.native.format_rows` (CSV rows of ``first_column[i], table[i]``), the
    same bytes in the same order, made in segment pairs on two CPUs. Each chunk is valid until the next
    one is asked for. An error of the helper is raised here, in order."""
    from . import format_rows

    rows, cols = table.shape
    segment = max(1, SEGMENT_BYTES // max(1, (cols + 1) * 20))  # ~20 bytes a value
    starts = list(range(0, rows, segment))
    for k in range(0, len(starts), 2):
        a = starts[k]
        b = starts[k + 1] if k + 1 < len(starts) else rows
        made: list[bytes] = []
        failed: list[BaseException] = []
        helper = None
        if b < rows:
            c = min(b + segment, rows)
            helper = threading.Thread(target=_make, args=(lib, first_column[b:c], table[b:c], made, failed),
                                      name="kcrig-rows-text", daemon=True)
            helper.start()
        try:
            yield from format_rows(lib, first_column[a:b], table[a:b])
        finally:
            if helper is not None:
                helper.join()
        if failed:
            raise failed[0]
        yield from made


def _make_columns(lib: ctypes.CDLL, pieces: Sequence[bytes], columns: Sequence[np.ndarray], per_line: int,
                  made: list[bytes], failed: list[BaseException]) -> None:
    """The helper's columns: piece, column text, piece, ... into ``made``, or its error into ``failed``."""
    from . import column_buffer, format_column

    try:
        buffer = column_buffer(lib, max((c.size for c in columns), default=1), per_line)
        for piece, column in zip(pieces, columns, strict=True):
            made.append(piece)
            made.extend(bytes(chunk) for chunk in format_column(lib, column, per_line, buffer=buffer))
    except BaseException as exc:  # noqa: BLE001 -- raised again in the caller's thread, in order
        failed.append(exc)


def _write_all(fd: int, parts: Sequence[bytes]) -> None:
    for part in parts:
        view = memoryview(part)
        while view:
            view = view[os.write(fd, view):]


def write_columns_on_two_cpus(lib: ctypes.CDLL, fd: int, pieces: Sequence[bytes], columns: Sequence[np.ndarray],
                              per_line: int) -> None:
    """What :func:`kcengine.native.write_columns` writes to ``fd`` (``pieces[0]``, column 0's text,
    ``pieces[1]``, ...), the same bytes, made in pairs of column segments on two CPUs."""
    from . import write_columns

    per_column = max(1, max((c.size for c in columns), default=1) * 20)  # ~20 bytes a value
    segment = max(1, SEGMENT_BYTES // per_column)
    starts = list(range(0, len(columns), segment))
    for k in range(0, len(starts), 2):
        a = starts[k]
        b = starts[k + 1] if k + 1 < len(starts) else len(columns)
        made: list[bytes] = []
        failed: list[BaseException] = []
        helper = None
        if b < len(columns):
            c = min(b + segment, len(columns))
            helper = threading.Thread(target=_make_columns, args=(lib, pieces[b:c], columns[b:c], per_line, made,
                                                                  failed), name="kcrig-columns-text", daemon=True)
            helper.start()
        try:
            write_columns(lib, fd, [*pieces[a:b], b""], columns[a:b], per_line)
        finally:
            if helper is not None:
                helper.join()
        if failed:
            raise failed[0]
        _write_all(fd, made)
    _write_all(fd, [pieces[-1]])
