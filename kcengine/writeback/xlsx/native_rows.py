"""The C sheet-row writer: kcengine/native/sheetxml.c with numtext.c, built into libkcsheetxml.so.

Built on first use when missing or stale (or ahead of time by tools/build_native.py); None from
:func:`load` when there is no compiler, and :mod:`.rows_text` writes the rows in Python instead.
"""

from __future__ import annotations

import ctypes
import logging
import threading
from collections.abc import Iterator
from ctypes import c_int, c_size_t, c_void_p
from pathlib import Path

import numpy as np

from ...errors import KcrigError
from ...native import compile_library

_log = logging.getLogger("kcengine.writeback.xlsx")

NATIVE = Path(__file__).resolve().parents[2] / "native"
SOURCES = (NATIVE / "sheetxml.c", NATIVE / "numtext.c")
LIBRARY = NATIVE / "libkcsheetxml.so"
ABI = 4  # KC_SHEETXML_ABI in sheetxml.c


class SheetXmlBuildError(KcrigError, RuntimeError):
    """The C sheet-row writer could not be built or loaded (the Python writer is used then)."""


def build(output: Path = LIBRARY) -> Path:
    """Compile :data:`SOURCES` into ``output`` atomically (other processes see the old or the new file)."""
    return compile_library(SOURCES, output, "the sheet-row writer", SheetXmlBuildError)


def load_library(path: Path = LIBRARY) -> ctypes.CDLL:
    """Load a built library and declare its functions; :class:`SheetXmlBuildError` if its ABI differs."""
    lib = ctypes.CDLL(str(path))
    try:
        lib.kc_sheetxml_abi.restype = c_int
        lib.kc_sheetxml_abi.argtypes = []
        if lib.kc_sheetxml_abi() != ABI:
            raise SheetXmlBuildError(f"{path}: ABI {lib.kc_sheetxml_abi()}, expected {ABI}; rebuild it")
        lib.kc_sheetxml_row_max.restype = c_size_t
        lib.kc_sheetxml_row_max.argtypes = [c_size_t]
        lib.kc_sheet_rows.restype = c_size_t
        lib.kc_sheet_rows.argtypes = [c_void_p, c_size_t, c_size_t, c_size_t, c_size_t, c_void_p, c_int,
                                      c_void_p, c_void_p, c_size_t]
        lib.kc_clear_upper.restype = None
        lib.kc_clear_upper.argtypes = []
        lib.kc_sheetcsv_row_max.restype = c_size_t
        lib.kc_sheetcsv_row_max.argtypes = [c_size_t]
        lib.kc_sheet_csv_rows.restype = c_size_t
        lib.kc_sheet_csv_rows.argtypes = [c_void_p, c_size_t, c_size_t, c_size_t, c_size_t, c_void_p, c_int,
                                          c_void_p, c_void_p, c_size_t, c_size_t, c_void_p, c_size_t,
                                          ctypes.POINTER(c_size_t)]
    except AttributeError as exc:
        raise SheetXmlBuildError(f"{path}: {exc}; rebuild it with tools/build_native.py") from None
    return lib


_LOCK = threading.Lock()
_STATE: dict[str, ctypes.CDLL | None] = {}


def _stale() -> bool:
    try:
        return LIBRARY.stat().st_mtime < max(p.stat().st_mtime for p in SOURCES)
    except FileNotFoundError:
        return True


def load() -> ctypes.CDLL | None:
    """The library, built first if missing or stale; None (once logged) if it cannot be had."""
    with _LOCK:
        if "lib" not in _STATE:
            lib = None
            try:
                if _stale():
                    build()
                try:
                    lib = load_library()
                except SheetXmlBuildError:  # built from other sources: once more
                    build()
                    lib = load_library()
            except (SheetXmlBuildError, OSError) as exc:
                _log.warning("C sheet-row writer unavailable, writing rows in Python: %s", exc)
            _STATE["lib"] = lib
        return _STATE["lib"]


