"""K&C metrics from results: gradients over a window around the set-up position.

Bounce and roll (:func:`bounce_metrics`, :func:`roll_metrics`), and the other standard tests:
lateral, longitudinal (braking and traction) and aligning torque compliance, steering ratio and
Ackermann, pitch stiffness, single wheel rate; :func:`standard_metrics` (``KCResult.metrics()``)
picks the set by the result's test number or phases. The standard-test metrics leave out the first
transient (see :func:`_keep_from`) before the gradient fit.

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
    "aligning_torque_metrics",
    "bounce_metrics",
    "lateral_compliance_metrics",
    "linear_gradient",
    "longitudinal_compliance_metrics",
    "pitch_metrics",
    "roll_metrics",
    "single_wheel_metrics",
    "standard_metrics",
    "steering_metrics",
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
    """Name, unit and definition (with its sign convention) of one metric.

    ``location``: what the table's location column holds for it (``corner``, ``axle`` or ``total``);
    ``sign``: the sign convention alone (also the end of ``description``).
    """

    name: str
    unit: str
    description: str
    location: str = "corner"
    sign: str = ""


LOAD_CASES = ("in phase", "anti phase", "left wheels", "right wheels")


def _info(name: str, unit: str, location: str, definition: str, sign: str) -> MetricInfo:
    return MetricInfo(name, unit, f"{definition}; {sign}", location, sign)


def _compliance_infos() -> list[MetricInfo]:
    """The compliance metrics, one per load case (test x.1 in phase ... x.4 right wheels)."""
    base = [
        ("lateral force toe", "deg/kN", "d(toe)/d(pad Fy) in the lateral compliance test",
         "+ = toe-in per kN of pad force on the tyre to the left (+y)"),
        ("lateral force camber", "deg/kN", "d(camber)/d(pad Fy) in the lateral compliance test",
         "+ = top of the wheel outward per kN of pad force to the left (+y)"),
        ("lateral compliance", "mm/kN", "d(wheel centre y)/d(pad Fy) in the lateral compliance test",
         "+ = wheel centre moves left (+y) under a pad force to the left"),
        ("braking force toe", "deg/kN", "d(toe)/d(pad Fx) in the braking compliance test (force at the "
         "contact patch, brakes on)", "+ = toe-in per kN of pad force forward (+x; braking is -x)"),
        ("braking compliance", "mm/kN", "d(wheel centre x)/d(pad Fx) in the braking compliance test",
         "+ = wheel centre moves forward under a forward pad force"),
        ("traction force toe", "deg/kN", "d(toe)/d(hub Fx) in the traction compliance test (force at the "
         "wheel centre, brakes off)", "+ = toe-in per kN of hub force forward (+x, traction)"),
        ("traction compliance", "mm/kN", "d(wheel centre x)/d(hub Fx) in the traction compliance test",
         "+ = wheel centre moves forward under a forward hub force"),
        ("aligning torque toe", "deg/kN.m", "d(toe)/d(pad Mz) in the aligning torque compliance test",
         "+ = toe-in per kN.m of pad moment counter-clockwise from above (+z)"),
    ]
    return [
        _info(f"{name} ({case})", unit, "corner", f"{definition}, {case}", sign)
        for name, unit, definition, sign in base
        for case in LOAD_CASES
    ]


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
            "recession",
            "mm/m",
            "d(wheel-centre x)/d(wheel travel) in the bounce test; + = the wheel centre moves forward in bump",
        ),
        MetricInfo(
            "track change",
            "mm/m",
            "d(wheel-centre y, outward)/d(wheel travel) in the bounce test, per wheel; + = the wheel centre moves "
            "outward in bump",
        ),
        MetricInfo(
            "roll steer",
            "deg/deg",
            "d(toe)/d(table roll) in the roll test, per wheel; + = toe-in as the body rolls left side up",
        ),
        MetricInfo(
            "roll camber",
            "deg/deg",
            "d(camber)/d(table roll) in the roll test, per wheel, camber relative to the body; + = top outward as "
            "the body rolls left side up",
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
        *_compliance_infos(),
        _info(
            "steering ratio", "-", "axle",
            "overall steering ratio in the steering test: 1 / d(mean of the axle's two road-wheel steer angles)"
            "/d(handwheel angle) around centre",
            "+ = the road wheels steer the way the handwheel turns",
        ),
        _info(
            "Ackermann", "%", "axle",
            "in the steering test at a stated handwheel angle (mean of the left and the right turn): "
            "100 * (inner - outer steer) / (ideal inner - outer steer), ideal inner = "
            "atan(L / (L / tan(outer) - t)) with wheelbase L and front track t from the set-up values",
            "+ = inner wheel steers more than the outer (0 = parallel steer, 100 = ideal Ackermann, < 0 = anti-Ackermann)",
        ),
        _info(
            "pitch stiffness", "N.m/deg", "total",
            "-d(My)/d(table pitch) in the pitch test, My = sum over the four pads of (-x * pad Fz + pad My) "
            "(x = contact-point x in ground axes): the pitch moment of the pad loads on the vehicle per degree "
            "of table pitch, tyres included",
            "+ = resists pitch",
        ),
        _info(
            "single wheel rate", "N/mm", "corner",
            "d(pad Fz)/d(wheel travel) of the travelled corner in the single (or opposite) wheel travel test, "
            "the other corners held as the test says",
            "+ = load rises in bump",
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


def _slope_or_nan(result: ResultLike, x: np.ndarray, channel: str, mask: np.ndarray, window: tuple[float, float]) -> float:
    """Slope of a channel against x over the window, or NaN when the result does not record it."""
    try:
        y = result.get_channel(channel)[mask]
    except ChannelError:
        return math.nan
    return linear_gradient(x, y, window).slope


def _contact_m(result: ResultLike, corner: str, axis: str) -> np.ndarray:
    """Contact-point x or y of a corner in m, ground axes; without the contact-point channel, the
    wheel-centre position in vehicle axes (channel plus its set-up value), i.e. the contact point taken
    below the wheel centre (see :func:`roll_metrics`)."""
    try:
        return result.get_channel(f"{corner} contact point {axis}") / 1000.0
    except ChannelError:
        wc = result.get_channel(f"{corner} wheel centre {axis}") + result.get_channel(
            f"{corner} wheel centre {axis} setup"
        )
        return wc / 1000.0


def _contact_y_m(result: ResultLike, corner: str) -> np.ndarray:
    return _contact_m(result, corner, "y")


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
            values = dict.fromkeys(
                ("bump steer", "bump camber", "recession", "track change", "wheel rate", "ride rate"), math.nan
            )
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
                "recession": _slope_or_nan(result, travel, f"{c} wheel centre x", mask, window_mm) * 1000.0,
                "track change": (1.0 if c.endswith("L") else -1.0)
                * _slope_or_nan(result, travel, f"{c} wheel centre y", mask, window_mm)
                * 1000.0,
                "wheel rate": linear_gradient(travel, fz, window_mm).slope,
                "ride rate": -linear_gradient(table_z, fz, window_mm).slope,
            }
        rows += [_row(name, c, value) for name, value in values.items()]
    order = ["bump steer", "bump camber", "recession", "track change", "wheel rate", "ride rate"]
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
    for name, channel in (("roll steer", "toe"), ("roll camber", "camber")):
        for c in CORNERS:
            value = math.nan
            if mask is not None:
                value = _slope_or_nan(result, result.get_channel("table roll")[mask], f"{c} {channel}", mask, window_deg)
            rows.append(_row(name, c, value))
    return _frame(rows)


# ---------------------------------------------------------------------------------------------- standard tests
def _keep_from(x: np.ndarray, window: tuple[float, float]) -> int:
    """Index from which the samples are used: leaves out the first transient.

    The first transient is the first branch of the excitation (set-up position to the first turning
    point, the virgin loading curve). It is left out when the samples after it still hold a rising
    and a falling branch that each cover the whole window (two or more cycles); with a single cycle
    it is kept, as it is the only rising branch over the upper half of the window.
    """
    runs = _branches(x)
    if len(runs) < 2:
        return 0
    start = runs[0][1]
    lo, hi = window
    covered = {1: False, -1: False}
    for a, b, direction in runs[1:]:
        seg = x[a : b + 1]
        if seg.min() <= lo and seg.max() >= hi:
            covered[direction] = True
    return start if covered[1] and covered[-1] else 0


def _fit(x: np.ndarray, y: np.ndarray, window: tuple[float, float], x0: float = 0.0) -> Gradient:
    """linear_gradient after leaving out the first transient (see :func:`_keep_from`)."""
    k = _keep_from(x, window)
    return linear_gradient(x[k:], y[k:], window, x0)


def _rel_window(x: np.ndarray, fraction: float) -> tuple[float, float]:
    amp = float(np.max(np.abs(x))) if x.size else 0.0
    return (-fraction * amp, fraction * amp)


def _load_case(peaks: dict[str, float]) -> str:
    """The load case from each corner's signed load at the first extreme of the excitation."""
    biggest = max((abs(v) for v in peaks.values()), default=0.0)
    loaded = {c for c, v in peaks.items() if abs(v) > 0.05 * biggest}
    if loaded and loaded <= {"FL", "RL"}:
        return "left wheels"
    if loaded and loaded <= {"FR", "RR"}:
        return "right wheels"
    if "FL" in loaded and "FR" in loaded and math.copysign(1, peaks["FL"]) != math.copysign(1, peaks["FR"]):
        return "anti phase"
    return "in phase"


