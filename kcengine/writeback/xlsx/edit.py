"""Changes to an EXISTING worksheet part (the Tests sheet): cell values, page set-up, column widths and
frozen panes, made with lxml on its tree so that everything else in it stays as it was (formats,
formulas, data validation, conditional formats, comments' anchors, extensions)."""

from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Mapping, Sequence

from lxml import etree

from ..plan import CellUpdate, PageSetup
from .cell_text import encode, excel_serial
from .package import MAIN_NS, Package, serialize
from .sheet_setup import cols_element, el, page_elements, place, set_frozen, update_sheet_pr
from .styles import DATE_FORMAT, Styles
from .workbook_xml import column_letter, column_number

_M = f"{{{MAIN_NS}}}"
_REF = re.compile(r"([A-Z]+)([0-9]+)$")
_RANGE = re.compile(r"([A-Z]+)([0-9]+)(?::([A-Z]+)([0-9]+))?$")


class SheetEditor:
    """One existing worksheet part, parsed once, edited, and written back by :meth:`save`."""

    def __init__(self, package: Package, part: str, name: str, styles: Styles, date1904: bool) -> None:
        self.package, self.part, self.name = package, part, name
        self.styles, self.date1904 = styles, date1904
        self.root = package.xml(part)
        data = self.root.find(_M + "sheetData")
        if data is None:
            data = el("sheetData")
            place(self.root, data)
        self.data = data
        self._rows: dict[int, etree._Element] | None = None

    # ------------------------------------------------------------------------------------------- cells
    def _index(self) -> dict[int, etree._Element]:
        """Row number -> <row>, giving every row and cell its reference where the file left it out."""
        if self._rows is None:
            rows = {}
            r = 0
            for row in self.data.iterfind(_M + "row"):
                r = int(row.get("r", r + 1))
                row.set("r", str(r))
                col = 0
                for c in row.iterfind(_M + "c"):
                    ref = c.get("r")
                    if ref is None:
                        col += 1
                        c.set("r", f"{column_letter(col)}{r}")
                    else:
                        found = _REF.match(ref)
                        if found is None:
                            raise ValueError(f"sheet {self.name!r} row {r}: cell reference {ref!r} is not a cell")
                        col = column_number(found.group(1))
                rows[r] = row
            self._rows = rows
        return self._rows

    def _cell(self, r: int, c: int) -> etree._Element:
        rows = self._index()
        row = rows.get(r)
        if row is None:
            row = el("row", {"r": str(r)})
            later = next((rows[k] for k in sorted(rows) if k > r), None)
            if later is None:
                self.data.append(row)
            else:
                later.addprevious(row)
            rows[r] = row
        ref = f"{column_letter(c)}{r}"
        after = None
        for cell in row.iterfind(_M + "c"):
            k = column_number(_REF.match(cell.get("r", "A1")).group(1))  # type: ignore[union-attr]
            if k == c:
                return cell
            if k > c:
                after = cell
                break
        cell = el("c", {"r": ref})
        if after is None:
            # after the last cell, before any <extLst> of the row
            ext = row.find(_M + "extLst")
            if ext is None:
                row.append(cell)
            else:
                ext.addprevious(cell)
        else:
            after.addprevious(cell)
        spans = row.get("spans")
        if spans and ":" in spans:  # a hint of the row's columns: widened to cover the new cell
            lo, hi = (int(x) for x in spans.split(":", 1))
            row.set("spans", f"{min(lo, c)}:{max(hi, c)}")
        return cell

    def set_cell(self, update: CellUpdate) -> None:
        """Set one cell's value (and look, when ``update.style`` names one; otherwise its format stays)."""
        if update.row < 1 or update.col < 1 or update.row > 1048576 or update.col > 16384:
            raise ValueError(f"sheet {self.name!r}: cell (row {update.row}, column {update.col}) is outside the sheet")
        cell = self._cell(update.row, update.col)
        f = cell.find(_M + "f")
        if f is not None and f.get("t") == "shared" and f.get("ref"):
            raise ValueError(f"sheet {self.name!r} cell {cell.get('r')}: holds the master of a shared formula "
                             f"({f.get('ref')}); a result would break the formulas that share it")
        try:
            enc = encode(update.value)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"sheet {self.name!r} cell {cell.get('r')}: {exc}") from None
        fmt = ""
        if enc is not None and enc[0] == "d!" and isinstance(update.value, (_dt.datetime, _dt.date)):
            enc = ("", f"<v>{excel_serial(update.value, self.date1904)!r}</v>")
            fmt = DATE_FORMAT
        for child in list(cell):
            if etree.QName(child).localname in ("f", "v", "is"):
                cell.remove(child)
        cell.attrib.pop("t", None)
        if update.style or fmt:
            xf = self.styles.xf(update.style, fmt)
            if xf:
                cell.set("s", str(xf))
            else:
                cell.attrib.pop("s", None)
        if enc is None:
            return
        if enc[0]:
            cell.set("t", enc[0])
        inner = etree.fromstring(f'<x xmlns="{MAIN_NS}">{enc[1]}</x>')
        ext = cell.find(_M + "extLst")
        for child in list(inner):
            if ext is None:
                cell.append(child)
            else:
                ext.addprevious(child)
        self._grow_dimension(update.row, update.col)

    def _grow_dimension(self, r: int, c: int) -> None:
        dim = self.root.find(_M + "dimension")
        if dim is None:
            return
        found = _RANGE.match(dim.get("ref", "A1"))
        if found is None:
            return
        c0, r0 = column_number(found.group(1)), int(found.group(2))
        c1 = column_number(found.group(3)) if found.group(3) else c0
        r1 = int(found.group(4)) if found.group(4) else r0
        lo_c, lo_r, hi_c, hi_r = min(c0, c), min(r0, r), max(c1, c), max(r1, r)
        dim.set("ref", f"{column_letter(lo_c)}{lo_r}:{column_letter(hi_c)}{hi_r}")

    # ---------------------------------------------------------------------------------- sheet set-up
    def set_page(self, page: PageSetup) -> None:
        """Landscape/portrait, fit to pages, paper, header and footer; the margins stay if it has them."""
        pr = update_sheet_pr(self.root.find(_M + "sheetPr"), fit_to_page=bool(page.fit_width or page.fit_height))
        place(self.root, pr)
        margins, setup, hf, *_ = page_elements(page)
        if self.root.find(_M + "pageMargins") is None:
            place(self.root, margins)
        old = self.root.find(_M + "pageSetup")
        if old is not None:  # keeps its printer settings (r:id) and other attributes
            for key in ("scale",):
                old.attrib.pop(key, None)
            for key, value in setup.attrib.items():
                old.set(key, value)
        else:
            place(self.root, setup)
        place(self.root, hf)

    def set_widths(self, widths: Mapping[int, float]) -> None:
        place(self.root, cols_element(widths, self.root.find(_M + "cols")))

    def set_freeze(self, freeze: tuple[int, int]) -> None:
        views = self.root.find(_M + "sheetViews")
        if views is None:
            views = el("sheetViews")
            place(self.root, views)
        view = views.find(_M + "sheetView")
        if view is None:
            view = el("sheetView", {"workbookViewId": "0"})
            views.insert(0, view)
        set_frozen(view, freeze)

    def save(self) -> None:
        self.package.set(self.part, serialize(self.root))


def edit_sheet(editor: SheetEditor, cells: Sequence[CellUpdate], page: PageSetup | None,
               widths: Mapping[int, float] | None, freeze: tuple[int, int] | None) -> None:
    """Apply to one sheet, in the plan's order: cells, then page set-up, widths and panes."""
    for update in cells:
        editor.set_cell(update)
    if page is not None:
        editor.set_page(page)
    if widths:
        editor.set_widths(widths)
    if freeze is not None:
        editor.set_freeze(freeze)
    editor.save()
