#!/usr/bin/env python3
"""The cost of the car on the rig (issue 11), printed against its targets:

- the geometry outputs when asked for: a 30 s bounce at 100 Hz with ``geometry=True`` against the same
  run without (<= 1.25 x: 66 more channels computed and read per step);
- the default run's time beside it (what the switch costs a default step, one test of a Boolean, is in
  the noise of bench_fmu.py's step figures);
- one picture (four views, PNG, 120 dpi) of a sample of workbook test 4.1 (<= 2 s);
- one animation frame (GIF, 80 dpi), the mean over 20 frames (<= 0.5 s).

Usage: python benchmarks/bench_view.py [--repeats N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_io import best_of  # noqa: E402
from benchmarks.common import FULL_FMU, figure  # noqa: E402

TARGET_GEOMETRY_FACTOR = 1.25
TARGET_PICTURE_S = 2.0
TARGET_FRAME_S = 0.5
FRAMES = 20


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="repeats of each measurement (best is kept)")
    args = ap.parse_args(argv)
    from kcengine import VirtualKCTestRig
    from kcengine.plan.standard import bounce_schedule
    from kcengine.view import write_animation, write_picture

    schedule = bounce_schedule(period_s=30.0, sample_rate=100.0)
    with VirtualKCTestRig(FULL_FMU) as rig:
        rig.run(schedule)  # tables built, set-up states saved for both settings
        rig.run(schedule, geometry=True)
        plain = best_of(args.repeats, lambda: rig.run(schedule))
        geometry = best_of(args.repeats, lambda: rig.run(schedule, geometry=True))
        result = rig.run(schedule, geometry=True)
    print(f"car on the rig: {schedule.n_steps} steps, default run {plain * 1e3:.1f} ms")
    print(figure("bounce run with geometry", geometry / plain, "x", TARGET_GEOMETRY_FACTOR,
                 note=f"({geometry * 1e3:.1f} ms)"))
    with tempfile.TemporaryDirectory(prefix="kcrig-bench-view-") as folder:
        tmp = Path(folder)
        picture = best_of(args.repeats, lambda: write_picture(result, tmp / "car.png", sample=len(result) // 3))
        print(figure("picture, four views, PNG", picture, "s", TARGET_PICTURE_S))
        stride = max(1, len(result) // FRAMES)
        frames = len(range(0, len(result), stride))
        animation = best_of(1, lambda: write_animation(result, tmp / "car.gif", stride=stride))
        print(figure("animation frame, GIF", animation / frames, "s", TARGET_FRAME_S, note=f"({frames} frames)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
