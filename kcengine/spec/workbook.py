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
import posixpath
import re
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
    RUN_COLUMNS,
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

__all__ = ["CreateKCTest", "TestsSheet", "list_tests", "read_source_tests", "read_tests"]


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


def _valueless_kind(element: ET.Element) -> str | None:
    """Why a cell (a ``<c>`` element) reads as blank although it is not empty: ``"formula"`` (a formula
    saved without its value: written by a program, never recalculated), ``"number"`` (an empty number:
    how NaN and infinity are written, which Excel cannot hold), or None."""
    formula = element.find(_MAIN_NS + "f")
    value = element.find(_MAIN_NS + "v")
    empty = value is None or not (value.text or "").strip()
    if formula is not None and (value is None or (empty and element.get("t") != "str")):
        return "formula"
    if formula is None and value is not None and empty and element.get("t", "n") == "n":
        return "number"
    return None


def _valueless_cells(path: Path, member: str | None, name: str) -> dict[str, str]:
    """Cells whose value openpyxl reads as blank although the cell is not empty: cell reference ->
    kind (:func:`_valueless_kind`)."""
    if member is None:
        return {}
    out: dict[str, str] = {}
    try:
        with zipfile.ZipFile(path) as archive, archive.open(member) as f:
            for _, element in ET.iterparse(f):
                if element.tag != _MAIN_NS + "c":
                    continue
                kind = _valueless_kind(element)
                if kind is not None:
                    out[element.get("r", "")] = kind
                element.clear()
    except (ET.ParseError, zipfile.BadZipFile, KeyError, OSError) as exc:
        raise _damaged(name, exc) from None
    return out


# The sheet's XML read directly (zipfile and ElementTree: openpyxl's import alone costs ~0.15 s of a
# one-test run). It reads what a test spec holds, as openpyxl's read-only, values-only mode does:
# numbers (int unless written with '.', 'e' or 'E'), shared and inline strings, booleans, error
# values and saved formula results. Anything else (a date-formatted number, a date cell, a part not
# where it is expected, damaged XML) is left to openpyxl, which reads it or names the damage.
_REL_NS = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}"
_PACKAGE_REL_NS = "{http://schemas.openxmlformats.org/package/2006/relationships}"
_DATE_FORMAT_IDS = frozenset([*range(14, 23), *range(27, 37), 45, 46, 47, *range(50, 59)])
_CELL_REF = re.compile(r"([A-Z]+)([0-9]+)$")


class _NeedsOpenpyxl(Exception):
    """The sheet holds something only openpyxl reads (or reports)."""


def _column_number(letters: str) -> int:
    number = 0
    for ch in letters:
        number = number * 26 + ord(ch) - 64
    return number


def _column_letter(number: int) -> str:
    """The letters of a column (1: A, 27: AA), as Excel shows them."""
    letters = ""
    while number > 0:
        number, rest = divmod(number - 1, 26)
        letters = chr(65 + rest) + letters
    return letters


def _text_of(element: ET.Element) -> str:
    """A string item (``<si>`` or ``<is>``): its plain text, or its rich-text runs' texts joined."""
    plain = element.find(_MAIN_NS + "t")
    parts = [plain.text or ""] if plain is not None else []
    parts += [t.text or "" for t in element.findall(f"{_MAIN_NS}r/{_MAIN_NS}t")]
    return "".join(parts)


def _date_styles(archive: zipfile.ZipFile) -> set[int]:
    """The cell styles (``s`` indices) whose number format shows a date or time."""
    if "xl/styles.xml" not in archive.namelist():
        return set()
    return date_style_indices(archive.read("xl/styles.xml"))


def date_style_indices(styles_xml: bytes) -> set[int]:
    """The cell styles (``s`` indices) of a styles part whose number format shows a date or time
    (also the workbook writer's reader, kcengine.writeback.xlsx.read)."""
    styles = ET.fromstring(styles_xml)
    custom = {}
    for fmt in styles.iter(_MAIN_NS + "numFmt"):
        code = re.sub(r'"[^"]*"|\\.|\[[^\]]*\]', "", fmt.get("formatCode", "")).lower()
        custom[int(fmt.get("numFmtId", "0"))] = any(c in code for c in "dmyhs")
    xfs = styles.find(_MAIN_NS + "cellXfs")
    dates = set()
    for k, xf in enumerate(() if xfs is None else xfs.findall(_MAIN_NS + "xf")):
        fmt_id = int(xf.get("numFmtId", "0"))
        if custom.get(fmt_id, fmt_id in _DATE_FORMAT_IDS):
            dates.add(k)
    return dates


def _sheet_member(archive: zipfile.ZipFile) -> str:
    """The archive member of the Tests sheet."""
    book = ET.fromstring(archive.read("xl/workbook.xml"))
    sheet = next((e for e in book.iter(_MAIN_NS + "sheet") if e.get("name") == TESTS_SHEET), None)
    if sheet is None:
        raise _NeedsOpenpyxl
    rels = ET.fromstring(archive.read("xl/_rels/workbook.xml.rels"))
    target = next((r.get("Target", "") for r in rels.iter(_PACKAGE_REL_NS + "Relationship")
                   if r.get("Id") == sheet.get(_REL_NS + "id")), None)
    if not target:
        raise _NeedsOpenpyxl
    return target.lstrip("/") if target.startswith("/") else posixpath.normpath(posixpath.join("xl", target))


