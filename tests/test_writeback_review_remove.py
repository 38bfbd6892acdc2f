"""The plan's remove-sheet operation in both adapters: the headless package writer (the sheet's part,
relationships, drawing, charts, its workbook entry, the names scoped to it with the later sheets'
localSheetId shifted, the book view's tabs, docProps/app.xml's titles) and the xlwings adapter
(hidden until the commit deletes it, given back by abandon). The books are built and read back with
openpyxl and lxml; the Excel side is xlwings' remote engine with its actions played back."""

from __future__ import annotations

import copy
import hashlib
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from excel_remote import ActionPlayer, book_json, remote_xlwings
from lxml import etree
from openpyxl import Workbook, load_workbook
from openpyxl.chart import Reference, ScatterChart, Series
from openpyxl.workbook.defined_name import DefinedName

from kcengine.excel.adapter import XlwingsBook
from kcengine.writeback.plan import BookUpdate, Cells, SheetSpec
from kcengine.writeback.xlsx import XlsxBook

EP = "{http://schemas.openxmlformats.org/officeDocument/2006/extended-properties}"
VT = "{http://schemas.openxmlformats.org/officeDocument/2006/docPropsVTypes}"

_APP = """<?xml version="1.0" encoding="UTF-8" standalone="yes"?>
<Properties xmlns="http://schemas.openxmlformats.org/officeDocument/2006/extended-properties"
 xmlns:vt="http://schemas.openxmlformats.org/officeDocument/2006/docPropsVTypes"><Application>Microsoft Excel</Application>
<HeadingPairs><vt:vector size="4" baseType="variant"><vt:variant><vt:lpstr>Worksheets</vt:lpstr></vt:variant>
<vt:variant><vt:i4>3</vt:i4></vt:variant><vt:variant><vt:lpstr>Named Ranges</vt:lpstr></vt:variant>
<vt:variant><vt:i4>2</vt:i4></vt:variant></vt:vector></HeadingPairs>
<TitlesOfParts><vt:vector size="5" baseType="lpstr"><vt:lpstr>A</vt:lpstr><vt:lpstr>B data</vt:lpstr>
<vt:lpstr>C</vt:lpstr><vt:lpstr>'B data'!Print_Titles</vt:lpstr><vt:lpstr>C!Print_Titles</vt:lpstr></vt:vector>
</TitlesOfParts></Properties>"""
"""docProps/app.xml as Excel writes it for the book of :func:`_book` (openpyxl writes no titles)."""


def _book(path: Path) -> Path:
    """Sheets A, 'B data' (with a chart) and C; names scoped to each, a book name into 'B data', C active."""
    wb = Workbook()
    a = wb.active
    a.title = "A"
    b, c = wb.create_sheet("B data"), wb.create_sheet("C")
    for k in range(1, 6):
        b.append([k, k * k])
    chart = ScatterChart()
    chart.series.append(Series(Reference(b, min_col=2, min_row=1, max_row=5), Reference(b, min_col=1, min_row=1, max_row=5)))
    b.add_chart(chart, "D2")
    c["A1"] = "kept"
    a.defined_names["a_local"] = DefinedName("a_local", attr_text="'A'!$A$1")
    b.defined_names["b_local"] = DefinedName("b_local", attr_text="'B data'!$A$1")
    c.defined_names["c_local"] = DefinedName("c_local", attr_text="'C'!$A$1:$A$2")
    b.print_title_rows = "1:1"
    c.print_title_rows = "1:2"
    wb.defined_names["into_b"] = DefinedName("into_b", attr_text="'B data'!$A$1:$B$5")
    wb.defined_names["into_a"] = DefinedName("into_a", attr_text="A!$A$1")
    wb.active = 2
    wb.save(path)
    with zipfile.ZipFile(path) as z:
        parts = {i.filename: z.read(i) for i in z.infolist()}
    parts["docProps/app.xml"] = _APP.encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in parts.items():
            z.writestr(name, data)
    return path


