#!/usr/bin/env python3
"""Benchmark of ``kcrig run --jobs``: the whole standard suite of workbooks/KC_TestSpec.xlsx through
the command line, serially and with ``--jobs N`` side by side (alternating, best of the repeats), end
to end (start-up, reading, simulating, writing the result files). Prints both wall times, the CPU
time of all their processes (the pool's workers included) and the speed-up against the issue's goal
(1.8x with 2 jobs on 2 cores).

Each run is a fresh ``python -m kcengine run`` subprocess writing into a temporary folder.

Then the pool on simulation alone (``run_tests`` from Python, ``keep_results=False``, no files), the
suite three times over, against one rig running the same tests in turn in this process, both timed
from the opening of their rigs (the pool's start-up included): the speed-up the pool itself gives a
batch of variants, where the serial run keeps one CPU busy.

Usage: python benchmarks/bench_parallel.py [--jobs N] [--repeats N] [--format csv|xml|mat|mf4]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import TreeUsage, tree_usage  # noqa: E402
from kcengine.spec import list_tests  # noqa: E402

WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
GOAL = 1.8


def _run(tests: list[str], jobs: int, fmt: str) -> TreeUsage:
    """Wall and CPU time of one ``kcrig run`` of ``tests`` (all its processes); raises if it fails."""
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-") as out:
        argv = [sys.executable, "-m", "kcengine", "run", str(WORKBOOK), "--tests", *tests,
                "--out", out, "--format", fmt, "--quiet", "--jobs", str(jobs)]
        try:
            usage = tree_usage(argv)
        except RuntimeError as exc:
            raise SystemExit(f"kcrig run --jobs {jobs} failed: {exc}") from None
        written = len(list(Path(out).iterdir()))
        if written != len(tests):
            raise SystemExit(f"kcrig run --jobs {jobs}: {written} files written for {len(tests)} tests")
    return usage


def _simulation_only(tests: list[str], jobs: int, repeats: int) -> None:
    """The pool against one rig on the same tests, simulation only (see the module docstring)."""
    import time

    from kcengine import VirtualKCTestRig
    from kcengine.run.pool import run_tests
    from kcengine.run.rig import run_test
    from kcengine.spec import create_tests

    batch = create_tests(tests, WORKBOOK) * 3

    def serial() -> None:
        with VirtualKCTestRig() as rig:
            for test in batch:
                run_test(rig, test)

    def pooled() -> None:
        outcomes = run_tests(batch, jobs=jobs, keep_results=False)
        failed = [o.message for o in outcomes if not o.ok]
        if failed:
            raise SystemExit(f"run_tests: {failed[0]}")

    best = {"serial": float("inf"), "pool": float("inf")}
    for _ in range(repeats):
        for name, action in (("serial", serial), ("pool", pooled)):
            start = time.perf_counter()
            action()
            best[name] = min(best[name], time.perf_counter() - start)
    speedup = best["serial"] / best["pool"]
    print(f"simulation only, the suite 3 times ({len(batch)} tests), best of {repeats}, load average "
          f"{os.getloadavg()[0]:.1f}:")
    print(f"  one rig, in turn       : {best['serial']:8.2f} s")
    print(f"  run_tests, {jobs} workers   : {best['pool']:8.2f} s   (pool start-up included)")
    print(f"  speed-up               : {speedup:8.2f} x   (goal {GOAL} x: ratio {speedup / GOAL:.2f})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2, help="worker processes of the parallel run (default 2)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each (best is kept)")
    ap.add_argument("--format", default="csv", choices=["csv", "xml", "mat", "mf4"], help="result file format")
    args = ap.parse_args(argv)
    tests = list(list_tests(WORKBOOK))
    load = os.getloadavg()[0]  # other work on the machine takes CPUs from the parallel run
    best: dict[int, TreeUsage] = {}
    for _ in range(args.repeats):  # alternating, so that a change in the machine's load hits both
        for jobs in (1, args.jobs):
            usage = _run(tests, jobs, args.format)
            if jobs not in best or usage.wall < best[jobs].wall:
                best[jobs] = usage
    serial, parallel = best[1], best[args.jobs]
    speedup = serial.wall / parallel.wall
    print(f"standard suite through the CLI ({len(tests)} tests, {args.format}), best of {args.repeats}, "
          f"{os.cpu_count()} CPUs, load average {load:.1f} before and {os.getloadavg()[0]:.1f} after:")
    # The serial run writes each file in a thread while the next test simulates: it keeps more than one
    # CPU busy itself, which bounds what the pool can gain over it (CPU / wall: the CPUs used).
    for label, usage in (("serial (--jobs 1)", serial), (f"--jobs {args.jobs}", parallel)):
        print(f"  {label:<22}: {usage.wall:8.2f} s wall, {usage.cpu:6.2f} s CPU (all processes), "
              f"{usage.cpu / usage.wall:4.2f} CPUs busy")
    print(f"  speed-up               : {speedup:8.2f} x   (goal {GOAL} x: ratio {speedup / GOAL:.2f})")
    _simulation_only(tests, args.jobs, args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
