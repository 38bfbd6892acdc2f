"""The few cell formats of :data:`plan.Style` appended to xl/styles.xml, the book's own kept as they are.

Every existing font, fill, border, number format and cell format keeps its index (the user's cells
name them by index); ours are added after them, once per (style, number format) used.
"""

from __future__ import annotations

import copy

from lxml import etree

from ..plan import Style
from .package import MAIN_NS, REL_STYLES, Package, serialize

_M = f"{{{MAIN_NS}}}"
DATE_FORMAT = "yyyy-mm-dd hh:mm:ss"
"""How a time stamp (a datetime cell) shows."""

# style -> (font changes, fill RGB, bottom border)
_LOOKS: dict[str, tuple[dict[str, str], str, bool]] = {
    "header": ({"b": ""}, "", True),
    "unit": ({"i": ""}, "", False),
    "title": ({"b": "", "sz": "14"}, "", False),
    "ok": ({}, "C6EFCE", False),
    "failed": ({}, "FFC7CE", False),
    "running": ({}, "FFEB9C", False),
    "note": ({"i": "", "color": "808080"}, "", False),
    "link": ({"u": "single", "color": "0563C1"}, "", False),
}
_FONT_ORDER = ("b", "i", "strike", "condense", "extend", "outline", "shadow", "u", "vertAlign", "sz", "color",
               "name", "family", "charset", "scheme")
_BUILTIN_FORMATS = {"General": 0, "0": 1, "0.00": 2, "#,##0": 3, "#,##0.00": 4, "0%": 9, "0.00%": 10,
                    "0.00E+00": 11, "yyyy-mm-dd": 14, "h:mm": 20, "h:mm:ss": 21, "@": 49}
# CT_Stylesheet's children in schema order (for a collection the book does not have yet)
_ORDER = ("numFmts", "fonts", "fills", "borders", "cellStyleXfs", "cellXfs", "cellStyles", "dxfs",
          "tableStyles", "colors", "extLst")


class Styles:
    """The styles part of a book; :meth:`xf` gives the cell-format index of a look, adding it once."""

    def __init__(self, package: Package, workbook_part: str) -> None:
        self.package = package
        self.part = next((r.part for r in package.rels(workbook_part) if r.type == REL_STYLES and r.part),
                         "xl/styles.xml")
        self._root: etree._Element | None = None
        self._cache: dict[tuple[str, str], int] = {}
        self._dirty = False

    @property
    def root(self) -> etree._Element:
        if self._root is None:
            if self.part not in self.package:
                raise KeyError(f"the book has no styles part ({self.part})")
            self._root = self.package.xml(self.part)
        return self._root

    def _collection(self, tag: str) -> etree._Element:
        found = self.root.find(_M + tag)
        if found is not None:
            return found
        element = etree.Element(_M + tag, count="0")
        later = _ORDER[_ORDER.index(tag) + 1:]
        after = next((c for c in self.root if etree.QName(c).localname in later), None)
        if after is None:
            self.root.append(element)
        else:
            after.addprevious(element)
        return element

    def _append(self, tag: str, item: etree._Element) -> int:
        """The index of ``item`` in the collection ``tag``: of an equal one already there (a run after
        a run adds nothing), else of ``item`` appended."""
        holder = self._collection(tag)
        text = _canonical(item)
        for k, existing in enumerate(holder):
            if _canonical(existing) == text:
                return k
        holder.append(item)
        holder.set("count", str(len(holder)))
        self._dirty = True
        return len(holder) - 1

    def _number_format(self, code: str) -> int:
        if code in _BUILTIN_FORMATS:
            return _BUILTIN_FORMATS[code]
        holder = self._collection("numFmts")
        for f in holder:
            if f.get("formatCode") == code:
                return int(f.get("numFmtId", "0"))
        used = [int(f.get("numFmtId", "0")) for f in holder]
        fmt_id = max([163, *used]) + 1  # custom formats start at 164
        self._append("numFmts", etree.Element(_M + "numFmt", numFmtId=str(fmt_id), formatCode=code))
        return fmt_id

    def _font(self, changes: dict[str, str]) -> int:
        fonts = self._collection("fonts")
        base = copy.deepcopy(fonts[0]) if len(fonts) else etree.Element(_M + "font")
        values: dict[str, etree._Element] = {etree.QName(c).localname: c for c in base}
        for key, value in changes.items():
            e = etree.Element(_M + key)
            if key == "sz":
                e.set("val", value)
            elif key == "color":
                e.set("rgb", "FF" + value)
            elif key == "u":
                e.set("val", value)
            values[key] = e
        font = etree.Element(_M + "font")
        for key in _FONT_ORDER:
            if key in values:
                font.append(values[key])
        return self._append("fonts", font)

    def _fill(self, rgb: str) -> int:
        fill = etree.Element(_M + "fill")
        pattern = etree.SubElement(fill, _M + "patternFill", patternType="solid")
        etree.SubElement(pattern, _M + "fgColor", rgb="FF" + rgb)
        etree.SubElement(pattern, _M + "bgColor", indexed="64")
        return self._append("fills", fill)

    def _bottom_border(self) -> int:
        border = etree.Element(_M + "border")
        for side in ("left", "right", "top", "bottom", "diagonal"):
            e = etree.SubElement(border, _M + side)
            if side == "bottom":
                e.set("style", "thin")
                etree.SubElement(e, _M + "color", auto="1")
        return self._append("borders", border)

    def xf(self, style: Style | str = "", number_format: str = "") -> int:
        """The index of the cell format for ``style`` with ``number_format`` (0 for neither)."""
        key = (style, number_format)
        if key == ("", ""):
            return 0
        if key in self._cache:
            return self._cache[key]
        if style and style not in _LOOKS:
            raise ValueError(f"unknown cell style {style!r}; expected one of {', '.join(_LOOKS)}")
        font_changes, fill_rgb, border = _LOOKS.get(style, ({}, "", False))
        xfs = self._collection("cellXfs")
        base = xfs[0] if len(xfs) else None
        attrs = {"numFmtId": "0", "fontId": "0", "fillId": "0", "borderId": "0", "xfId": "0"}
        if base is not None:
            attrs.update({k: base.get(k, v) for k, v in attrs.items()})
        if number_format:
            attrs["numFmtId"] = str(self._number_format(number_format))
            attrs["applyNumberFormat"] = "1"
        if font_changes:
            attrs["fontId"] = str(self._font(font_changes))
            attrs["applyFont"] = "1"
        if fill_rgb:
            attrs["fillId"] = str(self._fill(fill_rgb))
            attrs["applyFill"] = "1"
        if border:
            attrs["borderId"] = str(self._bottom_border())
            attrs["applyBorder"] = "1"
        index = self._append("cellXfs", etree.Element(_M + "xf", attrs))
        self._cache[key] = index
        return index

    def save(self) -> None:
        if self._dirty and self._root is not None:
            self.package.set(self.part, serialize(self._root))
            self._dirty = False


def _canonical(element: etree._Element) -> bytes:
    """An element's content for comparison: its tag, attributes (sorted) and children, in order."""
    attrs = b"".join(f" {k}={v!r}".encode() for k, v in sorted(element.attrib.items()))
    return b"<" + str(element.tag).encode() + attrs + b">" + b"".join(_canonical(c) for c in element) + b"</>"
