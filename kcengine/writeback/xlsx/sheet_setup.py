"""A worksheet's set-up elements (tab colour, frozen panes, column widths, page set-up, print layout),
built once for a new sheet (:mod:`.sheet_xml`) and for an existing one (:mod:`.edit`).

Each builder returns lxml elements in the spreadsheetml namespace; :func:`place` puts an element
where CT_Worksheet's schema order wants it, replacing one of the same name.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from lxml import etree

from ..plan import PageSetup
from .package import MAIN_NS
from .workbook_xml import column_letter

_M = f"{{{MAIN_NS}}}"
WORKSHEET_ORDER = (
    "sheetPr", "dimension", "sheetViews", "sheetFormatPr", "cols", "sheetData", "sheetCalcPr", "sheetProtection",
    "protectedRanges", "scenarios", "autoFilter", "sortState", "dataConsolidate", "customSheetViews",
    "mergeCells", "phoneticPr", "conditionalFormatting", "dataValidations", "hyperlinks", "printOptions",
    "pageMargins", "pageSetup", "headerFooter", "rowBreaks", "colBreaks", "customProperties", "cellWatches",
    "ignoredErrors", "smartTags", "drawing", "legacyDrawing", "legacyDrawingHF", "drawingHF", "picture",
    "oleObjects", "controls", "webPublishItems", "tableParts", "extLst",
)
"""CT_Worksheet's children in the order the schema (and Excel) requires."""
_PAPER = {"Letter": "1", "A4": "9"}
FOOTER = "&CPage &P of &N"
"""The footer of every page set up here: page k of n, centred."""


def el(tag: str, attrs: Mapping[str, str] | None = None, *children: etree._Element) -> etree._Element:
    e = etree.Element(_M + tag, dict(attrs or {}))
    e.extend(children)
    return e


def place(root: etree._Element, element: etree._Element) -> None:
    """Put ``element`` into the worksheet ``root`` in schema order, replacing its namesake."""
    name = etree.QName(element).localname
    old = root.find(_M + name)
    if old is element:
        return
    if old is not None:
        old.addprevious(element)
        root.remove(old)
        return
    rank = WORKSHEET_ORDER.index(name)
    for child in root:
        local = etree.QName(child).localname if isinstance(child.tag, str) else ""
        if local in WORKSHEET_ORDER and WORKSHEET_ORDER.index(local) > rank:
            child.addprevious(element)
            return
    root.append(element)


def update_sheet_pr(sheet_pr: etree._Element | None, *, tab_color: str = "", fit_to_page: bool | None = None
                    ) -> etree._Element:
    """``sheet_pr`` (or a new ``<sheetPr>``) with the tab colour and the fit-to-page flag set."""
    pr = sheet_pr if sheet_pr is not None else el("sheetPr")
    if tab_color:
        color = el("tabColor", {"rgb": "FF" + tab_color.lstrip("#").upper()})
        old = pr.find(_M + "tabColor")
        if old is not None:
            pr.remove(old)
        pr.insert(0, color)  # CT_SheetPr: tabColor, outlinePr, pageSetUpPr
    if fit_to_page is not None:
        setup = pr.find(_M + "pageSetUpPr")
        if setup is None:
            setup = el("pageSetUpPr")
            pr.append(setup)
        setup.set("fitToPage", "1" if fit_to_page else "0")
    return pr


def pane_elements(freeze: tuple[int, int]) -> list[etree._Element]:
    """The frozen ``<pane>`` and its ``<selection>``: rows above and columns left of ``freeze`` stay in view."""
    row, col = freeze
    if row < 1 or col < 1:
        raise ValueError(f"frozen panes: the first unfrozen cell (row, col) is 1-based, got {freeze}")
    cell = f"{column_letter(col)}{row}"
    if row > 1 and col > 1:
        active = "bottomRight"
    elif row > 1:
        active = "bottomLeft"
    elif col > 1:
        active = "topRight"
    else:
        return []
    attrs = {}
    if col > 1:
        attrs["xSplit"] = str(col - 1)
    if row > 1:
        attrs["ySplit"] = str(row - 1)
    attrs.update(topLeftCell=cell, activePane=active, state="frozen")
    return [el("pane", attrs), el("selection", {"pane": active, "activeCell": cell, "sqref": cell})]