def test_a_removed_sheet_takes_its_parts_and_names_and_the_later_sheets_keep_theirs(tmp_path):
    path = _book(tmp_path / "book.xlsx")
    with zipfile.ZipFile(path) as z:
        assert any(n.startswith("xl/charts/") for n in z.namelist())
    book = XlsxBook(path)
    book.apply(BookUpdate(removed=("b DATA", "no such sheet")))  # Excel's names ignore case
    book.commit()

    wb = load_workbook(path)
    assert wb.sheetnames == ["A", "C"] and wb["C"]["A1"].value == "kept"
    assert wb.active.title == "C"  # activeTab 2 -> 1
    assert set(wb["A"].defined_names) == {"a_local"} and set(wb["C"].defined_names) == {"c_local"}
    assert wb["C"].defined_names["c_local"].attr_text == "'C'!$A$1:$A$2" and wb["C"].print_title_rows == "$1:$2"
    assert wb.defined_names["into_b"].attr_text == "#REF!" and wb.defined_names["into_a"].attr_text == "A!$A$1"
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        types = z.read("[Content_Types].xml").decode()
        rels = z.read("xl/_rels/workbook.xml.rels").decode()
        app = etree.fromstring(z.read("docProps/app.xml"))
    assert not [n for n in names if n.startswith(("xl/charts/", "xl/drawings/"))]
    assert "chart" not in types and "drawing" not in types
    assert rels.count("/worksheet\"") == 2
    titles = [t.text for t in app.iter(VT + "lpstr")]
    assert titles == ["Worksheets", "Named Ranges", "A", "C", "C!Print_Titles"]
    assert [int(t.text) for t in app.iter(VT + "i4")] == [2, 1]
    assert app.find(f"{EP}TitlesOfParts/{VT}vector").get("size") == "3"


def test_docprops_titles_follow_the_sheets_added(tmp_path):
    path = _book(tmp_path / "book.xlsx")
    book = XlsxBook(path)
    book.apply(BookUpdate(sheets=(SheetSpec("T4.1", blocks=(Cells(1, 1, [["x"]]),)),)))
    book.commit()
    with zipfile.ZipFile(path) as z:
        app = etree.fromstring(z.read("docProps/app.xml"))
    titles = [t.text for t in app.find(f"{EP}TitlesOfParts/{VT}vector")]
    assert titles[:4] == ["A", "B data", "C", "T4.1"] and [int(t.text) for t in app.iter(VT + "i4")] == [4, 2]


def test_docprops_keeps_a_chart_sheets_group_apart_from_the_worksheets(tmp_path):
    path = _book(tmp_path / "book.xlsx")
    wb = load_workbook(path)
    plot = wb.create_chartsheet("Plot")
    chart = ScatterChart()
    chart.series.append(Series(Reference(wb["C"], min_col=1, min_row=1, max_row=1)))
    plot.add_chart(chart)
    wb.save(path)
    app = _APP.replace('<vt:vector size="4" baseType="variant">', '<vt:vector size="6" baseType="variant">').replace(
        "<vt:variant><vt:lpstr>Named Ranges", "<vt:variant><vt:lpstr>Charts</vt:lpstr></vt:variant><vt:variant>"
        "<vt:i4>1</vt:i4></vt:variant><vt:variant><vt:lpstr>Named Ranges").replace(
        '<vt:vector size="5" baseType="lpstr">', '<vt:vector size="6" baseType="lpstr">').replace(
        "<vt:lpstr>C</vt:lpstr>", "<vt:lpstr>C</vt:lpstr><vt:lpstr>Plot</vt:lpstr>")
    with zipfile.ZipFile(path) as z:
        parts = {i.filename: z.read(i) for i in z.infolist()}
    parts["docProps/app.xml"] = app.encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in parts.items():
            z.writestr(name, data)
    book = XlsxBook(path)
    book.apply(BookUpdate(removed=("B data",), sheets=(SheetSpec("T4.1", blocks=(Cells(1, 1, [["x"]]),)),)))
    book.commit()
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read("docProps/app.xml"))
    assert [t.text for t in root.find(f"{EP}TitlesOfParts/{VT}vector")] == ["A", "C", "T4.1", "Plot", "C!Print_Titles"]
    assert [int(t.text) for t in root.iter(VT + "i4")] == [3, 1, 1]
    assert load_workbook(path).sheetnames == ["A", "C", "Plot", "T4.1"]


