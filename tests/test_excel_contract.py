"""The contract of the two workbook adapters: the same updates give the same cells.

Each case applies the same :class:`~kcengine.writeback.plan.BookUpdate` s to one book twice:

* headless, through :class:`kcengine.writeback.xlsx.XlsxBook` into a copy of an ``.xlsx`` file, read
  back with openpyxl;
* in "Excel", through :class:`kcengine.excel.adapter.XlwingsBook` on xlwings' remote-engine book of
  the same file (its values as xlwings' VBA client sends them), the actions played on a grid
  (tests/excel_remote.py).

Then the sheets (names and order), every non-empty cell, frozen panes, column widths and links
must agree. The last case runs the real flow on the real FMU through both adapters.
"""

from __future__ import annotations

import copy
import datetime as dt
import re
from pathlib import Path

import numpy as np
import openpyxl
import pytest
from conftest import FMU_PATH, require_built
from excel_remote import ActionPlayer, _a1, _a1_span, book_json, remote_xlwings

from kcengine.excel.adapter import XlwingsBook
from kcengine.writeback.plan import (
    BookUpdate,
    Cells,
    CellUpdate,
    Chart,
    Link,
    Numbers,
    PageSetup,
    Series,
    SheetSpec,
)
from kcengine.writeback.xlsx import XlsxBook

ROOT = Path(__file__).resolve().parents[1]
WHEN = dt.datetime(2026, 12, 17, 3, 4, 5)
_STAMPED = re.compile(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2}|r-headless|r-excel")
"""Text that differs between two runs: a time stamp, the result folder."""


@pytest.fixture
def xw(monkeypatch):
    return remote_xlwings(monkeypatch)


def _base_book(path: Path) -> Path:
    wb = openpyxl.Workbook()
    tests = wb.active
    tests.title = "Tests"
    for row in (["Test no", "Test Name", "Status", "Message"], ["1.1", "Lateral", None, None],
                ["4.1", "Bounce", "ok", None], ["5.1", "Roll", None, "old message"]):
        tests.append(row)
    old = wb.create_sheet("T4.1")
    old.append(["old title"])
    old.append([1.0, 2.0, 3.0])
    mine = wb.create_sheet("My notes")
    mine.append(["kept", 42, WHEN])
    wb.save(path)
    return path


def _values_of(path: Path) -> dict[str, list[list[object]]]:
    wb = openpyxl.load_workbook(path, data_only=True, read_only=True)
    try:
        return {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}
    finally:
        wb.close()


def _headless(path: Path, out: Path, updates: list[BookUpdate]) -> dict[str, dict]:
    book = XlsxBook(path, into=out)
    for update in updates:
        book.apply(update)
    book.commit()
    wb = openpyxl.load_workbook(out)  # formats and links too (not read-only)
    try:
        seen = {}
        for ws in wb.worksheets:
            # an empty text is an empty cell in Excel (setting "" clears a cell); the file may hold it
            cells = {(c.row, c.column): c.value for row in ws.iter_rows() for c in row if c.value not in (None, "")}
            links = {(c.row, c.column): c.hyperlink.location for row in ws.iter_rows() for c in row if c.hyperlink}
            widths = {
                openpyxl.utils.column_index_from_string(k): d.width
                for k, d in ws.column_dimensions.items() if d.customWidth
            }
            charts = [
                {"title": _title(c), "anchor": (c.anchor._from.row + 1, c.anchor._from.col + 1),
                 "series": [(_ref(x.xVal.numRef.f), _ref(x.yVal.numRef.f)) for x in c.series]}
                for c in ws._charts
            ]
            seen[ws.title] = {"cells": cells, "freeze": ws.freeze_panes, "links": links, "widths": widths,
                              "charts": charts}
        return {"names": wb.sheetnames, "sheets": seen}
    finally:
        wb.close()


