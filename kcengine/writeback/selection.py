"""Which rows of the Tests sheet a run takes: the test numbers asked for, else the rows the user has
selected (Excel's "Run selected rows"), else the rows marked in the Run column, else every row."""

from __future__ import annotations

from collections.abc import Sequence

from ..spec.layout import COLUMNS, TESTS_SHEET, TestSpecError
from .tests_table import TestsTable

__all__ = ["MARKS", "choose_rows", "is_marked"]

MARKS = ("x", "true", "1", "yes")
"""What marks a row in the Run column (case does not matter; TRUE may be a truth-value cell)."""


def is_marked(value: object) -> bool:
    """Whether a Run cell marks its row."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return value == 1
    return isinstance(value, str) and value.strip().lower() in MARKS


def choose_rows(
    table: TestsTable,
    tests: Sequence[str] | None = None,
    selected: Sequence[int] = (),
    use_selection: bool = False,
) -> list[tuple[str, int]]:
    """(test number, row) of the rows to run, in the order given (``tests``) or in row order.

    ``tests``: these test numbers (an unknown one raises :class:`TestSpecError` listing the valid
    ones). ``use_selection``: the test rows among ``selected`` (an error when none is a test row).
    Otherwise the rows whose Run cell holds x, TRUE, 1 or yes; with none marked (or no Run
    column) every test row.
    """
    numbers = table.sheet.numbers
    if tests is not None:
        out = []
        for raw in tests:
            number = str(raw).strip()
            if number not in numbers:
                raise TestSpecError(
                    TESTS_SHEET, None, COLUMNS["test_no"].heading,
                    "one of the test numbers of the workbook: " + ", ".join(numbers), repr(number),
                    workbook=table.sheet.name, choices=list(numbers),
                )
            out.append((number, numbers[number]))
        return out
    rows = sorted(numbers.items(), key=lambda item: item[1])
    if use_selection:
        chosen = set(selected)
        picked = [(n, r) for n, r in rows if r in chosen]
        if not picked:
            raise TestSpecError(
                TESTS_SHEET, None, None, "a selection that covers at least one test row",
                "rows " + ", ".join(map(str, sorted(chosen))) if chosen else "no selection",
                workbook=table.sheet.name,
            )
        return picked
    marked = [(n, r) for n, r in rows if is_marked(table.value(r, "run"))]
    return marked or rows

