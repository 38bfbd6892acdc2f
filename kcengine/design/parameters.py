"""Design parameters: numeric vehicle-file values named by key path, and variants of a vehicle.

A design parameter is any number of the vehicle file, named as the file names it: a dotted key
(``front.anti_roll_bar.rate_nm_per_deg``), and for a point one coordinate of it
(``front.hardpoints.lca_outer.z``). Its bounds are in the key's file unit (the schema's: mm, deg, N/mm,
...), its scale linear or log. The file holds the left side of each axle and the model mirrors it, so
a parameter moves both sides of its axle together; a side of its own is not a vehicle-file value.

A variant is the base vehicle plus a few changes (key -> value). :func:`vehicle_with` makes it: the
base's data with the changes, checked by the same rules as a vehicle file the user writes
(:func:`~kcengine.vehicle.load_vehicle`), into a file of a folder the caller owns (the FMU reads a
vehicle as a file), so that no vehicle file of the user's is written or changed.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ..errors import KcrigError
from ..vehicle import STRING_CAPACITY, SchemaKey, Vehicle, _edit_distance, load_vehicle, vehicle_schema

__all__ = ["DesignParameter", "DesignParameterError", "check_applies", "check_parameters", "parameter_value",
           "vehicle_with"]

_AXES = {"x": 0, "y": 1, "z": 2}


class DesignParameterError(KcrigError):
    """A design parameter or a variant's change that names no numeric vehicle-file value, or bounds
    that cannot be sampled; the message names the parameter and what was expected."""


@dataclass(frozen=True)
class DesignParameter:
    """A numeric vehicle-file value varied between ``lower`` and ``upper`` (in the key's file unit).

    ``scale``: ``"linear"``, or ``"log"`` for a value sampled evenly in its logarithm (a rate over
    decades; both bounds then > 0)."""

    key: str
    lower: float
    upper: float
    scale: Literal["linear", "log"] = "linear"

    def unit(self) -> str:
        """The key's file unit, from the vehicle schema."""
        return _schema_key(self.key)[0].unit

    def from_unit(self, u: float) -> float:
        """The value at ``u`` in [0, 1] of the range (0: lower, 1: upper, exactly) on the parameter's scale."""
        if u <= 0.0 or u >= 1.0:
            return self.lower if u <= 0.0 else self.upper
        if self.scale == "log":
            return math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower)))
        return self.lower + u * (self.upper - self.lower)


