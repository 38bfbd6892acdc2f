"""kcengine.writeback.xlsx.drawing: native scatter charts and pictures, read back by openpyxl.

The workbooks here are openpyxl's own output (cells) with the drawing parts of ``build_drawing``
added the way the package writer adds them: a ``<drawing r:id>`` in the sheet, its relationship,
the parts and their content types (:func:`write_book`). openpyxl then parses the charts and
pictures independently of the writer. Element order is checked against the sequences of the
ECMA-376 transitional schema (dml-chart.xsd, dml-spreadsheetDrawing.xsd), written out below.
"""

from __future__ import annotations

import io
import pickle
import re
import zipfile
from pathlib import Path

import numpy as np
import openpyxl
import pytest
from lxml import etree
from openpyxl.utils import get_column_letter

from kcengine.errors import KcrigError, PlanError
from kcengine.writeback.plan import Cells, Chart, Numbers, Picture, Series, SheetSpec
from kcengine.writeback.xlsx.drawing import DrawingParts, build_drawing, cell_range, column_values

C = "{http://schemas.openxmlformats.org/drawingml/2006/chart}"
XDR = "{http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing}"
MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
PKG_REL = "http://schemas.openxmlformats.org/package/2006/relationships"
CT = "http://schemas.openxmlformats.org/package/2006/content-types"


# --- a minimal package: openpyxl's cells plus the drawing parts, wired in as W2's writer does ---


def write_book(path: Path, sheets: list[SheetSpec], *, cache_other_sheets: bool = True) -> dict[str, DrawingParts]:
    """``sheets`` written to ``path``: cells by openpyxl, charts and pictures by ``build_drawing``
    (given the other sheets' specs as ``sources`` unless ``cache_other_sheets`` is false: then a
    chart of another sheet's data carries its references alone)."""
    book = openpyxl.Workbook()
    book.remove(book.active)
    for spec in sheets:
        ws = book.create_sheet(spec.name)
        for block in spec.blocks:
            if isinstance(block, Numbers):
                data = np.asarray(block.data, dtype=np.float64)
                rows = data.reshape(-1, 1) if data.ndim == 1 else data  # 1-D: a column, as the writer takes it
            else:
                rows = block.values
            for i, row in enumerate(rows):
                for j, value in enumerate(row):
                    if isinstance(value, float) and not np.isfinite(value):
                        continue
                    ws.cell(block.row + i, block.col + j, float(value) if isinstance(block, Numbers) else value)
    book.save(path)
    drawings: dict[str, DrawingParts] = {}
    numbers = {"drawing": 1, "chart": 1, "image": 1}
    by_name = {s.name: s for s in sheets}
    for k, spec in enumerate(sheets, start=1):
        if spec.charts or spec.pictures:
            drawings[f"xl/worksheets/sheet{k}.xml"] = build_drawing(
                spec,
                drawing_no=numbers["drawing"],
                chart_no=numbers["chart"],
                image_no=numbers["image"],
                sources=by_name if cache_other_sheets else None,
            )
            numbers["drawing"] += 1
            numbers["chart"] += len(spec.charts)
            numbers["image"] += len(spec.pictures)
    _add_drawings(path, drawings)
    return drawings


def _add_drawings(path: Path, drawings: dict[str, DrawingParts]) -> None:
    with zipfile.ZipFile(path) as source:
        parts = {name: source.read(name) for name in source.namelist()}
    types = etree.fromstring(parts["[Content_Types].xml"])
    have = {d.get("Extension") for d in types.iter(f"{{{CT}}}Default")}
    for sheet_part, drawing in drawings.items():
        for ext, content_type in drawing.defaults.items():
            if ext not in have:
                types.insert(0, etree.Element(f"{{{CT}}}Default", Extension=ext, ContentType=content_type))
                have.add(ext)
        for part in drawing.parts:
            parts[part.name] = part.data
            if part.content_type:
                etree.SubElement(types, f"{{{CT}}}Override", PartName="/" + part.name, ContentType=part.content_type)
        rels_name = sheet_part.replace("worksheets/", "worksheets/_rels/") + ".rels"
        rels = etree.fromstring(parts.get(rels_name, f'<Relationships xmlns="{PKG_REL}"/>'.encode()))
        rid = f"rIdDrawing{len(rels) + 1}"
        etree.SubElement(
            rels, f"{{{PKG_REL}}}Relationship", Id=rid, Type=f"{REL}/drawing", Target="../" + drawing.drawing_part[3:]
        )
        parts[rels_name] = etree.tostring(rels, xml_declaration=True, encoding="UTF-8")
        # openpyxl's sheets end with pageMargins; CT_Worksheet puts drawing right after it
        text = parts[sheet_part].decode()
        parts[sheet_part] = text.replace("</worksheet>", f'<drawing xmlns:r="{REL}" r:id="{rid}"/></worksheet>').encode()
    parts["[Content_Types].xml"] = etree.tostring(types, xml_declaration=True, encoding="UTF-8")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as target:
        for name, data in parts.items():
            target.writestr(name, data)


