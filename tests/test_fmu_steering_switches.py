"""Steering (column, assist, torque input, rack lock) and the rig's switches (anti-roll bar, tie
rods, brakes) of the real FMU, checked by statics of the rack and by comparison runs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun, corner_names, temp_vehicle

DEG = math.pi / 180.0
V = json.loads(VEHICLE.read_text())
STEER = V["front"]["steering"]
R_PINION = STEER["rack_travel_per_rev_mm"] * 1e-3 / (2 * math.pi)  # rack travel per pinion radian (magnitude)
GRIP = {"tyre_mode": 0} | {f"{c}.pad_{a}_mode": 1 for c in ("FL", "FR", "RL", "RR") for a in ("x", "y", "yaw")}


def _assist(torque: float) -> float:
    """The boost curve: parabolic in the torque, bent over to the assist's limit."""
    x = torque / STEER["assist_torque_Nm"]
    f = STEER["assist_force_N"] * x * abs(x)
    return f / (1.0 + (f / STEER["assist_max_force_N"]) ** 4) ** 0.25


@pytest.mark.parametrize("assist", [True, False])
def test_handwheel_torque_balances_the_rack(assist):
    """Torque input: the rack settles where the tie rods push back with the pinion and assist force."""
    with FmuRun(inputs=GRIP | {"steering_mode": 1, "power_assist": assist}) as run:
        run.setup()
        for k in range(1, 11):
            run.step(handwheel_torque=3.0 * k / 10)
        travel, force = run.get("steering.rack_travel"), run.get("steering.rack_force")
        torque, assist_force = run.get("steering.handwheel_torque"), run.get("steering.assist_force")
    assert torque == pytest.approx(3.0)
    assert assist_force == pytest.approx(_assist(3.0) if assist else 0.0, rel=1e-9, abs=1e-9)
    drive = 3.0 / R_PINION + (_assist(3.0) if assist else 0.0)
    # + torque steers left; the rack moves the way the steering geometry needs (rear arms: to -y).
    assert abs(force) == pytest.approx(drive, rel=1e-6)
    assert np.sign(force) == -np.sign(travel) and abs(travel) > 1e-5


def test_assist_lets_the_same_torque_steer_further():
    travel = {}
    for assist in (False, True):
        with FmuRun(inputs=GRIP | {"steering_mode": 1, "power_assist": assist}) as run:
            run.setup()
            for k in range(1, 11):
                run.step(handwheel_torque=3.0 * k / 10)
            travel[assist] = abs(run.get("steering.rack_travel"))
    assert travel[True] > 2.0 * travel[False]


def test_column_twists_under_a_steering_load():
    """Angle input with the tyres gripping their pads: the column winds up, T = k (angle - pinion angle)."""
    k_col = STEER["column_rate_Nm_per_deg"] / DEG
    with FmuRun(inputs=GRIP | {"power_assist": False}) as run:
        run.setup()
        for k in range(1, 21):
            run.step(handwheel_angle=0.5 * k / 20)
        travel, torque = run.get("steering.rack_travel"), run.get("steering.handwheel_torque")
    pinion = abs(travel) / R_PINION
    assert 0.0 < pinion < 0.5  # the column gave way
    assert torque == pytest.approx(k_col * (0.5 - pinion), rel=1e-6)


def test_locked_rack_does_not_move():
    with FmuRun(inputs=GRIP) as run:
        run.setup()
        run.step(handwheel_angle=0.2)
        run.step(steering_mode=2)
        locked = run.get("steering.rack_travel")
        for k in range(1, 11):
            run.step(handwheel_angle=0.2 + 0.5 * k, **{"FL.pad_Fy": 300.0 * k})
        assert run.get("steering.rack_travel") == pytest.approx(locked, abs=1e-12)


def _front_roll_stiffness(inputs: dict, vehicle=None) -> float:
    diffs = []
    for phi in (0.25 * DEG, -0.25 * DEG):
        with FmuRun(vehicle_file=vehicle, parameters={"kinematic": True}, inputs=inputs) as run:
            run.setup()
            for k in range(1, 6):
                run.step(table_roll=phi * k / 5)
            fz = [run.get(n) for n in corner_names("Fz")]
            half = 0.5 * (run.get("FL.cp_y") - run.get("FR.cp_y"))
        diffs.append(fz[0] - fz[1])
    return abs(half * (diffs[0] - diffs[1]) / (0.5 * DEG))


def test_disconnected_bar_takes_out_exactly_the_bar():
    no_bar = temp_vehicle({"front.anti_roll_bar.torsional_rate_Nm_per_deg": 0.0})
    connected = _front_roll_stiffness({})
    disconnected = _front_roll_stiffness({"arb_connected_F": False})
    without = _front_roll_stiffness({}, no_bar)
    assert disconnected < 0.8 * connected
    assert disconnected == pytest.approx(without, rel=1e-3)


def test_disconnected_tie_rod_leaves_the_wheel_to_the_tyre():
    toe = {}
    for connected in (True, False):
        with FmuRun(inputs=GRIP | {"FL.tie_rod_connected": connected}) as run:
            run.setup()
            base = run.get("FL.toe")
            for k in range(1, 11):
                run.step(**{"FL.pad_yaw": 0.002 * k / 10})
            toe[connected] = run.get("FL.toe") - base
    # Connected, the column, tie rod and bushings hold it; disconnected, only the kingpin geometry resists.
    assert abs(toe[False]) > 5 * abs(toe[True])


@pytest.mark.parametrize("brake", [True, False])
def test_brake_decides_whether_the_pad_can_pull(brake):
    with FmuRun(inputs={"FL.brake_on": brake}) as run:
        run.setup()
        for k in range(1, 11):
            run.step(**{"FL.pad_Fx": -800.0 * k / 10})
        fx = run.get("FL.Fx")
    assert fx == pytest.approx(-800.0 if brake else 0.0, abs=1.0)
