"""Comparison of a measured K&C test with its simulation: channel by channel and metric by metric.

::

    from kcengine.correlation.compare import compare

    result = compare(measured, simulated, CreateKCTest("4.1"))
    print(result.metrics_table())          # measured, simulated, delta, delta %, band, flag
    result.out_of_band                     # the metrics outside their tolerance bands

The two are lined up by the excitation first (:func:`kcengine.correlation.align.align`) and compared over
the cycles both have. Signs: delta = simulated - measured (the model's error, the measurement taken as
the truth), delta % = 100 * delta / |measured|.

Per channel (every continuous channel both results hold), in the channel's unit (mm, deg, N, N.m as the
channel table says):

- RMS and largest error over the compared cycles, the measurement interpolated at the simulation's
  sample times;
- the gradient at set-up against the excitation on each side: :func:`kcengine.analysis.metrics.linear_gradient`
  (up and down branches averaged) over +-:data:`GRADIENT_FRACTION` of the simulated excitation's amplitude
  around set-up, the first branch (the virgin curve) left out when the later ones cross set-up both ways;
- the hysteresis width on each side: half the vertical width of the loop at the set-up position
  (:func:`kcengine.correlation.loops.hysteresis_width`; the branches are evaluated apart, so an asymmetric
  loop gives the width it has there);
- each side's set-up offset (NaN for a channel that has none).

The metrics table: :func:`kcengine.analysis.metrics.suite_metrics` of each side (the same code, the same
windows), with the band of :mod:`kcengine.correlation.tolerance` and a flag: ``ok`` within the band,
``OUT`` outside it, ``n/a`` when either value is NaN (not run, or too few samples), ``no band`` when no
band applies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.metrics import linear_gradient, suite_metrics
from ..errors import ChannelError, KcrigError
from ..results.result import KCResult
from ..spec.kctest import KCTest
from .align import Alignment, align
from .loops import LOCAL_FRACTION, Branch, branches, hysteresis_width, keep_from
from .tolerance import Band, Bands, default_bands

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["GRADIENT_FRACTION", "ChannelComparison", "Comparison", "MetricComparison", "compare"]

GRADIENT_FRACTION = 0.5
"""The per-channel gradient is fitted over +- this fraction of the excitation's amplitude around set-up
(as the compliance metrics' default window)."""

FLAGS = ("ok", "OUT", "n/a", "no band")


@dataclass(frozen=True)
class ChannelComparison:
    """One channel measured against simulated (values in ``unit``; gradients in ``gradient_unit``)."""

    number: int
    channel: str
    unit: str
    rms_error: float
    max_error: float
    n_samples: int
    gradient_measured: float
    gradient_simulated: float
    gradient_unit: str
    hysteresis_measured: float
    hysteresis_simulated: float
    setup_offset_measured: float
    setup_offset_simulated: float


@dataclass(frozen=True)
class MetricComparison:
    """One metric at one location, measured against simulated (in ``unit``)."""

    test: str
    metric: str
    location: str
    unit: str
    measured: float
    simulated: float
    delta: float
    delta_pct: float
    band: Band | None
    allowed: float
    flag: str

    @property
    def out_of_band(self) -> bool:
        return self.flag == "OUT"


@dataclass(frozen=True, eq=False)
class Comparison:
    """The comparison of one test: how the two were aligned, each channel, each metric."""

    test: str
    alignment: Alignment
    channels: tuple[ChannelComparison, ...]
    metrics: tuple[MetricComparison, ...]

    @property
    def out_of_band(self) -> tuple[MetricComparison, ...]:
        """The metrics flagged ``OUT``."""
        return tuple(m for m in self.metrics if m.out_of_band)

    def channel(self, name: str) -> ChannelComparison:
        """The comparison of a channel by its name (KeyError when it was not compared)."""
        for c in self.channels:
            if c.channel == name:
                return c
        raise KeyError(name)

    def metric(self, metric: str, location: str) -> MetricComparison:
        """The comparison of a metric at a location (KeyError when the table has no such row)."""
        for m in self.metrics:
            if m.metric == metric and m.location == location:
                return m
        raise KeyError((metric, location))

    def metrics_table(self) -> pd.DataFrame:
        """The metrics table: test, metric, location, unit, measured, simulated, delta, delta %, band
        (in words), allowed (the band's width for this measured value, in the unit), flag."""
        import pandas as pd

        rows = [{"test": m.test, "metric": m.metric, "location": m.location, "unit": m.unit,
                 "measured": m.measured, "simulated": m.simulated, "delta": m.delta, "delta %": m.delta_pct,
                 "band": m.band.describe(m.unit) if m.band is not None else "", "allowed": m.allowed,
                 "flag": m.flag} for m in self.metrics]
        return pd.DataFrame(rows, columns=["test", "metric", "location", "unit", "measured", "simulated", "delta",
                                           "delta %", "band", "allowed", "flag"])

    def channel_table(self) -> pd.DataFrame:
        """The channel table: one row per channel compared, units in the headings' ``unit`` columns."""
        import pandas as pd

        return pd.DataFrame([c.__dict__ for c in self.channels],
                            columns=list(ChannelComparison.__dataclass_fields__))


class _Side:
    """One side's excitation in its sweep (compared cycles): samples, branches and first kept sample."""

    def __init__(self, result: KCResult, phase: str, channel: str, window: tuple[float, float]) -> None:
        self.mask = result.phase_mask(phase)
        self.result = result
        self.x = np.asarray(result.get_channel(channel), dtype=float)[self.mask]
        self.runs: list[Branch] = branches(self.x)
        # The metrics' rule: the virgin branch goes when later ones cover the fit window both ways.
        tolerance = 0.5 * LOCAL_FRACTION * float(np.ptp(self.x)) if self.x.size else 0.0
        self.first = keep_from(self.x, self.runs, window, tolerance)

    def values(self, channel: str) -> np.ndarray:
        return np.asarray(self.result.get_channel(channel), dtype=float)[self.mask]

    def gradient(self, y: np.ndarray, window: tuple[float, float]) -> float:
        k = self.first
        return linear_gradient(self.x[k:], y[k:], window).slope

    def hysteresis(self, y: np.ndarray) -> float:
        return hysteresis_width(self.x, y, runs=self.runs).width


def _offset(result: KCResult, channel: str) -> float:
    value = result.setup_offset(channel)
    return math.nan if value is None else float(value)


def _channel_rows(alignment: Alignment) -> tuple[ChannelComparison, ...]:
    measured, simulated = alignment.measured, alignment.simulated
    x = np.asarray(simulated.get_channel(alignment.excitation), dtype=float)[simulated.phase_mask(alignment.phase)]
    amplitude = float(np.nanmax(np.abs(x))) if x.size else math.nan
    window = (-GRADIENT_FRACTION * amplitude, GRADIENT_FRACTION * amplitude)
    sides = {name: _Side(r, alignment.phase, alignment.excitation, window)
             for name, r in (("measured", measured), ("simulated", simulated))}
    times = alignment.simulated_times()
    in_window = np.isin(simulated.time, times)
    measured_numbers = {ch.number for ch in measured.channels}
    rows = []
    for ch in simulated.channels:
        if ch.kind != "continuous" or ch.number not in measured_numbers:
            continue
        error = np.asarray(simulated.get_channel(ch.number), float)[in_window] - alignment.measured_at(ch.name, times)
        error = error[np.isfinite(error)]
        rms = float(np.sqrt(np.mean(error**2))) if error.size else math.nan
        largest = float(np.max(np.abs(error))) if error.size else math.nan
        y = {name: side.values(ch.name) for name, side in sides.items()}
        rows.append(ChannelComparison(
            ch.number, ch.name, ch.unit, rms, largest, int(error.size),
            sides["measured"].gradient(y["measured"], window), sides["simulated"].gradient(y["simulated"], window),
            f"{ch.unit}/{alignment.unit}",
            sides["measured"].hysteresis(y["measured"]), sides["simulated"].hysteresis(y["simulated"]),
            _offset(measured, ch.name), _offset(simulated, ch.name),
        ))
    return tuple(rows)


def _flag(measured: float, simulated: float, band: Band | None) -> tuple[float, str]:
    if not (math.isfinite(measured) and math.isfinite(simulated)):
        return (band.allowed(measured) if band is not None else math.nan), "n/a"
    if band is None:
        return math.nan, "no band"
    allowed = band.allowed(measured)
    return allowed, ("ok" if abs(simulated - measured) <= allowed else "OUT")


def _side_metrics(side: str, result: KCResult, test: str) -> pd.DataFrame:
    """One side's metrics table; a channel a metric cannot do without is named with the side and its file."""
    try:
        return suite_metrics({test: result})
    except ChannelError as exc:
        source = result.metadata.get("measurement_file") or f"vehicle {result.vehicle_name!r}, no file"
        raise KcrigError(f"test {test}: the {side} result ({source}) lacks a channel its metrics need: {exc}") from None


def _metric_rows(alignment: Alignment, test: str, bands: Bands) -> tuple[MetricComparison, ...]:
    tables = {name: _side_metrics(name, r, test) for name, r in (("measured", alignment.measured),
                                                                  ("simulated", alignment.simulated))}
    keyed = {name: {(row.metric, row.location): row for row in t.itertuples(index=False)}
             for name, t in tables.items()}
    order = list(keyed["simulated"]) + [k for k in keyed["measured"] if k not in keyed["simulated"]]
    rows = []
    for metric, location in order:
        m, s = keyed["measured"].get((metric, location)), keyed["simulated"].get((metric, location))
        unit = str((s if s is not None else m).unit)
        vm = float(m.value) if m is not None else math.nan
        vs = float(s.value) if s is not None else math.nan
        delta = vs - vm
        pct = 100.0 * delta / abs(vm) if math.isfinite(delta) and vm != 0 else math.nan
        band = bands.band_for(metric, location)
        allowed, flag = _flag(vm, vs, band)
        rows.append(MetricComparison(test, metric, location, unit, vm, vs, delta, pct, band, allowed, flag))
    return tuple(rows)


def compare(measured: KCResult, simulated: KCResult, test: KCTest, *, bands: Bands | None = None) -> Comparison:
    """Compare a measured result with the simulated result of the same ``test`` (module docstring).

    ``bands``: the tolerance bands (:func:`kcengine.correlation.tolerance.read_bands`); default the
    documented defaults. Raises :class:`~kcengine.errors.KcrigError` when the two cannot be aligned.
    """
    alignment = align(measured, simulated, test)
    bands = default_bands() if bands is None else bands
    return Comparison(test.test_no, alignment, _channel_rows(alignment), _metric_rows(alignment, test.test_no, bands))
