"""A :class:`plan.BookUpdate` rendered into a :class:`Package`: sheets added or replaced in place, cells
and set-up of existing sheets edited, styles and defined names kept right. Nothing is written to
disk here (:mod:`.book` does that)."""

from __future__ import annotations

import logging
import re
from collections import defaultdict
from collections.abc import Mapping, Sequence

from ...errors import KcrigError
from ..plan import BookUpdate, SheetSpec
from .ahead import RenderedRows
from .edit import SheetEditor, edit_sheet
from .package import CT_WORKSHEET, MAIN_NS, REL_CALC_CHAIN, REL_DRAWING, REL_WORKSHEET, Package, serialize
from .remove import remove_sheet, set_mark, sync_app_titles
from .sheet_xml import worksheet_xml
from .styles import Styles
from .workbook_xml import SheetEntry, WorkbookPart

_log = logging.getLogger("kcengine.writeback.xlsx")
_M = f"{{{MAIN_NS}}}"
_BAD_NAME = re.compile(r"[\[\]:*?/\\]")


class UpdateError(ValueError):
    """An update the book cannot take: ``where`` (sheet or cell) and what was expected and got."""

    def __init__(self, where: str, expected: str, got: str) -> None:
        super().__init__(f"{where}: expected {expected}, got {got}")
        self.where, self.expected, self.got = where, expected, got


def check_sheet_name(name: str) -> None:
    """Excel's rules for a sheet name (1-31 characters, none of []:*?/\\, not starting or ending with ')."""
    if not name or len(name) > 31 or _BAD_NAME.search(name) or name[0] == "'" or name[-1] == "'":
        raise UpdateError(f"sheet {name!r}", "a sheet name of 1-31 characters without []:*?/\\ and not "
                          "starting or ending with an apostrophe", repr(name))
    if name.casefold() == "history":
        raise UpdateError(f"sheet {name!r}", "a name other than 'History' (Excel reserves it)", repr(name))


def _max_number(package: Package, pattern: str) -> int:
    rx = re.compile(pattern)
    return max((int(m.group(1)) for n in package.names() if (m := rx.fullmatch(n))), default=0)


def _drop_calc_chain(package: Package, workbook_part: str, sheet_id: int) -> None:
    """Leave out the calculation chain's entries of a replaced sheet (Excel rebuilds the chain)."""
    for rel in package.rels(workbook_part):
        if rel.type != REL_CALC_CHAIN or rel.part is None or rel.part not in package:
            continue
        root = package.xml(rel.part)
        current = "1"  # an entry without i is on the sheet of the entry before it (the first: sheet 1)
        for c in list(root):
            current = c.get("i", current)
            c.set("i", current)
            if current == str(sheet_id):
                root.remove(c)
        if len(root):
            package.set(rel.part, serialize(root))
        else:
            package.remove(rel.part)
            package.drop_rels(workbook_part, lambda r, p=rel.part: r.part != p)


