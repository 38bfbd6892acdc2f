#!/usr/bin/env python3
"""Writing results into the workbook, as the user waits for it, against issue 10's targets.

End to end (children, alternating, best of N):

- ``kcrig run KC_TestSpec.xlsx --out DIR`` (the standard suite as CSV files) against
  ``kcrig run KC_TestSpec.xlsx --write-back --into X.xlsx`` (the same suite into a copy of the book:
  channel sheets, charts sheets with their loop pictures, result files, Summary, Metrics, Log);
  target: the write-back <= 2 x the CSV run, in wall time and in CPU time (user + system of every
  process of the run: pool workers and the picture process are the forkserver's children, which the
  parent's rusage does not see, so they are sampled from /proc); also both with ``--jobs 1``. On a
  shared 2-core machine the CPU ratio is the one that holds: the wall ratio moves with the other users.

In this process (the suite's results loaded once), best of N:

- each test's job rendering its channel rows ahead (:mod:`kcengine.writeback.xlsx.ahead`) beside its
  CSV file (one number text for both), then the commit that copies them: what a write-back does;
- the commit alone, every row rendered there (a book adapter that takes no rows ahead): the suite's channel and charts sheets (made by the write-back's own
  :func:`~kcengine.writeback.channel_sheet.channel_sheet` and :func:`~kcengine.writeback.charts.chart_sheet`)
  into a copy of the book, one commit; beside it the same with the channel cells in General (no
  number format on every cell: what the 4 decimals cost);
- one more test: a book that already holds 20 tests' sheets gets one more (and its status cells on
  the Tests sheet): open, apply, commit; target <= 0.5 s;
- the result file of each test in each format (CSV, MAT, MDF4; CPU and size): the write-back's
  Result format default is chosen by this;
- a loop picture (:func:`~kcengine.writeback.charts.picture_of`): CPU per picture.

Usage: python benchmarks/bench_workbook.py [--repeats N] [--results DIR] [--no-cli] [--against CHECKOUT]
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import WORKBOOK, _descendants, child_env, figure, kcrig_command, run_child  # noqa: E402

TARGET_SUITE_FACTOR = 2.0
TARGET_ONE_MORE_S = 0.5
BOOK_TESTS = 20


def timed(action: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of ``action()``; CPU counts every thread of this process."""
    wall, cpu = time.perf_counter(), time.process_time()
    action()
    return time.perf_counter() - wall, time.process_time() - cpu


