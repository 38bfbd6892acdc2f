"""The report's pages, each drawn on a matplotlib Figure of the paper's size: the cover, the metrics
table (several pages as needed), one page of overlays per test with standard plots, and the notes.

Every page has the same frame: a header line (the report's title and vehicle), a footer (kcrig's
version, the page number "page k of N"). Positions are in millimetres from the page's top-left
corner, converted to figure fractions in one place (:class:`Frame`), so that A4 and Letter share the
layout.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .content import ReportTest

__all__ = ["PAPERS", "Frame", "Page", "cover_page", "metrics_pages", "notes_pages", "overlay_boxes", "overlay_page"]

PAPERS = {"a4": (210.0, 297.0), "letter": (215.9, 279.4)}
"""Paper name -> (width, height) in mm, portrait."""
_MM_PER_INCH = 25.4
_MARGIN = 15.0
_LINE = 4.6
"""The metrics table's row height, mm (9 pt text)."""

SIM_STYLE = {"lw": 1.1}
MEAS_STYLE = {"lw": 0.8, "ls": "--"}
MEAS_COLOURS = ("0.15", "0.55")
"""The measured lines' greys: the axle's left wheel dark, the right light."""


@dataclass(frozen=True)
class Frame:
    """A page's geometry and its running header and footer text."""

    paper: str
    title: str
    vehicle: str
    version: str

    @property
    def size_mm(self) -> tuple[float, float]:
        return PAPERS[self.paper]

    def figure(self):  # -> matplotlib.figure.Figure
        from matplotlib.figure import Figure

        w, h = self.size_mm
        return Figure(figsize=(w / _MM_PER_INCH, h / _MM_PER_INCH))

    def xy(self, x_mm: float, y_mm: float) -> tuple[float, float]:
        """Figure fractions of a point ``x_mm`` from the left edge, ``y_mm`` from the top."""
        w, h = self.size_mm
        return x_mm / w, 1.0 - y_mm / h

    def box(self, x_mm: float, y_mm: float, w_mm: float, h_mm: float) -> list[float]:
        """[left, bottom, width, height] in figure fractions of a box whose top-left is (x_mm, y_mm)."""
        w, h = self.size_mm
        return [x_mm / w, 1.0 - (y_mm + h_mm) / h, w_mm / w, h_mm / h]

    def text(self, fig, x_mm: float, y_mm: float, s: str, **kw) -> None:
        fig.text(*self.xy(x_mm, y_mm), s, va=kw.pop("va", "baseline"), **kw)

    def decorate(self, fig, number: int, total: int) -> None:
        """The running header and footer of page ``number`` of ``total``."""
        w, h = self.size_mm
        self.text(fig, _MARGIN, 10.0, self.title, fontsize=8, color="0.3")
        self.text(fig, w - _MARGIN, 10.0, self.vehicle, fontsize=8, color="0.3", ha="right")
        fig.add_artist(_rule(self, 11.5))
        self.text(fig, _MARGIN, h - 8.0, f"kcrig {self.version}", fontsize=7, color="0.4")
        self.text(fig, w / 2, h - 8.0, f"page {number} of {total}", fontsize=8, ha="center")

    @property
    def body_top(self) -> float:
        return 18.0

    @property
    def body_bottom(self) -> float:
        return self.size_mm[1] - 16.0


def _rule(frame: Frame, y_mm: float):
    from matplotlib.lines import Line2D

    (x0, y), (x1, _) = frame.xy(_MARGIN, y_mm), frame.xy(frame.size_mm[0] - _MARGIN, y_mm)
    return Line2D([x0, x1], [y, y], lw=0.4, color="0.5")


@dataclass(frozen=True)
class Page:
    """A page to draw: ``draw(fig, frame)`` puts its body on the figure; ``kind`` names it (cover,
    metrics, overlays, notes) and ``plots`` the axes boxes it fills (for tests that check its drawing)."""

    kind: str
    draw: Callable[..., None]
    test_no: str = ""


