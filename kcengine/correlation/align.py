"""Alignment of a measurement with the simulation of the same test, by the excitation.

A physical rig starts its cycle at its own moment, records at its own rate and may run more or fewer
loops than the simulation: the two are lined up by the excitation (table z in a bounce test, table
roll in a roll test, the pad load in a compliance test, ...), not by their clocks.

- The excitation channel of a test is that of its Excitation column (:data:`EXCITATION_CHANNELS`);
  per-corner excitations use the first loaded corner. The rig records no hub load, so a hub excitation
  is followed by the wheel-centre motion it drives.
- The shift (measured time = simulated time + shift) is found in two steps: a coarse one from the
  moment each excitation first passes a quarter of its amplitude (this picks the first cycle of each,
  however many loops either has), then the cross-correlation of the two excitations on a common uniform
  grid (the finer of the two sample intervals), normalised over the overlap, within a quarter cycle of
  the coarse shift, and refined to a fraction of a sample by a parabola through the peak and its two
  neighbours.
- Loops: the simulation's from its sweep phase and the test's cycle time, the measurement's from the
  peaks of its excitation after the aligned start (limited by where its samples end); the comparison
  covers the cycles both have (:attr:`Alignment.cycles_compared`), from the start of the sweep.
- Sample rates: each side's metrics are computed on its own samples (the measured view has the
  simulation's phases moved by the shift); channel errors take the measurement interpolated linearly
  at the simulation's sample times (:meth:`Alignment.measured_at`).
- Set-up offsets: each side keeps its own (what its result holds); kcrig channels relative to set-up
  read zero there on both sides, and :mod:`.compare` sets the offsets side by side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ChannelError, KcrigError
from ..results.result import KCResult
from ..spec.kctest import KCTest
from ..spec.layout import CORNERS

__all__ = ["EXCITATION_CHANNELS", "Alignment", "align", "estimate_shift", "excitation_channel"]

EXCITATION_CHANNELS: Mapping[str, str] = {
    "table_z": "table z",
    "table_roll": "table roll",
    "table_pitch": "table pitch",
    "pad_x": "{c} pad x",
    "pad_y": "{c} pad y",
    "pad_yaw": "{c} pad yaw",
    "pad_Fx": "{c} Fx",
    "pad_Fy": "{c} Fy",
    "pad_Mz": "{c} Mz",
    # No hub load channel: the wheel-centre motion (or wheel angle) each hub load drives.
    "hub_Fx": "{c} wheel centre x",
    "hub_Fy": "{c} wheel centre y",
    "hub_Fz": "{c} wheel centre z",
    "hub_Mx": "{c} camber",
    "hub_My": "{c} spin",
    "hub_Mz": "{c} toe",
    "handwheel_angle": "handwheel angle",
    "handwheel_torque": "handwheel torque",
    "wheel_travel": "{c} wheel travel",
}
"""Excitation (the Excitation column of the Tests sheet) -> the channel that follows it; ``{c}`` is the
first loaded corner."""

ONSET_FRACTION = 0.25
"""The coarse shift: where each excitation first passes this fraction of its amplitude."""

PEAK_FRACTION = 0.5
"""A loop of the measurement counts by its peak: the excitation beyond this fraction of its amplitude."""

MAX_GRID_POINTS = 400_000
"""The common grid of the cross-correlation has at most this many points (a coarser step beyond)."""


def excitation_channel(test: KCTest) -> str:
    """The channel name that follows the excitation of ``test`` (see :data:`EXCITATION_CHANNELS`)."""
    pattern = EXCITATION_CHANNELS.get(test.excitation)
    if pattern is None:
        raise KcrigError(
            f"test {test.test_no}: excitation {test.excitation!r} has no channel to align by "
            f"(a set-up test is not compared; expected one of {', '.join(EXCITATION_CHANNELS)})"
        )
    if "{c}" in pattern:
        return pattern.format(c=test.loaded_corners()[0])
    return pattern


@dataclass(frozen=True, eq=False)
class Alignment:
    """How a measurement lines up with its simulation (see the module docstring).

    ``shift``: measured time - simulated time (s). ``window``: the compared span in simulated time (s), the
    sweep phase ``phase`` over ``cycles_compared`` cycles of ``cycle_time`` from its start. ``measured`` and
    ``simulated``: views of the two results with that sweep phase (the measured view's phases moved by the
    shift into its own time; its other data as read). ``rate_*``: sample rates (Hz). ``notes``: what the
    alignment had to assume or supply, in words.
    """

    excitation: str
    unit: str
    shift: float
    window: tuple[float, float]
    phase: str
    cycle_time: float
    cycles_measured: int
    cycles_simulated: int
    rate_measured: float
    rate_simulated: float
    measured: KCResult = field(repr=False)
    simulated: KCResult = field(repr=False)
    notes: tuple[str, ...] = ()

    @property
    def cycles_compared(self) -> int:
        """The cycles both sides have (the first ones of each)."""
        return min(self.cycles_measured, self.cycles_simulated)

    def simulated_times(self) -> np.ndarray:
        """The simulation's sample times within :attr:`window` (s)."""
        t = self.simulated.time
        lo, hi = self.window
        tol = 1e-9 * max(1.0, abs(hi))
        return t[(t >= lo - tol) & (t <= hi + tol)]

    def measured_at(self, channel: str, times: np.ndarray | None = None) -> np.ndarray:
        """A measured channel at simulated ``times`` (default :meth:`simulated_times`), interpolated
        linearly in the measurement's own time (shifted); NaN outside its samples."""
        times = self.simulated_times() if times is None else np.asarray(times, dtype=float)
        t = self.measured.time
        y = self.measured.get_channel(channel)
        return np.interp(times + self.shift, t, y, left=math.nan, right=math.nan)

    def describe(self) -> str:
        """One paragraph for people: the excitation, shift, rates and loops."""
        cycles = (f"{self.cycles_compared} cycle{'s' if self.cycles_compared != 1 else ''} compared "
                  f"(measured {self.cycles_measured}, simulated {self.cycles_simulated}, "
                  f"{self.cycle_time:.6g} s each, from the start of phase {self.phase!r})")
        text = (f"aligned by {self.excitation} [{self.unit}]: measured time = simulated time "
                f"{'+' if self.shift >= 0 else '-'} {abs(self.shift):.6g} s; sample rates measured "
                f"{self.rate_measured:.6g} Hz, simulated {self.rate_simulated:.6g} Hz; {cycles}")
        return "; ".join([text, *self.notes])