def set_frozen(sheet_view: etree._Element, freeze: tuple[int, int]) -> None:
    """Freeze ``sheet_view``'s panes at ``freeze``, dropping its old pane and selections."""
    for old in sheet_view.findall(_M + "pane") + sheet_view.findall(_M + "selection"):
        sheet_view.remove(old)
    for k, e in enumerate(pane_elements(freeze)):
        sheet_view.insert(k, e)  # CT_SheetView: pane, selection..., pivotSelection, extLst


def cols_element(widths: Mapping[int, float], existing: etree._Element | None = None) -> etree._Element:
    """``<cols>`` with ``widths`` (column -> characters) set, other columns of ``existing`` kept."""
    spans: dict[int, etree._Element] = {}
    if existing is not None:
        for c in existing.findall(_M + "col"):
            lo, hi = int(c.get("min", "1")), int(c.get("max", "1"))
            for k in range(lo, min(hi, lo + 16384) + 1):  # a span split per column where a width changes
                spans[k] = c
    for k, w in widths.items():
        if not 1 <= k <= 16384 or not w > 0:
            raise ValueError(f"column width: column {k} width {w}: expected a column 1..16384 and a width > 0")
    out = el("cols")
    keys = sorted(set(spans) | set(widths))
    for k in keys:
        if k in widths:
            # the width set, the rest of the user's column (hidden, style, outline level) kept
            attrs = dict(spans[k].attrib) if k in spans else {}
            attrs.update({"min": str(k), "max": str(k), "width": _num(widths[k]), "customWidth": "1"})
            out.append(el("col", attrs))
        else:
            c = etree.Element(_M + "col", dict(spans[k].attrib))
            c.set("min", str(k))
            c.set("max", str(k))
            out.append(c)
    return _merge_cols(out)


def _merge_cols(cols: etree._Element) -> etree._Element:
    """Adjacent ``<col>`` entries with the same attributes made one span."""
    merged = el("cols")
    for c in cols:
        prev = merged[-1] if len(merged) else None
        same = prev is not None and int(prev.get("max", "0")) + 1 == int(c.get("min", "0")) and {
            k: v for k, v in prev.attrib.items() if k not in ("min", "max")} == {
            k: v for k, v in c.attrib.items() if k not in ("min", "max")}
        if same and prev is not None:
            prev.set("max", c.get("max", "0"))
        else:
            merged.append(c)
    return merged


def _num(x: float) -> str:
    return repr(float(x)).removesuffix(".0")


def header_text(text: str) -> str:
    """Text as a header/footer section shows it literally ('&' is the code character)."""
    return text.replace("&", "&&")


def page_elements(page: PageSetup, row_breaks: Sequence[int] = ()) -> list[etree._Element]:
    """``<pageMargins>``, ``<pageSetup>``, ``<headerFooter>`` (and ``<rowBreaks>``) for ``page``."""
    if page.fit_width < 0 or page.fit_height < 0:
        raise ValueError(f"page set-up: fit_width/fit_height pages >= 0, got {page.fit_width}/{page.fit_height}")
    if page.paper not in _PAPER:
        raise ValueError(f"page set-up: paper {page.paper!r}; expected one of {', '.join(_PAPER)}")
    out = [
        el("pageMargins", {"left": "0.5", "right": "0.5", "top": "0.75", "bottom": "0.75", "header": "0.3",
                           "footer": "0.3"}),
        el("pageSetup", {"paperSize": _PAPER[page.paper], "orientation": "landscape" if page.landscape else "portrait",
                         "fitToWidth": str(page.fit_width), "fitToHeight": str(page.fit_height)}),
    ]
    hf = el("headerFooter")
    if len("&C" + header_text(page.header_text)) > 255:
        raise ValueError(f"page set-up: a header text of at most 253 characters (Excel's limit), "
                         f"got {len(page.header_text)}")
    if page.header_text:
        head = el("oddHeader")
        head.text = "&C" + header_text(page.header_text)
        hf.append(head)
    foot = el("oddFooter")
    foot.text = FOOTER
    hf.append(foot)
    out.append(hf)
    if row_breaks:
        out.append(row_breaks_element(row_breaks))
    return out


def row_breaks_element(rows: Sequence[int]) -> etree._Element:
    """Manual page breaks after each of ``rows``."""
    unique = sorted(set(rows))
    if any(r < 1 for r in unique):
        raise ValueError(f"row breaks: rows >= 1, got {unique}")
    out = el("rowBreaks", {"count": str(len(unique)), "manualBreakCount": str(len(unique))})
    for r in unique:
        out.append(el("brk", {"id": str(r), "max": "16383", "man": "1"}))
    return out
