"""The result files of a serial write-back, written in a thread while the flow goes on.

A test's file (:func:`kcengine.results.files.save`, atomic) is written while the flow builds that
test's sheets and runs the next test: the C step loop, the C number text and the file writes all
release the GIL, so on two cores the file costs little wall time (``kcrig run``'s plain path does the
same with its ``_BackgroundWriter``). The flow waits for a test's file before it marks the test's row,
so a file that cannot be written still fails its row.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from types import TracebackType

from ..results import files
from ..results.result import KCResult

__all__ = ["ResultWriter"]


class ResultWriter:
    """One writer thread, the files in the order given. Use as a context manager: leaving it waits
    for the file being written (it is complete or absent, the writes are atomic) and drops the others."""

    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="kcrig-result-file")

    def submit(self, result: KCResult, path: Path) -> Future[Path]:
        """Start writing ``result`` to ``path``; the future gives the path written or raises the
        write's error (:class:`~kcengine.errors.KcrigError`, :class:`OSError`)."""
        return self._pool.submit(files.save, result, path)

    def __enter__(self) -> ResultWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
