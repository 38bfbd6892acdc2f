"""K&C metrics from results: gradients over a window around the set-up position.

Bounce and roll (:func:`bounce_metrics`, :func:`roll_metrics`), and the other standard tests:
lateral, longitudinal (braking and traction) and aligning torque compliance, steering ratio and
Ackermann, pitch stiffness, single wheel rate; :func:`standard_metrics` (``kcrig metrics``)
picks the set by the result's test number or phases, :func:`suite_metrics` puts the metrics of several
results into one table with a test column. The standard-test metrics leave out the first transient
(see :func:`_keep_from`) before the gradient fit.

The bounce test also gives the motion ratios, ride frequency, steering-axis geometry at set-up (caster,
KPI, scrub radius, trail) and bump caster, the kinematic roll-centre height (swing-arm method) and the
side-view anti-dive / anti-lift / anti-squat; the in-phase lateral test gives the force roll-centre
height. Ride frequency and the anti metrics read masses and the CoG height from the vehicle data the result
carries (the snapshot the rig took at run time, :func:`_vehicle_data`; no file is read), the brake and drive split from its ``brakes.front_share`` and
``driveline.front_share`` (or the arguments of :func:`bounce_metrics`).

Every metric is registered once in :data:`METRICS` with its unit, sign convention and definition.
Metric functions return a pandas DataFrame with columns ``metric``, ``location`` (corner FL/FR/RL/RR,
axle F/R, or ``total``), ``value``, ``unit`` and ``description``. A test that was not run (phase
missing) or a window with too few samples gives NaN, not an error.

Gradient method (:func:`linear_gradient`): the samples are split into the rising and falling branches
of x (a hysteresis loop has both; :func:`kcengine.analysis.branches.branches`, whose turning points
ignore reversals below 2 % of x's range, so that a measured excitation's noise does not split a ramp); each branch is interpolated onto a uniform grid of
x over the window; at each grid point the up branches are averaged, the down branches are
averaged, and the two averages are averaged (so up and down count equally however many samples
each has); a straight line is fitted by least squares to the averaged curve over the grid points
that some branch covers. The result is the slope and the intercept at ``x0``.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

from ..errors import ChannelError
from .branches import branches

if TYPE_CHECKING:
    import pandas as pd

    from ..vehicle import Vehicle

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
    "suite_metrics",
    "unsprung_mass",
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


def _bounce_infos() -> list[MetricInfo]:
    """Bounce-test metrics beyond bump steer/camber, recession, track change and the rates."""
    anti = ("{what}: {share} * tan(theta) * L / h * 100, tan(theta) = the mean over the axle's corners of the "
            "{angle} (side-view angle {which}), L = wheelbase at set-up, h = CoG height of the vehicle file, "
            "{share} = the vehicle file's {source} (or the parameter of bounce_metrics)")
    return [
        _info("bump caster", "deg/m", "corner", "d(caster)/d(wheel travel) in the bounce test (front corners)",
              "+ = the top of the steering axis leans further rearward in bump"),
        _info("spring motion ratio", "-", "corner",
              "-d(spring length)/d(wheel travel) in the bounce test (spring length between its seats)",
              "+ = the spring is compressed as the wheel moves up"),
        _info("damper motion ratio", "-", "corner",
              "-d(damper length)/d(wheel travel) in the bounce test (front: the strut; the twist-beam rear has no "
              "damper in the vehicle file)",
              "+ = the damper is compressed as the wheel moves up"),
        _info("ride frequency", "Hz", "corner",
              "sqrt(k / m) / (2 pi) with k = ride rate (bounce test) and m = the sprung mass on the corner = set-up "
              "pad Fz / g - unsprung mass (vehicle file: front unsprung_mass_kg + half the lca_mass_kg, the arm "
              "moving with the wheel at its inner end fixed; rear unsprung_mass_kg)",
              "always >= 0; NaN without the vehicle file or with a ride rate <= 0"),
        _info("kinematic roll centre height", "mm", "axle",
              "swing-arm method in the bounce test: per corner h = d(contact-point y, outward)/d(wheel travel) * "
              "(contact-point |y| at set-up), the front-view line from the contact point normal to its path "
              "(through the instant centre) meeting the centre line; the mean of the axle's two corners",
              "+ = above the ground (the contact point moves outward in bump)"),
        _info("side-view angle, braking", "deg", "corner",
              "atan(dx/d(wheel travel)) of the wheel's material point at the contact patch in the bounce test: "
              "dx = d(wheel-centre x) - R d(spin), R = wheel-centre height at set-up (outboard brakes: the brake "
              "force on the tyre is reacted by the upright, so the point that carries it moves with the upright)",
              "+ = the contact patch moves forward in bump"),
        _info("side-view angle, drive", "deg", "corner",
              "atan(d(wheel-centre x)/d(wheel travel)) in the bounce test (drive force at the wheel centre, "
              "drive torque reacted by the body through the shafts)",
              "+ = the wheel centre moves forward in bump"),
        _info("anti-dive", "%", "axle",
              anti.format(what="front, braking", share="brake_front", angle="braking side-view angle tangent",
                          which="+", source="brakes.front_share"),
              "+ = the front suspension carries that share of the braking load transfer (100 = no dive)"),
        _info("anti-lift", "%", "axle",
              anti.format(what="rear, braking", share="(1 - brake_front)",
                          angle="braking side-view angle tangent", which="taken - at the rear",
                          source="brakes.front_share"),
              "+ = the rear suspension carries that share of the rear's unloading under braking (100 = no lift)"),
        _info("anti-squat", "%", "axle",
              anti.format(what="rear, drive", share="(1 - drive_front)", angle="drive side-view angle tangent",
                          which="taken - at the rear", source="driveline.front_share"),
              "+ = the rear suspension carries that share of the rear's load transfer under drive (100 = no squat)"),
        _info("anti-lift (drive)", "%", "axle",
              anti.format(what="front, drive", share="drive_front", angle="drive side-view angle tangent",
                          which="+", source="driveline.front_share"),
              "+ = the front suspension carries that share of the front's unloading under drive (100 = no lift)"),
    ]


def _steering_geometry_infos() -> list[MetricInfo]:
    """Steering-axis geometry at set-up: the bounce fit's value at zero wheel travel (FMU outputs 151-165)."""
    at = "at set-up (the bounce test's fit at zero wheel travel); the steering axis runs from the lower ball joint to the top mount"
    return [
        _info("caster", "deg", "corner", f"caster angle in side view, vehicle axes, {at}", "+ = top of the axis rearward"),
        _info("KPI", "deg", "corner", f"kingpin inclination in front view, vehicle axes, {at}", "+ = top of the axis inboard"),
        _info("scrub radius", "mm", "corner",
              f"ground intercept of the steering axis from the contact point across the wheel's heading, {at}",
              "+ = intercept inboard of the contact point"),
        _info("trail", "mm", "corner",
              f"mechanical trail: ground intercept of the steering axis from the contact point along the wheel's "
              f"heading, {at}",
              "+ = intercept ahead of the contact point"),
    ]


