"""What each xlwings engine can render: the one place where the Excel adapter skips a feature.

The adapter (:mod:`kcengine.excel.adapter`) renders through xlwings' public API wherever that API has
the feature on every engine. A few things only Excel's own object model (COM, on Windows) offers;
xlwings' remote engine (a book built from the JSON an Excel client sends, used by the tests) and the
macOS engine lack them. Each such feature is a flag here, decided from the engine alone, and the
adapter asks this object before it renders the feature; nothing else in the adapter checks the
engine.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class EngineFeatures:
    """The features an engine can render that xlwings' public API does not give on every engine.

    * ``status_bar``: Excel's status bar (``app.status_bar``); the remote engine has none
      (Office.js has no status bar), so progress there is only the flow's own status cells.
    * ``com``: Excel's COM object model (Windows Excel): page set-up (orientation, fit to pages,
      print titles, paper, header and footer), manual page breaks, the tab colour, a sheet's default
      column width, frozen panes (through the sheet's window: xlwings' Windows engine has no
      ``freeze_panes``), the chart series after the first one, each with its own x values (xlwings
      creates a chart from one source range), and the series' names. Without COM these are skipped:
      a chart then shows its first series only, unnamed, against that series' x values.
    * ``freeze_panes``: xlwings' own ``sheet.freeze_panes`` (the remote engine has it; the
      desktop engines freeze through COM or not at all).
    * ``screen_updating``: switching Excel's screen updating off while an update is rendered (the
      desktop engines; the remote engine's client has no such setting to switch back).
    * ``display_alerts``: Excel's alerts, switched off while a sheet is deleted (its "delete this
      sheet?" question); the remote engine's client asks nothing.
    * ``selection_areas``: where the selection's address comes from: ``"json"`` for the remote
      engine, whose ``app.selection`` keeps only the first area of the address the client sent
      (the adapter reads the address from the book's JSON instead), ``"app"`` for the desktop
      engines (``app.selection.address`` lists every area).
    """

    name: str
    status_bar: bool
    com: bool
    freeze_panes: bool
    screen_updating: bool
    selection_areas: str
    display_alerts: bool

    @classmethod
    def of(cls, book: Any) -> EngineFeatures:
        """The features of the engine that ``book`` (an ``xlwings.Book``) lives in."""
        engine = book.app.engine
        if engine.type == "remote":
            return cls(
                name=engine.name, status_bar=False, com=False, freeze_panes=True, screen_updating=False,
                selection_areas="json", display_alerts=False,
            )
        windows = engine.name == "excel" and sys.platform == "win32"
        return cls(
            name=engine.name, status_bar=True, com=windows, freeze_panes=False, screen_updating=True,
            selection_areas="app", display_alerts=True,
        )
