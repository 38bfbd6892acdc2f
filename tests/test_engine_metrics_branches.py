"""kcengine.analysis.branches.branches (over the local extremes, vectorised) against plain loops over
every sample: the monotonic runs (no threshold) and the threshold rule (noise makes no turn)."""

from __future__ import annotations

import numpy as np

from kcengine.analysis.branches import branches


def _runs(x: np.ndarray) -> list[tuple[int, int, int]]:
    """The runs, one sample at a time: a run ends where the next non-flat step turns."""
    if x.size < 2:
        return []
    runs, start, direction = [], 0, 0
    for i, d in enumerate(np.sign(np.diff(x))):
        if d == 0:
            continue
        if direction == 0:
            direction = int(d)
        elif d != direction:
            runs.append((start, i, direction))
            start, direction = i, int(d)
    if direction != 0:
        runs.append((start, x.size - 1, direction))
    return runs


def _threshold_loop(x: np.ndarray, fraction: float) -> list[tuple[int, int, int]]:
    """The threshold rule sample by sample: a turn once x is back from its running extreme by more
    than ``fraction`` of its range (on data without flat steps, where the first and last sample of
    a plateau cannot differ)."""
    threshold = fraction * float(np.ptp(x))
    out, start, extreme, direction = [], 0, 0, 0
    for i in range(1, x.size):
        if direction == 0:
            if abs(x[i] - x[start]) > threshold:
                direction, extreme = (1 if x[i] > x[start] else -1), i
            continue
        if (x[i] - x[extreme]) * direction > 0:
            extreme = i
        elif (x[extreme] - x[i]) * direction > threshold:
            out.append((start, extreme, direction))
            start, direction, extreme = extreme, -direction, i
    if direction != 0:
        out.append((start, x.size - 1, direction))
    return out


def test_without_threshold_the_branches_are_the_monotonic_runs():
    rng = np.random.default_rng(7)
    for n in range(40):
        for _ in range(40):
            x = np.round(rng.normal(size=n))  # many flat steps and turns
            assert branches(x, 0.0) == _runs(x)
    assert branches(np.zeros(5)) == [] and branches(np.array([1.0])) == []
    x = np.sin(np.linspace(0.0, 20.0, 4521))  # a sweep up and down, as a compliance test's load
    assert branches(x) == _runs(x) and len(branches(x)) == 7
    assert all(isinstance(v, int) for run in branches(x) for v in run)


def test_the_threshold_rule_equals_the_loop_over_every_sample():
    rng = np.random.default_rng(11)
    for _ in range(200):
        n = int(rng.integers(2, 2000))
        x = np.sin(np.linspace(0.0, rng.uniform(2, 40), n)) * rng.uniform(0.1, 10) + rng.normal(0, rng.choice([1e-3, 0.05, 0.3]), n)
        for fraction in (0.0, 0.02, 0.1):
            assert branches(x, fraction) == _threshold_loop(x, fraction)


def test_noise_on_a_sweep_makes_no_turns():
    t = np.linspace(0.0, 20.0, 4521)
    x = np.sin(t) + np.random.default_rng(3).normal(0, 0.003, t.size)  # 0.15 % of the range
    assert len(branches(x, 0.0)) > 1000  # every wiggle a run: what a metric must not fit on
    found = branches(x)
    assert len(found) == 7
    clean = branches(np.sin(t))
    assert all(abs(a.stop - b.stop) < 60 for a, b in zip(found, clean, strict=True))  # turns within the noise's reach


def test_a_noisy_measurement_leaves_out_its_virgin_branch_as_the_simulation_does():
    # Two load cycles from set-up (0): the first branch 0 -> +A is the virgin curve, left out of the
    # gradient when later branches cover the window both ways. Noise of 0.2 % must not change that.
    from kcengine.analysis.metrics import _keep_from, linear_gradient

    t = np.linspace(0.0, 2.0, 4001)
    x = np.sin(2 * np.pi * t)
    rng = np.random.default_rng(5)
    noisy = x + rng.normal(0, 0.002, t.size)
    y = 2.0 * noisy + 0.1 * np.sign(np.gradient(x))  # slope 2 with a hysteresis of +-0.1
    y[: 500] = 5.0 * noisy[: 500]  # the virgin curve: another slope
    clean_keep = _keep_from(x, (-0.5, 0.5))
    keep = _keep_from(noisy, (-0.5, 0.5))
    assert clean_keep == 500 and abs(keep - clean_keep) < 40
    slope = linear_gradient(noisy[keep:], y[keep:], (-0.5, 0.5)).slope
    assert abs(slope - 2.0) < 0.02
