"""Writing the picture of the car on the rig (PNG, PDF, SVG) and the animation of a whole test (GIF, MP4)
with matplotlib, atomically: into a temporary file in the target's folder, then moved over it."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..paths import writable_folder
from ..results.formats.common import atomic_path
from ..results.result import KCResult
from .draw import caption_of, draw_geometry, move_view, view_limits
from .geometry import ViewError, car_geometry, sample_at

__all__ = ["ANIMATION_SUFFIXES", "PICTURE_SUFFIXES", "animation_samples", "picture_png", "write_animation",
           "write_picture"]

PICTURE_SUFFIXES = (".png", ".pdf", ".svg")
ANIMATION_SUFFIXES = (".gif", ".mp4")
FIGURE_SIZE = (11.0, 8.0)  # inches: four views on a landscape page
DEFAULT_FRAMES = 100
"""Frames an animation has when no stride is given: the stride is the samples over this, rounded up."""


def _atomic(path: Path, write: Callable[[Path], None]) -> Path:
    """Run ``write(temp)`` for a temporary file next to ``path`` ending in the same suffix (matplotlib's
    writers choose the format by it), moved onto ``path`` when it succeeds; nothing is left otherwise."""
    writable_folder(path.parent, option="-o")
    with atomic_path(path, suffix=path.suffix) as temp:
        write(temp)
    return path


def _picture(result: KCResult, sample: int | None, exaggerate: float, size: tuple[float, float]) -> Any:
    """The figure of the four views (matplotlib's Agg backend: no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    geometry = car_geometry(result, sample, exaggerate)
    fig = Figure(figsize=size, layout="constrained")
    draw_geometry(fig, geometry, caption=caption_of(result, geometry, exaggerate))
    return fig


def write_picture(result: KCResult, path: str | os.PathLike[str], sample: int | None = None,
                  exaggerate: float = 1.0, dpi: int = 120) -> Path:
    """Write the four views of the car at ``sample`` of ``result`` (default: the set-up sample) to a PNG,
    PDF or SVG file (by suffix). Returns the path written."""
    path = Path(path)
    if path.suffix.lower() not in PICTURE_SUFFIXES:
        raise ViewError(str(path), f"a picture file name ending in {', '.join(PICTURE_SUFFIXES)}",
                        repr(path.suffix) if path.suffix else "no suffix")
    fig = _picture(result, sample, exaggerate, FIGURE_SIZE)
    return _atomic(path, lambda temp: fig.savefig(temp, dpi=dpi))


def picture_png(result: KCResult, sample: int | None = None, exaggerate: float = 1.0,
                size: tuple[float, float] = FIGURE_SIZE, dpi: int = 100) -> bytes:
    """The four views as PNG bytes (``size`` in inches), for a document that embeds the picture (a
    workbook's drawing, a report page)."""
    import io

    buffer = io.BytesIO()
    _picture(result, sample, exaggerate, size).savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def animation_samples(result: KCResult, stride: int | None = None, first: int = 0) -> range:
    """The samples an animation shows: every ``stride``-th from ``first`` (default stride: the one giving
    about :data:`DEFAULT_FRAMES` frames)."""
    n = len(result)
    first = sample_at(result, first)
    if stride is None:
        stride = max(1, math.ceil((n - first) / DEFAULT_FRAMES))
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise ViewError("stride", "a whole number of samples >= 1", repr(stride))
    return range(first, n, stride)


def write_animation(result: KCResult, path: str | os.PathLike[str], exaggerate: float = 1.0,
                    stride: int | None = None, fps: float = 10.0, dpi: int = 80) -> Path:
    """Write an animation of the whole of ``result`` (every ``stride``-th sample, see
    :func:`animation_samples`), the motion from the set-up exaggerated by ``exaggerate``: GIF through
    matplotlib's PillowWriter, MP4 through its FFMpegWriter (ffmpeg must be installed). One scale for
    every frame. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib import animation
    from matplotlib.figure import Figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise ViewError(str(path), f"an animation file name ending in {', '.join(ANIMATION_SUFFIXES)}",
                        repr(path.suffix) if path.suffix else "no suffix")
    if not (math.isfinite(fps) and fps > 0):
        raise ViewError("frames per second", "a finite number > 0", repr(fps))
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise ViewError(str(path), "ffmpeg on PATH for an MP4 (matplotlib's FFMpegWriter uses it); write a .gif "
                        "instead, or install ffmpeg", "no ffmpeg")
    samples = animation_samples(result, stride)
    geometries = [car_geometry(result, k, exaggerate) for k in samples]
    limits = view_limits(geometries)
    fig = Figure(figsize=FIGURE_SIZE, layout="constrained")
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)

    def write(temp: Path) -> None:
        # Drawn once, then each frame moves the lines: the parts come in the same order at every sample.
        drawn = draw_geometry(fig, geometries[0], limits, caption=caption_of(result, geometries[0], exaggerate))
        fig.draw_without_rendering()  # lays the figure out once: the frames share the limits, so the layout
        fig.set_layout_engine("none")
        with writer.saving(fig, str(temp), dpi):
            for geometry in geometries:
                for view, lines in drawn.items():
                    move_view(lines, geometry, view)
                fig.suptitle(caption_of(result, geometry, exaggerate), fontsize=10)
                writer.grab_frame()

    return _atomic(path, write)
