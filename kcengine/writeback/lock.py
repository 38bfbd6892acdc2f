"""One run per book at a time: a lock file that names the process holding it.

A second click on the Excel add-in's "Run" while a run is going finds the lock and is refused
(:mod:`kcengine.excel.entry`); so does a headless ``kcrig run BOOK.xlsx --write-back`` of the same
file (:func:`kcengine.writeback.target.take_lock` takes this lock, keyed by the file's full path), and
the other way round. It lives with the write-back, below the Excel add-in, so that both can take
it. The lock is released in ``finally``; a lock left behind by a process that died (Excel killed, Python crashed) names a
process that no longer exists and is taken over (as is one older than a day, whose process id
may since have gone to another process). Lock files live in the temporary folder, one per
book (keyed by the book's full name), so a book in a read-only folder or never saved has one too.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType

from kcengine.errors import KcrigError

__all__ = ["BookBusyError", "BookLock", "lock_path"]

_FRESH_S = 5.0
"""A lock file without a pid younger than this is being written, not left behind."""
_ANCIENT_S = 24 * 3600.0
"""A lock file older than this is left behind even if its pid is alive (a reused process id)."""


class BookBusyError(KcrigError):
    """A run of this book is already going (fields: ``book``, ``pid`` of the process running it)."""

    _fields = ("book", "pid")

    def __init__(self, book: str, pid: int) -> None:
        self.book = book
        self.pid = pid
        super().__init__(
            f"A run of {book} is already going (process {pid}). Wait until it has finished, "
            "then click again."
        )


def lock_path(book_fullname: str) -> Path:
    """The lock file of the book whose full name (path, or name if unsaved) is ``book_fullname``."""
    digest = hashlib.sha1(book_fullname.casefold().encode("utf-8")).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / "kcrig-locks" / f"{digest}.lock"


def _process_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    if sys.platform == "win32":
        import ctypes

        # os.kill(pid, 0) would terminate the process on Windows; ask for its exit code instead
        kernel32 = ctypes.windll.kernel32  # type: ignore[attr-defined]
        handle = kernel32.OpenProcess(0x1000, False, pid)  # PROCESS_QUERY_LIMITED_INFORMATION
        if not handle:
            return False
        try:
            code = ctypes.c_ulong()
            ok = kernel32.GetExitCodeProcess(handle, ctypes.byref(code))
            return bool(ok) and code.value == 259  # STILL_ACTIVE
        finally:
            kernel32.CloseHandle(handle)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # exists, owned by someone else
    return True


class BookLock:
    """``with BookLock(fullname, name):`` holds the book's lock, or raises :class:`BookBusyError`."""

    def __init__(self, book_fullname: str, book_name: str) -> None:
        self.path = lock_path(book_fullname)
        self.book_name = book_name
        self._held = False

    def __enter__(self) -> BookLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):  # a second try after removing a dead process's lock
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._holder()
                if holder is not None and _process_alive(holder) and not self._ancient():
                    raise BookBusyError(self.book_name, holder) from None
                if holder is None and self._fresh():
                    # created a moment ago by a run that has not written its pid yet
                    raise BookBusyError(self.book_name, -1) from None
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as file:
                file.write(f"{os.getpid()}\n")
            self._held = True
            return self
        raise BookBusyError(self.book_name, self._holder() or -1)

    def _ancient(self) -> bool:
        """Older than any run: its process id has been taken by another process since."""
        try:
            return time.time() - self.path.stat().st_mtime > _ANCIENT_S
        except OSError:
            return False

    def _fresh(self) -> bool:
        try:
            return time.time() - self.path.stat().st_mtime < _FRESH_S
        except OSError:
            return False

    def _holder(self) -> int | None:
        try:
            return int(self.path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return None  # unreadable or half written: treated as left behind

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._held:
            self.path.unlink(missing_ok=True)
            self._held = False
