"""XlsxBook, the headless workbook adapter: a book made by openpyxl, results written into it, read back
with openpyxl and zipfile (independent readers), everything not written byte-identical."""

from __future__ import annotations

import datetime as dt
import io
import os
import zipfile
from pathlib import Path

import numpy as np
import openpyxl
import pytest
from openpyxl.chart import Reference, ScatterChart
from openpyxl.chart import Series as XlSeries
from openpyxl.workbook.defined_name import DefinedName
from openpyxl.worksheet.datavalidation import DataValidation

from kcengine.errors import KcrigError, WorkbookFileError, WorkbookLockedError
from kcengine.writeback.plan import BookUpdate, Cells, CellUpdate, Link, Numbers, PageSetup, SheetSpec
from kcengine.writeback.xlsx import XlsxBook, native_rows, zipcopy


def _user_book(path: Path) -> Path:
    """A book with what users put in one: formats, formulas, validation, names, a chart, two sheets."""
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Tests"
    ws.append(["Test no", "Name", "Gain", "Doubled", "Run", "Status"])
    for k in range(1, 6):
        ws.append([f"4.{k}", f"Bounce {k}", k * 0.5, f"=C{k + 1}*2", "x" if k % 2 else None])
    ws["A1"].font = openpyxl.styles.Font(bold=True, color="FF0000")
    ws["C2"].number_format = "0.000"
    ws.column_dimensions["B"].width = 33
    dv = DataValidation(type="list", formula1='"x,TRUE"', allow_blank=True)
    ws.add_data_validation(dv)
    dv.add("E2:E100")
    notes = wb.create_sheet("Notes")
    notes["A1"] = "kept as is"
    notes["B2"] = dt.datetime(2026, 12, 17, 3, 4, 5)
    notes["C3"] = True
    notes["D4"] = "=SUM(Tests!C2:C6)"
    wb.defined_names["gains"] = DefinedName("gains", attr_text="Tests!$C$2:$C$6")
    notes.defined_names["local_note"] = DefinedName("local_note", attr_text="Notes!$A$1")
    wb.save(path)
    return path


def _channel_spec(name: str, data: np.ndarray, **kw) -> SheetSpec:
    cols = data.shape[1]
    return SheetSpec(
        name,
        blocks=(
            Cells(1, 1, [["Channel", *range(1, cols + 1)], ["Name", *[f"ch{k}" for k in range(cols)]],
                         ["Unit", *["mm"] * cols]], styles=("header", "header", "unit")),
            Numbers(4, 1, data),
        ),
        freeze=(4, 2),
        **kw,
    )


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def _raw(path: Path) -> dict[str, tuple[int, int, bytes]]:
    """Each member's stored (compressed) bytes, CRC and compression method."""
    out = {}
    with zipfile.ZipFile(path) as z, open(path, "rb") as f:
        for i in z.infolist():
            f.seek(i.header_offset + 26)
            n, m = np.frombuffer(f.read(4), dtype="<u2")
            f.seek(i.header_offset + 30 + int(n) + int(m))
            out[i.filename] = (i.CRC, i.compress_type, f.read(i.compress_size))
    return out


def _sheet_array(ws, first_row: int, rows: int, cols: int) -> np.ndarray:
    got = np.full((rows, cols), np.nan)
    for i, row in enumerate(ws.iter_rows(min_row=first_row, max_row=first_row + rows - 1, max_col=cols,
                                         values_only=True)):
        for j, v in enumerate(row):
            if v is not None:
                got[i, j] = float(v)
    return got


