"""The five-link rear (``rear.template`` = ``MultiLink``) in the real FMU, kinematic car.

Against what does not use the FMU: the separately coded constraint solve of tests/reference/multilink.py
(the upright's six coordinates from the five link lengths at each wheel-centre height) for toe, camber and
the wheel-centre path of the example sedan (a 4.5-link: its upper links share their upright point, an
A-arm), with its spring on a link (a link body with the spin lock) or on the A-arm (an A-arm body); and a
closed form: links in parallel, equal pairs (a parallelogram in side and front view) translate the upright,
so toe and camber stay and the wheel centre follows the two arcs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.fmu_harness import ROOT, kinematic_table_sweep, temp_vehicle
from tests.reference import multilink

DEG = math.pi / 180.0
SEDAN = ROOT / "vehicles" / "sedan_multilink.json"
OUTS = ("wc_x", "wc_y", "wc_z", "toe", "camber", "spring_length")
# Table travel moving the rear wheels about +-70 mm relative to the body.
TABLE = np.concatenate([np.linspace(0.0, -0.09, 19), np.linspace(-0.09, 0.09, 37)])
SIDES = (("left", "RL"), ("right", "RR"))


def _bounce(path: Path) -> dict[str, np.ndarray]:
    """A bounce sweep (table z) of the kinematic car held at design: the rear corners' outputs, their wheel
    centres also in the design frame (``design_wc_*``)."""
    return kinematic_table_sweep(path, "table_z", TABLE, OUTS)


@pytest.fixture(scope="module")
def sedan_vehicle() -> dict:
    return json.loads(SEDAN.read_text())


# The spring on the upper A-arm (an A-arm body on its ideal pivot axis) instead of the trailing link.
SPRING_ON_ARM = {"rear.multilink.spring_on": "upper_front", "rear.hardpoints.spring_lower": [-2700.0, 600.0, 440.0],
                 "rear.hardpoints.spring_upper": [-2700.0, 560.0, 700.0], "rear.spring.free_length_mm": 330.0,
                 "rear.bump_stop.length_mm": 150.0, "rear.rebound_stop.length_mm": 320.0}
LAYOUTS = {"sedan": None, "spring on the A-arm": SPRING_ON_ARM}


@pytest.fixture(scope="module", params=list(LAYOUTS))
def sedan_bounce(request) -> tuple[str, dict[str, np.ndarray]]:
    changes = LAYOUTS[request.param]
    return request.param, _bounce(SEDAN if changes is None else temp_vehicle(changes, base=SEDAN))


@pytest.mark.parametrize(("side", "corner"), SIDES)
def test_bounce_matches_the_constraint_solve(sedan_bounce, sedan_vehicle, side, corner):
    """Toe, camber and the wheel centre's x and y against the reference's at the FMU's own wheel-centre
    heights: 1e-6 deg and 1e-6 mm."""
    _, rec = sedan_bounce
    z = rec[f"{corner}.design_wc_z"]
    travel = z - sedan_vehicle["rear"]["hardpoints"]["wheel_center"][2] * 1e-3
    assert travel.min() < -0.05 and travel.max() > 0.05, (travel.min(), travel.max())
    ref = multilink.sweep(sedan_vehicle, z, side)
    np.testing.assert_allclose(rec[f"{corner}.toe"], ref["toe"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"{corner}.camber"], ref["camber"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"{corner}.design_wc_x"], ref["wheel_center"][:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec[f"{corner}.design_wc_y"], ref["wheel_center"][:, 1], rtol=0, atol=1e-9)
    # not a constant: the multi-link's camber gain and bump steer are there to be matched
    assert np.ptp(ref["camber"]) > 0.5 * DEG and np.ptp(ref["toe"]) > 0.05 * DEG


def test_the_spring_follows_the_part_that_carries_it(sedan_bounce, sedan_vehicle):
    """The spring length changes with travel as the distance from its body seat to its seat on the part
    rear.multilink.spring_on names (checked here only for its direction: bump shortens it)."""
    _, rec = sedan_bounce
    z, length = rec["RL.design_wc_z"], rec["RL.spring_length"]
    assert np.polyfit(z, length, 1)[0] < -0.3


# Parallel, equal pairs: two lateral links (upper_front, lower_rear) and the toe link across the car, all
# LAT long; two longitudinal links (lower_front, upper_rear) along it, LON long. Translating the upright
# keeps every length when |LAT e_y + t| = LAT and |-LON e_x + t| = LON: a one-parameter family, camber and
# toe fixed.
LAT, LON = 0.350, 0.400
PARALLELOGRAM = {
    "rear.multilink.hardpoints.upper_front_body": [-2750.0, 400.0, 464.0],
    "rear.multilink.hardpoints.upper_front_upright": [-2750.0, 750.0, 464.0],
    "rear.multilink.hardpoints.lower_rear_body": [-2750.0, 400.0, 164.0],
    "rear.multilink.hardpoints.lower_rear_upright": [-2750.0, 750.0, 164.0],
    "rear.multilink.hardpoints.toe_link_body": [-2900.0, 400.0, 314.0],
    "rear.multilink.hardpoints.toe_link_upright": [-2900.0, 750.0, 314.0],
    "rear.multilink.hardpoints.lower_front_body": [-2350.0, 700.0, 214.0],
    "rear.multilink.hardpoints.lower_front_upright": [-2750.0, 700.0, 214.0],
    "rear.multilink.hardpoints.upper_rear_body": [-2350.0, 700.0, 414.0],
    "rear.multilink.hardpoints.upper_rear_upright": [-2750.0, 700.0, 414.0],
    "rear.multilink.spring_on": "upright", "rear.multilink.droplink_on": "upright",
    "rear.hardpoints.spring_lower": [-2650.0, 700.0, 300.0], "rear.hardpoints.spring_upper": [-2650.0, 640.0, 560.0],
    "rear.spring.free_length_mm": 330.0, "rear.bump_stop.length_mm": 150.0, "rear.rebound_stop.length_mm": 320.0,
    "rear.wheel.toe_deg": 0.0, "rear.wheel.camber_deg": 0.0,
}


def _translation(tz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tx, ty) of the upright's translation for a rise tz: from the two arcs, tx = -(LAT/LON) ty and
    a ty^2 + 2 LAT ty + tz^2 = 0 with a = 1 + (LAT/LON)^2 (the root through zero)."""
    a = 1.0 + (LAT / LON) ** 2
    ty = (-LAT + np.sqrt(LAT**2 - a * tz**2)) / a
    return -(LAT / LON) * ty, ty


