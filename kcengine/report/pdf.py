"""The printed K&C report as a PDF: the cover, the metrics table, one page of overlays per test with
standard plots, and the notes; A4 or Letter, fonts embedded, pages numbered.

::

    from kcengine.report import report_test, write_report

    write_report([report_test(result) for result in results], "report.pdf", paper="a4")

Written with matplotlib's PDF backend: the report's plots are matplotlib's already (the workbook's
loop pictures, ``kcrig view``), it is a dependency kcrig has, its PDFs embed their fonts (TrueType,
subset: ``pdf.fonttype`` 42) and keep the curves as vectors; a report library would add a second
drawing model for the same figures. The file is written to a temporary name beside the target and
put in place only when complete (:func:`~kcengine.results.formats.common.atomic_path`).
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Sequence
from pathlib import Path

from ..errors import KcrigError
from ..results.formats.common import atomic_path, software_version
from .content import ReportTest
from .pages import PAPERS, Frame, Page, cover_page, metrics_pages, notes_pages, overlay_page

__all__ = ["GENERAL_NOTES", "report_pages", "write_report"]

GENERAL_NOTES = (
    "Axes and signs: ISO 8855 (x forward, y left, z up); toe + toe-in, camber + top of the wheel outward, "
    "as kcrig's channel table and docs/metrics.md define them. Units: mm, deg, N, N.m as printed beside each value.",
    "Metrics are the gradients and values of docs/metrics.md, computed from each test's result by "
    "kcengine.analysis.metrics; the plots are each test type's standard plots (kcengine.analysis.plot_set), "
    "the same as the workbook's charts.",
)
CORRELATION_NOTES = (
    "Measured lines are dashed grey (the left wheel dark, the right light), simulated solid in colour. The measurement is aligned to "
    "the simulation by its excitation. Delta = simulated - measured; Delta % of the measured value; a metric "
    "outside its tolerance band is flagged OUT and printed in red.",
)


def report_pages(tests: Sequence[ReportTest], *, paper: str = "a4", date: str | None = None,
                 title: str | None = None) -> tuple[Frame, list[Page]]:
    """The frame and the pages of a report of ``tests``, in order, not yet drawn."""
    if paper not in PAPERS:
        raise KcrigError(f"report paper: expected one of {', '.join(PAPERS)}, got {paper!r}")
    if not tests:
        raise KcrigError("report: expected at least one test result, got none")
    correlation = any(t.measurement is not None for t in tests)
    heading = title or ("K&C correlation report" if correlation else "K&C report")
    vehicles = "; ".join(sorted({t.vehicle for t in tests}))
    frame = Frame(paper, heading, vehicles, software_version())
    date = date or _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    measurements = sorted({(str(t.measurement.get("source", "")), str(t.measurement.get("sha256", "")))
                           for t in tests if t.measurement is not None})
    height = PAPERS[paper][1]
    pages = [cover_page(tests, heading=heading, date=date, version=frame.version, measurements=measurements)]
    pages += metrics_pages(tests, height, correlation=correlation)
    pages += [overlay_page(t) for t in tests if t.plots]
    pages += notes_pages(tests, GENERAL_NOTES + (CORRELATION_NOTES if correlation else ()), height)
    return frame, pages


def write_report(tests: Sequence[ReportTest], path: str | os.PathLike[str], *, paper: str = "a4",
                 date: str | None = None, title: str | None = None) -> Path:
    """Write the report of ``tests`` (:func:`~kcengine.report.content.report_test` of each result) to
    ``path``; returns the path. ``paper``: ``a4`` or ``letter``. An existing file is replaced only
    when the new one is complete."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_pdf import PdfPages

    target = Path(path)
    frame, pages = report_pages(tests, paper=paper, date=date, title=title)
    style = {"pdf.fonttype": 42, "pdf.compression": 6, "path.simplify": True, "path.simplify_threshold": 0.2}
    info = {"Title": frame.title, "Subject": frame.vehicle, "Creator": f"kcrig {frame.version}"}
    with atomic_path(target, ".pdf") as tmp, matplotlib.rc_context(style), PdfPages(tmp, metadata=info) as pdf:
        for number, page in enumerate(pages, 1):
            fig = frame.figure()
            page.draw(fig, frame)
            frame.decorate(fig, number, len(pages))
            pdf.savefig(fig)
    return target