def _awkward_numbers(rows: int, cols: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    data = rng.normal(size=(rows, cols)) * 10.0 ** rng.integers(-30, 30, size=(rows, cols))
    data[:, 0] = np.arange(rows) * 0.001  # a time column
    data[:, 1] = 0.0  # a constant channel (copied text)
    special = [np.nan, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -np.inf, np.inf,
               0.1, 1 / 3, 1e16, 123456789012345678.0, 1e-5, 2.0**-1074 * 3]
    for k, x in enumerate(special):
        data[2 + k, 2 + k % (cols - 2)] = x
    data[rows // 2, :] = np.nan  # a row of empty cells
    return data


@pytest.fixture()
def book_path(tmp_path: Path) -> Path:
    return _user_book(tmp_path / "Spec.xlsx")


def test_results_written_and_user_content_kept(book_path: Path) -> None:
    before = _raw(book_path)
    data = _awkward_numbers(300, 12)
    book = XlsxBook(book_path)
    assert book.sheet_names() == ["Tests", "Notes"]
    book.apply(BookUpdate(sheets=(_channel_spec("T4.1", data),)))
    book.apply(BookUpdate(cells=(CellUpdate("Tests", 2, 6, "ok", "ok"), CellUpdate("Tests", 3, 6, "failed", "failed"),
                                 CellUpdate("Tests", 2, 7, dt.datetime(2026, 12, 17, 4, 0, 0)))))
    assert book.commit() == book_path

    after = _raw(book_path)
    changed = {"[Content_Types].xml", "xl/workbook.xml", "xl/_rels/workbook.xml.rels", "xl/styles.xml",
               "xl/worksheets/sheet1.xml"}
    for name, stored in before.items():
        assert name in after, name
        if name not in changed:
            assert after[name] == stored, f"{name} changed"
    assert set(after) - set(before) == {"xl/worksheets/sheet3.xml"}

    wb = openpyxl.load_workbook(book_path)
    assert wb.sheetnames == ["Tests", "Notes", "T4.1"]
    tests, notes = wb["Tests"], wb["Notes"]
    assert tests["D2"].value == "=C2*2" and notes["D4"].value == "=SUM(Tests!C2:C6)"
    assert tests["A1"].font.bold and tests["A1"].font.color.rgb == "00FF0000"
    assert tests["C2"].number_format == "0.000"
    assert tests.column_dimensions["B"].width == 33
    [dv] = tests.data_validations.dataValidation
    assert str(dv.sqref) == "E2:E100" and dv.formula1 == '"x,TRUE"'
    assert wb.defined_names["gains"].attr_text == "Tests!$C$2:$C$6"
    assert notes.defined_names["local_note"].attr_text == "Notes!$A$1"
    assert notes["B2"].value == dt.datetime(2026, 12, 17, 3, 4, 5) and notes["C3"].value is True
    assert tests["F2"].value == "ok" and tests["F3"].value == "failed"
    assert tests["F2"].fill.fgColor.rgb.endswith("C6EFCE") and tests["F3"].fill.fgColor.rgb.endswith("FFC7CE")
    assert tests["G2"].value == dt.datetime(2026, 12, 17, 4, 0, 0)
    assert tests["E2"].value == "x" and tests["B6"].value == "Bounce 5"

    ws = wb["T4.1"]
    assert [c.value for c in ws[1][:4]] == ["Channel", 1, 2, 3] and ws["B3"].value == "mm"
    assert ws["A1"].font.bold and ws["A3"].font.italic and ws["A1"].border.bottom.style == "thin"
    assert ws.freeze_panes == "B4"
    got = _sheet_array(ws, 4, data.shape[0], data.shape[1])
    finite = np.isfinite(data)
    assert np.array_equal(np.isnan(got), ~finite)
    assert np.array_equal(got[finite].view(np.uint64), data[finite].view(np.uint64))  # bit for bit, -0.0 too


def test_python_rows_match_the_c_rows(book_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert native_rows.load() is not None, "the C sheet-row writer should build here"
    data = _awkward_numbers(200, 9)
    spec = _channel_spec("T1", data)
    book = XlsxBook(book_path, into=tmp_path / "c.xlsx")
    book.apply(BookUpdate(sheets=(spec,)))
    book.commit()
    monkeypatch.setattr(native_rows, "load", lambda: None)
    book = XlsxBook(book_path, into=tmp_path / "py.xlsx")
    book.apply(BookUpdate(sheets=(spec,)))
    book.commit()
    for name in ("c.xlsx", "py.xlsx"):
        ws = openpyxl.load_workbook(tmp_path / name, read_only=True)["T1"]
        got = _sheet_array(ws, 4, *data.shape)
        finite = np.isfinite(data)
        assert np.array_equal(got[finite].view(np.uint64), data[finite].view(np.uint64)), name
        assert np.isnan(got[~finite]).all(), name


def test_numbers_beside_cells_in_the_same_rows(book_path: Path) -> None:
    data = np.arange(20.0).reshape(5, 4) + 0.25
    spec = SheetSpec("Mixed", blocks=(Numbers(2, 3, data), Cells(2, 1, [["a"], ["b"]]), Cells(4, 8, [[1.5, True]]),
                                      Numbers(8, 2, np.array([[np.nan, 7.0]])), Cells(8, 4, [["t"]])))
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(spec,)))
    book.commit()
    ws = openpyxl.load_workbook(book_path)["Mixed"]
    assert ws["A2"].value == "a" and ws["A3"].value == "b"
    assert [ws.cell(2 + i, 3 + j).value for i in range(5) for j in range(4)] == list(data.ravel())
    assert ws["H4"].value == 1.5 and ws["I4"].value is True
    assert ws["B8"].value is None and ws["C8"].value == 7.0 and ws["D8"].value == "t"
    assert ws.max_row == 8 and ws.max_column == 9


def test_rerun_replaces_the_sheet_in_place_and_drops_its_chart(book_path: Path) -> None:
    wb = openpyxl.load_workbook(book_path)
    old = wb.create_sheet("T4.1")
    for i in range(1, 11):
        old.append([i, i * i])
    chart = ScatterChart()
    chart.series.append(XlSeries(Reference(old, min_col=2, min_row=1, max_row=10),
                                 Reference(old, min_col=1, min_row=1, max_row=10)))
    old.add_chart(chart, "D2")
    wb.create_sheet("After")["A1"] = "after"
    wb["After"].print_title_rows = "1:2"
    wb.save(book_path)
    with zipfile.ZipFile(book_path) as z:
        assert any(n.startswith("xl/charts/") for n in z.namelist())

    page = PageSetup(title_rows=(1, 3), title_cols=(1, 1))
    for run in range(2):
        book = XlsxBook(book_path)
        book.apply(BookUpdate(sheets=(_channel_spec("T4.1", np.full((3, 2), float(run)), page=page),)))
        book.commit()
    members = _members(book_path)
    assert not [n for n in members if n.startswith(("xl/charts/", "xl/drawings/"))]
    types = members["[Content_Types].xml"].decode()
    assert "chart" not in types and "drawing" not in types
    for name, data in members.items():  # no relationship names a part that is gone
        if name.endswith(".rels"):
            for target in __import__("re").findall(r'Target="([^"]+)"', data.decode()):
                if "://" not in target:
                    base = name.replace("_rels/", "").removesuffix(".rels")
                    part = os.path.normpath(os.path.join(os.path.dirname(base), target)).lstrip("/")
                    if target.startswith("/"):
                        part = target[1:]
                    assert part in members, (name, target)
    wb = openpyxl.load_workbook(book_path)
    assert wb.sheetnames == ["Tests", "Notes", "T4.1", "After"]
    assert wb["T4.1"]["A4"].value == 1.0 and wb["T4.1"].max_row == 6
    assert wb["T4.1"].print_title_rows == "$1:$3" and wb["T4.1"].print_title_cols == "$A:$A"
    assert wb["After"].print_title_rows == "$1:$2"
    assert wb["Notes"].defined_names["local_note"].attr_text == "Notes!$A$1"


def test_page_setup_links_and_set_up_of_existing_sheets(book_path: Path) -> None:
    spec = SheetSpec(
        "Summary",
        blocks=(Cells(1, 1, [["Summary & metrics"], ["see"]], styles=("title",)),),
        column_widths={1: 30.0, 2: 12.5, 3: 12.5},
        page=PageSetup(landscape=True, fit_width=1, fit_height=2, paper="Letter", header_text="Summary & more",
                       title_rows=(1, 2)),
        links=(Link(2, 1, "Tests!A1", "to the tests"),),
        row_breaks=(20, 40),
        tab_color="1F77B4",
    )
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(spec,), page_setups={"Tests": PageSetup(fit_height=0, title_rows=(1, 1),
                                                                          title_cols=(1, 1))},
                          column_widths={"Tests": {6: 14.0}}, freeze={"Tests": (2, 2)}))
    book.commit()
    wb = openpyxl.load_workbook(book_path)
    ws = wb["Summary"]
    assert ws.page_setup.orientation == "landscape" and ws.page_setup.paperSize == 1
    assert ws.page_setup.fitToWidth == 1 and ws.page_setup.fitToHeight == 2 and ws.sheet_properties.pageSetUpPr.fitToPage
    assert ws.oddHeader.center.text == "Summary && more" and ws.oddFooter.center.text == "Page &P of &N"
    assert ws.print_title_rows == "$1:$2"
    assert [b.id for b in ws.row_breaks.brk] == [20, 40]
    assert ws.column_dimensions["A"].width == 30 and ws.column_dimensions["B"].width == 12.5
    assert ws["A2"].hyperlink.location == "Tests!A1" and ws["A2"].hyperlink.tooltip == "to the tests"
    assert ws.sheet_properties.tabColor.rgb == "FF1F77B4"
    assert ws["A1"].font.bold and ws["A1"].font.sz == 14
    tests = wb["Tests"]
    assert tests.page_setup.orientation == "landscape" and tests.sheet_properties.pageSetUpPr.fitToPage
    assert tests.print_title_rows == "$1:$1" and tests.print_title_cols == "$A:$A"
    assert tests.freeze_panes == "B2"
    assert tests.column_dimensions["F"].width == 14 and tests.column_dimensions["B"].width == 33
    assert tests["D2"].value == "=C2*2"


