"""The write-back flow: from a book's test rows to its written-back sheets, for any workbook adapter.

::

    from kcengine.writeback.flow import run_workbook

    report = run_workbook("KC_TestSpec.xlsx", into="KC_TestSpec run.xlsx", tests=["4.1", "5.1"])
    for t in report.tests:
        print(t.test_no, t.status, t.message, t.sheets)

:func:`run_book` reads the Tests and Settings sheets through a
:class:`~kcengine.writeback.plan.BookAdapter`, chooses the rows (:mod:`.selection`), runs them on the
real FMU (in this process, or in worker processes through :func:`kcengine.run.pool.run_tests`), writes
each test's result file, and applies per test its channel sheet (:mod:`.channel_sheet`), its charts
sheet (:mod:`.charts`) and its row's run columns (:mod:`.status`); at the end the Summary and Metrics
sheets (:mod:`.summary`) and the Log sheet (:mod:`.log`), then commits. Off the flow's own thread: a
test's result file and, for an ``.xlsx`` book, its channel rows rendered and compressed ahead of the
commit (:mod:`.file_writer`) are made in a thread in a serial run, by the test's pool worker otherwise;
a run of several loops pictures draws them in a process of its own (:mod:`.pictures`); a test's row
is marked when both are in, one test behind, so that the next test runs meanwhile. A test that fails gets
``failed`` and its message on its row and the others go on. Everything the sheets show comes from
the test's :class:`~kcengine.results.result.KCResult` and :class:`~kcengine.spec.kctest.KCTest`:
nothing re-reads the workbook, vehicle file or FMU after the run. An error of the run itself
(a bad header, a bad Settings cell, an interrupt) abandons the write, so the book stays as it was;
the result files are written under temporary names and put in place with the book
(:mod:`.result_files`), so they stay as the book names them too. A test sheet kcrig did not write
(without its mark, :attr:`~kcengine.writeback.plan.SheetSpec.mark`) is the user's: that test's row
fails and the sheet is kept. A test that ran again without charts loses its old charts sheet.

:func:`run_workbook` is the headless call on an ``.xlsx`` file (:class:`kcengine.writeback.xlsx.XlsxBook`):
it holds kcrig's lock on the file written, and when the book is locked otherwise (open in Excel) the
results go to a copy beside it, ``<stem> (kcrig results).xlsx`` (:mod:`.target`), and the report says so.
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from .. import interrupts
from ..errors import KcrigError
from ..paths import writable_folder
from ..results.result import KCResult
from ..spec.kctest import KCTest
from ..spec.layout import TESTS_SHEET, TestSpecError
from .channel_sheet import CHANNEL_MARK, HEADER, TIME_FORMAT, VALUE_FORMAT, channel_sheet, sheet_name
from .charts import CHARTS_MARK, chart_sheet, chart_sheet_name, draws_loops, loop_picture
from .compare_sheets import (
    COMPARE_MARK,
    COMPARE_SHEET,
    COMPARE_TITLE,
    CompareRow,
    compare_sheet,
    compare_sheet_name,
    read_compare,
)
from .correlation import Compared, CorrelationSetup, compare_test, correlation_setup, measurement_of
from .file_writer import ResultWriter, SheetAhead, Written
from .log import LOG_HEADER, LOG_SHEET, LogLine, log_sheet, read_log
from .pictures import PictureProcess
from .plan import BookAdapter, BookUpdate, CellUpdate, SheetSpec
from .result_files import ResultFiles, result_file_paths
from .selection import choose_rows
from .settings import SETTINGS_SHEET, Settings, read_settings
from .status import status_cells, tests_sheet_layout
from .summary import (
    METRICS_HEADER,
    METRICS_SHEET,
    SUMMARY_SHEET,
    SUMMARY_TITLE,
    SummaryRow,
    metrics_sheet,
    read_summary,
    rows_of,
    summary_sheet,
)
from .target import WritebackBusyError, into_copy, locked_copy_name, new_copy, path_cells, take_lock
from .tests_table import TestsTable
from .xlsx.ahead import RenderedRows

if TYPE_CHECKING:
    from ..run.pool import TestOutcome

__all__ = ["ResultFiles", "TestReport", "WritebackBusyError", "WritebackReport", "locked_copy_name",
           "result_file_paths", "run_book", "run_workbook"]


@dataclass(frozen=True)
class TestReport:
    """One test row of a run: ``status`` ``ok`` or ``failed``, the one-line ``message`` of a failure,
    the sheets written for it and its result file."""

    __test__ = False  # not a pytest test class

    test_no: str
    row: int
    status: str
    message: str = ""
    sheets: tuple[str, ...] = ()
    result_file: Path | None = None


@dataclass(frozen=True)
class WritebackReport:
    """What a write-back did: per test a :class:`TestReport`, the file written (``None`` for a live
    Excel book), the log lines of this run and a ``note`` (e.g. the book was locked, a copy written)."""

    book: str
    tests: tuple[TestReport, ...]
    path: Path | None = None
    log: tuple[str, ...] = ()
    note: str = ""
    summary: tuple[SummaryRow, ...] = ()
    """The Summary sheet's rows as written: the K&C metrics of every test in the book, per axle."""
    report: Path | None = None
    """The PDF report written (asked for with ``report=True``), else None."""

    @property
    def failed(self) -> list[TestReport]:
        """The tests that failed."""
        return [t for t in self.tests if t.status != "ok"]