def _rate(time: np.ndarray) -> float:
    return 1.0 / float(np.median(np.diff(time))) if time.size > 1 else math.nan


def _centre_and_amplitude(x: np.ndarray) -> tuple[float, float]:
    """The excitation's centre (its set-up value: standard excitations sweep +-A about it) and amplitude,
    from the 1st and 99th percentiles so that a noise spike moves neither."""
    lo, hi = np.nanpercentile(x, [1.0, 99.0])
    return 0.5 * float(lo + hi), 0.5 * float(hi - lo)


def _onset(t: np.ndarray, x: np.ndarray, centre: float, amplitude: float) -> tuple[float, int]:
    """The first time (interpolated) and sign at which x passes ONSET_FRACTION of its amplitude."""
    level = ONSET_FRACTION * amplitude
    beyond = np.flatnonzero(np.abs(x - centre) > level)
    if not beyond.size:
        raise KcrigError("excitation never leaves its set-up value")
    k = int(beyond[0])
    sign = 1 if x[k] > centre else -1
    if k == 0:
        return float(t[0]), sign
    x0, x1 = (x[k - 1] - centre) * sign, (x[k] - centre) * sign
    frac = (level - x0) / (x1 - x0) if x1 != x0 else 0.0
    return float(t[k - 1] + frac * (t[k] - t[k - 1])), sign


def _on_grid(t: np.ndarray, x: np.ndarray, dt: float) -> tuple[float, np.ndarray]:
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    grid = t[0] + dt * np.arange(n)
    return float(t[0]), np.interp(grid, t, x)