def test_into_leaves_the_original_alone(book_path: Path, tmp_path: Path) -> None:
    original = book_path.read_bytes()
    out = tmp_path / "sub" / "Out.xlsx"
    out.parent.mkdir()
    book = XlsxBook(book_path, into=out)
    book.apply(BookUpdate(sheets=(_channel_spec("T1", np.ones((2, 2))),)))
    assert book.commit() == out
    assert book_path.read_bytes() == original
    assert openpyxl.load_workbook(out).sheetnames == ["Tests", "Notes", "T1"]


@pytest.mark.parametrize("exc", [KeyboardInterrupt, OSError])
def test_interrupted_write_leaves_the_book_byte_identical(book_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                          exc: type[BaseException]) -> None:
    original = book_path.read_bytes()
    calls = []
    real_copy = zipcopy.ZipCopier.copy

    def failing_copy(self, source, info):
        calls.append(info.filename)
        if len(calls) == 3:
            raise exc("injected")
        return real_copy(self, source, info)

    monkeypatch.setattr(zipcopy.ZipCopier, "copy", failing_copy)
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(_channel_spec("T1", np.ones((50, 5))),), cells=(CellUpdate("Tests", 2, 6, "ok"),)))
    with pytest.raises(exc):
        book.commit()
    assert len(calls) == 3
    assert book_path.read_bytes() == original
    assert sorted(p.name for p in book_path.parent.iterdir()) == ["Spec.xlsx"]
    book.abandon()
    assert book_path.read_bytes() == original


