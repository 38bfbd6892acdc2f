"""kcengine.spec, kcengine.plan.testplan and tools/build_workbook.py: the test-spec workbook, KCTest, schedules, errors.

Real .xlsx files throughout (written with openpyxl and read back); a few standard tests run on the
real FMU and are checked for physically sensible results.
"""

from __future__ import annotations

import csv
import dataclasses
import importlib.util
import math
import pickle
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from openpyxl import load_workbook
from openpyxl.utils import get_column_letter

from kcengine import spec as ts
from kcengine.errors import FmuError, KcrigError
from kcengine.plan.testplan import schedule_of
from kcengine.run import run_test
from kcengine.spec import CreateKCTest, KCTest, SetupValues, TestSpecError

ROOT = Path(__file__).resolve().parents[1]
WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
FMU = ROOT / "fmu" / "build" / "VirtualKCRig.fmu"
CORNERS = ts.CORNERS

# Set-up values like the example vehicle's, for building schedules without the FMU.
SETUP = SetupValues(
    fz={"FL": 3739.0, "FR": 3739.0, "RL": 2390.0, "RR": 2390.0},
    wc_x={"FL": 1.275, "FR": 1.275, "RL": -1.275, "RR": -1.275},
    wc_y={"FL": 0.740, "FR": -0.740, "RL": 0.730, "RR": -0.730},
)