@dataclass
class _Run:
    """The state of one run: what was applied (to apply again to a copy), the log and reports."""

    book: BookAdapter
    table: TestsTable
    progress: Callable[[str], None] | None
    updates: list[BookUpdate] = field(default_factory=list)
    lines: list[LogLine] = field(default_factory=list)
    reports: list[TestReport] = field(default_factory=list)
    summary: list[SummaryRow] = field(default_factory=list)
    earlier: list[LogLine] = field(default_factory=list)
    """The Log sheet's lines from earlier runs."""
    written: Path | None = None
    """The file the results go into when it is not the book's own (``--into``)."""
    pictures: PictureProcess | None = None
    """Where the loops pictures are drawn when not in this process."""
    measurements: dict[str, tuple[Path, str]] = field(default_factory=dict)
    """Test number -> (its measurement file, the file as its row's Measurement cell names it)."""
    correlation: CorrelationSetup | None = None
    compared: list[CompareRow] = field(default_factory=list)
    """The Compare sheet's rows: earlier tests' kept, this run's replacing a test's."""
    report_wanted: bool = False
    report_path: Path | None = None
    """Where the PDF report goes when one is asked for."""
    report_tests: dict[str, object] = field(default_factory=dict)
    """Test number -> its part of the report (:class:`kcengine.report.ReportTest`), as tests finish."""
    car: tuple[object, str] | None = None
    """The car on the rig at the set-up of the run's first test (geometry, caption), for the report's cover."""
    files: ResultFiles = field(default_factory=ResultFiles)
    """The result files, written under temporary names until the book is committed."""
    own_folder: bool = False
    """The result files are in the default folder, named after the workbook written."""

    @property
    def out_folder(self) -> Path | None:
        """The folder of the workbook written: the Result file cells are relative to it."""
        return self.written.parent if self.written is not None else self.book.folder

    def apply(self, update: BookUpdate) -> None:
        self.updates.append(update)
        self.book.apply(update)

    def log(self, message: str, level: str = "info") -> None:
        self.lines.append(LogLine(_now(), level, message))
        self.book.status(message)
        if self.progress is not None:
            self.progress(message)


def _now() -> _dt.datetime:
    return _dt.datetime.now().replace(microsecond=0)


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror}"
    return " ".join(str(exc).split()) or type(exc).__name__


def _result_folder(settings: Settings, run: _Run) -> Path:
    """The folder for the result files (default: beside the workbook written, named after it), made
    and checked by writing a probe file."""
    folder = settings.result_folder
    if folder is None:
        if run.out_folder is None:
            raise TestSpecError(SETTINGS_SHEET, None, "Value", "a Result folder (the workbook has not been "
                                "saved, so the default beside it does not exist)", "a blank cell",
                                workbook=run.book.name)
        stem = run.written.stem if run.written is not None else Path(run.book.name).stem
        folder = run.out_folder / f"{stem} results"
    return writable_folder(folder, "result folder")


def _row_vehicle(run: _Run, row: int, settings: Settings) -> Path | None:
    """The row's Vehicle cell as a path (ValueError naming the cell when it is no file), else the setting's."""
    path = run.table.file(row, "vehicle", run.book.folder, "vehicle file")
    return settings.vehicle if path is None else path


@dataclass(frozen=True)
class _Sheets:
    """What a test that ran adds to the book, before its row is marked: its channel sheet, its charts
    sheet (made when taken: its picture may still be drawing) and its Summary rows."""

    channel: SheetSpec
    charts: Callable[[], SheetSpec | None]
    summary: list[SummaryRow]
    ran_at: _dt.datetime
    samples: int
    compared: Compared | None = None
    compare_problem: str = ""
    """Why the comparison with the row's measurement failed ('' when it did not, or there is none)."""


