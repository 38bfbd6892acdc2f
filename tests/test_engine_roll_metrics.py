"""What each roll metric contains, checked on a real FMU roll test against closed forms from the vehicle
file and the reference kinematics: the tyres' lean part, the suspension alone, and the total as the
suspension in series with the tyres plus their lean."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.analysis.metrics import METRICS, roll_metrics
from kcengine.plan.standard import roll_schedule
from tests.fmu_harness import VEHICLE
from tests.reference import macpherson
from tests.test_fmu_statics import _front_rates, _rear_rates, _series

V = json.loads(VEHICLE.read_text())
DEG = math.pi / 180.0
KEY = {"F": "front", "R": "rear"}


@pytest.fixture(scope="module")
def roll():
    """The kinematic car (the closed forms assume ideal joints) with its tyres' lean rate, rolled +-1 deg."""
    with VirtualKCTestRig(parameters={"kinematic": True}) as rig:
        result = rig.run(roll_schedule(amplitude_rad=math.radians(1.0), period_s=12.0))
    return result, roll_metrics(result)


def _value(frame, metric: str, location: str) -> float:
    return float(frame[(frame["metric"] == metric) & (frame["location"] == location)]["value"].iloc[0])


def _half_tracks(result, axle: str) -> tuple[float, float]:
    """Half track (m) of the contact points and of the wheel centres at set-up."""
    cp = 0.5e-3 * (result.get_channel(f"{axle}L contact point y")[0] - result.get_channel(f"{axle}R contact point y")[0])
    wc = 0.5e-3 * (result.setup_offset(f"{axle}L wheel centre y") - result.setup_offset(f"{axle}R wheel centre y"))
    return cp, wc


def _suspension_share(result, axle: str) -> float:
    """d(suspension roll)/d(table roll) of the run, from its wheel travels (the rest is the tyres' give)."""
    mask = result.phase_mask("roll")
    _, wc = _half_tracks(result, axle)
    travel = {s: result.get_channel(f"{axle}{s} wheel travel")[mask] for s in "LR"}
    return float(np.polyfit(result.get_channel("table roll")[mask], (travel["R"] - travel["L"]) / (2e3 * wc) / DEG, 1)[0])


def test_tyre_lean_roll_stiffness_is_the_lean_springs_through_the_wheels_lean(roll):
    """Each wheel leans against its pad by the body's roll less its camber change relative to the body,
    so the pads' Mx gives 2 k_lean (1 + gamma' h s), gamma' = d(camber)/d(travel) (reference kinematics;
    0 at the twist beam, whose arms turn about the pivot axis), h the half track of the wheel centres and
    s the suspension's share of the roll. The issue found 54 of 760 N.m/deg front in the roll stiffness."""
    result, metrics = roll
    h = 1e-3
    cam = [macpherson.solve_corner(V, z, side="left")["camber"] for z in (-h, h)]
    gamma = {"F": (cam[1] - cam[0]) / (2 * h), "R": 0.0}
    for axle in ("F", "R"):
        _, wc = _half_tracks(result, axle)
        k_lean = V[KEY[axle]]["tyre"]["lean_rate_Nm_per_deg"]
        expected = 2.0 * k_lean * (1.0 + gamma[axle] * wc * _suspension_share(result, axle))
        assert _value(metrics, "tyre lean roll stiffness", axle) == pytest.approx(expected, rel=0.01), axle
    assert _value(metrics, "tyre lean roll stiffness", "total") == pytest.approx(
        _value(metrics, "tyre lean roll stiffness", "F") + _value(metrics, "tyre lean roll stiffness", "R"))


def test_suspension_roll_stiffness_is_springs_and_bar_alone(roll):
    """2 h_cp h_wc (k_spring + k_bar) per axle, the per-wheel anti-phase rates from the hardpoints and the
    reference kinematics: no tyre in it, neither its give nor its lean. The rear (roll centre at the ground)
    matches to 1 %; the front's 226 mm roll centre adds the static load's lever as the contact points
    shift and the pad load's lean in body axes, 3 % here. With the pads' Mx in it (as 'roll stiffness
    without tyres' had) the rear is 14 % and the front 10 % above."""
    result, metrics = roll
    for axle, rates, tol in (("F", _front_rates(V), 0.05), ("R", _rear_rates(V), 0.02)):
        cp, wc = _half_tracks(result, axle)
        expected = 2.0 * cp * wc * sum(rates) * DEG
        assert _value(metrics, "suspension roll stiffness", axle) == pytest.approx(expected, rel=tol), axle


def test_roll_stiffness_is_suspension_in_series_with_tyres_plus_their_lean(roll):
    """Roll stiffness - tyre lean part = the suspension in series with the tyres' vertical roll rate
    2 h_cp h_wc k_tyre; the distribution is of the roll stiffness with both."""
    result, metrics = roll
    for axle in ("F", "R"):
        cp, wc = _half_tracks(result, axle)
        k_tyre = 2.0 * cp * wc * V[KEY[axle]]["tyre"]["vertical_rate_N_per_mm"] * 1e3 * DEG
        vertical = _value(metrics, "roll stiffness", axle) - _value(metrics, "tyre lean roll stiffness", axle)
        assert vertical == pytest.approx(_series(_value(metrics, "suspension roll stiffness", axle), k_tyre),
                                         rel=0.02), axle
    front, rear = _value(metrics, "roll stiffness", "F"), _value(metrics, "roll stiffness", "R")
    assert _value(metrics, "roll stiffness distribution", "F") == pytest.approx(100.0 * front / (front + rear))


def test_each_roll_stiffness_says_what_it_contains():
    """The registry names the content of each roll stiffness (the docs page must name every metric:
    test_docs)."""
    for name, words in (("roll stiffness", ("pad Mx", "series with the tyres")),
                        ("tyre lean roll stiffness", ("pad Mx", "lean")),
                        ("suspension roll stiffness", ("suspension alone", "neither"))):
        assert all(w in METRICS[name].description for w in words), name
    assert "roll stiffness without tyres" not in METRICS
