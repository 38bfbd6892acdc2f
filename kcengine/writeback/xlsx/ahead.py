"""Sheet rows rendered and deflated ahead of the commit, as each test's result arrives.

The bulk of a channel sheet, its :class:`~kcengine.writeback.plan.Numbers` blocks side by side, is
rendered (the C sheet-row writer) and deflated where the result is (a pool worker, or the serial
run's writer thread) into a spool file in the target's folder: the commit then copies that deflate
data into the package as it is, instead of rendering every sheet alone at the end of the run. With a
CSV result file, each number is formatted once for both (:func:`.native_rows.rows_and_csv`).

The commit takes a rendered block only where it is what it would render itself: the same rows,
columns, cell formats and data (the CRC-32 of each block's float64 bytes); else (the book's styles
changed meanwhile, the sheet was made again) it renders the rows as ever.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from ..plan import Numbers
from . import native_rows
from .zipcopy import Deflated, Deflater, crc32

__all__ = ["AheadTarget", "RenderedRows", "RowsAhead", "block_key", "joined"]

BlockKey = tuple[int, int, int, int, int, int]
"""A Numbers block as the commit renders it: (first row, first column, rows, columns, cell format, CRC-32
of its float64 bytes)."""

_CHUNK_CELLS = 1 << 18


def block_key(row: int, col: int, data: np.ndarray, xf: int) -> BlockKey:
    """The :data:`BlockKey` of a block's (C-contiguous float64, 2-D) ``data`` at (row, col)."""
    return (row, col, data.shape[0], data.shape[1], xf, crc32(memoryview(data).cast("B")))