def test_parallelogram_keeps_toe_and_camber_and_follows_the_arcs():
    rec = _bounce(temp_vehicle(PARALLELOGRAM, base=SEDAN))
    wc0 = np.array([-2.750, 0.800, 0.314])
    for corner, sign in (("RL", 1.0), ("RR", -1.0)):
        tz = rec[f"{corner}.design_wc_z"] - wc0[2]
        assert np.ptp(tz) > 0.1
        tx, ty = _translation(tz)
        np.testing.assert_allclose(rec[f"{corner}.toe"], 0.0, rtol=0, atol=1e-9 * DEG)
        np.testing.assert_allclose(rec[f"{corner}.camber"], 0.0, rtol=0, atol=1e-9 * DEG)
        np.testing.assert_allclose(rec[f"{corner}.design_wc_x"], wc0[0] + tx, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rec[f"{corner}.design_wc_y"], sign * (wc0[1] + ty), rtol=0, atol=1e-9)


def test_car_picture_keeps_the_links_rigid_and_the_wheels_on_their_channels():
    """kcengine.view.geometry on a bounce of the kinematic multi-link sedan: every link drawn from its body
    point to its upright point keeps its design length (the upright's pose channels against the link
    lengths of the vehicle file), the wheel centres are on their channels, and the spring drawn on the
    trailing link has the spring channel's length."""
    from kcengine import VirtualKCTestRig
    from kcengine.plan.standard import bounce_schedule
    from kcengine.view import car_geometry

    with VirtualKCTestRig(vehicle=SEDAN, parameters={"kinematic": True}, geometry=True) as rig:
        result = rig.run(bounce_schedule(amplitude_m=0.05, period_s=4.0, sample_rate=25.0), geometry=True)
    vehicle = json.loads(SEDAN.read_text())
    hp = vehicle["rear"]["multilink"]["hardpoints"]
    n = len(result.time)
    for k in range(result.metadata["setup_sample"], n, max(1, n // 12)):
        g = car_geometry(result, k)
        for c in ("RL", "RR"):
            for link in multilink.LINKS:
                design = np.linalg.norm(np.subtract(hp[f"{link}_upright"], hp[f"{link}_body"]))
                now = np.linalg.norm(g.hardpoints[f"{c}.{link}_upright@trailing_arm_{c}"] - g.hardpoints[f"{c}.{link}_body@body"])
                assert now == pytest.approx(design, abs=1e-6), (c, link, k)
            channels = [result.get_channel(f"{c} wheel centre {q}")[k] + result.setup_offsets[f"{c} wheel centre {q}"]
                        for q in "xyz"]
            np.testing.assert_allclose(g.wheel_centres[c], channels, rtol=0, atol=1e-9)
            spring = np.linalg.norm(g.hardpoints[f"{c}.spring_upper@body"] - g.hardpoints[f"{c}.spring_lower@trailing_arm_{c}"])
            assert spring == pytest.approx(result.get_channel(f"{c} spring length")[k], abs=0.5)
    names = {p.name for p in g.parts}
    assert {"RL toe link", "RR lower front link", "RL upright", "RL spring"} <= names
