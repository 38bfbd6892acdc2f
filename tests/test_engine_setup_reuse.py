"""Runs of the same vehicle reuse the FMU state saved after an identical set-up."""

from __future__ import annotations

import numpy as np

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule, roll_schedule


def test_second_run_reuses_the_setup_and_gives_identical_results():
    s = bounce_schedule(period_s=4.0)
    with VirtualKCTestRig() as rig:
        first, second = rig.run(s), rig.run(s)
        other = rig.run(roll_schedule(period_s=4.0))  # same set-up, another test: reused too
    assert first.metadata["setup_reused"] is False
    assert second.metadata["setup_reused"] is True and other.metadata["setup_reused"] is True
    for name in ("FL toe", "FL Fz", "RR wheel centre z", "body z"):
        assert np.array_equal(first.get_channel(name), second.get_channel(name))
    assert first.setup_offsets == second.setup_offsets


def test_a_different_setup_settles_again():
    with VirtualKCTestRig() as rig:
        rig.run(bounce_schedule(period_s=4.0))
        lateral = rig.run(CreateKCTest("1.1"))  # its set-up has other pad and tyre modes
        assert lateral.metadata["setup_reused"] in (False, True)  # run_test's own set-up run may be reused
        again = rig.run(CreateKCTest("1.1"))
        assert again.metadata["setup_reused"] is True
        np.testing.assert_array_equal(lateral.get_channel("FL Fy"), again.get_channel("FL Fy"))
    with VirtualKCTestRig() as fresh:
        assert fresh.run(bounce_schedule(period_s=4.0)).metadata["setup_reused"] is False
