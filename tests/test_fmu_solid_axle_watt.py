"""The solid-axle rear with a Watt's linkage (``rear.solid_axle.lateral`` = ``Watt``,
vehicles/pickup_solid_axle_watt.json) in the real FMU and through the engine.

Against what does not use the FMU: the separately coded linkage solve of tests/reference/solid_axle.py
(``WattLinkage``: the crank's pivot's lateral place and the crank's turn from the two rod lengths) for the
axle's lateral path in bounce, and the closed form of a Panhard rod's arc of the same length, which moves
the axle sideways by millimetres where the Watt's linkage moves it by micrometres; the rigid axle's
compliance matrix (Maxwell-Betti, per-wheel blocks positive definite, the right wheel's rows the left's
carried over); a stiffer rod bushing giving less lateral compliance; the vehicle-file errors both loaders
give; the kinematic car refused as with a Panhard rod (the same degree-of-freedom count).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import standard_metrics
from kcengine.plan.standard import roll_schedule
from kcengine.view import car_geometry
from tests.compliance_checks import metric
from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH, ROOT, FmuRun, temp_vehicle
from tests.reference.solid_axle import WattLinkage
from tests.test_fmu_model_behaviour import run_model_cycles, sanitized_fmu
from tests.test_fmu_solid_axle import TABLE_Z, _engine_error, _init_error
from tests.test_fmu_solid_axle_engine import assert_rigid_axle_matrix

WATT = ROOT / "vehicles" / "pickup_solid_axle_watt.json"
PANHARD = ROOT / "vehicles" / "pickup_solid_axle_panhard.json"
ROD = "rear.solid_axle.bushings.watt_rod"


@pytest.fixture(scope="module", autouse=True)
def _built() -> None:
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")


def _linkage(lower_z: float) -> dict[str, list[float]]:
    """The Watt's linkage in the plane of the wheel centres (x = -3100 mm), where the axle's wind-up (its
    pitch, which no output gives against design) does not move the pivot: the pivot at the wheel-centre
    height, the crank's upper end 80 mm above, its lower end and the lower rod at ``lower_z`` (mm)."""
    key = "rear.solid_axle.watt_"
    return {f"{key}pivot": [-3100.0, 0.0, 310.0], f"{key}upper_crank": [-3100.0, 0.0, 390.0],
            f"{key}lower_crank": [-3100.0, 0.0, lower_z], f"{key}upper_body": [-3100.0, 534.9, 390.0],
            f"{key}lower_body": [-3100.0, -534.9, lower_z]}


def _pivot_in_bounce(lower_z: float) -> tuple[WattLinkage, np.ndarray, np.ndarray]:
    """Parallel travel of the compliant Watt's car with its links parallel in plan view (the linkage alone
    locates the axle sideways) and its rods stiff in their bushings: the linkage (reference), the crank
    pivot's path carried with the axle (the FMU's wheel centre, roll and yaw; N x 3, m) and the axle's
    rotation vectors (roll and yaw)."""
    stiff = {f"{ROD}.{k}": 1e5 for k in ("radial_N_per_mm", "axial_N_per_mm")}
    parallel = {"rear.solid_axle.lower_link_body": [-2650.0, 526.1, 265.0],
                "rear.solid_axle.upper_link_body": [-2745.0, 416.5, 460.0]}
    path = temp_vehicle({**parallel, **stiff, **_linkage(lower_z)}, base=WATT)
    vehicle = json.loads(path.read_text())
    watt = WattLinkage(vehicle)
    wc_left = np.array(vehicle["rear"]["hardpoints"]["wheel_center"]) * 1e-3
    names = [f"RL.{q}" for q in ("wc_x", "wc_y", "wc_z", "rot_x", "rot_z")]
    # a residual of 1e-6 N is 1e-14 m in the stiff rods: the settled pose is exact to far below the 1 um asked
    with FmuRun(vehicle_file=path, parameters={"solver_tolerance": 1e-6},
                inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}) as run:
        run.setup()
        base = np.array([run.get(f"RL.{q}_setup") for q in ("wc_x", "wc_y", "wc_z")])
        origin = np.array([run.get("setup.origin_x"), run.get("setup.origin_y"), 0.0])
        rec = run.sweep("table_z", TABLE_Z[::2], names)
    wl = np.column_stack([rec[f"RL.{q}"] for q in ("wc_x", "wc_y", "wc_z")]) + base + origin
    rotvec = np.column_stack([rec["RL.rot_x"], np.zeros_like(rec["RL.rot_x"]), rec["RL.rot_z"]])
    return watt, wl + Rotation.from_rotvec(rotvec).apply(watt.pivot - wc_left), rotvec


