"""Hysteresis loops of measured and simulated curves: their branches and their width at set-up.

A measured excitation carries noise: its branches are :func:`kcengine.analysis.branches.branches`'
(a turning point counts only once x has come back from its running extreme by more than a fraction
of x's range), the same as the metrics'. The loops are not assumed symmetric: the rising and the falling
branches are evaluated apart, each by a local fit of y on x (a parabola) around the set-up position,
so a loop whose centre moves, or whose branches curve differently, gives the width it has there.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..analysis.branches import TURN_FRACTION, Branch, branches

__all__ = ["Branch", "LoopWidth", "branches", "hysteresis_width", "keep_from"]

LOCAL_FRACTION = 0.05
"""The local fit at x0 (a parabola) uses the samples within this fraction of x's range either side of x0."""


def keep_from(x: np.ndarray, runs: list[Branch], span: tuple[float, float] = (0.0, 0.0),
              tolerance: float = 0.0) -> int:
    """The first sample to use: after the first branch (the virgin curve from set-up to the first turning
    point) when the branches after it still cover ``span`` of x both ways (within ``tolerance``: a last
    return to set-up that noise leaves a hair short still counts), else 0. With ``span`` the set-up
    position (x0, x0) this serves a loop's width there; with a fit window it is the metrics' rule
    (:func:`kcengine.analysis.metrics._keep_from`) on branches that noise does not split."""
    if len(runs) < 2:
        return 0
    later = {b.direction for b in runs[1:] if _covers(x, b, span, tolerance)}
    return runs[0].stop if later == {1, -1} else 0


def _covers(x: np.ndarray, branch: Branch, span: tuple[float, float], tolerance: float) -> bool:
    seg = x[branch.start : branch.stop + 1]
    return bool(np.nanmin(seg) - tolerance <= span[0] and span[1] <= np.nanmax(seg) + tolerance)


class LoopWidth(NamedTuple):
    """The loop at ``x0``: ``width`` = half the vertical distance between the rising and the falling
    branch (>= 0; NaN when either branch does not reach x0), ``rising`` and ``falling`` the mean values of
    each branch direction there, and how many branches of each direction were averaged."""

    width: float
    rising: float
    falling: float
    n_rising: int
    n_falling: int


def _value_at(x: np.ndarray, y: np.ndarray, x0: float, half: float) -> float:
    """y at x0 from a parabola fitted to the samples within ``half`` of x0 (a line with 3 samples or
    fewer; NaN with fewer than 2): a branch's curvature then biases neither a branch that crosses x0 nor
    one that ends there (the last return to set-up, seen from one side)."""
    near = np.isfinite(x) & np.isfinite(y) & (np.abs(x - x0) <= half)
    n = int(np.count_nonzero(near))
    if n < 2 or np.ptp(x[near]) == 0:
        return math.nan
    coefficients = np.polyfit(x[near] - x0, y[near], 2 if n > 3 else 1)
    return float(coefficients[-1])


def hysteresis_width(
    x: np.ndarray,
    y: np.ndarray,
    x0: float = 0.0,
    *,
    local_fraction: float = LOCAL_FRACTION,
    turn_fraction: float = TURN_FRACTION,
    runs: list[Branch] | None = None,
) -> LoopWidth:
    """Half the vertical width of the loop y(x) at ``x0`` (the set-up position; y's unit).

    The branches come from :func:`branches`; the first one is left out as :func:`keep_from` says. Each
    remaining branch that reaches x0 gives y there by a local fit (a parabola over :data:`LOCAL_FRACTION`
    of x's range either side); the rising ones are averaged, the falling ones are averaged, and the width is
    half the difference. For y = k x + h sign(dx/dt) it is h. ``runs``: the branches of x when known
    (:func:`branches`; x's branches serve every y of it).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"hysteresis_width: x and y differ in length ({x.size} and {y.size})")
    runs = branches(x, turn_fraction) if runs is None else runs
    if not runs:
        return LoopWidth(math.nan, math.nan, math.nan, 0, 0)
    half = local_fraction * float(np.nanmax(x) - np.nanmin(x))
    first = keep_from(x, runs, (x0, x0), 0.5 * half)
    values: dict[int, list[float]] = {1: [], -1: []}
    for b in runs:
        if b.start < first or not _covers(x, b, (x0, x0), 0.5 * half):
            continue
        sl = slice(b.start, b.stop + 1)
        value = _value_at(x[sl], y[sl], x0, half)
        if math.isfinite(value):
            values[b.direction].append(value)
    rising = float(np.mean(values[1])) if values[1] else math.nan
    falling = float(np.mean(values[-1])) if values[-1] else math.nan
    return LoopWidth(0.5 * abs(rising - falling), rising, falling, len(values[1]), len(values[-1]))
