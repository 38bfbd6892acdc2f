"""The workbook's Tune sheet (kcengine.writeback.tune_sheet): a fit defined in a copy of the example
workbook (written with openpyxl, as a user would) to a synthetic measurement (the hidden car's bounce
run, saved as a kcrig CSV result file), run on the real FMU; the hidden value recovered, the Tune
results sheet read back with openpyxl, the tuned car loaded as a vehicle file; bad cells named and
the book left byte-identical."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from openpyxl import load_workbook

from kcengine.design import vehicle_with
from kcengine.run.rig import VirtualKCTestRig, run_test
from kcengine.spec import default_workbook
from kcengine.spec.layout import TestSpecError
from kcengine.spec.workbook import read_tests
from kcengine.vehicle import load_vehicle
from kcengine.writeback.tune_sheet import TUNE_RESULTS_SHEET, run_tune_sheet
from tests.conftest import FMU_PATH, require_built

CAR = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
TIE_ROD_Z = "front.hardpoints.tierod_outer.z"
HIDDEN = 304.0  # the base car has 300 mm


@pytest.fixture(scope="module")
def measured(tmp_path_factory) -> Path:
    """The hidden car's bounce (4.1) saved as a kcrig CSV result file: the synthetic measurement."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    folder = tmp_path_factory.mktemp("tune-sheet")
    truth = vehicle_with(load_vehicle(CAR), {TIE_ROD_Z: HIDDEN}, folder)
    with VirtualKCTestRig(FMU_PATH, vehicle=truth) as rig:
        result = run_test(rig, read_tests(default_workbook())["4.1"])
    return result.save(folder / "bounce_measured.csv")


def _book(tmp_path: Path, rows: list[list]) -> Path:
    path = Path(shutil.copy(default_workbook(), tmp_path / "book.xlsx"))
    wb = load_workbook(path)
    sheet = wb.create_sheet("Tune")
    for row in rows:
        sheet.append(row)
    wb.save(path)
    return path


def _rows(measurement: Path) -> list[list]:
    return [["Tune"], ["Vehicle file", str(CAR)], ["Output vehicle file", "tuned.json"], ["Jobs", None], [],
            ["Key", "Lower", "Upper", "Scale"], [TIE_ROD_Z, 290, 310, "linear"], [],
            ["Test", "Measurement", "Channels"], ["4.1", measurement.name, "FL toe, FL camber"]]


def test_a_tune_sheet_recovers_the_hidden_value_and_writes_results_and_the_tuned_car(tmp_path, measured):
    shutil.copy(measured, tmp_path / measured.name)  # named relative to the book
    path = _book(tmp_path, _rows(measured))
    base_digest = hashlib.sha256(CAR.read_bytes()).hexdigest()
    before = {name: [list(r) for r in load_workbook(path)[name].iter_rows(values_only=True)]
              for name in load_workbook(path).sheetnames}
    steps = []
    found, written, car = run_tune_sheet(path, progress=lambda n, cost: steps.append((n, cost)))
    assert written == path and car == tmp_path / "tuned.json"
    assert found.values[TIE_ROD_Z] == pytest.approx(HIDDEN, rel=0.01)
    assert steps and steps[-1][1] < 1e-3 * steps[0][1]
    wb = load_workbook(path)
    assert wb.sheetnames == [*before, TUNE_RESULTS_SHEET]
    for name, values in before.items():  # the user's sheets as they were
        assert [list(r) for r in wb[name].iter_rows(values_only=True)] == values, name
    rows = [list(r) for r in wb[TUNE_RESULTS_SHEET].iter_rows(values_only=True)]
    assert rows[3][:7] == ["Parameter", "Unit", "Start", "Fitted", "Sigma", "Lower 95%", "Upper 95%"]
    key, unit, start, fitted, sigma, lower, upper = rows[4][:7]
    assert (key, unit, start) == (TIE_ROD_Z, "mm", 300.0)
    assert fitted == pytest.approx(HIDDEN, rel=0.01) and lower <= fitted <= upper and sigma >= 0
    assert fitted == found.values[TIE_ROD_Z]  # as the fit found it, bit for bit
    labels = [r[0] for r in rows]
    assert "Not pinned down by the data" in labels
    at = labels.index("Test")
    assert rows[at][:4] == ["Test", "Item", "RMS start", "RMS fitted"]
    items = {(r[0], r[1]): (r[2], r[3]) for r in rows[at + 1:at + 3]}
    assert set(items) == {("4.1", "FL toe"), ("4.1", "FL camber")}
    assert all(fit < start for start, fit in items.values())
    corr = labels.index("Correlation")
    assert rows[corr][:2] == ["Correlation", TIE_ROD_Z] and rows[corr + 1][0] == TIE_ROD_Z
    assert rows[corr + 1][1] == pytest.approx(1.0)
    tuned = load_vehicle(car)  # checked as any vehicle file
    assert json.loads(car.read_text())["front"]["hardpoints"]["tierod_outer"][2] == pytest.approx(HIDDEN, rel=0.01)
    assert tuned.name == load_vehicle(CAR).name
    assert hashlib.sha256(CAR.read_bytes()).hexdigest() == base_digest


