"""The write-back's speed path: each test's channel rows rendered and deflated ahead of the commit
(kcengine/writeback/xlsx/ahead.py), from the same number text as its CSV file (sheetxml.c's
kc_sheet_csv_rows); checked against the CSV writer's own bytes, the sheet read back by openpyxl and
lxml, and the book left as it was when the run stops."""

from __future__ import annotations

import datetime as _dt
import hashlib
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from openpyxl import load_workbook

from kcengine import native
from kcengine.results import files
from kcengine.results.formats.csv import read_csv, write_csv
from kcengine.spec import default_workbook
from kcengine.spec.workbook import read_tests
from kcengine.writeback.channel_sheet import FIRST_DATA_ROW, TIME_FORMAT, VALUE_FORMAT, channel_sheet
from kcengine.writeback.file_writer import SheetAhead
from kcengine.writeback.flow import run_workbook
from kcengine.writeback.plan import BookUpdate, Numbers, SheetSpec
from kcengine.writeback.xlsx import XlsxBook, native_rows
from kcengine.writeback.xlsx.ahead import RenderedRows, RowsAhead
from tests.test_writeback_workbook import _copy

_M = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"


def _edge_table(rows: int = 700, cols: int = 9) -> np.ndarray:
    rng = np.random.default_rng(7)
    table = rng.normal(size=(rows, cols)) * 10.0 ** rng.integers(-12, 12, size=(rows, cols))
    table[:, 0] = np.arange(rows) * 0.001  # a time column
    table[100:140, 3] = 2.5  # a held channel: the same bits row after row
    table[5, 2], table[6, 2], table[7, 2] = np.nan, np.inf, -np.inf
    table[8, 1], table[9, 1], table[10, 1] = -0.0, 0.0, 5e-324
    table[11, :] = -0.0
    table[12, 4], table[13, 4] = 1.7976931348623157e308, -2.2250738585072014e-308
    return table


def _cells(xml: bytes) -> dict[tuple[int, int], float]:
    """(row, col) -> value of every cell of ``<row>`` elements, positions as a reader infers them."""
    root = etree.fromstring(b"<sheetData xmlns='" + _M[1:-1].encode() + b"'>" + xml + b"</sheetData>")
    out = {}
    for row in root.iter(_M + "row"):
        r, col = int(row.get("r")), 0
        for c in row.iter(_M + "c"):
            ref = c.get("r")
            col = _column(ref) if ref else col + 1
            out[(r, col)] = float(c.find(_M + "v").text)
    return out


def _column(ref: str) -> int:
    n = 0
    for ch in ref:
        if ch.isalpha():
            n = n * 26 + ord(ch) - 64
    return n


def _csv_lines(time: np.ndarray, data: np.ndarray) -> bytes:
    """The CSV writer's own data lines (numtext.c's kc_format_rows)."""
    return b"".join(bytes(c) for c in native.format_rows(native.load(), time, data))


@pytest.mark.parametrize("chunk_cells", [1, 50, 1 << 18])
def test_one_number_text_makes_the_rows_and_the_csv_lines_the_writers_make(chunk_cells):
    table = np.ascontiguousarray(_edge_table())
    extra = np.ascontiguousarray(np.column_stack([table, table[:, 1:3] * 3.0]))  # inputs beside the channels
    xf = np.array([2] + [3] * (extra.shape[1] - 1), dtype=np.uint32)
    lib = native_rows.load()
    assert lib is not None
    pairs = [(bytes(x), bytes(c)) for x, c in native_rows.rows_and_csv(lib, extra, FIRST_DATA_ROW, 1, xf,
                                                                      table.shape[1], chunk_cells)]
    xml, csv = b"".join(x for x, _ in pairs), b"".join(c for _, c in pairs)
    assert csv == _csv_lines(table[:, 0], table[:, 1:])
    cells = _cells(xml)
    for i, row in enumerate(extra):
        for j, value in enumerate(row):
            key = (FIRST_DATA_ROW + i, 1 + j)
            if not np.isfinite(value):
                assert key not in cells
            else:
                assert np.float64(cells[key]).view(np.uint64) == np.float64(value).view(np.uint64), key
    assert b's="2"' in xml and b's="3"' in xml


