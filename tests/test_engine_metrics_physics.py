"""Metrics of real FMU runs against values computed independently from the model's own data:
bump steer against the reference kinematics (tests/reference, front) and the closed form of the
twist beam (rear) on the kinematic car, and on the compliant car against a separate experiment
(static hub loads, not the bounce run); wheel rate against the spring's rate along the reference
kinematics, roll stiffness against springs and bar in series with the tyres."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import bounce_metrics, roll_metrics, standard_metrics
from kcengine.plan.standard import bounce_schedule, roll_schedule
from tests.fmu_harness import VEHICLE, temp_vehicle
from tests.reference import macpherson, twistbeam
from tests.test_fmu_statics import _front_rates, _rear_rates, _series, _spring_wheel_rate

V = json.loads(VEHICLE.read_text())


def _value(frame, metric: str, location: str) -> float:
    row = frame[(frame["metric"] == metric) & (frame["location"] == location)]
    return float(row["value"].iloc[0])


@pytest.fixture(scope="module")
def bounce():
    with VirtualKCTestRig(parameters={"kinematic": True, "solver_tolerance": 1e-8}) as rig:
        return rig.run(bounce_schedule(amplitude_m=0.03, period_s=12.0))


def test_wheel_rate_equals_the_spring_rate_along_the_kinematics(bounce):
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    travel0 = bounce.setup_offsets["FL wheel centre z"] * 1e-3 - V["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    h = 1e-3
    lengths = tuple(macpherson.solve_corner(V, travel0 + z, side="left")["spring_length"] for z in (-h, 0.0, h))
    spring = V["front"]["spring"]
    k_front = _spring_wheel_rate(spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3, lengths, h)
    assert _value(metrics, "wheel rate", "FL") == pytest.approx(k_front / 1e3, rel=0.03)
    k_rear, _ = _rear_rates(V, "parallel")
    assert _value(metrics, "wheel rate", "RL") == pytest.approx(k_rear / 1e3, rel=0.03)


def test_roll_stiffness_metric_matches_springs_bar_and_tyres():  # and without the tyres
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
        # Without the tyres: the tyres' roll rate k_t t^2 / 2 in series with it gives the total back.
        k_tyre = V[key]["tyre"]["vertical_rate_N_per_mm"] * 1e3 * 2.0 * half_track**2 * math.pi / 180.0
        k_total, k_susp = _value(metrics, "roll stiffness", axle), _value(metrics, "suspension roll stiffness", axle)
        assert k_susp > k_total
        assert 1.0 / k_total == pytest.approx(1.0 / k_susp + 1.0 / k_tyre, rel=0.02)


# ------------------------------------------------------------------ geometry at set-up from the reference solve
G = 9.80665
HALF = 1e-3  # m, central-difference half step of the reference kinematics


def body_transform(result):
    """Design (body) frame -> rig frame at the set-up sample: the table pitches about the rig centre (midway
    between the axles on the ground) and bounces; roll is zero by symmetry."""
    i = result.metadata["setup_sample"]
    pitch = math.radians(result.get_channel("body pitch")[i])
    lift = result.get_channel("body z")[i] * 1e-3
    centre = np.array([0.5e-3 * (V["front"]["hardpoints"]["wheel_center"][0]
                                 + V["rear"]["hardpoints"]["wheel_center"][0]), 0.0, 0.0])
    c, s = math.cos(pitch), math.sin(pitch)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # Ry(pitch), + nose down
    return (lambda p: rot @ (np.asarray(p) - centre) + centre + np.array([0.0, 0.0, lift])), rot


def setup_travel(result, to_rig) -> float:
    """The reference's wheel travel (body frame) that puts the FL wheel centre at its set-up height."""
    height = result.setup_offsets["FL wheel centre z"] * 1e-3

    def miss(t: float) -> float:
        return to_rig(macpherson.solve_corner(V, t, side="left")["wheel_center"])[2] - height

    t0 = height - V["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    t1 = t0 + 1e-4
    for _ in range(6):  # secant: the wheel-centre height is nearly linear in travel
        f0, f1 = miss(t0), miss(t1)
        if f1 == f0:
            break
        t0, t1 = t1, t1 - f1 * (t1 - t0) / (f1 - f0)
    return t1


def _steering_axis_by_hand(sol, to_rig, rot):
    """Caster, KPI (deg), scrub radius and trail (mm) of the left corner, closed form from the points."""
    ball = to_rig(sol["points"]["lca_outer"])
    axis = to_rig(sol["points"]["strut_top"]) - ball
    axis /= np.linalg.norm(axis)
    caster = math.degrees(math.atan(-axis[0] / axis[2]))
    kpi = math.degrees(math.atan(-axis[1] / axis[2]))  # left: inboard is -y
    ground = ball - ball[2] / axis[2] * axis  # where the axis meets the pads (z = 0)
    axle = rot @ sol["axle"]
    down = np.array([0.0, 0.0, -1.0]) + axle[2] * axle  # lowest point of the wheel circle
    contact = to_rig(sol["wheel_center"]) + V["front"]["tyre"]["unloaded_radius_mm"] * 1e-3 * down / np.linalg.norm(down)
    heading = np.array([axle[1], -axle[0]]) / math.hypot(axle[0], axle[1])
    offset = (ground - contact)[:2]
    trail = float(heading @ offset)
    scrub = -float(np.array([-heading[1], heading[0]]) @ offset)
    return caster, kpi, scrub * 1e3, trail * 1e3


WINDOW_MM = (-2.0, 2.0)  # the bump-steer window of bounce_metrics used here


def fitted_slope(toe_deg_at, travel0: float, window_mm: tuple[float, float] = WINDOW_MM, n: int = 21) -> float:
    """deg/m: the least-squares slope of toe over a travel window (mm) about ``travel0`` (m), on n
    points, as the metric fits its (branch-averaged) samples on a uniform grid."""
    d = np.linspace(window_mm[0], window_mm[1], n) * 1e-3
    return float(np.polyfit(d, [toe_deg_at(travel0 + x) for x in d], 1)[0])


def rig_toe(axle_design_frame, rot, side: str) -> float:
    """Toe (deg) of an axle given in the body's design frame, measured in the rig's (level) vehicle axes."""
    return math.degrees(macpherson.axle_angles(rot @ axle_design_frame, side)[0])


class TwistBeamCorner:
    """Kinematic twist beam in bounce: both arms turn as one about the pivot line (vehicle y through
    the pivots). Closed form of the pose from the vehicle file's rear hardpoints, toe and camber, as a
    function of the wheel travel (body frame, from design); ``travel0`` is the set-up travel, where
    the wheel centre is at its set-up height in the rig."""

    def __init__(self, result, to_rig, side: str) -> None:
        sign = 1.0 if side == "left" else -1.0
        mirror = np.array([1.0, sign, 1.0])
        self.hp = {k: np.array(p) * 1e-3 * mirror for k, p in V["rear"]["hardpoints"].items()}
        toe, camber = (math.radians(V["rear"]["wheel"][k]) for k in ("toe_deg", "camber_deg"))
        self.axle0 = np.array([math.sin(toe) * math.cos(camber), sign * math.cos(toe) * math.cos(camber),
                               -math.sin(camber)])
        self.arm = self.hp["wheel_center"] - self.hp["pivot"]
        height = result.setup_offsets[f"R{side[0].upper()} wheel centre z"] * 1e-3
        theta0 = brentq(lambda th: to_rig(self.hp["pivot"] + self._turn(th) @ self.arm)[2] - height,
                        -0.3, 0.3, xtol=1e-15)
        self.travel0 = self._travel(theta0)

    @staticmethod
    def _turn(theta: float) -> np.ndarray:
        c, s = math.cos(theta), math.sin(theta)
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])

    def _travel(self, theta: float) -> float:
        return float((self._turn(theta) @ self.arm)[2] - self.arm[2])

    def pose(self, travel: float) -> dict:
        """Like macpherson.solve_corner: ``axle``, ``wheel_center`` and ``spring_length`` (design frame)."""
        turn = self._turn(brentq(lambda th: self._travel(th) - travel, -0.3, 0.3, xtol=1e-15))
        lower = self.hp["pivot"] + turn @ (self.hp["spring_lower"] - self.hp["pivot"])
        return {"axle": turn @ self.axle0, "wheel_center": self.hp["pivot"] + turn @ self.arm,
                "spring_length": float(np.linalg.norm(lower - self.hp["spring_upper"]))}


