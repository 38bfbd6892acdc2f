"""The twist beam's shear centre: roll camber and roll steer of the real FMU against the closed-form
twist-beam kinematics of tests/reference/twistbeam.py (each arm turning about the line through its pivot
and the shear centre in opposite travel, about the pivot axis in parallel travel), on the kinematic and
the compliant car, with the shear centre above and below the pivot axis; parallel travel as before."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.analysis.metrics import bounce_metrics, roll_metrics
from kcengine.plan.standard import bounce_schedule, roll_schedule
from tests.fmu_harness import VEHICLE, temp_vehicle
from tests.reference import twistbeam
from tests.test_fmu_vehicle_errors import _init_error

PIVOT_Z = json.loads(VEHICLE.read_text())["rear"]["hardpoints"]["pivot"][2]
# The example car's shear centre (20 mm above the pivot axis), and 60 mm above and below it.
SHEAR_CENTRES = {"example": None, "above": PIVOT_Z + 60.0, "below": PIVOT_Z - 60.0}
CORNERS = (("RL", "left"), ("RR", "right"))


def _vehicle(shear_centre_z_mm: float | None):
    path = None if shear_centre_z_mm is None else temp_vehicle({"rear.twist_beam.shear_centre_z_mm": shear_centre_z_mm})
    return path, json.loads((path or VEHICLE).read_text())


def _value(frame, metric: str, location: str) -> float:
    return float(frame[(frame["metric"] == metric) & (frame["location"] == location)]["value"].iloc[0])


@functools.cache
def _roll(car: str, centre: str):
    """A +-1 deg roll test of the car with the shear centre ``centre``: its roll metrics, the vehicle dict
    and the rear axle's parallel and opposite wheel travel per table roll (m/deg, fitted from the run's own
    wheel travels)."""
    path, vehicle = _vehicle(SHEAR_CENTRES[centre])
    with VirtualKCTestRig(vehicle=path, parameters={"kinematic": car == "kinematic"}) as rig:
        result = rig.run(roll_schedule(amplitude_rad=math.radians(1.0), period_s=4.0))
    mask = result.phase_mask("roll")
    table = result.get_channel("table roll")[mask]
    z = {s: result.get_channel(f"R{s} wheel travel")[mask] * 1e-3 for s in "LR"}
    d_par = float(np.polyfit(table, 0.5 * (z["L"] + z["R"]), 1)[0])
    d_opp = float(np.polyfit(table, 0.5 * (z["L"] - z["R"]), 1)[0])
    return roll_metrics(result), vehicle, d_par, d_opp


CARS = ("kinematic", "compliant")
# Kinematic: the FMU's arms follow the closed form but for the set-up offsets (the car settles a few mm
# from design and pitches): 0.1 % in camber, 0.001 deg/deg in steer. Compliant: the pivot bushings give
# under the roll's load changes and move the arms' turning axes (measured 1.8 % in camber, 3 % in steer).
TOLERANCE = {"kinematic": (0.005, 0.002), "compliant": (0.03, 0.006)}  # camber relative, steer deg/deg


@pytest.mark.parametrize("centre", SHEAR_CENTRES)
@pytest.mark.parametrize("car", CARS)
def test_roll_camber_and_roll_steer_follow_the_pivot_to_shear_centre_axis(car, centre):
    """Each wheel's roll camber and roll steer (camber and toe in body axes per table roll) equal the
    closed form's opposite-travel gradients times the run's opposite travel per roll (plus the parallel
    part, about the pivot axis, which the held bounce keeps near zero)."""
    metrics, vehicle, d_par, d_opp = _roll(car, centre)
    cam_tol, steer_tol = TOLERANCE[car]
    for corner, side in CORNERS:
        ref = twistbeam.roll_gradients(vehicle, side, d_par, d_opp)
        assert _value(metrics, "roll camber", corner) == pytest.approx(math.degrees(ref["camber"]), rel=cam_tol)
        assert _value(metrics, "roll steer", corner) == pytest.approx(math.degrees(ref["toe"]), abs=steer_tol)


@pytest.mark.parametrize("centre,sign", [("above", -1.0), ("below", 1.0)])
@pytest.mark.parametrize("car", CARS)
def test_roll_steer_changes_sign_with_the_shear_centre_height(car, centre, sign):
    """Above the pivot axis the bumped wheel toes in (the left wheel rebounds as the body rolls left side
    up, so it toes out: roll steer < 0 on RL), below it toes out: the sign is the shear centre's, not the
    static toe's or camber's."""
    metrics = _roll(car, centre)[0]
    assert sign * _value(metrics, "roll steer", "RL") > 0.05
    assert sign * _value(metrics, "roll steer", "RR") < -0.05


@pytest.mark.parametrize("car", CARS)
def test_roll_camber_of_the_example_car_is_about_seventy_percent_of_body_roll(car):
    """The wheel's lean to the ground is the body's roll less the camber change relative to the body:
    1 - roll camber (RL, + top outward as the body rolls left side up). Trailing arms give 100 %, a rigid
    axle 0 %; a twist beam with its cross member at about a third of the arm behind the pivots about
    70 %. On the left wheel rising in rebound the camber turns positive relative to the body."""
    metrics = _roll(car, "example")[0]
    for corner, sign in (("RL", 1.0), ("RR", -1.0)):
        ground = 1.0 - sign * _value(metrics, "roll camber", corner)
        assert 0.6 < ground < 0.8, (corner, ground)


def test_closed_form_matches_the_small_angle_rotation_about_the_pivot_to_shear_centre_line():
    """The reference's own check, on a car without static toe and camber: a small turn omega about the unit
    axis d (pivot to shear centre) moves the wheel centre up by (omega d x r)_z and turns the axle (0, 1, 0)
    by omega d x y, so d(camber)/dz = -d_x / (d x r)_z and d(toe)/dz = -d_z / (d x r)_z (left), with
    r = wheel centre - pivot."""
    _, vehicle = _vehicle(None)
    vehicle["rear"]["wheel"] = {"toe_deg": 0.0, "camber_deg": 0.0}
    hp = twistbeam.hardpoints(vehicle, "left")
    d = hp["shear_centre"] - hp["pivot"]
    d /= np.linalg.norm(d)
    rise = np.cross(d, hp["wheel_center"] - hp["pivot"])[2]
    got = twistbeam.gradients(vehicle, "opposite", "left", h=1e-6)
    assert got["camber"] == pytest.approx(-d[0] / rise, rel=1e-6)
    assert got["toe"] == pytest.approx(-d[2] / rise, rel=1e-6)
    assert got["camber"] < -0.3  # rad/m: the bumped wheel gains negative camber relative to the body
    # the twist: the left arm turns by omega d, the right (its wheel at -z) by the mirror axis and the same
    # omega, so the right arm against the left by 2 omega |d_y| about y
    assert got["twist"] == pytest.approx(2.0 * abs(d[1]) / rise, rel=1e-5)
    par = twistbeam.gradients(vehicle, "parallel", "left", h=1e-6)
    assert abs(par["camber"]) < 1e-9 and abs(par["toe"]) < 1e-9  # a turn about y leaves an upright wheel so


@pytest.fixture(scope="module", params=["kinematic", "compliant"])
def bounce(request):
    with VirtualKCTestRig(parameters={"kinematic": request.param == "kinematic"}) as rig:
        return request.param, bounce_metrics(rig.run(bounce_schedule(amplitude_m=0.02, period_s=4.0)), window_mm=(-10.0, 10.0))


def test_parallel_travel_turns_both_arms_about_the_pivot_axis(bounce):
    """Bounce on the kinematic car: bump steer and bump camber as the closed form's turn about the pivot
    axis (the shear centre plays no part; the same numbers as the beam twisting about the pivot axis gave,
    2.552 deg/m and 0.326 deg/m), to 0.2 % in steer and 3 % in camber (the camber change is the toe's
    small x part of the axle turned about y, and the settled body's 0.17 deg pitch, which the closed form
    leaves out, shifts that part by 2 %). On both cars the rear bump steer is in
    the 0 to +4 deg/m that published passenger cars show (kc-reference section 4); on the compliant one
    the pivot bushings' give under the changing load adds 5 % to it."""
    car, metrics = bounce
    _, vehicle = _vehicle(None)
    for corner, side in CORNERS:
        assert 0.0 < _value(metrics, "bump steer", corner) < 4.0
        if car == "compliant":
            continue
        par = twistbeam.gradients(vehicle, "parallel", side)
        assert _value(metrics, "bump steer", corner) == pytest.approx(math.degrees(par["toe"]), rel=0.002)
        assert _value(metrics, "bump camber", corner) == pytest.approx(math.degrees(par["camber"]), rel=0.03)


def test_shear_centre_on_the_pivot_axis_is_refused_naming_its_keys():
    message = _init_error(temp_vehicle({"rear.twist_beam.shear_centre_x_mm": -2085.0,
                                        "rear.twist_beam.shear_centre_z_mm": 335.0}))
    assert "rear.twist_beam.shear_centre_x_mm" in message and "rear.twist_beam.shear_centre_z_mm" in message
    assert "at least 20 mm from the pivot axis" in message
