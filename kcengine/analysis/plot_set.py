"""The standard plots of each test type: one list, drawn as the workbook's native charts
(:mod:`kcengine.writeback.charts`), the correlation overlays and the printed report
(:mod:`kcengine.report`).

A plot names its quantities, not where they are: ``time``, a channel name of the channel table, or a
hub load a hub-excited test sweeps (``FL hub Fy``, from the result's schedule, :func:`hub_inputs`, else its recorded inputs).
:func:`quantity` gives the samples of a name for a result.

=====================  ===========================================================================
excitation             plots (both wheels of an axle on one plot)
=====================  ===========================================================================
table_z (bounce)       toe, camber, wheel-centre x and y against wheel travel, per axle
table_roll (roll)      the same against table roll angle, and the axle's pad loads over time
pad_Fy, hub_Fy         toe and camber against the corner's lateral force (lateral compliance)
pad_Fx, hub_Fx         toe and camber against the corner's longitudinal force (braking, traction)
pad_Mz, hub_Mz         toe and camber against the corner's aligning moment
handwheel_angle        road-wheel steer angles against handwheel angle, and the rack force
=====================  ===========================================================================

Compliance tests plot only the loaded corners (a wheel without load has nothing to plot against).
:func:`loop_plots` are the hysteresis loops drawn with every sample (compliance by pad loads, and the
bounce test's wheel-load loops).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..spec.kctest import KCTest
from ..spec.layout import CORNERS, EXCITATIONS

if TYPE_CHECKING:
    from ..results.result import KCResult

__all__ = ["AXLES", "Line", "Plot", "hub_inputs", "loop_plots", "quantity", "standard_plots"]

AXLES = {"F": ("Front", ("FL", "FR")), "R": ("Rear", ("RL", "RR"))}
_GEOMETRY = (("toe", "toe [deg]"), ("camber", "camber [deg]"), ("wheel centre x", "wheel-centre x [mm]"),
             ("wheel centre y", "wheel-centre y [mm]"))
_COMPLIANCE = (("toe", "toe [deg]"), ("camber", "camber [deg]"))
LOAD_LABEL = {"Fy": ("lateral force", "N"), "Fx": ("longitudinal force", "N"), "Mz": ("aligning moment", "N.m")}
_INPUT_UNITS = {"force": "N", "moment": "N.m"}


@dataclass(frozen=True)
class Line:
    """One line of a plot: its legend ``label`` and the names of its x and y quantities."""

    label: str
    x: str
    y: str


@dataclass(frozen=True)
class Plot:
    """One standard plot: title, axis titles with their units, and its lines."""

    title: str
    x_title: str
    y_title: str
    lines: tuple[Line, ...]


def _plot(title: str, x_title: str, y_title: str, lines: list[Line]) -> Plot | None:
    return Plot(title, x_title, y_title, tuple(lines)) if lines else None


def _load_excitation(test: KCTest) -> tuple[str, str] | None:
    """(load Fy/Fx/Mz, source pad/hub) of a per-corner load test, else None."""
    exc = EXCITATIONS[test.excitation]
    if not exc.per_corner:
        return None
    source, _, load = exc.name.partition("_")
    return (load, source) if source in ("pad", "hub") and load in LOAD_LABEL else None


def standard_plots(test: KCTest) -> tuple[Plot, ...]:
    """The standard plots of ``test``'s type, in reading order (empty for set-up, pitch, wheel travel)."""
    exc = EXCITATIONS[test.excitation]
    out: list[Plot | None] = []
    if exc.name in ("table_z", "table_roll"):
        for axle_name, corners in AXLES.values():
            for what, y_title in _GEOMETRY:
                if exc.name == "table_z":
                    out.append(_plot(f"{axle_name} {what} vs wheel travel", "wheel travel [mm]", y_title,
                                     [Line(c, f"{c} wheel travel", f"{c} {what}") for c in corners]))
                else:
                    out.append(_plot(f"{axle_name} {what} vs roll angle", "table roll [deg]", y_title,
                                     [Line(c, "table roll", f"{c} {what}") for c in corners]))
        if exc.name == "table_roll":
            for axle_name, corners in AXLES.values():
                out.append(_plot(f"{axle_name} axle pad loads over time", "time [s]", "pad Fz [N]",
                                 [Line(f"{c} Fz", "time", f"{c} Fz") for c in corners]))
    elif (load := _load_excitation(test)) is not None:
        load_name, source = load
        what, unit = LOAD_LABEL[load_name]
        loaded = test.loaded_corners()
        for axle_name, corners in AXLES.values():
            here = [c for c in corners if c in loaded]
            for quantity_name, y_title in _COMPLIANCE:
                x_of = (lambda c: f"{c} {load_name}") if source == "pad" else (lambda c: f"{c} hub {load_name}")
                out.append(_plot(f"{axle_name} {quantity_name} vs {source} {what}", f"{source} {load_name} [{unit}]",
                                 y_title, [Line(c, x_of(c), f"{c} {quantity_name}") for c in here]))
    elif exc.name == "handwheel_angle":
        out.append(_plot("Road-wheel steer angles vs handwheel angle", "handwheel angle [deg]", "steer [deg]",
                         [Line(c, "handwheel angle", f"{c} steer") for c in AXLES["F"][1]]))
        out.append(_plot("Rack force vs handwheel angle", "handwheel angle [deg]", "rack force [N]",
                         [Line("rack force", "handwheel angle", "rack force")]))
    return tuple(p for p in out if p is not None)


