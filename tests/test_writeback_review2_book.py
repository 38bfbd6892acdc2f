"""The second review of the write-back, the book's side: a book saved during the run, an interrupt just
after the new book is in place, copies passed over, a read-only book's copy. Each test fails without
its fix."""

from __future__ import annotations

import os
import stat
from contextlib import ExitStack
from pathlib import Path

import numpy as np
import pytest
from openpyxl import load_workbook

from kcengine.errors import WorkbookChangedError
from kcengine.results import files
from kcengine.writeback.flow import run_workbook
from kcengine.writeback.target import into_copy, locked_copy_name, take_lock
from kcengine.writeback.xlsx import book as book_module
from kcengine.writeback.xlsx import owner_file
from tests.conftest import FMU_PATH, require_built
from tests.test_writeback_workbook import _copy, _digest, _edit


@pytest.fixture(autouse=True)
def _fmu():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")


def test_a_book_saved_during_the_run_is_not_written(tmp_path: Path) -> None:
    book = _copy(tmp_path)
    first = run_workbook(book, tests=["4.1"], jobs=1)
    result = first.tests[0].result_file
    old = result.read_bytes()

    def saved_meanwhile(line: str) -> None:
        if "running test" in line:  # the user saves the book (rows moved) while the test runs
            info = book.stat()
            os.utime(book, ns=(info.st_atime_ns, info.st_mtime_ns + 10**9))

    before = _digest(book)
    with pytest.raises(WorkbookChangedError, match="was saved by someone else while kcrig ran on it"):
        run_workbook(book, tests=["4.1"], jobs=1, progress=saved_meanwhile)
    assert _digest(book) == before  # the user's save stands, nothing of this run in it
    assert result.read_bytes() == old  # and the result file is the one the book names


def test_an_interrupt_after_the_new_book_is_in_place_keeps_the_new_result_files(tmp_path: Path, monkeypatch) -> None:
    book = _copy(tmp_path)
    run_workbook(book, tests=["4.1"], jobs=1)
    _edit(book, {("amplitude", "4.1"): 20.0})

    def interrupted(folder: Path) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(book_module, "_fsync_folder", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_workbook(book, tests=["4.1"], jobs=1)
    # the book holds the second run; the result file must be that run's too
    ws = load_workbook(book, read_only=True)["T4.1"]
    header = next(ws.iter_rows(min_row=3, max_row=3, values_only=True))
    col = header.index("FL wheel centre z")
    sheet = np.array([r[col] for r in ws.iter_rows(min_row=6, values_only=True) if r[col] is not None], float)
    written = files.load(book.parent / f"{book.stem} results" / "test_4.1.csv").get_channel("FL wheel centre z")
    assert np.array_equal(sheet, written)
    assert sheet.max() < 25.0  # the 20 mm run, not the first one's 50 mm


def test_a_copy_passed_over_is_free_for_another_run(tmp_path: Path) -> None:
    source = _copy(tmp_path, "k.xlsx")
    owner_file(source).write_bytes(b"user")  # open in Excel
    first = locked_copy_name(source)
    _copy(tmp_path, first.name)
    _edit(first, {("amplitude", "4.1"): 33.0})  # made from an earlier version of the book: passed over
    with ExitStack() as locks:
        _, written, note = into_copy(source, source, "open in Excel", locks)
        assert written == locked_copy_name(source, 2) and "made from an earlier version" in note
        with ExitStack() as other:
            take_lock(first, other)  # a run of its own on the first copy is not refused


def test_the_copy_of_a_read_only_book_can_be_written(tmp_path: Path) -> None:
    from kcengine.writeback.xlsx import XlsxBook

    source = _copy(tmp_path, "ro.xlsx")
    os.chmod(source, 0o444)  # (root may write it anyway: the copy is written here as a locked book's is)
    copy = locked_copy_name(source)
    XlsxBook(source, into=copy).commit()
    assert copy.stat().st_mode & stat.S_IWUSR  # else every later run would find the copy read-only
    assert stat.S_IMODE(copy.stat().st_mode) & ~stat.S_IWUSR == 0o444
