"""What one test contributes to the printed report, taken from its result when it arrives: the test,
what the cover names (vehicle, FMU, their checksums, when it ran), its K&C metrics and the samples of
its standard plots (:mod:`kcengine.analysis.plot_set`), and, for a correlation, the same from the
measurement.

It is small (a few channels of a test, not its 176), so a run of many tests keeps one per test and
drops the results; nothing reads a result file, the workbook, the vehicle file or the FMU again.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis.plot_set import Plot, quantity, standard_plots
from ..errors import KcrigError
from ..results.result import KCResult
from ..spec.kctest import KCTest

__all__ = ["DrawnLine", "DrawnPlot", "MetricLine", "ReportTest", "compared_test", "report_test"]


@dataclass(frozen=True)
class DrawnLine:
    """One line of a plot as drawn: label, and its x and y samples (in the channels' units)."""

    label: str
    x: np.ndarray
    y: np.ndarray


@dataclass(frozen=True)
class DrawnPlot:
    """A standard plot with the samples of each line; ``measured``: the measurement's lines (empty for
    a simulation-only report)."""

    plot: Plot
    lines: tuple[DrawnLine, ...]
    measured: tuple[DrawnLine, ...] = ()


@dataclass(frozen=True)
class MetricLine:
    """One K&C metric value of a test at one location (FL, FR, RL, RR, front, rear, vehicle);
    ``measured``, ``band`` and ``flagged`` for a correlation (NaN / empty / False otherwise)."""

    metric: str
    location: str
    unit: str
    value: float
    measured: float = float("nan")
    band: str = ""
    flagged: bool = False

    @property
    def delta(self) -> float:
        """Simulated minus measured, in the metric's unit (NaN without a measurement)."""
        return self.value - self.measured

    @property
    def delta_percent(self) -> float:
        """The delta in percent of the measured value (NaN when that is zero or absent)."""
        if not np.isfinite(self.measured) or self.measured == 0.0:
            return float("nan")
        return 100.0 * self.delta / abs(self.measured)


@dataclass(frozen=True)
class ReportTest:
    """What the report shows of one test: see the module docstring."""

    test: KCTest
    vehicle: str
    ran_at: str
    samples: int
    metrics: tuple[MetricLine, ...]
    plots: tuple[DrawnPlot, ...]
    provenance: Mapping[str, Any] = field(default_factory=dict)
    """vehicle_file, vehicle_sha256, fmu, fmu_guid, fmu_sha256, kcrig_version, defaults_used,
    fmu_warnings, discarded_steps (as the result's metadata has them)."""
    measurement: Mapping[str, Any] | None = None
    """For a correlation: the measurement's ``source`` path and ``sha256`` (and what its import noted)."""
    notes: tuple[str, ...] = ()
    car: Any = None
    """The car on the rig at the set-up sample (:class:`kcengine.view.geometry.CarGeometry`) when the run
    recorded its geometry (``geometry=True``): the cover's picture."""
    car_caption: str = ""


_PROVENANCE = ("vehicle_file", "vehicle_sha256", "fmu", "fmu_guid", "fmu_sha256", "defaults_used", "fmu_warnings",
               "discarded_steps", "date")


def _drawn(result: KCResult, test: KCTest, plot: Plot) -> tuple[DrawnLine, ...]:
    lines = []
    for line in plot.lines:
        x, y = quantity(result, test, line.x), quantity(result, test, line.y)
        if x is not None and y is not None:
            lines.append(DrawnLine(line.label, np.array(x, dtype=float), np.array(y, dtype=float)))
    return tuple(lines)


def _metric_lines(test_no: str, result: KCResult) -> tuple[tuple[MetricLine, ...], tuple[str, ...]]:
    from ..analysis.metrics import suite_metrics

    try:
        frame = suite_metrics({test_no: result})
    except (KcrigError, ValueError, KeyError) as exc:  # a metric that cannot be had is a note, the plots stay
        return (), (f"no metrics: {' '.join(str(exc).split())}",)
    lines = tuple(MetricLine(str(r["metric"]), str(r["location"]), str(r["unit"]), float(r["value"]))
                  for r in frame.to_dict("records"))
    return lines, ()


def _car(result: KCResult) -> tuple[Any, str]:
    """The car on the rig at the set-up sample and its caption, when the result has its geometry."""
    if not result.metadata.get("geometry"):
        return None, ""
    from ..view.draw import caption_of
    from ..view.geometry import car_geometry

    geometry = car_geometry(result)
    return geometry, caption_of(result, geometry, 1.0)


def report_test(result: KCResult, test: KCTest | None = None, *, measured: KCResult | None = None,
                measurement: Mapping[str, Any] | None = None,
                metrics: Sequence[MetricLine] | None = None) -> ReportTest:
    """The report's part of one test run. ``test``: the test it ran (default: the one the result
    carries, :meth:`KCTest.from_result`). ``measured``: the measurement of the same test, already in
    kcrig's channels and on the result's time base (:mod:`kcengine.correlation` aligns it), drawn beside
    the simulation; ``measurement``: its source and checksum for the cover; ``metrics``: the metric lines
    with their measured values and flags (default: the simulation's metrics alone)."""
    test = test if test is not None else KCTest.from_result(result)
    md = result.metadata
    own, notes = _metric_lines(test.test_no, result)
    plots = tuple(
        DrawnPlot(p, _drawn(result, test, p), _drawn(measured, test, p) if measured is not None else ())
        for p in standard_plots(test))
    if md.get("defaults_used"):
        notes += (f"blank cells took their defaults: {md['defaults_used']}",)
    if md.get("fmu_warnings"):
        notes += (f"the FMU logged {md['fmu_warnings']} warning(s)",)
    if md.get("discarded_steps"):
        notes += (f"{md['discarded_steps']} step(s) discarded and retried in substeps",)
    car, caption = _car(result)
    return ReportTest(
        car=car,
        car_caption=caption,
        test=test,
        vehicle=str(result.vehicle_name or md.get("vehicle", "")),
        ran_at=str(md.get("date", "")),
        samples=len(result.time),
        metrics=tuple(metrics) if metrics is not None else own,
        plots=plots,
        provenance={k: md[k] for k in _PROVENANCE if k in md},
        measurement=dict(measurement) if measurement is not None else None,
        notes=notes,
    )


def _window_lines(result: KCResult, test: KCTest, plot: Plot, keep: np.ndarray, shift: float) -> tuple[DrawnLine, ...]:
    """The lines of ``plot`` from the samples ``keep`` of ``result``; time moved by ``-shift`` (a
    measurement's clock onto the simulation's)."""
    lines = []
    for line in plot.lines:
        x, y = quantity(result, test, line.x), quantity(result, test, line.y)
        if x is None or y is None:
            continue
        x = np.asarray(x, dtype=float)[keep] - (shift if line.x == "time" else 0.0)
        y = np.asarray(y, dtype=float)[keep] - (shift if line.y == "time" else 0.0)
        lines.append(DrawnLine(line.label, x, y))
    return tuple(lines)


def compared_test(comparison: Any, test: KCTest | None = None, *, measurement: Mapping[str, Any] | None = None) -> ReportTest:
    """The report's part of a test compared with its measurement (a
    :class:`kcengine.correlation.compare.Comparison`): both sides' standard plots over the compared
    cycles (the measurement's samples, its clock moved onto the simulation's by the alignment's shift),
    and the metrics table measured against simulated with each band and flag. ``measurement``: its
    ``source`` and ``sha256`` for the cover (and what its import noted)."""
    alignment = comparison.alignment
    simulated, measured = alignment.simulated, alignment.measured
    test = test if test is not None else KCTest.from_result(simulated)
    lo, hi = alignment.window
    tol = 1e-9 * max(1.0, abs(hi))
    sim_keep = (simulated.time >= lo - tol) & (simulated.time <= hi + tol)
    meas_time = measured.time - alignment.shift
    meas_keep = (meas_time >= lo - tol) & (meas_time <= hi + tol)
    plots = tuple(DrawnPlot(p, _window_lines(simulated, test, p, sim_keep, 0.0),
                            _window_lines(measured, test, p, meas_keep, alignment.shift))
                  for p in standard_plots(test))
    metrics = tuple(MetricLine(m.metric, m.location, m.unit, m.simulated, m.measured,
                               m.band.describe() if m.band is not None else "", m.out_of_band)
                    for m in comparison.metrics)
    base = report_test(simulated, test, metrics=metrics)
    info = dict(measurement or {})
    notes = base.notes + tuple(f"alignment: {n}" for n in alignment.notes)
    notes += (f"compared: {alignment.describe()}",)
    return ReportTest(base.test, base.vehicle, base.ran_at, base.samples, metrics, plots, base.provenance, info,
                      notes, base.car, base.car_caption)
