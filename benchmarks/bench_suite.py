#!/usr/bin/env python3
"""The whole standard test suite of workbooks/KC_TestSpec.xlsx end to end, as a user runs it.

``kcrig run workbooks/KC_TestSpec.xlsx --out DIR --format F`` as a child process (start-up, reading
the workbook, every test on the real FMU, writing every result file), for CSV, MAT and MDF4 in turn
(alternating, best of N), with the tests run side by side as by default; then once more each for its
memory: the largest peak resident memory of any one process (the CLI's or a worker's) and the peak of
all of them together (proportional set sizes summed, sampled from /proc). Printed against the
targets of issue 9: CSV <= 2 s wall (>= 750x real time, the simulated time of the 31 tests over the
wall time), MAT and MDF4 no slower than 1.5x the CSV run, peak memory <= 200 MB.

Usage: python benchmarks/bench_suite.py [--repeats N]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import WORKBOOK, best_child, figure, kcrig_command, tree_memory  # noqa: E402

TARGET_CSV_S = 2.0
TARGET_RTF = 750.0
TARGET_BINARY_RATIO = 1.5
TARGET_RSS_MB = 200.0
FORMATS = ("csv", "mat", "mf4")


def simulated_seconds(folder: Path) -> tuple[int, float]:
    """(tests, simulated time in s) of the result files in ``folder``."""
    from kcengine.results.files import load

    files = sorted(folder.glob("test_*.mat"))
    total = 0.0
    for path in files:
        time = load(path).time
        total += float(time[-1] - time[0])
    return len(files), total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3, help="runs of the suite per format (best is kept)")
    args = ap.parse_args(argv)
    best = {fmt: (float("inf"), 0.0) for fmt in FORMATS}
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-suite-") as tmp:
        out = {fmt: Path(tmp) / fmt for fmt in FORMATS}
        for _ in range(args.repeats):  # alternate, so that load on the machine hits all formats alike
            for fmt in FORMATS:
                shutil.rmtree(out[fmt], ignore_errors=True)
                wall, rss = best_child(kcrig_command("run", str(WORKBOOK), "--out", str(out[fmt]),
                                                     "--format", fmt, "--quiet"), 1)
                best[fmt] = (min(best[fmt][0], wall), max(best[fmt][1], rss))
        memory = {}
        for fmt in FORMATS:  # apart from the timed runs: sampling /proc costs CPU
            shutil.rmtree(out[fmt], ignore_errors=True)
            _, largest, together = tree_memory(kcrig_command("run", str(WORKBOOK), "--out", str(out[fmt]),
                                                             "--format", fmt, "--quiet"))
            memory[fmt] = (max(largest, best[fmt][1]), together)
        tests, simulated = simulated_seconds(out["mat"])
        megabytes = {fmt: sum(p.stat().st_size for p in out[fmt].iterdir()) / 1e6 for fmt in FORMATS}
    csv_wall = best["csv"][0]
    print(f"standard suite through the CLI: {tests} tests, {simulated:.0f} s simulated, best of {args.repeats} "
          "(start-up, workbook, simulation and files included)")
    print(figure("suite, CSV, wall", csv_wall, "s", TARGET_CSV_S, note=f"{megabytes['csv']:.0f} MB written"))
    print(figure("suite, CSV, real-time factor", simulated / csv_wall, "x", TARGET_RTF, higher_is_better=True))
    for fmt in ("mat", "mf4"):
        print(figure(f"suite, {fmt.upper()} / CSV wall", best[fmt][0] / csv_wall, "", TARGET_BINARY_RATIO,
                     note=f"{best[fmt][0]:.2f} s, {megabytes[fmt]:.0f} MB written"))
    for fmt in FORMATS:
        print(figure(f"suite, {fmt.upper()}, peak memory, a process", memory[fmt][0], "MB", TARGET_RSS_MB,
                     note=f"(all processes together, PSS: {memory[fmt][1]:.0f} MB)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