def _load_build_tool():
    spec = importlib.util.spec_from_file_location("build_workbook", ROOT / "tools" / "build_workbook.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("build_workbook", module)
    spec.loader.exec_module(module)
    return module


build_workbook = _load_build_tool()


def _source_numbers() -> list[str]:
    with open(ROOT / "workbooks" / "src" / "tests.csv", encoding="utf-8") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return [row["test_no"] for row in rows]


STANDARD = _source_numbers()


# ---------------------------------------------------------------------------------------------- workbook
def test_workbook_regenerates_identically_from_the_sources(tmp_path):
    fresh = build_workbook.build(tmp_path / "fresh.xlsx")
    assert build_workbook.differences(fresh, WORKBOOK) == []
    assert build_workbook.main(["--check"]) == 0


def test_check_reports_a_stale_workbook(tmp_path, capsys):
    stale = tmp_path / "stale.xlsx"
    shutil.copy(WORKBOOK, stale)
    wb = load_workbook(stale)
    wb[ts.TESTS_SHEET]["C3"] = "renamed by hand"
    wb.save(stale)
    assert build_workbook.main(["--check", "--out", str(stale)]) == 1
    assert "Tests!C3" in capsys.readouterr().err


def test_workbook_write_is_atomic(tmp_path):
    out = tmp_path / "KC_TestSpec.xlsx"
    build_workbook.build(out)
    before = out.read_bytes()

    class FailingWorkbook:  # a save that dies half-way must leave the old file and no temporary
        def save(self, path):
            Path(path).write_bytes(b"partial")
            raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        build_workbook.write_atomically(FailingWorkbook(), out)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["KC_TestSpec.xlsx"]


def test_workbook_layout_units_and_data_validation():
    wb = load_workbook(WORKBOOK)
    assert wb.sheetnames == [ts.TESTS_SHEET, "Settings", "Tolerances", ts.COLUMNS_SHEET, ts.CODES_SHEET]
    ws = wb[ts.TESTS_SHEET]
    headers = [c.value for c in ws[ts.HEADER_ROW]]
    assert headers[:6] == [
        "Test no",
        "Sequence",
        "Test Name",
        "Cycle time [s]",
        "Amplitude description",
        "Amplitude code",
    ]
    assert headers == [c.heading for c in ts.COLUMNS.values()] + [c.header for c in ts.RUN_COLUMNS.values()]
    assert "Sample rate [Hz]" in headers and "Hold time [s]" in headers
    rules = {}
    for dv in ws.data_validations.dataValidation:
        for rng in dv.sqref.ranges:
            rules[get_column_letter(rng.min_col)] = dv
    letter = {c.key: get_column_letter(j) for j, c in enumerate(ts.COLUMNS.values(), 1)}
    mode = rules[letter["table_z_mode"]]
    assert (mode.type, mode.formula1) == ("list", '"0,1,2"')
    assert rules[letter["pad_y_mode_FL"]].formula1 == '"0,1"'
    assert rules[letter["brake_on_RR"]].formula1 == '"1,0"'
    assert rules[letter["amplitude_code"]].formula1.startswith(f"'{ts.CODES_SHEET}'!$A$2")
    cycle = rules[letter["cycle_time"]]
    assert (cycle.type, cycle.operator, float(cycle.formula1), float(cycle.formula2)) == (
        "decimal",
        "between",
        0.1,
        3600.0,
    )
    assert rules[letter["cycles"]].type == "whole"
    per_loop = rules[letter["samples_per_loop"]]  # 0 (at the sample rate) or N samples per loop
    assert (per_loop.type, float(per_loop.formula1), float(per_loop.formula2)) == ("whole", 0.0, 100000.0)
    # every column but free text carries validation, down to the spare rows
    free = {"test_no", "name", "amplitude_description", "phase"}
    assert set(letter[k] for k in ts.COLUMNS if k not in free) <= set(rules)
    assert next(iter(mode.sqref.ranges)).max_row >= ts.FIRST_ROW + len(STANDARD) - 1 + 50
    # the Columns sheet documents every column, the codes sheet every code
    documented = [r[2] for r in wb[ts.COLUMNS_SHEET].iter_rows(min_row=2, values_only=True)]
    assert documented == list(ts.COLUMNS) + list(ts.RUN_COLUMNS)
    codes = [
        r[0]
        for r in wb[ts.CODES_SHEET].iter_rows(
            min_row=2, max_row=len(ts.AMPLITUDE_CODES) + 1, values_only=True
        )
    ]
    assert codes == list(ts.AMPLITUDE_CODES)
    assert any(
        "static tyre vertical load" in (r[6] or "") for r in wb[ts.CODES_SHEET].iter_rows(values_only=True)
    )


def test_kctest_fields_are_the_columns():
    names = [f.name for f in __import__("dataclasses").fields(KCTest) if not f.name.startswith("_")]
    assert names == list(ts.COLUMNS)
    assert set(ts.COLUMNS["excitation"].allowed_values) == set(ts.EXCITATIONS)


# ---------------------------------------------------------------------------------------------- the library
def test_the_library_covers_kc_reference_section_3():
    tests = ts.read_tests(WORKBOOK)
    assert list(tests) == STANDARD
    by = {n: t for n, t in tests.items()}
    assert by["0"].excitation == "none"
    assert [by[f"1.{i}"].excitation for i in range(1, 5)] == ["pad_Fy"] * 4
    assert [by[f"2.{i}"].excitation for i in range(1, 9)] == ["pad_Fx"] * 4 + ["hub_Fx"] * 4
    assert all(by[f"2.{i}"].brake_on_FL for i in range(1, 5))
    assert [by[f"3.{i}"].excitation for i in range(1, 5)] == ["pad_Mz"] * 4
    for group in ("1", "2", "3"):  # in phase, anti phase, left, right
        first = [n for n in STANDARD if n.startswith(group + ".")][:4]
        assert [tuple(by[n].weight(c) for c in CORNERS) for n in first] == [
            (1, 1, 1, 1),
            (1, -1, 1, -1),
            (1, 0, 1, 0),
            (0, 1, 0, 1),
        ]
    assert by["1.1"].amplitude_code == "FZS" and by["1.1"].amplitude == 0.3
    assert by["4.1"].excitation == "table_z" and by["4.1"].phase == "bounce"
    assert by["5.1"].excitation == "table_roll" and by["5.1"].phase == "roll"
    assert [by["5.1"].table_z_mode, by["5.1"].table_roll_mode, by["5.1"].table_pitch_mode] == [2, 1, 2]
    assert by["6.1"].excitation == "table_pitch"
    assert {by[n].power_assist for n in STANDARD if n.startswith("7.")} == {True, False}
    assert by["8.1"].ctrl_quantity_FR == 1 and by["8.3"].ctrl_quantity_FL == 1


@pytest.mark.parametrize("test_no", STANDARD)
def test_every_standard_test_reads_validates_and_builds_a_schedule(test_no):
    test = CreateKCTest(test_no, workbook=WORKBOOK)
    assert test.validate() is test
    schedule = schedule_of(test, SETUP)
    assert schedule.name.startswith(test_no + " ")
    assert schedule.sample_rate == test.sample_rate
    t0, t1 = schedule.phases["setup"]
    assert t0 == 0.0
    if test.excitation == "none":
        assert schedule.stop_time == pytest.approx(test.cycle_time)
        assert set(schedule.phases) == {"setup"}
        return
    assert set(schedule.phases) == {"setup", "hold", test.phase}
    p0, p1 = schedule.phases[test.phase]
    assert p1 - p0 == pytest.approx(test.cycles * test.cycle_time)
    assert schedule.stop_time == pytest.approx(p1)
    # the excitation reaches +A and -A at the quarter and three-quarter points of each cycle
    for name, amp in test.amplitudes(SETUP).items():
        times, values = schedule.inputs[name]
        assert np.interp(p0 + test.cycle_time / 4, times, values) == pytest.approx(amp)
        assert np.interp(p0 + 3 * test.cycle_time / 4, times, values) == pytest.approx(-amp)
        assert np.interp(p1, times, values) == pytest.approx(0.0, abs=1e-12)
    # the test's modes are on from the hold phase, its switches from the start
    h0 = schedule.phases["hold"][0]
    events = {(name, t): v for t, name, v in schedule.events}
    assert events[("table_z_mode", h0)] == test.table_z_mode
    assert events[("FL.pad_y_mode", h0)] == test.pad_y_mode_FL
    assert events[("FL.brake_on", 0.0)] == test.brake_on_FL
    assert events[("coord_system_set", schedule.step_size)] is True


def test_schedule_mapping_of_lateral_compliance():
    test = CreateKCTest("1.2")  # anti phase
    amps = test.amplitudes(SETUP)
    assert amps == pytest.approx(
        {
            "FL.pad_Fy": 0.3 * 3739.0,
            "FR.pad_Fy": -0.3 * 3739.0,
            "RL.pad_Fy": 0.3 * 2390.0,
            "RR.pad_Fy": -0.3 * 2390.0,
        }
    )
    # the static loads alone are enough for FZS
    assert test.amplitudes(dict(SETUP.fz)) == amps
    schedule = schedule_of(test, SETUP)
    modes = {name: v for t, name, v in schedule.events if t == schedule.phases["hold"][0]}
    assert modes["FL.pad_x_mode"] == 1 and modes["FL.pad_y_mode"] == 0 and modes["FL.pad_yaw_mode"] == 0
    assert modes["table_z_mode"] == 1 and modes["table_roll_mode"] == 1 and modes["table_pitch_mode"] == 1


def test_schedule_mapping_of_roll_and_wheel_travel():
    roll = schedule_of(CreateKCTest("5.1"), SETUP)
    matrix = {
        c: tuple(
            float(roll.inputs[f"{c}.ctrl_{d}"][1][0]) if f"{c}.ctrl_{d}" in roll.inputs else 0.0
            for d in ("roll", "pitch", "z")
        )
        for c in CORNERS
    }
    # kc-reference section 2, columns roll, pitch, bounce
    assert matrix == {"FL": (0, -1, 1), "FR": (0, -1, 1), "RL": (0, 1, 1), "RR": (0, 1, 1)}
    for name in ("FL.ctrl_z", "RR.ctrl_pitch"):
        assert np.ptp(roll.inputs[name][1]) == 0.0  # constant through the run
    assert CreateKCTest("5.1").amplitudes()["table_roll"] == pytest.approx(math.radians(3.0))

    single = CreateKCTest("8.1")  # the commanded wheel travel at FL, FR held at its reference
    assert single.amplitudes() == pytest.approx({"FL.ctrl_travel": 0.040})
    events = {name: v for t, name, v in schedule_of(single).events if t > 0.05}
    assert events["FR.ctrl_quantity"] == 1 and events["FL.ctrl_quantity"] == 1
    assert events["table_roll_mode"] == 2 and events["table_z_mode"] == 2
    assert CreateKCTest("8.4").amplitudes() == pytest.approx({"RL.ctrl_travel": 0.040, "RR.ctrl_travel": -0.040})
    # a table roll given as relative body motion across the track (code MMTF) is resolved at set-up
    across = CreateKCTest("5.1")
    across = across.replace(amplitude_code="MMTF", amplitude=40.0)
    assert across.amplitudes(SETUP)["table_roll"] == pytest.approx(0.040 / 1.480)


def test_a_kctest_can_be_changed_after_reading():
    test = CreateKCTest("4.1")
    test = test.replace(cycles=2, waveform="sine", amplitude=20.0)
    schedule = schedule_of(test)
    p0, p1 = schedule.phases["bounce"]
    assert p1 - p0 == pytest.approx(2 * test.cycle_time)
    times, values = schedule.inputs["table_z"]
    t = p0 + 0.1 * test.cycle_time
    assert np.interp(t, times, values) == pytest.approx(0.020 * math.sin(2 * math.pi * 0.1), rel=1e-3)


# ---------------------------------------------------------------------------------------------- errors
def _bad_copy(tmp_path, test_no: str, key: str, value) -> tuple[Path, int, str]:
    """A copy of the workbook with one cell of test ``test_no`` changed; (path, row, cell)."""
    path = tmp_path / "bad.xlsx"
    wb = load_workbook(WORKBOOK)
    ws = wb[ts.TESTS_SHEET]
    col = list(ts.COLUMNS).index(key) + 1
    row = next(r for r in range(ts.FIRST_ROW, ws.max_row + 1) if ws.cell(row=r, column=1).value == test_no)
    ws.cell(row=row, column=col).value = value  # (value=None in cell() would leave the cell as it is)
    wb.save(path)
    return path, row, f"{get_column_letter(col)}{row}"


BAD_CELLS = [
    ("4.1", "table_z_mode", 3, "0 (released), 1 (position), 2 (controlled)"),
    ("4.1", "cycle_time", "slow", "a number within [0.1, 3600] s"),
    ("4.1", "cycle_time", -5, "a number within [0.1, 3600] s"),
    ("1.1", "amplitude_code", "XYZ", "an amplitude code"),
    ("1.1", "excitation", "pad_Fz", "one of none, table_z"),
    ("7.1", "power_assist", "maybe", "1 (on) or 0 (off)"),
    ("4.1", "name", None, "the column is required"),
    ("4.1", "cycles", 1.5, "an integer within [1, 1000]"),
    ("4.1", "phase", "Bounce!", "lower-case letters"),
    # rules across columns name the cell at fault
    ("1.1", "pad_y_mode_FL", 1, "0 (force) for excitation pad_Fy at FL"),
    ("1.1", "amplitude_code", "MM", "a force code for excitation pad_Fy"),
    ("4.1", "sequence", 5, "4, the first field of test number 4.1"),
    ("2.1", "brake_on_FR", 0, "1 (on) for excitation pad_Fx at FR"),
    ("3.1", "tyre_mode", 2, "a tyre mode that carries pad_Mz"),
    ("4.1", "weight_RL", 1, "corner weights apply to pad, hub and wheel_travel excitations"),
    ("4.1", "amplitude", 400, "within the range of the FMU input table_z"),
    ("6.1", "table_pitch_mode", 2, "1 (position) for excitation table_pitch"),
    ("1.1", "cycle_time", 45.001, "a whole number of samples at 100 Hz"),
    ("4.1", "samples_per_loop", 1.5, "an integer within [0, 100000] samples"),
    ("4.1", "samples_per_loop", 1022, "a multiple of 4"),
    ("8.1", "ctrl_quantity_FL", 0, "1 (travel) for excitation wheel_travel at FL"),
]


@pytest.mark.parametrize(
    ("test_no", "key", "value", "expected"), BAD_CELLS, ids=[f"{t}-{k}-{v}" for t, k, v, _ in BAD_CELLS]
)
def test_a_bad_cell_names_sheet_row_column_and_what_was_expected(tmp_path, test_no, key, value, expected):
    path, row, cell = _bad_copy(tmp_path, test_no, key, value)
    with pytest.raises(TestSpecError) as info:
        CreateKCTest(test_no, workbook=path)
    err = info.value
    assert isinstance(err, ValueError) and isinstance(err, KcrigError)
    assert (err.sheet, err.row, err.column, err.cell) == (ts.TESTS_SHEET, row, ts.COLUMNS[key].heading, cell)
    assert expected in err.expected
    assert err.workbook == str(path) and err.test_no == test_no
    text = str(err)
    assert (
        f"sheet 'Tests', row {row} (test {test_no}), column '{ts.COLUMNS[key].heading}', cell Tests!{cell}" in text
    )
    assert "expected " + err.expected in text
    # other tests of the same workbook still read
    CreateKCTest("0", workbook=path)


def test_an_unknown_test_number_lists_the_valid_ones():
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("9.9", workbook=WORKBOOK)
    err = info.value
    assert err.choices == tuple(STANDARD)
    assert err.got == "'9.9'" and err.column == "Test no"
    assert "0, 1.1, 1.2" in str(err) and "8.4" in str(err)


def test_test_numbers_typed_as_numbers(tmp_path):
    assert CreateKCTest(1.1).test_no == "1.1"
    assert CreateKCTest(0).test_no == "0"
    path, _, _ = _bad_copy(tmp_path, "5.2", "test_no", 5.2)  # a number cell, as Excel makes of 5.2 typed
    assert CreateKCTest("5.2", workbook=path).name.startswith("Roll")


def test_workbook_level_errors(tmp_path):
    with pytest.raises(TestSpecError, match="no such file"):
        CreateKCTest("1.1", workbook=tmp_path / "missing.xlsx")
    path = tmp_path / "header.xlsx"
    wb = load_workbook(WORKBOOK)
    wb[ts.TESTS_SHEET]["D1"] = "Cycle tme [s]"
    wb.save(path)
    with pytest.raises(TestSpecError) as info:
        CreateKCTest("1.1", workbook=path)
    assert (info.value.row, info.value.cell, info.value.got) == (1, "D1", "'Cycle tme [s]'")
    path, row, _ = _bad_copy(tmp_path, "1.2", "test_no", "1.1")
    with pytest.raises(TestSpecError, match=f"row {row} .*not used before") as info:
        CreateKCTest("1.1", workbook=path)
    path = tmp_path / "nosheet.xlsx"
    wb = load_workbook(WORKBOOK)
    wb[ts.TESTS_SHEET].title = "Tests old"
    wb.save(path)
    with pytest.raises(TestSpecError, match="a sheet named 'Tests'"):
        CreateKCTest("1.1", workbook=path)


def test_a_kctest_is_frozen_and_every_change_is_validated():
    test = CreateKCTest("4.1")
    with pytest.raises(dataclasses.FrozenInstanceError):
        test.cycles = 0
    with pytest.raises(TestSpecError) as info:
        test.replace(cycles=0)
    err = info.value
    assert err.sheet is None and err.cell is None and err.column == "Number of cycles"
    assert "set on the KCTest" in err.got
    assert test.cycles == 1  # the original is unchanged
    with pytest.raises(TestSpecError) as info:
        test.replace(excitation="pad_Fy")  # now the weights and the code do not fit
    assert [p.column for p in info.value.problems][:2] == ["Amplitude code", "FL weight"]
    with pytest.raises(TestSpecError, match="a KCTest field"):
        test.replace(cycels=2)


def test_relative_amplitudes_need_set_up_values():
    test = CreateKCTest("1.1")
    assert test.needs_setup_values
    with pytest.raises(TestSpecError, match="run_test"):
        schedule_of(test)
    across = CreateKCTest("5.1")
    across = across.replace(amplitude_code="MMTF", amplitude=40.0)
    with pytest.raises(KcrigError, match="wheel-centre positions"):
        schedule_of(across, {"FL": 1.0, "FR": 1.0, "RL": 1.0, "RR": 1.0})
    test = test.replace(amplitude=20.0)  # 20 x static load: beyond the pad's force range
    with pytest.raises(TestSpecError, match=r"FL.pad_Fy.*x static load 3739 N") as info:
        schedule_of(test, SETUP)
    assert info.value.column == "Amplitude [code unit]"


def test_source_errors_name_the_csv_line(tmp_path):
    bad = tmp_path / "tests.csv"
    bad.write_text("# comment\ntest_no,sequence,name,table_z_mode\n0,0,Set-up,1\n4.1,4,Bounce,7\n")
    with pytest.raises(TestSpecError) as info:
        ts.read_source_tests(bad)
    assert (info.value.sheet, info.value.row, info.value.column) == ("tests.csv", 4, "Table z mode")


def test_test_spec_error_pickles_with_its_fields():
    err = TestSpecError(
        "Tests",
        5,
        "Table z mode",
        "one of 0, 1, 2",
        "3",
        workbook="w.xlsx",
        cell="R5",
        test_no="4.1",
        choices=("0", "1.1"),
    )
    copy = pickle.loads(pickle.dumps(err))
    assert type(copy) is TestSpecError and str(copy) == str(err)
    for name in TestSpecError._fields:
        assert getattr(copy, name) == getattr(err, name)
    assert str(err) == (
        "workbook 'w.xlsx', sheet 'Tests', row 5 (test 4.1), column 'Table z mode', cell Tests!R5: "
        "expected one of 0, 1, 2, got 3"
    )


# ---------------------------------------------------------------------------------------------- the real FMU
@pytest.fixture(scope="module")
def rig():
    """The rig on the real FMU; the FMU may be being rebuilt by a parallel job, so wait a little for it."""
    from kcengine import VirtualKCTestRig

    deadline = time.monotonic() + 120.0
    while True:
        try:
            if FMU.is_file():
                r = VirtualKCTestRig(FMU)
                break
        except FmuError:
            pass
        if time.monotonic() > deadline:
            pytest.fail(f"{FMU} is missing or unreadable: build it with '.venv/bin/python fmu/build.py'")
        time.sleep(2.0)
    yield r
    r.close()


def test_lateral_compliance_in_phase_reaches_the_commanded_fraction_of_the_static_load(rig):
    result = run_test(rig, CreateKCTest("1.1"))
    assert result.metadata["test_no"] == "1.1"
    mask = result.phase_mask("lateral")
    for c in CORNERS:
        fz0 = result.setup_offset(f"{c} Fz")
        assert fz0 == pytest.approx(result.metadata["setup_values"]["fz"][c])
        assert fz0 > 1000.0
        fy = result.get_channel(f"{c} Fy")[mask]
        assert fy.max() == pytest.approx(0.3 * fz0, rel=1e-9)
        assert fy.min() == pytest.approx(-0.3 * fz0, rel=1e-9)
        assert np.argmax(fy) < np.argmin(fy)  # +A first, in phase at every corner
        y = result.get_channel(f"{c} wheel centre y")[mask]
        assert y[np.argmax(fy)] > 0 > y[np.argmin(fy)]  # the wheel gives way in the direction of the load
        # the set-up and hold phases carry no lateral load
        assert np.abs(result.get_channel(f"{c} Fy")[result.phase_mask("setup")]).max() < 1e-6


def test_roll_with_constant_axle_load_keeps_the_axle_loads_within_half_a_percent(rig):
    result = run_test(rig, CreateKCTest("5.1"))
    mask = result.phase_mask("roll")
    fz = {c: result.get_channel(f"{c} Fz")[mask] for c in CORNERS}
    fz0 = {c: result.setup_offset(f"{c} Fz") for c in CORNERS}
    for axle in (("FL", "FR"), ("RL", "RR")):
        ratio = (fz[axle[0]] + fz[axle[1]]) / (fz0[axle[0]] + fz0[axle[1]])
        assert np.abs(ratio - 1.0).max() < 0.005
    roll = result.get_channel("table roll")[mask]
    assert roll.max() == pytest.approx(3.0) and roll.min() == pytest.approx(-3.0)
    k = int(np.argmax(roll))  # left side up: left wheels in rebound, right wheels in bump
    assert (
        result.get_channel("FL wheel travel")[mask][k]
        < -10
        < 10
        < result.get_channel("FR wheel travel")[mask][k]
    )
    # the controller worked for it: the table moved in bounce and pitch
    assert np.abs(result.get_channel("table z")[mask]).max() > 0.01


def test_single_wheel_travel_holds_the_other_wheel_of_the_axle(rig):
    result = run_test(rig, CreateKCTest("8.1"))
    mask = result.phase_mask("single_wheel")
    assert np.abs(result.get_channel("FR wheel travel")[mask]).max() < 1e-3  # mm
    assert np.abs(result.get_channel("FL wheel travel")[mask]).max() == pytest.approx(40.0, abs=1e-3)


def test_the_whole_standard_library_runs(rig):
    """Every test of the workbook runs to its end in equilibrium: every sample finite, the solver's
    residual within its tolerance and its iterations under the cap at every sample, the test's
    excitation phase recorded; and no step needed a retry in smaller steps (a step the FMU discards
    is retried; the standard tests should never need it)."""
    tolerance = rig.catalog["solver_tolerance"].start
    cap = rig.catalog["solver_max_iterations"].start
    for test_no, test in ts.read_tests(WORKBOOK).items():
        result = run_test(rig, test)
        assert result.metadata["test_no"] == test_no
        assert result.time[-1] == pytest.approx(result.schedule.stop_time, abs=1e-9), test_no
        assert np.isfinite(result.data).all(), test_no
        assert result.get_channel("solver residual").max() <= tolerance, test_no
        assert result.get_channel("solver iterations").max() < cap, test_no
        if test.excitation != "none":
            assert test.phase in result.phases, test_no
        assert result.metadata["discarded_steps"] == 0 and result.metadata["substeps"] == 0, test_no
        assert np.isfinite(result.to_dataframe().to_numpy()).all(), test_no
