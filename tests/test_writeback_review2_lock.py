"""Review 2, items 4 and 7: the book lock. Two real processes racing for a lock left by a dead run
never both take it (item 4); the lock folder is the user's own, private, and one that cannot be used
is a clear error naming it (item 7)."""

from __future__ import annotations

import multiprocessing
import os
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kcengine.errors import KcrigError
from kcengine.writeback.lock import BookLock, lock_folder, lock_path

_SLOWED = ("_process_alive", "_try_lock")
"""The step where each scheme decides the lock is free (the pid check of the check-then-delete one,
the operating system's lock of this one), slowed in the racing processes to widen any gap."""


def _slowed(seconds: float):
    import kcengine.writeback.lock as lock

    for name in _SLOWED:
        if hasattr(lock, name):
            real = getattr(lock, name)

            def slow(*args, _real=real):
                time.sleep(seconds)
                return _real(*args)

            setattr(lock, name, slow)
    return lock


def _racer(fullname: str, rounds: int, start, answered, released, results) -> None:
    """A process taking the lock at each round's start, holding it until both have answered."""
    lock = _slowed(0.05)
    for _ in range(rounds):
        start.wait()
        try:
            with lock.BookLock(fullname, "book"):
                results.put(("won", os.getpid()))
                answered.wait()
        except lock.BookBusyError:
            results.put(("busy", os.getpid()))
            answered.wait()
        released.wait()


def _dead_pid() -> int:
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                           text=True, check=True)
    return int(ended.stdout)


def test_two_processes_racing_for_a_dead_runs_lock_never_both_take_it(tmp_path):
    fullname, rounds = str(tmp_path / "race.xlsx"), 25
    path = lock_path(fullname)
    context = multiprocessing.get_context("spawn")
    start, answered, released = (context.Barrier(3, timeout=60) for _ in range(3))
    results = context.Queue()
    racers = [context.Process(target=_racer, args=(fullname, rounds, start, answered, released, results))
              for _ in range(2)]
    for racer in racers:
        racer.start()
    outcomes = []
    try:
        for _ in range(rounds):
            path.parent.mkdir(mode=0o700, exist_ok=True)
            path.write_text(f"{_dead_pid()}\n")  # left by a run that died
            start.wait()
            outcomes.append(sorted(what for what, _ in (results.get(timeout=60), results.get(timeout=60))))
            answered.wait()
            released.wait()
    finally:
        for racer in racers:
            racer.join(60)
            if racer.is_alive():
                racer.kill()
    assert outcomes == [["busy", "won"]] * rounds
    assert [racer.exitcode for racer in racers] == [0, 0]
    assert not path.exists()


def _churner(fullname: str, marker: str, seconds: float, go, results) -> None:
    """A process taking and letting go of the lock over and over; the marker file, made exclusively
    while it holds the lock, finds any moment the two hold it at once."""
    lock = _slowed(0.002)
    go.wait()
    held = overlaps = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            with lock.BookLock(fullname, "book"):
                try:
                    fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
                except FileExistsError:
                    overlaps += 1
                    continue
                os.close(fd)
                held += 1
                time.sleep(0.001)
                os.unlink(marker)
        except lock.BookBusyError:
            pass
    results.put((held, overlaps))


def test_two_processes_taking_and_releasing_one_lock_never_hold_it_at_once(tmp_path):
    """A run ends by removing its lock file: the other may have opened that file just before, and must
    not take it for held while a third run holds the new one."""
    context = multiprocessing.get_context("spawn")
    go, results = context.Barrier(2, timeout=60), context.Queue()
    args = (str(tmp_path / "churn.xlsx"), str(tmp_path / "inside"), 2.0, go, results)
    churners = [context.Process(target=_churner, args=args) for _ in range(2)]
    for churner in churners:
        churner.start()
    try:
        counts = [results.get(timeout=120) for _ in churners]
    finally:
        for churner in churners:
            churner.join(60)
            if churner.is_alive():
                churner.kill()
    assert [overlaps for _, overlaps in counts] == [0, 0]
    assert sum(held for held, _ in counts) > 20


# -- item 7: the lock folder ------------------------------------------------------------------------


@pytest.fixture
def temp_folder(tmp_path, monkeypatch):
    """The temporary folder the lock folder goes in, this test's own."""
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    return tmp_path


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_the_lock_folder_is_the_users_own_and_private(temp_folder):
    shared = temp_folder / "kcrig-locks"  # the folder every user shared, made by another user
    shared.mkdir(mode=0o755)
    folder = temp_folder / f"kcrig-locks-{os.getuid()}"
    assert lock_folder() == folder and lock_path("Book.xlsx").parent == folder
    with BookLock("Book.xlsx", "Book.xlsx"):
        info = folder.lstat()
        assert stat.S_ISDIR(info.st_mode) and stat.S_IMODE(info.st_mode) == 0o700 and info.st_uid == os.getuid()
        assert stat.S_IMODE(lock_path("Book.xlsx").stat().st_mode) & 0o077 == 0
        assert lock_path("Book.xlsx").read_text().split() == [str(os.getpid())]
    assert list(shared.iterdir()) == [] and list(folder.iterdir()) == []
    folder.chmod(0o755)  # made by an earlier kcrig or by hand: made private
    with BookLock("Book.xlsx", "Book.xlsx"):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o700


def test_a_file_where_the_lock_folder_should_be_is_an_error_naming_it(temp_folder):
    from kcengine.spec import default_workbook
    from kcengine.writeback.flow import run_workbook

    lock_folder().write_text("not a folder")
    with pytest.raises(KcrigError) as error, BookLock("Book.xlsx", "Book.xlsx"):
        pass
    assert str(lock_folder()) in str(error.value) and "not a folder" in str(error.value)
    book = Path(shutil.copy(default_workbook(), temp_folder / "book.xlsx"))
    before = book.read_bytes()
    with pytest.raises(KcrigError, match="lock folder") as error:
        run_workbook(book, tests=["0"], jobs=1)
    assert str(lock_folder()) in str(error.value)
    assert book.read_bytes() == before and not (temp_folder / "book results").exists()


@pytest.mark.skipif(os.name != "posix", reason="POSIX links")
def test_a_link_where_the_lock_folder_should_be_is_refused(temp_folder):
    elsewhere = temp_folder / "elsewhere"
    elsewhere.mkdir(mode=0o777)
    lock_folder().symlink_to(elsewhere)
    with pytest.raises(KcrigError, match="is a link") as error, BookLock("Book.xlsx", "Book.xlsx"):
        pass
    assert str(lock_folder()) in str(error.value)
    assert list(elsewhere.iterdir()) == []
