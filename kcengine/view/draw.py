"""Drawing the car on the rig with matplotlib: three orthographic views (front, side, top) and a 3-D view
of a :class:`~kcengine.view.geometry.CarGeometry`, into a figure, a region of one, or one axes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..results.result import KCResult
from .geometry import CarGeometry, ViewError, car_geometry

__all__ = ["FIGURE_VIEWS", "VIEWS", "caption_of", "draw_car", "draw_geometry", "draw_view", "move_view",
           "view_limits"]

VIEWS = {
    # name: (horizontal axis, vertical axis, horizontal reversed, title): each as seen by a viewer outside
    "front": (1, 2, False, "front view (from ahead)"),
    "side": (0, 2, True, "side view (from the left)"),
    "top": (0, 1, False, "top view (from above)"),
}
"""The orthographic views: which ground axes (0 x, 1 y, 2 z) they show across and up."""

_AXIS_NAMES = ("x", "y", "z")

STYLE = {  # kind: colour, line width, z-order
    "pad": ("#7f7f7f", 1.2, 1),
    "table": ("#8c564b", 1.6, 2),
    "body": ("#c7c7c7", 0.8, 2),
    "wheel": ("#222222", 1.4, 3),
    "link": ("#1f77b4", 1.8, 4),
    "strut": ("#9467bd", 2.4, 4),
    "spring": ("#2ca02c", 1.0, 5),
    "bar": ("#ff7f0e", 2.0, 4),
    "bushing": ("#d62728", 1.2, 6),
}


def view_limits(geometries: Sequence[CarGeometry], margin: float = 80.0) -> np.ndarray:
    """Lower and upper bounds (2 x 3, mm, ground axes) holding every part of ``geometries`` (so that the
    frames of an animation share one scale), with the pad plane always in."""
    pts = np.vstack([p.points for g in geometries for p in g.parts])
    lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    lo[2] = min(lo[2], -margin)
    return np.array([lo, hi])


def draw_view(ax: Any, geometry: CarGeometry, view: str, limits: np.ndarray | None = None,
              title: bool = True) -> list[Any]:
    """Draw one view (``front``, ``side``, ``top`` or ``3d``) of ``geometry`` into ``ax`` (a 3-D axes for
    ``3d``). Returns the lines drawn, one per part in the order of ``geometry.parts`` (see
    :func:`move_view`)."""
    limits = view_limits([geometry]) if limits is None else limits
    if view == "3d":
        return _draw_3d(ax, geometry, limits, title)
    if view not in VIEWS:
        raise ViewError("view", f"one of {', '.join([*VIEWS, '3d'])}", repr(view))
    h, v, reverse, name = VIEWS[view]
    lines = []
    for part in geometry.parts:
        colour, width, order = STYLE[part.kind]
        marker = "o" if part.kind == "bushing" else None
        (line,) = ax.plot(part.points[:, h], part.points[:, v], color=colour, lw=width, zorder=2 + 0.1 * order,
                          solid_capstyle="round", marker=marker, markersize=4 * width)
        lines.append(line)
    ax.set_xlim(*(limits[::-1, h] if reverse else limits[:, h]))
    ax.set_ylim(*limits[:, v])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{_AXIS_NAMES[h]} [mm]")
    ax.set_ylabel(f"{_AXIS_NAMES[v]} [mm]")
    ax.tick_params(labelsize=7)
    ax.locator_params(nbins=5)  # a few round numbers: each tick label is text rendered at every frame
    if title:
        ax.set_title(name, fontsize=9)
    return lines


def move_view(lines: list[Any], geometry: CarGeometry, view: str) -> None:
    """Move the lines :func:`draw_view` drew to the parts of ``geometry`` (the same car at another sample:
    its parts in the same order), as an animation's next frame."""
    for line, part in zip(lines, geometry.parts, strict=True):
        if view == "3d":
            line.set_data_3d(part.points[:, 0], part.points[:, 1], part.points[:, 2])
        else:
            h, v = VIEWS[view][:2]
            line.set_data(part.points[:, h], part.points[:, v])


