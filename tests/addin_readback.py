"""Readers of a built add-in that share nothing with the builder (pyOpenVBA, lxml writing): oletools
(olevba's VBA parser, olefile), the standard library's zipfile and ElementTree, and libxml2's schema
validator on our own schema of the customUI subset the ribbon uses (tests/data/customui_ribbon.xsd),
written from the published specification [MS-CUSTOMUI2], with the specification's co-occurrence rules
that XSD 1.0 cannot state coded here."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import olefile
from lxml import etree
from oletools.olevba import VBA_Parser, VBA_Project

DATA = Path(__file__).resolve().parent / "data"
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


RIBBON_XSD = DATA / "customui_ribbon.xsd"
"""kcrig's own schema of the customUI subset a ribbon tab of buttons uses (tests/data/README.md)."""

# [MS-CUSTOMUI2]'s co-occurrence rules, which XSD 1.0 cannot state: of each set at most one attribute
# may be given (a value or the callback that gives it, never both; one identity; one icon; one place).
_ONE_OF = (
    ("id", "idQ", "idMso"),
    ("image", "imageMso", "getImage"),
    ("insertAfterMso", "insertBeforeMso", "insertAfterQ", "insertBeforeQ"),
    *((name, f"get{name[0].upper()}{name[1:]}") for name in (
        "label", "visible", "enabled", "keytip", "screentip", "supertip", "size", "description",
        "showLabel", "showImage")),
)
# Controls and their containers carry exactly one of id, idQ, idMso; a separator may have none.
_IDENTIFIED = ("tab", "group", "button")


def customui_schema() -> etree.XMLSchema:
    """tests/data/customui_ribbon.xsd, compiled by libxml2."""
    return etree.XMLSchema(etree.parse(str(RIBBON_XSD)))


def customui_rule_errors(document: etree._Element) -> list[str]:
    """The co-occurrence rules of [MS-CUSTOMUI2] broken in a customUI document, one message each."""
    errors = []
    for element in document.iter(f"{CUI}*"):
        name = etree.QName(element).localname
        where = f"line {element.sourceline}: <{name}>"
        for names in _ONE_OF:
            given = [a for a in names if a in element.attrib]
            if len(given) > 1:
                errors.append(f"{where}: expected at most one of {', '.join(names)}, got {' and '.join(given)}")
        if name in _IDENTIFIED and not any(a in element.attrib for a in _ONE_OF[0]):
            errors.append(f"{where}: expected one of id, idQ, idMso, got none")
    return errors


def customui_errors(document: etree._Element, schema: etree.XMLSchema) -> list[str]:
    """What is wrong with a customUI document: the schema's complaints, then the rules' (empty if valid)."""
    schema.validate(document)
    # libxml2 follows an id of the wrong type with a second error, that the unique constraint could
    # not read the value; the first error already says what is wrong.
    return [f"line {e.line}: {e.message}" for e in schema.error_log
            if "No precomputed value available" not in e.message] + customui_rule_errors(document)
