"""Reading tests: the Tests sheet of a KC_TestSpec workbook (or its text source) as :class:`KCTest` objects.

::

    from kcengine import CreateKCTest, list_tests

    list_tests()                    # test number -> name, in row order
    test = CreateKCTest("3.3.1")    # one row, validated

Every cell is taken as written: a required cell left blank, a formula without a saved value, a
header cell left blank over a column with data, all raise :class:`TestSpecError` naming the sheet,
row, column and cell; an optional cell left blank takes the default the Columns sheet documents,
and the test records that it did (:attr:`KCTest.defaults_used`, in the result's metadata).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .kctest import KCTest
from .layout import (
    COLUMNS,
    COLUMNS_SHEET,
    FIRST_ROW,
    HEADER_ROW,
    SOURCE_DIR,
    TESTS_SHEET,
    TestSpecError,
    _blank,
    _number_text,
    _read_csv_rows,
    _safe_text,
    _show,
    default_workbook,
)

__all__ = ["CreateKCTest", "list_tests", "read_source_tests", "read_tests"]


# ---------------------------------------------------------------------------------------------- reading
def _open_tests_sheet(workbook: str | os.PathLike[str] | None):
    from openpyxl import load_workbook

    path = Path(workbook) if workbook is not None else default_workbook()
    name = str(path)
    if not path.is_file():
        raise TestSpecError(None, None, None, "an existing .xlsx workbook", "no such file", workbook=name)
    try:
        wb = load_workbook(path, read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises zipfile / KeyError / InvalidFileException
        raise TestSpecError(
            None, None, None, "an .xlsx workbook", f"{type(exc).__name__}: {exc}", workbook=name
        ) from None
    if TESTS_SHEET not in wb.sheetnames:
        wb.close()
        raise TestSpecError(
            None,
            None,
            None,
            f"a sheet named '{TESTS_SHEET}'",
            "sheets " + ", ".join(repr(s) for s in wb.sheetnames),
            workbook=name,
        )
    return wb, wb[TESTS_SHEET], name


_EXCEL_ERRORS = ("#NULL!", "#DIV/0!", "#VALUE!", "#REF!", "#NAME?", "#NUM!", "#N/A", "#SPILL!", "#CALC!")
_MAIN_NS = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"


def _damaged(name: str, exc: BaseException) -> TestSpecError:
    return TestSpecError(
        TESTS_SHEET, None, None, "a readable sheet (its XML in the .xlsx file is damaged)",
        f"{type(exc).__name__}: {exc}", workbook=name,
    )


def _read_rows(ws: Any, name: str) -> list[tuple[Any, ...]]:
    try:
        return [tuple(r) for r in ws.iter_rows(values_only=True)]
    except Exception as exc:  # noqa: BLE001 -- damaged XML: ParseError, ValueError, KeyError, ... from openpyxl
        raise _damaged(name, exc) from None


def _valueless_cells(path: Path, member: str | None, name: str) -> dict[str, str]:
    """Cells whose value openpyxl reads as blank although the cell is not empty: cell reference ->
    ``"formula"`` (a formula saved without its value: written by a program, never recalculated) or
    ``"number"`` (an empty number: how NaN and infinity are written, which Excel cannot hold)."""
    if member is None:
        return {}
    out: dict[str, str] = {}
    try:
        with zipfile.ZipFile(path) as archive, archive.open(member) as f:
            for _, element in ET.iterparse(f):
                if element.tag != _MAIN_NS + "c":
                    continue
                formula = element.find(_MAIN_NS + "f")
                value = element.find(_MAIN_NS + "v")
                empty = value is None or not (value.text or "").strip()
                if formula is not None and (value is None or (empty and element.get("t") != "str")):
                    out[element.get("r", "")] = "formula"
                elif formula is None and value is not None and empty and element.get("t", "n") == "n":
                    out[element.get("r", "")] = "number"
                element.clear()
    except (ET.ParseError, zipfile.BadZipFile, KeyError, OSError) as exc:
        raise _damaged(name, exc) from None
    return out


def _cell_problem(raw: Any, kind: str | None) -> tuple[str, str] | None:
    """Why a cell's value cannot be used as it reads: (expected, got), or None."""
    if kind == "formula":
        return ("a value; open the workbook in Excel, recalculate (F9) and save it, so that the formula's "
                "result is stored", "a formula saved without its result")
    if kind == "number":
        return "a finite number or a blank cell", "an empty number (how NaN or infinity is written)"
    if isinstance(raw, str) and raw.strip().upper() in _EXCEL_ERRORS:
        return "a value", f"the Excel error {raw.strip()}"
    return None


