"""Vehicle files: load, check against ``kcengine/data/vehicle_schema.csv``, convert to SI.

The schema (one row per dotted key: type, file unit, range, required, description) is the single
source of truth shared with the FMU's C loader. :func:`load_vehicle` applies the same rules and
raises :class:`~kcengine.errors.VehicleFileError` naming the key, with the C loader's wording
(``fmu/src/vehicle_file.c``) and in its order:

1. a file that cannot be read, is too large or is not valid JSON (key None), including a member
   name given twice in an object;
2. a top level that is not an object;
3. member names, recursively: an unknown key (with the nearest valid name at that level as a
   suggestion), a dotted member name, a group (e.g. ``front.spring``) that is not an object;
4. missing required keys (the first one, and how many more);
5. each key's value in schema order: wrong JSON type (number, string, vec3 = array of 3 numbers),
   a non-finite number (NaN or Infinity, which JSON does not have, or a number beyond a double),
   a number outside the schema range (range and unit in the message), an enum value not in the
   list, a string too long, a force-deflection table (curve) that is not 2 to 32 pairs, whose
   deflections or forces do not increase, or that does not pass through [0, 0];
6. rules that join several keys: a bushing friction level needs its stick rate, no wheel centre far
   below the tyre's loaded radius (the tyre compressed by more than 3 static deflections at the design
   position), compliant rack housing mounts need a radial and a torsional rate or table.

A leading UTF-8 byte order mark is skipped, and an escaped UTF-16 surrogate without its partner is a
JSON syntax error at its position, as in the C loader.

A curve's ``values`` entry is its pairs as written; its ``si`` entry the pairs in SI, a half table
(first point [0, 0]) mirrored about zero as the FMU stores it; both are ``()`` when the key is absent.
An optional number left out is 0.

Geometry (whether the hardpoints assemble) is checked only by the FMU, in one implementation:
:func:`kcengine.run.assembly.check_assembly` asks it and turns its error into :class:`VehicleFileError`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Self

from .errors import VehicleFileError

__all__ = ["CURVE_POINTS", "CURVE_UNITS", "UNIT_TO_SI", "SchemaKey", "Vehicle", "load_vehicle", "vehicle_schema"]

UNIT_TO_SI: Mapping[str, float] = MappingProxyType(
    {
        "-": 1.0,
        "kg": 1.0,
        "mm": 1e-3,
        "deg": math.pi / 180.0,
        "N/mm": 1e3,
        "N.m/deg": 180.0 / math.pi,
        "mm/rev": 1e-3,
        "N": 1.0,
        "N.m": 1.0,
        "s": 1.0,
    }
)
"""Factor from each file unit of the schema to SI (m, rad, N/m, N.m/rad, m/rev)."""

CURVE_UNITS: Mapping[str, tuple[str, str]] = MappingProxyType({"mm->N": ("mm", "N"), "deg->N.m": ("deg", "N.m")})
"""Units of a curve key: deflection unit -> force unit, each one of UNIT_TO_SI."""

CURVE_POINTS = 32
"""Pairs a force-deflection table of the file may have (C: KC_VEHICLE_CURVE_POINTS)."""


@dataclass(frozen=True)
class SchemaKey:
    """One row of the vehicle schema."""

    key: str
    type: str  # string | number | vec3 | enum | curve
    unit: str
    min: float | None
    max: float | None
    required: bool
    description: str
    choices: tuple[str, ...] = ()
    when_key: str | None = None
    """Required only when this enum key has one of :attr:`when_values` (an absent enum key has its first
    value), and to be absent otherwise: a key of one template or variant (``required`` = ``when KEY=A|B``)."""
    when_values: tuple[str, ...] = ()


def _num(text: str) -> float | None:
    text = text.strip()
    return float(text) if text else None


def parse_schema(text: str, source: str = "vehicle_schema.csv") -> dict[str, SchemaKey]:
    """Parse schema CSV text (comment lines start with '#')."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    out: dict[str, SchemaKey] = {}
    for row in csv.DictReader(lines):
        key = row["key"].strip()
        type_ = row["type"].strip()
        choices: tuple[str, ...] = ()
        if type_.startswith("enum:"):
            choices = tuple(c.strip() for c in type_[5:].split("|") if c.strip())
            type_ = "enum"
        if type_ not in ("string", "number", "vec3", "enum", "curve"):
            raise ValueError(f"{source}: key {key!r}: unknown type {row['type']!r}")
        unit = row["unit"].strip() or "-"
        if unit not in (CURVE_UNITS if type_ == "curve" else UNIT_TO_SI):
            raise ValueError(f"{source}: key {key!r}: unknown unit {unit!r}")
        if key in out:
            raise ValueError(f"{source}: key {key!r} listed twice")
        required_text = (row.get("required") or "").strip()
        when_key, when_values = None, ()
        if required_text.startswith("when "):
            name, _, values = required_text[len("when "):].partition("=")
            when_key, when_values = name.strip(), tuple(v.strip() for v in values.split("|"))
        out[key] = SchemaKey(
            key=key,
            type=type_,
            unit=unit,
            min=_num(row.get("min") or ""),
            max=_num(row.get("max") or ""),
            required=when_key is not None or required_text.lower() in ("yes", "true", "1"),
            description=(row.get("description") or "").strip(),
            choices=choices,
            when_key=when_key,
            when_values=when_values,
        )
    for spec in out.values():
        chooser = out.get(spec.when_key) if spec.when_key is not None else None
        if spec.when_key is not None and (chooser is None or chooser.type != "enum"
                                          or not set(spec.when_values) <= set(chooser.choices)):
            raise ValueError(f"{source}: key {spec.key!r}: 'when {spec.when_key}=...' needs that enum key "
                             "with those values")
    return out


