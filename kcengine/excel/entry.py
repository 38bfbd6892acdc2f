"""The entry points of the "K&C Rig" ribbon: one Python function per button, one call from VBA.

The add-in's single ribbon callback passes the clicked control's id on::

    RunPython "import kcengine.excel.entry as e; e.on_button('kcRunSelected')"

:func:`on_button` looks the id up in :data:`BUTTONS` and runs that button with the calling book
(``xw.Book.caller()``). Whatever goes wrong is caught there: the user gets a message box, the Log
sheet gets a line, and Excel stays usable (nothing is raised into VBA). A click while a run of the
same book is going is refused with a message (:class:`~kcengine.writeback.lock.BookLock`).

The buttons hold no engineering: runs go through the same flow as ``kcrig run BOOK.xlsx
--write-back`` (:func:`kcengine.writeback.flow.run_book`) with the book rendered by
:class:`~kcengine.excel.adapter.XlwingsBook`.
"""

from __future__ import annotations

import datetime as _dt
import os
import subprocess
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kcengine.errors import KcrigError
from kcengine.excel.adapter import XlwingsBook
from kcengine.writeback.lock import BookBusyError, BookLock
from kcengine.writeback.log import LOG_SHEET
from kcengine.writeback.plan import BookUpdate, Cells, SheetSpec

if TYPE_CHECKING:
    import xlwings as xw

    from kcengine.writeback.flow import WritebackReport

__all__ = ["BUTTONS", "TITLE", "log_line", "on_button"]

TITLE = "K&C Rig"
"""The title of every message box (the ribbon tab's name)."""


def _caller() -> xw.Book:
    import xlwings as xw

    return xw.Book.caller()


def _alert(book: xw.Book, text: str, *, critical: bool = False) -> None:
    book.app.alert(text, title=TITLE, buttons="ok", mode="critical" if critical else "info")


# -- the buttons -------------------------------------------------------------------------------


def _run(book: xw.Book, *, use_selection: bool, report: bool = False) -> WritebackReport:
    from kcengine.writeback.flow import run_book

    with BookLock(book.fullname, book.name):
        outcome = run_book(XlwingsBook(book), use_selection=use_selection, report=report)
    if outcome.failed:
        lines = [f"Test {t.test_no}: {t.message}" for t in outcome.failed]
        _alert(
            book,
            f"{len(outcome.failed)} of {len(outcome.tests)} tests failed (see their rows and the {LOG_SHEET} sheet):\n"
            + "\n".join(lines),
            critical=True,
        )
    return outcome


def run_selected() -> None:
    """Run the test rows the user has selected on the Tests sheet."""
    _run(_caller(), use_selection=True)


def run_all() -> None:
    """Run the rows marked in the Run column, or every test row when none is marked."""
    _run(_caller(), use_selection=False)


def open_result() -> None:
    """Show the selected test row's result: its channel sheet, else its result file."""
    from kcengine.spec.layout import TESTS_SHEET
    from kcengine.writeback.channel_sheet import sheet_name
    from kcengine.writeback.tests_table import TestsTable

    book = _caller()
    adapter = XlwingsBook(book)
    if TESTS_SHEET not in adapter.sheet_names():
        raise KcrigError(f"workbook '{book.name}' has no '{TESTS_SHEET}' sheet to take a test row from")
    table = TestsTable(adapter.read_values(TESTS_SHEET), book.name)
    by_row = {row: number for number, row in table.sheet.numbers.items()}
    chosen = [by_row[r] for r in adapter.selected_rows(TESTS_SHEET) if r in by_row]
    if not chosen:
        _alert(book, f"Select a test row on the {TESTS_SHEET} sheet, then click Open result.")
        return
    number = chosen[0]
    name = sheet_name(number)
    if any(s.casefold() == name.casefold() for s in adapter.sheet_names()):
        sheet = book.sheets[name]
        sheet.activate()
        sheet.range("A1").select()
        return
    written = table.value(table.sheet.numbers[number], "result_file")
    if not written:
        _alert(book, f"Test {number} has no result yet: run it first (Run selected rows).")
        return
    path = Path(str(written))
    if not path.is_absolute() and adapter.folder is not None:
        path = adapter.folder / path
    if not path.is_file():
        _alert(book, f"The result file of test {number} is missing: {path}", critical=True)
        return
    _open_file(path)


def _open_file(path: Path) -> None:
    if sys.platform == "win32":
        os.startfile(path)  # type: ignore[attr-defined]  # noqa: S606 - the user's own result file
    elif sys.platform == "darwin":
        subprocess.run(["open", str(path)], check=False)  # noqa: S603, S607
    else:
        subprocess.run(["xdg-open", str(path)], check=False)  # noqa: S603, S607


