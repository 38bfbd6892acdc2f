"""What a run writes into a workbook, said once for both workbook adapters.

The write-back flow (:mod:`kcengine.writeback.flow`) turns test results into a :class:`BookUpdate`:
whole sheets to add or replace (:class:`SheetSpec`: blocks of cells, native charts, pictures, page
set-up, and a hidden mark that tells the writer's sheets from the user's), sheets to remove (a
re-run's stale charts sheet) and single cells to change on existing sheets (:class:`CellUpdate`: the
status columns of the Tests sheet). An adapter renders an update into a book:

* the headless adapter (:mod:`kcengine.writeback.xlsx`) writes the parts of the ``.xlsx`` package
  directly, copies every other part byte for byte, and replaces the file atomically;
* the xlwings adapter (:mod:`kcengine.excel`) writes the same cells into the open book in Excel.

Rows and columns are 1-based, as Excel numbers them. Nothing here knows about K&C: a plan holds
cells, charts and pictures, so each adapter is a renderer and all decisions live in the flow.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

import numpy as np

MARK_NAME = "kcrig_sheet"
"""The hidden, sheet-scoped defined name under which both adapters store a :attr:`SheetSpec.mark`
(a defined name moves with its sheet when the user renames or reorders it; a copied sheet takes it along)."""

CellValue = str | float | int | bool | _dt.datetime | None
"""A cell's value: text, number, truth value, time stamp, or ``None`` for an empty cell."""

Style = Literal["", "header", "unit", "title", "ok", "failed", "running", "note", "link"]
"""The few looks a written cell can have; each adapter maps them onto its own formats.

``header`` bold with a bottom border (header rows), ``unit`` italic (the unit row), ``title`` bold and
larger (a sheet's title line), ``ok``/``failed``/``running`` the status cell's fill (green, red,
amber), ``note`` grey italic (remarks such as a documented default), ``link`` a hyperlink's look.
"""


@dataclass(frozen=True)
class Cells:
    """A rectangle of cells of mixed values (header rows, a metrics table), its top-left at (row, col).

    ``values[i][j]`` goes to (row + i, col + j); rows may be of different lengths. ``styles``, if
    given, has the shape of ``values`` (or one entry per row, applied to the whole row).
    """

    row: int
    col: int
    values: Sequence[Sequence[CellValue]]
    styles: Sequence[Style | Sequence[Style]] = ()
    number_format: str = ""


@dataclass(frozen=True)
class Numbers:
    """A block of float64 samples, its top-left at (row, col): the bulk of a channel sheet.

    NaN is written as an empty cell. Numbers are written so that they read back bit for bit.
    """

    row: int
    col: int
    data: np.ndarray
    number_format: str = ""


@dataclass(frozen=True)
class Link:
    """A hyperlink on the cell (row, col) to a place in the same book, e.g. ``"Metrics!A12"``."""

    row: int
    col: int
    target: str
    tooltip: str = ""


@dataclass(frozen=True)
class Series:
    """One series of a scatter chart: x and y from two columns of a sheet over the same rows."""

    name: str
    sheet: str
    x_col: int
    y_col: int
    first_row: int
    last_row: int

    @property
    def points(self) -> int:
        return self.last_row - self.first_row + 1


@dataclass(frozen=True)
class Chart:
    """A native scatter chart (lines, no markers) that the user can restyle in Excel.

    Anchored with its top-left corner at the cell (row, col), ``width_cm`` × ``height_cm`` in size.
    """

    title: str
    x_title: str
    y_title: str
    series: tuple[Series, ...]
    row: int
    col: int
    width_cm: float = 16.0
    height_cm: float = 9.0


@dataclass(frozen=True)
class Picture:
    """A PNG picture (a matplotlib plot a native chart cannot show well, such as a hysteresis loop)."""

    png: bytes
    row: int
    col: int
    width_px: int
    height_px: int
    description: str = ""


@dataclass(frozen=True)
class PageSetup:
    """How a sheet prints.

    ``fit_width``/``fit_height`` pages wide/tall (0: as many as needed); ``title_rows`` the first and
    last row repeated on every page, ``title_cols`` the same for columns (1-based, inclusive).
    """

    landscape: bool = True
    fit_width: int = 1
    fit_height: int = 0
    title_rows: tuple[int, int] | None = None
    title_cols: tuple[int, int] | None = None
    paper: Literal["A4", "Letter"] = "A4"
    header_text: str = ""
    """Centre of the page header (e.g. the test number and name); the footer shows page k of n."""


