"""The solid-axle rear (``rear.template`` = ``SolidAxle``) in the real FMU, kinematic car, and its bad files.

Against what does not use the FMU: the separately coded constraint solve of tests/reference/solid_axle.py
(the axle's six coordinates from the four link lengths and the two wheel-centre heights) for the wheel
centres' paths and both wheels' toe and camber in parallel and opposite travel, and the closed forms of a
rigid axle: in parallel travel (zero static toe and camber) the wheels keep camber, toe and track; in any
travel both wheels' axles lie along the line through the two wheel centres, so each wheel's camber is the
axle's roll angle (opposite signs left and right) and its toe the axle's yaw. The wheel centres sit off the
carrier's reference point (one axle body carries both): a rig that took the carrier's reference point for
the wheel centre reads both at the axle's middle and fails every one of these.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from scipy.spatial.transform import Rotation

from kcengine.errors import VehicleFileError
from kcengine.vehicle import load_vehicle
from tests.fmu_harness import ROOT, FmuRun, kinematic_table_sweep, temp_vehicle
from tests.reference.solid_axle import SolidAxle
from tests.test_fmu_model_behaviour import run_model_cycles, sanitized_fmu

DEG = math.pi / 180.0
PICKUP = ROOT / "vehicles" / "pickup_solid_axle.json"
PANHARD = ROOT / "vehicles" / "pickup_solid_axle_panhard.json"
COMPACT = ROOT / "vehicles" / "compact_car.json"
OUTS = ("wc_x", "wc_y", "wc_z", "toe", "camber")
CORNERS = (("left", "RL"), ("right", "RR"))
# Table z moving the rear wheels -60 to +70 mm against the body; table roll +-4 deg (+-55 mm at the wheels).
TABLE_Z = np.concatenate([np.linspace(0.0, -0.08, 17), np.linspace(-0.08, 0.07, 31)])
TABLE_ROLL = np.concatenate([np.linspace(0.0, 4.0 * DEG, 9), np.linspace(4.0 * DEG, -4.0 * DEG, 33)])


def _sweep(path: Path, name: str, values: np.ndarray) -> dict[str, np.ndarray]:
    """A table sweep of the kinematic car held at set-up: the rear corners' outputs, wheel centres also in
    the body's (design) frame, ``design_wc_*`` (vehicle axes are locked to the body at set-up)."""
    return kinematic_table_sweep(path, name, values, OUTS, [c for _, c in CORNERS])


@pytest.fixture(scope="module")
def vehicle() -> dict:
    return json.loads(PICKUP.read_text())


@pytest.fixture(scope="module")
def bounce() -> dict[str, np.ndarray]:
    return _sweep(PICKUP, "table_z", TABLE_Z)


@pytest.fixture(scope="module")
def roll() -> dict[str, np.ndarray]:
    return _sweep(PICKUP, "table_roll", TABLE_ROLL)