@pytest.fixture(scope="module")
def suite_runs(tmp_path_factory) -> dict[int, tuple[Path, object]]:
    """Two write-backs of tests 2.5 (a hub-loaded test: input columns past the CSV's) and 7.1, serial
    and in workers; the rows rendered ahead and taken at the commit counted."""
    out = {}
    for jobs in (1, 2):
        folder = tmp_path_factory.mktemp(f"jobs{jobs}")
        path = _copy(folder)
        before = hashlib.sha256(path.read_bytes()).hexdigest()
        taken: list[str] = []
        mp = pytest.MonkeyPatch()
        matches = RenderedRows.matches

        def spy(self, covering, a, b, taken=taken, matches=matches):
            ok = matches(self, covering, a, b)
            taken.append(ok)
            return ok

        mp.setattr(RenderedRows, "matches", spy)
        try:
            report = run_workbook(path, into=folder / "run.xlsx", tests=["2.5", "7.1"], jobs=jobs)
        finally:
            mp.undo()
        assert hashlib.sha256(path.read_bytes()).hexdigest() == before
        out[jobs] = (folder, report, taken)
    return out


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_channel_sheets_rendered_ahead_hold_every_sample_of_the_csv_file(suite_runs, jobs):
    folder, report, taken = suite_runs[jobs]
    assert [t.status for t in report.tests] == ["ok", "ok"]
    assert taken == [True, True]  # both sheets' rows came from their spool files
    assert not [p for p in folder.iterdir() if p.name.startswith(".~")]  # no spool file, no temporary book left
    wb = load_workbook(folder / "run.xlsx", read_only=True)
    for t in report.tests:
        result = read_csv(t.result_file)
        # the CSV file is the CSV writer's, byte for byte (its date is in the metadata it carries)
        again = write_csv(result, folder / "again.csv")
        assert again.read_bytes() == t.result_file.read_bytes()
        rows = list(wb[f"T{t.test_no}"].iter_rows(min_row=FIRST_DATA_ROW, values_only=True))
        table = np.array([[np.nan if v is None else v for v in r] for r in rows], dtype=float)
        assert table.shape[0] == len(result.time)
        assert np.array_equal(table[:, 0].view(np.uint64), result.time.view(np.uint64))
        channels = table[:, 1:1 + len(result.channels)]
        assert np.array_equal(channels.view(np.uint64), result.data.view(np.uint64))
        first = next(wb[f"T{t.test_no}"].iter_rows(min_row=FIRST_DATA_ROW, max_row=FIRST_DATA_ROW))
        assert [c.number_format for c in first] == [TIME_FORMAT] + [VALUE_FORMAT] * (len(first) - 1)
    assert table.shape[1] == len(result.channels) + 1  # 7.1 has no inputs
    rows = list(wb["T2.5"].iter_rows(min_row=2, max_row=2, values_only=True))[0]
    assert "input" in rows  # 2.5's hub loads beside its channels, rendered ahead with them


def _book(tmp_path: Path) -> XlsxBook:
    path = Path(shutil.copy(default_workbook(), tmp_path / "book.xlsx"))
    return XlsxBook(path, into=tmp_path / "out.xlsx")


def _numbers_sheet(data: np.ndarray) -> SheetSpec:
    return SheetSpec("T9", blocks=(Numbers(FIRST_DATA_ROW, 1, data[:, :1], TIME_FORMAT),
                                   Numbers(FIRST_DATA_ROW, 2, data[:, 1:], VALUE_FORMAT)))


def _read_back(path: Path) -> np.ndarray:
    ws = load_workbook(path, read_only=True)["T9"]
    return np.array([[np.nan if v is None else v for v in r]
                     for r in ws.iter_rows(min_row=FIRST_DATA_ROW, values_only=True)], dtype=float)


def test_rows_rendered_from_other_data_or_gone_are_rendered_again_at_the_commit(tmp_path):
    data = np.ascontiguousarray(_edge_table(300, 5)[:, :5])
    data[~np.isfinite(data)] = 1.0
    other = data.copy()
    other[17, 3] += 1.0
    for case in ("other data", "spool gone", "the same"):
        folder = tmp_path / case.replace(" ", "_")
        folder.mkdir()
        book = _book(folder)
        target = book.render_ahead((TIME_FORMAT, VALUE_FORMAT))
        assert target is not None
        spec = _numbers_sheet(other if case == "other data" else data)
        blocks = [b for b in spec.blocks if isinstance(b, Numbers)]
        rendered = RowsAhead(blocks, [target.xfs[b.number_format] for b in blocks]).render(target.spool("x"), 1)
        assert rendered is not None and rendered.rows.path.is_file()
        if case == "spool gone":
            rendered.rows.path.unlink()
        book.add_rendered("T9", rendered)
        book.apply(BookUpdate(sheets=(_numbers_sheet(data),)))
        book.commit()
        assert np.array_equal(_read_back(folder / "out.xlsx").view(np.uint64), data.view(np.uint64)), case
        assert not [p for p in folder.iterdir() if p.name.startswith(".~")], case
        with zipfile.ZipFile(folder / "out.xlsx") as z:
            assert z.testzip() is None


