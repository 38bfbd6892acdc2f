"""The double wishbone front (``front.template`` = ``DoubleWishbone``) in the real FMU, kinematic car.

Against what does not use the FMU: a parallelogram double wishbone (equal, parallel arms and tie rod: the
upright translates, so camber and toe stay and the wheel centre moves in by the arms' arc, a closed form),
and the separately coded constraint solve of tests/reference/double_wishbone.py (the upright's six
coordinates and the two arm angles) for bump steer, camber gain, the wheel-centre path, steer over rack
travel and the steering axis through the two ball joints.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tests.fmu_harness import ROOT, FmuRun, temp_vehicle
from tests.reference import double_wishbone
from tests.test_fmu_model_behaviour import run_model_cycles, sanitized_fmu

DEG = math.pi / 180.0
SEDAN = ROOT / "vehicles" / "sedan_dw_front.json"
OUTS = ("wc_x", "wc_y", "wc_z", "toe", "camber", "steer", "caster", "kpi", "damper_length", "spring_length")
# Table travel moving the front wheels about +-80 mm relative to the body.
TABLE = np.concatenate([np.linspace(0.0, -0.105, 22), np.linspace(-0.105, 0.1, 42)])
HANDWHEEL = np.concatenate([np.linspace(0.0, 2.0 * math.pi, 16), np.linspace(2.0 * math.pi, -2.0 * math.pi, 32)])
SIDES = (("left", "FL"), ("right", "FR"))


def _sweeps(path: Path, **parameters: float) -> dict[str, np.ndarray]:
    """Bounce (table z) and steering (handwheel) sweeps of the kinematic car held at design, both front
    corners; wheel centres also in the design frame (``design_wc_*``)."""
    names = [f"{c}.{q}" for c in ("FL", "FR") for q in OUTS] + ["steering.rack_travel"]
    out: dict[str, np.ndarray] = {}
    for sweep, inp, values in (("bounce", "table_z", TABLE), ("steer", "handwheel_angle", HANDWHEEL)):
        with FmuRun(vehicle_file=path, parameters={"kinematic": True, "solver_tolerance": 1e-10, **parameters},
                    inputs={"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}) as run:
            run.setup()
            base = {f"{c}.{q}": run.get(f"{c}.{q}_setup") for c in ("FL", "FR") for q in ("wc_x", "wc_y", "wc_z")}
            origin = {"wc_x": run.get("setup.origin_x"), "wc_y": run.get("setup.origin_y"), "wc_z": 0.0}
            rec = run.sweep(inp, values, names)
        for key in names:
            out[f"{sweep}.{key}"] = rec[key]
        for c in ("FL", "FR"):
            for q in ("wc_x", "wc_y", "wc_z"):
                out[f"{sweep}.{c}.design_{q}"] = rec[f"{c}.{q}"] + base[f"{c}.{q}"] + origin[q]
    return out


PARALLELOGRAM = {  # equal, parallel arms and tie rod, 350 mm long, across the car; the ball joints above each other
    "front.hardpoints.lca_front": [200.0, 420.0, 160.0], "front.hardpoints.lca_rear": [-200.0, 420.0, 160.0],
    "front.hardpoints.lca_outer": [0.0, 770.0, 160.0],
    "front.hardpoints.uca_front": [150.0, 420.0, 460.0], "front.hardpoints.uca_rear": [-150.0, 420.0, 460.0],
    "front.hardpoints.uca_outer": [0.0, 770.0, 460.0],
    "front.hardpoints.tierod_inner": [-150.0, 420.0, 310.0], "front.hardpoints.tierod_outer": [-150.0, 770.0, 310.0],
    "front.hardpoints.wheel_center": [0.0, 800.0, 310.0],
    "front.hardpoints.spring_lower": [0.0, 620.0, 160.0], "front.hardpoints.spring_upper": [0.0, 560.0, 660.0],
    "front.hardpoints.droplink_upper": [-20.0, 580.0, 150.0],
    "front.wheel.toe_deg": 0.0, "front.wheel.camber_deg": 0.0,
}
ARM = 0.350


@pytest.fixture(scope="module")
def parallelogram() -> dict[str, np.ndarray]:
    return _sweeps(temp_vehicle(PARALLELOGRAM, base=SEDAN))


@pytest.mark.parametrize("corner", ["FL", "FR"])
def test_parallelogram_keeps_camber_and_moves_the_wheel_in_by_the_arc(parallelogram, corner):
    rec = parallelogram
    z = rec[f"bounce.{corner}.design_wc_z"] - 0.310  # the arms' angle from horizontal: asin(z / ARM)
    assert z.max() > 0.06 and z.min() < -0.075
    np.testing.assert_allclose(rec[f"bounce.{corner}.camber"], 0.0, rtol=0, atol=1e-9 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.toe"], 0.0, rtol=0, atol=1e-9 * DEG)
    side = 1.0 if corner == "FL" else -1.0
    expected_y = side * (0.800 - ARM + np.sqrt(ARM**2 - z**2))
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_y"], expected_y, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_x"], 0.0, rtol=0, atol=1e-9)
    # the steering axis is the ball joints' line: vertical, so no caster and no KPI, in any travel
    np.testing.assert_allclose(rec[f"bounce.{corner}.caster"], 0.0, rtol=0, atol=1e-9 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.kpi"], 0.0, rtol=0, atol=1e-9 * DEG)


@pytest.fixture(scope="module")
def vehicle() -> dict:
    return json.loads(SEDAN.read_text())


@pytest.fixture(scope="module")
def sedan() -> dict[str, np.ndarray]:
    return _sweeps(SEDAN)


def _axis_angles(lower: np.ndarray, upper: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
    s = upper - lower
    s /= np.linalg.norm(s, axis=1)[:, None]
    sign = 1.0 if side == "left" else -1.0
    return np.arctan2(-s[:, 0], s[:, 2]), np.arctan2(-sign * s[:, 1], s[:, 2])


@pytest.mark.parametrize(("side", "corner"), SIDES)
def test_bounce_matches_the_constraint_solve(sedan, vehicle, side, corner):
    rec = sedan
    z = rec[f"bounce.{corner}.design_wc_z"]
    travel = z - vehicle["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    assert travel.max() > 0.075 and travel.min() < -0.075
    ref = double_wishbone.sweep(vehicle, z, rack=0.0, side=side)
    np.testing.assert_allclose(rec[f"bounce.{corner}.toe"], ref["toe"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.camber"], ref["camber"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_x"], ref["wheel_center"][:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec[f"bounce.{corner}.design_wc_y"], ref["wheel_center"][:, 1], rtol=0, atol=1e-9)
    caster, kpi = _axis_angles(ref["lower"], ref["upper"], side)
    np.testing.assert_allclose(rec[f"bounce.{corner}.caster"], caster, rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"bounce.{corner}.kpi"], kpi, rtol=0, atol=1e-6 * DEG)
    # a camber gain and a bump steer there are (the comparison is not of constants)
    assert np.ptp(ref["camber"]) > 2.0 * DEG and np.ptp(ref["toe"]) > 0.1 * DEG


@pytest.mark.parametrize(("side", "corner"), SIDES)
def test_steer_over_rack_travel_matches_the_constraint_solve(sedan, vehicle, side, corner):
    rec = sedan
    rack = rec["steer.steering.rack_travel"]
    assert np.abs(rack).max() > 0.045
    ref = double_wishbone.sweep(vehicle, rec[f"steer.{corner}.design_wc_z"], rack=rack, side=side)
    np.testing.assert_allclose(rec[f"steer.{corner}.steer"], ref["steer"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"steer.{corner}.camber"], ref["camber"], rtol=0, atol=1e-6 * DEG)
    np.testing.assert_allclose(rec[f"steer.{corner}.design_wc_x"], ref["wheel_center"][:, 0], rtol=0, atol=1e-9)
    assert np.abs(ref["steer"]).max() > 10.0 * DEG


def test_damper_length_is_the_coilover_length(sedan, vehicle):
    """The damper is the coilover: its length output is the distance of its mounts, the spring's length; at
    design the file's points give it."""
    hp = vehicle["front"]["hardpoints"]
    design = np.linalg.norm(np.subtract(hp["spring_upper"], hp["spring_lower"])) * 1e-3
    for c in ("FL", "FR"):
        np.testing.assert_array_equal(sedan[f"bounce.{c}.damper_length"], sedan[f"bounce.{c}.spring_length"])
        i = int(np.argmin(np.abs(sedan[f"bounce.{c}.design_wc_z"] - hp["wheel_center"][2] * 1e-3)))
        assert sedan[f"bounce.{c}.damper_length"][i] == pytest.approx(design, abs=2e-3)
        assert np.ptp(sedan[f"bounce.{c}.damper_length"]) > 0.06  # ~0.5 of +-80 mm of travel


