"""The write-back flow's plan (kcengine.writeback): what goes into the book, checked against things
computed apart from it: the result files read back with pandas and csv, suite_metrics of the results
read back from those files, the channel table, and the expected charts written out here by hand.

The book is a copy of the example workbook read with openpyxl into memory (:class:`MemoryBook`, a
BookAdapter that renders the plan's cells into a grid so a second run reads what the first wrote);
the tests run on the real FMU.
"""

from __future__ import annotations

import csv
import datetime as dt
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook
from openpyxl.utils import get_column_letter

from kcengine.analysis.metrics import METRICS, suite_metrics
from kcengine.errors import KcrigError
from kcengine.results import files
from kcengine.spec import RUN_COLUMNS, TESTS_SHEET, TestSpecError, default_workbook
from kcengine.writeback.flow import run_book
from kcengine.writeback.plan import BookUpdate, Cells, Numbers, SheetSpec
from kcengine.writeback.settings import SettingsError, read_settings
from tests.conftest import FMU_PATH, require_built
from tests.test_writeback_workbook import _edit

TESTS = ["1.1", "2.5", "4.1", "5.1", "7.1"]


class MemoryBook:
    """A book held as values in memory: read from an .xlsx with openpyxl, updates rendered as cells."""

    def __init__(self, path: Path, selected: tuple[int, ...] = ()) -> None:
        self.path = path
        wb = load_workbook(path, data_only=True)
        self.values = {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}
        self.specs: dict[str, SheetSpec] = {}
        self.updates: list[BookUpdate] = []
        self.selected = selected
        self.committed = self.abandoned = False

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def folder(self) -> Path:
        return self.path.parent

    def sheet_names(self) -> list[str]:
        return list(self.values)

    def read_values(self, sheet: str, rows: int | None = None) -> list[list[object]]:
        return self.values[sheet][:rows]

    def selected_rows(self, sheet: str) -> list[int]:
        return list(self.selected)

    def sheet_marks(self) -> dict[str, str]:
        return {name: spec.mark for name, spec in self.specs.items() if spec.mark and name in self.values}

    def _set(self, sheet: str, row: int, col: int, value: object) -> None:
        grid = self.values[sheet]
        while len(grid) < row:
            grid.append([])
        line = grid[row - 1]
        line.extend([None] * (col - len(line)))
        line[col - 1] = value

    def apply(self, update: BookUpdate) -> None:
        self.updates.append(update)
        for name in update.removed:
            self.values.pop(name, None)
            self.specs.pop(name, None)
        for spec in update.sheets:
            self.specs[spec.name] = spec
            self.values[spec.name] = []
            for block in spec.blocks:
                if isinstance(block, Cells):
                    for i, line in enumerate(block.values):
                        for j, v in enumerate(line):
                            self._set(spec.name, block.row + i, block.col + j, v)
        for cell in update.cells:
            self._set(cell.sheet, cell.row, cell.col, cell.value)

    def status(self, text: str) -> None:
        pass

    def commit(self) -> None:
        self.committed = True

    def abandon(self) -> None:
        self.abandoned = True


def _copy(tmp_path: Path, name: str = "book.xlsx") -> Path:
    path = tmp_path / name
    shutil.copy(default_workbook(), path)
    return path


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The example workbook run with TESTS (in this process): (book, report)."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    book = MemoryBook(_copy(tmp_path_factory.mktemp("book")))
    report = run_book(book, tests=TESTS, jobs=1)
    return book, report


def _numbers(spec: SheetSpec) -> Numbers:
    """The sheet's samples as one block from (6, 1) (the flow writes the time and the channels apart)."""
    blocks = sorted((b for b in spec.blocks if isinstance(b, Numbers)), key=lambda b: b.col)
    assert [b.row for b in blocks] == [6] * len(blocks)
    assert [b.col for b in blocks] == list(np.cumsum([1] + [b.data.shape[1] for b in blocks[:-1]]))
    return Numbers(6, 1, np.column_stack([b.data for b in blocks]))


def _header(book: MemoryBook, sheet: str, row: int) -> list[object]:
    return book.values[sheet][row - 1]


def book_columns(book) -> list[int]:
    """The columns of the Tests sheet's header row that hold a header, after the write."""
    header = book.values[TESTS_SHEET][0]
    return [j for j, v in enumerate(header, 1) if v not in (None, "")]


