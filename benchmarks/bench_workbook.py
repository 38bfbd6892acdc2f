#!/usr/bin/env python3
"""Writing results into the workbook (kcengine.writeback.xlsx.XlsxBook), against issue 10's targets.

The standard suite of workbooks/KC_TestSpec.xlsx is run once (``kcrig run --format mat`` as a child)
and its 31 results loaded; then, alternating, best of N, in this process:

- CSV: every result written as its CSV file (``KCResult.save_csv``), one after the other;
- workbook: every result written as a channel sheet (channel number, name, unit and set-up offset
  over the samples, time in column A) into a copy of the workbook, one commit;
  target: <= 2 x the CSV time;
- one more test: a book that already holds 20 tests' sheets gets one more (and its status cells on
  the Tests sheet): open, apply, commit; target <= 0.5 s;
- what the cells' references would cost (every cell with ``r="B7"``), and zlib in place of ISA-L;
- openpyxl (load, add the sheet, save) on a book holding one test, once, for the note: its time per
  cell, and what that gives for the 20-test book.

CPU times are printed beside the wall times: the machine is shared, and the wall time of the
threaded writer depends on the cores it gets.

Usage: python benchmarks/bench_workbook.py [--repeats N] [--results DIR] [--no-openpyxl]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from benchmarks.common import WORKBOOK, figure, kcrig_command, run_child  # noqa: E402

TARGET_SUITE_FACTOR = 2.0
TARGET_ONE_MORE_S = 0.5
BOOK_TESTS = 20


def channel_sheet(name: str, result) -> object:
    """A channel sheet as the write-back flow (kcengine.writeback.channel_sheet) lays it out: a title,
    channel number, name, unit and set-up offset rows over the samples; the time in column A and the
    channels beside it, each block with its number format."""
    from kcengine.writeback.plan import Cells, Numbers, PageSetup, SheetSpec

    chans = result.channels
    offsets = result.setup_offsets
    head = [["Channel", *[c.number for c in chans]], ["Time", *[c.name for c in chans]], ["s", *[c.unit for c in chans]]]
    return SheetSpec(name, blocks=(Cells(1, 1, [[f"Test {name}"]], styles=("title",)),
                                   Cells(2, 1, head, styles=("header", "header", "unit")),
                                   Cells(5, 1, [["Set-up offset", *[offsets.get(c.name) for c in chans]]],
                                         styles=("note",), number_format="0.000"),
                                   Numbers(6, 1, np.asarray(result.time, dtype=float)[:, None], number_format="0.000"),
                                   Numbers(6, 2, result.data, number_format="0.0000")),
                     freeze=(6, 2), column_widths={1: 10.0}, page=PageSetup(title_rows=(1, 5), title_cols=(1, 1)))


def timed(action: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of ``action()``; CPU counts every thread of this process."""
    wall, cpu = time.perf_counter(), time.process_time()
    action()
    return time.perf_counter() - wall, time.process_time() - cpu