@lru_cache(maxsize=1)
def vehicle_schema() -> Mapping[str, SchemaKey]:
    """The packaged schema (``kcengine/data/vehicle_schema.csv``) by key, in file order."""
    text = resources.files("kcengine").joinpath("data", "vehicle_schema.csv").read_text(encoding="utf-8")
    return MappingProxyType(parse_schema(text, "kcengine/data/vehicle_schema.csv"))


@dataclass(frozen=True)
class Vehicle:
    """A checked vehicle file.

    ``values`` holds every key's value in its file unit (as written), ``si`` the same in SI
    (vec3 as a 3-tuple); ``raw`` is the parsed JSON.
    """

    name: str
    source: str
    path: Path
    raw: Mapping[str, Any] = field(repr=False)
    values: Mapping[str, Any] = field(repr=False)
    si: Mapping[str, Any] = field(repr=False)

    def __getitem__(self, key: str) -> Any:
        """The SI value of ``key``."""
        return self.si[key]

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        return (Vehicle, (self.name, self.source, self.path, self.raw, dict(self.values), dict(self.si)))


KEY_PATH_MAX = 256  # as the C loader: longer dotted keys are unknown
STRING_CAPACITY = 1024  # bytes of a string value, with its NUL, as the C loader
MAX_FILE_SIZE = 1024 * 1024  # bytes, as the C loader
SHOW_MAX = 80  # characters of a name or value from the file shown in a message
GRAVITY = 9.80665  # m/s^2, as the FMU
DESIGN_DEFLECTION_MAX = 3.0  # a tyre's deflection at the design position, in static deflections (C: the same)
DESIGN_RADIUS_SHARE = 0.1  # ... or in unloaded radii, whichever allows more (C: the same)
EDIT_MAX = 64  # characters of a name compared when suggesting the nearest key (C: KC_VEHICLE_EDIT_MAX)


class _Number(float):
    """A JSON number that remembers how it was written (for "got ..." in messages)."""

    text: str

    def __new__(cls, text: str) -> Self:
        self = super().__new__(cls, float(text))
        self.text = text
        return self


class _NonFinite:
    """NaN or Infinity in the file (not JSON; Python's parser accepts them, the C loader does not)."""

    def __init__(self, text: str) -> None:
        self.text = text


class _Object(dict):
    """A JSON object that remembers member names given more than once."""

    duplicates: list[str]