def _finite(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = np.isfinite(t) & np.isfinite(x)
    return t[keep], x[keep]


def estimate_shift(
    t_measured: np.ndarray,
    x_measured: np.ndarray,
    t_simulated: np.ndarray,
    x_simulated: np.ndarray,
    *,
    search: float | None = None,
) -> float:
    """The shift (s) with x_measured(t + shift) ~ x_simulated(t), by the excitation (module docstring).

    ``search``: how far (s) from the coarse shift the cross-correlation looks (default: a quarter of the
    simulated record, so one that holds a single cycle cannot slip by a whole cycle of the measurement).
    """
    tm, xm = _finite(np.asarray(t_measured, float), np.asarray(x_measured, float))
    ts, xs = _finite(np.asarray(t_simulated, float), np.asarray(x_simulated, float))
    if tm.size < 3 or ts.size < 3:
        raise KcrigError(f"alignment needs 3 samples or more of the excitation on each side, got "
                         f"{tm.size} measured and {ts.size} simulated")
    cm, am = _centre_and_amplitude(xm)
    cs, a_s = _centre_and_amplitude(xs)
    if not (am > 0 and a_s > 0):
        raise KcrigError("alignment: the excitation does not move on the "
                         + ("measured" if not am > 0 else "simulated") + " side")
    onset_m, sign_m = _onset(tm, xm, cm, am)
    onset_s, sign_s = _onset(ts, xs, cs, a_s)
    if sign_m != sign_s:
        raise KcrigError("alignment: the measured excitation starts the other way round from the simulated one "
                         "(check the channel's sign in the channel map)")
    coarse = onset_m - onset_s
    dt = min(1.0 / _rate(tm), 1.0 / _rate(ts))
    span = max(tm[-1] - tm[0], ts[-1] - ts[0])
    dt = max(dt, span / MAX_GRID_POINTS)
    start_m, gm = _on_grid(tm, (xm - cm) / am, dt)
    start_s, gs = _on_grid(ts, (xs - cs) / a_s, dt)
    reach = 0.25 * (ts[-1] - ts[0]) if search is None else float(search)
    # Lag k pairs gm[j + k] with gs[j]: shift = start_m - start_s + k dt.
    k_coarse = (coarse - (start_m - start_s)) / dt
    k_lo = int(math.floor(k_coarse - reach / dt))
    k_hi = int(math.ceil(k_coarse + reach / dt))
    lags, score = _normalised_correlation(gm, gs, k_lo, k_hi)
    if not lags.size or not np.any(np.isfinite(score)):
        raise KcrigError("alignment: the measured and simulated excitations do not overlap")
    i = int(np.nanargmax(score))
    offset = 0.0
    if 0 < i < score.size - 1 and np.all(np.isfinite(score[i - 1 : i + 2])):
        left, mid, right = score[i - 1], score[i], score[i + 1]
        curvature = left - 2.0 * mid + right
        if curvature < 0:
            offset = 0.5 * (left - right) / curvature
    return start_m - start_s + (float(lags[i]) + offset) * dt


def _correlate(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The full cross-correlation c[n_b - 1 + k] = sum_j a[j + k] b[j] (by FFT; numpy's own, since
    importing scipy.signal costs seconds)."""
    n = a.size + b.size - 1
    size = 1 << (n - 1).bit_length()
    return np.fft.irfft(np.fft.rfft(a, size) * np.fft.rfft(b[::-1], size), size)[:n]


def _normalised_correlation(a: np.ndarray, b: np.ndarray, k_lo: int, k_hi: int) -> tuple[np.ndarray, np.ndarray]:
    """sum a[j + k] b[j] / sqrt(sum a^2 sum b^2), the sums over the overlap, for lags k_lo..k_hi."""
    ones_a, ones_b = np.ones_like(a), np.ones_like(b)
    full = _correlate(a, b)
    energy_a = _correlate(a * a, ones_b)  # a's energy over the overlap at each lag
    energy_b = _correlate(ones_a, b * b)
    counts = _correlate(ones_a, ones_b)
    lags = np.arange(-(b.size - 1), a.size)
    # Overlaps of less than a tenth of the shorter record are no evidence either way.
    keep = (lags >= k_lo) & (lags <= k_hi) & (counts >= 0.1 * min(a.size, b.size) - 0.5)
    with np.errstate(invalid="ignore", divide="ignore"):
        score = full / np.sqrt(np.clip(energy_a, 0.0, None) * np.clip(energy_b, 0.0, None))
    return lags[keep], score[keep]


def _sweep_phase(simulated: KCResult, test: KCTest) -> tuple[str, tuple[float, float]]:
    if test.phase not in simulated.phases:
        raise KcrigError(
            f"test {test.test_no}: the simulated result has no phase {test.phase!r} (its phases: "
            f"{', '.join(simulated.phases) or 'none'}); is it the result of this test?"
        )
    return test.phase, simulated.phases[test.phase]


PERIOD_TOLERANCE = 0.02
"""The measured loops may last the test's cycle time within this fraction; beyond it the alignment refuses
(the rig ran another cycle time, or another test)."""


def _peaks(t: np.ndarray, x: np.ndarray, centre: float, amplitude: float, sign: int) -> list[float]:
    """The times at which x enters its excursions beyond PEAK_FRACTION of the amplitude on the side
    ``sign`` (one per loop); an excursion ends when x comes back below half that level (noise at the
    level makes no second one)."""
    d = (x - centre) * sign
    high, low = PEAK_FRACTION * amplitude, 0.5 * PEAK_FRACTION * amplitude
    entries, inside = [], False
    for time, value in zip(t[np.isfinite(d)], d[np.isfinite(d)], strict=True):
        if not inside and value > high:
            entries.append(float(time))
            inside = True
        elif inside and value < low:
            inside = False
    return entries


def _check_period(entries: list[float], period: float, test: KCTest) -> None:
    if len(entries) < 2:
        return
    measured = float(np.median(np.diff(entries)))
    if abs(measured - period) > PERIOD_TOLERANCE * period:
        raise KcrigError(
            f"test {test.test_no}: the measured loops last {measured:.6g} s, the test's cycle time is "
            f"{period:.6g} s: the rig ran another cycle time (or another test)"
        )


def _view(result: KCResult, phases: Mapping[str, tuple[float, float]], metadata: Mapping[str, Any],
          inputs: Mapping[str, np.ndarray] | None = None, setup_offsets: Mapping[str, float] | None = None) -> KCResult:
    """The same samples with other phases and metadata (no copy of the data), and set-up offsets added."""
    return KCResult(result.time, result.data, result.channels, {**result.setup_offsets, **(setup_offsets or {})}, phases,
                    result.vehicle_name, metadata, result.log,
                    inputs if inputs is not None else result.inputs, result.schedule)


def align(measured: KCResult, simulated: KCResult, test: KCTest) -> Alignment:
    """Line ``measured`` up with ``simulated`` (both results of ``test``) by the test's excitation.

    Raises :class:`~kcengine.errors.KcrigError` when either lacks the excitation channel, the simulation
    lacks the test's sweep phase, or the measurement does not hold one whole cycle from the aligned start.
    """
    channel = excitation_channel(test)
    sides = {}
    for side, result in (("measured", measured), ("simulated", simulated)):
        try:
            sides[side] = np.asarray(result.get_channel(channel), dtype=float)
        except ChannelError as exc:
            raise KcrigError(f"test {test.test_no}: the {side} result has no excitation channel "
                             f"{channel!r} to align by ({exc})") from None
    unit = simulated.channel(channel).unit
    phase, (t0, t1) = _sweep_phase(simulated, test)
    period = float(test.cycle_time)
    cycles_sim = max(1, round((t1 - t0) / period))
    ts, xs = simulated.time, sides["simulated"]
    xm = sides["measured"]
    centre, amplitude = _centre_and_amplitude(xm[np.isfinite(xm)])
    _, sign = _onset(ts, xs, *_centre_and_amplitude(xs))
    # The loops' length first: the shift's search relies on the cycles being alike.
    _check_period(_peaks(measured.time, xm, centre, amplitude, sign), period, test)
    shift = estimate_shift(measured.time, xm, ts, xs, search=0.25 * period)
    cycles_meas = _measured_cycles(measured.time, xm, t0 + shift, period, (centre, amplitude, sign), test)
    compared = min(cycles_meas, cycles_sim)
    window = (t0, t0 + compared * period)

    notes: list[str] = []
    metadata = _measured_metadata(measured, simulated, test, notes)
    phases_m = {name: (a + shift, b + shift) for name, (a, b) in simulated.phases.items() if name != phase}
    phases_m[phase] = (window[0] + shift, window[1] + shift)
    inputs = _hub_inputs(measured, simulated, shift, notes)
    loads = _setup_loads(measured, simulated, shift, (t0 + shift, t0 + shift), notes)
    measured_view = _view(measured, phases_m, metadata, inputs, loads)
    phases_s = dict(simulated.phases)
    phases_s[phase] = window
    simulated_view = _view(simulated, phases_s, simulated.metadata)
    return Alignment(channel, unit, float(shift), window, phase, period, cycles_meas, cycles_sim,
                     _rate(measured.time), _rate(simulated.time), measured_view, simulated_view, tuple(notes))


def _measured_cycles(t: np.ndarray, x: np.ndarray, start: float, period: float, level: tuple[float, float, int],
                     test: KCTest) -> int:
    """The whole cycles the measurement holds from ``start`` (its time): by its peaks, and no more than
    its samples last (a cycle is whole when its last sample comes within a sample and a half of its end:
    sampled per loop, a loop's last sample is one step before the next loop's first, and the shift is
    known to a fraction of a sample). Raises when it starts too late or holds none."""
    step = 1.0 / _rate(t)
    if t[0] > start + 0.5 * step:
        raise KcrigError(
            f"test {test.test_no}: the measurement starts at {t[0]:.6g} s, after the aligned start "
            f"of the sweep ({start:.6g} s in its time): its first cycle is incomplete"
        )
    after = t >= start - 1e-9
    by_peaks = len(_peaks(t[after], x[after], *level))
    by_time = int(math.floor((t[-1] - start + 1.5 * step) / period + 1e-6))
    cycles = min(by_peaks, by_time)
    if cycles < 1:
        raise KcrigError(
            f"test {test.test_no}: the measurement holds no whole cycle of {period:.6g} s after the aligned start "
            f"of the sweep ({start:.6g} s in its time; its samples end at {t[-1]:.6g} s)"
        )
    return cycles


def _measured_metadata(measured: KCResult, simulated: KCResult, test: KCTest, notes: list[str]) -> dict[str, Any]:
    """The measured view's metadata: the test number, and from the simulation what the metrics need and a
    rig file seldom carries (each said in ``notes``)."""
    metadata = dict(measured.metadata)
    metadata["test_no"] = test.test_no
    if "vehicle_data" not in metadata and simulated.vehicle_data is not None:
        metadata["vehicle_data"] = simulated.vehicle_data
        notes.append("masses and CoG height for the measured metrics from the simulated vehicle")
    if not _has_wheel_centres(measured):
        # The measured view's own set-up values first (a file's setup_values, its offsets), then the simulation's.
        given = dict(metadata.get("setup_values") or {})
        filled = False
        for axis in ("x", "y", "z"):
            key = f"wc_{axis}"
            values = dict(given.get(key) or {})
            for c in CORNERS:
                if not math.isfinite(_offset_m(measured, f"{c} wheel centre {axis}")) and \
                        not math.isfinite(float(values.get(c, math.nan))):
                    values[c] = _offset_m(simulated, f"{c} wheel centre {axis}")
                    filled = True
            given[key] = values
        metadata["setup_values"] = given
        if filled:
            notes.append("wheel-centre positions at set-up (wheelbase, track, heights) for the measured metrics "
                         "from the simulation's set-up")
    return metadata


def _setup_loads(measured: KCResult, simulated: KCResult, shift: float, start: tuple[float, float],
                 notes: list[str]) -> dict[str, float]:
    """The set-up offsets of the measured pad Fz a mapped file lacks (it gives the load absolute, not its
    value at set-up): the median of the measured load over the simulation's hold before the sweep (moved
    by the shift), else its value at the aligned start of the sweep."""
    t = measured.time
    hold = simulated.phases.get("hold")
    lo, hi = (hold[0] + shift, hold[1] + shift) if hold is not None else start
    within = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    loads: dict[str, float] = {}
    for c in CORNERS:
        name = f"{c} Fz"
        try:
            have = measured.setup_offset(name)
            fz = np.asarray(measured.get_channel(name), dtype=float)
        except ChannelError:
            continue
        if have is not None and math.isfinite(have):
            continue
        picked = fz[within & np.isfinite(fz)]
        value = float(np.median(picked)) if picked.size else float(np.interp(start[1], t, fz))
        if math.isfinite(value):
            loads[name] = value
    if loads:
        notes.append("set-up pad Fz of the measurement: its own load " + (
            f"over the hold before the sweep ({lo:.6g}..{hi:.6g} s in its time)" if hold is not None
            else f"at the aligned start of the sweep ({start[1]:.6g} s in its time)"))
    return loads


def _offset_m(result: KCResult, channel: str) -> float:
    try:
        value = result.setup_offset(channel)
    except ChannelError:
        return math.nan
    return math.nan if value is None else float(value) / 1000.0


def _has_wheel_centres(result: KCResult) -> bool:
    """True when the result holds the wheel-centre set-up offsets of every corner (the metrics' wheelbase,
    track and wheel-centre heights)."""
    return all(math.isfinite(_offset_m(result, f"{c} wheel centre {axis}")) for c in CORNERS for axis in ("x", "y", "z"))


def _hub_inputs(measured: KCResult, simulated: KCResult, shift: float, notes: list[str]) -> Mapping[str, np.ndarray]:
    """The hub loads of a traction test for the measured metrics: the rig records no hub load channel, so
    the simulation's commanded hub Fx (its schedule) at the measured sample times, moved by the shift."""
    names = [f"{c}.hub_Fx" for c in CORNERS]
    if all(n in measured.inputs for n in names):
        return measured.inputs
    schedule = simulated.schedule
    if schedule is None or "traction" not in simulated.phases:
        return measured.inputs
    values = schedule.real_values(names, [0.0] * len(names))
    times = schedule.times
    inputs = dict(measured.inputs)
    for j, name in enumerate(names):
        inputs[name] = np.interp(measured.time - shift, times, values[:, j])
    notes.append("hub Fx of the measurement: the commanded one (the simulation's schedule, shifted)")
    return inputs
