"""The DrawingML parts of a sheet's native charts and pictures (:class:`~kcengine.writeback.plan.Chart`,
:class:`~kcengine.writeback.plan.Picture`).

:func:`build_drawing` gives the drawing part of one sheet (``xl/drawings/drawingN.xml``: an anchor per
chart and picture), its relationships, one chart part per chart (``xl/charts/chartK.xml``) and one
PNG per picture (``xl/media/imageM.png``). The package writer picks the numbers, links the drawing
from the sheet and adds the parts and content types; nothing here knows the rest of the package.

Each chart is a standard ``c:scatterChart`` (lines, no markers) whose series reference the sheet's
cells, so that a user can restyle and extend it in Excel. Each series carries a ``c:numCache`` of
the referenced values taken from the plan's :class:`~kcengine.writeback.plan.Numbers` and
:class:`~kcengine.writeback.plan.Cells` blocks, so that a reader that does not recalculate (a
viewer, openpyxl) sees the curves too. Element order follows the ECMA-376 transitional schemas
(``dml-chart.xsd``: CT_ChartSpace, CT_Chart, CT_PlotArea, CT_ScatterChart, CT_ScatterSer, CT_ValAx;
``dml-spreadsheetDrawing.xsd``: CT_OneCellAnchor, CT_GraphicalObjectFrame, CT_Picture): Excel
refuses a chart whose elements are out of order.
"""

from __future__ import annotations

import numbers
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from kcengine import native
from kcengine.errors import PlanError
from kcengine.writeback.plan import Cells, Chart, Numbers, Picture, Series, SheetSpec
from kcengine.writeback.xlsx.workbook_xml import column_letter, quote_sheet

__all__ = ["DrawingParts", "Part", "build_drawing", "cell_range", "column_values"]

CT_DRAWING = "application/vnd.openxmlformats-officedocument.drawing+xml"
CT_CHART = "application/vnd.openxmlformats-officedocument.drawingml.chart+xml"
CT_RELS = "application/vnd.openxmlformats-package.relationships+xml"
CT_PNG = "image/png"

_NS_XDR = "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing"
_NS_A = "http://schemas.openxmlformats.org/drawingml/2006/main"
_NS_C = "http://schemas.openxmlformats.org/drawingml/2006/chart"
_NS_R = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
_NS_PR = "http://schemas.openxmlformats.org/package/2006/relationships"
_REL_CHART = _NS_R + "/chart"
_REL_IMAGE = _NS_R + "/image"

_EMU_PER_CM = 360_000
_EMU_PER_PX = 9_525  # at 96 px per inch, Excel's screen resolution
_MAX_ROW = 1_048_576
_MAX_COL = 16_384
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

_LINE_EMU = 19_050  # 1.5 pt, Excel's default scatter line
_DASHED_LINE_EMU = 31_750  # 2.5 pt
_PALETTE = ("1F77B4", "D62728", "2CA02C", "FF7F0E", "9467BD", "8C564B", "E377C2", "7F7F7F", "BCBD22", "17BECF")
"""Series colours in order (matplotlib's tab10, reordered so the first two, often left and right
wheel, are blue and red): explicit, so Excel and LibreOffice draw the same chart."""

_XML_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


@dataclass(frozen=True)
class Part:
    """One part of the package: its name without a leading slash, its bytes, and its content type
    (``""`` for a part covered by a Default extension, such as a ``.png`` or a ``.rels``)."""

    name: str
    data: bytes
    content_type: str


@dataclass(frozen=True)
class DrawingParts:
    """What a sheet's drawing adds to the package.

    ``drawing_part`` is the name of the drawing part the sheet's relationship targets; ``parts`` are
    the drawing, its relationships, the charts and the media; ``defaults`` the Default content types
    (extension -> type) those parts need.
    """

    drawing_part: str
    parts: list[Part]
    defaults: dict[str, str]