def _pairs(pairs: list[tuple[str, Any]]) -> _Object:
    obj = _Object()
    obj.duplicates = []
    for key, value in pairs:
        if key in obj:
            obj.duplicates.append(key)
        obj[key] = value
    return obj


_ESCAPED = {"\n": "\\n", "\t": "\\t", "\r": "\\r", "\\": "\\\\", "'": "\\'"}


def _show(text: str, limit: int = SHOW_MAX) -> str:
    """Text from the file as a message shows it (C: kc_json_printable): at most ``limit`` UTF-8 bytes,
    then "..."; quotes, backslashes and control characters escaped."""
    out: list[str] = []
    used = 0
    for ch in text:
        size = len(ch.encode("utf-8", "surrogatepass"))
        if used + size > limit:
            return "".join(out) + "..."
        used += size
        code = ord(ch)
        out.append(_ESCAPED.get(ch) or (f"\\x{code:02X}" if code < 0x20 or code == 0x7F else ch))
    return "".join(out)


def _type_name(value: Any) -> str:
    """The C loader's names of JSON types."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float, _NonFinite)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return "an unknown value"


def _describe_got(value: Any) -> str:
    """What a value of the file is: the number as written, "an array of 2 values", "a string", ..."""
    if isinstance(value, _Number):
        return _show(value.text)
    if isinstance(value, _NonFinite):
        return value.text
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{value:.10g}"
    if isinstance(value, list):
        if not value:
            return "an empty array"
        return f"an array of {len(value)} value{'' if len(value) == 1 else 's'}"
    return _type_name(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _edit_distance(a: str, b: str) -> int:
    """Optimal string alignment distance (edits and adjacent transpositions), as the C loader: each
    name compared on its first EDIT_MAX characters, so that a huge unknown key costs no more than a
    typo (no valid key is that long; the suggestion then rests on the start of the name)."""
    a, b = a[:EDIT_MAX], b[:EDIT_MAX]
    before = [0] * (len(b) + 1)
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            v = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                v = min(v, before[j - 2] + 1)
            cur[j] = v
        before, prev = prev, cur
    return prev[len(b)]


def _unit_text(spec: SchemaKey) -> str:
    return "" if spec.unit == "-" else spec.unit


def _describe_kind(spec: SchemaKey) -> str:
    """What a key holds, for "missing key" messages (C: describe_kind)."""
    unit = _unit_text(spec)
    if spec.type == "string":
        return "a string"
    if spec.type == "enum":
        return "one of " + ", ".join(f"'{c}'" for c in spec.choices)
    if spec.type == "curve":
        return _describe_curve(spec)
    what = "a number" if spec.type == "number" else "an array of 3 numbers"
    return what + (f" in {unit}" if unit else "")


def _describe_curve(spec: SchemaKey) -> str:
    """What a curve key holds (C: describe_curve)."""
    x_unit, f_unit = CURVE_UNITS[spec.unit]
    return f"a table of 2 to {CURVE_POINTS} [deflection, force] pairs ({x_unit}, {f_unit})"


def _describe_number(spec: SchemaKey) -> str:
    """The accepted numbers of a key (C: describe_number)."""
    unit = _unit_text(spec)
    sep = " " if unit else ""
    if spec.min is not None and spec.max is not None:
        return f"a number in [{spec.min:.10g}, {spec.max:.10g}]{sep}{unit}"
    if spec.min is not None:
        return f"a number >= {spec.min:.10g}{sep}{unit}"
    if spec.max is not None:
        return f"a number <= {spec.max:.10g}{sep}{unit}"
    return f"a number in {unit}" if unit else "a number"


class _Checker:
    """The C loader's rules, in its order: top level, member names (recursively), missing keys,
    then each key's value in schema order."""

    def __init__(self, path: Path, schema: Mapping[str, SchemaKey]) -> None:
        self.path = path
        self.schema = schema
        self.values: dict[str, Any] = {}
        self.si: dict[str, Any] = {}

    def fail(self, key: str | None, expected: str, got: str, text: str | None = None) -> VehicleFileError:
        return VehicleFileError(str(self.path), key, expected, got, text)

    def classify(self, path: str) -> tuple[str, str]:
        """("key", "") for a schema key, ("object", example key) for a group, ("unknown", "")."""
        if len(path) >= KEY_PATH_MAX:
            return "unknown", ""
        if path in self.schema:
            return "key", ""
        for key in self.schema:
            if key.startswith(path + "."):
                return "object", key
        return "unknown", ""

    def suggest(self, parent: str, name: str) -> str:
        """The valid name at the level below ``parent`` nearest to ``name``, as a full dotted key; when
        none is within 2 edits, the same name at another place of the schema ("spring" ->
        "front.spring") if there is one (C: suggest)."""
        out = self.nearest(parent, name)
        if out and _edit_distance(name, out.rsplit(".", 1)[-1]) <= 2:
            return out
        for key in self.schema:
            parts = key.split(".")
            if name in parts:
                return ".".join(parts[: parts.index(name) + 1])
        return out

    def nearest(self, parent: str, name: str) -> str:
        """The valid name at the level below ``parent`` nearest to ``name`` (the first of equals)."""
        best, out = None, ""
        for key in self.schema:
            if parent:
                if not key.startswith(parent + "."):
                    continue
                rest = key[len(parent) + 1 :]
            else:
                rest = key
            segment = rest.split(".", 1)[0]
            d = _edit_distance(name, segment)
            if best is None or d < best:
                best, out = d, (f"{parent}.{segment}" if parent else segment)
        return out

    def members(self, obj: _Object, parent: str) -> None:
        for name in getattr(obj, "duplicates", []):
            full = f"{parent}.{name}" if parent else name
            where = f" in '{parent}'" if parent else ""
            raise self.fail(
                full, "each member name once", "it twice", f"duplicate member name '{_show(name, 64)}'{where}"
            )
        for name, value in obj.items():
            full = f"{parent}.{name}" if parent else name
            if "." in name:
                where = f" in '{parent}'" if parent else ""
                raise self.fail(
                    full,
                    "nested objects",
                    "a dotted member name",
                    f"member name '{_show(name)}'{where} contains '.': write the dotted key as nested "
                    "objects",
                )
            kind, example = self.classify(full)
            if kind == "unknown":
                near = self.suggest(parent, name)
                hint = f" (did you mean '{near}'?)" if near else ""
                raise self.fail(
                    full,
                    "a key of the vehicle schema" + hint,
                    "an unknown key",
                    f"unknown key '{parent}{'.' if parent else ''}{_show(name)}'{hint}",
                )
            if kind == "object":
                if not isinstance(value, dict):
                    raise self.fail(full, f"an object (holding keys such as '{example}')", _type_name(value))
                self.members(value, full)

    def chooser_value(self, data: dict, spec: SchemaKey) -> str | None:
        """The value of the enum key a conditional key depends on (an optional one's first value when
        absent); None when it is not one of its values or a required one is absent (reported elsewhere)."""
        assert spec.when_key is not None
        chooser = self.schema[spec.when_key]
        value = _lookup(data, spec.when_key)
        if value is _ABSENT and chooser.required:
            return None  # reported missing
        value = chooser.choices[0] if value is _ABSENT else value
        return value if isinstance(value, str) and value in chooser.choices else None

    def applies(self, data: dict, spec: SchemaKey) -> bool | None:
        """Whether a key applies to this file (always, unless conditional: see :attr:`SchemaKey.when_key`)."""
        if spec.when_key is None:
            return True
        value = self.chooser_value(data, spec)
        return None if value is None else value in spec.when_values

    def missing(self, data: dict) -> None:
        for spec in self.schema.values():  # a key of another template or variant: refused by name
            if spec.when_key is not None and self.applies(data, spec) is False and _lookup(data, spec.key) is not _ABSENT:
                value = self.chooser_value(data, spec)
                raise self.fail(
                    spec.key, f"no such key when '{spec.when_key}' is '{value}'", "the key",
                    f"key '{spec.key}': not used when '{spec.when_key}' is '{value}' (it belongs to "
                    f"'{spec.when_key}' = {'|'.join(spec.when_values)}); remove it",
                )
        missing = [k for k, spec in self.schema.items()
                   if spec.required and _lookup(data, k) is _ABSENT and self.applies(data, spec) is True]
        if missing:
            spec = self.schema[missing[0]]
            what = f"{spec.description}: {_describe_kind(spec)}"
            condition = (f", required when '{spec.when_key}' is '{self.chooser_value(data, spec)}'"
                         if spec.when_key is not None else "")
            more = f", and {len(missing) - 1} more required keys are missing" if len(missing) > 1 else ""
            raise self.fail(
                spec.key,
                _describe_kind(spec),
                "nothing (the key is missing)",
                f"missing key '{spec.key}' ({what}){condition}{more}",
            )

    def read(self, data: dict) -> None:
        for key, spec in self.schema.items():
            value = _lookup(data, key)
            if value is not _ABSENT:
                self.read_key(spec, value)
            elif spec.type == "curve":  # no table: the axis uses its rate (C: n = 0)
                self.values[key] = self.si[key] = ()
            elif spec.type == "number":  # an optional number left out is 0 (C: the zeroed struct)
                self.values[key] = self.si[key] = 0.0
            elif spec.type == "enum" and spec.choices:  # an optional choice left out is its first value (C: 0)
                self.values[key] = self.si[key] = spec.choices[0]

    def read_key(self, spec: SchemaKey, value: Any) -> None:
        key = spec.key
        if spec.type == "string":
            if not isinstance(value, str):
                raise self.fail(key, "a string", _type_name(value))
            if "\0" in value:
                raise self.fail(
                    key,
                    "a string without NUL characters",
                    f"one with \\u0000 at byte {len(value[: value.index(chr(0))].encode())}",
                )
            size = len(value.encode("utf-8"))
            if size >= STRING_CAPACITY:
                raise self.fail(key, f"a string of at most {STRING_CAPACITY - 1} bytes", f"{size} bytes")
            self.values[key] = self.si[key] = value
            return
        if spec.type == "enum":
            choices = ", ".join(f"'{c}'" for c in spec.choices)
            if not isinstance(value, str):
                raise self.fail(key, f"one of {choices}", _type_name(value))
            if value not in spec.choices:
                raise self.fail(key, f"one of {choices}", f"'{_show(value)}'")
            self.values[key] = self.si[key] = value
            return
        if spec.type == "curve":
            self.read_curve(spec, value)
            return
        factor = UNIT_TO_SI[spec.unit]
        if spec.type == "number":
            number = self.read_number(spec, value, "")
            self.values[key] = number
            self.si[key] = number * factor
            return
        if not isinstance(value, list) or len(value) != 3:
            unit = _unit_text(spec)
            raise self.fail(
                key, "an array of 3 numbers" + (f" ({unit})" if unit else ""), _describe_got(value)
            )
        numbers = tuple(
            self.read_number(spec, v, f", component {i + 1} ({'xyz'[i]})") for i, v in enumerate(value)
        )
        self.values[key] = numbers
        self.si[key] = tuple(v * factor for v in numbers)

    def friction_rates(self) -> None:
        """A bushing friction level needs its stick rate (C: kc_add_bushing, the same words)."""
        for key in self.schema:
            for level, rate in (("friction_N", "friction_rate_N_per_mm"),
                                ("rotational_friction_Nm", "rotational_friction_rate_Nm_per_deg")):
                if not key.endswith("." + level) or not self.values.get(key):
                    continue
                prefix = key[: -len(level) - 1]
                if not self.values.get(f"{prefix}.{rate}"):
                    raise self.fail(f"{prefix}.{rate}", "a stick rate > 0", "0",
                                    f"key '{prefix}.{rate}': expected a stick rate > 0 with '{key}' given")

    def consistency(self) -> None:
        """Rules that join several keys (C: vehicle_file.c check_consistency, the same words)."""
        si = self.si
        wheelbase = si["front.hardpoints.wheel_center"][0] - si["rear.hardpoints.wheel_center"][0]
        unsprung = 2.0 * (si["front.unsprung_mass_kg"] + si["front.lca_mass_kg"] + si["rear.unsprung_mass_kg"])
        if wheelbase > 0.0 and si["mass.total_kg"] - unsprung > 0.05 * si["mass.total_kg"]:  # else the FMU's mass check
            front = (si["mass.cog_x_mm"] - si["rear.hardpoints.wheel_center"][0]) / wheelbase
            for axle, share in (("front", front), ("rear", 1.0 - front)):
                self.wheel_centre(axle, share)
        self.rack_mounts()

    def wheel_centre(self, axle: str, axle_share: float) -> None:
        """A wheel centre far below the tyre's loaded radius (C: check_wheel_centre, whose comment gives
        the reasons): the tyre would be compressed by more than DESIGN_DEFLECTION_MAX static deflections
        under the heavier side's share of the weight at the design position, and by more than
        DESIGN_RADIUS_SHARE of its unloaded radius."""
        si = self.si
        wc = si[f"{axle}.hardpoints.wheel_center"]
        radius, rate = si[f"{axle}.tyre.unloaded_radius_mm"], si[f"{axle}.tyre.vertical_rate_N_per_mm"]
        half_track = wc[1]
        side_share = (half_track + abs(si["mass.cog_y_mm"])) / (2.0 * half_track) if half_track > 0.0 else 0.0
        load = si["mass.total_kg"] * GRAVITY * axle_share * side_share
        if not (load > 0.0 and rate > 0.0):
            return
        deflection = load / rate
        allowed = max(DESIGN_DEFLECTION_MAX * deflection, DESIGN_RADIUS_SHARE * radius)
        min_z = radius - allowed
        if wc[2] >= min_z:
            return
        key = f"{axle}.hardpoints.wheel_center"
        expected = f"a wheel-centre height of at least {min_z * 1e3:.1f} mm at the design (loaded) position"
        got = f"{wc[2] * 1e3:.1f} mm"
        raise self.fail(
            key, expected, got,
            f"key '{key}', component 3 (z): expected {expected}, got {got}: the tyre ('{axle}.tyre.unloaded_radius_mm' "
            f"{radius * 1e3:.1f} mm, '{axle}.tyre.vertical_rate_N_per_mm' {rate * 1e-3:.1f} N/mm) would be "
            f"compressed by {(radius - wc[2]) * 1e3:.1f} mm, more than {allowed * 1e3:.1f} mm (the larger of "
            f"{DESIGN_DEFLECTION_MAX:g} times its static deflection of {deflection * 1e3:.1f} mm under the corner's "
            f"share of the weight, {load:.0f} N, and {DESIGN_RADIUS_SHARE:g} of its unloaded radius)",
        )

    def rack_mounts(self) -> None:
        """Compliant rack housing mounts need a radial and a torsional rate or table (C: check_rack_mounts)."""
        prefix = "front.bushings.rack_mounts"
        given = {
            axis: bool(self.values.get(f"{prefix}.{axis}_{unit}")) or bool(self.values.get(f"{prefix}.{axis}_curve"))
            for axis, unit in (("radial", "N_per_mm"), ("torsional", "Nm_per_deg"), ("conical", "Nm_per_deg"))
        }
        if not any(given.values()):
            return
        for axis, unit, holds in (("radial", "N_per_mm", "across its axis"),
                                  ("torsional", "Nm_per_deg", "turning about its axis")):
            if not given[axis]:
                key = f"{prefix}.{axis}_{unit}"
                expected = (f"a rate > 0 (or '{prefix}.{axis}_curve') when the rack housing mounts are compliant "
                            "(another of their rates given; all rates 0 = an ideal housing)")
                raise self.fail(key, expected, "0",
                                f"key '{key}': expected {expected}, got 0: nothing else holds the rack {holds}")

    def read_curve(self, spec: SchemaKey, value: Any) -> None:
        """A force-deflection table (C: read_curve): pairs checked in file units, stored in SI."""
        key = spec.key
        x_unit, f_unit = CURVE_UNITS[spec.unit]
        if not isinstance(value, list) or not 2 <= len(value) <= CURVE_POINTS:
            raise self.fail(key, _describe_curve(spec), _describe_got(value))
        points: list[tuple[float, float]] = []
        for i, pair in enumerate(value, start=1):
            if not isinstance(pair, list) or len(pair) != 2:
                raise self.point_fail(key, i, f"a pair [deflection, force] ({x_unit}, {f_unit})", _describe_got(pair))
            x = self.read_curve_number(key, pair[0], i, "deflection", x_unit)
            f = self.read_curve_number(key, pair[1], i, "force", f_unit)
            if points and not x > points[-1][0]:
                got = f"{x:.10g} {x_unit} after {points[-1][0]:.10g} {x_unit}"
                raise self.point_fail(key, i, "deflections increasing from point to point", got,
                                      f"deflections must increase from point to point, got {got}")
            if points and not f > points[-1][1]:
                got = f"{f:.10g} {f_unit} after {points[-1][1]:.10g} {f_unit}"
                raise self.point_fail(key, i, "forces increasing with the deflection", got,
                                      "forces must increase with the deflection (a positive rate everywhere), "
                                      f"got {got}")
            points.append((x, f))
        must = "the table must pass through [0, 0] (no load at zero deflection)"
        zero = next((i for i, (x, _) in enumerate(points) if x == 0.0), None)
        if zero is None:
            raise self.fail(key, "a point [0, 0]", "no point at deflection 0",
                            f"key '{key}': {must}, but no point has deflection 0")
        if points[zero][1] != 0.0:
            got = f"{points[zero][1]:.10g} {f_unit} at deflection 0"
            raise self.point_fail(key, zero + 1, "force 0 at deflection 0", got, f"{must}, got {got}")
        full = [(-x, -f) for x, f in reversed(points[1:])] + points if zero == 0 else points
        sx, sf = UNIT_TO_SI[x_unit], UNIT_TO_SI[f_unit]
        self.values[key] = tuple(points)
        self.si[key] = tuple((x * sx, f * sf) for x, f in full)

    def point_fail(self, key: str, point: int, expected: str, got: str, what: str | None = None) -> VehicleFileError:
        """An error at one point of a curve: "key 'k', point 3: <what>" (what: "expected ..., got ...")."""
        what = what or f"expected {expected}, got {got}"
        return self.fail(key, expected, got, f"key '{key}', point {point}: {what}")

    def read_curve_number(self, key: str, value: Any, point: int, what: str, unit: str) -> float:
        """One number of a curve point (C: read_curve_number)."""
        if isinstance(value, _NonFinite):
            raise self.point_fail(key, point, "a finite number", f"{value.text} (JSON has no NaN or Infinity)")
        if not _is_number(value):
            raise self.point_fail(key, point, f"a number in {unit} (the {what})", _describe_got(value))
        if not math.isfinite(value):
            raise self.point_fail(key, point, "a finite number", f"{_describe_got(value)} (beyond the range of a double)")
        return float(value)

    def read_number(self, spec: SchemaKey, value: Any, where: str) -> float:
        expect = _describe_number(spec)
        got = _describe_got(value)

        def fail(expected: str, got_text: str) -> VehicleFileError:
            text = f"key '{spec.key}'{where}: expected {expected}, got {got_text}" if where else None
            return self.fail(spec.key, expected, got_text + (f" ({where[2:]})" if where else ""), text)

        if isinstance(value, _NonFinite):
            raise fail("a finite number", f"{value.text} (JSON has no NaN or Infinity)")
        if not _is_number(value):
            raise fail(expect, got)
        if not math.isfinite(value):
            raise fail("a finite number", f"{got} (beyond the range of a double)")
        lo = -math.inf if spec.min is None else spec.min
        hi = math.inf if spec.max is None else spec.max
        if not lo <= value <= hi:
            raise fail(expect, got)
        return float(value)


