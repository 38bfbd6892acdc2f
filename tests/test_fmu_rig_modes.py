"""Rig modes of the real FMU: table control through the control matrix, force-controlled pads,
hub loads. Checked against the references the rig itself stores and against statics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tests.fmu_harness import CORNERS, FmuRun, corner_names

DEG = math.pi / 180.0
# Roll with constant axle load (kc-reference §2): bounce and pitch columns; roll prescribed.
ROLL_MATRIX = {"FL": (1, 0, -1), "FR": (1, 0, -1), "RL": (1, 0, 1), "RR": (1, 0, 1)}


def _matrix_inputs(matrix) -> dict[str, float]:
    out = {}
    for c, (z, roll, pitch) in matrix.items():
        out[f"{c}.ctrl_z"], out[f"{c}.ctrl_roll"], out[f"{c}.ctrl_pitch"] = z, roll, pitch
    return out


@pytest.mark.parametrize("kind", [1, 0], ids=["ideal", "PI"])
def test_roll_with_constant_axle_load(kind):
    with FmuRun(inputs=_matrix_inputs(ROLL_MATRIX) | {"ctrl_kind": kind}) as run:
        # Set-up; then bounce and pitch controlled, roll prescribed.
        run.step(coord_system_set=True, table_z_mode=2, table_roll_mode=1, table_pitch_mode=2)
        ref = np.array([run.get(n) for n in corner_names("Fz_setup")])
        assert np.allclose([run.get(n) for n in corner_names("ctrl_ref")], ref)
        front_ref, rear_ref = ref[:2].sum(), ref[2:].sum()
        worst = 0.0
        n = 300  # 3 s ramp to 3 deg and back, at 100 Hz
        rolls = [3 * DEG * math.sin(math.pi * k / n) for k in range(1, n + 1)]
        moved = 0.0
        for roll in rolls:
            run.step(table_roll=roll)
            fz = np.array([run.get(f) for f in corner_names("Fz")])
            worst = max(worst, abs(fz[:2].sum() / front_ref - 1), abs(fz[2:].sum() / rear_ref - 1))
            moved = max(moved, abs(run.get("table_pose.z")), abs(run.get("table_pose.pitch")))
        assert worst < 0.005, worst
        # The controller had to work for it: without it the axle loads drift by about 1.4 % at 3 deg.
        assert moved > 1e-5


def test_roll_held_in_position_changes_axle_loads():
    """The same roll with bounce and pitch in plain position mode: the axle loads drift (so the test
    above is not passing trivially)."""
    with FmuRun() as run:
        run.step(coord_system_set=True, table_z_mode=1, table_roll_mode=1, table_pitch_mode=1)
        ref = np.array([run.get(n) for n in corner_names("Fz_setup")])
        for k in range(1, 101):
            run.step(table_roll=3 * DEG * k / 100)
        fz = np.array([run.get(f) for f in corner_names("Fz")])
    assert abs(fz[:2].sum() / ref[:2].sum() - 1) > 0.005


@pytest.mark.parametrize("phase", ["in", "anti"])
def test_force_controlled_pads_reach_the_commanded_lateral_forces(phase):
    with FmuRun() as run:
        run.setup()
        fz = np.array([run.get(n) for n in corner_names("Fz_setup")])
        amp = 0.3 * fz[0]  # a fraction of the static tyre load, as on the rig
        left, right = amp, (amp if phase == "in" else -amp)  # anti phase: mirror loads, both outward/inward
        for k in range(1, 21):
            run.step(**{"FL.pad_Fy": left * k / 20, "FR.pad_Fy": right * k / 20})
        fy = {c: run.get(f"{c}.Fy") for c in CORNERS}
        wc_y = {c: run.get(f"{c}.wc_y") for c in ("FL", "FR")}
    assert fy["FL"] == pytest.approx(left, abs=1e-6)
    assert fy["FR"] == pytest.approx(right, abs=1e-6)
    assert fy["RL"] == pytest.approx(0.0, abs=1e-6) and fy["RR"] == pytest.approx(0.0, abs=1e-6)
    # The suspension gives way in the direction of the load (compliance through the pivots is the
    # stand-still tyre only in this kinematic vehicle, so the wheel centre moves little but the right way).
    assert np.sign(wc_y["FL"]) in (0.0, np.sign(left)) and np.sign(wc_y["FR"]) in (0.0, np.sign(right))


def test_position_controlled_pad_loads_the_tyre_spring():
    with FmuRun() as run:
        run.setup()
        run.step(**{"FL.pad_y_mode": 1})
        for k in range(1, 11):
            run.step(**{"FL.pad_y": 0.002 * k / 10})
        fy = run.get("FL.Fy")
        pad = run.get("FL.pad_y_pos")
    assert pad == pytest.approx(0.002, abs=1e-12)
    assert fy > 0  # the pad moved left and drags the tyre left
    # Position mode: the pad force is the tyre's lateral spring times the tyre deflection (< the pad motion).
    assert 0 < fy < 120.0e3 * 0.002 + 1e-6


def test_hub_load_reaches_the_pads():
    """A vertical hub load adds to the corner's pad load (force balance of the wheel) minus what the
    suspension and the body share out: all four pad loads together change by exactly the hub load."""
    with FmuRun() as run:
        run.step(coord_system_set=True)  # table released in bounce, roll and pitch
        before = sum(run.get(n) for n in corner_names("Fz"))
        run.step(**{"FL.hub_Fz": -500.0})
        after = sum(run.get(n) for n in corner_names("Fz"))
    assert after - before == pytest.approx(500.0, abs=1e-3)


def _pi_roll(step: float, period: float, duration: float = 3.0) -> np.ndarray:
    """Axle loads (front, rear sums) at every 0.06 s of a PI-controlled roll ramp to 2 deg and back,
    taken at communication step `step` with the controller's period `period`."""
    inputs = _matrix_inputs(ROLL_MATRIX) | {"ctrl_kind": 0}
    with FmuRun(inputs=inputs, parameters={"ctrl_period": period, "solver_tolerance": 1e-7}) as run:
        run.h = step
        run.step(coord_system_set=True, table_z_mode=2, table_roll_mode=1, table_pitch_mode=2)
        t0 = run.time
        out = []
        for k in range(1, round(duration / step) + 1):
            t = k * step  # from the end of the set-up step
            # Piecewise linear between the points of the coarsest grid, so every run sees the same input.
            run.step(table_roll=2 * DEG * (1 - abs(2 * t / duration - 1)))
            if abs(t / 0.06 - round(t / 0.06)) < 1e-9:
                fz = np.array([run.get(f) for f in corner_names("Fz")])
                out.append((fz[:2].sum(), fz[2:].sum(), run.time - t0))
        return np.array(out)