def _schema_key(key: str) -> tuple[SchemaKey, int | None]:
    """The schema row of ``key`` and the coordinate it names (None: a number key)."""
    if not isinstance(key, str) or not key:
        raise DesignParameterError(f"design parameter {key!r}: expected a vehicle-file key such as "
                                   "'front.anti_roll_bar.rate_nm_per_deg' or 'front.hardpoints.lca_outer.z'")
    schema = vehicle_schema()
    spec = schema.get(key)
    axis: int | None = None
    if spec is None and "." in key:
        head, tail = key.rsplit(".", 1)
        point = schema.get(head)
        if point is not None and point.type == "vec3":
            if tail not in _AXES:
                raise DesignParameterError(f"design parameter '{key}': '{head}' is a point; expected its "
                                           f"coordinate '{head}.x', '{head}.y' or '{head}.z', got '.{tail}'")
            spec, axis = point, _AXES[tail]
    if spec is None:
        near = sorted(schema, key=lambda k: _edit_distance(k, key))[:1]
        hint = f" (did you mean '{near[0]}'?)" if near and _edit_distance(near[0], key) <= max(3, len(key) // 4) else ""
        raise DesignParameterError(f"design parameter '{key}': no such vehicle-file key{hint}")
    if spec.type == "vec3" and axis is None:
        raise DesignParameterError(f"design parameter '{key}': is a point; expected one coordinate of it, "
                                   f"'{key}.x', '{key}.y' or '{key}.z'")
    if spec.type not in ("number", "vec3"):
        raise DesignParameterError(f"design parameter '{key}': expected a number of the vehicle file, "
                                   f"got a key of type {spec.type.split(':')[0]}")
    return spec, axis


def _in_range(key: str, spec: SchemaKey, value: float, what: str) -> None:
    if not math.isfinite(value):
        raise DesignParameterError(f"design parameter '{key}': {what} must be a finite number, got {value!r}")
    lo = -math.inf if spec.min is None else spec.min
    hi = math.inf if spec.max is None else spec.max
    if spec.type == "number" and not lo <= value <= hi:
        raise DesignParameterError(f"design parameter '{key}': {what} {value:g} {spec.unit} is outside the "
                                   f"vehicle file's range {spec.min:g} .. {spec.max:g} {spec.unit}")


def check_parameters(parameters: Sequence[DesignParameter]) -> list[DesignParameter]:
    """``parameters`` checked: each names a numeric vehicle-file value (once), its bounds finite,
    ordered (lower < upper), inside the schema's range, and > 0 for a log scale."""
    seen: set[str] = set()
    for p in parameters:
        if not isinstance(p, DesignParameter):
            raise DesignParameterError(f"design parameters: expected DesignParameter items, got {type(p).__name__}")
        spec, _ = _schema_key(p.key)
        if p.key in seen:
            raise DesignParameterError(f"design parameter '{p.key}': given twice")
        seen.add(p.key)
        _in_range(p.key, spec, float(p.lower), "lower bound")
        _in_range(p.key, spec, float(p.upper), "upper bound")
        if not p.lower < p.upper:
            raise DesignParameterError(f"design parameter '{p.key}': expected lower < upper, got "
                                       f"{p.lower:g} .. {p.upper:g} {spec.unit}")
        if p.scale not in ("linear", "log"):
            raise DesignParameterError(f"design parameter '{p.key}': scale 'linear' or 'log', got {p.scale!r}")
        if p.scale == "log" and p.lower <= 0:
            raise DesignParameterError(f"design parameter '{p.key}': a log scale needs bounds > 0, got "
                                       f"{p.lower:g} .. {p.upper:g} {spec.unit}")
    return list(parameters)


def _node(data: dict[str, Any], key: str, create: bool) -> tuple[dict[str, Any], str]:
    """The object holding ``key``'s last part, and that part."""
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            if not create:
                raise KeyError(key)
            child = node[part] = {}
        node = child
    return node, parts[-1]


def parameter_value(vehicle: Vehicle, key: str) -> float:
    """The value of ``key`` (a number key or a point's coordinate) in ``vehicle``, in its file unit."""
    spec, axis = _schema_key(key)
    name = spec.key
    if name not in vehicle.values:
        raise DesignParameterError(f"design parameter '{key}': the vehicle {vehicle.name!r} ({vehicle.path}) "
                                   "has no value for it (an optional key it leaves out, or one of another template)")
    value = vehicle.values[name]
    return float(value[axis]) if axis is not None else float(value)


def check_applies(base: Vehicle, key: str) -> None:
    """Refuse ``key`` when it is a key of another template or variant than ``base`` has (e.g. a
    double-wishbone point on a MacPherson car), naming the chooser and its value in ``base``."""
    spec, _ = _schema_key(key)
    if spec.when_key is None:
        return
    chooser = vehicle_schema()[spec.when_key]
    value = base.values.get(spec.when_key, chooser.choices[0] if chooser.choices else None)
    if value not in spec.when_values:
        raise DesignParameterError(f"design parameter '{key}': a key of {spec.when_key} = {'|'.join(spec.when_values)}; "
                                   f"the vehicle {base.name!r} has {spec.when_key} = {value!r}")


def _variant_source(source: str, said: list[str]) -> str:
    """The variant's ``source``: what changed, then the base's source, cut to what a vehicle file's
    string holds (the changes themselves are the design's, in full)."""
    text = f"variant: {', '.join(said)}; of: {source}"
    raw = text.encode("utf-8")
    if len(raw) <= STRING_CAPACITY - 1:
        return text
    return raw[: STRING_CAPACITY - 4].decode("utf-8", "ignore") + "..."


def vehicle_with(base: Vehicle, changes: Mapping[str, float], folder: str | os.PathLike[str]) -> Vehicle:
    """The variant of ``base`` with ``changes`` (key -> value in the key's file unit), checked as a
    vehicle file is, in a file of ``folder`` named by its content (the same variant twice: one file).
    A key the base leaves out (an optional one) is added; one of another template is refused by the
    check, naming it. The variant's ``source`` says what changed (:func:`_variant_source`)."""
    data = copy.deepcopy(dict(base.raw))
    said = []
    for key, value in changes.items():
        spec, axis = _schema_key(key)
        check_applies(base, key)
        value = float(value)
        _in_range(key, spec, value, "value")
        node, last = _node(data, spec.key, create=True)
        if axis is None:
            node[last] = value
        else:
            point = node.get(last)
            if not (isinstance(point, list) and len(point) == 3):
                raise DesignParameterError(f"design parameter '{key}': the vehicle {base.name!r} has no point "
                                           f"'{spec.key}' to change")
            point = list(point)
            point[axis] = value
            node[last] = point
        said.append(f"{key} = {value!r} {spec.unit}")
    if said:
        data["source"] = _variant_source(base.source, said)
    text = json.dumps(data, indent=1, allow_nan=False)
    name = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(folder) / f"variant-{name}.json"
    if not path.exists():
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    return load_vehicle(path)
