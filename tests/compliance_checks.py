"""Checks of a template's compliant car shared by its tests: the axle compliance matrix symmetric,
mirrored left to right and positive definite, and the lateral and braking compliance tests against the
contact-patch matrix (tests/test_fmu_double_wishbone_engine.py, tests/test_fmu_macpherson_two_link_engine.py)."""

from __future__ import annotations

import numpy as np
import pytest

from kcengine import CreateKCTest
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import standard_metrics

PADS_HELD_IN_X = {f"{c}.pad_x_mode": 1 for c in ("FL", "FR", "RL", "RR")}
"""The pads held in x, as the lateral-force test has them."""

COMPLIANCE_TESTS = [
    ("1.1", "lateral force toe (in phase)", "toe", "Fy"),
    ("1.1", "lateral force camber (in phase)", "camber", "Fy"),
    ("2.1", "braking force toe (in phase)", "toe", "Fx"),
]
"""(test, metric, response, load): the compliance tests a front's matrix predicts."""


def metric(frame, name: str, corner: str) -> float:
    """One metric's value from a metrics table (``standard_metrics``)."""
    return float(frame[(frame["metric"] == name) & (frame["location"] == corner)]["value"].iloc[0])


def assert_matrix_symmetric_mirrored_positive(rig, axle: str) -> None:
    """The axle's compliance matrix: symmetric to 1e-6, positive definite, the right corner the left
    one mirrored (y, roll and yaw change sign)."""
    cm = compliance_matrix(rig, axle)
    assert cm.asymmetry < 1e-6
    c = cm.si()
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)
    m = np.diag([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(c[6:, 6:], m @ c[:6, :6] @ m, atol=1e-6 * np.abs(c).max())


def contact_patch_matrices(rig, axle: str = "F") -> dict[bool, object]:
    """The axle's contact-patch matrices, pads held in x (True: as the lateral test) and free (False)."""
    return {held: compliance_matrix(rig, axle, at="contact patch", inputs=PADS_HELD_IN_X if held else None)
            .derived().set_index(["corner", "response", "load"]) for held in (True, False)}


def assert_test_matches_matrix(rig, patch, test_no: str, name: str, response: str, load: str, axle: str = "F",
                               phase: str = "in phase") -> None:
    """The test's compliance metric (``phase``: in or anti phase) at both corners of the axle within 5 % of
    the matrix's (anti phase: the right corner's metric is per its own load, the negative one)."""
    frame = standard_metrics(rig.run(CreateKCTest(test_no).replace(power_assist=False)))
    for corner in (f"{axle}L", f"{axle}R"):
        sign = -1.0 if phase == "anti phase" and corner.endswith("R") else 1.0
        value = sign * patch[load == "Fy"].loc[(corner, response, load), phase]
        assert abs(value) > 1e-3
        assert metric(frame, name, corner) == pytest.approx(value, rel=0.05), corner
