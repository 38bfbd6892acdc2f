"""The file a headless write-back writes: kcrig's lock on it, the copy its results go to when it is
locked, and the relative paths rewritten for a copy in another folder.

One run per file: :func:`take_lock` holds, for the run, the lock the Excel add-in takes too
(:class:`kcengine.writeback.lock.BookLock`). A locked book (open in Excel or LibreOffice, read-only)
is never written: its results go to :func:`locked_copy_name` beside it. Its results copy is run as
the book when it exists, is free and has the book's Tests and Settings (:func:`runs_as`), so that it
carries every run; otherwise the next numbered copy. A copy is never rebuilt over: its earlier runs
would be lost.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import KcrigError, WorkbookLockedError
from ..spec.layout import FIRST_ROW, RUN_COLUMNS, TESTS_SHEET
from .plan import BookAdapter, CellUpdate
from .settings import SETTINGS_SHEET, rebased, settings_path_rows
from .tests_table import TestsTable

if TYPE_CHECKING:
    from .xlsx import XlsxBook

__all__ = ["COPIES_MAX", "WritebackBusyError", "into_copy", "locked_copy_name", "new_copy", "path_cells", "runs_as",
           "locked_book", "take_lock"]


class WritebackBusyError(KcrigError):
    """A write-back of this workbook is already going (fields: ``book``, ``pid`` of the process, -1 when
    it has only just started)."""

    _fields = ("book", "pid")

    def __init__(self, book: str, pid: int) -> None:
        self.book, self.pid = book, pid
        who = f"process {pid}" if pid > 0 else "a process that has just started"
        super().__init__(f"workbook '{book}': a kcrig write-back into it is already going ({who}); wait until "
                         "it has finished, then run again")


def take_lock(path: Path, locks: ExitStack) -> None:
    """Hold kcrig's lock of the workbook file ``path`` until ``locks`` closes, else
    :class:`WritebackBusyError`. The lock is the one the Excel add-in takes
    (:class:`kcengine.writeback.lock.BookLock`, keyed by the book's full path): the operating system's
    lock on a file naming the process, released when that process ends. A second run is refused, not queued: it would run on the book as it was before the first
    run's results, and the engineer who started it is there to run it again."""
    from .lock import BookBusyError, BookLock

    try:
        locks.enter_context(BookLock(str(path.resolve()), path.name))
    except BookBusyError as exc:
        raise WritebackBusyError(str(path), exc.pid) from None


def _free(path: Path, locks: ExitStack) -> bool:
    try:
        take_lock(path, locks)
    except WritebackBusyError:
        return False
    return True


def _held(path: Path) -> ExitStack | None:
    """``path``'s lock in a stack of its own (None when another run holds it): kept by the caller only
    for the copy it takes, so that a copy looked at and passed over is free for other runs."""
    mine = ExitStack()
    if _free(path, mine):
        return mine
    return None


def locked_copy_name(path: Path, k: int = 1) -> Path:
    """Where the results go when ``path`` is locked: ``<stem> (kcrig results).xlsx`` beside it; when that
    copy is open too, the ``k``-th: ``<stem> (kcrig results k).xlsx``."""
    return path.with_name(f"{path.stem} (kcrig results{'' if k == 1 else f' {k}'}){path.suffix}")


COPIES_MAX = 99
"""The numbered copies tried before a locked book's run gives up (each of them open or out of date)."""


def _plain(rows: Sequence[Sequence[object]], blank: set[int]) -> list[tuple[object, ...]]:
    """A sheet's values as compared: the columns ``blank`` emptied, trailing empty cells and rows dropped."""
    out = []
    for row in rows:
        cells = [None if j + 1 in blank else v for j, v in enumerate(row)]
        while cells and cells[-1] is None:
            cells.pop()
        out.append(tuple(cells))
    while out and not out[-1]:
        out.pop()
    return out


def _with_cells(rows: Sequence[Sequence[object]], cells: Sequence[CellUpdate]) -> list[list[object]]:
    grid = [list(r) for r in rows]
    for c in cells:
        while len(grid) < c.row:
            grid.append([])
        grid[c.row - 1] += [None] * (c.col - len(grid[c.row - 1]))
        grid[c.row - 1][c.col - 1] = c.value
    return grid


def runs_as(copy: BookAdapter, source: BookAdapter) -> bool:
    """Whether ``copy`` (a locked book's results copy) has the Tests and Settings sheets of ``source`` as
    it is now, apart from the run columns kcrig fills and the paths it rewrote for the copy's folder:
    then running the copy runs the book's tests, and the copy takes this run beside its earlier ones."""
    try:
        mine, theirs = source.sheet_names(), copy.sheet_names()
        if TESTS_SHEET not in mine or TESTS_SHEET not in theirs or (SETTINGS_SHEET in mine) != (SETTINGS_SHEET in theirs):
            return False
        tests_a, tests_b = source.read_values(TESTS_SHEET), copy.read_values(TESTS_SHEET)
        table_a, table_b = TestsTable(tests_a, source.name), TestsTable(tests_b, copy.name)
        settings_a = source.read_values(SETTINGS_SHEET) if SETTINGS_SHEET in mine else []
        settings_b = copy.read_values(SETTINGS_SHEET) if SETTINGS_SHEET in theirs else []
    except (KcrigError, ValueError):
        return False
    outputs = {t.columns[k] for t in (table_a, table_b) for k, c in RUN_COLUMNS.items()
               if c.kind == "output" and k in t.columns}
    moved = path_cells(table_a, settings_a, source.folder, copy.folder)
    tests_a = _with_cells(tests_a, [c for c in moved if c.sheet == TESTS_SHEET])
    settings_a = _with_cells(settings_a, [c for c in moved if c.sheet == SETTINGS_SHEET])
    return _plain(tests_a, outputs) == _plain(tests_b, outputs) and _plain(settings_a, set()) == _plain(settings_b, set())


def into_copy(source: Path, wanted: Path, reason: str, locks: ExitStack) -> tuple[XlsxBook, Path | None, str]:
    """The book a run writes when ``wanted`` is locked: (book, the file written when not the book's own,
    note). Its results copy when that exists, is free and runs as the book does (it takes this run
    beside its earlier ones), else the first numbered copy that is free: a copy is never rebuilt over
    (its earlier runs would be lost), and one that is open, or made from an earlier version of the
    book, is kept as it is."""
    from .xlsx import XlsxBook, lock_reason

    passed = []
    for k in range(1, COPIES_MAX + 1):
        copy = locked_copy_name(wanted, k)
        exists = copy.exists()
        why = lock_reason(copy) if exists else ""
        if why:
            passed.append(f"{copy.name}: {why}")
            continue
        mine = _held(copy)
        if mine is None:
            passed.append(f"{copy.name}: another kcrig run is writing it")
            continue
        head = f"{wanted.name} cannot be written ({reason})"
        skipped = f" ({'; '.join(passed)})" if passed else ""
        if not exists:
            locks.enter_context(mine.pop_all())
            return (XlsxBook(source, into=copy), copy,
                    f"{head}; the results were written to a copy of it, {copy}{skipped}")
        book = XlsxBook(copy)
        if runs_as(book, XlsxBook(source)):
            locks.enter_context(mine.pop_all())
            return book, None, f"{head}; the results were added to its copy {copy}, beside its earlier runs{skipped}"
        mine.close()  # passed over: another run may take it
        passed.append(f"{copy.name}: made from an earlier version of {source.name}, kept as it is")
    raise WorkbookLockedError(str(wanted), f"{reason}, and no copy beside it can take the results ({'; '.join(passed)})")


def new_copy(wanted: Path, locks: ExitStack) -> Path:
    """The first results copy of ``wanted`` that does not exist and no other run is writing."""
    for k in range(1, COPIES_MAX + 1):
        copy = locked_copy_name(wanted, k)
        if not copy.exists() and _free(copy, locks):
            return copy
    raise WorkbookLockedError(str(wanted), f"it is locked, and each of its {COPIES_MAX} results copies exists already")


def path_cells(table: TestsTable, settings_rows: list[list[object]] | None, old: Path | None,
               new: Path | None) -> list[CellUpdate]:
    """The relative path cells of a book in ``old`` rewritten for a copy in ``new`` (the Settings sheet's
    paths, each test row's Vehicle and Measurement cells)."""
    cells = [CellUpdate(SETTINGS_SHEET, row, 2, path) for row, value in settings_path_rows(settings_rows)
             if (path := rebased(value, old, new)) is not None]
    for key in ("vehicle", "measurement"):
        if key in table.columns and key not in table.added:
            col = table.columns[key]
            cells += [CellUpdate(TESTS_SHEET, row, col, path) for row in range(FIRST_ROW, len(table.rows) + 1)
                      if (path := rebased(table.value(row, key), old, new)) is not None]
    return cells


@contextmanager
def locked_book(path: str | os.PathLike[str], into: str | os.PathLike[str] | None = None) -> Iterator[XlsxBook]:
    """The ``.xlsx`` book at ``path`` opened for writing (into ``into`` when given, ``path`` then left as
    it is), with the lock of the file written held (:func:`take_lock`); an error inside abandons it.
    The caller commits."""
    from .xlsx import XlsxBook

    source = Path(path)
    target = Path(into) if into is not None else source
    with ExitStack() as locks:
        take_lock(target, locks)
        book = XlsxBook(source, into=None if into is None else target)
        try:
            yield book
        except BaseException:
            book.abandon()
            raise