def test_every_test_ran_and_its_row_says_so(written):
    book, report = written
    assert [t.test_no for t in report.tests] == TESTS and all(t.status == "ok" for t in report.tests)
    assert book.committed and not book.abandoned
    header = book.values[TESTS_SHEET][0]
    col = {c.key: header.index(c.header) + 1 for c in RUN_COLUMNS.values()}
    for t in report.tests:
        row = book.values[TESTS_SHEET][t.row - 1]
        assert row[0] == t.test_no
        assert row[col["status"] - 1] == "ok" and row[col["message"] - 1] is None
        assert isinstance(row[col["ran_at"] - 1], dt.datetime)
        assert (book.folder / row[col["result_file"] - 1]).resolve() == t.result_file.resolve()
        assert t.sheets == (f"T{t.test_no}", f"T{t.test_no} charts")
    first = book.updates[0]  # every row shows running before the first test starts
    assert {c.value for c in first.cells if c.col == col["status"]} == {"running"}
    page = first.page_setups[TESTS_SHEET]
    # readable: at most 14 columns a page beside the 3 repeated ones, on as few pages as that allows
    assert page.landscape and page.title_cols == (1, 3)
    n = max(book_columns(book))
    assert (n - 3) / page.fit_width <= 14 < (n - 3) / (page.fit_width - 1)


def test_channel_sheet_holds_the_result_file_exactly(written):
    book, report = written
    for t in report.tests:
        spec = book.specs[f"T{t.test_no}"]
        frame = pd.read_csv(t.result_file, comment="#", header=[0, 1])
        with open(t.result_file, newline="") as f:
            tags = {row[0]: row[1:] for row in csv.reader(f) if row and row[0].startswith("#")}
        data = _numbers(spec).data
        n_channels = frame.shape[1]
        assert data.shape[0] == len(frame) and spec.freeze == (6, 2)
        np.testing.assert_array_equal(data[:, :n_channels], frame.to_numpy())  # bit for bit, NaN included
        assert _header(book, spec.name, 3)[:n_channels] == [name for name, _ in frame.columns]
        assert _header(book, spec.name, 4)[:n_channels] == [unit for _, unit in frame.columns]
        assert _header(book, spec.name, 2)[1:n_channels] == [int(v) for v in tags["#channel"]]
        offsets = [None if v == "" or math.isnan(float(v)) else float(v) for v in tags["#setup_offset"]]
        assert _header(book, spec.name, 5)[1:n_channels] == offsets


def test_a_hub_excited_test_carries_its_hub_loads_as_input_columns(written):
    book, _ = written
    spec = book.specs["T2.5"]
    names = _header(book, "T2.5", 3)
    assert names[-4:] == ["FL hub Fx", "FR hub Fx", "RL hub Fx", "RR hub Fx"]
    assert _header(book, "T2.5", 2)[-4:] == ["input"] * 4
    hub = _numbers(spec).data[:, -4:]
    assert np.max(np.abs(hub)) > 100  # the traction test pulls at the hubs (N)
    # the rig's own record of the hub loads (the schedule the result file carries) says the same
    result = files.load(book.folder / "book results" / "test_2.5.csv")
    times, values = result.schedule.inputs["FL.hub_Fx"]
    np.testing.assert_allclose(hub[:, 0], np.interp(result.time, times, values), rtol=0, atol=1e-9)


# The charts each test type must have (issue 10), written out by hand: title -> (x, [y per series]).
_GEOMETRY = ("toe", "camber", "wheel centre x", "wheel centre y")
EXPECTED = {
    "4.1": {f"{axle} {q} vs wheel travel": [(f"{c} wheel travel", f"{c} {q}") for c in corners]
            for axle, corners in (("Front", ("FL", "FR")), ("Rear", ("RL", "RR"))) for q in _GEOMETRY},
    "5.1": {**{f"{axle} {q} vs roll angle": [("table roll", f"{c} {q}") for c in corners]
               for axle, corners in (("Front", ("FL", "FR")), ("Rear", ("RL", "RR"))) for q in _GEOMETRY},
            "Front axle pad loads over time": [("time", "FL Fz"), ("time", "FR Fz")],
            "Rear axle pad loads over time": [("time", "RL Fz"), ("time", "RR Fz")]},
    "1.1": {f"{axle} {q} vs pad lateral force": [(f"{c} Fy", f"{c} {q}") for c in corners]
            for axle, corners in (("Front", ("FL", "FR")), ("Rear", ("RL", "RR"))) for q in ("toe", "camber")},
    "2.5": {f"{axle} {q} vs hub longitudinal force": [(f"{c} hub Fx", f"{c} {q}") for c in corners]
            for axle, corners in (("Front", ("FL", "FR")), ("Rear", ("RL", "RR"))) for q in ("toe", "camber")},
    "7.1": {"Road-wheel steer angles vs handwheel angle": [("handwheel angle", "FL steer"),
                                                           ("handwheel angle", "FR steer")],
            "Rack force vs handwheel angle": [("handwheel angle", "rack force")]},
}


