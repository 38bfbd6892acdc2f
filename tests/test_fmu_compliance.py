"""Compliance of the real FMU: Maxwell-Betti symmetry, compliance steer against an independent
statics + kinematics calculation, and friction hysteresis."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tests.fmu_harness import VEHICLE, FmuRun, corner_names, ideal_front, temp_vehicle
from tests.reference import macpherson

LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
DISPS = ("wc_x", "wc_y", "wc_z", "rot_x", "rot_y", "rot_z")


def _restore(run: FmuRun, state, t: float, n: int) -> None:
    run.fmu.setFMUstate(state)
    run.time, run.step_count = t, n


def compliance_matrix(run: FmuRun, corners=("FL", "FR"), df: float = 50.0, dm: float = 5.0) -> np.ndarray:
    """12 x 12 compliance at the wheel centres of an axle from hub loads, by central differences
    of small load steps from the set-up state (restored for every step)."""
    state, t, n = run.fmu.getFMUstate(), run.time, run.step_count
    names = [f"{c}.{d}" for c in corners for d in DISPS]
    cols = []
    for c in corners:
        for load in LOADS:
            amp = df if load.startswith("F") else dm
            out = []
            for sign in (1.0, -1.0):
                _restore(run, state, t, n)
                run.step(**{f"{c}.hub_{load}": sign * amp})
                out.append(np.array([run.get(k) for k in names]))
            cols.append((out[0] - out[1]) / (2 * amp))
    _restore(run, state, t, n)
    run.fmu.freeFMUstate(state)
    return np.array(cols).T  # C[i, j]: displacement i per load j


@pytest.fixture(scope="module")
def front_compliance() -> np.ndarray:
    # Power assist is an actuator, not an elastic element: off, the vehicle is conservative.
    with FmuRun(parameters={"solver_tolerance": 1e-9}, inputs={"tyre_mode": 1, "power_assist": False}) as run:
        run.setup()
        return compliance_matrix(run)


def test_compliance_matrix_is_symmetric(front_compliance):
    c = front_compliance
    assert np.all(np.isfinite(c)) and np.abs(c).max() > 0
    asym = np.abs(c - c.T).max() / np.abs(c).max()
    assert asym < 1e-6, asym
    # Positive definite: every load does positive work on its own displacement.
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)


def test_compliance_matrix_mirrors_left_to_right(front_compliance):
    """Mirror y -> -y: forces and displacements in y, moments and rotations about x and z flip sign."""
    c = front_compliance
    m = np.diag([1, -1, 1, -1, 1, -1])
    left, right = c[:6, :6], c[6:, 6:]
    np.testing.assert_allclose(right, m @ left @ m, atol=1e-6 * np.abs(c).max())


def _stiff_linkage_vehicle(tie_rod_rate: float):
    """Every front connection ideal except the tie rods; no bar, no tyre moments."""
    mod = ideal_front() | {"front.steering.tie_rod_rate_N_per_mm": tie_rod_rate,
                           "front.steering.column_rate_Nm_per_deg": 0.0,
                           "front.anti_roll_bar.torsional_rate_Nm_per_deg": 0.0, "front.tyre.lean_rate_Nm_per_deg": 0.0,
                           "front.tyre.yaw_rate_Nm_per_deg": 0.0}
    return temp_vehicle(mod)


def test_lateral_force_compliance_steer_of_a_compliant_tie_rod():
    """One compliant element (the tie rod) in an otherwise rigid MacPherson linkage. Independently:
    the pad force's moment about the steering axis (lower ball joint to top mount) is carried by the
    tie rod alone, which stretches by its force over its rate; the reference kinematics turn that
    length change, at the wheel travel the FMU reports, into toe."""
    k_tr_mm = 5000.0
    path = _stiff_linkage_vehicle(k_tr_mm)
    v = json.loads(path.read_text())
    dfy = 300.0
    res = {}
    held = {"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}  # body at design: body frame = rig frame
    with FmuRun(vehicle_file=path, parameters={"solver_tolerance": 1e-9}, inputs={"tyre_mode": 2} | held) as run:
        run.setup()
        state, t, n = run.fmu.getFMUstate(), run.time, run.step_count
        wc_z_setup = run.get("FL.wc_z_setup")
        for sign in (1.0, -1.0):
            _restore(run, state, t, n)
            run.step(**{"FL.pad_Fy": sign * dfy})
            res[sign] = {k: run.get(f"FL.{k}") for k in ("toe", "wc_z", "Fy", "Fz")}
        run.fmu.freeFMUstate(state)
    d_toe_fmu = res[1.0]["toe"] - res[-1.0]["toe"]

    wc0 = v["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    travel0 = wc_z_setup - wc0  # set-up position from design (the table held the body at design)
    sol = macpherson.solve_corner(v, travel0, side="left")
    p = sol["points"]
    lo, st, to, ti = (np.asarray(p[k]) for k in ("lca_outer", "strut_top", "tierod_outer", "tierod_inner"))
    axle, wc = np.asarray(sol["axle"]), np.asarray(sol["wheel_center"])
    radius = v["front"]["tyre"]["unloaded_radius_mm"] * 1e-3
    u = (st - lo) / np.linalg.norm(st - lo)
    n_tr = (to - ti) / np.linalg.norm(to - ti)

    def contact_point(angle: float) -> np.ndarray:
        """Lowest point of the wheel circle after turning the upright by angle about the steering axis."""
        k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        rot = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
        a, c = rot @ axle, lo + rot @ (wc - lo)
        down = np.array([0.0, 0.0, -1.0]) + a[2] * a
        return c + radius * down / np.linalg.norm(down)

    eps = 1e-6
    dcp = (contact_point(eps) - contact_point(-eps)) / (2 * eps)  # contact-point motion per steer angle
    lever = np.dot(np.cross(to - lo, -n_tr), u)  # moment about the axis per unit tie-rod tension
    d_load = np.array([0.0, res[1.0]["Fy"] - res[-1.0]["Fy"], res[1.0]["Fz"] - res[-1.0]["Fz"]]) / 2
    d_tension = -np.dot(d_load, dcp) / lever  # virtual work about the steering axis
    d_len = d_tension / (k_tr_mm * 1e3)

    def toe_at(travel: float, dlen: float) -> float:
        # The reference keeps the design rod length L: |to - (ti + r e_y)| = L, i.e. to first order
        # |to - ti| = L + n_y r. A rod longer by dlen is therefore a rack move r = dlen / n_y.
        return macpherson.solve_corner(v, travel, rack_m=dlen / n_tr[1], side="left")["toe"]

    d_toe_ref = toe_at(res[1.0]["wc_z"] + travel0, d_len) - toe_at(res[-1.0]["wc_z"] + travel0, -d_len)
    assert abs(d_toe_fmu) > 1e-5  # a measurable compliance steer (rad)
    assert d_toe_fmu == pytest.approx(d_toe_ref, rel=0.02), (d_toe_fmu, d_toe_ref)


NO_DAMPING = {f"{b}.damping_time_s": 0.0 for b in ("front.bushings.lca_front", "front.bushings.lca_rear",
                                                     "front.bushings.arb", "rear.bushings.pivot")}


def _bounce_loop(friction_n: float, damping: dict | None = None, n: int = 400,
                 extra: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Two bounce cycles of n steps at 100 Hz; the second cycle's FL pad load against wheel travel."""
    mod = {"front.strut.friction_N": friction_n, "front.strut.friction_rate_N_per_mm": 500.0}
    path = temp_vehicle(mod | (NO_DAMPING if damping is None else damping) | (extra or {}))
    with FmuRun(vehicle_file=path) as run:
        run.setup()
        z = -0.03 * np.sin(2 * math.pi * np.arange(1, 2 * n + 1) / n)  # two cycles, table down = bump
        rec = run.sweep("table_z", z, ["FL.Fz", "FL.wheel_travel"])
    half = slice(n, 2 * n + 1)  # the second cycle, after the first transient
    return rec["FL.wheel_travel"][half], rec["FL.Fz"][half]