def best(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return min(w for w, _ in runs), min(c for _, c in runs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--results", type=Path, default=None, help="a folder of the suite's .mat results (else run)")
    ap.add_argument("--no-openpyxl", action="store_true", help="leave out the (slow) openpyxl measurement")
    args = ap.parse_args(argv)

    from kcengine.results.files import load
    from kcengine.writeback.plan import BookUpdate, CellUpdate
    from kcengine.writeback.xlsx import XlsxBook, native_rows, rows_text, zipcopy

    with tempfile.TemporaryDirectory(prefix="kcrig-bench-workbook-") as tmp_name:
        tmp = Path(tmp_name)
        folder = args.results
        if folder is None:
            folder = tmp / "suite"
            run_child(kcrig_command("run", str(WORKBOOK), "--out", str(folder), "--format", "mat", "--quiet"))
        files = sorted(folder.glob("test_*.mat"))
        results = [load(p) for p in files]
        names = [f"T{p.stem.removeprefix('test_')}" for p in files]
        specs = [channel_sheet(n, r) for n, r in zip(names, results, strict=True)]
        rows = sum(len(r) for r in results)
        cells = sum(b.data.size for s in specs for b in s.blocks[3:])
        print(f"standard suite: {len(results)} tests, {rows} rows, {cells / 1e6:.1f} M numbers; "
              f"deflate: {'ISA-L' if zipcopy.FAST_DEFLATE else 'zlib'}; "
              f"sheet rows: {'C' if native_rows.load() is not None else 'Python'}")

        def write_csv() -> None:
            out = tmp / "csv"
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir()
            for n, r in zip(names, results, strict=True):
                r.save_csv(out / f"{n}.csv")

        def write_book(threads: int) -> Callable[[], object]:
            def action() -> object:
                path = tmp / "suite.xlsx"
                shutil.copy(WORKBOOK, path)
                book = XlsxBook(path, threads=threads)
                book.apply(BookUpdate(sheets=tuple(specs)))
                return book.commit()
            return action

        runs: dict[str, list[tuple[float, float]]] = {"csv": [], "book": [], "book1": []}
        for _ in range(args.repeats):  # alternating: a load on the machine hits all alike
            runs["csv"].append(timed(write_csv))
            runs["book"].append(timed(write_book(2)))
            runs["book1"].append(timed(write_book(1)))
        csv_s, csv_cpu = best(runs["csv"])
        book_s, book_cpu = best(runs["book"])
        book1_s, book1_cpu = best(runs["book1"])
        csv_mb = sum(p.stat().st_size for p in (tmp / "csv").iterdir()) / 1e6
        book_mb = (tmp / "suite.xlsx").stat().st_size / 1e6
        print(f"the suite written, best of {args.repeats} (CSV {csv_mb:.0f} MB; workbook {book_mb:.0f} MB):")
        print(f"  {'CSV files':<38}: {csv_s:10.4g} s    (CPU {csv_cpu:.3g} s)")
        print(figure("workbook, 2 threads", book_s, "s", TARGET_SUITE_FACTOR * csv_s,
                     note=f"(2 x CSV; CPU {book_cpu:.3g} s = {book_cpu / csv_cpu:.2f} x CSV's)"))
        print(figure("workbook, 1 thread", book1_s, "s", TARGET_SUITE_FACTOR * csv_s,
                     note=f"(2 x CSV; CPU {book1_cpu:.3g} s)"))

        # one more test into a book holding 20
        base = tmp / "twenty.xlsx"
        shutil.copy(WORKBOOK, base)
        book = XlsxBook(base)
        book.apply(BookUpdate(sheets=tuple(specs[:BOOK_TESTS])))
        book.commit()
        extra = specs[BOOK_TESTS]
        status = tuple(CellUpdate("Tests", 6, 40 + k, v, "ok" if k == 0 else "")
                       for k, v in enumerate(("ok", "2026-12-17 03:00", extra.name)))
        work = tmp / "work.xlsx"

        def one_more() -> object:
            book = XlsxBook(work)
            book.apply(BookUpdate(sheets=(extra,), cells=status))
            return book.commit()

        one = []
        for _ in range(args.repeats):
            shutil.copy(base, work)
            one.append(timed(one_more))
        one_s, one_cpu = best(one)
        print(f"one more test into a book of {BOOK_TESTS} tests ({base.stat().st_size / 1e6:.0f} MB), "
              f"best of {args.repeats}:")
        print(figure("open, apply, commit", one_s, "s", TARGET_ONE_MORE_S, note=f"(CPU {one_cpu:.3g} s)"))

        # what the choices cost: every cell's reference, and zlib instead of ISA-L
        data = [np.column_stack([s.blocks[3].data, s.blocks[4].data]) for s in specs]
        lib = native_rows.load()
        if lib is not None:
            def gen(all_refs: bool) -> int:
                return sum(len(c) for d in data
                           for c in native_rows.rows(lib, d, 5, 1, np.zeros(d.shape[1], np.uint32), 1 << 18,
                                                     all_refs=all_refs))
            size = {}
            t_refs = {}
            for all_refs in (False, True):
                started = time.process_time()
                size[all_refs] = gen(all_refs)
                t_refs[all_refs] = time.process_time() - started
            print(f"  sheet XML without / with every cell's r: {size[False] / 1e6:.0f} / {size[True] / 1e6:.0f} MB, "
                  f"CPU {t_refs[False]:.2f} / {t_refs[True]:.2f} s (before deflate)")
        sample = b"".join(bytes(c) for c in rows_text.number_rows(data[len(data) // 2], 5, 1))
        import zlib

        for label, fn in (("ISA-L level 1", lambda: zipcopy.deflate_chunks([sample], 1)),
                          ("zlib level 1", lambda: zlib.compress(sample, 1)),
                          ("zlib level 6", lambda: zlib.compress(sample, 6))):
            w, c = best([timed(fn) for _ in range(3)])
            out = fn()
            n = len(out[0] if isinstance(out, tuple) else out)
            print(f"  deflate of one sheet ({len(sample) / 1e6:.0f} MB), {label:<14}: CPU {c * 1e3:6.0f} ms, "
                  f"{len(sample) / c / 1e6:5.0f} MB/s, {n / len(sample):.3f} of the size")

        if not args.no_openpyxl:
            import openpyxl

            small = tmp / "one.xlsx"
            shutil.copy(WORKBOOK, small)
            book = XlsxBook(small)
            book.apply(BookUpdate(sheets=(specs[BOOK_TESTS + 1],)))
            book.commit()

            def openpyxl_add() -> None:
                wb = openpyxl.load_workbook(small)
                ws = wb.create_sheet(extra.name)
                for t, row in zip(extra.blocks[3].data[:, 0].tolist(), extra.blocks[4].data.tolist(), strict=True):
                    ws.append([t, *row])
                wb.save(tmp / "openpyxl.xlsx")

            w, _ = timed(openpyxl_add)
            def numbers(spec) -> int:
                return sum(b.data.size for b in spec.blocks[3:])

            n_cells = numbers(specs[BOOK_TESTS + 1]) + numbers(extra)
            per_cell = w / n_cells
            book_cells = sum(numbers(s) for s in specs[: BOOK_TESTS + 1])
            print(f"openpyxl, once: load a book of one test, add one, save: {w:.1f} s for {n_cells / 1e6:.2f} M cells "
                  f"({per_cell * 1e6:.1f} us a cell); the {BOOK_TESTS}-test book re-saved: ~{per_cell * book_cells:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
