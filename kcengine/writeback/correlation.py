"""The write-back's correlation: a test row whose **Measurement** cell names a file from the
physical rig is compared with its run (:mod:`kcengine.correlation`), and its compare sheet and the
book's Compare sheet (:mod:`.compare_sheets`) are written beside its results.

What the comparison takes from the book, read once per run (:class:`CorrelationSetup`):

- the channel map: the book's ``Channel map`` sheet when it has one, else the Settings sheet's
  Channel map file, else kcrig's SPMM map (``workbooks/channel_map_spmm.csv``);
- the tolerance bands: the book's ``Tolerances`` sheet over kcrig's defaults
  (``kcengine/data/tolerances.csv``).
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .compare_sheets import CompareRow, compare_rows, test_compare_sheet
from .plan import BookAdapter, SheetSpec

if TYPE_CHECKING:
    from ..correlation.channel_map import ChannelMap
    from ..correlation.compare import Comparison
    from ..correlation.tolerance import Bands
    from ..results.result import KCResult
    from ..spec.kctest import KCTest
    from .tests_table import TestsTable

__all__ = ["CorrelationSetup", "Compared", "compare_test", "measurement_of", "correlation_setup"]


@dataclass(frozen=True)
class CorrelationSetup:
    """The map and bands every comparison of a run uses, and where they came from (for the Log)."""

    channel_map: ChannelMap
    bands: Bands
    said: tuple[str, ...]
    sampling: object = None
    """The Settings sheet's Measurement sampling (:class:`kcengine.measurement_sampling.Sampling`), or None."""


def correlation_setup(book: BookAdapter, names: Sequence[str], map_file: Path | None,
                      sampling: object = None) -> CorrelationSetup:
    """The channel map and tolerance bands of ``book`` (see the module docstring)."""
    from ..correlation.channel_map import MAP_SHEET, load_channel_map, parse_channel_map, spmm_channel_map
    from ..correlation.tolerance import SHEET as TOLERANCES_SHEET
    from ..correlation.tolerance import bands_from_sheet, default_bands

    said: list[str]
    if MAP_SHEET in names:
        rows = book.read_values(MAP_SHEET)
        channel_map = parse_channel_map(list(enumerate(rows, 1)), book.name, sheet=MAP_SHEET)
        said = [f"channel map: the sheet '{MAP_SHEET}'"]
    elif map_file is not None:
        channel_map, said = load_channel_map(map_file), [f"channel map: {map_file}"]
    else:
        channel_map, said = spmm_channel_map(), ["channel map: kcrig's SPMM map (workbooks/channel_map_spmm.csv)"]
    if TOLERANCES_SHEET in names:
        bands = bands_from_sheet(book.read_values(TOLERANCES_SHEET), book.name)
        said.append(f"tolerance bands: the sheet '{TOLERANCES_SHEET}' over kcrig's defaults")
    else:
        bands = default_bands()
        said.append("tolerance bands: kcrig's defaults (kcengine/data/tolerances.csv)")
    if sampling is not None:
        said.append(f"measurements without a time channel: {sampling}")
    return CorrelationSetup(channel_map, bands, tuple(said), sampling)


def measurement_of(table: TestsTable, row: int, folder: Path | None) -> Path | None:
    """The row's Measurement cell as a path (None when blank); ValueError naming the cell when it
    names no file."""
    return table.file(row, "measurement", folder, "measurement file")


@dataclass(frozen=True)
class Compared:
    """A test compared with its measurement: its compare sheet, its Compare sheet rows, the comparison
    itself (for the report) and the measurement's file and checksum."""

    sheet: SheetSpec
    rows: list[CompareRow]
    comparison: Comparison
    source: Path
    sha256: str


def compare_test(setup: CorrelationSetup, test: KCTest, result: KCResult, measurement: Path, shown: str,
                 at: _dt.datetime) -> Compared:
    """Read ``measurement``, compare it with the run ``result`` of ``test`` and make its sheets;
    ``shown``: the file as the Tests row names it. Raises the import's or the comparison's errors
    (each names the file, channel or cell at fault)."""
    from ..correlation.compare import compare
    from ..correlation.measurement import read_measurement
    from ..measurement_sampling import sampling_of
    from .channel_sheet import channel_columns

    measured = read_measurement(measurement, setup.channel_map, **sampling_of(setup.sampling, test))
    comparison = compare(measured.result, result, test, bands=setup.bands)
    sheet = test_compare_sheet(comparison, test, channel_columns(result, test), shown)
    return Compared(sheet, compare_rows(comparison, shown, at), comparison, measurement, measured.sha256)
