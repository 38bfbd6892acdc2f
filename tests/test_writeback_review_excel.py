"""The write-back review's fixes in Excel: a user's sheet named like a test's is kept there too, a
test sheet kcrig wrote before it marked its sheets is still its own, and the sheets it writes carry
its mark. The calling book is xlwings' remote-engine book of the example workbook (as xlwings' VBA
client sends it); the run goes through the real flow and the real FMU; what Excel would show is read
from the actions played back (tests/excel_remote.py)."""

from __future__ import annotations

import pytest
from conftest import FMU_PATH, require_built
from excel_remote import ActionPlayer, remote_xlwings
from test_excel_entry import BOOK_NAME, _caller, _column_of, _example_sheets, _row_of, _settings

from kcengine.excel import entry
from kcengine.spec.layout import TESTS_SHEET
from kcengine.writeback.lock import lock_path


@pytest.fixture
def xw(monkeypatch):
    return remote_xlwings(monkeypatch)


@pytest.fixture(autouse=True)
def _built_and_unlocked():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    lock_path(BOOK_NAME).unlink(missing_ok=True)
    yield
    assert not lock_path(BOOK_NAME).exists()  # the run released its lock


def test_excel_keeps_a_users_sheet_named_like_a_test_sheet_and_marks_its_own(xw, monkeypatch, tmp_path):
    sheets = _example_sheets()
    sheets["T8.1"] = [["my own notes on 8.1"]]
    # a channel sheet kcrig wrote before it marked its sheets (the VBA client sends no names)
    sheets["T8.3"] = [["Test 8.3: an earlier run"], ["Channel no", 1], ["time", "x"], ["s", "mm"], ["Set-up offset"]]
    _settings(sheets, **{"Result folder": str(tmp_path / "results"), "Jobs": 1, "FMU": str(FMU_PATH)})
    row, row2 = _row_of(sheets, "8.1"), _row_of(sheets, "8.3")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row},A{row2}")

    entry.on_button("kcRunSelected")

    played = ActionPlayer(payload).play(book.json()["actions"])
    ((prompt, _, mode),) = played.alerts
    assert mode == "critical" and "T8.1" in prompt and "not written by kcrig" in prompt
    assert played.sheet("T8.1").grid() == {(1, 1): "my own notes on 8.1"}
    tests = played.sheet(TESTS_SHEET)
    assert tests.cells[(row, _column_of(sheets, "Status"))] == "failed"
    assert tests.cells[(row2, _column_of(sheets, "Status"))] == "ok"
    rerun = played.sheet("T8.3")
    assert rerun.cells[(1, 1)].startswith("Test 8.3") and "earlier run" not in rerun.cells[(1, 1)]
    assert rerun.names == {"kcrig_sheet": '="kcrig channel sheet"'}
    assert "T8.1 charts" not in played.names()
