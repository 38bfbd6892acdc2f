"""K&C metrics from results: gradients over a window around the set-up position (basic set).

Every metric is registered once in :data:`METRICS` with its unit, sign convention and definition.
Metric functions return a pandas DataFrame with columns ``metric``, ``location`` (corner FL/FR/RL/RR,
axle F/R, or ``total``), ``value``, ``unit`` and ``description``. A test that was not run (phase
missing) or a window with too few samples gives NaN, not an error.

Gradient method (:func:`linear_gradient`): the samples are split into monotonic branches of x
(a hysteresis loop has up and down branches); each branch is interpolated onto a uniform grid of
x over the window; at each grid point the up branches are averaged, the down branches are
averaged, and the two averages are averaged (so up and down count equally however many samples
each has); a straight line is fitted by least squares to the averaged curve over the grid points
that some branch covers. The result is the slope and the intercept at ``x0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from .errors import ChannelError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "METRICS",
    "Gradient",
    "MetricInfo",
    "ResultLike",
    "bounce_metrics",
    "linear_gradient",
    "roll_metrics",
]

CORNERS = ("FL", "FR", "RL", "RR")
AXLES = {"F": ("FL", "FR"), "R": ("RL", "RR")}


class ResultLike(Protocol):
    """What the metrics need from a result (KCResult satisfies it)."""

    @property
    def time(self) -> np.ndarray: ...

    @property
    def phases(self) -> object: ...

    def get_channel(self, query: int | str) -> np.ndarray: ...


@dataclass(frozen=True)
class MetricInfo:
    """Name, unit and definition (with its sign convention) of one metric."""

    name: str
    unit: str
    description: str


METRICS: dict[str, MetricInfo] = {
    m.name: m
    for m in (
        MetricInfo(
            "bump steer",
            "deg/m",
            "d(toe)/d(wheel travel) in the bounce test; + = toe-in as the wheel moves up (bump)",
        ),
        MetricInfo(
            "bump camber",
            "deg/m",
            "d(camber)/d(wheel travel) in the bounce test; + = top of the wheel outward as the wheel moves up",
        ),
        MetricInfo(
            "wheel rate",
            "N/mm",
            "d(pad Fz)/d(wheel travel) in the bounce test: the suspension's vertical rate at the wheel centre "
            "(wheel travel is wheel-to-body, so tyre deflection is not in it); + = load rises in bump",
        ),
        MetricInfo(
            "ride rate",
            "N/mm",
            "-d(pad Fz)/d(table z) in the bounce test: the vertical rate between body and ground, suspension "
            "and tyre in series (table z + up lifts the body off the pads); + = load rises as the body goes down",
        ),
        MetricInfo(
            "roll stiffness",
            "N.m/deg",
            "-d(Mx)/d(table roll) in the roll test, Mx = sum over the axle's two pads of (y * pad Fz + pad Mx) "
            "(y = contact-point y in ground axes), i.e. the roll moment of the pad loads on the vehicle about the "
            "ground x axis per degree of body roll relative to the ground, tyres included; + = resists roll",
        ),
        MetricInfo(
            "roll stiffness distribution",
            "%",
            "front roll stiffness / (front + rear) * 100",
        ),
    )
}


class Gradient(NamedTuple):
    """Slope and intercept (at x0) of a linear fit; ``n_points`` grid points were used."""

    slope: float
    intercept: float
    n_points: int


_NAN_GRADIENT = Gradient(math.nan, math.nan, 0)


def _branches(x: np.ndarray) -> list[tuple[int, int, int]]:
    """Monotonic runs of x as (start, stop inclusive, direction +1/-1); flat steps join the run."""
    if x.size < 2:
        return []
    dx = np.sign(np.diff(x))
    runs: list[tuple[int, int, int]] = []
    start = 0
    direction = 0
    for i, d in enumerate(dx):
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


def linear_gradient(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    window: tuple[float, float] | None = None,
    x0: float = 0.0,
    n_grid: int = 101,
) -> Gradient:
    """Least-squares slope and intercept of y(x) over ``window`` after averaging up and down branches.

    ``window`` = (lo, hi) in x; None uses the full x range. The intercept is the fitted value at
    ``x0``. NaN if fewer than 2 grid points in the window are covered (see the module docstring).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"linear_gradient: x and y differ in length ({x.size} and {y.size})")
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if x.size < 2:
        return _NAN_GRADIENT
    lo, hi = (float(np.min(x)), float(np.max(x))) if window is None else (float(window[0]), float(window[1]))
    if not hi > lo:
        return _NAN_GRADIENT
    grid = np.linspace(lo, hi, n_grid)
    sums = {1: np.zeros(n_grid), -1: np.zeros(n_grid)}
    counts = {1: np.zeros(n_grid), -1: np.zeros(n_grid)}
    for start, stop, direction in _branches(x):
        bx, by = x[start : stop + 1], y[start : stop + 1]
        if direction < 0:
            bx, by = bx[::-1], by[::-1]
        bx, unique = np.unique(bx, return_index=True)  # flat steps: keep the first sample at each x
        by = by[unique]
        if bx.size < 2:
            continue
        covered = (grid >= bx[0]) & (grid <= bx[-1])
        sums[direction][covered] += np.interp(grid[covered], bx, by)
        counts[direction][covered] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        up = sums[1] / counts[1]
        down = sums[-1] / counts[-1]
    mean = np.where(
        np.isfinite(up) & np.isfinite(down), 0.5 * (up + down), np.where(np.isfinite(up), up, down)
    )
    ok = np.isfinite(mean)
    if np.count_nonzero(ok) < 2:
        return _NAN_GRADIENT
    gx, gy = grid[ok] - x0, mean[ok]
    design = np.column_stack([gx, np.ones_like(gx)])
    (slope, intercept), *_ = np.linalg.lstsq(design, gy, rcond=None)
    return Gradient(float(slope), float(intercept), int(np.count_nonzero(ok)))