def test_bad_update_names_the_sheet_and_writes_nothing(book_path: Path) -> None:
    original = book_path.read_bytes()
    book = XlsxBook(book_path)
    book.apply(BookUpdate(cells=(CellUpdate("Nope", 2, 6, "ok"),)))
    with pytest.raises(WorkbookFileError, match="sheet 'Nope'.*an existing worksheet") as info:
        book.commit()
    assert info.value.path == str(book_path) and isinstance(info.value, KcrigError)
    book.abandon()
    book.apply(BookUpdate(sheets=(SheetSpec("bad/name"),)))
    with pytest.raises(WorkbookFileError, match="bad/name"):
        book.commit()
    assert book_path.read_bytes() == original
    assert sorted(p.name for p in book_path.parent.iterdir()) == ["Spec.xlsx"]


def test_locked_book(book_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    original = book_path.read_bytes()
    owner = book_path.with_name("~$" + book_path.name)
    owner.write_bytes(b"excel")
    book = XlsxBook(book_path)
    book.apply(BookUpdate(cells=(CellUpdate("Tests", 2, 6, "ok"),)))
    with pytest.raises(WorkbookLockedError, match="open in Excel") as info:
        book.commit()
    assert info.value.path == str(book_path) and isinstance(info.value, KcrigError)
    owner.unlink()

    def refuse(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(WorkbookLockedError, match="cannot be replaced"):
        book.commit()
    assert book_path.read_bytes() == original
    assert sorted(p.name for p in book_path.parent.iterdir()) == ["Spec.xlsx"]


def test_xlsm_keeps_its_vba(tmp_path: Path) -> None:
    import xlwings

    addin = Path(xlwings.__file__).parent / "addin" / "xlwings.xlam"
    with zipfile.ZipFile(addin) as z:
        vba = z.read("xl/vbaProject.bin")
    wb = openpyxl.Workbook()
    wb.active.title = "Tests"
    src = tmp_path / "plain.xlsx"
    wb.save(src)
    path = tmp_path / "Macro.xlsm"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zout:
        for i in zin.infolist():
            data = zin.read(i)
            if i.filename == "[Content_Types].xml":
                data = data.replace(b"application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml",
                                    b"application/vnd.ms-excel.sheet.macroEnabled.main+xml").replace(
                    b"<Default ", b'<Default Extension="bin" ContentType="application/vnd.ms-office.vbaProject"/>'
                    b"<Default ", 1)
            if i.filename == "xl/_rels/workbook.xml.rels":
                data = data.replace(b"</Relationships>", b'<Relationship Id="rIdVba" Type="http://schemas.microsoft'
                                    b'.com/office/2006/relationships/vbaProject" Target="vbaProject.bin"/>'
                                    b"</Relationships>")
            zout.writestr(i, data)
        zout.writestr("xl/vbaProject.bin", vba)
    before = _raw(path)
    book = XlsxBook(path)
    book.apply(BookUpdate(sheets=(_channel_spec("T1", np.ones((3, 3))),)))
    book.commit()
    after = _raw(path)
    assert after["xl/vbaProject.bin"] == before["xl/vbaProject.bin"]
    assert b"macroEnabled.main+xml" in _members(path)["[Content_Types].xml"]
    wb = openpyxl.load_workbook(path, keep_vba=True)
    assert wb.sheetnames == ["Tests", "T1"] and wb.vba_archive.read("xl/vbaProject.bin") == vba


def test_read_values_agrees_with_openpyxl(book_path: Path) -> None:
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(_channel_spec("T1", _awkward_numbers(40, 6)),),
                          cells=(CellUpdate("Tests", 9, 2, "new row"),)))
    book.commit()
    wb = openpyxl.load_workbook(book_path, data_only=True)
    for name in ("Tests", "Notes", "T1"):
        ws = wb[name]
        expected = [list(r) for r in ws.iter_rows(min_row=1, max_row=ws.max_row, max_col=ws.max_column,
                                                   values_only=True)]
        while expected and not any(x is not None for x in expected[-1]):  # a formula without a saved value
            expected.pop()
        width = max((k + 1 for row in expected for k, x in enumerate(row) if x is not None), default=0)
        assert book.read_values(name) == [row[:width] for row in expected], name


