"""Checks of the reference kinematics against each other and against physics (no FMU involved).

Run with ``-s`` to see the printed bump steer, bump camber and Ackermann values.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import pytest

from tests.reference import macpherson, planar

DEG = math.pi / 180.0
SWEEP_M = np.linspace(-0.08, 0.08, 33)


@pytest.fixture(scope="module")
def car() -> dict[str, Any]:
    with planar.COMPACT_CAR.open(encoding="utf-8") as f:
        return json.load(f)


@pytest.fixture(scope="module")
def flat() -> dict[str, Any]:
    return planar.planar_vehicle()


def _mirror(v: np.ndarray) -> np.ndarray:
    out = np.array(v, dtype=float)
    out[..., 1] = -out[..., 1]
    return out


# ----------------------------------------------------------------------------------------------
# design point, conventions
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["left", "right"])
def test_zero_travel_returns_design_point(car: dict[str, Any], side: str) -> None:
    sol = macpherson.solve_corner(car, 0.0, 0.0, side)
    design = macpherson.corner_hardpoints(car, side)
    for name, point in sol["points"].items():
        np.testing.assert_allclose(point, design[name], rtol=0.0, atol=1e-15, err_msg=name)
    toe = car["front"]["wheel"]["toe_deg"] * DEG
    camber = car["front"]["wheel"]["camber_deg"] * DEG
    assert sol["toe"] == pytest.approx(toe, abs=1e-14)
    assert sol["camber"] == pytest.approx(camber, abs=1e-14)
    assert sol["steer"] == pytest.approx(-toe if side == "left" else toe, abs=1e-14)
    np.testing.assert_allclose(sol["axle"], macpherson.design_axle(car, side), rtol=0.0, atol=1e-15)
    seat = np.linalg.norm(design["strut_top"] - design["spring_lower_seat"])
    assert sol["spring_length"] == pytest.approx(seat, abs=1e-15)


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("toe_deg", [-3.0, 0.0, 0.1, 2.5])
@pytest.mark.parametrize("camber_deg", [-4.0, -0.5, 0.0, 3.0])
def test_design_axle_construction_and_inverse(side: str, toe_deg: float, camber_deg: float) -> None:
    wheel = {"toe_deg": toe_deg, "camber_deg": camber_deg}
    vehicle = {"front": {"template": "MacPhersonStrut", "wheel": wheel}}
    t, c = toe_deg * DEG, camber_deg * DEG
    a = macpherson.design_axle(vehicle, side)
    out = 1.0 if side == "left" else -1.0
    expected = np.array([math.sin(t) * math.cos(c), out * math.cos(t) * math.cos(c), -math.sin(c)])
    np.testing.assert_allclose(a, expected, rtol=0.0, atol=1e-16)
    assert np.linalg.norm(a) == pytest.approx(1.0, abs=1e-15)
    toe, camber, steer = macpherson.axle_angles(a, side)
    assert toe == pytest.approx(t, abs=1e-15)
    assert camber == pytest.approx(c, abs=1e-15)
    assert steer == pytest.approx(-t if side == "left" else t, abs=1e-15)


def test_sign_conventions_by_construction() -> None:
    """Toe-in: the outer end of each axle points forward; + camber: the outer end of each axle dips."""
    vehicle = {"front": {"template": "MacPhersonStrut", "wheel": {"toe_deg": 1.0, "camber_deg": 1.0}}}
    for side in ("left", "right"):
        a = macpherson.design_axle(vehicle, side)
        assert a[0] > 0.0 and a[2] < 0.0
    # a wheel steered left: the outward axle turned by + steer about z (left: - x, right: + x)
    for side, axle in (("left", [-0.1, 1.0, 0.0]), ("right", [0.1, -1.0, 0.0])):
        _, _, steer = macpherson.axle_angles(np.array(axle), side)
        assert steer > 0.0


# ----------------------------------------------------------------------------------------------
# constraints, warm starts, mirror symmetry
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("rack_mm", [-20.0, 0.0, 15.0])
def test_constraint_residuals_at_solution(car: dict[str, Any], side: str, rack_mm: float) -> None:
    for h in SWEEP_M:
        sol = macpherson.solve_corner(car, float(h), rack_mm * 1e-3, side)
        res = macpherson.constraint_residuals(car, sol)
        assert np.max(np.abs(res)) < 1e-10, (h, np.argmax(np.abs(res)))
        assert sol["max_residual"] < 1e-12


def test_constraint_residuals_detect_violations(car: dict[str, Any]) -> None:
    sol = macpherson.solve_corner(car, 0.03)
    bad = copy.deepcopy(sol)
    bad["points"]["tierod_outer"] = bad["points"]["tierod_outer"] + np.array([0.0, 1e-6, 0.0])
    assert np.max(np.abs(macpherson.constraint_residuals(car, bad))) > 1e-7
    bad = copy.deepcopy(sol)
    bad["wheel_travel"] = 0.0301
    assert np.max(np.abs(macpherson.constraint_residuals(car, bad))) > 1e-5


def test_sweep_matches_single_solves(car: dict[str, Any]) -> None:
    travels = np.array([0.05, -0.08, 0.0, 0.08, -0.01, 0.02])
    swept = macpherson.sweep(car, travels, rack=-0.01, side="right")
    for i, h in enumerate(travels):
        one = macpherson.solve_corner(car, float(h), -0.01, "right")
        np.testing.assert_allclose(swept["wheel_center"][i], one["wheel_center"], rtol=0.0, atol=1e-12)
        assert swept["toe"][i] == pytest.approx(one["toe"], abs=1e-12)
        assert swept["camber"][i] == pytest.approx(one["camber"], abs=1e-12)
        np.testing.assert_allclose(swept["wheel_center"][i][2] - 0.3, h, rtol=0.0, atol=1e-12)
    assert np.all(swept["max_residual"] < 1e-12)


@pytest.mark.parametrize("rack_mm", [-25.0, 0.0, 10.0])
def test_left_right_mirror_symmetry(car: dict[str, Any], rack_mm: float) -> None:
    """Right corner at rack r = mirror image of the left corner at rack -r (rack is along vehicle y)."""
    rack = rack_mm * 1e-3
    left = macpherson.sweep(car, SWEEP_M, rack=-rack, side="left")
    right = macpherson.sweep(car, SWEEP_M, rack=rack, side="right")
    np.testing.assert_allclose(right["wheel_center"], _mirror(left["wheel_center"]), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(right["axle"], _mirror(left["axle"]), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(right["toe"], left["toe"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(right["camber"], left["camber"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(right["steer"], -left["steer"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(right["spring_length"], left["spring_length"], rtol=0.0, atol=1e-12)


def test_bad_input_messages(car: dict[str, Any]) -> None:
    with pytest.raises(ValueError, match="side"):
        macpherson.solve_corner(car, 0.0, side="middle")
    broken = copy.deepcopy(car)
    del broken["front"]["hardpoints"]["strut_top"]
    with pytest.raises(KeyError, match=r"front\.hardpoints\.strut_top"):
        macpherson.solve_corner(broken, 0.0)
    with pytest.raises(RuntimeError, match="no assembly"):
        macpherson.solve_corner(car, 1.5)


# ----------------------------------------------------------------------------------------------
# planar closed form against the 3-D solve
# ----------------------------------------------------------------------------------------------
def test_planar_closed_form_matches_solve_by_travel(flat: dict[str, Any]) -> None:
    swept = macpherson.sweep(flat, SWEEP_M)
    for i, h in enumerate(SWEEP_M):
        assert abs(swept["camber"][i] - planar.planar_camber(flat, float(h))) < 1e-9, h
        np.testing.assert_allclose(
            swept["wheel_center"][i], planar.planar_wheel_center(flat, float(h)), rtol=0.0, atol=1e-12
        )
    np.testing.assert_allclose(swept["toe"], 0.0, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(swept["wheel_center"][:, 0], 0.0, rtol=0.0, atol=1e-12)


def test_planar_closed_form_matches_solve_by_lca_angle(flat: dict[str, Any]) -> None:
    """No travel inversion at all: explicit pose at an LCA angle, then the 3-D solve at its travel."""
    angles = np.linspace(-0.3, 0.3, 25)
    travels = [planar.planar_pose(flat, float(t))["wheel_travel"] for t in angles]
    assert min(travels) < -0.08 and max(travels) > 0.08
    for theta, h in zip(angles, travels, strict=True):
        pose = planar.planar_pose(flat, float(theta))
        sol = macpherson.solve_corner(flat, h)
        assert abs(sol["camber"] - pose["camber"]) < 1e-9
        assert abs(sol["lca_angle"] - theta) < 1e-9
        assert abs(sol["spring_length"] - pose["spring_length"]) < 1e-12
        for name, point in pose["points"].items():
            np.testing.assert_allclose(sol["points"][name], point, rtol=0.0, atol=1e-12, err_msg=name)


def test_planar_right_side_and_validation(flat: dict[str, Any], car: dict[str, Any]) -> None:
    for h in (-0.06, 0.04):
        right = macpherson.solve_corner(flat, h, 0.0, "right")
        assert abs(right["camber"] - planar.planar_camber(flat, h)) < 1e-9
        np.testing.assert_allclose(
            right["wheel_center"], planar.planar_wheel_center(flat, h, "right"), rtol=0.0, atol=1e-12
        )
    with pytest.raises(ValueError, match=r"front\.hardpoints"):
        planar.planar_camber(car, 0.01)


def test_planar_bump_camber_is_negative(flat: dict[str, Any]) -> None:
    """MacPherson with a strut leaning inward: the top of the wheel moves in, in bump (camber drops)."""
    camber = [planar.planar_camber(flat, float(h)) for h in SWEEP_M]
    assert np.all(np.diff(camber) < 0.0)


# ----------------------------------------------------------------------------------------------
# compact_car.json front: bump steer and camber (reported, structural assertions only)
# ----------------------------------------------------------------------------------------------
def _gradient_deg_per_m(travel: np.ndarray, angle_rad: np.ndarray) -> float:
    return float(np.polyfit(travel, angle_rad / DEG, 1)[0])


def test_bump_steer_and_camber_smooth(car: dict[str, Any]) -> None:
    travels = np.linspace(-0.08, 0.08, 161)
    s = macpherson.sweep(car, travels)
    window = np.abs(travels) <= 0.02 + 1e-12
    bump_steer = _gradient_deg_per_m(travels[window], s["toe"][window])
    bump_camber = _gradient_deg_per_m(travels[window], s["camber"][window])
    print(
        f"\ncompact_car front left over +-20 mm: bump steer {bump_steer:.3f} deg/m (toe, + in), "
        f"bump camber {bump_camber:.3f} deg/m; toe range over +-80 mm "
        f"{np.ptp(s['toe']) / DEG:.3f} deg"
    )
    for key in ("toe", "camber"):
        fit = np.polynomial.Polynomial.fit(travels, s[key], 6)
        assert np.max(np.abs(fit(travels) - s[key])) < 1e-4 * DEG, key
    assert np.all(np.diff(s["spring_length"]) < 0.0), "the spring must shorten monotonically in bump"


def test_bump_steer_plausible_size(car: dict[str, Any]) -> None:
    """|toe change| < 2 deg over +-80 mm (a structural plausibility bound, not a computed number)."""
    s = macpherson.sweep(car, SWEEP_M)
    change = np.max(np.abs(s["toe"] - s["toe"][np.argmin(np.abs(SWEEP_M))])) / DEG
    print(f"\ncompact_car front: largest toe change over +-80 mm {change:.3f} deg")
    assert change < 2.0


# ----------------------------------------------------------------------------------------------
# steering
# ----------------------------------------------------------------------------------------------
def test_rack_to_the_right_steers_left(car: dict[str, Any]) -> None:
    """Rear-mounted rack (steering arms behind the axle): rack towards -y steers both wheels left."""
    left0, right0 = macpherson.steer_pair(car, 0.0)
    for rack in (-0.001, -0.01, -0.03):
        left, right = macpherson.steer_pair(car, rack)
        assert left > left0 and right > right0
    left, right = macpherson.steer_pair(car, 0.01)
    assert left < left0 and right < right0
    # symmetry: a rack displacement r steers the left wheel as -r steers the right one, mirrored
    for rack in (0.005, 0.02):
        lp, rp = macpherson.steer_pair(car, rack)
        lm, rm = macpherson.steer_pair(car, -rack)
        assert lp == pytest.approx(-rm, abs=1e-12) and rp == pytest.approx(-lm, abs=1e-12)


def test_ackermann_direction_compact_car(car: dict[str, Any]) -> None:
    """Reports the Ackermann of compact_car.json; asserts the Ackermann direction only if it has it."""
    rack = -0.02
    left0, right0 = macpherson.steer_pair(car, 0.0)
    left, right = macpherson.steer_pair(car, rack)
    ack = macpherson.ackermann_percent(car, rack)
    print(
        f"\ncompact_car rack {rack * 1e3:.0f} mm: left {(left - left0) / DEG:.4f} deg, "
        f"right {(right - right0) / DEG:.4f} deg, Ackermann {ack:.2f} %"
    )
    assert left - left0 > 0.0 and right - right0 > 0.0
    if ack <= 0.0:
        pytest.skip(f"compact_car.json front steering is not Ackermann ({ack:.2f} % at 20 mm rack)")
    assert left - left0 > right - right0


def test_ackermann_grows_with_steering_arms_turned_inward(car: dict[str, Any]) -> None:
    """Moving tierod_outer inboard (arms angled towards the centre line behind the axle) adds Ackermann."""
    values = []
    for dy_mm in (0.0, -15.0, -30.0, -45.0):
        v = copy.deepcopy(car)
        v["front"]["hardpoints"]["tierod_outer"][1] += dy_mm
        values.append(macpherson.ackermann_percent(v, -0.02))
    assert np.all(np.diff(values) > 0.0)
    assert values[-1] > 0.0
    v = copy.deepcopy(car)
    v["front"]["hardpoints"]["tierod_outer"][1] -= 45.0
    left0, right0 = macpherson.steer_pair(v, 0.0)
    left, right = macpherson.steer_pair(v, -0.02)
    assert left - left0 > right - right0 > 0.0