def test_watt_linkage_moves_the_axle_as_the_reference_linkage():
    """A crank of unequal arms (80 mm up, 40 mm down): its pivot is not the linkage's straight-line point,
    so it moves sideways by a millimetre over 120 mm of travel. The FMU's pivot sits where the reference
    linkage solve puts it for that fore-aft place, height and axle rotation, to 10 um (under 1 % of the
    shift; what is left is even in the travel and the same with rods ten times stiffer: not their give)."""
    watt, pivot, rotvec = _pivot_in_bounce(270.0)
    expected = np.array([watt.place(p[0], p[2], r)[0] for p, r in zip(pivot, rotvec, strict=True)])
    assert np.ptp(pivot[:, 2]) > 0.11 and np.ptp(expected) > 1e-3
    np.testing.assert_allclose(pivot[:, 1], expected, rtol=0, atol=1e-5)


def test_watt_linkage_keeps_the_axle_on_a_straight_line_in_bounce():
    """The symmetric crank (80 mm up and down, equal rods): the pivot is the straight-line point. Over 120 mm
    of travel the FMU's pivot moves sideways by micrometres, where a Panhard rod of the rods' length,
    horizontal at design, moves its axle end by 3 mm (its arc, closed form: y = sqrt(L^2 - dz^2) - L): under
    a hundredth of it, and the reference linkage's place to 20 um. The reference alone is straight to third
    order about design (no first- or second-order lateral motion)."""
    watt, pivot, rotvec = _pivot_in_bounce(230.0)
    expected = np.array([watt.place(p[0], p[2], r)[0] for p, r in zip(pivot, rotvec, strict=True)])
    np.testing.assert_allclose(pivot[:, 1], expected, rtol=0, atol=2e-5)
    heave = pivot[:, 2] - watt.pivot[2]
    assert np.ptp(heave) > 0.11
    length = watt.length[0]
    arc = np.sqrt(length**2 - heave**2) - length
    assert np.ptp(arc) > 3e-3
    assert np.ptp(pivot[:, 1]) < 0.01 * np.ptp(arc)
    dz = 0.01
    side = [watt.place(watt.pivot[0], watt.pivot[2] + s * dz)[0] - watt.pivot[1] for s in (-1.0, 1.0)]
    assert abs(side[0] + side[1]) < 1e-12      # odd in the travel: no second-order term
    assert abs(side[1]) < 1e-3 * dz**2 / length  # and its third-order size, far below an arc's dz^2 / 2L


def test_watt_car_matrix_is_a_rigid_axles():
    """The wheel-centre compliance matrix of the Watt's car: symmetric, each wheel's block positive
    definite, the right wheel's rows the left's carried over by the rigid axle."""
    vehicle = json.loads(WATT.read_text())
    wc = np.array(vehicle["rear"]["hardpoints"]["wheel_center"]) * 1e-3
    with VirtualKCTestRig(FMU_PATH, vehicle=WATT, parameters={"solver_tolerance": 1e-9}) as r:
        assert_rigid_axle_matrix(compliance_matrix(r, "R"), np.array([wc, wc * [1.0, -1.0, 1.0]]))


def test_stiffer_watt_rod_bushing_reduces_the_lateral_compliance():
    """The lateral force test on the Watt's car, its rods' bushings (radial: along the rods) at the file's
    rate and ten times it: less lateral compliance at both wheel centres with the stiffer one."""
    base = json.loads(WATT.read_text())["rear"]["solid_axle"]["bushings"]["watt_rod"]["radial_N_per_mm"]
    values = {}
    for scale in (1.0, 10.0):
        path = temp_vehicle({f"{ROD}.radial_N_per_mm": base * scale}, base=WATT)
        with VirtualKCTestRig(FMU_PATH, vehicle=path) as r:
            frame = standard_metrics(r.run(CreateKCTest("1.1")))
        values[scale] = [metric(frame, "lateral compliance (in phase)", c) for c in ("RL", "RR")]
    for soft, stiff in zip(values[1.0], values[10.0], strict=True):
        assert 0.0 < stiff < 0.95 * soft, values