def _twist_beam_bump_steer(result, to_rig, rot, side: str) -> float:
    corner = TwistBeamCorner(result, to_rig, side)
    return fitted_slope(lambda z: rig_toe(corner.pose(z)["axle"], rot, side), corner.travel0)


def closed_form_wheel_rate(pose, travel0: float, key: str, setup_fz: float, to_rig, rot) -> float:
    """N/m: d(pad Fz)/d(wheel travel) at the set-up travel of a kinematic corner, by virtual work with
    the body held: the tyre's vertical force at the contact point (the lowest point of the wheel circle,
    z_cp) balances the spring and the tyre's lean spring (pad roll held), so
    Fz z_cp' = V_spring' + V_lean', and Fz' = (V_spring'' + k_lean camber'^2 - Fz z_cp'') / z_cp'.
    ``pose(travel)`` gives axle, wheel centre and spring length in the design frame."""
    spring, tyre = V[key]["spring"], V[key]["tyre"]
    k, free = spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3
    k_lean = tyre["lean_rate_Nm_per_deg"] * 180.0 / math.pi
    radius = tyre["unloaded_radius_mm"] * 1e-3

    def geometry(z: float) -> np.ndarray:
        sol = pose(z)
        a = rot @ sol["axle"]
        return np.array([sol["spring_length"], -math.asin(a[2]),
                         to_rig(sol["wheel_center"])[2] - radius * math.sqrt(1.0 - a[2] ** 2)])

    lo, mid, hi = (geometry(travel0 + d) for d in (-HALF, 0.0, HALF))
    d1, d2 = (hi - lo) / (2 * HALF), (hi - 2 * mid + lo) / HALF**2
    spring_rate = k * d1[0] ** 2 + k * (mid[0] - free) * d2[0]
    return (spring_rate + k_lean * d1[1] ** 2 - setup_fz * d2[2]) / d1[2]


