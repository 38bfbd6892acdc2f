"""Builds and runs the C tests of the FMU's vehicle-file reader under AddressSanitizer and UBSan.

Covers fmu/tools/gen_vehicle_schema.py (run into a temporary directory), fmu/src/json.c and
fmu/src/vehicle_file.c: the C test programs in tests/c, plus schema-driven checks that write one vehicle
file per key and case (missing, wrong type, out of range, unknown sibling, bounds) and compare the C
reader's messages and SI values with what vehicle_schema.csv says.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
GENERATOR = REPO_ROOT / "fmu" / "tools" / "gen_vehicle_schema.py"
SCHEMA_CSV = REPO_ROOT / "kcengine" / "data" / "vehicle_schema.csv"
COMPACT_CAR = REPO_ROOT / "vehicles" / "compact_car.json"
SRC_DIR = REPO_ROOT / "fmu" / "src"
C_TEST_DIR = REPO_ROOT / "tests" / "c"

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-g", "-fsanitize=address,undefined",
          "-fno-omit-frame-pointer"]
SANITIZER_MARKERS = ("AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer", "runtime error:")
SANITIZER_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1",
}
# Independent statement of the rules of the brief: SI factor per file unit, unit suffixes of field names.
UNIT_FACTORS = {"mm": 1e-3, "deg": math.pi / 180.0, "kg": 1.0, "N/mm": 1e3, "N.m/deg": 180.0 / math.pi,
                "mm/rev": 1e-3, "-": 1.0, "N": 1.0, "N.m": 1.0, "s": 1.0}
FIELD_SUFFIXES = ("_Nm_per_deg", "_Nm", "_N_per_mm", "_kg", "_mm", "_deg", "_N", "_s")


@dataclass(frozen=True)
class Build:
    """The generated sources and the compiled test programs."""

    gen_dir: Path
    test_json: Path
    test_vehicle_file: Path


@dataclass(frozen=True)
class Row:
    """One key of vehicle_schema.csv as the tests read it."""

    line: int
    key: str
    type: str
    unit: str
    min: float | None
    max: float | None
    required: bool
    description: str
    when: tuple[str, tuple[str, ...]] | None = None  # required "when KEY=A|B": the chooser and its values

    @property
    def enum_values(self) -> list[str]:
        """Allowed values of an enum key."""
        return self.type[len("enum:"):].split("|") if self.type.startswith("enum:") else []


def schema_rows(path: Path = SCHEMA_CSV) -> list[Row]:
    """The keys of the schema, read independently of the generator."""
    numbered = [(n, line) for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
                if line.strip() and not line.startswith("#")]
    reader = csv.DictReader([line for _, line in numbered])
    rows = []
    for (number, _), rec in zip(numbered[1:], reader, strict=True):
        when = None
        if rec["required"].startswith("when "):
            chooser, _, values = rec["required"][len("when "):].partition("=")
            when = (chooser, tuple(values.split("|")))
        rows.append(Row(number, rec["key"], rec["type"], rec["unit"],
                        float(rec["min"]) if rec["min"] else None, float(rec["max"]) if rec["max"] else None,
                        rec["required"] != "no", rec["description"], when))
    return rows


EXAMPLES = (COMPACT_CAR, COMPACT_CAR.parent / "compact_car_two_link.json", COMPACT_CAR.parent / "sedan_dw_front.json",
            COMPACT_CAR.parent / "sedan_multilink.json", COMPACT_CAR.parent / "pickup_solid_axle.json",
            COMPACT_CAR.parent / "pickup_solid_axle_panhard.json", COMPACT_CAR.parent / "pickup_solid_axle_watt.json")
"""The example vehicles: between them every variant a conditional key belongs to."""


def applies(row: Row, doc: dict[str, Any]) -> bool:
    """Whether ``row`` belongs to the variant of ``doc`` (always, unless it is conditional): the chooser's
    value, its first when absent, is one of the row's."""
    if row.when is None:
        return True
    chooser, values = row.when
    choices = next(r for r in schema_rows() if r.key == chooser).enum_values
    value = choices[0] if _absent(doc, chooser) else _get(doc, chooser)
    return value in values