def _cpu_s(pid: int) -> float:
    """The user + system CPU seconds of process ``pid`` itself so far (0 when it is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def timed_child(argv: Sequence[str], interval_s: float = 0.01, root: Path = ROOT) -> tuple[float, float]:
    """(wall, CPU) seconds of the child ``argv`` run to its end, in the checkout ``root``. CPU: the
    child's and every process below it (pool workers, the picture process, the forkserver that forks
    them: not children the child waits for, so its rusage misses them), each sampled from /proc every
    ``interval_s`` until it ends (a process's last interval is missed). Raises RuntimeError with the
    child's stderr when it fails."""
    seen: dict[int, float] = {}
    env = {**child_env(), "PYTHONPATH": str(root)}
    with tempfile.TemporaryFile() as err:
        started = time.perf_counter()
        proc = subprocess.Popen(list(argv), cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=err)
        while proc.poll() is None:
            for pid in _descendants(proc.pid):
                seen[pid] = max(seen.get(pid, 0.0), _cpu_s(pid))
            time.sleep(interval_s)
        wall = time.perf_counter() - started
        if proc.returncode != 0:
            err.seek(0)
            raise RuntimeError(f"{' '.join(argv)} failed: {err.read().decode()[-2000:]}")
    return wall, sum(seen.values())


def best(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return min(w for w, _ in runs), min(c for _, c in runs)


def end_to_end(tmp: Path, repeats: int, against: Path | None = None) -> None:
    """The CLI, CSV run against write-back, both with the default jobs and with --jobs 1; with
    ``against`` (another checkout, e.g. the commit before a change, built) its runs alternate with
    this tree's and both are printed."""
    trees = {"this tree": ROOT} if against is None else {"this tree": ROOT, f"against {against}": against}
    runs: dict[tuple[str, str], list[tuple[float, float]]] = {}
    sizes: dict[str, tuple[float, float]] = {}
    for _ in range(repeats):  # alternating: a load on the machine hits all alike
        for label, root in trees.items():
            plain_dir, into = tmp / "plain", tmp / "run.xlsx"
            book = str(root / WORKBOOK.relative_to(ROOT))

            def plain(*extra: str, root: Path = root, plain_dir: Path = plain_dir, book: str = book
                      ) -> tuple[float, float]:
                shutil.rmtree(plain_dir, ignore_errors=True)
                return timed_child(kcrig_command("run", book, "--out", str(plain_dir), "--quiet", *extra), root=root)

            def write_back(*extra: str, root: Path = root, into: Path = into, book: str = book) -> tuple[float, float]:
                into.unlink(missing_ok=True)
                shutil.rmtree(tmp / "run results", ignore_errors=True)
                return timed_child(kcrig_command("run", book, "--write-back", "--into", str(into), "--quiet", *extra),
                                   root=root)

            runs.setdefault((label, "plain"), []).append(plain())
            runs.setdefault((label, "back"), []).append(write_back())
            runs.setdefault((label, "plain1"), []).append(plain("--jobs", "1"))
            runs.setdefault((label, "back1"), []).append(write_back("--jobs", "1"))
            sizes[label] = (into.stat().st_size / 1e6, sum(p.stat().st_size for p in plain_dir.iterdir()) / 1e6)
    for label in trees:
        plain_s, plain_cpu = best(runs[(label, "plain")])
        back_s, back_cpu = best(runs[(label, "back")])
        plain1_s, plain1_cpu = best(runs[(label, "plain1")])
        back1_s, back1_cpu = best(runs[(label, "back1")])
        print(f"{label}: the standard suite through the CLI, best of {repeats} (workbook written "
              f"{sizes[label][0]:.0f} MB, CSV files {sizes[label][1]:.0f} MB; CPU: every process of the run):")
        print(f"  {'kcrig run (CSV files)':<38}: {plain_s:10.4g} s    (CPU {plain_cpu:.3g} s; "
              f"--jobs 1: {plain1_s:.3g} s, CPU {plain1_cpu:.3g} s)")
        print(figure("kcrig run --write-back --into", back_s, "s", TARGET_SUITE_FACTOR * plain_s,
                     note=f"(2 x the CSV run; {back_s / plain_s:.2f} x)"))
        print(figure("  its CPU", back_cpu, "s", TARGET_SUITE_FACTOR * plain_cpu,
                     note=f"(2 x the CSV run's; {back_cpu / plain_cpu:.2f} x)"))
        print(figure("  --jobs 1, CPU", back1_cpu, "s", TARGET_SUITE_FACTOR * plain1_cpu,
                     note=f"(2 x the CSV run's; {back1_cpu / plain1_cpu:.2f} x; wall {back1_s:.3g} s)"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--results", type=Path, default=None, help="a folder of the suite's .mat results (else run)")
    ap.add_argument("--no-cli", action="store_true", help="leave out the end-to-end runs of the CLI")
    ap.add_argument("--against", type=Path, default=None,
                    help="another checkout (built) whose CLI runs alternate with this tree's, e.g. the commit "
                         "before a change: git archive REV | tar -x -C DIR, then build it")
    args = ap.parse_args(argv)

    from kcengine.results.files import load, save
    from kcengine.spec.workbook import read_tests
    from kcengine.writeback.channel_sheet import TIME_FORMAT, VALUE_FORMAT, channel_sheet, sheet_name
    from kcengine.writeback.charts import chart_sheet, picture_of
    from kcengine.writeback.file_writer import SheetAhead
    from kcengine.writeback.plan import BookUpdate, CellUpdate, Numbers
    from kcengine.writeback.xlsx import XlsxBook

    with tempfile.TemporaryDirectory(prefix="kcrig-bench-workbook-") as tmp_name:
        tmp = Path(tmp_name)
        if not args.no_cli:
            end_to_end(tmp, args.repeats, args.against.resolve() if args.against else None)

        folder = args.results
        if folder is None:
            folder = tmp / "suite"
            run_child(kcrig_command("run", str(WORKBOOK), "--out", str(folder), "--format", "mat", "--quiet"))
        tests = read_tests(WORKBOOK)
        files = sorted(folder.glob("test_*.mat"))
        runs = [(tests[p.stem.removeprefix("test_")], load(p)) for p in files]
        ran_at = _dt.datetime(2026, 12, 17, 3, 0)
        channels = [channel_sheet(result, test, ran_at) for test, result in runs]
        charts = [chart_sheet(result, test) for test, result in runs]
        sheets = tuple(s for pair in zip(channels, charts, strict=True) for s in pair if s is not None)

        def general(spec):  # the channel cells without their number format (General)
            return dataclasses.replace(spec, blocks=tuple(
                dataclasses.replace(b, number_format="") if isinstance(b, Numbers) and b.col > 1 else b
                for b in spec.blocks))

        general_sheets = tuple(general(s) if any(s is c for c in channels) else s for s in sheets)
        numbers = sum(b.data.size for s in channels for b in s.blocks if isinstance(b, Numbers))
        print(f"in this process: {len(runs)} results, {numbers / 1e6:.1f} M numbers, "
              f"{sum(c is not None for c in charts)} charts sheets")

        def commit(these: tuple) -> Callable[[], object]:
            def action() -> object:
                path = tmp / "suite.xlsx"
                shutil.copy(WORKBOOK, path)
                book = XlsxBook(path)
                book.apply(BookUpdate(sheets=these))
                return book.commit()
            return action

        timings: dict[str, list[tuple[float, float]]] = {"styled": [], "general": []}
        for _ in range(args.repeats):
            timings["styled"].append(timed(commit(sheets)))
            timings["general"].append(timed(commit(general_sheets)))
        (s_s, s_cpu), (g_s, g_cpu) = best(timings["styled"]), best(timings["general"])
        print(f"  {'commit: the suite into the book':<38}: {s_s:10.4g} s    (CPU {s_cpu:.3g} s; "
              f"{(tmp / 'suite.xlsx').stat().st_size / 1e6:.0f} MB)")
        print(f"  {'  the channel cells in General':<38}: {g_s:10.4g} s    (CPU {g_cpu:.3g} s: "
              f"{100 * (g_cpu / s_cpu - 1):+.0f} % CPU)")

        # each test's job rendering its channel rows ahead beside its CSV file, then the commit copying them
        def ahead_then_commit() -> tuple[tuple[float, float], tuple[float, float]]:
            path, out = tmp / "suite.xlsx", tmp / "ahead"
            shutil.copy(WORKBOOK, path)
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir()
            book = XlsxBook(path)
            target = book.render_ahead((TIME_FORMAT, VALUE_FORMAT))
            assert target is not None, "no C sheet-row writer: nothing is rendered ahead"
            job = SheetAhead(target)

            def jobs() -> None:
                for k, (test, result) in enumerate(runs):
                    rendered = job.write(result, test, out / f"test_{test.test_no}.csv", k)[1]
                    if rendered is not None:
                        book.add_rendered(sheet_name(test.test_no), rendered)

            ahead = timed(jobs)
            return ahead, timed(commit_ahead(book))

        def commit_ahead(book: XlsxBook) -> Callable[[], object]:
            def action() -> object:
                book.apply(BookUpdate(sheets=sheets))
                return book.commit()
            return action

        both = [ahead_then_commit() for _ in range(args.repeats)]
        (j_s, j_cpu), (a_s, a_cpu) = best([b[0] for b in both]), best([b[1] for b in both])
        print(f"  {'rows rendered ahead + CSV files (jobs)':<38}: {j_s:10.4g} s    (CPU {j_cpu:.3g} s, in the "
              "workers or the writer thread as the results arrive)")
        print(f"  {'  then the commit':<38}: {a_s:10.4g} s    (CPU {a_cpu:.3g} s: copies the rows)")

        # one more test into a book holding 20
        base = tmp / "twenty.xlsx"
        shutil.copy(WORKBOOK, base)
        book = XlsxBook(base)
        book.apply(BookUpdate(sheets=tuple(channels[:BOOK_TESTS])))
        book.commit()
        extra = channels[BOOK_TESTS]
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
        print(figure(f"one more test into a book of {BOOK_TESTS}", one_s, "s", TARGET_ONE_MORE_S,
                     note=f"(CPU {one_cpu:.3g} s; the book {base.stat().st_size / 1e6:.0f} MB)"))

        # the result files, each format (the Result format default)
        formats: dict[str, list[tuple[float, float]]] = {".csv": [], ".mat": [], ".mf4": []}
        size: dict[str, float] = {}
        for _ in range(args.repeats):
            for suffix in formats:
                out = tmp / f"files{suffix}"
                shutil.rmtree(out, ignore_errors=True)
                out.mkdir()
                formats[suffix].append(timed(lambda out=out, suffix=suffix: [
                    save(result, out / f"test_{test.test_no}{suffix}") for test, result in runs]))
                size[suffix] = sum(p.stat().st_size for p in out.iterdir()) / 1e6
        csv_cpu = best(formats[".csv"])[1]
        print("  result files of the suite (CPU, size): " + "; ".join(
            f"{s.lstrip('.')} {best(r)[1]:.2f} s ({best(r)[1] / csv_cpu:.2f} x CSV), {size[s]:.0f} MB"
            for s, r in formats.items()))

        # a loop picture (the kept figures already drawn once by chart_sheet above)
        looped = [(t, r) for t, r in runs if picture_of(r, t, 1, 1) is not None]
        started = time.process_time()
        for test, result in looped:
            picture_of(result, test, 1, 1)
        per = (time.process_time() - started) / max(1, len(looped))
        print(f"  {'a loop picture (PNG, every sample)':<38}: {per * 1e3:10.0f} ms CPU ({len(looped)} in the suite)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
