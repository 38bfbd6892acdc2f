"""``kcrig addin build``: the Excel add-in ``kcrig.xlam``, made from the text sources in ``addin/``.

The add-in is xlwings' own custom add-in template (``quickstart_addin_ribbon.xlam`` of the installed,
pinned xlwings, the BSD core) with its parts replaced:

* the VBA project (written with pyOpenVBA): xlwings' ``xlwings`` module (the BSD ``RunPython``,
  ``xlwings_custom_addin.bas`` of the same package) named for this add-in, the ``Dictionary`` class
  it needs on a Mac, the document modules, and our modules from ``addin/vba/*.bas``; the template's
  example ``RibbonMyAddin`` goes. Every module is written from its source text with no compiled
  p-code, and the project's ``_VBA_PROJECT`` stream is the one [MS-OVBA] 2.3.4.1 prescribes for a
  writer (version 0xFFFF, no performance cache): Excel finds no p-code of its own VBA version, so it
  compiles the modules from their text when it opens the add-in;
* the ribbon: ``addin/customUI14.xml`` as the package's ``customUI/customUI14.xml`` part (Office
  2010+ custom UI), in place of the template's ``customUI.xml``;
* the config sheet: ``addin/kcrig.conf`` (xlwings' config, with the interpreter and PYTHONPATH
  filled in now) as the add-in's ``kcrig.conf`` sheet, where xlwings' ``GetConfig`` reads it.

The build needs no Excel and is repeatable: the same sources give the same file, byte for byte.
"""

from __future__ import annotations

import io
import re
import struct
import sys
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from ..errors import KcrigError
from .sources import ADDIN_DIR, PROJECT_NAME, AddinSources, fill_config, read_sources, vba_text

__all__ = ["DEFAULT_OUT", "XLWINGS_VERSION", "BuiltAddin", "build_addin", "clean_vba_project",
           "interpreter_keys", "xlwings_module"]

XLWINGS_VERSION = "0.37.8"
"""The xlwings whose template and RunPython module the add-in is built from (pinned in pyproject)."""

DEFAULT_OUT = Path("build") / f"{PROJECT_NAME}.xlam"

VBA_PROJECT_STREAM = b"\xcc\x61\xff\xff\x00\x00\x00"
"""``_VBA_PROJECT`` as [MS-OVBA] 2.3.4.1 has a writer make it: Reserved1 0x61CC, Version 0xFFFF,
Reserved2 0x00, Reserved3 0x0000, and a PerformanceCache of size zero."""

_TEMPLATE = "quickstart_addin_ribbon.xlam"
_TEMPLATE_CONF_SHEET = "_myaddin.conf"
_TEMPLATE_RIBBON_MODULE = "RibbonMyAddin"
_PROJECT_NAME_LINE = re.compile(r'^(Public Const PROJECT_NAME As String = )"myaddin"\r$', re.MULTILINE)

_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
_REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
_PKG_REL = "http://schemas.openxmlformats.org/package/2006/relationships"
_MC = "http://schemas.openxmlformats.org/markup-compatibility/2006"
_X15AC = "http://schemas.microsoft.com/office/spreadsheetml/2010/11/ac"
_DC = "http://purl.org/dc/elements/1.1/"
_CP = "http://schemas.openxmlformats.org/package/2006/metadata/core-properties"
RIBBON_PART = "customUI/customUI14.xml"
RIBBON_REL_TYPE = "http://schemas.microsoft.com/office/2007/relationships/ui/extensibility"
"""The relationship type of a customUI14 part (Office 2010+); a customUI part of Office 2007 has
``.../office/2006/relationships/ui/extensibility``."""
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class BuiltAddin:
    """What ``build_addin`` wrote: the file, the config entries on its sheet, its VBA modules."""

    path: Path
    config: tuple[tuple[str, str], ...]
    modules: tuple[str, ...]


def _xlwings_dir() -> Path:
    import xlwings

    if xlwings.__version__ != XLWINGS_VERSION:
        raise KcrigError(f"xlwings {xlwings.__version__} is installed; the add-in is built from the "
                         f"template of xlwings {XLWINGS_VERSION} (pinned in pyproject.toml)")
    return Path(xlwings.__file__).resolve().parent


