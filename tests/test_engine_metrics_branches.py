"""kcengine.analysis.metrics._branches (vectorised) against the plain loop over the samples it replaced."""

from __future__ import annotations

import numpy as np

from kcengine.analysis.metrics import _branches


def _loop(x: np.ndarray) -> list[tuple[int, int, int]]:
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


def test_branches_equal_the_loop_on_flat_steps_turns_and_edges():
    rng = np.random.default_rng(7)
    for n in range(40):
        for _ in range(40):
            x = np.round(rng.normal(size=n))  # many flat steps and turns
            assert _branches(x) == _loop(x)
    assert _branches(np.zeros(5)) == [] and _branches(np.array([1.0])) == []
    x = np.sin(np.linspace(0.0, 20.0, 4521))  # a sweep up and down, as a compliance test's load
    assert _branches(x) == _loop(x) and len(_branches(x)) == 7
    assert all(isinstance(v, int) for run in _branches(x) for v in run)
