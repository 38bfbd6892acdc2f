"""MATLAB result files (.mat, v5): :func:`write_mat` (:mod:`.mat_elements`) and :func:`read_mat`
(``scipy.io.loadmat``).

Variables (layout in docs/result-files.md; every vector is a column, n = samples)::

    time                   n x 1 double, s
    FrontLHwheeltoeindeg   n x 1 double, one per channel, named by its rig-style name, channel unit
    kcrig_channels         struct of m x 1 fields: number, name, rig_name, unit, description,
                           setup_offset (NaN where none), has_setup_offset (logical)
    kcrig_header           struct: format, format_version, vehicle, test_name, test_number, date,
                           software, software_version, fmu_version, fmu_guid, sample_rate,
                           metadata_json, phases (struct: name, t0, t1), log (cell)
    kcrig_inputs           struct: name (cell), values (n x k double); only when inputs were recorded

In MATLAB: ``r = load('result.mat'); plot(r.time, r.FrontLHwheeltoeindeg)``;
``jsondecode(r.kcrig_header.metadata_json)`` gives the metadata.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .common import (
    FORMAT_NAME,
    FORMAT_VERSION,
    ResultFileError,
    atomic_path,
    check_readable,
    file_channels,
    from_json,
    header_fields,
    to_json,
)
from .mat_elements import MatElementError, write_variables

if TYPE_CHECKING:
    from ..result import KCResult

__all__ = ["CHANNELS_VAR", "HEADER_VAR", "INPUTS_VAR", "read_mat", "write_mat"]

HEADER_VAR = "kcrig_header"
CHANNELS_VAR = "kcrig_channels"
INPUTS_VAR = "kcrig_inputs"
TIME_VAR = "time"
_RESERVED = {HEADER_VAR, CHANNELS_VAR, INPUTS_VAR, TIME_VAR}
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}")


def _column(values: Any) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(-1, 1)


def _cell(texts: list[str]) -> np.ndarray:
    cell = np.empty((len(texts), 1), dtype=object)
    for i, text in enumerate(texts):
        cell[i, 0] = text
    return cell


def _variables(result: KCResult, path: Path) -> dict[str, Any]:
    head = header_fields(result)
    variables: dict[str, Any] = {TIME_VAR: _column(result.time)}
    for ch in result.channels:
        name = ch.rig_name
        if not _IDENTIFIER.fullmatch(name) or name in _RESERVED:
            raise ResultFileError(
                path,
                f"a MATLAB variable name (letter, then letters, digits or _, at most 63, "
                f"not one of {sorted(_RESERVED)}) as rig name of channel {ch.number}",
                repr(name),
            )
        variables[name] = _column(result.get_channel(ch.number))
    offsets = [result.setup_offsets.get(ch.name) for ch in result.channels]
    variables[CHANNELS_VAR] = {
        "number": _column([ch.number for ch in result.channels]),
        "name": _cell([ch.name for ch in result.channels]),
        "rig_name": _cell([ch.rig_name for ch in result.channels]),
        "unit": _cell([ch.unit for ch in result.channels]),
        "description": _cell([ch.description for ch in result.channels]),
        "setup_offset": _column([math.nan if v is None else v for v in offsets]),
        "has_setup_offset": np.array([v is not None for v in offsets], dtype=bool).reshape(-1, 1),
    }
    phases = list(result.phases.items())
    variables[HEADER_VAR] = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        **{key: head[key] for key in head},
        "metadata_json": to_json(result.metadata),
        "phases": {
            "name": _cell([name for name, _ in phases]),
            "t0": _column([t0 for _, (t0, _) in phases]),
            "t1": _column([t1 for _, (_, t1) in phases]),
        },
        "log": _cell(list(result.log)),
    }
    if result.inputs:
        names = list(result.inputs)
        variables[INPUTS_VAR] = {
            "name": _cell(names),
            "values": np.column_stack([result.inputs[n] for n in names]).astype(np.float64),
        }
    return variables


def write_mat(result: KCResult, path: str | os.PathLike[str]) -> Path:
    """Write ``result`` as a MATLAB v5 .mat file, atomically; returns the path.

    The bytes ``scipy.io.savemat`` writes for the variables (:mod:`.mat_elements`, a third of its
    time). Uncompressed: zlib made the file a third smaller and cost six times the simulation.
    """
    path = Path(path)
    variables = _variables(result, path)
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        try:
            write_variables(f, variables)
        except MatElementError as exc:
            raise ResultFileError(path, f"{exc.expected} in {exc.what}", exc.got) from None
    return path


# ---------------------------------------------------------------------- reading
class _Struct:
    """Field access on a 1x1 struct as loadmat returns it, with errors naming the file and field."""

    def __init__(self, path: Path, value: Any, name: str) -> None:
        self.path = path
        self.name = name
        names = getattr(getattr(value, "dtype", None), "names", None)
        if not names or value.size != 1:
            raise ResultFileError(path, f"{name} to be a 1x1 struct", _describe(value))
        self.value = value.reshape(-1)[0]
        self.fields = set(names)

    def field(self, key: str) -> Any:
        if key not in self.fields:
            raise ResultFileError(
                self.path, f"a field {key!r} in {self.name}", f"fields {sorted(self.fields)}"
            )
        return self.value[key]

    def text(self, key: str) -> str:
        return _text(self.path, self.field(key), f"{self.name}.{key}")

    def texts(self, key: str) -> list[str]:
        value = self.field(key)
        if not isinstance(value, np.ndarray) or (value.size and value.dtype != object):
            raise ResultFileError(
                self.path, f"{self.name}.{key} to be a cell array of text", _describe(value)
            )
        return [
            _text(self.path, item, f"{self.name}.{key}{{{i + 1}}}")
            for i, item in enumerate(value.reshape(-1))
        ]

    def numbers(self, key: str) -> np.ndarray:
        value = self.field(key)
        try:
            return np.asarray(value, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ResultFileError(self.path, f"{self.name}.{key} to be numeric", _describe(value)) from None

    def struct(self, key: str) -> _Struct:
        return _Struct(self.path, self.field(key), f"{self.name}.{key}")


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"an array of {value.dtype} with shape {value.shape}"
    return type(value).__name__


def _text(path: Path, value: Any, what: str) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind == "U":
        if value.size == 0:
            return ""
        if value.size == 1:
            return str(value.reshape(-1)[0])
    raise ResultFileError(path, f"{what} to be text", _describe(value))


def read_mat(path: str | os.PathLike[str], cls: type[KCResult] | None = None) -> KCResult:
    """Read a .mat file written by :func:`write_mat`."""
    from scipy.io import loadmat

    if cls is None:
        from ..result import KCResult as cls
    path = Path(path)
    check_readable(path)
    try:
        content = loadmat(path, squeeze_me=False, chars_as_strings=True, mat_dtype=False)
    except Exception as exc:  # scipy raises MatReadError, ValueError, IndexError, ... on foreign bytes
        raise ResultFileError(
            path, "a MATLAB .mat file (kcrig result)", f"a file MATLAB readers reject: {exc}"
        ) from None
    if HEADER_VAR not in content:
        raise ResultFileError(
            path,
            f"a kcrig result .mat (a {HEADER_VAR!r} struct, written by KCResult.save_mat)",
            f"variables {sorted(k for k in content if not k.startswith('__'))}",
        )
    header = _Struct(path, content[HEADER_VAR], HEADER_VAR)
    if header.text("format") != FORMAT_NAME:
        raise ResultFileError(path, f"{HEADER_VAR}.format {FORMAT_NAME!r}", repr(header.text("format")))
    if header.text("format_version") != FORMAT_VERSION:
        raise ResultFileError(path, f"format version {FORMAT_VERSION}", repr(header.text("format_version")))
    if CHANNELS_VAR not in content:
        raise ResultFileError(path, f"a channel table (the {CHANNELS_VAR!r} struct)", "none")
    table = _Struct(path, content[CHANNELS_VAR], CHANNELS_VAR)
    numbers = table.numbers("number")
    names = table.texts("name")
    units = table.texts("unit")
    rig_names = table.texts("rig_name")
    offsets_in = table.numbers("setup_offset")
    has_offset = table.numbers("has_setup_offset")
    count = numbers.size
    for key, column in (
        ("name", names),
        ("unit", units),
        ("rig_name", rig_names),
        ("setup_offset", offsets_in),
        ("has_setup_offset", has_offset),
    ):
        if len(column) != count:
            raise ResultFileError(
                path, f"{count} rows in {CHANNELS_VAR}.{key} (one per channel)", f"{len(column)}"
            )
    if not np.all(numbers == np.round(numbers)):
        raise ResultFileError(path, f"whole channel numbers in {CHANNELS_VAR}.number", repr(numbers.tolist()))
    channels = file_channels(path, [(int(n), name, unit) for n, name, unit in zip(numbers, names, units)])
    offsets = {ch.name: float(v) for ch, v, has in zip(channels, offsets_in, has_offset) if has}

    if TIME_VAR not in content:
        raise ResultFileError(path, f"a {TIME_VAR!r} variable (s)", "none")
    time = np.asarray(content[TIME_VAR], dtype=np.float64).reshape(-1)
    columns = []
    for ch, rig_name in zip(channels, rig_names):
        if rig_name not in content:
            raise ResultFileError(path, f"a variable {rig_name!r} (channel {ch.number}, {ch.name})", "none")
        column = np.asarray(content[rig_name], dtype=np.float64).reshape(-1)
        if column.size != time.size:
            raise ResultFileError(path, f"{time.size} samples in {rig_name!r} (as in time)", f"{column.size}")
        columns.append(column)
    values = np.column_stack(columns) if columns else np.empty((time.size, 0))

    metadata = from_json(path, header.text("metadata_json"), f"{HEADER_VAR}.metadata_json")
    if not isinstance(metadata, dict):
        raise ResultFileError(
            path, f"{HEADER_VAR}.metadata_json to hold a JSON object", type(metadata).__name__
        )
    phase_table = header.struct("phases")
    phase_names = phase_table.texts("name")
    t0 = phase_table.numbers("t0")
    t1 = phase_table.numbers("t1")
    if not len(phase_names) == t0.size == t1.size:
        raise ResultFileError(
            path, f"as many t0 and t1 as names in {HEADER_VAR}.phases", f"{t0.size}, {t1.size}"
        )
    phases = {name: (float(a), float(b)) for name, a, b in zip(phase_names, t0, t1)}
    log = header.texts("log")

    inputs: dict[str, np.ndarray] = {}
    if INPUTS_VAR in content:
        table_in = _Struct(path, content[INPUTS_VAR], INPUTS_VAR)
        input_names = table_in.texts("name")
        matrix = np.asarray(table_in.field("values"), dtype=np.float64)
        if matrix.shape != (time.size, len(input_names)):
            raise ResultFileError(
                path, f"{INPUTS_VAR}.values of shape ({time.size}, {len(input_names)})", f"{matrix.shape}"
            )
        inputs = {name: matrix[:, j].copy() for j, name in enumerate(input_names)}

    return cls(
        time,
        values,
        channels,
        setup_offsets=offsets,
        phases=phases,
        vehicle_name=header.text("vehicle"),
        metadata=metadata,
        log=log,
        inputs=inputs,
    )
