"""The built add-in, read back with tools that share nothing with the builder (tests/addin_readback.py):
its VBA module by module, its p-code (none), its package, its config sheet and its ribbon."""

from __future__ import annotations

import copy
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import xlwings
from lxml import etree

from kcengine.addin.build import build_addin
from kcengine.errors import KcrigError
from tests.addin_readback import (
    CUI,
    DATA,
    config_sheet,
    customui14_schema,
    lines,
    olevba_modules,
    olevba_project,
    package_parts,
    vba_ole,
)

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ROOT / "addin"
TEMPLATE = Path(xlwings.__file__).resolve().parent / "quickstart_addin_ribbon.xlam"
CUSTOM_ADDIN_BAS = Path(xlwings.__file__).resolve().parent / "xlwings_custom_addin.bas"

# The ribbon's control ids, as the interface between the add-in and kcengine.excel.entry fixes them.
INTERFACE_IDS = ["kcRunSelected", "kcRunAll", "kcOpenResult", "kcCompare", "kcReport", "kcSettings"]
# The buttons issue 10 asks for, in its order.
LABELS = ["Run selected rows", "Run all", "Open result", "Compare with measurement", "Report", "Settings"]

WIN_PYTHON = r"C:\Users\eng\kcrig\.venv\Scripts\python.exe"
MAC_PYTHON = "/Users/eng/kcrig/.venv/bin/python"
PYTHONPATH = r"C:\Users\eng\kcrig"


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("addin") / "kcrig.xlam"
    build_addin(out, interpreters=[WIN_PYTHON, MAC_PYTHON], pythonpath=PYTHONPATH)
    return out


def test_vba_is_exactly_the_sources(built):
    modules = olevba_modules(built)
    template = olevba_modules(TEMPLATE)
    assert sorted(modules) == sorted(["ThisWorkbook", "Sheet2", "Dictionary", "xlwings", "KcRibbon"])
    assert "RibbonMyAddin" in template  # the template's example ribbon module is taken out
    for bas in sorted((SOURCES / "vba").glob("*.bas")):
        assert lines(modules[bas.stem]) == lines(bas.read_bytes().decode("cp1252")), bas.name
    # xlwings' BSD RunPython module, named for this add-in: one line differs from the installed .bas.
    expected = [('Public Const PROJECT_NAME As String = "kcrig"' if line.startswith("Public Const PROJECT_NAME")
                 else line) for line in lines(CUSTOM_ADDIN_BAS.read_text(encoding="cp1252")).split("\n")]
    assert lines(modules["xlwings"]).split("\n") == expected
    assert "xlwings is distributed under a BSD 3-clause license" in modules["xlwings"]
    for name in ("ThisWorkbook", "Sheet2", "Dictionary"):  # kept as the template has them
        assert lines(modules[name]) == lines(template[name]), name


def test_no_stale_p_code(built):
    ole = vba_ole(built)
    # [MS-OVBA] 2.3.4.1: a writer sets Version 0xFFFF and writes no PerformanceCache, so Excel
    # finds no p-code of its own VBA version and compiles every module from its text.
    assert ole.openstream("VBA/_VBA_PROJECT").read() == b"\xcc\x61\xff\xff\x00\x00\x00"
    assert not [s for s in ole.listdir() if s[-1].startswith("__SRP_")]  # no compiled-state streams
    project = olevba_project(built)
    offsets = {m.name: m.textoffset for m in project.modules}
    assert offsets == dict.fromkeys(offsets, 0)  # each module stream starts with its source: no p-code
    for module in project.modules:
        stream = ole.openstream(f"VBA/{module.streamname}").read()
        assert stream[0] == 0x01  # MS-OVBA CompressedContainer signature at offset 0
    # The same checks tell a compiled project: the template's modules carry p-code.
    template = olevba_project(TEMPLATE)
    assert any(m.textoffset > 0 for m in template.modules)


def test_no_p_code_as_pyopenvba_disassembles_it(built):
    from pyopenvba import ExcelFile

    with ExcelFile(built) as book:
        for module in book.vba_project().modules:
            assert module.text_offset == 0 and module.prefix_bytes == b""
            assert module.disassemble().num_lines == 0, module.name
    with ExcelFile(TEMPLATE) as book:  # a compiled module disassembles to lines
        assert any(m.disassemble().num_lines > 0 for m in book.vba_project().modules)