@dataclass(frozen=True)
class SheetSpec:
    """A whole sheet, written anew: added after the book's sheets, or replacing the sheet of that name."""

    name: str
    blocks: tuple[Cells | Numbers, ...] = ()
    freeze: tuple[int, int] | None = None
    """The first unfrozen cell (row, col): (6, 2) keeps rows 1-5 and column A in view."""
    column_widths: Mapping[int, float] = field(default_factory=dict)
    """Column number -> width in characters; columns not named keep the default width."""
    default_width: float | None = None
    page: PageSetup | None = None
    charts: tuple[Chart, ...] = ()
    pictures: tuple[Picture, ...] = ()
    links: tuple[Link, ...] = ()
    row_breaks: tuple[int, ...] = ()
    """Rows after which a new printed page starts (the Summary sheet: one page per axle)."""
    tab_color: str = ""
    """RGB hex such as ``"1F77B4"``; empty for none."""
    mark: str = ""
    """A short text stored hidden with the sheet (read back by :meth:`BookAdapter.sheet_marks`), so that
    the writer knows the sheet as its own later even when a user's sheet has the same name; empty: none."""


@dataclass(frozen=True)
class CellUpdate:
    """One cell of an existing sheet set to a value (the Tests sheet's status columns)."""

    sheet: str
    row: int
    col: int
    value: CellValue
    style: Style = ""


@dataclass(frozen=True)
class BookUpdate:
    """Everything one write changes in a book. Adapters remove sheets first, then write sheets, then
    cells, then pages."""

    sheets: tuple[SheetSpec, ...] = ()
    cells: tuple[CellUpdate, ...] = ()
    page_setups: Mapping[str, PageSetup] = field(default_factory=dict)
    """Page set-up for existing sheets (the Tests sheet), by sheet name."""
    column_widths: Mapping[str, Mapping[int, float]] = field(default_factory=dict)
    """Column widths for existing sheets, by sheet name (e.g. the new status columns)."""
    freeze: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    """Frozen panes for existing sheets, by sheet name."""
    removed: tuple[str, ...] = ()
    """Existing sheets to delete, with everything that is only theirs (e.g. a re-run's stale charts
    sheet); a name the book does not have is skipped. Names compare without regard to case, as in Excel."""

    def merged(self, later: BookUpdate) -> BookUpdate:
        """This update followed by ``later``: a sheet or cell written by both takes ``later``'s, and of a
        sheet removed by one and written by the other the later action holds."""
        names = {s.name for s in later.sheets}
        keys = {(c.sheet, c.row, c.col) for c in later.cells}
        gone = {n.casefold() for n in later.removed}
        written = {n.casefold() for n in names}
        return BookUpdate(
            sheets=tuple(s for s in self.sheets if s.name not in names and s.name.casefold() not in gone)
            + later.sheets,
            cells=tuple(c for c in self.cells if (c.sheet, c.row, c.col) not in keys) + later.cells,
            page_setups={**self.page_setups, **later.page_setups},
            column_widths={**self.column_widths, **later.column_widths},
            freeze={**self.freeze, **later.freeze},
            removed=tuple(n for n in self.removed if n.casefold() not in written | gone) + later.removed,
        )


class BookAdapter(Protocol):
    """A workbook the flow reads its tests and settings from and writes its results into.

    The flow calls :meth:`apply` as results arrive (an adapter may show them at once, as Excel does,
    or gather them) and :meth:`commit` once at the end; after a failure it calls :meth:`abandon`,
    which must leave the user's book as it was before the run (headless: byte-identical).
    """

    @property
    def name(self) -> str:
        """What to call the book in messages (its file name)."""
        ...

    @property
    def folder(self) -> Path | None:
        """The book's folder: relative paths in its Settings sheet are taken from here."""
        ...

    def sheet_names(self) -> list[str]:
        """The sheets, in tab order."""
        ...

    def read_values(self, sheet: str, rows: int | None = None) -> list[list[CellValue]]:
        """The sheet's used range from A1, row by row, as saved values (formulas give their results);
        with ``rows``, only its first rows (a look at a sheet's header that need not read its data)."""
        ...

    def selected_rows(self, sheet: str) -> list[int]:
        """The rows the user has selected on ``sheet`` (Excel); headless: empty."""
        ...

    def sheet_marks(self) -> dict[str, str]:
        """Sheet name -> the :attr:`SheetSpec.mark` it was written with, for the sheets that have one."""
        ...

    def apply(self, update: BookUpdate) -> None:
        """Write (or gather) ``update``."""
        ...

    def status(self, text: str) -> None:
        """Show a one-line progress text (Excel's status bar); empty text clears it."""
        ...

    def commit(self) -> Path | None:
        """Finish the write; returns the file written (headless) or ``None`` (a live Excel book)."""
        ...

    def abandon(self) -> None:
        """Drop what was gathered; the user's book stays as it was."""
        ...