def build_drawing(
    sheet: SheetSpec,
    *,
    drawing_no: int,
    chart_no: int,
    image_no: int,
    sources: Mapping[str, SheetSpec] | None = None,
) -> DrawingParts:
    """The drawing, chart and media parts of ``sheet``'s charts and pictures.

    The drawing is ``xl/drawings/drawing{drawing_no}.xml``, the charts ``xl/charts/chart{chart_no + k}.xml``
    and the pictures ``xl/media/image{image_no + k}.png``, k = 0, 1, ... in the plan's order. A
    series' cached values come from the blocks of the sheet it references: ``sheet`` itself or, for
    a chart of data on another sheet, that sheet's spec in ``sources`` (by name). A series whose
    sheet is in neither gets no cache (Excel and LibreOffice read the cells when they open the book).

    Raises :class:`~kcengine.errors.PlanError` for a sheet without charts or pictures, a series
    outside the sheet's grid, an empty chart, a non-positive size, or a picture that is not a PNG.
    """
    for label, number in (("drawing_no", drawing_no), ("chart_no", chart_no), ("image_no", image_no)):
        if not _is_int(number) or number < 1:
            raise PlanError(sheet.name, label, "an integer >= 1", repr(number))
    if not sheet.charts and not sheet.pictures:
        raise PlanError(sheet.name, "drawing", "at least one chart or picture", "none")
    books = {**(sources or {}), sheet.name: sheet}
    drawing_name = f"xl/drawings/drawing{drawing_no}.xml"
    anchors: list[str] = []
    rels: list[tuple[str, str, str]] = []
    parts: list[Part] = []
    shape_id = 1  # cNvPr ids are unique within the drawing; 1 is left to the sheet, as Excel does
    caches = _CacheText(books)
    for k, chart in enumerate(sheet.charts):
        _check_chart(sheet.name, chart)
        rid = f"rId{len(rels) + 1}"
        name = f"xl/charts/chart{chart_no + k}.xml"
        rels.append((rid, _REL_CHART, f"../charts/chart{chart_no + k}.xml"))
        parts.append(Part(name, _chart_xml(chart, caches).encode("utf-8"), CT_CHART))
        shape_id += 1
        anchors.append(_chart_anchor(chart, rid, shape_id))
    for k, picture in enumerate(sheet.pictures):
        _check_picture(sheet.name, k, picture)
        rid = f"rId{len(rels) + 1}"
        name = f"xl/media/image{image_no + k}.png"
        rels.append((rid, _REL_IMAGE, f"../media/image{image_no + k}.png"))
        parts.append(Part(name, bytes(picture.png), ""))
        shape_id += 1
        anchors.append(_picture_anchor(picture, rid, shape_id))
    drawing = (
        '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
        f'<xdr:wsDr xmlns:xdr="{_NS_XDR}" xmlns:a="{_NS_A}" xmlns:r="{_NS_R}" xmlns:c="{_NS_C}">'
        + "".join(anchors)
        + "</xdr:wsDr>"
    )
    rels_xml = (
        '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
        f'<Relationships xmlns="{_NS_PR}">'
        + "".join(f'<Relationship Id="{rid}" Type="{kind}" Target="{target}"/>' for rid, kind, target in rels)
        + "</Relationships>"
    )
    head = [
        Part(drawing_name, drawing.encode("utf-8"), CT_DRAWING),
        Part(f"xl/drawings/_rels/drawing{drawing_no}.xml.rels", rels_xml.encode("utf-8"), ""),
    ]
    defaults = {"rels": CT_RELS}
    if sheet.pictures:
        defaults["png"] = CT_PNG
    return DrawingParts(drawing_name, head + parts, defaults)


def cell_range(sheet: str, col: int, first_row: int, last_row: int) -> str:
    """The absolute reference of rows ``first_row..last_row`` of column ``col`` on ``sheet``, with
    the sheet name quoted (a quote in it doubled): ``'T4.1'!$C$6:$C$4516``."""
    letters = column_letter(col)
    return f"{quote_sheet(sheet)}!${letters}${first_row}:${letters}${last_row}"


