#!/usr/bin/env python3
"""Benchmark of ``kcrig run --jobs``: the whole standard suite of workbooks/KC_TestSpec.xlsx through
the command line, serially and with ``--jobs N`` side by side (alternating, best of the repeats), end
to end (start-up, reading, simulating, writing the result files). Prints both wall times, the CPU
time of all their processes (the pool's workers included) and the speed-up against the issue's goal
(1.8x with 2 jobs on 2 cores).

Each run is a fresh ``python -m kcengine run`` subprocess writing into a temporary folder.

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
    return 0


if __name__ == "__main__":
    sys.exit(main())