def test_bump_steer_of_the_kinematic_car_matches_the_reference_kinematics(bounce):
    """Front: the reference MacPherson solve (tests/reference, its own constraint equations and solver)
    at the set-up travel, toe read in the rig's level axes (the settled body pitches 0.17 deg, which
    moves the cambered axle's toe: 2 % of the bump steer, why the body pitch is applied). Rear: the
    closed form of the twist beam. Both corners of each axle (the right one the mirror image)."""
    metrics = bounce_metrics(bounce, window_mm=WINDOW_MM)
    to_rig, rot = body_transform(bounce)
    t0 = setup_travel(bounce, to_rig)
    for corner, side in (("FL", "left"), ("FR", "right")):
        expected = fitted_slope(
            lambda z, side=side: rig_toe(macpherson.solve_corner(V, z, side=side)["axle"], rot, side), t0)
        assert abs(expected) > 1.0  # deg/m: a real bump steer, not a zero matched by a zero
        assert _value(metrics, "bump steer", corner) == pytest.approx(expected, rel=1e-3)
    for corner, side in (("RL", "left"), ("RR", "right")):
        expected = _twist_beam_bump_steer(bounce, to_rig, rot, side)
        assert abs(expected) > 1.0
        assert _value(metrics, "bump steer", corner) == pytest.approx(expected, rel=1e-3)


