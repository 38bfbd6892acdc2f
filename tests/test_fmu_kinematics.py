"""Full-vehicle kinematics of the real FMU against independent calculations.

The reference is a separately coded rigid-constraint solve (tests/reference/macpherson.py) and a
closed-form planar case (tests/reference/planar.py); the FMU is a multibody model with 6-DOF bodies and
joint multipliers, so
agreement checks both the formulation and the output conventions (toe, camber, steer, axes).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun, temp_vehicle
from tests.reference import macpherson, planar

DEG = math.pi / 180.0
TOL_ANGLE = 0.001 * DEG  # the bar: 0.001 deg


def _held_at_design(vehicle_path=None) -> FmuRun:
    """Table held at the design pose from the start, so vehicle axes coincide with the design frame."""
    run = FmuRun(vehicle_file=vehicle_path, parameters={"kinematic": True},
                 inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1})
    run.setup()
    return run


def _table_sweep(run: FmuRun, values: np.ndarray, corner: str) -> dict[str, np.ndarray]:
    outs = [f"{corner}.{q}" for q in ("wc_x", "wc_y", "wc_z", "toe", "camber", "steer")]
    rec = run.sweep("table_z", values, outs)
    base = {q: run.get(f"{corner}.wc_{q}_setup") for q in ("x", "y", "z")}
    rec["design_z"] = rec[f"{corner}.wc_z"] + base["z"]
    rec["design_x"] = rec[f"{corner}.wc_x"] + base["x"] + run.get("setup.origin_x")
    rec["design_y"] = rec[f"{corner}.wc_y"] + base["y"] + run.get("setup.origin_y")
    return rec


@pytest.fixture(scope="module")
def vehicle() -> dict:
    return json.loads(VEHICLE.read_text())


@pytest.fixture(scope="module")
def bump_sweep():
    """Table moved so that the front wheels travel about +-80 mm relative to the body."""
    table = np.concatenate([np.linspace(0.0, -0.105, 40), np.linspace(-0.105, 0.1, 80)])
    with _held_at_design() as run:
        fl = _table_sweep(run, table, "FL")
    with _held_at_design() as run:
        fr = _table_sweep(run, table, "FR")
    return fl, fr


def test_bump_sweep_covers_80mm(bump_sweep, vehicle):
    fl, _ = bump_sweep
    travel = fl["design_z"] - vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    assert travel.max() > 0.080 and travel.min() < -0.080


@pytest.mark.parametrize("side", ["left", "right"])
def test_bump_toe_camber_match_constraint_solve(bump_sweep, vehicle, side):
    rec = bump_sweep[0] if side == "left" else bump_sweep[1]
    corner = "FL" if side == "left" else "FR"
    wc_design_z = vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    travels = rec["design_z"] - wc_design_z
    ref = macpherson.sweep(vehicle, travels, rack=0.0, side=side)
    np.testing.assert_allclose(rec[f"{corner}.toe"], ref["toe"], atol=TOL_ANGLE, rtol=0)
    np.testing.assert_allclose(rec[f"{corner}.camber"], ref["camber"], atol=TOL_ANGLE, rtol=0)
    # Wheel-centre recession and track change as well (to 0.01 mm).
    np.testing.assert_allclose(rec["design_x"], ref["wheel_center"][:, 0], atol=1e-5, rtol=0)
    np.testing.assert_allclose(rec["design_y"], ref["wheel_center"][:, 1], atol=1e-5, rtol=0)


def test_bump_left_right_mirror(bump_sweep):
    fl, fr = bump_sweep
    np.testing.assert_allclose(fl["FL.toe"], fr["FR.toe"], atol=1e-9)
    np.testing.assert_allclose(fl["FL.camber"], fr["FR.camber"], atol=1e-9)
    np.testing.assert_allclose(fl["FL.wc_z"], fr["FR.wc_z"], atol=1e-9)
    np.testing.assert_allclose(fl["FL.wc_y"], -fr["FR.wc_y"], atol=1e-9)


def test_planar_case_matches_closed_form():
    pv = planar.planar_vehicle()
    # The anti-roll bar does not act on the corner's kinematics, but its arm needs a lever about the
    # bar axis to be assembled: put the bar behind the (planar) corner.
    pv["front"]["hardpoints"]["arb_pivot"][0] = -240.0
    path = temp_vehicle()
    path.write_text(json.dumps(pv))
    table = np.linspace(-0.06, 0.06, 25)
    with _held_at_design(path) as run:
        rec = _table_sweep(run, table, "FL")
    travels = rec["design_z"] - pv["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    expected = np.array([planar.planar_camber(pv, t) for t in travels])
    np.testing.assert_allclose(rec["FL.camber"], expected, atol=TOL_ANGLE, rtol=0)
    # In the planar linkage the tie rod keeps the wheel from steering at all.
    np.testing.assert_allclose(rec["FL.toe"], 0.0, atol=TOL_ANGLE)


@pytest.fixture(scope="module")
def steering_sweep():
    hw = np.concatenate([np.linspace(0.0, 2.0 * math.pi, 30), np.linspace(2.0 * math.pi, -2.0 * math.pi, 60)])
    with _held_at_design() as run:
        rec = run.sweep("handwheel_angle", hw, ["FL.steer", "FR.steer", "steering.rack_travel", "FL.wc_z", "FR.wc_z"])
        for corner in ("FL", "FR"):
            rec[f"{corner}.design_z"] = rec[f"{corner}.wc_z"] + run.get(f"{corner}.wc_z_setup")
    rec["hw"] = hw
    return rec


def test_steering_matches_geometry(steering_sweep, vehicle):
    rec = steering_sweep
    # The steering ratio comes from the rack's c-factor: rack travel per handwheel turn.
    c_factor = vehicle["front"]["steering"]["rack_travel_per_rev_mm"] * 1e-3
    np.testing.assert_allclose(np.abs(rec["steering.rack_travel"]), np.abs(rec["hw"]) * c_factor / (2 * math.pi),
                               rtol=1e-12, atol=1e-15)
    # Wheel angles against the constraint solve at the same rack travel and wheel-centre height
    # (the wheels stay on their pads, so steering moves them a little relative to the body).
    wc_z0 = vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    for i in range(0, len(rec["hw"]), 7):
        for side, corner in (("left", "FL"), ("right", "FR")):
            travel = rec[f"{corner}.design_z"][i] - wc_z0
            sol = macpherson.solve_corner(vehicle, travel, rack_m=rec["steering.rack_travel"][i], side=side)
            assert rec[f"{corner}.steer"][i] == pytest.approx(sol["steer"], abs=TOL_ANGLE)


def test_steering_direction_ackermann_and_mirror(steering_sweep):
    rec = steering_sweep
    hw = rec["hw"]
    left_turn = hw > 0.5
    # Positive handwheel steers both wheels left.
    assert np.all(rec["FL.steer"][left_turn] > 0) and np.all(rec["FR.steer"][left_turn] > 0)
    # Ackermann direction: the inner wheel of the turn steers more than the outer, counted from
    # straight ahead (static toe-in sets the two wheels apart by twice the toe at hw = 0).
    dl = rec["FL.steer"] - rec["FL.steer"][0]
    dr = rec["FR.steer"] - rec["FR.steer"][0]
    assert np.all(dl[left_turn] > dr[left_turn])
    right_turn = hw < -0.5
    assert np.all(-dr[right_turn] > -dl[right_turn])
    # Mirror: left wheel at +hw equals minus the right wheel at -hw (the second segment of the sweep
    # runs from +1 turn to -1 turn in steps symmetric about zero).
    for i in range(30, 60, 5):
        ip, im = i, 30 + 89 - i
        assert hw[ip] == pytest.approx(-hw[im], abs=1e-12)
        assert rec["FL.steer"][ip] == pytest.approx(-rec["FR.steer"][im], abs=1e-7)