def joined(covering: Sequence[tuple[int, int, np.ndarray, int]], a: int, b: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Rows a .. b-1 of the Numbers blocks (first row, first col, data, xf) ``covering`` them, as one
    table: (its first column, the table, each column's cell format); a column none of them fills is
    empty (NaN), a later block over an earlier one."""
    lo = min(c0 for _, c0, _, _ in covering)
    width = max(c0 + d.shape[1] for _, c0, d, _ in covering) - lo
    if len(covering) == 1:
        r0, c0, data, xf = covering[0]
        return lo, data[a - r0:b - r0], np.full(width, xf, dtype=np.uint32)
    table = np.full((b - a, width), np.nan)
    xfs = np.zeros(width, dtype=np.uint32)
    for r0, c0, data, xf in covering:
        table[:, c0 - lo:c0 - lo + data.shape[1]] = data[a - r0:b - r0]
        xfs[c0 - lo:c0 - lo + data.shape[1]] = xf
    return lo, table, xfs


@dataclass(frozen=True)
class AheadTarget:
    """Where and how the rows of a book's sheets are rendered ahead (picklable: a pool worker gets it):
    the cell format (xf) of each number format the book registered for them, the spool folder (the
    target's) and the prefix of the spool files there, and the deflate level of the book."""

    xfs: dict[str, int]
    folder: Path
    prefix: str
    level: int

    def spool(self, key: str) -> Path:
        """The spool file of the rows rendered under ``key`` (the book removes every one at its end)."""
        return self.folder / f"{self.prefix}{key}.tmp"


@dataclass(frozen=True)
class RenderedRows:
    """The ``<row>`` elements of Numbers blocks side by side, deflated (:class:`~.zipcopy.Deflated`,
    ended by a sync flush so that the sheet's tail follows), and the blocks they were rendered from."""

    rows: Deflated
    blocks: tuple[BlockKey, ...]

    @property
    def first_row(self) -> int:
        return min(k[0] for k in self.blocks)

    @property
    def end_row(self) -> int:
        """The row after the last."""
        return max(k[0] + k[2] for k in self.blocks)

    def matches(self, covering: Sequence[tuple[int, int, np.ndarray, int]], a: int, b: int) -> bool:
        """Whether these are rows a .. b-1 of the blocks ``covering`` them, exactly as the commit
        would render them (the blocks' data compared by CRC)."""
        if (a, b) != (self.first_row, self.end_row) or len(covering) != len(self.blocks):
            return False
        for (r0, c0, data, xf), key in zip(covering, self.blocks, strict=True):
            if (r0, c0, data.shape[0], data.shape[1], xf) != key[:5]:
                return False
        return all(block_key(r0, c0, d, xf) == key for (r0, c0, d, xf), key in zip(covering, self.blocks, strict=True))

    def exists(self) -> bool:
        return self.rows.path.is_file()


class _Spool:
    """Rows deflated into a new spool file as they come. An OSError of the spool stops the spooling
    (the file removed, :meth:`end` None: the commit renders those rows), never the caller."""

    def __init__(self, path: Path, level: int) -> None:
        self.path = path
        self._file: BinaryIO | None = None
        try:
            self._file = os.fdopen(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600), "wb")
        except OSError:
            return
        self._deflater = Deflater(level, self._file.write, final=False)

    def add(self, chunk: bytes | memoryview) -> None:
        if self._file is not None:
            try:
                self._deflater.add(chunk)
            except OSError:
                self.drop()

    def end(self) -> Deflated | None:
        if self._file is None:
            return None
        try:
            length, crc, size = self._deflater.end()
            self._file.close()
        except OSError:
            self.drop()
            return None
        self._file = None
        return Deflated(self.path, 0, length, crc, size)

    def drop(self) -> None:
        """Give the spool up (its file removed)."""
        if self._file is not None:
            with contextlib.suppress(OSError):
                self._file.close()
        self._file = None
        with contextlib.suppress(OSError):
            self.path.unlink(missing_ok=True)


class RowsAhead:
    """The rows of Numbers ``blocks`` side by side (all on the same rows; block k with the cell format
    ``xfs[k]``), to render ahead: :meth:`render`, or :meth:`csv_lines` for a CSV file's data lines made
    from the same number text. :attr:`rendered` holds what was rendered (None: nothing). ValueError
    when the blocks do not lie on the same rows or there is no C sheet-row writer."""

    def __init__(self, blocks: Sequence[Numbers], xfs: Sequence[int]) -> None:
        lib = native_rows.load()
        if lib is None:
            raise ValueError("rendering ahead needs the C sheet-row writer")
        self._lib = lib
        covering = [(b.row, b.col, np.ascontiguousarray(np.asarray(b.data, dtype=np.float64).reshape(len(b.data), -1)),
                     xf) for b, xf in zip(blocks, xfs, strict=True)]
        first = {r0 for r0, _, _, _ in covering}
        ends = {r0 + d.shape[0] for r0, _, d, _ in covering}
        if len(first) != 1 or len(ends) != 1:
            raise ValueError("rendering ahead: the Numbers blocks must lie on the same rows")
        self._row0 = first.pop()
        self._col0, table, self._xfs = joined(covering, self._row0, ends.pop())
        self._table = np.ascontiguousarray(table)
        self._keys = tuple(block_key(r0, c0, d, xf) for r0, c0, d, xf in covering)
        self.rendered: RenderedRows | None = None

    def render(self, spool: Path, level: int) -> RenderedRows | None:
        """Render the rows and deflate them at ``level`` into the new file ``spool`` (None when it
        cannot be written)."""
        out = _Spool(spool, level)
        for chunk in native_rows.rows(self._lib, self._table, self._row0, self._col0, self._xfs, _CHUNK_CELLS):
            out.add(chunk)
        return self._done(out)

    def csv_lines(self, time: np.ndarray, data: np.ndarray, *, spool: Path, level: int
                  ) -> Iterator[bytes | memoryview] | None:
        """The data lines of a CSV file of (``time``, ``data``), as
        :func:`kcengine.results.formats.csv.write_csv` writes them, made from the same number text
        as the rows, which go deflated into ``spool`` meanwhile (a
        :data:`~kcengine.results.formats.csv.DATA_ROWS` writer); None when the table's first columns
        are not ``time`` and ``data`` bit for bit."""
        width = 1 + (data.shape[1] if data.ndim == 2 else 0)
        if (data.ndim != 2 or time.shape != (self._table.shape[0],) or data.shape[0] != self._table.shape[0]
                or width > self._table.shape[1] or not _same_bits(self._table[:, 0], time)
                or not _same_bits(self._table[:, 1:width], data)):
            return None
        return self._csv_lines(width, _Spool(spool, level))

    def _csv_lines(self, width: int, out: _Spool) -> Iterator[bytes | memoryview]:
        done = False
        try:
            for text, lines in native_rows.rows_and_csv(self._lib, self._table, self._row0, self._col0, self._xfs,
                                                        width, _CHUNK_CELLS):
                out.add(text)
                yield lines
            done = True
        finally:
            if done:
                self._done(out)
            else:  # the file's write failed or stopped: no half rows
                out.drop()

    def _done(self, out: _Spool) -> RenderedRows | None:
        rows = out.end()
        self.rendered = None if rows is None else RenderedRows(rows, self._keys)
        return self.rendered


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))