# ---------------------------------------------------------------------------------------------- cover
def cover_page(tests: Sequence[ReportTest], *, heading: str, date: str, version: str,
               measurements: Sequence[tuple[str, str]]) -> Page:
    """The cover: heading, vehicle(s), the tests, the date, kcrig's version, the FMU and its checksum,
    the vehicle file(s) and the measurement files with their checksums."""

    def draw(fig, frame: Frame) -> None:
        w, _ = frame.size_mm
        y = 45.0
        frame.text(fig, _MARGIN, y, heading, fontsize=20, weight="bold")
        y += 10
        vehicles = sorted({t.vehicle for t in tests})
        frame.text(fig, _MARGIN, y, "Vehicle: " + "; ".join(vehicles), fontsize=12)
        y += 7
        frame.text(fig, _MARGIN, y, f"Report date: {date}      kcrig {version}", fontsize=9)
        y += 10
        rows: list[tuple[str, str]] = []
        for fmu in sorted({(str(t.provenance.get("fmu", "")), str(t.provenance.get("fmu_sha256", ""))) for t in tests}):
            rows.append(("FMU", f"{fmu[0]}\nsha256 {fmu[1] or '(not recorded)'}"))
        for veh in sorted({(str(t.provenance.get("vehicle_file", "")), str(t.provenance.get("vehicle_sha256", "")))
                           for t in tests}):
            rows.append(("Vehicle file", f"{veh[0]}\nsha256 {veh[1] or '(not recorded)'}"))
        for source, digest in measurements:
            rows.append(("Measurement", f"{source}\nsha256 {digest}"))
        for label, value in rows:
            frame.text(fig, _MARGIN, y, label, fontsize=8, weight="bold")
            for k, part in enumerate(value.split("\n")):
                frame.text(fig, _MARGIN + 28, y + k * 3.6, _clip(part, 100), fontsize=7, family="monospace")
            y += 9
        y += 4
        car = next((t for t in tests if t.car is not None), None)
        bottom = frame.body_bottom
        if car is not None:
            # The car on the rig (front, side, top, 3-D) in the lower part of the page.
            bottom = frame.body_bottom - _CAR_HEIGHT
            from ..view.draw import draw_geometry

            frame.text(fig, _MARGIN, bottom + 2.0, "The car on the rig", fontsize=11, weight="bold")
            frame.text(fig, _MARGIN + 42.0, bottom + 2.0, _clip(car.car_caption, 95), fontsize=7.5, color="0.3")
            draw_geometry(_region(fig, frame, _MARGIN, bottom + 5.0, w - 2 * _MARGIN, _CAR_HEIGHT - 5.0), car.car)
        frame.text(fig, _MARGIN, y, f"Tests ({len(tests)})", fontsize=11, weight="bold")
        y += 6
        per_column = max(1, int((bottom - 5.0 - y) / 4.0))  # clear of the picture's heading
        col_w = (w - 2 * _MARGIN) / 2
        for k, t in enumerate(tests):
            col, row = divmod(k, per_column)
            if col > 1:
                frame.text(fig, _MARGIN, bottom, f"... and {len(tests) - k} more", fontsize=7)
                break
            frame.text(fig, _MARGIN + col * col_w, y + row * 4.0,
                       _clip(f"{t.test.test_no}  {t.test.name}", 62), fontsize=7.5)

    return Page("cover", draw)


_CAR_HEIGHT = 112.0
"""mm of the cover the car-on-rig picture takes."""


def _region(fig, frame: Frame, x_mm: float, y_mm: float, w_mm: float, h_mm: float):
    """A SubFigure over a box of the page (top-left at x_mm, y_mm). A SubFigure spans the whole of its
    grid cell (a GridSpec's margins do not move it), so the box is the middle cell of a 3 x 3 grid."""
    page_w, page_h = frame.size_mm
    grid = fig.add_gridspec(3, 3, width_ratios=[x_mm, w_mm, page_w - x_mm - w_mm],
                            height_ratios=[y_mm, h_mm, page_h - y_mm - h_mm], left=0, right=1, bottom=0, top=1,
                            wspace=0, hspace=0)
    return fig.add_subfigure(grid[1, 1])


def _clip(s: str, n: int) -> str:
    return s if len(s) <= n else s[: n - 1] + "\u2026"