def _draw_3d(ax: Any, geometry: CarGeometry, limits: np.ndarray, title: bool) -> list[Any]:
    if getattr(ax, "name", "") != "3d":
        raise ViewError("axes of the 3-D view", "a 3-D axes (projection='3d')", f"a {type(ax).__name__}")
    lines = []
    for part in geometry.parts:
        colour, width, _ = STYLE[part.kind]
        marker = "o" if part.kind == "bushing" else None
        (line,) = ax.plot(part.points[:, 0], part.points[:, 1], part.points[:, 2], color=colour, lw=0.8 * width,
                          marker=marker, markersize=3 * width)
        lines.append(line)
    ax.set_xlim(*limits[:, 0])
    ax.set_ylim(*limits[:, 1])
    ax.set_zlim(*limits[:, 2])
    ax.set_box_aspect(tuple(limits[1] - limits[0]))
    ax.view_init(elev=22.0, azim=-130.0)
    for setter, name in ((ax.set_xlabel, "x"), (ax.set_ylabel, "y"), (ax.set_zlabel, "z")):
        setter(f"{name} [mm]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.locator_params(nbins=4)
    if title:
        ax.set_title("3-D view", fontsize=9)
    return lines


FIGURE_VIEWS = ("side", "front", "top", "3d")
"""The views of a figure, in the order of its 2 x 2 grid."""


def draw_geometry(target: Any, geometry: CarGeometry, limits: np.ndarray | None = None,
                  caption: str | None = None) -> dict[str, list[Any]]:
    """Draw the three views and the 3-D view of ``geometry`` into a Figure or SubFigure (a 2 x 2 grid), or
    a 2-D axes (the side view) or a 3-D axes (the 3-D view). Returns the lines drawn by view (see
    :func:`move_view`)."""
    limits = view_limits([geometry]) if limits is None else limits
    if hasattr(target, "add_subplot"):  # Figure or SubFigure
        drawn = {}
        for k, view in enumerate(FIGURE_VIEWS, 1):
            ax = target.add_subplot(2, 2, k, projection="3d" if view == "3d" else None)
            drawn[view] = draw_view(ax, geometry, view, limits)
        if caption:
            target.suptitle(caption, fontsize=10)
        return drawn
    if hasattr(target, "plot"):
        view = "3d" if getattr(target, "name", "") == "3d" else "side"
        return {view: draw_view(target, geometry, view, limits)}
    raise ViewError("where to draw", "a matplotlib Figure, SubFigure or Axes", type(target).__name__)


def caption_of(result: KCResult, geometry: CarGeometry, exaggerate: float) -> str:
    what = result.metadata.get("test_name") or result.metadata.get("schedule") or "result"
    vehicle = result.vehicle_name or "vehicle"
    text = f"{vehicle}: {what}, sample {geometry.sample}, t = {geometry.time:.3f} s"
    if exaggerate != 1.0:
        text += f", motion from set-up x {exaggerate:g}"
    return text


def draw_car(fig_or_axes: Any, result: KCResult, sample: int | None = None, exaggerate: float = 1.0,
             caption: bool = True) -> CarGeometry:
    """Draw the car on the rig at ``sample`` of ``result`` (default: the set-up sample) into a matplotlib
    Figure or SubFigure (front, side, top and 3-D views: e.g. a region of a report page, ``fig.subfigures``)
    or into one Axes (2-D: the side view; 3-D: the 3-D view). ``exaggerate`` scales the motion from the
    set-up. Returns the geometry drawn (the data behind the picture)."""
    geometry = car_geometry(result, sample, exaggerate)
    draw_geometry(fig_or_axes, geometry, caption=caption_of(result, geometry, exaggerate) if caption else None)
    return geometry