def _sheets_of(run: _Run, test: KCTest, result: KCResult) -> _Sheets:
    """The sheets of a test that ran (its channel sheet, charts sheet) and its Summary rows; its loops
    picture is started in the picture process when there is one."""
    from ..analysis.metrics import suite_metrics

    loops = loop_picture(result, test) if run.pictures is not None else None
    drawn = run.pictures.submit(loops) if loops is not None and run.pictures is not None else None

    def charts() -> SheetSpec | None:
        return chart_sheet(result, test, None if drawn is None or loops is None else PictureProcess.png(loops, drawn))

    ran_at = _now()
    channel = channel_sheet(result, test, ran_at)
    try:
        records = suite_metrics({test.test_no: result}).to_dict("records")
    except (KcrigError, ValueError, KeyError) as exc:  # a metric that cannot be had is logged, the data stays
        records = []
        run.log(f"test {test.test_no}: no metrics ({_one_line(exc)})", "warning")
    compared, problem = _compare(run, test, result, ran_at)
    if run.report_path is not None:  # what the report needs, now: the result is not kept
        from ..report.content import compared_test, report_test

        if compared is not None:
            entry = compared_test(compared.comparison, test, measurement={"source": str(compared.source),
                                                                          "sha256": compared.sha256})
        else:
            entry = report_test(result, test)
            if problem:  # the report says so: a correlation report must not pass a test off as uncompared
                entry = replace(entry, notes=(f"NOT COMPARED: {problem}", *entry.notes))
        run.report_tests[test.test_no] = entry
    return _Sheets(channel, charts, rows_of(test.test_no, records, result.vehicle_name, ran_at), ran_at,
                   len(result.time), compared, problem)


def _compare(run: _Run, test: KCTest, result: KCResult, at: _dt.datetime) -> tuple[Compared | None, str]:
    """The comparison of a test whose row names a measurement (None, '' for one that names none);
    (None, why) when the measurement cannot be read or compared: its row fails, its results stay."""
    wanted = run.measurements.get(test.test_no)
    if wanted is None or run.correlation is None:
        return None, ""
    path, shown = wanted
    try:
        return compare_test(run.correlation, test, result, path, shown, at), ""
    except (KcrigError, ValueError, OSError) as exc:
        return None, f"it ran, but its comparison with {shown} failed: {_one_line(exc)}"


def _finished(run: _Run, test: KCTest, row: int, made: _Sheets, path: Path) -> None:
    """A test that ran and whose result file is written: its sheets, its row's run columns and its
    Summary rows."""
    path = run.files.final(path)  # written under a temporary name until the book is committed
    charts = made.charts()
    sheets = (made.channel,) if charts is None else (made.channel, charts)
    if made.compared is not None:
        sheets += (made.compared.sheet,)
    run.summary = [r for r in run.summary if r.test != test.test_no]
    run.summary += made.summary
    run.compared = [r for r in run.compared if r.test != test.test_no]
    if made.compared is not None:
        run.compared += made.compared.rows
    # A comparison that failed fails the row (the user asked for it), the run's own sheets stay.
    status = "failed" if made.compare_problem else "ok"
    update = BookUpdate(sheets=sheets).merged(
        status_cells(run.table, row, status, made.ran_at, path, made.compare_problem, run.out_folder))
    run.apply(update)
    run.reports.append(TestReport(test.test_no, row, status, made.compare_problem, tuple(s.name for s in sheets),
                                  path))
    if made.compare_problem:
        run.log(f"test {test.test_no}: failed: {made.compare_problem}", "error")
    else:
        done = f", compared with {run.measurements[test.test_no][1]}" if made.compared is not None else ""
        run.log(f"test {test.test_no} {test.name}: ok, {made.samples} samples -> {path}{done}")


def _rebased_paths(run: _Run, settings_rows: list[list[object]] | None) -> BookUpdate:
    """A copy written to another folder (``--into``): its relative paths (the Settings sheet's vehicle,
    FMU and result folder, each row's Vehicle cell) rewritten to name the same files from there, so
    that the copy runs again as it is."""
    cells = path_cells(run.table, settings_rows, run.book.folder, run.out_folder)
    if cells:
        run.log(f"{len(cells)} relative path(s) rewritten for the copy's folder {run.out_folder}")
    return BookUpdate(cells=tuple(cells))


def _failed(run: _Run, test_no: str, row: int, message: str) -> None:
    # An earlier run's metrics of this test would read as this run's: the Summary drops them (its
    # channel sheets stay, the row's status says the last run failed).
    run.summary = [r for r in run.summary if r.test != test_no]
    run.compared = [r for r in run.compared if r.test != test_no]
    run.report_tests.pop(test_no, None)
    run.apply(status_cells(run.table, row, "failed", _now(), None, message, run.out_folder))
    run.reports.append(TestReport(test_no, row, "failed", message))
    run.log(f"test {test_no}: failed: {message}", "error")


