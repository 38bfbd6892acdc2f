"""The README's main job (``bash scripts/demo.sh``): the example workbook's tests written back into a
copy, the summary printed. The printed summary is checked against the Summary sheet of the written
book as openpyxl reads it, and the example workbook is left byte-identical."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from openpyxl import load_workbook

from tests.conftest import FMU_PATH, require_built

REPO = Path(__file__).resolve().parents[1]
BOOK = REPO / "workbooks" / "KC_TestSpec.xlsx"


def _printed_rows(text: str) -> dict[tuple[str, str, str], list[str]]:
    """(axle, metric [unit], test) -> the printed left, right, axle and total cells, cut at the
    places the block's header line puts its column names (the numbers are right-aligned under them)."""
    rows: dict[tuple[str, str, str], list[str]] = {}
    axle, ends, test_at = "", [], 0
    for line in text.splitlines():
        if line.endswith(" axle") and not line.startswith(" "):
            axle = line
        elif axle and line.lstrip().startswith("metric "):
            ends = [line.index(f" {word}") + 1 + len(word) for word in ("left", "right", "axle", "total")]
            test_at = line.index(" test") + 1
        elif ends and line.startswith("  "):
            name = line[2:ends[0] - 10].strip()
            rows[(axle, name, line[test_at:].strip())] = [line[e - 10:e].strip() for e in ends]
    return rows


def test_the_main_job_writes_a_copy_and_prints_its_summary(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    script = (REPO / "scripts" / "demo.sh").read_text(encoding="utf-8")
    command = script.strip().splitlines()[-1].split("exec ", 1)[1]
    assert command.startswith(".venv/bin/kcrig run workbooks/KC_TestSpec.xlsx --write-back --into ")
    before = BOOK.read_bytes()
    into = tmp_path / "KC_TestSpec_results.xlsx"
    flags = command.split()[6:-1]  # after "--into out/KC_TestSpec_results.xlsx", before "$@"
    assert flags == ["--summary", "--report"]
    proc = subprocess.run(
        [sys.executable, "-m", "kcengine", "run", str(BOOK), "--write-back", "--into", str(into), *flags,
         "--tests", "4.1", "7.1", "--quiet"],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert BOOK.read_bytes() == before  # the example workbook is left as it is
    report = tmp_path / "KC_TestSpec_results report.pdf"
    assert f"report written to {report}" in proc.stdout
    pages = subprocess.run(["pdftotext", str(report), "-"], capture_output=True, text=True, check=True).stdout
    assert "The car on the rig" in pages and "Test 4.1: " in pages and "Test 7.1: " in pages
    printed = _printed_rows(proc.stdout)
    assert printed, proc.stdout

    ws = load_workbook(into, read_only=True, data_only=True)["Summary"]
    header: list[str] = []
    axle = ""
    sheet_rows = {}
    for row in ws.iter_rows(values_only=True):
        first = row[0] if row else None
        if isinstance(first, str) and first.endswith(" axle"):
            axle = first
        elif first == "Metric":
            header = [str(v) for v in row if v is not None]
        elif header and isinstance(first, str) and first:
            values = dict(zip(header, row))
            cells = [values.get(k) for k in (header[2], header[3], "Axle", "Total")]
            sheet_rows[(axle, f"{first} [{values['Unit']}]", str(values["Test"]))] = cells
    assert set(printed) == set(sheet_rows)
    for key, cells in sheet_rows.items():
        shown = ["" if v is None else f"{float(v):.4g}" for v in cells]
        assert printed[key] == shown, key
    assert {key[2] for key in printed} == {"4.1", "7.1"}
