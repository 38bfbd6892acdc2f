"""The built add-in, read back with tools that share nothing with the builder (tests/addin_readback.py):
its VBA module by module, its p-code (none), its package, its config sheet and its ribbon."""

from __future__ import annotations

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
    config_sheet,
    customui_errors,
    customui_schema,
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
INTERFACE_IDS = ["kcRunSelected", "kcRunAll", "kcOpenResult", "kcCompare", "kcReport", "kcDoe", "kcTune", "kcSettings"]
# The buttons issue 10 asks for, in its order, with issue 13's design studies before Settings.
LABELS = ["Run selected rows", "Run all", "Open result", "Compare with measurement", "Report", "DOE", "Tune",
          "Settings"]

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
    return customui_schema()


def ribbon(built: Path) -> ET.Element:
    return ET.fromstring(package_parts(built)["customUI/customUI14.xml"])


@pytest.fixture()
def ribbon_doc(built) -> etree._Element:
    """The built add-in's ribbon part as an lxml tree, a fresh copy for each test to change."""
    return etree.fromstring(package_parts(built)["customUI/customUI14.xml"])


def _button(doc: etree._Element, index: int = 0) -> etree._Element:
    return list(doc.iter(f"{CUI}button"))[index]


def _group(doc: etree._Element, index: int = 0) -> etree._Element:
    return list(doc.iter(f"{CUI}group"))[index]


def _office_2007_namespace(doc):
    for element in doc.iter():
        element.tag = element.tag.replace("/2009/07/customui", "/2006/01/customui")


def _launcher_then_a_button(doc):
    launcher = etree.SubElement(_group(doc), f"{CUI}dialogBoxLauncher")
    etree.SubElement(launcher, f"{CUI}button", id="kcLauncher", onAction="KcOnAction")
    _group(doc).append(_button(doc, 0))  # a control after the launcher, which comes last


def _button_in_the_tab(doc):
    next(doc.iter(f"{CUI}tab")).append(_button(doc, 0))


def test_ribbon_validates_against_our_customui_schema(ribbon_doc, schema):
    """The built ribbon passes our schema of customUI (tests/data/customui_ribbon.xsd) and the
    specification's co-occurrence rules (tests/addin_readback.py)."""
    assert customui_errors(ribbon_doc, schema) == []


# Each change breaks one rule of customUI; the message must name the rule broken, so that a case
# cannot pass for another reason than the one it is about.
@pytest.mark.parametrize(("change", "message"), [
    pytest.param(_office_2007_namespace, r"customUI': No matching global declaration", id="wrong-namespace"),
    pytest.param(lambda d: etree.SubElement(_group(d), f"{CUI}knob", id="kcKnob"),
                 r"knob': This element is not expected", id="unknown-element"),
    pytest.param(_button_in_the_tab, r"button': This element is not expected", id="button-outside-a-group"),
    pytest.param(lambda d: _button(d).set("onClick", "KcOnAction"),
                 r"The attribute 'onClick' is not allowed", id="unknown-attribute"),
    pytest.param(lambda d: _button(d).set("size", "huge"),
                 r"attribute 'size': .*'huge' is not an element of the set \{'normal', 'large'\}", id="bad-size"),
    pytest.param(lambda d: _button(d).set("id", "kc Run"), r"attribute 'id': 'kc Run' is not a valid value",
                 id="id-not-a-name"),
    pytest.param(lambda d: _button(d).attrib.pop("id"), r"<button>: expected one of id, idQ, idMso, got none",
                 id="missing-id"),
    pytest.param(lambda d: _group(d).attrib.pop("id"), r"<group>: expected one of id, idQ, idMso, got none",
                 id="group-without-id"),
    pytest.param(lambda d: _button(d, 1).set("id", "kcRunSelected"),
                 r"Duplicate key-sequence \['kcRunSelected'\] in unique identity-constraint .*idsUniqueInThePart",
                 id="duplicate-id"),
    pytest.param(lambda d: _button(d).set("id", "kcRunGroup"), r"Duplicate key-sequence \['kcRunGroup'\]",
                 id="button-id-of-a-group"),
    pytest.param(lambda d: _button(d).set("idMso", "FileOpen"),
                 r"<button>: expected at most one of id, idQ, idMso, got id and idMso", id="id-and-idMso"),
    pytest.param(lambda d: _button(d).set("image", "kcIcon"),
                 r"expected at most one of image, imageMso, getImage, got image and imageMso", id="two-icons"),
    pytest.param(lambda d: _button(d).set("getLabel", "KcGetLabel"),
                 r"expected at most one of label, getLabel, got label and getLabel", id="label-and-getLabel"),
    pytest.param(_launcher_then_a_button, r"button': This element is not expected", id="element-out-of-order"),
    pytest.param(lambda d: etree.SubElement(_group(d), f"{CUI}dialogBoxLauncher"),
                 r"dialogBoxLauncher': Missing child element\(s\)", id="launcher-without-its-button"),
    pytest.param(lambda d: _button(d).set("onAction", "Kc OnAction"),
                 r"attribute 'onAction': \[facet 'pattern'\] The value 'Kc OnAction'", id="callback-with-space"),
    pytest.param(lambda d: _button(d).set("onAction", "KcOnAction()"),
                 r"attribute 'onAction': \[facet 'pattern'\]", id="callback-with-parentheses"),
    pytest.param(lambda d: d.set("onLoad", "1KcLoad"), r"attribute 'onLoad': \[facet 'pattern'\]",
                 id="callback-starting-with-a-digit"),
    pytest.param(lambda d: _button(d).set("imageMso", "Macro Play"), r"attribute 'imageMso': 'Macro Play'",
                 id="icon-not-a-control-name"),
    pytest.param(lambda d: _button(d).set("keytip", "KCRX"), r"attribute 'keytip': .*length", id="keytip-too-long"),
    pytest.param(lambda d: _button(d).set("label", ""), r"attribute 'label': .*length", id="empty-label"),
    pytest.param(lambda d: _button(d).set("enabled", "yes"), r"attribute 'enabled': 'yes' is not a valid value",
                 id="enabled-not-boolean"),
])
def test_ribbon_schema_refuses(ribbon_doc, schema, change, message):
    change(ribbon_doc)
    errors = customui_errors(ribbon_doc, schema)
    assert len(errors) == 1 and re.search(message, errors[0]), errors


