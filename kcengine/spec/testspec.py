"""Test specifications: rows of the KC_TestSpec workbook as :class:`KCTest` objects, and their schedules.

The workbook (``workbooks/KC_TestSpec.xlsx``, written by ``tools/build_workbook.py`` from the text
sources in ``workbooks/src/``) mimics a physical rig's spreadsheet: one row per test on the sheet
``Tests``, a column per rig parameter, the columns documented on the sheet ``Columns`` and the
amplitude codes on ``Amplitude codes``. This is the one module that knows that layout.

::

    from kcengine import VirtualKCTestRig
    from kcengine.spec.testspec import CreateKCTest, run_test

    test = CreateKCTest("1.1")                  # lateral compliance, in phase
    test.cycles = 2                             # a KCTest can be changed; it is validated before a run
    with VirtualKCTestRig() as rig:
        result = run_test(rig, test)

Amplitudes relative to set-up values (code ``FZS``: a fraction of each corner's static tyre load;
``MMTF``/``MMTR``/``MMWB``: body motion across a track or the wheelbase) are resolved when the
schedule is built, from the :class:`SetupValues` of a set-up run: :func:`run_test` runs the test's
set-up alone first (:meth:`KCTest.setup_schedule`), reads the static loads and wheel-centre positions,
builds the whole schedule (:meth:`KCTest.to_schedule`) and runs it; that run starts with the very same
set-up, since every run starts from reset.

The schedule of a test: the standard set-up (:func:`kcengine.plan.standard.setup_segments`, phase
``setup``) with the test's switches, tyre mode and control matrix in force from the start; then the
phase ``hold`` (``hold_time``) with the test's table, pad, controller and steering modes switched on
and no excitation; then the excitation's cycles in the phase named by the row (``bounce``, ``roll``,
...), 0 -> +A -> -A -> 0 per cycle. The set-up test (excitation ``none``) is the set-up alone, for its
cycle time.

Sampling: at the row's sample rate, or per loop (``samples_per_loop`` N > 0, as on a physical rig
that records 1024 samples a loop): the whole run is then sampled at N / cycle time, so every cycle
has exactly N samples at its phase points; the hold is rounded up to whole samples. The result's
metadata records which (``sampling``, ``samples_per_loop``, ``loop_time``).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from ..errors import KcrigError, ScheduleError
from ..plan.schedule import Schedule, Segment, Target
from ..plan.standard import setup_segments
from ..variables import VariableCatalog, default_catalog

if TYPE_CHECKING:
    from ..results.result import KCResult
    from ..run.rig import VirtualKCTestRig

__all__ = [
    "AMPLITUDE_CODES",
    "CODES_SHEET",
    "COLUMNS",
    "COLUMNS_SHEET",
    "CORNERS",
    "EXCITATIONS",
    "FIRST_ROW",
    "HEADER_ROW",
    "TESTS_SHEET",
    "AmplitudeCode",
    "Column",
    "CreateKCTest",
    "Excitation",
    "KCTest",
    "SetupValues",
    "TestSpecError",
    "default_workbook",
    "list_tests",
    "read_source_tests",
    "read_tests",
    "run_test",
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
            where.append(f"column '{self.column}'" + (f" (cell {self.cell})" if self.cell else ""))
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
        if raw is None or (isinstance(raw, str) and raw.strip() == ""):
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


def _col(key: str) -> Any:
    spec = COLUMNS[key]
    return field(default=spec.default, metadata={"unit": spec.unit, "column": spec.heading})


# ---------------------------------------------------------------------------------------------- set-up values
@dataclass(frozen=True)
class SetupValues:
    """Values measured at set-up that relative amplitudes refer to.

    ``fz``: static vertical pad load per corner (N, ``{c}.Fz_setup``); ``wc_x``/``wc_y``: wheel-centre
    position per corner in vehicle axes at set-up (m, ``{c}.wc_x_setup``/``wc_y_setup``), None when
    not known.
    """

    fz: Mapping[str, float]
    wc_x: Mapping[str, float] | None = None
    wc_y: Mapping[str, float] | None = None

    @classmethod
    def from_result(cls, result: KCResult) -> SetupValues:
        """The set-up values recorded in a run (its set-up sample must exist)."""
        if result.metadata.get("setup_sample") is None:
            raise KcrigError("SetupValues.from_result: the run never locked the axes (no set-up sample)")
        k = int(result.metadata["setup_sample"])

        def per_corner(variable: str, scale: float) -> dict[str, float]:
            return {c: float(result.get_channel(f"{c}.{variable}")[k]) * scale for c in CORNERS}

        return cls(
            fz=per_corner("Fz_setup", 1.0),
            wc_x=per_corner("wc_x_setup", 1e-3),  # channels in mm
            wc_y=per_corner("wc_y_setup", 1e-3),
        )

    def _need_geometry(self, what: str) -> tuple[Mapping[str, float], Mapping[str, float]]:
        if self.wc_x is None or self.wc_y is None:
            raise KcrigError(
                f"SetupValues: the {what} needs the set-up wheel-centre positions; use SetupValues.from_result"
            )
        return self.wc_x, self.wc_y

    @property
    def front_track(self) -> float:
        """Wheel-centre y distance FL - FR at set-up (m)."""
        _, y = self._need_geometry("front track")
        return y["FL"] - y["FR"]

    @property
    def rear_track(self) -> float:
        """Wheel-centre y distance RL - RR at set-up (m)."""
        _, y = self._need_geometry("rear track")
        return y["RL"] - y["RR"]

    @property
    def wheelbase(self) -> float:
        """Mean front minus mean rear wheel-centre x at set-up (m)."""
        x, _ = self._need_geometry("wheelbase")
        return 0.5 * (x["FL"] + x["FR"]) - 0.5 * (x["RL"] + x["RR"])

    def reference(self, name: str, corner: str | None) -> float:
        """The factor an amplitude code's reference stands for (see :class:`AmplitudeCode`)."""
        if name == "static_load":
            if corner is None:
                raise KcrigError("SetupValues.reference: static_load is a per-corner reference")
            return self.fz[corner]
        if name == "front_track":
            return 1.0 / self.front_track
        if name == "rear_track":
            return 1.0 / self.rear_track
        if name == "wheelbase":
            return 1.0 / self.wheelbase
        return 1.0


