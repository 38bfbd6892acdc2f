"""The workbook's Tune sheet: the fit it defines (:func:`kcengine.design.tune`), the ``Tune results`` sheet
written back and the tuned vehicle file written.

The Tune sheet (``Tune``) holds settings as label / value rows in columns A and B:

===================  ===========================================================================
Vehicle file         the base car (blank: the Settings sheet's; a path relative to the book allowed)
Output vehicle file  the tuned car to write (required; never the base's own file)
Jobs                 worker processes for the Jacobian's variants (blank: 1)
===================  ===========================================================================

then tables, each a header row and a row per entry below it, to the first blank row:

- ``Key | Lower | Upper | Scale``: the parameters fitted (as the DOE sheet's);
- ``Test | Measurement | Channels``: a measured file of a test (read with the Settings sheet's channel
  map, or the book's Channel map sheet; a path relative to the book allowed) and the channels it fits,
  a comma list (``FL toe, FL camber``); each lined up with a run of the base car by the test's
  excitation (:func:`kcengine.design.aligned`);
- ``Test | Metric | Location | Value | Tolerance``: target K&C metrics (tolerance blank: 1).

At least one fit or target is needed. The ``Tune results`` sheet (the fitted values, what the data
cannot pin down, the residuals by test and item, the parameters' correlations) is written as the
write-back writes its sheets; the tuned car goes to the Output vehicle file, the base's file untouched.
:func:`tune_book` works on any book adapter (a file, or the live book of the ribbon's Tune button);
:func:`run_tune_sheet` on a file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..design.parameters import DesignParameter, DesignParameterError
from ..design.tuning import check_output
from ..errors import KcrigError
from ..spec.layout import TESTS_SHEET, TestSpecError
from ..spec.workbook import normalise_test_no
from .doe_sheet import cell_at, label_of, parameter_table
from .plan import BookAdapter, BookUpdate, Cells, CellValue, PageSetup, SheetSpec
from .settings import SETTINGS_SHEET, read_settings, resolve_path

if TYPE_CHECKING:
    from ..design.tuning import TuneResult

__all__ = ["TUNE_RESULTS_SHEET", "TUNE_SHEET", "FitRow", "TargetRow", "TuneSheet", "read_tune_sheet",
           "run_tune_sheet", "tune_book", "tune_results_sheet"]

TUNE_SHEET = "Tune"
TUNE_RESULTS_SHEET = "Tune results"
_LABELS = ("vehicle file", "output vehicle file", "jobs")


@dataclass(frozen=True)
class FitRow:
    """A row of the fit table: the test, the measured file, the channels; ``row``: its 1-based row."""

    test: str
    measurement: Path
    channels: tuple[str, ...]
    row: int


@dataclass(frozen=True)
class TargetRow:
    """A row of the target table: a metric of a test at a location, the value wanted and its tolerance."""

    test: str
    metric: str
    location: str
    value: float
    tolerance: float
    row: int


@dataclass(frozen=True)
class TuneSheet:
    """The Tune sheet read. ``vehicle``: None for the Settings sheet's; ``output_row``: the Output
    vehicle file's row (1-based), for errors about it found later."""

    vehicle: Path | None
    output: Path
    output_row: int
    jobs: int
    parameters: tuple[DesignParameter, ...]
    fits: tuple[FitRow, ...]
    targets: tuple[TargetRow, ...]


