"""The ribbon's entry points as Excel calls them: ``on_button(id)`` with the calling book.

The calling book is xlwings' remote-engine book built from the example workbook (as xlwings' VBA
client sends it), made the caller with xlwings' own ``Book.set_mock_caller`` mechanism; the run goes
through the real flow and the real FMU; what Excel would show is read from the actions played back.
"""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import openpyxl
import pytest
from conftest import FMU_PATH, require_built
from excel_remote import ActionPlayer, book_json, remote_xlwings

from kcengine.excel import entry
from kcengine.excel.adapter import STYLE_FORMATS
from kcengine.spec.layout import TESTS_SHEET
from kcengine.writeback.lock import BookLock, lock_path
from kcengine.writeback.log import LOG_SHEET
from kcengine.writeback.settings import SETTINGS, SETTINGS_SHEET

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "workbooks" / "KC_TestSpec.xlsx"
BOOK_NAME = "KC_TestSpec.xlsx"


@pytest.fixture
def xw(monkeypatch):
    return remote_xlwings(monkeypatch)


def _example_sheets() -> dict[str, list[list[object]]]:
    wb = openpyxl.load_workbook(EXAMPLE, data_only=True)
    try:
        return {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}
    finally:
        wb.close()


def _row_of(sheets, number: str) -> int:
    return next(i + 1 for i, r in enumerate(sheets[TESTS_SHEET]) if r[0] == number)


def _column_of(sheets, header: str) -> int:
    return sheets[TESTS_SHEET][0].index(header) + 1


