"""Several tests chained in one run, with the state kept from one to the next."""

from __future__ import annotations

import numpy as np

from kcengine import CreateKCTest, VirtualKCTestRig, run_sequence


def test_bounce_then_roll_with_constant_axle_load_in_one_run():
    tests = [CreateKCTest("4.1").replace(cycle_time=6.0), CreateKCTest("5.1").replace(cycle_time=6.0)]
    with VirtualKCTestRig() as rig:
        chain = run_sequence(rig, tests)
        alone = rig.run(tests[0])
    assert chain.metadata["sequence"] == ["4.1", "5.1"]
    assert {"setup", "4.1 bounce", "5.1 roll"} <= set(chain.phases)
    # One set-up: the roll is controlled against the references stored before the bounce.
    fz = {c: chain.get_channel(f"{c} Fz") for c in ("FL", "FR", "RL", "RR")}
    ref = {c: chain.setup_offsets.get(f"{c} Fz") or chain.get_channel(f"{c} Fz setup")[-1] for c in fz}
    roll = chain.phase_mask("5.1 roll")
    front = (fz["FL"] + fz["FR"])[roll] / (ref["FL"] + ref["FR"])
    assert np.max(np.abs(front - 1)) < 0.005
    # The chain's bounce equals the bounce run alone (same set-up, same inputs).
    bounce = chain.phase_mask("4.1 bounce")
    np.testing.assert_allclose(chain.get_channel("FL toe")[bounce],
                               alone.get_channel("FL toe")[alone.phase_mask("bounce")], atol=1e-9)
    # State carries over: no jump where the tests meet.
    toe = chain.get_channel("FL toe")
    assert np.max(np.abs(np.diff(toe))) < 0.05