def _loop_area(x: np.ndarray, y: np.ndarray) -> float:
    xc, yc = np.append(x, x[0]), np.append(y, y[0])
    return float(np.sum(0.5 * (yc[1:] + yc[:-1]) * np.diff(xc)))


def test_bushing_damping_makes_a_rate_dependent_loop():
    """Kelvin-Voigt damping: the loop's area grows in proportion to the rate (a 4x faster cycle, 4x)."""
    damped = {k: 0.02 for k in NO_DAMPING}
    slow = _loop_area(*_bounce_loop(0.0, damped, n=800))
    fast = _loop_area(*_bounce_loop(0.0, damped, n=200))
    assert slow > 0 and fast > 0
    assert fast / slow == pytest.approx(4.0, rel=0.05)


def test_friction_makes_a_hysteresis_loop():
    x0, f0 = _bounce_loop(0.0)
    x1, f1 = _bounce_loop(150.0)
    scale = np.ptp(f0) * np.ptp(x0)
    area_off, area_on = _loop_area(x0, f0), _loop_area(x1, f1)
    assert abs(area_off) < 1e-6 * scale, area_off
    assert abs(area_on) > 0.01 * scale, (area_on, scale)
    # Friction adds to the wheel load going into bump and takes from it coming out: at the same
    # travel the loading branch carries more (energy is dissipated, not stored).
    i_up = np.argmin(np.abs(x1 - 0.0) + (np.gradient(x1) < 0) * 1e3)
    i_dn = np.argmin(np.abs(x1 - 0.0) + (np.gradient(x1) > 0) * 1e3)
    assert f1[i_up] > f1[i_dn]


