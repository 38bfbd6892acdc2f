"""The workbook round trip of a correlation: a Tests row names a measurement (a rig's SPMM-named CSV
of a perturbed car, made by the rig itself); the write-back compares, writes the test's compare sheet
and the Compare sheet, and the PDF report; read back with openpyxl and lxml (not the writer's code)."""

from __future__ import annotations

import shutil
import zipfile

import pytest
from lxml import etree
from openpyxl import load_workbook

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.correlation import compare, read_measurement
from kcengine.spec import default_workbook
from kcengine.writeback.flow import run_workbook
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, vehicle_file, write_spmm
from tests.test_writeback_workbook import _edit

C = "{http://schemas.openxmlformats.org/drawingml/2006/chart}"


def _tie_rod_up(data) -> None:
    data["front"]["hardpoints"]["tierod_inner"][2] += 3.0


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    folder = tmp_path_factory.mktemp("cmp")
    test = CreateKCTest("4.1")
    with VirtualKCTestRig(fmu) as rig:
        simulated = rig.run(test)
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "measured", _tie_rod_up)) as rig:
        made = measure(rig, test, simulated, seed=7)
    (folder / "rig").mkdir()
    measurement = write_spmm(made, folder / "rig", "bounce_4_1")["csv"]
    book = folder / "book.xlsx"
    shutil.copyfile(default_workbook(), book)
    _edit(book, {("measurement", "4.1"): "rig/bounce_4_1.csv", ("measurement", "1.1"): "rig/nothing_here.csv"})
    report = run_workbook(book, tests=["4.1", "1.1", "7.1"], jobs=1, report=True)
    expected = compare(read_measurement(measurement).result, simulated, test)
    return book, report, expected


def test_the_compared_row_gets_its_compare_sheet_and_the_compare_sheet(compared) -> None:
    book, report, expected = compared
    by_test = {t.test_no: t for t in report.tests}
    assert by_test["4.1"].status == "ok" and "T4.1 compare" in by_test["4.1"].sheets
    assert by_test["7.1"].status == "ok" and "T7.1 compare" not in by_test["7.1"].sheets
    wb = load_workbook(book)
    ws = wb["T4.1 compare"]
    rows = list(ws.iter_rows(min_row=5, max_col=9, values_only=True))
    table = {(r[0], r[1]): r for r in rows[: len(expected.metrics)]}
    for m in expected.metrics:
        r = table[(m.metric, m.location)]
        assert r[8] == m.flag
        if m.flag in ("ok", "OUT"):
            assert r[3] == pytest.approx(m.measured, rel=1e-12) and r[4] == pytest.approx(m.simulated, rel=1e-12)
    flagged = {(m.metric, m.location) for m in expected.out_of_band}
    assert flagged and ("bump steer", "FL") in flagged
    summary = wb["Compare"]
    assert summary["A1"].value == "K&C correlation: measured against simulated"
    listed = [r for r in summary.iter_rows(min_row=4, values_only=True) if r[0] is not None]
    assert {(r[1], r[2]) for r in listed if r[9] == "OUT"} == flagged
    assert all(r[0] == "4.1" and r[10] == "rig/bounce_4_1.csv" for r in listed)
    assert summary["A4"].hyperlink is not None and "T4.1 compare" in summary["A4"].hyperlink.location


def test_the_overlay_charts_draw_both_sides_from_cells(compared) -> None:
    book, _, _ = compared
    wb = load_workbook(book, read_only=True)
    names = wb.sheetnames
    with zipfile.ZipFile(book) as z:
        charts = [n for n in z.namelist() if n.startswith("xl/charts/chart")]
        refs = [[f.text for f in etree.fromstring(z.read(n)).iter(f"{C}f")] for n in charts]
    overlays = [r for r in refs if any("'T4.1 compare'!" in f for f in r)]
    assert len(overlays) == 8  # the bounce test's standard plots
    for formulas in overlays:
        assert any(f.startswith("'T4.1'!") for f in formulas)  # the simulated side from the channel sheet
    assert names.index("T4.1 compare") > names.index("T4.1")


def test_a_measurement_cell_naming_no_file_fails_its_row_only(compared) -> None:
    from openpyxl.utils import get_column_letter

    book, report, _ = compared
    row = next(t for t in report.tests if t.test_no == "1.1")
    header = [c.value for c in load_workbook(book, read_only=True)["Tests"][1]]
    cell = f"Tests!{get_column_letter(header.index('Measurement') + 1)}{row.row}"
    assert row.status == "failed"
    assert row.message.startswith(f"cell {cell}: expected an existing measurement file, got 'rig/nothing_here.csv'")


def test_the_report_is_a_correlation_report(compared) -> None:
    import subprocess

    book, report, _ = compared
    assert report.report == book.parent / "book report.pdf"
    text = subprocess.run(["pdftotext", str(report.report), "-"], capture_output=True, text=True, check=True).stdout
    assert "K&C correlation report" in text and "bounce_4_1.csv" in text and "OUT" in text


