"""The standard plots of a test run: native scatter charts (:class:`~kcengine.writeback.plan.Chart`)
on the test's charts sheet (``T4.1 charts``), their series pointing at the columns of its channel
sheet, and a matplotlib picture where a chart cannot show the data well.

Which plots a test gets is :mod:`kcengine.analysis.plot_set`'s list (the same as the report's and the
correlation overlays'). Their picture draws each loop of :func:`~kcengine.analysis.plot_set.loop_plots`
with every sample, up and down branches in two line styles.
"""

from __future__ import annotations

import struct
import threading
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.plot_set import loop_plots, standard_plots
from ..results.result import KCResult
from ..spec.kctest import KCTest
from .channel_sheet import ChannelColumns, channel_columns, sheet_name
from .plan import Cells, Chart, PageSetup, Picture, Series, SheetSpec

__all__ = ["CHARTS_MARK", "LoopPicture", "chart_sheet", "chart_sheet_name", "charts_of", "draw_loops", "draws_loops",
           "loop_picture", "picture_of", "png_rgba"]

_CHART_W_CM, _CHART_H_CM = 16.0, 9.0
_ROWS_PER_CHART, _COLS_PER_CHART = 21, 10
"""Cells a chart of 16 x 9 cm needs, with a gap: 21 rows of 0.45 cm (LibreOffice; Excel's 0.53 cm rows leave
more gap), 10 columns of 1.7 cm."""
_FIRST_CHART_ROW = 3


CHARTS_MARK = "kcrig charts sheet"
"""The mark (:attr:`~kcengine.writeback.plan.SheetSpec.mark`) a charts sheet is written with."""


def chart_sheet_name(test_no: str) -> str:
    """The charts sheet's name for a test number (``4.1`` -> ``T4.1 charts``)."""
    return f"{sheet_name(test_no)} charts"


def _place(k: int) -> tuple[int, int]:
    """Top-left cell of the k-th chart: two charts side by side per band."""
    return _FIRST_CHART_ROW + (k // 2) * _ROWS_PER_CHART, 1 + (k % 2) * _COLS_PER_CHART


def _series(cols: ChannelColumns, label: str, x: str, y: str) -> Series | None:
    if x not in cols.column or y not in cols.column:
        return None
    return Series(label, cols.sheet, cols.column[x], cols.column[y], cols.first_row, cols.last_row)


def _chart(title: str, x_title: str, y_title: str, series: Sequence[Series | None]) -> tuple | None:
    kept = tuple(s for s in series if s is not None)
    return (title, x_title, y_title, kept) if kept else None


def _specs(test: KCTest, cols: ChannelColumns) -> list[tuple]:
    """(title, x title, y title, series) of each chart of the test (:func:`standard_plots`), in sheet
    order; a line whose quantities the sheet lacks is left out, a chart without lines too."""
    out = [_chart(p.title, p.x_title, p.y_title, [_series(cols, ln.label, ln.x, ln.y) for ln in p.lines])
           for p in standard_plots(test)]
    return [c for c in out if c is not None]


def charts_of(result: KCResult, test: KCTest) -> tuple[Chart, ...]:
    """The native charts of ``result``, placed on its charts sheet."""
    cols = channel_columns(result, test)
    charts = []
    for k, (title, x_title, y_title, series) in enumerate(_specs(test, cols)):
        row, col = _place(k)
        charts.append(Chart(title, x_title, y_title, series, row, col, _CHART_W_CM, _CHART_H_CM))
    return tuple(charts)


def draws_loops(test: KCTest) -> bool:
    """Whether the charts sheet of ``test`` has a loops picture (compliance tests by pad loads, bounce)."""
    return loop_plots(test) is not None


@dataclass(frozen=True)
class LoopPicture:
    """What a loops picture draws, without the result (small, pickled to a picture process):
    ``panels`` each (x title, y title, [(corner, x samples, y samples)])."""

    test_no: str
    title: str
    panels: tuple[tuple[str, str, tuple[tuple[str, np.ndarray, np.ndarray], ...]], ...]

    @property
    def caption(self) -> str:
        return f"Test {self.test_no}: {self.title}; solid: x increasing, dashed: x decreasing"


def loop_picture(result: KCResult, test: KCTest) -> LoopPicture | None:
    """The loops picture of ``result`` (compliance and bounce tests), else None."""
    spec = loop_plots(test)
    if spec is None:
        return None
    title, panels = spec
    names = {ch.name for ch in result.channels}
    drawn = tuple(
        (p.x_title, p.y_title, tuple((ln.label, result.get_channel(ln.x), result.get_channel(ln.y))
                                     for ln in p.lines if ln.x in names and ln.y in names))
        for p in panels)
    return LoopPicture(test.test_no, title, drawn)


class _LoopFigure:
    """A figure of ``n`` loop panels, drawn again for each test: building a Figure and its axes and
    ticks costs a third of a picture (the ticks' artists are made on the first draw), so one is kept
    per panel count and only the lines, labels, legend and title change (:func:`picture_of`)."""

    WIDTH_PX, HEIGHT_PX, DPI = 1000, 420, 100

    def __init__(self, n: int) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(self.WIDTH_PX / self.DPI, self.HEIGHT_PX / self.DPI), dpi=self.DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = [self.figure.add_subplot(1, n, k + 1) for k in range(n)]
        for ax in self.axes:
            ax.grid(True, lw=0.3)
            ax.locator_params(nbins=6)  # fewer tick labels: text is half of a draw
        # fixed: tight_layout costs a third more
        self.figure.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.88, wspace=0.22)

    def draw(self, picture: LoopPicture) -> bytes:
        """The PNG of ``picture``."""
        for ax, (x_title, y_title, lines) in zip(self.axes, picture.panels, strict=True):
            for line in list(ax.lines):
                line.remove()
            if ax.get_legend() is not None:
                ax.get_legend().remove()
            ax.set_prop_cycle(None)  # each test's corners in the same colours as in a fresh figure
            for corner, x, y in lines:
                rising = np.concatenate([[True], np.diff(x) >= 0])
                line = ax.plot(np.where(rising, x, np.nan), np.where(rising, y, np.nan), lw=0.9, label=corner)[0]
                ax.plot(np.where(~rising, x, np.nan), np.where(~rising, y, np.nan), lw=0.9, ls="--",
                        color=line.get_color())
            ax.relim()
            ax.autoscale_view()
            ax.set_xlabel(x_title)
            ax.set_ylabel(y_title)
            if ax.lines:
                ax.legend(fontsize=7, loc="upper right")  # "best" searches every point: dear with thousands
        self.figure.suptitle(picture.caption, fontsize=10)
        self.canvas.draw()
        return png_rgba(np.asarray(self.canvas.buffer_rgba()), self.DPI)