def xlwings_module() -> str:
    """xlwings' ``RunPython`` module as the add-in holds it: the installed ``xlwings_custom_addin.bas``
    with its ``PROJECT_NAME`` set to this add-in's name (the config sheet, file and folder names)."""
    path = _xlwings_dir() / "xlwings_custom_addin.bas"
    text, count = _PROJECT_NAME_LINE.subn(rf'\1"{PROJECT_NAME}"\r', vba_text(path.read_bytes(), str(path)))
    if count != 1:
        raise KcrigError(f"{path}: expected one line 'Public Const PROJECT_NAME As String = \"myaddin\"', "
                         f"found {count}")
    return text


def interpreter_keys(interpreters: Sequence[str]) -> dict[str, str]:
    """The config keys of the interpreters given: ``interpreter_win`` for a Windows path (a drive
    letter or a backslash), ``interpreter_mac`` for any other. Without any: this Python, for the
    system the build runs on (none on Linux, where no Excel runs; Excel then starts ``python``)."""
    if not interpreters and sys.platform in ("win32", "darwin"):
        interpreters = [sys.executable]
    keys: dict[str, str] = {}
    for path in interpreters:
        key = "interpreter_win" if re.match(r"^[A-Za-z]:[\\/]", path) or "\\" in path else "interpreter_mac"
        if key in keys:
            system = "Windows" if key == "interpreter_win" else "macOS"
            raise KcrigError(f"--interpreter {path}: a {system} interpreter was already given ({keys[key]}); "
                             "give at most one Windows and one macOS path")
        keys[key] = path
    return keys


def clean_vba_project(vba_bin: bytes, project_name: str) -> bytes:
    """The VBA project ``vba_bin`` with its ``_VBA_PROJECT`` stream as a writer must make it (no
    performance cache, version 0xFFFF) and the project named ``project_name`` (the dir stream's
    PROJECTNAME record and the PROJECT stream's Name line, the two places the name is kept)."""
    from pyopenvba.cfb import CFB
    from pyopenvba.vba import compress, decompress

    cfb = CFB.from_bytes(vba_bin)
    cfb.write_stream_in_storage("VBA", "_VBA_PROJECT", VBA_PROJECT_STREAM)
    name = project_name.encode("ascii")
    dir_raw = decompress(cfb.get_stream_in_storage("VBA", "dir"), stream_name="VBA/dir")
    pos = 0
    while pos + 6 <= len(dir_raw):
        record, size = struct.unpack_from("<HI", dir_raw, pos)
        if record == 0x0004:  # PROJECTNAME, before PROJECTVERSION (the one record whose size lies)
            dir_raw = dir_raw[:pos] + struct.pack("<HI", 0x0004, len(name)) + name + dir_raw[pos + 6 + size:]
            break
        pos += 6 + size
    else:
        raise KcrigError("the template's VBA project has no PROJECTNAME record in its dir stream")
    cfb.write_stream_in_storage("VBA", "dir", compress(dir_raw))
    project = cfb.get_stream("PROJECT")
    project, count = re.subn(rb'^Name="[^"]*"\r$', b'Name="' + name + b'"\r', project, count=1, flags=re.M)
    if count != 1:
        raise KcrigError("the template's VBA project has no Name line in its PROJECT stream")
    cfb.write_stream("PROJECT", project)
    return cfb.to_bytes()


def _edit_vba(path: Path, sources: AddinSources) -> tuple[str, ...]:
    """Put our modules into the add-in at ``path`` (in place) and rewrite every module from its text."""
    from pyopenvba import ExcelFile

    with ExcelFile(path) as book:
        project = book.vba_project()
        project.delete_module(_TEMPLATE_RIBBON_MODULE)
        book.set_module("xlwings", xlwings_module())
        for name, text in sources.modules.items():
            if name.casefold() in {m.casefold() for m in project.module_names()}:
                raise KcrigError(f"addin/vba/{name}.bas: the name of a module the add-in takes from xlwings' "
                                 f"template ({', '.join(project.module_names())}); give the module another name")
            project.add_module(name, text)
        for module in project.modules:
            if not module.dirty and module.name not in sources.modules:
                # Rewritten from its own text: a module saved without its stream's compiled part.
                book.set_module(module.name, module.source)
        names = tuple(project.module_names())
        book.save()
    return names