class _OneBehind:
    """The test whose row waits while the next one runs: its result file (written in a thread, or by
    a worker) and its loops picture (drawn in the picture process) are taken when the next test is
    in, so that neither holds up the flow; its row is marked then (failed when its file could not be
    written)."""

    def __init__(self, run: _Run, items: list[tuple[KCTest, int, Path]], done: set[int]) -> None:
        self.run, self.items, self.done = run, items, done
        self.held: tuple[int, Future[Written] | Written, _Sheets] | None = None

    def hold(self, k: int, written: Future[Written] | Written, made: _Sheets) -> None:
        """Settle the test held, hold test ``k`` (its file, and its channel rows if rendered ahead)."""
        self.settle()
        self.held = (k, written, made)

    def settle(self) -> None:
        """Mark the held test's row (ok, or failed when its file could not be written)."""
        if self.held is None:
            return
        k, written, made = self.held
        self.held = None
        test, row, _ = self.items[k]
        try:
            path, rendered = written.result() if isinstance(written, Future) else written
            if rendered is not None:
                self.run.book.add_rendered(made.channel.name, rendered)  # type: ignore[attr-defined]
            _finished(self.run, test, row, made, path or self.items[k][2])
        except Exception as exc:  # a writer's error of any kind (e.g. ValueError from a format) fails this row only
            _failed(self.run, test.test_no, row, _one_line(exc))
        self.done.add(k)

    def fail(self, k: int, message: str) -> None:
        """Test ``k`` failed: the held one settled first, so that the rows are marked in order."""
        self.settle()
        test, row, _ = self.items[k]
        _failed(self.run, test.test_no, row, message)
        self.done.add(k)


def _sheet_ahead(run: _Run, items: list[tuple[KCTest, int, Path]]) -> SheetAhead | None:
    """The job that renders a group's channel rows ahead of the commit (:mod:`.file_writer`), when the
    book takes them (an ``.xlsx`` file: :meth:`~.xlsx.XlsxBook.render_ahead`); its spool files are
    named after the group's first row, so that groups do not share names."""
    render_ahead = getattr(run.book, "render_ahead", None)
    target = render_ahead((TIME_FORMAT, VALUE_FORMAT)) if render_ahead is not None and items else None
    return None if target is None else SheetAhead(target, str(items[0][1]))


def _run_group(run: _Run, items: list[tuple[KCTest, int, Path]], fmu: Path | None, vehicle: Path | None,
               jobs: int | None) -> None:
    """Run tests that share a vehicle: in this process for one job, else in a pool of workers."""
    from ..run.pool import default_jobs, run_tests

    n = min(jobs or default_jobs(), len(items))
    done: set[int] = set()
    behind = _OneBehind(run, items, done)
    ahead = _sheet_ahead(run, items)
    try:
        if n <= 1:
            from ..run.rig import VirtualKCTestRig, run_test

            # A test's file is written while its sheets are made and the next test runs.
            with VirtualKCTestRig(fmu, vehicle=vehicle) as rig, ResultWriter(ahead) as writer:
                for k, (test, _, path) in enumerate(items):
                    interrupts.check()
                    run.log(f"[{k + 1}/{len(items)}] running test {test.test_no} {test.name}")
                    try:
                        result = run_test(rig, test)
                    except (KcrigError, OSError) as exc:
                        behind.fail(k, _one_line(exc))
                        continue
                    written = writer.submit(result, path, test, k)
                    behind.hold(k, written, _sheets_of(run, test, result))
                behind.settle()
            return

        waiting: dict[int, TestOutcome] = {}
        taken: list[int] = []

        def arrived(outcome: TestOutcome, finished: int, total: int) -> None:
            # Taken in row order (a test finishing early waits for those above it), so that the sheets
            # are in the order of the rows whichever worker is quicker.
            interrupts.check()
            waiting[outcome.index] = outcome
            while len(taken) in waiting:
                k = len(taken)
                ready = waiting.pop(k)
                taken.append(k)
                test, _, path = items[k]
                if ready.ok:
                    rendered = ready.extra if isinstance(ready.extra, RenderedRows) else None
                    behind.hold(k, (ready.path or path, rendered), _sheets_of(run, test, ready.result))
                else:
                    behind.fail(k, ready.message)

        run.log(f"running {len(items)} tests in {n} worker processes")
        run_tests([t for t, _, _ in items], n, fmu_path=fmu, vehicle=vehicle, paths=[p for _, _, p in items],
                  keep_results=True, progress=arrived, save=ahead)
        behind.settle()
    except (KcrigError, OSError) as exc:  # the rig or pool could not start (a bad FMU or vehicle file)
        behind.settle()
        message = _one_line(exc)
        for k, (test, row, _) in enumerate(items):
            if k not in done:
                _failed(run, test.test_no, row, message)


_PICTURE_PROCESS_FROM = 4
"""The loops pictures from which a run draws them in a process of their own (:mod:`.pictures`)."""

CAR_SHEET = "Car on rig"
CAR_TITLE = "The car on the rig"
_OWN_SHEETS = {SUMMARY_SHEET: (SUMMARY_TITLE,), METRICS_SHEET: METRICS_HEADER, LOG_SHEET: LOG_HEADER,
               COMPARE_SHEET: (COMPARE_TITLE,), CAR_SHEET: (CAR_TITLE,)}
"""The sheets the flow rewrites whole, by the first cells that tell it wrote them."""


