"""The result files of a write-back, and its channel sheets' rows rendered ahead, off the flow's thread.

A test's file (:func:`kcengine.results.files.save`, atomic) is written while the flow builds that
test's sheets and runs the next test: in a thread for a serial run (:class:`ResultWriter`: the C step
loop, the C number text and the file writes all release the GIL), by the pool worker that ran the
test otherwise. With a :class:`SheetAhead` (an ``.xlsx`` book: :meth:`~.xlsx.XlsxBook.render_ahead`)
the same job renders and deflates the test's channel-sheet rows into a spool file
(:mod:`.xlsx.ahead`), from the same number text as a CSV file's, so that the commit copies them instead
of rendering every sheet at the end. The flow waits for a test's file before it marks the test's row,
so a file that cannot be written still fails its row.
"""

from __future__ import annotations

import datetime as _dt
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from ..results import files
from ..results.result import KCResult
from ..spec.kctest import KCTest
from .xlsx.ahead import AheadTarget, RenderedRows

__all__ = ["ResultWriter", "SheetAhead", "Written"]

Written = tuple[Path | None, RenderedRows | None]
"""What a test's job gives: its result file (None: none asked), its channel rows rendered ahead (None:
not rendered; the commit renders them)."""


@dataclass(frozen=True)
class SheetAhead:
    """A test's result file and its channel sheet's rows, rendered ahead into the book's spool
    (picklable: a pool worker runs :meth:`write`)."""

    target: AheadTarget
    group: str = ""
    """Tells the spool files of one group of tests from another's (the flow: the group's first row)."""

    def write(self, result: KCResult, test: KCTest, path: Path | None, index: int) -> Written:
        """Write ``result``'s file at ``path`` (:func:`kcengine.results.files.save`) and render its
        channel rows into the spool file ``index``; a CSV file's numbers are formatted once for both.
        Where the rows cannot be rendered ahead (a layout or a number format the book did not
        register, a spool that cannot be written) they are left to the commit. Raises what writing
        the file raises."""
        from functools import partial

        from ..results.formats.csv import DATA_ROWS
        from .channel_sheet import channel_sheet
        from .plan import Numbers
        from .xlsx.ahead import RowsAhead

        spec = channel_sheet(result, test, _dt.datetime(2000, 1, 1))  # its rows only: the title is the flow's
        blocks = [b for b in spec.blocks if isinstance(b, Numbers)]
        xfs = [self.target.xfs.get(b.number_format) for b in blocks]
        try:
            ahead = RowsAhead(blocks, [x for x in xfs if x is not None]) if blocks and None not in xfs else None
        except ValueError:
            ahead = None
        if ahead is None:
            return _save(result, path), None
        spool = self.target.spool(f"{self.group}-{index}")
        level = self.target.level
        token = DATA_ROWS.set(partial(ahead.csv_lines, spool=spool, level=level))
        try:  # a CSV file takes its lines from the rows' number text (when its columns are the sheet's first)
            written = _save(result, path)
        finally:
            DATA_ROWS.reset(token)
        return written, ahead.rendered or ahead.render(spool, level)


def _save(result: KCResult, path: Path | None) -> Path | None:
    return None if path is None else files.save(result, path)


class ResultWriter:
    """One writer thread, the files in the order given; with ``ahead``, each test's channel rows too.
    Use as a context manager: leaving it waits for the file being written (it is complete or absent,
    the writes are atomic) and drops the others."""

    def __init__(self, ahead: SheetAhead | None = None) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="kcrig-result-file")
        self._ahead = ahead

    def submit(self, result: KCResult, path: Path, test: KCTest | None = None, index: int = 0) -> Future[Written]:
        """Start writing ``result`` to ``path`` (and, with ``ahead`` and ``test``, rendering its rows);
        the future gives :data:`Written` or raises the write's error
        (:class:`~kcengine.errors.KcrigError`, :class:`OSError`)."""
        if self._ahead is None or test is None:
            return self._pool.submit(lambda: (files.save(result, path), None))
        return self._pool.submit(self._ahead.write, result, test, path, index)

    def __enter__(self) -> ResultWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
