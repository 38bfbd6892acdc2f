"""Sensitivity of K&C metrics to design parameters: one at a time around the base (a tornado), and
global, from a design: Sobol indices (SALib) of a Saltelli design, or standardized regression
coefficients and rank correlations for any other design.

A metric is a column of :meth:`kcengine.design.DesignRun.table` (``"4.1 bump steer FL [deg/m]"``), or
any array of one value per variant. Variants that failed (NaN) are refused by name: an index computed
without them would be of another sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..vehicle import Vehicle
from .doe import Design
from .parameters import DesignParameter, DesignParameterError, check_parameters, parameter_value

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from .doe import DesignRun

__all__ = ["one_at_a_time", "regression_indices", "saltelli", "sobol_indices", "tornado", "tornado_figure"]

SALTELLI = "Saltelli"


def saltelli(parameters: Sequence[DesignParameter], n: int, seed: int | None = 0) -> Design:
    """The design :func:`sobol_indices` reads: ``n * (k + 2)`` variants for ``k`` parameters (SALib's
    Saltelli scheme on a scrambled Sobol sequence, first and total order); ``n`` a power of two."""
    from SALib.sample import sobol as salib_sobol

    from .doe import _from_unit

    parameters = check_parameters(parameters)
    if isinstance(n, bool) or not isinstance(n, int) or n < 2 or n & (n - 1):
        raise DesignParameterError(f"Saltelli design: expected a power of two base samples >= 2, got {n!r}")
    problem = {"num_vars": len(parameters), "names": [p.key for p in parameters], "bounds": [[0.0, 1.0]] * len(parameters)}
    unit = salib_sobol.sample(problem, n, calc_second_order=False, seed=seed)
    return _from_unit(parameters, unit, SALTELLI)


def _response(design: Design, y: Any, what: str) -> np.ndarray:
    values = np.asarray(y, dtype=float).reshape(-1)
    if values.size != len(design):
        raise DesignParameterError(f"{what}: expected one value per variant ({len(design)}), got {values.size}")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise DesignParameterError(f"{what}: variants {', '.join(str(b + 1) for b in bad[:10])} have no value "
                                   "(failed); the indices need every variant of the design")
    return values


def _metric(run_or_design: DesignRun | Design, metric: str | Any) -> tuple[Design, np.ndarray, str]:
    if isinstance(run_or_design, Design):
        return run_or_design, _response(run_or_design, metric, "sensitivity"), "the metric"
    table = run_or_design.table()
    if not isinstance(metric, str) or metric not in table.columns:
        near = [c for c in table.columns if isinstance(metric, str) and metric.lower() in c.lower()][:3]
        raise DesignParameterError(f"sensitivity: no metric column {metric!r} in the design's table"
                                   + (f" (did you mean {', '.join(repr(c) for c in near)}?)" if near else ""))
    return run_or_design.design, _response(run_or_design.design, table[metric].to_numpy(), metric), metric


def sobol_indices(run_or_design: DesignRun | Design, metric: str | Any, seed: int | None = 0) -> pd.DataFrame:
    """First-order and total Sobol indices of ``metric`` (a column of the run's table, or with a
    :class:`Design` an array of one value per variant) from a :func:`saltelli` design, with SALib's
    bootstrap confidence half-widths (95 %): columns ``parameter``, ``S1``, ``S1_conf``, ``ST``, ``ST_conf``."""
    import pandas as pd
    from SALib.analyze import sobol as salib_sobol

    design, y, what = _metric(run_or_design, metric)
    if design.kind != SALTELLI:
        raise DesignParameterError(f"Sobol indices of {what}: need a Saltelli design (kcengine.design.sensitivity."
                                   f"saltelli), got a {design.kind} design; regression_indices serves any design")
    problem = {"num_vars": len(design.parameters), "names": design.keys, "bounds": [[0.0, 1.0]] * len(design.keys)}
    found = salib_sobol.analyze(problem, y, calc_second_order=False, seed=seed)
    return pd.DataFrame({"parameter": design.keys, "S1": found["S1"], "S1_conf": found["S1_conf"],
                         "ST": found["ST"], "ST_conf": found["ST_conf"]})


def regression_indices(run_or_design: DesignRun | Design, metric: str | Any) -> pd.DataFrame:
    """For any design: each parameter's standardized regression coefficient (SRC: the linear fit's
    slope times the parameter's standard deviation over the metric's; SRC² sums to R² for
    uncorrelated parameters) and Spearman rank correlation with the metric; the fit's R² in the
    ``R2`` column (the same in each row). Parameters on a log scale enter as their logarithm."""
    import pandas as pd
    from scipy.stats import spearmanr

    design, y, what = _metric(run_or_design, metric)
    x = np.column_stack([np.log(design.values[:, j]) if p.scale == "log" else design.values[:, j]
                         for j, p in enumerate(design.parameters)])
    if len(design) < len(design.parameters) + 2:
        raise DesignParameterError(f"regression indices of {what}: need at least {len(design.parameters) + 2} "
                                   f"variants for {len(design.parameters)} parameters, got {len(design)}")
    sx, sy = x.std(axis=0), y.std()
    if sy == 0 or np.any(sx == 0):
        raise DesignParameterError(f"regression indices of {what}: the metric or a parameter does not vary over "
                                   "the design")
    a = np.column_stack([np.ones(len(y)), (x - x.mean(axis=0)) / sx])
    coef, *_ = np.linalg.lstsq(a, (y - y.mean()) / sy, rcond=None)
    fitted = a @ coef
    r2 = 1.0 - np.sum(((y - y.mean()) / sy - fitted) ** 2) / len(y)
    rho = [float(spearmanr(x[:, j], y).statistic) for j in range(x.shape[1])]
    return pd.DataFrame({"parameter": design.keys, "SRC": coef[1:], "spearman": rho, "R2": r2})


def one_at_a_time(base: Vehicle, parameters: Sequence[DesignParameter]) -> Design:
    """The base (variant 1), then each parameter at its lower and at its upper bound with the others
    at the base's values: 2k + 1 variants for :func:`tornado`."""
    parameters = check_parameters(parameters)
    centre = np.array([parameter_value(base, p.key) for p in parameters])
    rows = [centre.copy()]
    for j, p in enumerate(parameters):
        for bound in (p.lower, p.upper):
            row = centre.copy()
            row[j] = bound
            rows.append(row)
    values = np.array(rows)
    spans = np.array([p.upper - p.lower for p in parameters])
    lowers = np.array([p.lower for p in parameters])
    return Design(tuple(parameters), values, (values - lowers) / spans, "one at a time")


