"""A workbook with native charts and a picture, opened and rendered by LibreOffice headless.

LibreOffice re-saves the book as .xlsx: its chart parts then hold the series as LibreOffice
resolved them (its own ``c:numCache`` of the referenced cells), compared with the data written.
The "T4.1 charts" sheet's chart is written without a cache, so its points can only come from the cells.
The rendering (tools/render_workbook.py: LibreOffice to PDF, pdftoppm to PNG) must show the chart:
pixels of the series' colours inside the chart's region of the page, a blank page below it.
Few and small books: LibreOffice takes a second or two a call.
"""

from __future__ import annotations

import io
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from PIL import Image

from kcengine.writeback.plan import Chart, Series, SheetSpec
from tests.test_xlsx_charts import channel_sheet, write_book
from tools.render_workbook import RenderError, SheetChoice, render, soffice_convert

ROOT = Path(__file__).resolve().parents[1]
C = "{http://schemas.openxmlformats.org/drawingml/2006/chart}"
A = "{http://schemas.openxmlformats.org/drawingml/2006/main}"
ROWS = 300
DPI = 60
# openpyxl's default page margins (the test book's sheets are openpyxl's): left 0.75 in, top 1 in
LEFT_IN, TOP_IN = 0.75, 1.0


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> tuple[Path, list[SheetSpec], np.ndarray]:
    folder = tmp_path_factory.mktemp("lo")
    data_sheet, data = channel_sheet("T4.1", rows=ROWS)
    last = 6 + ROWS - 1
    chart = Chart(
        "Toe, both wheels",
        "Wheel travel [mm]",
        "Toe [deg]",
        (Series("Toe FL", "T4.1", 1, 2, 6, last), Series("Toe FR", "T4.1", 1, 3, 6, last)),
        row=1,
        col=1,
        width_cm=16.0,
        height_cm=9.0,
    )
    sheets = [data_sheet, SheetSpec("T4.1 charts", charts=(chart,))]
    path = folder / "book.xlsx"
    write_book(path, sheets, cache_other_sheets=False)
    return path, sheets, data


@pytest.fixture(scope="module")
def resaved(book, tmp_path_factory) -> Path:
    return soffice_convert(book[0], tmp_path_factory.mktemp("lo_xlsx"), "xlsx")


def _title(chart: etree._Element) -> str:
    return "".join(t.text for t in chart.find(f"{C}chart/{C}title").iter(f"{A}t"))


def _points(ref: etree._Element) -> tuple[int, np.ndarray]:
    cache = ref.find(f"{C}numCache")
    count = int(cache.find(f"{C}ptCount").get("val"))
    values = np.full(count, np.nan)
    for pt in cache.iter(f"{C}pt"):
        values[int(pt.get("idx"))] = float(pt.find(f"{C}v").text)
    return count, values


def test_libreoffice_resolves_every_series_with_all_its_points(book, resaved):
    _, sheets, data = book
    with zipfile.ZipFile(resaved) as archive:
        charts = [etree.fromstring(archive.read(n)) for n in archive.namelist() if re.match(r"xl/charts/chart\d+\.xml$", n)]
    by_title = {_title(c): c for c in charts}
    planned = [chart for sheet in sheets for chart in sheet.charts]
    assert sorted(by_title) == sorted(c.title for c in planned)
    for chart in planned:
        series = by_title[chart.title].findall(f"{C}chart/{C}plotArea/{C}scatterChart/{C}ser")
        assert len(series) == len(chart.series), chart.title
        for ser, want in zip(series, chart.series, strict=True):
            for axis, col in (("xVal", want.x_col), ("yVal", want.y_col)):
                ref = ser.find(f"{C}{axis}/{C}numRef")
                letter = "ABCD"[col - 1]
                assert ref.find(f"{C}f").text == f"'T4.1'!${letter}$6:${letter}${want.last_row}"
                count, values = _points(ref)
                assert count == want.points == ROWS
                # LibreOffice writes 15 significant digits; the empty cell stays a gap
                np.testing.assert_allclose(values, data[:, col - 1], rtol=1e-14, atol=1e-300)
                assert np.array_equal(np.isnan(values), np.isnan(data[:, col - 1]))


def test_libreoffice_keeps_the_picture(book, resaved):
    with zipfile.ZipFile(resaved) as archive:
        media = [n for n in archive.namelist() if n.startswith("xl/media/")]
        pictures = sum(archive.read(n).count(b"<xdr:pic>") for n in archive.namelist() if n.startswith("xl/drawings/drawing"))
        assert len(media) == 1 and pictures == 1
        with Image.open(archive.open(media[0])) as image:
            assert image.size == Image.open(io.BytesIO(book[1][0].pictures[0].png)).size


def _near(pixels: np.ndarray, rgb: str, tolerance: int = 40) -> np.ndarray:
    target = np.array([int(rgb[k : k + 2], 16) for k in (0, 2, 4)])
    return np.all(np.abs(pixels[..., :3].astype(int) - target) <= tolerance, axis=-1)