def _lca_bushing_friction(level_nm: float) -> dict:
    """Rotational Dahl friction in both lower-arm bushings (their torsion carries the bounce)."""
    return {f"front.bushings.{b}.{k}": v for b in ("lca_front", "lca_rear")
            for k, v in (("rotational_friction_Nm", level_nm), ("rotational_friction_rate_Nm_per_deg", 20.0))}


def test_bushing_friction_makes_a_rate_independent_loop():
    """Dahl friction in the bushings: a loop whose area does not depend on the rate (a 4x faster cycle
    gives the same area, where damping gives 4x), growing with the friction level, loading branch above."""
    slow = _bounce_loop(0.0, n=800, extra=_lca_bushing_friction(5.0))
    fast = _bounce_loop(0.0, n=200, extra=_lca_bushing_friction(5.0))
    double = _bounce_loop(0.0, n=200, extra=_lca_bushing_friction(10.0))
    x0, f0 = _bounce_loop(0.0)
    scale = np.ptp(f0) * np.ptp(x0)
    a_slow, a_fast, a_double = _loop_area(*slow), _loop_area(*fast), _loop_area(*double)
    assert a_slow > 1e-3 * scale, (a_slow, scale)
    assert a_fast == pytest.approx(a_slow, rel=0.02)
    assert 1.5 < a_double / a_fast < 2.5
    x, f = fast
    i_up = np.argmin(np.abs(x) + (np.gradient(x) < 0) * 1e3)
    i_dn = np.argmin(np.abs(x) + (np.gradient(x) > 0) * 1e3)
    assert f[i_up] > f[i_dn]


def test_bushing_friction_needs_its_stick_rate():
    mod = {"front.bushings.lca_rear.friction_N": 50.0}
    log: list[str] = []
    with pytest.raises(FMICallException):
        FmuRun(vehicle_file=temp_vehicle(mod), log=log)
    assert any("key 'front.bushings.lca_rear.friction_rate_N_per_mm': expected a stick rate > 0" in m for m in log), log
    # kcengine.load_vehicle refuses the same file with the same words.
    from kcengine.errors import VehicleFileError
    from kcengine.vehicle import load_vehicle

    with pytest.raises(VehicleFileError, match=r"key 'front.bushings.lca_rear.friction_rate_N_per_mm': expected a "
                                               r"stick rate > 0 with 'front.bushings.lca_rear.friction_N' given"):
        load_vehicle(temp_vehicle(mod))


def test_out_of_range_mode_is_refused_with_its_name():
    log: list[str] = []
    with FmuRun(log=log) as run, pytest.raises(FMICallException):
        run.set("table_z_mode", 7)
    assert any("table_z_mode" in m for m in log), log


def test_loads_still_sum_to_the_weight_in_the_compliant_vehicle():
    with FmuRun() as run:
        fz = sum(run.get(n) for n in corner_names("Fz"))
    mass = json.loads(VEHICLE.read_text())["mass"]["total_kg"]
    assert fz == pytest.approx(mass * 9.80665, rel=1e-6)


def test_bushing_friction_on_an_ideal_joint_is_refused():
    """All rates 0 make a bushing an ideal joint, where friction would silently vanish."""
    mod = {f"front.bushings.lca_rear.{r}": 0.0 for r in ("radial_N_per_mm", "axial_N_per_mm", "torsional_Nm_per_deg",
                                                         "conical_Nm_per_deg")}
    mod |= {"front.bushings.lca_rear.friction_N": 50.0, "front.bushings.lca_rear.friction_rate_N_per_mm": 500.0}
    log: list[str] = []
    with pytest.raises(FMICallException):
        FmuRun(vehicle_file=temp_vehicle(mod), log=log)
    assert any("key 'front.bushings.lca_rear.friction_N': friction needs a compliant bushing" in m for m in log), log