def _cell_value(element: ET.Element, strings: list[str], dates: set[int]) -> Any:
    kind = element.get("t", "n")
    if kind == "inlineStr":
        inline = element.find(_MAIN_NS + "is")
        return None if inline is None else _text_of(inline)
    text = element.findtext(_MAIN_NS + "v") or None
    if text is None:
        return None
    if kind == "n":
        if int(element.get("s", "0")) in dates:
            raise _NeedsOpenpyxl
        return float(text) if ("." in text or "e" in text or "E" in text) else int(text)
    if kind == "s":
        return strings[int(text)]
    if kind == "b":
        return bool(int(text))
    if kind in ("str", "e"):
        return text
    raise _NeedsOpenpyxl  # "d" (an ISO date) or a type of a later standard


def _read_sheet_xml(path: Path) -> tuple[list[tuple[Any, ...]], dict[str, str]]:
    """The Tests sheet's rows (values, padded to the widest row) and its valueless cells, read from
    the archive directly; :class:`_NeedsOpenpyxl` when that does not serve (see above)."""
    try:
        with zipfile.ZipFile(path) as archive:
            member = _sheet_member(archive)
            strings = []
            if "xl/sharedStrings.xml" in archive.namelist():
                table = ET.fromstring(archive.read("xl/sharedStrings.xml"))
                strings = [_text_of(item) for item in table.iter(_MAIN_NS + "si")]
            dates = _date_styles(archive)
            cells: dict[int, dict[int, Any]] = {}
            valueless: dict[str, str] = {}
            with archive.open(member) as f:
                row_no = 0
                for _, element in ET.iterparse(f):
                    if element.tag != _MAIN_NS + "row":
                        continue
                    row_no = int(element.get("r", row_no + 1))
                    row = cells.setdefault(row_no, {})
                    col = 0
                    for cell in element.iter(_MAIN_NS + "c"):
                        ref = cell.get("r")
                        if ref is None:
                            col += 1
                        else:
                            found = _CELL_REF.match(ref)
                            if found is None or int(found.group(2)) != row_no:
                                raise _NeedsOpenpyxl
                            col = _column_number(found.group(1))
                        kind = _valueless_kind(cell)
                        if kind is not None:
                            valueless[ref or ""] = kind
                        value = _cell_value(cell, strings, dates)
                        if value is not None:
                            row[col] = value
                    element.clear()
    except (ET.ParseError, zipfile.BadZipFile, KeyError, OSError, ValueError, IndexError):
        raise _NeedsOpenpyxl from None
    width = max((max(row) for row in cells.values() if row), default=0)
    last = max(cells, default=0)
    rows = [tuple(cells.get(i, {}).get(j) for j in range(1, width + 1)) for i in range(1, last + 1)]
    return rows, valueless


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
    by_heading = {_norm(spec.heading): key for key, spec in COLUMNS.items()}
    by_heading.update({_norm(spec.header): key for key, spec in COLUMNS.items()})
    run_headers = {_norm(c.header) for c in RUN_COLUMNS.values()}  # Run, Status, ...: not the test's spec
    header = rows[HEADER_ROW - 1] if len(rows) >= HEADER_ROW else ()
    out: dict[int, str] = {}
    for j, text in enumerate(header):
        letter = _column_letter(j + 1)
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
        if _norm(str(text)) in run_headers:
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

    def __init__(
        self, workbook: str | os.PathLike[str] | None, rows: Sequence[Sequence[Any]] | None = None
    ) -> None:
        try:
            path = Path(workbook) if workbook is not None else default_workbook()
            self.name = str(path)
            if rows is not None:  # read by a workbook adapter (kcengine.writeback): saved values
                self.rows, self.valueless = [tuple(r) for r in rows], {}
            else:
                self.rows, self.valueless = _read_sheet_xml(path)
        except _NeedsOpenpyxl:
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
        self.letters = {key: _column_letter(j + 1) for j, key in self.columns.items()}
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


class TestsSheet(_Sheet):
    """The Tests sheet of an open book from its values, row by row from A1 (as a workbook adapter
    reads them, :mod:`kcengine.writeback`): :attr:`numbers` (test number -> row), :attr:`columns`
    (0-based column -> key of the test columns) and :meth:`test` (the row's validated
    :class:`KCTest`, or :class:`TestSpecError` naming its cell). ``name`` names the book in errors."""

    __test__ = False  # not a pytest test class

    def __init__(self, rows: Sequence[Sequence[Any]], name: str) -> None:
        super().__init__(name, rows)


def normalise_test_no(test_no: str | float | int) -> str:
    """A test number as text, from a cell that may hold it as a number (4.1 read as a float: "4.1")."""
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
    number = normalise_test_no(test_no)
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