def test_a_run_without_the_measurement_takes_the_compare_sheet_away(compared, tmp_path) -> None:
    book, _, _ = compared
    again = tmp_path / "again.xlsx"
    shutil.copyfile(book, again)
    _edit(again, {("measurement", "4.1"): None})
    report = run_workbook(again, tests=["4.1"], jobs=1)
    assert report.tests[0].status == "ok"
    wb = load_workbook(again, read_only=True)
    assert "T4.1 compare" not in wb.sheetnames
    listed = [r for r in wb["Compare"].iter_rows(min_row=4, values_only=True) if r[0] is not None]
    assert listed == []


def test_a_comparison_that_fails_fails_its_row_and_the_report_says_so(compared, tmp_path) -> None:
    import subprocess

    from kcengine.results import files

    book, _, _ = compared
    again = tmp_path / "again.xlsx"
    shutil.copyfile(book, again)
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        other = files.save(rig.run(CreateKCTest("7.1")), tmp_path / "steering.csv")  # another test's cycle
    _edit(again, {("measurement", "4.1"): str(other)})
    report = run_workbook(again, tests=["4.1"], jobs=1, report=True)
    row = report.tests[0]
    assert row.status == "failed" and row.message.startswith(f"it ran, but its comparison with {other} failed: ")
    assert "T4.1" in row.sheets  # the run's own sheets stay
    assert any("its comparison failed this time; the old sheet 'T4.1 compare' removed" in line for line in report.log)
    assert "T4.1 compare" not in load_workbook(again, read_only=True).sheetnames
    text = subprocess.run(["pdftotext", str(report.report), "-"], capture_output=True, text=True, check=True).stdout
    assert "NOT COMPARED: it ran, but its comparison" in text


def test_a_copy_in_another_folder_names_the_measurement_from_there(compared, tmp_path) -> None:
    book, _, _ = compared
    into = tmp_path / "elsewhere" / "copy.xlsx"
    report = run_workbook(book, into=into, tests=["4.1"], jobs=1)
    assert report.tests[0].status == "ok"
    again = run_workbook(into, tests=["4.1"], jobs=1)  # the copy runs again as it is, comparing
    assert again.tests[0].status == "ok" and "T4.1 compare" in again.tests[0].sheets


def test_a_run_with_its_report_puts_the_car_on_the_rig_into_the_book(compared) -> None:
    import io

    import numpy as np
    from PIL import Image

    book, _, _ = compared
    wb = load_workbook(book)
    ws = wb["Car on rig"]
    assert ws["A1"].value == "The car on the rig" and "sample" in ws["A2"].value
    (image,) = ws._images
    picture = Image.open(io.BytesIO(image._data())).convert("RGB")
    pixels = np.asarray(picture).reshape(-1, 3)
    assert picture.size[0] > 400 and np.mean(np.any(pixels < 200, axis=1)) > 0.01  # lines drawn, not blank


def _set_setting(path, name: str, value) -> None:
    wb = load_workbook(path)
    ws = wb["Settings"]
    row = next(r for r in range(1, ws.max_row + 1) if ws.cell(row=r, column=1).value == name)
    ws.cell(row=row, column=2).value = value
    wb.save(path)


def test_a_measurement_without_a_time_channel_takes_the_settings_sampling(tmp_path) -> None:
    from kcengine.writeback.settings import SettingsError

    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = CreateKCTest("4.1")
    with VirtualKCTestRig(fmu) as rig:
        made = measure(rig, test, rig.run(test), seed=5)  # sampled per loop: 1024 a loop
    rows = [line.split(",")[1:] for line in write_spmm(made, tmp_path)["csv"].read_text().splitlines()]
    (tmp_path / "notime.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    book = tmp_path / "book.xlsx"
    shutil.copyfile(default_workbook(), book)
    _edit(book, {("measurement", "4.1"): "notime.csv"})
    refused = run_workbook(book, tests=["4.1"], jobs=1)
    assert refused.tests[0].status == "failed" and "samples_per_loop" in refused.tests[0].message
    _set_setting(book, "Measurement sampling", "1024 per loop")
    done = run_workbook(book, tests=["4.1"], jobs=1)
    assert done.tests[0].status == "ok" and "T4.1 compare" in done.tests[0].sheets
    _set_setting(book, "Measurement sampling", "fast")
    with pytest.raises(SettingsError, match=r"Settings.*expected a sample rate \('100 Hz'\) or samples per loop"):
        run_workbook(book, tests=["4.1"], jobs=1)


def test_a_row_on_the_books_tolerances_sheet_sets_that_metrics_band(compared, tmp_path) -> None:
    """The example book's Tolerances sheet (a header, no rows: the defaults) takes a row: bump steer at
    FL with a band wide enough for the 3 mm tie rod is no longer flagged there; FR still is."""
    book, _, _ = compared
    again = book.with_name("tolerances.xlsx")  # beside it: its Measurement cell names rig/ from there
    shutil.copyfile(book, again)
    wb = load_workbook(again)
    wb["Tolerances"].append(["bump steer", "FL", 50.0, None, "a wide band for this test"])
    wb.save(again)
    report = run_workbook(again, tests=["4.1"], jobs=1)
    assert report.tests[0].status == "ok", report.tests[0].message
    rows = [r for r in load_workbook(again, read_only=True)["Compare"].iter_rows(min_row=4, values_only=True)
            if r[0] == "4.1" and r[1] == "bump steer"]
    flags = {r[2]: r[9] for r in rows}
    assert flags["FL"] == "ok" and flags["FR"] == "OUT"
