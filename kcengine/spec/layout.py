"""The layout of the KC_TestSpec workbook: its sheets and rows, the columns of the Tests sheet and
the amplitude codes, as the text sources in ``workbooks/src/`` define them.

The workbook (``workbooks/KC_TestSpec.xlsx``, written by ``tools/build_workbook.py`` from those
sources) mimics a physical rig's spreadsheet: one row per test on the sheet ``Tests``, a column per
rig parameter, the columns documented on the sheet ``Columns`` and the amplitude codes on
``Amplitude codes``. This is the one module that knows that layout; :mod:`kcengine.spec.workbook`
reads rows with it and :mod:`kcengine.spec.kctest` holds a row as a validated test.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import KcrigError

__all__ = [
    "AMPLITUDE_CODES",
    "CODES_SHEET",
    "COLUMNS",
    "COLUMNS_SHEET",
    "CORNERS",
    "EXCITATIONS",
    "FIRST_ROW",
    "HEADER_ROW",
    "RUN_COLUMNS",
    "tests_pages_wide",
    "SOURCE_DIR",
    "TESTS_SHEET",
    "AmplitudeCode",
    "Column",
    "Excitation",
    "RunColumn",
    "TestSpecError",
    "default_workbook",
]

CORNERS = ("FL", "FR", "RL", "RR")

# ---------------------------------------------------------------------------------------------- layout
TESTS_SHEET = "Tests"
COLUMNS_SHEET = "Columns"
CODES_SHEET = "Amplitude codes"
HEADER_ROW = 1
"""The row of the Tests sheet holding the column headers ('Header [unit]')."""
FIRST_ROW = 2
"""The first test row of the Tests sheet."""


def _workbooks_dir() -> Path:
    """The folder of the workbook and its sources: ``kcengine/workbooks`` when kcrig is installed
    (pyproject maps the checkout's ``workbooks/`` there), else ``workbooks/`` of the checkout."""
    here = Path(__file__).resolve().parents[1]  # kcengine/
    installed = here / "workbooks"
    return installed if installed.is_dir() else here.parent / "workbooks"


SOURCE_DIR = _workbooks_dir() / "src"
"""The workbook's text sources: ``columns.csv``, ``amplitude_codes.csv`` and ``tests.csv`` (the first
two are read on import: they define the columns and the amplitude codes)."""


def default_workbook() -> Path:
    """``workbooks/KC_TestSpec.xlsx`` of the checkout kcengine lives in, or the copy installed with it."""
    return _workbooks_dir() / "KC_TestSpec.xlsx"


# ---------------------------------------------------------------------------------------------- errors
class TestSpecError(KcrigError, ValueError):
    """A test specification that cannot be used: a bad cell, an unknown test, an inconsistent row.

    Fields: ``sheet`` (sheet or source file name, None when the value was set on a KCTest rather than
    read from a cell), ``row`` (1-based row number, None if not a row), ``column`` (the column's
    header, or None), ``expected`` and ``got`` (plain text), ``workbook`` (path), ``cell`` (e.g.
    ``"G5"``), ``test_no`` and ``choices`` (the valid values, e.g. the test numbers of the workbook).
    """

    __test__ = False  # not a pytest test class
    problems: tuple[TestSpecError, ...] = ()
    """Every problem of the test when :meth:`KCTest.validate` raised this one (the first)."""
    _fields = ("sheet", "row", "column", "expected", "got", "workbook", "cell", "test_no", "choices")

    def __init__(
        self,
        sheet: str | None,
        row: int | None,
        column: str | None,
        expected: str,
        got: str,
        workbook: str | None = None,
        cell: str | None = None,
        test_no: str | None = None,
        choices: Sequence[str] = (),
    ) -> None:
        self.sheet = sheet
        self.row = row
        self.column = column
        self.expected = expected
        self.got = got
        self.workbook = workbook
        self.cell = cell
        self.test_no = test_no
        self.choices = tuple(choices)
        super().__init__(self._format())

    def _format(self) -> str:
        where: list[str] = []
        if self.workbook:
            where.append(f"workbook '{self.workbook}'")
        if self.sheet:
            where.append(f"sheet '{self.sheet}'")
        if self.row is not None:
            where.append(f"row {self.row}" + (f" (test {self.test_no})" if self.test_no else ""))
        elif self.test_no:
            where.append(f"test {self.test_no}")
        if self.column:
            where.append(f"column '{self.column}'")
        if self.cell:
            where.append(f"cell {self.sheet}!{self.cell}" if self.sheet else f"cell {self.cell}")
        head = ", ".join(where) or "test spec"
        return f"{head}: expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


# ---------------------------------------------------------------------------------------------- tables
_TYPES = ("test_no", "int", "float", "bool", "text", "identifier", "choice", "code")
_TEST_NO = re.compile(r"^\d+(\.\d+)*$")
_IDENTIFIER = re.compile(r"^[a-z][a-z0-9_]*$")
_RESERVED_PHASES = ("setup", "hold")
_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def _fmt(value: float) -> str:
    return f"{value:.6g}"


@dataclass(frozen=True)
class Column:
    """One column of the Tests sheet (a row of ``workbooks/src/columns.csv``).

    ``allowed`` holds (value, meaning) pairs for int columns with a fixed set of values and the
    choices (meaning empty) for choice columns; ``min``/``max`` an inclusive range; ``default`` the
    value of a blank cell (None: required).
    """

    key: str
    header: str
    unit: str
    type: str
    allowed: tuple[tuple[Any, str], ...]
    min: float | None
    max: float | None
    default: Any
    description: str

    @property
    def heading(self) -> str:
        """The header text on the sheet: the header with its unit beside it (``Cycle time [s]``)."""
        return f"{self.header} [{self.unit}]" if self.unit else self.header

    @property
    def allowed_values(self) -> tuple[Any, ...]:
        return tuple(v for v, _ in self.allowed)

    def describe_allowed(self) -> str:
        """The allowed values in words (for messages and the Columns sheet)."""
        if self.type == "bool":
            return "1 (on) or 0 (off)"
        if self.type == "choice":
            return "one of " + ", ".join(str(v) for v in self.allowed_values)
        if self.type == "code":
            return f"an amplitude code (sheet '{CODES_SHEET}'): " + ", ".join(AMPLITUDE_CODES)
        if self.type == "test_no":
            return "a test number such as 1.1 or 3.3.1 (digits separated by points)"
        if self.type == "identifier":
            return "a name of lower-case letters, digits and _ starting with a letter"
        if self.type == "text":
            return "text"
        if self.allowed:
            return "one of " + ", ".join(f"{v} ({m})" for v, m in self.allowed)
        kind = "an integer" if self.type == "int" else "a number"
        unit = f" {self.unit}" if self.unit and self.unit != "code unit" else ""
        if self.min is not None and self.max is not None:
            return f"{kind} within [{_fmt(self.min)}, {_fmt(self.max)}]{unit}"
        return kind

    # ------------------------------------------------------------------ values
    def check(self, value: Any) -> str | None:
        """What is wrong with ``value`` for this column (the 'expected' text), or None if it is fine."""
        expected = self.describe_allowed()
        t = self.type
        if t == "bool":
            return None if isinstance(value, bool) else expected
        if t in ("int", "float"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return expected
            if t == "int" and not isinstance(value, int):
                return expected
            if not math.isfinite(value):
                return expected
            if self.allowed and value not in self.allowed_values:
                return expected
            if self.min is not None and value < self.min:
                return expected
            if self.max is not None and value > self.max:
                return expected
            return None
        if not isinstance(value, str):
            return expected
        if t == "test_no":
            return None if _TEST_NO.match(value) else expected
        if t == "identifier":
            return None if value == "" or _IDENTIFIER.match(value) else expected + " (or blank)"
        if t == "choice":
            return None if value in self.allowed_values else expected
        if t == "code":
            return None if value in AMPLITUDE_CODES else expected
        return None

    def parse(self, raw: Any) -> Any:
        """A cell value (or a CSV text) as this column's Python value; blank gives the default.

        Raises ``ValueError(expected)`` when the value cannot be used.
        """
        if _blank(raw):
            if self.default is None:
                raise ValueError(f"{self.describe_allowed()} (the column is required)")
            return self.default
        value = self._convert(raw)
        problem = self.check(value)
        if problem is not None:
            raise ValueError(problem)
        return value

    def _convert(self, raw: Any) -> Any:
        t = self.type
        if isinstance(raw, str):
            raw = raw.strip()
        if t == "bool":
            if isinstance(raw, bool):
                return raw
            if isinstance(raw, (int, float)) and raw in (0, 1):
                return bool(raw)
            if isinstance(raw, str) and raw.lower() in _TRUE + _FALSE:
                return raw.lower() in _TRUE
            return raw
        if t in ("int", "float"):
            if isinstance(raw, bool):
                return raw
            if isinstance(raw, str):
                try:
                    raw = float(raw)
                except ValueError:
                    return raw
            if t == "int" and isinstance(raw, float) and raw.is_integer():
                return int(raw)
            if t == "float" and isinstance(raw, int):
                return float(raw)
            return raw
        if t == "test_no" and isinstance(raw, (int, float)) and not isinstance(raw, bool):
            return _number_text(raw)
        if t in ("choice", "code") and isinstance(raw, str):
            for v in self.allowed_values if t == "choice" else AMPLITUDE_CODES:
                if raw.lower() == str(v).lower():
                    return v
        return raw


def _number_text(value: float) -> str:
    """A number typed where a test number belongs (1.1 -> '1.1', 4.0 -> '4')."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return repr(value) if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class AmplitudeCode:
    """One amplitude code (a row of ``workbooks/src/amplitude_codes.csv``).

    SI amplitude = Amplitude x ``to_si`` x reference, the reference being 1 or a set-up value
    (``static_load``: the corner's static tyre load in N; ``front_track``/``rear_track``/``wheelbase``:
    1 / that length in m).
    """

    code: str
    quantity: str
    unit: str
    to_si: float
    reference: str
    applies_to: tuple[str, ...]
    description: str


@dataclass(frozen=True)
class Excitation:
    """A rig input a test can sweep: its FMU input (``{c}`` for per-corner inputs) and quantity."""

    name: str
    quantity: str  # none | length | angle | force | moment
    fmu_input: str  # e.g. "table_z" or "{c}.pad_Fy"; empty for none

    @property
    def per_corner(self) -> bool:
        return "{c}" in self.fmu_input


EXCITATIONS: Mapping[str, Excitation] = MappingProxyType(
    {
        e.name: e
        for e in (
            Excitation("none", "none", ""),
            Excitation("table_z", "length", "table_z"),
            Excitation("table_roll", "angle", "table_roll"),
            Excitation("table_pitch", "angle", "table_pitch"),
            Excitation("pad_x", "length", "{c}.pad_x"),
            Excitation("pad_y", "length", "{c}.pad_y"),
            Excitation("pad_yaw", "angle", "{c}.pad_yaw"),
            Excitation("pad_Fx", "force", "{c}.pad_Fx"),
            Excitation("pad_Fy", "force", "{c}.pad_Fy"),
            Excitation("pad_Mz", "moment", "{c}.pad_Mz"),
            Excitation("hub_Fx", "force", "{c}.hub_Fx"),
            Excitation("hub_Fy", "force", "{c}.hub_Fy"),
            Excitation("hub_Fz", "force", "{c}.hub_Fz"),
            Excitation("hub_Mx", "moment", "{c}.hub_Mx"),
            Excitation("hub_My", "moment", "{c}.hub_My"),
            Excitation("hub_Mz", "moment", "{c}.hub_Mz"),
            Excitation("handwheel_angle", "angle", "handwheel_angle"),
            Excitation("handwheel_torque", "moment", "handwheel_torque"),
            # The commanded wheel-to-body travel of wheel-travel-controlled corners: a controlled
            # table DOF moves the body until the wheel reaches it, tyre deflection included.
            Excitation("wheel_travel", "length", "{c}.ctrl_travel"),
        )
    }
)
"""The excitations by name (the choices of the Excitation column)."""

# Pad excitations: the pad mode column they need at loaded corners and the tyre modes that carry them.
_PAD_AXIS = {
    "pad_x": ("pad_x_mode", 1, (0, 2)),
    "pad_y": ("pad_y_mode", 1, (0, 2)),
    "pad_yaw": ("pad_yaw_mode", 1, (0,)),
    "pad_Fx": ("pad_x_mode", 0, (0, 2)),
    "pad_Fy": ("pad_y_mode", 0, (0, 2)),
    "pad_Mz": ("pad_yaw_mode", 0, (0,)),
}
_TABLE_DOF = {"table_z": "z", "table_roll": "roll", "table_pitch": "pitch"}
_STEERING_MODE = {"handwheel_angle": 0, "handwheel_torque": 1}
_REFERENCES = ("", "static_load", "front_track", "rear_track", "wheelbase")


def _read_csv_rows(path: Path) -> list[tuple[int, dict[str, str]]]:
    """(line number, row) pairs of a CSV with '#' comment lines and a header line."""
    if not path.is_file():
        raise TestSpecError(
            path.name,
            None,
            None,
            "the workbook's text source (workbooks/src/ of the checkout, kcengine/workbooks/src/ installed)",
            "no such file",
        )
    lines = path.read_text(encoding="utf-8").splitlines()
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.startswith("#")]
    reader = csv.reader([line for _, line in numbered])
    rows = list(reader)
    header = rows[0]
    out = []
    for (lineno, _), values in zip(numbered[1:], rows[1:]):
        if len(values) != len(header):
            raise TestSpecError(
                path.name, lineno, None, f"{len(header)} comma-separated fields", f"{len(values)}"
            )
        out.append((lineno, dict(zip(header, values))))
    return out


def _load_codes(path: Path) -> dict[str, AmplitudeCode]:
    codes: dict[str, AmplitudeCode] = {}
    for lineno, row in _read_csv_rows(path):
        try:
            to_si = float(row["to_si"])
        except ValueError:
            raise TestSpecError(path.name, lineno, "to_si", "a number", repr(row["to_si"])) from None
        if row["reference"] not in _REFERENCES:
            raise TestSpecError(
                path.name,
                lineno,
                "reference",
                "one of " + ", ".join(_REFERENCES[1:]) + " or empty",
                repr(row["reference"]),
            )
        applies = tuple(a for a in row["applies_to"].split("|") if a)
        for a in applies:
            if a not in EXCITATIONS:
                raise TestSpecError(path.name, lineno, "applies_to", "excitation names", repr(a))
        codes[row["code"]] = AmplitudeCode(
            row["code"], row["quantity"], row["unit"], to_si, row["reference"], applies, row["description"]
        )
    return codes


def _load_columns(path: Path) -> dict[str, Column]:
    columns: dict[str, Column] = {}
    for lineno, row in _read_csv_rows(path):
        t = row["type"]
        if t not in _TYPES:
            raise TestSpecError(path.name, lineno, "type", "one of " + ", ".join(_TYPES), repr(t))
        allowed: list[tuple[Any, str]] = []
        for item in (a for a in row["allowed"].split("|") if a):
            value, _, meaning = item.partition("=")
            allowed.append((int(value) if t == "int" else value, meaning))
        lo = float(row["min"]) if row["min"] else None
        hi = float(row["max"]) if row["max"] else None
        col = Column(
            row["key"], row["header"], row["unit"], t, tuple(allowed), lo, hi, None, row["description"]
        )
        if row["default"] != "":
            try:
                default = col._convert(row["default"])
            except ValueError:
                default = row["default"]
            problem = col.check(default)
            if problem is not None:
                raise TestSpecError(path.name, lineno, "default", problem, repr(row["default"]))
            col = dataclasses.replace(col, default=default)
        elif t == "text" and row["key"] not in ("test_no", "name") or t == "identifier":
            col = dataclasses.replace(col, default="")
        columns[col.key] = col
    return columns


AMPLITUDE_CODES: Mapping[str, AmplitudeCode] = MappingProxyType(
    _load_codes(SOURCE_DIR / "amplitude_codes.csv")
)
"""The amplitude codes by code, in sheet order."""

COLUMNS: Mapping[str, Column] = MappingProxyType(_load_columns(SOURCE_DIR / "columns.csv"))
"""The columns of the Tests sheet by key (KCTest field name), in sheet order."""


@dataclass(frozen=True)
class RunColumn:
    """A column of the Tests sheet for running tests from the workbook, not part of a test's spec
    (``workbooks/src/run_columns.csv``): ``kind`` ``input`` (Run, Vehicle: the user fills it in) or
    ``output`` (Status, Ran at, Result file, Message: kcrig writes it). The spec reader skips them."""

    key: str
    header: str
    kind: str
    width: float
    description: str


def _load_run_columns(path: Path) -> dict[str, RunColumn]:
    columns: dict[str, RunColumn] = {}
    for lineno, row in _read_csv_rows(path):
        if row["kind"] not in ("input", "output"):
            raise TestSpecError(path.name, lineno, "kind", "input or output", repr(row["kind"]))
        if any(" ".join(row["header"].split()).lower() == " ".join(c.heading.split()).lower()
               for c in COLUMNS.values()):
            raise TestSpecError(path.name, lineno, "header", "a header no test column has", repr(row["header"]))
        columns[row["key"]] = RunColumn(row["key"], row["header"], row["kind"], float(row["width"]),
                                        row["description"])
    return columns


RUN_COLUMNS: Mapping[str, RunColumn] = MappingProxyType(_load_run_columns(SOURCE_DIR / "run_columns.csv"))
"""The run columns of the Tests sheet by key, in sheet order (after the test columns)."""


def _whole(n: float) -> bool:
    return abs(n - round(n)) <= 1e-6 * max(1.0, abs(n))


def _blank(value: Any) -> bool:
    """An empty cell (None) or one holding only spaces."""
    return value is None or (isinstance(value, str) and value.strip() == "")


def _show(value: Any) -> str:
    if _blank(value):
        return "a blank cell"
    return repr(value)


def _safe_text(value: Any) -> str | None:
    return value if isinstance(value, str) else None



TESTS_COLUMNS_PER_PAGE = 14
"""Columns of the Tests sheet printed on one landscape page beside the repeated test number and name."""


def tests_pages_wide(last_column: int, title_columns: int) -> int:
    """Pages across that the Tests sheet prints on: its ~70 columns on one page would print at about
    3 mm a column, so the sheet prints a few pages wide at a readable size, with the test number and
    name (the ``title_columns``) repeated on every page."""
    return max(1, -(-(last_column - title_columns) // TESTS_COLUMNS_PER_PAGE))