def _bad(rows: list[list], k: int, row: list) -> list[list]:
    rows = [list(r) for r in rows]
    rows[k] = row
    return rows


@pytest.mark.parametrize(("change", "words"), [
    ((2, ["Output vehicle file", None]), ("B3", "Output vehicle file")),
    ((2, ["Output vehicle file", str(CAR)]), ("B3", "other than the base car's")),
    ((2, ["Output vehicle file", "book.xlsx"]), ("B3", "expected a .json file")),  # the book itself (review)
    ((2, ["Output vehicle file", "bounce_measured.csv"]), ("B3", "expected a .json file")),
    ((3, ["Jobs", 0]), ("B4", "whole number >= 1")),
    ((6, [TIE_ROD_Z, 290, 310, "cubic"]), ("D7", "linear or log")),
    ((9, ["9.9", "bounce_measured.csv", "FL toe"]), ("A10", "test numbers of the Tests sheet")),
    ((9, ["4.1", "no_such_file.csv", "FL toe"]), ("B10", "an existing measurement file")),
    ((9, ["4.1", "bounce_measured.csv", "FL toe, FL nonsense"]), ("C10", "channels the measurement has")),
])
def test_a_bad_tune_sheet_is_named_and_leaves_the_book_as_it_was(tmp_path, measured, change, words):
    shutil.copy(measured, tmp_path / measured.name)
    path = _book(tmp_path, _bad(_rows(measured), *change))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    with pytest.raises(TestSpecError) as info:
        run_tune_sheet(path)
    text = str(info.value)
    assert all(w in text for w in words) and "Tune" in text, text
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert not (tmp_path / "tuned.json").exists()


def test_kcrig_tune_sheet_into_a_copy_leaves_the_book_as_it_was(tmp_path, measured, capsys):
    from kcengine.cli import main

    shutil.copy(measured, tmp_path / measured.name)
    rows = _rows(measured)
    rows[6] = [TIE_ROD_Z, 290, 310]  # scale blank: linear
    rows.extend([[], ["Test", "Metric", "Location", "Value", "Tolerance"]])  # an empty target table
    path = _book(tmp_path, rows)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    copy = tmp_path / "copy.xlsx"
    assert main(["tune", str(path), "--sheet", "--into", str(copy)]) == 0
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert f"results -> {copy}" in capsys.readouterr().out
    fitted = next(r for r in load_workbook(copy)[TUNE_RESULTS_SHEET].iter_rows(values_only=True) if r[0] == TIE_ROD_Z)
    assert fitted[3] == pytest.approx(HIDDEN, rel=0.01)
    assert main(["tune", str(path), "--sheet", "--vehicle", str(CAR)]) == 1  # the sheet names it: refused
    assert "give no --param" in capsys.readouterr().err
