#!/usr/bin/env python3
"""Benchmark of the whole standard test suite of workbooks/KC_TestSpec.xlsx, end to end.

Reads every test of the workbook, runs each on the real FMU (set-up included, as every run starts
from a reset FMU) and prints the simulated time over the wall time (real-time factor) against the
issue's target (500x). The workbook is only read; nothing is written.

Usage: python benchmarks/bench_suite.py [--repeats N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kcengine import VirtualKCTestRig, run_test  # noqa: E402
from kcengine.spec import read_tests  # noqa: E402

WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
TARGET_RTF = 500.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3, help="runs of the suite (best is kept)")
    args = ap.parse_args(argv)
    tests = list(read_tests(WORKBOOK).values())
    best, simulated = float("inf"), 0.0
    with VirtualKCTestRig() as rig:
        run_test(rig, tests[0])  # warm-up
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            simulated = 0.0
            for test in tests:
                result = run_test(rig, test)
                simulated += float(result.time[-1] - result.time[0])
            best = min(best, time.perf_counter() - t0)
    rtf = simulated / best
    print(f"standard suite: {len(tests)} tests, {simulated:.0f} s simulated, best of {args.repeats}: {best:.2f} s wall")
    print(f"  real-time factor       : {rtf:8.0f} x   (target {TARGET_RTF:.0f} x: ratio {rtf / TARGET_RTF:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