def test_project_is_named_for_the_addin(built):
    assert olevba_project(built).projectname == "kcrig"
    project_stream = vba_ole(built).openstream("PROJECT").read().decode("cp1252")
    assert 'Name="kcrig"' in project_stream.split("\r\n")
    assert "Module=KcRibbon" in project_stream.split("\r\n")


def test_package_holds_the_vba_project_and_the_ribbon(built):
    parts = package_parts(built)
    types = ET.fromstring(parts["[Content_Types].xml"])
    ns = "{http://schemas.openxmlformats.org/package/2006/content-types}"
    overrides = {o.get("PartName"): o.get("ContentType") for o in types.iter(f"{ns}Override")}
    defaults = {d.get("Extension"): d.get("ContentType") for d in types.iter(f"{ns}Default")}
    assert overrides["/xl/vbaProject.bin"] == "application/vnd.ms-office.vbaProject"
    assert overrides["/xl/workbook.xml"] == "application/vnd.ms-excel.addin.macroEnabled.main+xml"
    # The ribbon part is XML under the xml Default, as Office writes a customUI part.
    assert overrides.get("/customUI/customUI14.xml", defaults["xml"]) == "application/xml"
    rel = "{http://schemas.openxmlformats.org/package/2006/relationships}Relationship"
    root_rels = [(r.get("Type"), r.get("Target")) for r in ET.fromstring(parts["_rels/.rels"]).iter(rel)]
    ui = [(t, target) for t, target in root_rels if t.endswith("/ui/extensibility")]
    assert ui == [("http://schemas.microsoft.com/office/2007/relationships/ui/extensibility",
                   "customUI/customUI14.xml")]
    assert parts["customUI/customUI14.xml"] == (SOURCES / "customUI14.xml").read_bytes()
    assert "customUI/customUI.xml" not in parts  # the template's Office 2007 ribbon is gone
    book_rels = [(r.get("Type"), r.get("Target"))
                 for r in ET.fromstring(parts["xl/_rels/workbook.xml.rels"]).iter(rel)]
    assert ("http://schemas.microsoft.com/office/2006/relationships/vbaProject", "vbaProject.bin") in book_rels
    for name, data in parts.items():
        if name.endswith((".xml", ".rels")):
            ET.fromstring(data)  # every XML part well-formed
    from pyopenvba import check_file

    report = check_file(built)  # pyOpenVBA's check of the package, the project and its streams
    assert report.complete and report.issues == ()


def test_config_sheet_is_where_xlwings_reads_it(built):
    name, rows = config_sheet(built)
    project_name = re.search(r'PROJECT_NAME As String = "([^"]+)"', olevba_modules(built)["xlwings"]).group(1)
    assert name == f"{project_name}.conf"  # GetConfig reads the sheet PROJECT_NAME & ".conf"
    assert rows == [("INTERPRETER_WIN", WIN_PYTHON), ("INTERPRETER_MAC", MAC_PYTHON), ("PYTHONPATH", PYTHONPATH),
                    ("ADD_WORKBOOK_TO_PYTHONPATH", False), ("SHOW CONSOLE", False)]


def test_no_xlwings_pro(built):
    """Only xlwings' BSD core at run time: no licence key, nothing of xlwings.pro called by our code."""
    _, rows = config_sheet(built)
    assert "LICENSE_KEY" not in {key.upper() for key, _ in rows}
    for name, text in olevba_modules(built).items():
        if name != "xlwings":
            assert "xlwings.pro" not in text and "LICENSE_KEY" not in text.upper(), name
    # The one PRO path of xlwings' module, embedded code, runs only with a licence key, which it asks for.
    assert 'MsgBox "Embedded code requires a valid LICENSE_KEY."' in olevba_modules(built)["xlwings"]


def test_empty_config_values_are_left_out(tmp_path):
    out = build_addin(tmp_path / "kcrig.xlam", interpreters=[MAC_PYTHON], pythonpath="").path
    _, rows = config_sheet(out)
    # No empty INTERPRETER_WIN or PYTHONPATH entry, which would hide the user's own kcrig.conf files.
    assert [key for key, _ in rows] == ["INTERPRETER_MAC", "ADD_WORKBOOK_TO_PYTHONPATH", "SHOW CONSOLE"]