def _hub_fx_kn(result: ResultLike, mask: np.ndarray) -> dict[str, np.ndarray] | None:
    """Hub Fx per corner (kN) in the samples of ``mask``: from the recorded inputs when the run kept
    them, else from the schedule of the result's test (metadata ``test_no`` and ``setup_values``)."""
    inputs = getattr(result, "inputs", {}) or {}
    if all(f"{c}.hub_Fx" in inputs for c in CORNERS):
        return {c: np.asarray(inputs[f"{c}.hub_Fx"])[mask] / 1000.0 for c in CORNERS}
    metadata = getattr(result, "metadata", {}) or {}
    if "test_no" not in metadata or "setup_values" not in metadata:
        return None
    from .errors import KcrigError
    from .testspec import CreateKCTest, SetupValues

    try:
        sv = metadata["setup_values"]
        setup = SetupValues(fz=sv["fz"], wc_x=sv.get("wc_x") or None, wc_y=sv.get("wc_y") or None)
        schedule = CreateKCTest(str(metadata["test_no"])).to_schedule(setup)
    except (KcrigError, KeyError, TypeError, ValueError):
        return None
    values = schedule.real_values([f"{c}.hub_Fx" for c in CORNERS], [0.0] * 4)
    t = np.asarray(result.time)
    if schedule.n_samples != t.size or not np.allclose(schedule.times, t, atol=1e-9):
        return None
    return {c: values[mask, j] / 1000.0 for j, c in enumerate(CORNERS)}


