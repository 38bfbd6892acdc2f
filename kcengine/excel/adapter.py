"""The xlwings workbook adapter: a :class:`~kcengine.writeback.plan.BookUpdate` rendered into a live book.

:class:`XlwingsBook` is the :class:`~kcengine.writeback.plan.BookAdapter` of the Excel add-in. It writes
each update at once (Excel shows results as they arrive), each block of cells as one range
(``range.value = rows``), so a channel sheet of 4500 × 40 samples is one call into Excel. Styles become
fonts, fills and borders, again one range per run of equal style. Features that only Excel's COM
object model has are rendered only where the engine has them: :mod:`kcengine.excel.features` is the
one place that decides.

A sheet written again (a re-run's ``T4.1``) is cleared and rewritten in place, so it keeps its
position in the tab order and other sheets' formulas that refer to it keep working (never
``T4.1 (2)``). Until :meth:`XlwingsBook.commit` a hidden copy keeps the old version, so that
:meth:`XlwingsBook.abandon` can put the book back: it deletes the sheets this run added, copies the
old cells back into the sheets it rewrote and writes back the values of the cells it changed. A
sheet the run removes is hidden under a backup name until the commit deletes it (Excel's "delete
this sheet?" alert off), so that abandon can give it back its name. (Not
restored: charts and pictures of a rewritten sheet, and cell formats the run changed on existing
sheets, such as a status cell's fill. Through the remote engine, a sheet's charts are the ones the
client reports: xlwings' VBA client reports none, so there a re-run does not delete old charts.)

Only xlwings' BSD-licensed core is used; ``xlwings`` is imported by the caller, never here.
"""

from __future__ import annotations

import datetime as _dt
import os
import re
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kcengine.errors import KcrigError
from kcengine.excel.features import EngineFeatures
from kcengine.writeback.plan import (
    MARK_NAME,
    BookUpdate,
    Cells,
    CellUpdate,
    CellValue,
    Chart,
    Numbers,
    PageSetup,
    Picture,
    SheetSpec,
    Style,
)

if TYPE_CHECKING:
    import xlwings as xw

__all__ = ["STYLE_FORMATS", "CellFormat", "XlwingsBook"]

POINTS_PER_CM = 72.0 / 2.54
POINTS_PER_PIXEL = 0.75
"""Excel's 96 dpi screen pixel in points."""

_BACKUP_PREFIX = "~kcrig "
"""The name of a rewritten sheet's hidden copy until the run is committed (Excel allows 31 characters)."""


@dataclass(frozen=True)
class CellFormat:
    """How a :data:`~kcengine.writeback.plan.Style` looks in Excel."""

    bold: bool = False
    italic: bool = False
    size: float | None = None
    font_color: str = ""
    fill: str = ""
    bottom_border: bool = False


STYLE_FORMATS: dict[Style, CellFormat] = {
    "header": CellFormat(bold=True, bottom_border=True),
    "unit": CellFormat(italic=True),
    "title": CellFormat(bold=True, size=14.0),
    "ok": CellFormat(fill="#C6EFCE"),
    "failed": CellFormat(fill="#FFC7CE"),
    "running": CellFormat(fill="#FFEB9C"),
    "note": CellFormat(italic=True, font_color="#808080"),
    "link": CellFormat(font_color="#0563C1"),
}
"""The plan's styles as Excel formats (fills as Excel's own good/bad/neutral colours)."""

# Excel's COM constants (XlPageOrientation, XlPaperSize); named here so the numbers say what they are.
_XL_LANDSCAPE, _XL_PORTRAIT = 2, 1
_XL_PAPER = {"A4": 9, "Letter": 1}


