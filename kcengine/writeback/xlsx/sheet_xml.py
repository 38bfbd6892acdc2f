"""A new worksheet part from a :class:`plan.SheetSpec`, fast for its :class:`plan.Numbers` blocks.

The rows a single Numbers block fills alone (a channel table: nearly all of a channel sheet) are
written in bulk by :mod:`.rows_text` (C, or Python without a compiler); rows shared by several
blocks (header rows beside a table) are assembled cell by cell. A cell carries its reference
(``r="B7"``) where it does not follow the cell before it: after an empty (NaN) cell or at the start
of a row that does not begin in column A.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable, Iterator
from functools import partial

import numpy as np
from lxml import etree

from ..plan import Cells, Numbers, SheetSpec
from . import rows_text
from .ahead import RenderedRows, joined
from .cell_text import encode, excel_serial
from .package import MAIN_NS, REL_NS
from .sheet_setup import cols_element, el, page_elements, pane_elements, row_breaks_element, update_sheet_pr
from .styles import DATE_FORMAT, Styles
from .workbook_xml import column_letter
from .zipcopy import Deflated

_M = f"{{{MAIN_NS}}}"
_MAX_ROWS = 1048576
_MAX_COLS = 16384
_HEAD = b'<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'


def _style_grid(block: Cells) -> Callable[[int, int], str]:
    styles = block.styles

    def style(i: int, j: int) -> str:
        if i >= len(styles):
            return ""
        s = styles[i]
        if isinstance(s, str):
            return s
        return s[j] if j < len(s) else ""

    return style


def _check_block(sheet: str, k: int, row: int, col: int, rows: int, cols: int) -> None:
    if row < 1 or col < 1 or row + max(rows, 1) - 1 > _MAX_ROWS or col + max(cols, 1) - 1 > _MAX_COLS:
        raise ValueError(
            f"sheet {sheet!r} block {k + 1}: cells ({row}, {col}) .. ({row + rows - 1}, {col + cols - 1}) "
            f"must lie within row 1..{_MAX_ROWS} and column 1..{_MAX_COLS}")


def _cells_rows(spec: SheetSpec, block: Cells, k: int, styles: Styles, date1904: bool,
                out: dict[int, dict[int, str]]) -> None:
    style_of = _style_grid(block)
    width = max((len(r) for r in block.values), default=0)
    _check_block(spec.name, k, block.row, block.col, len(block.values), width)
    for i, values in enumerate(block.values):
        r = block.row + i
        row = out.setdefault(r, {})
        for j, value in enumerate(values):
            c = block.col + j
            try:
                enc = encode(value)
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"sheet {spec.name!r} cell {column_letter(c)}{r}: {exc}") from None
            style = style_of(i, j)
            fmt = block.number_format
            if enc is not None and enc[0] == "d!" and isinstance(value, (_dt.datetime, _dt.date)):
                enc = ("", f"<v>{excel_serial(value, date1904)!r}</v>")
                fmt = fmt or DATE_FORMAT
            xf = styles.xf(style, fmt) if (style or fmt) else 0
            if enc is None and not xf:
                row.pop(c, None)
                continue
            ref = f"{column_letter(c)}{r}"
            s = f' s="{xf}"' if xf else ""
            if enc is None:
                row[c] = f'<c r="{ref}"{s}/>'
            else:
                t = f' t="{enc[0]}"' if enc[0] else ""
                row[c] = f'<c r="{ref}"{s}{t}>{enc[1]}</c>'


def _numbers_data(spec: SheetSpec, block: Numbers, k: int) -> np.ndarray:
    data = np.asarray(block.data, dtype=np.float64)
    if data.ndim == 1:
        data = data[:, None]
    if data.ndim != 2:
        raise ValueError(f"sheet {spec.name!r} block {k + 1}: Numbers data must be 1-D or 2-D, got shape {data.shape}")
    _check_block(spec.name, k, block.row, block.col, data.shape[0], data.shape[1])
    return np.ascontiguousarray(data)


Producer = Callable[[], Iterator[bytes | memoryview]]
"""What yields a part's bytes in chunks when called (a chunk may be a view valid until the next)."""

