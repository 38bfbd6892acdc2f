#!/usr/bin/env python3
"""What a user waits for around the model: start-up, one test through the CLI, the engine's cost per
run, writing each result format, the FMU's extraction, and memory. Printed against issue 9's targets.

- start-up: ``kcrig --help`` as a child process (<= 0.3 s);
- one test through the CLI: ``kcrig run WORKBOOK --tests 4.1`` writing its CSV, child process
  (<= 1.5 x the start-up target, and the ratio to the measured ``--help`` beside it);
- the engine's cost per run with the empty FMU: ``rig.run`` of a 45 s bounce test at 100 Hz less the
  time inside the C step loop (planning the inputs, the result's gather and scale, the metadata;
  <= 3 ms), and the same for workbook test 4.1 (its set-up and planning included);
- writing, each format on its own: test 4.1 on the real FMU, the best time to write its result as
  CSV, MAT, MDF4 and XML against the best time to simulate it (a file costs no more than the run),
  and the number text of CSV and XML alone (numtext.c, ns a value);
- the FMU's extraction (the zip opened by every new rig) and the whole opening of a rig;
- memory: a 1000 Hz 45 s test (45 000 samples) simulated and written as CSV in a child process, its
  peak resident memory (<= 300 MB).

Usage: python benchmarks/bench_io.py [--repeats N]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import (  # noqa: E402
    EMPTY_FMU,
    FULL_FMU,
    WORKBOOK,
    LoopClock,
    best_child,
    figure,
    kcrig_command,
    run_child,
)

TARGET_STARTUP_S = 0.3
TARGET_ONE_TEST_FACTOR = 1.5
TARGET_ENGINE_MS = 3.0
TARGET_RSS_1KHZ_MB = 300.0
WRITE_FORMATS = ("csv", "mat", "mf4", "xml")

LONG_TEST = """
import sys
from kcengine import VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule
from kcengine.results.files import save
with VirtualKCTestRig() as rig:
    result = rig.run(bounce_schedule(period_s=45.0, cycles=1, sample_rate=1000.0))