class XlwingsBook:
    """A live Excel book (an ``xlwings.Book``) as a :class:`~kcengine.writeback.plan.BookAdapter`.

    ``apply`` renders at once; ``commit`` deletes the hidden copies of the sheets the run rewrote and
    clears the status bar (the user saves the book, as with any edit in Excel); ``abandon`` undoes the run (see the
    module's docstring). Reads come from the book as it is in Excel (through the remote engine: as the
    client sent it, without this run's writes).
    """

    def __init__(self, book: xw.Book) -> None:
        self._book = book
        self.features = EngineFeatures.of(book)
        self._added: list[str] = []
        self._backups: list[tuple[str, str]] = []
        """(name, name of its hidden copy) of each sheet rewritten in place, in the order rewritten."""
        self._removed: list[tuple[str, str]] = []
        """(name, the hidden name it waits under for the commit) of each sheet removed, in order."""
        self._old_values: dict[tuple[str, int, int], CellValue] = {}
        self._values_cache: dict[str, list[list[CellValue]]] = {}
        self._active: str | None = None
        """The sheet the user was on when the run's first update came."""

    # -- reading --------------------------------------------------------------------------------

    @property
    def book(self) -> xw.Book:
        """The xlwings book written into."""
        return self._book

    @property
    def name(self) -> str:
        return self._book.name

    @property
    def folder(self) -> Path | None:
        """The folder of a saved book; ``None`` for a new, unsaved book (its fullname is no path)."""
        full = Path(self._book.fullname)
        if full.is_absolute() and full.parent.is_dir():
            return full.parent
        return None

    def sheet_names(self) -> list[str]:
        return [sheet.name for sheet in self._book.sheets]

    def read_values(self, sheet: str, rows: int | None = None) -> list[list[CellValue]]:
        """The used range of ``sheet`` from A1, row by row (every row as long as the widest); with
        ``rows``, only its first rows."""
        sh = self._sheet(sheet)
        last = sh.used_range.last_cell
        values = sh.range((1, 1), (min(last.row, rows or last.row), last.column)).options(ndim=2).value
        return [[_read_cell(v) for v in row] for row in values]

    def selected_rows(self, sheet: str) -> list[int]:
        """The rows of the selection when ``sheet`` is the active sheet (every area), else empty.

        A selection of whole columns names no rows; whole rows beyond the used range are dropped.
        """
        if self._book.sheets.active.name.casefold() != sheet.casefold():
            return []
        address = self._selection_address()
        if not address:
            return []
        last = self._sheet(sheet).used_range.last_cell.row
        rows: set[int] = set()
        for first, final in _rows_of_address(address):
            rows.update(range(first, min(final, last) + 1))
        return sorted(rows)

    def sheet_marks(self) -> dict[str, str]:
        """Sheet name -> its mark: the text of its sheet-scoped name :data:`~kcengine.writeback.plan.MARK_NAME`."""
        marks = {}
        for sheet in self._book.sheets:
            for name in sheet.names:
                if name.name.split("!")[-1].casefold() != MARK_NAME.casefold():
                    continue
                text = str(name.refers_to or "").lstrip("=").strip()
                if len(text) >= 2 and text[0] == text[-1] == '"':
                    marks[sheet.name] = text[1:-1].replace('""', '"')
        return marks

    # -- writing --------------------------------------------------------------------------------

    def apply(self, update: BookUpdate) -> None:
        """Render ``update`` now: sheets, then cells, then the set-up of existing sheets."""
        if self._active is None:
            self._active = self._book.sheets.active.name
        app = self._book.app
        if self.features.screen_updating:
            app.screen_updating = False  # Excel redraws once per update, not once per range
        try:
            for name in update.removed:
                self._remove(name)
            for spec in update.sheets:
                self._write_sheet(spec)
            for cell in update.cells:
                self._write_cell(cell)
            for name, widths in update.column_widths.items():
                self._column_widths(self._sheet(name), widths)
            for name, first_free in update.freeze.items():
                self._freeze(self._sheet(name), first_free)
            for name, page in update.page_setups.items():
                self._page_setup(self._sheet(name), page)
        finally:
            if self.features.screen_updating:
                app.screen_updating = True

    def status(self, text: str) -> None:
        """Excel's status bar shows ``text`` (empty: Excel's own again); skipped where there is none."""
        if self.features.status_bar:
            self._book.app.status_bar = text if text else False

    def commit(self) -> Path | None:
        """Delete the hidden copies of the rewritten sheets and go back to the sheet the user was on
        (the Tests sheet, with its new status cells); the book stays open and unsaved, as after any edit."""
        with self._no_alerts():
            for _, backup in self._backups + self._removed:
                self._sheet(backup).delete()
        self._back_to_active()
        self._forget()
        self.status("")
        return None

    def abandon(self) -> None:
        """Put the book back as it was before the run (values; see the module's docstring)."""
        for name in reversed(self._added):
            if self._find(name) is not None:
                self._sheet(name).delete()
        for name, hidden in reversed(self._removed):
            sheet = self._sheet(hidden)
            sheet.name = name
            sheet.visible = True
        for name, backup in reversed(self._backups):
            sheet, copy = self._sheet(name), self._sheet(backup)
            self._clear(sheet)
            copy.cells.copy(sheet.cells)  # cells, formulas, formats (and, in Excel, column widths)
            copy.delete()
        for (sheet, row, col), value in self._old_values.items():
            if self._find(sheet) is not None:
                self._sheet(sheet).range((row, col)).value = value
        self._back_to_active()
        self._forget()
        self.status("")

    # -- sheets ---------------------------------------------------------------------------------

    def _remove(self, name: str) -> None:
        """Take the sheet ``name`` out of the book (see the module's docstring); none of that name: nothing."""
        sheet = self._find(name)
        if sheet is None:
            return
        added = next((n for n in self._added if n.casefold() == name.casefold()), None)
        if added is not None:  # this run's own: nothing to give back
            self._added.remove(added)
            with self._no_alerts():
                sheet.delete()
            return
        original = sheet.name
        hidden = self._backup_name()
        sheet.visible = False
        sheet.name = hidden
        self._removed.append((original, hidden))

    def _no_alerts(self) -> _Alerts:
        """``with``: Excel's alerts off (its question before a sheet is deleted), on again after."""
        return _Alerts(self._book.app if self.features.display_alerts else None)

    def _mark(self, sheet: xw.Sheet, mark: str) -> None:
        """Store ``mark`` as the sheet's own hidden name (the user does not see it in the Name Manager)."""
        if not mark:
            return
        name = sheet.names.add(MARK_NAME, '="' + mark.replace('"', '""') + '"')
        if self.features.com:
            name.api.Visible = False

    def _write_sheet(self, spec: SheetSpec) -> None:
        sheet = self._place(spec.name)
        values: dict[tuple[int, int], CellValue] = {}
        for block in spec.blocks:
            if isinstance(block, Numbers):
                self._write_numbers(sheet, block)
            else:
                self._write_cells(sheet, block)
                values.update(_cell_map(block))
        for link in spec.links:
            text = values.get((link.row, link.col))
            sheet.range((link.row, link.col)).add_hyperlink(
                f"#{link.target}", str(text) if text is not None else link.target, link.tooltip or link.target
            )
            self._format(sheet.range((link.row, link.col)), STYLE_FORMATS["link"])
        self._column_widths(sheet, spec.column_widths)
        if spec.default_width is not None and self.features.com:
            sheet.api.StandardWidth = spec.default_width
        if spec.freeze is not None:
            self._freeze(sheet, spec.freeze)
        for chart in spec.charts:
            self._chart(sheet, chart)
        for picture in spec.pictures:
            self._picture(sheet, picture)
        if spec.page is not None:
            self._page_setup(sheet, spec.page)
        self._mark(sheet, spec.mark)
        if self.features.com:
            for row in spec.row_breaks:
                sheet.api.HPageBreaks.Add(Before=sheet.range((row + 1, 1)).api)
            if spec.tab_color:
                sheet.api.Tab.Color = _bgr(spec.tab_color)

    def _place(self, name: str) -> xw.Sheet:
        """An empty sheet called ``name``: the old one of that name cleared in place, else a new one
        after the last sheet. Clearing in place (not delete and add) keeps the sheet's position and
        the formulas of other sheets that refer to it; a hidden copy keeps the old one for abandon."""
        sheets = self._book.sheets
        old = self._find(name)
        if old is None:
            sheet = sheets.add(name, after=sheets[len(sheets) - 1])
            self._added.append(name)
            return sheet
        written = {n.casefold() for n in self._added} | {n.casefold() for n, _ in self._backups}
        if name.casefold() not in written:  # the user's version, before this run: keep a copy
            backup = old.copy(after=old, name=self._backup_name())
            backup.visible = False
            self._backups.append((old.name, backup.name))
        self._clear(old)
        return old

    def _clear(self, sheet: xw.Sheet) -> None:
        """Empty ``sheet``: cells and their formats, charts, pictures, frozen panes, page breaks."""
        sheet.clear()
        for chart in reversed(list(sheet.charts)):
            chart.delete()
        for picture in reversed(list(sheet.pictures)):
            picture.delete()
        if self.features.freeze_panes:
            sheet.freeze_panes.unfreeze()
        if self.features.com:
            sheet.activate()
            self._book.app.api.ActiveWindow.FreezePanes = False
            sheet.api.ResetAllPageBreaks()
            sheet.api.Cells.ColumnWidth = sheet.api.StandardWidth

    def _backup_name(self) -> str:
        taken = {n.casefold() for n in self.sheet_names()}
        k = 1
        while f"{_BACKUP_PREFIX}{k}".casefold() in taken:
            k += 1
        return f"{_BACKUP_PREFIX}{k}"

    def _write_cells(self, sheet: xw.Sheet, block: Cells) -> None:
        width = max((len(row) for row in block.values), default=0)
        if width == 0:
            return
        # one rectangle for the whole block: rows padded with empty cells (a new sheet's cells are empty)
        rows = [[_write_cell(v) for v in row] + [None] * (width - len(row)) for row in block.values]
        target = sheet.range((block.row, block.col)).resize(len(rows), width)
        target.value = rows
        if block.number_format:
            target.number_format = block.number_format
        for (r0, c0, r1, c1), style in _style_rectangles(block, width):
            self._format(sheet.range((r0, c0), (r1, c1)), STYLE_FORMATS[style])

    def _write_numbers(self, sheet: xw.Sheet, block: Numbers) -> None:
        data = np.asarray(block.data, dtype=np.float64)
        if data.ndim == 1:
            data = data.reshape(-1, 1)
        if data.size == 0:
            return
        target = sheet.range((block.row, block.col)).resize(*data.shape)
        target.value = data  # one call for the block; xlwings writes NaN as an empty cell
        if block.number_format:
            target.number_format = block.number_format

    def _write_cell(self, cell: CellUpdate) -> None:
        key = (cell.sheet, cell.row, cell.col)
        if key not in self._old_values and cell.sheet not in self._added:
            self._old_values[key] = self._saved_value(cell.sheet, cell.row, cell.col)
        target = self._sheet(cell.sheet).range((cell.row, cell.col))
        target.value = _write_cell(cell.value)
        if cell.style:
            self._format(target, STYLE_FORMATS[cell.style])

    def _saved_value(self, sheet: str, row: int, col: int) -> CellValue:
        values = self._values_cache.get(sheet)
        if values is None:
            values = self._values_cache[sheet] = self.read_values(sheet)
        if row <= len(values) and col <= len(values[row - 1]):
            return values[row - 1][col - 1]
        return None

    # -- formats and set-up ---------------------------------------------------------------------

    @staticmethod
    def _format(target: xw.Range, fmt: CellFormat) -> None:
        font = target.font
        if fmt.bold:
            font.bold = True
        if fmt.italic:
            font.italic = True
        if fmt.size is not None:
            font.size = fmt.size
        if fmt.font_color:
            font.color = fmt.font_color
        if fmt.fill:
            target.color = fmt.fill
        if fmt.bottom_border:
            edge = target.borders["edge_bottom"]
            edge.line_style = "continuous"
            edge.weight = "thin"

    @staticmethod
    def _column_widths(sheet: xw.Sheet, widths: Any) -> None:
        for col, width in sorted(widths.items()):
            sheet.range((1, col)).column_width = width

    def _freeze(self, sheet: xw.Sheet, first_free: tuple[int, int]) -> None:
        row, col = first_free
        if self.features.freeze_panes:
            sheet.freeze_panes.freeze_at(sheet.range((row, col)))
        elif self.features.com:
            sheet.activate()
            window = self._book.app.api.ActiveWindow
            window.FreezePanes = False
            window.ScrollRow, window.ScrollColumn = 1, 1
            window.SplitRow, window.SplitColumn = row - 1, col - 1
            window.FreezePanes = True

    def _page_setup(self, sheet: xw.Sheet, page: PageSetup) -> None:
        if not self.features.com:
            return
        app = self._book.app.api
        app.PrintCommunication = False  # else each property below waits for the printer driver
        try:
            ps = sheet.api.PageSetup
            ps.Orientation = _XL_LANDSCAPE if page.landscape else _XL_PORTRAIT
            ps.PaperSize = _XL_PAPER[page.paper]
            ps.Zoom = False  # fit to pages instead of a scale
            ps.FitToPagesWide = page.fit_width or False
            ps.FitToPagesTall = page.fit_height or False
            if page.title_rows is not None:
                ps.PrintTitleRows = f"${page.title_rows[0]}:${page.title_rows[1]}"
            if page.title_cols is not None:
                ps.PrintTitleColumns = f"${_col_letter(page.title_cols[0])}:${_col_letter(page.title_cols[1])}"
            ps.CenterHeader = page.header_text.replace("&", "&&")  # & starts a code in Excel's header
            ps.CenterFooter = "Page &P of &N"
        finally:
            app.PrintCommunication = True

    def _chart(self, sheet: xw.Sheet, spec: Chart) -> None:
        if not spec.series:
            return
        first = spec.series[0]
        chart = sheet.charts.add(
            chart_type="xy_scatter_lines_no_markers",
            source=self._column(first.sheet, first.y_col, first.first_row, first.last_row),
            anchor=sheet.range((spec.row, spec.col)),
            width=spec.width_cm * POINTS_PER_CM,
            height=spec.height_cm * POINTS_PER_CM,
        )
        chart.set_x_axis_values(self._column(first.sheet, first.x_col, first.first_row, first.last_row))
        chart.title = spec.title
        chart.category_axis.title = spec.x_title
        chart.value_axis.title = spec.y_title
        if not self.features.com:
            return
        collection = chart.api[1].SeriesCollection()
        collection(1).Name = first.name
        for series in spec.series[1:]:
            added = collection.NewSeries()
            added.Name = series.name
            added.XValues = self._column(series.sheet, series.x_col, series.first_row, series.last_row).api
            added.Values = self._column(series.sheet, series.y_col, series.first_row, series.last_row).api

    def _column(self, sheet: str, col: int, first_row: int, last_row: int) -> xw.Range:
        return self._sheet(sheet).range((first_row, col), (last_row, col))

    @staticmethod
    def _picture(sheet: xw.Sheet, picture: Picture) -> None:
        # xlwings takes a picture from a file: a temporary one, removed once Excel has read it
        handle, path = tempfile.mkstemp(suffix=".png", prefix="kcrig-")
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(picture.png)
            added = sheet.pictures.add(
                path,
                anchor=sheet.range((picture.row, picture.col)),
                width=picture.width_px * POINTS_PER_PIXEL,
                height=picture.height_px * POINTS_PER_PIXEL,
            )
            # the remote engine ignores the size given to add(); set it on the picture on every engine
            added.width = picture.width_px * POINTS_PER_PIXEL
            added.height = picture.height_px * POINTS_PER_PIXEL
        finally:
            os.unlink(path)

    # -- helpers --------------------------------------------------------------------------------

    def _find(self, name: str) -> xw.Sheet | None:
        for sheet in self._book.sheets:
            if sheet.name.casefold() == name.casefold():
                return sheet
        return None

    def _sheet(self, name: str) -> xw.Sheet:
        sheet = self._find(name)
        if sheet is None:
            raise KcrigError(f"workbook '{self.name}': no sheet '{name}' (sheets: {', '.join(self.sheet_names())})")
        return sheet

    def _selection_address(self) -> str:
        if self.features.selection_areas == "json":
            return self._book.api["book"].get("selection") or ""
        selection = self._book.app.selection
        return selection.address if selection is not None else ""

    def _back_to_active(self) -> None:
        if self._active is not None and self._find(self._active) is not None:
            self._sheet(self._active).activate()

    def _forget(self) -> None:
        self._active = None
        self._added.clear()
        self._backups.clear()
        self._removed.clear()
        self._old_values.clear()
        self._values_cache.clear()


