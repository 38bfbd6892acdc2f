"""The workbook's DOE sheet: the design of experiments it defines, and the ``DOE results`` sheet written back.

The DOE sheet (``DOE``) holds settings as label / value rows in columns A and B, then a table:

=============  =================================================================================
Design         ``full factorial``, ``Latin hypercube``, ``Sobol`` or ``table``
Variants       the number of variants (Latin hypercube; Sobol: a power of two)
Levels         values a parameter (full factorial)
Seed           of the Latin hypercube or Sobol design (blank: 0)
Tests          the test numbers run on each variant, e.g. ``4.1 5.1``
Vehicle file   the base car (blank: the Settings sheet's; a path relative to the book allowed)
=============  =================================================================================

then a header row ``Key | Lower | Upper | Scale`` with one design parameter a row below it (the scale
``linear`` or ``log``, blank: linear), or, for a ``table`` design, a header row ``Variant | <key> | <key>
...`` with a row of values per variant. The run's table (:meth:`kcengine.design.DesignRun.table`) is
written into the ``DOE results`` sheet of the same book (or of ``into``), as the write-back writes its
sheets: to a temporary file replaced on success, the book locked for the run, everything else in it kept.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from openpyxl.utils import get_column_letter

from ..design.doe import Design, DesignRun, full_factorial, latin_hypercube, run_design, sobol, table_design
from ..design.parameters import DesignParameter, DesignParameterError, check_parameters
from ..spec.layout import TestSpecError
from ..spec.workbook import normalise_test_no
from .plan import BookAdapter, BookUpdate, Cells, CellValue, PageSetup, SheetSpec
from .settings import SETTINGS_SHEET, read_settings, resolve_path

__all__ = ["DOE_RESULTS_SHEET", "DOE_SHEET", "DoeSheet", "cell_at", "doe_results_sheet", "label_of", "parameter_table",
           "doe_book", "read_doe_sheet", "run_doe_sheet"]

DOE_SHEET = "DOE"
DOE_RESULTS_SHEET = "DOE results"
_KINDS = {"full factorial": "factorial", "factorial": "factorial", "latin hypercube": "lhs", "lhs": "lhs",
          "sobol": "sobol", "table": "table"}
_LABELS = ("design", "variants", "levels", "seed", "tests", "vehicle file")


@dataclass(frozen=True)
class DoeSheet:
    """The DOE sheet read: the design, the tests' numbers, the base vehicle (None: the Settings sheet's)."""

    design: Design
    tests: tuple[str, ...]
    vehicle: Path | None


def label_of(value: CellValue) -> str:
    """A label cell's text, spaces collapsed, lower case ('' for an empty cell)."""
    return " ".join(str(value).split()).lower() if value is not None else ""


def cell_at(rows: Sequence[Sequence[CellValue]], r: int, c: int) -> CellValue:
    row = rows[r] if r < len(rows) else ()
    return row[c] if c < len(row) else None


