"""kcengine.analysis.compliance: the axle compliance matrix through the engine, against Maxwell-Betti, the
left-right mirror, and the compliance metrics of the workbook's tests (lateral-force steer of 1.1 and
1.2 and aligning-torque steer of 3.1, which sweep large loads over a loop and fit the gradient: the
matrix takes small steps at set-up, an independent way to the same tangent)."""

from __future__ import annotations

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import standard_metrics
from kcengine.errors import KcrigError
from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH

PADS_HELD_IN_X = {f"{c}.pad_x_mode": 1 for c in ("FL", "FR", "RL", "RR")}


@pytest.fixture(scope="module")
def rig():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH, parameters={"solver_tolerance": 1e-9}) as r:
        yield r


@pytest.mark.parametrize("axle", ["F", "R"])
def test_wheel_centre_matrix_is_symmetric_mirrored_and_positive(rig, axle):
    cm = compliance_matrix(rig, axle)
    assert cm.matrix.shape == (12, 12)
    assert cm.asymmetry < 1e-6
    c = cm.si()
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)
    m = np.diag([1, -1, 1, -1, 1, -1])  # y -> -y: y and the x, z rotations flip
    np.testing.assert_allclose(c[6:, 6:], m @ c[:6, :6] @ m, atol=1e-6 * np.abs(c).max())
    assert cm.units.loc[(cm.matrix.index[0]), (cm.matrix.columns[0])] == "mm/kN"
    assert cm.units.loc[(cm.matrix.index[-1]), (cm.matrix.columns[-1])] == "deg/kN.m"


def test_symmetric_also_when_inputs_have_moved_the_wheels_from_set_up(rig):
    """Vertical-only tyres switched on after set-up release the tyres' lean moments, so the wheels lean
    away from their set-up pose before the loads: the rotations must be taken between the loaded states
    (the rotation channels are log maps from set-up), or the matrix would lose its symmetry."""
    cm = compliance_matrix(rig, "R", inputs={"tyre_mode": 1})
    assert cm.asymmetry < 1e-6


def _metric(result, name: str, corner: str) -> float:
    frame = standard_metrics(result)
    return float(frame[(frame["metric"] == name) & (frame["location"] == corner)]["value"].iloc[0])


@pytest.fixture(scope="module")
def patch(rig):
    return compliance_matrix(rig, "F", at="contact patch", inputs=PADS_HELD_IN_X).derived().set_index(
        ["corner", "response", "load"])


@pytest.mark.parametrize(("test_no", "metric", "load", "column"), [
    ("1.1", "lateral force toe (in phase)", "Fy", "in phase"),
    ("1.1", "lateral force camber (in phase)", "Fy", "in phase"),
    ("1.2", "lateral force toe (anti phase)", "Fy", "anti phase"),
])
def test_lateral_force_steer_matches_the_workbook_test(rig, patch, test_no, metric, load, column):
    test = CreateKCTest(test_no)
    test = test.replace(power_assist=False)  # as the matrix has it: the assist is an actuator
    result = rig.run(test)
    response = "toe" if "toe" in metric else "camber"
    for corner in ("FL", "FR"):
        value = patch.loc[(corner, response, load), column]
        if column == "anti phase" and corner == "FR":
            value = -value  # anti phase: the right wheel's load is the mirror image
        assert abs(value) > 1e-3
        assert _metric(result, metric, corner) == pytest.approx(value, rel=0.05), corner


def test_bad_arguments_are_refused(rig):
    with pytest.raises(KcrigError, match="axle"):
        compliance_matrix(rig, "M")
    with pytest.raises(KcrigError, match="at must be"):
        compliance_matrix(rig, at="hub")
    with pytest.raises(KcrigError, match="wheel-centre matrix"):
        _ = compliance_matrix(rig, "F", at="contact patch").asymmetry


def test_aligning_torque_steer_matches_the_workbook_test(rig):
    """3.1 holds the pads in x and y and loads them in yaw: the same pads for the matrix."""
    held = PADS_HELD_IN_X | {f"{c}.pad_y_mode": 1 for c in ("FL", "FR", "RL", "RR")}
    derived = compliance_matrix(rig, "F", at="contact patch", inputs=held).derived().set_index(
        ["corner", "response", "load"])
    test = CreateKCTest("3.1")
    test = test.replace(power_assist=False)
    result = rig.run(test)
    frame = standard_metrics(result)
    names = [m for m in frame["metric"].unique() if m.startswith("aligning torque toe") and "in phase" in m]
    assert names, frame["metric"].unique()
    for corner in ("FL", "FR"):
        value = derived.loc[(corner, "toe", "Mz"), "in phase"]
        got = float(frame[(frame["metric"] == names[0]) & (frame["location"] == corner)]["value"].iloc[0])
        unit = frame[(frame["metric"] == names[0])]["unit"].iloc[0]
        scale = {"deg/kN.m": 1.0, "deg/100N.m": 0.1, "deg/100 N.m": 0.1}[unit]
        assert got == pytest.approx(value * scale, rel=0.05), corner


def test_cli_writes_the_matrix_as_one_row_per_entry(tmp_path):
    import csv
    import subprocess
    import sys

    out = tmp_path / "cm.csv"
    proc = subprocess.run([sys.executable, "-m", "kcengine", "compliance", "--fmu", str(FMU_PATH), "--out", str(out)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "asymmetry" in proc.stdout and "in phase" in proc.stdout
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 144
    entry = {(r["corner"], r["response"], r["load corner"], r["load"]): (float(r["value"]), r["unit"]) for r in rows}
    # Maxwell-Betti in the file itself: lateral displacement per vertical load = vertical per lateral.
    assert entry["FL", "y", "FL", "Fz"][0] == pytest.approx(entry["FL", "z", "FL", "Fy"][0], rel=1e-4)
    assert entry["FL", "rz", "FR", "Mz"][1] == "deg/kN.m"


def test_rotation_vectors_and_matrices_agree_with_scipy():
    """The numpy rotation helpers that replaced scipy's Rotation (a second of import time) against
    scipy itself, at small, moderate and near-pi angles, and the rotation between two poses as the
    compliance matrix forms it."""
    from scipy.spatial.transform import Rotation

    from kcengine.analysis.compliance import rotation_matrix, rotation_vector

    rng = np.random.default_rng(12)
    for angle in (0.0, 1e-12, 1e-7, 1e-3, 0.3, 2.0, 3.0, np.pi - 1e-6):
        for _ in range(40):
            axis = rng.standard_normal(3)
            a = axis / np.linalg.norm(axis) * angle
            b = rng.standard_normal(3) * min(angle, 0.5)
            np.testing.assert_allclose(rotation_matrix(a), Rotation.from_rotvec(a).as_matrix(), rtol=0, atol=1e-15)
            relative = rotation_matrix(a) @ rotation_matrix(b).T
            expected = (Rotation.from_rotvec(a) * Rotation.from_rotvec(b).inv()).as_rotvec()
            np.testing.assert_allclose(rotation_vector(relative), expected, rtol=1e-9, atol=1e-15)
    assert np.array_equal(rotation_vector(np.eye(3)), np.zeros(3))