def test_not_a_workbook(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xlsx"
    bad.write_text("not a zip")
    with pytest.raises(WorkbookFileError, match="zip package"):
        XlsxBook(bad)
    with pytest.raises(WorkbookFileError, match="no such file"):
        XlsxBook(tmp_path / "missing.xlsx")


def test_charts_and_pictures_wired_in_and_replaced(book_path: Path) -> None:
    from kcengine.writeback.plan import Chart, Picture, Series

    png = io.BytesIO()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(2, 1))
    fig.savefig(png, format="png")
    plt.close(fig)
    data = np.column_stack([np.linspace(-50, 50, 101), np.linspace(-1, 1, 101) ** 3])
    spec = SheetSpec("T4.1", blocks=(Cells(1, 1, [["z", "toe"]]), Numbers(2, 1, data)),
                     charts=(Chart("Toe", "z [mm]", "toe [deg]", (Series("FL", "T4.1", 1, 2, 2, 102),), 2, 4),
                             Chart("Again", "z", "toe", (Series("FL", "T4.1", 1, 2, 2, 102),), 20, 4)),
                     pictures=(Picture(png.getvalue(), 2, 14, 200, 100, "loop"),))
    for _ in range(2):
        book = XlsxBook(book_path)
        book.apply(BookUpdate(sheets=(spec,)))
        book.commit()
    members = _members(book_path)
    assert sorted(n for n in members if n.startswith(("xl/charts/", "xl/drawings/", "xl/media/"))) == [
        "xl/charts/chart1.xml", "xl/charts/chart2.xml", "xl/drawings/_rels/drawing1.xml.rels",
        "xl/drawings/drawing1.xml", "xl/media/image1.png"]
    types = members["[Content_Types].xml"].decode()
    assert types.count("/xl/charts/chart") == 2 and types.count("/xl/drawings/drawing") == 1
    assert 'Extension="png"' in types
    sheet_rels = members["xl/worksheets/_rels/sheet3.xml.rels"].decode()
    assert sheet_rels.count("<Relationship ") == 1 and "drawing1.xml" in sheet_rels
    assert b"<drawing r:id=" in members["xl/worksheets/sheet3.xml"]
    ws = openpyxl.load_workbook(book_path)["T4.1"]
    assert len(ws._charts) == 2 and len(ws._images) == 1


