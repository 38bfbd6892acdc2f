#!/usr/bin/env python3
"""Writes workbooks/KC_TestSpec.xlsx from its text sources in workbooks/src/ (the one place to edit).

Sources: columns.csv (the columns of the Tests sheet: header, unit, type, allowed values, range,
default, meaning), amplitude_codes.csv (how amplitudes are read) and tests.csv (the standard test
library, one row per test; a column left out or a blank cell takes its default). Every test row is
validated with kcengine.spec before anything is written.

Sheets: "Tests" (one row per test, every column filled in, units in the header beside each value,
data validation on the cells: lists for modes, switches and choices, ranges for numbers; after the
test columns the run columns of run_columns.csv: Run, Vehicle, and Status, Ran at, Result file,
Message that `kcrig run BOOK --write-back` fills in), "Settings" (vehicle file, FMU, result folder
and format, jobs: kcengine.writeback.settings), "Tolerances" (the tolerance bands of the comparisons with
measurements: a header and no rows, kcrig's defaults apply), "Columns" (what each column means) and "Amplitude
codes". The Tests sheet prints landscape, one page wide, its header row and the columns from the
test number to the name on every page. The file is written atomically (a temporary file in the
same folder, then os.replace).

Usage: python tools/build_workbook.py [--out PATH] [--check]
  --check: build into a temporary file and compare its cell values with the committed workbook;
           exit 1 if they differ (the committed workbook is stale).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from openpyxl import Workbook, load_workbook  # noqa: E402
from openpyxl.styles import Alignment, Font, PatternFill  # noqa: E402
from openpyxl.utils import get_column_letter  # noqa: E402
from openpyxl.worksheet.datavalidation import DataValidation  # noqa: E402

from kcengine import spec as ts  # noqa: E402
from kcengine.correlation.tolerance import SHEET as TOLERANCES_SHEET  # noqa: E402
from kcengine.writeback.settings import SETTINGS, SETTINGS_SHEET  # noqa: E402

WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
SPARE_ROWS = 100
"""Rows below the last test that carry the data validation too, for tests added in Excel."""

_HEADER_FONT = Font(bold=True)
_HEADER_FILL = PatternFill("solid", start_color="DDEBF7", end_color="DDEBF7")
_OUTPUT_FILL = PatternFill("solid", start_color="E2EFDA", end_color="E2EFDA")
"""The header fill of the columns kcrig writes (Status, Ran at, Result file, Message)."""
_WRAP_TOP = Alignment(wrap_text=True, vertical="top")
_WIDE = {"name": 48, "amplitude_description": 48}


def _cell_value(column: ts.Column, value: Any) -> Any:
    """A KCTest value as written to the sheet (switches as 1/0, test numbers as text)."""
    if column.type == "bool":
        return 1 if value else 0
    return value


def _show_default(column: ts.Column) -> Any:
    if column.default is None:
        return "(required)"
    if column.type == "bool":
        return 1 if column.default else 0
    return column.default


def _header(ws, titles: list[str], widths: list[int]) -> None:
    ws.append(titles)
    for j, width in enumerate(widths, 1):
        cell = ws.cell(row=1, column=j)
        cell.font = _HEADER_FONT
        cell.fill = _HEADER_FILL
        cell.alignment = _WRAP_TOP
        ws.column_dimensions[get_column_letter(j)].width = width
    ws.freeze_panes = "A2"


def _validation(column: ts.Column, n_codes: int) -> DataValidation | None:
    """The data validation of a Tests column (None for free text)."""
    t = column.type
    kwargs: dict[str, Any] = {"allow_blank": True, "showErrorMessage": True, "showInputMessage": True}
    if t == "bool":
        dv = DataValidation(type="list", formula1='"1,0"', **kwargs)
    elif t == "choice":
        dv = DataValidation(type="list", formula1='"' + ",".join(column.allowed_values) + '"', **kwargs)
    elif t == "code":
        dv = DataValidation(type="list", formula1=f"'{ts.CODES_SHEET}'!$A$2:$A${n_codes + 1}", **kwargs)
    elif t == "int" and column.allowed:
        dv = DataValidation(
            type="list", formula1='"' + ",".join(str(v) for v in column.allowed_values) + '"', **kwargs
        )
    elif t in ("int", "float") and column.min is not None and column.max is not None:
        dv = DataValidation(
            type="whole" if t == "int" else "decimal",
            operator="between",
            formula1=f"{column.min:g}",
            formula2=f"{column.max:g}",
            **kwargs,
        )
    else:
        return None
    dv.errorTitle = column.header[:32]
    dv.error = f"Expected {column.describe_allowed()}"[:225]
    dv.promptTitle = column.header[:32]
    dv.prompt = (f"[{column.unit}] " if column.unit else "") + column.describe_allowed()
    dv.prompt = dv.prompt[:255]
    return dv


def make_workbook(tests: list[ts.KCTest]) -> Workbook:
    """The workbook of ``tests`` (in memory)."""
    columns = list(ts.COLUMNS.values())
    codes = list(ts.AMPLITUDE_CODES.values())
    wb = Workbook()
    wb.properties.creator = "kcrig tools/build_workbook.py"
    wb.properties.title = "kcrig K&C test specification"

    ws = wb.active
    ws.title = ts.TESTS_SHEET
    _header(
        ws,
        [c.heading for c in columns],
        [_WIDE.get(c.key, max(10, min(22, len(c.heading) + 2))) for c in columns],
    )
    ws.row_dimensions[ts.HEADER_ROW].height = 45
    for i, test in enumerate(tests):
        row = ts.FIRST_ROW + i
        for j, column in enumerate(columns, 1):
            cell = ws.cell(row=row, column=j, value=_cell_value(column, getattr(test, column.key)))
            if column.type == "test_no":
                cell.number_format = "@"
    ws.freeze_panes = f"{get_column_letter(4)}{ts.FIRST_ROW}"  # test no, sequence and name stay in view
    last = ts.FIRST_ROW + len(tests) - 1 + SPARE_ROWS
    _run_columns(ws, len(columns), last)
    for j, column in enumerate(columns, 1):
        letter = get_column_letter(j)
        if column.type == "test_no":
            for row in range(ts.FIRST_ROW + len(tests), last + 1):
                ws.cell(row=row, column=j).number_format = "@"
        dv = _validation(column, len(codes))
        if dv is not None:
            ws.add_data_validation(dv)
            dv.add(f"{letter}{ts.FIRST_ROW}:{letter}{last}")

    _settings_sheet(wb.create_sheet(SETTINGS_SHEET))
    _tolerances_sheet(wb.create_sheet(TOLERANCES_SHEET))

    wc = wb.create_sheet(ts.COLUMNS_SHEET)
    _header(
        wc,
        ["Column", "Letter", "Key", "Unit", "Type", "Allowed values", "Default", "Description"],
        [30, 8, 22, 10, 10, 48, 10, 90],
    )
    for j, column in enumerate(columns, 1):
        wc.append(
            [
                column.heading,
                get_column_letter(j),
                column.key,
                column.unit,
                column.type,
                column.describe_allowed(),
                _show_default(column),
                column.description,
            ]
        )
    for j, run_column in enumerate(ts.RUN_COLUMNS.values(), len(columns) + 1):
        wc.append([run_column.header, get_column_letter(j), run_column.key, "", run_column.kind,
                   "x or TRUE" if run_column.key == "run" else "", "", run_column.description])
    for row in wc.iter_rows(min_row=2):
        for cell in row:
            cell.alignment = _WRAP_TOP

    wa = wb.create_sheet(ts.CODES_SHEET)
    _header(
        wa,
        ["Code", "Quantity", "Unit", "To SI", "Reference", "Applies to", "Description"],
        [8, 10, 22, 22, 14, 36, 90],
    )
    for code in codes:
        wa.append(
            [
                code.code,
                code.quantity,
                code.unit,
                code.to_si,
                code.reference or "-",
                ", ".join(code.applies_to) or "any of its quantity",
                code.description,
            ]
        )
    notes = [
        "How an amplitude is resolved: SI amplitude = Amplitude x To SI x reference, then x the corner weight "
        "for pad and hub excitations.",
        "Reference static_load: the static tyre vertical load of each corner measured at set-up (N), corner by "
        "corner. front_track / rear_track: 1 / wheel-centre y distance left - right at set-up (m). wheelbase: "
        "1 / (mean front - mean rear wheel-centre x at set-up) (m).",
        "Codes with a reference are resolved when the test runs, from its own set-up (kcengine.run_test).",
        "The quantity of the code must match the excitation: length (table_z, pad_x, pad_y, wheel_travel), angle (table_roll, "
        "table_pitch, pad_yaw, handwheel_angle), force (pad_Fx, pad_Fy, hub_Fx, hub_Fy, hub_Fz), moment (pad_Mz, "
        "hub_Mx, hub_My, hub_Mz, handwheel_torque).",
    ]
    wa.append([])
    for note in notes:
        wa.append([note])
    for row in wa.iter_rows(min_row=2, max_row=len(codes) + 1):
        for cell in row:
            cell.alignment = _WRAP_TOP
    return wb


def _run_columns(ws, after: int, last_row: int) -> None:
    """The run columns after the test columns (Run with a list of x), and the sheet's page set-up."""
    for j, column in enumerate(ts.RUN_COLUMNS.values(), after + 1):
        cell = ws.cell(row=ts.HEADER_ROW, column=j, value=column.header)
        cell.font = _HEADER_FONT
        cell.fill = _OUTPUT_FILL if column.kind == "output" else _HEADER_FILL
        cell.alignment = _WRAP_TOP
        ws.column_dimensions[get_column_letter(j)].width = column.width
        if column.key == "run":
            dv = DataValidation(type="list", formula1='"x"', allow_blank=True, showInputMessage=True)
            dv.promptTitle = column.header
            dv.prompt = "x: run this row (kcrig run BOOK.xlsx --write-back without --tests)"
            ws.add_data_validation(dv)
            dv.add(f"{get_column_letter(j)}{ts.FIRST_ROW}:{get_column_letter(j)}{last_row}")
    ws.page_setup.orientation = "landscape"
    ws.page_setup.paperSize = ws.PAPERSIZE_A4
    ws.page_setup.fitToWidth = ts.tests_pages_wide(after + len(ts.RUN_COLUMNS), 3)
    ws.page_setup.fitToHeight = 0
    ws.sheet_properties.pageSetUpPr.fitToPage = True
    ws.print_title_rows = f"{ts.HEADER_ROW}:{ts.HEADER_ROW}"
    ws.print_title_cols = "A:C"  # test no, sequence and name on every page
    ws.oddHeader.center.text = "K&C test specification"
    ws.oddFooter.center.text = "page &P of &N"