SEGMENT_CELLS = 1 << 18
"""Numbers per segment of a sheet part: the segments are generated and compressed side by side
(a single big sheet keeps both cores busy), each a few MB of XML."""


def _segments(units: list[tuple[int, Producer]]) -> list[Producer]:
    """Consecutive units (cells, producer) grouped into segments of about :data:`SEGMENT_CELLS` cells; a
    unit deflated ahead (:class:`~.zipcopy.Deflated`) is a segment of its own."""
    groups: list[list[Producer] | Deflated] = []
    weight = SEGMENT_CELLS
    for cells, unit in units:
        if isinstance(unit, Deflated):
            groups.append(unit)
            weight = SEGMENT_CELLS
            continue
        if weight + cells > SEGMENT_CELLS:
            groups.append([])
            weight = 0
        group = groups[-1]
        assert isinstance(group, list)
        group.append(unit)
        weight += cells

    def chain(group: list[Producer]) -> Producer:
        def produce() -> Iterator[bytes | memoryview]:
            for unit in group:
                yield from unit()
        return produce

    return [g if isinstance(g, Deflated) else chain(g) for g in groups]


def _table_rows(covering: list[tuple[int, int, np.ndarray, int]], a: int, b: int, all_refs: bool
                ) -> Iterator[bytes | memoryview]:
    """Rows a .. b-1 of the Numbers blocks ``covering`` them, as one table (:func:`.ahead.joined`)."""
    lo, table, xfs = joined(covering, a, b)
    return rows_text.number_rows(table, a, lo, xfs, all_refs=all_refs)


