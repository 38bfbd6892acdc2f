"""The workbook part (xl/workbook.xml): its sheets, their parts, and the print titles' defined names."""

from __future__ import annotations

from dataclasses import dataclass

from lxml import etree

from ...spec.workbook import _column_letter as column_letter  # one place for the letters of a column
from ...spec.workbook import _column_number as column_number
from .package import CT_WORKSHEET, MAIN_NS, REL_NS, REL_WORKSHEET, Package, serialize

_M = f"{{{MAIN_NS}}}"
_RID = f"{{{REL_NS}}}id"
# CT_Workbook's children in schema order: a new <definedNames> goes before the first that follows it
_AFTER_DEFINED_NAMES = ("calcPr", "oleSize", "customWorkbookViews", "pivotCaches", "smartTagPr", "smartTagTypes",
                        "webPublishing", "fileRecoveryPr", "webPublishObjects", "extLst")


__all__ = ["SheetEntry", "WorkbookPart", "column_letter", "column_number", "quote_sheet"]


@dataclass(frozen=True)
class SheetEntry:
    """A sheet of the book: its name, position (0-based, what localSheetId counts), sheetId and part."""

    name: str
    index: int
    sheet_id: int
    part: str


def quote_sheet(name: str) -> str:
    """A sheet name as a formula reference writes it: 'T4.1' (always quoted, quotes doubled)."""
    return "'" + name.replace("'", "''") + "'"


class WorkbookPart:
    """xl/workbook.xml of a package, parsed once and written back when changed."""

    def __init__(self, package: Package) -> None:
        self.package = package
        self.part = next((r.part for r in package.rels("") if r.type.endswith("/officeDocument") and r.part),
                         "xl/workbook.xml")
        if self.part not in package:
            raise ValueError(f"no workbook part ({self.part})")
        self.root = package.xml(self.part)
        if self.root.tag != _M + "workbook":  # e.g. Strict OOXML, whose namespaces differ
            raise ValueError(f"{self.part}: a transitional SpreadsheetML workbook, got the element {self.root.tag}")
        self.dirty = False
        self._rels = {r.rid: r for r in package.rels(self.part)}

    @property
    def date1904(self) -> bool:
        pr = self.root.find(_M + "workbookPr")
        return pr is not None and pr.get("date1904", "0") in ("1", "true")

    def sheets(self) -> list[SheetEntry]:
        """The sheets in tab order (chart sheets and dialog sheets too: they count for localSheetId)."""
        out = []
        holder = self.root.find(_M + "sheets")
        for k, s in enumerate([] if holder is None else holder.findall(_M + "sheet")):
            rel = self._rels.get(s.get(_RID, ""))
            out.append(SheetEntry(s.get("name", ""), k, int(s.get("sheetId", "0")), rel.part if rel and rel.part else ""))
        return out

    def sheet(self, name: str) -> SheetEntry | None:
        """The sheet of that name (Excel compares names ignoring case), or None."""
        folded = name.casefold()
        return next((s for s in self.sheets() if s.name.casefold() == folded), None)

    def add_sheet(self, name: str) -> SheetEntry:
        """A new, empty worksheet after the others: its part, relationship, content type and entry."""
        part, _ = self.package.unused_name("xl/worksheets/sheet{}.xml")
        self.package.set(part, b"", CT_WORKSHEET)
        rid = self.package.add_rel(self.part, REL_WORKSHEET, part)
        self._rels = {r.rid: r for r in self.package.rels(self.part)}
        holder = self.root.find(_M + "sheets")
        if holder is None:
            raise ValueError(f"{self.part}: no <sheets> element")
        sheet_id = max((s.sheet_id for s in self.sheets()), default=0) + 1
        etree.SubElement(holder, _M + "sheet", {"name": name, "sheetId": str(sheet_id), _RID: rid})
        self.dirty = True
        return SheetEntry(name, len(holder) - 1, sheet_id, part)

    def rename(self, sheet: SheetEntry, name: str) -> None:
        """Give ``sheet`` another name (a change of case: Excel's names ignore case)."""
        holder = self.root.find(_M + "sheets")
        element = None if holder is None else holder.findall(_M + "sheet")[sheet.index]
        if element is not None:
            element.set("name", name)
            self.dirty = True

    def set_local_name(self, name: str, sheet: SheetEntry, text: str | None) -> None:
        """Set (or with ``text`` None remove) the defined name ``name`` local to ``sheet``."""
        holder = self.root.find(_M + "definedNames")
        for d in [] if holder is None else list(holder):
            if d.get("name", "").casefold() == name.casefold() and d.get("localSheetId") == str(sheet.index):
                holder.remove(d)
                self.dirty = True
        if text is None:
            return
        if holder is None:
            holder = etree.Element(_M + "definedNames")
            after = next((c for c in self.root if etree.QName(c).localname in _AFTER_DEFINED_NAMES), None)
            if after is None:
                self.root.append(holder)
            else:
                after.addprevious(holder)
        d = etree.SubElement(holder, _M + "definedName", name=name, localSheetId=str(sheet.index))
        d.text = text
        self.dirty = True

    def set_print_titles(self, sheet: SheetEntry, rows: tuple[int, int] | None, cols: tuple[int, int] | None) -> None:
        """The rows and columns repeated on every printed page, as ``_xlnm.Print_Titles``."""
        q = quote_sheet(sheet.name)
        parts = []
        if cols is not None:
            parts.append(f"{q}!${column_letter(cols[0])}:${column_letter(cols[1])}")
        if rows is not None:
            parts.append(f"{q}!${rows[0]}:${rows[1]}")
        self.set_local_name("_xlnm.Print_Titles", sheet, ",".join(parts) if parts else None)

    def save(self) -> None:
        if self.dirty:
            self.package.set(self.part, serialize(self.root))
            self.dirty = False