class Renderer:
    """Renders updates into one package; :meth:`finish` writes the workbook and styles parts."""

    def __init__(self, package: Package, *, all_refs: bool = False, rendered: Mapping[str, RenderedRows] | None = None,
                 first_formats: Sequence[str] = ()) -> None:
        """``rendered``: sheet name -> its rows rendered ahead (:mod:`.ahead`); ``first_formats``: number
        formats whose cell formats are added first, in this order (so that they get the indices the
        rows rendered ahead were given: :meth:`XlsxBook.render_ahead`)."""
        self.package = package
        self.all_refs = all_refs
        self.rendered = rendered or {}
        self.workbook = WorkbookPart(package)
        self.styles = Styles(package, self.workbook.part)
        self.removed: set[str] = set()
        """The sheets removed (casefolded names), for docProps/app.xml."""
        for fmt in first_formats:
            self.styles.xf("", fmt)

    def _replace(self, entry: SheetEntry) -> None:
        rel = next((r for r in self.package.rels(self.workbook.part) if r.part == entry.part), None)
        if rel is None or rel.type != REL_WORKSHEET:
            raise UpdateError(f"sheet {entry.name!r}", "a worksheet to replace", "a chart sheet or another kind of sheet")
        dropped = self.package.drop_rels(entry.part, lambda r: False)
        self.package.remove_unreferenced(r.part for r in dropped if r.part)
        _drop_calc_chain(self.package, self.workbook.part, entry.sheet_id)
        self.workbook.set_local_name("_xlnm.Print_Area", entry, None)

    def _drawing(self, spec: SheetSpec, sheet_part: str) -> str | None:
        if not spec.charts and not spec.pictures:
            return None
        try:
            from .drawing import build_drawing
        except ImportError:
            _log.warning("sheet %r: charts and pictures left out (kcengine.writeback.xlsx.drawing is missing)",
                         spec.name)
            return None
        parts = build_drawing(
            spec,
            drawing_no=_max_number(self.package, r"xl/drawings/drawing(\d+)\.xml") + 1,
            chart_no=_max_number(self.package, r"xl/charts/chart(\d+)\.xml") + 1,
            image_no=_max_number(self.package, r"xl/media/image(\d+)\.\w+") + 1,
        )
        for part in parts.parts:
            self.package.set(part.name, part.data, part.content_type or None)
        for ext, content_type in parts.defaults.items():
            self.package.set_default(ext, content_type)
        return self.package.add_rel(sheet_part, REL_DRAWING, parts.drawing_part)

    def sheet(self, spec: SheetSpec) -> SheetEntry:
        """Write ``spec`` as a whole sheet: in place of its namesake (same position and part), else last."""
        check_sheet_name(spec.name)
        entry = self.workbook.sheet(spec.name)
        if entry is not None:
            self._replace(entry)
            if entry.name != spec.name:
                self.workbook.rename(entry, spec.name)
                entry = self.workbook.sheet(spec.name) or entry
        else:
            entry = self.workbook.add_sheet(spec.name)
        rid = self._drawing(spec, entry.part)
        self.package.set_stream(entry.part, worksheet_xml(spec, self.styles, date1904=self.workbook.date1904,
                                                          drawing_rid=rid, all_refs=self.all_refs,
                                                          rendered=self.rendered.get(spec.name)), CT_WORKSHEET)
        page = spec.page
        self.workbook.set_print_titles(entry, page.title_rows if page else None, page.title_cols if page else None)
        set_mark(self.workbook, entry, spec.mark)
        return entry

    def update(self, update: BookUpdate) -> None:
        """Render ``update``: removed sheets first, then sheets, then cells, then the set-up of existing sheets."""
        for name in update.removed:
            if remove_sheet(self.package, self.workbook, name):
                self.removed.add(name.casefold())
        for spec in update.sheets:
            try:
                self.sheet(spec)
            except (UpdateError, KcrigError):
                raise
            except (ValueError, TypeError) as exc:  # a block, link or set-up the sheet cannot take
                raise UpdateError(f"sheet {spec.name!r}", "cells, numbers and set-up an .xlsx sheet can hold",
                                  str(exc)) from None
        cells = defaultdict(list)
        for c in update.cells:
            cells[c.sheet].append(c)
        names = set(cells) | set(update.page_setups) | set(update.column_widths) | set(update.freeze)
        for name in sorted(names):
            entry = self.workbook.sheet(name)
            if entry is None or not entry.part:
                raise UpdateError(f"sheet {name!r}", "an existing worksheet",
                                  "no such sheet; sheets " + ", ".join(repr(s.name) for s in self.workbook.sheets()))
            editor = SheetEditor(self.package, entry.part, entry.name, self.styles, self.workbook.date1904)
            try:
                edit_sheet(editor, cells.get(name, []), update.page_setups.get(name),
                           update.column_widths.get(name), update.freeze.get(name))
            except (ValueError, TypeError) as exc:
                raise UpdateError(f"sheet {name!r}", "cells and set-up the sheet can take", str(exc)) from None
            page = update.page_setups.get(name)
            if page is not None and (page.title_rows or page.title_cols):
                self.workbook.set_print_titles(entry, page.title_rows, page.title_cols)

    def finish(self) -> None:
        self.styles.save()
        sync_app_titles(self.package, self.workbook, self.removed)
        self.workbook.save()