@pytest.mark.parametrize("test_no", TESTS)
def test_chart_series_point_at_the_right_columns_and_rows(written, test_no):
    book, _ = written
    charts = book.specs[f"T{test_no} charts"].charts
    names = _header(book, f"T{test_no}", 3)
    samples = _numbers(book.specs[f"T{test_no}"]).data.shape[0]
    got = {}
    for chart in charts:
        pairs = []
        for s in chart.series:
            assert s.sheet == f"T{test_no}" and (s.first_row, s.last_row) == (6, 5 + samples)
            assert s.points == samples
            pairs.append((names[s.x_col - 1], names[s.y_col - 1]))
        got[chart.title] = pairs
    assert got == EXPECTED[test_no]
    anchors = [(c.row, c.col) for c in charts]
    assert len(set(anchors)) == len(anchors)  # no chart on top of another


def test_compliance_and_bounce_tests_get_a_png_of_their_loops(written):
    book, _ = written
    for test_no in ("1.1", "4.1"):
        (picture,) = book.specs[f"T{test_no} charts"].pictures
        assert picture.png.startswith(b"\x89PNG\r\n\x1a\n") and len(picture.png) < 200_000
        assert picture.row > max(c.row for c in book.specs[f"T{test_no} charts"].charts)


def test_summary_equals_suite_metrics_of_the_result_files(written):
    book, report = written
    expected = suite_metrics({t.test_no: files.load(t.result_file) for t in report.tests})
    grid = book.values["Summary"]
    part, header, seen = None, None, 0
    parts = {"Front axle": ("FL", "FR", "F"), "Rear axle": ("RL", "RR", "R")}
    for line in grid:
        line = list(line) + [None] * 9
        if line[0] in parts:
            part = parts[line[0]]
            continue
        if line[0] == "Metric":
            header = line
            assert header[2:4] == list(part[:2])
            continue
        if part is None or line[6] is None:
            continue
        test, metric = line[6], line[0]
        rows = expected[(expected.test == test) & (expected.metric == metric)]
        by_location = dict(zip(rows.location, rows.value))
        for k, location in enumerate((*part, "total")):
            # a vehicle total is shown once, in the front part
            want = by_location.get(location) if location != "total" or part[2] == "F" else None
            value = line[2 + k]
            if want is None or not math.isfinite(want):
                assert value is None, (test, metric, location)
            else:
                assert value == pytest.approx(want, rel=1e-12, abs=1e-12), (test, metric, location)
                seen += 1
        assert line[1] == rows.unit.iloc[0]
    finite = expected[np.isfinite(expected.value.astype(float))]
    assert seen == len(finite)  # every finite metric is on the sheet, once


def test_each_metric_name_links_to_its_definition(written):
    book, _ = written
    summary = book.specs["Summary"]
    metrics = book.values["Metrics"]
    assert [r[0] for r in metrics[1:]] == list(METRICS)
    assert len(summary.links) > 20
    for link in summary.links:
        name = book.values["Summary"][link.row - 1][link.col - 1]
        sheet, cell = link.target.split("!")
        assert sheet == "'Metrics'" and cell.startswith("A")
        row = metrics[int(cell[1:]) - 1]
        assert row[0] == name and row[3] == METRICS[name].description
    assert summary.row_breaks and summary.page.fit_width == 1  # one page per axle


def test_a_second_run_replaces_its_tests_rows_and_keeps_the_others(written):
    book, _ = written
    before = [list(r) for r in book.values["Summary"]]
    log_before = [list(r) for r in book.values["Log"]]
    report = run_book(book, tests=["4.1"], jobs=1)
    assert [t.test_no for t in report.tests] == ["4.1"]
    after = book.values["Summary"]
    kept = [r for r in before if len(r) > 6 and r[6] not in (None, "Test", "4.1")]
    assert kept and all(r in after for r in kept)
    new_41 = [r for r in after if len(r) > 8 and r[6] == "4.1"]
    old_41 = [r for r in before if len(r) > 8 and r[6] == "4.1"]
    assert len(new_41) == len(old_41) and all(r[8] >= o[8] for r, o in zip(new_41, old_41))
    log_after = book.values["Log"]
    assert len(log_after) > len(log_before) and log_after[: len(log_before)] == log_before  # appended to
    assert "4.1" in str(log_after[len(log_before):])


