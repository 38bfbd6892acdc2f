"""The headless write-back end to end: ``kcrig run BOOK.xlsx --write-back`` and run_workbook on real
copies of the example workbook, the real FMU, the file written by XlsxBook and read back with
openpyxl (another library than the one that wrote it), compared with the result files (pandas) and
suite_metrics of them."""

from __future__ import annotations

import hashlib
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook

from kcengine.analysis.metrics import suite_metrics
from kcengine.cli import main as cli_main
from kcengine.results import files
from kcengine.spec import (
    COLUMNS,
    FIRST_ROW,
    RUN_COLUMNS,
    TESTS_SHEET,
    create_tests,
    default_workbook,
    list_tests,
)
from kcengine.writeback.flow import locked_copy_name, run_workbook
from kcengine.writeback.xlsx import owner_file
from tests.conftest import FMU_PATH, require_built

TESTS = ["1.1", "4.1", "7.1"]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


RATE_HZ = 20
"""Every row of the copies samples at 20 Hz instead of 100 (5x fewer cells to write and read back)."""


def _copy(folder: Path, name: str = "book.xlsx") -> Path:
    """A copy of the example workbook with every row sampling at RATE_HZ."""
    folder.mkdir(parents=True, exist_ok=True)
    path = Path(shutil.copy(default_workbook(), folder / name))
    wb = load_workbook(path)
    ws = wb[TESTS_SHEET]
    col = [c.value for c in ws[1]].index(COLUMNS["sample_rate"].heading) + 1
    for r in range(FIRST_ROW, ws.max_row + 1):
        if ws.cell(row=r, column=1).value is not None:
            ws.cell(row=r, column=col).value = RATE_HZ
    wb.save(path)
    return path


