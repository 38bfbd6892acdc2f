#!/usr/bin/env python3
"""Benchmark of a design of experiments (issue 13): a Latin hypercube of bounce tests (4.1) on the example
car over two parameters (the outer tie-rod end's height, the front spring rate), run by
``kcengine.design.run_design`` serially, in the ``--jobs`` pool of 2 workers, and on a 2-worker Dask
LocalCluster, each timed end to end (variants made and checked, workers started, metrics back).

Prints the throughput in variants per second of each, the speed-up of 2 workers over serial against the
goal (>= 1.8x), and the cost per variant in the serial run against one ``rig.run`` of the same test on
the base car (goal <= 1.2x; a variant pays its own set-up, which the base car's repeated run reuses:
both figures are printed).

Usage: python benchmarks/bench_doe.py [--variants N] (default 1000)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.common import FULL_FMU, figure  # noqa: E402
from kcengine.design import DesignParameter, latin_hypercube, run_design, vehicle_with  # noqa: E402
from kcengine.run.rig import VirtualKCTestRig, run_test  # noqa: E402
from kcengine.spec import default_workbook  # noqa: E402
from kcengine.spec.workbook import read_tests  # noqa: E402
from kcengine.vehicle import load_vehicle  # noqa: E402

CAR = ROOT / "vehicles" / "compact_car.json"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=1000)
    args = parser.parse_args()
    test = read_tests(default_workbook())["4.1"]
    design = latin_hypercube([DesignParameter("front.hardpoints.tierod_outer.z", 290.0, 310.0),
                              DesignParameter("front.spring.rate_N_per_mm", 20.0, 36.0)], args.variants, seed=1)
    best_fresh = best_reused = float("inf")
    with VirtualKCTestRig(FULL_FMU, vehicle=CAR) as rig:
        run_test(rig, test)
        for _ in range(5):  # the same car again: its set-up reused
            started = time.perf_counter()
            run_test(rig, test)
            best_reused = min(best_reused, time.perf_counter() - started)
    with tempfile.TemporaryDirectory() as folder, VirtualKCTestRig(FULL_FMU) as rig:  # a new car each time
        for k in range(5):
            rig.vehicle = vehicle_with(load_vehicle(CAR), {"front.spring.rate_N_per_mm": 28.0 + 0.01 * k}, folder)
            started = time.perf_counter()
            run_test(rig, test)
            best_fresh = min(best_fresh, time.perf_counter() - started)
    times = {}
    for name, options in (("serial", {"jobs": 1}), ("pool, 2 workers", {"jobs": 2}),
                          ("Dask LocalCluster, 2 workers", {"jobs": 2, "dask": True})):
        started = time.perf_counter()
        run = run_design(design, [test], CAR, fmu_path=FULL_FMU, **options)
        times[name] = time.perf_counter() - started
        if run.failures:
            raise SystemExit(f"bench_doe: {len(run.failures)} variants failed: {run.failures[:2]}")
    n = len(design)
    print(f"DOE: {n} variants of test 4.1 (Latin hypercube over 2 parameters), end to end")
    for name, seconds in times.items():
        print(f"  {name:<38}: {n / seconds:10.4g} variants/s ({seconds:.1f} s)")
    print(figure("speed-up, pool of 2 over serial", times["serial"] / times["pool, 2 workers"], "x", 1.8,
                 higher_is_better=True))
    print(figure("speed-up, Dask 2 workers over serial", times["serial"] / times["Dask LocalCluster, 2 workers"],
                 "x", 1.8, higher_is_better=True))
    per_variant = times["serial"] / n
    print(figure("serial cost a variant / rig.run (new car)", per_variant / best_fresh, "x", 1.2),
          f"  ({per_variant * 1e3:.1f} ms a variant, rig.run {best_fresh * 1e3:.1f} ms on a new car, "
          f"{best_reused * 1e3:.1f} ms with its set-up reused)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