@pytest.mark.skipif(shutil.which("soffice") is None, reason="LibreOffice is not installed")
def test_libreoffice_opens_the_book_a_sheet_was_removed_from(tmp_path):
    path = _book(tmp_path / "book.xlsx")
    book = XlsxBook(path)
    book.apply(BookUpdate(removed=("B data",)))
    book.commit()
    out = tmp_path / "out"
    every_sheet = "csv:Text - txt - csv (StarCalc):44,34,UTF8,1,,0,false,true,false,false,false,-1"
    subprocess.run(["soffice", "--headless", f"-env:UserInstallation=file://{tmp_path}/lo", "--convert-to",
                    every_sheet, "--outdir", str(out), str(path)], check=True, capture_output=True, timeout=120)
    assert sorted(p.name for p in out.iterdir()) == ["book-A.csv", "book-C.csv"]
    assert (out / "book-C.csv").read_text().strip() == "kept"


def test_a_removal_that_is_not_committed_leaves_the_file_as_it_was(tmp_path):
    path = _book(tmp_path / "book.xlsx")
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    book = XlsxBook(path)
    book.apply(BookUpdate(removed=("B data",)))
    book.abandon()
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


def test_a_later_write_of_a_removed_sheet_wins_and_the_other_way_round():
    spec = SheetSpec("T4.1 charts")
    assert BookUpdate(removed=("t4.1 charts",)).merged(BookUpdate(sheets=(spec,))) == BookUpdate(sheets=(spec,))
    assert BookUpdate(sheets=(spec,)).merged(BookUpdate(removed=("T4.1 CHARTS",))) == BookUpdate(removed=("T4.1 CHARTS",))


# -- the xlwings adapter ----------------------------------------------------------------------------


@pytest.fixture
def xw(monkeypatch):
    return remote_xlwings(monkeypatch)


SHEETS = {"Tests": [["Test no."], ["4.1"]], "T4.1 charts": [["Test 4.1: old plots"]], "Log": [["Time"]]}


def test_excel_removes_a_sheet_at_the_commit(xw):
    payload = book_json(SHEETS, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(removed=("T4.1 charts",)))
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert [s.name for s in played.sheets if s.visible] == ["Tests", "Log"]  # hidden until the commit
    adapter.commit()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.names() == ["Tests", "Log"]


def test_excel_gives_a_removed_sheet_back_on_abandon(xw):
    payload = book_json(SHEETS, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(removed=("T4.1 charts",), sheets=(SheetSpec("T5.1", blocks=(Cells(1, 1, [["new"]]),)),)))
    adapter.abandon()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.names() == list(SHEETS) and all(s.visible for s in played.sheets)
    assert played.sheet("T4.1 charts").grid() == {(1, 1): "Test 4.1: old plots"}


def test_excel_stores_a_sheets_mark_as_its_own_name(xw):
    payload = book_json(SHEETS, version=xw.__version__)
    book = xw.Book(json=copy.deepcopy(payload))
    adapter = XlwingsBook(book)
    adapter.apply(BookUpdate(sheets=(SheetSpec("T4.1", blocks=(Cells(1, 1, [["x"]]),), mark='kcrig "channel" sheet'),)))
    adapter.commit()
    played = ActionPlayer(payload).play(book.json()["actions"])
    assert played.sheet("T4.1").names == {"kcrig_sheet": '="kcrig ""channel"" sheet"'}
    assert played.sheet("Log").names == {}
    assert adapter.sheet_marks() == {"T4.1": 'kcrig "channel" sheet'}