def _reference(vehicle: dict, rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return SolidAxle(vehicle).sweep(rec["RL.design_wc_z"], rec["RR.design_wc_z"])


def _design_wc(rec: dict[str, np.ndarray], c: str) -> np.ndarray:
    return np.column_stack([rec[f"{c}.design_{q}"] for q in ("wc_x", "wc_y", "wc_z")])


def test_parallel_travel_keeps_camber_toe_and_track_and_follows_the_link_arcs(bounce, vehicle):
    """Both wheels together: toe and camber stay zero and the track the file's (closed form); the wheel
    centres' fore-aft path (the links' arcs, with the axle's wind-up) is the reference solve's to 1e-6 mm."""
    wc_y = vehicle["rear"]["hardpoints"]["wheel_center"][1] * 1e-3
    travel = bounce["RL.design_wc_z"] - vehicle["rear"]["hardpoints"]["wheel_center"][2] * 1e-3
    assert travel.max() > 0.06 and travel.min() < -0.05
    np.testing.assert_allclose(bounce["RL.design_wc_z"], bounce["RR.design_wc_z"], rtol=0, atol=1e-12)
    ref = _reference(vehicle, bounce)
    for side, c in CORNERS:
        np.testing.assert_allclose(bounce[f"{c}.camber"], 0.0, rtol=0, atol=1e-9 * DEG)
        np.testing.assert_allclose(bounce[f"{c}.toe"], 0.0, rtol=0, atol=1e-9 * DEG)
        np.testing.assert_allclose(bounce[f"{c}.design_wc_y"], (1.0 if side == "left" else -1.0) * wc_y,
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(_design_wc(bounce, c), ref[f"wc_{side}"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(bounce[f"{c}.toe"], ref[f"toe_{side}"], rtol=0, atol=1e-6 * DEG)
        np.testing.assert_allclose(bounce[f"{c}.camber"], ref[f"camber_{side}"], rtol=0, atol=1e-6 * DEG)
    # the links' arcs move the wheel centres fore and aft (the comparison is not of constants)
    assert np.ptp(bounce["RL.design_wc_x"]) > 2e-3


def test_opposite_travel_gives_the_rigid_axle_roll_camber_and_the_links_roll_steer(roll, vehicle):
    """Table roll: the wheels travel opposite. Both wheels' camber is the axle's roll angle (the line through
    the wheel centres: a rigid axle, closed form), the toe its yaw; wheel centres, toe and camber are the
    reference solve's, and so is the roll steer (axle yaw per axle roll, fitted)."""
    zl, zr = roll["RL.design_wc_z"], roll["RR.design_wc_z"]
    assert np.ptp(zl - zr) > 0.05
    d = _design_wc(roll, "RL") - _design_wc(roll, "RR")
    incline = np.arcsin(d[:, 2] / np.linalg.norm(d, axis=1))  # the axle's roll: + left side up
    heading = np.arctan2(d[:, 0], d[:, 1])                     # + left wheel forward
    np.testing.assert_allclose(roll["RL.camber"], -incline, rtol=0, atol=1e-9 * DEG)
    np.testing.assert_allclose(roll["RR.camber"], incline, rtol=0, atol=1e-9 * DEG)
    np.testing.assert_allclose(roll["RL.toe"], heading, rtol=0, atol=1e-9 * DEG)
    np.testing.assert_allclose(roll["RR.toe"], -heading, rtol=0, atol=1e-9 * DEG)
    ref = _reference(vehicle, roll)
    for side, c in CORNERS:
        np.testing.assert_allclose(_design_wc(roll, c), ref[f"wc_{side}"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(roll[f"{c}.toe"], ref[f"toe_{side}"], rtol=0, atol=1e-6 * DEG)
        np.testing.assert_allclose(roll[f"{c}.camber"], ref[f"camber_{side}"], rtol=0, atol=1e-6 * DEG)
    fmu_steer = np.polyfit(incline, -heading, 1)[0]
    ref_steer = np.polyfit(ref["roll"], ref["yaw"], 1)[0]
    assert fmu_steer == pytest.approx(ref_steer, rel=1e-6)
    assert abs(ref_steer) > 1e-3  # the converging lower links steer the axle as it rolls
    # the lateral shift of the wheel centres in roll (the axle turning about its roll axis) is the reference's
    assert np.ptp(roll["RL.design_wc_y"]) > 1e-4


def _init_error(path: Path, kinematic: bool = False) -> str:
    log: list[str] = []
    with pytest.raises(FMICallException):
        FmuRun(vehicle_file=path, parameters={"kinematic": kinematic}, log=log)
    return "\n".join(log)


def _engine_error(path: Path) -> str:
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(path)
    return str(info.value)


# (changes, keys dropped, base file, the message both loaders give)
FILE_ERRORS = [
    ({}, ["rear.solid_axle.upper_link_axle"], PICKUP, "missing key 'rear.solid_axle.upper_link_axle'"),
    ({}, ["rear.solid_axle.bushings.lower_link.radial_N_per_mm"], PICKUP,
     "missing key 'rear.solid_axle.bushings.lower_link.radial_N_per_mm'"),
    ({}, ["rear.solid_axle.panhard_axle"], PANHARD, "missing key 'rear.solid_axle.panhard_axle'"),
    ({"rear.hardpoints.pivot": [-2080.0, 620.0, 330.0]}, [], PICKUP,
     "key 'rear.hardpoints.pivot': not used when 'rear.template' is 'SolidAxle'"),
    ({"rear.solid_axle.panhard_body": [-3200.0, -534.9, 330.0]}, [], PICKUP,
     "key 'rear.solid_axle.panhard_body': not used when 'rear.solid_axle.lateral' is 'None'"),
    ({"rear.solid_axle": {"axle_mass_kg": 45.0}}, [], COMPACT,
     "key 'rear.solid_axle.axle_mass_kg': not used when 'rear.template' is 'TwistBeam'"),
]


@pytest.mark.parametrize(("modify", "drop", "base", "expected"), FILE_ERRORS)
def test_missing_and_stray_solid_axle_keys_are_named_by_both_loaders(modify, drop, base, expected):
    path = temp_vehicle(modify, drop, base=base)
    message = _init_error(path)
    assert expected in message, message
    assert expected in _engine_error(path)


BUILD_ERRORS = [
    # four links and a Panhard rod, ideal: the axle cannot roll
    ({}, PANHARD, True, "key 'rear.solid_axle.lateral' (Panhard) on the kinematic car"),
    # nothing sideways: both link pairs along x in plan view, no Panhard rod
    ({"rear.solid_axle.lower_link_body": [-2650.0, 526.1, 265.0]}, PICKUP, False,
     "keys 'rear.solid_axle.lateral' (None), 'rear.solid_axle.lower_link_body'"),
    # both Panhard ends on one side
    ({"rear.solid_axle.panhard_body": [-3200.0, 300.0, 330.0]}, PANHARD, False,
     "keys 'rear.solid_axle.panhard_body' (y = 300.0 mm) and 'rear.solid_axle.panhard_axle' (y = 534.9 mm)"),
    # a link of no length
    ({"rear.solid_axle.upper_link_body": [-3155.0, 416.5, 470.0]}, PICKUP, False,
     "keys 'rear.solid_axle.upper_link_body' and 'rear.solid_axle.upper_link_axle': the upper link has length"),
    # a right-side point
    ({"rear.solid_axle.lower_link_axle": [-3090.0, -526.1, 235.0]}, PICKUP, False,
     "key 'rear.solid_axle.lower_link_axle': expected a left-side point"),
    # the drop link along the bar arm, through the bar axis: it cannot turn the bar
    ({"rear.solid_axle.droplink_axle": [-2900.0, 450.0, 280.0], "rear.solid_axle.arb_arm_end": [-2900.0, 450.0, 360.0]},
     PICKUP, False, "the drop link passes 0.0 mm from the anti-roll bar axis"),
]


@pytest.mark.parametrize(("modify", "base", "kinematic", "expected"), BUILD_ERRORS)
def test_bad_solid_axle_geometry_names_the_keys(modify, base, kinematic, expected):
    message = _init_error(temp_vehicle(modify, base=base), kinematic=kinematic)
    assert expected in message, message


@pytest.fixture(scope="module")
def asan_build(tmp_path_factory) -> Path:
    return sanitized_fmu(tmp_path_factory)


def test_cycles_under_sanitizers(asan_build, tmp_path):
    """tests/c/model_cycles.c with the pickups: 30 cycles of instantiate, settle (every tenth a refused pickup
    with nothing to locate its axle sideways), set-up, steps through bounce, roll and steering, state replay
    and free, three of them on the Panhard pickup (link and rod bodies in their bushings); AddressSanitizer
    and UBSan."""
    bad = temp_vehicle({"rear.solid_axle.lower_link_body": [-2650.0, 526.1, 265.0]}, base=PICKUP)
    run_model_cycles(asan_build, tmp_path, bad, 30, PANHARD)


def test_panhard_rod_gives_the_lateral_shift_of_its_arc():
    """Parallel travel of the compliant Panhard car with its links parallel in plan view (the rod alone
    locates the axle sideways) and a rod stiff in its bushings: the rod's axle end stays on the circle about
    its body end, so the axle shifts sideways by the arc's closed form, y = y_body + sqrt(L^2 - dx^2 - dz^2),
    from where the rest of the axle's pose (the FMU's wheel centres and rotation) puts the end's x and z (to
    1 um of a 4 mm shift: the stiff rod's give under the springs' and bushings' side loads)."""
    stiff = {f"rear.solid_axle.bushings.panhard.{k}": 1e6 for k in ("radial_N_per_mm", "axial_N_per_mm")}
    parallel = {"rear.solid_axle.lower_link_body": [-2650.0, 526.1, 265.0],
                "rear.solid_axle.upper_link_body": [-2745.0, 416.5, 460.0]}
    # the rod's axle end on the line through the wheel centres, where the axle's wind-up (its pitch, which no
    # output gives against design) does not move it
    rod = {"rear.solid_axle.panhard_axle": [-3100.0, 534.9, 310.0],
           "rear.solid_axle.panhard_body": [-3100.0, -534.9, 350.0]}
    path = temp_vehicle({**parallel, **rod, **stiff}, base=PANHARD)
    vehicle = json.loads(path.read_text())
    sa, hp = vehicle["rear"]["solid_axle"], vehicle["rear"]["hardpoints"]
    body_end, axle_end = np.array(sa["panhard_body"]) * 1e-3, np.array(sa["panhard_axle"]) * 1e-3
    wc_left = np.array(hp["wheel_center"]) * 1e-3
    names = [f"RL.{q}" for q in ("wc_x", "wc_y", "wc_z")] + [f"RL.rot_{a}" for a in "xyz"]
    with FmuRun(vehicle_file=path, parameters={"solver_tolerance": 1e-10},
                inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}) as run:
        run.setup()
        base = np.array([run.get(f"RL.{q}_setup") for q in ("wc_x", "wc_y", "wc_z")])
        origin = np.array([run.get("setup.origin_x"), run.get("setup.origin_y"), 0.0])
        rec = run.sweep("table_z", TABLE_Z[::2], names)
    wl = np.column_stack([rec[f"RL.{q}"] for q in ("wc_x", "wc_y", "wc_z")]) + base + origin
    turn = Rotation.from_rotvec(np.column_stack([rec[f"RL.rot_{a}"] for a in "xyz"]))
    end = wl + turn.apply(axle_end - wc_left)  # the rod's axle end, carried with the axle from set-up
    d = end - body_end
    # its length at set-up (the first sample, table at 0): the settled axle sits a few micrometres off design
    length = np.linalg.norm(d[0])
    assert length == pytest.approx(np.linalg.norm(axle_end - body_end), abs=1e-4)
    expected_y = body_end[1] + np.sqrt(length**2 - d[:, 0] ** 2 - d[:, 2] ** 2)
    np.testing.assert_allclose(end[:, 1], expected_y, rtol=0, atol=1e-6)
    assert np.ptp(end[:, 1]) > 1e-3  # the arc moves the axle millimetres sideways
    assert np.ptp(end[:, 2]) > 0.1