_ABSENT = object()


def _plain(value: Any) -> Any:
    """The parsed JSON with plain dict/list/float values (no parser helper types)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, _Number):
        return float(value)
    if isinstance(value, _NonFinite):
        return float("nan")
    return value


def _lookup(data: Any, key: str) -> Any:
    """The value at a dotted key, ``_ABSENT`` if absent (or an object on the way is not an object)."""
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return _ABSENT
        node = node[part]
    return node


def _read_json(path: Path) -> Any:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise VehicleFileError(
            str(path), None, "a readable file", reason, f"cannot open the file ({reason})"
        ) from None
    if len(raw) > MAX_FILE_SIZE:
        raise VehicleFileError(
            str(path),
            None,
            f"at most {MAX_FILE_SIZE} bytes",
            f"{len(raw)} bytes",
            f"too large ({len(raw)} bytes; a vehicle file may have at most {MAX_FILE_SIZE} bytes)",
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise VehicleFileError(
            str(path),
            None,
            "UTF-8 text",
            str(exc),
            f"JSON syntax error: not UTF-8 text ({exc.reason} at byte {exc.start})",
        ) from None
    if text.startswith(_BOM):  # RFC 8259 section 8.1 lets a parser ignore it, and the C loader does
        text = text[len(_BOM) :]
    try:
        data = json.loads(
            text, object_pairs_hook=_pairs, parse_float=_Number, parse_int=_Number, parse_constant=_NonFinite
        )
    except json.JSONDecodeError as exc:
        raise VehicleFileError(
            str(path),
            None,
            "valid JSON",
            exc.msg,
            f"JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}",
        ) from None
    except RecursionError:
        raise VehicleFileError(
            str(path), None, "valid JSON", "nesting too deep", "JSON syntax error: nesting too deep"
        ) from None
    _check_surrogates(path, text)
    return data


_BOM = "\ufeff"
# A JSON string literal (in text that parsed, no quote stands outside one) and the escapes inside it.
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_ESCAPE = re.compile(r"\\(?:u([0-9a-fA-F]{4})|.)", re.DOTALL)


def _check_surrogates(path: Path, text: str) -> None:
    """Refuse an escaped UTF-16 surrogate without its partner (C: json.c parse_escape, same words).

    Python's parser keeps it as a lone surrogate, which no UTF-8 text can hold; the C loader refuses it
    as a syntax error at the escape.
    """
    if "\\u" not in text:
        return
    for literal in _STRING.finditer(text):
        escapes = list(_ESCAPE.finditer(literal.group()))
        i = 0
        while i < len(escapes):
            unit = escapes[i].group(1)
            cp = int(unit, 16) if unit else 0
            if 0xD800 <= cp <= 0xDBFF:
                nxt = escapes[i + 1] if i + 1 < len(escapes) else None
                low = int(nxt.group(1), 16) if nxt is not None and nxt.group(1) else 0
                adjacent = nxt is not None and nxt.start() == escapes[i].end()
                if adjacent and 0xDC00 <= low <= 0xDFFF:
                    i += 2
                    continue
                why = "a high surrogate must be followed by a \\uDC00-\\uDFFF escape"
            elif 0xDC00 <= cp <= 0xDFFF:
                why = "a low surrogate without a high one before it"
            else:
                i += 1
                continue
            at = literal.start() + escapes[i].start()
            line = text.count("\n", 0, at) + 1
            column = at - text.rfind("\n", 0, at)
            message = f"unpaired UTF-16 surrogate \\u{cp:04X} in a string ({why})"
            raise VehicleFileError(
                str(path), None, "valid JSON", message, f"JSON syntax error at line {line}, column {column}: {message}"
            )


def load_vehicle(path: str | os.PathLike[str]) -> Vehicle:
    """Load and check a vehicle file; raise :class:`VehicleFileError` naming the key on any problem.

    Whether the FMU can assemble it: :func:`kcengine.run.assembly.check_assembly`.
    """
    path = Path(path)
    data = _read_json(path)
    checker = _Checker(path, vehicle_schema())
    if not isinstance(data, dict):
        raise checker.fail(
            None,
            "a JSON object at the top level",
            _type_name(data),
            f"expected a JSON object at the top level, got {_type_name(data)}",
        )
    checker.members(data, "")
    checker.missing(data)
    checker.read(data)
    checker.friction_rates()
    checker.consistency()
    vehicle = Vehicle(
        name=checker.values.get("name", ""),
        source=checker.values.get("source", ""),
        path=path.resolve(),
        raw=_plain(data),
        values=MappingProxyType(checker.values),
        si=MappingProxyType(checker.si),
    )
    return vehicle

