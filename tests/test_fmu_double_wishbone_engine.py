"""The compliant double wishbone sedan (vehicles/sedan_dw_front.json) through the engine: its compliance
matrix (Maxwell-Betti, positive definite, mirrored), the lateral and braking compliance tests against that
matrix (large loads over a loop against small steps at set-up), and the standard tests' metrics in the
ranges published for passenger cars (shared kc-reference section 4: front bump steer -2 to -10 deg/m,
aligning torque compliance 0.5 to 1.5 deg/kN.m)."""

from __future__ import annotations

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.metrics import standard_metrics
from tests.compliance_checks import (
    COMPLIANCE_TESTS,
    assert_matrix_symmetric_mirrored_positive,
    assert_test_matches_matrix,
    contact_patch_matrices,
)
from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH, ROOT

SEDAN = ROOT / "vehicles" / "sedan_dw_front.json"


@pytest.fixture(scope="module")
def rig():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH, vehicle=SEDAN, parameters={"solver_tolerance": 1e-9}) as r:
        yield r


@pytest.mark.parametrize("axle", ["F", "R"])
def test_matrix_is_symmetric_mirrored_and_positive(rig, axle):
    assert_matrix_symmetric_mirrored_positive(rig, axle)


@pytest.fixture(scope="module")
def patch(rig):
    """Contact-patch matrices: pads held in x (as the lateral test has them), and free (braking)."""
    return contact_patch_matrices(rig)


@pytest.mark.parametrize(("test_no", "name", "response", "load"), COMPLIANCE_TESTS)
def test_compliance_tests_match_the_matrix(rig, patch, test_no, name, response, load):
    assert_test_matches_matrix(rig, patch, test_no, name, response, load)


@pytest.mark.parametrize(("test_no", "metrics"), [
    ("4.1", ("bump steer", "bump camber", "wheel rate", "bump caster", "caster", "KPI")),
    ("5.1", ("roll stiffness", "roll camber", "roll steer")),
    ("7.1", ("steering ratio", "Ackermann")),
])
def test_standard_tests_give_the_metrics(rig, test_no, metrics):
    frame = standard_metrics(rig.run(CreateKCTest(test_no)))
    for name in metrics:
        rows = frame[(frame["metric"] == name) & frame["location"].isin(("FL", "FR", "F"))]
        assert len(rows) > 0, (name, sorted(set(frame["metric"])))
        values = rows["value"].to_numpy(dtype=float)
        assert np.all(np.isfinite(values)) and np.any(values != 0.0), (name, rows)


def test_bump_steer_in_the_published_ranges(rig):
    """Front -2 to -10 deg/m, rear 0 to +4 deg/m."""
    frame = standard_metrics(rig.run(CreateKCTest("4.1")))
    rows = frame[frame["metric"] == "bump steer"]
    print(rows[["location", "value", "unit"]].to_string())
    assert sorted(rows["location"]) == ["FL", "FR", "RL", "RR"]
    for _, row in rows.iterrows():
        per_m = row["value"] * {"deg/m": 1.0, "deg/mm": 1e3}[row["unit"]]
        low, high = (-10.0, -2.0) if row["location"].startswith("F") else (0.0, 4.0)
        assert low <= per_m <= high, row


def test_aligning_torque_compliance_in_the_published_range(rig):
    """The steered front, in phase, power assist on (the twist-beam rear, 0.25 deg/kN.m, is the compact car's
    beam scaled, as stiff in yaw as that car's)."""
    frame = standard_metrics(rig.run(CreateKCTest("3.1")))  # power assist on, as cars are tested
    rows = frame[frame["metric"].str.startswith("aligning torque toe") & frame["location"].isin(("FL", "FR"))]
    print(rows[["metric", "location", "value", "unit"]].to_string())
    assert len(rows) > 0, sorted(set(frame["metric"]))
    for _, row in rows.iterrows():
        per_knm = abs(row["value"]) * {"deg/kN.m": 1.0, "deg/kNm": 1.0, "deg/N.m": 1e3, "deg/100 N.m": 10.0}[row["unit"]]
        assert 0.5 <= per_knm <= 1.5, row


@pytest.mark.parametrize("kinematic", [False, True])
def test_every_workbook_test_runs_and_reports_what_the_macpherson_car_reports(kinematic):
    """Every test of the workbook (every rig mode it uses) on the sedan: the same metrics at the same
    locations as on the MacPherson compact car, finite where that car's are."""
    from kcengine.spec.workbook import _Sheet

    numbers = list(_Sheet(None).numbers)
    frames = {}
    for car, path in (("macpherson", None), ("double_wishbone", SEDAN)):
        with VirtualKCTestRig(FMU_PATH, vehicle=path, parameters={"kinematic": kinematic}) as rig:
            frames[car] = [standard_metrics(rig.run(CreateKCTest(n))) for n in numbers]
    for n, a, b in zip(numbers, frames["macpherson"], frames["double_wishbone"], strict=True):
        assert list(zip(a["metric"], a["location"])) == list(zip(b["metric"], b["location"])), n
        va, vb = a["value"].to_numpy(dtype=float), b["value"].to_numpy(dtype=float)
        np.testing.assert_array_equal(np.isfinite(va), np.isfinite(vb), err_msg=n)