def _own_sheets(book: BookAdapter, names: list[str]) -> dict[str, list[list[object]]]:
    """The values of the Summary, Metrics and Log sheets the book has; a sheet of that name the flow
    did not write (the user's own) is an error, so that it is never replaced."""
    values = {}
    for name, first in _OWN_SHEETS.items():
        actual = _existing(names, name)
        if actual is None:
            continue
        rows = book.read_values(actual)
        head = tuple(rows[0][: len(first)]) if rows else ()
        if head != first or actual != name:
            raise KcrigError(f"workbook '{book.name}': sheet '{actual}' was not written by kcrig (its first row "
                             f"is not {' | '.join(first)}); kcrig writes its {name} sheet there (Excel takes "
                             "sheet names without regard to case), so rename that sheet and run again")
        values[name] = rows
    return values


_SHEET_NAME_MAX = 31
"""Excel's longest sheet name."""


def _existing(names: list[str], name: str) -> str | None:
    """The book's sheet that Excel takes for ``name`` (sheet names compare without regard to case)."""
    key = name.casefold()
    return next((n for n in names if n.casefold() == key), None)


def _written_by_kcrig(book: BookAdapter, sheet: str, marks: dict[str, str], test_no: str) -> bool:
    """Whether the book's test sheet ``sheet`` is kcrig's: it carries kcrig's mark; a sheet without
    marks (a book written before kcrig marked its sheets) counts when its first cells are those kcrig
    writes: column A of rows 2-5 of a channel sheet, or the title of the test's charts sheet in A1."""
    if sheet in marks:
        return marks[sheet] in (CHANNEL_MARK, CHARTS_MARK, COMPARE_MARK)
    rows = book.read_values(sheet, rows=5)
    column_a = tuple(r[0] if r else None for r in rows[1:5])
    title = rows[0][0] if rows and rows[0] else None
    return column_a == HEADER or (isinstance(title, str) and title.startswith(f"Test {test_no}: ")
                                  and "standard plots" in title)


def _sheet_problem(book: BookAdapter, names: list[str], marks: dict[str, str], test_no: str) -> str:
    """Why this test's sheets cannot be written ('' if they can): a name longer than Excel allows, a
    sheet of the user's with the same name in another case (it would be taken for kcrig's), or a
    sheet of that name that kcrig did not write (the user's own, kept)."""
    for name in (sheet_name(test_no), chart_sheet_name(test_no), compare_sheet_name(test_no)):
        if len(name) > _SHEET_NAME_MAX:
            return (f"its sheet name '{name}' has {len(name)} characters, more than Excel's {_SHEET_NAME_MAX}; "
                    "use a shorter test number")
        actual = _existing(names, name)
        if actual is not None and actual != name:
            return (f"the workbook's sheet '{actual}' has the name kcrig writes this test's results to ('{name}') "
                    "in another case; rename that sheet")
        if actual is not None and not _written_by_kcrig(book, actual, marks, test_no):
            return (f"the workbook's sheet '{actual}' was not written by kcrig (it has neither kcrig's mark nor "
                    "the header of a kcrig results sheet) and kcrig writes this test's results there; the sheet "
                    "was kept: rename it and run again")
    return ""


def _stale_charts(run: _Run, names: list[str]) -> BookUpdate:
    """The charts sheets of tests that ran and drew none this time (e.g. their type changed), and the
    compare sheets of tests that ran without a measurement this time: removed, so that no chart of an
    earlier run stands beside this run's data."""
    gone = []
    for report in run.reports:
        if not report.sheets:  # failed before its sheets were made: they stay as the last run left them
            continue
        compared = "its comparison failed" if report.test_no in run.measurements else "no measurement"
        for name, what in ((chart_sheet_name(report.test_no), "no charts"),
                           (compare_sheet_name(report.test_no), compared)):
            # An old compare sheet's charts would draw this run's channel sheet against an old measurement.
            if name not in report.sheets and _existing(names, name) is not None:
                gone.append(name)
                run.log(f"test {report.test_no}: {what} this time; the old sheet '{name}' removed")
    return BookUpdate(removed=tuple(gone))


def _place_files(run: _Run) -> None:
    """The result files put over their final names (the book is committed next); a test whose file
    cannot be put in place fails its row."""
    for final, problem in run.files.place():
        report = next((r for r in run.reports if r.result_file == final), None)
        if report is not None:
            run.reports.remove(report)
            _failed(run, report.test_no, report.row, problem)


def _run(
    book: BookAdapter,
    tests: Sequence[str] | None,
    use_selection: bool,
    jobs: int | None,
    progress: Callable[[str], None] | None,
    written: Path | None = None,
    report: bool = False,
) -> _Run:
    """Everything but the commit; ``written``: the file the results go into when not the book's own;
    ``report``: gather what the PDF report needs as tests finish."""
    names = book.sheet_names()
    if TESTS_SHEET not in names:
        raise TestSpecError(None, None, None, f"a sheet named '{TESTS_SHEET}'",
                            "sheets " + ", ".join(repr(s) for s in names), workbook=book.name)
    table = TestsTable(book.read_values(TESTS_SHEET), book.name)
    run = _Run(book, table, progress, written=written, report_wanted=report)
    try:
        return _run_rows(run, names, tests, use_selection, jobs)
    except BaseException:
        run.files.restore()  # the book stays as it was: so do the result files beside it
        raise


