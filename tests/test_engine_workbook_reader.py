"""The workbook reader takes every cell as written: no gap is filled without a word.

Each test builds a real .xlsx with openpyxl from the default workbook and changes one thing.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import pytest
from openpyxl import load_workbook
from openpyxl.utils import get_column_letter

from kcengine import CreateKCTest, KcrigError, TestSpecError, VirtualKCTestRig
from kcengine.plan.testplan import plan_test, schedule_of
from kcengine.spec import COLUMNS, FIRST_ROW, HEADER_ROW, TESTS_SHEET, default_workbook
from tests.conftest import FMU_PATH, require_built


def _edit(tmp_path: Path, test_no: str, changes: dict[str, object], header: dict[str, object] | None = None):
    """A copy of the default workbook with cells of test ``test_no`` (by column key) and header cells
    changed; returns (path, row, {key: cell})."""
    path = tmp_path / "book.xlsx"
    wb = load_workbook(default_workbook())
    ws = wb[TESTS_SHEET]
    row = next(r for r in range(FIRST_ROW, ws.max_row + 1) if ws.cell(row=r, column=1).value == test_no)
    cells = {}
    for key, value in changes.items():
        col = list(COLUMNS).index(key) + 1
        ws.cell(row=row, column=col).value = value
        cells[key] = f"{get_column_letter(col)}{row}"
    for key, value in (header or {}).items():
        col = list(COLUMNS).index(key) + 1
        ws.cell(row=HEADER_ROW, column=col).value = value
        cells[key] = f"{get_column_letter(col)}{HEADER_ROW}"
    wb.save(path)
    return path, row, cells


def _rewrite_sheet(src_path: Path, dst_path: Path, change) -> None:
    """Copy an .xlsx, passing the Tests sheet's XML (the first sheet) through ``change``."""
    with zipfile.ZipFile(src_path) as src, zipfile.ZipFile(dst_path, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            dst.writestr(item, change(data) if item.filename == "xl/worksheets/sheet1.xml" else data)


def test_a_blank_header_over_a_column_with_data_is_an_error(tmp_path):
    """Before, the column was dropped: test 4.1 ran its default 45 s cycle instead of 60 s."""
    assert CreateKCTest("4.1").cycle_time != COLUMNS["cycle_time"].default  # the column matters
    path, _, cells = _edit(tmp_path, "4.1", {}, header={"cycle_time": None})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("4.1", workbook=path)
    letter = cells["cycle_time"][:-1]
    assert info.value.cell == cells["cycle_time"] and f"column {letter}" in info.value.expected
    assert f"cell Tests!{cells['cycle_time']}" in str(info.value)


def test_a_blank_amplitude_of_a_test_with_an_excitation_is_an_error(tmp_path):
    """Before, a blank Amplitude ran a 0 mm bounce."""
    path, row, cells = _edit(tmp_path, "4.1", {"amplitude": None})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("4.1", workbook=path)
    err = info.value
    assert (err.sheet, err.row, err.column, err.cell) == (TESTS_SHEET, row, COLUMNS["amplitude"].heading,
                                                          cells["amplitude"])
    assert "required when the excitation is not none" in err.expected and err.got == "a blank cell"
    assert f"cell Tests!{cells['amplitude']}" in str(err)
    CreateKCTest("0", workbook=path)  # the set-up test has no excitation: its blank amplitude is fine


def test_a_required_cell_left_blank_names_sheet_row_column_and_cell(tmp_path):
    path, row, cells = _edit(tmp_path, "5.1", {"name": "   "})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("5.1", workbook=path)
    text = str(info.value)
    assert f"sheet 'Tests', row {row} (test 5.1), column 'Test Name', cell Tests!{cells['name']}" in text
    assert "required" in text


def test_an_optional_blank_cell_takes_the_documented_default_and_the_result_says_so(tmp_path):
    path, _, _ = _edit(tmp_path, "0", {"hold_time": None, "sample_rate": None})
    test = CreateKCTest("0", workbook=path)
    assert test.hold_time == COLUMNS["hold_time"].default and test.sample_rate == COLUMNS["sample_rate"].default
    used = test.defaults_used
    assert used[COLUMNS["hold_time"].heading] == COLUMNS["hold_time"].default
    assert used[COLUMNS["sample_rate"].heading] == COLUMNS["sample_rate"].default
    assert COLUMNS["cycle_time"].heading not in used  # written in the row
    assert plan_test(test).metadata["defaults_used"] == {"0": used}
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH) as rig:
        result = rig.run(test)
    assert result.metadata["defaults_used"]["0"] == used
    # a test changed in Python has no cells, so no defaults from the sheet
    assert test.replace(cycle_time=5.0).defaults_used == used


def test_a_formula_without_a_saved_value_is_an_error_that_says_to_recalculate(tmp_path):
    """openpyxl writes a formula without its cached value, as any program that does not calculate."""
    path, row, cells = _edit(tmp_path, "4.1", {"cycle_time": "=30*2"})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("4.1", workbook=path)
    err = info.value
    assert (err.row, err.cell) == (row, cells["cycle_time"])
    assert "recalculate" in err.expected and "save" in err.expected
    assert err.got == "a formula saved without its result"


