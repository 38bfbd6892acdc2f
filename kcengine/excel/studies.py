"""The ribbon's design studies on an open book: the DOE and Tune sheets run, their results sheets
applied to the book, the status bar showing how far the run is.

The sheets are read and their results written by the same functions as ``kcrig doe BOOK --sheet`` and
``kcrig tune BOOK --sheet`` use (:mod:`kcengine.writeback.doe_sheet`, :mod:`kcengine.writeback.tune_sheet`);
what differs is the book: Excel's, open and unsaved (a :class:`~kcengine.excel.adapter.XlwingsBook`),
where those commands write a file. The tests come from the book's own Tests sheet, as the Run buttons'.
Nothing is committed here: the caller commits, or abandons on an error.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from kcengine.writeback.plan import BookAdapter

if TYPE_CHECKING:
    from kcengine.design.doe import DesignRun

__all__ = ["doe_in_book"]


def doe_in_book(book: BookAdapter, *, progress: Callable[[int, int], object] | None = None) -> DesignRun:
    """Run the design the DOE sheet of ``book`` defines (the Settings sheet's FMU and Jobs, else one
    process) and apply its ``DOE results`` sheet to ``book``; the status bar counts the runs."""
    from kcengine.writeback.doe_sheet import doe_book

    def counted(done: int, total: int) -> None:
        book.status(f"kcrig DOE: {done} of {total} runs")
        if progress is not None:
            progress(done, total)

    return doe_book(book, progress=counted)
