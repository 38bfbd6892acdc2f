#!/usr/bin/env python3
"""FMU benchmark: cost per communication step and real-time factor, printed as ratios.

Measured side by side in one run, alternating the FMUs, best of several repeats (the machine is
shared and noisy, so absolute times wander while the ratios hold):

- per-step cost of the full vehicle in kcengine's C step loop (``kcengine.native``: set inputs,
  fmi2DoStep, read outputs; timed around the loop's calls alone, not whole ``rig.run`` calls divided
  by steps) against the empty FMU built by the same chain with the same variables in the same loop
  (the floor: FMI and I/O cost only), and the floor of kcengine's Python step loop beside it;
- real-time factor of a 45 s bounce test sampled at 100 Hz, end to end through
  ``VirtualKCTestRig.run`` (set-up included), against the issue's target (500x) and the product
  goal (2000x).

With ``--baseline OLD.fmu`` (a full-vehicle FMU built from an earlier commit) the old build runs in the same
alternation and its step and real-time factor are printed beside the new ones (before / after).

With ``--callgrind`` it counts instead the instructions inside fmi2DoStep over the three standard 45 s sweeps
of the compliant car (bounce, roll, steer; ``valgrind --tool=callgrind``, deterministic where times are not),
of this build and of the baseline when given: each FMU's binary driven by fmu/tests/step_driver.c compiled
against the FMU's own sources/ (its variables and GUID).

Usage: python benchmarks/bench_fmu.py [--repeats N] [--baseline OLD.fmu] [--callgrind]
"""

from __future__ import annotations

import argparse
import contextlib
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import LoopClock, figure  # noqa: E402
from kcengine import VirtualKCTestRig, native  # noqa: E402
from kcengine.plan.standard import bounce_schedule  # noqa: E402

FULL = ROOT / "fmu" / "build" / "VirtualKCRig.fmu"
EMPTY = ROOT / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
TARGET_KINEMATIC = 500.0   # issue 2: the kinematic full vehicle
TARGET_COMPLIANT = 1000.0  # issue 3: the compliant full vehicle (bushings, column, friction element)
GOAL_RTF = 2000.0  # issue 9: a 45 s compliant test at 100 Hz through rig.run
TARGET_STEP_US = 5.0  # issue 9: the compliant model's step in the C loop


def time_run(rig: VirtualKCTestRig, schedule, clock: LoopClock) -> tuple[float, float]:
    """(wall time of rig.run, time per step inside the C loop in s)."""
    clock.reset()
    t0 = time.perf_counter()
    rig.run(schedule)
    wall = time.perf_counter() - t0
    return wall, clock.seconds / clock.steps if clock.steps else float("nan")


STEP_DRIVER = ROOT / "fmu" / "tests" / "step_driver.c"
SWEEPS = ("bounce", "roll", "steer")


def count_instructions(fmu: Path, work: Path) -> dict[str, tuple[int, int]]:
    """Instructions inside fmi2DoStep and solver iterations of each standard sweep: {sweep: (instructions,
    iterations)}. Extracts the FMU into ``work``, builds the step driver against its sources/ and runs it under
    callgrind; raises RuntimeError naming the step that failed."""
    import fmpy

    with zipfile.ZipFile(fmu) as z:
        z.extractall(work)
    binary = work / "binaries" / "linux64" / "VirtualKCRig.so"
    driver = work / "step_driver"
    c_code = Path(fmpy.__file__).parent / "c-code"
    build = subprocess.run(["gcc", "-O2", "-std=c99", f"-I{work / 'sources'}", f"-I{c_code}", str(STEP_DRIVER),
                            "-o", str(driver), "-ldl", "-lm"], capture_output=True, text=True, check=False)
    if build.returncode != 0:
        raise RuntimeError(f"{fmu.name}: building the step driver failed:\n{build.stderr}")
    counts = {}
    for sweep in SWEEPS:
        run = subprocess.run(["valgrind", "--tool=callgrind", "--toggle-collect=fmi2DoStep",
                              f"--callgrind-out-file={work / ('callgrind.' + sweep)}", str(driver), str(binary),
                              (work / "resources").as_uri(), sweep], capture_output=True, text=True, check=False)
        collected = re.search(r"Collected : (\d+)", run.stderr)
        iterations = re.search(r"iterations (\d+)", run.stdout)
        if run.returncode != 0 or not collected or not iterations:
            raise RuntimeError(f"{fmu.name}, {sweep}: the step driver under callgrind failed:\n{run.stderr[-2000:]}")
        counts[sweep] = (int(collected.group(1)), int(iterations.group(1)))
    return counts


