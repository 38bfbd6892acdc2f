"""Designs of experiments over design parameters, run on the rig: a table of K&C metrics per variant.

A design is a set of variants of the base vehicle (:mod:`.parameters`): a full factorial, a Latin
hypercube or a Sobol sequence (``scipy.stats.qmc``) over the parameters' ranges, on each parameter's
scale, or a table the user gives. :func:`run_design` runs every variant through the chosen tests, in
this process or in the ``--jobs`` process pool (:func:`kcengine.run.pool.run_tests`; each worker
opens the FMU once and takes each variant's car per test), and returns the K&C metrics of every
variant (:func:`kcengine.analysis.metrics.standard_metrics`), computed where the test ran, so that
only the metrics come back. A variant that fails is a row with its parameters and message; the others
go on. The results do not depend on the number of workers: a test's result depends only on its car
and its inputs.
"""

from __future__ import annotations

import itertools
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

__all__ = ["Design", "DesignRun", "full_factorial", "latin_hypercube", "run_design", "sobol", "table_design"]


@dataclass(frozen=True)
class Design:
    """Variants of a vehicle: ``values[i, j]`` is parameter ``j``'s value (file unit) in variant ``i``
    (numbered from 1 in tables); ``unit_points`` the same as fractions of each range on its scale
    (the sample a sensitivity analysis reads); ``kind`` the design's name."""

    parameters: tuple[DesignParameter, ...]
    values: np.ndarray
    unit_points: np.ndarray
    kind: str

    def __len__(self) -> int:
        return int(self.values.shape[0])

    @property
    def keys(self) -> list[str]:
        """The parameters' keys, in column order."""
        return [p.key for p in self.parameters]

    def changes(self, i: int) -> dict[str, float]:
        """Variant ``i``'s changes to the base vehicle (0-based)."""
        return {p.key: float(v) for p, v in zip(self.parameters, self.values[i], strict=True)}

    def frame(self) -> pd.DataFrame:
        """The design as a table: a row per variant (index ``variant`` from 1), a column per key."""
        import pandas as pd

        return pd.DataFrame(self.values, columns=self.keys,
                            index=pd.RangeIndex(1, len(self) + 1, name="variant"))


MAX_VARIANTS = 100_000
"""The most variants a design may have (a thousand of a bounce test take a minute; more is a typing slip)."""


def _at_most(n: int, kind: str) -> None:
    if n > MAX_VARIANTS:
        raise DesignParameterError(f"{kind} design: {n} variants; expected at most {MAX_VARIANTS}")


def _from_unit(parameters: Sequence[DesignParameter], unit: np.ndarray, kind: str) -> Design:
    parameters = tuple(check_parameters(parameters))
    if not parameters:
        raise DesignParameterError(f"{kind} design: expected at least one design parameter, got none")
    values = np.array([[p.from_unit(float(u)) for p, u in zip(parameters, row, strict=True)] for row in unit])
    values = values.reshape(len(unit), len(parameters))
    return Design(parameters, values, np.asarray(unit, dtype=float).reshape(values.shape), kind)


def full_factorial(parameters: Sequence[DesignParameter], levels: int | Sequence[int] = 3) -> Design:
    """Every combination of ``levels`` evenly spaced values of each parameter (on its scale), the
    bounds included; ``levels`` one count for all or one per parameter (each >= 2)."""
    counts = [levels] * len(parameters) if isinstance(levels, int) else list(levels)
    if len(counts) != len(parameters) or any(int(n) != n or n < 2 for n in counts):
        raise DesignParameterError(f"full factorial design: expected levels >= 2, one count or one per "
                                   f"parameter ({len(parameters)}), got {levels!r}")
    _at_most(int(np.prod([float(n) for n in counts])), "full factorial")
    axes = [np.linspace(0.0, 1.0, int(n)) for n in counts]
    unit = np.array(list(itertools.product(*axes)), dtype=float)
    return _from_unit(parameters, unit, "full factorial")


def _count(n: int, kind: str) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise DesignParameterError(f"{kind} design: expected a number of variants >= 1, got {n!r}")
    _at_most(int(n), kind)
    return int(n)


def latin_hypercube(parameters: Sequence[DesignParameter], n: int, seed: int | None = 0) -> Design:
    """``n`` variants, each parameter's range cut into ``n`` equal strata (on its scale) and each
    stratum sampled once (``scipy.stats.qmc.LatinHypercube``); ``seed`` for a repeatable design."""
    from scipy.stats import qmc

    n = _count(n, "Latin hypercube")
    unit = qmc.LatinHypercube(d=max(1, len(parameters)), seed=seed).random(n)
    return _from_unit(parameters, unit, "Latin hypercube")


