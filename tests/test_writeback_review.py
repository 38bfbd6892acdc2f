"""The write-back's second review (issue 10: never lose a user's workbook), one test per finding, each
failing without its fix: a book locked twice and a locked copy keep every run; the result files follow
the book through a failure and an interrupt; a user's sheet named like a test's is kept; a re-run
without charts removes the old charts sheet; a second run of a book is refused while the first goes.

Copies of the example workbook, the real FMU through the flow, the books read back with openpyxl and
their packages with zipfile and lxml (not with the adapter's reader)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from lxml import etree
from openpyxl import load_workbook

from kcengine.errors import WorkbookFileError
from kcengine.results import files
from kcengine.spec import TESTS_SHEET
from kcengine.writeback import flow
from kcengine.writeback.flow import WritebackBusyError, locked_copy_name, run_workbook
from kcengine.writeback.lock import BookLock, lock_path
from kcengine.writeback.xlsx import XlsxBook
from tests.conftest import FMU_PATH, default_sigint, require_built
from tests.test_writeback_workbook import _copy, _edit

CT = "{http://schemas.openxmlformats.org/package/2006/content-types}"
M = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"


@pytest.fixture(autouse=True)
def _built():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _open_in_excel(path: Path) -> None:
    """What Excel leaves beside a book it has open: its owner file."""
    (path.parent / f"~${path.name}").write_bytes(b"\x0bsomeone   ")


def _rows(path: Path) -> dict[str, dict[str, object]]:
    """Test number -> {header: value} of the Tests sheet, read with openpyxl."""
    ws = load_workbook(path, read_only=True)[TESTS_SHEET]
    rows = [list(r) for r in ws.iter_rows(values_only=True)]
    return {str(r[0]): dict(zip(rows[0], r)) for r in rows[1:] if r and r[0] is not None}


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".~"))


# -- 1, 2: locked books and locked copies ---------------------------------------------------------


def test_a_book_locked_twice_keeps_the_earlier_run_in_its_copy(tmp_path):
    path = _copy(tmp_path)
    _open_in_excel(path)
    before = _digest(path)
    first = run_workbook(path, tests=["4.1"], jobs=1)
    second = run_workbook(path, tests=["7.1"], jobs=1)
    copy = locked_copy_name(path)
    assert first.path == second.path == copy and _digest(path) == before
    assert "added to its copy" in second.note and "earlier runs" in second.note
    assert {"T4.1", "T4.1 charts", "T7.1"} <= set(load_workbook(copy, read_only=True).sheetnames)
    rows = _rows(copy)
    assert rows["4.1"]["Status"] == rows["7.1"]["Status"] == "ok"
    for number in ("4.1", "7.1"):  # the copy's Result file cells name files of its runs
        named = copy.parent / str(rows[number]["Result file"])
        assert named.is_file() and files.load(named).time.size > 0
    assert {"4.1", "7.1"} <= {r.test for r in second.summary}


def test_a_copy_made_from_an_earlier_version_of_the_book_is_kept_and_a_numbered_copy_takes_the_run(tmp_path):
    path = _copy(tmp_path)
    _open_in_excel(path)
    run_workbook(path, tests=["4.1"], jobs=1)
    copy = locked_copy_name(path)
    kept = _digest(copy)
    _edit(path, {("name", "7.1"): "renamed in the book"})  # saved from Excel, the book still open
    report = run_workbook(path, tests=["7.1"], jobs=1)
    assert report.path == locked_copy_name(path, 2) == path.with_name("book (kcrig results 2).xlsx")
    assert _digest(copy) == kept and "earlier version" in report.note
    rows = _rows(report.path)
    assert "renamed in the book" in rows["7.1"].values() and rows["7.1"]["Status"] == "ok"


def test_a_copy_open_in_excel_too_never_loses_the_run(tmp_path):
    path = _copy(tmp_path)
    _open_in_excel(path)
    run_workbook(path, tests=["4.1"], jobs=1)
    copy = locked_copy_name(path)
    _open_in_excel(copy)
    kept = _digest(copy)
    report = run_workbook(path, tests=["7.1"], jobs=1)
    assert report.path == locked_copy_name(path, 2) and _digest(copy) == kept
    assert copy.name in report.note and "T7.1" in load_workbook(report.path, read_only=True).sheetnames
    assert [(t.test_no, t.status) for t in report.tests] == [("7.1", "ok")]


def test_a_locked_copy_in_another_folder_with_relative_paths_takes_the_next_run_too(tmp_path):
    source_folder, other = tmp_path / "a", tmp_path / "b"
    path = _copy(source_folder)
    car = source_folder / "car.json"
    car.write_bytes((Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json").read_bytes())
    wb = load_workbook(path)
    ws = wb["Settings"]
    row = next(r for r in range(2, ws.max_row + 1) if ws.cell(row=r, column=1).value == "Vehicle file")
    ws.cell(row=row, column=2).value = "car.json"  # relative to the book's folder: rewritten in the copy
    wb.save(path)
    into = other / "run.xlsx"
    other.mkdir()
    into.write_bytes(b"not read: kcrig writes it anew")
    _open_in_excel(into)
    first = run_workbook(path, into=into, tests=["4.1"], jobs=1)
    second = run_workbook(path, into=into, tests=["7.1"], jobs=1)
    copy = locked_copy_name(into)
    assert first.path == second.path == copy and "added to its copy" in second.note
    assert {"T4.1", "T7.1"} <= set(load_workbook(copy, read_only=True).sheetnames)
    written = load_workbook(copy, read_only=True)["Settings"].cell(row=row, column=2).value
    assert (other / written).resolve() == car.resolve()


def test_a_book_opened_in_excel_during_its_run_gets_a_new_copy_and_keeps_its_files(tmp_path, monkeypatch):
    from kcengine.run import rig

    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1"], jobs=1)
    results = tmp_path / "book results"
    named = {p.name: p.read_bytes() for p in results.iterdir()}
    book = _digest(path)
    real = rig.run_test

    def run_test(r, test):  # the engineer opens the book in Excel while its tests run
        _open_in_excel(path)
        return real(r, test)

    monkeypatch.setattr(rig, "run_test", run_test)
    report = run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    copy = locked_copy_name(path)
    assert report.path == copy and "open in Excel" in report.note
    assert _digest(path) == book and {p.name: p.read_bytes() for p in results.iterdir()} == named
    rows = _rows(copy)
    for number in ("4.1", "7.1"):
        assert rows[number]["Status"] == "ok"
        assert rows[number]["Result file"] == str(Path("book (kcrig results) results") / f"test_{number}.csv")
        assert files.load(copy.parent / str(rows[number]["Result file"])).time.size > 0
    assert [t.result_file for t in report.tests] == [
        tmp_path / "book (kcrig results) results" / f"test_{n}.csv" for n in ("4.1", "7.1")]


# -- 3: the result files follow the book ----------------------------------------------------------


def _interrupt_at_the_summary(monkeypatch):
    def summary(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(flow, "summary_sheet", summary)  # after every test ran and its file was put in place


def _interrupt_during_the_second_test(monkeypatch):
    from kcengine.run import rig

    real, calls = rig.run_test, []

    def run_test(r, test):
        calls.append(test.test_no)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(r, test)

    monkeypatch.setattr(rig, "run_test", run_test)


def _book_cannot_be_written(monkeypatch):
    def commit(self, **kwargs):
        raise WorkbookFileError(str(self.path), "", "a book that can be written", "an injected failure")

    monkeypatch.setattr(XlsxBook, "commit", commit)


@pytest.mark.parametrize("abandon", [_interrupt_at_the_summary, _interrupt_during_the_second_test,
                                     _book_cannot_be_written])
def test_an_abandoned_run_leaves_the_result_files_as_the_book_names_them(tmp_path, monkeypatch, abandon):
    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    results = tmp_path / "book results"
    old = {p.name: p.read_bytes() for p in results.iterdir()}
    assert set(old) == {"test_4.1.csv", "test_7.1.csv"}
    (results / "test_4.1.csv").write_bytes(b"# the earlier run's file, as the book names it\n")
    old["test_4.1.csv"] = (results / "test_4.1.csv").read_bytes()
    book = _digest(path)

    abandon(monkeypatch)
    with pytest.raises((KeyboardInterrupt, WorkbookFileError)):
        run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    assert _digest(path) == book
    assert {p.name: p.read_bytes() for p in results.iterdir()} == old  # no new file, none left over

    monkeypatch.undo()
    report = run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    assert [t.status for t in report.tests] == ["ok", "ok"] and _leftovers(results) == []
    assert (results / "test_4.1.csv").read_bytes() != old["test_4.1.csv"]
    assert _rows(path)["4.1"]["Result file"] == str(Path("book results") / "test_4.1.csv")
    assert files.load(results / "test_4.1.csv").time.size > 0


# -- 4: kcrig knows its own sheets ----------------------------------------------------------------


def test_a_users_sheet_named_like_a_test_sheet_is_kept_and_fails_its_row(tmp_path):
    path = _copy(tmp_path)
    wb = load_workbook(path)
    wb.create_sheet("T4.1")["A1"] = "my own measurements"
    wb.save(path)
    report = run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("4.1", "failed"), ("7.1", "ok")]
    assert "'T4.1'" in report.tests[0].message and "not written by kcrig" in report.tests[0].message
    wb = load_workbook(path)
    assert wb["T4.1"]["A1"].value == "my own measurements" and wb["T4.1"].max_row == 1
    assert "T4.1 charts" not in wb.sheetnames and "T7.1" in wb.sheetnames
    assert "not written by kcrig" in _rows(path)["4.1"]["Message"]


def _strip_marks(path: Path) -> None:
    """The book as kcrig wrote it before it marked its sheets: the marks taken out of workbook.xml."""
    with zipfile.ZipFile(path) as z:
        parts = {i.filename: z.read(i) for i in z.infolist()}
    root = etree.fromstring(parts["xl/workbook.xml"])
    for d in root.iter(M + "definedName"):
        if d.get("name") == "kcrig_sheet":
            d.getparent().remove(d)
    parts["xl/workbook.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8", standalone=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in parts.items():
            z.writestr(name, data)


def test_kcrigs_sheets_carry_a_hidden_mark_and_a_book_written_before_marks_runs_again(tmp_path):
    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1"], jobs=1)
    wb = load_workbook(path)
    for sheet, mark in (("T4.1", '"kcrig channel sheet"'), ("T4.1 charts", '"kcrig charts sheet"')):
        name = wb[sheet].defined_names["kcrig_sheet"]
        assert name.value == mark and name.hidden
    _strip_marks(path)
    assert "kcrig_sheet" not in load_workbook(path)["T4.1"].defined_names
    unmarked = XlsxBook(path)  # the header of an unmarked sheet is read without its samples
    assert unmarked.read_values("T4.1", rows=5) == unmarked.read_values("T4.1")[:5]
    report = run_workbook(path, tests=["4.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("4.1", "ok")]
    wb = load_workbook(path)
    assert [s for s in wb.sheetnames if s.startswith("T4.1")] == ["T4.1", "T4.1 charts"]
    assert wb["T4.1"].defined_names["kcrig_sheet"].value == '"kcrig channel sheet"'


# -- 5: a stale charts sheet is removed -----------------------------------------------------------


def _package_is_whole(path: Path) -> None:
    """Every relationship names a part there is, every content-type override a part there is, every
    sheet-scoped name a sheet there is."""
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        for rels in (n for n in names if n.endswith(".rels")):
            folder = rels.rsplit("_rels/", 1)[0]
            for r in etree.fromstring(z.read(rels)):
                if r.get("TargetMode") != "External":
                    target = r.get("Target")
                    part = target[1:] if target.startswith("/") else os.path.normpath(folder + target)
                    assert part in names, (rels, target)
        for o in etree.fromstring(z.read("[Content_Types].xml")).iter(CT + "Override"):
            assert o.get("PartName")[1:] in names, o.get("PartName")
        book = etree.fromstring(z.read("xl/workbook.xml"))
        sheets = book.findall(f"{M}sheets/{M}sheet")
        for d in book.iter(M + "definedName"):
            if d.get("localSheetId") is not None:
                assert int(d.get("localSheetId")) < len(sheets)


def test_a_rerun_without_charts_removes_the_old_charts_sheet(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    run_workbook(path, tests=["4.1", "7.1"], jobs=1)
    wb = load_workbook(path)
    assert "T4.1 charts" in wb.sheetnames
    order = [s for s in wb.sheetnames if s != "T4.1 charts"]
    with zipfile.ZipFile(path) as z:
        charts_before = {n for n in z.namelist() if n.startswith("xl/charts/chart")}

    monkeypatch.setattr(flow, "chart_sheet", lambda *args, **kwargs: None)  # its type no longer plots
    report = run_workbook(path, tests=["4.1"], jobs=1)
    assert report.tests[0].sheets == ("T4.1",)
    wb = load_workbook(path)
    assert wb.sheetnames == order and "T7.1 charts" in wb.sheetnames
    # the names scoped to the sheets after the one removed moved with them (localSheetId shifted)
    assert wb[TESTS_SHEET].print_title_rows == "$1:$1" and wb["T7.1"].print_title_rows == "$2:$5"
    assert wb["T7.1"].defined_names["kcrig_sheet"].value == '"kcrig channel sheet"'
    _package_is_whole(path)
    with zipfile.ZipFile(path) as z:
        charts_after = {n for n in z.namelist() if n.startswith("xl/charts/chart")}
    assert charts_after < charts_before  # T4.1's charts went with their sheet, T7.1's stayed
    assert any("removed" in line and "T4.1 charts" in line for line in report.log)


# -- 6: one run per book at a time ----------------------------------------------------------------


def test_a_second_run_of_a_book_is_refused_while_the_first_goes(tmp_path):
    path = _copy(tmp_path)
    before = _digest(path)
    with BookLock(str(path.resolve()), path.name), pytest.raises(WritebackBusyError, match=f"process {os.getpid()}"):
        run_workbook(path, tests=["4.1"], jobs=1)
    assert _digest(path) == before and not (tmp_path / "book results").exists()


def test_a_lock_left_by_a_process_that_ended_is_taken_over(tmp_path):
    path = _copy(tmp_path)
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                           text=True, check=True)
    lock = lock_path(str(path.resolve()))
    lock.parent.mkdir(parents=True, exist_ok=True)
    lock.write_text(ended.stdout)
    report = run_workbook(path, tests=["4.1"], jobs=1)
    assert [t.status for t in report.tests] == ["ok"] and not lock.exists()


def test_a_ctrl_c_python_loses_during_a_write_back_still_leaves_the_book_as_it_was(tmp_path):
    """The Ctrl-C's handler runs inside a weakref callback, whose exception Python only prints (as a
    C extension clearing it during ``import pandas`` was seen to lose one, the book then written): the
    run notes the signal, stops before the next test or the commit, and the book is byte-identical."""
    path = _copy(tmp_path)
    before = _digest(path)
    script = (
        "import os, signal, sys, weakref, kcengine.run.rig as r\n"
        "class Held: pass\n"
        "def swallowed(_):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"  # its handler runs here: the exception is 'ignored'
        "run_test = r.run_test\n"
        "def signalled_run(*args, **kwargs):\n"  # the flow imports run_test when it runs its tests
        "    held = Held(); ref = weakref.ref(held, swallowed); del held\n"
        "    return run_test(*args, **kwargs)\n"
        "r.run_test = signalled_run\n"
        "from kcengine.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    run = subprocess.run([sys.executable, "-c", script, "run", str(path), "--write-back", "--tests", "4.1", "--jobs", "1"],
                         env=env, capture_output=True, text=True, timeout=300, preexec_fn=default_sigint)
    assert run.returncode == 130, run.stderr
    assert run.stderr.splitlines()[-1].startswith("kcrig run: interrupted"), run.stderr
    results = tmp_path / "book results"
    assert _digest(path) == before and (not results.exists() or list(results.iterdir()) == [])


def test_two_headless_runs_of_one_book_the_second_refused_the_first_interrupted_leaves_it_as_it_was(tmp_path):
    import shutil
    import signal
    import time

    from kcengine.spec import default_workbook

    path = Path(shutil.copy(default_workbook(), tmp_path / "book.xlsx"))  # every test at its own rate: a long run
    before = _digest(path)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    first = subprocess.Popen([sys.executable, "-m", "kcengine", "run", str(path), "--write-back", "--jobs", "1"],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=default_sigint)
    try:
        lock = lock_path(str(path.resolve()))
        results = tmp_path / "book results"
        deadline = time.monotonic() + 120
        while not (results.is_dir() and any(results.iterdir())) and first.poll() is None:
            assert time.monotonic() < deadline, "the first run wrote no result file in 2 minutes"
            time.sleep(0.05)
        assert first.poll() is None and lock.read_text().split()[0] == str(first.pid)
        with pytest.raises(WritebackBusyError, match=f"process {first.pid}"):
            run_workbook(path, tests=["0"], jobs=1)
        first.send_signal(signal.SIGINT)  # Ctrl-C
        _, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            _, err = first.communicate()
    assert first.returncode == 130, err
    assert _digest(path) == before and list(results.iterdir()) == [] and not lock.exists()