def png_rgba(rgba: np.ndarray, dpi: float) -> bytes:
    """A PNG of the pixels ``rgba`` (height x width x 4, uint8), at ``dpi``: the canvas as it is, without
    matplotlib's round trip through PIL (a third of a picture's time at zlib level 1); deflated by
    ISA-L at its level 1 where it is there (kcengine.writeback.xlsx.zipcopy), zlib's level 1 else."""
    from .xlsx.zipcopy import zlib_stream

    height, width, _ = rgba.shape
    rows = np.empty((height, 1 + 4 * width), dtype=np.uint8)
    rows[:, 0] = 0  # filter type None: the rows as they are
    rows[:, 1:] = rgba.reshape(height, 4 * width)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    per_metre = round(dpi / 0.0254)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
            + chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1))
            + chunk(b"IDAT", zlib_stream(memoryview(rows).cast("B"), 1)) + chunk(b"IEND", b""))


_FIGURES: dict[int, _LoopFigure] = {}
_FIGURES_LOCK = threading.Lock()
"""The loop figures by panel count; the lock because a figure is drawn by one thread at a time."""


def draw_loops(picture: LoopPicture) -> bytes:
    """The PNG of ``picture``, drawn on this process's kept figure for its panel count."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    with _FIGURES_LOCK:
        figure = _FIGURES.get(len(picture.panels))
        if figure is None:
            figure = _FIGURES[len(picture.panels)] = _LoopFigure(len(picture.panels))
        return figure.draw(picture)


def _placed(picture: LoopPicture, png: bytes, row: int, col: int) -> Picture:
    return Picture(png, row, col, _LoopFigure.WIDTH_PX, _LoopFigure.HEIGHT_PX,
                   f"Test {picture.test_no} {picture.title}")


def picture_of(result: KCResult, test: KCTest, row: int, col: int) -> Picture | None:
    """A PNG of the test's hysteresis loops (compliance and bounce tests), else None."""
    picture = loop_picture(result, test)
    return None if picture is None else _placed(picture, draw_loops(picture), row, col)


def chart_sheet(result: KCResult, test: KCTest, png: bytes | None = None) -> SheetSpec | None:
    """The charts sheet of ``result``; None for a test without standard plots (set-up, pitch, wheel travel).
    ``png``: its loops picture when already drawn (``draw_loops(loop_picture(result, test))``, e.g. in
    another process), else it is drawn here."""
    charts = charts_of(result, test)
    if not charts:
        return None
    bands = (len(charts) + 1) // 2
    row = _FIRST_CHART_ROW + bands * _ROWS_PER_CHART
    loops = loop_picture(result, test)
    picture = None
    if loops is not None:
        picture = _placed(loops, png if png is not None else draw_loops(loops), row, 1)
    title = (f"Test {test.test_no}: {test.name}: standard plots (data on sheet '{sheet_name(test.test_no)}'; "
             "the charts are Excel charts, restyle them as you like)")
    # A printed page holds two bands of charts; the picture starts a page of its own.
    breaks = [_FIRST_CHART_ROW - 1 + k * _ROWS_PER_CHART for k in range(2, bands, 2)]
    if picture is not None:
        breaks.append(picture.row - 1)
    return SheetSpec(
        name=chart_sheet_name(test.test_no),
        blocks=(Cells(1, 1, [[title]], styles=["title"]),),
        page=PageSetup(landscape=True, fit_width=1, fit_height=0, header_text=f"Test {test.test_no} {test.name}"),
        charts=charts,
        pictures=() if picture is None else (picture,),
        row_breaks=tuple(breaks),
        tab_color="70AD47",
        mark=CHARTS_MARK,
    )