def test_a_spool_that_cannot_be_written_leaves_the_rows_to_the_commit_and_the_file_as_ever(tmp_path, rig):
    test = read_tests(default_workbook())["7.1"]
    from kcengine.run.rig import run_test

    result = run_test(rig, test)
    book = _book(tmp_path)
    target = book.render_ahead((TIME_FORMAT, VALUE_FORMAT))
    assert target is not None
    gone = SheetAhead(type(target)(target.xfs, tmp_path / "no such folder", target.prefix, target.level))
    path, rendered = gone.write(result, test, tmp_path / "test_7.1.csv", 0)
    assert rendered is None
    assert path.read_bytes() == write_csv(result, tmp_path / "plain.csv").read_bytes()
    kept = SheetAhead(target)
    path, rendered = kept.write(result, test, tmp_path / "test_7.1.csv", 1)
    assert rendered is not None and path.read_bytes() == (tmp_path / "plain.csv").read_bytes()
    spec = channel_sheet(result, test, _dt.datetime(2026, 12, 17))
    book.add_rendered(spec.name, rendered)
    book.apply(BookUpdate(sheets=(spec,)))
    book.commit()
    ws = load_workbook(tmp_path / "out.xlsx", read_only=True)[spec.name]
    first = next(ws.iter_rows(min_row=FIRST_DATA_ROW, max_row=FIRST_DATA_ROW, values_only=True))
    assert np.array_equal(np.array(first[1:], dtype=float).view(np.uint64), result.data[0].view(np.uint64))


def test_a_run_stopped_while_rows_are_rendered_ahead_leaves_the_book_and_no_spool(tmp_path):
    path = _copy(tmp_path)
    before = path.read_bytes()
    seen = []

    def stop(message: str) -> None:
        seen.append(message)
        if "running test 7.1" in message:  # 4.1's rows are in their spool file by now, or being written
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_workbook(path, into=tmp_path / "run.xlsx", tests=["4.1", "7.1"], jobs=1, progress=stop)
    assert any("running test 7.1" in m for m in seen)
    assert path.read_bytes() == before
    assert not (tmp_path / "run.xlsx").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".~")]


