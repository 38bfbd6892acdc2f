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

from kcengine.spec.layout import TESTS_SHEET, TestSpecError
from kcengine.writeback.plan import BookAdapter, BookUpdate

if TYPE_CHECKING:
    from kcengine.design.doe import DesignRun

__all__ = ["doe_in_book"]


def doe_in_book(book: BookAdapter, *, progress: Callable[[int, int], object] | None = None) -> DesignRun:
    """Run the design the DOE sheet of ``book`` defines (the Settings sheet's FMU and Jobs, else one
    process) and apply its ``DOE results`` sheet to ``book``; the status bar counts the runs."""
    from kcengine.design.doe import run_design
    from kcengine.spec.workbook import TestsSheet
    from kcengine.writeback.doe_sheet import DOE_SHEET, doe_results_sheet, read_doe_sheet
    from kcengine.writeback.settings import SETTINGS_SHEET, read_settings

    names = book.sheet_names()
    for needed in (DOE_SHEET, TESTS_SHEET):
        if needed not in names:
            raise TestSpecError(needed, None, None, f"a sheet named '{needed}'",
                                "sheets " + ", ".join(repr(s) for s in names), workbook=book.name)
    sheet = read_doe_sheet(book.read_values(DOE_SHEET), book.name, book.folder)
    settings = read_settings(book.read_values(SETTINGS_SHEET) if SETTINGS_SHEET in names else None,
                             book.folder, book.name)
    vehicle = sheet.vehicle or settings.vehicle
    if vehicle is None:
        raise TestSpecError(DOE_SHEET, None, "B", "a 'Vehicle file' row, or the Settings sheet's Vehicle file "
                            "(the base car the variants change)", "none", workbook=book.name)
    tests_sheet = TestsSheet(book.read_values(TESTS_SHEET), book.name)
    unknown = [no for no in sheet.tests if no not in tests_sheet.numbers]
    if unknown:
        raise TestSpecError(DOE_SHEET, None, "B", "test numbers of the Tests sheet: " + ", ".join(tests_sheet.numbers),
                            ", ".join(unknown), workbook=book.name, choices=tuple(tests_sheet.numbers))
    tests = [tests_sheet.test(tests_sheet.numbers[no]) for no in sheet.tests]

    def counted(done: int, total: int) -> None:
        book.status(f"kcrig DOE: {done} of {total} runs")
        if progress is not None:
            progress(done, total)

    run = run_design(sheet.design, tests, vehicle, fmu_path=settings.fmu, jobs=settings.jobs or 1, progress=counted)
    book.apply(BookUpdate(sheets=(doe_results_sheet(run, DOE_SHEET),)))
    return run