def _in_phase_hub_fz_steer(rig, axle: str, setup_result) -> dict[str, float]:
    """deg/m per corner: toe per wheel travel under vertical hub loads on both wheels (in phase), from
    the axle's compliance matrix at set-up (kcengine.compliance: static loads held still, a central
    difference; not the bounce run and not the metric's fit). The wheel's rotation-vector response is
    turned into toe with the set-up axle from the set-up toe and camber."""
    cm = compliance_matrix(rig, axle).matrix
    pair = ("FL", "FR") if axle == "F" else ("RL", "RR")
    i0 = setup_result.metadata["setup_sample"]
    out = {}
    for corner in pair:
        def in_phase(response: str, corner: str = corner) -> float:
            return sum(cm.loc[(corner, response), (loaded, "Fz")] for loaded in pair)

        sign = 1.0 if corner.endswith("L") else -1.0
        toe, camber = (math.radians(setup_result.get_channel(f"{corner} {q}")[i0]) for q in ("toe", "camber"))
        axle_dir = np.array([math.sin(toe) * math.cos(camber), sign * math.cos(toe) * math.cos(camber),
                             -math.sin(camber)])
        turned = np.cross(np.radians([in_phase("rx"), in_phase("ry"), in_phase("rz")]), axle_dir)
        # toe + in: left atan2(a_x, a_y), right atan2(a_x, -a_y); differentiated along the turn
        d_toe = (sign * axle_dir[1] * turned[0] - axle_dir[0] * sign * turned[1]) / (axle_dir[0] ** 2 + axle_dir[1] ** 2)
        out[corner] = math.degrees(d_toe) / in_phase("z") * 1e3  # deg per mm of travel -> deg/m
    return out


def test_bump_steer_of_the_compliant_car_matches_its_static_hub_load_steer():
    """With the pads free in x, y and yaw, a bounce moves each wheel as a vertical load does: the
    bushings carry what the spring carries. So the bounce run's bump steer (dynamic, both branches
    averaged) equals toe over travel under static in-phase hub Fz from the compliance matrix. On the
    compliant car the bushings add over a tenth to the front's kinematic bump steer, so this is the
    compliance being checked, not the kinematics again; the method itself is checked on the
    kinematic car (to 5e-4) against the metric there, which the previous test checks against the
    reference."""
    for kinematic, rel in ((False, 2e-3), (True, 5e-4)):
        with VirtualKCTestRig(parameters={"kinematic": kinematic, "solver_tolerance": 1e-8}) as rig:
            result = rig.run(bounce_schedule(amplitude_m=0.03, period_s=12.0))
            metrics = bounce_metrics(result, window_mm=WINDOW_MM)
            for axle in ("F", "R"):
                for corner, expected in _in_phase_hub_fz_steer(rig, axle, result).items():
                    assert _value(metrics, "bump steer", corner) == pytest.approx(expected, rel=rel), corner
        if not kinematic:
            compliant_front = _value(metrics, "bump steer", "FL")
    to_rig, rot = body_transform(result)  # the kinematic car's last run
    kinematic_front = fitted_slope(
        lambda z: rig_toe(macpherson.solve_corner(V, z, side="left")["axle"], rot, "left"),
        setup_travel(result, to_rig))
    assert abs(compliant_front / kinematic_front - 1.0) > 0.05  # the bushings' share is what was checked


def test_steering_axis_at_set_up_matches_the_hardpoints_by_hand(bounce):
    """Closed form from the reference points at the set-up travel, placed where the FMU's body settled."""
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    to_rig, rot = body_transform(bounce)
    sol = macpherson.solve_corner(V, setup_travel(bounce, to_rig), side="left")
    caster, kpi, scrub, trail = _steering_axis_by_hand(sol, to_rig, rot)
    for corner in ("FL", "FR"):  # the right corner is the mirror image
        assert _value(metrics, "caster", corner) == pytest.approx(caster, abs=2e-3)
        assert _value(metrics, "KPI", corner) == pytest.approx(kpi, abs=2e-3)
        assert _value(metrics, "scrub radius", corner) == pytest.approx(scrub, abs=0.02)
        assert _value(metrics, "trail", corner) == pytest.approx(trail, abs=0.02)
    # At design (no settling) the same closed form on the raw hardpoints: the set-up differs by the
    # settled pitch and travel only, so caster stays within the pitch (0.2 deg) of it.
    hp = {k: np.array(p) for k, p in V["front"]["hardpoints"].items()}
    axis = hp["strut_top"] - hp["lca_outer"]
    assert _value(metrics, "caster", "FL") == pytest.approx(math.degrees(math.atan(-axis[0] / axis[2])), abs=0.2)


