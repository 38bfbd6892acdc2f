"""The solver's predictor on the standard sweeps of the compliant car (issue 9): most communication points
start within the tolerance and converge with no Newton iteration, every one measured within it.

Before the smoothed prediction (solver.c, KC_SMOOTH_D1..3) the second-order extrapolation passed the error of
the kept tangent's corrections on with a gain of 4.4, and about one step in five of a 45 s sweep at 100 Hz
started just above the tolerance (824 iterations in 4510 steps of the bounce, 873 of the roll, 822 of the
steering sweep). The bounds below sit between that and what the smoothed prediction gives (307, 235, 603), so
the test fails with the old predictor; the residual of every step is still measured within the tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule, roll_schedule, steering_schedule
from tests.conftest import FMU_PATH, require_built

TOL = 1e-4  # solver_tolerance's default (N, N.m)

SWEEPS = {  # schedule, most iterations in all (before the smoothed prediction: 824, 873, 822)
    "bounce": (lambda: bounce_schedule(amplitude_m=0.05, period_s=45.0, sample_rate=100.0), 500),
    "roll": (lambda: roll_schedule(amplitude_rad=math.radians(3.0), period_s=45.0, sample_rate=100.0), 500),
    "steering": (lambda: steering_schedule(amplitude_rad=math.pi, period_s=45.0, sample_rate=100.0), 720),
}


@pytest.mark.parametrize("sweep", sorted(SWEEPS))
def test_most_steps_of_a_compliant_sweep_converge_on_the_predictor(sweep: str) -> None:
    """45 s sweep at 100 Hz: fewer Newton iterations in all than the bound (the old predictor exceeded it),
    at least 85 % of the steps with none (82 % before; now 87 % to 96 %), every accepted step within the
    tolerance."""
    make, most = SWEEPS[sweep]
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        result = rig.run(make())
    iterations = np.asarray(result.get_channel("solver.iterations"))
    residual = np.asarray(result.get_channel("solver.residual"))
    assert len(iterations) >= 4500
    assert iterations.sum() <= most, iterations.sum()
    assert np.mean(iterations == 0) >= 0.85, np.mean(iterations == 0)
    assert np.all(residual <= TOL), residual.max()