def _run_rows(run: _Run, names: list[str], tests: Sequence[str] | None, use_selection: bool,
              jobs: int | None) -> _Run:
    """:func:`_run` once the Tests sheet is read: everything up to the commit."""
    book, table = run.book, run.table
    run.log(f"kcrig write-back into {book.name}")
    settings_rows = book.read_values(SETTINGS_SHEET) if SETTINGS_SHEET in names else None
    settings = read_settings(settings_rows, book.folder, book.name)
    if settings.defaults_used:
        run.log("settings left at their defaults: " + ", ".join(settings.defaults_used)
                + ("" if SETTINGS_SHEET in names else " (the workbook has no Settings sheet)"))
    chosen = choose_rows(table, tests, book.selected_rows(TESTS_SHEET) if use_selection else (), use_selection)
    folder = _result_folder(settings, run)
    run.own_folder = settings.result_folder is None
    own = _own_sheets(book, names)
    marks = book.sheet_marks()
    run.summary = read_summary(own.get(SUMMARY_SHEET))
    run.compared = read_compare(own.get(COMPARE_SHEET))
    run.earlier = read_log(own.get(LOG_SHEET))
    if run.report_wanted:
        run.report_path = settings.report or _default_report(run)
        if run.report_path is None:
            run.log("no report: the workbook has not been saved, so it has no folder; name a Report file "
                    "on the Settings sheet", "warning")

    groups: dict[Path | None, list[tuple[KCTest, int, Path]]] = {}
    layout = tests_sheet_layout(table)
    bad: list[tuple[str, int, str]] = []
    for number, row in chosen:
        try:
            test = table.sheet.test(row)
            vehicle = _row_vehicle(run, row, settings)
        except (TestSpecError, ValueError) as exc:
            bad.append((number, row, _one_line(exc)))
            continue
        problem = _sheet_problem(book, names, marks, test.test_no)
        if not problem:
            try:
                measurement = measurement_of(table, row, book.folder)
            except ValueError as exc:
                problem = _one_line(exc)
            else:
                if measurement is not None:
                    run.measurements[test.test_no] = (measurement, str(table.value(row, "measurement")).strip())
        if problem:
            bad.append((number, row, problem))
            continue
        final, temporary = result_file_paths(folder, test.test_no, settings.result_format)
        if final.exists() and not final.is_file():
            bad.append((number, row, f"its result file {final} is not a file (a folder?); move it away"))
            continue
        path = run.files.add(final, temporary)
        groups.setdefault(vehicle, []).append((test, row, path))
        layout = layout.merged(status_cells(table, row, "running", folder=run.out_folder))
    run.apply(layout.merged(_rebased_paths(run, settings_rows)))
    if run.measurements:
        run.correlation = correlation_setup(book, names, settings.channel_map, settings.measurement_sampling)
        for line in run.correlation.said:
            run.log(line)
    for number, row, message in bad:
        _failed(run, number, row, message)
    # The pictures get a process of their own when the run leaves a CPU free for it (a serial run
    # on two cores: measured 8.8 -> 7.0 s for the suite); with a worker per CPU it would only take
    # their time, and a few pictures cost less than its start.
    from ..run.processes import default_jobs

    loops = sum(draws_loops(t) for items in groups.values() for t, _, _ in items)
    chosen_jobs = jobs if jobs is not None else settings.jobs
    busy = min(chosen_jobs or default_jobs(), max(1, sum(len(items) for items in groups.values())))
    with PictureProcess() as pictures:
        if loops >= _PICTURE_PROCESS_FROM and busy < default_jobs():
            run.pictures = pictures
            pictures.start()  # it imports matplotlib while the first tests run
        for vehicle, items in groups.items():
            if len(groups) > 1 or vehicle is not None:
                run.log(f"vehicle {vehicle or '(the FMU example)'}: tests {', '.join(t.test_no for t, _, _ in items)}")
            _run_group(run, items, settings.fmu, vehicle, jobs if jobs is not None else settings.jobs)
        run.pictures = None
    if run.report_path is not None and groups:
        vehicle, items = next(iter(groups.items()))
        car = _car_sheet(run, settings.fmu, vehicle, items[0][0])
        if car is not None:
            run.apply(BookUpdate(sheets=(car,)))
    run.apply(_stale_charts(run, names))
    _place_files(run)
    order = {number: k for k, (number, _) in enumerate(chosen)}
    run.reports.sort(key=lambda r: order.get(r.test_no, len(order)))
    failed = sum(r.status != "ok" for r in run.reports)
    run.log(f"{len(run.reports) - failed} of {len(run.reports)} tests ok" + (f", {failed} failed" if failed else ""),
            "error" if failed else "info")
    sheets = [summary_sheet(run.summary), metrics_sheet()]
    if run.compared or COMPARE_SHEET in own:
        sheets.append(compare_sheet(run.compared))
    run.apply(BookUpdate(sheets=(*sheets, log_sheet([*run.earlier, *run.lines]))))
    return run


