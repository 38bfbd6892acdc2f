"""The FMU's variables as kcengine sees them: name, type, value reference, unit, start, range.

Two readers give the same :class:`VariableCatalog`:

- :func:`catalog_from_model_description` reads an FMU's ``modelDescription.xml`` (what the runner
  uses; it is generated from ``fmu/variables.csv``);
- :func:`catalog_from_csv` reads ``fmu/variables.csv`` itself in a repository checkout (rows with
  ``{c}`` expand to FL, FR, RL, RR; value references are per type in row order).

:func:`default_catalog` picks one without an FMU instance, so schedules can be checked when they are
built; the runner checks them again against the FMU it actually runs.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = [
    "CORNERS",
    "INSTALLED_VARIABLES",
    "Variable",
    "VariableCatalog",
    "catalog_from_csv",
    "catalog_from_model_description",
    "default_catalog",
    "default_fmu_path",
    "repo_root",
]

CORNERS = ("FL", "FR", "RL", "RR")
"""Corner order used everywhere (variables.csv expansion, channel numbering)."""

_TYPES = ("Real", "Integer", "Boolean", "String")


@dataclass(frozen=True)
class Variable:
    """One scalar FMU variable."""

    name: str
    type: str  # Real | Integer | Boolean | String
    causality: str
    variability: str
    value_reference: int
    unit: str = ""
    start: float | int | bool | str | None = None
    min: float | None = None
    max: float | None = None
    description: str = ""


class VariableCatalog(Mapping[str, Variable]):
    """Variables by name, in declaration order."""

    def __init__(self, variables: Iterable[Variable], source: str = "") -> None:
        self._vars: dict[str, Variable] = {}
        for var in variables:
            if var.name in self._vars:
                raise ValueError(f"{source}: variable {var.name!r} declared twice")
            self._vars[var.name] = var
        self.source = source

    def __getitem__(self, name: str) -> Variable:
        return self._vars[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._vars)

    def __len__(self) -> int:
        return len(self._vars)

    def __repr__(self) -> str:
        return f"VariableCatalog({len(self)} variables from {self.source or '?'})"

    def select(self, causality: str | None = None, type: str | None = None) -> list[Variable]:
        """Variables with the given causality and/or type, in declaration order."""
        return [
            v
            for v in self._vars.values()
            if (causality is None or v.causality == causality) and (type is None or v.type == type)
        ]

    @property
    def inputs(self) -> list[Variable]:
        """Variables with causality ``input``."""
        return self.select(causality="input")


def _to_float(text: Any) -> float | None:
    if text is None:
        return None
    if isinstance(text, (int, float)):
        return float(text)
    text = str(text).strip()
    return float(text) if text else None


def _start_value(type_: str, text: Any) -> float | int | bool | str | None:
    if text is None:
        return None
    if type_ == "String":
        return str(text)
    if isinstance(text, str):
        text = text.strip()
        if not text:
            return None
    if type_ == "Boolean":
        if isinstance(text, str):
            return text.lower() in ("true", "1")
        return bool(text)
    if type_ == "Integer":
        return int(float(text))
    return float(text)


def catalog_from_csv(path: str | os.PathLike[str]) -> VariableCatalog:
    """Read ``fmu/variables.csv`` (the single source of truth) into a catalog."""
    path = Path(path)
    rows: list[dict[str, str]] = []
    with path.open(newline="", encoding="utf-8") as f:
        lines = [line for line in f if line.strip() and not line.lstrip().startswith("#")]
    rows = list(csv.DictReader(lines))
    counters = {t: 0 for t in _TYPES}
    out: list[Variable] = []
    for row in rows:
        type_ = row["type"].strip()
        if type_ not in counters:
            raise ValueError(f"{path}: variable {row['name']!r}: unknown type {type_!r}")
        names = [row["name"].replace("{c}", c) for c in CORNERS] if "{c}" in row["name"] else [row["name"]]
        for name in names:
            out.append(
                Variable(
                    name=name.strip(),
                    type=type_,
                    causality=row["causality"].strip(),
                    variability=row["variability"].strip(),
                    value_reference=counters[type_],
                    unit=(row.get("unit") or "").strip(),
                    start=_start_value(type_, row.get("start")),
                    min=_to_float(row.get("min")),
                    max=_to_float(row.get("max")),
                    description=(row.get("description") or "").strip(),
                )
            )
            counters[type_] += 1
    return VariableCatalog(out, source=str(path))


def catalog_from_model_description(model_description: Any, source: str = "") -> VariableCatalog:
    """Build a catalog from an ``fmpy.model_description.ModelDescription``."""
    out: list[Variable] = []
    for mv in model_description.modelVariables:
        declared = getattr(mv, "declaredType", None)
        unit = mv.unit if getattr(mv, "unit", None) else getattr(declared, "unit", None)
        vmin = mv.min if getattr(mv, "min", None) is not None else getattr(declared, "min", None)
        vmax = mv.max if getattr(mv, "max", None) is not None else getattr(declared, "max", None)
        out.append(
            Variable(
                name=mv.name,
                type=str(mv.type),
                causality=str(mv.causality),
                variability=str(mv.variability),
                value_reference=int(mv.valueReference),
                unit=unit or "",
                start=_start_value(str(mv.type), mv.start),
                min=_to_float(vmin),
                max=_to_float(vmax),
                description=mv.description or "",
            )
        )
    return VariableCatalog(out, source=source or "modelDescription.xml")


def repo_root() -> Path | None:
    """The repository root when kcengine runs from a checkout (it holds ``fmu/variables.csv``)."""
    root = Path(__file__).resolve().parent.parent
    return root if (root / "fmu" / "variables.csv").is_file() else None


def default_fmu_path() -> Path:
    """``$KCRIG_FMU`` if set, else ``fmu/build/VirtualKCRig.fmu`` of the checkout kcengine lives in."""
    env = os.environ.get("KCRIG_FMU")
    if env:
        return Path(env).expanduser()
    root = repo_root() or Path(__file__).resolve().parent.parent
    return root / "fmu" / "build" / "VirtualKCRig.fmu"


@lru_cache(maxsize=4)
def _cached_catalog(kind: str, path: str, mtime: float) -> VariableCatalog:
    if kind == "csv":
        return catalog_from_csv(path)
    from fmpy import read_model_description

    return catalog_from_model_description(read_model_description(path), source=path)


INSTALLED_VARIABLES = Path(__file__).resolve().parent / "fmu" / "variables.csv"
"""The copy of ``fmu/variables.csv`` installed with kcengine (pyproject maps ``fmu/`` to
``kcengine/fmu``); a checkout reads its own ``fmu/variables.csv`` instead."""


def default_catalog() -> VariableCatalog | None:
    """The catalog to check schedules against (and to describe channels) when no FMU instance is at hand.

    ``$KCRIG_FMU``'s model description if that variable is set, else the checkout's
    ``fmu/variables.csv``, else the copy installed with kcengine, else the default FMU's model
    description; None if none exists.
    """
    candidates: list[tuple[str, Path]] = []
    if os.environ.get("KCRIG_FMU"):
        candidates.append(("fmu", default_fmu_path()))
    root = repo_root()
    if root is not None:
        candidates.append(("csv", root / "fmu" / "variables.csv"))
    candidates.append(("csv", INSTALLED_VARIABLES))
    candidates.append(("fmu", default_fmu_path()))
    for kind, path in candidates:
        if path.is_file():
            return _cached_catalog(kind, str(path), path.stat().st_mtime)
    return None


def is_finite_number(value: Any) -> bool:
    """True for a real number (not bool) that is finite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