def _xml(root: etree._Element) -> bytes:
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", standalone=True)


def _conf_sheet(sheet_xml: bytes, entries: Sequence[tuple[str, str]]) -> tuple[bytes, bytes]:
    """The config sheet's XML (the template's, with its cells replaced) and its shared strings: one
    row per entry, the key in A, the value in B (True/False as truth values, as xlwings' sheet has)."""
    strings: list[str] = []
    uses = 0

    def string(text: str) -> str:
        nonlocal uses
        uses += 1
        if text not in strings:
            strings.append(text)
        return str(strings.index(text))

    m = f"{{{_MAIN}}}"
    root = etree.fromstring(sheet_xml)
    data = root.find(f"{m}sheetData")
    for row in list(data):
        data.remove(row)
    for number, (key, value) in enumerate(entries, 1):
        row = etree.SubElement(data, f"{m}row", r=str(number))
        cell = etree.SubElement(row, f"{m}c", r=f"A{number}", t="s")
        etree.SubElement(cell, f"{m}v").text = string(key)
        if value.lower() in ("true", "false"):
            cell = etree.SubElement(row, f"{m}c", r=f"B{number}", t="b")
            etree.SubElement(cell, f"{m}v").text = "1" if value.lower() == "true" else "0"
        else:
            cell = etree.SubElement(row, f"{m}c", r=f"B{number}", t="s")
            etree.SubElement(cell, f"{m}v").text = string(value)
    dimension = root.find(f"{m}dimension")
    if dimension is not None:
        dimension.set("ref", f"A1:B{max(len(entries), 1)}")
    cols = root.find(f"{m}cols")
    if cols is not None:
        for col in list(cols):
            cols.remove(col)
        etree.SubElement(cols, f"{m}col", min="1", max="1", width="32", customWidth="1")
        etree.SubElement(cols, f"{m}col", min="2", max="2", width="90", customWidth="1")
    sst = etree.Element(f"{m}sst", nsmap={None: _MAIN}, count=str(uses), uniqueCount=str(len(strings)))
    for text in strings:
        etree.SubElement(etree.SubElement(sst, f"{m}si"), f"{m}t").text = text
    return _xml(root), _xml(sst)


def _conf_sheet_part(parts: dict[str, bytes]) -> tuple[str, etree._Element]:
    """The template's config sheet: its part name, and workbook.xml with that sheet renamed."""
    workbook = etree.fromstring(parts["xl/workbook.xml"])
    sheet = workbook.find(f"{{{_MAIN}}}sheets/{{{_MAIN}}}sheet[@name='{_TEMPLATE_CONF_SHEET}']")
    if sheet is None:
        raise KcrigError(f"the xlwings template has no sheet {_TEMPLATE_CONF_SHEET!r}")
    sheet.set("name", f"{PROJECT_NAME}.conf")
    for alternate in workbook.findall(f"{{{_MC}}}AlternateContent"):
        if alternate.find(f".//{{{_X15AC}}}absPath") is not None:  # the template author's folder
            workbook.remove(alternate)
    rid = sheet.get(f"{{{_REL}}}id")
    rels = etree.fromstring(parts["xl/_rels/workbook.xml.rels"])
    target = next(rel.get("Target") for rel in rels if rel.get("Id") == rid)
    return f"xl/{target.lstrip('/').removeprefix('xl/')}", workbook