def _selected_tests(book: xw.Book) -> tuple[XlwingsBook, Any, list[int]]:
    """The adapter, the Tests table and the test rows the user has selected on the Tests sheet."""
    from kcengine.spec.layout import TESTS_SHEET
    from kcengine.writeback.tests_table import TestsTable

    adapter = XlwingsBook(book)
    if TESTS_SHEET not in adapter.sheet_names():
        raise KcrigError(f"workbook '{book.name}' has no '{TESTS_SHEET}' sheet to take test rows from")
    table = TestsTable(adapter.read_values(TESTS_SHEET), book.name)
    rows = set(table.sheet.numbers.values())
    return adapter, table, [r for r in adapter.selected_rows(TESTS_SHEET) if r in rows]


def compare() -> None:
    """Compare with measurement: run the selected test rows and compare each with the file its
    Measurement cell names (its 'T<no> compare' sheet, the Compare sheet); rows without one are
    refused before anything runs."""
    book = _caller()
    _, table, rows = _selected_tests(book)
    if not rows:
        _alert(book, "Select the test rows to compare on the Tests sheet (their Measurement cells name the "
                     "measured files), then click Compare with measurement.")
        return
    bare = [r for r in rows if table.value(r, "measurement") in (None, "")]
    if bare:
        _alert(book, "These selected rows name no measurement (their Measurement cell is blank): rows "
                     + ", ".join(str(r) for r in bare) + ". Fill them in, or select only rows that have one.")
        return
    from kcengine.writeback.compare_sheets import COMPARE_SHEET

    adapter = XlwingsBook(book)
    outcome = _run(book, use_selection=True)
    if COMPARE_SHEET in adapter.sheet_names():
        book.sheets[COMPARE_SHEET].activate()
    done = sum(1 for t in outcome.tests if t.status == "ok")
    adapter.status(f"kcrig: {done} of {len(outcome.tests)} tests compared (sheet {COMPARE_SHEET})")


def report() -> None:
    """The PDF report: run the selected test rows (none selected: the Run column's, else all) and
    write the printed report of them (Settings: Report file, else '<book> report.pdf' beside the
    book), measured curves beside the simulated ones where a row names a measurement; then open it."""
    book = _caller()
    adapter, _, rows = _selected_tests(book)
    outcome = _run(book, use_selection=bool(rows), report=True)
    if outcome.report is None:
        _alert(book, f"No report was written: see the {LOG_SHEET} sheet.", critical=True)
        return
    adapter.status(f"kcrig: report written to {outcome.report}")
    _open_file(outcome.report)


def settings() -> None:
    """Go to the Settings sheet; a book without one gets it, every setting blank (its default)."""
    from kcengine.writeback.settings import SETTINGS, SETTINGS_SHEET

    book = _caller()
    adapter = XlwingsBook(book)
    if not any(s.casefold() == SETTINGS_SHEET.casefold() for s in adapter.sheet_names()):
        rows: list[list[Any]] = [["Setting", "Value", "Meaning"]]
        rows += [[s.name, None, s.meaning] for s in SETTINGS]
        spec = SheetSpec(
            name=SETTINGS_SHEET,
            blocks=(Cells(1, 1, rows, styles=("header",)),),
            freeze=(2, 1),
            column_widths={1: 18, 2: 40, 3: 100},
        )
        adapter.apply(BookUpdate(sheets=(spec,)))
        adapter.commit()
    sheet = book.sheets[SETTINGS_SHEET]
    sheet.activate()
    sheet.range("B2").select()


def _in_book(book: xw.Book, work: Callable[[XlwingsBook], Any]) -> tuple[XlwingsBook, Any]:
    """``work(adapter)`` on the calling book, which it may change, with the book locked as a run locks
    it; committed when it returns, put back as it was when it raises (the error goes on to the message box)."""
    adapter = XlwingsBook(book)
    with BookLock(book.fullname, book.name):
        try:
            done = work(adapter)
            adapter.commit()
        except BaseException:
            adapter.abandon()
            raise
    return adapter, done


def _show(book: xw.Book, name: str) -> None:
    sheet = book.sheets[name]
    sheet.activate()
    sheet.range("A1").select()


