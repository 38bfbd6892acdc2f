"""Fitting design parameters to measurements or to target K&C metrics (system identification).

The fit moves the chosen design parameters (:mod:`.parameters`) of a base vehicle so that the rig's
results match:

- **measured channels** (:class:`ChannelFit`): a test's measurement (a :class:`~kcengine.KCResult`, e.g.
  read from the rig's file by :mod:`kcengine.correlation`), its chosen channels over the whole test, so
  that hysteresis loops are fitted as they were measured (friction and damping from the loops, not
  from gradients alone); the simulated channel is taken at the measurement's times;
- **target metrics** (:class:`MetricTarget`): a K&C metric of a test (``bump steer`` at ``FL``) and the
  value wanted.

Each residual is divided by its scale (a channel's given scale, else its measured range; a target's
tolerance), so that residuals of different units weigh as the user means. The fit is scipy's
trust-region least squares within the parameters' bounds, on each parameter's range mapped to [0, 1]
(its scale, linear or log); the Jacobian by forward differences, its variants run side by side
(``jobs``). The result reports the fitted values with approximate 95 % confidence intervals from the
Jacobian (the linearised covariance s² (JᵀJ)⁻¹), the residual by test and channel or metric, the
parameters' correlations, and what the data cannot pin down: the Jacobian's small singular values,
each with its direction named in parameter terms.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import interrupts
from ..errors import KcrigError
from ..vehicle import Vehicle, load_vehicle
from .parameters import DesignParameter, DesignParameterError, check_applies, check_parameters, vehicle_with

if TYPE_CHECKING:
    import pandas as pd

    from ..results.result import KCResult
    from ..spec.kctest import KCTest

__all__ = ["ChannelFit", "MetricTarget", "TuneResult", "aligned", "check_output", "identifiability", "tune"]

UNIDENTIFIABLE = 1e-3
"""A direction of the parameters (on their [0, 1] ranges) whose singular value is below this share of the
largest: the data cannot pin it down (its confidence interval is at least a thousand times wider)."""

_STEP = 1e-3  # forward-difference step, as a share of each parameter's range


@dataclass(frozen=True)
class ChannelFit:
    """The measured ``channels`` of ``test`` the fit matches (names as the result's, e.g. ``"FL toe"``);
    each residual divided by the channel's ``scales`` entry (its unit), else by the measured channel's
    range; ``weight`` multiplies them all; ``every``: use every n-th measured sample. ``shift``: measured
    time - simulated time (s), and ``window``: the simulated span compared (None: all), as
    :func:`kcengine.correlation.align.align` finds them (:func:`aligned`); a synthetic measurement of
    the same test needs neither."""

    test: KCTest
    measurement: KCResult
    channels: tuple[str, ...]
    scales: Mapping[str, float] | None = None
    weight: float = 1.0
    every: int = 1
    shift: float = 0.0
    window: tuple[float, float] | None = None


def aligned(fit: ChannelFit, simulated: KCResult) -> ChannelFit:
    """``fit`` with the shift and window that line its measurement up with ``simulated`` (a run of the
    same test, e.g. on the base car) by the test's excitation (:func:`kcengine.correlation.align.align`:
    a rig's file starts when the rig started, not when the simulation did)."""
    import dataclasses

    from ..correlation.align import align

    found = align(fit.measurement, simulated, fit.test)
    return dataclasses.replace(fit, shift=found.shift, window=found.window)


@dataclass(frozen=True)
class MetricTarget:
    """A K&C metric of ``test`` (:func:`kcengine.analysis.metrics.standard_metrics` names: ``metric`` at
    ``location``) and the ``value`` wanted, in the metric's unit; the residual is the miss divided by
    ``tolerance`` (same unit)."""

    test: KCTest
    metric: str
    location: str
    value: float
    tolerance: float = 1.0


@dataclass
class TuneResult:
    """What :func:`tune` found. ``values``: the fitted parameters (file units); ``start``: where it
    began; ``sigma``, ``interval``: approximate standard errors and 95 % intervals (file units, from the
    Jacobian); ``correlation``: the parameters' correlation matrix; ``residuals``: per test and channel
    or metric, the root mean square of the scaled residuals at the start and at the fit;
    ``unidentifiable``: the directions the data cannot pin down (see :func:`identifiability`);
    ``vehicle``: the tuned car (checked, in a folder of its own until :meth:`save_vehicle`)."""

    parameters: tuple[DesignParameter, ...]
    start: dict[str, float]
    values: dict[str, float]
    sigma: dict[str, float]
    interval: dict[str, tuple[float, float]]
    correlation: np.ndarray
    singular_values: np.ndarray
    unidentifiable: list[str]
    residuals: pd.DataFrame
    cost: float
    evaluations: int
    message: str
    base: Vehicle
    tuned_data: dict[str, Any] = field(repr=False, default_factory=dict)

    def table(self) -> pd.DataFrame:
        """The fitted parameters: start, fitted value, standard error, 95 % interval, unit."""
        import pandas as pd

        return pd.DataFrame([{"parameter": p.key, "unit": p.unit(), "start": self.start[p.key],
                              "fitted": self.values[p.key], "sigma": self.sigma[p.key],
                              "lower 95%": self.interval[p.key][0], "upper 95%": self.interval[p.key][1]}
                             for p in self.parameters])

    def save_vehicle(self, path: str | os.PathLike[str], protect: Sequence[str | os.PathLike[str]] = ()) -> Path:
        """Write the tuned vehicle file to ``path`` (atomically; checked as any vehicle file) and return
        it. ``path`` must end in ``.json`` and may replace only a vehicle file (a tuned car of an
        earlier fit), never the base's file nor one of ``protect`` (the workbook, its copy, the
        measurements): :func:`check_output` says why not, before anything is written."""
        import json

        path = Path(path)
        check_output(path, self.base, protect)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_text(json.dumps(self.tuned_data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
            load_vehicle(tmp)
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        return path


def check_output(path: str | os.PathLike[str], base: Vehicle, protect: Sequence[str | os.PathLike[str]] = ()) -> None:
    """Refuse a tuned car's file ``path`` that is not a ``.json`` file in an existing folder, is the base
    car's file or one of ``protect``, or exists and is not a vehicle file (replacing it would lose a
    user's file): :class:`~kcengine.errors.KcrigError` saying which. Call it before the fit's runs."""
    path = Path(path)
    if path.suffix.lower() != ".json":
        raise KcrigError(f"tuned vehicle file {path}: expected a .json file (a vehicle file), got {path.suffix or 'no suffix'!r}")
    if not path.parent.is_dir():
        raise KcrigError(f"tuned vehicle file {path}: its folder {path.parent} does not exist")
    if path.is_dir():
        raise KcrigError(f"tuned vehicle file {path}: is a folder")
    guarded = [Path(base.path), *(Path(p) for p in protect)]
    for other in guarded:
        if path.resolve() == other.resolve() or (path.exists() and other.exists() and os.path.samefile(path, other)):
            what = "the base vehicle's own file" if other == guarded[0] else "a file the run reads or writes"
            raise KcrigError(f"tuned vehicle file {path}: is {what}; give another name (the original stays as it is)")
    if path.exists():
        try:
            load_vehicle(path)
        except KcrigError:
            raise KcrigError(f"tuned vehicle file {path}: exists and is not a vehicle file; refusing to replace it "
                             "(give a new name)") from None


def identifiability(jacobian: np.ndarray, parameters: Sequence[DesignParameter],
                    threshold: float = UNIDENTIFIABLE) -> tuple[np.ndarray, list[str]]:
    """The singular values of ``jacobian`` (residuals by parameter on its [0, 1] range), largest first,
    and each direction whose singular value is below ``threshold`` of the largest, named in parameter
    terms (``"+0.707 front.a - 0.707 front.b"``: moving the parameters so, across their ranges, leaves
    the residuals unchanged to first order). A parameter that moves nothing is such a direction alone."""
    j = np.asarray(jacobian, dtype=float)
    if j.size == 0:
        return np.zeros(0), []
    _, s, vt = np.linalg.svd(j, full_matrices=True)
    s = np.concatenate([s, np.zeros(max(0, j.shape[1] - s.size))])
    top = s[0] if s.size and s[0] > 0 else 1.0
    named = []
    for k in range(j.shape[1]):
        if s[k] > threshold * top:
            continue
        v = vt[k]
        v = v * np.sign(v[np.argmax(np.abs(v))])
        terms = [f"{c:+.3f} {p.key}" for c, p in zip(v, parameters, strict=True) if abs(c) >= 0.05]
        named.append(" ".join(terms) + f" (singular value {s[k] / top:.1e} of the largest)")
    return s, named


class _Problem:
    """The residual vector of the parameters, evaluated for several points at once (a Jacobian's
    variants side by side)."""

    def __init__(self, parameters: Sequence[DesignParameter], base: Vehicle, fits: Sequence[ChannelFit],
                 targets: Sequence[MetricTarget], runner: _Runner) -> None:
        self.parameters = list(parameters)
        self.base = base
        self.fits = list(fits)
        self.targets = list(targets)
        self.runner = runner
        tests: dict[str, KCTest] = {}
        for item in [*self.fits, *self.targets]:
            tests.setdefault(item.test.test_no, item.test)
        self.tests = list(tests.values())
        self.wanted = {t.test_no: sorted({c for f in self.fits if f.test.test_no == t.test_no for c in f.channels})
                       for t in self.tests}
        self.metrics_of = {target.test.test_no for target in self.targets}
        self.labels: list[tuple[str, str]] = []  # (test, channel or metric) per residual
        self.evaluations = 0
        self._measured = []
        for f in self.fits:
            if f.every < 1 or f.weight <= 0:
                raise DesignParameterError(f"channel fit of test {f.test.test_no}: expected every >= 1 and "
                                           f"weight > 0, got {f.every} and {f.weight}")
            names = {c.name for c in f.measurement.channels}
            t = np.asarray(f.measurement.time, dtype=float)[:: f.every] - f.shift  # in simulated time
            inside = np.ones(t.size, bool) if f.window is None else (t >= f.window[0]) & (t <= f.window[1])
            for name in f.channels:
                if name not in names:
                    raise DesignParameterError(f"channel fit of test {f.test.test_no}: the measurement has no "
                                               f"channel '{name}'")
                y = np.asarray(f.measurement.get_channel(name), dtype=float)[:: f.every]
                keep = np.isfinite(y) & inside
                scale = (f.scales or {}).get(name)
                if scale is None:
                    scale = float(np.ptp(y[keep])) if keep.any() else 0.0
                if not (scale > 0 and math.isfinite(scale)):
                    raise DesignParameterError(f"channel fit of test {f.test.test_no}, channel '{name}': expected a "
                                               f"scale > 0 (give scales[{name!r}]: the measured channel is flat)")
                self._measured.append((f.test.test_no, name, t[keep], y[keep], f.weight / scale))
                self.labels.extend([(f.test.test_no, name)] * int(keep.sum()))
        from ..analysis.metrics import METRICS

        for target in self.targets:
            if target.metric not in METRICS:
                near = [m for m in METRICS if target.metric.lower() in m.lower()][:3]
                raise DesignParameterError(f"target of test {target.test.test_no}: no K&C metric {target.metric!r}"
                                           + (f" (did you mean {', '.join(repr(m) for m in near)}?)" if near else
                                              " (docs/metrics.md lists them)"))
            if not (target.tolerance > 0 and math.isfinite(target.value)):
                raise DesignParameterError(f"target {target.metric} {target.location} of test {target.test.test_no}: "
                                           "expected a finite value and a tolerance > 0")
            self.labels.append((target.test.test_no, f"{target.metric} {target.location}"))

    def values(self, z: np.ndarray) -> dict[str, float]:
        return {p.key: p.from_unit(float(min(1.0, max(0.0, u)))) for p, u in zip(self.parameters, z, strict=True)}

    def residuals(self, points: Sequence[np.ndarray]) -> list[np.ndarray]:
        """The scaled residual vector at each point (parameters on their [0, 1] ranges)."""
        interrupts.check()
        self.evaluations += len(points)
        runs = self.runner([self.values(z) for z in points], self.tests, self.wanted, self.metrics_of)
        out = []
        for got in runs:
            parts = []
            for test_no, name, t, y, factor in self._measured:
                sim_t, channels, _ = got[test_no]
                if t.size and (t[0] < sim_t[0] or t[-1] > sim_t[-1]):
                    raise KcrigError(f"tune: the measurement of test {test_no} reaches past the simulation "
                                     f"({t[0]:.3f} .. {t[-1]:.3f} s against {sim_t[0]:.3f} .. {sim_t[-1]:.3f} s "
                                     "in simulated time): line it up with aligned(), or give its window")
                parts.append(factor * (np.interp(t, sim_t, channels[name]) - y))
            for target in self.targets:
                _, _, metrics = got[target.test.test_no]
                value = metrics.get((target.metric, target.location), math.nan)
                if not math.isfinite(value):
                    raise KcrigError(f"tune: target {target.metric!r} at {target.location!r} of test "
                                     f"{target.test.test_no}: the test gives no value there (locations: FL, FR, RL, "
                                     "RR, F, R or total, as the metric has them)")
                parts.append(np.array([(value - target.value) / target.tolerance]))
            vector = np.concatenate(parts) if parts else np.zeros(0)
            if not np.all(np.isfinite(vector)):
                raise KcrigError("tune: a residual is not finite (a metric the test does not give, or NaN in a "
                                 "channel); check the targets' metric names and the channels")
            out.append(vector)
        return out


class _Runner:
    """Runs tests on variants (a car per set of changes), in this process or the ``--jobs`` pool; gives
    per variant, per test: (time, the wanted channels, the metrics by (metric, location))."""

    def __init__(self, base: Vehicle, fmu_path: str | os.PathLike[str] | None, jobs: int, folder: str) -> None:
        self.base, self.fmu_path, self.jobs, self.folder = base, fmu_path, jobs, folder
        self._rig: Any = None
        self._pool: Any = None

    def __enter__(self) -> _Runner:
        if self.jobs == 1:
            from ..run.rig import VirtualKCTestRig

            self._rig = VirtualKCTestRig(self.fmu_path)
        else:
            from ..run.pool import RigPool

            self._pool = RigPool(self.jobs, self.fmu_path, self.base)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._rig is not None:
            self._rig.close()
        if self._pool is not None:
            self._pool.close(stop=exc[0] is not None)

    def __call__(self, changes: Sequence[Mapping[str, float]], tests: Sequence[KCTest],
                 wanted: Mapping[str, list[str]], metrics_of: set[str]) -> list[dict[str, tuple]]:
        cars = [vehicle_with(self.base, c, self.folder) for c in changes]
        job = _FitJob(dict(wanted), set(metrics_of))
        out: list[dict[str, tuple]] = [{} for _ in cars]
        if self._rig is not None:
            from ..run.rig import run_test

            for i, car in enumerate(cars):
                self._rig.vehicle = car
                for test in tests:
                    interrupts.check()
                    out[i][test.test_no] = job.extract(run_test(self._rig, test), test)
            return out
        tasks = [(i, t) for i in range(len(cars)) for t in tests]
        outcomes = list(self._pool.run([t for _, t in tasks], keep_results=False, save=job,
                                       vehicles=[cars[i] for i, _ in tasks]))
        for outcome in outcomes:
            i, test = tasks[outcome.index]
            if not outcome.ok:
                raise KcrigError(f"tune: test {test.test_no} failed for {dict(changes[i])}: {outcome.message}")
            out[i][test.test_no] = outcome.extra
        return out


class _FitJob:
    """What a fit takes of a test's result, made where the test ran: its time, the wanted channels and,
    where targets need them, its metrics (a pool's :class:`~kcengine.run.pool.SaveJob`)."""

    def __init__(self, wanted: dict[str, list[str]], metrics_of: set[str]) -> None:
        self.wanted, self.metrics_of = wanted, metrics_of

    def extract(self, result: KCResult, test: KCTest) -> tuple:
        channels = {name: np.asarray(result.get_channel(name), dtype=float) for name in self.wanted.get(test.test_no, [])}
        metrics: dict[tuple[str, str], float] = {}
        if test.test_no in self.metrics_of:
            from .doe import _metric_rows

            metrics = {(m, loc): v for m, loc, v, _ in _metric_rows(result)}
        return np.asarray(result.time, dtype=float), channels, metrics

    def write(self, result: KCResult, test: KCTest, path: Path | None, index: int) -> tuple[None, tuple]:
        return None, self.extract(result, test)


def tune(
    parameters: Sequence[DesignParameter],
    vehicle: str | os.PathLike[str] | Vehicle,
    *,
    fits: Sequence[ChannelFit] = (),
    targets: Sequence[MetricTarget] = (),
    start: Mapping[str, float] | None = None,
    fmu_path: str | os.PathLike[str] | None = None,
    jobs: int = 1,
    max_evaluations: int = 200,
    progress: Callable[[int, float], object] | None = None,
) -> TuneResult:
    """Fit ``parameters`` of ``vehicle`` to the measured channels of ``fits`` and the metric ``targets``
    (at least one of them). ``start``: the first values (default: the base vehicle's, clipped into the
    bounds); ``jobs``: worker processes for the Jacobian's variants; ``progress(evaluations, cost)``
    after each step. The base vehicle's file is never written; :meth:`TuneResult.save_vehicle` writes
    the tuned one where asked."""
    import pandas as pd
    from scipy.optimize import least_squares
    from scipy.stats import t as student

    from .parameters import parameter_value

    parameters = check_parameters(parameters)
    base = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    if not fits and not targets:
        raise DesignParameterError("tune: expected measured channels (fits) or target metrics, got neither")
    for p in parameters:
        check_applies(base, p.key)
    first = {}
    for p in parameters:
        value = (start or {}).get(p.key)
        if value is None:
            try:
                value = parameter_value(base, p.key)
            except DesignParameterError:
                value = p.from_unit(0.5)
        if not math.isfinite(float(value)):
            raise DesignParameterError(f"tune: start value of '{p.key}': expected a finite number, got {value!r}")
        first[p.key] = min(p.upper, max(p.lower, float(value)))
    z0 = np.array([_to_unit(p, first[p.key]) for p in parameters])
    folder = tempfile.mkdtemp(prefix="kcrig-tune-")
    try:
        with _Runner(base, fmu_path, jobs, folder) as runner:
            problem = _Problem(parameters, base, fits, targets, runner)
            cache: dict[bytes, np.ndarray] = {}

            def batch(points: list[np.ndarray]) -> list[np.ndarray]:
                todo = [z for z in points if z.tobytes() not in cache]
                for z, r in zip(todo, problem.residuals(todo) if todo else [], strict=True):
                    cache[z.tobytes()] = r
                return [cache[z.tobytes()] for z in points]

            def fun(z: np.ndarray) -> np.ndarray:
                r = batch([np.array(z, dtype=float)])[0]
                if progress is not None:
                    progress(problem.evaluations, 0.5 * float(r @ r))
                return r

            def jac(z: np.ndarray) -> np.ndarray:
                return _jacobian(np.array(z, dtype=float), batch)

            start_r = fun(z0)
            fit = least_squares(fun, z0, jac=jac, bounds=(0.0, 1.0), method="trf", x_scale=1.0,
                                max_nfev=max_evaluations, xtol=1e-8, ftol=1e-10, gtol=1e-10)
            z = np.clip(fit.x, 0.0, 1.0)
            r = fun(z)
            jz = jac(z)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    values = problem.values(z)
    m, n = r.size, len(parameters)
    # s²: the residuals' variance where they outnumber the parameters; else (targets only, as many as
    # the parameters) 1: the residuals are in their tolerances, so the interval is how far a parameter
    # moves its metrics by their tolerance.
    dof = m - n
    s2 = float(r @ r) / dof if dof > 0 else 1.0
    cov_z = s2 * np.linalg.pinv(jz.T @ jz)
    dxdz = np.array([_dx_dz(p, values[p.key]) for p in parameters])
    cov = cov_z * np.outer(dxdz, dxdz)
    sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    quantile = float(student.ppf(0.975, dof)) if dof > 0 else 1.959963984540054  # the normal's
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(sigma, sigma)
    singular, named = identifiability(jz, parameters)
    labels = problem.labels
    frame = pd.DataFrame({"test": [a for a, _ in labels], "item": [b for _, b in labels],
                          "start": start_r ** 2, "fitted": r ** 2})
    residuals = (frame.groupby(["test", "item"], sort=False)[["start", "fitted"]].mean() ** 0.5).reset_index()
    data = _tuned_data(base, values)
    return TuneResult(
        parameters=tuple(parameters), start=first, values=values,
        sigma={p.key: float(s) for p, s in zip(parameters, sigma, strict=True)},
        interval={p.key: (values[p.key] - quantile * float(s), values[p.key] + quantile * float(s))
                  for p, s in zip(parameters, sigma, strict=True)},
        correlation=correlation, singular_values=singular, unidentifiable=named, residuals=residuals,
        cost=0.5 * float(r @ r), evaluations=problem.evaluations, message=str(fit.message), base=base,
        tuned_data=data,
    )


def _tuned_data(base: Vehicle, values: Mapping[str, float]) -> dict[str, Any]:
    """The tuned car's file data: the base's with the fitted values (checked as a variant)."""
    import json

    folder = tempfile.mkdtemp(prefix="kcrig-tuned-")
    try:
        car = vehicle_with(base, values, folder)
        data = json.loads(Path(car.path).read_text(encoding="utf-8"))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    data["source"] = data["source"].replace("variant: ", "tuned: ", 1)
    return data


def _to_unit(p: DesignParameter, x: float) -> float:
    if p.scale == "log":
        return (math.log(x) - math.log(p.lower)) / (math.log(p.upper) - math.log(p.lower))
    return (x - p.lower) / (p.upper - p.lower)


def _dx_dz(p: DesignParameter, x: float) -> float:
    """d(value)/d(share of the range) at ``x``."""
    return x * (math.log(p.upper) - math.log(p.lower)) if p.scale == "log" else p.upper - p.lower


def _jacobian(z: np.ndarray, batch: Callable[[list[np.ndarray]], list[np.ndarray]]) -> np.ndarray:
    """Forward differences (backward at an upper bound) of the residuals, the points run as one batch."""
    points, steps = [z], []
    for j in range(z.size):
        h = _STEP if z[j] + _STEP <= 1.0 else -_STEP
        moved = z.copy()
        moved[j] += h
        points.append(moved)
        steps.append(h)
    got = batch(points)
    return np.column_stack([(got[1 + j] - got[0]) / steps[j] for j in range(z.size)])