def test_the_pi_controller_updates_at_its_own_period_whatever_the_sampling():
    """A communication step of 60 ms is taken in 10 ms controller steps with the inputs on straight
    lines: the same loads as sampling a 10 ms run every sixth point. Updated only once per 60 ms
    instead, the same PI gains follow the roll far worse."""
    fine = _pi_roll(step=0.01, period=0.01)
    coarse = _pi_roll(step=0.06, period=0.01)
    np.testing.assert_allclose(coarse[:, 2], fine[:, 2], rtol=0, atol=1e-9)
    np.testing.assert_allclose(coarse[:, :2], fine[:, :2], rtol=1e-7)
    # Once per 60 ms the loop gain is six times larger: the controller overshoots until the solve fails,
    # or at best holds the loads far worse than at its own period.
    try:
        once = _pi_roll(step=0.06, period=0.06)
    except FMICallException:
        return
    setup = fine[0, :2]
    assert np.abs(once[:, :2] - setup).max() > 3 * np.abs(fine[:, :2] - setup).max()


def test_a_step_of_too_many_controller_periods_is_refused_with_the_parameter_named():
    log: list[str] = []
    inputs = _matrix_inputs(ROLL_MATRIX) | {"ctrl_kind": 0}
    with FmuRun(inputs=inputs, parameters={"ctrl_period": 1e-4}, log=log) as run:
        run.step(coord_system_set=True, table_z_mode=2, table_roll_mode=1, table_pitch_mode=2)
        run.h = 20.0 - run.time  # 2e5 controller periods in one step
        with pytest.raises(FMICallException):
            run.step(table_roll=0.01)
    assert any("more than 100000 table-controller periods (ctrl_period = 0.0001 s)" in m for m in log), log[-3:]