def base_for(row: Row) -> dict[str, Any]:
    """An example vehicle of the variant ``row`` belongs to."""
    for path in EXAMPLES:
        doc = json.loads(path.read_text(encoding="utf-8"))
        if applies(row, doc):
            return doc
    raise AssertionError(f"no example vehicle uses key {row.key!r} ({row.when})")


def expected_field(key: str) -> str:
    """Field name rule of the brief: '.' -> '_' and the unit suffix stripped."""
    for suffix in FIELD_SUFFIXES:
        if key.endswith(suffix):
            key = key[: -len(suffix)]
            break
    return key.replace(".", "_")


def _run(cmd: Sequence[str | os.PathLike[str]], cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.update(SANITIZER_ENV)
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=600, check=False)


def _assert_clean(result: subprocess.CompletedProcess[str], what: str) -> None:
    output = result.stdout + result.stderr
    markers = [m for m in SANITIZER_MARKERS if m in output]
    assert not markers, f"{what}: sanitizer report ({', '.join(markers)}):\n{output[-6000:]}"
    assert result.returncode == 0, f"{what}: exit code {result.returncode}:\n{output[-6000:]}"


def _compile(gcc: str, sources: Sequence[Path], include_dirs: Sequence[Path], out: Path) -> None:
    cmd = [gcc, *CFLAGS, *[f"-I{d}" for d in include_dirs], *[str(s) for s in sources], "-o", str(out), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    if result.returncode != 0:
        pytest.fail(f"compiling {out.name} failed:\n{' '.join(cmd)}\n{result.stdout}{result.stderr}")


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Build:
    """Runs the generator into a temporary directory and compiles both C test programs."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc was not found on PATH: the C vehicle-reader tests need gcc (with libasan and "
                    "libubsan) to compile fmu/src/json.c and fmu/src/vehicle_file.c")
    out = tmp_path_factory.mktemp("c_vehicle_reader")
    gen_dir = out / "gen"
    result = subprocess.run([sys.executable, str(GENERATOR), str(gen_dir)], capture_output=True, text=True,
                            timeout=120, check=False)
    assert result.returncode == 0, f"generator failed:\n{result.stdout}{result.stderr}"
    includes = [SRC_DIR, gen_dir]
    test_json = out / "test_json"
    _compile(gcc, [C_TEST_DIR / "test_json.c", SRC_DIR / "json.c"], includes, test_json)
    test_vehicle_file = out / "test_vehicle_file"
    _compile(gcc, [C_TEST_DIR / "test_vehicle_file.c", SRC_DIR / "json.c", SRC_DIR / "vehicle_file.c",
                   gen_dir / "kc_vehicle_schema.c"], includes, test_vehicle_file)
    return Build(gen_dir, test_json, test_vehicle_file)


def _assert_all_passed(result: subprocess.CompletedProcess[str], what: str) -> None:
    _assert_clean(result, what)
    match = re.search(r"^(\d+) passed, (\d+) failed$", result.stdout, re.MULTILINE)
    assert match is not None, f"{what}: no summary line:\n{result.stdout[-4000:]}"
    assert int(match.group(2)) == 0 and int(match.group(1)) > 0, result.stdout[-4000:]


def test_c_json(build: Build, tmp_path: Path) -> None:
    """tests/c/test_json.c passes with no sanitizer report."""
    _assert_all_passed(_run([build.test_json], cwd=tmp_path), "test_json")


def test_c_vehicle_file(build: Build, tmp_path: Path) -> None:
    """tests/c/test_vehicle_file.c passes with no sanitizer report."""
    result = _run([build.test_vehicle_file, COMPACT_CAR, tmp_path], cwd=tmp_path)
    _assert_all_passed(result, "test_vehicle_file")


# --- the generated header ----------------------------------------------------------------------


def test_generated_fields_follow_the_naming_rule(build: Build) -> None:
    """One field per key: name from the key, type from the schema type."""
    header = (build.gen_dir / "kc_vehicle_schema.h").read_text(encoding="ascii")
    rows = schema_rows()
    for row in rows:
        field = expected_field(row.key)
        if row.type == "string":
            decl = f"char {field}[KC_VEHICLE_STRING_CAPACITY];"
        elif row.type == "vec3":
            decl = f"double {field}[3];"
        elif row.type == "number":
            decl = f"double {field};"
        elif row.type == "curve":
            decl = f"KcVehicleCurve {field};"
        else:
            decl = f"int {field};"
        assert re.search(rf"^\s+{re.escape(decl)}$", header, re.MULTILINE), f"{row.key}: no '{decl}'"
    assert f"#define KC_VEHICLE_N_KEYS {len(rows)}\n" in header
    assert "#define KC_VEHICLE_STRING_CAPACITY 1024" in header
    body = re.search(r"typedef struct KcVehicleParams \{(.*?)\} KcVehicleParams;", header, re.DOTALL)
    assert body is not None
    fields = re.sub(r"/\*.*?\*/", "", body.group(1), flags=re.DOTALL)
    assert "*" not in fields, "KcVehicleParams has a pointer"
    for example in ("double mass_total;", "double front_spring_rate;",
                    "double front_anti_roll_bar_torsional_rate;",
                    "double front_steering_rack_travel_per_rev;",
                    "double front_hardpoints_lca_front[3];", "int front_template;"):
        assert example in header


def test_generated_enum_constants(build: Build) -> None:
    """KC_<FIELD>_<VALUE> constants, 0-based in schema order."""
    header = (build.gen_dir / "kc_vehicle_schema.h").read_text(encoding="ascii")
    assert "#define KC_FRONT_TEMPLATE_MACPHERSONSTRUT 0\n" in header
    assert "#define KC_REAR_TEMPLATE_TWISTBEAM 0\n" in header
    for row in schema_rows():
        for index, value in enumerate(row.enum_values):
            assert f"#define KC_{expected_field(row.key).upper()}_{value.upper()} {index}\n" in header


def test_generator_is_deterministic(build: Build, tmp_path: Path) -> None:
    """Running the generator again gives the same files."""
    result = subprocess.run([sys.executable, str(GENERATOR), str(tmp_path)], capture_output=True, text=True,
                            timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    for name in ("kc_vehicle_schema.h", "kc_vehicle_schema.c"):
        assert (tmp_path / name).read_bytes() == (build.gen_dir / name).read_bytes()
        text = (tmp_path / name).read_text(encoding="ascii")
        assert "\t" not in text


def _run_generator_on(tmp_path: Path, csv_text: str) -> subprocess.CompletedProcess[str]:
    schema = tmp_path / "schema.csv"
    schema.write_text(csv_text, encoding="utf-8")
    return subprocess.run([sys.executable, str(GENERATOR), str(tmp_path / "gen"), "--schema", str(schema)],
                          capture_output=True, text=True, timeout=120, check=False)


def test_generator_fails_on_unknown_unit_with_the_row_number(tmp_path: Path) -> None:
    """An unknown unit stops the generator, naming the line of the row."""
    lines = SCHEMA_CSV.read_text(encoding="utf-8").splitlines(keepends=True)
    number = next(i for i, line in enumerate(lines, start=1)
                  if line.startswith("front.spring.rate_N_per_mm,"))
    lines[number - 1] = lines[number - 1].replace(",N/mm,", ",N/cm,", 1)
    result = _run_generator_on(tmp_path, "".join(lines))
    assert result.returncode != 0
    assert f"line {number}" in result.stderr
    assert "unknown unit 'N/cm'" in result.stderr
    assert "front.spring.rate_N_per_mm" in result.stderr
    assert not (tmp_path / "gen" / "kc_vehicle_schema.h").exists()


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ("x.a_mm,length,mm,,,yes,Bad type", "unknown type 'length'"),
        ("mass.total_kg,number,kg,1,2,yes,Again", "duplicate key 'mass.total_kg'"),
        ("x.a_mm,number,mm,5,1,yes,Bounds", "min 5 is greater than max 1"),
        ("x.a_mm,number,mm,low,1,yes,Bounds", "min must be a number or empty, got 'low'"),
        ("x.a_mm,number,mm,,,maybe,Required", "required must be 'yes', 'no' or 'when KEY=VALUE|VALUE...'"),
        ("x.a_mm,number,mm,,,when x.none=a,Required", "'when x.none=...' needs an enum key 'x.none'"),
        ("x.a_mm,number,mm,,,when front.lower_arm=three_link,Required",
         "'three_link' is not a value of 'front.lower_arm' (a_arm|two_link)"),
        ("x.a_mm,number,mm,,,when name=a,Required", "'when name=...' needs an enum key 'name'"),
        ("mass.total_deg,number,deg,,,yes,Collides", "gives the field name 'mass_total'"),
        ("mass.total_kg.x,number,kg,,,yes,Inside", "lies inside key 'mass.total_kg'"),
        ("x.rate_N_per_mm,number,mm,,,yes,Suffix", "ends in '_N_per_mm' but the unit is 'mm'"),
        ("x.name,string,mm,,,yes,Unit", "a string key must have unit '-'"),
        ("x.kind,enum:A|A,-,,,yes,Repeat", "enum values repeat"),
        ("x.kind,enum:A|b-c,-,,,yes,Name", "enum value 'b-c' is not a name"),
        ("x.1a,number,-,,,yes,Name", "segment '1a' is not a name"),
        ("x.a,number,-,,,yes", "expected 7 columns, got 6"),
    ],
)
def test_generator_rejects_bad_rows(tmp_path: Path, row: str, message: str) -> None:
    """Each kind of bad row fails with the line number of that row."""
    text = SCHEMA_CSV.read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text += "\n"
    number = len(text.splitlines()) + 1
    result = _run_generator_on(tmp_path, text + row + "\n")
    assert result.returncode != 0
    assert f"line {number}" in result.stderr, result.stderr
    assert message in result.stderr, result.stderr


# --- schema-driven checks of the reader --------------------------------------------------------------


def _get(doc: dict[str, Any], key: str) -> Any:
    node: Any = doc
    for part in key.split("."):
        node = node[part]
    return node


def _set(doc: dict[str, Any], key: str, value: Any) -> None:
    """Sets a dotted key, making the groups it lies in when absent (a key of a group the example has not)."""
    parts = key.split(".")
    node = doc
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value


def _absent(doc: dict[str, Any], key: str) -> bool:
    try:
        _get(doc, key)
    except KeyError:
        return True
    return False


def _delete(doc: dict[str, Any], key: str) -> None:
    parts = key.split(".")
    node = doc
    for part in parts[:-1]:
        node = node[part]
    del node[parts[-1]]


def _g(value: float) -> str:
    return f"{value:.10g}"


def _expect_number(row: Row) -> str:
    unit = "" if row.unit == "-" else " " + row.unit
    if row.min is not None and row.max is not None:
        return f"a number in [{_g(row.min)}, {_g(row.max)}]{unit}"
    if row.min is not None:
        return f"a number >= {_g(row.min)}{unit}"
    if row.max is not None:
        return f"a number <= {_g(row.max)}{unit}"
    return f"a number in {row.unit}" if row.unit != "-" else "a number"


def _curve_units(row: Row) -> tuple[str, str]:
    x_unit, f_unit = row.unit.split("->")
    return x_unit, f_unit


def _expect_kind(row: Row) -> str:
    if row.type == "string":
        return "a string"
    if row.type == "curve":
        return "a table of 2 to 32 [deflection, force] pairs ({}, {})".format(*_curve_units(row))
    if row.type == "number":
        return f"a number in {row.unit}" if row.unit != "-" else "a number"
    if row.type == "vec3":
        return f"an array of 3 numbers in {row.unit}" if row.unit != "-" else "an array of 3 numbers"
    return "one of " + ", ".join(f"'{v}'" for v in row.enum_values)


def _expect_wrong_type(row: Row, got: str) -> str:
    if row.type == "string":
        return f"key '{row.key}': expected a string, got {got}"
    if row.type == "number":
        return f"key '{row.key}': expected {_expect_number(row)}, got {got}"
    if row.type == "vec3":
        unit = f" ({row.unit})" if row.unit != "-" else ""
        return f"key '{row.key}': expected an array of 3 numbers{unit}, got {got}"
    if row.type == "curve":
        return f"key '{row.key}': expected {_expect_kind(row)}, got {got}"
    return f"key '{row.key}': expected {_expect_kind(row)}, got {got}"


def _outside(bound: float, direction: int) -> float:
    return bound + direction * max(1.0, abs(bound)) * 0.5


def _check_files(build: Build, tmp_path: Path, docs: Sequence[dict[str, Any]]) -> list[str]:
    """Writes each document and loads them all with the C reader; returns 'OK' or the message per file."""
    paths = []
    for i, doc in enumerate(docs):
        path = tmp_path / f"case_{i:03d}.json"
        path.write_text(json.dumps(doc, indent=2), encoding="utf-8")
        paths.append(path)
    return check_paths(build, tmp_path, paths)


def check_paths(build: Build, tmp_path: Path, paths: Sequence[Path]) -> list[str]:
    """Loads the files with the C reader; returns 'OK' or the message (after the file name) per file."""
    result = _run([build.test_vehicle_file, "--check", *paths], cwd=tmp_path)
    _assert_clean(result, "test_vehicle_file --check")
    lines = result.stdout.splitlines()
    assert len(lines) == len(paths), result.stdout
    out = []
    for path, line in zip(paths, lines, strict=True):
        if line == "OK":
            out.append("OK")
        else:
            prefix = f"ERROR vehicle file '{path}': "
            assert line.startswith(prefix), line
            out.append(line[len(prefix):])
    return out


def _cases_of(row: Row, base: dict[str, Any]) -> Iterator[tuple[dict[str, Any], str]]:
    """(document, expected message) for one key of the schema and every error kind."""
    rows = schema_rows()
    if row.when is not None:  # a key of one variant: tried on an example of it, and refused on another
        chooser, values = row.when
        other = next((json.loads(p.read_text(encoding="utf-8")) for p in EXAMPLES
                      if not applies(row, json.loads(p.read_text(encoding="utf-8")))), None)
        if other is not None:
            choices = next(r for r in rows if r.key == chooser).enum_values
            value = choices[0] if _absent(other, chooser) else _get(other, chooser)
            _set(other, row.key, [0.0, 1.0, 0.0] if row.type == "vec3" else 1)
            yield other, (f"key '{row.key}': not used when '{chooser}' is '{value}' (it belongs to "
                          f"'{chooser}' = {'|'.join(values)}); remove it")
        base = base_for(row)
    # missing
    if row.required:
        doc = copy.deepcopy(base)
        _delete(doc, row.key)
        condition = ""
        if row.when is not None:
            chooser = row.when[0]
            default = next(r for r in rows if r.key == chooser).enum_values[0]
            condition = f", required when '{chooser}' is '{default if _absent(base, chooser) else _get(base, chooser)}'"
        yield doc, f"missing key '{row.key}' ({row.description}: {_expect_kind(row)}){condition}"
    # unknown sibling, one edit away from the key
    doc = copy.deepcopy(base)
    _set(doc, row.key + "x", 1)
    yield doc, f"unknown key '{row.key}x' (did you mean '{row.key}'?)"
    # wrong types
    for value, got in (({"a": 1}, "an object"), (True, "a boolean"), (None, "null")):
        doc = copy.deepcopy(base)
        _set(doc, row.key, value)
        yield doc, _expect_wrong_type(row, got)
    doc = copy.deepcopy(base)
    if row.type == "string" or row.enum_values:
        _set(doc, row.key, 5)
        yield doc, _expect_wrong_type(row, "a number")
    else:
        _set(doc, row.key, "5")
        yield doc, _expect_wrong_type(row, "a string")
    # enum value not in the list
    if row.enum_values:
        doc = copy.deepcopy(base)
        _set(doc, row.key, row.enum_values[0] + "X")
        yield doc, f"key '{row.key}': expected {_expect_kind(row)}, got '{row.enum_values[0]}X'"
    # out of range, below and above
    for bound, direction in ((row.min, -1), (row.max, 1)):
        if bound is None or row.type not in ("number", "vec3"):
            continue
        value = _outside(bound, direction)
        doc = copy.deepcopy(base)
        if row.type == "number":
            _set(doc, row.key, value)
            yield doc, f"key '{row.key}': expected {_expect_number(row)}, got {json.dumps(value)}"
        else:
            vec = [0.0, 0.0, 0.0] if _absent(base, row.key) else list(_get(base, row.key))
            vec[1] = value
            _set(doc, row.key, vec)
            yield doc, (f"key '{row.key}', component 2 (y): expected {_expect_number(row)}, "
                        f"got {json.dumps(value)}")


def test_every_key_and_error_kind(build: Build, tmp_path: Path) -> None:
    """Missing, unknown, wrong type, bad enum value and out of range, for every key of the schema."""
    base = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
    cases = [case for row in schema_rows() for case in _cases_of(row, base)]
    assert len(cases) > 5 * len(schema_rows())
    results = _check_files(build, tmp_path, [doc for doc, _ in cases])
    wrong = [f"  expected: {expect}\n  got:      {got}"
             for (_, expect), got in zip(cases, results, strict=True) if got != expect]
    assert not wrong, f"{len(wrong)} of {len(cases)} cases differ:\n" + "\n".join(wrong[:20])


def _at_bounds(base: dict[str, Any], which: str) -> dict[str, Any]:
    doc = copy.deepcopy(base)
    for row in schema_rows():
        bound = row.min if which == "min" else row.max
        if bound is None or not applies(row, doc):
            continue
        if row.type == "number":
            _set(doc, row.key, bound)
        elif row.type == "vec3":
            _set(doc, row.key, [bound, bound, bound])
    return doc


def _dump(build: Build, tmp_path: Path, doc: dict[str, Any], name: str) -> dict[str, tuple[str, list[str]]]:
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")
    result = _run([build.test_vehicle_file, "--dump", path], cwd=tmp_path)
    _assert_clean(result, f"test_vehicle_file --dump {name}")
    values: dict[str, tuple[str, list[str]]] = {}
    for line in result.stdout.splitlines():
        key, kind, *rest = line.split(" ")
        values[key] = (kind, rest)
    return values


@pytest.mark.parametrize("source", ["compact_car", "min", "max"])
def test_si_values_of_every_key(build: Build, tmp_path: Path, source: str) -> None:
    """Every key is stored at its field in SI: file value * factor of its unit (bounds are inclusive)."""
    base = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
    doc = base if source == "compact_car" else _at_bounds(base, source)
    dumped = _dump(build, tmp_path, doc, f"{source}.json")
    rows = schema_rows()
    assert list(dumped) == [row.key for row in rows]
    for row in rows:
        kind, values = dumped[row.key]
        if row.type == "curve":  # optional: not in the example vehicle; see test_curve_tables_in_si
            assert (kind, values) == ("curve", ["0"]), row.key
            continue
        if (not row.required or not applies(row, doc)) and _absent(doc, row.key):  # left out: 0 (an enum: its first value)
            left_out = {"enum": [0.0], "vec3": [0.0, 0.0, 0.0]}.get(kind, [0.0])
            assert (kind, [float(v) for v in values]) == (row.type.split(":")[0], left_out), row.key
            continue
        value = _get(doc, row.key)
        if row.type == "string":
            assert kind == "string" and " ".join(values) == value
        elif row.type.startswith("enum:"):
            assert kind == "enum" and int(values[0]) == row.enum_values.index(value)
        elif row.type == "number":
            assert kind == "number"
            expect_si = value * UNIT_FACTORS[row.unit]
            assert float(values[0]) == pytest.approx(expect_si, rel=1e-15, abs=0.0), row.key
        else:
            assert kind == "vec3"
            expect = [v * UNIT_FACTORS[row.unit] for v in value]
            assert [float(v) for v in values] == pytest.approx(expect, rel=1e-15, abs=0.0), row.key


# --- force-deflection tables (curve keys) ----------------------------------------------------------


def _curve_rows() -> list[Row]:
    rows = [row for row in schema_rows() if row.type == "curve"]
    assert rows, "the schema has no curve keys"
    return rows


def _mirror(points: list[list[float]]) -> list[list[float]]:
    """The full table of a half table (first point [0, 0]), by odd symmetry; others as given."""
    if points[0][0] != 0:
        return points
    return [[-x, -f] for x, f in reversed(points[1:])] + points


def test_curve_tables_in_si(build: Build, tmp_path: Path) -> None:
    """Every curve key: a half table is mirrored about zero, a full table kept; both in SI."""
    base = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
    doc = copy.deepcopy(base)
    tables: dict[str, list[list[float]]] = {}
    for i, row in enumerate(_curve_rows()):
        if i % 2 == 0:
            tables[row.key] = [[0, 0], [1 + i, 1000.5 + i], [2.5 + i, 4000 + 7 * i]]
        else:
            tables[row.key] = [[-3, -6000 - i], [-0.5, -400], [0, 0], [0.25 * (i + 1), 300.0 + i]]
        _set(doc, row.key, tables[row.key])
    dumped = _dump(build, tmp_path, doc, "curves.json")
    for row in _curve_rows():
        kind, values = dumped[row.key]
        x_unit, f_unit = _curve_units(row)
        expect = [(x * UNIT_FACTORS[x_unit], f * UNIT_FACTORS[f_unit]) for x, f in _mirror(tables[row.key])]
        assert kind == "curve" and int(values[0]) == len(expect), row.key
        got = [float(v) for v in values[1:]]
        flat = [v for point in expect for v in point]
        assert got == pytest.approx(flat, rel=1e-15, abs=0.0), row.key


def _curve_cases(base: dict[str, Any]) -> Iterator[tuple[dict[str, Any], str]]:
    """(document, expected message) for each way a table can be wrong, on every curve key."""
    for row in _curve_rows():
        x_unit, f_unit = _curve_units(row)
        k = row.key
        bad: list[tuple[Any, str]] = [
            ([[0, 0]], _expect_wrong_type(row, "an array of 1 value")),
            ([[0, 0]] * 33, _expect_wrong_type(row, "an array of 33 values")),
            ([], _expect_wrong_type(row, "an empty array")),
            ([[0, 0], 5], f"key '{k}', point 2: expected a pair [deflection, force] ({x_unit}, {f_unit}), got 5"),
            ([[0, 0], [1, 2, 3]], f"key '{k}', point 2: expected a pair [deflection, force] ({x_unit}, {f_unit}), "
                                  "got an array of 3 values"),
            ([[0, 0], ["1", 2]], f"key '{k}', point 2: expected a number in {x_unit} (the deflection), got a string"),
            ([[0, 0], [1, None]], f"key '{k}', point 2: expected a number in {f_unit} (the force), got null"),
            ([[0, 0], [2, 10], [2, 20]], f"key '{k}', point 3: deflections must increase from point to point, "
                                         f"got 2 {x_unit} after 2 {x_unit}"),
            ([[0, 0], [2, 10], [3, 9.5]], f"key '{k}', point 3: forces must increase with the deflection (a positive "
                                          f"rate everywhere), got 9.5 {f_unit} after 10 {f_unit}"),
            ([[-1, -5], [1, 5]], f"key '{k}': the table must pass through [0, 0] (no load at zero deflection), but "
                                 "no point has deflection 0"),
            ([[-1, -5], [0, 1], [1, 5]], f"key '{k}', point 2: the table must pass through [0, 0] (no load at zero "
                                         f"deflection), got 1 {f_unit} at deflection 0"),
        ]
        for value, message in bad:
            doc = copy.deepcopy(base)
            _set(doc, k, value)
            yield doc, message


def test_curve_errors_name_the_key_and_point(build: Build, tmp_path: Path) -> None:
    """The C reader and kcengine.load_vehicle give the same message for every bad table."""
    from kcengine.errors import VehicleFileError
    from kcengine.vehicle import load_vehicle

    base = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
    cases = list(_curve_cases(base))
    results = _check_files(build, tmp_path, [doc for doc, _ in cases])
    wrong = []
    for i, ((_, expect), got) in enumerate(zip(cases, results, strict=True)):
        path = tmp_path / f"case_{i:03d}.json"
        with pytest.raises(VehicleFileError) as info:
            load_vehicle(path)
        python = str(info.value).removeprefix(f"vehicle file '{path}': ")
        if got != expect or python != expect:
            wrong.append(f"  expected: {expect}\n  C:        {got}\n  Python:   {python}")
    assert not wrong, f"{len(wrong)} of {len(cases)} cases differ:\n" + "\n".join(wrong[:10])
