"""The Tests sheet of a book as the write-back flow sees it: the test rows (read by
:class:`kcengine.spec.workbook.TestsSheet`) and where the run columns are (Run, Vehicle, Status,
Ran at, Result file, Message; ``workbooks/src/run_columns.csv``).

An output column the book lacks gets the next free column after the sheet's last header, in the
order of :data:`~kcengine.spec.layout.RUN_COLUMNS`, so a user's own book gains them on its first
write-back and finds them there the next time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..spec.layout import HEADER_ROW, RUN_COLUMNS, TESTS_SHEET, TestSpecError
from ..spec.workbook import TestsSheet
from .plan import CellValue
from .settings import resolve_path
from .xlsx.workbook_xml import column_letter  # not openpyxl's: its import alone costs ~0.15 s

__all__ = ["TestsTable"]


def _norm(text: object) -> str:
    return " ".join(str(text).split()).lower()


class TestsTable:
    """The Tests sheet's values (``rows``, from A1) of the book ``book``.

    :attr:`sheet` the test rows, :attr:`columns` run-column key -> 1-based column (found or added),
    :attr:`added` the keys of the output columns the sheet did not have.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, rows: Sequence[Sequence[CellValue]], book: str) -> None:
        if len(rows) < HEADER_ROW:
            raise TestSpecError(TESTS_SHEET, HEADER_ROW, None, "a header row", "an empty sheet", workbook=book)
        self.rows = rows
        self.sheet = TestsSheet(rows, book)
        header = rows[HEADER_ROW - 1]
        by_header = {_norm(c.header): c.key for c in RUN_COLUMNS.values()}
        self.columns: dict[str, int] = {}
        last = 0
        for j, text in enumerate(header):
            if text is None or str(text).strip() == "":
                continue
            last = j + 1
            key = by_header.get(_norm(text))
            if key is not None:
                self.columns.setdefault(key, j + 1)
        self.added: list[str] = []
        for key, column in RUN_COLUMNS.items():
            if key not in self.columns and column.kind == "output":
                last += 1
                self.columns[key] = last
                self.added.append(key)
        number_col = next(j for j, k in self.sheet.columns.items() if k == "test_no") + 1
        self.test_no_column = number_col
        """The 1-based column of the test numbers."""
        name_col = next((j for j, k in self.sheet.columns.items() if k == "name"), number_col - 1) + 1
        self.name_column = max(name_col, number_col)

    def value(self, row: int, key: str) -> CellValue:
        """The cell of run column ``key`` on ``row`` (None when the sheet has no such column)."""
        col = self.columns.get(key)
        if col is None or key in self.added or row - 1 >= len(self.rows):
            return None
        values = self.rows[row - 1]
        return values[col - 1] if col - 1 < len(values) else None

    def file(self, row: int, key: str, folder: Path | None, what: str) -> Path | None:
        """The file the cell of run column ``key`` on ``row`` names (relative to ``folder``, the book's),
        None when blank; ValueError naming the cell when it names no existing file (``what``: e.g.
        "vehicle file")."""
        raw = self.value(row, key)
        if raw is None or (isinstance(raw, str) and not raw.strip()):
            return None
        cell = f"{TESTS_SHEET}!{column_letter(self.columns[key])}{row}"
        try:
            path = resolve_path(str(raw), folder, f"the {RUN_COLUMNS[key].header} cell {cell}")
        except ValueError as exc:
            raise ValueError(f"cell {cell}: expected {exc}, got {raw!r}") from None
        if not path.is_file():
            raise ValueError(f"cell {cell}: expected an existing {what}, got {raw!r} ({path} does not exist)")
        return path

    @property
    def last_column(self) -> int:
        """The last column with a header, the added output columns included."""
        header = self.rows[HEADER_ROW - 1]
        filled = [j + 1 for j, v in enumerate(header) if v is not None and str(v).strip()]
        return max([*filled, *self.columns.values()])
