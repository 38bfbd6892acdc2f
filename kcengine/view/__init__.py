"""The car on the rig: a picture (front, side, top and 3-D views) at any sample of a result recorded with
the geometry channels (``geometry=True``, ``kcrig run --geometry``), and an animation of a whole test.

- :func:`car_geometry`: the data behind the picture (every hardpoint in vehicle and ground axes, the parts);
- :func:`draw_car`: draw it into a matplotlib Figure, SubFigure (a region of a report page) or Axes;
- :func:`write_picture`, :func:`write_animation`: PNG/PDF/SVG and GIF/MP4 files, written atomically;
  :func:`picture_png`: the picture as PNG bytes, for a workbook or report to embed.

Names are imported when first used, so that ``kcrig --help`` (which registers ``kcrig view``) does not
import numpy or matplotlib.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {
    "CarGeometry": ".geometry",
    "Part": ".geometry",
    "ViewError": ".geometry",
    "car_geometry": ".geometry",
    "sample_at": ".geometry",
    "draw_car": ".draw",
    "draw_geometry": ".draw",
    "draw_view": ".draw",
    "move_view": ".draw",
    "picture_png": ".files",
    "write_animation": ".files",
    "write_picture": ".files",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_WHERE[name], __name__), name)
    globals()[name] = value
    return value
