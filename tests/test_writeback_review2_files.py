"""Review 2, item 3: a run's result files put in place (ResultFiles.place), moved to a copy's folder
(ResultFiles.move) and put back (ResultFiles.restore) whatever os.replace call an interrupt comes at:
after restore() every file holds what the book names, the previous run's bytes."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

import pytest

import kcengine.writeback.result_files as rf
from kcengine.errors import KcrigError
from kcengine.writeback.result_files import ResultFiles, result_file_paths

TESTS = ("1", "2", "3")
"""Tests 1 and 2 have a file from the previous run, test 3 none."""


def _old(n: str) -> bytes:
    return f"previous run, test {n}\n".encode()


def _new(n: str) -> bytes:
    return f"this run, test {n}\n".encode()


def _written(book: Path) -> ResultFiles:
    """Files of the previous run in ``book`` (tests 1, 2) and this run's under their temporary names."""
    book.mkdir(parents=True, exist_ok=True)
    files = ResultFiles()
    for n in TESTS:
        final, temporary = result_file_paths(book, n, "csv")
        if n != "3":
            final.write_bytes(_old(n))
        temporary.write_bytes(_new(n))
        files.add(final, temporary)
    return files


@contextmanager
def _replace_interrupted(at: int, after: bool):
    """os.replace raising KeyboardInterrupt at its ``at``-th call (1-based), before the file moves or,
    with ``after``, once it has (Ctrl-C just after the call returns); yields the call count."""
    real, calls = os.replace, [0]

    def replace(src, dst):
        calls[0] += 1
        if calls[0] == at and not after:
            raise KeyboardInterrupt
        real(src, dst)
        if calls[0] == at:
            raise KeyboardInterrupt

    rf.os.replace = replace
    try:
        yield calls
    finally:
        rf.os.replace = real


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())} if folder.is_dir() else {}


def _previous(book: Path) -> dict[str, bytes]:
    return {f"test_{n}.csv": _old(n) for n in TESTS if n != "3"}


def _calls(action) -> int:
    with _replace_interrupted(0, False) as calls:
        action()
    return calls[0]


def test_place_then_keep_and_place_then_restore_without_an_interrupt(tmp_path):
    files = _written(tmp_path / "a")
    assert files.place() == []
    files.keep()
    assert _contents(tmp_path / "a") == {f"test_{n}.csv": _new(n) for n in TESTS}
    files = _written(tmp_path / "b")
    files.place()
    files.restore()
    assert _contents(tmp_path / "b") == _previous(tmp_path / "b")


@pytest.mark.parametrize("after", [False, True], ids=["before", "after"])
def test_an_interrupt_at_any_move_of_place_then_restore_gives_back_the_previous_files(tmp_path, after):
    total = _calls(_written(tmp_path / "count").place)
    assert total == 5  # tests 1 and 2: old aside, new in place; test 3: new in place
    for at in range(1, total + 1):
        book = tmp_path / f"book{at}"
        files = _written(book)
        with pytest.raises(KeyboardInterrupt), _replace_interrupted(at, after):
            files.place()
        files.restore()
        assert _contents(book) == _previous(book), f"interrupted at os.replace call {at}"


@pytest.mark.parametrize("after", [False, True], ids=["before", "after"])
def test_an_interrupt_at_any_move_of_move_then_restore_gives_back_the_previous_files(tmp_path, after):
    """The book locked at its end: its files go to the copy's folder, which has test 2's file of a run
    into the copy; interrupted anywhere, restore() leaves both folders as they were."""

    def placed(k: str) -> tuple[ResultFiles, Path, Path]:
        book, copy = tmp_path / k / "book results", tmp_path / k / "copy results"
        files = _written(book)
        copy.mkdir()
        (copy / "test_2.csv").write_bytes(b"the copy's earlier run, test 2\n")
        assert files.place() == []
        return files, book, copy

    files, book, copy = placed("count")
    total = _calls(lambda: files.move(copy))
    assert total == 6  # test 1: to the copy, old back; test 2: the copy's aside, to the copy, old back; test 3
    files.keep()
    assert _contents(book) == _previous(book)
    assert _contents(copy) == {f"test_{n}.csv": _new(n) for n in TESTS}
    for at in range(1, total + 1):
        files, book, copy = placed(f"run{at}")
        with pytest.raises(KeyboardInterrupt), _replace_interrupted(at, after):
            files.move(copy)
        files.restore()
        assert _contents(book) == _previous(book), f"interrupted at os.replace call {at}"
        assert _contents(copy) == {"test_2.csv": b"the copy's earlier run, test 2\n"}, f"call {at}"


def test_a_file_left_aside_by_a_killed_run_is_neither_overwritten_nor_taken_for_this_runs(tmp_path):
    book = tmp_path / "book"
    files = _written(book)
    left = book / ".~kcrig.test_1.csv.old"
    left.write_bytes(b"left by a run that was killed\n")
    with pytest.raises(KeyboardInterrupt), _replace_interrupted(1, False):
        files.place()  # before test 1's file moves: its aside does not exist yet
    files.restore()
    assert _contents(book) == {**_previous(book), left.name: b"left by a run that was killed\n"}


def test_restore_puts_back_every_file_it_can_and_names_the_one_it_cannot(tmp_path, monkeypatch):
    book = tmp_path / "book"
    files = _written(book)
    files.place()
    real = os.replace

    def replace(src, dst):
        if Path(dst).name == "test_2.csv":
            raise PermissionError(13, "Permission denied")
        real(src, dst)

    monkeypatch.setattr(rf.os, "replace", replace)
    with pytest.raises(KcrigError) as error:
        files.restore()
    monkeypatch.undo()
    assert (book / "test_1.csv").read_bytes() == _old("1")  # restored after test 2's failed (reversed order)
    assert not (book / "test_3.csv").exists()
    kept = book / ".~kcrig.test_2.csv.old"
    assert kept.read_bytes() == _old("2")
    assert str(book / "test_2.csv") in str(error.value) and str(kept) in str(error.value)
    assert "Permission denied" in str(error.value)
