"""The solid-axle pickups (vehicles/pickup_solid_axle.json, triangulated; pickup_solid_axle_panhard.json,
with Chrono's Panhard rod) through the engine: the rear compliance matrix (Maxwell-Betti, positive definite,
mirrored where the axle is), the lateral and braking compliance tests against that matrix (large loads over
a loop fitted, against small steps at set-up), a stiffer Panhard bushing giving less lateral compliance, every
workbook test reporting the metrics every template reports, the rear metrics a solid axle gives, and the
picture of the axle."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import standard_metrics
from kcengine.plan.standard import bounce_schedule, roll_schedule
from kcengine.view import car_geometry
from tests.compliance_checks import (
    assert_test_matches_matrix,
    contact_patch_matrices,
    metric,
)
from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH, ROOT, temp_vehicle

PICKUP = ROOT / "vehicles" / "pickup_solid_axle.json"
PANHARD = ROOT / "vehicles" / "pickup_solid_axle_panhard.json"
REAR_COMPLIANCE_TESTS = [
    ("1.1", "lateral force toe (in phase)", "toe", "Fy", "in phase"),
    ("1.1", "lateral force camber (in phase)", "camber", "Fy", "in phase"),
    # a rigid axle: braking forces alike at both wheels steer neither, opposite ones yaw the axle
    ("2.2", "braking force toe (anti phase)", "toe", "Fx", "anti phase"),
]


@pytest.fixture(scope="module")
def rig():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH, vehicle=PICKUP, parameters={"solver_tolerance": 1e-9}) as r:
        yield r


def assert_rigid_axle_matrix(cm, wheel_centres: np.ndarray) -> None:
    """A rigid axle's 12 x 12 wheel-centre compliance matrix: symmetric (Maxwell-Betti); each wheel's 6 x 6
    block positive definite; the whole only semi-definite, of rank 6, because the right wheel moves with the
    left as one body: its rows are the left's carried over, dx_R = dx_L + theta x (p_R - p_L), theta_R =
    theta_L (closed form, with the wheel centres ``wheel_centres`` (2 x 3, m) at set-up)."""
    assert cm.asymmetry < 1e-6
    c = cm.si()
    scale = np.abs(c).max()
    for block in (c[:6, :6], c[6:, 6:]):
        assert np.all(np.linalg.eigvalsh(0.5 * (block + block.T)) > 1e-6 * scale)
    eig = np.linalg.eigvalsh(0.5 * (c + c.T))
    assert eig.min() > -1e-6 * scale and np.sum(eig > 1e-6 * scale) == 6
    r = wheel_centres[1] - wheel_centres[0]
    cross = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    carry = np.block([[np.eye(3), -cross], [np.zeros((3, 3)), np.eye(3)]])
    np.testing.assert_allclose(c[6:, :], carry @ c[:6, :], rtol=0, atol=1e-4 * scale)


def test_rear_matrix_is_the_rigid_axles_symmetric_and_mirrored(rig):
    """The wheel-centre matrix of the triangulated axle: the rigid-axle checks, and the right wheel's block
    the left's mirrored (y, roll and yaw change sign)."""
    cm = compliance_matrix(rig, "R")
    vehicle = json.loads(PICKUP.read_text())
    wc = np.array(vehicle["rear"]["hardpoints"]["wheel_center"]) * 1e-3
    assert_rigid_axle_matrix(cm, np.array([wc, wc * [1.0, -1.0, 1.0]]))
    c = cm.si()
    m = np.diag([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(c[6:, 6:], m @ c[:6, :6] @ m, atol=1e-6 * np.abs(c).max())


@pytest.fixture(scope="module")
def patch(rig):
    """Contact-patch matrices loaded as the tests load the pads: held in x (the lateral test 1.1: key True)
    and held in y (the braking test 2.2: key False; a yawing axle moves its pads sideways)."""
    held_y = {f"{c}.pad_y_mode": 1 for c in ("FL", "FR", "RL", "RR")}
    return {True: contact_patch_matrices(rig, "R")[True],
            False: compliance_matrix(rig, "R", at="contact patch", inputs=held_y).derived()
            .set_index(["corner", "response", "load"])}


@pytest.mark.parametrize(("test_no", "name", "response", "load", "phase"), REAR_COMPLIANCE_TESTS)
def test_rear_compliance_tests_match_the_matrix(rig, patch, test_no, name, response, load, phase):
    assert_test_matches_matrix(rig, patch, test_no, name, response, load, axle="R", phase=phase)


def _panhard_car(radial_scale: float):
    key = "rear.solid_axle.bushings.panhard.radial_N_per_mm"
    base = 10000.0
    return temp_vehicle({key: base * radial_scale}, base=PANHARD)


def test_panhard_car_matrix_is_a_rigid_axles():
    """One rod on one side: the matrix is not mirrored left to right, but it is a rigid axle's."""
    vehicle = json.loads(PANHARD.read_text())
    wc = np.array(vehicle["rear"]["hardpoints"]["wheel_center"]) * 1e-3
    with VirtualKCTestRig(FMU_PATH, vehicle=PANHARD, parameters={"solver_tolerance": 1e-9}) as r:
        assert_rigid_axle_matrix(compliance_matrix(r, "R"), np.array([wc, wc * [1.0, -1.0, 1.0]]))


def test_stiffer_panhard_bushing_reduces_the_lateral_compliance():
    """The lateral force test on the Panhard car, its rod's bushings (radial: along the rod) at the file's
    rate and ten times it: less lateral compliance at both wheel centres with the stiffer one."""
    values = {}
    for scale in (1.0, 10.0):
        with VirtualKCTestRig(FMU_PATH, vehicle=_panhard_car(scale)) as r:
            frame = standard_metrics(r.run(CreateKCTest("1.1")))
        values[scale] = [metric(frame, "lateral compliance (in phase)", c) for c in ("RL", "RR")]
    for soft, stiff in zip(values[1.0], values[10.0], strict=True):
        assert 0.0 < stiff < 0.95 * soft, values


def _workbook_metrics(vehicle, kinematic: bool) -> list:
    from kcengine.spec.workbook import _Sheet

    with VirtualKCTestRig(FMU_PATH, vehicle=vehicle, parameters={"kinematic": kinematic}) as r:
        return [standard_metrics(r.run(CreateKCTest(n))) for n in _Sheet(None).numbers]


@pytest.mark.parametrize(("vehicle", "kinematic"), [(PICKUP, True), (PICKUP, False), (PANHARD, False)])
def test_every_workbook_test_runs_and_reports_what_the_twist_beam_car_reports(vehicle, kinematic):
    """Every test of the workbook (every rig mode it uses) on the pickup: the same metrics at the same
    locations as on the compact car (one channel table, no template branches), rear ones included."""
    ours, compact = _workbook_metrics(vehicle, kinematic), _workbook_metrics(None, kinematic)
    rear = 0
    for a, b in zip(ours, compact, strict=True):
        assert list(zip(a["metric"], a["location"])) == list(zip(b["metric"], b["location"]))
        rows = a[a["location"].isin(("RL", "RR", "R"))]
        rear += int(np.isfinite(rows["value"].to_numpy(dtype=float)).sum())
    assert rear > 100


@pytest.mark.parametrize("kinematic", [True, False])
def test_rear_metrics_read_as_a_solid_axle(kinematic):
    """Bounce and roll: no bump steer or camber and no track change (the axle moves as one), rear bump steer
    in kc-reference section 4's 0 to +4 deg/m; in roll the wheels keep to the pads, so camber to the body
    follows the body's roll (about 90 %: the tyres' give), a roll steer from the converging links, and the
    force-based roll centre near the axle's height (the links' lateral reaction)."""
    frames = {}
    with VirtualKCTestRig(FMU_PATH, vehicle=PICKUP, parameters={"kinematic": kinematic}) as r:
        for test in ("4.1", "5.1", "1.1"):
            frames[test] = standard_metrics(r.run(CreateKCTest(test)))
    for c in ("RL", "RR"):
        assert -0.01 < metric(frames["4.1"], "bump steer", c) < 4.0
        assert abs(metric(frames["4.1"], "bump camber", c)) < 0.01
        assert abs(metric(frames["4.1"], "track change", c)) < 0.01
        assert abs(metric(frames["5.1"], "roll camber", c)) == pytest.approx(0.9, abs=0.05)
        assert 0.005 < abs(metric(frames["5.1"], "roll steer", c)) < 0.05
    assert 250.0 < metric(frames["1.1"], "force roll centre height", "R") < 400.0


def _lengths(result, pairs) -> np.ndarray:
    return np.array([[np.linalg.norm(car_geometry(result, k).hardpoints[a] - car_geometry(result, k).hardpoints[b])
                      for a, b in pairs] for k in range(len(result))])


def test_the_picture_draws_the_axle_on_its_links():
    """The kinematic pickup through a roll: the axle tube between the wheel-centre channels' points, its four
    links keeping their file lengths (the axle's pose, both rear carriers', applied to the file's points),
    the axle rolling."""
    with VirtualKCTestRig(FMU_PATH, vehicle=PICKUP, parameters={"kinematic": True}) as r:
        result = r.run(roll_schedule(amplitude_rad=math.radians(3.0), period_s=4.0, sample_rate=10.0), geometry=True)
    names = {p.name for p in car_geometry(result).parts}
    assert {"rear axle", "RL lower link", "RR upper link", "RL spring"} <= names
    assert "RL trailing arm" not in names
    sa = result.vehicle_data["rear"]["solid_axle"]
    pairs = [(f"{c}.{n}_body@body", f"{c}.{n}_axle@trailing_arm_{c}") for c in ("RL", "RR")
             for n in ("lower_link", "upper_link")]
    design = [np.linalg.norm(np.subtract(sa[f"{n}_body"], sa[f"{n}_axle"])) for _ in ("RL", "RR")
              for n in ("lower_link", "upper_link")]
    lengths = _lengths(result, pairs)
    np.testing.assert_allclose(lengths, np.broadcast_to(design, lengths.shape), rtol=0, atol=1e-5)
    wc = np.array([[car_geometry(result, k).wheel_centres[c] for c in ("RL", "RR")] for k in range(len(result))])
    travel = result.get_channel("RL wheel travel") - result.get_channel("RR wheel travel")
    assert np.ptp(travel) > 30.0
    # the picture's wheel centres move as the channels do
    np.testing.assert_allclose(wc[:, 0, 2] - wc[:, 1, 2] - (wc[0, 0, 2] - wc[0, 1, 2]), travel - travel[0], atol=1e-6)


def test_bounce_runs_through_the_engine_on_the_kinematic_pickup():
    """The kinematic triangulated axle bounces through the engine (a rig test, not the FMU harness)."""
    with VirtualKCTestRig(FMU_PATH, vehicle=PICKUP, parameters={"kinematic": True}) as r:
        result = r.run(bounce_schedule(amplitude_m=0.04, period_s=4.0, sample_rate=10.0))
    assert np.ptp(result.get_channel("RL wheel travel")) > 60.0
