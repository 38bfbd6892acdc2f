"""Sheets taken out of a package, and the marks that tell the writer's sheets from the user's.

:func:`remove_sheet` deletes a worksheet as Excel does: its part, relationships, and what only it
used (drawing, charts, pictures, comments), its entry in xl/workbook.xml, the defined names scoped to
it (the later sheets' ``localSheetId`` shifted down by one, as the position they count moved), its
calculation-chain entries, and the book view's active and first tab. A workbook-scoped name that
referred to a cell of it is left as ``#REF!``, as Excel leaves it.

:func:`sync_app_titles` keeps docProps/app.xml's list of sheet titles (what Explorer and SharePoint
show) in step with the sheets, added and removed.

A mark (:attr:`kcengine.writeback.plan.SheetSpec.mark`) is stored as the hidden defined name
:data:`~kcengine.writeback.plan.MARK_NAME` scoped to its sheet, a text constant: it travels with the
sheet through a rename or a move, and the user does not see it.
"""

from __future__ import annotations

import re

from lxml import etree

from ..plan import MARK_NAME
from .package import MAIN_NS, Package, serialize
from .workbook_xml import SheetEntry, WorkbookPart

__all__ = ["read_marks", "remove_sheet", "set_mark", "sync_app_titles"]

_M = f"{{{MAIN_NS}}}"
_APP = "docProps/app.xml"
_EP_NS = "http://schemas.openxmlformats.org/officeDocument/2006/extended-properties"
_VT_NS = "http://schemas.openxmlformats.org/officeDocument/2006/docPropsVTypes"
_REF = re.compile(r"(?:'((?:[^']|'')+)'|([A-Za-z_\\][\w.]*))!\$?[A-Za-z]{1,3}\$?\d*(?::\$?[A-Za-z]{1,3}\$?\d*)?"
                  r"|(?:'((?:[^']|'')+)'|([A-Za-z_\\][\w.]*))!\$?\d+(?::\$?\d+)?")
"""A reference to a cell, range, column or row span of a named sheet (quoted or not)."""


def _defined_names(workbook: WorkbookPart) -> list[etree._Element]:
    holder = workbook.root.find(_M + "definedNames")
    return [] if holder is None else list(holder)


def read_marks(workbook: WorkbookPart) -> dict[str, str]:
    """Sheet name -> its mark, for the sheets that carry one."""
    sheets = workbook.sheets()
    marks = {}
    for d in _defined_names(workbook):
        local = d.get("localSheetId")
        if d.get("name", "").casefold() != MARK_NAME.casefold() or local is None or not local.isdigit():
            continue
        k = int(local)
        text = (d.text or "").strip()
        if k < len(sheets) and len(text) >= 2 and text[0] == text[-1] == '"':
            marks[sheets[k].name] = text[1:-1].replace('""', '"')
    return marks


def set_mark(workbook: WorkbookPart, sheet: SheetEntry, mark: str | None) -> None:
    """Store ``mark`` with ``sheet`` (None or empty: take its mark off)."""
    if not mark:
        workbook.set_local_name(MARK_NAME, sheet, None)
        return
    workbook.set_local_name(MARK_NAME, sheet, '"' + mark.replace('"', '""') + '"')
    for d in _defined_names(workbook):
        if d.get("name") == MARK_NAME and d.get("localSheetId") == str(sheet.index):
            d.set("hidden", "1")


def _refers_to(text: str, name: str) -> bool:
    key = name.casefold()
    for m in _REF.finditer(text):
        sheet = next(g for g in m.groups() if g is not None)
        if sheet.replace("''", "'").casefold() == key:
            return True
    return False