def test_building_twice_gives_the_same_addin(built, tmp_path):
    again = build_addin(tmp_path / "again.xlam", interpreters=[WIN_PYTHON, MAC_PYTHON], pythonpath=PYTHONPATH)
    assert olevba_modules(again.path) == olevba_modules(built)
    assert again.path.read_bytes() == built.read_bytes()


# --- the ribbon --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def schema() -> etree.XMLSchema:
    return customui14_schema()


def ribbon(built: Path) -> ET.Element:
    return ET.fromstring(package_parts(built)["customUI/customUI14.xml"])


def test_ribbon_validates_against_customui14_xsd(built, schema):
    document = etree.fromstring(package_parts(built)["customUI/customUI14.xml"])
    assert schema.validate(document), schema.error_log
    # The schema check can fail: a misspelt attribute and an id that is no identifier are refused.
    for attribute, value in (("onClick", "KcOnAction"), ("id", "kc Run")):
        wrong = copy.deepcopy(document)
        next(wrong.iter(f"{CUI}button")).set(attribute, value)
        assert not schema.validate(wrong), attribute


def test_ribbon_tab_and_buttons(built):
    root = ribbon(built)
    (tab,) = root.iter(f"{CUI}tab")
    assert tab.get("label") == "K&C Rig"
    buttons = list(tab.iter(f"{CUI}button"))
    assert [b.get("label") for b in buttons] == LABELS
    assert [b.get("id") for b in buttons] == INTERFACE_IDS
    controls = [e.get("id") for e in root.iter() if e.get("id")]
    assert len(controls) == len(set(controls))  # ids unique in the ribbon
    keytips = [b.get("keytip") for b in buttons]
    assert all(keytips) and len(keytips) == len(set(keytips))  # Alt, K, then one key per button


def test_every_button_has_a_published_icon(built):
    names = {line for line in (DATA / "excel_control_names.txt").read_text(encoding="utf-8").split("\n")
             if line and not line.startswith("#")}
    for button in ribbon(built).iter(f"{CUI}button"):
        assert button.get("imageMso") in names, button.get("id")


def test_every_callback_is_a_sub_of_the_vba(built):
    modules = olevba_modules(built)
    subs = {}
    for module, text in modules.items():
        for match in re.finditer(r"^(?:Public |Private )?Sub (\w+)\(([^)]*)\)", text, re.MULTILINE):
            subs[match.group(1)] = (module, match.group(2))
            subs[f"{module}.{match.group(1)}"] = (module, match.group(2))
    callbacks = {e.get(a) for e in ribbon(built).iter() for a in e.attrib if a.startswith(("on", "get"))}
    assert callbacks == {"KcOnAction"}  # one generic callback for every button
    module, parameters = subs["KcOnAction"]
    assert module == "KcRibbon" and parameters == "control As IRibbonControl"
    assert not re.search(r"^Private Sub KcOnAction", modules[module], re.MULTILINE)  # the ribbon needs it public


def test_callback_calls_the_one_python_entry_point(built):
    text = olevba_modules(built)["KcRibbon"]
    calls = re.findall(r'RunPython "([^"]*)" & control\.Id & "([^"]*)"', text)
    assert calls == [("import kcengine.excel.entry as e; e.on_button('", "')")]
    assert "Busy" in text and "Application.StatusBar = False" in text and "On Error GoTo" in text


def test_control_ids_are_entry_buttons(built):
    from kcengine.excel.entry import BUTTONS

    ids = [b.get("id") for b in ribbon(built).iter(f"{CUI}button")]
    assert ids == INTERFACE_IDS  # the ids the interface fixed
    assert set(ids) == set(BUTTONS)  # each one a button of kcengine.excel.entry, and every button on the ribbon
    assert all(callable(BUTTONS[i]) for i in ids)


# --- sources that cannot be built ---------------------------------------------------------------


def _sources_copy(tmp_path: Path) -> Path:
    import shutil

    folder = tmp_path / "addin"
    shutil.copytree(SOURCES, folder)
    return folder