# ---------------------------------------------------------------------------------------------- metrics
def _fmt(value: float) -> str:
    if not math.isfinite(value):
        return ""
    return f"{value:.4g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.3e}"


def _metric_rows(tests: Sequence[ReportTest], correlation: bool) -> list[tuple[tuple[str, ...], bool]]:
    """The table's rows (cells, flagged) in test order, then registry order."""
    rows = []
    for t in tests:
        for m in t.metrics:
            cells: tuple[str, ...]
            if correlation:
                pct = m.delta_percent
                cells = (t.test.test_no, m.metric, m.location, m.unit, _fmt(m.measured), _fmt(m.value),
                         _fmt(m.delta), "" if not math.isfinite(pct) else f"{pct:+.1f}", m.band,
                         "OUT" if m.flagged else "")
            else:
                cells = (t.test.test_no, m.metric, m.location, m.unit, _fmt(m.value))
            rows.append((cells, m.flagged))
    return rows


_SIM_COLUMNS = (("Test", 0.0), ("Metric", 16.0), ("Location", 92.0), ("Unit", 116.0), ("Value", 170.0))
_CORR_COLUMNS = (("Test", 0.0), ("Metric", 10.0), ("Loc.", 56.0), ("Unit", 66.0), ("Measured", 98.0),
                 ("Simulated", 116.0), ("Delta", 134.0), ("Delta %", 148.0), ("Band", 151.0), ("Flag", 173.0))
_RIGHT_ALIGNED = {"Value", "Measured", "Simulated", "Delta", "Delta %"}


def metrics_pages(tests: Sequence[ReportTest], frame_height_mm: float, *, correlation: bool) -> list[Page]:
    """The metrics table over as many pages as it needs; out-of-band rows in red (correlation)."""
    rows = _metric_rows(tests, correlation)
    columns = _CORR_COLUMNS if correlation else _SIM_COLUMNS
    per_page = max(1, int((frame_height_mm - 18.0 - 16.0 - 22.0) / _LINE))
    chunks = [rows[k:k + per_page] for k in range(0, len(rows), per_page)] or [[]]

    def page(chunk: list[tuple[tuple[str, ...], bool]], k: int) -> Page:
        def draw(fig, frame: Frame) -> None:
            y = frame.body_top + 6
            title = "K&C metrics, measured against simulated" if correlation else "K&C metrics"
            frame.text(fig, _MARGIN, y, title + (f" (continued, {k + 1}/{len(chunks)})" if k else ""),
                       fontsize=12, weight="bold")
            y += 8
            for name, x in columns:
                frame.text(fig, _MARGIN + x, y, name, fontsize=8, weight="bold",
                           ha="right" if name in _RIGHT_ALIGNED else "left")
            fig.add_artist(_rule(frame, y + 1.2))
            y += _LINE + 0.6
            if not chunk:
                frame.text(fig, _MARGIN, y, "No metrics: none of the tests has a metric defined for its type.",
                           fontsize=8)
            for cells, flagged in chunk:
                color = "#C00000" if flagged else "black"
                for (name, x), cell in zip(columns, cells, strict=True):
                    frame.text(fig, _MARGIN + x, y, _clip(cell, (44 if not correlation else 27) if name == "Metric" else 15), fontsize=7.5,
                               color=color, ha="right" if name in _RIGHT_ALIGNED else "left",
                               weight="bold" if flagged and name == "Flag" else "normal")
                y += _LINE

        return Page("metrics", draw)

    return [page(c, k) for k, c in enumerate(chunks)]


# ---------------------------------------------------------------------------------------------- overlays
def overlay_grid(n: int) -> tuple[int, int]:
    """(rows, columns) of a page of ``n`` plots: two columns, one for a single plot."""
    cols = 1 if n == 1 else 2
    return math.ceil(n / cols), cols


def overlay_boxes(frame: Frame, n: int) -> list[list[float]]:
    """The axes boxes (figure fractions) of a page of ``n`` plots, in reading order."""
    w, _ = frame.size_mm
    rows, cols = overlay_grid(n)
    top, bottom = frame.body_top + 20.0, frame.body_bottom - 4.0
    gap_x, gap_y = 18.0, 17.0
    cell_w = (w - 2 * _MARGIN - 12.0 - (cols - 1) * gap_x) / cols
    cell_h = min(70.0, (bottom - top - (rows - 1) * gap_y) / rows)
    return [frame.box(_MARGIN + 12.0 + c * (cell_w + gap_x), top + r * (cell_h + gap_y), cell_w, cell_h)
            for r in range(rows) for c in range(cols)][:n]