def _compliance(
    result: ResultLike,
    phase: str,
    loads: dict[str, np.ndarray] | None,
    mask: np.ndarray | None,
    responses: Sequence[tuple[str, str, float]],
    window_fraction: float,
    case: str | None,
) -> pd.DataFrame:
    """Rows of ``responses`` = (metric base name, response channel suffix, scale) per loaded corner."""
    rows: list[dict[str, object]] = []
    if mask is None or loads is None:
        for base, _, _ in responses:
            rows += [_row(f"{base} ({case or 'in phase'})", c, math.nan) for c in CORNERS]
        return _frame(rows)
    first = {c: float(v[int(np.argmax(np.abs(v)))]) if v.size else 0.0 for c, v in loads.items()}
    case = case or _load_case(first)
    biggest = max(abs(v) for v in first.values())
    loaded = [c for c in CORNERS if biggest > 0 and abs(first[c]) > 0.05 * biggest]
    for base, channel, scale in responses:
        for c in loaded:
            x = loads[c]
            y = result.get_channel(f"{c} {channel}")[mask]
            rows.append(_row(f"{base} ({case})", c, _fit(x, y, _rel_window(x, window_fraction)).slope * scale))
    return _frame(rows)


def _pad(result: ResultLike, quantity: str, mask: np.ndarray | None, scale: float) -> dict[str, np.ndarray] | None:
    """A pad load per corner in the samples of ``mask``; a corner without the channel is not loaded (0)."""
    if mask is None:
        return None
    n = int(np.count_nonzero(mask))
    return {c: np.broadcast_to(_optional(result, f"{c} {quantity}", mask), (n,)) * scale for c in CORNERS}


def lateral_compliance_metrics(
    result: ResultLike, window_fraction: float = 0.5, phase: str = "lateral", case: str | None = None
) -> pd.DataFrame:
    """Lateral force toe and camber (deg/kN) and lateral wheel-centre compliance (mm/kN) per loaded corner.

    x = the corner's pad Fy in kN; the fit window is +-``window_fraction`` of that corner's load
    amplitude around set-up. ``case`` (``in phase``, ``anti phase``, ``left wheels``, ``right
    wheels``) is found from the signs of the loads when None.
    """
    mask = _phase_samples(result, phase)
    responses = [("lateral force toe", "toe", 1.0), ("lateral force camber", "camber", 1.0),
                 ("lateral compliance", "wheel centre y", 1.0)]
    return _compliance(result, phase, _pad(result, "Fy", mask, 1e-3), mask, responses, window_fraction, case)