class _Alerts:
    """Excel's alerts switched off for a ``with`` block (``app`` None: an engine without alerts)."""

    def __init__(self, app: Any) -> None:
        self.app = app
        self.before = True

    def __enter__(self) -> _Alerts:
        if self.app is not None:
            self.before = self.app.display_alerts
            self.app.display_alerts = False
        return self

    def __exit__(self, *exc: object) -> None:
        if self.app is not None:
            self.app.display_alerts = self.before


def _read_cell(value: Any) -> CellValue:
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
        # Excel holds every number as a double; whole numbers read back as int, as from the file
        return int(value)
    return value


def _write_cell(value: CellValue) -> Any:
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, _dt.datetime):
        return value.replace(tzinfo=None)
    return value


def _cell_map(block: Cells) -> dict[tuple[int, int], CellValue]:
    return {
        (block.row + i, block.col + j): v for i, row in enumerate(block.values) for j, v in enumerate(row)
    }


def _row_styles(block: Cells, width: int) -> Iterator[tuple[int, list[Style]]]:
    for i, entry in enumerate(block.styles):
        if i >= len(block.values):
            break
        if isinstance(entry, str):
            yield i, [entry] * len(block.values[i])
        else:
            yield i, list(entry)[:width]


def _style_rectangles(block: Cells, width: int) -> list[tuple[tuple[int, int, int, int], Style]]:
    """The block's styled cells as few rectangles: runs of one style in a row, stacked over rows."""
    done: list[tuple[tuple[int, int, int, int], Style]] = []
    open_runs: dict[tuple[int, int, Style], int] = {}  # (first col, last col, style) -> first row
    last_row = -1
    for i, styles in _row_styles(block, width):
        runs: set[tuple[int, int, Style]] = set()
        j = 0
        while j < len(styles):
            k = j
            while k + 1 < len(styles) and styles[k + 1] == styles[j]:
                k += 1
            if styles[j]:
                runs.add((block.col + j, block.col + k, styles[j]))
            j = k + 1
        row = block.row + i
        for run, first in list(open_runs.items()):
            if run not in runs or row != last_row + 1:
                done.append(((first, run[0], last_row, run[1]), run[2]))
                del open_runs[run]
        for run in runs:
            open_runs.setdefault(run, row)
        last_row = row
    done.extend(((first, run[0], last_row, run[1]), run[2]) for run, first in open_runs.items())
    return done


_AREA = re.compile(r"^\$?([A-Z]{0,3})\$?(\d*)(?::\$?([A-Z]{0,3})\$?(\d*))?$")


def _rows_of_address(address: str) -> list[tuple[int, int]]:
    """The row spans of an A1 address of one or more areas (``"A3:C4,A7"``, ``"$5:$6"``).

    An area of whole columns (``"B:B"``) names no rows and gives nothing.
    """
    spans = []
    for area in address.split("!")[-1].split(","):
        match = _AREA.match(area.strip().upper())
        if match is None:
            continue
        first, last = match.group(2), match.group(4) if match.group(3) is not None else match.group(2)
        if not first or not last:
            continue
        spans.append((min(int(first), int(last)), max(int(first), int(last))))
    return spans


def _col_letter(col: int) -> str:
    letters = ""
    while col:
        col, rem = divmod(col - 1, 26)
        letters = chr(65 + rem) + letters
    return letters


def _bgr(rgb_hex: str) -> int:
    """Excel's colour number (0xBBGGRR) of an ``RRGGBB`` hex text."""
    value = int(rgb_hex.lstrip("#"), 16)
    return ((value & 0xFF) << 16) | (value & 0xFF00) | (value >> 16)