def overlay_page(t: ReportTest) -> Page:
    """One page of ``t``'s standard plots; measured lines (dashed, greys) behind the simulated ones."""

    def draw(fig, frame: Frame) -> None:
        frame.text(fig, _MARGIN, frame.body_top + 6, f"Test {t.test.test_no}: {t.test.name}", fontsize=12,
                   weight="bold")
        sub = f"{t.samples} samples, ran {t.ran_at}"
        if t.measurement is not None:
            sub += f"; measured: {t.measurement.get('source', '')} (dashed grey)"
        frame.text(fig, _MARGIN, frame.body_top + 11, _clip(sub, 120), fontsize=7.5, color="0.3")
        failed = next((n for n in t.notes if n.startswith("NOT COMPARED")), None)
        if failed is not None:  # asked for, not had: said where the reader looks for the measured lines
            frame.text(fig, _MARGIN, frame.body_top + 15, _clip(failed, 130), fontsize=7.5, color="#C00000")
        for box, drawn in zip(overlay_boxes(frame, len(t.plots)), t.plots, strict=True):
            ax = fig.add_axes(box)
            ax.grid(True, lw=0.3)
            ax.tick_params(labelsize=6.5)
            # The rig's curves in greys behind, the simulation's in colour on top (the seed's practice:
            # one colour for the physical rig, another for the simulation).
            for k, line in enumerate(drawn.measured):
                ax.plot(line.x, line.y, color=MEAS_COLOURS[k % len(MEAS_COLOURS)], label=f"{line.label} meas",
                        zorder=1, **MEAS_STYLE)
            for k, line in enumerate(drawn.lines):
                ax.plot(line.x, line.y, color=f"C{k}", label=f"{line.label} sim" if drawn.measured else line.label,
                        zorder=2, **SIM_STYLE)
            ax.set_title(drawn.plot.title, fontsize=8)
            ax.set_xlabel(drawn.plot.x_title, fontsize=7)
            ax.set_ylabel(drawn.plot.y_title, fontsize=7)
            if drawn.lines or drawn.measured:
                ax.legend(fontsize=6, loc="upper left")

    return Page("overlays", draw, t.test.test_no)


# ---------------------------------------------------------------------------------------------- notes
def notes_pages(tests: Sequence[ReportTest], general: Sequence[str], frame_height_mm: float) -> list[Page]:
    """The notes, over as many pages as they need: the report's conventions, tests without standard
    plots, and what each test's run recorded (defaults taken, FMU warnings, metrics not had)."""
    paragraphs: list[str] = list(general)
    plain = [t.test.test_no for t in tests if not t.plots]
    if plain:
        paragraphs.append("Tests without standard plots (set-up, pitch, wheel-travel types): " + ", ".join(plain) + ".")
    for t in tests:
        paragraphs.extend(f"Test {t.test.test_no}: {note}" for note in t.notes)
    lines: list[str] = []
    for paragraph in paragraphs:
        lines.extend(textwrap.wrap(paragraph, 110) or [""])
        lines.append("")
    per_page = max(1, int((frame_height_mm - 18.0 - 16.0 - 16.0) / 4.0))
    chunks = [lines[k:k + per_page] for k in range(0, len(lines), per_page)] or [[]]

    def page(chunk: list[str], k: int) -> Page:
        def draw(fig, frame: Frame) -> None:
            y = frame.body_top + 6
            frame.text(fig, _MARGIN, y, "Notes" + (f" (continued, {k + 1}/{len(chunks)})" if k else ""),
                       fontsize=12, weight="bold")
            y += 8
            for line in chunk:
                frame.text(fig, _MARGIN, y, line, fontsize=7.5)
                y += 4.0

        return Page("notes", draw)

    return [page(c, k) for k, c in enumerate(chunks)]