def doe() -> None:
    """DOE: run the design the DOE sheet defines on the real rig and write the ``DOE results`` sheet
    (a row per variant: its parameters and metrics); the status bar counts the runs."""
    from kcengine.excel.studies import doe_in_book
    from kcengine.writeback.doe_sheet import DOE_RESULTS_SHEET

    book = _caller()
    adapter, run = _in_book(book, doe_in_book)
    _show(book, DOE_RESULTS_SHEET)
    failed = sorted({v for v, _, _ in run.failures})
    adapter.status(f"kcrig: {len(run.design)} variants run, {len(failed)} failed (sheet {DOE_RESULTS_SHEET})")
    if failed:
        lines = [f"Variant {v}, test {test}: {message.splitlines()[0]}" for v, test, message in run.failures]
        _alert(book, f"{len(failed)} of {len(run.design)} variants failed (their rows of the {DOE_RESULTS_SHEET} "
                     "sheet say so; the others ran):\n" + "\n".join(lines[:10]), critical=True)


def tune() -> None:
    """Tune: fit the Tune sheet's parameters to its measurements and targets, write the tuned car to its
    Output vehicle file and the ``Tune results`` sheet; the status bar shows the runs and the cost."""
    from kcengine.writeback.tune_sheet import TUNE_RESULTS_SHEET, book_files, protected_files, tune_book

    def fitted(adapter: XlwingsBook) -> tuple[Any, Path]:
        found, sheet = tune_book(adapter)
        # The car before the commit: a car that cannot be written leaves the book as it was.
        return found, found.save_vehicle(sheet.output, protect=protected_files(sheet, *book_files(adapter)))

    book = _caller()
    adapter, (found, car) = _in_book(book, fitted)
    _show(book, TUNE_RESULTS_SHEET)
    adapter.status(f"kcrig: tuned in {found.evaluations} runs; tuned car written to {car}")
    if found.unidentifiable:
        _alert(book, "The data cannot pin down:\n" + "\n".join(found.unidentifiable)
               + f"\n\n(see the {TUNE_RESULTS_SHEET} sheet; the tuned car is written to {car})")


BUTTONS: dict[str, Callable[[], None]] = {
    "kcRunSelected": run_selected,
    "kcRunAll": run_all,
    "kcOpenResult": open_result,
    "kcCompare": compare,
    "kcReport": report,
    "kcSettings": settings,
    "kcDoe": doe,
    "kcTune": tune,
}
"""The ribbon's control ids and the function each button runs."""


# -- the one entry point -----------------------------------------------------------------------


def on_button(control_id: str) -> None:
    """Run the ribbon button ``control_id``; never raises (errors go to a message box and the Log).

    A click during a run of the same book is refused with a message and changes nothing.
    """
    try:
        book = _caller()
    except BaseException as exc:  # noqa: BLE001 - no book to report into: the console is all there is
        print(f"kcrig: {control_id}: cannot reach the calling workbook: {exc!r}", file=sys.stderr)
        return
    try:
        button = BUTTONS.get(control_id)
        if button is None:
            raise KcrigError(
                f"the ribbon button '{control_id}' has no entry point (known: {', '.join(BUTTONS)}); "
                "the add-in and the kcrig package do not match: install both from the same version"
            )
        button()
    except BookBusyError as exc:
        _report(book, str(exc), log=False)
    except BaseException as exc:  # noqa: BLE001 - Excel must stay usable, whatever Python did
        text = str(exc) if isinstance(exc, KcrigError) else f"{type(exc).__name__}: {exc}"
        detail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)[-3:]).strip()
        _report(book, text, log=True, detail=detail)


def _report(book: xw.Book, text: str, *, log: bool, detail: str = "") -> None:
    """Tell the user: a Log line (for a failure), then a message box; neither may raise."""
    where = ""
    if log:
        try:
            log_line(book, "error", text, detail)
            where = f"\n\n(Also written to the {LOG_SHEET} sheet.)"
        except BaseException as exc:  # noqa: BLE001 - the message box still has to come
            where = f"\n\n(The {LOG_SHEET} sheet could not be written: {exc})"
    try:
        _alert(book, text + where, critical=log)
    except BaseException as exc:  # noqa: BLE001
        print(f"kcrig: {text}{where} (no message box: {exc!r})", file=sys.stderr)


def log_line(book: xw.Book, level: str, message: str, detail: str = "") -> None:
    """Append one timestamped line to the book's Log sheet (the flow's layout; made if missing)."""
    from kcengine.writeback.log import LogLine, log_sheet, read_log

    adapter = XlwingsBook(book)
    names = {s.casefold(): s for s in adapter.sheet_names()}
    existing = names.get(LOG_SHEET.casefold())
    lines = read_log(adapter.read_values(existing)) if existing is not None else []
    text = f"{message} ({' '.join(detail.split())})" if detail else message
    lines.append(LogLine(_dt.datetime.now().replace(microsecond=0), level, text))
    adapter.apply(BookUpdate(sheets=(log_sheet(lines),)))
    adapter.commit()
