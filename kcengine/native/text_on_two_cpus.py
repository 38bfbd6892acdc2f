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
from collections.abc import Callable, Iterable, Iterator, Sequence

import numpy as np

__all__ = ["MIN_VALUES", "SEGMENT_BYTES", "format_rows_on_two_cpus", "set_text_cpus", "text_cpus", "wanted",
           "write_columns_on_two_cpus"]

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
    try:  # as kcengine.run.processes.default_jobs counts them: that stage lies above this one
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def wanted(values: int) -> bool:
    """Whether a table of ``values`` numbers is worth making on two CPUs here."""
    return values >= MIN_VALUES and text_cpus() >= 2


def _collect(second: Callable[[int, int], Iterable[bytes]], b: int, c: int, made: list[bytes],
             failed: list[BaseException]) -> None:
    """The helper: the bytes of segment b .. c - 1 into ``made``, or its error into ``failed``."""
    try:
        made.extend(second(b, c))
    except BaseException as exc:  # noqa: BLE001 -- raised again in the caller's thread, in order
        failed.append(exc)


def _segment_pairs(count: int, segment: int, second: Callable[[int, int], Iterable[bytes]]
                   ) -> Iterator[tuple[int, int, Callable[[], list[bytes]]]]:
    """For each pair of segments of ``count`` items: (a, b, take). The caller makes items a .. b - 1
    itself while a helper thread makes the next segment's bytes by ``second(b, c)``; ``take()`` waits for
    them (its error raised here, in order)."""
    for a in range(0, count, 2 * segment):
        b, made, failed = min(a + segment, count), [], []
        c = min(b + segment, count)
        helper = None
        if b < c:
            helper = threading.Thread(target=_collect, args=(second, b, c, made, failed), name="kcrig-text",
                                      daemon=True)
            helper.start()

        def take(helper: threading.Thread | None = helper, made: list[bytes] = made,
                 failed: list[BaseException] = failed) -> list[bytes]:
            if helper is not None:
                helper.join()
            if failed:
                raise failed[0]
            return made

        try:
            yield a, b, take
        finally:
            if helper is not None:
                helper.join()


def format_rows_on_two_cpus(lib: ctypes.CDLL, first_column: np.ndarray, table: np.ndarray
                            ) -> Iterator[bytes | memoryview]:
    """The text of :func:`kcengine.native.format_rows` (CSV rows of ``first_column[i], table[i]``), the
    same bytes in the same order, made in segment pairs on two CPUs. Each chunk is valid until the next
    one is asked for. An error of the helper is raised here, in order."""
    from . import format_rows

    def rows(b: int, c: int) -> Iterator[bytes]:
        return (bytes(chunk) for chunk in format_rows(lib, first_column[b:c], table[b:c]))

    segment = max(1, SEGMENT_BYTES // max(1, (table.shape[1] + 1) * 20))  # ~20 bytes a value
    for a, b, take in _segment_pairs(table.shape[0], segment, rows):
        yield from format_rows(lib, first_column[a:b], table[a:b])
        yield from take()


def _write_all(fd: int, parts: Sequence[bytes]) -> None:
    for part in parts:
        view = memoryview(part)
        while view:
            view = view[os.write(fd, view):]


def write_columns_on_two_cpus(lib: ctypes.CDLL, fd: int, pieces: Sequence[bytes], columns: Sequence[np.ndarray],
                              per_line: int) -> None:
    """What :func:`kcengine.native.write_columns` writes to ``fd`` (``pieces[0]``, column 0's text,
    ``pieces[1]``, ...), the same bytes, made in pairs of column segments on two CPUs."""
    from . import column_buffer, format_column, write_columns

    longest = max((c.size for c in columns), default=1)

    def text(b: int, c: int) -> Iterator[bytes]:
        buffer = column_buffer(lib, longest, per_line)
        for piece, column in zip(pieces[b:c], columns[b:c], strict=True):
            yield piece
            yield from (bytes(chunk) for chunk in format_column(lib, column, per_line, buffer=buffer))

    segment = max(1, SEGMENT_BYTES // max(1, longest * 20))  # ~20 bytes a value
    for a, b, take in _segment_pairs(len(columns), segment, text):
        write_columns(lib, fd, [*pieces[a:b], b""], columns[a:b], per_line)
        _write_all(fd, take())
    _write_all(fd, [pieces[-1]])
