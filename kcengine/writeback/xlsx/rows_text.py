"""Rows of float64 samples as worksheet ``<row>`` XML: C (kcengine/native/sheetxml.c) or Python.

Both write each finite number as the shortest text that reads back to the same double (C:
numtext.c's ``kc_format_double``; Python: ``repr``), negative zero as ``-0.0`` (a reader taking
"-0" for the integer 0 would lose its sign), and NaN and ±inf as empty cells (Excel holds neither).
A cell carries ``r="B7"`` only where it does not follow the cell before it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from . import native_rows
from .workbook_xml import column_letter

_CHUNK_CELLS = 1 << 18
"""Cells per chunk of text: memory stays flat, chunks are large enough for the compressor."""


def row_cells(values: np.ndarray, row: int, col0: int, xf: int) -> list[str]:
    """Each value of one row as a ``<c>`` with its reference ('' for an empty cell)."""
    s = f' s="{xf}"' if xf else ""
    out = []
    for j, x in enumerate(values.tolist()):
        if math.isfinite(x):
            out.append(f'<c r="{column_letter(col0 + j)}{row}"{s}><v>{_text(x)}</v></c>')
        else:
            out.append("")
    return out


def _text(x: float) -> str:
    return repr(x) if x != 0 else ("-0.0" if math.copysign(1.0, x) < 0 else "0")


def _python_rows(data: np.ndarray, row0: int, col0: int, xf: np.ndarray, all_refs: bool) -> Iterator[bytes]:
    styles = [f' s="{k}"' if k else "" for k in xf.tolist()]
    letters = [column_letter(col0 + j) for j in range(data.shape[1])]
    plain = [f"<c{s}><v>" for s in styles]
    step = max(1, _CHUNK_CELLS // max(1, data.shape[1]))
    for start in range(0, data.shape[0], step):
        parts: list[str] = []
        for i, row in enumerate(data[start:start + step].tolist(), start=row0 + start):
            parts.append(f'<row r="{i}">')
            need_ref = col0 > 1 or all_refs
            for j, x in enumerate(row):
                if x - x != 0:  # NaN or ±inf: an empty cell, and the next cell says where it is
                    need_ref = True
                    continue
                if need_ref:
                    parts.append(f'<c r="{letters[j]}{i}"{styles[j]}><v>{_text(x)}</v></c>')
                    need_ref = all_refs
                else:
                    parts.append(f"{plain[j]}{_text(x)}</v></c>")
            parts.append("</row>")
        yield "".join(parts).encode()


def number_rows(data: np.ndarray, row0: int, col0: int, xf: int | np.ndarray = 0, *, all_refs: bool = False
                ) -> Iterator[bytes | memoryview]:
    """``<row>`` elements for ``data`` (n x m float64, C order) from sheet row ``row0``, column ``col0``,
    the cells with the cell format ``xf`` (one for all, or one per column; 0: none); chunks of bytes
    (each valid until the next is asked for). ``all_refs``: every cell with its reference, for readers
    that need them (else only where a cell does not follow the one before it)."""
    data = np.ascontiguousarray(data, dtype=np.float64)
    if data.ndim != 2:
        raise ValueError(f"number_rows: a 2-D table, got shape {data.shape}")
    xf = np.broadcast_to(np.asarray(xf, dtype=np.uint32), (data.shape[1],))
    if data.size == 0:
        return iter(())
    lib = native_rows.load()
    if lib is None:
        return _python_rows(data, row0, col0, xf, all_refs)
    return native_rows.rows(lib, data, row0, col0, xf, _CHUNK_CELLS, all_refs=all_refs)