def _with_ribbon(root_rels: bytes) -> bytes:
    """The package relationships with the template's ribbon relationship replaced by ours."""
    rels = etree.fromstring(root_rels)
    for rel in list(rels):
        if rel.get("Type", "").endswith("/ui/extensibility"):
            rels.remove(rel)
    ids = {rel.get("Id") for rel in rels}
    etree.SubElement(rels, f"{{{_PKG_REL}}}Relationship", Id=next(
        f"rIdKc{n}" for n in range(1, len(ids) + 2) if f"rIdKc{n}" not in ids),
        Type=RIBBON_REL_TYPE, Target=RIBBON_PART)
    return _xml(rels)


def _core_properties(core_xml: bytes) -> bytes:
    """The document properties with the add-in's title and maker (the template's name its author)."""
    root = etree.fromstring(core_xml)
    for tag, text in ((f"{{{_DC}}}title", "K&C Rig (kcrig add-in)"), (f"{{{_DC}}}creator", "kcrig addin build"),
                      (f"{{{_CP}}}lastModifiedBy", "kcrig addin build")):
        element = root.find(tag)
        if element is None:
            element = etree.SubElement(root, tag)
        element.text = text
    return _xml(root)


def _package(xlam: bytes, sources: AddinSources, config: Sequence[tuple[str, str]]) -> bytes:
    """The add-in package: ``xlam`` (the template with our VBA) with the ribbon, the config sheet and
    a clean VBA project; every part stored with the same time stamp, so a build repeats exactly."""
    with zipfile.ZipFile(io.BytesIO(xlam)) as package:
        parts = {info.filename: package.read(info) for info in package.infolist()}
    old_ribbons = [target for target in ("customUI/customUI.xml", RIBBON_PART) if target in parts]
    for name in old_ribbons:
        del parts[name]
    parts["_rels/.rels"] = _with_ribbon(parts["_rels/.rels"])
    parts[RIBBON_PART] = sources.ribbon
    sheet_part, workbook = _conf_sheet_part(parts)
    parts["xl/workbook.xml"] = _xml(workbook)
    parts[sheet_part], parts["xl/sharedStrings.xml"] = _conf_sheet(parts[sheet_part], config)
    parts["xl/vbaProject.bin"] = clean_vba_project(parts["xl/vbaProject.bin"], PROJECT_NAME)
    parts["docProps/core.xml"] = _core_properties(parts["docProps/core.xml"])
    order = ["[Content_Types].xml", *(name for name in parts if name != "[Content_Types].xml")]
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as package:
        for name in order:
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 0  # as on Windows, wherever it is built: the same bytes everywhere
            package.writestr(info, parts[name])
    return out.getvalue()


def build_addin(
    out: Path = DEFAULT_OUT,
    *,
    interpreters: Sequence[str] = (),
    pythonpath: str | None = None,
    sources_dir: Path = ADDIN_DIR,
) -> BuiltAddin:
    """Build the add-in into ``out`` (written whole or not at all; its folder made if missing).

    ``interpreters``: the Python Excel starts (see :func:`interpreter_keys`); ``pythonpath``: folders
    (``;``-separated) put on that Python's ``sys.path``, by default the checkout that holds kcengine,
    so that ``import kcengine`` works also where kcrig is not installed into that Python.
    """
    from ..results.formats.common import atomic_path

    sources = read_sources(sources_dir)
    template = _xlwings_dir() / _TEMPLATE
    values = {"interpreter_win": "", "interpreter_mac": "", **interpreter_keys(interpreters),
              "pythonpath": str(ADDIN_DIR.parent) if pythonpath is None else pythonpath}
    config = fill_config(sources.config, values)
    out = Path(out)
    if out.is_dir():
        raise KcrigError(f"--out {out}: expected a file name (e.g. {PROJECT_NAME}.xlam), got a folder")
    if out.suffix.lower() != ".xlam":
        raise KcrigError(f"--out {out}: expected a file name ending in .xlam (an Excel add-in), got {out.name!r}")
    with atomic_path(out, suffix=".xlam") as tmp:
        tmp.write_bytes(template.read_bytes())
        modules = _edit_vba(tmp, sources)
        tmp.write_bytes(_package(tmp.read_bytes(), sources, config))
    return BuiltAddin(path=out, config=tuple(config), modules=modules)