def test_a_writers_error_in_the_shared_number_text_fails_its_row_only(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    lines = RowsAhead.csv_lines

    seen: list[int] = []

    def failing(self, time, data, **kw):
        seen.append(1)
        if len(seen) == 2:  # the second test's file (6.1)
            raise ValueError("the number text broke (injected)")
        return lines(self, time, data, **kw)
    monkeypatch.setattr(RowsAhead, "csv_lines", failing)
    report = run_workbook(path, tests=["0", "6.1", "7.1"], jobs=1)
    assert [(t.test_no, t.status) for t in report.tests] == [("0", "ok"), ("6.1", "failed"), ("7.1", "ok")]
    assert "injected" in report.tests[1].message
    assert not (tmp_path / "book results" / "test_6.1.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".~")]
    assert files.load(tmp_path / "book results" / "test_7.1.csv").data.shape[0] > 0


def test_a_loop_picture_is_the_canvas_pixel_for_pixel_as_matplotlibs_own_png(rig):
    import io

    from PIL import Image

    from kcengine.run.rig import run_test
    from kcengine.writeback import charts

    test = read_tests(default_workbook())["4.1"]
    picture = charts.loop_picture(run_test(rig, test), test)
    assert picture is not None
    png = charts.draw_loops(picture)
    figure = charts._FIGURES[len(picture.panels)]
    theirs = io.BytesIO()
    figure.figure.savefig(theirs, format="png", dpi=figure.DPI)  # matplotlib's writer, through PIL
    ours_image, theirs_image = Image.open(io.BytesIO(png)), Image.open(theirs)
    assert ours_image.size == theirs_image.size == (1000, 420)
    assert ours_image.info.get("dpi") == pytest.approx((100, 100), abs=0.01)
    assert np.array_equal(np.asarray(ours_image), np.asarray(theirs_image))
    assert len(np.unique(np.asarray(ours_image).reshape(-1, 4), axis=0)) > 50  # lines and text, not a blank


_HARNESS = r"""
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
size_t kc_sheetxml_row_max(size_t cols);
size_t kc_sheetcsv_row_max(size_t cols);
size_t kc_numtext_max(void);
void kc_clear_upper(void);
size_t kc_sheet_rows(const double *, size_t, size_t, size_t, size_t, const uint32_t *, int, size_t *, char *, size_t);
size_t kc_sheet_csv_rows(const double *, size_t, size_t, size_t, size_t, const uint32_t *, int, size_t *, char *,
                         size_t, size_t, char *, size_t, size_t *);
size_t kc_format_rows(const double *, const double *, size_t, size_t, char, char, size_t *, char *, size_t);
int main(void) {
    enum { ROWS = 40, COLS = 5, CSV = 4 };
    double t[ROWS * COLS], csvt[ROWS * (CSV - 1)], first[ROWS];
    const double special[] = {NAN, INFINITY, -INFINITY, -0.0, 0.0, 5e-324, 1.7976931348623157e308, 0.1, -2.5e-7};
    for (int i = 0; i < ROWS * COLS; i++) t[i] = (i % 7 == 0) ? special[(i / 7) % 9] : (i % 3 ? 1.5 : i * 1.25e-3);
    for (int i = 0; i < ROWS; i++) {
        first[i] = t[i * COLS];
        for (int j = 1; j < CSV; j++) csvt[i * (CSV - 1) + j - 1] = t[i * COLS + j];
    }
    uint32_t xf[COLS] = {2, 3, 0, 3, 3};
    size_t cap = ROWS * kc_sheetxml_row_max(COLS), ccap = ROWS * kc_sheetcsv_row_max(CSV);
    char *a = malloc(cap), *b = malloc(cap), *c = malloc(ccap), *d = malloc(ROWS * CSV * kc_numtext_max());
    size_t prev[2 * COLS], prev2[2 * COLS], csv_n = 0;
    size_t na = kc_sheet_rows(t, ROWS, COLS, 6, 2, xf, 0, prev, a, cap);
    size_t nb = kc_sheet_csv_rows(t, ROWS, COLS, 6, 2, xf, 0, prev2, b, cap, CSV, c, ccap, &csv_n);
    size_t nd = kc_format_rows(first, csvt, ROWS, CSV - 1, ',', '\n', NULL, d, ROWS * CSV * kc_numtext_max());
    kc_clear_upper();
    if (kc_sheet_csv_rows(t, ROWS, COLS, 6, 2, xf, 0, prev2, b, cap - 1, CSV, c, ccap, &csv_n) != (size_t)-1) return 3;
    if (kc_sheet_csv_rows(t, ROWS, COLS, 6, 2, xf, 0, prev2, b, cap, COLS + 1, c, ccap, &csv_n) != (size_t)-1) return 4;
    kc_sheet_csv_rows(t, ROWS, COLS, 6, 2, xf, 0, prev2, b, cap, CSV, c, ccap, &csv_n);
    int ok = na == nb && memcmp(a, b, na) == 0 && csv_n == nd && memcmp(c, d, nd) == 0;
    printf("%s %zu %zu\n", ok ? "same" : "differ", nb, csv_n);
    free(a); free(b); free(c); free(d);
    return ok ? 0 : 1;
}
"""


def test_the_shared_number_text_in_c_is_clean_under_asan_and_ubsan(tmp_path):
    import subprocess

    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is missing: the C sheet-row writer cannot be checked")
    source = Path(native_rows.__file__).resolve().parents[2] / "native"
    harness = tmp_path / "harness.c"
    harness.write_text(_HARNESS)
    exe = tmp_path / "harness"
    flags = ["-O1", "-g", "-Wall", "-Wextra", "-Werror", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
             "-fno-sanitize-recover=all"]
    subprocess.run([gcc, *flags, str(harness), str(source / "sheetxml.c"), str(source / "numtext.c"), "-lm", "-o",
                    str(exe)], check=True, capture_output=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.startswith("same ") and "Sanitizer" not in run.stderr and "runtime error" not in run.stderr