def png_bytes(colour: str = "#2CA02C", size: tuple[float, float] = (3.0, 2.0)) -> bytes:
    """A small matplotlib PNG (a hysteresis-like loop)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=size, dpi=80)
    t = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.sin(t), np.sin(t + 0.5), color=colour)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def channel_sheet(name: str = "T4.1", rows: int = 300, first_row: int = 6) -> tuple[SheetSpec, np.ndarray]:
    """A channel-like sheet: 5 header rows, then columns travel, toe FL, toe FR, camber FL; with a
    chart of both toes, one of camber and a picture beside the data."""
    z = np.linspace(-80.0, 80.0, rows)
    data = np.column_stack([z, 0.01 * z + 1e-3 * np.sin(z), -0.01 * z, -0.02 * z + 0.3])
    data[7, 2] = np.nan  # an empty cell in the middle of a series
    last = first_row + rows - 1
    header = Cells(1, 1, [[1, 2, 3, 4], ["z", "toe FL", "toe FR", "camber FL"], ["mm", "deg", "deg", "deg"]])
    toe = Chart(
        "Toe against wheel travel",
        "Wheel travel [mm]",
        "Toe [deg]",
        (Series("Toe FL", name, 1, 2, first_row, last), Series("Toe FR", name, 1, 3, first_row, last)),
        row=2,
        col=7,
        width_cm=15.0,
        height_cm=8.0,
    )
    camber = Chart("Camber", "Wheel travel [mm]", "Camber [deg]", (Series("Camber FL", name, 1, 4, first_row, last),), 20, 7)
    picture = Picture(png_bytes(), row=38, col=7, width_px=240, height_px=160, description="toe loop")
    spec = SheetSpec(name, blocks=(header, Numbers(first_row, 1, data)), charts=(toe, camber), pictures=(picture,))
    return spec, data


def _columns(data: np.ndarray) -> dict[int, np.ndarray]:
    return {j + 1: data[:, j] for j in range(data.shape[1])}


# --- openpyxl reads the charts and pictures back ---


def test_openpyxl_reads_charts_series_references_and_caches(tmp_path):
    spec, data = channel_sheet("T4.1")
    write_book(tmp_path / "book.xlsx", [spec])
    ws = openpyxl.load_workbook(tmp_path / "book.xlsx")["T4.1"]
    assert len(ws._charts) == 2
    columns = _columns(data)
    for chart, planned in zip(ws._charts, spec.charts, strict=True):
        assert chart.tagname == "scatterChart"
        assert chart.scatterStyle == "lineMarker"
        assert "".join(r.t for p in chart.title.tx.rich.p for r in p.r) == planned.title
        assert "".join(r.t for p in chart.x_axis.title.tx.rich.p for r in p.r) == planned.x_title
        assert "".join(r.t for p in chart.y_axis.title.tx.rich.p for r in p.r) == planned.y_title
        assert (chart.anchor._from.row, chart.anchor._from.col) == (planned.row - 1, planned.col - 1)
        assert chart.anchor.ext.width == round(planned.width_cm * 360000)
        assert chart.legend.position == "b"
        assert len(chart.series) == len(planned.series)
        for k, (ser, want) in enumerate(zip(chart.series, planned.series, strict=True)):
            assert ser.tx.v == want.name
            line = ser.graphicalProperties.line
            assert (line.solidFill.srgbClr, line.prstDash, line.w) == (("1F77B4", "solid", 19050), ("D62728", "dash", 31750))[k]
            assert ser.marker is not None and ser.marker.symbol is None  # openpyxl reads "none" as None
            assert ser.smooth is False
            for source, col in ((ser.xVal.numRef, want.x_col), (ser.yVal.numRef, want.y_col)):
                letter = get_column_letter(col)
                assert source.f == f"'T4.1'!${letter}${want.first_row}:${letter}${want.last_row}"
                cache = source.numCache
                assert cache.ptCount == want.points == data.shape[0]
                expected = columns[col]
                got = np.full(cache.ptCount, np.nan)
                for pt in cache.pt:
                    got[pt.idx] = float(pt.v)
                np.testing.assert_array_equal(got, expected)  # bit for bit, NaN where the cell is empty


def test_openpyxl_reads_the_picture_with_its_bytes_and_place(tmp_path):
    spec, _ = channel_sheet()
    write_book(tmp_path / "book.xlsx", [spec])
    ws = openpyxl.load_workbook(tmp_path / "book.xlsx")["T4.1"]
    assert len(ws._images) == 1
    image = ws._images[0]
    assert image._data() == spec.pictures[0].png
    assert (image.anchor._from.row, image.anchor._from.col) == (37, 6)
    assert (image.anchor.ext.width, image.anchor.ext.height) == (240 * 9525, 160 * 9525)


def test_chart_on_another_sheet_takes_its_cache_from_the_data_sheet(tmp_path):
    data_spec, data = channel_sheet("Data 1", rows=50)
    data_spec = SheetSpec(data_spec.name, blocks=data_spec.blocks)
    chart = Chart("Toe", "z [mm]", "toe [deg]", (Series("toe FL", "Data 1", 1, 2, 6, 55),), 1, 1)
    charts_spec = SheetSpec("Charts", charts=(chart,))
    write_book(tmp_path / "book.xlsx", [data_spec, charts_spec])
    ws = openpyxl.load_workbook(tmp_path / "book.xlsx")["Charts"]
    (ser,) = ws._charts[0].series
    assert ser.yVal.numRef.f == "'Data 1'!$B$6:$B$55"
    assert [float(p.v) for p in ser.yVal.numRef.numCache.pt] == data[:, 1].tolist()
    # without the data sheet's spec there is nothing to cache: the reference alone
    alone = build_drawing(charts_spec, drawing_no=1, chart_no=1, image_no=1)
    assert b"numCache" not in alone.parts[2].data and b"<c:f>'Data 1'!$B$6:$B$55</c:f>" in alone.parts[2].data


# --- the parts and their names, as the interface with the package writer fixes them ---


def test_part_names_numbers_relationships_and_content_types():
    spec, _ = channel_sheet()
    drawing = build_drawing(spec, drawing_no=4, chart_no=9, image_no=3)
    assert drawing.drawing_part == "xl/drawings/drawing4.xml"
    names = [p.name for p in drawing.parts]
    assert names == [
        "xl/drawings/drawing4.xml",
        "xl/drawings/_rels/drawing4.xml.rels",
        "xl/charts/chart9.xml",
        "xl/charts/chart10.xml",
        "xl/media/image3.png",
    ]
    types = {p.name: p.content_type for p in drawing.parts}
    assert types["xl/drawings/drawing4.xml"] == "application/vnd.openxmlformats-officedocument.drawing+xml"
    assert types["xl/charts/chart9.xml"] == "application/vnd.openxmlformats-officedocument.drawingml.chart+xml"
    assert types["xl/media/image3.png"] == "" and types["xl/drawings/_rels/drawing4.xml.rels"] == ""
    assert drawing.defaults["png"] == "image/png"
    rels = etree.fromstring(drawing.parts[1].data)
    targets = {r.get("Id"): (r.get("Type").rsplit("/", 1)[1], r.get("Target")) for r in rels}
    assert sorted(targets.values()) == [
        ("chart", "../charts/chart10.xml"),
        ("chart", "../charts/chart9.xml"),
        ("image", "../media/image3.png"),
    ]
    # every r:id the drawing uses is one of its relationships, and each is used once
    used = re.findall(rb'r:(?:id|embed)="([^"]+)"', drawing.parts[0].data)
    assert sorted(u.decode() for u in used) == sorted(targets)
    ids = [int(i) for i in re.findall(rb'<xdr:cNvPr id="(\d+)"', drawing.parts[0].data)]
    assert len(set(ids)) == len(ids) == 3


def test_a_chart_only_sheet_needs_no_png_default():
    chart = Chart("c", "x", "y", (Series("s", "S", 1, 2, 1, 3),), 1, 1)
    drawing = build_drawing(SheetSpec("S", charts=(chart,)), drawing_no=1, chart_no=1, image_no=1)
    assert "png" not in drawing.defaults


@pytest.mark.parametrize("col", [1, 26, 27, 52, 702, 703, 16384])
def test_cell_range_letters_and_quoting(col):
    letter = get_column_letter(col)
    assert cell_range("T4.1", col, 6, 4516) == f"'T4.1'!${letter}$6:${letter}$4516"
    assert cell_range("Bob's run", col, 1, 2) == f"'Bob''s run'!${letter}$1:${letter}$2"


def test_sheet_names_and_titles_are_escaped(tmp_path):
    name = "A&B <x> 'q'"
    chart = Chart('Toe & "camber" <FL>', "x & y", "<deg>", (Series("s&t", name, 1, 2, 2, 4),), 1, 4)
    spec = SheetSpec(name, blocks=(Numbers(2, 1, np.arange(6.0).reshape(3, 2)),), charts=(chart,))
    write_book(tmp_path / "book.xlsx", [spec])
    (read,) = openpyxl.load_workbook(tmp_path / "book.xlsx")[name]._charts
    assert "".join(r.t for p in read.title.tx.rich.p for r in p.r) == chart.title
    assert read.series[0].tx.v == "s&t"
    assert read.series[0].yVal.numRef.f == "'A&B <x> ''q'''!$B$2:$B$4"


def test_column_values_from_numbers_and_cells_blocks():
    blocks = (
        Cells(1, 2, [["head"], [1.5], [True], [7]]),
        Numbers(4, 1, np.array([[0.0, 10.0], [0.0, 11.0], [0.0, np.nan]])),
        Cells(6, 2, [["late text"]]),
    )
    got = column_values(blocks, 2, 1, 8)
    # row 1 text, 2 a float, 3 a truth value (not a number), 4-5 the Numbers block, 6 text over NaN, 7-8 nothing
    np.testing.assert_array_equal(got, [np.nan, 1.5, np.nan, 10.0, 11.0, np.nan, np.nan, np.nan])


def test_numbers_round_trip_bit_for_bit_through_the_cache():
    values = np.array([0.1, 1 / 3, -0.0, 1e-310, 5e300, -123456789.125, 2.0**-1074, 1e16])
    spec = SheetSpec(
        "S", blocks=(Numbers(1, 1, np.column_stack([values, values])),), charts=(Chart("c", "x", "y", (Series("s", "S", 1, 2, 1, 8),), 1, 4),)
    )
    chart = etree.fromstring(build_drawing(spec, drawing_no=1, chart_no=1, image_no=1).parts[2].data)
    cached = [float(v.text) for v in chart.iter(f"{C}yVal") for v in v.iter(f"{C}v")]
    assert np.array_equal(np.array(cached).view(np.int64), values.view(np.int64))


# --- element order against the schema's sequences ---

# The sequences of ECMA-376 Part 1 (transitional) dml-chart.xsd that the writer's elements belong to;
# a chart whose children are out of this order is refused by Excel.
CHART_SEQUENCES = {
    "chartSpace": ["date1904", "lang", "roundedCorners", "style", "clrMapOvr", "pivotSource", "protection", "chart",
                   "spPr", "txPr", "externalData", "printSettings", "userShapes", "extLst"],
    "chart": ["title", "autoTitleDeleted", "pivotFmts", "view3D", "floor", "sideWall", "backWall", "plotArea",
              "legend", "plotVisOnly", "dispBlanksAs", "showDLblsOverMax", "extLst"],
    "scatterChart": ["scatterStyle", "varyColors", "ser", "dLbls", "axId", "extLst"],
    "ser": ["idx", "order", "tx", "spPr", "marker", "dPt", "dLbls", "trendline", "errBars", "xVal", "yVal", "smooth",
            "extLst"],
    "valAx": ["axId", "scaling", "delete", "axPos", "majorGridlines", "minorGridlines", "title", "numFmt",
              "majorTickMark", "minorTickMark", "tickLblPos", "spPr", "txPr", "crossAx", "crosses", "crossesAt",
              "crossBetween", "majorUnit", "minorUnit", "dispUnits", "extLst"],
    "title": ["tx", "layout", "overlay", "spPr", "txPr", "extLst"],
    "legend": ["legendPos", "legendEntry", "layout", "overlay", "spPr", "txPr", "extLst"],
    "numRef": ["f", "numCache", "extLst"],
    "numCache": ["formatCode", "ptCount", "pt", "extLst"],
    "marker": ["symbol", "size", "spPr", "extLst"],
    "scaling": ["logBase", "orientation", "max", "min", "extLst"],
}
REQUIRED = {
    "chartSpace": {"chart"},
    "chart": {"plotArea"},
    "scatterChart": {"scatterStyle", "axId"},
    "ser": {"idx", "order"},
    "valAx": {"axId", "scaling", "axPos", "crossAx"},
    "numRef": {"f"},
}
# dml-spreadsheetDrawing.xsd
DRAWING_SEQUENCES = {
    "oneCellAnchor": ["from", "ext", "sp", "grpSp", "graphicFrame", "cxnSp", "pic", "contentPart", "clientData"],
    "graphicFrame": ["nvGraphicFramePr", "xfrm", "graphic"],
    "pic": ["nvPicPr", "blipFill", "spPr", "style"],
    "from": ["col", "colOff", "row", "rowOff"],
}


def _check_order(root: etree._Element, sequences: dict[str, list[str]], namespace: str) -> int:
    checked = 0
    for element in root.iter(f"{namespace}*"):
        local = etree.QName(element).localname
        if local not in sequences:
            continue
        order = sequences[local]
        children = [etree.QName(c).localname for c in element if etree.QName(c).namespace == namespace[1:-1]]
        positions = [order.index(c) for c in children]  # an element the sequence lacks raises here
        assert positions == sorted(positions), f"{local}: children {children} out of the schema's order {order}"
        assert REQUIRED.get(local, set()) <= set(children), f"{local}: lacks {REQUIRED[local] - set(children)}"
        checked += 1
    return checked


def test_chart_and_drawing_elements_follow_the_schema_order():
    spec, _ = channel_sheet()
    drawing = build_drawing(spec, drawing_no=1, chart_no=1, image_no=1)
    for part in drawing.parts:
        if part.name.startswith("xl/charts/"):
            root = etree.fromstring(part.data)
            assert etree.QName(root).localname == "chartSpace"
            assert _check_order(root, CHART_SEQUENCES, C) > 10
            scatter = root.find(f"{C}chart/{C}plotArea/{C}scatterChart")
            assert scatter.find(f"{C}scatterStyle").get("val") == "lineMarker"
            assert len(scatter.findall(f"{C}axId")) == 2
            axes = root.findall(f"{C}chart/{C}plotArea/{C}valAx")
            assert [a.find(f"{C}axPos").get("val") for a in axes] == ["b", "l"]
            assert {a.find(f"{C}crosses").get("val") for a in axes} == {"min"}
            ids = [a.find(f"{C}axId").get("val") for a in axes]
            assert [a.find(f"{C}crossAx").get("val") for a in axes] == ids[::-1]
            assert [x.get("val") for x in scatter.findall(f"{C}axId")] == ids
        elif part.name == drawing.drawing_part:
            assert _check_order(etree.fromstring(part.data), DRAWING_SEQUENCES, XDR) == 3 + 2 + 1 + 3  # anchors, frames, pic, froms


# --- bad plans give a clear error naming the sheet and the item ---


def _chart(**changes):
    base = {"title": "Toe", "x_title": "x", "y_title": "y", "series": (Series("FL", "S", 1, 2, 6, 10),), "row": 1, "col": 1}
    return Chart(**{**base, **changes})


@pytest.mark.parametrize(
    ("spec", "item", "expected"),
    [
        (SheetSpec("S"), "drawing", "at least one chart or picture"),
        (SheetSpec("S", charts=(_chart(series=()),)), "chart 'Toe'", "at least one series"),
        (SheetSpec("S", charts=(_chart(series=(Series("FL", "S", 1, 2, 10, 6),)),)), "chart 'Toe' series 'FL'", "last_row >= first_row"),
        (SheetSpec("S", charts=(_chart(series=(Series("FL", "S", 0, 2, 6, 10),)),)), "chart 'Toe' series 'FL'", "a cell in rows"),
        (SheetSpec("S", charts=(_chart(series=(Series("FL", "", 1, 2, 6, 10),)),)), "chart 'Toe' series 'FL'", "the name of the sheet"),
        (SheetSpec("S", charts=(_chart(row=0),)), "chart 'Toe'", "a cell in rows"),
        (SheetSpec("S", charts=(_chart(width_cm=0.0),)), "chart 'Toe' width_cm", "a size > 0 cm"),
        (SheetSpec("S", charts=(_chart(title="a\x01b"),)), "chart 'a\\x01b'", "text without control characters"),
        (SheetSpec("S", charts=(_chart(y_title="a\udc80"),)), "chart 'Toe'", "text without control characters"),
        (SheetSpec("S", pictures=(Picture(b"GIF89a...", 1, 1, 10, 10, "plot"),)), "picture 1 ('plot')", "PNG data"),
        (SheetSpec("S", pictures=(Picture(b"\x89PNG\r\n\x1a\n", 1, 1, 0, 10),)), "picture 1", "a size of at least"),
    ],
)
def test_bad_plans_raise_plan_error_naming_sheet_and_item(spec, item, expected):
    with pytest.raises(PlanError) as caught:
        build_drawing(spec, drawing_no=1, chart_no=1, image_no=1)
    error = caught.value
    assert isinstance(error, KcrigError) and isinstance(error, ValueError)
    assert (error.sheet, error.item) == ("S", item)
    assert error.expected.startswith(expected)
    assert str(error).startswith(f"sheet 'S': {item}: expected {expected}")
    again = pickle.loads(pickle.dumps(error))
    assert (type(again), str(again), again.got) == (PlanError, str(error), error.got)


def test_part_numbers_must_be_positive():
    spec, _ = channel_sheet(rows=10)
    with pytest.raises(PlanError, match="chart_no: expected an integer >= 1, got 0"):
        build_drawing(spec, drawing_no=1, chart_no=0, image_no=1)


def test_cache_text_without_the_native_library_reads_back_the_same(monkeypatch):
    from kcengine import native

    if native.load() is None:
        pytest.fail(f"the native library is needed to compare with: {native.unavailable_reason()}")
    spec, data = channel_sheet(rows=1000)
    with_c = build_drawing(spec, drawing_no=1, chart_no=1, image_no=1).parts[2].data
    monkeypatch.setattr(native, "load", lambda: None)
    with_python = build_drawing(spec, drawing_no=1, chart_no=1, image_no=1).parts[2].data

    def points(xml: bytes) -> list[tuple[str, list[tuple[int, float]]]]:
        root = etree.fromstring(xml)
        return [
            (etree.QName(ref.getparent()).localname, [(int(p.get("idx")), float(p.findtext(f"{C}v"))) for p in ref.iter(f"{C}pt")])
            for ref in root.iter(f"{C}numRef")
        ]

    assert points(with_c) == points(with_python)
    assert len(points(with_c)) == 4 and len(points(with_c)[3][1]) == 999  # toe FR has one empty cell


def test_numpy_integers_serve_as_rows_and_columns_but_floats_and_bools_do_not():
    data = Numbers(1, 1, np.arange(8.0).reshape(4, 2))

    def spec(first, col, row=1):
        return SheetSpec("S", blocks=(data,), charts=(Chart("c", "x", "y", (Series("s", "S", 1, col, first, 4),), row, 4),))

    plain = build_drawing(spec(1, 2), drawing_no=1, chart_no=1, image_no=1)
    assert build_drawing(spec(np.int64(1), np.int32(2)), drawing_no=1, chart_no=1, image_no=1) == plain
    for first, col, row in ((1.0, 2, 1), (1, 2, True)):
        with pytest.raises(PlanError, match="expected a cell in rows 1..1048576"):
            build_drawing(spec(first, col, row), drawing_no=1, chart_no=1, image_no=1)


def test_openpyxl_reads_the_charts_the_package_writer_wired_in(tmp_path):
    from kcengine.writeback.plan import BookUpdate
    from kcengine.writeback.xlsx import XlsxBook

    spec, data = channel_sheet("T4.1", rows=40)
    chart = Chart("Toe FL", "z [mm]", "toe [deg]", (Series("toe FL", "T4.1", 1, 2, 6, 45),), 3, 1)
    path = tmp_path / "book.xlsx"
    openpyxl.Workbook().save(path)
    book = XlsxBook(path)
    book.apply(BookUpdate(sheets=(spec, SheetSpec("T4.1 charts", charts=(chart,)))))
    book.commit()
    read = openpyxl.load_workbook(path)
    assert [len(read[name]._charts) for name in ("T4.1", "T4.1 charts")] == [2, 1]
    assert len(read["T4.1"]._images) == 1 and read["T4.1"]._images[0]._data() == spec.pictures[0].png
    (ser,) = read["T4.1 charts"]._charts[0].series
    assert ser.yVal.numRef.f == "'T4.1'!$B$6:$B$45"
    toe_fr = read["T4.1"]._charts[0].series[1].yVal.numRef
    assert toe_fr.numCache.ptCount == 40 and [p.idx for p in toe_fr.numCache.pt] == [i for i in range(40) if i != 7]
    assert [float(p.v) for p in toe_fr.numCache.pt] == [v for v in data[:, 2].tolist() if v == v]