# ---------------------------------------------------------------------------------------------- the test
@dataclass(frozen=True)
class _Origin:
    """Where a KCTest was read: workbook, sheet, row and each field's cell and the value read there."""

    workbook: str
    sheet: str
    row: int
    cells: Mapping[str, tuple[str, Any]]


@dataclass(eq=True)
class KCTest:
    """One K&C test: a row of the Tests sheet, one field per column (see ``COLUMNS`` for units).

    Change fields freely after reading; :meth:`validate` (called by :meth:`to_schedule` and
    :func:`run_test`) checks them and raises :class:`TestSpecError` naming the cell when the value
    came from the workbook, or the column when it was set on the object. Units: those of the
    columns (s, Hz; the amplitude in the unit of its code). Corner order FL, FR, RL, RR.
    """

    __test__ = False  # not a pytest test class

    test_no: str = _col("test_no")
    sequence: int = _col("sequence")
    name: str = _col("name")
    cycle_time: float = _col("cycle_time")
    amplitude_description: str = _col("amplitude_description")
    amplitude_code: str = _col("amplitude_code")
    amplitude: float = _col("amplitude")
    excitation: str = _col("excitation")
    phase: str = _col("phase")
    weight_FL: float = _col("weight_FL")
    weight_FR: float = _col("weight_FR")
    weight_RL: float = _col("weight_RL")
    weight_RR: float = _col("weight_RR")
    waveform: str = _col("waveform")
    cycles: int = _col("cycles")
    sample_rate: float = _col("sample_rate")
    samples_per_loop: int = _col("samples_per_loop")
    hold_time: float = _col("hold_time")
    table_z_mode: int = _col("table_z_mode")
    table_roll_mode: int = _col("table_roll_mode")
    table_pitch_mode: int = _col("table_pitch_mode")
    ctrl_kind: int = _col("ctrl_kind")
    ctrl_z_FL: float = _col("ctrl_z_FL")
    ctrl_roll_FL: float = _col("ctrl_roll_FL")
    ctrl_pitch_FL: float = _col("ctrl_pitch_FL")
    ctrl_z_FR: float = _col("ctrl_z_FR")
    ctrl_roll_FR: float = _col("ctrl_roll_FR")
    ctrl_pitch_FR: float = _col("ctrl_pitch_FR")
    ctrl_z_RL: float = _col("ctrl_z_RL")
    ctrl_roll_RL: float = _col("ctrl_roll_RL")
    ctrl_pitch_RL: float = _col("ctrl_pitch_RL")
    ctrl_z_RR: float = _col("ctrl_z_RR")
    ctrl_roll_RR: float = _col("ctrl_roll_RR")
    ctrl_pitch_RR: float = _col("ctrl_pitch_RR")
    ctrl_quantity_FL: int = _col("ctrl_quantity_FL")
    ctrl_quantity_FR: int = _col("ctrl_quantity_FR")
    ctrl_quantity_RL: int = _col("ctrl_quantity_RL")
    ctrl_quantity_RR: int = _col("ctrl_quantity_RR")
    pad_x_mode_FL: int = _col("pad_x_mode_FL")
    pad_y_mode_FL: int = _col("pad_y_mode_FL")
    pad_yaw_mode_FL: int = _col("pad_yaw_mode_FL")
    pad_x_mode_FR: int = _col("pad_x_mode_FR")
    pad_y_mode_FR: int = _col("pad_y_mode_FR")
    pad_yaw_mode_FR: int = _col("pad_yaw_mode_FR")
    pad_x_mode_RL: int = _col("pad_x_mode_RL")
    pad_y_mode_RL: int = _col("pad_y_mode_RL")
    pad_yaw_mode_RL: int = _col("pad_yaw_mode_RL")
    pad_x_mode_RR: int = _col("pad_x_mode_RR")
    pad_y_mode_RR: int = _col("pad_y_mode_RR")
    pad_yaw_mode_RR: int = _col("pad_yaw_mode_RR")
    tyre_mode: int = _col("tyre_mode")
    steering_mode: int = _col("steering_mode")
    power_assist: bool = _col("power_assist")
    arb_connected_F: bool = _col("arb_connected_F")
    tie_rod_connected_FL: bool = _col("tie_rod_connected_FL")
    tie_rod_connected_FR: bool = _col("tie_rod_connected_FR")
    brake_on_FL: bool = _col("brake_on_FL")
    brake_on_FR: bool = _col("brake_on_FR")
    brake_on_RL: bool = _col("brake_on_RL")
    brake_on_RR: bool = _col("brake_on_RR")

    _origin: _Origin | None = field(default=None, init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_values(
        cls,
        values: Mapping[str, Any],
        *,
        sheet: str | None = None,
        row: int | None = None,
        workbook: str | None = None,
        cells: Mapping[str, str] | None = None,
    ) -> KCTest:
        """A test from raw values by column key (cell values or CSV texts; missing or blank: default).

        Each value is converted and checked against its column; a bad one raises
        :class:`TestSpecError` naming ``sheet``, ``row`` and the column (and the cell, when
        ``cells`` maps keys to cell addresses). The whole test is not validated here (see
        :meth:`validate`).
        """
        unknown = [k for k in values if k not in COLUMNS]
        if unknown:
            raise TestSpecError(
                sheet, row, unknown[0], "a column key of columns.csv", repr(unknown[0]), workbook=workbook
            )
        parsed: dict[str, Any] = {}
        test_no = None
        for key, spec in COLUMNS.items():
            raw = values.get(key)
            try:
                parsed[key] = spec.parse(raw)
            except ValueError as exc:
                raise TestSpecError(
                    sheet,
                    row,
                    spec.heading,
                    str(exc),
                    _show(raw),
                    workbook=workbook,
                    cell=(cells or {}).get(key),
                    test_no=test_no,
                ) from None
            if key == "test_no":
                test_no = parsed[key]
        test = cls(**parsed)
        if sheet is not None and row is not None:
            cell_of = cells or {}
            test._origin = _Origin(
                workbook or "", sheet, row, {k: (cell_of.get(k, ""), v) for k, v in parsed.items()}
            )
        return test

    # ------------------------------------------------------------------ helpers
    def weight(self, corner: str) -> float:
        return getattr(self, f"weight_{corner}")

    def loaded_corners(self) -> tuple[str, ...]:
        """Corners with a nonzero weight (the corners a pad or hub excitation acts on)."""
        return tuple(c for c in CORNERS if self.weight(c) != 0)

    @property
    def per_loop(self) -> bool:
        """True when the test samples per loop (``samples_per_loop`` > 0) rather than at a rate."""
        return self.samples_per_loop > 0

    @property
    def rate(self) -> float:
        """The run's sample rate (Hz): ``samples_per_loop / cycle_time`` per loop, else ``sample_rate``."""
        return self.samples_per_loop / self.cycle_time if self.per_loop else self.sample_rate

    @property
    def hold_duration(self) -> float:
        """The hold phase's length (s): ``hold_time``, rounded up to whole samples when sampling per
        loop (the loop rate seldom divides a hold time typed in seconds)."""
        if not self.per_loop:
            return self.hold_time
        return math.ceil(self.hold_time * self.rate - 1e-9) / self.rate

    @property
    def code(self) -> AmplitudeCode:
        return AMPLITUDE_CODES[self.amplitude_code]

    @property
    def needs_setup_values(self) -> bool:
        """True when the amplitude code refers to a set-up value (static load, track, wheelbase)."""
        return self.amplitude_code in AMPLITUDE_CODES and bool(self.code.reference)

    def _error(self, key: str, expected: str, got: Any) -> TestSpecError:
        """An error about field ``key``: naming its cell when the value is still the one read there."""
        spec = COLUMNS[key]
        value = getattr(self, key)
        got_text = got if isinstance(got, str) else _show(got)
        origin = self._origin
        if origin is not None:
            cell, read = origin.cells.get(key, ("", None))
            same = read == value and type(read) is type(value)
            if same:
                return TestSpecError(
                    origin.sheet,
                    origin.row,
                    spec.heading,
                    expected,
                    got_text,
                    workbook=origin.workbook or None,
                    cell=cell or None,
                    test_no=self.test_no,
                )
            return TestSpecError(
                None,
                None,
                spec.heading,
                expected,
                got_text + f" (set on the KCTest after reading row {origin.row} of sheet '{origin.sheet}')",
                workbook=origin.workbook or None,
                test_no=_safe_text(self.test_no),
            )
        return TestSpecError(None, None, spec.heading, expected, got_text, test_no=_safe_text(self.test_no))

    # ------------------------------------------------------------------ validation
    def problems(self, catalog: VariableCatalog | None = None) -> list[TestSpecError]:
        """Every problem of this test, in column order of the first field concerned (empty: valid).

        ``catalog``: the FMU variables whose ranges absolute amplitudes are checked against
        (default: :func:`kcengine.variables.default_catalog`).
        """
        errors: list[TestSpecError] = []
        bad: set[str] = set()
        for key, spec in COLUMNS.items():
            value = getattr(self, key)
            problem = spec.check(value)
            if problem is not None:
                errors.append(self._error(key, problem, value))
                bad.add(key)
        if bad:
            return errors  # the cross-column rules assume well-typed fields
        errors.extend(self._rule_errors(catalog))
        return errors

    def validate(self, catalog: VariableCatalog | None = None) -> KCTest:
        """Raise the first :class:`TestSpecError` of :meth:`problems`; return the test when valid."""
        errors = self.problems(catalog)
        if errors:
            raise errors[0]
        return self

    def _rule_errors(self, catalog: VariableCatalog | None) -> list[TestSpecError]:
        out: list[TestSpecError] = []
        exc = EXCITATIONS[self.excitation]
        code = self.code
        first = int(self.test_no.split(".")[0])
        if self.sequence != first:
            out.append(
                self._error(
                    "sequence", f"{first}, the first field of test number {self.test_no}", self.sequence
                )
            )
        # amplitude code against the excitation
        if exc.name == "none":
            if code.quantity != "none":
                out.append(
                    self._error("amplitude_code", "NONE for a set-up test (excitation none)", code.code)
                )
            if self.phase not in ("", "setup"):
                out.append(
                    self._error("phase", "blank or setup for a set-up test (excitation none)", self.phase)
                )
        else:
            if code.quantity != exc.quantity:
                fits = [
                    c.code
                    for c in AMPLITUDE_CODES.values()
                    if c.quantity == exc.quantity and (not c.applies_to or exc.name in c.applies_to)
                ]
                out.append(
                    self._error(
                        "amplitude_code",
                        f"a {exc.quantity} code for excitation {exc.name} ({', '.join(fits)})",
                        f"{code.code} (a {code.quantity} code)",
                    )
                )
            elif code.applies_to and exc.name not in code.applies_to:
                out.append(
                    self._error(
                        "amplitude_code",
                        f"a code that applies to {exc.name} ({code.code} applies to {', '.join(code.applies_to)})",
                        code.code,
                    )
                )
            if self.phase == "":
                out.append(
                    self._error("phase", "a phase name for the sweep (e.g. bounce, roll, lateral)", "")
                )
            elif self.phase in _RESERVED_PHASES:
                out.append(self._error("phase", "a name other than setup and hold", self.phase))
        # corner weights
        if exc.per_corner:
            if not self.loaded_corners():
                out.append(
                    self._error(
                        "weight_FL",
                        f"a nonzero weight at one corner at least for {exc.name}",
                        "0 at every corner",
                    )
                )
        else:
            for c in CORNERS:
                if self.weight(c) != 0:
                    out.append(
                        self._error(
                            f"weight_{c}",
                            f"0 (corner weights apply to pad, hub and wheel_travel excitations, not {exc.name})",
                            self.weight(c),
                        )
                    )
        # pad modes, brakes, tyre mode
        if exc.name in _PAD_AXIS:
            mode_key, mode, tyre_modes = _PAD_AXIS[exc.name]
            meaning = dict(COLUMNS[f"{mode_key}_FL"].allowed)[mode]
            for c in self.loaded_corners():
                if getattr(self, f"{mode_key}_{c}") != mode:
                    out.append(
                        self._error(
                            f"{mode_key}_{c}",
                            f"{mode} ({meaning}) for excitation {exc.name} at {c}",
                            getattr(self, f"{mode_key}_{c}"),
                        )
                    )
                if exc.name == "pad_Fx" and not getattr(self, f"brake_on_{c}"):
                    out.append(
                        self._error(
                            f"brake_on_{c}",
                            f"1 (on) for excitation pad_Fx at {c} (a released wheel rolls "
                            "and carries no longitudinal pad force)",
                            getattr(self, f"brake_on_{c}"),
                        )
                    )
            if self.tyre_mode not in tyre_modes:
                names = dict(COLUMNS["tyre_mode"].allowed)
                out.append(
                    self._error(
                        "tyre_mode",
                        f"a tyre mode that carries {exc.name}: "
                        + ", ".join(f"{m} ({names[m]})" for m in tyre_modes),
                        self.tyre_mode,
                    )
                )
        if exc.name == "wheel_travel":
            out.extend(self._wheel_travel_errors())
        # table modes and control matrix
        if exc.name in _TABLE_DOF:
            dof = _TABLE_DOF[exc.name]
            if getattr(self, f"table_{dof}_mode") != 1:
                out.append(
                    self._error(
                        f"table_{dof}_mode",
                        f"1 (position) for excitation {exc.name}",
                        getattr(self, f"table_{dof}_mode"),
                    )
                )
        for dof in ("z", "roll", "pitch"):
            if getattr(self, f"table_{dof}_mode") == 2 and not any(
                getattr(self, f"ctrl_{dof}_{c}") != 0 for c in CORNERS
            ):
                out.append(
                    self._error(
                        f"table_{dof}_mode",
                        f"a nonzero control-matrix entry ({dof} column) "
                        f"for a controlled table {dof}, or mode 0 or 1",
                        2,
                    )
                )
        # steering
        if exc.name in _STEERING_MODE and self.steering_mode != _STEERING_MODE[exc.name]:
            want = _STEERING_MODE[exc.name]
            out.append(
                self._error(
                    "steering_mode",
                    f"{want} ({dict(COLUMNS['steering_mode'].allowed)[want]}) for excitation {exc.name}",
                    self.steering_mode,
                )
            )
        out.extend(self._timing_errors(exc))
        # absolute amplitudes within the FMU's input ranges
        if not out and not code.reference and exc.name != "none":
            out.extend(self._range_errors(self._amplitudes(None), catalog))
        return out

    def _timing_errors(self, exc: Excitation) -> list[TestSpecError]:
        """Sampling per loop or at a rate; set-up, cycles and hold in whole numbers of samples."""
        out: list[TestSpecError] = []
        n_loop = self.samples_per_loop
        if n_loop:
            if exc.name == "none":
                return [
                    self._error(
                        "samples_per_loop", "0 for a set-up test (excitation none has no loop)", n_loop
                    )
                ]
            if n_loop % 4:
                out.append(
                    self._error(
                        "samples_per_loop",
                        "a multiple of 4, so that samples fall on the +A and -A points of each loop, or 0",
                        n_loop,
                    )
                )
            return out  # the rate makes cycles whole; the hold is rounded up to whole samples
        rate = self.sample_rate
        if exc.name == "none":
            n = self.cycle_time * rate
            if not _whole(n) or round(n) < 3:
                out.append(
                    self._error(
                        "cycle_time",
                        f"a set-up length of a whole number >= 3 of samples at {_fmt(rate)} Hz",
                        f"{_fmt(self.cycle_time)} s ({n:.6g} samples)",
                    )
                )
            return out
        n = self.cycle_time * self.cycles * rate
        if not _whole(n):
            out.append(
                self._error(
                    "cycle_time",
                    f"cycles x cycle time a whole number of samples at {_fmt(rate)} Hz",
                    f"{_fmt(self.cycle_time)} s ({n:.6g} samples)",
                )
            )
        n = self.hold_time * rate
        if not _whole(n):
            out.append(
                self._error(
                    "hold_time",
                    f"a whole number of samples at {_fmt(rate)} Hz",
                    f"{_fmt(self.hold_time)} s ({n:.6g} samples)",
                )
            )
        return out

    def _wheel_travel_errors(self) -> list[TestSpecError]:
        """A wheel-travel excitation needs travel control at each loaded corner, fed to a controlled DOF."""
        out: list[TestSpecError] = []
        for c in self.loaded_corners():
            if getattr(self, f"ctrl_quantity_{c}") != 1:
                out.append(
                    self._error(
                        f"ctrl_quantity_{c}",
                        f"1 (travel) for excitation wheel_travel at {c}",
                        getattr(self, f"ctrl_quantity_{c}"),
                    )
                )
            fed = [
                dof
                for dof in ("z", "roll", "pitch")
                if getattr(self, f"table_{dof}_mode") == 2 and getattr(self, f"ctrl_{dof}_{c}") != 0
            ]
            if not fed:
                out.append(
                    self._error(
                        f"ctrl_roll_{c}",
                        f"a nonzero control-matrix entry of {c} on a controlled table DOF (mode 2) for "
                        f"excitation wheel_travel at {c} (otherwise nothing moves the wheel)",
                        "none",
                    )
                )
        return out

    def _range_errors(
        self,
        amplitudes: Mapping[str, float],
        catalog: VariableCatalog | None,
        detail: Callable[[str], str] | None = None,
    ) -> list[TestSpecError]:
        catalog = catalog if catalog is not None else default_catalog()
        if catalog is None:
            return []
        out = []
        for name, amp in amplitudes.items():
            var = catalog.get(name)
            if var is None:
                continue
            lo = var.min if var.min is not None else -math.inf
            hi = var.max if var.max is not None else math.inf
            if not (lo <= -abs(amp) and abs(amp) <= hi):
                how = detail(name) if detail else ""
                out.append(
                    self._error(
                        "amplitude",
                        f"an amplitude within the range of the FMU input {name}, [{_fmt(lo)}, {_fmt(hi)}] "
                        f"{var.unit}".rstrip(),
                        f"{_fmt(self.amplitude)} {self.code.unit}, +-{_fmt(abs(amp))} {var.unit} at {name}{how}",
                    )
                )
                break
        return out

    # ------------------------------------------------------------------ schedule
    def _amplitudes(self, setup: SetupValues | None) -> dict[str, float]:
        """FMU input -> signed SI amplitude of the excitation (corner weights applied)."""
        exc = EXCITATIONS[self.excitation]
        code = self.code
        if exc.name == "none":
            return {}
        if code.reference and setup is None:
            raise TestSpecError(
                None,
                None,
                COLUMNS["amplitude_code"].heading,
                "set-up values to resolve it: pass SetupValues (or the static loads) to to_schedule, "
                "or use run_test",
                f"{code.code} (relative to {code.reference.replace('_', ' ')})",
                test_no=self.test_no,
            )
        base = self.amplitude * code.to_si
        if exc.per_corner:
            return {
                exc.fmu_input.format(c=c): base
                * self.weight(c)
                * (setup.reference(code.reference, c) if setup is not None and code.reference else 1.0)
                for c in self.loaded_corners()
            }
        ref = setup.reference(code.reference, None) if setup is not None and code.reference else 1.0
        return {exc.fmu_input: base * ref}

    def amplitudes(self, setup: SetupValues | Mapping[str, float] | None = None) -> dict[str, float]:
        """The excitation's SI amplitude per FMU input (signed by the corner weights), resolved with
        ``setup`` (needed for codes relative to set-up values)."""
        self.validate()
        return self._amplitudes(_setup_values(setup))

    def _initial_events(self) -> dict[str, Target]:
        """Switches and modes in force from the start (so the set-up is done with them)."""
        out: dict[str, Target] = {
            "tyre_mode": self.tyre_mode,
            "power_assist": self.power_assist,
            "arb_connected_F": self.arb_connected_F,
        }
        for c in ("FL", "FR"):
            out[f"{c}.tie_rod_connected"] = getattr(self, f"tie_rod_connected_{c}")
        for c in CORNERS:
            out[f"{c}.brake_on"] = getattr(self, f"brake_on_{c}")
        return out

    def _matrix(self) -> dict[str, float]:
        """Nonzero control-matrix entries by FMU input (constant through the run)."""
        out = {}
        for c in CORNERS:
            for dof in ("z", "roll", "pitch"):
                value = float(getattr(self, f"ctrl_{dof}_{c}"))
                if value != 0.0:
                    out[f"{c}.ctrl_{dof}"] = value
        return out

    def _test_modes(self) -> dict[str, Target]:
        """Modes switched on at the start of the hold phase."""
        out: dict[str, Target] = {
            "table_z_mode": self.table_z_mode,
            "table_roll_mode": self.table_roll_mode,
            "table_pitch_mode": self.table_pitch_mode,
            "ctrl_kind": self.ctrl_kind,
            "steering_mode": self.steering_mode,
        }
        for c in CORNERS:
            out[f"{c}.ctrl_quantity"] = getattr(self, f"ctrl_quantity_{c}")
            for axis in ("x", "y", "yaw"):
                out[f"{c}.pad_{axis}_mode"] = getattr(self, f"pad_{axis}_mode_{c}")
        return out

    def _setup_part(self) -> tuple[list[Segment], dict[str, float]]:
        rate = self.rate
        duration = self.cycle_time if self.excitation == "none" else None
        segments = setup_segments(rate, duration)
        matrix = self._matrix()
        first = segments[0]
        segments[0] = Segment(
            first.name, first.duration, {**self._initial_events(), **matrix, **first.targets}
        )
        return segments, matrix

    def _label(self) -> str:
        return f"{self.test_no} {self.name}"

    def setup_schedule(self) -> Schedule:
        """The test's set-up alone (the same first samples as :meth:`to_schedule`), to measure the
        set-up values relative amplitudes refer to."""
        self.validate()
        segments, matrix = self._setup_part()
        return Schedule.segments(
            segments,
            self.rate,
            initial=matrix,
            name=f"{self._label()} (set-up)",
            samples_per_loop=self.samples_per_loop,
        )

    def to_schedule(
        self,
        setup: SetupValues | Mapping[str, float] | None = None,
        catalog: VariableCatalog | None = None,
    ) -> Schedule:
        """The test as a :class:`Schedule`: set-up, hold, then the excitation's cycles (see the module).

        ``setup``: the :class:`SetupValues` of a set-up run (or just the static loads by corner, N),
        needed when the amplitude code refers to set-up values. ``catalog``: the FMU variables to
        check the resolved amplitudes against. Raises :class:`TestSpecError`.
        """
        self.validate(catalog)
        values = _setup_values(setup)
        amps = self._amplitudes(values)
        if self.code.reference:
            ref = self.code.reference

            def detail(name: str) -> str:
                if ref == "static_load":
                    c = name.split(".")[0]
                    return f" (x {c} weight {_fmt(self.weight(c))} x static load {_fmt(values.fz[c])} N)"
                return f" ({ref.replace('_', ' ')} at set-up)"

            errors = self._range_errors(amps, catalog, detail)
            if errors:
                raise errors[0]
        segments, matrix = self._setup_part()
        modes = self._test_modes()
        if self.excitation != "none":
            sweep = _sweep_segments(self.phase, amps, self.cycle_time, self.cycles, self.waveform)
            if self.hold_duration > 0:
                segments.append(Segment("hold", self.hold_duration, modes))
            else:
                sweep[0] = Segment(sweep[0].name, sweep[0].duration, {**modes, **sweep[0].targets})
            segments += sweep
        try:
            return Schedule.segments(
                segments,
                self.rate,
                initial=matrix,
                name=self._label(),
                variables=catalog,
                samples_per_loop=self.samples_per_loop,
            )
        except ScheduleError as exc:
            raise TestSpecError(
                None, None, None, "a test that makes a valid schedule", str(exc), test_no=self.test_no
            ) from exc


def _sampling_words(test: KCTest) -> str:
    """How ``test`` is sampled, for messages: ``" (1024 samples per 60 s loop)"`` or ``""``."""
    if not test.per_loop:
        return ""
    return f" ({test.samples_per_loop} samples per {_fmt(test.cycle_time)} s loop)"


def _setup_values(setup: SetupValues | Mapping[str, float] | None) -> SetupValues | None:
    if setup is None or isinstance(setup, SetupValues):
        return setup
    missing = [c for c in CORNERS if c not in setup]
    if missing:
        raise TestSpecError(
            None, None, None, "static loads for FL, FR, RL and RR (N)", f"no value for {', '.join(missing)}"
        )
    return SetupValues(fz={c: float(setup[c]) for c in CORNERS})


def _whole(n: float) -> bool:
    return abs(n - round(n)) <= 1e-6 * max(1.0, abs(n))


def _show(value: Any) -> str:
    if value is None or (isinstance(value, str) and value.strip() == ""):
        return "a blank cell"
    return repr(value)


def _safe_text(value: Any) -> str | None:
    return value if isinstance(value, str) else None


def _sweep_segments(
    phase: str, amplitudes: Mapping[str, float], period_s: float, cycles: int, waveform: str
) -> list[Segment]:
    """Every input 0 -> +A -> -A -> 0 together, ``cycles`` times (triangle ramps or a sine), in ``phase``."""
    if waveform == "triangle":
        up = dict(amplitudes)
        down = {k: -a for k, a in amplitudes.items()}
        zero = {k: 0.0 for k in amplitudes}
        cycle = [
            Segment(phase, period_s / 4, up),
            Segment(phase, period_s / 2, down),
            Segment(phase, period_s / 4, zero),
        ]
        return cycle * cycles
    omega = 2.0 * math.pi / period_s

    def wave(a: float) -> Callable[[float], float]:
        return lambda tau: a * math.sin(omega * tau)

    return [Segment(phase, period_s * cycles, {k: wave(a) for k, a in amplitudes.items()})]


# ---------------------------------------------------------------------------------------------- reading
def _open_tests_sheet(workbook: str | os.PathLike[str] | None):
    from openpyxl import load_workbook

    path = Path(workbook) if workbook is not None else default_workbook()
    name = str(path)
    if not path.is_file():
        raise TestSpecError(None, None, None, "an existing .xlsx workbook", "no such file", workbook=name)
    try:
        wb = load_workbook(path, read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises zipfile / KeyError / InvalidFileException
        raise TestSpecError(
            None, None, None, "an .xlsx workbook", f"{type(exc).__name__}: {exc}", workbook=name
        ) from None
    if TESTS_SHEET not in wb.sheetnames:
        wb.close()
        raise TestSpecError(
            None,
            None,
            None,
            f"a sheet named '{TESTS_SHEET}'",
            "sheets " + ", ".join(repr(s) for s in wb.sheetnames),
            workbook=name,
        )
    return wb, wb[TESTS_SHEET], name


def _header_map(rows: list[tuple[Any, ...]], name: str) -> dict[int, str]:
    """Column index (0-based) -> column key, from the header row."""
    from openpyxl.utils import get_column_letter

    by_heading = {_norm(spec.heading): key for key, spec in COLUMNS.items()}
    by_heading.update({_norm(spec.header): key for key, spec in COLUMNS.items()})
    header = rows[HEADER_ROW - 1] if len(rows) >= HEADER_ROW else ()
    out: dict[int, str] = {}
    for j, text in enumerate(header):
        if text is None or str(text).strip() == "":
            continue
        key = by_heading.get(_norm(str(text)))
        letter = get_column_letter(j + 1)
        if key is None:
            raise TestSpecError(
                TESTS_SHEET,
                HEADER_ROW,
                str(text),
                f"a column header of the '{COLUMNS_SHEET}' sheet",
                repr(text),
                workbook=name,
                cell=f"{letter}{HEADER_ROW}",
            )
        if key in out.values():
            raise TestSpecError(
                TESTS_SHEET,
                HEADER_ROW,
                str(text),
                "each column once",
                f"a second '{COLUMNS[key].heading}' column",
                workbook=name,
                cell=f"{letter}{HEADER_ROW}",
            )
        out[j] = key
    if "test_no" not in out.values():
        raise TestSpecError(
            TESTS_SHEET,
            HEADER_ROW,
            COLUMNS["test_no"].heading,
            f"a '{COLUMNS['test_no'].heading}' column",
            "none",
            workbook=name,
        )
    return out


def _norm(text: str) -> str:
    return " ".join(text.split()).lower()


class _Sheet:
    """The Tests sheet read once: rows, header map and the test number of each row."""

    def __init__(self, workbook: str | os.PathLike[str] | None) -> None:
        from openpyxl.utils import get_column_letter

        wb, ws, self.name = _open_tests_sheet(workbook)
        try:
            self.rows = [tuple(r) for r in ws.iter_rows(values_only=True)]
        finally:
            wb.close()
        self.columns = _header_map(self.rows, self.name)
        self.letters = {key: get_column_letter(j + 1) for j, key in self.columns.items()}
        no_col = next(j for j, k in self.columns.items() if k == "test_no")
        spec = COLUMNS["test_no"]
        self.numbers: dict[str, int] = {}  # test number -> row (1-based)
        for i in range(FIRST_ROW - 1, len(self.rows)):
            row = self.rows[i]
            if all(v is None or (isinstance(v, str) and not v.strip()) for v in row):
                continue
            rowno = i + 1
            raw = row[no_col] if no_col < len(row) else None
            cell = f"{self.letters['test_no']}{rowno}"
            try:
                number = spec.parse(raw)
            except ValueError as exc:
                raise TestSpecError(
                    TESTS_SHEET, rowno, spec.heading, str(exc), _show(raw), workbook=self.name, cell=cell
                ) from None
            if number in self.numbers:
                raise TestSpecError(
                    TESTS_SHEET,
                    rowno,
                    spec.heading,
                    f"a test number not used before (row {self.numbers[number]} has it)",
                    repr(number),
                    workbook=self.name,
                    cell=cell,
                    test_no=number,
                )
            self.numbers[number] = rowno

    def test(self, rowno: int) -> KCTest:
        row = self.rows[rowno - 1]
        values = {key: (row[j] if j < len(row) else None) for j, key in self.columns.items()}
        cells = {key: f"{letter}{rowno}" for key, letter in self.letters.items()}
        test = KCTest.from_values(values, sheet=TESTS_SHEET, row=rowno, workbook=self.name, cells=cells)
        return test.validate()


def _normalise_test_no(test_no: str | float | int) -> str:
    if isinstance(test_no, bool):
        return repr(test_no)
    if isinstance(test_no, (int, float)):
        return _number_text(test_no)
    return str(test_no).strip()


def CreateKCTest(test_no: str | float | int, workbook: str | os.PathLike[str] | None = None) -> KCTest:
    """Read test ``test_no`` (e.g. ``"3.3.1"``) from the Tests sheet of ``workbook`` and validate it.

    ``workbook`` defaults to :func:`default_workbook`. An unknown test number raises
    :class:`TestSpecError` listing the valid ones (``choices``); a bad cell raises it naming the
    sheet, row, column and cell and what was expected.
    """
    sheet = _Sheet(workbook)
    number = _normalise_test_no(test_no)
    if number not in sheet.numbers:
        valid = list(sheet.numbers)
        raise TestSpecError(
            TESTS_SHEET,
            None,
            COLUMNS["test_no"].heading,
            "one of the test numbers of the workbook: " + ", ".join(valid),
            repr(number),
            workbook=sheet.name,
            choices=valid,
        )
    return sheet.test(sheet.numbers[number])


def list_tests(workbook: str | os.PathLike[str] | None = None) -> dict[str, str]:
    """Test number -> test name of every row of the workbook's Tests sheet, in row order (not validated)."""
    sheet = _Sheet(workbook)
    j = next((j for j, k in sheet.columns.items() if k == "name"), None)
    out = {}
    for number, rowno in sheet.numbers.items():
        row = sheet.rows[rowno - 1]
        out[number] = "" if j is None or j >= len(row) or row[j] is None else str(row[j])
    return out


def read_tests(workbook: str | os.PathLike[str] | None = None) -> dict[str, KCTest]:
    """Every test of the workbook by test number, in row order (each validated)."""
    sheet = _Sheet(workbook)
    return {number: sheet.test(rowno) for number, rowno in sheet.numbers.items()}


def read_source_tests(path: str | os.PathLike[str] | None = None) -> list[KCTest]:
    """The tests of ``workbooks/src/tests.csv`` (the workbook's text source), each validated."""
    path = Path(path) if path is not None else SOURCE_DIR / "tests.csv"
    tests = []
    for lineno, row in _read_csv_rows(path):
        test = KCTest.from_values(row, sheet=path.name, row=lineno, workbook=None)
        tests.append(test.validate())
    return tests


# ---------------------------------------------------------------------------------------------- running
def run_test(
    rig: VirtualKCTestRig,
    test: KCTest,
    record_inputs: bool = False,
    progress: Callable[[float, float], None] | None = None,
) -> KCResult:
    """Run ``test`` on ``rig``: validate it; when its amplitude refers to set-up values, run its set-up
    alone and measure them; then run the whole schedule (which starts with the same set-up).

    The result's metadata gains ``test_no``, ``test_name`` and ``setup_values`` (what the amplitudes
    were resolved with: static loads in N, wheel-centre positions in m). ``progress``: called with
    (simulated s done, total s) during the whole run (see :meth:`VirtualKCTestRig.run`).
    """
    test.validate(rig.catalog)
    setup = None
    if test.needs_setup_values:
        setup = SetupValues.from_result(rig.run(test.setup_schedule()))
    schedule = test.to_schedule(setup, catalog=rig.catalog)
    result = rig.run(schedule, record_inputs=record_inputs, progress=progress)
    if setup is not None:
        measured = SetupValues.from_result(result).fz
        for c in CORNERS:
            if not math.isclose(measured[c], setup.fz[c], rel_tol=1e-9, abs_tol=1e-6):
                raise KcrigError(
                    f"run_test {test.test_no}: the set-up of the run gave a static load at {c} of "
                    f"{measured[c]:.6g} N, the set-up run {setup.fz[c]:.6g} N; the amplitudes were "
                    "resolved with the latter"
                )
    result.metadata["test_no"] = test.test_no
    result.metadata["test_name"] = test.name
    if setup is not None:
        result.metadata["setup_values"] = {
            "fz": dict(setup.fz),
            "wc_x": dict(setup.wc_x or {}),
            "wc_y": dict(setup.wc_y or {}),
        }
    return result


def sequence_schedule(
    tests: Sequence[KCTest],
    setup: SetupValues | Mapping[str, float] | None = None,
    catalog: VariableCatalog | None = None,
) -> Schedule:
    """Several tests chained in one run, state kept: the first test's set-up, then for each test a
    hold (a sample for its switches and control matrix, one for its modes, then its hold time) and
    its excitation. Phases are named ``"<test no> <phase>"``. All tests need the same sample rate
    (per loop: the same samples per loop and cycle time, or a per-loop rate equal to the others' rate).
    """
    if not tests:
        raise TestSpecError(None, None, None, "at least one test", "none")
    first = tests[0]
    values = _setup_values(setup)
    rate = first.rate
    segments, matrix = first._setup_part()
    for t in tests:
        t.validate(catalog)
        if not math.isclose(t.rate, rate, rel_tol=1e-12):
            column = COLUMNS["samples_per_loop" if t.per_loop else "sample_rate"].heading
            raise TestSpecError(None, None, column, f"a sample rate of {rate:.6g} Hz, as test {first.test_no}",
                                f"{t.rate:.6g} Hz{_sampling_words(t)}", test_no=t.test_no)
        if t.excitation == "none":
            continue
        amps = t._amplitudes(values)
        entries = {f"{c}.ctrl_{d}": float(getattr(t, f"ctrl_{d}_{c}")) for c in CORNERS for d in ("z", "roll", "pitch")}
        dt = 1.0 / rate
        # Switches and the control matrix first, then the modes: a controlled DOF must never see a
        # matrix column that is still zero (its control equation would be empty).
        segments.append(Segment(f"{t.test_no} hold", dt, {**t._initial_events(), **entries}))
        segments.append(Segment(f"{t.test_no} hold", dt, t._test_modes()))
        if t.hold_duration > 2 * dt:
            segments.append(Segment(f"{t.test_no} hold", t.hold_duration - 2 * dt, {}))
        for seg in _sweep_segments(t.phase, amps, t.cycle_time, t.cycles, t.waveform):
            segments.append(Segment(f"{t.test_no} {seg.name}", seg.duration, seg.targets))
    name = "sequence " + " ".join(t.test_no for t in tests)
    loops = {(t.samples_per_loop, t.cycle_time) for t in tests if t.excitation != "none"}
    per_loop = next(iter(loops))[0] if len(loops) == 1 else 0  # one loop length for all, or none
    try:
        return Schedule.segments(
            segments, rate, initial=matrix, name=name, variables=catalog, samples_per_loop=per_loop
        )
    except ScheduleError as exc:
        raise TestSpecError(None, None, None, "tests that chain into a valid schedule", str(exc)) from exc


def run_sequence(
    rig: VirtualKCTestRig,
    tests: Sequence[KCTest],
    record_inputs: bool = False,
    progress: Callable[[float, float], None] | None = None,
) -> KCResult:
    """Run several tests as one chain of events (one set-up, state carried from test to test: the
    settled position, stored references, friction and damping history). Each test starts with a hold:
    one sample for its switches and control matrix, one for its modes, then its hold time. Set-up
    values for relative
    amplitudes come from the first test's set-up. Metadata gains ``sequence`` (the test numbers)."""
    for t in tests:
        t.validate(rig.catalog)
    setup = None
    if any(t.needs_setup_values for t in tests):
        setup = SetupValues.from_result(rig.run(tests[0].setup_schedule()))
    result = rig.run(
        sequence_schedule(tests, setup, catalog=rig.catalog), record_inputs=record_inputs, progress=progress
    )
    result.metadata["sequence"] = [t.test_no for t in tests]
    return result


def _check_fields_match_columns() -> None:
    names = [f.name for f in dataclasses.fields(KCTest) if f.init]
    if names != list(COLUMNS):
        missing = [k for k in COLUMNS if k not in names]
        extra = [n for n in names if n not in COLUMNS]
        raise KcrigError(
            "kcengine.spec.testspec: KCTest's fields must be the columns of workbooks/src/columns.csv in order; "
            f"columns without a field: {missing}, fields without a column: {extra}"
        )


_check_fields_match_columns()
