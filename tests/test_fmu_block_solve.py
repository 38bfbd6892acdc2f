"""The model step's shortcuts (issue 9) against what they replace, under AddressSanitizer and UBSan.

- tests/c/test_block_solve.c: the solver's decoupled blocks of the tangent (connected components of its
  pattern) and their inverses against a plain dense Gaussian elimination coded in the test, on the compliant
  and kinematic example's tangents with the table released and held and with the bar's drop links and the
  tie rods disconnected; a per-corner block structure assumed while the bar and the rack couple the corners
  gives a solve far from the reference.
- tests/c/test_step_kernels.c: the bushing's deflection with the same axes in both bodies against its
  definition, the memo of its axes bit for bit against a fresh element, kc_atan2 and kc_asin against libm.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from tests.fmu_harness import VEHICLE
from tests.test_fmu_solver import _build, _run


def test_block_solve_agrees_with_a_dense_reference_on_the_vehicle_tangents(tmp_path: Path) -> None:
    """Blocks as the pattern has them (front and rear axle apart only with the table held, the front corners
    apart only with both the drop links and the tie rods off); their solve equals the dense one."""
    resources = tmp_path / "resources"
    resources.mkdir()
    shutil.copy(VEHICLE, resources / "vehicle.json")
    res = _run(_build(tmp_path, "test_block_solve.c"), resources)
    assert res.returncode == 0, res.stdout[-3000:]
    assert re.search(r"^blocks: \d+ checks, 0 failed$", res.stdout, re.MULTILINE), res.stdout[-3000:]


def test_step_kernels_match_what_they_replace(tmp_path: Path) -> None:
    """The bushing's one-product deflection, its memo of the axes, and the small-angle atan2 and asin."""
    res = _run(_build(tmp_path, "test_step_kernels.c"))
    assert res.returncode == 0, res.stdout[-3000:]
    assert re.search(r"^kernels: \d+ checks, 0 failed$", res.stdout, re.MULTILINE), res.stdout[-3000:]