def test_bump_caster_and_motion_ratios_match_the_reference_kinematics(bounce):
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    to_rig, rot = body_transform(bounce)
    t0 = setup_travel(bounce, to_rig)
    lo, hi = (macpherson.solve_corner(V, t0 + d, side="left") for d in (-HALF, HALF))
    spring = -(hi["spring_length"] - lo["spring_length"]) / (2 * HALF)

    def damper(sol):
        return np.linalg.norm(sol["points"]["strut_top"] - sol["points"]["strut_lower"])

    caster = (_steering_axis_by_hand(hi, to_rig, rot)[0] - _steering_axis_by_hand(lo, to_rig, rot)[0]) / (2 * HALF)
    assert _value(metrics, "spring motion ratio", "FL") == pytest.approx(spring, rel=0.005)
    assert _value(metrics, "damper motion ratio", "FL") == pytest.approx(-(damper(hi) - damper(lo)) / (2 * HALF),
                                                                          rel=0.005)
    assert _value(metrics, "bump caster", "FL") == pytest.approx(caster, rel=0.02)
    # Twist beam: the arm turns about the pivot axis (y); the spring runs from the body to the arm.
    hp = {k: np.array(p) * 1e-3 for k, p in V["rear"]["hardpoints"].items()}
    r_wheel, r_seat = hp["wheel_center"] - hp["pivot"], hp["spring_lower"] - hp["pivot"]
    unit = (hp["spring_lower"] - hp["spring_upper"]) / np.linalg.norm(hp["spring_lower"] - hp["spring_upper"])
    per_angle = np.cross([0.0, 1.0, 0.0], r_seat) @ unit  # spring length per arm angle
    wheel_per_angle = np.cross([0.0, 1.0, 0.0], r_wheel)[2]
    assert _value(metrics, "spring motion ratio", "RL") == pytest.approx(-per_angle / wheel_per_angle, rel=0.02)