_BUFFERS = threading.local()


def _buffer(size: int, which: str = "buffer") -> np.ndarray:
    """This thread's text buffer (``which``: the sheet's, or the CSV's), at least ``size`` bytes: a sheet's segments reuse it, so that its pages
    are touched once (a fresh buffer per segment would fault them in again each time). A thread fills
    one segment at a time: the caller consumes each chunk before asking for the next."""
    buffer = getattr(_BUFFERS, which, None)
    if buffer is None or buffer.size < size:
        buffer = np.empty(size, dtype=np.uint8)
        setattr(_BUFFERS, which, buffer)
    return buffer[:size]


def rows(lib: ctypes.CDLL, data: np.ndarray, row0: int, col0: int, xf: np.ndarray, chunk_cells: int, *,
         all_refs: bool = False) -> Iterator[memoryview]:
    """``<row>`` elements of ``data`` (C-contiguous float64, n x m), column j's cells with the cell format
    ``xf[j]`` (uint32, 0: none), in chunks of about ``chunk_cells``;
    ``all_refs``: every cell with its reference (benchmarks/bench_workbook.py measures the cost). Each
    chunk is a view of one reused buffer: valid until the next is asked for."""
    n, m = data.shape
    xf = np.ascontiguousarray(xf, dtype=np.uint32)
    if xf.shape != (m,):
        raise ValueError(f"sheet rows: one cell format per column, got {xf.shape} for {m} columns")
    per_row = int(lib.kc_sheetxml_row_max(m))
    step = max(1, chunk_cells // max(1, m))
    buffer = _buffer(step * per_row)
    previous = np.zeros(2 * m, dtype=np.uintp)
    for start in range(0, n, step):
        count = min(step, n - start)
        written = lib.kc_sheet_rows(data.ctypes.data + start * data.strides[0], count, m, row0 + start, col0,
                                    xf.ctypes.data, int(all_refs), previous.ctypes.data, buffer.ctypes.data,
                                    buffer.size)
        if written == ctypes.c_size_t(-1).value:
            raise ValueError("sheet rows: the text buffer is too small")  # cannot happen: sized above
        yield memoryview(buffer)[:written]


def rows_and_csv(lib: ctypes.CDLL, data: np.ndarray, row0: int, col0: int, xf: np.ndarray, csv_cols: int,
                 chunk_cells: int) -> Iterator[tuple[memoryview, memoryview]]:
    """:func:`rows` and, from the same number text, the CSV lines of ``data``'s first ``csv_cols``
    columns (each number formatted once for both): pairs (sheet XML, CSV) of views of two reused
    buffers, valid until the next pair is asked for."""
    n, m = data.shape
    xf = np.ascontiguousarray(xf, dtype=np.uint32)
    if xf.shape != (m,) or not 0 <= csv_cols <= m:
        raise ValueError(f"sheet rows: one cell format per column and at most {m} CSV columns, "
                         f"got {xf.shape} and {csv_cols}")
    step = max(1, chunk_cells // max(1, m))
    buffer = _buffer(step * int(lib.kc_sheetxml_row_max(m)))
    csv = _buffer(step * int(lib.kc_sheetcsv_row_max(csv_cols)), "csv")
    previous = np.zeros(2 * m, dtype=np.uintp)
    csv_written = c_size_t(0)
    for start in range(0, n, step):
        count = min(step, n - start)
        written = lib.kc_sheet_csv_rows(data.ctypes.data + start * data.strides[0], count, m, row0 + start, col0,
                                        xf.ctypes.data, 0, previous.ctypes.data, buffer.ctypes.data, buffer.size,
                                        csv_cols, csv.ctypes.data, csv.size, ctypes.byref(csv_written))
        if written == ctypes.c_size_t(-1).value:
            raise ValueError("sheet rows: the text buffer is too small")  # cannot happen: sized above
        yield memoryview(buffer)[:written], memoryview(csv)[:csv_written.value]