def read_tune_sheet(rows: Sequence[Sequence[CellValue]], book: str, folder: Path | None,
                    test_numbers: Sequence[str]) -> TuneSheet:
    """The fit the Tune sheet's values define; :class:`~kcengine.spec.layout.TestSpecError` naming the
    cell when one cannot be used. ``test_numbers``: the tests of the book's Tests sheet."""

    def fail(r: int, col: str, expected: str, got: CellValue) -> TestSpecError:
        return TestSpecError(TUNE_SHEET, r + 1, col, expected, repr(got), workbook=book, cell=f"{col}{r + 1}")

    found: dict[str, tuple[int, CellValue]] = {}
    params_at = fits_at = targets_at = None
    for r in range(len(rows)):
        label = label_of(cell_at(rows, r, 0))
        second = label_of(cell_at(rows, r, 1))
        if label in _LABELS:
            found.setdefault(label, (r, cell_at(rows, r, 1)))
        elif label == "key" and params_at is None:
            params_at = r
        elif label == "test" and second == "measurement" and fits_at is None:
            fits_at = r
        elif label == "test" and second == "metric" and targets_at is None:
            targets_at = r

    def path_of(label: str) -> tuple[int | None, Path | None]:
        r, raw = found.get(label, (None, None))
        if r is None or raw in (None, "") or (isinstance(raw, str) and not raw.strip()):
            return r, None
        try:
            return r, resolve_path(str(raw).strip(), folder, label)
        except ValueError as exc:
            raise fail(r, "B", f"a {label} path", raw) from exc

    _, vehicle = path_of("vehicle file")
    out_row, output = path_of("output vehicle file")
    if output is None:
        raise TestSpecError(TUNE_SHEET, None if out_row is None else out_row + 1, "B",
                            "a row 'Output vehicle file' naming the tuned car's file to write (never the base's)",
                            "none", workbook=book, cell=None if out_row is None else f"B{out_row + 1}")
    jobs_row, jobs_raw = found.get("jobs", (None, None))
    jobs = 1
    if jobs_raw not in (None, ""):
        if isinstance(jobs_raw, bool) or not isinstance(jobs_raw, (int, float)) or jobs_raw != int(jobs_raw) \
                or jobs_raw < 1:
            raise fail(jobs_row, "B", "a whole number >= 1 (blank: 1)", jobs_raw)  # type: ignore[arg-type]
        jobs = int(jobs_raw)
    if params_at is None:
        raise TestSpecError(TUNE_SHEET, None, "A", "a header row 'Key | Lower | Upper | Scale' above the parameters",
                            "none", workbook=book)
    parameters = parameter_table(rows, params_at, fail)
    known = set(test_numbers)

    def test_of(r: int) -> str:
        raw = cell_at(rows, r, 0)
        number = normalise_test_no(raw) if raw is not None else ""
        if number not in known:
            raise TestSpecError(TUNE_SHEET, r + 1, "A", "one of the test numbers of the Tests sheet: "
                                + ", ".join(test_numbers), repr(raw), workbook=book, cell=f"A{r + 1}",
                                choices=tuple(test_numbers))
        return number

    fits = []
    for r in _table_rows(rows, fits_at, 3):
        test = test_of(r)
        raw = cell_at(rows, r, 1)
        if raw in (None, "") or (isinstance(raw, str) and not raw.strip()):
            raise fail(r, "B", "the measured file of the test", raw)
        try:
            file = resolve_path(str(raw).strip(), folder, "measurement")
        except ValueError as exc:
            raise fail(r, "B", "a measurement file path", raw) from exc
        if not file.is_file():
            raise fail(r, "B", f"an existing measurement file ({file} is not one)", raw)
        channels = tuple(c.strip() for c in str(cell_at(rows, r, 2) or "").split(",") if c.strip())
        if not channels:
            raise fail(r, "C", "the channels fitted, a comma list (e.g. FL toe, FL camber)", cell_at(rows, r, 2))
        fits.append(FitRow(test, file, channels, r + 1))
    targets = []
    for r in _table_rows(rows, targets_at, 5):
        test = test_of(r)
        metric, location = (str(cell_at(rows, r, c) or "").strip() for c in (1, 2))
        if not metric:
            raise fail(r, "B", "a K&C metric's name (e.g. bump steer)", cell_at(rows, r, 1))
        if not location:
            raise fail(r, "C", "the metric's location (e.g. FL, front)", cell_at(rows, r, 2))
        numbers = []
        for c, col, what, blank in ((3, "D", "the value wanted, a number", None),
                                    (4, "E", "a tolerance > 0 (blank: 1)", 1.0)):
            value = cell_at(rows, r, c)
            if value in (None, "") and blank is not None:
                value = blank
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or (c == 4 and value <= 0):
                raise fail(r, col, what, value)
            numbers.append(float(value))
        targets.append(TargetRow(test, metric, location, numbers[0], numbers[1], r + 1))
    if not fits and not targets:
        raise TestSpecError(TUNE_SHEET, None, "A", "a table 'Test | Measurement | Channels' or 'Test | Metric | "
                            "Location | Value | Tolerance' with at least one row: something to fit to", "none",
                            workbook=book)
    return TuneSheet(vehicle, output, out_row + 1, jobs, tuple(parameters), tuple(fits),  # type: ignore[operator]
                     tuple(targets))


