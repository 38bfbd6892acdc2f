"""The workbook's DOE sheet (kcengine.writeback.doe_sheet): a design defined in a copy of the example
workbook (written with openpyxl, as a user would), run on the real FMU, its DOE results sheet read back
with openpyxl and compared with run_design's table; the book's other sheets kept; bad cells named."""

from __future__ import annotations

import hashlib
import math
import shutil
from pathlib import Path

import pytest
from openpyxl import load_workbook

from kcengine.design import DesignParameter, latin_hypercube, run_design
from kcengine.spec import default_workbook
from kcengine.spec.layout import TestSpecError
from kcengine.spec.workbook import read_tests
from kcengine.writeback.doe_sheet import DOE_RESULTS_SHEET, run_doe_sheet
from tests.conftest import FMU_PATH, require_built

CAR = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
SPRING, TIE_ROD_Z = "front.spring.rate_N_per_mm", "front.hardpoints.tierod_outer.z"


def _book(tmp_path: Path, rows: list[list]) -> Path:
    path = Path(shutil.copy(default_workbook(), tmp_path / "book.xlsx"))
    wb = load_workbook(path)
    sheet = wb.create_sheet("DOE")
    for row in rows:
        sheet.append(row)
    wb.save(path)
    return path


LHS = [["Design of experiments"], ["Design", "Latin hypercube"], ["Variants", 3], ["Seed", 4],
       ["Tests", "4.1"], ["Vehicle file", str(CAR)], [], ["Key", "Lower", "Upper", "Scale"],
       [SPRING, 20, 36, "log"], [TIE_ROD_Z, 290, 310]]


def test_a_doe_sheet_runs_and_its_results_come_back_into_the_book(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    path = _book(tmp_path, LHS)
    before = {name: [list(r) for r in load_workbook(path)[name].iter_rows(values_only=True)]
              for name in load_workbook(path).sheetnames}
    run, written = run_doe_sheet(path)
    assert written == path
    design = latin_hypercube([DesignParameter(SPRING, 20, 36, "log"), DesignParameter(TIE_ROD_Z, 290, 310)], 3, seed=4)
    expected = run_design(design, [read_tests(default_workbook())["4.1"]], CAR, fmu_path=FMU_PATH).table()
    wb = load_workbook(path)
    assert wb.sheetnames == [*before, DOE_RESULTS_SHEET]
    for name, values in before.items():  # the user's sheets as they were
        assert [list(r) for r in wb[name].iter_rows(values_only=True)] == values, name
    rows = list(wb[DOE_RESULTS_SHEET].iter_rows(values_only=True))
    header = rows[3]
    assert header[:3] == ("Variant", f"{SPRING} [N/mm]", f"{TIE_ROD_Z} [mm]") and header[-1] == "Failed"
    body = rows[4:7]
    assert [r[0] for r in body] == [1, 2, 3]
    for r, (_, want) in zip(body, expected.iterrows(), strict=True):
        for column, got in zip(header[1:-1], r[1:-1], strict=True):
            key = column.rsplit(" [", 1)[0] if column.rsplit(" [", 1)[0] in expected.columns else column
            value = float(want[key])
            assert (got is None and math.isnan(value)) or got == value, column  # bit for bit
    assert "Latin hypercube design, 3 variants" in rows[1][0]


def test_running_it_again_replaces_the_results_sheet(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    path = _book(tmp_path, LHS)
    run_doe_sheet(path)
    run_doe_sheet(path)
    assert load_workbook(path).sheetnames.count(DOE_RESULTS_SHEET) == 1


def _refused(tmp_path: Path, change: tuple[int, list]) -> TestSpecError:
    """The error of running the example DOE sheet with row ``change[0]`` replaced; the book byte-identical."""
    rows = [list(r) for r in LHS]
    k, row = change
    rows[k] = row
    path = _book(tmp_path, rows)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    with pytest.raises(TestSpecError) as info:
        run_doe_sheet(path)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    return info.value


@pytest.mark.parametrize(("change", "words"), [
    ((1, ["Design", "Monte Carlo"]), ("B2", "full factorial, Latin hypercube, Sobol or table")),
    ((4, ["Tests", None]), ("B5", "a row 'Tests'")),
    ((8, [SPRING, "soft", 36]), ("B9", "lower bound")),
    ((9, [TIE_ROD_Z, 290, 310, "cubic"]), ("D10", "linear or log")),
    ((9, ["front.tierod.z", 290, 310]), ("no such vehicle-file key",)),
])
def test_a_bad_doe_sheet_is_named_and_leaves_the_book_as_it_was(tmp_path, change, words):
    text = str(_refused(tmp_path, change))
    assert all(w in text for w in words) and "DOE" in text, text


def test_kcrig_doe_sheet_into_a_copy_leaves_the_book_as_it_was(tmp_path, capsys):
    from kcengine.cli import main

    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    path = _book(tmp_path, LHS)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    copy = tmp_path / "copy.xlsx"
    assert main(["doe", str(path), "--sheet", "--into", str(copy)]) == 0
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert DOE_RESULTS_SHEET in load_workbook(copy).sheetnames
    assert f"-> {copy}" in capsys.readouterr().out
    assert main(["doe", str(path), "--sheet", "--tests", "4.1"]) == 1  # the sheet names them: refused
    assert "give no --param, --tests or --vehicle" in capsys.readouterr().err


@pytest.mark.parametrize(("change", "cell", "words"), [
    ((2, ["Variants", 10**9]), "B3", "at most 100000"),
    ((1, ["Design", "Sobol"]), "B3", "power of two"),  # Variants 3
    ((9, [SPRING, 20, 36]), "A10", "each key once"),
    ((9, [TIE_ROD_Z, 310, 290]), "A10", "lower < upper"),
])
def test_a_design_the_cells_do_not_allow_names_the_cell(tmp_path, change, cell, words):
    error = _refused(tmp_path, change)
    assert error.cell == cell and words in str(error), str(error)


def test_a_table_cell_past_column_z_is_named_by_its_letters(tmp_path):
    keys = [f"front.hardpoints.lca_outer.{a}" for a in "xyz"]
    header = ["Variant", *keys, *[f"k{j}" for j in range(30)]]
    rows = [["Design", "table"], ["Tests", "4.1"], ["Vehicle file", str(CAR)], header,
            [1, 0.0, 700.0, 160.0, *([1.0] * 26), "text", 1.0, 1.0, 1.0]]
    from kcengine.writeback.doe_sheet import read_doe_sheet

    with pytest.raises(TestSpecError) as info:
        read_doe_sheet(rows, "book.xlsx", tmp_path)
    assert info.value.cell == "AE5", str(info.value)  # A the variant, B-D the point, E-AD 26 numbers, then the text