def loop_plots(test: KCTest) -> tuple[str, tuple[Plot, ...]] | None:
    """(title, panels) of the hysteresis loops drawn with every sample: the bounce test's wheel-load
    loops and the pad-load compliance tests' toe and camber loops; None for other tests."""
    exc = EXCITATIONS[test.excitation]
    if exc.name == "table_z":
        lines = tuple(Line(c, f"{c} wheel travel", f"{c} Fz") for c in CORNERS)
        return "Wheel load loops (every sample)", (Plot("Fz", "wheel travel [mm]", "pad Fz [N]", lines),)
    load = _load_excitation(test)
    if load is None or load[1] != "pad":
        return None
    what, unit = LOAD_LABEL[load[0]]
    loaded = test.loaded_corners()
    panels = tuple(Plot(q, f"pad {load[0]} [{unit}]", y_title,
                        tuple(Line(c, f"{c} {load[0]}", f"{c} {q}") for c in loaded))
                   for q, y_title in _COMPLIANCE)
    return f"Hysteresis loops, {what} (every sample)", panels


def hub_inputs(result: KCResult, test: KCTest) -> list[tuple[str, str, np.ndarray]]:
    """(name, unit, values) of the hub loads a hub-excited test sweeps (empty for any other test or a
    result without its schedule)."""
    exc = EXCITATIONS[test.excitation]
    schedule = result.schedule
    if not exc.name.startswith("hub_") or schedule is None or schedule.n_samples != len(result.time):
        return []
    names = [exc.fmu_input.format(c=c) for c in CORNERS]
    values = schedule.real_values(names, [0.0] * len(names))
    what = exc.name.split("_", 1)[1]
    return [(f"{c} hub {what}", _INPUT_UNITS[exc.quantity], values[:, j]) for j, c in enumerate(CORNERS)]


def quantity(result: KCResult, test: KCTest, name: str) -> np.ndarray | None:
    """The samples of quantity ``name`` in ``result`` (``time``, a channel, a hub input), None when the
    result has no such quantity. A hub input comes from the result's schedule (:func:`hub_inputs`), else
    from its recorded ``inputs`` (a run's record, or the measured view of a comparison, which the
    alignment gives the commanded hub load at its own samples)."""
    if name == "time":
        return np.asarray(result.time)
    if name in {ch.name for ch in result.channels}:
        return np.asarray(result.get_channel(name))
    for hub_name, _, values in hub_inputs(result, test):
        if hub_name == name:
            return values
    return _recorded_hub_input(result, test, name)


def _recorded_hub_input(result: KCResult, test: KCTest, name: str) -> np.ndarray | None:
    """A hub input (``FL hub Fx``) of a hub-excited test from the result's ``inputs`` (``FL.hub_Fx``), one
    value per sample; None when it has none."""
    exc = EXCITATIONS[test.excitation]
    corner, _, rest = name.partition(" ")
    if not exc.name.startswith("hub_") or corner not in CORNERS or rest != f"hub {exc.name.split('_', 1)[1]}":
        return None
    values = (result.inputs or {}).get(exc.fmu_input.format(c=corner))
    if values is None or np.shape(values) != np.shape(result.time):
        return None
    return np.asarray(values, dtype=float)