def _with_cells(tmp_path: Path, changes: dict[tuple[str, str], object]) -> tuple[MemoryBook, dict[str, int]]:
    """A copy of the example workbook whose Tests cells (column key or run column key, row) are changed."""
    path = _copy(tmp_path)
    rows = _edit(path, changes)
    return MemoryBook(path), rows


def test_a_bad_row_fails_alone_with_its_cell_named(tmp_path):
    book, rows = _with_cells(tmp_path, {("cycle_time", "4.2"): "sixty", ("vehicle", "0"): "no_such_car.json"})
    report = run_book(book, tests=["0", "4.2", "6.1"], jobs=1)
    by = {t.test_no: t for t in report.tests}
    assert by["6.1"].status == "ok"
    assert by["4.2"].status == "failed" and "Cycle time" in by["4.2"].message and "sixty" in by["4.2"].message
    assert by["0"].status == "failed" and "no_such_car.json" in by["0"].message and "Tests!" in by["0"].message
    header = book.values[TESTS_SHEET][0]
    status, message = header.index("Status"), header.index("Message")
    assert book.values[TESTS_SHEET][rows["4.2"] - 1][status] == "failed"
    assert book.values[TESTS_SHEET][rows["4.2"] - 1][message] == by["4.2"].message
    assert "T4.2" not in book.values and "T6.1" in book.values
    assert any(r[1] == "error" and "4.2" in r[2] for r in book.values["Log"][1:])


def test_the_run_column_and_the_selection_choose_the_rows(tmp_path):
    book, rows = _with_cells(tmp_path, {("run", "0"): "x", ("run", "6.1"): True})
    report = run_book(book, jobs=1)
    assert [t.test_no for t in report.tests] == ["0", "6.1"]
    chosen = MemoryBook(book.path, selected=(rows["6.2"], 1, 500))
    assert [t.test_no for t in run_book(chosen, use_selection=True, jobs=1).tests] == ["6.2"]
    with pytest.raises(TestSpecError, match="selection"):
        run_book(MemoryBook(book.path, selected=(1,)), use_selection=True, jobs=1)


def test_settings_relative_paths_defaults_and_a_bad_cell(tmp_path):
    (tmp_path / "cars").mkdir()
    car = tmp_path / "cars" / "car.json"
    car.write_text("{}")
    rows = [["Setting", "Value", "Meaning"], ["Vehicle file", "cars/car.json"], ["Result format", "MAT"],
            ["Jobs", 2]]
    settings = read_settings(rows, tmp_path, "book.xlsx")
    assert settings.vehicle == car and settings.result_format == "mat" and settings.jobs == 2
    assert settings.defaults_used == ("FMU", "Result folder", "Channel map", "Measurement sampling", "Report file")
    with pytest.raises(SettingsError) as info:
        read_settings([rows[0], ["FMU", "build/missing.fmu"]], tmp_path, "book.xlsx")
    err = info.value
    assert (err.sheet, err.row, err.column, err.cell) == ("Settings", 2, "Value", "B2")
    assert "Settings!B2" in str(err) and "missing.fmu" in str(err)
    for bad in (["Jobs", 0], ["Jobs", "many"], ["Result format", "xlsx"]):
        with pytest.raises(SettingsError, match="Settings!B2"):
            read_settings([rows[0], bad], tmp_path, "book.xlsx")


def test_a_bad_setting_abandons_the_write(tmp_path):
    book = MemoryBook(_copy(tmp_path))
    book.values["Settings"][1][1] = "../nowhere/car.json"  # Vehicle file
    with pytest.raises(SettingsError, match="Settings!B2"):
        run_book(book, tests=["0"], jobs=1)
    assert book.abandoned and not book.committed and not book.updates


def test_the_example_workbook_documents_the_run_columns():
    wb = load_workbook(default_workbook(), read_only=True)
    documented = {r[2]: r for r in wb["Columns"].iter_rows(min_row=2, values_only=True)}
    header = next(wb[TESTS_SHEET].iter_rows(max_row=1, values_only=True))
    for key, column in RUN_COLUMNS.items():
        assert documented[key][0] == column.header and documented[key][7] == column.description
        assert documented[key][1] == get_column_letter(header.index(column.header) + 1)
    wb.close()


