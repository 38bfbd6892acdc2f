"""The xlwings adapter against the real xlwings API: its remote-engine book, actions played back.

Each test builds a book as xlwings' VBA client sends it, renders plan updates through
:class:`kcengine.excel.adapter.XlwingsBook`, and plays the actions xlwings answers with on a grid of
cells (tests/excel_remote.py), then checks what Excel would show against values computed here.
"""

from __future__ import annotations

import base64
import copy
import io

import numpy as np
import pytest
from excel_remote import ActionPlayer, book_json, remote_xlwings

from kcengine.excel.adapter import STYLE_FORMATS, XlwingsBook, _rows_of_address
from kcengine.writeback.plan import (
    BookUpdate,
    Cells,
    CellUpdate,
    Chart,
    Link,
    Numbers,
    PageSetup,
    Picture,
    Series,
    SheetSpec,
)

TESTS_ROWS = [
    ["K&C test specification"],
    [None],
    ["Test no.", "Name", "Status"],
    ["1.1", "Bounce", None],
    ["4.1", "Lateral compliance", "ok"],
    ["5.2", "Braking", None],
]


@pytest.fixture
def xw(monkeypatch):
    return remote_xlwings(monkeypatch)


def _book(xw, sheets, **kw):
    payload = book_json(sheets, version=xw.__version__, **kw)
    # the remote engine keeps (and changes) the dict it is given: the player gets the sent original
    return payload, xw.Book(json=copy.deepcopy(payload))


def _png() -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.5), dpi=50)
    ax.plot([0, 1], [0, 1])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _channel_sheet(name: str, data: np.ndarray) -> SheetSpec:
    head = Cells(
        1,
        1,
        [["Test 4.1 lateral compliance"], ["No.", "Time", "Toe FL"], ["", "s", "deg"], ["", 0.0, 0.125]],
        styles=("title", "header", "unit", ""),
    )
    return SheetSpec(
        name=name,
        blocks=(head, Numbers(6, 2, data, number_format="0.000")),
        freeze=(6, 2),
        column_widths={1: 6.0, 2: 11.5},
        page=PageSetup(title_rows=(1, 5), title_cols=(1, 1), header_text="Test 4.1"),
        charts=(
            Chart(
                "Toe", "Fy [N]", "Toe [deg]",
                (Series("FL", name, 2, 3, 6, 5 + len(data)), Series("FR", name, 2, 4, 6, 5 + len(data))),
                row=2, col=6,
            ),
        ),
        pictures=(Picture(_png(), row=20, col=6, width_px=320, height_px=240, description="loop"),),
        links=(Link(2, 1, "Metrics!A12", "definitions"),),
        tab_color="1F77B4",
    )


