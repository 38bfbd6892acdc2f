#!/usr/bin/env python3
"""Reading a measurement (issue 11): a 45 s roll test at 100 Hz on the real FMU, written as a physical
rig would write it (the SPMM map's 72 channels and time, plus 20 channels the map does not know) as CSV,
MATLAB (SPMM structs with set-up values) and MDF4, and read back with ``read_measurement``. The CSV
is written twice: with 7 significant digits, as a rig's data acquisition writes its exports, and with
17 (every double exact, as kcrig writes its own), which costs the parser about twice as much.

Target: reading a test's measurement costs no more than simulating the test (ratio >= 1 meets it), so
a 31-test suite's measurements add at most what its runs take. Each figure is the best of --repeats.

Usage: python benchmarks/bench_correlation_import.py [--repeats N]
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_io import best_of  # noqa: E402
from benchmarks.common import FULL_FMU, figure  # noqa: E402

EXTRA_CHANNELS = 20


def _files(result, folder: Path) -> dict[str, Path]:
    """The run under the SPMM map's names, in the map's units (kcrig's), as CSV, MAT and MDF4."""
    import scipy.io
    from asammdf import MDF, Signal

    from kcengine.correlation import spmm_channel_map

    rng = np.random.default_rng(1)
    columns = [(e.measured_name, e.measured_unit, np.asarray(result.get_channel(e.channel)))
               for e in spmm_channel_map() if e.channel is not None]
    columns += [(f"Strain{i}", "-", rng.normal(size=len(result))) for i in range(EXTRA_CHANNELS)]
    paths = {"csv, 7 digits": folder / "roll7.csv", "csv, 17 digits": folder / "roll.csv",
             "mat": folder / "roll.mat", "mf4": folder / "roll.mf4"}
    table = np.column_stack([result.time, *(v for _, _, v in columns)])
    for key, digits in (("csv, 7 digits", 7), ("csv, 17 digits", 17)):
        with paths[key].open("w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["Time", *(name for name, _, _ in columns)])
            writer.writerow(["s", *(unit for _, unit, _ in columns)])
            np.savetxt(f, table, fmt=f"%.{digits}g", delimiter=",")
    scipy.io.savemat(paths["mat"], {"Time": result.time[:, None],
                                    **{name: {"data": v[:, None], "setup": 0.0} for name, _, v in columns}})
    mdf = MDF(version="4.10")
    mdf.append([Signal(v, result.time, name=name, unit=unit) for name, unit, v in columns], common_timebase=True)
    mdf.save(paths["mf4"], overwrite=True)
    mdf.close()
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each measurement (best is kept)")
    args = ap.parse_args(argv)

    from kcengine import VirtualKCTestRig
    from kcengine.correlation import read_measurement
    from kcengine.plan.standard import roll_schedule

    schedule = roll_schedule(period_s=45.0, sample_rate=100.0)
    with VirtualKCTestRig(FULL_FMU) as rig:
        result = rig.run(schedule)
        simulate = best_of(args.repeats, lambda: rig.run(schedule))
    print(f"reading a measurement: a 45 s roll test at 100 Hz, {len(result)} samples, "
          f"simulated in {simulate * 1e3:.1f} ms")
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-import-") as folder:
        paths = _files(result, Path(folder))
        for fmt, path in paths.items():
            read_measurement(path)  # imports and the map's first read, once
            took = best_of(args.repeats, lambda path=path: read_measurement(path))
            print(figure(f"read {fmt.upper()} ({path.stat().st_size / 1e6:.1f} MB)", took * 1e3, "ms",
                         simulate * 1e3, note="target: the test's simulation"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
