"""The rising and falling branches of an excitation (a hysteresis loop has both), for the metrics'
gradients and the correlation's loop widths.

A measured excitation carries noise, so a branch is not every run of samples in which x moves one
way (a noisy ramp would split into thousands): a turning point counts only once x has come back from
its running extreme by more than a threshold, a fraction of x's range. The simulation's excitation
has no such wiggles, and with the threshold at zero the branches are exactly its monotonic runs.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["TURN_FRACTION", "Branch", "branches"]

TURN_FRACTION = 0.02
"""A turning point counts when x comes back from its extreme by this fraction of x's range (noise below it is no turn)."""


class Branch(NamedTuple):
    """A run of samples ``start`` to ``stop`` (inclusive) in which x rises (``direction`` +1) or falls (-1)."""

    start: int
    stop: int
    direction: int


def branches(x: np.ndarray, turn_fraction: float = TURN_FRACTION) -> list[Branch]:
    """The rising and falling branches of x, turning points found with a threshold of ``turn_fraction``
    of x's range (non-finite samples are skipped: they never make a turn; flat steps join the run).
    Consecutive branches share their turning sample. Empty when x does not move beyond the threshold.

    The running extreme can only be reached at a local extreme of x, so the threshold rule runs over
    the local extremes alone (found vectorised): a loop over a few per cycle, not over every sample.
    """
    x = np.asarray(x, dtype=float)
    finite = np.flatnonzero(np.isfinite(x))
    if finite.size < 2:
        return []
    xf = x[finite]
    span = float(np.ptp(xf))
    if not span > 0:
        return []
    threshold = turn_fraction * span
    dx = np.sign(np.diff(xf))
    steps = np.flatnonzero(dx)
    direction_of = dx[steps]
    turns = steps[np.flatnonzero(direction_of[1:] != direction_of[:-1]) + 1]
    candidates = [*turns.tolist(), xf.size - 1]
    out: list[Branch] = []
    start = extreme = 0
    direction = 0
    for i in candidates:
        value = xf[i]
        if direction == 0:
            if abs(value - xf[start]) > threshold:
                direction = 1 if value > xf[start] else -1
                extreme = i
            continue
        if (value - xf[extreme]) * direction > 0:
            extreme = i
        elif (xf[extreme] - value) * direction > threshold:
            out.append(Branch(int(finite[start]), int(finite[extreme]), direction))
            start, direction = extreme, -direction
            extreme = i
    if direction != 0:
        out.append(Branch(int(finite[start]), int(finite[-1]), direction))
    return out
