"""Set-up and roll statics of the real FMU, checked by conservation laws and closed forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun, corner_names, temp_vehicle
from tests.reference import macpherson, twistbeam

G = 9.80665
DEG = math.pi / 180.0


def _vehicle() -> dict:
    return json.loads(VEHICLE.read_text())


def test_settle_loads_sum_to_weight():
    with FmuRun() as run:
        fz = np.array([run.get(n) for n in corner_names("Fz")])
        assert fz.sum() == pytest.approx(_vehicle()["mass"]["total_kg"] * G, rel=1e-4)
        # The released table carries nothing, so the same holds after the set-up lock.
        run.setup()
        fz_setup = np.array([run.get(n) for n in corner_names("Fz_setup")])
        assert fz_setup.sum() == pytest.approx(_vehicle()["mass"]["total_kg"] * G, rel=1e-4)


def _rigid_cog_ground(run: FmuRun, v: dict) -> np.ndarray:
    """Whole-vehicle CoG in ground axes for a vehicle whose mass is all in the body, moved with the table."""
    hp_f = v["front"]["hardpoints"]["wheel_center"][0] * 1e-3
    hp_r = v["rear"]["hardpoints"]["wheel_center"][0] * 1e-3
    centre = np.array([0.5 * (hp_f + hp_r), 0.0, 0.0])
    z, roll, pitch = run.get("body.z"), run.get("body.roll"), run.get("body.pitch")
    rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    cog = np.array([v["mass"][k] * 1e-3 for k in ("cog_x_mm", "cog_y_mm", "cog_z_mm")])
    world = ry @ rx @ (cog - centre) + centre + np.array([0.0, 0.0, z])
    return world - np.array([run.get("setup.origin_x"), run.get("setup.origin_y"), 0.0])


@pytest.mark.parametrize("cog_x_mm,cog_y_mm", [(-995.0, 0.0), (-1300.0, 25.0)])
def test_settle_split_matches_cog_by_moment_balance(cog_x_mm, cog_y_mm):
    path = temp_vehicle({"front.unsprung_mass_kg": 0.0, "front.lca_mass_kg": 0.0, "rear.unsprung_mass_kg": 0.0,
                         "mass.cog_x_mm": cog_x_mm, "mass.cog_y_mm": cog_y_mm})
    v = json.loads(path.read_text())
    with FmuRun(vehicle_file=path) as run:
        fz = np.array([run.get(n) for n in corner_names("Fz")])
        cx = np.array([run.get(n) for n in corner_names("cp_x")])
        cy = np.array([run.get(n) for n in corner_names("cp_y")])
        mx = np.array([run.get(n) for n in corner_names("Mx")])
        my = np.array([run.get(n) for n in corner_names("My")])
        cog = _rigid_cog_ground(run, v)
    weight = v["mass"]["total_kg"] * G
    # Moment balance about the ground-axes origin (the pads float: no horizontal loads; the table is
    # released in bounce, roll and pitch): sum Fz_i x_i - My_i = W x_cg and sum Fz_i y_i + Mx_i = W y_cg,
    # the pad moments being the stand-still tyres' lean stiffness.
    assert np.dot(fz, cx) - my.sum() == pytest.approx(weight * cog[0], abs=1e-4 * weight)
    assert np.dot(fz, cy) + mx.sum() == pytest.approx(weight * cog[1], abs=1e-4 * weight)
    # Front/rear split from the lever rule on the axle contact positions.
    xf, xr = cx[:2].mean(), cx[2:].mean()
    front_share = (cog[0] - xr) / (xf - xr)
    assert fz[:2].sum() / weight == pytest.approx(front_share, abs=1e-4)


def _roll_run(vehicle_path, roll: float) -> dict[str, float]:
    """Prescribed roll of the kinematic vehicle (the independent rates assume ideal joints)."""
    with FmuRun(vehicle_file=vehicle_path, parameters={"kinematic": True}) as run:
        run.setup()
        names = corner_names("Fz") + corner_names("wc_z") + corner_names("cp_y") + corner_names("wheel_travel")
        for k in range(1, 11):
            run.step(table_roll=roll * k / 10)
        return run.get_many(names)


def test_prescribed_roll_gives_mirrored_travel():
    plus, minus = _roll_run(None, 3 * DEG), _roll_run(None, -3 * DEG)
    # Mirror symmetry: left at +phi equals right at -phi, exactly.
    for ax in ("F", "R"):
        left, right = f"{ax}L", f"{ax}R"
        assert plus[f"{left}.wc_z"] == pytest.approx(minus[f"{right}.wc_z"], abs=1e-9)
        assert plus[f"{left}.Fz"] == pytest.approx(minus[f"{right}.Fz"], abs=1e-5)
        # Equal and opposite travel to first order: the even part is small against the odd part.
        odd = 0.5 * (plus[f"{left}.wc_z"] - plus[f"{right}.wc_z"])
        even = 0.5 * (plus[f"{left}.wc_z"] + plus[f"{right}.wc_z"])
        assert plus[f"{left}.wc_z"] < 0 < plus[f"{right}.wc_z"]  # + roll = left side up: left wheel in rebound
        assert abs(even) < 0.03 * abs(odd)


def _spring_wheel_rate(k: float, free_length: float, lengths: tuple[float, float, float], h: float) -> float:
    """d2V/dz2 of a coil spring whose length L(z) is sampled at z = -h, 0, +h: k L'^2 + k (L - L0) L''."""
    lm, l0, lp = lengths
    d1 = (lp - lm) / (2 * h)
    d2 = (lp - 2 * l0 + lm) / h**2
    return k * d1**2 + k * (l0 - free_length) * d2