def _default_report(run: _Run) -> Path | None:
    """The report's default path: ``<book> report.pdf`` beside the workbook written (None for a book
    never saved: the Settings sheet must then name one)."""
    if run.out_folder is None:
        return None
    stem = run.written.stem if run.written is not None else Path(run.book.name).stem
    return run.out_folder / f"{stem} report.pdf"


def _car_sheet(run: _Run, fmu: Path | None, vehicle: Path | None, test: KCTest) -> SheetSpec | None:
    """The car on the rig for the report's cover and the book's "Car on rig" sheet: the run's first
    test run once more recording its geometry (the write-back's runs record the default channels),
    its set-up drawn (front, side, top and 3-D views). None, and a Log line, when that run fails."""
    import struct

    from ..run.rig import VirtualKCTestRig
    from ..view.draw import caption_of
    from ..view.files import picture_png
    from ..view.geometry import car_geometry
    from .plan import Cells, PageSetup, Picture

    try:
        with VirtualKCTestRig(fmu, vehicle=vehicle, geometry=True) as rig:
            result = rig.run(test)
        geometry = car_geometry(result)
        png = picture_png(result)
    except (KcrigError, OSError) as exc:
        run.log(f"no picture of the car on the rig: {_one_line(exc)}", "warning")
        return None
    caption = caption_of(result, geometry, 1.0)
    run.car = (geometry, caption)
    width, height = struct.unpack(">II", png[16:24])  # the PNG's IHDR
    return SheetSpec(
        name=CAR_SHEET,
        blocks=(Cells(1, 1, [[CAR_TITLE]], styles=["title"]),
                Cells(2, 1, [[f"{caption}: front, side, top and 3-D views (hardpoints where the vehicle file puts "
                              "them, moved by each body's pose at the set-up)"]], styles=["note"])),
        pictures=(Picture(png, 4, 1, width, height, f"The car on the rig: {caption}"),),
        page=PageSetup(landscape=True, fit_width=1, fit_height=1, header_text=CAR_TITLE),
        tab_color="A5A5A5",
    )


def _with_car(run: _Run, first: object) -> object:
    """The report's first test with the car on the rig (:func:`_car_sheet`) for the cover."""
    if run.car is None or getattr(first, "car", None) is not None:
        return first
    geometry, caption = run.car
    return replace(first, car=geometry, car_caption=caption)  # type: ignore[type-var]


def _write_report(run: _Run) -> Path | None:
    """The PDF report of the tests that ran, in row order, when one was asked for; written after the
    book, so that it shows what the book holds."""
    if run.report_path is None or not run.report_tests:
        return None
    from ..report.pdf import write_report

    order = [r.test_no for r in run.reports if r.test_no in run.report_tests]
    tests = [run.report_tests[n] for n in order]
    try:
        tests[0] = _with_car(run, tests[0])
        path = write_report(tests, run.report_path)  # type: ignore[arg-type]
    except (KcrigError, OSError, ValueError) as exc:  # the book is written: say so, keep it
        run.log(f"no report: {_one_line(exc)}", "error")
        return None
    run.log(f"report: {len(order)} tests -> {path}")
    return path


def _settle_files(run: _Run, book: object) -> None:
    """After an error or interrupt at the commit: the result files put back as they were, unless the
    new book is in place already (an interrupt after it), when the files must stay with it."""
    if getattr(book, "committed", False):
        run.files.keep()
    else:
        run.files.restore()


def _report(run: _Run, path: Path | None, note: str = "", report: Path | None = None) -> WritebackReport:
    return WritebackReport(run.book.name, tuple(run.reports), path,
                           tuple(f"{x.time:%Y-%m-%d %H:%M:%S} {x.level}: {x.message}" for x in run.lines), note,
                           tuple(run.summary), report)


def run_book(
    book: BookAdapter,
    *,
    tests: Sequence[str] | None = None,
    use_selection: bool = False,
    jobs: int | None = None,
    progress: Callable[[str], None] | None = None,
    report: bool = False,
) -> WritebackReport:
    """Run the chosen test rows of ``book`` and write their results into it.

    Rows: ``tests`` (test numbers), else with ``use_selection`` the rows selected in the book, else
    those marked in the Run column, else all. ``jobs``: worker processes (default: the Settings
    sheet's Jobs, else auto). ``progress`` gets each log line as it happens. ``report``: also write the
    printed PDF report of the tests run (the Settings sheet's Report file, else ``<book> report.pdf``
    beside it), after the book. Errors of the run as a whole (:class:`~kcengine.errors.KcrigError`)
    are raised after :meth:`~BookAdapter.abandon`.
    """
    run: _Run | None = None
    try:
        run = _run(book, tests, use_selection, jobs, progress, report=report)
        interrupts.check()  # a Ctrl-C Python lost during the run: the book is not written
        path = book.commit()
    except BaseException:
        book.abandon()
        if run is not None:
            _settle_files(run, book)
        raise
    finally:
        book.status("")
    run.files.keep()
    return _report(run, path, report=_write_report(run))