def test_a_channel_sheet_is_one_range_per_block_and_reads_back_bit_for_bit(xw):
    payload, book = _book(xw, {"Tests": TESTS_ROWS, "Log": [["Time", "Message"]]})
    rng = np.random.default_rng(7)
    data = rng.normal(size=(300, 3)) * 10.0 ** rng.integers(-12, 12, size=(300, 3))
    data[5, 1] = np.nan
    data[17, 0] = 1 / 3
    spec = _channel_sheet("T4.1", data)

    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(sheets=(spec,)))
    assert adapter.commit() is None
    actions = book.json()["actions"]
    played = ActionPlayer(payload).play(actions)

    assert played.names() == ["Tests", "Log", "T4.1"]  # added after the book's sheets
    sheet = played.sheet("T4.1")
    # one setValues per block, not one per cell
    assert [a["func"] for a in actions].count("setValues") == 2
    expected = {}
    for i, row in enumerate(spec.blocks[0].values):
        for j, v in enumerate(row):
            if v not in ("", None):
                expected[(1 + i, 1 + j)] = v
    expected[(2, 1)] = "No."  # the link keeps the cell's text
    for i in range(data.shape[0]):
        for j in range(data.shape[1]):
            if not np.isnan(data[i, j]):
                expected[(6 + i, 2 + j)] = data[i, j]
    assert sheet.grid() == expected
    got = np.array([[sheet.cells.get((6 + i, 2 + j)) for j in range(3)] for i in range(300)], dtype=float)
    assert np.array_equal(got, data, equal_nan=True)  # bit for bit: NaN an empty cell
    assert sheet.cells[(11, 3)] is None

    # formats: the header row bold with a bottom border, the unit row italic, the title larger
    assert all(sheet.fonts[(2, c)].get("bold") for c in (1, 2, 3))
    assert all(sheet.borders[(2, c)]["edge_bottom.line_style"] == "continuous" for c in (1, 2, 3))
    assert all(sheet.fonts[(3, c)].get("italic") for c in (1, 2, 3))
    assert sheet.fonts[(1, 1)] == {"bold": True, "size": STYLE_FORMATS["title"].size}
    assert (4, 1) not in sheet.fonts
    assert sheet.number_formats[(6, 2)] == "0.000" and sheet.number_formats[(305, 4)] == "0.000"
    assert sheet.freeze == "$B$6"
    assert sheet.column_widths == {1: 6.0, 2: 11.5}
    assert sheet.hyperlinks[(2, 1)] == ("#Metrics!A12", "No.")

    # the chart: its first series against its own x values (the remote engine has one source range)
    (chart,) = sheet.charts
    assert chart["type"] == "XYScatterLinesNoMarkers"
    assert chart["source"] == ("T4.1", 6, 3, 305, 3)
    assert chart["x"] == ("T4.1", 6, 2, 305, 2)
    assert chart["title"] == "Toe"
    assert chart["axes"] == {"category": {"title": "Fy [N]"}, "value": {"title": "Toe [deg]"}}
    assert chart["anchor"] == "$F$2"
    assert chart["width"] == pytest.approx(16.0 / 2.54 * 72) and chart["height"] == pytest.approx(9.0 / 2.54 * 72)
    (picture,) = sheet.pictures
    assert base64.b64decode(picture["image"]) == spec.pictures[0].png
    assert picture["anchor"] == (20, 6)
    assert (picture["width"], picture["height"]) == (240.0, 180.0)


def test_a_rerun_rewrites_the_sheet_in_its_place(xw):
    payload = book_json(
        {"Tests": TESTS_ROWS, "T4.1": [["old", 1.0], [None, 2.0]], "Log": [["x"]]}, version=xw.__version__
    )
    # a client that reports charts (Office.js does; xlwings' VBA client does not)
    payload["sheets"][1]["charts"] = [{"name": "Chart", "chart_type": "XYScatter", "left": 0, "top": 0,
                                       "width": 100, "height": 100}]
    book = xw.Book(json=copy.deepcopy(payload))
    adapter = XlwingsBook(book)
    new = SheetSpec("T4.1", blocks=(Cells(1, 1, [["new"]]),), freeze=(2, 1))
    adapter.apply(BookUpdate(sheets=(new,)))
    adapter.commit()
    actions = book.json()["actions"]
    player = ActionPlayer(payload)
    player.sheet("T4.1").charts.append({"name": "Chart"})
    played = player.play(actions)
    assert played.names() == ["Tests", "T4.1", "Log"]
    assert played.sheet("T4.1").grid() == {(1, 1): "new"}
    assert played.sheet("T4.1").charts == []
    assert all(s.visible for s in played.sheets)
    # rewritten in place: the sheet is never deleted nor added again (other sheets' formulas keep it)
    assert not [a for a in actions if a["func"] in ("addSheet", "setSheetName") and "T4.1" in a["args"]]
    assert not [a for a in actions if a["func"] == "sheetDelete" and a["sheet_position"] == 1]


def test_a_sheet_written_twice_in_one_run_keeps_one_copy_for_abandon(xw):
    payload, book = _book(xw, {"Tests": TESTS_ROWS, "Summary": [["old"]]})
    adapter = XlwingsBook(book)
    for text in ("first", "second"):
        adapter.apply(BookUpdate(sheets=(SheetSpec("Summary", blocks=(Cells(1, 1, [[text]]),)),)))
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert [s.name for s in played.sheets if s.visible] == ["Tests", "Summary"]
    assert len(played.sheets) == 3  # one hidden copy
    adapter.abandon()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.names() == ["Tests", "Summary"]
    assert played.sheet("Summary").grid() == {(1, 1): "old"}