def _edit(path: Path, changes: dict[tuple[str, str], object], sheet: str = TESTS_SHEET) -> dict[str, int]:
    """Change Tests cells (column or run-column key, test number) of ``path`` with openpyxl; the rows."""
    wb = load_workbook(path)
    ws = wb[TESTS_SHEET]
    header = [c.value for c in ws[1]]
    rows = {ws.cell(row=r, column=1).value: r for r in range(FIRST_ROW, ws.max_row + 1)}
    for (key, number), value in changes.items():
        heading = RUN_COLUMNS[key].header if key in RUN_COLUMNS else COLUMNS[key].heading
        ws.cell(row=rows[number], column=header.index(heading) + 1).value = value
    wb.save(path)
    return rows


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    """TESTS written into a copy (``--into``): (source, its digest before, written file, report)."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    folder = tmp_path_factory.mktemp("wb")
    source = _copy(folder)
    before = _digest(source)
    report = run_workbook(source, into=folder / "written.xlsx", tests=TESTS, jobs=1)
    return source, before, folder / "written.xlsx", report


def test_into_leaves_the_original_byte_identical(book):
    source, before, written, report = book
    assert _digest(source) == before and report.path == written and written.is_file()
    assert [(t.test_no, t.status) for t in report.tests] == [(n, "ok") for n in TESTS]
    assert {t.result_file.parent for t in report.tests} == {written.parent / "written results"}  # beside the copy


def test_the_written_book_reads_back_as_the_result_files(book):
    _, _, written, report = book
    wb = load_workbook(written, read_only=True, data_only=True)
    assert wb.sheetnames == ["Tests", "Settings", "Tolerances", "Columns", "Amplitude codes",
                             *[s for n in TESTS for s in (f"T{n}", f"T{n} charts")], "Summary", "Metrics", "Log"]
    for t in report.tests:
        ws = wb[f"T{t.test_no}"]
        frame = pd.read_csv(t.result_file, comment="#", header=[0, 1])
        cells = np.array([[np.nan if v is None else v for v in row]
                          for row in ws.iter_rows(min_row=6, max_col=frame.shape[1], values_only=True)], dtype=float)
        np.testing.assert_array_equal(cells, frame.to_numpy())  # every sample, bit for bit
        names, units = list(ws.iter_rows(min_row=3, max_row=4, max_col=frame.shape[1], values_only=True))
        assert list(names) == [name for name, _ in frame.columns] and list(units) == [u for _, u in frame.columns]
    wb.close()
    wb = load_workbook(written, data_only=True, keep_links=False)  # the whole book: frozen panes, print set-up
    for t in report.tests:
        assert wb[f"T{t.test_no}"].freeze_panes == "B6"
    tests = wb[TESTS_SHEET]
    header = [c.value for c in tests[1]]
    for t in report.tests:
        row = [c.value for c in tests[t.row]]
        assert row[header.index("Status")] == "ok"
        assert (written.parent / row[header.index("Result file")]).resolve() == t.result_file.resolve()
    # the Tests sheet prints landscape, a few pages wide at a readable size (at most 14 columns a page
    # beside the repeated ones), its header and test number to name on every page
    assert tests.page_setup.orientation == "landscape" and tests.page_setup.fitToWidth > 1
    assert (tests.max_column - 3) / tests.page_setup.fitToWidth <= 14
    assert tests.sheet_properties.pageSetUpPr.fitToPage
    assert tests.print_title_rows.replace("$", "") == "1:1" and tests.print_title_cols.replace("$", "") == "A:C"
    assert len(tests.data_validations.dataValidation) >= len(COLUMNS) - 4  # the user's validation survives
    assert list_tests(written) == list_tests(default_workbook())  # the spec reader still reads the book
    assert {c.sample_rate for c in create_tests(workbook=written)} == {RATE_HZ}


def test_the_summary_in_the_file_equals_suite_metrics(book):
    _, _, written, report = book
    expected = suite_metrics({t.test_no: files.load(t.result_file) for t in report.tests})
    wb = load_workbook(written, read_only=True, data_only=True)
    ws = wb["Summary"]
    got = {}
    part = None
    for row in ws.iter_rows(values_only=True):
        if row[0] in ("Front axle", "Rear axle"):
            part = ("FL", "FR", "F", "total") if row[0] == "Front axle" else ("RL", "RR", "R", None)
            continue
        if part is None or row[0] in (None, "Metric") or row[6] is None:
            continue
        for location, value in zip(part, row[2:6]):
            if location is not None and value is not None:
                got[(row[6], row[0], location)] = value
    wb.close()
    want = {(r.test, r.metric, r.location): r.value for r in expected.itertuples() if math.isfinite(r.value)}
    assert got.keys() == want.keys()
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def test_every_chart_has_its_series_over_every_sample(book):
    """The chart parts read with lxml: each series' x and y ranges on its test's sheet, rows 6 to the last."""
    import re
    import zipfile

    from lxml import etree

    _, _, written, report = book
    c = "{http://schemas.openxmlformats.org/drawingml/2006/chart}"
    found: dict[str, int] = {}
    with zipfile.ZipFile(written) as z:
        for part in (n for n in z.namelist() if re.fullmatch(r"xl/charts/chart\d+\.xml", n)):
            root = etree.fromstring(z.read(part))
            sheets = set()
            for ser in root.iter(f"{c}ser"):
                for axis in ("xVal", "yVal"):
                    ref = ser.find(f"{c}{axis}/{c}numRef/{c}f").text
                    sheet, cells = ref.rsplit("!", 1)
                    sheets.add(sheet)
                    first, last = (int(re.sub(r"[^0-9]", "", x)) for x in cells.split(":"))
                    samples = len(files.load(next(t.result_file for t in report.tests
                                                  if f"'T{t.test_no}'" == sheet)).time)
                    assert (first, last) == (6, 5 + samples), ref
            (sheet,) = sheets
            found[sheet] = found.get(sheet, 0) + 1
    assert found == {"'T1.1'": 4, "'T4.1'": 8, "'T7.1'": 2}


def test_running_twice_replaces_the_sheets(tmp_path):
    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1", "0"], jobs=1)
    first = load_workbook(path, read_only=True, data_only=True)
    first_log = list(first["Log"].iter_rows(min_row=2, values_only=True))
    first_names = first.sheetnames
    first.close()
    report = run_workbook(path, tests=["4.1"], jobs=1)
    second = load_workbook(path, read_only=True, data_only=True)
    assert second.sheetnames == first_names  # no 'T4.1 (2)'
    assert report.path == path
    summary = [r for r in second["Summary"].iter_rows(values_only=True)]
    assert sum(1 for r in summary if r[6] == "4.1" and r[0] == "bump steer") == 2  # front and rear, once each
    log = [r for r in second["Log"].iter_rows(min_row=2, values_only=True)]
    assert len(log) > len(first_log) and log[: len(first_log)] == first_log
    second.close()


def test_a_failing_row_and_the_run_column_from_the_command_line(tmp_path, capsys):
    path = _copy(tmp_path)
    rows = _edit(path, {("run", "0"): "x", ("run", "6.1"): "x", ("run", "8.1"): "TRUE",
                        ("cycle_time", "8.1"): "long"})
    assert cli_main(["run", str(path), "--write-back", "-q"]) == 1  # a test failed
    out = capsys.readouterr().out
    assert "8.1  failed" in out and "0  ok" in out and f"results written into {path}" in out
    wb = load_workbook(path, read_only=True, data_only=True)
    assert "T0" in wb.sheetnames and "T6.1" in wb.sheetnames and "T8.1" not in wb.sheetnames
    assert "T4.1" not in wb.sheetnames  # not marked
    tests = list(wb[TESTS_SHEET].iter_rows(values_only=True))
    header, failed = list(tests[0]), list(tests[rows["8.1"] - 1])
    assert failed[header.index("Status")] == "failed"
    assert "Cycle time" in failed[header.index("Message")] and "'long'" in failed[header.index("Message")]
    assert any(r[1] == "error" and "8.1" in r[2] for r in wb["Log"].iter_rows(min_row=2, values_only=True))


def test_settings_relative_vehicle_and_a_bad_one(tmp_path, capsys):
    path = _copy(tmp_path / "job")
    cars = tmp_path / "cars"
    cars.mkdir()
    shutil.copy(Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json", cars / "mine.json")
    wb = load_workbook(path)
    wb["Settings"]["B2"] = "../cars/mine.json"
    wb["Settings"]["B4"] = "runs"
    wb.save(path)
    report = run_workbook(path, tests=["0"], jobs=1)
    assert report.tests[0].status == "ok"
    assert report.tests[0].result_file == tmp_path / "job" / "runs" / "test_0.csv"
    assert files.load(report.tests[0].result_file).metadata["vehicle_file"].endswith("mine.json")
    wb = load_workbook(path)
    wb["Settings"]["B2"] = "../cars/missing.json"
    wb.save(path)
    before = _digest(path)
    assert cli_main(["run", str(path), "--write-back", "--tests", "0"]) == 1
    err = capsys.readouterr().err
    assert "Settings!B2" in err and "missing.json" in err
    assert _digest(path) == before  # nothing written


def test_a_book_open_in_excel_gets_its_results_in_a_copy(tmp_path):
    path = _copy(tmp_path)
    owner_file(path).write_bytes(b"excel")  # what Excel keeps beside a book it has open
    before = _digest(path)
    report = run_workbook(path, tests=["0"], jobs=1)
    copy = locked_copy_name(path)
    assert report.path == copy and copy.name == "book (kcrig results).xlsx"
    assert "open in Excel" in report.note and str(copy) in report.note
    assert _digest(path) == before
    wb = load_workbook(copy, data_only=True)
    assert "T0" in wb.sheetnames
    assert any("open in Excel" in str(r[2]) for r in wb["Log"].iter_rows(min_row=2, values_only=True))


def test_the_tests_sheet_of_a_users_book_gets_the_page_set_up(tmp_path):
    path = _copy(tmp_path)
    wb = load_workbook(path)
    ws = wb[TESTS_SHEET]
    ws.page_setup.orientation = "portrait"  # as a user's own book may print: 27 portrait pages
    ws.sheet_properties.pageSetUpPr.fitToPage = False
    ws.print_title_rows = None
    ws.print_title_cols = None
    ws.freeze_panes = None
    wb.save(path)
    run_workbook(path, tests=["0"], jobs=1)
    ws = load_workbook(path)[TESTS_SHEET]
    assert ws.page_setup.orientation == "landscape" and (ws.max_column - 3) / ws.page_setup.fitToWidth <= 14
    assert ws.sheet_properties.pageSetUpPr.fitToPage
    assert ws.print_title_rows.replace("$", "") == "1:1" and ws.print_title_cols.replace("$", "") == "A:C"
    assert ws.freeze_panes == "D2"  # the header row and test no, sequence, name stay in view
