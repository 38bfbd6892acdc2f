#!/usr/bin/env python3
"""Benchmark of ``kcrig run --jobs``: the whole standard suite of workbooks/KC_TestSpec.xlsx through
the command line, serially and with ``--jobs N`` side by side (alternating, best of the repeats), end
to end (start-up, reading, simulating, writing the result files). Prints both wall times and the
speed-up against the issue's goal (1.8x with 2 jobs on 2 cores).

Each run is a fresh ``python -m kcengine run`` subprocess writing into a temporary folder.

Usage: python benchmarks/bench_parallel.py [--jobs N] [--repeats N] [--format csv|xml|mat|mf4]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import child_env  # noqa: E402
from kcengine.spec import list_tests  # noqa: E402

WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
GOAL = 1.8


def _run(tests: list[str], jobs: int, fmt: str) -> float:
    """Wall time of one ``kcrig run`` of ``tests`` (s); raises if it fails."""
    env = child_env()
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-") as out:
        argv = [sys.executable, "-m", "kcengine", "run", str(WORKBOOK), "--tests", *tests,
                "--out", out, "--format", fmt, "--quiet", "--jobs", str(jobs)]
        t0 = time.perf_counter()
        done = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if done.returncode != 0:
            raise SystemExit(f"kcrig run --jobs {jobs} failed ({done.returncode}):\n{done.stderr}")
        written = len(list(Path(out).iterdir()))
        if written != len(tests):
            raise SystemExit(f"kcrig run --jobs {jobs}: {written} files written for {len(tests)} tests")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2, help="worker processes of the parallel run (default 2)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each (best is kept)")
    ap.add_argument("--format", default="csv", choices=["csv", "xml", "mat", "mf4"], help="result file format")
    args = ap.parse_args(argv)
    tests = list(list_tests(WORKBOOK))
    load = os.getloadavg()[0]  # other work on the machine takes CPUs from the parallel run
    serial, parallel = float("inf"), float("inf")
    for _ in range(args.repeats):  # alternating, so that a change in the machine's load hits both
        serial = min(serial, _run(tests, 1, args.format))
        parallel = min(parallel, _run(tests, args.jobs, args.format))
    speedup = serial / parallel
    print(f"standard suite through the CLI ({len(tests)} tests, {args.format}), best of {args.repeats}, "
          f"{os.cpu_count()} CPUs, load average {load:.1f} before and {os.getloadavg()[0]:.1f} after:")
    print(f"  serial                 : {serial:8.2f} s wall")
    print(f"  --jobs {args.jobs:<16d}: {parallel:8.2f} s wall")
    print(f"  speed-up               : {speedup:8.2f} x   (goal {GOAL} x: ratio {speedup / GOAL:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