def _header_map(rows: list[tuple[Any, ...]], name: str) -> dict[int, str]:
    """Column index (0-based) -> column key, from the header row."""
    from openpyxl.utils import get_column_letter

    by_heading = {_norm(spec.heading): key for key, spec in COLUMNS.items()}
    by_heading.update({_norm(spec.header): key for key, spec in COLUMNS.items()})
    header = rows[HEADER_ROW - 1] if len(rows) >= HEADER_ROW else ()
    out: dict[int, str] = {}
    for j, text in enumerate(header):
        letter = get_column_letter(j + 1)
        if text is None or str(text).strip() == "":
            filled = next((i + 1 for i in range(FIRST_ROW - 1, len(rows))
                           if j < len(rows[i]) and not _blank(rows[i][j])), None)
            if filled is not None:  # a header left blank would drop the column's values unseen
                raise TestSpecError(
                    TESTS_SHEET,
                    HEADER_ROW,
                    None,
                    f"a column header over column {letter}, which holds data (cell {letter}{filled})",
                    "a blank cell",
                    workbook=name,
                    cell=f"{letter}{HEADER_ROW}",
                )
            continue
        key = by_heading.get(_norm(str(text)))
        if key is None:
            raise TestSpecError(
                TESTS_SHEET,
                HEADER_ROW,
                str(text),
                f"a column header of the '{COLUMNS_SHEET}' sheet",
                repr(text),
                workbook=name,
                cell=f"{letter}{HEADER_ROW}",
            )
        if key in out.values():
            raise TestSpecError(
                TESTS_SHEET,
                HEADER_ROW,
                str(text),
                "each column once",
                f"a second '{COLUMNS[key].heading}' column",
                workbook=name,
                cell=f"{letter}{HEADER_ROW}",
            )
        out[j] = key
    if "test_no" not in out.values():
        raise TestSpecError(
            TESTS_SHEET,
            HEADER_ROW,
            COLUMNS["test_no"].heading,
            f"a '{COLUMNS['test_no'].heading}' column",
            "none",
            workbook=name,
        )
    return out


def _norm(text: str) -> str:
    return " ".join(text.split()).lower()


class _Sheet:
    """The Tests sheet read once: rows, header map and the test number of each row."""

    def __init__(self, workbook: str | os.PathLike[str] | None) -> None:
        from openpyxl.utils import get_column_letter

        wb, ws, self.name = _open_tests_sheet(workbook)
        try:
            self.rows = _read_rows(ws, self.name)
            member = getattr(ws, "_worksheet_path", None)  # the sheet's part in the archive
        finally:
            wb.close()
        self.valueless = _valueless_cells(Path(self.name), member, self.name)
        for ref, kind in self.valueless.items():
            if ref.endswith(str(HEADER_ROW)) and ref[: -len(str(HEADER_ROW))].isalpha():
                expected, got = _cell_problem(None, kind) or ("", "")
                raise TestSpecError(TESTS_SHEET, HEADER_ROW, None, expected, got, workbook=self.name, cell=ref)
        self.columns = _header_map(self.rows, self.name)
        self.letters = {key: get_column_letter(j + 1) for j, key in self.columns.items()}
        no_col = next(j for j, k in self.columns.items() if k == "test_no")
        spec = COLUMNS["test_no"]
        self.numbers: dict[str, int] = {}  # test number -> row (1-based)
        for i in range(FIRST_ROW - 1, len(self.rows)):
            row = self.rows[i]
            if all(v is None or (isinstance(v, str) and not v.strip()) for v in row):
                continue
            rowno = i + 1
            raw = row[no_col] if no_col < len(row) else None
            cell = f"{self.letters['test_no']}{rowno}"
            problem = _cell_problem(raw, self.valueless.get(cell))
            if problem is not None:
                raise TestSpecError(TESTS_SHEET, rowno, spec.heading, *problem, workbook=self.name, cell=cell)
            try:
                number = spec.parse(raw)
            except ValueError as exc:
                raise TestSpecError(
                    TESTS_SHEET, rowno, spec.heading, str(exc), _show(raw), workbook=self.name, cell=cell
                ) from None
            if number in self.numbers:
                raise TestSpecError(
                    TESTS_SHEET,
                    rowno,
                    spec.heading,
                    f"a test number not used before (row {self.numbers[number]} has it)",
                    repr(number),
                    workbook=self.name,
                    cell=cell,
                    test_no=number,
                )
            self.numbers[number] = rowno

    def test(self, rowno: int) -> KCTest:
        row = self.rows[rowno - 1]
        values = {key: (row[j] if j < len(row) else None) for j, key in self.columns.items()}
        cells = {key: f"{letter}{rowno}" for key, letter in self.letters.items()}
        number = _safe_text(values.get("test_no"))
        for key, raw in values.items():
            problem = _cell_problem(raw, self.valueless.get(cells[key]))
            if problem is not None:
                raise TestSpecError(TESTS_SHEET, rowno, COLUMNS[key].heading, *problem,
                                    workbook=self.name, cell=cells[key], test_no=number)
        return KCTest.from_values(values, sheet=TESTS_SHEET, row=rowno, workbook=self.name, cells=cells)