def test_the_rendered_chart_region_is_not_blank(book, tmp_path):
    path, sheets, _ = book
    pages = render(path, tmp_path, [SheetChoice("T4.1 charts")], dpi=DPI)["T4.1 charts"]
    assert [p.name for p in pages] == ["T4.1_charts-1.png"]
    pixels = np.asarray(Image.open(pages[0]).convert("RGB"))
    chart = sheets[1].charts[0]
    left, top = round(LEFT_IN * DPI), round(TOP_IN * DPI)
    width, height = round(chart.width_cm / 2.54 * DPI), round(chart.height_cm / 2.54 * DPI)
    # a little inside the chart's frame, so that the page's own margins cannot count
    inside = pixels[top + 5 : top + height - 5, left + 5 : left + width - 5]
    assert inside.shape[0] > 100 and inside.shape[1] > 200
    ink = np.any(inside < 200, axis=-1).mean()
    assert ink > 0.02, f"the chart region is nearly blank ({ink:.1%} ink)"
    for colour in ("1F77B4", "D62728"):  # the two series' lines
        assert _near(inside, colour).sum() > 50, f"no line of colour {colour} in the chart region"
    below = pixels[top + height + 20 :, :]
    assert np.any(below < 200, axis=-1).mean() < 0.002, "ink below the chart: it is not where it was anchored"


def test_render_tool_cli_renders_chosen_sheets_and_ranges(book, tmp_path):
    path, _, _ = book
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools/render_workbook.py"), str(path), str(tmp_path), "--sheets", "T4.1 charts", "T4.1!G1:P45"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["T4.1-1.png", "T4.1_charts-1.png"]
    data_page = np.asarray(Image.open(tmp_path / "T4.1-1.png").convert("RGB"))
    # the range beside the data: both charts (toe FR red is in the first only) and the green picture
    for colour, least in (("1F77B4", 50), ("D62728", 50), ("2CA02C", 20)):  # the picture's thin line is faint at 60 dpi
        assert _near(data_page, colour).sum() > least, colour


def test_render_tool_names_a_missing_sheet(book, tmp_path):
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools/render_workbook.py"), str(book[0]), str(tmp_path), "--sheets", "Nope"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert done.returncode == 1
    assert "book.xlsx has no sheet 'Nope'; its sheets: T4.1, T4.1 charts" in done.stderr


def test_libreoffice_that_takes_too_long_is_stopped_with_a_clear_error(book, tmp_path):
    with pytest.raises(RenderError, match=r"LibreOffice took longer than 0.05 s to convert .*book.xlsx to pdf"):
        soffice_convert(book[0], tmp_path, "pdf", timeout=0.05)
    assert not list(tmp_path.glob("*.pdf"))


def test_sheet_choice_parsing():
    assert SheetChoice.parse("T4.1") == SheetChoice("T4.1")
    assert SheetChoice.parse("T4.1!a1:$k$40") == SheetChoice("T4.1", "A1:K40")
    assert SheetChoice.parse("'Bob!s'!A1:B2") == SheetChoice("Bob!s", "A1:B2")
    assert SheetChoice.parse("Wow!") == SheetChoice("Wow!")


def test_a_book_written_twice_by_the_package_writer_opens_with_each_chart_once(book, tmp_path):
    """The real headless adapter (XlsxBook) writes the sheets into a copy of the example workbook,
    twice (the second write replaces the sheets); LibreOffice then finds each chart once, with its
    series and points, beside the user's own sheets."""
    import shutil

    from kcengine.writeback.plan import BookUpdate
    from kcengine.writeback.xlsx import XlsxBook

    _, sheets, data = book
    path = tmp_path / "KC_TestSpec.xlsx"
    shutil.copy(ROOT / "workbooks" / "KC_TestSpec.xlsx", path)
    for _ in range(2):
        written = XlsxBook(path)
        written.apply(BookUpdate(sheets=tuple(sheets)))
        written.commit()
    resaved_book = soffice_convert(path, tmp_path / "lo", "xlsx")
    with zipfile.ZipFile(resaved_book) as archive:
        workbook = etree.fromstring(archive.read("xl/workbook.xml"))
        names = [s.get("name") for s in workbook.iter("{http://schemas.openxmlformats.org/spreadsheetml/2006/main}sheet")]
        charts = [etree.fromstring(archive.read(n)) for n in archive.namelist() if re.match(r"xl/charts/chart\d+\.xml$", n)]
    assert names[:1] == ["Tests"] and names[-2:] == ["T4.1", "T4.1 charts"] and len(names) == len(set(names))
    planned = [chart for sheet in sheets for chart in sheet.charts]
    assert sorted(_title(c) for c in charts) == sorted(c.title for c in planned)
    for chart in charts:
        for ser in chart.iter(f"{C}ser"):
            count, values = _points(ser.find(f"{C}yVal/{C}numRef"))
            assert count == ROWS
            column = "ABCD".index(ser.find(f"{C}yVal/{C}numRef/{C}f").text.split("$")[1])
            np.testing.assert_allclose(values, data[:, column], rtol=1e-14, atol=1e-300)
