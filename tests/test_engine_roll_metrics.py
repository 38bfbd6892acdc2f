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
from tests.reference import macpherson, twistbeam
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
    at the twist beam in opposite travel, each arm turning about the line through its pivot and the beam's
    shear centre), h the half track of the wheel centres and
    s the suspension's share of the roll. The issue found 54 of 760 N.m/deg front in the roll stiffness."""
    result, metrics = roll
    h = 1e-3
    cam = [macpherson.solve_corner(V, z, side="left")["camber"] for z in (-h, h)]
    gamma = {"F": (cam[1] - cam[0]) / (2 * h), "R": twistbeam.gradients(V, "opposite")["camber"]}
    for axle in ("F", "R"):
        _, wc = _half_tracks(result, axle)
        k_lean = V[KEY[axle]]["tyre"]["lean_rate_Nm_per_deg"]
        expected = 2.0 * k_lean * (1.0 + gamma[axle] * wc * _suspension_share(result, axle))
        assert _value(metrics, "tyre lean roll stiffness", axle) == pytest.approx(expected, rel=0.01), axle
    assert _value(metrics, "tyre lean roll stiffness", "total") == pytest.approx(
        _value(metrics, "tyre lean roll stiffness", "F") + _value(metrics, "tyre lean roll stiffness", "R"))


def _roll_centre(axle: str) -> float:
    """m: the swing-arm roll centre on the contact point's path in opposite travel (the reference
    kinematics; the lowest point of the unloaded wheel circle)."""
    if axle == "R":
        return twistbeam.roll_centre_height(V)
    h, radius = 1e-4, V["front"]["tyre"]["unloaded_radius_mm"] * 1e-3

    def contact(z: float) -> np.ndarray:
        sol = macpherson.solve_corner(V, z, side="left")
        a, up = sol["axle"], np.array([0.0, 0.0, 1.0])
        down = up - np.dot(up, a) * a
        return sol["wheel_center"] - radius * down / np.linalg.norm(down)

    return float((contact(h)[1] - contact(-h)[1]) / (2 * h) * abs(contact(0.0)[1]))


def test_suspension_roll_stiffness_is_springs_and_bar_alone(roll):
    """2 h_cp h_wc (k_spring + k_bar) per axle, the per-wheel anti-phase rates from the hardpoints and the
    reference kinematics: no tyre in it, neither its give nor its lean. With the roll centre h_rc above
    the ground two more terms (virtual work on the roll with the pad loads level, the body rolled by
    phi = psi / s): the axle load W acts in body axes with a lateral part W phi on the contact points'
    path (dy/dz = h_rc / h_cp), and those points shift by it under W, together W h_rc (1/s + h_wc/h_cp);
    the tyres' lean moments (2 k_lean (phi + gamma' z)) work on the wheels' camber change gamma',
    2 k_lean gamma' h_cp (1/s + gamma' h_wc). Both axles to 2 % (measured 0.9 % front, 1.5 % rear). With
    the pads' Mx in the metric (as 'roll stiffness without tyres' had) the rear was 14 % and the front
    10 % above."""
    result, metrics = roll
    h = 1e-3
    cam = [macpherson.solve_corner(V, z, side="left")["camber"] for z in (-h, h)]
    gamma = {"F": (cam[1] - cam[0]) / (2 * h), "R": twistbeam.gradients(V, "opposite")["camber"]}
    for axle, rates in (("F", _front_rates(V)), ("R", _rear_rates(V))):
        cp, wc = _half_tracks(result, axle)
        share = _suspension_share(result, axle)
        load = result.setup_offset(f"{axle}L Fz") + result.setup_offset(f"{axle}R Fz")
        k_lean = V[KEY[axle]]["tyre"]["lean_rate_Nm_per_deg"] / DEG
        expected = (2.0 * cp * wc * sum(rates) + load * _roll_centre(axle) * (1.0 / share + wc / cp)
                    + 2.0 * k_lean * gamma[axle] * cp * (1.0 / share + gamma[axle] * wc)) * DEG
        assert _value(metrics, "suspension roll stiffness", axle) == pytest.approx(expected, rel=0.02), axle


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
