"""The Settings sheet of a test-spec workbook: which vehicle file and FMU to run, where the result
files go and in which format, how many worker processes.

The sheet has a header row (``Setting | Value | Meaning``) and one setting per row, found by its
name in column A (case and spaces do not matter), its value in column B. A setting left blank, or a
book without the sheet, takes the documented default of :data:`SETTINGS`; the defaults taken are
listed in :attr:`Settings.defaults_used` (the flow writes them to the Log sheet). Relative paths are
taken from the book's folder, so that a book and its vehicle file travel together. A value that
cannot be used raises :class:`SettingsError` naming the sheet, row, column and cell.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..results.formats.common import FORMATS
from ..spec.layout import TestSpecError
from .plan import CellValue

__all__ = ["SETTINGS", "SETTINGS_SHEET", "Setting", "Settings", "SettingsError", "read_settings", "rebased",
           "resolve_path"]

SETTINGS_SHEET = "Settings"
_VALUE_COLUMN = "Value"


@dataclass(frozen=True)
class Setting:
    """One row of the Settings sheet: its name in column A, its default and what it means."""

    key: str
    name: str
    default: str
    meaning: str


SETTINGS: tuple[Setting, ...] = (
    Setting("vehicle", "Vehicle file", "", "Vehicle file (.json), relative to this workbook's folder or absolute. "
            "Blank: the example vehicle the FMU carries. A test row's Vehicle cell overrides it for that row."),
    Setting("fmu", "FMU", "", "The VirtualKCRig FMU, relative to this workbook's folder or absolute. Blank: "
            "$KCRIG_FMU, else fmu/build/VirtualKCRig.fmu of the kcrig checkout."),
    Setting("result_folder", "Result folder", "<workbook name> results",
            "Folder for the result files, relative to this workbook's folder or absolute. Blank: a folder "
            "named after the workbook written, beside it (for KC_TestSpec.xlsx: 'KC_TestSpec results'; "
            "with --into RUN.xlsx: 'RUN results' beside RUN.xlsx)."),
    Setting("result_format", "Result format", "csv",
            "Format of the result files: " + ", ".join(s.lstrip(".") for s in FORMATS) + ". Blank: csv."),
    Setting("channel_map", "Channel map", "",
            "Channel map of the measurements (a .csv, or a workbook with a 'Channel map' sheet): their names, "
            "units and signs to kcrig's channels. Blank: this workbook's 'Channel map' sheet when it has one, "
            "else kcrig's map for SPMM-style names (workbooks/channel_map_spmm.csv)."),
    Setting("measurement_sampling", "Measurement sampling", "",
            "For measurement files without a time channel: their sampling, '100 Hz' or '1024 per loop' (a loop "
            "lasts the test's cycle time). Blank: the files' own time channel."),
    Setting("report", "Report file", "<workbook name> report.pdf",
            "The printed PDF report the Report button (and kcrig run --write-back --report) writes, relative "
            "to this workbook's folder or absolute. Blank: named after the workbook written, beside it."),
    Setting("jobs", "Jobs", "auto",
            "Worker processes running tests side by side: a whole number >= 1, or auto (the CPUs this "
            "computer lets kcrig use, at most one per test). 1 runs the tests in order in one process."),
)
"""The settings, in sheet order."""


class SettingsError(TestSpecError):
    """A Settings cell that cannot be used (fields as :class:`~kcengine.spec.layout.TestSpecError`)."""


@dataclass(frozen=True)
class Settings:
    """The settings of a book, resolved: paths absolute, ``None`` where the engine's default applies."""

    vehicle: Path | None = None
    fmu: Path | None = None
    result_folder: Path | None = None
    result_format: str = "csv"
    channel_map: Path | None = None
    measurement_sampling: object = None
    """A :class:`kcengine.measurement_sampling.Sampling`, or None: the files' own time channel."""
    report: Path | None = None
    jobs: int | None = None
    defaults_used: tuple[str, ...] = field(default=())
    """The names of the settings that took their default (blank or no row)."""


def _norm(text: object) -> str:
    return " ".join(str(text).split()).lower()


def resolve_path(text: str, folder: Path | None, where: str) -> Path:
    """``text`` as a path, relative ones from ``folder`` (the book's); ``ValueError`` naming ``where``
    when relative and the book has no folder (a new book in Excel, never saved)."""
    path = Path(os.path.expanduser(text.strip()))
    if path.is_absolute():
        return path
    if folder is None:
        raise ValueError(f"an absolute path for {where} (the workbook has not been saved, so it has no folder)")
    return folder / path