def _excel(xw, path: Path, updates: list[BookUpdate]) -> dict[str, dict]:
    payload = book_json(_values_of(path), name=path.name, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    adapter = XlwingsBook(book)
    for update in updates:
        adapter.apply(update)
    adapter.commit()
    played = ActionPlayer(payload).play(book.json()["actions"])
    seen = {}
    for s in played.sheets:
        seen[s.name] = {
            "cells": s.grid(),
            "freeze": s.freeze.replace("$", "") if s.freeze else None,
            "links": {k: address.removeprefix("#") for k, (address, _) in s.hyperlinks.items()},
            "widths": s.column_widths,
            "charts": [
                {"title": c.get("title"), "anchor": _a1(c["anchor"]), "series": [(c["x"], c["source"])]}
                for c in s.charts
            ],
        }
    return {"names": played.names(), "sheets": seen}


def _assert_same(headless: dict, excel: dict, *, ignore_cells=lambda sheet, cell: False) -> None:
    assert excel["names"] == headless["names"]
    for name in headless["names"]:
        h, e = headless["sheets"][name], excel["sheets"][name]
        hc = {k: v for k, v in h["cells"].items() if not ignore_cells(name, k)}
        ec = {k: v for k, v in e["cells"].items() if not ignore_cells(name, k)}
        assert ec.keys() == hc.keys(), f"sheet {name}: cells {sorted(ec.keys() ^ hc.keys())[:10]} differ"
        for key, value in hc.items():
            got = ec[key]
            assert type(got) is type(value) or (isinstance(got, (int, float)) and isinstance(value, (int, float))), (
                f"{name}!{key}: {got!r} vs {value!r}"
            )
            assert got == value, f"{name}!{key}: Excel {got!r}, headless {value!r}"
        if h["freeze"] is not None or e["freeze"] is not None:
            assert e["freeze"] == h["freeze"], name
        assert e["links"] == h["links"], name
        # charts: the same, where each stands and its first series (the remote engine makes a chart from
        # one source range and cannot add the others: kcengine.excel.features)
        assert len(e["charts"]) == len(h["charts"]), name
        for ec, hc_ in zip(e["charts"], h["charts"], strict=True):
            assert (ec["title"], ec["anchor"]) == (hc_["title"], hc_["anchor"]), name
            assert ec["series"][0] == hc_["series"][0], name
        for col, width in e["widths"].items():
            assert h["widths"].get(col) == pytest.approx(width, abs=0.72), (name, col)  # xlsx adds padding


def _ref(formula: str) -> tuple[str, int, int, int, int]:
    sheet, area = formula.rsplit("!", 1)
    (r0, c0), (r1, c1) = _a1_span(area)
    return sheet.strip("'").replace("''", "'"), r0, c0, r1, c1


def _title(chart) -> str | None:
    if chart.title is None or chart.title.tx is None or chart.title.tx.rich is None:
        return None
    return "".join(run.t for p in chart.title.tx.rich.p for run in (p.r or ()))


def _channel_like(name: str, data: np.ndarray) -> SheetSpec:
    head = Cells(
        1, 1,
        [[f"Test {name}", None, "ran", WHEN], ["No.", "Time", "Toe FL", "Fy FL"], ["", "s", "deg", "N"],
         ["offset", 0.0, -0.125, 12], [True, False, "x"]],
        styles=("title", "header", "unit", ["", "note", "note", "note"], ""),
    )
    return SheetSpec(
        name=name,
        blocks=(head, Numbers(6, 1, data, number_format="0.000###")),
        freeze=(6, 2),
        column_widths={1: 8.0, 3: 14.0},
        page=PageSetup(title_rows=(1, 5)),
        links=(Link(1, 3, "'My notes'!A1", "notes"),),
        charts=(
            Chart("Toe", "Time [s]", "Toe [deg]", (Series("FL", name, 2, 3, 6, 5 + len(data)),
                                                  Series("Fy", name, 2, 4, 6, 5 + len(data))), row=2, col=8),
        ) if data.shape[1] >= 4 else (),
    )


def _data(rows: int, cols: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(rows, cols)) * 10.0 ** rng.integers(-9, 9, size=(rows, cols))
    data[rng.integers(0, rows, 5), rng.integers(0, cols, 5)] = np.nan
    data[0, 0] = 0.1 + 0.2  # 0.30000000000000004: only a shortest round trip keeps it
    return data


CASES = {
    "a new sheet after the book's sheets": [BookUpdate(sheets=(_channel_like("T1.1", _data(200, 4, 1)),))],
    "a re-run replaces the sheet in its place": [BookUpdate(sheets=(_channel_like("T4.1", _data(50, 3, 2)),))],
    "status cells on an existing sheet": [
        BookUpdate(cells=(CellUpdate("Tests", 2, 3, "running", "running"),)),
        BookUpdate(
            cells=(CellUpdate("Tests", 2, 3, "failed", "failed"), CellUpdate("Tests", 2, 4, "a bad cell"),
                   CellUpdate("Tests", 4, 4, None), CellUpdate("Tests", 3, 5, WHEN)),
            column_widths={"Tests": {4: 40.0}},
            freeze={"Tests": (2, 2)},
        ),
    ],
    "sheets and cells of one run, in two updates": [
        BookUpdate(sheets=(_channel_like("T1.1", _data(30, 2, 3)),), cells=(CellUpdate("Tests", 2, 3, "ok", "ok"),)),
        BookUpdate(sheets=(_channel_like("T4.1", _data(30, 2, 4)), SheetSpec("Summary", blocks=(Cells(1, 1, [["x"]]),))),
                   cells=(CellUpdate("Tests", 3, 3, "ok", "ok"),)),
    ],
}


@pytest.mark.parametrize("case", list(CASES))
def test_both_adapters_give_the_same_cells(xw, tmp_path, case):
    base = _base_book(tmp_path / "book.xlsx")
    updates = CASES[case]
    headless = _headless(base, tmp_path / "out.xlsx", updates)
    excel = _excel(xw, base, updates)
    _assert_same(headless, excel)
    charts = sum(len(spec.charts) for u in updates for spec in u.sheets)
    assert sum(len(sheet["charts"]) for sheet in headless["sheets"].values()) == charts


def test_the_flow_on_the_real_fmu_writes_the_same_cells_through_both(xw, monkeypatch, tmp_path):
    """One test row of the example workbook run by the flow into each adapter: the same sheets and cells
    (but for the time stamps and the result file's name, which differ between two runs)."""
    from kcengine.writeback.flow import run_book

    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    source = _values_of(ROOT / "workbooks" / "KC_TestSpec.xlsx")
    wb = openpyxl.load_workbook(ROOT / "workbooks" / "KC_TestSpec.xlsx")
    settings = wb["Settings"]
    results = {"headless": tmp_path / "r-headless", "excel": tmp_path / "r-excel"}
    row_of = {r[0]: i + 1 for i, r in enumerate(source["Settings"])}

    def book_for(kind: str) -> Path:
        settings.cell(row_of["Result folder"], 2, str(results[kind]))
        settings.cell(row_of["FMU"], 2, str(FMU_PATH))
        settings.cell(row_of["Jobs"], 2, 1)
        path = tmp_path / kind / "KC_TestSpec.xlsx"
        path.parent.mkdir()
        wb.save(path)
        return path

    headless_path = book_for("headless")
    out = tmp_path / "headless" / "out.xlsx"
    run_book(XlsxBook(headless_path, into=out), tests=["8.1"])
    headless = _headless_read(out)

    excel_path = book_for("excel")
    payload = book_json(_values_of(excel_path), name=excel_path.name, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    run_book(XlwingsBook(book), tests=["8.1"])
    played = ActionPlayer(payload).play(book.json()["actions"])
    excel = {"names": played.names(), "sheets": {s.name: {"cells": s.grid()} for s in played.sheets}}

    def stamped(sheet: str, cell: tuple[int, int]) -> bool:
        value = headless["sheets"].get(sheet, {}).get("cells", {}).get(cell)
        other = excel["sheets"].get(sheet, {}).get("cells", {}).get(cell)
        return sheet == "Log" or any(
            isinstance(v, dt.datetime) or (isinstance(v, str) and _STAMPED.search(v)) for v in (value, other)
        )

    assert excel["names"] == headless["names"]
    assert "T8.1" in excel["names"]
    for name in headless["names"]:
        h = {k: v for k, v in headless["sheets"][name]["cells"].items() if not stamped(name, k)}
        e = {k: v for k, v in excel["sheets"][name]["cells"].items() if not stamped(name, k)}
        diff = sorted(k for k in e.keys() | h.keys() if e.get(k) != h.get(k))
        assert not diff, f"{name}: {[(k, e.get(k), h.get(k)) for k in diff[:8]]} ({len(diff)} cells differ)"
    data_cells = [v for (r, c), v in excel["sheets"]["T8.1"]["cells"].items() if r >= 6 and isinstance(v, float)]
    assert len(data_cells) > 1000


def _headless_read(path: Path) -> dict:
    return {"names": _names(path), "sheets": {n: {"cells": _grid(rows)} for n, rows in _values_of(path).items()}}


def _names(path: Path) -> list[str]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return wb.sheetnames
    finally:
        wb.close()


def _grid(rows: list[list[object]]) -> dict[tuple[int, int], object]:
    return {(i + 1, j + 1): v for i, r in enumerate(rows) for j, v in enumerate(r) if v not in (None, "")}
