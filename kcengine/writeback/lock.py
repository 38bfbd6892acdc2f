"""One run per book at a time: a lock file, held with an operating-system lock, that names the process
holding it.

A second click on the Excel add-in's "Run" while a run is going finds the lock and is refused
(:mod:`kcengine.excel.entry`); so does a headless ``kcrig run BOOK.xlsx --write-back`` of the same
file (:func:`kcengine.writeback.target.take_lock` takes this lock, keyed by the file's full path), and
the other way round. It lives with the write-back, below the Excel add-in, so that both can take
it.

The lock is the operating system's (``fcntl.flock`` on POSIX, ``msvcrt.locking`` on Windows) on the
lock file, held while the run goes: two processes can never both hold it, and a process that dies
(Excel killed, Python crashed) lets go of it with its last breath, so a lock file left behind is
simply taken. The process id written in the file is only for the message of a run refused. Lock files
live in the user's own folder of the temporary folder (:func:`lock_folder`, private to the user), one
per book (keyed by the book's full name), so a book in a read-only folder or never saved has one too;
the add-in and a headless run of one book, run by one user, take the same one.
"""

from __future__ import annotations

import contextlib
import getpass
import hashlib
import os
import re
import stat
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType

from kcengine.errors import KcrigError

__all__ = ["BookBusyError", "BookLock", "LockFolderError", "lock_folder", "lock_path"]

_WINDOWS_LOCK_AT = 1 << 30
"""Windows locks a byte range, which other processes then cannot read: the lock is on one byte far past
the process id, so that a run refused can still read whose run it is."""


class BookBusyError(KcrigError):
    """A run of this book is already going (fields: ``book``, ``pid`` of the process running it, -1
    when it has not written it yet)."""

    _fields = ("book", "pid")

    def __init__(self, book: str, pid: int) -> None:
        self.book = book
        self.pid = pid
        who = f"process {pid}" if pid > 0 else "a process that has just started"
        super().__init__(f"A run of {book} is already going ({who}). Wait until it has finished, then click again.")


class LockFolderError(KcrigError, PermissionError):
    """kcrig's lock folder cannot be used (fields: ``folder``, ``reason``)."""

    _fields = ("folder", "reason")

    def __init__(self, folder: str, reason: str) -> None:
        self.folder = folder
        self.reason = reason
        super().__init__(
            f"kcrig's lock folder {folder} cannot be used: {reason}. It holds the lock files that keep two runs "
            "off one workbook; remove or rename what is there, or set the temporary folder (TMPDIR, TEMP) "
            "to another folder."
        )


def _user() -> str:
    """The user, for the lock folder's name: the user id on POSIX, else the login name."""
    if hasattr(os, "getuid"):
        return str(os.getuid())
    try:
        name = getpass.getuser()
    except (OSError, KeyError, ImportError):  # no login name anywhere: Windows' temp folder is the user's own
        name = "user"
    return re.sub(r"[^\w.-]", "_", name)


def lock_folder() -> Path:
    """The folder of the current user's lock files: one per user, so that no other user's folder (made
    with the permissions of whoever ran kcrig first) is in the way."""
    return Path(tempfile.gettempdir()) / f"kcrig-locks-{_user()}"


def lock_path(book_fullname: str) -> Path:
    """The lock file of the book whose full name (path, or name if unsaved) is ``book_fullname``."""
    digest = hashlib.sha1(book_fullname.casefold().encode("utf-8")).hexdigest()[:16]
    return lock_folder() / f"{digest}.lock"


def _ready(folder: Path) -> None:
    """``folder`` made (readable by the user alone) or checked: a folder of the user's own, not a link."""
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
    except FileExistsError:
        raise LockFolderError(str(folder), "a file of that name is there, not a folder") from None
    except OSError as exc:
        raise LockFolderError(str(folder), exc.strerror or str(exc)) from None
    if os.name != "posix":
        return
    try:
        info = folder.lstat()
        if not stat.S_ISDIR(info.st_mode):
            raise LockFolderError(str(folder), "it is a link, not a folder")
        if info.st_uid != os.getuid():
            raise LockFolderError(str(folder), f"it belongs to another user (user id {info.st_uid})")
        if stat.S_IMODE(info.st_mode) & 0o077:  # made by hand, or by an earlier kcrig: made private
            os.chmod(folder, 0o700)
    except OSError as exc:
        raise LockFolderError(str(folder), exc.strerror or str(exc)) from None


def _try_lock(fd: int) -> bool:
    """Take the operating system's lock on the open file ``fd`` without waiting; False if another open
    of the file (this process's or another's) holds it."""
    if sys.platform == "win32":
        import msvcrt

        os.lseek(fd, _WINDOWS_LOCK_AT, os.SEEK_SET)
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd`` (not removed by the run that held it)."""
    try:
        now = path.stat()
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (held.st_dev, held.st_ino) == (now.st_dev, now.st_ino)


class BookLock:
    """``with BookLock(fullname, name):`` holds the book's lock, or raises :class:`BookBusyError`
    (:class:`LockFolderError` when the lock folder cannot be used)."""

    def __init__(self, book_fullname: str, book_name: str) -> None:
        self.path = lock_path(book_fullname)
        self.book_name = book_name
        self._fd: int | None = None

    def __enter__(self) -> BookLock:
        _ready(self.path.parent)
        for _ in range(100):  # another try only when the run holding it released it meanwhile
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o600)
            except OSError as exc:
                raise LockFolderError(str(self.path.parent), f"its lock file {self.path.name} cannot be opened "
                                      f"({exc.strerror or exc})") from None
            try:
                held = _try_lock(fd)
                # a run that ends removes its lock file while it holds it: the file this one locked
                # may since have been removed, and another run may hold the one now at that name
                if held and _same_file(fd, self.path):
                    pid = f"{os.getpid()}\n".encode()
                    os.lseek(fd, 0, os.SEEK_SET)
                    os.write(fd, pid)  # over the old id, then cut: never read as a mix of two
                    os.ftruncate(fd, len(pid))
                    self._fd = fd
                    return self
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)
            if not held:
                raise BookBusyError(self.book_name, self._holder())
        raise BookBusyError(self.book_name, self._holder())

    def _holder(self) -> int:
        """The process id in the lock file (-1 if not there yet): a run that has just taken the lock is
        given a moment to write it."""
        for _ in range(20):
            try:
                return int(self.path.read_text().split()[0])
            except (OSError, ValueError, IndexError):
                time.sleep(0.01)
        return -1

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        fd, self._fd = self._fd, None
        if fd is None:
            return
        if sys.platform == "win32":  # an open file cannot be removed; once closed, another run may hold it
            os.close(fd)
            with contextlib.suppress(OSError):
                self.path.unlink()
            return
        try:
            self.path.unlink(missing_ok=True)  # while still held: the next run makes a new one
        finally:
            os.close(fd)