def rebased(text: CellValue, old: Path | None, new: Path | None) -> str | None:
    """A relative path cell written relative to ``old`` (the source book's folder), rewritten for a
    copy in ``new`` so that it names the same file; ``None`` when the cell needs no change (blank,
    absolute, or the same folder)."""
    if not isinstance(text, str) or not text.strip() or old is None or new is None:
        return None
    path = Path(os.path.expanduser(text.strip()))
    if path.is_absolute() or old.resolve() == new.resolve():
        return None
    target = (old / path).resolve()
    try:
        return os.path.relpath(target, new.resolve())
    except ValueError:  # another drive (Windows): only an absolute path names it
        return str(target)


def settings_path_rows(rows: Sequence[Sequence[CellValue]] | None) -> list[tuple[int, CellValue]]:
    """(row, value) of the Settings cells that hold paths (Vehicle file, FMU, Result folder)."""
    keys = {_norm(s.name) for s in SETTINGS if s.key in ("vehicle", "fmu", "result_folder", "channel_map", "report")}
    return [(i + 1, row[1] if len(row) > 1 else None) for i, row in enumerate(rows or ())
            if i > 0 and row and row[0] is not None and _norm(row[0]) in keys]


def read_settings(rows: Sequence[Sequence[CellValue]] | None, folder: Path | None, book: str) -> Settings:
    """The settings from the Settings sheet's values (``None``: the book has no such sheet)."""
    by_name = {_norm(s.name): s for s in SETTINGS}
    found: dict[str, tuple[int, CellValue]] = {}
    for i, row in enumerate(rows or ()):
        if i == 0 or not row or row[0] is None:
            continue  # row 1 is the header
        setting = by_name.get(_norm(row[0]))
        if setting is not None:
            found[setting.key] = (i + 1, row[1] if len(row) > 1 else None)
    values: dict[str, object] = {}
    defaults: list[str] = []
    for setting in SETTINGS:
        rowno, raw = found.get(setting.key, (None, None))
        if raw is None or (isinstance(raw, str) and not raw.strip()):
            defaults.append(setting.name)
            continue
        try:
            values[setting.key] = _parse(setting, raw, folder)
        except ValueError as exc:
            raise SettingsError(SETTINGS_SHEET, rowno, _VALUE_COLUMN, str(exc), repr(raw), workbook=book,
                                cell=f"B{rowno}") from None
    return Settings(defaults_used=tuple(defaults), **values)  # type: ignore[arg-type]


def _parse(setting: Setting, raw: CellValue, folder: Path | None) -> object:
    if setting.key in ("vehicle", "fmu", "channel_map"):
        if not isinstance(raw, str):
            raise ValueError(f"a file name for {setting.name}")
        path = resolve_path(raw, folder, setting.name)
        if not path.is_file():
            raise ValueError(f"an existing file for {setting.name} ({path} does not exist)")
        return path
    if setting.key == "measurement_sampling":
        from ..measurement_sampling import parse_sampling

        return parse_sampling(raw)
    if setting.key == "report":
        if not isinstance(raw, str) or not raw.strip().lower().endswith(".pdf"):
            raise ValueError("a file name ending in .pdf for Report file")
        path = resolve_path(raw, folder, setting.name)
        if path.exists() and not path.is_file():
            raise ValueError(f"a file for Report file ({path} is a folder)")
        return path
    if setting.key == "result_folder":
        if not isinstance(raw, str):
            raise ValueError("a folder name for Result folder")
        path = resolve_path(raw, folder, setting.name)
        if path.exists() and not path.is_dir():
            raise ValueError(f"a folder for Result folder ({path} is a file)")
        return path
    if setting.key == "result_format":
        text = str(raw).strip().lower().lstrip(".")
        if f".{text}" not in FORMATS:
            raise ValueError("one of " + ", ".join(s.lstrip(".") for s in FORMATS))
        return text
    text = str(raw).strip().lower()
    if text == "auto":
        return None
    try:
        number = float(text)
    except ValueError:
        number = 0.0
    if number < 1 or number != int(number):
        raise ValueError("auto or a whole number of worker processes >= 1")
    return int(number)
