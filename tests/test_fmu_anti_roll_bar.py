"""The front anti-roll bar of the compliant example car: one elastic piece in its two bushings.

The bar twists between its arms (its rate) and carries the drop links' bending moments from one
bushing to the other, so its roll contribution is that of the bar in series with its bushings. Its
rate at the drop links is computed here by a small linear model of its own (a rigid bar with a twist
coordinate on two 6-axis bushings), independent of the FMU; the drop-link motion ratio comes from the
reference kinematics in tests/reference."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun, temp_vehicle
from tests.reference import macpherson
from tests.test_fmu_statics import _series

DEG = math.pi / 180.0
MIRROR = np.diag([1.0, -1.0, 1.0])
NO_LEAN = {"front.tyre.lean_rate_Nm_per_deg": 0.0}  # no pad Mx: the roll moment is the pads' y * Fz alone


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _bar_link_rate(v: dict) -> float:
    """Anti-phase rate of the bar along the drop links (N/m): the links' force per unit of their ends'
    opposite displacement along the link lines, from a small-displacement model of a bar rigid in bending.

    Coordinates: the bar's translation u and rotation theta (about its centre, where the bar axis meets
    the centre plane) and the twist tau, the left half turning by theta + tau/2 about y and the right by
    theta - tau/2. Each half sits in its bushing at arb_pivot (mirrored on the right): radial rate along x
    and z, axial along y, torsional about y, conical about x and z. Energy: the bushings' plus
    0.5 k_bar tau^2."""
    f = v["front"]
    hp = {k: np.array(p) * 1e-3 for k, p in f["hardpoints"].items()}
    b = f["bushings"]["arb"]
    k_trans = np.diag([b["radial_N_per_mm"], b["axial_N_per_mm"], b["radial_N_per_mm"]]) * 1e3
    k_rot = np.diag([b["conical_Nm_per_deg"], b["torsional_Nm_per_deg"], b["conical_Nm_per_deg"]]) / DEG
    centre = np.array([hp["arb_pivot"][0], 0.0, hp["arb_pivot"][2]])
    link = hp["droplink_upper"] - hp["arb_arm_end"]
    link /= np.linalg.norm(link)
    stiffness = np.zeros((7, 7))
    stiffness[6, 6] = f["anti_roll_bar"]["torsional_rate_Nm_per_deg"] / DEG
    load = {}
    for side in (1, -1):
        mirror = np.eye(3) if side > 0 else MIRROR
        spin = np.zeros((3, 7))  # rotation of this half per coordinate
        spin[:, 3:6] = np.eye(3)
        spin[1, 6] = 0.5 * side

        def moves(x: np.ndarray, spin: np.ndarray = spin) -> np.ndarray:
            a = -_skew(x - centre) @ spin  # omega x (x - centre)
            a[:, 0:3] += np.eye(3)
            return a

        at_bushing = moves(mirror @ hp["arb_pivot"])
        stiffness += at_bushing.T @ k_trans @ at_bushing + spin.T @ k_rot @ spin
        load[side] = moves(mirror @ hp["arb_arm_end"]).T @ (mirror @ link)
    compliance = np.linalg.inv(stiffness)
    # In roll the links move in mirror image with opposite sign: forces F and -F along the mirrored lines.
    return 1.0 / (load[1] @ compliance @ load[1] - load[1] @ compliance @ load[-1])


def _droplink_ratio(v: dict) -> float:
    """Drop-link end motion along the link per wheel travel (-), from the reference kinematics."""
    h = 1e-3
    hp = {k: np.array(p) * 1e-3 for k, p in v["front"]["hardpoints"].items()}
    ends = [macpherson.solve_corner(v, z, side="left")["points"]["droplink_upper"] for z in (-h, h)]
    link = hp["droplink_upper"] - hp["arb_arm_end"]
    return float(np.dot(link / np.linalg.norm(link), (ends[1] - ends[0]) / (2 * h)))


def _front_roll_stiffness(vehicle, inputs: dict | None = None, phi: float = 0.25 * DEG) -> tuple[float, float]:
    """Front roll stiffness of the compliant car (N.m/rad) from the pads' y * Fz by a central difference
    in table roll, and the half track of the contact points."""
    moment, half = {}, 0.0
    for sign in (1, -1):
        with FmuRun(vehicle_file=vehicle, inputs=inputs) as run:
            run.setup()
            for k in range(1, 6):
                run.step(table_roll=sign * phi * k / 5)
            moment[sign] = sum(run.get(f"F{s}.cp_y") * run.get(f"F{s}.Fz") for s in "LR")
            half = 0.5 * (run.get("FL.cp_y") - run.get("FR.cp_y"))
    return -(moment[1] - moment[-1]) / (2 * phi), half


def test_bar_rate_in_its_bushings_closed_form_limits():
    """The independent bar model itself: bushings rigid but for their torsion give the twist path alone,
    (2 k_bar + k_t) / r^2 at the link (both arms turn against the bar, each also against its bushing's
    torsional rate k_t; r = the arm's lever for the link force); their give lowers it."""
    v = json.loads(VEHICLE.read_text())
    rigid = json.loads(VEHICLE.read_text())
    rigid["front"]["bushings"]["arb"].update(radial_N_per_mm=1e9, axial_N_per_mm=1e9, conical_Nm_per_deg=1e9)
    hp = {k: np.array(p) * 1e-3 for k, p in v["front"]["hardpoints"].items()}
    link = hp["droplink_upper"] - hp["arb_arm_end"]
    arm = np.dot(link / np.linalg.norm(link), np.cross([0.0, 1.0, 0.0], hp["arb_arm_end"] - hp["arb_pivot"]))
    k_bar = v["front"]["anti_roll_bar"]["torsional_rate_Nm_per_deg"] / DEG
    k_t = v["front"]["bushings"]["arb"]["torsional_Nm_per_deg"] / DEG
    assert _bar_link_rate(rigid) == pytest.approx((2.0 * k_bar + k_t) / arm**2, rel=1e-6)
    assert 0.95 * _bar_link_rate(rigid) < _bar_link_rate(v) < _bar_link_rate(rigid)  # 2.4 % of give


def test_compliant_car_roll_stiffness_matches_bar_in_bushings_springs_and_tyres():
    """Series/parallel law on the compliant car: per wheel, the suspension without the bar (springs,
    bushings, top mount: backed out of the run with the drop links disconnected, which also carries the
    pads' lever and roll-centre terms common to both runs) in parallel with the bar in its bushings
    (k_link * ratio^2), in series with the tyre; K = 2 h^2 k_wheel. The bar as two halves joined by a
    torsion-only spring gave 729 N.m/deg here against 864 (the drop-link moment passed through each
    bushing's conical rate)."""
    vehicle = temp_vehicle(NO_LEAN)
    v = json.loads(vehicle.read_text())
    k_tyre = v["front"]["tyre"]["vertical_rate_N_per_mm"] * 1e3
    k_off, half = _front_roll_stiffness(vehicle, {"arb_connected_F": False})
    k_on, _ = _front_roll_stiffness(vehicle)
    k_wheel_off = k_off / (2.0 * half**2)
    k_susp = k_wheel_off * k_tyre / (k_tyre - k_wheel_off)
    k_bar = _bar_link_rate(v) * _droplink_ratio(v) ** 2
    expected = 2.0 * half**2 * _series(k_susp + k_bar, k_tyre)
    assert k_on - k_off > 0.5 * k_off  # the bar matters
    assert k_on == pytest.approx(expected, rel=0.015), (k_on * DEG, expected * DEG)


def test_bar_bushing_conical_rate_hardly_matters():
    """A one-piece bar reacts the drop links' bending as a couple of radial bushing forces, so a ten times
    stiffer conical rate changes the roll stiffness only as much as the closed form says (well below 1 %),
    where two halves each tilting in its own bushing made it a main term."""
    soft = temp_vehicle(NO_LEAN)
    stiff = temp_vehicle(NO_LEAN | {"front.bushings.arb.conical_Nm_per_deg": 200.0})
    v_soft, v_stiff = json.loads(soft.read_text()), json.loads(stiff.read_text())
    predicted = _bar_link_rate(v_stiff) / _bar_link_rate(v_soft) - 1.0  # of the bar alone
    assert 0.0 < predicted < 0.005
    k_soft, _ = _front_roll_stiffness(soft)
    k_stiff, _ = _front_roll_stiffness(stiff)
    assert k_stiff / k_soft - 1.0 == pytest.approx(0.0, abs=0.005)
    assert k_stiff >= k_soft