# CT_Worksheet's sequence in ECMA-376 Part 1 (transitional) sml.xsd, written out here from the schema:
# Excel refuses a sheet whose elements are out of this order.
_CT_WORKSHEET = ("sheetPr", "dimension", "sheetViews", "sheetFormatPr", "cols", "sheetData", "sheetCalcPr",
                 "sheetProtection", "protectedRanges", "scenarios", "autoFilter", "sortState", "dataConsolidate",
                 "customSheetViews", "mergeCells", "phoneticPr", "conditionalFormatting", "dataValidations",
                 "hyperlinks", "printOptions", "pageMargins", "pageSetup", "headerFooter", "rowBreaks", "colBreaks",
                 "customProperties", "cellWatches", "ignoredErrors", "smartTags", "drawing", "legacyDrawing",
                 "legacyDrawingHF", "drawingHF", "picture", "oleObjects", "controls", "webPublishItems",
                 "tableParts", "extLst")
_CT_SHEET_PR = ("tabColor", "outlinePr", "pageSetUpPr")
_CT_SHEET_VIEW = ("pane", "selection", "pivotSelection", "extLst")
_CT_CELL = ("f", "v", "is", "extLst")


def _in_order(element, sequence: tuple[str, ...]) -> list[str]:
    names = [child.tag.rsplit("}", 1)[-1] for child in element]
    assert all(n in sequence for n in names), names
    ranks = [sequence.index(n) for n in names]
    assert ranks == sorted(ranks), names
    return names


def test_written_sheets_follow_the_schema_order(book_path: Path) -> None:
    from lxml import etree

    wb = openpyxl.load_workbook(book_path)
    wb["Tests"].conditional_formatting.add("C2:C6", openpyxl.formatting.rule.CellIsRule(
        operator="greaterThan", formula=["1"], fill=openpyxl.styles.PatternFill("solid", fgColor="FFFF00")))
    wb["Tests"]["H2"].hyperlink = "https://example.com"
    wb.save(book_path)
    spec = SheetSpec("Summary", blocks=(Cells(1, 1, [["x", 1.0]]),), freeze=(2, 2), column_widths={1: 20.0},
                     page=PageSetup(header_text="h"), links=(Link(1, 1, "Tests!A1"),), row_breaks=(5,),
                     tab_color="FF0000")
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(spec,), cells=(CellUpdate("Tests", 2, 4, 7.5), CellUpdate("Tests", 2, 9, "new")),
                          page_setups={"Tests": PageSetup()}, column_widths={"Tests": {9: 12.0}},
                          freeze={"Tests": (2, 3)}))
    book.commit()
    members = _members(book_path)
    for part, expected in (("xl/worksheets/sheet3.xml", {"sheetPr", "sheetViews", "cols", "hyperlinks",
                                                          "pageSetup", "headerFooter", "rowBreaks"}),
                           ("xl/worksheets/sheet1.xml", {"sheetPr", "sheetViews", "cols", "conditionalFormatting",
                                                          "dataValidations", "hyperlinks", "pageSetup",
                                                          "headerFooter"})):
        root = etree.fromstring(members[part])
        names = _in_order(root, _CT_WORKSHEET)
        assert expected <= set(names), (part, names)
        m = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
        _in_order(root.find(m + "sheetPr"), _CT_SHEET_PR)
        for view in root.iter(m + "sheetView"):
            _in_order(view, _CT_SHEET_VIEW)
        for cell in root.iter(m + "c"):
            _in_order(cell, _CT_CELL)
    tests = openpyxl.load_workbook(book_path)["Tests"]
    assert tests["D2"].value == 7.5 and tests["I2"].value == "new"  # the formula replaced by the value
    assert tests["H2"].hyperlink.target == "https://example.com"
    assert len(tests.conditional_formatting) == 1


def test_segments_side_by_side_give_the_same_file(book_path: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from kcengine.writeback.xlsx import sheet_xml

    monkeypatch.setattr(sheet_xml, "SEGMENT_CELLS", 50)  # many segments, each compressed on its own
    data = _awkward_numbers(120, 9)
    spec = SheetSpec("T1", blocks=(Cells(1, 1, [["head"]]), Numbers(2, 1, data), Cells(60, 12, [["beside"]])))
    outputs = []
    for threads in (1, 3):
        out = tmp_path / f"t{threads}.xlsx"
        book = XlsxBook(book_path, into=out, threads=threads)
        book.apply(BookUpdate(sheets=(spec,)))
        book.commit()
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]  # the same bytes however the segments were scheduled
    with zipfile.ZipFile(tmp_path / "t3.xlsx") as z:
        assert z.testzip() is None
    ws = openpyxl.load_workbook(tmp_path / "t3.xlsx", read_only=True)["T1"]
    got = _sheet_array(ws, 2, *data.shape)
    finite = np.isfinite(data)
    assert np.array_equal(got[finite].view(np.uint64), data[finite].view(np.uint64))
    ws = openpyxl.load_workbook(tmp_path / "t3.xlsx")["T1"]
    assert ws["A1"].value == "head" and ws["L60"].value == "beside"


