"""The steering rack's travel stops and the power assist's limit, checked by the rack's statics, the
stop law of the vehicle file and the reference kinematics."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun
from tests.reference import macpherson
from tests.test_fmu_steering_switches import _assist

V = json.loads(VEHICLE.read_text())
STEER = V["front"]["steering"]
STOP = STEER["rack_stop"]
TRAVEL = STOP["travel_mm"] * 1e-3
HP = V["front"]["hardpoints"]
# Rack travel per handwheel radian, signed: a steering arm behind the wheel centre moves the rack to -y
# to steer left (+ handwheel).
R_SIGNED = (-1.0 if HP["tierod_outer"][0] < HP["wheel_center"][0] else 1.0) * STEER["rack_travel_per_rev_mm"] \
    * 1e-3 / (2 * math.pi)
WARNING = 1  # fmi2Warning
STEER_OUT = ("steering.rack_travel", "steering.rack_force", "steering.handwheel_torque", "steering.assist_force")


def _stop_force(out: dict[str, float]) -> float:
    """Force of the stops on the rack along y from the rack's balance: the column through the pinion,
    the assist and the tie rods are the other loads on it (the housing is free along its axis)."""
    drive = out["steering.handwheel_torque"] / R_SIGNED + out["steering.assist_force"] * math.copysign(1.0, R_SIGNED)
    return -(out["steering.rack_force"] + drive)


def _stop_depth(force: float) -> float:
    """Travel past the stop that carries `force` (N) by the bump-stop law: k d^2 / (2 w) up to the
    progression w, then k (d - w / 2)."""
    k, w = STOP["rate_N_per_mm"] * 1e3, STOP["progression_mm"] * 1e-3
    return math.sqrt(2.0 * w * force / k) if force < 0.5 * k * w else force / k + 0.5 * w


def _stop_warnings(run: FmuRun) -> list[str]:
    return [m for m, s in zip(run.log, run.log_status, strict=True) if "travel stop" in m and s == WARNING]


def _reference_steer(rack: float) -> tuple[float, float]:
    """Left and right road-wheel steer (rad) of the reference kinematics at design travel."""
    return tuple(macpherson.solve_corner(V, 0.0, rack_m=rack, side=s)["steer"] for s in ("left", "right"))


@pytest.mark.parametrize("assist", [True, False])
def test_handwheel_step_of_20_rad_ends_on_the_rack_stop(assist):
    """20 rad (the input's limit) asks for 153 mm of rack travel; the rack stops at its stop, pressed in
    by what the stop's law gives for the load on it, and the log warns once. Without stops the rack
    went to -151 mm and the wheels to -140 mm of travel."""
    with FmuRun(inputs={"power_assist": assist}) as run:
        run.setup()
        run.step(handwheel_angle=20.0)
        out = run.get_many(STEER_OUT + ("FL.wheel_travel", "FR.wheel_travel", "FL.steer", "FR.steer"))
        warnings = _stop_warnings(run)
    force = _stop_force(out)
    assert force > 1e5  # the column wound up against the stop: a load the stop has to carry
    assert out["steering.rack_travel"] == pytest.approx(-(TRAVEL + _stop_depth(force)), abs=1e-7)
    # The bent-over law tends to its limit from below; this far past it rounding may land one ulp above.
    assert out["steering.assist_force"] <= STEER["assist_max_force_N"] * (1.0 + 1e-12)
    for corner in ("FL", "FR"):
        assert abs(out[f"{corner}.wheel_travel"]) < 0.005
    # At the lock the wheels steer as the reference kinematics say at that rack travel (the compliant
    # linkage gives a little under the tie rods' load).
    left, right = _reference_steer(out["steering.rack_travel"])
    assert out["FL.steer"] == pytest.approx(left, abs=math.radians(1.0))
    assert out["FR.steer"] == pytest.approx(right, abs=math.radians(1.0))
    assert math.degrees(max(out["FL.steer"], out["FR.steer"])) < 45.0
    assert len(warnings) == 1
    assert "front.steering.rack_stop.travel_mm" in warnings[0]


def test_rigid_column_holds_the_rack_at_the_stop():
    """Kinematic (rigid column): the rack follows the handwheel up to the stop and stays there."""
    with FmuRun(parameters={"kinematic": True}) as run:
        run.setup()
        run.step(handwheel_angle=20.0)
        travel, steer = run.get("steering.rack_travel"), (run.get("FL.steer"), run.get("FR.steer"))
        warnings = _stop_warnings(run)
    assert travel == pytest.approx(-TRAVEL, abs=1e-9)
    left, right = _reference_steer(travel)
    assert steer[0] == pytest.approx(left, abs=math.radians(0.3))
    assert steer[1] == pytest.approx(right, abs=math.radians(0.3))
    assert len(warnings) == 1


def test_stop_warning_comes_once_per_contact():
    """Into the left lock, held there, out, into the right lock and out: two contacts, two warnings, each
    at the first communication point past the stop (found here from the rack travel itself)."""
    ramp = list(np.linspace(0.0, 12.0, 31))[1:]
    angles = ramp + [12.0] * 5 + ramp[::-1] + [-a for a in ramp] + [-a for a in ramp[::-1]]
    with FmuRun() as run:
        run.setup()
        travel, seen = [], []
        for a in angles:
            run.step(handwheel_angle=a)
            travel.append(run.get("steering.rack_travel"))
            seen.append(len(_stop_warnings(run)))
    on = np.abs(np.asarray(travel)) > TRAVEL
    entries = np.flatnonzero(on & ~np.concatenate(([False], on[:-1])))
    assert len(entries) == 2
    assert np.flatnonzero(np.diff(np.concatenate(([0], seen)))).tolist() == entries.tolist()
    assert seen[-1] == 2


@pytest.mark.parametrize("amplitude_deg,grip", [(180.0, False), (90.0, True)])
def test_standard_steering_sweep_stays_off_the_stops(amplitude_deg, grip):
    """The workbook's steering tests (7.1: +-180 deg, pads free; 7.3: +-90 deg, tyres gripping their
    pads) never load the stops: no warning, and the rack's balance needs no stop force."""
    inputs = {f"{c}.pad_{a}_mode": 1 for c in ("FL", "FR", "RL", "RR") for a in ("x", "y", "yaw")} if grip else {}
    amp = math.radians(amplitude_deg)
    angles = np.concatenate((np.linspace(0, amp, 20), np.linspace(amp, -amp, 40), np.linspace(-amp, 0, 20)))
    with FmuRun(inputs=inputs) as run:
        run.setup()
        forces, travel = [], []
        for a in angles:
            run.step(handwheel_angle=float(a))
            out = run.get_many(STEER_OUT)
            forces.append(_stop_force(out))
            travel.append(out["steering.rack_travel"])
        warnings = _stop_warnings(run)
    assert max(np.abs(travel)) < 0.5 * TRAVEL
    assert max(np.abs(forces)) < 1e-3
    assert warnings == []


def test_assist_bends_over_to_its_limit():
    """A large handwheel torque: the assist is the boost curve bent over to its limit, never above it."""
    with FmuRun(inputs={"steering_mode": 1, "tyre_mode": 0} | {f"{c}.pad_{a}_mode": 1 for c in ("FL", "FR")
                                                               for a in ("x", "y", "yaw")}) as run:
        run.setup()
        for k in range(1, 11):
            run.step(handwheel_torque=12.0 * k / 10)
        torque, assist = run.get("steering.handwheel_torque"), run.get("steering.assist_force")
    parabola = STEER["assist_force_N"] * (torque / STEER["assist_torque_Nm"]) ** 2
    assert assist == pytest.approx(_assist(torque), rel=1e-9)
    assert 0.8 * STEER["assist_max_force_N"] < assist < min(parabola, STEER["assist_max_force_N"])