def _files_for_copy(run: _Run, copy: Path) -> BookUpdate:
    """A book locked only at the end of its run, its results going to a new copy: the result files, when
    in the book's own default folder (which the book's Result file cells name), go to the copy's own
    (``<copy stem> results``), and the copy's cells name them there; the book's files are put back."""
    if not run.own_folder:
        return BookUpdate()
    folder = writable_folder(copy.parent / f"{copy.stem} results", "result folder")
    moved = run.files.move(folder)
    col = run.table.columns["result_file"]
    cells = []
    for k, report in enumerate(run.reports):
        new = moved.get(report.result_file) if report.result_file is not None else None
        if new is not None:
            run.reports[k] = replace(report, result_file=new)
            cells.append(CellUpdate(TESTS_SHEET, report.row, col, os.path.relpath(new, copy.parent)))
    if moved:
        run.log(f"the result files moved to the copy's folder {folder}, the book's own left as they were")
    return BookUpdate(cells=tuple(cells))


def _check_target(source: Path, target: Path) -> None:
    """``--into``: a file (not a folder) of the source's kind (.xlsx or, with macros, .xlsm), so that the
    run is not lost at its end and Excel opens the copy; checked before any test runs."""
    if target.is_dir():
        raise KcrigError(f"--into {target}: is a folder; give the workbook file to write, e.g. {target / source.name}")
    if target.suffix.lower() != source.suffix.lower():
        raise KcrigError(f"--into {target}: the copy of {source.name} must end in '{source.suffix.lower()}' as the "
                         f"workbook does (Excel refuses a {source.suffix.lower()} book under another extension)")


def run_workbook(
    path: str | os.PathLike[str],
    *,
    into: str | os.PathLike[str] | None = None,
    tests: Sequence[str] | None = None,
    jobs: int | None = None,
    progress: Callable[[str], None] | None = None,
    report: bool = False,
) -> WritebackReport:
    """:func:`run_book` on the ``.xlsx`` file ``path`` (headless); the results into ``into`` if given,
    the original then left as it is; ``report`` as for :func:`run_book`.

    The file written is locked for the run: a second run into it while this one goes raises
    :class:`WritebackBusyError`. A file that is locked otherwise (open in Excel or LibreOffice,
    read-only) gets its results into a copy beside it (:func:`locked_copy_name`): its results copy
    when that exists, is not open and has the book's Tests and Settings (the copy then keeps its
    earlier runs), else the next numbered copy. The report's ``note`` says which. A book that becomes
    locked while the run goes gets its results into a new copy at the end. The result files are put
    in place only when the workbook is written, so that they agree with it after a failure too.
    """
    from ..errors import WorkbookLockedError
    from .xlsx import XlsxBook, lock_reason

    source = Path(path)
    target = Path(into) if into is not None else None
    if target is not None:
        _check_target(source, target)
        target.parent.mkdir(parents=True, exist_ok=True)
    wanted = target or source
    with ExitStack() as locks:
        take_lock(wanted, locks)
        reason = lock_reason(wanted)
        if reason:
            book, written, note = into_copy(source, wanted, reason, locks)
        else:
            book, written, note = XlsxBook(source, into=target), target, ""
        try:
            run = _run(book, tests, False, jobs, progress, written, report)
        except BaseException:
            book.abandon()
            raise
        try:
            if note:
                run.log(note, "warning")
                book.apply(BookUpdate(sheets=(log_sheet([*run.earlier, *run.lines]),)))
            interrupts.check()  # a Ctrl-C Python lost during the run: the book is not written
            out = book.commit()
        except WorkbookLockedError as exc:
            # Locked since the run began (opened in Excel meanwhile): a new copy of what this run read.
            book.abandon()
            try:
                copy = new_copy(wanted, locks)
            except BaseException:
                run.files.restore()
                raise
            note = f"{_one_line(exc)}; the results were written to {copy} instead"
            run.log(note, "warning")
            other = XlsxBook(book.path, into=copy)
            try:
                for update in run.updates:
                    other.apply(update)
                other.apply(_files_for_copy(run, copy))
                other.apply(BookUpdate(sheets=(log_sheet([*run.earlier, *run.lines]),)))
                interrupts.check()
                out = other.commit()
            except BaseException:
                other.abandon()
                _settle_files(run, other)
                raise
        except BaseException:
            book.abandon()
            _settle_files(run, book)
            raise
        run.files.keep()
        return _report(run, out, note, _write_report(run))