@pytest.mark.parametrize("native", [True, False])
def test_numbers_blocks_side_by_side(book_path: Path, monkeypatch: pytest.MonkeyPatch, native: bool) -> None:
    if not native:
        monkeypatch.setattr(native_rows, "load", lambda: None)
    time = np.arange(30) * 0.01
    data = _awkward_numbers(30, 5)
    late = np.full((20, 2), 2.5)
    spec = SheetSpec("Side", blocks=(Numbers(3, 1, time[:, None], number_format="0.000"),
                                     Numbers(3, 2, data, number_format="0.0000"),
                                     Numbers(13, 9, late)))  # rows 13-32, after a gap of columns G-H
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(spec,)))
    book.commit()
    ws = openpyxl.load_workbook(book_path)["Side"]
    got = _sheet_array(ws, 3, 30, 10)
    expected = np.full((30, 10), np.nan)
    expected[:, 0] = time
    expected[:, 1:6] = data
    expected[10:, 8:10] = 2.5
    finite = np.isfinite(expected)
    assert np.array_equal(np.isnan(got), ~finite)
    assert np.array_equal(got[finite].view(np.uint64), expected[finite].view(np.uint64))
    assert ws["A5"].number_format == "0.000" and ws["B5"].number_format == "0.0000"
    assert ws["I20"].number_format == "General" and ws["I32"].value == 2.5 and ws.max_row == 32


def test_bad_cells_in_a_sheet_name_the_sheet(book_path: Path) -> None:
    original = book_path.read_bytes()
    book = XlsxBook(book_path)
    book.apply(BookUpdate(sheets=(SheetSpec("T9", blocks=(Cells(1, 1, [[object()]]),)),)))
    with pytest.raises(WorkbookFileError, match=r"sheet 'T9'.*cell A1: a cell value must be"):
        book.commit()
    book.abandon()
    book.apply(BookUpdate(sheets=(SheetSpec("T9", blocks=(Numbers(1, 16384, np.ones((2, 2))),)),)))
    with pytest.raises(WorkbookFileError, match=r"sheet 'T9'.*column 1\.\.16384"):
        book.commit()
    book.abandon()
    book.apply(BookUpdate(sheets=(SheetSpec("T9", blocks=(Cells(1, 1, [["x"]], styles=("bold",)),)),)))
    with pytest.raises(WorkbookFileError, match=r"unknown cell style 'bold'"):
        book.commit()
    assert book_path.read_bytes() == original
    book.abandon()
    book.apply(BookUpdate(sheets=(SheetSpec("T9", blocks=(Cells(1, 1, [[np.bool_(True), np.int64(3), np.float64(0.5)]]),)),)))
    book.commit()
    assert [c.value for c in openpyxl.load_workbook(book_path)["T9"][1]] == [True, 3, 0.5]


@pytest.mark.parametrize("error", [WorkbookLockedError("a/b.xlsx", "it is open in Excel"),
                                   WorkbookFileError("b.xlsx", "sheet 'T1'", "a worksheet", "none")])
def test_errors_pickle_with_their_fields(error: KcrigError) -> None:
    import pickle

    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error) and str(copy) == str(error)
    assert all(getattr(copy, f) == getattr(error, f) for f in type(error)._fields)
    assert isinstance(error, PermissionError if isinstance(error, WorkbookLockedError) else ValueError)


def test_excel_limits_are_named(book_path: Path) -> None:
    book = XlsxBook(book_path)
    book.apply(BookUpdate(cells=(CellUpdate("Tests", 2, 6, "x" * 32768),)))
    with pytest.raises(WorkbookFileError, match=r"cell F2: a text of at most 32767 characters"):
        book.commit()
    book.abandon()
    book.apply(BookUpdate(sheets=(SheetSpec("T1", page=PageSetup(header_text="h" * 300)),)))
    with pytest.raises(WorkbookFileError, match=r"sheet 'T1'.*header text of at most 253"):
        book.commit()