def _chart_xml(chart: Chart, caches: _CacheText) -> str:
    """The ``c:chartSpace`` of one chart (its part's whole text)."""
    x_axis, y_axis = 500_000_001, 500_000_002  # ids local to the chart part
    series = "".join(_series_xml(k, s, caches) for k, s in enumerate(chart.series))
    return (
        '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
        f'<c:chartSpace xmlns:c="{_NS_C}" xmlns:a="{_NS_A}" xmlns:r="{_NS_R}">'
        '<c:date1904 val="0"/><c:roundedCorners val="0"/>'
        "<c:chart>"
        f"{_title_xml(chart.title, size=1400)}"
        '<c:autoTitleDeleted val="0"/>'
        "<c:plotArea><c:layout/>"
        '<c:scatterChart><c:scatterStyle val="lineMarker"/><c:varyColors val="0"/>'
        f'{series}<c:axId val="{x_axis}"/><c:axId val="{y_axis}"/></c:scatterChart>'
        f"{_axis_xml(x_axis, y_axis, 'b', chart.x_title)}"
        f"{_axis_xml(y_axis, x_axis, 'l', chart.y_title)}"
        "</c:plotArea>"
        '<c:legend><c:legendPos val="b"/><c:overlay val="0"/></c:legend>'
        '<c:plotVisOnly val="1"/><c:dispBlanksAs val="gap"/>'
        "</c:chart>"
        "</c:chartSpace>"
    )


def _series_xml(k: int, series: Series, caches: _CacheText) -> str:
    colour = _PALETTE[k % len(_PALETTE)]
    # every second series dashed and wider: the right wheel of a symmetric car lies on the left's
    # curve, and both show whichever is drawn on top (Excel draws the last series on top,
    # LibreOffice the first)
    width, dash = (_DASHED_LINE_EMU, '<a:prstDash val="dash"/>') if k % 2 else (_LINE_EMU, "")
    return (
        f'<c:ser><c:idx val="{k}"/><c:order val="{k}"/>'
        f"<c:tx><c:v>{escape(series.name)}</c:v></c:tx>"
        f'<c:spPr><a:ln w="{width}" cap="rnd"><a:solidFill><a:srgbClr val="{colour}"/></a:solidFill>'
        f"{dash}<a:round/></a:ln></c:spPr>"
        '<c:marker><c:symbol val="none"/></c:marker>'
        f"<c:xVal>{_num_ref(series, series.x_col, caches)}</c:xVal>"
        f"<c:yVal>{_num_ref(series, series.y_col, caches)}</c:yVal>"
        '<c:smooth val="0"/></c:ser>'
    )


def _num_ref(series: Series, col: int, caches: _CacheText) -> str:
    ref = cell_range(series.sheet, col, series.first_row, series.last_row)
    return f"<c:numRef><c:f>{escape(ref)}</c:f>{caches.get(series.sheet, col, series.first_row, series.last_row)}</c:numRef>"


def _axis_xml(axis: int, cross: int, position: str, title: str) -> str:
    # crosses "min": each axis sits at the other's minimum, so it never hides a curve that runs
    # along zero (toe against wheel travel often does), and tick labels stay at the plot's edge.
    return (
        f'<c:valAx><c:axId val="{axis}"/><c:scaling><c:orientation val="minMax"/></c:scaling>'
        f'<c:delete val="0"/><c:axPos val="{position}"/>'
        '<c:majorGridlines><c:spPr><a:ln w="6350"><a:solidFill><a:srgbClr val="D9D9D9"/></a:solidFill>'
        "</a:ln></c:spPr></c:majorGridlines>"
        f"{_title_xml(title, size=1000, rotated=position == 'l')}"
        '<c:numFmt formatCode="General" sourceLinked="0"/>'
        '<c:majorTickMark val="out"/><c:minorTickMark val="none"/><c:tickLblPos val="low"/>'
        f'<c:crossAx val="{cross}"/><c:crosses val="min"/>'
        '<c:crossBetween val="midCat"/></c:valAx>'
    )


def _title_xml(text: str, *, size: int, rotated: bool = False) -> str:
    body = '<a:bodyPr rot="-5400000" vert="horz"/>' if rotated else "<a:bodyPr/>"
    return (
        f"<c:title><c:tx><c:rich>{body}<a:lstStyle/>"
        f'<a:p><a:pPr><a:defRPr sz="{size}" b="1"/></a:pPr>'
        f'<a:r><a:rPr lang="en-US" sz="{size}" b="1"/><a:t>{escape(text)}</a:t></a:r></a:p>'
        '</c:rich></c:tx><c:overlay val="0"/></c:title>'
    )


