"""XlsxBook: the headless :class:`plan.BookAdapter` of a workbook file.

It reads sheets from the file, gathers the updates of a run and writes them in :meth:`XlsxBook.commit`:
a new package is written to a temporary file in the target's folder (every part the update does
not touch copied byte for byte), flushed to disk, and moved over the target with ``os.replace``.
Until that last step the target is as it was; if anything fails or the run is interrupted, the
temporary file is deleted and the target stays byte-identical.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import stat
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from lxml import etree

from ...errors import WorkbookChangedError, WorkbookFileError, WorkbookLockedError
from ..plan import BookUpdate, CellValue
from . import native_rows
from .ahead import AheadTarget, RenderedRows
from .package import DEFAULT_LEVEL, Package
from .read import date_styles, read_values, shared_strings
from .render import Renderer, UpdateError
from .workbook_xml import WorkbookPart

_log = logging.getLogger("kcengine.writeback.xlsx")
_REL_SHARED_STRINGS = "/sharedStrings"


def owner_file(path: Path) -> Path:
    """The owner file Excel keeps beside a book it has open (``~$Name.xlsx``)."""
    return path.with_name("~$" + path.name)


def lock_reason(path: Path) -> str:
    """Why ``path`` cannot be written now ('' if nothing is known against it)."""
    if owner_file(path).exists():
        return f"it is open in Excel (its owner file {owner_file(path).name} is in the folder)"
    libreoffice = path.with_name(f".~lock.{path.name}#")  # LibreOffice's lock file, kept while the book is open
    if libreoffice.exists():
        return f"it is open in LibreOffice (its lock file {libreoffice.name} is in the folder)"
    if path.exists() and not os.access(path, os.W_OK):
        return "the file is read-only"
    if not os.access(path.parent, os.W_OK):
        return f"its folder {path.parent} is not writable"
    return ""


class XlsxBook:
    """A workbook file (.xlsx or .xlsm) read and written part by part.

    ``into``: write the result there and leave ``path`` as it is (None: replace ``path``). ``level``:
    deflate level of the parts written; ``threads``: how many segments of the new parts are generated
    and compressed at once (None: one per core, at most 8); ``all_refs``: every number cell with its
    reference (``r="B7"``), for readers that need them (Excel, LibreOffice and openpyxl do not; the
    sheets' XML is a third larger with them).
    """

    def __init__(self, path: str | os.PathLike[str], into: str | os.PathLike[str] | None = None, *,
                 level: int = DEFAULT_LEVEL, threads: int | None = None, all_refs: bool = False) -> None:
        self.path = Path(path)
        self.into = None if into is None else Path(into)
        self.level = level
        self.all_refs = all_refs
        self.threads = threads if threads is not None else min(8, os.cpu_count() or 1)
        self._pending = BookUpdate()
        self.last_status = ""
        self._rendered: dict[str, RenderedRows] = {}
        self._first_formats: list[str] = []
        self._spool_prefix = f".~{(self.into or self.path).stem}.{secrets.token_hex(4)}.rows."
        if not self.path.is_file():
            raise WorkbookFileError(str(self.path), "", "an existing .xlsx or .xlsm file", "no such file")
        self.committed = False
        """Whether :meth:`commit` has put the new file in place (what follows it cannot undo that)."""
        self._stamp = _stamp(self.path)
        """The book as the run reads it (size, modification time): a book saved meanwhile is not written."""
        with self._package():
            pass  # a file that is not a workbook fails here, not at the end of a run

    # ----------------------------------------------------------------------------------------- reading
    @contextmanager
    def _package(self) -> Iterator[Package]:
        try:
            archive = zipfile.ZipFile(self.path)
        except PermissionError as exc:
            raise WorkbookLockedError(str(self.path), f"it cannot be opened ({exc.strerror})") from None
        except (zipfile.BadZipFile, OSError) as exc:
            raise WorkbookFileError(str(self.path), "", "an .xlsx or .xlsm file (a zip package)",
                                    f"{type(exc).__name__}: {exc}") from None
        try:
            package = Package(archive)
            if "[Content_Types].xml" not in package:
                raise WorkbookFileError(str(self.path), "", "an .xlsx package", "no [Content_Types].xml part")
            try:
                WorkbookPart(package)
            except (ValueError, KeyError, etree.XMLSyntaxError) as exc:
                raise WorkbookFileError(str(self.path), "", "an .xlsx workbook", str(exc)) from None
            yield package
        finally:
            archive.close()

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def folder(self) -> Path | None:
        return self.path.resolve().parent

    def sheet_names(self) -> list[str]:
        with self._package() as package:
            return [s.name for s in WorkbookPart(package).sheets()]

    def read_values(self, sheet: str, rows: int | None = None) -> list[list[CellValue]]:
        with self._package() as package:
            book = WorkbookPart(package)
            entry = book.sheet(sheet)
            if entry is None or not entry.part or entry.part not in package:
                raise WorkbookFileError(str(self.path), f"sheet {sheet!r}", "a worksheet of that name",
                                        "sheets " + ", ".join(repr(s.name) for s in book.sheets()))
            rels = package.rels(book.part)
            strings = next((r.part for r in rels if r.type.endswith(_REL_SHARED_STRINGS)), None)
            styles = next((r.part for r in rels if r.type.endswith("/styles")), None)
            try:
                return read_values(package, entry.part, shared_strings(package, strings),
                                   date_styles(package, styles), book.date1904, sheet, rows)
            except (ValueError, IndexError, KeyError) as exc:
                raise WorkbookFileError(str(self.path), f"sheet {sheet!r}", "a readable worksheet",
                                        f"{type(exc).__name__}: {exc}") from None

    def selected_rows(self, sheet: str) -> list[int]:
        return []  # a file has no selection

    def sheet_marks(self) -> dict[str, str]:
        from .remove import read_marks

        with self._package() as package:
            return read_marks(WorkbookPart(package))

    # ----------------------------------------------------------------------------------------- writing
    def apply(self, update: BookUpdate) -> None:
        """Gather ``update`` (written by :meth:`commit`)."""
        self._pending = self._pending.merged(update)

    def status(self, text: str) -> None:
        self.last_status = text
        if text:
            _log.info("%s: %s", self.name, text)

    @property
    def target(self) -> Path:
        """The file :meth:`commit` writes."""
        return self.into if self.into is not None else self.path

    def commit(self, *, check: Callable[[], None] | None = None) -> Path:
        """Write what was gathered into :attr:`target`, atomically; returns it.

        Raises :class:`WorkbookLockedError` (nothing written) when the target is open in Excel or
        cannot be written, :class:`WorkbookFileError` when the update does not fit the book.
        ``check`` is called between the parts written (a hook for progress or a test).
        """
        target = self.target
        self.committed = False
        reason = lock_reason(target)
        if reason:
            raise WorkbookLockedError(str(target), reason)
        if _stamp(self.path) != self._stamp:
            # Saved by someone else during the run: its rows may have moved, and the cells this run
            # marks are by row; nothing is written (the run is cheap to repeat, a wrong row is not).
            raise WorkbookChangedError(str(self.path))
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".~{target.stem}.", suffix=".tmp", dir=target.parent)
        except PermissionError as exc:
            raise WorkbookLockedError(str(target), f"no file can be made in its folder ({exc.strerror})") from None
        try:
            with os.fdopen(fd, "wb") as out, self._package() as package:
                renderer = Renderer(package, all_refs=self.all_refs, rendered=self._rendered,
                                    first_formats=self._first_formats)
                try:
                    renderer.update(self._pending)
                except UpdateError as exc:
                    raise WorkbookFileError(str(self.path), exc.where, exc.expected, exc.got) from None
                renderer.finish()
                package.write(out, level=self.level, threads=self.threads, check=check)
                out.flush()
                os.fsync(out.fileno())
            # A new file (a copy) may be written by its owner, even of a read-only book (else every
            # later run would find the copy read-only and make yet another one).
            mode = target.stat().st_mode & 0o777 if target.exists() else (self.path.stat().st_mode & 0o777) | stat.S_IWUSR
            os.chmod(tmp, mode)
            try:
                os.replace(tmp, target)
            except PermissionError as exc:
                raise WorkbookLockedError(str(target), f"it cannot be replaced ({exc.strerror}); "
                                          "Excel may have it open") from None
            self.committed = True
            with contextlib.suppress(OSError):
                _fsync_folder(target.parent)
        except BaseException:
            if not self.committed and os.path.exists(tmp):
                os.unlink(tmp)
            raise
        finally:
            with contextlib.suppress(OSError):
                self._drop_rendered()
        self._pending = BookUpdate()
        return target

    def abandon(self) -> None:
        """Drop what was gathered; nothing was written, so the file is as it was."""
        self._pending = BookUpdate()
        self._drop_rendered()

    # ------------------------------------------------------------------------- rows rendered ahead
    def render_ahead(self, number_formats: Sequence[str]) -> AheadTarget | None:
        """Where the rows of this book's sheets may be rendered and deflated ahead of :meth:`commit`
        (:mod:`.ahead`), their cells in ``number_formats`` getting the cell formats (xf) the commit
        gives them: registered now, added first at the commit. None when this book does not take rows
        rendered ahead (``all_refs``, or no C sheet-row writer)."""
        if self.all_refs or native_rows.load() is None:
            return None
        formats = [*self._first_formats, *(f for f in number_formats if f not in self._first_formats)]
        try:
            with self._package() as package:
                styles = Renderer(package, first_formats=formats).styles
                xfs = {fmt: styles.xf("", fmt) for fmt in formats}
        except (KeyError, ValueError, etree.XMLSyntaxError):  # a styles part it cannot take: the commit says so
            return None
        self._first_formats = formats
        return AheadTarget(xfs, self.target.parent, self._spool_prefix, self.level)

    def add_rendered(self, sheet: str, rows: RenderedRows) -> None:
        """Rows of ``sheet`` rendered ahead (in a file of :meth:`render_ahead`'s spool): the commit copies
        them where they are what it would render, and removes the file at the end either way."""
        self._rendered[sheet] = rows

    def _drop_rendered(self) -> None:
        """Remove every spool file of :meth:`render_ahead` (also of rows that never came back: a test
        stopped, a failed one)."""
        self._rendered = {}
        folder = self.target.parent
        try:
            leftovers = [p for p in folder.iterdir() if p.name.startswith(self._spool_prefix)]
        except OSError:
            return
        for p in leftovers:
            with contextlib.suppress(OSError):
                p.unlink()


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable (POSIX; where a folder cannot be opened, as on Windows, nothing to do)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _stamp(path: Path) -> tuple[int, int]:
    """What tells a file saved since: its size and modification time (ns)."""
    info = path.stat()
    return info.st_size, info.st_mtime_ns