def test_a_formula_with_its_saved_value_reads_as_the_value(tmp_path):
    """The same formula with a cached value (as Excel saves it) is fine."""
    path, _, _ = _edit(tmp_path, "4.1", {"cycle_time": "=30*2"})
    fixed = tmp_path / "fixed.xlsx"
    _rewrite_sheet(path, fixed, lambda xml: xml.replace(b"<f>30*2</f><v></v>", b"<f>30*2</f><v>60</v>", 1))
    assert CreateKCTest("4.1", workbook=fixed).cycle_time == 60.0


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_nan_and_infinity_are_errors_not_blanks(tmp_path, value):
    """Before, they read as blank and the column's default ran (a 45 s cycle)."""
    path, row, cells = _edit(tmp_path, "4.1", {"cycle_time": value})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("4.1", workbook=path)
    assert (info.value.row, info.value.cell) == (row, cells["cycle_time"])
    assert "NaN or infinity" in info.value.got


def test_an_excel_error_value_is_an_error_even_in_a_text_column(tmp_path):
    path, row, cells = _edit(tmp_path, "5.1", {"name": "#N/A"})
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("5.1", workbook=path)
    assert (info.value.cell, info.value.got) == (cells["name"], "the Excel error #N/A")


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_corrupt_sheet_xml_is_a_one_line_error_naming_the_file(tmp_path, damage):
    bad = tmp_path / "bad.xlsx"
    _rewrite_sheet(default_workbook(), bad, lambda xml: xml[: len(xml) // 2] if damage == "truncated"
                   else xml.replace(b"<row", b"<row <<", 3))
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("4.1", workbook=bad)
    text = str(info.value)
    assert isinstance(info.value, KcrigError) and "\n" not in text
    assert str(bad) in text and "damaged" in text


def test_the_standard_workbook_has_no_gaps_that_need_a_word():
    """Every test of the default workbook reads, and its schedule builds where it can without set-up values."""
    from kcengine import list_tests

    for number in list_tests():
        test = CreateKCTest(number)
        if not test.needs_setup_values:
            schedule_of(test)


def _openpyxl_sheet(path: Path) -> tuple[list[tuple], dict[str, str]]:
    """The Tests sheet as openpyxl reads it (read-only, values only), trailing blanks trimmed."""
    from kcengine.spec import workbook

    wb = load_workbook(path, read_only=True, data_only=True)
    try:
        ws = wb[TESTS_SHEET]
        rows = [tuple(r) for r in ws.iter_rows(values_only=True)]
        member = ws._worksheet_path
    finally:
        wb.close()
    return rows, workbook._valueless_cells(path, member, str(path))


def _trimmed(rows: list[tuple]) -> list[tuple]:
    out = [tuple(row[: max((j + 1 for j, v in enumerate(row) if v is not None), default=0)]) for row in rows]
    while out and not out[-1]:
        out.pop()
    return out


def test_the_sheet_read_directly_gives_openpyxls_values(tmp_path):
    """The Tests sheet's XML read without openpyxl: the same values, of the same types, as openpyxl's
    read-only mode gives (the default book's inline strings; shared strings, a boolean, an error
    value, a formula without its saved value, a rich-text string, 3.0 and 3 as openpyxl writes them),
    and the same valueless cells; a date-formatted cell is left to openpyxl."""
    import datetime

    from kcengine.spec import workbook

    def same(path: Path) -> dict[str, str]:
        rows, valueless = workbook._read_sheet_xml(path)
        expected_rows, expected_valueless = _openpyxl_sheet(path)
        assert _trimmed(rows) == _trimmed(expected_rows) and len(rows) >= 30
        types = [[type(v) for v in row] for row in _trimmed(rows)]
        assert types == [[type(v) for v in row] for row in _trimmed(expected_rows)]
        assert valueless == expected_valueless
        return valueless

    same(default_workbook())
    path, row, cells = _edit(tmp_path, "4.1", {"name": "Bounce ü <&>", "phase": True, "cycles": 3.0,
                                                "hold_time": "=1+2", "sample_rate": 250, "waveform": "#N/A"})
    assert same(path)[cells["hold_time"]] == "formula"
    rich = tmp_path / "rich.xlsx"
    run = '<is><r><t>Bou</t></r><r><rPr><b/></rPr><t xml:space="preserve">nce </t></r></is>'
    with zipfile.ZipFile(path) as archive:
        sheet = archive.read("xl/worksheets/sheet1.xml").decode()
    start = sheet.index(f'<c r="{cells["name"]}"')
    end = sheet.index("</c>", start) + 4
    _rewrite_sheet(path, rich, lambda data: data.replace(
        sheet[start:end].encode(), f'<c r="{cells["name"]}" t="inlineStr">{run}</c>'.encode()))
    same(rich)
    assert workbook._read_sheet_xml(rich)[0][row - 1][list(COLUMNS).index("name")] == "Bounce "

    dated, _, _ = _edit(tmp_path, "4.1", {"phase": datetime.datetime(2026, 1, 2)})
    with pytest.raises(workbook._NeedsOpenpyxl):
        workbook._read_sheet_xml(dated)


def test_reading_a_test_does_not_import_openpyxl():
    """openpyxl's import is ~0.15 s of a one-test ``kcrig run``: the sheet is read without it."""
    import subprocess
    import sys

    code = ("import sys; from kcengine.spec import create_tests; t = create_tests(['4.1', '1.1']); "
            "assert [x.test_no for x in t] == ['4.1', '1.1']; print('openpyxl' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    assert run.stdout.strip() == "False", run.stderr