def _table_rows(rows: Sequence[Sequence[CellValue]], header: int | None, width: int) -> list[int]:
    """The 0-based rows of the table below ``header`` (None: no table), to the first blank row."""
    if header is None:
        return []
    out = []
    for r in range(header + 1, len(rows)):
        if all(cell_at(rows, r, c) in (None, "") for c in range(width)):
            break
        out.append(r)
    return out


def tune_results_sheet(found: TuneResult, sheet: TuneSheet, source: str) -> SheetSpec:
    """The ``Tune results`` sheet: a title and what ran, then the fitted parameters (start, fitted,
    standard error, 95 % interval, unit), what the data cannot pin down, the residuals by test and item
    (root mean square of the scaled residuals, at the start and at the fit) and the correlation matrix."""
    keys = [p.key for p in found.parameters]
    blocks: list[Cells] = [Cells(1, 1, [["Tune: results"]], styles=["title"])]
    note = (f"{found.message}; {found.evaluations} runs of {found.base.name} ({Path(found.base.path).name}); "
            f"cost {found.cost:.6g}; tuned car -> {sheet.output}; from sheet {source}")
    blocks.append(Cells(2, 1, [[note]], styles=["note"]))
    table = found.table()
    row = 4
    blocks.append(Cells(row, 1, [["Parameter", "Unit", "Start", "Fitted", "Sigma", "Lower 95%", "Upper 95%"]],
                        styles=["header"]))
    body: list[list[CellValue]] = [[r.parameter, r.unit, *(_number(getattr(r, c)) for c in ("start", "fitted", "sigma"))]
                                   + [_number(r["lower 95%"]), _number(r["upper 95%"])] for _, r in table.iterrows()]
    blocks.append(Cells(row + 1, 1, body, number_format="0.0000"))
    row += len(body) + 2
    blocks.append(Cells(row, 1, [["Not pinned down by the data"]], styles=["header"]))
    lines = found.unidentifiable or ["none: the data pin every parameter down"]
    blocks.append(Cells(row + 1, 1, [[line] for line in lines]))
    row += len(lines) + 2
    blocks.append(Cells(row, 1, [["Test", "Item", "RMS start", "RMS fitted"]], styles=["header"]))
    residuals = [[str(r.test), str(r.item), _number(r.start), _number(r.fitted)] for r in found.residuals.itertuples()]
    blocks.append(Cells(row + 1, 1, residuals, number_format="0.000000"))
    row += len(residuals) + 2
    blocks.append(Cells(row, 1, [["Correlation", *keys]], styles=["header"]))
    matrix = [[k, *(_number(found.correlation[i, j]) for j in range(len(keys)))] for i, k in enumerate(keys)]
    blocks.append(Cells(row + 1, 1, matrix, number_format="0.000"))
    return SheetSpec(
        name=TUNE_RESULTS_SHEET, blocks=tuple(blocks), column_widths={1: 44, 2: 18}, default_width=14,
        page=PageSetup(landscape=True, fit_width=1, fit_height=0), mark="kcrig Tune results",
    )


def _number(x: object) -> float | None:
    value = float(x)  # type: ignore[arg-type]
    return value if math.isfinite(value) else None