def _settings_sheet(ws) -> None:
    """The Settings sheet: each setting blank (its documented default) with its meaning."""
    _header(ws, ["Setting", "Value", "Meaning"], [18, 40, 110])
    for setting in SETTINGS:
        ws.append([setting.name, None, setting.meaning])
    for row in ws.iter_rows(min_row=2):
        for cell in row:
            cell.alignment = _WRAP_TOP
    ws.page_setup.orientation = "landscape"
    ws.page_setup.fitToWidth = 1
    ws.page_setup.fitToHeight = 0
    ws.sheet_properties.pageSetUpPr.fitToPage = True


def _tolerances_sheet(ws) -> None:
    """The Tolerances sheet: its header and no rows (kcrig's defaults apply); a row the user adds sets the
    band of a metric for this book's comparisons (kcengine.correlation.tolerance)."""
    _header(ws, ["metric", "location", "abs", "rel", "why"], [40, 10, 10, 10, 70])
    ws["G1"] = ("Tolerance bands of the comparisons with measurements: a row here (metric as on the Metrics sheet, "
                "or its name without the load case, or *; location FL/FR/RL/RR, F/R, total, or blank for all; abs "
                "in the metric's unit; rel a fraction of the measured value, 0.10 = 10 %) replaces kcrig's default "
                "for that metric and location (kcengine/data/tolerances.csv; docs/correlation-compare.md). A metric "
                "is within its band when |simulated - measured| <= max(abs, rel x |measured|).")
    ws["G1"].alignment = _WRAP_TOP
    ws.column_dimensions["G"].width = 90