def _chart_anchor(chart: Chart, rid: str, shape_id: int) -> str:
    cx, cy = round(chart.width_cm * _EMU_PER_CM), round(chart.height_cm * _EMU_PER_CM)
    return (
        f"<xdr:oneCellAnchor>{_from_xml(chart.row, chart.col)}<xdr:ext cx=\"{cx}\" cy=\"{cy}\"/>"
        '<xdr:graphicFrame macro="">'
        f'<xdr:nvGraphicFramePr><xdr:cNvPr id="{shape_id}" name="Chart {shape_id - 1}" descr={quoteattr(chart.title)}/>'
        "<xdr:cNvGraphicFramePr/></xdr:nvGraphicFramePr>"
        '<xdr:xfrm><a:off x="0" y="0"/><a:ext cx="0" cy="0"/></xdr:xfrm>'
        f'<a:graphic><a:graphicData uri="{_NS_C}"><c:chart r:id="{rid}"/></a:graphicData></a:graphic>'
        "</xdr:graphicFrame><xdr:clientData/></xdr:oneCellAnchor>"
    )


def _picture_anchor(picture: Picture, rid: str, shape_id: int) -> str:
    cx, cy = picture.width_px * _EMU_PER_PX, picture.height_px * _EMU_PER_PX
    return (
        f"<xdr:oneCellAnchor>{_from_xml(picture.row, picture.col)}<xdr:ext cx=\"{cx}\" cy=\"{cy}\"/>"
        "<xdr:pic><xdr:nvPicPr>"
        f'<xdr:cNvPr id="{shape_id}" name="Picture {shape_id - 1}" descr={quoteattr(picture.description)}/>'
        '<xdr:cNvPicPr><a:picLocks noChangeAspect="1"/></xdr:cNvPicPr></xdr:nvPicPr>'
        f'<xdr:blipFill><a:blip r:embed="{rid}"/><a:stretch><a:fillRect/></a:stretch></xdr:blipFill>'
        f'<xdr:spPr><a:xfrm><a:off x="0" y="0"/><a:ext cx="{cx}" cy="{cy}"/></a:xfrm>'
        '<a:prstGeom prst="rect"><a:avLst/></a:prstGeom></xdr:spPr>'
        "</xdr:pic><xdr:clientData/></xdr:oneCellAnchor>"
    )


def _from_xml(row: int, col: int) -> str:
    # xdr:from counts from 0; the plan counts rows and columns from 1 as Excel shows them
    return (
        f"<xdr:from><xdr:col>{col - 1}</xdr:col><xdr:colOff>0</xdr:colOff>"
        f"<xdr:row>{row - 1}</xdr:row><xdr:rowOff>0</xdr:rowOff></xdr:from>"
    )


class _CacheText:
    """The ``c:numCache`` text of a column range, built once per range (the x column of a chart's
    series, and of the charts of one sheet, is usually the same)."""

    def __init__(self, books: Mapping[str, SheetSpec]) -> None:
        self._books = books
        self._done: dict[tuple[str, int, int, int], str] = {}

    def get(self, sheet: str, col: int, first_row: int, last_row: int) -> str:
        key = (sheet, col, first_row, last_row)
        if key not in self._done:
            spec = self._books.get(sheet)
            self._done[key] = "" if spec is None else _num_cache(column_values(spec.blocks, col, first_row, last_row))
        return self._done[key]


def column_values(blocks: Iterable[Cells | Numbers], col: int, first_row: int, last_row: int) -> np.ndarray:
    """The numbers the blocks put into rows ``first_row..last_row`` of column ``col`` (a later
    block over an earlier one); NaN where a cell is empty or holds no number."""
    values = np.full(last_row - first_row + 1, np.nan)
    for block in blocks:
        if isinstance(block, Numbers):
            data = np.asarray(block.data, dtype=np.float64)
            if data.ndim == 1:
                data = data.reshape(-1, 1)
            j = col - block.col
            if not 0 <= j < data.shape[1]:
                continue
            top, bottom = max(first_row, block.row), min(last_row, block.row + data.shape[0] - 1)
            if top <= bottom:
                values[top - first_row : bottom - first_row + 1] = data[top - block.row : bottom - block.row + 1, j]
        else:
            j = col - block.col
            for i, row_values in enumerate(block.values):
                row = block.row + i
                if first_row <= row <= last_row and 0 <= j < len(row_values):
                    value = row_values[j]
                    number = isinstance(value, int | float) and not isinstance(value, bool)
                    values[row - first_row] = float(value) if number else np.nan
    return values