def _phase_samples(result: ResultLike, phase: str) -> np.ndarray | None:
    phases = result.phases
    if phase not in phases:  # type: ignore[operator]
        return None
    t0, t1 = phases[phase]  # type: ignore[index]
    t = np.asarray(result.time)
    tol = 1e-9 * max(1.0, abs(t1))
    mask = (t >= t0 - tol) & (t <= t1 + tol)
    return mask if np.any(mask) else None


def _optional(result: ResultLike, channel: str, mask: np.ndarray) -> np.ndarray | float:
    """A channel's samples, or 0 if the result does not have it."""
    try:
        return result.get_channel(channel)[mask]
    except ChannelError:
        return 0.0


def _contact_y_m(result: ResultLike, corner: str) -> np.ndarray:
    """Contact-point y of a corner in m (see :func:`roll_metrics`)."""
    try:
        return result.get_channel(f"{corner} contact point y") / 1000.0
    except ChannelError:
        wc_y = result.get_channel(f"{corner} wheel centre y") + result.get_channel(
            f"{corner} wheel centre y setup"
        )
        return wc_y / 1000.0


def _row(metric: str, location: str, value: float) -> dict[str, object]:
    info = METRICS[metric]
    return {
        "metric": metric,
        "location": location,
        "value": value,
        "unit": info.unit,
        "description": info.description,
    }


def _frame(rows: list[dict[str, object]]) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(rows, columns=["metric", "location", "value", "unit", "description"])


def bounce_metrics(
    result: ResultLike,
    window_mm: tuple[float, float] = (-20.0, 20.0),
    phase: str = "bounce",
) -> pd.DataFrame:
    """Bump steer, bump camber, wheel rate and ride rate per corner from a bounce test.

    Fits over ``window_mm`` of wheel travel (ride rate: of table z) around the set-up position,
    using only the samples of ``phase``.
    """
    mask = _phase_samples(result, phase)
    rows: list[dict[str, object]] = []
    for c in CORNERS:
        if mask is None:
            values = dict.fromkeys(("bump steer", "bump camber", "wheel rate", "ride rate"), math.nan)
        else:
            travel = result.get_channel(f"{c} wheel travel")[mask]
            fz = result.get_channel(f"{c} Fz")[mask]
            table_z = result.get_channel("table z")[mask]
            values = {
                "bump steer": linear_gradient(travel, result.get_channel(f"{c} toe")[mask], window_mm).slope
                * 1000.0,
                "bump camber": linear_gradient(
                    travel, result.get_channel(f"{c} camber")[mask], window_mm
                ).slope
                * 1000.0,
                "wheel rate": linear_gradient(travel, fz, window_mm).slope,
                "ride rate": -linear_gradient(table_z, fz, window_mm).slope,
            }
        rows += [_row(name, c, value) for name, value in values.items()]
    order = ["bump steer", "bump camber", "wheel rate", "ride rate"]
    rows.sort(key=lambda r: (order.index(str(r["metric"])), CORNERS.index(str(r["location"]))))
    return _frame(rows)


def roll_metrics(
    result: ResultLike,
    window_deg: tuple[float, float] = (-2.0, 2.0),
    phase: str = "roll",
) -> pd.DataFrame:
    """Roll stiffness per axle, total, and its distribution from a roll test.

    Mx per axle = sum of y * Fz + Mx over its two pads (pad forces and moments on the tyres; Fy acts
    in the ground plane and adds nothing about the ground x axis), with y the contact-point y in ground axes
    (channel ``<corner> contact point y``; if the result lacks it, the wheel-centre y in vehicle
    axes, ``<corner> wheel centre y`` plus ``<corner> wheel centre y setup``, i.e. the contact
    point taken below the wheel centre); roll stiffness = -dMx/d(table roll) over ``window_deg``,
    using only the samples of ``phase``.
    """
    mask = _phase_samples(result, phase)
    stiffness: dict[str, float] = {}
    for axle, corners in AXLES.items():
        if mask is None:
            stiffness[axle] = math.nan
            continue
        roll = result.get_channel("table roll")[mask]
        moment = np.zeros(int(np.count_nonzero(mask)))
        for c in corners:
            moment += _contact_y_m(result, c)[mask] * result.get_channel(f"{c} Fz")[mask]
            moment += _optional(result, f"{c} Mx", mask)
        stiffness[axle] = -linear_gradient(roll, moment, window_deg).slope
    total = stiffness["F"] + stiffness["R"]
    rows = [_row("roll stiffness", axle, value) for axle, value in stiffness.items()]
    rows.append(_row("roll stiffness", "total", total))
    share = 100.0 * stiffness["F"] / total if total and math.isfinite(total) else math.nan
    rows.append(_row("roll stiffness distribution", "F", share))
    return _frame(rows)
