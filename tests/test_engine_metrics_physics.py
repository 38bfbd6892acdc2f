"""Metrics of real FMU runs against values computed independently from the model's own data:
bump steer against a finite difference of the toe channel, wheel rate against the spring's rate
along the reference kinematics, roll stiffness against springs and bar in series with the tyres."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.metrics import bounce_metrics, roll_metrics
from kcengine.schedules import bounce_schedule, roll_schedule
from tests.fmu_harness import VEHICLE, temp_vehicle
from tests.reference import macpherson
from tests.test_fmu_statics import _front_rates, _rear_rates, _series, _spring_wheel_rate

V = json.loads(VEHICLE.read_text())


def _value(frame, metric: str, location: str) -> float:
    row = frame[(frame["metric"] == metric) & (frame["location"] == location)]
    return float(row["value"].iloc[0])


@pytest.fixture(scope="module")
def bounce():
    with VirtualKCTestRig(parameters={"kinematic": True, "solver_tolerance": 1e-8}) as rig:
        return rig.run(bounce_schedule(amplitude_m=0.03, period_s=12.0))


def test_bump_steer_equals_a_finite_difference_of_the_toe_channel(bounce):
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    for corner in ("FL", "RL"):
        travel = bounce.get_channel(f"{corner} wheel travel")
        toe = bounce.get_channel(f"{corner} toe")
        mask = bounce.phase_mask("bounce")
        t, y = travel[mask], toe[mask]
        # The first ramp (set-up to +A in table z: travel falls monotonically): central difference at 0.
        i = int(np.argmin(np.abs(t[: len(t) // 4])))
        fd = (y[i + 1] - y[i - 1]) / (t[i + 1] - t[i - 1]) * 1000.0  # deg/m
        assert _value(metrics, "bump steer", corner) == pytest.approx(fd, rel=0.01)


def test_wheel_rate_equals_the_spring_rate_along_the_kinematics(bounce):
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    travel0 = bounce.setup_offsets["FL wheel centre z"] * 1e-3 - V["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    h = 1e-3
    lengths = tuple(macpherson.solve_corner(V, travel0 + z, side="left")["spring_length"] for z in (-h, 0.0, h))
    spring = V["front"]["spring"]
    k_front = _spring_wheel_rate(spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3, lengths, h)
    assert _value(metrics, "wheel rate", "FL") == pytest.approx(k_front / 1e3, rel=0.03)
    k_rear, _ = _rear_rates(V)
    assert _value(metrics, "wheel rate", "RL") == pytest.approx(k_rear / 1e3, rel=0.03)


def test_roll_stiffness_metric_matches_springs_bar_and_tyres():
    """The metric is the whole roll moment of the pads (load transfer plus the static loads' lever as
    the contact points shift, plus pad moments, here zero: no tyre lean rate); the independent rate
    leaves out the shift and the roll-centre effect of the level pad load (see test_fmu_statics): a few
    per cent each."""
    no_lean = temp_vehicle({"front.tyre.lean_rate_Nm_per_deg": 0.0, "rear.tyre.lean_rate_Nm_per_deg": 0.0})
    with VirtualKCTestRig(vehicle=no_lean, parameters={"kinematic": True}) as rig:  # no pad lean moments
        result = rig.run(roll_schedule(amplitude_rad=math.radians(1.0), period_s=12.0))
    metrics = roll_metrics(result)
    for axle, (k_spring, k_bar), key in (("F", _front_rates(V), "front"), ("R", _rear_rates(V), "rear")):
        half_track = 0.5 * (result.get_channel(f"{axle}L contact point y")[0]
                            - result.get_channel(f"{axle}R contact point y")[0]) * 1e-3
        k_wheel = _series(k_spring + k_bar, V[key]["tyre"]["vertical_rate_N_per_mm"] * 1e3)
        expected = 2.0 * half_track**2 * k_wheel * math.pi / 180.0  # N.m/deg
        assert _value(metrics, "roll stiffness", axle) == pytest.approx(expected, rel=0.12 if axle == "F" else 0.06)
