"""The MacPherson front's two-link lower arm (``front.lower_arm`` = ``two_link``) in the real FMU.

Against what does not use the FMU's two-link code: the A-arm car (a two-link arm whose outer joints
coincide at the A-arm's ball joint, on the A-arm's pivots, is the A-arm), the separately coded rigid
constraint solve of tests/reference/macpherson.py (the upright alone, its six coordinates held by the two
link lengths, the strut line and the tie rod) for bump steer, camber gain and the virtual steering axis,
and Maxwell-Betti for the compliant car's compliance matrix.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tests.fmu_harness import ROOT, VEHICLE, FmuRun, temp_vehicle
from tests.reference import macpherson
from tests.test_fmu_compliance import NO_DAMPING, _loop_area, compliance_matrix

DEG = math.pi / 180.0
TWO_LINK = ROOT / "vehicles" / "compact_car_two_link.json"
OUTS = ("wc_x", "wc_y", "wc_z", "toe", "camber", "caster", "kpi")
# Table travel moving the front wheels about +-80 mm relative to the body (as test_fmu_kinematics).
TABLE = np.concatenate([np.linspace(0.0, -0.105, 22), np.linspace(-0.105, 0.1, 42)])
HANDWHEEL = np.concatenate([np.linspace(0.0, 2.0 * math.pi, 16), np.linspace(2.0 * math.pi, -2.0 * math.pi, 32)])


def _a_arm_as_two_links(mass_kg: float = 0.0) -> tuple[Path, Path]:
    """The example car (A-arm) and the same car with a two-link arm whose two outer joints are its ball
    joint: the same pivots, bushings and everything else. The arm is massless in both (its weight sits
    at the A-arm's centroid, the links' at their middles or ends: different loads on the same linkage)."""
    data = json.loads(VEHICLE.read_text())
    outer = data["front"]["hardpoints"]["lca_outer"]
    a_arm = temp_vehicle({"front.lca_mass_kg": mass_kg})
    two = temp_vehicle({"front.lca_mass_kg": mass_kg, "front.lower_arm": "two_link",
                        "front.hardpoints.front_link_outer": outer, "front.hardpoints.rear_link_outer": outer},
                       drop=["front.hardpoints.lca_outer"])
    return a_arm, two


def _held_at_design(path: Path, kinematic: bool, **parameters: float) -> FmuRun:
    run = FmuRun(vehicle_file=path, parameters={"kinematic": kinematic, **parameters},
                 inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1})
    run.setup()
    return run


def _sweeps(path: Path, kinematic: bool, **parameters: float) -> dict[str, np.ndarray]:
    """Bounce (table z) and steering (handwheel) sweeps of a car held at design: both front corners."""
    names = [f"{c}.{q}" for c in ("FL", "FR") for q in OUTS] + ["steering.rack_travel"]
    out: dict[str, np.ndarray] = {}
    with _held_at_design(path, kinematic, **parameters) as run:
        base = {f"{c}.{q}": run.get(f"{c}.{q}_setup") for c in ("FL", "FR") for q in ("wc_x", "wc_y", "wc_z")}
        origin = {"wc_x": run.get("setup.origin_x"), "wc_y": run.get("setup.origin_y"), "wc_z": 0.0}
        bounce = run.sweep("table_z", TABLE, names)
    with _held_at_design(path, kinematic, **parameters) as run:
        steer = run.sweep("handwheel_angle", HANDWHEEL, names)
    for key in names:
        out[f"bounce.{key}"] = bounce[key]
        out[f"steer.{key}"] = steer[key]
    for c in ("FL", "FR"):  # wheel centres in the design frame (the vehicle axes at design)
        for q in ("wc_x", "wc_y", "wc_z"):
            for sweep in ("bounce", "steer"):
                out[f"{sweep}.{c}.design_{q}"] = out[f"{sweep}.{c}.{q}"] + base[f"{c}.{q}"] + origin[q]
    return out


@pytest.fixture(scope="module")
def equivalent_kinematic() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    a_arm, two = _a_arm_as_two_links()
    return _sweeps(a_arm, True, solver_tolerance=1e-10), _sweeps(two, True, solver_tolerance=1e-10)


@pytest.mark.parametrize("sweep", ["bounce", "steer"])
def test_coincident_links_on_the_pivots_are_the_a_arm_kinematic(equivalent_kinematic, sweep):
    a_arm, two = equivalent_kinematic
    travel = a_arm[f"{sweep}.FL.wc_z"]
    if sweep == "bounce":
        assert travel.max() > 0.075 and travel.min() < -0.075
    else:
        assert np.abs(a_arm["steer.steering.rack_travel"]).max() > 0.045
    for c in ("FL", "FR"):
        for q in ("toe", "camber", "caster", "kpi"):
            np.testing.assert_allclose(two[f"{sweep}.{c}.{q}"], a_arm[f"{sweep}.{c}.{q}"], rtol=0, atol=1e-9 * DEG,
                                       err_msg=f"{sweep} {c}.{q}")
        for q in ("wc_x", "wc_y", "wc_z"):
            np.testing.assert_allclose(two[f"{sweep}.{c}.{q}"], a_arm[f"{sweep}.{c}.{q}"], rtol=0, atol=1e-12,
                                       err_msg=f"{sweep} {c}.{q}")


def test_coincident_links_on_the_pivots_are_close_to_the_a_arm_compliant():
    """The compliant cars differ in how the bushings share the load: the A-arm is one rigid body on both
    bushings (statically indeterminate: the ball joint's load splits by their stiffness), each link
    carries its share along its own line (with only its own bushing's small moments across it). Measured:
    toe 0.025 deg, camber 0.013 deg, wheel centre 0.17 mm apart at most over +-80 mm of travel and a turn
    of the handwheel either way (the compliance itself moves toe by tenths of a degree); the bar is
    twice that: 0.05 deg and 0.35 mm."""
    a_arm_path, two_path = _a_arm_as_two_links()
    a_arm, two = _sweeps(a_arm_path, False), _sweeps(two_path, False)
    for sweep in ("bounce", "steer"):
        for c in ("FL", "FR"):
            for q in ("toe", "camber"):
                np.testing.assert_allclose(two[f"{sweep}.{c}.{q}"], a_arm[f"{sweep}.{c}.{q}"], rtol=0,
                                           atol=0.05 * DEG, err_msg=f"{sweep} {c}.{q}")
            for q in ("wc_x", "wc_y", "wc_z"):
                np.testing.assert_allclose(two[f"{sweep}.{c}.{q}"], a_arm[f"{sweep}.{c}.{q}"], rtol=0,
                                           atol=0.35e-3, err_msg=f"{sweep} {c}.{q}")
    # ... and not equal: the links are bodies of their own on their bushings.
    assert np.abs(two["bounce.FL.toe"] - a_arm["bounce.FL.toe"]).max() > 1e-6 * DEG


@pytest.fixture(scope="module")
def vehicle() -> dict:
    return json.loads(TWO_LINK.read_text())


@pytest.fixture(scope="module")
def two_link_kinematic() -> dict[str, np.ndarray]:
    return _sweeps(TWO_LINK, True, solver_tolerance=1e-10)


def test_example_links_are_apart(vehicle):
    hp = vehicle["front"]["hardpoints"]
    gap = np.linalg.norm(np.subtract(hp["front_link_outer"], hp["rear_link_outer"]))
    assert 40.0 <= gap <= 60.0


@pytest.mark.parametrize(("side", "corner"), [("left", "FL"), ("right", "FR")])
def test_bump_steer_and_camber_gain_match_the_constraint_solve(two_link_kinematic, vehicle, side, corner):
    rec = two_link_kinematic
    travels = rec[f"bounce.{corner}.design_wc_z"] - vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    assert travels.max() > 0.075 and travels.min() < -0.075
    ref = macpherson.two_link_sweep(vehicle, travels, rack=0.0, side=side)
    np.testing.assert_allclose(rec[f"bounce.{corner}.toe"], ref["toe"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.camber"], ref["camber"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_x"], ref["wheel_center"][:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_y"], ref["wheel_center"][:, 1], rtol=0, atol=1e-9)
    # The gradients the bounce metrics report (deg/m about design), from both, and that they are not
    # the A-arm's: the links make a different car.
    near = np.abs(travels) < 0.02
    gain = {k: np.polyfit(travels[near], v[near], 1)[0] / DEG for k, v in
            (("toe", rec[f"bounce.{corner}.toe"]), ("camber", rec[f"bounce.{corner}.camber"]))}
    a_arm = macpherson.sweep(json.loads(VEHICLE.read_text()), travels[near], side=side)
    assert abs(gain["toe"] - np.polyfit(travels[near], a_arm["toe"], 1)[0] / DEG) > 0.05


@pytest.mark.parametrize(("side", "corner"), [("left", "FL"), ("right", "FR")])
def test_steering_matches_the_constraint_solve(two_link_kinematic, vehicle, side, corner):
    rec = two_link_kinematic
    wc_z0 = vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    guess = None
    for i in range(len(HANDWHEEL)):
        travel = rec[f"steer.{corner}.design_wc_z"][i] - wc_z0
        sol = macpherson.solve_two_link_corner(vehicle, travel, rec["steer.steering.rack_travel"][i], side,
                                               guess=guess)
        guess = sol["coordinates"]
        assert rec[f"steer.{corner}.toe"][i] == pytest.approx(sol["toe"], abs=1e-6 * DEG)
        assert rec[f"steer.{corner}.camber"][i] == pytest.approx(sol["camber"], abs=1e-6 * DEG)


def test_virtual_steering_axis_matches_the_motion(two_link_kinematic, vehicle):
    """Caster and kingpin inclination of the virtual axis (through the top mount and the links' lines)
    against the axis the upright actually turns about in the constraint solve (finite differences of a
    rack step of 10 um: agreement measured 2e-8 deg)."""
    rec = two_link_kinematic
    wc_z0 = vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    for side, corner in (("left", "FL"), ("right", "FR")):
        for sweep, i in (("bounce", 0), ("bounce", 21), ("bounce", 63), ("steer", 15), ("steer", 47)):
            travel = rec[f"{sweep}.{corner}.design_wc_z"][i] - wc_z0
            rack = rec[f"{sweep}.steering.rack_travel"][i]
            axis = macpherson.two_link_steering_axis(vehicle, travel, rack, side)
            assert rec[f"{sweep}.{corner}.caster"][i] == pytest.approx(axis["caster"], abs=1e-6 * DEG), (sweep, i)
            assert rec[f"{sweep}.{corner}.kpi"][i] == pytest.approx(axis["kpi"], abs=1e-6 * DEG), (sweep, i)


def test_kinematic_car_reports_ideal_link_bushings():
    with _held_at_design(TWO_LINK, True) as run:
        for c in ("FL", "FR"):
            for b in ("front", "rear"):
                for q in ("dx", "dy", "dz", "torsion", "conical"):
                    assert run.get(f"{c}.lca_{b}_bushing_{q}") == 0.0


@pytest.fixture(scope="module")
def compliant_matrix() -> np.ndarray:
    with FmuRun(vehicle_file=TWO_LINK, parameters={"solver_tolerance": 1e-9},
                inputs={"tyre_mode": 1, "power_assist": False}) as run:
        run.setup()
        bushings = {f"{c}.lca_{b}_bushing_{q}": run.get(f"{c}.lca_{b}_bushing_{q}")
                    for c in ("FL", "FR") for b in ("front", "rear") for q in ("dx", "dy", "dz", "torsion")}
        return compliance_matrix(run), bushings


def test_compliant_matrix_is_symmetric_positive_definite_and_mirrored(compliant_matrix):
    c, _ = compliant_matrix
    assert np.all(np.isfinite(c)) and np.abs(c).max() > 0
    assert np.abs(c - c.T).max() / np.abs(c).max() < 1e-6
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)
    m = np.diag([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(c[6:, 6:], m @ c[:6, :6] @ m, atol=1e-6 * np.abs(c).max())


def test_compliant_car_reports_the_links_inner_bushings(compliant_matrix):
    """The LCA bushing channels carry the links' inner bushings: loaded by the car's weight at set-up,
    mirrored left to right (y, torsion flip sign)."""
    _, b = compliant_matrix
    for link in ("front", "rear"):
        assert math.hypot(b[f"FL.lca_{link}_bushing_dx"], b[f"FL.lca_{link}_bushing_dy"],
                          b[f"FL.lca_{link}_bushing_dz"]) > 1e-6
        for q, sign in (("dx", 1), ("dy", -1), ("dz", 1)):
            assert b[f"FR.lca_{link}_bushing_{q}"] == pytest.approx(sign * b[f"FL.lca_{link}_bushing_{q}"], abs=1e-9)


def _init_error(path: Path) -> str:
    log: list[str] = []
    with pytest.raises(FMICallException):
        FmuRun(vehicle_file=path, log=log)
    return "\n".join(log)


def _two_link_file(modify: dict, drop: tuple[str, ...] = ()) -> Path:
    data = json.loads(TWO_LINK.read_text())
    path = temp_vehicle()
    for key, value in modify.items():
        node = data
        *parents, last = key.split(".")
        for p in parents:
            node = node[p]
        node[last] = value
    for key in drop:
        *parents, last = key.split(".")
        node = data
        for p in parents:
            node = node[p]
        del node[last]
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(("modify", "drop", "expected"), [
    ({}, ("front.hardpoints.rear_link_outer",),
     "missing key 'front.hardpoints.rear_link_outer' (Two-link lower arm: rear link outer ball joint (link to upright); "
     "its body end is lca_rear: an array of 3 numbers in mm), required when "
     "'front.lower_arm' is 'two_link'"),
    ({"front.hardpoints.lca_outer": [0.0, 700.0, 160.0]}, (),
     "key 'front.hardpoints.lca_outer': not used when 'front.lower_arm' is 'two_link' (it belongs to "
     "'front.lower_arm' = a_arm); remove it"),
    ({"front.hardpoints.front_link_outer": [20.0, -695.0, 158.0]}, (), "front.hardpoints.front_link_outer"),
    ({"front.hardpoints.front_link_outer": [20.0, 380.0, 232.0]}, (), "the front link has length"),
    # Both links along one line: nothing holds the upright's lower end across it.
    ({"front.hardpoints.rear_link_outer": [-330.0, 715.0, 168.0]}, (), "the front and rear links are"),
    ({"front.bushings.lca_rear.torsional_Nm_per_deg": 0.0, "front.bushings.lca_rear.conical_Nm_per_deg": 0.0},
     (), "key 'front.bushings.lca_rear': the rear link's inner bushing needs a torsional or conical rate"),
    ({"front.lower_arm": "three_link"}, (), "front.lower_arm"),
])
def test_bad_two_link_files_name_the_key(modify, drop, expected):
    message = _init_error(_two_link_file(modify, drop))
    assert expected in message, message


def test_a_arm_needs_its_ball_joint():
    message = _init_error(temp_vehicle(drop=["front.hardpoints.lca_outer"]))
    assert "missing key 'front.hardpoints.lca_outer' (" in message and "required when 'front.lower_arm' is 'a_arm'" in message, message
    message = _init_error(temp_vehicle(modify={"front.hardpoints.front_link_outer": [0.0, 700.0, 160.0]}))
    assert ("key 'front.hardpoints.front_link_outer': not used when 'front.lower_arm' is 'a_arm' (it belongs to "
            "'front.lower_arm' = two_link); remove it") in message, message


def test_ideal_link_bushings_without_rates_make_distance_links():
    """All rates 0 on a link's bushing make it an ideal mount: a two-force link with no spin to hold."""
    zero = {f"front.bushings.lca_rear.{r}": 0.0 for r in
            ("radial_N_per_mm", "axial_N_per_mm", "torsional_Nm_per_deg", "conical_Nm_per_deg")}
    with FmuRun(vehicle_file=_two_link_file(zero)) as run:
        assert run.get("FL.lca_rear_bushing_dx") == 0.0 and run.get("FL.lca_front_bushing_dx") != 0.0
        total = sum(run.get(f"{c}.Fz") for c in ("FL", "FR", "RL", "RR"))
        assert total == pytest.approx(json.loads(TWO_LINK.read_text())["mass"]["total_kg"] * 9.80665, rel=1e-6)


def _reference_coincident() -> tuple[dict, dict]:
    a_arm = json.loads(VEHICLE.read_text())
    two = json.loads(VEHICLE.read_text())
    hp = two["front"]["hardpoints"]
    hp["front_link_outer"] = hp["rear_link_outer"] = hp.pop("lca_outer")
    two["front"]["lower_arm"] = "two_link"
    return a_arm, two


@pytest.mark.parametrize("side", ["left", "right"])
def test_reference_two_link_solve_with_coincident_links_is_the_a_arm_solve(side):
    """The reference's two formulations (A-arm angle plus upright rotation; upright pose alone) agree."""
    a_arm, two = _reference_coincident()
    travels = np.linspace(-0.08, 0.08, 17)
    for rack in (0.0, 0.03, -0.03):
        ref_a, ref_two = macpherson.sweep(a_arm, travels, rack, side), macpherson.two_link_sweep(two, travels, rack, side)
        for q in ("toe", "camber"):
            np.testing.assert_allclose(ref_two[q], ref_a[q], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ref_two["wheel_center"], ref_a["wheel_center"], rtol=0, atol=1e-12)


def test_reference_steering_axis_of_coincident_links_runs_through_the_ball_joint():
    """With both links meeting at the A-arm's ball joint the axis the upright turns about is the line
    from that joint to the top mount, by hand from the hardpoints (design position, rack centred)."""
    a_arm, two = _reference_coincident()
    axis = macpherson.two_link_steering_axis(two)
    hp = {k: np.asarray(v) * 1e-3 for k, v in a_arm["front"]["hardpoints"].items()}
    d = hp["strut_top"] - hp["lca_outer"]
    assert axis["caster"] == pytest.approx(math.atan2(-d[0], d[2]), abs=1e-9)
    assert axis["kpi"] == pytest.approx(math.atan2(-d[1], d[2]), abs=1e-9)
    off = np.cross(axis["point"] - hp["lca_outer"], axis["direction"])
    assert np.linalg.norm(off) < 1e-9


def _two_link_bounce_loop(extra: dict, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Two bounce cycles of n steps of the undamped two-link car; the second cycle's FL pad load
    against wheel travel (as test_fmu_compliance's loops of the A-arm car)."""
    with FmuRun(vehicle_file=_two_link_file(NO_DAMPING | extra)) as run:
        run.setup()
        z = -0.03 * np.sin(2 * math.pi * np.arange(1, 2 * n + 1) / n)
        rec = run.sweep("table_z", z, ["FL.Fz", "FL.wheel_travel"])
    half = slice(n, 2 * n + 1)
    return rec["FL.wheel_travel"][half], rec["FL.Fz"][half]


def test_link_bushing_friction_makes_a_rate_independent_loop():
    """Dahl friction in the links' inner bushings (each link swings on its own in bounce): a loop that
    does not grow with the rate (a 4x faster cycle gives the same area), and none without friction."""
    friction = {f"front.bushings.{b}.{k}": v for b in ("lca_front", "lca_rear")
                for k, v in (("rotational_friction_Nm", 5.0), ("rotational_friction_rate_Nm_per_deg", 20.0))}
    x0, f0 = _two_link_bounce_loop({}, 200)
    scale = np.ptp(f0) * np.ptp(x0)
    slow, fast = _loop_area(*_two_link_bounce_loop(friction, 800)), _loop_area(*_two_link_bounce_loop(friction, 200))
    assert abs(_loop_area(x0, f0)) < 1e-6 * scale
    assert slow > 1e-3 * scale, (slow, scale)
    assert fast == pytest.approx(slow, rel=0.02)