def test_broken_source_leaves_the_addin_as_it_was(built, tmp_path):
    out = tmp_path / "kcrig.xlam"
    out.write_bytes(built.read_bytes())
    sources = _sources_copy(tmp_path)
    bas = sources / "vba" / "KcRibbon.bas"
    bas.write_bytes(bas.read_bytes().replace(b'VB_Name = "KcRibbon"', b'VB_Name = "Other"'))
    with pytest.raises(KcrigError, match=r"KcRibbon\.bas: expected VB_Name 'KcRibbon'"):
        build_addin(out, sources_dir=sources)
    assert out.read_bytes() == built.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["addin", "kcrig.xlam"]  # no temporary file left


def test_a_module_may_not_replace_one_of_xlwings(tmp_path):
    sources = _sources_copy(tmp_path)
    (sources / "vba" / "Dictionary.bas").write_bytes(b'Attribute VB_Name = "Dictionary"\r\n')
    with pytest.raises(KcrigError, match=r"Dictionary\.bas: the name of a module the add-in takes from xlwings"):
        build_addin(tmp_path / "kcrig.xlam", sources_dir=sources)
    assert not (tmp_path / "kcrig.xlam").exists()


@pytest.mark.parametrize(("file", "old", "new", "message"), [
    ("kcrig.conf", b'"SHOW CONSOLE","False"', b'"LICENSE_KEY","abc"', r"kcrig\.conf, line 5: .*BSD core"),
    ("kcrig.conf", b"{pythonpath}", b"{python_path}", r"unknown placeholder \{python_path\}"),
    ("customUI14.xml", b"</customUI>", b"", r"customUI14\.xml: expected well-formed XML"),
])
def test_bad_sources_are_named(tmp_path, file, old, new, message):
    sources = _sources_copy(tmp_path)
    path = sources / file
    assert old in path.read_bytes()
    path.write_bytes(path.read_bytes().replace(old, new))
    with pytest.raises(KcrigError, match=message):
        build_addin(tmp_path / "kcrig.xlam", sources_dir=sources)
    assert not (tmp_path / "kcrig.xlam").exists()


def test_the_guide_shows_the_sources_as_they_are():
    """docs/excel-addin.md shows the ribbon XML and the callback's VBA (they cannot be rendered here):
    the blocks are the files, so the guide cannot drift from the add-in."""
    guide = (ROOT / "docs" / "excel-addin.md").read_text(encoding="utf-8")
    blocks = dict(re.findall(r"```(xml|vb)\n(.*?)\n```", guide, re.DOTALL))
    assert blocks["xml"] == (SOURCES / "customUI14.xml").read_text(encoding="utf-8").rstrip("\n")
    assert blocks["vb"] == lines((SOURCES / "vba" / "KcRibbon.bas").read_bytes().decode("cp1252")).rstrip("\n")
    for label in LABELS:
        assert f"**{label}**" in guide


def test_default_interpreter_is_this_python_where_excel_runs(monkeypatch):
    import sys

    from kcengine.addin.build import interpreter_keys

    monkeypatch.setattr(sys, "platform", "darwin")
    assert interpreter_keys([]) == {"interpreter_mac": sys.executable}
    monkeypatch.setattr(sys, "platform", "linux")
    assert interpreter_keys([]) == {}  # no Excel on Linux: the key is left to the user's config
    assert interpreter_keys([r"D:\py\python.exe", "/usr/bin/python3"]) == {
        "interpreter_win": r"D:\py\python.exe", "interpreter_mac": "/usr/bin/python3"}


def test_another_xlwings_is_refused(monkeypatch, tmp_path):
    monkeypatch.setattr(xlwings, "__version__", "0.38.0")
    with pytest.raises(KcrigError, match=r"xlwings 0\.38\.0 is installed; .* xlwings 0\.37\.8"):
        build_addin(tmp_path / "kcrig.xlam")
    assert not list(tmp_path.iterdir())


def test_package_says_what_it_is(built):
    parts = package_parts(built)
    core = ET.fromstring(parts["docProps/core.xml"])
    assert core.find("{http://purl.org/dc/elements/1.1/}title").text == "K&C Rig (kcrig add-in)"
    assert b"felix" not in parts["xl/workbook.xml"].lower()  # the template author's folder is not shipped