def remove_sheet(package: Package, workbook: WorkbookPart, name: str) -> bool:
    """Delete the worksheet ``name`` (compared without regard to case); False if the book has none."""
    from .render import _drop_calc_chain  # render calls this module: imported when used

    entry = workbook.sheet(name)
    if entry is None:
        return False
    if entry.part:
        dropped = package.drop_rels(entry.part, lambda r: False)
        package.remove(entry.part)
        package.remove_unreferenced(r.part for r in dropped if r.part)
        package.drop_rels(workbook.part, lambda r: r.part != entry.part)
    _drop_calc_chain(package, workbook.part, entry.sheet_id)
    holder = workbook.root.find(_M + "sheets")
    if holder is not None:
        holder.remove(holder.findall(_M + "sheet")[entry.index])
    names = workbook.root.find(_M + "definedNames")
    for d in _defined_names(workbook):
        local = d.get("localSheetId")
        if local is not None and local.isdigit():
            k = int(local)
            if k == entry.index:
                names.remove(d)  # type: ignore[union-attr]
                continue
            if k > entry.index:
                d.set("localSheetId", str(k - 1))
        if d.text and _refers_to(d.text, entry.name):
            d.text = "#REF!"
    if names is not None and not len(names):
        workbook.root.remove(names)
    left = len(workbook.sheets())
    for view in workbook.root.iter(_M + "workbookView"):
        for attr in ("activeTab", "firstSheet"):
            value = view.get(attr)
            if value is not None and value.isdigit():
                k = int(value)
                if k > entry.index or k >= left:
                    view.set(attr, str(max(0, min(k - 1 if k > entry.index else k, left - 1))))
    workbook.dirty = True
    return True


def sync_app_titles(package: Package, workbook: WorkbookPart, removed: set[str]) -> None:
    """docProps/app.xml's titles of the sheets (worksheets, chart sheets) as the book now has them, in tab order, and without
    the named ranges of the ``removed`` sheets (casefolded names). A package without the list (as
    openpyxl writes) is left as it is."""
    if _APP not in package:
        return
    root = package.xml(_APP)
    pairs = root.find(f"{{{_EP_NS}}}HeadingPairs/{{{_VT_NS}}}vector")
    titles = root.find(f"{{{_EP_NS}}}TitlesOfParts/{{{_VT_NS}}}vector")
    if pairs is None or titles is None:
        return
    variants = list(pairs)
    groups: list[tuple[etree._Element, list[str]]] = []  # (the count's element, the titles)
    entries = [t.text or "" for t in titles]
    at = 0
    for k in range(0, len(variants) - 1, 2):
        count = variants[k + 1].find(f"{{{_VT_NS}}}i4")
        if count is None or not (count.text or "").strip().isdigit():
            return  # a list this does not understand: leave it
        n = int(count.text or "0")
        groups.append((count, entries[at:at + n]))
        at += n
    kinds = _sheet_kinds(package, workbook)  # name -> relationship type, in tab order
    known = {t.casefold() for t in _original_sheet_names(package, workbook)} | removed | {n.casefold() for n in kinds}
    new_titles: list[str] = []
    for count, group in groups:
        if group and "!" not in "".join(group) and all(t.casefold() in known for t in group):
            # a group of sheets (worksheets, chart sheets): the book's sheets of that kind, as they are now
            kind = next((kinds[t] for t in group if t in kinds), None)
            group = [n for n, k in kinds.items() if k == kind] if kind is not None else []
        else:  # named ranges and the like: those of the sheets removed are gone
            group = [t for t in group if t.split("!")[0].strip("'").replace("''", "'").casefold() not in removed]
        count.text = str(len(group))
        new_titles += group
    if new_titles == entries:
        return
    for t in list(titles):
        titles.remove(t)
    for text in new_titles:
        etree.SubElement(titles, f"{{{_VT_NS}}}lpstr").text = text
    titles.set("size", str(len(new_titles)))
    package.set(_APP, serialize(root))


def _original_sheet_names(package: Package, workbook: WorkbookPart) -> list[str]:
    """The sheets of the workbook part as stored (before this render changed it)."""
    try:
        root = etree.fromstring(package.archive.read(workbook.part))
    except KeyError:
        return []
    return [s.get("name", "") for s in root.iter(_M + "sheet")]


def _sheet_kinds(package: Package, workbook: WorkbookPart) -> dict[str, str]:
    """Each sheet's relationship type (worksheet, chartsheet, ...), by name in tab order."""
    types = {r.part: r.type for r in package.rels(workbook.part) if r.part}
    return {s.name: types.get(s.part, "") for s in workbook.sheets()}