save(result, sys.argv[1])
assert len(result) >= 45000, len(result)
"""


def best_of(repeats: int, action, clock=time.perf_counter) -> float:
    """The least time ``action`` took in ``repeats`` runs, by ``clock`` (``time.process_time``: this
    process's CPU time, user and system (the kernel's file copy included), which the shared machine's
    other processes do not add to)."""
    best = float("inf")
    for _ in range(repeats):
        started = clock()
        action()
        best = min(best, clock() - started)
    return best


def startup(repeats: int, tmp: Path) -> None:
    help_s, _ = best_child(kcrig_command("--help"), repeats)
    out = tmp / "one"
    one_s, _ = best_child(kcrig_command("run", str(WORKBOOK), "--tests", "4.1", "--out", str(out), "--quiet"),
                          repeats)
    print(f"start-up and one test, child processes, best of {repeats}:")
    print(figure("kcrig --help", help_s, "s", TARGET_STARTUP_S))
    print(figure("one test (4.1) through the CLI, CSV", one_s, "s", TARGET_ONE_TEST_FACTOR * TARGET_STARTUP_S,
                 note=f"(1.5 x the start-up target; {one_s / help_s:.1f} x the measured --help)"))


def engine_cost(repeats: int) -> None:
    from kcengine import VirtualKCTestRig
    from kcengine.plan.standard import bounce_schedule
    from kcengine.spec import create_tests

    schedule = bounce_schedule(amplitude_m=0.05, period_s=45.0, cycles=1, sample_rate=100.0)
    test = create_tests(["4.1"], WORKBOOK)[0]
    clock = LoopClock()
    cost = {"bounce": float("inf"), "4.1": float("inf")}
    whole = dict(cost)
    loop = dict(cost)
    samples: dict[str, int] = {}
    with VirtualKCTestRig(EMPTY_FMU) as rig, clock.installed():
        for case in (schedule, test):  # warm-up
            rig.run(case)
        for _ in range(repeats * 3):
            for key, case in (("bounce", schedule), ("4.1", test)):
                clock.reset()
                started = time.perf_counter()
                result = rig.run(case)
                elapsed = time.perf_counter() - started
                cost[key] = min(cost[key], elapsed - clock.seconds)
                whole[key] = min(whole[key], elapsed)
                loop[key] = min(loop[key], clock.seconds)
                samples[key] = len(result)
    print(f"engine cost per run, empty FMU (rig.run less the time inside the C step loop), best of {repeats * 3}:")
    for key, label in (("bounce", f"bounce schedule, {samples['bounce']} samples"),
                       ("4.1", f"test 4.1 (plan, set-up), {samples['4.1']} samples")):
        # the whole run beside it: work moved into the C loop would lower the figure, not the wait
        print(figure(label, cost[key] * 1e3, "ms", TARGET_ENGINE_MS,
                     note=f"(whole rig.run {whole[key] * 1e3:.2f} ms, C loop {loop[key] * 1e3:.2f} ms)"))


def writing(repeats: int, tmp: Path) -> None:
    from kcengine import VirtualKCTestRig
    from kcengine.results.files import save
    from kcengine.spec import create_tests

    test = create_tests(["4.1"], WORKBOOK)[0]
    with VirtualKCTestRig(FULL_FMU) as rig:
        result = rig.run(test)
        simulate = best_of(repeats, lambda: rig.run(test))
        simulate_cpu = best_of(repeats, lambda: rig.run(test), time.process_time)
    for fmt in WRITE_FORMATS:
        save(result, tmp / f"warm.{fmt}")  # imports (asammdf, scipy.io) outside the timing
    from kcengine.native import text_on_two_cpus

    written = {fmt: float("inf") for fmt in WRITE_FORMATS}
    written_cpu = dict(written)
    one_cpu = {"csv": float("inf"), "xml": float("inf")}  # the text on one CPU, side by side
    for _ in range(repeats):
        for fmt in WRITE_FORMATS:
            for clock, best in ((time.perf_counter, written), (time.process_time, written_cpu)):
                (tmp / f"r.{fmt}").unlink(missing_ok=True)  # a new file, as kcrig run writes (freeing the old: ~15 ms)
                best[fmt] = min(best[fmt], best_of(1, lambda f=fmt: save(result, tmp / f"r.{f}"), clock))
        text_on_two_cpus.set_text_cpus(1)
        for fmt in one_cpu:
            (tmp / f"one.{fmt}").unlink(missing_ok=True)
            one_cpu[fmt] = min(one_cpu[fmt], best_of(1, lambda f=fmt: save(result, tmp / f"one.{f}")))
        text_on_two_cpus.set_text_cpus(None)
    print(f"writing test 4.1 ({len(result)} samples x {len(result.channels)} channels, real FMU), best of {repeats}; "
          f"simulating it took {simulate * 1e3:.0f} ms ({simulate_cpu * 1e3:.0f} ms CPU):")
    for fmt in WRITE_FORMATS:
        size = (tmp / f"r.{fmt}").stat().st_size / 1e6
        cpu_ratio = simulate_cpu / written_cpu[fmt]
        print(figure(f"write {fmt.upper()}", written[fmt] * 1e3, "ms", simulate * 1e3,
                     note=f"{size:.1f} MB; CPU {written_cpu[fmt] * 1e3:.1f} ms, ratio {cpu_ratio:.2f} to the "
                          "simulation's CPU (target: the simulation's time)"))
    for fmt, best in one_cpu.items():
        print(f"  {fmt.upper()} with its text on one CPU: {best * 1e3:.2f} ms; on {text_on_two_cpus.text_cpus()} "
              f"(kcengine/native/text_on_two_cpus.py): {written[fmt] * 1e3:.2f} ms, {best / written[fmt]:.2f} x")
    number_text(repeats, result)


def number_text(repeats: int, result) -> None:
    """What CSV and XML spend on their numbers: numtext.c alone on the result, rows (CSV, a value
    with the bits of the one above copied) and columns (XML), in ns a value (no target of its own)."""
    import numpy as np

    from kcengine import native

    lib = native.load()
    if lib is None:
        print(f"  number text: the C library is unavailable ({native.unavailable_reason()})")
        return
    by_channel = np.ascontiguousarray(result.data.T)
    values = result.data.size + result.time.size
    rows = best_of(repeats, lambda: sum(len(c) for c in native.format_rows(lib, result.time, result.data)))
    columns = best_of(repeats, lambda: [sum(len(c) for c in native.format_column(lib, v, 10)) for v in by_channel])
    print(f"  number text alone (numtext.c), {values / 1e6:.2f} M values: rows (CSV) {rows * 1e3:.1f} ms, "
          f"{rows / values * 1e9:.1f} ns a value; columns (XML) {columns * 1e3:.1f} ms, "
          f"{columns / values * 1e9:.1f} ns a value")


def extraction(repeats: int) -> None:
    from fmpy import extract

    from kcengine import VirtualKCTestRig

    def extract_once() -> None:
        shutil.rmtree(extract(str(FULL_FMU)), ignore_errors=True)

    def open_rig() -> None:
        VirtualKCTestRig(FULL_FMU).close()

    print(f"opening a rig, best of {repeats}:")
    print(f"  FMU extraction (zip)                  : {best_of(repeats, extract_once) * 1e3:10.4g} ms")
    print(f"  VirtualKCTestRig() and close()        : {best_of(repeats, open_rig) * 1e3:10.4g} ms")


def memory(tmp: Path) -> None:
    wall, rss = run_child([sys.executable, "-c", LONG_TEST, str(tmp / "long.csv")])
    print("memory, child process:")
    print(figure("1000 Hz 45 s test + CSV, peak memory", rss, "MB", TARGET_RSS_1KHZ_MB,
                 note=f"({wall:.1f} s wall)"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each measurement (best is kept)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-io-") as folder:
        tmp = Path(folder)
        startup(args.repeats, tmp)
        engine_cost(args.repeats)
        writing(args.repeats, tmp)
        extraction(args.repeats)
        memory(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