def test_coilover_on_the_upper_arm_carries_the_load(vehicle):
    """front.coilover_arm = upper_arm: the coilover's lower mount swings with the upper arm (its length
    changes with travel) and the car settles on it."""
    path = temp_vehicle({"front.coilover_arm": "upper_arm", "front.hardpoints.spring_lower": [-80.0, 620.0, 540.0],
                         "front.hardpoints.spring_upper": [-80.0, 560.0, 760.0], "front.spring.free_length_mm": 330.0,
                         "front.spring.rate_N_per_mm": 200.0, "front.bump_stop.length_mm": 150.0,
                         "front.rebound_stop.length_mm": 300.0}, base=SEDAN)
    rec = _sweeps(path)
    assert np.ptp(rec["bounce.FL.spring_length"]) > 0.02
    np.testing.assert_array_equal(rec["bounce.FL.damper_length"], rec["bounce.FL.spring_length"])


def _init_error(path: Path) -> str:
    log: list[str] = []
    with pytest.raises(FMICallException):
        FmuRun(vehicle_file=path, log=log)
    return "\n".join(log)


@pytest.mark.parametrize(("modify", "drop", "expected"), [
    # a MacPherson key the schema cannot refuse (optional): the template does
    ({"front.bushings.top_mount_axial_N_per_mm": 2000.0}, [],
     "key 'front.bushings.top_mount_axial_N_per_mm': a MacPhersonStrut key, not allowed for front.template DoubleWishbone"),
    # a MacPherson key the schema refuses by name, in the reader
    ({"front.hardpoints.strut_top": [-40.0, 560.0, 880.0]}, [],
     "key 'front.hardpoints.strut_top': not used when 'front.template' is 'DoubleWishbone'"),
    # the double wishbone's lower arm is an A-arm
    ({"front.lower_arm": "two_link", "front.hardpoints.front_link_outer": [0.0, 770.0, 110.0],
      "front.hardpoints.rear_link_outer": [-40.0, 770.0, 110.0]}, ["front.hardpoints.lca_outer"], "key 'front.lower_arm'"),
    # the upper ball joint on the upper arm's own pivot axis
    ({"front.hardpoints.uca_outer": [-175.0, 490.0, 537.5]}, [], "key 'front.hardpoints.uca_outer'"),
    # coincident upper pivots
    ({"front.hardpoints.uca_rear": [-100.0, 470.0, 535.0]}, [], "front.hardpoints.uca_rear"),
    # the tie rod's outer joint on the steering axis: nothing holds the upright's steer
    ({"front.hardpoints.tierod_outer": [-20.0, 732.5, 322.5]}, [], "key 'front.hardpoints.tierod_outer'"),
    # the coilover's arm mount on that arm's pivot axis
    ({"front.coilover_arm": "upper_arm", "front.hardpoints.spring_lower": [-175.0, 490.0, 537.5]}, [],
     "key 'front.hardpoints.spring_lower'"),
    # a double wishbone key missing
    ({}, ["front.uca_mass_kg"], "missing key 'front.uca_mass_kg'"),
])
def test_bad_double_wishbone_file_names_the_key(modify, drop, expected):
    message = _init_error(temp_vehicle(modify, drop, base=SEDAN))
    assert expected in message, message


@pytest.fixture(scope="module")
def asan_build(tmp_path_factory) -> Path:
    return sanitized_fmu(tmp_path_factory)


def test_cycles_under_sanitizers(asan_build, tmp_path):
    """tests/c/model_cycles.c on the double wishbone: 100 cycles of instantiate, settle (or refuse a bad
    sedan), set-up, steps through bounce, roll and steering, state replay and free, every tenth on the
    compliant sedan with force-deflection tables on every upper-arm bushing axis; AddressSanitizer and UBSan."""
    bad = temp_vehicle({"front.hardpoints.uca_rear": [-100.0, 470.0, 535.0]}, base=SEDAN)
    tables = {f"front.bushings.{b}.{axis}_curve": [[0, 0], [0.5, 400], [1, 1200], [3, 9000]]
              for b in ("uca_front", "uca_rear") for axis in ("axial", "radial", "torsional", "conical")}
    run_model_cycles(asan_build, tmp_path, bad, 100, temp_vehicle(tables, base=SEDAN))