def test_a_row_names_a_vehicle_variant_relative_to_the_book(tmp_path):
    """Two cars in one book: 4.1 on a variant with stiffer front springs, 0 on the FMU's example; then
    4.1 on the example in a book without the Vehicle cell, to compare."""
    import json

    data = json.loads((Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json").read_text())
    data["name"] = "stiff variant"
    data["front"]["spring"]["rate_N_per_mm"] *= 1.5
    (tmp_path / "cars").mkdir()
    (tmp_path / "cars" / "stiff.json").write_text(json.dumps(data))
    book, _ = _with_cells(tmp_path, {("vehicle", "4.1"): "cars/stiff.json"})
    report = run_book(book, tests=["4.1", "0"], jobs=1)
    assert [t.status for t in report.tests] == ["ok", "ok"]
    stiff, example = (files.load(t.result_file) for t in report.tests)
    assert stiff.vehicle_name == "stiff variant" and example.vehicle_name != "stiff variant"
    plain = MemoryBook(_copy(tmp_path / "cars", "plain.xlsx"))
    run_book(plain, tests=["4.1"], jobs=1)

    def wheel_rates(b: MemoryBook) -> list:
        return [r for r in b.values["Summary"] if len(r) > 7 and r[0] == "wheel rate"]  # front part, rear part

    (front, rear), (front0, rear0) = wheel_rates(book), wheel_rates(plain)
    assert front[7] == "stiff variant" and front0[7] == example.vehicle_name
    assert front[2] > 1.2 * front0[2] and rear[2] == pytest.approx(rear0[2], rel=0.01)  # FL stiffer, RL not


def test_worker_processes_write_what_one_process_writes(tmp_path):
    serial = MemoryBook(_copy(tmp_path, "serial.xlsx"))
    pooled = MemoryBook(_copy(tmp_path, "pooled.xlsx"))
    run_book(serial, tests=["6.1", "0"], jobs=1)
    report = run_book(pooled, tests=["6.1", "0"], jobs=2)
    assert [t.status for t in report.tests] == ["ok", "ok"]
    # the short set-up test 0 finishes first, yet its sheet follows 6.1's, as asked
    assert [n for n in pooled.specs if n.startswith("T")] == ["T6.1", "T0"]
    for name in ("T0", "T6.1"):
        np.testing.assert_array_equal(_numbers(pooled.specs[name]).data, _numbers(serial.specs[name]).data)
    assert "T6.1 charts" not in pooled.specs  # pitch has no standard plots in the list


def test_a_book_without_the_run_columns_gets_them_after_its_last_column(tmp_path):
    from kcengine.spec import COLUMNS

    book = MemoryBook(_copy(tmp_path))
    width = len(COLUMNS) - 3  # the user's own book ends three columns earlier (the last three brakes gone)
    book.values[TESTS_SHEET] = [row[:width] for row in book.values[TESTS_SHEET]]
    report = run_book(book, tests=["0"], jobs=1)
    header = book.values[TESTS_SHEET][0]
    outputs = [c.header for c in RUN_COLUMNS.values() if c.kind == "output"]
    assert header[width:] == outputs  # added in order, right after the last header
    row = book.values[TESTS_SHEET][report.tests[0].row - 1]
    assert row[width] == "ok" and isinstance(row[width + 1], dt.datetime)
    layout = book.updates[0]
    assert {c.col for c in layout.cells if c.row == 1} == set(range(width + 1, width + 1 + len(outputs)))
    assert all(c.style == "header" for c in layout.cells if c.row == 1)


def test_a_users_own_summary_sheet_is_never_replaced(tmp_path):
    book = MemoryBook(_copy(tmp_path))
    book.values["Summary"] = [["My notes on the car"], ["keep me"]]
    with pytest.raises(KcrigError, match="sheet 'Summary' was not written by kcrig"):
        run_book(book, tests=["0"], jobs=1)
    assert book.abandoned and not book.updates and book.values["Summary"] == [["My notes on the car"], ["keep me"]]


def test_every_written_sheet_prints_landscape_one_page_wide(written):
    book, _ = written
    assert len(book.specs) == 2 * len(TESTS) + 3
    for spec in book.specs.values():
        assert spec.page is not None and spec.page.landscape and spec.page.fit_width == 1, spec.name
        if spec.name.startswith("T") and not spec.name.endswith("charts"):
            assert spec.page.title_rows == (2, 5) and spec.page.title_cols == (1, 1)