def callgrind_report(baseline: Path | None) -> int:
    """Prints the instruction counts of this build (and of the baseline beside them)."""
    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        print("--callgrind needs valgrind and gcc on PATH", file=sys.stderr)
        return 1
    fmus = {"this build": FULL} | ({"baseline": baseline} if baseline else {})
    with tempfile.TemporaryDirectory() as tmp:
        counts = {name: count_instructions(fmu, Path(tmp) / str(k)) for k, (name, fmu) in enumerate(fmus.items())}
    print("instructions inside fmi2DoStep, 45 s sweeps at 100 Hz of the compliant car (callgrind):")
    for sweep in SWEEPS:
        ins, its = counts["this build"][sweep]
        line = f"  {sweep:<7}: {ins / 1e6:8.2f} M  ({its} iterations)"
        if baseline:
            old, old_its = counts["baseline"][sweep]
            line += f"   baseline {old / 1e6:8.2f} M ({old_its} iterations): {old / ins:.3f} x fewer"
        print(line)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7, help="runs of each FMU (best is kept)")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="a full-vehicle FMU of an earlier build, run in the same alternation (before / after)")
    ap.add_argument("--callgrind", action="store_true",
                    help="count the instructions of the model's step under callgrind instead of timing")
    args = ap.parse_args(argv)
    for p in (FULL, EMPTY) + ((args.baseline,) if args.baseline else ()):
        if not p.exists():
            print(f"missing {p}: run python fmu/build.py --variant all", file=sys.stderr)
            return 1
    if args.callgrind:
        return callgrind_report(args.baseline)

    schedule = bounce_schedule(amplitude_m=0.05, period_s=45.0, cycles=1, sample_rate=100.0)
    steps = schedule.n_samples - 1
    duration = steps / 100.0
    keys = ("full", "kinematic", "empty", "python") + (("baseline",) if args.baseline else ())
    best = dict.fromkeys(keys, float("inf"))
    step = dict.fromkeys((k for k in keys if k != "python"), float("inf"))
    clock = LoopClock()
    with VirtualKCTestRig(FULL) as full, VirtualKCTestRig(FULL, parameters={"kinematic": True}) as kin, \
            VirtualKCTestRig(EMPTY) as empty, VirtualKCTestRig(EMPTY) as python, clock.installed(), \
            contextlib.ExitStack() as stack:
        python.native_loop = False
        rigs = {"full": full, "kinematic": kin, "empty": empty, "python": python}
        if args.baseline:
            rigs["baseline"] = stack.enter_context(VirtualKCTestRig(args.baseline))
        for rig in rigs.values():  # warm-up: extraction, first instantiation, caches
            rig.run(schedule)
        for _ in range(args.repeats):  # alternate, so that load on the machine hits all alike
            for key, rig in rigs.items():
                wall, per_step = time_run(rig, schedule, clock)
                best[key] = min(best[key], wall)
                if key in step:
                    step[key] = min(step[key], per_step)

    c_loop = native.load() is not None
    per_full, per_kin, per_empty = (step[k] * 1e6 for k in ("full", "kinematic", "empty"))
    per_python = best["python"] / steps * 1e6
    loop = (
        f"C loop: {per_python / (best['empty'] / steps * 1e6):.2f} x faster through rig.run"
        if c_loop
        else f"C loop unavailable, both are the Python loop: {native.unavailable_reason()}"
    )
    rtf = duration / best["full"]
    rtf_kin = duration / best["kinematic"]
    print(f"bounce test: {duration:.1f} s at 100 Hz = {steps} communication steps, best of {args.repeats} runs")
    print("  per step inside the C step loop (set inputs, fmi2DoStep, read outputs):")
    print(f"  per step, kinematic    : {per_kin:8.2f} us   (ideal joints, kinematic=true)")
    print(f"  per step, full vehicle : {per_full:8.2f} us   (compliant: bushings, column, assist)")
    print(f"  per step, empty FMU    : {per_empty:8.2f} us   (the same loop's FMI + I/O floor)")
    print(f"  per step, empty, Python: {per_python:8.2f} us   (rig.run with the Python step loop; {loop})")
    print(f"  ratio full / empty     : {per_full / per_empty:8.2f}")
    print(f"  model share of a step  : {per_full - per_empty:8.2f} us")
    print(figure("model step, compliant (C loop)", per_full, "us", TARGET_STEP_US))
    print(f"  real-time factor, kin. : {rtf_kin:8.0f} x   (target {TARGET_KINEMATIC:.0f} x: ratio"
          f" {rtf_kin / TARGET_KINEMATIC:.2f}; goal {GOAL_RTF:.0f} x: ratio {rtf_kin / GOAL_RTF:.2f})")
    print(f"  real-time factor       : {rtf:8.0f} x   (through rig.run, set-up included; target "
          f"{TARGET_COMPLIANT:.0f} x: ratio {rtf / TARGET_COMPLIANT:.2f})")
    print(figure("45 s compliant test through rig.run", rtf, "x", GOAL_RTF, higher_is_better=True))
    print(f"  empty-FMU real-time    : {duration / best['empty']:8.0f} x   (the most any model could reach here)")
    if args.baseline:
        per_base, rtf_base = step["baseline"] * 1e6, duration / best["baseline"]
        print(f"  before / after ({args.baseline.name} / this build), side by side in one run:")
        print(f"  model step, compliant  : {per_base:8.2f} us -> {per_full:.2f} us   (ratio to {TARGET_STEP_US:.0f} us: "
              f"{TARGET_STEP_US / per_base:.2f} -> {TARGET_STEP_US / per_full:.2f}; {per_base / per_full:.3f} x faster)")
        print(f"  45 s test via rig.run  : {rtf_base:8.0f} x  -> {rtf:.0f} x    (ratio to {GOAL_RTF:.0f} x: "
              f"{rtf_base / GOAL_RTF:.2f} -> {rtf / GOAL_RTF:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
