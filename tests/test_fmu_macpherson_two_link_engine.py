"""The compliant two-link car (vehicles/compact_car_two_link.json) through the engine: its compliance
matrix (Maxwell-Betti, positive definite, mirrored), the lateral and braking compliance tests against
that matrix (the tests sweep large loads over a loop and fit the gradient, the matrix takes small steps
at set-up: two ways to the same tangent), and the standard bounce, roll and steering tests giving the
metrics that every template has."""

from __future__ import annotations

import math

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

TWO_LINK = ROOT / "vehicles" / "compact_car_two_link.json"


@pytest.fixture(scope="module")
def rig():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH, vehicle=TWO_LINK, parameters={"solver_tolerance": 1e-9}) as r:
        yield r


def test_front_matrix_is_symmetric_mirrored_and_positive(rig):
    assert_matrix_symmetric_mirrored_positive(rig, "F")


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
    if test_no == "4.1":
        fl, fr = _metric_pair(frame, "bump steer")
        assert fl == pytest.approx(fr, rel=1e-3) and math.isfinite(fl)


def _metric_pair(frame, name: str) -> tuple[float, float]:
    rows = frame[frame["metric"] == name].set_index("location")["value"]
    return float(rows["FL"]), float(rows["FR"])


@pytest.mark.parametrize("kinematic", [False, True])
def test_every_workbook_test_runs_and_reports_what_the_a_arm_car_reports(kinematic):
    """Every test of the workbook (every rig mode it uses) on the two-link car: the same metrics at the
    same locations as on the A-arm car, finite where the A-arm car's are (a test that does not load a
    corner leaves that metric NaN on both), and not all equal to the A-arm's."""
    from kcengine.spec.workbook import _Sheet

    numbers = list(_Sheet(None).numbers)
    frames = {}
    for car in ("a_arm", "two_link"):
        with VirtualKCTestRig(FMU_PATH, vehicle=TWO_LINK if car == "two_link" else None,
                              parameters={"kinematic": kinematic}) as rig:
            frames[car] = [standard_metrics(rig.run(CreateKCTest(n))) for n in numbers]
    differ = 0
    for n, a, b in zip(numbers, frames["a_arm"], frames["two_link"], strict=True):
        assert list(zip(a["metric"], a["location"])) == list(zip(b["metric"], b["location"])), n
        va, vb = a["value"].to_numpy(dtype=float), b["value"].to_numpy(dtype=float)
        np.testing.assert_array_equal(np.isfinite(va), np.isfinite(vb), err_msg=n)
        finite = np.isfinite(va)
        differ += int(np.any(np.abs(va[finite] - vb[finite]) > 1e-6 * np.abs(va[finite]).max(initial=1.0)))
    assert differ > len(numbers) // 2