def tornado(run: DesignRun, metric: str) -> pd.DataFrame:
    """A :func:`one_at_a_time` run's swings of ``metric``: per parameter its bounds, the metric there,
    and the swing (upper - lower), largest swing first; the base value in the ``base`` column."""
    import pandas as pd

    design, y, _ = _metric(run, metric)
    if design.kind != "one at a time":
        raise DesignParameterError(f"tornado of {metric!r}: needs a one-at-a-time design, got a {design.kind} design")
    rows = []
    for j, p in enumerate(design.parameters):
        low, high = y[1 + 2 * j], y[2 + 2 * j]
        rows.append({"parameter": p.key, "lower": p.lower, "upper": p.upper, "unit": p.unit(),
                     "at lower": low, "at upper": high, "swing": high - low, "base": y[0]})
    frame = pd.DataFrame(rows)
    return frame.reindex(frame["swing"].abs().sort_values(ascending=False).index).reset_index(drop=True)


def tornado_figure(frame: pd.DataFrame, metric: str) -> Figure:
    """The tornado plot of :func:`tornado`'s ``frame``: a bar per parameter from the metric at its lower
    bound to that at its upper bound, around the base value, largest swing on top."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7.0, 0.6 * len(frame) + 1.6), layout="constrained")
    ax = figure.add_subplot()
    base = float(frame["base"].iloc[0]) if len(frame) else 0.0
    labels = [f"{r.parameter} ({r.lower:g} .. {r.upper:g} {r.unit})" for r in frame.itertuples()]
    for k, (low, high) in enumerate(zip(frame["at lower"], frame["at upper"], strict=True)):
        y = len(frame) - 1 - k
        ax.barh(y, low - base, left=base, color="#1f77b4", label="at lower bound" if k == 0 else None)
        ax.barh(y, high - base, left=base, color="#ff7f0e", label="at upper bound" if k == 0 else None)
    ax.axvline(base, color="black", linewidth=0.8)
    ax.set_yticks(range(len(frame)), labels[::-1])
    ax.set_xlabel(metric)
    ax.set_title(f"One at a time around the base ({base:.4g})")
    if len(frame):
        ax.legend(loc="lower right", fontsize="small")
    return figure
