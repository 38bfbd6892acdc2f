"""The run columns on the Tests sheet: Status (ok / failed / running), Ran at, Result file and
Message on each test row, headers added where the book lacks them, and the sheet's page set-up.

The Tests sheet prints landscape, a few pages wide at a readable size (:func:`tests_pages_wide`:
its ~70 columns on one page would be unreadable), with the header row and the columns from the test
number to the test name repeated on every page, its header and those columns frozen.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from ..spec.layout import FIRST_ROW, HEADER_ROW, RUN_COLUMNS, TESTS_SHEET, tests_pages_wide
from .plan import BookUpdate, CellUpdate, PageSetup
from .tests_table import TestsTable

__all__ = ["status_cells", "tests_sheet_layout"]


def _shown_path(path: Path | None, folder: Path | None) -> str:
    if path is None:
        return ""
    if folder is not None:
        try:
            return str(path.resolve().relative_to(folder.resolve()))
        except ValueError:
            pass
    return str(path)


def status_cells(
    table: TestsTable,
    row: int,
    status: str,
    ran_at: _dt.datetime | None = None,
    result_file: Path | None = None,
    message: str = "",
    folder: Path | None = None,
) -> BookUpdate:
    """The run columns of ``row`` for ``status`` (``running``: Ran at, Result file and Message cleared)."""
    c = table.columns
    cells = [
        CellUpdate(TESTS_SHEET, row, c["status"], status, status if status in ("ok", "failed", "running") else ""),
        CellUpdate(TESTS_SHEET, row, c["ran_at"], ran_at),
        CellUpdate(TESTS_SHEET, row, c["result_file"], _shown_path(result_file, folder) or None),
        CellUpdate(TESTS_SHEET, row, c["message"], " ".join(message.split()) or None),
    ]
    return BookUpdate(cells=tuple(cells))


def tests_sheet_layout(table: TestsTable) -> BookUpdate:
    """The headers of added output columns, their widths, the frozen header and the page set-up."""
    cells = tuple(CellUpdate(TESTS_SHEET, HEADER_ROW, table.columns[key], RUN_COLUMNS[key].header, "header")
                  for key in table.added)
    widths = {table.columns[key]: RUN_COLUMNS[key].width for key in table.columns}
    first, last = table.test_no_column, table.name_column
    wide = tests_pages_wide(max(table.columns.values()), last - first + 1)
    page = PageSetup(landscape=True, fit_width=wide, fit_height=0, title_rows=(HEADER_ROW, HEADER_ROW),
                     title_cols=(first, last), header_text="K&C test specification")
    return BookUpdate(cells=cells, page_setups={TESTS_SHEET: page}, column_widths={TESTS_SHEET: widths},
                      freeze={TESTS_SHEET: (FIRST_ROW, last + 1)})