# (changes, keys dropped, base file, the message both loaders give)
FILE_ERRORS = [
    ({}, ["rear.solid_axle.watt_lower_body"], WATT, "missing key 'rear.solid_axle.watt_lower_body'"),
    ({}, [f"{ROD}.axial_N_per_mm"], WATT, f"missing key '{ROD}.axial_N_per_mm'"),
    ({"rear.solid_axle.watt_pivot": [-3200.0, 0.0, 310.0]}, [], PANHARD,
     "key 'rear.solid_axle.watt_pivot': not used when 'rear.solid_axle.lateral' is 'Panhard'"),
    ({"rear.solid_axle.panhard_axle": [-3200.0, 534.9, 290.0]}, [], WATT,
     "key 'rear.solid_axle.panhard_axle': not used when 'rear.solid_axle.lateral' is 'Watt'"),
]


@pytest.mark.parametrize(("modify", "drop", "base", "expected"), FILE_ERRORS)
def test_missing_and_stray_watt_keys_are_named_by_both_loaders(modify, drop, base, expected):
    path = temp_vehicle(modify, drop, base=base)
    message = _init_error(path)
    assert expected in message, message
    assert expected in _engine_error(path)


BUILD_ERRORS = [
    # four links and a Watt's linkage, ideal: the axle cannot roll (as with a Panhard rod)
    ({}, True, "key 'rear.solid_axle.lateral' (Watt) on the kinematic car: with ideal joints four links and a "
     "Watt's linkage leave the rigid axle one degree of freedom"),
    # both rods to the left
    ({"rear.solid_axle.watt_lower_body": [-3200.0, 300.0, 230.0]}, False,
     "keys 'rear.solid_axle.watt_upper_body' (y = 534.9 mm) and 'rear.solid_axle.watt_lower_body' (y = 300.0 mm)"),
    # the crank's lower end above its pivot
    ({"rear.solid_axle.watt_lower_crank": [-3200.0, 0.0, 320.0]}, False,
     "keys 'rear.solid_axle.watt_upper_crank' (z = 390.0 mm), 'rear.solid_axle.watt_pivot' (z = 310.0 mm) and "
     "'rear.solid_axle.watt_lower_crank' (z = 320.0 mm)"),
    # the upper rod running inward from the crank (its crank end beyond its body joint)
    ({"rear.solid_axle.watt_upper_crank": [-3200.0, 600.0, 390.0]}, False,
     "expected each Watt's rod to run outward from the crank"),
]


@pytest.mark.parametrize(("modify", "kinematic", "expected"), BUILD_ERRORS)
def test_bad_watt_geometry_names_the_keys(modify, kinematic, expected):
    message = _init_error(temp_vehicle(modify, base=WATT), kinematic=kinematic)
    assert expected in message, message


def test_cycles_under_sanitizers(tmp_path_factory, tmp_path):
    """tests/c/model_cycles.c: 20 cycles of instantiate, settle (every tenth a Watt's car refused for both
    rods on one side), set-up, steps through bounce, roll and steering, state replay and free, two of them on
    the Watt's pickup (crank, rod bodies in their bushings); AddressSanitizer and UBSan."""
    bad = temp_vehicle({"rear.solid_axle.watt_lower_body": [-3200.0, 300.0, 230.0]}, base=WATT)
    run_model_cycles(sanitized_fmu(tmp_path_factory), tmp_path, bad, 20, WATT)


def test_the_picture_draws_the_watt_linkage():
    """The compliant Watt's car through a roll: the crank and both rods drawn, the rods keeping their file
    lengths to within the bushings' give (the crank's turn solved for the upper rod, the lower one meets
    it), the crank rigid on its pivot."""
    vehicle = json.loads(WATT.read_text())
    sa = vehicle["rear"]["solid_axle"]
    with VirtualKCTestRig(FMU_PATH, vehicle=WATT) as r:
        result = r.run(roll_schedule(amplitude_rad=math.radians(2.0), period_s=4.0, sample_rate=5.0), geometry=True)
    for k in range(0, len(result), max(1, len(result) // 5)):
        parts = {p.name: p.points for p in car_geometry(result, k).parts}
        crank = parts["Watt's crank"]
        for e, i in (("upper", 0), ("lower", 2)):
            design = np.linalg.norm(np.subtract(sa[f"watt_{e}_crank"], sa[f"watt_{e}_body"]))
            rod = parts[f"Watt's {e} rod"]
            assert np.linalg.norm(rod[1] - rod[0]) == pytest.approx(design, abs=0.1 if e == "lower" else 1e-6)
            np.testing.assert_allclose(rod[1], crank[i], atol=1e-9)
            arm = np.linalg.norm(np.subtract(sa[f"watt_{e}_crank"], sa["watt_pivot"]))
            assert np.linalg.norm(crank[i] - crank[1]) == pytest.approx(arm, abs=1e-6)