def test_ride_frequency_is_sqrt_k_over_m(bounce):
    """k: the spring's rate along the reference kinematics in series with the tyre; m: the set-up pad
    load over g less the unsprung mass of the vehicle file (half the LCA counts as unsprung)."""
    metrics = bounce_metrics(bounce)
    travel0 = bounce.setup_offsets["FL wheel centre z"] * 1e-3 - V["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    lengths = tuple(macpherson.solve_corner(V, travel0 + z, side="left")["spring_length"] for z in (-HALF, 0.0, HALF))
    spring = V["front"]["spring"]
    k_front = _spring_wheel_rate(spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3, lengths, HALF)
    k_rear, _ = _rear_rates(V, "parallel")
    for corner, k, key, unsprung in (
        ("FL", k_front, "front", V["front"]["unsprung_mass_kg"] + 0.5 * V["front"]["lca_mass_kg"]),
        ("RL", k_rear, "rear", V["rear"]["unsprung_mass_kg"]),
    ):
        ride = _series(k, V[key]["tyre"]["vertical_rate_N_per_mm"] * 1e3)
        mass = bounce.setup_offsets[f"{corner} Fz"] / G - unsprung
        assert _value(metrics, "ride frequency", corner) == pytest.approx(
            math.sqrt(ride / mass) / (2 * math.pi), rel=0.02)


def test_anti_dive_and_anti_lift_match_the_side_view_swing_arm(bounce):
    """tan(theta): the forward motion per wheel travel of the upright's material point at the contact
    patch (on the pads, below the wheel centre) from the reference kinematics; front share 0.7 of the
    braking, L and h from the vehicle file. Rear: the trailing arm turns about its pivot, so
    tan(theta) = -(pivot height above the contact point) / (pivot ahead of it), closed form."""
    metrics = bounce_metrics(bounce, window_mm=(-2.0, 2.0))
    to_rig, rot = body_transform(bounce)
    t0 = setup_travel(bounce, to_rig)
    sols = {d: macpherson.solve_corner(V, t0 + d, side="left") for d in (-HALF, 0.0, HALF)}
    from scipy.spatial.transform import Rotation

    def upright(sol):
        return Rotation.from_rotvec(sol["upright_rotvec"]).as_matrix()

    wc0 = to_rig(sols[0.0]["wheel_center"])
    patch = rot.T @ (np.array([wc0[0], wc0[1], 0.0]) - wc0) + sols[0.0]["wheel_center"]  # body frame
    local = upright(sols[0.0]).T @ (patch - sols[0.0]["points"]["lca_outer"])
    # In the rig frame: the vehicle axes are level at set-up, the settled body (design frame) is not.
    x = {d: to_rig(sol["points"]["lca_outer"] + upright(sol) @ local)[0] for d, sol in sols.items()}
    z = {d: to_rig(sol["wheel_center"])[2] for d, sol in sols.items()}
    tan_front = (x[HALF] - x[-HALF]) / (z[HALF] - z[-HALF])
    wheelbase = (V["front"]["hardpoints"]["wheel_center"][0] - V["rear"]["hardpoints"]["wheel_center"][0]) * 1e-3
    lever = wheelbase / (V["mass"]["cog_z_mm"] * 1e-3)
    assert _value(metrics, "anti-dive", "F") == pytest.approx(100 * 0.7 * tan_front * lever, rel=0.02)
    hp = {k: np.array(p) * 1e-3 for k, p in V["rear"]["hardpoints"].items()}
    tan_rear = -hp["pivot"][2] / (hp["pivot"][0] - hp["wheel_center"][0])
    assert _value(metrics, "side-view angle, braking", "RL") == pytest.approx(math.degrees(math.atan(tan_rear)),
                                                                               abs=0.5)
    assert _value(metrics, "anti-lift", "R") == pytest.approx(-100 * 0.3 * tan_rear * lever, rel=0.02)


# ------------------------------------------------------------------ roll centre: kinematic against force-based
def _kinematic_runs(vehicle=None):
    with VirtualKCTestRig(vehicle=vehicle, parameters={"kinematic": True}) as rig:
        return rig.run(bounce_schedule(amplitude_m=0.03, period_s=12.0)), rig.run(CreateKCTest("1.1"))


def test_force_roll_centre_equals_the_kinematic_one_with_rigid_tyres():
    """A lateral force at the contact patch does work Fy dy on the wheel's travel, so with the wheels held
    (rigid tyres, kinematic suspension) the pads take the jacking force dFz = -Fy dy/dz on each wheel:
    exactly the swing-arm roll centre. (With real tyres see the next test.)"""
    stiff = temp_vehicle({"front.tyre.vertical_rate_N_per_mm": 5000.0, "rear.tyre.vertical_rate_N_per_mm": 5000.0})
    bounce, lateral = _kinematic_runs(stiff)
    kinematic, force = bounce_metrics(bounce), standard_metrics(lateral)
    front = _value(kinematic, "kinematic roll centre height", "F")
    assert front > 100.0  # the example's MacPherson front: a high roll centre (long front-view swing arm)
    assert _value(force, "force roll centre height", "F") == pytest.approx(front, rel=0.02)
    # Twist beam: the roll moves the contact points on another path than bounce (each arm turns about the
    # line through its pivot and the beam's shear centre), so the swing-arm construction goes on that path
    # (tests/reference/twistbeam.py), not on the bounce metric's (about the ground: the pivot axis).
    assert _value(force, "force roll centre height", "R") == pytest.approx(
        1e3 * twistbeam.roll_centre_height(V), rel=0.02)


def test_force_roll_centre_with_compliant_tyres_is_lowered_by_the_tyre_share():
    """With compliant tyres the jacking force also moves the wheels (opposite on the two sides, a roll
    mode), so springs and bar take part: dFz = -Fy q k_t / (k_t + k_roll), k_roll = spring plus bar rate
    per wheel from the reference kinematics (test_fmu_statics)."""
    bounce, lateral = _kinematic_runs()
    k_spring, k_bar = _front_rates(V)
    k_tyre = V["front"]["tyre"]["vertical_rate_N_per_mm"] * 1e3
    expected = _value(bounce_metrics(bounce), "kinematic roll centre height", "F") * k_tyre / (k_tyre + k_spring + k_bar)
    assert _value(standard_metrics(lateral), "force roll centre height", "F") == pytest.approx(expected, rel=0.04)


def test_contact_patch_lateral_compliance_adds_the_camber_lever():
    """The contact point is the lowest point of the wheel circle (unloaded radius R): for the left wheel
    y_cp = y_wc - R sin(camber), so d(y_cp) = d(y_wc) - R cos(camber) d(camber), fitted here on the raw
    channels of the in-phase lateral test."""
    _, lateral = _kinematic_runs()
    mask = lateral.phase_mask("lateral")
    fy = lateral.get_channel("FL Fy")[mask] / 1000.0
    near = np.abs(fy) <= 0.5 * np.max(np.abs(fy))

    def slope(channel):
        return np.polyfit(fy[near], lateral.get_channel(channel)[mask][near], 1)[0]

    camber = lateral.get_channel("FL camber")[mask][near].mean()
    radius = V["front"]["tyre"]["unloaded_radius_mm"]
    expected = slope("FL wheel centre y") - radius * math.cos(math.radians(camber)) * math.radians(slope("FL camber"))
    metrics = standard_metrics(lateral)
    assert abs(expected) > 0.1  # mm/kN: the camber lever is not negligible here
    assert _value(metrics, "lateral compliance at contact patch (in phase)", "FL") == pytest.approx(expected, rel=0.02)
    assert _value(metrics, "lateral stiffness at contact patch (in phase)", "FL") == pytest.approx(1000 / expected,
                                                                                                   rel=0.02)


def test_rack_travel_per_turn_and_instantaneous_ratio_match_the_geometry():
    """Rigid column: the rack moves the vehicle file's c-factor per handwheel turn, to the right for a
    left turn when the steering arms sit behind the wheel centres. The instantaneous ratio at 60 deg of
    handwheel from the reference kinematics: d(mean road-wheel steer)/d(rack) times the c-factor."""
    with VirtualKCTestRig(parameters={"kinematic": True}) as rig:
        steering = rig.run(CreateKCTest("7.1"))
    metrics = standard_metrics(steering)
    hp = V["front"]["hardpoints"]
    c_factor = V["front"]["steering"]["rack_travel_per_rev_mm"]
    direction = -1.0 if hp["tierod_outer"][0] < hp["wheel_center"][0] else 1.0
    assert _value(metrics, "rack travel per handwheel turn", "F") == pytest.approx(direction * c_factor, rel=1e-6)
    to_rig, _ = body_transform(steering)
    t0 = setup_travel(steering, to_rig)

    def mean_steer(rack_m: float) -> float:
        return 0.5 * math.degrees(macpherson.solve_corner(V, t0, rack_m, "left")["steer"]
                                  + macpherson.solve_corner(V, t0, rack_m, "right")["steer"])

    ratios = []
    for hw in (60.0, -60.0):
        rack = direction * c_factor * hw / 360.0 * 1e-3  # m
        step = 0.5e-3
        per_rack = (mean_steer(rack + step) - mean_steer(rack - step)) / (2 * step)  # deg/m
        ratios.append(1.0 / (per_rack * direction * c_factor * 1e-3 / 360.0))
    assert _value(metrics, "instantaneous steering ratio", "F") == pytest.approx(float(np.mean(ratios)), rel=0.002)


# ------------------------------------------------------------------ single and opposite wheel travel (8.1, 8.3)
def test_opposite_wheel_rate_adds_the_bar_twice_what_single_wheel_travel_does():
    """Front axle: in single wheel travel (8.1, the other wheel held) the bar twists with one wheel's
    travel, in opposite wheel travel (8.3) with both, so by superposition
    opposite - single (bar on) = single (bar on) - single (bar off), and without the bar both tests give
    the same rate (nothing else couples the front wheels)."""
    from kcengine.analysis.metrics import single_wheel_metrics
    from kcengine.run import run_test

    rates = {}
    with VirtualKCTestRig(parameters={"kinematic": True}) as rig:
        for test_no in ("8.1", "8.3"):
            for bar in (True, False):
                test = CreateKCTest(test_no)
                test = test.replace(cycle_time=8.0, arb_connected_F=bar)
                frame = single_wheel_metrics(run_test(rig, test))
                name = "single wheel rate" if test_no == "8.1" else "opposite wheel rate"
                rates[test_no, bar] = _value(frame, name, "FL")
    single_on, single_off = rates["8.1", True], rates["8.1", False]
    opposite_on, opposite_off = rates["8.3", True], rates["8.3", False]
    assert single_on > single_off > 0
    assert opposite_off == pytest.approx(single_off, rel=0.01)
    assert opposite_on - single_on == pytest.approx(single_on - single_off, rel=0.05)
