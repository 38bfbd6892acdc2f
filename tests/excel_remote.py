"""Test helpers for the Excel adapter: xlwings' remote-engine book and a player of its actions.

xlwings' remote engine (``xw.Book(json=...)``) takes the book as an Excel client sends it (the
JSON of xlwings' VBA client, ``xlwings/addin/Remote.bas``: names, and per sheet its values from A1)
and answers with the actions Excel would perform (``book.json()["actions"]``). :class:`ActionPlayer`
performs them on a grid of cells per sheet, the way Excel does, written here from the action
format (``xlwings/js/xlwings.ts``, the client's callbacks) and not from the adapter's code: so a test
can check what Excel would end up showing. The remote engine is licensed for noncommercial use
only; the tests set ``XLWINGS_LICENSE_KEY=noncommercial`` for themselves (the shipped add-in uses
only xlwings' BSD core through COM and never sets a key).
"""

from __future__ import annotations

import copy
import datetime as dt
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import pytest

_ISO = re.compile(r"^\d{4}-\d{2}-\d{2}( \d{2}:\d{2}:\d{2})?$")
"""A date as the remote engine writes it (Excel takes such a text as a date)."""
_CLIENT_DATE = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d+)?Z$")
"""A date cell as the client sends it."""


def remote_xlwings(monkeypatch: pytest.MonkeyPatch) -> Any:
    """xlwings with its remote engine, the licence key set for this test only."""
    monkeypatch.setenv("XLWINGS_LICENSE_KEY", "noncommercial")
    import xlwings as xw

    if "remote" not in [engine.name for engine in xw.engines]:
        # xlwings was imported before the key was set (by another test): register the engine as
        # xlwings' own __init__ does when the key is there
        from xlwings.pro import _xlremote

        xw.engines.add(xw.main.Engine(impl=_xlremote.engine))
    return xw


def _json_value(value: Any) -> Any:
    if isinstance(value, dt.datetime):
        return value.isoformat(timespec="milliseconds") + "Z"  # as the client sends a date cell
    return value


def book_json(
    sheets: Mapping[str, Sequence[Sequence[Any]]],
    *,
    name: str = "KC_TestSpec.xlsx",
    active: str | None = None,
    selection: str | None = None,
    version: str,
) -> dict[str, Any]:
    """The JSON xlwings' VBA client sends for a book of these sheets (values from A1, row by row)."""
    names = list(sheets)
    payload_sheets = []
    for sheet_name, rows in sheets.items():
        width = max((len(r) for r in rows), default=0)
        values = [[_json_value(v) for v in r] + [None] * (width - len(r)) for r in rows] or [[]]
        payload_sheets.append({"name": sheet_name, "values": values, "pictures": [], "tables": []})
    return {
        "client": "VBA",
        "version": version,
        "book": {
            "name": name,
            "active_sheet_index": names.index(active) if active else 0,
            "selection": selection,
        },
        "names": [],
        "sheets": payload_sheets,
    }


@dataclass
class PlayedSheet:
    """One sheet as Excel shows it after the actions: cells and what was set on them."""

    name: str
    cells: dict[tuple[int, int], Any] = field(default_factory=dict)
    visible: bool = True
    fonts: dict[tuple[int, int], dict[str, Any]] = field(default_factory=dict)
    fills: dict[tuple[int, int], str] = field(default_factory=dict)
    borders: dict[tuple[int, int], dict[str, Any]] = field(default_factory=dict)
    number_formats: dict[tuple[int, int], str] = field(default_factory=dict)
    column_widths: dict[int, float] = field(default_factory=dict)
    hyperlinks: dict[tuple[int, int], tuple[str, str]] = field(default_factory=dict)
    freeze: str | None = None
    charts: list[dict[str, Any]] = field(default_factory=list)
    pictures: list[dict[str, Any]] = field(default_factory=list)
    names: dict[str, str] = field(default_factory=dict)
    """The sheet's own defined names: name -> what it refers to (Excel copies them with the sheet)."""

    def grid(self) -> dict[tuple[int, int], Any]:
        """The non-empty cells."""
        return {k: v for k, v in self.cells.items() if v is not None}


def _excel_value(value: Any) -> Any:
    """What a cell holds after setValues: "" is an empty cell, a date text becomes a date."""
    if value == "" or value is None:
        return None
    if isinstance(value, str) and _ISO.match(value):
        return dt.datetime.fromisoformat(value)
    return value


def _a1(address: str) -> tuple[int, int]:
    match = re.fullmatch(r"\$?([A-Z]+)\$?(\d+)", address.split("!")[-1])
    assert match, address
    col = 0
    for ch in match.group(1):
        col = col * 26 + ord(ch) - 64
    return int(match.group(2)), col