def test_a_failure_in_a_writer_thread_leaves_the_book(book_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from kcengine.writeback.xlsx import rows_text, sheet_xml

    original = book_path.read_bytes()
    monkeypatch.setattr(sheet_xml, "SEGMENT_CELLS", 64)
    real = rows_text.number_rows
    calls = []

    def failing(data, row0, col0, xf=0, **kw):
        calls.append(row0)
        if len(calls) == 5:
            raise MemoryError("injected in a writer thread")
        return real(data, row0, col0, xf, **kw)

    monkeypatch.setattr(rows_text, "number_rows", failing)
    book = XlsxBook(book_path, threads=2)
    book.apply(BookUpdate(sheets=(_channel_spec("T1", np.ones((400, 8))),)))
    with pytest.raises(MemoryError, match="injected"):
        book.commit()
    assert book_path.read_bytes() == original
    assert sorted(p.name for p in book_path.parent.iterdir()) == ["Spec.xlsx"]

    stops = []

    def interrupt() -> None:  # Ctrl+C while the threads generate the sheet
        stops.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(rows_text, "number_rows", real)
    with pytest.raises(KeyboardInterrupt):
        book.commit(check=interrupt)
    assert stops == [1] and book_path.read_bytes() == original
    assert sorted(p.name for p in book_path.parent.iterdir()) == ["Spec.xlsx"]
    book.commit()  # what was gathered is still there to write
    assert openpyxl.load_workbook(book_path, read_only=True)["T1"]["H403"].value == 1


def test_set_up_of_an_existing_sheet_is_idempotent(book_path: Path) -> None:
    update = BookUpdate(cells=(CellUpdate("Tests", 2, 6, "ok", "ok"),),
                        page_setups={"Tests": PageSetup(title_rows=(1, 1), title_cols=(1, 2), header_text="Tests")},
                        column_widths={"Tests": {6: 14.0, 7: 20.0}}, freeze={"Tests": (2, 3)})
    written = []
    for _ in range(3):
        book = XlsxBook(book_path)
        book.apply(update)
        book.commit()
        written.append(_members(book_path))
    assert written[1] == written[2]  # a second run of the same update changes nothing more
    wb = openpyxl.load_workbook(book_path)
    assert wb["Tests"].print_title_cols == "$A:$B" and wb["Tests"].print_title_rows == "$1:$1"
    assert written[2]["xl/workbook.xml"].count(b"_xlnm.Print_Titles") == 1


def test_rerunning_the_same_results_gives_the_same_file(book_path: Path) -> None:
    from kcengine.writeback.plan import Chart, Series

    data = np.column_stack([np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2])
    update = BookUpdate(
        sheets=(SheetSpec("T1", blocks=(Cells(1, 1, [["x", "y"]], styles=("header",)),
                                        Numbers(2, 1, data, number_format="0.000")),
                          charts=(Chart("y", "x", "y", (Series("y", "T1", 1, 2, 2, 51),), 2, 4),),
                          page=PageSetup(title_rows=(1, 1))),
                SheetSpec("Summary", blocks=(Cells(1, 1, [["a", dt.datetime(2026, 1, 2)]]),))),
        cells=(CellUpdate("Tests", 2, 6, "ok", "ok"),))
    runs = []
    for _ in range(3):
        book = XlsxBook(book_path)
        book.apply(update)
        book.commit()
        runs.append(book_path.read_bytes())
    assert runs[1] == runs[2]


def test_every_reference_on_request(book_path: Path, tmp_path: Path) -> None:
    data = _awkward_numbers(30, 4)
    sizes = {}
    for all_refs in (False, True):
        out = tmp_path / f"refs{all_refs}.xlsx"
        book = XlsxBook(book_path, into=out, all_refs=all_refs)
        book.apply(BookUpdate(sheets=(_channel_spec("T1", data),)))
        book.commit()
        with zipfile.ZipFile(out) as z:
            xml = z.read("xl/worksheets/sheet3.xml")
        sizes[all_refs] = len(xml)
        if all_refs:
            assert b"<c><v>" not in xml and b"<c s=" not in xml
        got = _sheet_array(openpyxl.load_workbook(out, read_only=True)["T1"], 4, *data.shape)
        finite = np.isfinite(data)
        assert np.array_equal(got[finite].view(np.uint64), data[finite].view(np.uint64))
    assert sizes[True] > sizes[False]