def _compliance_infos() -> list[MetricInfo]:
    """The compliance metrics, one per load case (test x.1 in phase ... x.4 right wheels)."""
    base = [
        ("lateral force toe", "deg/kN", "d(toe)/d(pad Fy) in the lateral compliance test",
         "+ = toe-in per kN of pad force on the tyre to the left (+y)"),
        ("lateral force camber", "deg/kN", "d(camber)/d(pad Fy) in the lateral compliance test",
         "+ = top of the wheel outward per kN of pad force to the left (+y)"),
        ("lateral compliance", "mm/kN", "d(wheel centre y)/d(pad Fy) in the lateral compliance test",
         "+ = wheel centre moves left (+y) under a pad force to the left"),
        ("lateral compliance at contact patch", "mm/kN", "d(contact point y)/d(pad Fy) in the lateral compliance "
         "test: the wheel's contact point (rim side; the tyre's own deflection is not in it)",
         "+ = contact point moves left (+y) under a pad force to the left"),
        ("lateral stiffness", "N/mm", "1 / lateral compliance (at the wheel centre) in the lateral compliance test",
         "+ = wheel centre moves the way the pad pushes"),
        ("lateral stiffness at contact patch", "N/mm", "1 / lateral compliance at the contact patch in the lateral "
         "compliance test", "+ = contact point moves the way the pad pushes"),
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
        _info(
            "roll stiffness", "N.m/deg", "axle",
            "-d(Mx)/d(table roll) in the roll test, Mx = sum over the axle's two pads of (y * pad Fz + pad Mx) "
            "(y = contact-point y in ground axes), i.e. the roll moment of the pad loads on the vehicle about the "
            "ground x axis per degree of body roll relative to the ground, all a rig's pads measure: the "
            "suspension (springs, anti-roll bar or twist beam, bushings) in series with the tyres' vertical "
            "rates, plus the tyres' lean moments (pad Mx: tyre lean roll stiffness); also the total of both axles",
            "+ = resists roll",
        ),
        MetricInfo(
            "roll stiffness distribution",
            "%",
            "front roll stiffness / (front + rear) * 100 (the roll stiffness with tyres and pad Mx)",
        ),
        _info(
            "tyre lean roll stiffness", "N.m/deg", "axle",
            "-d(pad Mx)/d(table roll) in the roll test, pad Mx summed over the axle's two pads: the part of the roll "
            "stiffness that the tyres carry as pad moments, their lean springs resisting the wheels' lean relative "
            "to the pads (the body's roll less the roll camber); 0 for tyres without a lean rate; also the total",
            "+ = resists roll",
        ),
        _info(
            "suspension roll stiffness", "N.m/deg", "axle",
            "-d(sum of y * pad Fz)/d(suspension roll) in the roll test, y as for roll stiffness and the suspension "
            "roll the body's roll relative to the axle's wheel centres, (RH wheel travel - LH wheel travel) / "
            "wheel-centre track at set-up: the suspension alone (springs, anti-roll bar or twist beam, bushings), "
            "neither the tyres' vertical give nor their lean moments (pad Mx) in it; also the total",
            "+ = resists roll",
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
        *_bounce_infos(),
        *_steering_geometry_infos(),
        _info(
            "force roll centre height", "mm", "axle",
            "in the in-phase lateral compliance test: h = -(t/2) d(Fz_left - Fz_right)/d(Fy_left + Fy_right), "
            "t = the axle's contact-point track at set-up: the height above the ground at which the axle's pad "
            "loads (lateral forces plus the vertical load change) act on the body as one lateral force",
            "+ = above the ground",
        ),
        _info(
            "rack travel per handwheel turn", "mm/rev", "axle",
            "360 * d(rack travel)/d(handwheel angle) around centre in the steering test (the c-factor with a "
            "rigid column; column wind-up and tie-rod compliance lower it when the tyres are loaded)",
            "+ = the rack moves left (+y) as the handwheel turns counter-clockwise",
        ),
        _info(
            "instantaneous steering ratio", "-", "axle",
            "in the steering test at the stated handwheel angle (mean of the left and the right turn): "
            "1 / d(mean of the axle's two road-wheel steer angles)/d(handwheel angle), the local slope over +-5 deg "
            "of handwheel",
            "+ = the road wheels steer the way the handwheel turns",
        ),
        _info(
            "single wheel rate", "N/mm", "corner",
            "d(pad Fz)/d(wheel travel) of the travelled corner in the single wheel travel test (8.1, 8.2), "
            "the other corners held as the test says",
            "+ = load rises in bump",
        ),
        _info(
            "opposite wheel rate", "N/mm", "corner",
            "d(pad Fz)/d(wheel travel) of each wheel in the opposite wheel travel test (8.3, 8.4): the wheels "
            "of an axle moving against each other, so the anti-roll bar (or twist beam) adds to the springs",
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


_PLANS = threading.local()
_PLANS_KEPT = 8


def _branch_plan(x: np.ndarray, grid: np.ndarray) -> list[tuple]:
    """:func:`linear_gradient`'s work on x alone, per branch of x: (start, stop, direction, the indices of
    its distinct x values in branch order, those values, the grid points they cover). A test's metrics
    fit a dozen channels against each corner's travel, so the plan of the last few x (by content: the same
    samples give the same plan, whatever array holds them) is kept and reused, per thread."""
    kept = getattr(_PLANS, "plans", None)
    if kept is None:
        kept = _PLANS.plans = {}
    key = (x.tobytes(), grid.tobytes())
    plan = kept.get(key)
    if plan is None:
        plan = []
        for start, stop, direction in branches(x):
            bx = x[start : stop + 1]
            if direction < 0:
                bx = bx[::-1]
            bx, unique = np.unique(bx, return_index=True)  # flat steps: keep the first sample at each x
            if bx.size < 2:
                continue
            plan.append((start, stop, direction, unique, bx, (grid >= bx[0]) & (grid <= bx[-1])))
        if len(kept) >= _PLANS_KEPT:
            kept.pop(next(iter(kept)))
        kept[key] = plan
    return plan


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
    for start, stop, direction, unique, bx, covered in _branch_plan(x, grid):
        by = y[start : stop + 1]
        if direction < 0:
            by = by[::-1]
        sums[direction][covered] += np.interp(grid[covered], bx, by[unique])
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


def _contact_mm(result: ResultLike, corner: str, axis: str) -> np.ndarray:
    """Contact-point x or y of a corner in mm, ground axes: the channel, else (a measurement through a
    channel map has none) the wheel's lowest point from the wheel centre in vehicle axes, the channel
    plus its set-up value (:func:`_setup_value`), y less the camber lever, outward * R * sin(camber) with R
    the tyre's unloaded radius of the vehicle data the result carries (the FMU's contact point is the
    wheel's lowest point at that radius: this gives its channel to round-off), else the wheel-centre
    height at set-up (the lever is left out without camber or R). Raises
    :class:`~kcengine.errors.ChannelError` naming what is missing when neither can be had."""
    try:
        return np.asarray(result.get_channel(f"{corner} contact point {axis}"), dtype=float)
    except ChannelError:
        pass
    centre = f"{corner} wheel centre {axis}"
    setup = _setup_value(result, centre)
    try:
        wc = np.asarray(result.get_channel(centre), dtype=float)
    except ChannelError:
        wc = None
    if wc is None or not math.isfinite(setup):
        raise ChannelError(f"{corner} contact point {axis}", (
            f"{centre} (with its set-up value: a set-up offset, or the metadata setup_values)"
            + (" is not recorded" if wc is None else ": the result has no set-up value of it"),
        ))
    position = wc + setup
    if axis == "y":
        axle = "front" if corner.startswith("F") else "rear"
        radius = _vehicle_number(_vehicle_data(result), f"{axle}.tyre.unloaded_radius_mm")
        if not math.isfinite(radius):
            radius = _setup_value(result, f"{corner} wheel centre z")
        try:
            camber = np.radians(np.asarray(result.get_channel(f"{corner} camber"), dtype=float))
        except ChannelError:
            camber = None
        if camber is not None and math.isfinite(radius):
            outward = 1.0 if corner.endswith("L") else -1.0
            position = position - outward * radius * np.sin(camber)
    return position


def _contact_m(result: ResultLike, corner: str, axis: str) -> np.ndarray:
    """:func:`_contact_mm` in m."""
    return _contact_mm(result, corner, axis) / 1000.0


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


_BOUNCE_BASE = ("bump steer", "bump camber", "recession", "track change", "wheel rate", "ride rate")
_FRONT = ("FL", "FR")
GRAVITY = 9.80665  # m/s^2, as the FMU
MM = 1e-3


def _vehicle_data(result: ResultLike, vehicle: Vehicle | Mapping[str, Any] | None = None) -> Mapping[str, Any] | None:
    """The vehicle's raw data (file units): ``vehicle`` (a :class:`~kcengine.Vehicle` or the parsed
    dict) if given, else the snapshot the result carries (metadata ``vehicle_data``: the data the FMU
    read at run time); None when neither is there. No file is read: the car of a result is the one
    it was run with, even if its file has changed or gone since."""
    if vehicle is not None:
        return getattr(vehicle, "raw", vehicle)  # type: ignore[return-value]
    data = (getattr(result, "metadata", {}) or {}).get("vehicle_data")
    return data if isinstance(data, Mapping) else None


def _vehicle_number(data: Mapping[str, Any] | None, dotted: str) -> float:
    """A number of the vehicle data by dotted key, NaN when absent."""
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return math.nan
        node = node[part]
    try:
        return float(node)
    except (TypeError, ValueError):
        return math.nan


def unsprung_mass(data: Mapping[str, Any] | None, corner: str) -> float:
    """Unsprung mass of one corner (kg) from the vehicle data: front ``unsprung_mass_kg`` plus half the
    ``lca_mass_kg`` (the arm's outer end moves with the wheel, its inner end with the body), rear
    ``unsprung_mass_kg``; NaN without the data."""
    if corner.startswith("F"):
        return _vehicle_number(data, "front.unsprung_mass_kg") + 0.5 * _vehicle_number(data, "front.lca_mass_kg")
    return _vehicle_number(data, "rear.unsprung_mass_kg")


def _base_bounce_values(result: ResultLike, c: str, mask: np.ndarray, window: tuple[float, float]) -> dict[str, float]:
    travel = result.get_channel(f"{c} wheel travel")[mask]
    fz = result.get_channel(f"{c} Fz")[mask]
    table_z = result.get_channel("table z")[mask]
    outward = 1.0 if c.endswith("L") else -1.0
    return {
        "bump steer": _slope_or_nan(result, travel, f"{c} toe", mask, window) * 1000.0,
        "bump camber": _slope_or_nan(result, travel, f"{c} camber", mask, window) * 1000.0,
        "recession": _slope_or_nan(result, travel, f"{c} wheel centre x", mask, window) * 1000.0,
        "track change": outward * _slope_or_nan(result, travel, f"{c} wheel centre y", mask, window) * 1000.0,
        "wheel rate": linear_gradient(travel, fz, window).slope,
        "ride rate": -linear_gradient(table_z, fz, window).slope,
    }


def _fit_or_nan(result: ResultLike, x: np.ndarray, channel: str, mask: np.ndarray, window: tuple[float, float]) -> Gradient:
    try:
        return linear_gradient(x, result.get_channel(channel)[mask], window)
    except ChannelError:
        return _NAN_GRADIENT


_SETUP_KEYS = {"wheel centre x": ("wc_x", 1000.0), "wheel centre y": ("wc_y", 1000.0),
               "wheel centre z": ("wc_z", 1000.0), "Fz": ("fz", 1.0)}
"""Channel (without its corner) -> its key in the metadata ``setup_values`` (those of a run's set-up,
:class:`~kcengine.spec.kctest.SetupValues`: positions in m, loads in N) and the factor to the channel's unit."""


def _setup_value(result: ResultLike, channel: str) -> float:
    """A corner channel's set-up value in its unit: the result's set-up offset, else its set-up value
    channel (``<channel> setup``, the last finite sample), else its metadata ``setup_values`` (a run's, or what :func:`kcengine.correlation.align.align` gives a measurement); NaN
    when neither has it."""
    getter = getattr(result, "setup_offset", None)
    try:
        value = getter(channel) if getter is not None else None
    except ChannelError:
        value = None
    if value is not None and math.isfinite(value):
        return float(value)
    try:  # the set-up value channel (23-26 of a corner), as a rig run records it
        recorded = np.asarray(result.get_channel(f"{channel} setup"), dtype=float)
    except ChannelError:
        recorded = np.empty(0)
    recorded = recorded[np.isfinite(recorded)]
    if recorded.size:
        return float(recorded[-1])
    corner, _, rest = channel.partition(" ")
    key = _SETUP_KEYS.get(rest)
    values = (getattr(result, "metadata", {}) or {}).get("setup_values") or {}
    if key is None or not isinstance(values.get(key[0]), Mapping):
        return math.nan
    try:
        return float(values[key[0]].get(corner, math.nan)) * key[1]
    except (TypeError, ValueError):
        return math.nan


def _ride_frequency(ride_rate_n_per_mm: float, fz_setup: float, m_unsprung: float) -> float:
    mass = fz_setup / GRAVITY - m_unsprung
    if not (ride_rate_n_per_mm > 0 and mass > 0):
        return math.nan
    return math.sqrt(ride_rate_n_per_mm * 1000.0 / mass) / (2.0 * math.pi)


def _corner_geometry(
    result: ResultLike, c: str, mask: np.ndarray, window: tuple[float, float], data: Mapping[str, Any] | None,
    ride_rate: float,
) -> dict[str, float]:
    """Motion ratios, ride frequency, side-view angles, steering axis and the roll-centre term of one corner."""
    travel = result.get_channel(f"{c} wheel travel")[mask]
    values = {
        "spring motion ratio": -_fit_or_nan(result, travel, f"{c} spring length", mask, window).slope,
        "ride frequency": _ride_frequency(ride_rate, _setup_value(result, f"{c} Fz"), unsprung_mass(data, c)),
    }
    # Side view: the material point at the contact patch moves with the wheel centre less R times the
    # wheel's pitch (spin), R the wheel-centre height at set-up; both per mm of travel.
    dx_wc = _fit_or_nan(result, travel, f"{c} wheel centre x", mask, window).slope
    dspin = math.radians(_fit_or_nan(result, travel, f"{c} spin", mask, window).slope)
    radius = _setup_value(result, f"{c} wheel centre z")
    values["side-view angle, braking"] = math.degrees(math.atan(dx_wc - radius * dspin))
    values["side-view angle, drive"] = math.degrees(math.atan(dx_wc))
    if c in _FRONT:
        values["damper motion ratio"] = -_fit_or_nan(result, travel, f"{c} damper length", mask, window).slope
        values["bump caster"] = _fit_or_nan(result, travel, f"{c} caster", mask, window).slope * 1000.0
        for name in ("caster", "KPI", "scrub radius", "trail"):  # at set-up: the fit's value at zero travel
            values[name] = _fit_or_nan(result, travel, f"{c} {name}", mask, window).intercept
    try:
        cp_y = linear_gradient(travel, _contact_mm(result, c, "y")[mask], window)
    except ChannelError:
        cp_y = _NAN_GRADIENT
    outward = 1.0 if c.endswith("L") else -1.0
    values["_roll centre"] = outward * cp_y.slope * abs(cp_y.intercept)  # mm; averaged per axle, not a row
    return values


def _anti_rows(corner_values: dict[str, dict[str, float]], wheelbase: float, cog_height: float,
               brake_front: float, drive_front: float) -> list[dict[str, object]]:
    """Anti-dive, anti-lift and anti-squat per axle from the corners' side-view angles (see METRICS)."""
    def tan_mean(axle: str, name: str) -> float:
        return float(np.mean([math.tan(math.radians(corner_values[c][name])) for c in AXLES[axle]]))

    lever = wheelbase / cog_height if cog_height > 0 else math.nan
    return [
        _row("anti-dive", "F", 100.0 * brake_front * tan_mean("F", "side-view angle, braking") * lever),
        _row("anti-lift", "R", -100.0 * (1.0 - brake_front) * tan_mean("R", "side-view angle, braking") * lever),
        _row("anti-squat", "R", -100.0 * (1.0 - drive_front) * tan_mean("R", "side-view angle, drive") * lever),
        _row("anti-lift (drive)", "F", 100.0 * drive_front * tan_mean("F", "side-view angle, drive") * lever),
    ]


_CORNER_GEOMETRY = ("spring motion ratio", "damper motion ratio", "ride frequency", "bump caster", "caster", "KPI",
                    "scrub radius", "trail", "side-view angle, braking", "side-view angle, drive")
_FRONT_ONLY = ("damper motion ratio", "bump caster", "caster", "KPI", "scrub radius", "trail")


def _corner_geometry_names(c: str) -> list[str]:
    """The per-corner geometry metrics a corner has: the steering axis and the damper only at the front."""
    return [name for name in _CORNER_GEOMETRY if c in _FRONT or name not in _FRONT_ONLY]


def bounce_metrics(
    result: ResultLike,
    window_mm: tuple[float, float] = (-20.0, 20.0),
    phase: str = "bounce",
    vehicle: Vehicle | Mapping[str, Any] | None = None,
    brake_front: float | None = None,
    drive_front: float | None = None,
) -> pd.DataFrame:
    """The bounce-test metrics per corner and axle (see :data:`METRICS` for each definition).

    Per corner: bump steer, bump camber, recession, track change, wheel rate, ride rate, spring and
    damper motion ratios, ride frequency, side-view angles; front corners also bump caster and the
    steering-axis geometry at set-up (caster, KPI, scrub radius, trail). Per axle: kinematic roll-centre
    height, anti-dive / anti-lift (braking, front share ``brake_front``, else the vehicle file's
    ``brakes.front_share``) and anti-squat / anti-lift (drive, front share ``drive_front``, else
    ``driveline.front_share``). Fits over ``window_mm`` of wheel travel (ride rate: of table
    z) around the set-up position, using only the samples of ``phase``. Ride frequency and the anti
    metrics need the vehicle data (masses, CoG height): ``vehicle`` (a loaded vehicle or its parsed
    JSON), else the snapshot the result carries (metadata ``vehicle_data``); NaN without it.
    """
    mask = _phase_samples(result, phase)
    data = _vehicle_data(result, vehicle) if mask is not None else None
    if mask is None:
        base = {c: dict.fromkeys(_BOUNCE_BASE, math.nan) for c in CORNERS}
        geometry = {c: dict.fromkeys((*_corner_geometry_names(c), "_roll centre"), math.nan) for c in CORNERS}
    else:
        base = {c: _base_bounce_values(result, c, mask, window_mm) for c in CORNERS}
        geometry = {c: _corner_geometry(result, c, mask, window_mm, data, base[c]["ride rate"]) for c in CORNERS}
    rows = [_row(name, c, base[c][name]) for name in _BOUNCE_BASE for c in CORNERS]
    rows += [_row(name, c, geometry[c][name]) for name in _CORNER_GEOMETRY for c in CORNERS if name in geometry[c]]
    for axle, corners in AXLES.items():
        rows.append(_row("kinematic roll centre height", axle,
                         float(np.mean([geometry[c]["_roll centre"] for c in corners]))))
    wheelbase, _ = _setup_geometry(result) if mask is not None else (math.nan, math.nan)
    cog_height = _vehicle_number(data, "mass.cog_z_mm") * MM
    if brake_front is None:
        brake_front = _vehicle_number(data, "brakes.front_share")
    if drive_front is None:
        drive_front = _vehicle_number(data, "driveline.front_share")
    rows += _anti_rows(geometry, wheelbase, cog_height, brake_front, drive_front)
    return _frame(rows)


def _suspension_roll_stiffness(result: ResultLike, corners: tuple[str, ...], mask: np.ndarray, moment: np.ndarray,
                               window_deg: tuple[float, float]) -> float:
    """-d(moment)/d(suspension roll), the moment that of the pads' vertical loads: the body's roll relative to
    the axle's wheel centres (deg) from the wheel travels over the wheel-centre track at set-up; NaN without
    the travel channels or set-up offsets."""
    left, right = corners
    try:
        travel = {c: np.asarray(result.get_channel(f"{c} wheel travel"))[mask] for c in corners}
    except ChannelError:
        return math.nan
    track = _setup_value(result, f"{left} wheel centre y") - _setup_value(result, f"{right} wheel centre y")
    if not (track and math.isfinite(track)):
        return math.nan
    roll = np.degrees((travel[right] - travel[left]) / track)
    return -linear_gradient(roll, moment, window_deg).slope


def roll_metrics(
    result: ResultLike,
    window_deg: tuple[float, float] = (-2.0, 2.0),
    phase: str = "roll",
) -> pd.DataFrame:
    """Roll stiffness per axle and total and its distribution from a roll test; its tyre lean part; the
    suspension alone.

    Per axle, the pads' roll moment about the ground x axis is that of their vertical loads, sum of y * Fz,
    plus their moments, sum of Mx (pad loads on the tyres; Fy acts in the ground plane and adds nothing
    about the ground x axis), with y the contact-point y in ground axes (channel ``<corner> contact point
    y``; if the result lacks it, as a measurement through a channel map does, the wheel's lowest point
    formed from the wheel centre and camber, :func:`_contact_mm`). Roll
    stiffness = -d(both)/d(table roll), tyre lean roll stiffness = -d(sum of Mx)/d(table roll), suspension
    roll stiffness = -d(sum of y * Fz)/d(suspension roll), each over ``window_deg``, using only the samples
    of ``phase`` (see :data:`METRICS`).
    """
    mask = _phase_samples(result, phase)
    kinds = ("roll stiffness", "tyre lean roll stiffness", "suspension roll stiffness")
    values: dict[str, dict[str, float]] = {kind: {} for kind in kinds}
    for axle, corners in AXLES.items():
        if mask is None:
            for kind in kinds:
                values[kind][axle] = math.nan
            continue
        roll = result.get_channel("table roll")[mask]
        vertical = np.zeros(int(np.count_nonzero(mask)))
        pad_mx = np.zeros_like(vertical)
        for c in corners:
            vertical += _contact_y_m(result, c)[mask] * result.get_channel(f"{c} Fz")[mask]
            pad_mx += _optional(result, f"{c} Mx", mask)
        values["roll stiffness"][axle] = -linear_gradient(roll, vertical + pad_mx, window_deg).slope
        values["tyre lean roll stiffness"][axle] = -linear_gradient(roll, pad_mx, window_deg).slope
        values["suspension roll stiffness"][axle] = _suspension_roll_stiffness(result, corners, mask, vertical,
                                                                               window_deg)
    rows = []
    stiffness = values["roll stiffness"]
    total = stiffness["F"] + stiffness["R"]
    for kind in kinds:
        rows += [_row(kind, axle, value) for axle, value in values[kind].items()]
        rows.append(_row(kind, "total", values[kind]["F"] + values[kind]["R"]))
        if kind == "roll stiffness":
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
    runs = branches(x)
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


def _first_extremes(loads: dict[str, np.ndarray]) -> dict[str, float]:
    """Each corner's signed load at the first extreme of the excitation (what :func:`_load_case`
    reads): the first sample at which some corner's load reaches 99.9 % of the largest magnitude of
    any corner, so that the +A and -A peaks of a loop, equal but for round-off, never mix up the
    corners' signs."""
    loads = {c: np.asarray(v, dtype=float) for c, v in loads.items()}
    sizes = {v.size for v in loads.values()}
    if not loads or sizes == {0} or len(sizes) != 1:
        return {c: float(v[int(np.argmax(np.abs(v)))]) if v.size else 0.0 for c, v in loads.items()}
    magnitude = np.max(np.abs(np.vstack(list(loads.values()))), axis=0)
    k = int(np.argmax(magnitude >= 0.999 * magnitude.max()))
    return {c: float(v[k]) for c, v in loads.items()}


def _hub_fx_kn(result: ResultLike, mask: np.ndarray) -> dict[str, np.ndarray] | None:
    """Hub Fx per corner (kN) in the samples of ``mask``: from the inputs the run recorded, else from
    the schedule the result holds (its own, whatever workbook or amplitude it came from); None when
    the result has neither."""
    inputs = getattr(result, "inputs", {}) or {}
    if all(f"{c}.hub_Fx" in inputs for c in CORNERS):
        return {c: np.asarray(inputs[f"{c}.hub_Fx"])[mask] / 1000.0 for c in CORNERS}
    schedule = getattr(result, "schedule", None)
    if schedule is None:
        return None
    t = np.asarray(result.time)
    if schedule.n_samples != t.size or not np.allclose(schedule.times, t, atol=1e-9):
        return None
    values = schedule.real_values([f"{c}.hub_Fx" for c in CORNERS], [0.0] * 4)  # hub loads start at 0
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
    first = _first_extremes(loads)
    case = case or _load_case(first)
    biggest = max(abs(v) for v in first.values())
    loaded = [c for c in CORNERS if biggest > 0 and abs(first[c]) > 0.05 * biggest]
    for base, channel, scale in responses:
        for c in loaded:
            x = loads[c]
            fit = _fit_channel(result, x, f"{c} {channel}", mask, _rel_window(x, window_fraction))
            rows.append(_row(f"{base} ({case})", c, fit.slope * scale))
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
    """Lateral force toe and camber (deg/kN), lateral compliance (mm/kN) and stiffness (N/mm) at the wheel
    centre and at the contact patch per loaded corner; in phase also the force roll-centre height per axle.

    x = the corner's pad Fy in kN; the fit window is +-``window_fraction`` of that corner's load
    amplitude around set-up. ``case`` (``in phase``, ``anti phase``, ``left wheels``, ``right
    wheels``) is found from the signs of the loads when None.
    """
    import pandas as pd

    mask = _phase_samples(result, phase)
    loads = _pad(result, "Fy", mask, 1e-3)
    responses = [("lateral force toe", "toe", 1.0), ("lateral force camber", "camber", 1.0),
                 ("lateral compliance", "wheel centre y", 1.0),
                 ("lateral compliance at contact patch", "contact point y", 1.0)]
    frame = _compliance(result, phase, loads, mask, responses, window_fraction, case)
    stiffness = _lateral_stiffness(frame)
    frames = [frame, stiffness]
    if mask is not None and loads is not None and (case or _load_case(_first_extremes(loads))) == "in phase":
        frames.append(_frame([_row("force roll centre height", axle, _force_roll_centre(result, mask, loads, axle,
                                                                                         window_fraction))
                              for axle in AXLES]))
    return pd.concat(frames, ignore_index=True)


def _lateral_stiffness(compliance: pd.DataFrame) -> pd.DataFrame:
    """Lateral stiffness rows (N/mm = 1000 / (mm/kN)) from the lateral compliance rows."""
    rows = []
    for metric, location, value in compliance[["metric", "location", "value"]].itertuples(index=False):
        for base, name in (("lateral compliance (", "lateral stiffness ("),
                           ("lateral compliance at contact patch (", "lateral stiffness at contact patch (")):
            if str(metric).startswith(base):
                v = float(value)
                # Below 1e-6 mm/kN the compliance is round-off of a rigid (kinematic) suspension: infinite.
                stiff = math.nan if not math.isfinite(v) else (math.inf if abs(v) < 1e-6 else 1000.0 / v)
                rows.append(_row(name + str(metric)[len(base):], str(location), stiff))
    return _frame(rows)


def _force_roll_centre(
    result: ResultLike, mask: np.ndarray, loads: dict[str, np.ndarray], axle: str, window_fraction: float
) -> float:
    """h (mm) = -(t/2) d(Fz_left - Fz_right)/d(Fy_left + Fy_right) of one axle (see METRICS)."""
    left, right = AXLES[axle]
    total = loads[left] + loads[right]  # kN
    try:
        diff = result.get_channel(f"{left} Fz")[mask] - result.get_channel(f"{right} Fz")[mask]  # N
    except ChannelError:
        return math.nan
    window = _rel_window(total, window_fraction)
    half_track = 0.5 * (_fit(total, _contact_y_m(result, left)[mask], window).intercept
                        - _fit(total, _contact_y_m(result, right)[mask], window).intercept)  # m
    return -half_track * _fit(total, diff, window).slope  # m * N/kN = mm


def longitudinal_compliance_metrics(
    result: ResultLike, window_fraction: float = 0.5, case: str | None = None
) -> pd.DataFrame:
    """Braking (pad Fx, phase ``braking``) and traction (hub Fx, phase ``traction``) force toe
    (deg/kN) and wheel-centre x compliance (mm/kN) per loaded corner; a phase not in the result
    gives NaN rows. The traction hub force is not a channel: it comes from the recorded inputs or
    from the schedule the result holds (see :func:`_hub_fx_kn`); NaN when neither is known."""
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
        return _setup_value(result, f"{c} wheel centre {axis}") / 1000.0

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
    """Overall steering ratio and rack travel per handwheel turn around centre; Ackermann % and the
    instantaneous steering ratio at ``ackermann_at_deg`` of handwheel.

    Steering ratio = 1 / slope of the mean front road-wheel steer against handwheel angle over
    ``window_deg``. Ackermann: the steer angles at +-``ackermann_at_deg`` are the averaged branches'
    values there (a fit over +-5 deg of handwheel around it), counted from straight ahead (minus the
    same fit at 0 deg); in a left turn (+) the inner wheel is FL, in a right turn FR; the result is the
    mean of both turns. The instantaneous ratio is 1 / the slope of that fit of the mean steer, the mean
    of both turns. Rack travel per turn = 360 * the slope of rack travel (mm) against handwheel (deg).
    """
    names = ("steering ratio", "Ackermann", "rack travel per handwheel turn", "instantaneous steering ratio")
    mask = _phase_samples(result, phase)
    if mask is None:
        return _frame([_row(name, "F", math.nan) for name in names])
    hw = result.get_channel("handwheel angle")[mask]
    fl = result.get_channel("FL steer")[mask]
    fr = result.get_channel("FR steer")[mask]
    mean = 0.5 * (fl + fr)
    ratio = _inverse(_fit(hw, mean, window_deg).slope)
    rack = 360.0 * _fit_channel(result, hw, "rack travel", mask, window_deg).slope
    a = float(ackermann_at_deg)
    local = [_inverse(_fit(hw, mean, (at - 5.0, at + 5.0), at).slope) for at in (a, -a)]
    wheelbase, track = _setup_geometry(result)
    values = []
    # Steer is counted from straight ahead: static toe sets the wheels apart by twice the toe there.
    centre = {id(w): _fit(hw, w, (-5.0, 5.0), 0.0).intercept for w in (fl, fr)}
    for sign, inner, outer in ((1.0, fl, fr), (-1.0, fr, fl)):
        at = sign * a
        win = (at - 5.0, at + 5.0)
        d_in = sign * (_fit(hw, inner, win, at).intercept - centre[id(inner)])
        d_out = sign * (_fit(hw, outer, win, at).intercept - centre[id(outer)])
        values.append(_ackermann(d_in, d_out, wheelbase, track))
    return _frame([_row("steering ratio", "F", ratio), _row("Ackermann", "F", float(np.mean(values))),
                   _row("rack travel per handwheel turn", "F", rack),
                   _row("instantaneous steering ratio", "F", float(np.mean(local)))])


def _inverse(slope: float) -> float:
    return 1.0 / slope if slope and math.isfinite(slope) else math.nan


def _fit_channel(result: ResultLike, x: np.ndarray, channel: str, mask: np.ndarray,
                 window: tuple[float, float]) -> Gradient:
    """:func:`_fit` of a channel against x, NaN when the result does not record the channel (a contact
    point: nor the wheel centre it is formed from, :func:`_contact_mm`)."""
    corner, _, rest = channel.partition(" ")
    try:
        if rest in ("contact point x", "contact point y"):
            y = _contact_mm(result, corner, rest[-1])[mask]
        else:
            y = result.get_channel(channel)[mask]
    except ChannelError:
        return _NAN_GRADIENT
    return _fit(x, y, window)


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


_WHEEL_TRAVEL_PHASES = {"single_wheel": "single wheel rate", "opposite_wheel": "opposite wheel rate"}


def single_wheel_metrics(
    result: ResultLike, window_mm: tuple[float, float] = (-20.0, 20.0), phase: str | None = None
) -> pd.DataFrame:
    """Wheel rate (N/mm) of each travelled corner: those whose wheel-travel range is at least 90 %
    of the largest (FL in test 8.1, RL in 8.2, both wheels of the axle in 8.3 and 8.4). The phase
    (default: the first of ``single_wheel`` and ``opposite_wheel`` the result has) names the metric:
    single wheel rate, or opposite wheel rate (the wheels moving against each other, the anti-roll
    bar or twist beam working)."""
    if phase is None:
        phase = next((p for p in _WHEEL_TRAVEL_PHASES if p in result.phases), "single_wheel")
    name = _WHEEL_TRAVEL_PHASES.get(phase, "single wheel rate")
    mask = _phase_samples(result, phase)
    if mask is None:
        return _frame([_row(name, c, math.nan) for c in CORNERS])
    travel = {c: result.get_channel(f"{c} wheel travel")[mask] for c in CORNERS}
    span = {c: float(np.ptp(v)) for c, v in travel.items()}
    top = max(span.values())
    rows = [
        _row(name, c, _fit(travel[c], result.get_channel(f"{c} Fz")[mask], window_mm).slope)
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
    "pitch": "6", "steering": "7", "single_wheel": "8", "opposite_wheel": "8",
}


def _test_label(result: ResultLike, index: int) -> str:
    metadata = getattr(result, "metadata", {}) or {}
    return str(metadata.get("test_no") or metadata.get("schedule") or index)


def suite_metrics(results: Iterable[ResultLike] | Mapping[str, ResultLike]) -> pd.DataFrame:
    """The metrics of several results in one table: :func:`standard_metrics` of each, with a first
    column ``test`` (the key of a mapping, else the result's metadata ``test_no``, else its schedule
    name, else its position from 1), in the order given."""
    import pandas as pd

    items = list(results.items()) if isinstance(results, Mapping) else [
        (None, r) for r in results
    ]
    frames = []
    for k, (key, result) in enumerate(items, 1):
        frame = standard_metrics(result)
        frame.insert(0, "test", str(key) if key is not None else _test_label(result, k))
        frames.append(frame)
    if not frames:
        return _frame([]).assign(test=[])[["test", "metric", "location", "value", "unit", "description"]]
    return pd.concat(frames, ignore_index=True)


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