def longitudinal_compliance_metrics(
    result: ResultLike, window_fraction: float = 0.5, case: str | None = None
) -> pd.DataFrame:
    """Braking (pad Fx, phase ``braking``) and traction (hub Fx, phase ``traction``) force toe
    (deg/kN) and wheel-centre x compliance (mm/kN) per loaded corner; a phase not in the result
    gives NaN rows. The traction hub force is not a channel: it comes from the recorded inputs or
    from the schedule of the result's test (see :func:`_hub_fx_kn`); NaN when neither is known."""
    frames = []
    mask = _phase_samples(result, "braking")
    frames.append(_compliance(result, "braking", _pad(result, "Fx", mask, 1e-3), mask,
                              [("braking force toe", "toe", 1.0), ("braking compliance", "wheel centre x", 1.0)],
                              window_fraction, case))
    mask = _phase_samples(result, "traction")
    loads = None if mask is None else _hub_fx_kn(result, mask)
    frames.append(_compliance(result, "traction", loads, None if loads is None else mask,
                              [("traction force toe", "toe", 1.0), ("traction compliance", "wheel centre x", 1.0)],
                              window_fraction, case))
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def aligning_torque_metrics(
    result: ResultLike, window_fraction: float = 0.5, phase: str = "aligning", case: str | None = None
) -> pd.DataFrame:
    """Aligning torque toe (deg/kN.m) per loaded corner, x = the corner's pad Mz in kN.m."""
    mask = _phase_samples(result, phase)
    return _compliance(result, phase, _pad(result, "Mz", mask, 1e-3), mask,
                       [("aligning torque toe", "toe", 1.0)], window_fraction, case)


def _setup_geometry(result: ResultLike) -> tuple[float, float]:
    """(wheelbase, front track) in m at set-up: from the wheel-centre set-up offsets, else from the
    metadata ``setup_values``; NaN when neither is there."""
    def offset(c: str, axis: str) -> float:
        getter = getattr(result, "setup_offset", None)
        value = None
        if getter is not None:
            try:
                value = getter(f"{c} wheel centre {axis}")
            except ChannelError:
                value = None
        if value is not None and math.isfinite(value):
            return float(value) / 1000.0
        sv = (getattr(result, "metadata", {}) or {}).get("setup_values") or {}
        return float(sv.get(f"wc_{axis}", {}).get(c, math.nan))

    x = {c: offset(c, "x") for c in CORNERS}
    y = {c: offset(c, "y") for c in ("FL", "FR")}
    return 0.5 * (x["FL"] + x["FR"]) - 0.5 * (x["RL"] + x["RR"]), y["FL"] - y["FR"]


def _ackermann(inner: float, outer: float, wheelbase: float, track: float) -> float:
    """Ackermann % from inner and outer steer (deg, both + into the turn)."""
    if not (math.isfinite(inner) and math.isfinite(outer)) or outer <= 0 or not wheelbase > 0:
        return math.nan
    ideal = math.degrees(math.atan(wheelbase / (wheelbase / math.tan(math.radians(outer)) - track)))
    return 100.0 * (inner - outer) / (ideal - outer) if ideal != outer else math.nan


def steering_metrics(
    result: ResultLike,
    window_deg: tuple[float, float] = (-30.0, 30.0),
    ackermann_at_deg: float = 60.0,
    phase: str = "steering",
) -> pd.DataFrame:
    """Overall steering ratio around centre and Ackermann % at ``ackermann_at_deg`` of handwheel.

    Steering ratio = 1 / slope of the mean front road-wheel steer against handwheel angle over
    ``window_deg``. Ackermann: the steer angles at +-``ackermann_at_deg`` are the averaged branches'
    values there (a fit over +-5 deg of handwheel around it), counted from straight ahead (minus the
    same fit at 0 deg); in a left turn (+) the inner wheel is FL, in a right turn FR; the result is the
    mean of both turns.
    """
    mask = _phase_samples(result, phase)
    if mask is None:
        return _frame([_row("steering ratio", "F", math.nan), _row("Ackermann", "F", math.nan)])
    hw = result.get_channel("handwheel angle")[mask]
    fl = result.get_channel("FL steer")[mask]
    fr = result.get_channel("FR steer")[mask]
    slope = _fit(hw, 0.5 * (fl + fr), window_deg).slope
    ratio = 1.0 / slope if slope and math.isfinite(slope) else math.nan
    wheelbase, track = _setup_geometry(result)
    a = float(ackermann_at_deg)
    values = []
    # Steer is counted from straight ahead: static toe sets the wheels apart by twice the toe there.
    centre = {id(w): _fit(hw, w, (-5.0, 5.0), 0.0).intercept for w in (fl, fr)}
    for sign, inner, outer in ((1.0, fl, fr), (-1.0, fr, fl)):
        at = sign * a
        win = (at - 5.0, at + 5.0)
        d_in = sign * (_fit(hw, inner, win, at).intercept - centre[id(inner)])
        d_out = sign * (_fit(hw, outer, win, at).intercept - centre[id(outer)])
        values.append(_ackermann(d_in, d_out, wheelbase, track))
    return _frame([_row("steering ratio", "F", ratio), _row("Ackermann", "F", float(np.mean(values)))])


