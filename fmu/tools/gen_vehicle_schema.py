#!/usr/bin/env python3
"""Generate the C vehicle-file schema from kcengine/data/vehicle_schema.csv.

kcengine/data/vehicle_schema.csv is the single source of truth for the keys of the vehicle JSON file. This
script writes into an output directory (default fmu/build/gen):

- ``kc_vehicle_schema.h``: ``KcVehicleParams``, a plain struct (no pointers) with one SI-valued field per
  key, the ``KC_<KEY>_<VALUE>`` constants of the enum keys and the declaration of the key table;
- ``kc_vehicle_schema.c``: the key table ``kc_vehicle_keys[]`` (key, type, file unit, factor to SI,
  min/max in file units, required flag, enum values, description, offset into ``KcVehicleParams``).

A ``curve`` key is a force-deflection table, ``[[deflection, force], ...]``; its unit names both columns
(``mm->N``, ``deg->N.m``) and it is stored as a ``KcVehicleCurve`` (points in SI, mirrored about zero when
the file gives only the positive half).

Usage::

    python fmu/tools/gen_vehicle_schema.py [OUTDIR] [--schema CSV]

Field names are the key with '.' replaced by '_' and the unit suffix (``_kg``, ``_mm``, ``_deg``,
``_N_per_mm``, ``_Nm_per_deg``) stripped: ``front.spring.rate_N_per_mm`` -> ``front_spring_rate``.
Any problem in the CSV (unknown unit or type, bad bound, duplicate key or field name, ...) makes the
generator fail with the line number of the offending row.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SCHEMA_CSV = REPO_ROOT / "kcengine" / "data" / "vehicle_schema.csv"
DEFAULT_OUTDIR = REPO_ROOT / "fmu" / "build" / "gen"

HEADER_NAME = "kc_vehicle_schema.h"
SOURCE_NAME = "kc_vehicle_schema.c"
COLUMNS = ["key", "type", "unit", "min", "max", "required", "description"]
STRING_CAPACITY = 1024
CURVE_POINTS = 32  # pairs a curve of the file may have
PI_LITERAL = "3.14159265358979323846"


@dataclass(frozen=True)
class Unit:
    """A file unit of the schema: the C expression of its factor to SI, the factor and the SI unit."""

    c_factor: str
    factor: float
    si: str


UNITS: dict[str, Unit] = {
    "mm": Unit("1e-3", 1e-3, "m"),
    "deg": Unit(f"({PI_LITERAL} / 180.0)", math.pi / 180.0, "rad"),
    "kg": Unit("1.0", 1.0, "kg"),
    "N/mm": Unit("1e3", 1e3, "N/m"),
    "N.m/deg": Unit(f"(180.0 / {PI_LITERAL})", 180.0 / math.pi, "N.m/rad"),
    "mm/rev": Unit("1e-3", 1e-3, "m/rev"),
    "N": Unit("1.0", 1.0, "N"),
    "N.m": Unit("1.0", 1.0, "N.m"),
    "s": Unit("1.0", 1.0, "s"),
    "-": Unit("1.0", 1.0, "-"),
}

# Units of curve keys: deflection unit -> force unit, each one of UNITS.
CURVE_UNITS: dict[str, tuple[str, str]] = {"mm->N": ("mm", "N"), "deg->N.m": ("deg", "N.m")}

# Unit suffixes stripped from the key to form the field name (longest first), with the units they may
# stand for (a key named ..._N_per_mm must have the unit N/mm).
UNIT_SUFFIXES: tuple[tuple[str, frozenset[str]], ...] = (
    ("_Nm_per_deg", frozenset({"N.m/deg"})),
    ("_Nm", frozenset({"N.m"})),
    ("_N_per_mm", frozenset({"N/mm"})),
    ("_kg", frozenset({"kg"})),
    ("_mm", frozenset({"mm", "mm/rev"})),
    ("_deg", frozenset({"deg"})),
    ("_N", frozenset({"N"})),
    ("_s", frozenset({"s"})),
)

C_TYPES = {"string": "KC_VEHICLE_STRING", "number": "KC_VEHICLE_NUMBER", "vec3": "KC_VEHICLE_VEC3",
           "enum": "KC_VEHICLE_ENUM", "curve": "KC_VEHICLE_CURVE"}
SEGMENT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
ENUM_VALUE_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


class SchemaError(ValueError):
    """A problem in vehicle_schema.csv, with the file and line number of the offending row."""

    def __init__(self, path: Path, line: int, message: str) -> None:
        super().__init__(f"{path} line {line}: {message}")
        self.path = path
        self.line = line
        self.message = message

    def __reduce__(self) -> tuple[type[SchemaError], tuple[Path, int, str]]:
        return (SchemaError, (self.path, self.line, self.message))


@dataclass(frozen=True)
class SchemaKey:
    """One row of vehicle_schema.csv, checked."""

    line: int
    key: str
    kind: str  # string | number | vec3 | enum | curve
    enum_values: tuple[str, ...]
    unit: str
    min: float | None
    max: float | None
    required: bool
    description: str
    when_key: str | None = None  # required only when this enum key has one of when_values; unused otherwise
    when_values: tuple[str, ...] = ()

    @property
    def field(self) -> str:
        """Name of the KcVehicleParams field: '.' -> '_' and the unit suffix stripped."""
        return field_name(self.key)

    @property
    def si_unit(self) -> str:
        """Unit of the value stored in KcVehicleParams (a curve's as "m->N")."""
        if self.kind == "curve":
            x, f = CURVE_UNITS[self.unit]
            return f"{UNITS[x].si}->{UNITS[f].si}"
        return UNITS[self.unit].si

    @property
    def factors(self) -> tuple[Unit, Unit]:
        """Units of the value (a curve: of its deflections) and of a curve's forces (else unit "-")."""
        if self.kind == "curve":
            x, f = CURVE_UNITS[self.unit]
            return UNITS[x], UNITS[f]
        return UNITS[self.unit], UNITS["-"]


def field_name(key: str) -> str:
    """C field name of a vehicle-file key, e.g. ``front.spring.rate_N_per_mm`` -> ``front_spring_rate``."""
    for suffix, _units in UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            key = key[: -len(suffix)]
            break
    return key.replace(".", "_")


def _key_suffix(key: str) -> tuple[str, frozenset[str]] | None:
    for suffix, units in UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return suffix, units
    return None


def _parse_bound(path: Path, line: int, key: str, column: str, text: str) -> float | None:
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        message = f"key '{key}': {column} must be a number or empty, got '{text}'"
        raise SchemaError(path, line, message) from None
    if not math.isfinite(value):
        raise SchemaError(path, line, f"key '{key}': {column} must be finite, got '{text}'")
    return value


def _data_lines(handle: Iterator[str], line_of_row: list[int]) -> Iterator[str]:
    """Yields the non-comment lines and records the file line number of each one yielded."""
    for number, text in enumerate(handle, start=1):
        if text.lstrip().startswith("#") or text.strip() == "":
            continue
        line_of_row.append(number)
        yield text


def _check_row(path: Path, line: int, row: dict[str, str]) -> SchemaKey:
    key = row["key"]
    if key == "":
        raise SchemaError(path, line, "empty key")
    segments = key.split(".")
    for segment in segments:
        if not SEGMENT_RE.match(segment):
            raise SchemaError(path, line, f"key '{key}': segment '{segment}' is not a name "
                                          "(letters, digits and '_', starting with a letter)")
    type_text = row["type"]
    enum_values: tuple[str, ...] = ()
    if type_text.startswith("enum:"):
        kind = "enum"
        enum_values = tuple(type_text[len("enum:"):].split("|"))
        for value in enum_values:
            if not ENUM_VALUE_RE.match(value):
                raise SchemaError(path, line, f"key '{key}': enum value '{value}' is not a name "
                                              "(letters, digits and '_', starting with a letter)")
        if len(set(enum_values)) != len(enum_values):
            raise SchemaError(path, line, f"key '{key}': enum values repeat in '{type_text}'")
    elif type_text in ("string", "number", "vec3", "curve"):
        kind = type_text
    else:
        raise SchemaError(path, line, f"key '{key}': unknown type '{type_text}' "
                                      "(expected string, number, vec3, curve or enum:A|B)")
    unit = row["unit"]
    if kind == "curve":
        if unit not in CURVE_UNITS:
            raise SchemaError(path, line, f"key '{key}': a curve key needs a unit 'deflection->force' "
                                          "(known: " + ", ".join(CURVE_UNITS) + f"), got '{unit}'")
        if row["min"] != "" or row["max"] != "":
            raise SchemaError(path, line, f"key '{key}': a curve key takes no min/max (its points are "
                                          "checked for increasing deflection and force)")
    elif unit not in UNITS:
        raise SchemaError(path, line, f"key '{key}': unknown unit '{unit}' (known units: "
                                      + ", ".join(UNITS) + ")")
    if kind in ("string", "enum") and unit != "-":
        raise SchemaError(path, line, f"key '{key}': a {kind} key must have unit '-', got '{unit}'")
    suffix = _key_suffix(key)
    if suffix is not None and unit not in suffix[1]:
        raise SchemaError(path, line, f"key '{key}': the key ends in '{suffix[0]}' but the unit is '{unit}'")
    lo = _parse_bound(path, line, key, "min", row["min"])
    hi = _parse_bound(path, line, key, "max", row["max"])
    if kind in ("string", "enum") and (lo is not None or hi is not None):
        raise SchemaError(path, line, f"key '{key}': a {kind} key takes no min/max")
    if lo is not None and hi is not None and lo > hi:
        raise SchemaError(path, line, f"key '{key}': min {lo:g} is greater than max {hi:g}")
    required_text = row["required"]
    when = parse_when(required_text)
    if required_text not in ("yes", "no") and when is None:
        raise SchemaError(path, line, f"key '{key}': required must be 'yes', 'no' or 'when KEY=VALUE|VALUE...', "
                                      f"got '{required_text}'")
    description = row["description"]
    if description == "":
        raise SchemaError(path, line, f"key '{key}': empty description")
    return SchemaKey(line, key, kind, enum_values, unit, lo, hi, required_text != "no", description,
                     *(when or (None, ())))


def parse_when(text: str) -> tuple[str, tuple[str, ...]] | None:
    """The condition of a ``required`` cell ``when KEY=V1|V2``: (KEY, (V1, V2)); None for any other text.
    Such a key is required when the enum key KEY has one of the values (an absent optional enum key has
    its first value; an absent required one decides nothing: it is reported missing), and must be absent
    otherwise (it belongs to another template or variant)."""
    if not text.startswith("when "):
        return None
    name, sep, values = text[len("when "):].partition("=")
    parts = tuple(v.strip() for v in values.split("|"))
    if not sep or not name.strip() or not all(parts):
        return None
    return name.strip(), parts


def load_schema(path: Path = DEFAULT_SCHEMA_CSV) -> list[SchemaKey]:
    """Reads and checks vehicle_schema.csv; raises SchemaError naming the line of the first bad row."""
    line_of_row: list[int] = []
    keys: list[SchemaKey] = []
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(_data_lines(handle, line_of_row), strict=True)
        try:
            header = next(reader, None)
            if header is None:
                raise SchemaError(path, 1, "no header row")
            if [h.strip() for h in header] != COLUMNS:
                raise SchemaError(path, line_of_row[-1], "header must be '" + ",".join(COLUMNS) + "', got '"
                                  + ",".join(header) + "'")
            for cells in reader:
                line = line_of_row[-1]
                if len(cells) != len(COLUMNS):
                    raise SchemaError(path, line, f"expected {len(COLUMNS)} columns, got {len(cells)}")
                row = {name: cell.strip() for name, cell in zip(COLUMNS, cells, strict=True)}
                keys.append(_check_row(path, line, row))
        except csv.Error as exc:
            raise SchemaError(path, line_of_row[-1] if line_of_row else 1, f"CSV error: {exc}") from None
    _check_table(path, keys)
    return keys


def _enum_macro(key: SchemaKey, value: str) -> str:
    return f"KC_{key.field.upper()}_{value.upper()}"


def _check_table(path: Path, keys: Sequence[SchemaKey]) -> None:
    if not keys:
        raise SchemaError(path, 1, "no keys")
    seen_keys: dict[str, int] = {}
    seen_fields: dict[str, SchemaKey] = {}
    seen_macros: dict[str, SchemaKey] = {}
    for k in keys:
        if k.key in seen_keys:
            raise SchemaError(path, k.line, f"duplicate key '{k.key}' (first at line {seen_keys[k.key]})")
        seen_keys[k.key] = k.line
        other = seen_fields.get(k.field)
        if other is not None:
            raise SchemaError(path, k.line, f"key '{k.key}' gives the field name '{k.field}', as does "
                                            f"'{other.key}' at line {other.line}")
        seen_fields[k.field] = k
        for value in k.enum_values:
            macro = _enum_macro(k, value)
            other = seen_macros.get(macro)
            if other is not None:
                raise SchemaError(path, k.line, f"key '{k.key}': constant {macro} is also made by "
                                                f"'{other.key}' at line {other.line}")
            seen_macros[macro] = k
        count_macro = f"KC_N_{k.field.upper()}"
        if k.kind == "enum":
            if count_macro in seen_macros:
                raise SchemaError(path, k.line, f"key '{k.key}': constant {count_macro} is made twice")
            seen_macros[count_macro] = k
    by_key = {k.key: k for k in keys}
    for k in keys:
        if k.when_key is None:
            continue
        chooser = by_key.get(k.when_key)
        if chooser is None or chooser.kind != "enum":
            raise SchemaError(path, k.line, f"key '{k.key}': 'when {k.when_key}=...' needs an enum key "
                                            f"'{k.when_key}' in the schema")
        if chooser.when_key is not None:
            raise SchemaError(path, k.line, f"key '{k.key}': the chooser '{k.when_key}' must not itself be "
                                            "conditional")
        if len(chooser.enum_values) > 32:
            raise SchemaError(path, k.line, f"key '{k.key}': the chooser '{k.when_key}' has more than 32 values")
        bad = [v for v in k.when_values if v not in chooser.enum_values]
        if bad:
            raise SchemaError(path, k.line, f"key '{k.key}': '{bad[0]}' is not a value of '{k.when_key}' "
                                            f"({'|'.join(chooser.enum_values)})")
    for k in keys:
        for other in keys:
            if other.key.startswith(k.key + "."):
                raise SchemaError(path, other.line, f"key '{other.key}' lies inside key '{k.key}' "
                                                    f"(line {k.line}), which is a value, not an object")


def c_string(text: str) -> str:
    """C string literal of text: ASCII only (other bytes as octal escapes), no trigraphs."""
    out = ['"']
    for byte in text.encode("utf-8"):
        char = chr(byte)
        if char in ('"', "\\", "?"):
            out.append("\\" + char)
        elif 0x20 <= byte < 0x7F:
            out.append(char)
        else:
            out.append(f"\\{byte:03o}")
    out.append('"')
    return "".join(out)


def _c_comment(text: str) -> str:
    ascii_text = text.encode("ascii", "replace").decode("ascii")
    return ascii_text.replace("*/", "* /").replace("/*", "/ *")


def _c_double(value: float | None, default: str) -> str:
    if value is None:
        return default
    text = repr(float(value))
    return text if ("e" in text or "." in text) else text + ".0"


def _banner(schema_path: Path) -> str:
    try:
        shown = schema_path.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        shown = schema_path.name
    return (f"/* Generated by fmu/tools/gen_vehicle_schema.py from {shown} -- do not edit.\n"
            " * Fields hold SI values (m, rad, kg, N/m, N.m/rad, m/rev); the vehicle file uses the units\n"
            " * named in its keys (mm, deg, kg, N/mm, N.m/deg). */\n")


def render_header(keys: Sequence[SchemaKey], schema_path: Path = DEFAULT_SCHEMA_CSV) -> str:
    """Text of kc_vehicle_schema.h."""
    out: list[str] = [_banner(schema_path)]
    out.append("#ifndef KC_VEHICLE_SCHEMA_H\n#define KC_VEHICLE_SCHEMA_H\n\n#include <stddef.h>\n\n")
    out.append(f"#define KC_VEHICLE_STRING_CAPACITY {STRING_CAPACITY} /* bytes of a string, with NUL */\n")
    out.append(f"#define KC_VEHICLE_N_KEYS {len(keys)}\n")
    out.append(f"#define KC_VEHICLE_CURVE_POINTS {CURVE_POINTS} /* pairs a curve of the file may have */\n\n")
    out.append(
        "/* A force-deflection table in SI (m or rad -> N or N.m), deflections and forces strictly increasing\n"
        " * and (0, 0) among the points; a half table of the file is mirrored about zero. n = 0: not given. */\n"
        "typedef struct KcVehicleCurve {\n"
        "    int n;\n"
        "    double x[2 * KC_VEHICLE_CURVE_POINTS - 1];\n"
        "    double f[2 * KC_VEHICLE_CURVE_POINTS - 1];\n"
        "} KcVehicleCurve;\n\n")
    for k in keys:
        if k.kind != "enum":
            continue
        out.append(f"/* Values of {k.key} (field {k.field}: 0-based index into its allowed values). */\n")
        for index, value in enumerate(k.enum_values):
            out.append(f"#define {_enum_macro(k, value)} {index}\n")
        out.append(f"#define KC_N_{k.field.upper()} {len(k.enum_values)}\n\n")
    out.append("/* The vehicle parameters: one field per key of the vehicle file, in SI; plain data. */\n")
    out.append("typedef struct KcVehicleParams {\n")
    for k in keys:
        if k.kind == "string":
            decl = f"char {k.field}[KC_VEHICLE_STRING_CAPACITY];"
            what = f"{k.key}"
        elif k.kind == "enum":
            decl = f"int {k.field};"
            what = f"{k.key}, KC_{k.field.upper()}_*"
        elif k.kind == "curve":
            decl = f"KcVehicleCurve {k.field};"
            what = f"{k.key} [{k.si_unit}; file: {k.unit}], optional"
        elif k.kind == "vec3":
            decl = f"double {k.field}[3];"
            what = f"{k.key} [{k.si_unit}; file: {k.unit}]"
        else:
            decl = f"double {k.field};"
            what = f"{k.key} [{k.si_unit}; file: {k.unit}]" if k.unit != "-" else k.key
        out.append(f"    /* {_c_comment(what)}: {_c_comment(k.description)} */\n")
        out.append(f"    {decl}\n")
    out.append("} KcVehicleParams;\n\n")
    out.append(
        "typedef enum KcVehicleKeyType {\n"
        "    KC_VEHICLE_STRING = 0, /* char[KC_VEHICLE_STRING_CAPACITY] */\n"
        "    KC_VEHICLE_NUMBER = 1, /* double */\n"
        "    KC_VEHICLE_VEC3 = 2,   /* double[3] */\n"
        "    KC_VEHICLE_ENUM = 3,   /* int, index into enum_values */\n"
        "    KC_VEHICLE_CURVE = 4   /* KcVehicleCurve */\n"
        "} KcVehicleKeyType;\n\n"
        "/* One key of the vehicle file. */\n"
        "typedef struct KcVehicleKey {\n"
        "    const char *key;         /* dotted path into nested JSON objects */\n"
        "    const char *field;       /* name of the KcVehicleParams field */\n"
        "    KcVehicleKeyType type;\n"
        "    const char *unit;        /* unit in the file (\"-\" when none) */\n"
        "    const char *si_unit;     /* unit of the stored value */\n"
        "    double to_si;            /* stored value = file value * to_si (a curve: its deflections) */\n"
        "    double force_to_si;      /* a curve's stored forces = file forces * force_to_si (else 1) */\n"
        "    double min;              /* allowed range in file units; -HUGE_VAL when open */\n"
        "    double max;              /* +HUGE_VAL when open */\n"
        "    int required;            /* 1: the key must be present (when its condition holds) */\n"
        "    int when_key;            /* -1, or the index of the enum key the key depends on: then it is\n"
        "                                required when that key's value index has its bit in when_mask\n"
        "                                (an absent enum key: index 0), and must be absent otherwise */\n"
        "    unsigned long when_mask;\n"
        "    const char *enum_values; /* allowed values \"A|B\" of an enum key, \"\" otherwise */\n"
        "    const char *description;\n"
        "    size_t offset;           /* offsetof(KcVehicleParams, field) */\n"
        "} KcVehicleKey;\n\n"
        "/* The keys in schema order (the order of vehicle_schema.csv). */\n"
        "extern const KcVehicleKey kc_vehicle_keys[KC_VEHICLE_N_KEYS];\n"
        "extern const size_t kc_vehicle_n_keys; /* == KC_VEHICLE_N_KEYS */\n\n"
        "#endif\n"
    )
    return "".join(out)


def render_source(keys: Sequence[SchemaKey], schema_path: Path = DEFAULT_SCHEMA_CSV) -> str:
    """Text of kc_vehicle_schema.c."""
    out: list[str] = [_banner(schema_path)]
    out.append("#include \"kc_vehicle_schema.h\"\n\n#include <math.h>\n#include <stddef.h>\n\n")
    out.append("const KcVehicleKey kc_vehicle_keys[KC_VEHICLE_N_KEYS] = {\n")
    index = {k.key: i for i, k in enumerate(keys)}
    for k in keys:
        unit, force_unit = k.factors
        when_index, mask = -1, 0
        if k.when_key is not None:
            chooser = keys[index[k.when_key]]
            when_index = index[k.when_key]
            mask = sum(1 << chooser.enum_values.index(v) for v in k.when_values)
        lines = [
            ", ".join([c_string(k.key), c_string(k.field), C_TYPES[k.kind]]),
            ", ".join([c_string(k.unit), c_string(k.si_unit), unit.c_factor, force_unit.c_factor,
                       _c_double(k.min, "-HUGE_VAL"),
                       _c_double(k.max, "HUGE_VAL"), "1" if k.required else "0", str(when_index), f"{mask}ul",
                       c_string("|".join(k.enum_values))]),
            c_string(k.description),
            f"offsetof(KcVehicleParams, {k.field})",
        ]
        out.append("    {" + ",\n     ".join(lines) + "},\n")
    out.append("};\n\nconst size_t kc_vehicle_n_keys = KC_VEHICLE_N_KEYS;\n")
    return "".join(out)


def _write_if_changed(path: Path, text: str) -> None:
    if path.exists() and path.read_text(encoding="ascii") == text:
        return
    path.write_text(text, encoding="ascii", newline="\n")


def generate(schema_path: Path = DEFAULT_SCHEMA_CSV, outdir: Path = DEFAULT_OUTDIR) -> tuple[Path, Path]:
    """Writes kc_vehicle_schema.h and .c into outdir (created if needed); returns their paths."""
    keys = load_schema(schema_path)
    outdir.mkdir(parents=True, exist_ok=True)
    header = outdir / HEADER_NAME
    source = outdir / SOURCE_NAME
    _write_if_changed(header, render_header(keys, schema_path))
    _write_if_changed(source, render_source(keys, schema_path))
    return header, source


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", nargs="?", type=Path, default=DEFAULT_OUTDIR,
                        help=f"output directory (default {DEFAULT_OUTDIR})")
    parser.add_argument("--schema", type=Path, default=DEFAULT_SCHEMA_CSV,
                        help=f"vehicle schema CSV (default {DEFAULT_SCHEMA_CSV})")
    args = parser.parse_args(argv)
    try:
        generate(args.schema, args.outdir)
    except (SchemaError, OSError) as exc:
        print(f"gen_vehicle_schema: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