def test_the_first_sheet_is_replaced_in_its_place_too(xw):
    payload, book = _book(xw, {"Summary": [["old"]], "Tests": TESTS_ROWS})
    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(sheets=(SheetSpec("Summary", blocks=(Cells(1, 1, [["new"]]),)),)))
    adapter.commit()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.names() == ["Summary", "Tests"]
    assert played.sheet("Summary").grid() == {(1, 1): "new"}


def test_abandon_puts_the_book_back(xw):
    sheets = {"Tests": TESTS_ROWS, "T4.1": [["old", 1.0]], "Log": [["x"]]}
    payload, book = _book(xw, sheets)
    before = ActionPlayer(payload)
    adapter = XlwingsBook(book)
    adapter.apply(
        BookUpdate(
            sheets=(SheetSpec("T4.1", blocks=(Cells(1, 1, [["new"]]),)), SheetSpec("T5.2")),
            cells=(CellUpdate("Tests", 5, 3, "running", "running"), CellUpdate("Tests", 4, 3, "failed", "failed")),
        )
    )
    adapter.abandon()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.names() == before.names()
    for s in before.sheets:
        assert played.sheet(s.name).grid() == s.grid()
        assert played.sheet(s.name).visible


def test_status_cells_are_written_and_filled(xw):
    payload, book = _book(xw, {"Tests": TESTS_ROWS})
    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(cells=(CellUpdate("Tests", 4, 3, "ok", "ok"), CellUpdate("Tests", 6, 3, "failed", "failed"))))
    adapter.apply(BookUpdate(column_widths={"Tests": {3: 9.0}}, freeze={"Tests": (4, 2)}))
    adapter.commit()
    played = ActionPlayer(payload).play(book.json()["actions"])
    tests = played.sheet("Tests")
    assert tests.cells[(4, 3)] == "ok" and tests.cells[(6, 3)] == "failed"
    assert tests.fills == {(4, 3): STYLE_FORMATS["ok"].fill, (6, 3): STYLE_FORMATS["failed"].fill}
    assert tests.column_widths == {3: 9.0}
    assert tests.freeze == "$B$4"


def test_reads_come_from_the_book(xw):
    _, book = _book(xw, {"Log": [["x"]], "Tests": TESTS_ROWS}, active="Tests", selection="A4:C5,B6")
    adapter = XlwingsBook(book)
    assert adapter.name == "KC_TestSpec.xlsx"
    assert adapter.folder is None
    assert adapter.sheet_names() == ["Log", "Tests"]
    values = adapter.read_values("Tests")
    assert values[3] == ["1.1", "Bounce", None]
    assert values[0] == ["K&C test specification", None, None]
    assert len(values) == len(TESTS_ROWS)
    assert adapter.selected_rows("Tests") == [4, 5, 6]  # every area of the selection
    assert adapter.selected_rows("Log") == []  # not the active sheet
    adapter.status("Running 4.1")  # the remote engine has no status bar: skipped, no action
    assert book.json()["actions"] == []


@pytest.mark.parametrize(
    ("address", "spans"),
    [("A3:C4,A7", [(3, 4), (7, 7)]), ("$5:$9", [(5, 9)]), ("B:B", []), ("Tests!$C$8:$A$6", [(6, 8)])],
)
def test_selection_addresses(address, spans):
    assert _rows_of_address(address) == spans


def test_whole_rows_beyond_the_used_range_are_dropped(xw):
    _, book = _book(xw, {"Tests": TESTS_ROWS}, active="Tests", selection="5:1048576")
    assert XlwingsBook(book).selected_rows("Tests") == [5, 6]


def test_a_missing_sheet_is_named(xw):
    _, book = _book(xw, {"Tests": TESTS_ROWS})
    from kcengine.errors import KcrigError

    with pytest.raises(KcrigError, match="no sheet 'Settings'.*Tests"):
        XlwingsBook(book).read_values("Settings")