def _num_cache(values: np.ndarray) -> str:
    # an empty cell has no c:pt; ptCount still counts it
    finite = np.flatnonzero(np.isfinite(values))
    return (
        f'<c:numCache><c:formatCode>General</c:formatCode><c:ptCount val="{values.size}"/>'
        f"{_points(finite, values[finite])}</c:numCache>"
    )


_PT_OPEN = '<c:pt idx="'


def _points(index: np.ndarray, values: np.ndarray) -> str:
    """``<c:pt idx="i"><c:v>value</c:v></c:pt>`` for each pair, each value as text that reads back
    to the same double (numtext.c when the native library is there, else ``repr``)."""
    if not index.size:
        return ""
    lib = native.load()
    if lib is None:
        return "".join(f'{_PT_OPEN}{i}"><c:v>{v!r}</c:v></c:pt>' for i, v in zip(index.tolist(), values.tolist(), strict=True))
    # rows "i|value\n" in C, then the two separators widened into the XML between them: neither
    # character occurs in a number's text. A chunk is reused by the next, so each is copied.
    table = np.column_stack([index.astype(np.float64), values])
    rows = b"".join(bytes(chunk) for chunk in native.format_rows(lib, None, table, "|", "\n"))
    text = rows.replace(b"|", b'"><c:v>').replace(b"\n", b'</c:v></c:pt><c:pt idx="').decode("ascii")
    return _PT_OPEN + text[: -len(_PT_OPEN)]


def _check_chart(sheet: str, chart: Chart) -> None:
    item = f"chart {chart.title!r}"
    _check_cell(sheet, item, chart.row, chart.col)
    for label, size in (("width_cm", chart.width_cm), ("height_cm", chart.height_cm)):
        if not np.isfinite(size) or size <= 0:
            raise PlanError(sheet, f"{item} {label}", "a size > 0 cm", repr(size))
    if not chart.series:
        raise PlanError(sheet, item, "at least one series", "none")
    for series in chart.series:
        where = f"{item} series {series.name!r}"
        if not series.sheet:
            raise PlanError(sheet, where, "the name of the sheet holding the data", "an empty name")
        for col in (series.x_col, series.y_col):
            _check_cell(sheet, where, series.first_row, col)
        _check_cell(sheet, where, series.last_row, series.x_col)
        if series.last_row < series.first_row:
            raise PlanError(sheet, where, "last_row >= first_row", f"rows {series.first_row}..{series.last_row}")
    for text in (chart.title, chart.x_title, chart.y_title, *(s.name for s in chart.series)):
        _check_text(sheet, item, text)


def _check_picture(sheet: str, k: int, picture: Picture) -> None:
    item = f"picture {k + 1} ({picture.description!r})" if picture.description else f"picture {k + 1}"
    _check_cell(sheet, item, picture.row, picture.col)
    if picture.width_px < 1 or picture.height_px < 1:
        raise PlanError(sheet, item, "a size of at least 1 x 1 px", f"{picture.width_px} x {picture.height_px} px")
    if not bytes(picture.png[:8]) == _PNG_SIGNATURE:
        raise PlanError(sheet, item, "PNG data", f"bytes starting {bytes(picture.png[:8])!r}")
    _check_text(sheet, item, picture.description)


def _check_cell(sheet: str, item: str, row: int, col: int) -> None:
    if not (_is_int(row) and 1 <= row <= _MAX_ROW and _is_int(col) and 1 <= col <= _MAX_COL):
        raise PlanError(sheet, item, f"a cell in rows 1..{_MAX_ROW}, columns 1..{_MAX_COL}", f"row {row!r}, column {col!r}")


def _check_text(sheet: str, item: str, text: str) -> None:
    bad = _XML_ILLEGAL.search(text)
    if bad:
        raise PlanError(sheet, item, "text without control characters", f"{text!r} (character {ord(bad.group()):#04x})")


def _is_int(value: object) -> bool:
    # numpy's integers are as good as int here (a plan may compute rows with numpy); True is not a row
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)