def _separator_and_launcher(doc):
    group = _group(doc)
    group.insert(1, etree.Element(f"{CUI}separator", id="kcRunSeparator"))
    launcher = etree.SubElement(group, f"{CUI}dialogBoxLauncher")
    etree.SubElement(launcher, f"{CUI}button", id="kcLauncher", onAction="KcRibbon.KcOnAction")


def _built_in_tab(doc):
    tab = next(doc.iter(f"{CUI}tab"))
    for name in ("id", "label", "keytip"):
        del tab.attrib[name]
    tab.set("idMso", "TabHome")  # the groups go onto Excel's Home tab instead of a tab of their own


def _qualified_id(doc):
    # idQ's prefix must be a namespace in scope, which lxml cannot add to a parsed element: re-parse.
    doc = etree.fromstring(etree.tostring(doc).replace(b"<customUI ", b'<customUI xmlns:kc="urn:kcrig:ribbon" ', 1))
    del _button(doc).attrib["id"]
    _button(doc).set("idQ", "kc:run")
    return doc


def _normal_disabled_button_shown_by_a_callback(doc):
    _button(doc).set("size", "normal")
    _button(doc).set("enabled", "0")
    _button(doc).set("getVisible", "KcRibbon.KcVisible")


def _onload_and_start_from_scratch(doc):
    doc.set("onLoad", "KcOnLoad")
    next(doc.iter(f"{CUI}ribbon")).set("startFromScratch", "false")


# What the subset allows beyond the built ribbon passes too: the check is not tighter than customUI
# (but for the callback names, see tests/data/customui_ribbon.xsd).
@pytest.mark.parametrize("change", [
    pytest.param(_separator_and_launcher, id="separator-and-launcher-last"),
    pytest.param(_built_in_tab, id="built-in-tab"),
    pytest.param(lambda d: _group(d).set("insertAfterMso", "GroupClipboard"), id="group-placed-after-a-built-in"),
    pytest.param(_onload_and_start_from_scratch, id="onLoad-and-startFromScratch"),
    pytest.param(_normal_disabled_button_shown_by_a_callback, id="normal-disabled-callback-visible"),
    pytest.param(_qualified_id, id="qualified-id"),
])
def test_ribbon_schema_accepts(ribbon_doc, schema, change):
    changed = change(ribbon_doc)
    assert customui_errors(ribbon_doc if changed is None else changed, schema) == []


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


def test_every_button_has_a_built_in_icon(built, ribbon_doc, schema):
    """Every button shows one of Office's built-in images (imageMso), whose value is a control-name
    token as the schema's Id type has it (an XML name without a colon, 1 to 1024 characters;
    test_ribbon_schema_refuses shows that a name with a space is refused).

    The names are NOT checked against Excel's list of its controls: that list is Microsoft's and is
    not shipped here, so a well-formed name Excel does not know (it then shows no icon) passes."""
    buttons = list(ribbon(built).iter(f"{CUI}button"))
    assert len(buttons) == len(INTERFACE_IDS)
    for button in buttons:
        assert [a for a in ("image", "imageMso", "getImage") if button.get(a)] == ["imageMso"], button.get("id")
    assert customui_errors(ribbon_doc, schema) == []  # which includes every imageMso's type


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