def sobol(parameters: Sequence[DesignParameter], n: int, seed: int | None = 0) -> Design:
    """``n`` variants of a scrambled Sobol sequence (``scipy.stats.qmc.Sobol``); ``n`` a power of
    two, so that the sequence keeps its balance."""
    from scipy.stats import qmc

    n = _count(n, "Sobol")
    if n & (n - 1):
        below = 1 << (n.bit_length() - 1)
        raise DesignParameterError(f"Sobol design: expected a power of two variants (balance is lost "
                                   f"otherwise), got {n}; e.g. {below} or {below * 2}")
    unit = qmc.Sobol(d=max(1, len(parameters)), scramble=True, seed=seed).random(n)
    return _from_unit(parameters, unit, "Sobol")


def table_design(rows: Sequence[Mapping[str, float]] | pd.DataFrame, where: str = "variant table") -> Design:
    """The variants a user gives: a row per variant, a column per key (file units). Each column's
    range is that of its values (a column of one value: its parameter spans just that value)."""
    import pandas as pd

    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(list(rows))
    if frame.empty or frame.shape[1] == 0:
        raise DesignParameterError(f"{where}: expected at least one variant and one key column, got none")
    columns = [str(c) for c in frame.columns]
    try:
        values = frame.to_numpy(dtype=float)
    except (TypeError, ValueError):
        bad = next(c for c in frame.columns if pd.to_numeric(frame[c], errors="coerce").isna().any())
        raise DesignParameterError(f"{where}: column '{bad}': expected numbers in every row") from None
    for j, key in enumerate(columns):
        missing = np.flatnonzero(~np.isfinite(values[:, j]))
        if missing.size:
            raise DesignParameterError(f"{where}: column '{key}', variant {missing[0] + 1}: expected a finite "
                                       "number (a variant changes every key of the table)")
    from ..vehicle import vehicle_schema

    lows, highs = values.min(axis=0), values.max(axis=0)
    parameters = []
    for key, lo, hi in zip(columns, lows, highs, strict=True):
        lower, upper = float(lo), float(hi)
        if upper <= lower:  # one value: a tiny range from it, on the side the schema's range leaves
            span = max(abs(lower), 1.0) * 1e-12
            spec = vehicle_schema().get(key)
            at_max = spec is not None and spec.max is not None and lower + span > spec.max
            lower, upper = (lower - span, lower) if at_max else (lower, lower + span)
        parameters.append(DesignParameter(key, lower, upper))
    check_parameters(parameters)
    unit = (values - np.array([p.lower for p in parameters])) / np.array([p.upper - p.lower for p in parameters])
    return Design(tuple(parameters), values, unit, "table")


@dataclass
class DesignRun:
    """What :func:`run_design` gives: the design, the base vehicle, the tests, and per variant and test
    the metrics (``metrics``: one row per variant, test, metric and location, with the value and its
    unit) or the failure (``failures``: variant, test, message)."""

    design: Design
    base: Vehicle
    tests: tuple[str, ...]
    metrics: pd.DataFrame
    failures: list[tuple[int, str, str]] = field(default_factory=list)

    def table(self) -> pd.DataFrame:
        """One row per variant (index from 1): its parameter values, then a column per metric,
        ``"<test> <metric> <location> [<unit>]"``, NaN where its test failed; ``failed`` holds the
        message of a variant whose test failed (else empty)."""
        import pandas as pd

        table = self.design.frame()
        if not self.metrics.empty:
            labels = (self.metrics["test"] + " " + self.metrics["metric"] + " " + self.metrics["location"]
                      + " [" + self.metrics["unit"] + "]")
            wide = self.metrics.assign(label=labels).pivot_table(index="variant", columns="label", values="value",
                                                                 sort=False, dropna=False)
            order = list(dict.fromkeys(labels))
            table = table.join(wide.reindex(columns=order))
        failed = pd.Series("", index=table.index, dtype=object)
        for variant, test, message in self.failures:
            failed[variant] = (failed[variant] + "; " if failed[variant] else "") + f"{test}: {message}"
        return table.assign(failed=failed)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """:meth:`table` as CSV (written atomically); returns the path."""
        from ..results.formats.common import atomic_path

        path = Path(path)
        with atomic_path(path) as tmp:
            self.table().to_csv(tmp, float_format=lambda x: repr(float(x)))  # shortest text that reads back exactly
        return path


class _MetricsJob:
    """Computes a result's metrics where its test ran (a pool's :class:`~kcengine.run.pool.SaveJob`):
    only the rows come back, not the samples."""

    def write(self, result: KCResult, test: KCTest, path: Path | None, index: int) -> tuple[None, list[tuple]]:
        return None, _metric_rows(result)


