"""Readers of a built add-in that share nothing with the builder (pyOpenVBA, lxml writing): oletools
(olevba's VBA parser, olefile), the standard library's zipfile and ElementTree, and libxml2's schema
validator on Microsoft's published customUI14.xsd (tests/data/customui14.xsd)."""

from __future__ import annotations

import copy
import io
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import olefile
from lxml import etree
from oletools.olevba import VBA_Parser, VBA_Project

DATA = Path(__file__).resolve().parent / "data"
XS = "http://www.w3.org/2001/XMLSchema"
CUI = "{http://schemas.microsoft.com/office/2009/07/customui}"
MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"


def lines(text: str) -> str:
    return text.replace("\r\n", "\n").replace("\r", "\n")


def olevba_modules(path: Path) -> dict[str, str]:
    """Module name -> source text (Attribute lines as stored), as olevba extracts them."""
    parser = VBA_Parser(str(path))
    try:
        return {Path(stream).name: code if isinstance(code, str) else code.decode("cp1252")
                for _, stream, _, code in parser.extract_macros()}
    finally:
        parser.close()


def vba_ole(path: Path) -> olefile.OleFileIO:
    with zipfile.ZipFile(path) as package:
        return olefile.OleFileIO(io.BytesIO(package.read("xl/vbaProject.bin")))


def olevba_project(path: Path) -> VBA_Project:
    """olevba's own parse of the dir stream (the project record and each module's records)."""
    project = VBA_Project(vba_ole(path), "", "PROJECT", "VBA/dir", relaxed=False)
    project.parse_project_stream()
    list(project.parse_modules())
    return project


def package_parts(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as package:
        assert package.testzip() is None
        return {name: package.read(name) for name in package.namelist()}


def config_sheet(path: Path) -> tuple[str, list[tuple[str, object]]]:
    """The add-in's one sheet (name, rows of key and value), read with ElementTree."""
    parts = package_parts(path)
    book = ET.fromstring(parts["xl/workbook.xml"])
    (sheet,) = book.iter(f"{MAIN}sheet")
    strings = ["".join(t.text or "" for t in si.iter(f"{MAIN}t"))
               for si in ET.fromstring(parts["xl/sharedStrings.xml"]).iter(f"{MAIN}si")]
    rows = []
    for row in ET.fromstring(parts["xl/worksheets/sheet1.xml"]).iter(f"{MAIN}row"):
        values = []
        for cell in row.iter(f"{MAIN}c"):
            raw = cell.find(f"{MAIN}v").text
            values.append(strings[int(raw)] if cell.get("t") == "s" else raw == "1" if cell.get("t") == "b" else raw)
        rows.append(tuple(values))
    return sheet.get("name"), rows


def customui14_schema() -> etree.XMLSchema:
    """Microsoft's customUI14.xsd, as published (tests/data/README.md), made acceptable to libxml2.

    In the published schema some extensions restate attribute groups their base type already has
    (CT_ButtonRegular extends CT_Control, which has AG_Enabled, and adds AG_Enabled again). .NET's
    validator takes that; libxml2 rejects the duplicate attribute uses. Dropping from an extension
    the attributes its base already declares gives the same set of attributes on every type, so the
    schema accepts the same documents."""
    doc = etree.parse(str(DATA / "customui14.xsd"))
    root = doc.getroot()

    def q(tag: str) -> str:
        return f"{{{XS}}}{tag}"

    groups = {g.get("name"): g for g in root.iter(q("attributeGroup")) if g.get("name")}
    types = {t.get("name"): t for t in root.iter(q("complexType")) if t.get("name")}

    def declared(holder) -> list:
        out = []
        for child in holder:
            if child.tag == q("attribute"):
                out.append(child)
            elif child.tag == q("attributeGroup"):
                out.extend(declared(groups[child.get("ref")]))
        return out

    def names(type_name: str) -> set[str]:
        node = types.get(type_name)
        if node is None:
            return set()
        content = node.find(q("complexContent"))
        if content is None:
            return {a.get("name") for a in declared(node) if a.get("use") != "prohibited"}
        derivation = next(c for c in content if c.tag in (q("extension"), q("restriction")))
        base = names(derivation.get("base").split(":")[-1])
        own = declared(derivation)
        if derivation.tag == q("extension"):
            return base | {a.get("name") for a in own}
        return (base | {a.get("name") for a in own}) - {a.get("name") for a in own if a.get("use") == "prohibited"}

    for node in types.values():
        extension = node.find(f"{q('complexContent')}/{q('extension')}")
        if extension is None:
            continue
        inherited = names(extension.get("base").split(":")[-1])
        for child in list(extension):
            attrs = declared([child]) if child.tag in (q("attribute"), q("attributeGroup")) else []
            if not attrs or not {a.get("name") for a in attrs} & inherited:
                continue
            at = list(extension).index(child)
            extension.remove(child)
            for attr in (a for a in attrs if a.get("name") not in inherited):
                extension.insert(at, copy.deepcopy(attr))
                at += 1
    return etree.XMLSchema(doc)