def tune_book(book: BookAdapter, *, progress: Callable[[int, float], object] | None = None
              ) -> tuple[TuneResult, TuneSheet]:
    """Run the fit the Tune sheet of ``book`` defines and apply its ``Tune results`` sheet to ``book``
    (not committed, the tuned car not written: the caller does both); (the fit, the sheet read).
    ``progress(evaluations, cost)`` after each step; the book's status bar says the same."""
    from ..correlation.measurement import read_measurement
    from ..design.tuning import ChannelFit, MetricTarget, aligned, tune
    from ..measurement_sampling import sampling_of
    from ..run.rig import VirtualKCTestRig, run_test
    from ..spec.workbook import TestsSheet
    from ..vehicle import load_vehicle
    from .correlation import correlation_setup

    names = book.sheet_names()
    for needed in (TUNE_SHEET, TESTS_SHEET):
        if needed not in names:
            raise TestSpecError(needed, None, None, f"a sheet named '{needed}'",
                                "sheets " + ", ".join(repr(s) for s in names), workbook=book.name)
    tests_sheet = TestsSheet(book.read_values(TESTS_SHEET), book.name)
    sheet = read_tune_sheet(book.read_values(TUNE_SHEET), book.name, book.folder, list(tests_sheet.numbers))
    settings = read_settings(book.read_values(SETTINGS_SHEET) if SETTINGS_SHEET in names else None,
                             book.folder, book.name)
    vehicle = sheet.vehicle or settings.vehicle
    if vehicle is None:
        raise TestSpecError(TUNE_SHEET, None, "B", "a 'Vehicle file' row, or the Settings sheet's Vehicle file "
                            "(the base car the fit starts from)", "none", workbook=book.name)
    if sheet.output.resolve() == vehicle.resolve():
        raise TestSpecError(TUNE_SHEET, sheet.output_row, "B", "an Output vehicle file other than the base car's "
                            "(the original stays as it is)", repr(str(sheet.output)), workbook=book.name,
                            cell=f"B{sheet.output_row}")
    try:
        check_output(sheet.output, load_vehicle(vehicle), protected_files(sheet, *book_files(book)))
    except KcrigError as exc:
        raise TestSpecError(TUNE_SHEET, sheet.output_row, "B", "an Output vehicle file the fit may write (a new "
                            ".json file, or a tuned car of an earlier fit)", str(exc), workbook=book.name,
                            cell=f"B{sheet.output_row}") from None
    tests = {no: tests_sheet.test(tests_sheet.numbers[no]) for no in
             dict.fromkeys([f.test for f in sheet.fits] + [t.test for t in sheet.targets])}
    base = load_vehicle(vehicle)
    fits = []
    if sheet.fits:
        setup = correlation_setup(book, names, settings.channel_map, settings.measurement_sampling)
        with VirtualKCTestRig(settings.fmu, vehicle=base) as rig:
            simulated: dict[str, object] = {}
            for f in sheet.fits:
                test = tests[f.test]
                measured = read_measurement(f.measurement, setup.channel_map, **sampling_of(setup.sampling, test))
                have = {c.name for c in measured.result.channels}
                missing = [c for c in f.channels if c not in have]
                if missing:
                    raise TestSpecError(TUNE_SHEET, f.row, "C", "channels the measurement has: " + ", ".join(sorted(have)),
                                        ", ".join(repr(c) for c in missing), workbook=book.name, cell=f"C{f.row}")
                if f.test not in simulated:
                    simulated[f.test] = run_test(rig, test)
                fits.append(aligned(ChannelFit(test, measured.result, f.channels), simulated[f.test]))  # type: ignore[arg-type]
    targets = [MetricTarget(tests[t.test], t.metric, t.location, t.value, t.tolerance) for t in sheet.targets]

    def stepped(evaluations: int, cost: float) -> None:
        book.status(f"kcrig tune: {evaluations} runs of the car, cost {cost:.4g}")
        if progress is not None:
            progress(evaluations, cost)

    try:
        found = tune(list(sheet.parameters), base, fits=fits, targets=targets, fmu_path=settings.fmu,
                     jobs=sheet.jobs, progress=stepped)
    except DesignParameterError as exc:
        raise TestSpecError(TUNE_SHEET, None, None, "a fit the parameters and tables allow", str(exc),
                            workbook=book.name) from None
    book.apply(BookUpdate(sheets=(tune_results_sheet(found, sheet, TUNE_SHEET),)))
    return found, sheet


def book_files(book: BookAdapter) -> list[Path]:
    """The files of ``book`` a run reads or writes: the book (by its folder and name, as an open Excel
    book is known) and, for a file written into another, both."""
    files = [Path(p) for p in (getattr(book, "path", None), getattr(book, "into", None)) if p is not None]
    if book.folder is not None:
        files.append(book.folder / book.name)
    return files


def protected_files(sheet: TuneSheet, *books: Path) -> list[Path]:
    """The files a tuned car may never replace: the books the run reads and writes, the measurements."""
    return [*books, *(f.measurement for f in sheet.fits)]


def run_tune_sheet(
    path: str | os.PathLike[str],
    into: str | os.PathLike[str] | None = None,
    progress: Callable[[int, float], object] | None = None,
) -> tuple[TuneResult, Path, Path]:
    """Run the fit the Tune sheet of the book at ``path`` defines, write the tuned car to its Output
    vehicle file and the ``Tune results`` sheet into the book (or into ``into``, the book left as it
    is); (the fit, the book written, the tuned vehicle file)."""
    from .target import locked_book

    source = Path(path)
    target = Path(into) if into is not None else source
    with locked_book(source, into) as book:
        found, sheet = tune_book(book, progress=progress)
        # The car first: it is what the fit is for, and a new file of its own; the book's sheet
        # reports where it went.
        car = found.save_vehicle(sheet.output, protect=protected_files(sheet, source, target))
        return found, book.commit(), car