def _metric_rows(result: KCResult) -> list[tuple[str, str, float, str]]:
    from ..analysis.metrics import standard_metrics

    frame = standard_metrics(result)
    return [(str(m), str(loc), float(v), str(u))
            for m, loc, v, u in zip(frame["metric"], frame["location"], frame["value"], frame["unit"], strict=True)]


def run_design(
    design: Design,
    tests: Sequence[KCTest],
    vehicle: str | os.PathLike[str] | Vehicle,
    *,
    fmu_path: str | os.PathLike[str] | None = None,
    jobs: int | None = 1,
    progress: Callable[[int, int], object] | None = None,
    dask: bool = False,
    scheduler: str | None = None,
) -> DesignRun:
    """Run every variant of ``design`` (changes to ``vehicle``) through ``tests``; ``jobs`` worker
    processes (1: this process; None: one per CPU). ``progress(done, total)`` after each test run.
    With ``dask`` (or a ``scheduler`` address, ``tcp://host:8786``) the runs go to Dask instead
    (:mod:`.dask_runs`; without an address a LocalCluster of ``jobs`` workers). A variant whose car the
    vehicle-file check refuses, or whose test fails, is reported with that message; the others run."""
    import pandas as pd

    from ..errors import VehicleFileError

    base = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    tests = list(tests)
    if not tests:
        raise KcrigError("run_design: expected at least one test, got none")
    for key in design.keys:  # a key of another template fails every variant: said once, before any runs
        check_applies(base, key)
    rows: list[tuple[int, str, str, str, float, str]] = []
    failures: list[tuple[int, str, str]] = []
    folder = tempfile.mkdtemp(prefix="kcrig-variants-")
    try:
        cars: list[Vehicle | None] = []
        for i in range(len(design)):
            try:
                cars.append(vehicle_with(base, design.changes(i), folder))
            except (VehicleFileError, DesignParameterError) as exc:
                cars.append(None)
                failures.extend((i + 1, t.test_no, str(exc)) for t in tests)
        tasks = [(i, t) for i, car in enumerate(cars) if car is not None for t in tests]
        total = len(tasks)
        if dask or scheduler is not None:
            from .dask_runs import run_on_dask

            done = run_on_dask([(t, cars[i]) for i, t in tasks], fmu_path, scheduler=scheduler,  # type: ignore[misc]
                               workers=jobs, progress=progress)
            for (i, test), (ok, got) in zip(tasks, done, strict=True):
                if ok:
                    rows.extend((i + 1, test.test_no, *row) for row in got)
                else:
                    failures.append((i + 1, test.test_no, got))
        elif jobs == 1:
            _run_here(tasks, cars, fmu_path, rows, failures, progress)
        else:
            from ..run.pool import run_tests

            def arrived(outcome: Any, done: int, count: int) -> None:
                interrupts.check()
                if progress is not None:
                    progress(done, count)

            outcomes = run_tests([t for _, t in tasks], jobs, fmu_path=fmu_path, vehicle=base,
                                 keep_results=False, save=_MetricsJob(), progress=arrived,
                                 vehicles=[cars[i] for i, _ in tasks])
            for (i, test), outcome in zip(tasks, outcomes, strict=True):
                if outcome.ok:
                    rows.extend((i + 1, test.test_no, *row) for row in outcome.extra)
                else:
                    failures.append((i + 1, test.test_no, outcome.message))
        if progress is not None and total == 0:
            progress(0, 0)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    metrics = pd.DataFrame(rows, columns=["variant", "test", "metric", "location", "value", "unit"])
    failures.sort()
    return DesignRun(design, base, tuple(t.test_no for t in tests), metrics, failures)


def _run_here(tasks: list[tuple[int, KCTest]], cars: list[Vehicle | None], fmu_path: str | os.PathLike[str] | None,
              rows: list, failures: list, progress: Callable[[int, int], object] | None) -> None:
    """:func:`run_design`'s tests in this process, on one rig."""
    from ..run.rig import VirtualKCTestRig, run_test

    with VirtualKCTestRig(fmu_path) as rig:
        for done, (i, test) in enumerate(tasks, 1):
            interrupts.check()  # a Ctrl-C Python lost during the last test
            rig.vehicle = cars[i]
            try:
                result = run_test(rig, test)
                rows.extend((i + 1, test.test_no, *row) for row in _metric_rows(result))
            except (KcrigError, OSError) as exc:
                failures.append((i + 1, test.test_no, str(exc)))
            if progress is not None:
                progress(done, len(tasks))
