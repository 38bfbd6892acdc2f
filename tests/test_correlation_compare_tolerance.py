"""Tolerance bands (kcengine.correlation.tolerance): defaults, overrides from a CSV or a workbook sheet, errors."""

from __future__ import annotations

import csv
import math
import pickle
from pathlib import Path

import pytest
from openpyxl import Workbook

from kcengine.analysis.metrics import METRICS
from kcengine.correlation.tolerance import (
    ANY_METRIC,
    SHEET,
    Band,
    ToleranceError,
    base_name,
    default_bands,
    read_bands,
)
from kcengine.spec import TestSpecError

DEFAULTS = Path(__file__).resolve().parents[1] / "kcengine" / "data" / "tolerances.csv"


def test_every_default_row_names_a_registered_metric_and_every_metric_has_a_band():
    with DEFAULTS.open(encoding="utf-8") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    bases = {base_name(m) for m in METRICS}
    names = [r["metric"] for r in rows]
    assert ANY_METRIC in names
    assert set(names) - {ANY_METRIC} <= bases
    assert len(names) == len(set(names))
    assert bases - set(names) == set()  # each metric has a band of its own (not only the catch-all)
    assert all(r["why"].strip() for r in rows)
    bands = default_bands()
    assert len(bands) == len(rows)
    for metric in METRICS:
        assert bands.band_for(metric, "FL") is not None


def test_the_band_is_the_wider_of_absolute_and_relative():
    band = Band("bump steer", "", 0.5, 0.10)
    assert band.allowed(2.0) == 0.5
    assert band.allowed(-9.0) == pytest.approx(0.9)
    assert Band("x", "", None, 0.1).allowed(0.0) == 0.0
    assert Band("x", "", 2.0, None).allowed(1e6) == 2.0
    assert Band("x", "", 2.0, 0.1).allowed(math.nan) == 2.0
    assert band.describe("deg/m") == "+-0.5 deg/m or 10 %"


def test_the_most_specific_row_wins(tmp_path):
    path = tmp_path / "bands.csv"
    path.write_text("# our targets\nmetric,location,abs [unit],rel\n"
                    "lateral force toe,,0.01,\n"
                    "lateral force toe (in phase),RL,,20 %\n"
                    "*,R,,0.3\n"
                    "bump steer,FL,1.5,0.2\n", encoding="utf-8")
    bands = read_bands(path)
    rl = bands.band_for("lateral force toe (in phase)", "RL")
    assert (rl.abs, rl.rel) == (None, pytest.approx(0.2))
    assert "row 4" in rl.source
    fl = bands.band_for("lateral force toe (anti phase)", "FL")
    assert (fl.abs, fl.rel) == (0.01, None)
    assert bands.band_for("bump steer", "FL").abs == 1.5
    assert bands.band_for("bump steer", "FR").abs == 0.5  # the default stays beside the override
    assert bands.band_for("roll stiffness", "R").abs == 20  # the metric's own default before '*' at R
    assert bands.band_for("steering ratio", "R").rel == 0.03


def test_a_workbook_sheet_overrides_the_defaults(tmp_path):
    path = tmp_path / "book.xlsx"
    book = Workbook()
    book.active.title = "Tests"
    sheet = book.create_sheet(SHEET)
    sheet.append(["Metric", "Location", "Abs", "Rel"])
    sheet.append(["ride rate", None, 1.0, None])
    sheet.append([None, None, None, None])
    cell = sheet.cell(row=4, column=4, value=0.08)
    cell.number_format = "0%"
    sheet.cell(row=4, column=1, value="wheel rate")
    book.save(path)
    bands = read_bands(path)
    assert (bands.band_for("ride rate", "FL").abs, bands.band_for("ride rate", "FL").rel) == (1.0, None)
    assert bands.band_for("wheel rate", "RR").rel == pytest.approx(0.08)
    assert "sheet Tolerances row 4" in bands.band_for("wheel rate", "RR").source


def _sheet(tmp_path: Path, rows: list[list[object]], name: str = SHEET) -> Path:
    path = tmp_path / "bad.xlsx"
    book = Workbook()
    sheet = book.active
    sheet.title = name
    for row in rows:
        sheet.append(row)
    book.save(path)
    return path


HEADER = ["metric", "location", "abs", "rel"]


@pytest.mark.parametrize(("row", "column", "cell", "expected", "got"), [
    (["bump stear", None, 1, None], "metric", "A2", "close: bump steer", "'bump stear'"),
    ([None, "FL", 1, None], "metric", "A2", "a metric name", "a blank cell"),
    (["bump steer", "front", 1, None], "location", "B2", "one of FL, FR, RL, RR, F, R, total", "'front'"),
    (["bump steer", None, -1, None], "abs", "C2", "a number >= 0", "-1"),
    (["bump steer", None, "half", None], "abs", "C2", "a number >= 0", "'half'"),
    (["bump steer", None, None, 10], "rel", "D2", "0.1 or '10 %' for ten percent", "10"),
    (["bump steer", None, None, "ten %"], "rel", "D2", "a fraction", "'ten %'"),
    (["bump steer", None, None, None], "abs", "C2", "an absolute or a relative band", "both 'abs' and 'rel' blank"),
])
def test_a_bad_cell_is_named(tmp_path, row, column, cell, expected, got):
    path = _sheet(tmp_path, [HEADER, row])
    with pytest.raises(ToleranceError) as info:
        read_bands(path)
    error = info.value
    assert isinstance(error, TestSpecError)  # named as a bad cell of the Tests sheet is
    assert (error.workbook, error.sheet, error.row, error.column, error.cell) == (str(path), SHEET, 2, column, cell)
    assert expected in error.expected and error.got == got
    text = str(error)
    assert text.startswith(f"workbook '{path}', sheet 'Tolerances', row 2, column '{column}', cell Tolerances!{cell}: "
                           f"expected ")
    again = pickle.loads(pickle.dumps(error))
    assert str(again) == text and again.cell == cell


def test_bad_tables_are_named(tmp_path):
    with pytest.raises(ToleranceError, match=r"row 3, column 'metric', cell Tolerances!A3: expected one row per metric"):
        read_bands(_sheet(tmp_path, [HEADER, ["trail", "FL", 1, None], ["trail", "FL", 2, None]]))
    with pytest.raises(ToleranceError, match=r"expected a sheet 'Tolerances', got the sheets 'Other'"):
        read_bands(_sheet(tmp_path, [HEADER], name="Other"))
    with pytest.raises(ToleranceError, match=r"row 1: expected a header row .* \(missing: rel\)"):
        read_bands(_sheet(tmp_path, [["metric", "location", "abs"]]))
    csv_path = tmp_path / "bands.csv"
    csv_path.write_text("metric,location,abs,rel\nKPI,FL,x,\n", encoding="utf-8")
    with pytest.raises(ToleranceError, match=r"sheet '.*bands.csv', row 2, column 'abs': expected a number") as info:
        read_bands(csv_path)
    assert (info.value.workbook, info.value.cell) == (None, None)
    with pytest.raises(ToleranceError, match=r"expected a .csv file or a workbook"):
        read_bands(tmp_path / "bands.txt")