def _front_rates(v: dict) -> tuple[float, float]:
    """Per-wheel anti-phase rates of the front axle at the wheel (spring, bar), from the reference kinematics."""
    h = 1e-3
    sol = {z: macpherson.solve_corner(v, z, side="left") for z in (-h, 0.0, h)}
    spring = v["front"]["spring"]
    k_spring = _spring_wheel_rate(spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3,
                                  tuple(sol[z]["spring_length"] for z in (-h, 0.0, h)), h)
    # Anti-roll bar: the drop link (constant length) turns the bar arm about the bar axis (y).
    hp = {k: np.array(p) * 1e-3 for k, p in v["front"]["hardpoints"].items()}
    vel = (sol[h]["points"]["droplink_upper"] - sol[-h]["points"]["droplink_upper"]) / (2 * h)
    n = hp["droplink_upper"] - hp["arb_arm_end"]
    n /= np.linalg.norm(n)
    r = hp["arb_arm_end"] - hp["arb_pivot"]
    g = np.dot(n, vel) / np.dot(n, np.cross([0.0, 1.0, 0.0], r))  # bar arm angle per wheel travel
    k_bar = v["front"]["anti_roll_bar"]["torsional_rate_Nm_per_deg"] / DEG
    return k_spring, 2.0 * k_bar * g**2


def _rear_rates(v: dict, mode: str = "opposite") -> tuple[float, float]:
    """The same for the twist beam (tests/reference/twistbeam.py): in opposite travel (roll) each arm turns
    about the line through its pivot and the beam's shear centre and the beam twists by g per wheel travel
    (its energy k (g z)^2 / 2 shared by the two wheels); in parallel travel (bounce) both arms turn about
    the pivot axis and the beam does not twist."""
    h = 1e-3
    upper = twistbeam.hardpoints(v)["spring_upper"]
    lengths = tuple(float(np.linalg.norm(twistbeam.pose(v, z, mode)["spring_lower"] - upper)) for z in (-h, 0.0, h))
    spring = v["rear"]["spring"]
    k_spring = _spring_wheel_rate(spring["rate_N_per_mm"] * 1e3, spring["free_length_mm"] * 1e-3, lengths, h)
    if mode == "parallel":
        return k_spring, 0.0
    k_beam = v["rear"]["twist_beam"]["torsional_rate_Nm_per_deg"] / DEG
    return k_spring, 0.5 * k_beam * twistbeam.gradients(v, "opposite")["twist"] ** 2


def _roll_stiffness(vehicle_path, ax: str, phi: float = 0.25 * DEG) -> tuple[float, float]:
    """Axle roll stiffness from the pad loads (N.m/rad) by a central difference in roll, and the half track."""
    plus, minus = _roll_run(vehicle_path, phi), _roll_run(vehicle_path, -phi)
    half_track = 0.5 * (plus[f"{ax}L.cp_y"] - plus[f"{ax}R.cp_y"])
    diff_plus = plus[f"{ax}L.Fz"] - plus[f"{ax}R.Fz"]
    diff_minus = minus[f"{ax}L.Fz"] - minus[f"{ax}R.Fz"]
    return abs(half_track * (diff_plus - diff_minus) / (2 * phi)), half_track


def _series(a: float, b: float) -> float:
    return a * b / (a + b)


def test_roll_stiffness_of_springs_matches_their_wheel_rate():
    """Bars off: the roll stiffness is that of the spring wheel rates in series with the tyres.

    The independent rate is d2V/dz2 of each spring along the reference kinematics (motion ratio
    squared plus the preload times the change of motion ratio). It leaves out one first-order
    effect that the FMU has: the pad load stays vertical while the linkage rolls with the body, so
    in body axes it leans by the roll angle and the linkage turns that lean into vertical force
    (the roll-centre effect). Hence the wider tolerance here than in the bar test below."""
    path = temp_vehicle({"front.anti_roll_bar.torsional_rate_Nm_per_deg": 0.0,
                         "rear.twist_beam.torsional_rate_Nm_per_deg": 0.0})
    v = json.loads(path.read_text())
    for ax, (k_spring, _), key in (("F", _front_rates(v), "front"), ("R", _rear_rates(v), "rear")):
        measured, half_track = _roll_stiffness(path, ax)
        expected = 2.0 * half_track**2 * _series(k_spring, v[key]["tyre"]["vertical_rate_N_per_mm"] * 1e3)
        assert measured == pytest.approx(expected, rel=0.06), (ax, measured, expected)


def test_roll_stiffness_added_by_bar_and_beam_matches_their_rates():
    """The anti-roll bar and twist beam add their rate (2 k g^2 per wheel, g = bar twist per wheel
    travel) in parallel with the springs and in series with the tyres: from the bars-off run the
    effective spring rate is backed out, then the bars-on stiffness is predicted."""
    off = temp_vehicle({"front.anti_roll_bar.torsional_rate_Nm_per_deg": 0.0,
                        "rear.twist_beam.torsional_rate_Nm_per_deg": 0.0})
    v = _vehicle()
    for ax, (_, k_bar), key in (("F", _front_rates(v), "front"), ("R", _rear_rates(v), "rear")):
        k_tyre = v[key]["tyre"]["vertical_rate_N_per_mm"] * 1e3
        k_off, half_track = _roll_stiffness(off, ax)
        k_wheel_off = k_off / (2.0 * half_track**2)
        k_susp = k_wheel_off * k_tyre / (k_tyre - k_wheel_off)
        expected = 2.0 * half_track**2 * _series(k_susp + k_bar, k_tyre)
        measured, _ = _roll_stiffness(None, ax)
        assert measured - k_off > 0.2 * k_off  # the bar matters
        assert measured == pytest.approx(expected, rel=0.01), (ax, measured, expected)
