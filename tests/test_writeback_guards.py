"""The write-back's guards for a user's book (a review of the round trip found each of these losing a
user's work): sheet names as Excel compares them (without regard to case) and as long as it allows,
``--into`` checked before any test runs, the user's column formatting kept, LibreOffice's lock, the
Summary without a failed re-run's old metrics, and a result file's unexpected error failing its row
only. Copies of the example workbook, the real FMU, the file read back with openpyxl."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from openpyxl import load_workbook

from kcengine.errors import KcrigError
from kcengine.results import files
from kcengine.spec import TESTS_SHEET
from kcengine.writeback.flow import locked_copy_name, run_workbook
from tests.conftest import FMU_PATH, require_built
from tests.test_writeback_workbook import _copy, _edit


@pytest.fixture(autouse=True)
def _built():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _with_sheet(path: Path, name: str, text: str) -> None:
    wb = load_workbook(path)
    wb.create_sheet(name)["A1"] = text
    wb.save(path)


def test_a_users_sheet_named_like_kcrigs_in_another_case_is_never_replaced(tmp_path):
    path = _copy(tmp_path)
    _with_sheet(path, "summary", "my own notes")
    before = _digest(path)
    with pytest.raises(KcrigError, match="sheet 'summary' was not written by kcrig"):
        run_workbook(path, tests=["0"], jobs=1)
    assert _digest(path) == before


def test_a_users_sheet_named_like_a_test_sheet_in_another_case_fails_that_row(tmp_path):
    path = _copy(tmp_path)
    _with_sheet(path, "t0", "my own data")
    report = run_workbook(path, tests=["0", "7.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("0", "failed"), ("7.1", "ok")]
    assert "'t0'" in report.tests[0].message and "another case" in report.tests[0].message
    wb = load_workbook(path)
    assert wb["t0"]["A1"].value == "my own data" and "T0" not in wb.sheetnames and "T7.1" in wb.sheetnames


def test_into_a_folder_or_another_kind_of_book_is_refused_before_any_test_runs(tmp_path):
    path = _copy(tmp_path)
    folder = tmp_path / "outdir"
    folder.mkdir()
    with pytest.raises(KcrigError, match="is a folder"):
        run_workbook(path, into=folder, tests=["0"], jobs=1)
    with pytest.raises(KcrigError, match="must end in '.xlsx'"):
        run_workbook(path, into=tmp_path / "copy.xlsm", tests=["0"], jobs=1)
    assert not list(tmp_path.glob("* results"))  # nothing ran: no result folder


def test_the_users_column_formatting_survives_the_status_columns(tmp_path):
    path = _copy(tmp_path)
    wb = load_workbook(path)
    ws = wb[TESTS_SHEET]
    header = [c.value for c in ws[1]]
    letter = ws.cell(row=1, column=header.index("Run") + 1).column_letter
    ws.column_dimensions[letter].hidden = True
    wb.save(path)
    run_workbook(path, tests=["0"], jobs=1)
    ws = load_workbook(path)[TESTS_SHEET]
    assert ws.column_dimensions[letter].hidden
    assert ws.column_dimensions[letter].width and ws.column_dimensions[letter].customWidth


def test_a_book_open_in_libreoffice_gets_its_results_in_a_copy(tmp_path):
    path = _copy(tmp_path)
    (path.parent / f".~lock.{path.name}#").write_text("someone,host,2026-12-17;\n")
    before = _digest(path)
    report = run_workbook(path, tests=["0"], jobs=1)
    assert "LibreOffice" in report.note and report.path == locked_copy_name(path)
    assert _digest(path) == before and "T0" in load_workbook(report.path, read_only=True).sheetnames


def test_a_failed_rerun_takes_the_tests_old_metrics_off_the_summary(tmp_path):
    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    _edit(path, {("cycle_time", "4.1"): "long"})
    report = run_workbook(path, tests=["4.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("4.1", "failed")]
    tests_on_summary = {r.test for r in report.summary}
    assert "4.1" not in tests_on_summary and "7.1" in tests_on_summary
    ws = load_workbook(path, read_only=True, data_only=True)["Summary"]
    header = next(r for r in ws.iter_rows(values_only=True) if r and r[0] == "Metric")
    column = header.index("Test")
    assert "4.1" not in {str(r[column]) for r in ws.iter_rows(values_only=True) if r and len(r) > column}


def test_a_result_writers_unexpected_error_fails_its_row_only(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    save = files.save

    def failing(result, target):
        if Path(target).name.endswith("test_6.1.csv"):  # written under a temporary name first
            raise ValueError("the format cannot hold this (injected)")
        return save(result, target)

    monkeypatch.setattr(files, "save", failing)
    report = run_workbook(path, tests=["0", "6.1", "7.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("0", "ok"), ("6.1", "failed"), ("7.1", "ok")]
    assert "injected" in report.tests[1].message


def test_a_copy_in_another_folder_names_the_same_vehicle_file(tmp_path):
    source_folder, other = tmp_path / "a", tmp_path / "b"
    source_folder.mkdir()
    path = _copy(source_folder)
    car = source_folder / "car.json"
    car.write_bytes((Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json").read_bytes())
    wb = load_workbook(path)
    ws = wb["Settings"]
    row = next(r for r in range(2, ws.max_row + 1) if ws.cell(row=r, column=1).value == "Vehicle file")
    ws.cell(row=row, column=2).value = "car.json"  # relative to the book's folder
    wb.save(path)

    copy = other / "copy.xlsx"
    report = run_workbook(path, into=copy, tests=["0"], jobs=1)
    assert [t.status for t in report.tests] == ["ok"]
    written = load_workbook(copy, read_only=True)["Settings"].cell(row=row, column=2).value
    assert (other / written).resolve() == car.resolve()  # the same file, from the copy's folder
    assert load_workbook(path, read_only=True)["Settings"].cell(row=row, column=2).value == "car.json"
    again = run_workbook(copy, tests=["0"], jobs=1)  # the copy runs as it is
    assert [t.status for t in again.tests] == ["ok"]