def _contact_x_m(result: ResultLike, corner: str) -> np.ndarray:
    return _contact_m(result, corner, "x")


def pitch_metrics(
    result: ResultLike, window_deg: tuple[float, float] = (-1.0, 1.0), phase: str = "pitch"
) -> pd.DataFrame:
    """Pitch stiffness (N.m/deg) from the pad loads: -dMy/d(table pitch), My = sum of (-x Fz + My)."""
    mask = _phase_samples(result, phase)
    if mask is None:
        return _frame([_row("pitch stiffness", "total", math.nan)])
    pitch = result.get_channel("table pitch")[mask]
    moment = np.zeros(int(np.count_nonzero(mask)))
    for c in CORNERS:
        moment -= _contact_x_m(result, c)[mask] * result.get_channel(f"{c} Fz")[mask]
        moment += _optional(result, f"{c} My", mask)
    return _frame([_row("pitch stiffness", "total", -_fit(pitch, moment, window_deg).slope)])


def single_wheel_metrics(
    result: ResultLike, window_mm: tuple[float, float] = (-20.0, 20.0), phase: str = "single_wheel"
) -> pd.DataFrame:
    """Wheel rate (N/mm) of each travelled corner: those whose wheel-travel range is at least 90 %
    of the largest (FL in test 8.1, RL in 8.2, both wheels of the axle in 8.3 and 8.4)."""
    mask = _phase_samples(result, phase)
    if mask is None:
        return _frame([_row("single wheel rate", c, math.nan) for c in CORNERS])
    travel = {c: result.get_channel(f"{c} wheel travel")[mask] for c in CORNERS}
    span = {c: float(np.ptp(v)) for c, v in travel.items()}
    top = max(span.values())
    rows = [
        _row("single wheel rate", c, _fit(travel[c], result.get_channel(f"{c} Fz")[mask], window_mm).slope)
        for c in CORNERS
        if top > 0 and span[c] >= 0.9 * top
    ]
    return _frame(rows)


_BY_SEQUENCE = {
    "1": lateral_compliance_metrics,
    "2": longitudinal_compliance_metrics,
    "3": aligning_torque_metrics,
    "4": bounce_metrics,
    "5": roll_metrics,
    "6": pitch_metrics,
    "7": steering_metrics,
    "8": single_wheel_metrics,
}
_BY_PHASE = {
    "lateral": "1", "braking": "2", "traction": "2", "aligning": "3", "bounce": "4", "roll": "5",
    "pitch": "6", "steering": "7", "single_wheel": "8",
}


def standard_metrics(result: ResultLike) -> pd.DataFrame:
    """The metrics of a standard test: by the sequence of the metadata ``test_no`` (1 lateral, 2
    longitudinal, 3 aligning torque, 4 bounce, 5 roll, 6 pitch, 7 steering, 8 single wheel travel),
    else by the phases the result has. A result of none of them (e.g. the set-up alone) gives an
    empty table."""
    import pandas as pd

    metadata = getattr(result, "metadata", {}) or {}
    sequence = str(metadata.get("test_no", "")).split(".")[0]
    if sequence in _BY_SEQUENCE:
        sequences = [sequence]
    else:
        sequences = list(dict.fromkeys(_BY_PHASE[p] for p in result.phases if p in _BY_PHASE))  # type: ignore[attr-defined]
    frames = [_BY_SEQUENCE[s](result) for s in sequences]
    return pd.concat(frames, ignore_index=True) if frames else _frame([])