def _caller(xw, monkeypatch, sheets, *, selection=None, active=TESTS_SHEET, name=BOOK_NAME):
    """A remote book of ``sheets`` made the calling book (as Excel's RunPython would give it)."""
    payload = book_json(sheets, name=name, active=active, selection=selection, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    monkeypatch.setattr(xw.Book, "_mock_caller", book, raising=False)
    return payload, book


def _settings(sheets, **values) -> None:
    """Fill the Settings sheet's Value cells by setting name."""
    rows = sheets[SETTINGS_SHEET]
    for setting_name, value in values.items():
        row = next(r for r in rows if r and r[0] == setting_name)
        row[1] = value


@pytest.fixture(autouse=True)
def _no_stale_lock():
    path = lock_path(BOOK_NAME)
    path.unlink(missing_ok=True)
    yield
    path.unlink(missing_ok=True)


def test_every_ribbon_id_has_an_entry_point():
    assert set(entry.BUTTONS) == {"kcRunSelected", "kcRunAll", "kcOpenResult", "kcCompare", "kcReport", "kcDoe",
                                 "kcTune", "kcSettings"}
    assert all(callable(f) for f in entry.BUTTONS.values())


def test_run_selected_rows_runs_the_real_fmu_into_the_book(xw, monkeypatch, tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    sheets = _example_sheets()
    results = tmp_path / "results"
    _settings(sheets, **{"Result folder": str(results), "Jobs": 1, "FMU": str(FMU_PATH)})
    row, row2 = _row_of(sheets, "8.1"), _row_of(sheets, "8.3")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"B{row}:D{row},A{row2}")  # two areas

    entry.on_button("kcRunSelected")

    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []  # all went well: no message box
    assert "T8.1" in played.names() and "T8.3" in played.names()
    assert not any(n.startswith("~kcrig") for n in played.names())
    assert played.names()[played.active] == TESTS_SHEET  # back where the user clicked
    channel = played.sheet("T8.1")
    samples = [r for (r, c), v in channel.cells.items() if c == 2 and r >= 6 and isinstance(v, float)]
    assert len(samples) > 100
    tests = played.sheet(TESTS_SHEET)
    assert tests.cells[(row, _column_of(sheets, "Status"))] == "ok"
    assert tests.cells[(row2, _column_of(sheets, "Status"))] == "ok"
    assert tests.fills[(row, _column_of(sheets, "Status"))] == STYLE_FORMATS["ok"].fill
    written = tests.cells[(row, _column_of(sheets, "Result file"))]
    assert Path(written).is_file() and Path(written).parent == results
    other = _row_of(sheets, "8.2")
    assert tests.cells.get((other, _column_of(sheets, "Status"))) is None  # not selected, not run
    log = played.sheet(LOG_SHEET)
    messages = [v for (r, c), v in sorted(log.cells.items()) if c == 3 and r > 1]
    assert any("8.1" in m and "ok" in m for m in messages)
    # the lock is released
    assert not lock_path(BOOK_NAME).exists()


def test_a_failing_run_shows_a_message_and_logs_a_line(xw, monkeypatch, tmp_path):
    sheets = _example_sheets()
    missing = tmp_path / "no such.fmu"
    _settings(sheets, **{"Result folder": str(tmp_path), "FMU": str(missing)})
    row = _row_of(sheets, "1.1")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")

    entry.on_button("kcRunSelected")  # must not raise

    played = ActionPlayer(payload).play(book.json()["actions"])
    ((prompt, title, mode),) = played.alerts
    assert title == entry.TITLE and mode == "critical"
    assert "Settings" in prompt and "FMU" in prompt and str(missing) in prompt
    log = played.sheet(LOG_SHEET)
    lines = [(log.cells.get((r, 2)), log.cells.get((r, 3))) for r in range(2, 1 + max(r for r, _ in log.cells))]
    assert any(level == "error" and str(missing) in text for level, text in lines)
    assert played.sheet(TESTS_SHEET).grid() == ActionPlayer(payload).sheet(TESTS_SHEET).grid()  # untouched
    assert not lock_path(BOOK_NAME).exists()


def test_a_failed_test_row_is_marked_and_told(xw, monkeypatch, tmp_path):
    sheets = _example_sheets()
    _settings(sheets, **{"Result folder": str(tmp_path), "Jobs": 1})
    row = _row_of(sheets, "5.1")
    sheets[TESTS_SHEET][row - 1][_column_of(sheets, "Vehicle") - 1] = str(tmp_path / "no such car.json")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    entry.on_button("kcRunSelected")
    played = ActionPlayer(payload).play(book.json()["actions"])
    ((prompt, _, mode),) = played.alerts
    assert mode == "critical" and prompt.startswith("1 of 1 tests failed") and "Test 5.1:" in prompt
    assert "no such car.json" in prompt
    tests = played.sheet(TESTS_SHEET)
    assert tests.cells[(row, _column_of(sheets, "Status"))] == "failed"
    assert "no such car.json" in tests.cells[(row, _column_of(sheets, "Message"))]
    assert tests.fills[(row, _column_of(sheets, "Status"))] == STYLE_FORMATS["failed"].fill


def test_a_second_click_during_a_run_is_refused(xw, monkeypatch, tmp_path):
    """Two clicks at once: the second comes while the first run is going (held at its first status
    text until the second click is answered) and is refused; the first run finishes normally."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    sheets = _example_sheets()
    _settings(sheets, **{"Result folder": str(tmp_path), "Jobs": 1, "FMU": str(FMU_PATH)})
    row = _row_of(sheets, "8.1")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    running, answered = threading.Event(), threading.Event()
    status = entry.XlwingsBook.status

    def held_status(self, text):
        if threading.current_thread() is not threading.main_thread() and not running.is_set():
            running.set()
            assert answered.wait(60)
        status(self, text)

    monkeypatch.setattr(entry.XlwingsBook, "status", held_status)
    first = threading.Thread(target=entry.on_button, args=("kcRunSelected",))
    first.start()
    try:
        assert running.wait(60)
        assert lock_path(BOOK_NAME).exists()
        entry.on_button("kcRunSelected")  # the second click
        entry.on_button("kcRunAll")
    finally:
        answered.set()
        first.join(120)
    played = ActionPlayer(payload).play(book.json()["actions"])
    refused = [p for p, _, m in played.alerts if "already going" in p and m == "info"]
    assert len(refused) == 2 and len(played.alerts) == 2
    assert "T8.1" in played.names()  # the first run went on
    assert played.sheet(TESTS_SHEET).cells[(row, _column_of(sheets, "Status"))] == "ok"
    assert not lock_path(BOOK_NAME).exists()


def test_a_click_while_another_process_runs_the_book_is_refused(xw, monkeypatch):
    sheets = _example_sheets()
    payload, book = _caller(xw, monkeypatch, sheets, selection="A3")
    with BookLock(BOOK_NAME, BOOK_NAME):  # a run of this book is going
        entry.on_button("kcRunSelected")
    played = ActionPlayer(payload).play(book.json()["actions"])
    ((prompt, title, mode),) = played.alerts
    assert "already going" in prompt and title == entry.TITLE and mode == "info"
    assert played.names() == list(sheets)  # nothing written, no Log line
    assert played.sheet(TESTS_SHEET).grid() == ActionPlayer(payload).sheet(TESTS_SHEET).grid()


def test_a_lock_left_by_a_dead_process_is_taken_over_and_a_live_one_refuses(tmp_path):
    holder = textwrap.dedent(
        """
        import sys, time
        from kcengine.writeback.lock import BookLock
        with BookLock(sys.argv[1], "book"):
            print("held", flush=True)
            time.sleep(60)
        """
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", holder, "Other.xlsx"], stdout=subprocess.PIPE, env=env, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        from kcengine.writeback.lock import BookBusyError

        with pytest.raises(BookBusyError) as busy, BookLock("Other.xlsx", "Other.xlsx"):
            pass
        assert busy.value.pid == proc.pid
    finally:
        proc.send_signal(signal.SIGKILL)  # a crashed run: no finally, the lock file stays
        proc.wait()
    assert lock_path("Other.xlsx").exists()
    with BookLock("Other.xlsx", "Other.xlsx"):
        assert lock_path("Other.xlsx").read_text().split()[0] == str(os.getpid())
    assert not lock_path("Other.xlsx").exists()
    # a day-old lock naming a live process (its id reused since) is left behind too
    lock_path("Other.xlsx").write_text(f"{os.getppid()}\n")
    day_ago = time.time() - 25 * 3600
    os.utime(lock_path("Other.xlsx"), (day_ago, day_ago))
    with BookLock("Other.xlsx", "Other.xlsx"):
        pass


def test_an_unknown_button_and_compare_without_rows_answer_with_a_message(xw, monkeypatch):
    sheets = _example_sheets()
    payload, book = _caller(xw, monkeypatch, sheets)
    entry.on_button("kcNoSuchButton")
    entry.on_button("kcCompare")  # nothing selected
    row = _row_of(sheets, "4.1")
    payload2, book2 = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    entry.on_button("kcCompare")  # a row without a measurement
    (unknown, _, mode), (nothing, _, _) = ActionPlayer(payload).play(book.json()["actions"]).alerts
    (bare, _, _), = ActionPlayer(payload2).play(book2.json()["actions"]).alerts
    assert "kcNoSuchButton" in unknown and mode == "critical"
    assert "Select the test rows to compare" in nothing
    assert f"rows {row}." in bare and "Measurement cell is blank" in bare


def test_compare_and_report_run_the_selected_row_with_its_measurement(xw, monkeypatch, tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    from kcengine import CreateKCTest, VirtualKCTestRig
    from kcengine.results import files

    with VirtualKCTestRig(FMU_PATH) as rig:  # the car itself, measured: every metric within its band
        measured = files.save(rig.run(CreateKCTest("7.1")), tmp_path / "steer_measured.csv")
    sheets = _example_sheets()
    _settings(sheets, **{"Result folder": str(tmp_path / "results"), "Jobs": 1, "FMU": str(FMU_PATH),
                         "Report file": str(tmp_path / "report.pdf")})
    row = _row_of(sheets, "7.1")
    sheets[TESTS_SHEET][row - 1][_column_of(sheets, "Measurement") - 1] = str(measured)
    opened = []
    monkeypatch.setattr(entry, "_open_file", opened.append)
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    entry.on_button("kcCompare")
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []
    assert "T7.1 compare" in played.names() and "Compare" in played.names()
    flags = [v for (r, c), v in played.sheet("Compare").cells.items() if c == 10 and r > 3]
    assert flags and "OUT" not in flags
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    entry.on_button("kcReport")
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == [] and opened == [tmp_path / "report.pdf"]
    assert (tmp_path / "report.pdf").read_bytes().startswith(b"%PDF")


def test_settings_makes_the_sheet_when_missing_and_goes_there(xw, monkeypatch):
    sheets = _example_sheets()
    del sheets[SETTINGS_SHEET]
    payload, book = _caller(xw, monkeypatch, sheets)
    entry.on_button("kcSettings")
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []
    settings = played.sheet(SETTINGS_SHEET)
    assert [settings.cells.get((r, 1)) for r in range(2, 2 + len(SETTINGS))] == [s.name for s in SETTINGS]
    assert all(settings.cells.get((r, 2)) is None for r in range(2, 2 + len(SETTINGS)))
    assert played.names()[played.active] == SETTINGS_SHEET
    assert played.selected == (SETTINGS_SHEET, "2,2")


def test_open_result_goes_to_the_selected_rows_channel_sheet(xw, monkeypatch):
    sheets = _example_sheets()
    sheets["T4.1"] = [["Test 4.1"]]
    row = _row_of(sheets, "4.1")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"C{row}")
    entry.on_button("kcOpenResult")
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []
    assert played.names()[played.active] == "T4.1"


def test_open_result_without_a_result_says_so(xw, monkeypatch):
    sheets = _example_sheets()
    row = _row_of(sheets, "5.1")
    payload, book = _caller(xw, monkeypatch, sheets, selection=f"A{row}")
    entry.on_button("kcOpenResult")
    ((prompt, _, _),) = ActionPlayer(payload).play(book.json()["actions"]).alerts
    assert "5.1" in prompt and "run it first" in prompt


def test_the_package_never_imports_xlwings_pro_nor_sets_a_key():
    for path in (ROOT / "kcengine" / "excel").glob("*.py"):
        text = path.read_text()
        assert "xlwings.pro" not in text and "from xlwings import pro" not in text, path
        assert "LICENSE_KEY" not in text, path


# -- the design studies' buttons (issue 13) -----------------------------------------------------

CAR = ROOT / "vehicles" / "compact_car.json"
SPRING, TIE_ROD_Z = "front.spring.rate_N_per_mm", "front.hardpoints.tierod_outer.z"


def _statuses(monkeypatch) -> list[str]:
    """What the status bar is told (the remote engine has none to read back)."""
    said: list[str] = []
    status = entry.XlwingsBook.status

    def told(self, text):
        said.append(text)
        status(self, text)

    monkeypatch.setattr(entry.XlwingsBook, "status", told)
    return said


def test_the_doe_button_runs_the_doe_sheet_into_the_calling_book(xw, monkeypatch, tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    from kcengine.design import DesignParameter, full_factorial, run_design
    from kcengine.spec.workbook import read_tests
    from kcengine.writeback.doe_sheet import DOE_RESULTS_SHEET

    sheets = _example_sheets()
    _settings(sheets, **{"Jobs": 1, "FMU": str(FMU_PATH)})
    sheets["DOE"] = [["Design", "full factorial"], ["Levels", 2], ["Tests", "4.1"], ["Vehicle file", str(CAR)], [],
                     ["Key", "Lower", "Upper", "Scale"], [SPRING, 22, 34, None]]
    said = _statuses(monkeypatch)
    payload, book = _caller(xw, monkeypatch, sheets)

    entry.on_button("kcDoe")

    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []
    assert played.names()[played.active] == DOE_RESULTS_SHEET
    assert "kcrig DOE: 1 of 2 runs" in said and "kcrig DOE: 2 of 2 runs" in said
    expected = run_design(full_factorial([DesignParameter(SPRING, 22, 34)], 2), [read_tests(EXAMPLE)["4.1"]], CAR,
                          fmu_path=FMU_PATH).table()
    results = played.sheet(DOE_RESULTS_SHEET)
    header = [results.cells.get((4, c)) for c in range(1, 1 + max(c for r, c in results.cells if r == 4))]
    assert header[:2] == ["Variant", f"{SPRING} [N/mm]"] and header[-1] == "Failed"
    column = header.index("4.1 wheel rate FL [N/mm]") + 1
    got = [results.cells[(5 + k, column)] for k in range(2)]
    assert got == list(expected["4.1 wheel rate FL [N/mm]"])  # bit for bit
    assert [results.cells[(5 + k, 2)] for k in range(2)] == [22.0, 34.0]
    assert played.sheet("DOE").grid() == ActionPlayer(payload).sheet("DOE").grid()  # the user's sheet kept
    assert not lock_path(BOOK_NAME).exists()


def _measured_bounce(tmp_path: Path, hidden: float) -> Path:
    """The bounce (4.1) of the car with the tie rod's outer point at ``hidden`` mm: a synthetic measurement."""
    from kcengine import CreateKCTest, VirtualKCTestRig
    from kcengine.design import vehicle_with
    from kcengine.vehicle import load_vehicle

    truth = vehicle_with(load_vehicle(CAR), {TIE_ROD_Z: hidden}, tmp_path)
    with VirtualKCTestRig(FMU_PATH, vehicle=truth) as rig:
        return rig.run(CreateKCTest("4.1")).save(tmp_path / "bounce_measured.csv")


def test_the_tune_button_fits_the_tune_sheet_and_writes_the_tuned_car(xw, monkeypatch, tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    from kcengine.vehicle import load_vehicle
    from kcengine.writeback.tune_sheet import TUNE_RESULTS_SHEET

    measured = _measured_bounce(tmp_path, 303.0)
    out = tmp_path / "tuned.json"
    sheets = _example_sheets()
    _settings(sheets, **{"Vehicle file": str(CAR), "FMU": str(FMU_PATH)})
    sheets["Tune"] = [["Output vehicle file", str(out)], [], ["Key", "Lower", "Upper"], [TIE_ROD_Z, 290, 310], [],
                      ["Test", "Measurement", "Channels"], ["4.1", str(measured), "FL toe"]]
    said = _statuses(monkeypatch)
    payload, book = _caller(xw, monkeypatch, sheets)

    entry.on_button("kcTune")

    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.alerts == []
    assert played.names()[played.active] == TUNE_RESULTS_SHEET
    assert any(s.startswith("kcrig tune: ") and "runs of the car, cost" in s for s in said)
    results = played.sheet(TUNE_RESULTS_SHEET)
    assert (results.cells[(5, 1)], results.cells[(5, 2)], results.cells[(5, 3)]) == (TIE_ROD_Z, "mm", 300.0)
    assert abs(results.cells[(5, 4)] - 303.0) < 0.01 * 303.0
    assert abs(load_vehicle(out).raw["front"]["hardpoints"]["tierod_outer"][2] - 303.0) < 0.01 * 303.0
    assert not lock_path(BOOK_NAME).exists()


@pytest.mark.parametrize(("button", "sheet", "words"), [
    ("kcTune", [["Output vehicle file", None], ["Key", "Lower", "Upper"], [TIE_ROD_Z, 290, 310]],
     ("Tune", "B1", "Output vehicle file")),
    ("kcTune", [["Output vehicle file", "/tmp/x.json"], ["Key", "Lower", "Upper", "Scale"], [TIE_ROD_Z, 290, 310, "cube"]],
     ("Tune", "D3", "linear or log")),
    ("kcDoe", [["Design", "Monte Carlo"], ["Tests", "4.1"]], ("DOE", "B1", "Latin hypercube")),
    ("kcDoe", [["Design", "full factorial"], ["Levels", 2], ["Tests", "9.9"], ["Vehicle file", str(CAR)],
               ["Key", "Lower", "Upper"], [SPRING, 22, 34]], ("DOE", "9.9", "test numbers of the Tests sheet")),
])
def test_a_bad_study_sheet_is_told_in_a_message_naming_the_cell(xw, monkeypatch, button, sheet, words):
    sheets = _example_sheets()
    name = "Tune" if button == "kcTune" else "DOE"
    sheets[name] = sheet
    payload, book = _caller(xw, monkeypatch, sheets)

    entry.on_button(button)  # must not raise

    played = ActionPlayer(payload).play(book.json()["actions"])
    ((prompt, title, mode),) = played.alerts
    assert title == entry.TITLE and mode == "critical" and all(w in prompt for w in words), prompt
    assert not any(n.endswith("results") for n in played.names())
    for kept in (name, TESTS_SHEET):
        assert played.sheet(kept).grid() == ActionPlayer(payload).sheet(kept).grid()
    assert LOG_SHEET in played.names() and not lock_path(BOOK_NAME).exists()