def _a1_span(address: str) -> tuple[tuple[int, int], tuple[int, int]]:
    parts = address.split("!")[-1].split(":")
    return _a1(parts[0]), _a1(parts[-1])


class ActionPlayer:
    """Performs the remote engine's actions on the book the JSON described."""

    def __init__(self, payload: Mapping[str, Any]) -> None:
        self.sheets: list[PlayedSheet] = []
        for sheet in payload["sheets"]:
            played = PlayedSheet(sheet["name"])
            for i, row in enumerate(sheet["values"]):
                for j, v in enumerate(row):
                    if isinstance(v, str) and _CLIENT_DATE.match(v):
                        played.cells[(i + 1, j + 1)] = dt.datetime.fromisoformat(v[:-1])
                    elif v not in ("", None):
                        played.cells[(i + 1, j + 1)] = v
            self.sheets.append(played)
        self.active = payload["book"]["active_sheet_index"]
        self.alerts: list[tuple[str, str, str]] = []
        self.selected: tuple[str, str] | None = None

    def sheet(self, name: str) -> PlayedSheet:
        for s in self.sheets:
            if s.name == name:
                return s
        raise KeyError(f"no sheet {name!r}; sheets: {[s.name for s in self.sheets]}")

    def names(self) -> list[str]:
        return [s.name for s in self.sheets]

    def play(self, actions: Sequence[Mapping[str, Any]]) -> ActionPlayer:
        """Perform ``actions`` as Excel receives them: through JSON text (floats as their shortest repr)."""
        for action in json.loads(json.dumps(actions, allow_nan=False)):
            handler = getattr(self, f"_do_{action['func']}", None)
            if handler is None:
                raise AssertionError(f"the player does not know the action {action['func']!r}: {action}")
            handler(action)
        return self

    # -- helpers --
    def _target(self, a: Mapping[str, Any]) -> PlayedSheet:
        return self.sheets[a["sheet_position"]]

    @staticmethod
    def _cells(a: Mapping[str, Any]) -> list[tuple[int, int]]:
        r0, c0 = a["start_row"] + 1, a["start_column"] + 1
        return [(r0 + i, c0 + j) for i in range(a["row_count"]) for j in range(a["column_count"])]

    # -- sheets --
    def _do_addSheet(self, a: Mapping[str, Any]) -> None:
        ix, name = a["args"]
        assert name not in self.names(), f"Excel refuses a second sheet {name!r}"
        self.sheets.insert(ix, PlayedSheet(name))
        self.active = ix

    def _do_setSheetName(self, a: Mapping[str, Any]) -> None:
        name = a["args"][0]
        assert name not in self.names(), f"Excel refuses a second sheet {name!r}"
        self._target(a).name = name

    def _do_setSheetVisibility(self, a: Mapping[str, Any]) -> None:
        self._target(a).visible = a["args"][0] == "Visible"

    def _do_namesAdd(self, a: Mapping[str, Any]) -> None:
        """A name added through a sheet is scoped to it; one of the same name is replaced, as Excel does."""
        name, refers_to = a["args"]
        self._target(a).names[name] = refers_to

    def _do_sheetDelete(self, a: Mapping[str, Any]) -> None:
        del self.sheets[a["sheet_position"]]

    def _do_copySheet(self, a: Mapping[str, Any]) -> None:
        position, target, name = a["args"]
        assert name not in self.names(), f"Excel refuses a second sheet {name!r}"
        source = copy.deepcopy(self._target(a))
        source.name = name
        self.sheets.insert(target if position == "Before" else target + 1, source)

    def _do_sheetClear(self, a: Mapping[str, Any]) -> None:
        sheet = self._target(a)
        for part in (sheet.cells, sheet.fonts, sheet.fills, sheet.borders, sheet.number_formats, sheet.hyperlinks):
            part.clear()

    def _do_copyRange(self, a: Mapping[str, Any]) -> None:
        """Values and formats of the source area to the destination (top-left at the address)."""
        source = self._target(a)
        dest = self.sheets[a["args"][0]]
        (r0, c0), _ = _a1_span(a["args"][1])
        dr, dc = r0 - (a["start_row"] + 1), c0 - (a["start_column"] + 1)
        inside = set(self._cells(a)) if a["row_count"] * a["column_count"] < 10**6 else None

        def within(cell: tuple[int, int]) -> bool:
            if inside is not None:
                return cell in inside
            return (a["start_row"] < cell[0] <= a["start_row"] + a["row_count"]
                    and a["start_column"] < cell[1] <= a["start_column"] + a["column_count"])

        for part in ("cells", "fonts", "fills", "borders", "number_formats", "hyperlinks"):
            target = getattr(dest, part)
            for (r, c), v in getattr(source, part).items():
                if within((r, c)):
                    target[(r + dr, c + dc)] = copy.deepcopy(v)

    def _do_activateSheet(self, a: Mapping[str, Any]) -> None:
        self.active = int(a["args"][0])

    def _do_rangeSelect(self, a: Mapping[str, Any]) -> None:
        r0, c0 = a["start_row"] + 1, a["start_column"] + 1
        self.selected = (self._target(a).name, f"{r0},{c0}")

    # -- cells --
    def _do_setValues(self, a: Mapping[str, Any]) -> None:
        sheet = self._target(a)
        values = a["values"]
        assert len(values) == a["row_count"] and all(len(r) == a["column_count"] for r in values)
        r0, c0 = a["start_row"] + 1, a["start_column"] + 1
        for i, row in enumerate(values):
            for j, v in enumerate(row):
                sheet.cells[(r0 + i, c0 + j)] = _excel_value(v)

    def _do_setFontProperty(self, a: Mapping[str, Any]) -> None:
        prop, value = a["args"]
        for cell in self._cells(a):
            self._target(a).fonts.setdefault(cell, {})[prop] = value

    def _do_setRangeColor(self, a: Mapping[str, Any]) -> None:
        for cell in self._cells(a):
            self._target(a).fills[cell] = a["args"][0]

    def _do_setBorderProperty(self, a: Mapping[str, Any]) -> None:
        side, prop, value = a["args"]
        for cell in self._cells(a):
            self._target(a).borders.setdefault(cell, {})[f"{side}.{prop}"] = value

    def _do_setNumberFormat(self, a: Mapping[str, Any]) -> None:
        for cell in self._cells(a):
            self._target(a).number_formats[cell] = a["args"][0]

    def _do_setColumnWidth(self, a: Mapping[str, Any]) -> None:
        for j in range(a["column_count"]):
            self._target(a).column_widths[a["start_column"] + 1 + j] = a["args"][0]

    def _do_addHyperlink(self, a: Mapping[str, Any]) -> None:
        address, text, _tip = a["args"]
        cell = (a["start_row"] + 1, a["start_column"] + 1)
        sheet = self._target(a)
        sheet.hyperlinks[cell] = (address, text)
        sheet.cells[cell] = text  # Excel shows the text to display in the cell

    def _do_freezePaneUnfreeze(self, a: Mapping[str, Any]) -> None:
        self._target(a).freeze = None

    def _do_freezePaneAtRange(self, a: Mapping[str, Any]) -> None:
        self._target(a).freeze = a["args"][0]

    # -- charts and pictures --
    def _do_addChart(self, a: Mapping[str, Any]) -> None:
        name, kind, source_sheet, source, _l, _t, width, height, _plot_by, anchor, _style = a["args"]
        (r0, c0), (r1, c1) = _a1_span(source)
        self._target(a).charts.append(
            {"name": name, "type": kind, "source": (source_sheet, r0, c0, r1, c1), "anchor": anchor,
             "width": width, "height": height}
        )

    def _chart(self, a: Mapping[str, Any]) -> dict[str, Any]:
        return self._target(a).charts[a["args"][0]]

    def _do_setChartXAxisValues(self, a: Mapping[str, Any]) -> None:
        _, sheet, address = a["args"]
        (r0, c0), (r1, c1) = _a1_span(address)
        self._chart(a)["x"] = (sheet, r0, c0, r1, c1)

    def _do_setChartTitle(self, a: Mapping[str, Any]) -> None:
        self._chart(a)["title"] = a["args"][1]

    def _do_setChartAxis(self, a: Mapping[str, Any]) -> None:
        _, axis, props = a["args"]
        self._chart(a).setdefault("axes", {})[axis] = props

    def _do_addPicture(self, a: Mapping[str, Any]) -> None:
        image, col, row, _left, _top = a["args"]
        self._target(a).pictures.append({"image": image, "anchor": (row + 1, col + 1)})

    def _do_deleteChart(self, a: Mapping[str, Any]) -> None:
        del self._target(a).charts[a["args"][0]]

    def _do_deletePicture(self, a: Mapping[str, Any]) -> None:
        del self._target(a).pictures[a["args"][0]]

    def _do_setPictureWidth(self, a: Mapping[str, Any]) -> None:
        self._target(a).pictures[a["args"][0]]["width"] = a["args"][1]

    def _do_setPictureHeight(self, a: Mapping[str, Any]) -> None:
        self._target(a).pictures[a["args"][0]]["height"] = a["args"][1]

    # -- application --
    def _do_alert(self, a: Mapping[str, Any]) -> None:
        prompt, title, _buttons, mode, _callback = a["args"]
        self.alerts.append((prompt, title, mode))