def _normalise_test_no(test_no: str | float | int) -> str:
    if isinstance(test_no, bool):
        return repr(test_no)
    if isinstance(test_no, (int, float)):
        return _number_text(test_no)
    return str(test_no).strip()


def CreateKCTest(test_no: str | float | int, workbook: str | os.PathLike[str] | None = None) -> KCTest:
    """Read test ``test_no`` (e.g. ``"3.3.1"``) from the Tests sheet of ``workbook`` and validate it.

    ``workbook`` defaults to :func:`default_workbook`. An unknown test number raises
    :class:`TestSpecError` listing the valid ones (``choices``); a bad cell raises it naming the
    sheet, row, column and cell and what was expected.
    """
    return _sheet_test(_Sheet(workbook), test_no)


def _sheet_test(sheet: _Sheet, test_no: str | float | int) -> KCTest:
    """Test ``test_no`` of a sheet read before (:func:`CreateKCTest`)."""
    number = _normalise_test_no(test_no)
    if number not in sheet.numbers:
        valid = list(sheet.numbers)
        raise TestSpecError(
            TESTS_SHEET,
            None,
            COLUMNS["test_no"].heading,
            "one of the test numbers of the workbook: " + ", ".join(valid),
            repr(number),
            workbook=sheet.name,
            choices=valid,
        )
    return sheet.test(sheet.numbers[number])


def create_tests(
    test_numbers: Sequence[str | float | int] | None = None, workbook: str | os.PathLike[str] | None = None
) -> list[KCTest]:
    """:func:`CreateKCTest` of several tests with the workbook read once: the tests ``test_numbers``
    in that order, or every test in row order when None. Errors as :func:`CreateKCTest`."""
    sheet = _Sheet(workbook)
    if test_numbers is None:
        return [sheet.test(rowno) for rowno in sheet.numbers.values()]
    return [_sheet_test(sheet, number) for number in test_numbers]


def list_tests(workbook: str | os.PathLike[str] | None = None) -> dict[str, str]:
    """Test number -> test name of every row of the workbook's Tests sheet, in row order (not validated)."""
    sheet = _Sheet(workbook)
    j = next((j for j, k in sheet.columns.items() if k == "name"), None)
    out = {}
    for number, rowno in sheet.numbers.items():
        row = sheet.rows[rowno - 1]
        out[number] = "" if j is None or j >= len(row) or row[j] is None else str(row[j])
    return out


def read_tests(workbook: str | os.PathLike[str] | None = None) -> dict[str, KCTest]:
    """Every test of the workbook by test number, in row order (each validated)."""
    sheet = _Sheet(workbook)
    return {number: sheet.test(rowno) for number, rowno in sheet.numbers.items()}


def read_source_tests(path: str | os.PathLike[str] | None = None) -> list[KCTest]:
    """The tests of ``workbooks/src/tests.csv`` (the workbook's text source), each validated."""
    path = Path(path) if path is not None else SOURCE_DIR / "tests.csv"
    tests = []
    for lineno, row in _read_csv_rows(path):
        test = KCTest.from_values(row, sheet=path.name, row=lineno, workbook=None)
        tests.append(test.validate())
    return tests

