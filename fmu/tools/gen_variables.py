#!/usr/bin/env python3
"""Generate the FMU variable code and modelDescription.xml from fmu/variables.csv.

fmu/variables.csv is the single source of truth for the FMU variables. This script writes into an
output directory (default fmu/build/gen):

- ``kc_variables.h``: counts per type, model identifier and GUID, one ``VR_<NAME>`` macro per variable,
  the causality/variability enums and the declarations of the variable tables;
- ``kc_variables.c``: the variable tables (name, causality, variability, start, min, max, unit, description);
- ``modelDescription.xml``: the FMI 2.0 co-simulation model description.

Usage::

    python fmu/tools/gen_variables.py [OUTDIR] [--variables CSV] [--vehicle-schema CSV] [--source-file NAME ...]

``--source-file`` adds ``<SourceFiles>`` to the CoSimulation element (FMI 2.0 source-code FMU), used by
fmu/build.py for the model description that goes into an FMU.

Rows whose name contains ``{c}`` expand to four consecutive variables FL, FR, RL, RR. Value references are
per type, in row order. The GUID is derived from the contents of variables.csv, vehicle_schema.csv and every
file that goes into the model binary (fmu/src/*.c and *.h, both generators): see :func:`model_guid`.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import math
import re
import sys
import uuid
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_VARIABLES_CSV = REPO_ROOT / "fmu" / "variables.csv"
DEFAULT_VEHICLE_SCHEMA_CSV = REPO_ROOT / "kcengine" / "data" / "vehicle_schema.csv"
DEFAULT_OUTDIR = REPO_ROOT / "fmu" / "build" / "gen"
DEFAULT_SRC_DIR = REPO_ROOT / "fmu" / "src"
TOOLS_DIR = REPO_ROOT / "fmu" / "tools"

MODEL_IDENTIFIER = "VirtualKCRig"
CORNERS = ("FL", "FR", "RL", "RR")
COLUMNS = ["name", "type", "causality", "variability", "unit", "start", "min", "max", "description"]
TYPES = ("Real", "Integer", "Boolean", "String")
CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
# FMI 2.0 section 2.2.7: allowed variabilities per causality (the combinations this project uses).
ALLOWED_VARIABILITY = {
    "parameter": {"fixed", "tunable"},
    "calculatedParameter": {"fixed", "tunable"},
    "input": {"discrete", "continuous"},
    "output": {"constant", "discrete", "continuous"},
    "local": {"constant", "fixed", "tunable", "discrete", "continuous"},
}
NEEDS_START = {"parameter", "input"}

# Log categories declared in modelDescription.xml and known to the shim (index = KC_LOG_CATEGORY_*).
LOG_CATEGORIES = (
    ("WARNING", "logStatusWarning", "Calls that returned fmi2Warning"),
    ("DISCARD", "logStatusDiscard", "Calls that returned fmi2Discard (for example a step that did not converge)"),
    ("ERROR", "logStatusError", "Calls that returned fmi2Error"),
    ("ALL", "logAll", "Informational messages of the shim and the model (debug logging)"),
)


@dataclass(frozen=True)
class UnitInfo:
    """An SI unit of variables.csv: base-unit exponents, display unit and the SimpleType carrying it."""

    name: str
    exponents: tuple[tuple[str, int], ...]
    type_name: str
    quantity: str
    display_unit: str | None = None
    display_factor: float | None = None


UNITS = {
    "m": UnitInfo("m", (("m", 1),), "Length", "Length", "mm", 1000.0),
    "rad": UnitInfo("rad", (("rad", 1),), "Angle", "Angle", "deg", 57.29577951308232),
    "N": UnitInfo("N", (("kg", 1), ("m", 1), ("s", -2)), "Force", "Force"),
    "N.m": UnitInfo("N.m", (("kg", 1), ("m", 2), ("s", -2)), "Torque", "Torque"),
    "N/m": UnitInfo("N/m", (("kg", 1), ("s", -2)), "TranslationalStiffness", "TranslationalStiffness"),
    "s": UnitInfo("s", (("s", 1),), "Time", "Time"),
    "m/s": UnitInfo("m/s", (("m", 1), ("s", -1)), "Velocity", "Velocity", "mm/s", 1000.0),
    "1": UnitInfo("1", (), "Dimensionless", "Dimensionless"),
}
ALWAYS_DEFINED_UNITS = ("m", "rad", "N", "N.m", "N/m", "s")

IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class VariableTableError(ValueError):
    """A problem in variables.csv, with the file, line, variable and column it concerns."""

    def __init__(self, path: Path, line: int, message: str) -> None:
        super().__init__(f"{path}:{line}: {message}")
        self.path = path
        self.line = line
        self.message = message


@dataclass(frozen=True)
class Variable:
    """One expanded FMU variable."""

    name: str
    type: str
    causality: str
    variability: str
    unit: str
    start: float | int | bool | str | None
    min: float | int | None
    max: float | int | None
    description: str
    value_reference: int
    index: int  # 1-based position in <ModelVariables>
    line: int
    corner_row: str | None  # the {c} template name for corner rows, else None


def _data_lines(path: Path) -> Iterator[tuple[int, str]]:
    """Yield (line number, text) of the non-comment, non-blank lines of a CSV file."""
    text = path.read_text(encoding="utf-8")
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        yield number, line


def _parse_number(path: Path, line: int, where: str, text: str, vtype: str) -> float | int:
    if vtype == "Integer":
        try:
            return int(text, 10)
        except ValueError:
            raise VariableTableError(path, line, f"{where}: expected an integer, got {text!r}") from None
    try:
        value = float(text)
    except ValueError:
        raise VariableTableError(path, line, f"{where}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise VariableTableError(path, line, f"{where}: expected a finite number, got {text!r}")
    return value


def _parse_start(path: Path, line: int, where: str, text: str, vtype: str) -> float | int | bool | str:
    if vtype == "String":
        return text
    if vtype == "Boolean":
        lowered = text.strip().lower()
        if lowered in ("true", "1"):
            return True
        if lowered in ("false", "0"):
            return False
        raise VariableTableError(path, line, f"{where}: expected true or false, got {text!r}")
    return _parse_number(path, line, where, text.strip(), vtype)


def read_variables(path: Path = DEFAULT_VARIABLES_CSV) -> list[Variable]:
    """Read and check variables.csv; return the expanded variables in <ModelVariables> order.

    Raises VariableTableError naming the line, the variable and the column of any problem.
    """
    lines = list(_data_lines(path))
    if not lines:
        raise VariableTableError(path, 1, "no header line found")
    header_line, header_text = lines[0]
    header = next(csv.reader([header_text]))
    if [h.strip() for h in header] != COLUMNS:
        raise VariableTableError(path, header_line, f"expected header {','.join(COLUMNS)}, got {header_text!r}")

    variables: list[Variable] = []
    counters = {t: 0 for t in TYPES}
    seen: dict[str, int] = {}
    for line, text in lines[1:]:
        fields = next(csv.reader([text]))
        if len(fields) != len(COLUMNS):
            raise VariableTableError(path, line, f"expected {len(COLUMNS)} columns, got {len(fields)}")
        row = dict(zip(COLUMNS, (f.strip() if c != "description" else f for c, f in zip(COLUMNS, fields))))
        template = row["name"]
        where = f"variable {template!r}"
        vtype, causality, variability, unit = row["type"], row["causality"], row["variability"], row["unit"]
        if vtype not in TYPES:
            raise VariableTableError(path, line, f"{where}, column 'type': expected one of {TYPES}, got {vtype!r}")
        if causality not in CAUSALITIES:
            raise VariableTableError(
                path, line, f"{where}, column 'causality': expected one of {CAUSALITIES}, got {causality!r}")
        if variability not in VARIABILITIES:
            raise VariableTableError(
                path, line, f"{where}, column 'variability': expected one of {VARIABILITIES}, got {variability!r}")
        if variability not in ALLOWED_VARIABILITY[causality]:
            raise VariableTableError(
                path, line, f"{where}: causality {causality!r} allows variability "
                f"{sorted(ALLOWED_VARIABILITY[causality])}, got {variability!r}")
        if vtype != "Real" and variability == "continuous":
            raise VariableTableError(
                path, line, f"{where}: only Real variables can be continuous, got a continuous {vtype}")
        if unit and vtype != "Real":
            raise VariableTableError(path, line, f"{where}, column 'unit': only Real variables have a unit")
        if unit and unit not in UNITS:
            raise VariableTableError(
                path, line, f"{where}, column 'unit': expected one of {sorted(UNITS)} or empty, got {unit!r}")

        start: float | int | bool | str | None = None
        raw_start = row["start"]
        if causality in NEEDS_START:
            if raw_start == "" and vtype != "String":
                raise VariableTableError(path, line, f"{where}, column 'start': a {causality} needs a start value")
            start = _parse_start(path, line, f"{where}, column 'start'", raw_start, vtype)
        elif raw_start != "":
            raise VariableTableError(
                path, line, f"{where}, column 'start': a {causality} has no start value, got {raw_start!r}")

        bounds: dict[str, float | int | None] = {}
        for key in ("min", "max"):
            raw = row[key]
            if raw == "":
                bounds[key] = None
            elif vtype in ("Real", "Integer"):
                bounds[key] = _parse_number(path, line, f"{where}, column {key!r}", raw, vtype)
            else:
                raise VariableTableError(path, line, f"{where}, column {key!r}: a {vtype} has no {key}")
        vmin, vmax = bounds["min"], bounds["max"]
        if vmin is not None and vmax is not None and vmin > vmax:
            raise VariableTableError(path, line, f"{where}: min {vmin} is greater than max {vmax}")
        is_number = isinstance(start, (int, float)) and not isinstance(start, bool)
        if is_number and ((vmin is not None and start < vmin) or (vmax is not None and start > vmax)):
            raise VariableTableError(path, line, f"{where}: start {start} is outside [{row['min']}, {row['max']}]")
        description = row["description"]
        if "\n" in description or "\r" in description:
            raise VariableTableError(path, line, f"{where}: the description must be a single line")
        if any(ord(ch) > 126 or (ord(ch) < 32) for ch in "".join(fields)):
            raise VariableTableError(path, line, f"{where}: only printable ASCII is allowed")

        if "{c}" in template:
            names = [template.replace("{c}", corner) for corner in CORNERS]
            corner_row: str | None = template
        else:
            names = [template]
            corner_row = None
        for name in names:
            parts = name.split(".")
            if not all(IDENTIFIER.fullmatch(p) for p in parts):
                raise VariableTableError(
                    path, line, f"variable {name!r}: not a structured name (identifiers joined by '.')")
            if name in seen:
                raise VariableTableError(path, line, f"variable {name!r} already defined on line {seen[name]}")
            seen[name] = line
            variables.append(Variable(
                name=name, type=vtype, causality=causality, variability=variability, unit=unit, start=start,
                min=vmin, max=vmax, description=description, value_reference=counters[vtype],
                index=len(variables) + 1, line=line, corner_row=corner_row))
            counters[vtype] += 1

    for vtype in TYPES:
        if counters[vtype] == 0:
            raise VariableTableError(
                path, header_line, f"no {vtype} variable: model_api.h needs at least one variable of every type")
    value_reference_macros(variables)  # raises if two names share a macro
    return variables


def macro_base(name: str) -> str:
    """The macro stem of a variable name: upper-cased, '.' replaced by '_' (``FL.toe`` -> ``FL_TOE``)."""
    return name.upper().replace(".", "_")


def value_reference_macros(variables: Sequence[Variable]) -> dict[str, str]:
    """Map each variable name to its ``VR_<NAME>`` macro.

    Raises ValueError if two names map to the same macro (``table_z`` and ``table.z``): rename one.
    """
    macros: dict[str, str] = {}
    owners: dict[str, Variable] = {}
    for v in variables:
        macro = f"VR_{macro_base(v.name)}"
        if macro in owners:
            other = owners[macro]
            raise ValueError(f"variables {other.name!r} (line {other.line}) and {v.name!r} (line {v.line}) both map "
                             f"to the macro {macro}; rename one of them")
        owners[macro] = v
        macros[v.name] = macro
    return macros


def guid_sources(src_dir: Path = DEFAULT_SRC_DIR) -> list[Path]:
    """What the model binary is made of besides the two tables: every C source and header of the model
    (src_dir) and both generators (the generated headers and tables follow from them and the tables)."""
    files = sorted(p for p in src_dir.iterdir() if p.suffix in (".c", ".h") and p.is_file())
    return [*files, TOOLS_DIR / "gen_variables.py", TOOLS_DIR / "gen_vehicle_schema.py"]


def model_guid(variables_csv: Path, vehicle_schema_csv: Path, sources: Sequence[Path] | None = None) -> str:
    """GUID from a SHA-256 of both tables and of every file that goes into the binary (``sources``;
    default :func:`guid_sources`), each by name and content with line endings normalised (so it does not
    depend on where the tree is checked out), formatted as {8-4-4-4-12}.

    A serialized FMU state carries it, so a state from a binary built from other sources is refused.
    """
    digest = hashlib.sha256()
    files = [variables_csv, vehicle_schema_csv, *(guid_sources() if sources is None else sources)]
    names = [path.name for path in files]
    if len(set(names)) != len(names):
        raise ValueError(f"GUID inputs with the same file name: {sorted(n for n in names if names.count(n) > 1)}")
    for path in files:
        data = path.read_bytes().replace(b"\r\n", b"\n")
        digest.update(path.name.encode("utf-8") + b"\0" + str(len(data)).encode("ascii") + b"\0" + data)
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


# ---------------------------------------------------------------------------------------------------------
# C code

def _c_string(text: str) -> str:
    out = text.replace("\\", "\\\\").replace('"', '\\"').replace("?", "\\?")  # no trigraphs in C99
    return f'"{out}"'


def _c_double(value: float | None, default: str) -> str:
    if value is None:
        return default
    return repr(float(value))


def _c_int(value: float | None, default: str) -> str:
    if value is None:
        return default
    return str(int(value))


def _enum_name(prefix: str, word: str) -> str:
    return prefix + re.sub(r"(?<!^)(?=[A-Z])", "_", word).upper()


def render_header(variables: Sequence[Variable], guid: str) -> str:
    """Render kc_variables.h."""
    macros = value_reference_macros(variables)
    counts = {t: sum(1 for v in variables if v.type == t) for t in TYPES}
    out: list[str] = []
    w = out.append
    w("/*")
    w(" * kc_variables.h -- GENERATED by fmu/tools/gen_variables.py from fmu/variables.csv. Do not edit.")
    w(" *")
    w(" * Value references are per type and equal to the row index within the type. A {c} row of")
    w(" * variables.csv expands to FL, FR, RL, RR in this order, so the value reference of corner k")
    w(" * (0 FL, 1 FR, 2 RL, 3 RR) is the FL one + k; VR_CORNER_<NAME>(k) spells that out.")
    w(" */")
    w("#ifndef KC_VARIABLES_H")
    w("#define KC_VARIABLES_H")
    w("")
    w(f'#define KC_MODEL_IDENTIFIER "{MODEL_IDENTIFIER}"')
    w(f'#define KC_MODEL_GUID "{guid}"')
    w("")
    for t in TYPES:
        w(f"#define KC_N_{t.upper()} {counts[t]}")
    w("")
    w(f"#define KC_N_CORNERS {len(CORNERS)} /* " + ", ".join(f"{i} {c}" for i, c in enumerate(CORNERS)) + " */")
    w("")
    w("typedef enum KcCausality {")
    w(",\n".join(f"    {_enum_name('KC_CAUSALITY_', c)} = {i}" for i, c in enumerate(CAUSALITIES)))
    w("} KcCausality;")
    w("")
    w("typedef enum KcVariability {")
    w(",\n".join(f"    {_enum_name('KC_VARIABILITY_', c)} = {i}" for i, c in enumerate(VARIABILITIES)))
    w("} KcVariability;")
    w("")
    w("/* Unbounded min/max of a Real are -HUGE_VAL/+HUGE_VAL, of an Integer INT_MIN/INT_MAX.")
    w(" * Outputs have no start value (has_start = 0, start = 0). */")
    w("typedef struct KcRealVar {")
    w("    const char *name;")
    w("    KcCausality causality;")
    w("    KcVariability variability;")
    w("    int has_start;")
    w("    double start;")
    w("    double min;")
    w("    double max;")
    w("    const char *unit; /* SI unit name, \"\" if none */")
    w("    const char *description;")
    w("} KcRealVar;")
    w("")
    w("typedef struct KcIntegerVar {")
    w("    const char *name;")
    w("    KcCausality causality;")
    w("    KcVariability variability;")
    w("    int has_start;")
    w("    int start;")
    w("    int min;")
    w("    int max;")
    w("    const char *description;")
    w("} KcIntegerVar;")
    w("")
    w("typedef struct KcBooleanVar {")
    w("    const char *name;")
    w("    KcCausality causality;")
    w("    KcVariability variability;")
    w("    int has_start;")
    w("    int start; /* 0 or 1 */")
    w("    const char *description;")
    w("} KcBooleanVar;")
    w("")
    w("typedef struct KcStringVar {")
    w("    const char *name;")
    w("    KcCausality causality;")
    w("    KcVariability variability;")
    w("    int has_start;")
    w("    const char *start; /* \"\" when has_start = 0 */")
    w("    const char *description;")
    w("} KcStringVar;")
    w("")
    w("extern const KcRealVar kc_real_vars[KC_N_REAL];")
    w("extern const KcIntegerVar kc_integer_vars[KC_N_INTEGER];")
    w("extern const KcBooleanVar kc_boolean_vars[KC_N_BOOLEAN];")
    w("extern const KcStringVar kc_string_vars[KC_N_STRING];")
    w("")
    n_inputs = sum(1 for v in variables if v.type == "Real" and v.causality == "input")
    w("/* Value references of the Real inputs, increasing (the model's step loops over these, not all Reals). */")
    w(f"#define KC_N_REAL_INPUTS {n_inputs}")
    w("extern const int kc_real_inputs[KC_N_REAL_INPUTS];")
    w("")
    w("/* Log categories of modelDescription.xml (index into kc_log_categories). */")
    w(f"#define KC_N_LOG_CATEGORIES {len(LOG_CATEGORIES)}")
    for i, (key, _, _) in enumerate(LOG_CATEGORIES):
        w(f"#define KC_LOG_CATEGORY_{key} {i}")
    w("extern const char *const kc_log_categories[KC_N_LOG_CATEGORIES];")
    for t in TYPES:
        w("")
        w(f"/* {t} value references */")
        for v in variables:
            if v.type == t:
                w(f"#define {macros[v.name]} {v.value_reference}")
    corner_rows: dict[str, Variable] = {}
    for v in variables:
        if v.corner_row is not None and v.corner_row not in corner_rows:
            corner_rows[v.corner_row] = v
    if corner_rows:
        w("")
        w("/* Corner rows: value reference of corner k (0 FL, 1 FR, 2 RL, 3 RR) */")
        defined = set(macros.values())
        for v in corner_rows.values():
            stem = macros[v.name][len("VR_" + CORNERS[0] + "_"):]
            name = f"VR_CORNER_{stem}"
            if name in defined:
                raise ValueError(f"corner macro {name} for {v.corner_row!r} collides with a variable macro")
            defined.add(name)
            w(f"#define {name}(k) ({macros[v.name]} + (k))")
    w("")
    w("#endif /* KC_VARIABLES_H */")
    return "\n".join(out) + "\n"


def render_source(variables: Sequence[Variable]) -> str:
    """Render kc_variables.c (the variable tables)."""
    out: list[str] = []
    w = out.append
    w("/* kc_variables.c -- GENERATED by fmu/tools/gen_variables.py from fmu/variables.csv. Do not edit. */")
    w("#include <limits.h>")
    w("#include <math.h>")
    w("")
    w('#include "kc_variables.h"')

    def common(v: Variable) -> str:
        return (f"        .name = {_c_string(v.name)},\n"
                f"        .causality = {_enum_name('KC_CAUSALITY_', v.causality)},\n"
                f"        .variability = {_enum_name('KC_VARIABILITY_', v.variability)},\n"
                f"        .has_start = {0 if v.start is None else 1},\n")

    w("")
    w("const KcRealVar kc_real_vars[KC_N_REAL] = {")
    for v in (v for v in variables if v.type == "Real"):
        w("    {")
        w(common(v)
          + f"        .start = {_c_double(v.start, '0.0')},\n"
          + f"        .min = {_c_double(v.min, '-HUGE_VAL')},\n"
          + f"        .max = {_c_double(v.max, 'HUGE_VAL')},\n"
          + f"        .unit = {_c_string(v.unit)},\n"
          + f"        .description = {_c_string(v.description)}")
        w("    },")
    w("};")
    w("")
    w("const KcIntegerVar kc_integer_vars[KC_N_INTEGER] = {")
    for v in (v for v in variables if v.type == "Integer"):
        w("    {")
        w(common(v)
          + f"        .start = {_c_int(v.start, '0')},\n"
          + f"        .min = {_c_int(v.min, 'INT_MIN')},\n"
          + f"        .max = {_c_int(v.max, 'INT_MAX')},\n"
          + f"        .description = {_c_string(v.description)}")
        w("    },")
    w("};")
    w("")
    w("const KcBooleanVar kc_boolean_vars[KC_N_BOOLEAN] = {")
    for v in (v for v in variables if v.type == "Boolean"):
        w("    {")
        w(common(v)
          + f"        .start = {1 if v.start else 0},\n"
          + f"        .description = {_c_string(v.description)}")
        w("    },")
    w("};")
    w("")
    w("const KcStringVar kc_string_vars[KC_N_STRING] = {")
    for v in (v for v in variables if v.type == "String"):
        start = "" if v.start is None else str(v.start)
        w("    {")
        w(common(v)
          + f"        .start = {_c_string(start)},\n"
          + f"        .description = {_c_string(v.description)}")
        w("    },")
    w("};")
    w("")
    w("const char *const kc_log_categories[KC_N_LOG_CATEGORIES] = {")
    w(",\n".join(f"    {_c_string(name)}" for _, name, _ in LOG_CATEGORIES))
    w("};")
    w("")
    inputs = [v.value_reference for v in variables if v.type == "Real" and v.causality == "input"]
    w("const int kc_real_inputs[KC_N_REAL_INPUTS] = {" + ", ".join(str(i) for i in inputs) + "};")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------------------
# modelDescription.xml

def _xml_number(value: float) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def render_model_description(variables: Sequence[Variable], guid: str,
                             source_files: Iterable[str] = ()) -> str:
    """Render modelDescription.xml (FMI 2.0, co-simulation)."""
    used_units = [u for u in UNITS if any(v.unit == u for v in variables)]
    defined_units = list(ALWAYS_DEFINED_UNITS) + [u for u in used_units if u not in ALWAYS_DEFINED_UNITS]
    out: list[str] = []
    w = out.append
    w('<?xml version="1.0" encoding="UTF-8"?>')
    w("<!-- GENERATED by fmu/tools/gen_variables.py from fmu/variables.csv. Do not edit. -->")
    w("<fmiModelDescription")
    w('  fmiVersion="2.0"')
    w(f'  modelName="{MODEL_IDENTIFIER}"')
    w(f'  guid="{guid}"')
    w('  description="kcrig virtual kinematics and compliance (K&amp;C) test rig, quasi-static"')
    w('  generationTool="kcrig fmu/tools/gen_variables.py"')
    w('  variableNamingConvention="structured"')
    w('  numberOfEventIndicators="0">')
    w("")
    w("  <CoSimulation")
    w(f'    modelIdentifier="{MODEL_IDENTIFIER}"')
    w('    needsExecutionTool="false"')
    w('    canHandleVariableCommunicationStepSize="true"')
    w('    canInterpolateInputs="false"')
    w('    maxOutputDerivativeOrder="0"')
    w('    canRunAsynchronuously="false"')
    w('    canBeInstantiatedOnlyOncePerProcess="false"')
    w('    canNotUseMemoryManagementFunctions="true"')
    w('    canGetAndSetFMUstate="true"')
    w('    canSerializeFMUstate="true"')
    w('    providesDirectionalDerivative="false"')
    files = list(source_files)
    if files:
        out[-1] += ">"
        w("    <SourceFiles>")
        for f in files:
            w(f"      <File name={quoteattr(f)}/>")
        w("    </SourceFiles>")
        w("  </CoSimulation>")
    else:
        out[-1] += "/>"
    w("")
    w("  <UnitDefinitions>")
    for name in defined_units:
        info = UNITS[name]
        exps = "".join(f' {k}="{e}"' for k, e in info.exponents)
        if info.display_unit:
            w(f"    <Unit name={quoteattr(name)}>")
            w(f"      <BaseUnit{exps}/>")
            w(f'      <DisplayUnit name="{info.display_unit}" factor="{info.display_factor!r}"/>')
            w("    </Unit>")
        else:
            w(f"    <Unit name={quoteattr(name)}><BaseUnit{exps}/></Unit>")
    w("  </UnitDefinitions>")
    w("")
    if used_units:
        w("  <TypeDefinitions>")
        for name in used_units:
            info = UNITS[name]
            display = f' displayUnit="{info.display_unit}"' if info.display_unit else ""
            w(f'    <SimpleType name="{info.type_name}">'
              f'<Real quantity="{info.quantity}" unit={quoteattr(name)}{display}/></SimpleType>')
        w("  </TypeDefinitions>")
        w("")
    w("  <LogCategories>")
    for _, name, description in LOG_CATEGORIES:
        w(f"    <Category name={quoteattr(name)} description={quoteattr(description)}/>")
    w("  </LogCategories>")
    w("")
    w('  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.01"/>')
    w("")
    w("  <ModelVariables>")
    for v in variables:
        w(f"    <!-- {v.index}: {escape(v.type)} vr {v.value_reference} -->")
        initial = ' initial="calculated"' if v.causality == "output" else ""
        w(f"    <ScalarVariable name={quoteattr(v.name)} valueReference=\"{v.value_reference}\""
          f" description={quoteattr(v.description)} causality=\"{v.causality}\""
          f" variability=\"{v.variability}\"{initial}>")
        attrs = ""
        if v.type == "Real" and v.unit:
            info = UNITS[v.unit]
            attrs += f' declaredType="{info.type_name}" unit={quoteattr(v.unit)}'
            if info.display_unit:
                attrs += f' displayUnit="{info.display_unit}"'
        if v.start is not None:
            if v.type == "String":
                attrs += f" start={quoteattr(str(v.start))}"
            else:
                attrs += f' start="{_xml_number(v.start)}"'
        if v.min is not None:
            attrs += f' min="{_xml_number(v.min)}"'
        if v.max is not None:
            attrs += f' max="{_xml_number(v.max)}"'
        w(f"      <{v.type}{attrs}/>")
        w("    </ScalarVariable>")
    w("  </ModelVariables>")
    w("")
    inputs = [v.index for v in variables if v.causality == "input"]
    outputs = [v for v in variables if v.causality == "output"]
    w("  <ModelStructure>")
    if outputs:
        deps = " ".join(str(i) for i in inputs)
        kinds = " ".join("dependent" for _ in inputs)
        w("    <Outputs>")
        for v in outputs:
            w(f'      <Unknown index="{v.index}" dependencies="{deps}" dependenciesKind="{kinds}"/>')
        w("    </Outputs>")
        w("    <InitialUnknowns>")
        for v in outputs:
            w(f'      <Unknown index="{v.index}"/>')
        w("    </InitialUnknowns>")
    w("  </ModelStructure>")
    w("")
    w("</fmiModelDescription>")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------------------

def _write_if_changed(path: Path, text: str) -> bool:
    data = text.encode("ascii")
    if path.exists() and path.read_bytes() == data:
        return False
    path.write_bytes(data)
    return True


def generate(outdir: Path, variables_csv: Path = DEFAULT_VARIABLES_CSV,
             vehicle_schema_csv: Path = DEFAULT_VEHICLE_SCHEMA_CSV,
             source_files: Sequence[str] = ()) -> list[Path]:
    """Generate kc_variables.h, kc_variables.c and modelDescription.xml in outdir; return their paths.

    Files whose content did not change are not rewritten (their modification time is kept).
    """
    variables = read_variables(variables_csv)
    guid = model_guid(variables_csv, vehicle_schema_csv)
    outdir.mkdir(parents=True, exist_ok=True)
    files = {
        "kc_variables.h": render_header(variables, guid),
        "kc_variables.c": render_source(variables),
        "modelDescription.xml": render_model_description(variables, guid, source_files),
    }
    paths = []
    for name, text in files.items():
        path = outdir / name
        _write_if_changed(path, text)
        paths.append(path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", nargs="?", type=Path, default=DEFAULT_OUTDIR,
                        help=f"output directory (default {DEFAULT_OUTDIR.relative_to(REPO_ROOT)})")
    parser.add_argument("--variables", type=Path, default=DEFAULT_VARIABLES_CSV, help="variable table CSV")
    parser.add_argument("--vehicle-schema", type=Path, default=DEFAULT_VEHICLE_SCHEMA_CSV,
                        help="vehicle schema CSV (enters the GUID)")
    parser.add_argument("--source-file", action="append", default=[], metavar="NAME",
                        help="source file (relative to the FMU's sources/) listed in <SourceFiles>; repeatable")
    args = parser.parse_args(argv)
    try:
        generate(args.outdir, args.variables, args.vehicle_schema, args.source_file)
    except (OSError, ValueError) as exc:
        print(f"gen_variables: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