def write_atomically(wb: Workbook, out: Path) -> Path:
    """Save ``wb`` to ``out`` through a temporary file in the same folder and os.replace."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=".xlsx.tmp", dir=out.parent)
    os.close(fd)
    try:
        wb.save(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return out


def build(out: str | os.PathLike[str] = WORKBOOK, tests_csv: str | os.PathLike[str] | None = None) -> Path:
    """Validate the sources and write the workbook to ``out``; return its path."""
    tests = ts.read_source_tests(tests_csv)
    return write_atomically(make_workbook(tests), Path(out))


def sheet_values(path: str | os.PathLike[str]) -> dict[str, list[tuple[Any, ...]]]:
    """Every sheet's cell values, row by row (what "the same workbook" means here)."""
    wb = load_workbook(path, read_only=True, data_only=True)
    try:
        return {name: [tuple(r) for r in wb[name].iter_rows(values_only=True)] for name in wb.sheetnames}
    finally:
        wb.close()


def differences(a: str | os.PathLike[str], b: str | os.PathLike[str], limit: int = 10) -> list[str]:
    """Cell-value differences between two workbooks (empty: the same)."""
    va, vb = sheet_values(a), sheet_values(b)
    out: list[str] = []
    if list(va) != list(vb):
        out.append(f"sheets {list(va)} != {list(vb)}")
    for name in va:
        ra, rb = va[name], vb.get(name, [])
        for i in range(max(len(ra), len(rb))):
            row_a = ra[i] if i < len(ra) else ()
            row_b = rb[i] if i < len(rb) else ()
            for j in range(max(len(row_a), len(row_b))):
                x = row_a[j] if j < len(row_a) else None
                y = row_b[j] if j < len(row_b) else None
                if x != y:
                    out.append(f"{name}!{get_column_letter(j + 1)}{i + 1}: {x!r} != {y!r}")
                    if len(out) >= limit:
                        return out
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--out", type=Path, default=WORKBOOK, help=f"output file (default {WORKBOOK.relative_to(ROOT)})"
    )
    ap.add_argument(
        "--check", action="store_true", help="compare with the committed workbook instead of writing"
    )
    args = ap.parse_args(argv)
    try:
        if args.check:
            with tempfile.TemporaryDirectory() as tmp:
                fresh = build(Path(tmp) / "fresh.xlsx")
                if not args.out.is_file():
                    print(f"{args.out} is missing; run python tools/build_workbook.py", file=sys.stderr)
                    return 1
                diff = differences(fresh, args.out)
            if diff:
                print(
                    f"{args.out} is stale (regenerate with python tools/build_workbook.py):", file=sys.stderr
                )
                for line in diff:
                    print(f"  {line}", file=sys.stderr)
                return 1
            print(f"{args.out} is up to date")
            return 0
        path = build(args.out)
    except ts.TestSpecError as exc:
        print(f"build_workbook: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