def sheet_rows(spec: SheetSpec, styles: Styles, date1904: bool = False, *, all_refs: bool = False,
               rendered: RenderedRows | None = None) -> tuple[list[Producer], str]:
    """The ``<row>`` elements of ``spec`` in order, as segments that each yield their chunks (checked
    and styled now, generated when called), and the used range ("A1:FT4516"). ``rendered``: rows
    rendered ahead (:mod:`.ahead`), taken in place of the rows they match."""
    small: dict[int, dict[int, str]] = {}
    numbers: list[tuple[int, int, np.ndarray, int]] = []  # first row, first col, data, xf
    for k, block in enumerate(spec.blocks):
        if isinstance(block, Cells):
            _cells_rows(spec, block, k, styles, date1904, small)
        elif isinstance(block, Numbers):
            data = _numbers_data(spec, block, k)
            if data.size:
                xf = styles.xf("", block.number_format) if block.number_format else 0
                numbers.append((block.row, block.col, data, xf))
        else:
            raise TypeError(f"sheet {spec.name!r} block {k + 1}: expected Cells or Numbers, got {type(block).__name__}")
    # how many Numbers blocks cover each row: a row covered by one alone, and no Cells, goes in bulk
    bounds = sorted({r for r0, _, d, _ in numbers for r in (r0, r0 + d.shape[0])} | set(small) |
                    {r + 1 for r in small})
    lo_row = min([*small, *(r0 for r0, _, _, _ in numbers)], default=0)
    hi_row = max([*small, *(r0 + d.shape[0] - 1 for r0, _, d, _ in numbers)], default=0)
    lo_col = min([*(min(v) for v in small.values() if v), *(c0 for _, c0, _, _ in numbers)], default=0)
    hi_col = max([*(max(v) for v in small.values() if v), *(c0 + d.shape[1] - 1 for _, c0, d, _ in numbers)],
                 default=0)
    used = f"{column_letter(lo_col)}{lo_row}:{column_letter(hi_col)}{hi_row}" if hi_row else "A1"

    units: list[tuple[int, Producer]] = []
    for a, b in zip(bounds, bounds[1:], strict=False):
        covering = [n for n in numbers if n[0] <= a < n[0] + n[2].shape[0]]
        if not covering and a not in small:
            continue
        if covering and a not in small:  # Numbers blocks alone (side by side, as time beside channels)
            lo = min(c0 for _, c0, _, _ in covering)
            width = max(c0 + d.shape[1] for _, c0, d, _ in covering) - lo
            if rendered is not None and not all_refs and rendered.matches(covering, a, b) and rendered.exists():
                units.append(((b - a) * width, rendered.rows))
                continue
            step = max(1, SEGMENT_CELLS // width)
            for s in range(a, b, step):
                units.append((min(step, b - s) * width, partial(_table_rows, covering, s, min(s + step, b), all_refs)))
            continue
        text = []
        for r in range(a, b):  # rows shared by blocks: cell by cell, now
            row = dict(small.get(r, {}))
            for r0, c0, data, xf in covering:
                for j, cell in enumerate(rows_text.row_cells(data[r - r0], r, c0, xf)):
                    if cell:
                        row[c0 + j] = cell
            if row:
                text.append(f'<row r="{r}">' + "".join(row[c] for c in sorted(row)) + "</row>")
        data_bytes = "".join(text).encode()
        units.append((sum(len(small.get(r, ())) for r in range(a, b)), partial(iter, (data_bytes,))))
    return _segments(units), used


def _hyperlinks(spec: SheetSpec) -> etree._Element | None:
    if not spec.links:
        return None
    out = el("hyperlinks")
    for link in spec.links:
        attrs = {"ref": f"{column_letter(link.col)}{link.row}", "location": link.target.lstrip("#")}
        if link.tooltip:
            attrs["tooltip"] = link.tooltip
        out.append(el("hyperlink", attrs))
    return out


def worksheet_xml(spec: SheetSpec, styles: Styles, *, date1904: bool = False, drawing_rid: str | None = None,
                  all_refs: bool = False, rendered: RenderedRows | None = None) -> list[Producer]:
    """The worksheet part of ``spec`` (its drawing relationship ``drawing_rid`` if it has one) as
    segments, each yielding its chunks when called: everything is checked and every style added now;
    the rows are generated when the segments are called, in any order or side by side. ``rendered``:
    its rows rendered ahead, if any (:func:`sheet_rows`)."""
    rows, used = sheet_rows(spec, styles, date1904, all_refs=all_refs, rendered=rendered)
    root = etree.Element(_M + "worksheet", nsmap={None: MAIN_NS, "r": REL_NS})
    if spec.tab_color or spec.page is not None:
        root.append(update_sheet_pr(None, tab_color=spec.tab_color,
                                    fit_to_page=bool(spec.page and (spec.page.fit_width or spec.page.fit_height))))
    root.append(el("dimension", {"ref": used}))
    view = el("sheetView", {"workbookViewId": "0"})
    if spec.freeze is not None:
        view.extend(pane_elements(spec.freeze))
    root.append(el("sheetViews", None, view))
    fmt = {"defaultRowHeight": "15"}
    if spec.default_width is not None:
        fmt["defaultColWidth"] = repr(float(spec.default_width))
    root.append(el("sheetFormatPr", fmt))
    if spec.column_widths:
        root.append(cols_element(spec.column_widths))
    root.append(el("sheetData"))
    links = _hyperlinks(spec)
    if links is not None:
        root.append(links)
    if spec.page is not None:
        root.extend(page_elements(spec.page, spec.row_breaks))
    elif spec.row_breaks:
        root.append(row_breaks_element(spec.row_breaks))
    if drawing_rid is not None:
        root.append(etree.Element(_M + "drawing", {f"{{{REL_NS}}}id": drawing_rid}))
    text = etree.tostring(root, encoding="UTF-8")
    head, _, tail = text.partition(b"<sheetData/>")
    return [partial(iter, (_HEAD + head + b"<sheetData>",)), *rows, partial(iter, (b"</sheetData>" + tail,))]