def read_doe_sheet(rows: Sequence[Sequence[CellValue]], book: str, folder: Path | None) -> DoeSheet:
    """The design the DOE sheet's values define; :class:`~kcengine.spec.layout.TestSpecError` naming the
    cell when one cannot be used."""

    def fail(r: int, col: str, expected: str, got: CellValue) -> TestSpecError:
        return TestSpecError(DOE_SHEET, r + 1, col, expected, repr(got), workbook=book, cell=f"{col}{r + 1}")

    found: dict[str, tuple[int, CellValue]] = {}
    header = None
    for r in range(len(rows)):
        label = label_of(cell_at(rows, r, 0))
        if label in _LABELS:
            found[label] = (r, cell_at(rows, r, 1))
        elif label in ("key", "variant") and header is None:
            header = r
    kind_row, kind_raw = found.get("design", (None, None))
    if kind_row is None:
        raise TestSpecError(DOE_SHEET, None, "A", "a row 'Design' (full factorial, Latin hypercube, Sobol or table)",
                            "none", workbook=book)
    kind = _KINDS.get(label_of(kind_raw))
    if kind is None:
        raise fail(kind_row, "B", "full factorial, Latin hypercube, Sobol or table", kind_raw)
    tests_row, tests_raw = found.get("tests", (None, None))
    if isinstance(tests_raw, (int, float)) and not isinstance(tests_raw, bool):  # one test typed as a number
        tests_raw = normalise_test_no(tests_raw)
    tests = tuple(str(tests_raw).replace(",", " ").split()) if tests_raw not in (None, "") else ()
    if not tests:
        raise TestSpecError(DOE_SHEET, None if tests_row is None else tests_row + 1, "B",
                            "a row 'Tests' with the test numbers, e.g. 4.1 5.1", repr(tests_raw), workbook=book,
                            cell=None if tests_row is None else f"B{tests_row + 1}")
    vehicle = None
    vehicle_row, vehicle_raw = found.get("vehicle file", (None, None))
    if vehicle_row is not None and vehicle_raw not in (None, ""):
        try:
            vehicle = resolve_path(str(vehicle_raw), folder, "vehicle file")
        except ValueError as exc:
            raise fail(vehicle_row, "B", "a vehicle file path", vehicle_raw) from exc

    def whole(label: str, default: int | None, at_least: int) -> int:
        r, raw = found.get(label, (None, None))
        if raw in (None, ""):
            if default is None:
                raise TestSpecError(DOE_SHEET, None if r is None else r + 1, "B",
                                    f"a row '{label.capitalize()}' with a whole number >= {at_least}", "none",
                                    workbook=book)
            return default
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or raw != int(raw) or raw < at_least:
            raise fail(r, "B", f"a whole number >= {at_least}", raw)  # type: ignore[arg-type]
        return int(raw)

    if header is None:
        what = "'Variant | <key> | ...'" if kind == "table" else "'Key | Lower | Upper | Scale'"
        raise TestSpecError(DOE_SHEET, None, "A", f"a header row {what} above the table", "none", workbook=book)
    if kind == "table":
        return DoeSheet(_table(rows, header, fail), tests, vehicle)
    parameters = parameter_table(rows, header, fail)
    seed = whole("seed", 0, 0)
    count = "levels" if kind == "factorial" else "variants"
    n = whole(count, None, 2 if kind == "factorial" else 1)
    try:
        if kind == "factorial":
            design = full_factorial(parameters, n)
        elif kind == "lhs":
            design = latin_hypercube(parameters, n, seed=seed)
        else:
            design = sobol(parameters, n, seed=seed)
    except DesignParameterError as exc:  # the count (the parameters were checked row by row)
        raise fail(found[count][0], "B", str(exc), n) from None
    return DoeSheet(design, tests, vehicle)


def parameter_table(rows: Sequence[Sequence[CellValue]], header: int, fail: Callable[..., TestSpecError]
                ) -> list[DesignParameter]:
    """The 'Key | Lower | Upper | Scale' table below ``header``, to the first blank row."""
    out = []
    for r in range(header + 1, len(rows)):
        key = cell_at(rows, r, 0)
        if key in (None, "") or (isinstance(key, str) and not key.strip()):
            break
        bounds = []
        for c, col in ((1, "B"), (2, "C")):
            value = cell_at(rows, r, c)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise fail(r, col, f"the {'lower' if c == 1 else 'upper'} bound of {key}, a number", value)
            bounds.append(float(value))
        scale = label_of(cell_at(rows, r, 3)) or "linear"
        if scale not in ("linear", "log"):
            raise fail(r, "D", "linear or log (blank: linear)", cell_at(rows, r, 3))
        parameter = DesignParameter(str(key).strip(), bounds[0], bounds[1], scale)  # type: ignore[arg-type]
        if any(p.key == parameter.key for p in out):
            raise fail(r, "A", "each key once", key)
        try:
            check_parameters([parameter])
        except DesignParameterError as exc:
            raise fail(r, "A", str(exc), key) from None
        out.append(parameter)
    if not out:
        raise fail(header + 1, "A", "a design parameter's key below the header (e.g. front.spring.rate_N_per_mm)",
                   None)
    return out


