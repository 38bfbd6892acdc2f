"""Single and opposite wheel travel (tests 8.x): the controlled corner reaches the commanded travel.

The command is computed here from the test row (0 -> +A -> -A -> 0 triangles over the phase, the
corner weight giving the sign), not read back from the run; the reached travel is the wheel-to-body
travel channel, as on the physical rig.
"""

from __future__ import annotations

import numpy as np
import pytest

from kcengine.run import run_test
from kcengine.spec import CORNERS, CreateKCTest, KCTest, TestSpecError

TOLERANCE_MM = {1: 1e-3, 0: 0.1}
"""Reached minus commanded wheel travel (mm) by controller: the ideal one (the default) solves it with
the equilibrium; the PI one (one update per communication step, like the physical rig) follows the
ramps with a lag that grows with their speed (under 0.1 mm at an 8 s cycle, 0.01 mm at 60 s)."""


def _triangle(t: np.ndarray, t0: float, period: float, amplitude: float) -> np.ndarray:
    """0 -> +A at T/4 -> -A at 3T/4 -> 0 at T, repeated, from t0 (0 before t0)."""
    tau = np.mod(t - t0, period) / period
    wave = np.where(tau < 0.25, 4 * tau, np.where(tau < 0.75, 2 - 4 * tau, 4 * tau - 4))
    return np.where(t >= t0, amplitude * wave, 0.0)


def _short(test_no: str, ctrl_kind: int = 1) -> KCTest:
    test = CreateKCTest(test_no)
    test = test.replace(cycle_time=8.0, ctrl_kind=ctrl_kind)  # the shape of the command is what matters, not its speed
    return test


@pytest.mark.parametrize("ctrl_kind", [1, 0], ids=["ideal", "PI"])
@pytest.mark.parametrize("test_no", ["8.1", "8.2", "8.3", "8.4"])
def test_the_controlled_corner_reaches_the_commanded_wheel_travel(rig, test_no, ctrl_kind):
    test = _short(test_no, ctrl_kind)
    result = run_test(rig, test)
    t = result.time
    p0, p1 = result.phases[test.phase]
    inside = (t >= p0) & (t <= p1)
    for c in CORNERS:
        weight = test.weight(c)
        if weight == 0 and getattr(test, f"ctrl_quantity_{c}") == 0:
            continue  # a load-controlled corner of the other axle
        command = _triangle(t, p0, test.cycle_time, test.amplitude * weight)  # mm
        travel = result.get_channel(f"{c} wheel travel")
        assert np.abs(travel[inside] - command[inside]).max() < TOLERANCE_MM[ctrl_kind], c
        if weight:
            assert travel[inside].max() == pytest.approx(test.amplitude * abs(weight), abs=TOLERANCE_MM[ctrl_kind])
            assert travel[inside].min() == pytest.approx(-test.amplitude * abs(weight), abs=TOLERANCE_MM[ctrl_kind])


def test_a_wheel_travel_test_needs_travel_control_at_the_loaded_corner():
    test = CreateKCTest("8.1")
    with pytest.raises(TestSpecError) as info:
        test.replace(ctrl_quantity_FL=0)
    assert info.value.column == "FL controlled quantity"
    assert "1 (travel) for excitation wheel_travel at FL" in info.value.expected


def test_a_wheel_travel_test_needs_the_corner_on_a_controlled_dof():
    test = CreateKCTest("8.2")
    with pytest.raises(TestSpecError) as info:
        test.replace(ctrl_z_RL=0.0, ctrl_roll_RL=0.0)
    assert info.value.column == "RL ctrl roll"
    assert "controlled table DOF" in info.value.expected