def _table(rows: Sequence[Sequence[CellValue]], header: int, fail: Callable[..., TestSpecError]) -> Design:
    """The 'Variant | <key> | ...' table below ``header``, to the first blank row."""
    keys = []
    for c in range(1, len(rows[header])):
        key = cell_at(rows, header, c)
        if key in (None, ""):
            break
        keys.append(str(key).strip())
    if not keys:
        raise fail(header, "B", "a vehicle-file key in each column after 'Variant'", None)
    variants = []
    for r in range(header + 1, len(rows)):
        if all(cell_at(rows, r, c) in (None, "") for c in range(len(keys) + 1)):
            break
        row = {}
        for c, key in enumerate(keys, 1):
            value = cell_at(rows, r, c)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise fail(r, get_column_letter(c + 1), f"a number for {key}", value)
            row[key] = float(value)
        variants.append(row)
    try:
        return table_design(variants, where=f"sheet '{DOE_SHEET}'")
    except DesignParameterError as exc:
        raise fail(header, "B", str(exc), None) from None


def doe_results_sheet(run: DesignRun, source: str) -> SheetSpec:
    """The ``DOE results`` sheet: a title, what ran (design, tests, base car), then a row per variant:
    its parameters (unit in the header), each metric (``"<test> <metric> <location> [<unit>]"``) and the
    failure's message."""
    table = run.table()
    header = ["Variant", *[f"{p.key} [{p.unit()}]" for p in run.design.parameters],
              *[c for c in table.columns if c not in run.design.keys and c != "failed"], "Failed"]
    body: list[list[CellValue]] = []
    for variant, row in table.iterrows():
        values: list[CellValue] = [int(variant)]
        for column in table.columns:
            if column == "failed":
                continue
            x = float(row[column])
            values.append(x if math.isfinite(x) else None)
        values.append(str(row["failed"]) or None)
        body.append(values)
    note = (f"{run.design.kind} design, {len(run.design)} variants of {run.base.name} ({Path(run.base.path).name}); "
            f"tests {', '.join(run.tests)}; {len({v for v, _, _ in run.failures})} failed; from sheet {source}")
    return SheetSpec(
        name=DOE_RESULTS_SHEET,
        blocks=(Cells(1, 1, [["Design of experiments: results"]], styles=["title"]),
                Cells(2, 1, [[note]], styles=["note"]),
                Cells(4, 1, [header], styles=["header"]),
                Cells(5, 1, [row[:1] for row in body], number_format="0"),  # the variant's number, whole
                Cells(5, 2, [row[1:] for row in body], number_format="0.0000")),
        freeze=(5, 2), column_widths={1: 9}, default_width=24,
        # a column per metric (~180 for a bounce test): printed at full size over as many pages as it takes,
        # the header row and the variant column on each, not shrunk to one unreadable page width
        page=PageSetup(landscape=True, fit_width=0, fit_height=0, title_rows=(4, 4), title_cols=(1, 1)),
        mark="kcrig DOE results",
    )


def doe_book(
    book: BookAdapter,
    *,
    jobs: int | None = None,
    dask: bool = False,
    scheduler: str | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> DesignRun:
    """Run the design the DOE sheet of ``book`` (a file's or Excel's) defines, its tests from the book's
    Tests sheet, and apply its ``DOE results`` sheet to ``book`` (the caller commits). ``jobs``: worker
    processes (None: the Settings sheet's Jobs, else one, this process)."""
    from ..spec.layout import TESTS_SHEET
    from ..spec.workbook import TestsSheet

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
    run = run_design(sheet.design, tests, vehicle, fmu_path=settings.fmu,
                     jobs=jobs if jobs is not None else settings.jobs or 1, dask=dask, scheduler=scheduler,
                     progress=progress)
    book.apply(BookUpdate(sheets=(doe_results_sheet(run, DOE_SHEET),)))
    return run


def run_doe_sheet(
    path: str | os.PathLike[str],
    *,
    into: str | os.PathLike[str] | None = None,
    jobs: int | None = 1,
    dask: bool = False,
    scheduler: str | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[DesignRun, Path]:
    """:func:`doe_book` on the book at ``path``, its ``DOE results`` sheet written into the book (or into
    ``into``, the book left as it is); (the run, the file written)."""
    from .target import locked_book

    with locked_book(path, into) as book:
        run = doe_book(book, jobs=jobs, dask=dask, scheduler=scheduler, progress=progress)
        return run, book.commit()
