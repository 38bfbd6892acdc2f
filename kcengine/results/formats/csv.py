"""The CSV result file: written by :func:`write_csv`, read back by :func:`read_csv`::

    #kcrig result,1                 <- format marker and version
    #vehicle,kcrig example compact car
    #...,...                        <- further metadata (key, value; values may be JSON)
    #phase,bounce,0.1,45.1          <- one line per phase: name, t0, t1 (s)
    #channel,1,2,...                <- channel numbers, one per column after time
    #setup_offset,,12.5,...         <- set-up offsets in the channel unit ('' = none)
    time,FL wheel centre x,...      <- names row
    s,mm,...                        <- units row
    0,0.0,...                       <- data, one row per sample

Lines starting with '#' are comments to most CSV readers, so ``pandas.read_csv(path,
comment='#', header=[0, 1])`` reads the names and units rows and the data; the ``#channel`` and
``#setup_offset`` lines keep their values in the column of the channel they belong to.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import Any

import numpy as np

from ...channels import CHANNELS
from ..result import KCResult
from .common import atomic_path

__all__ = ["DATA_ROWS", "read_csv", "write_csv"]

CSV_FORMAT = "1"


def write_csv(result: KCResult, path: str | os.PathLike[str]) -> Path:
    """Write the result as CSV (format in the module docstring), atomically; returns the path.

    Every sample is written so that ``float(text) == value`` bit for bit (NaN as ``nan``, -0.0 as
    ``-0``): by the C writer of :mod:`kcengine.native` (the digits of Python's shortest ``repr``),
    else by ``repr`` itself.
    """
    path = Path(path)
    head = io.StringIO()
    writer = csv.writer(head, lineterminator="\n")
    writer.writerow(["#kcrig result", CSV_FORMAT])
    writer.writerow(["#vehicle", result.vehicle_name])
    for key, value in result.metadata.items():
        if key == "vehicle":
            continue
        writer.writerow([f"#{key}", json.dumps(value, default=str)])  # strings too: "4.1" stays text
    for name, (t0, t1) in result.phases.items():
        writer.writerow(["#phase", name, repr(t0), repr(t1)])
    writer.writerow(["#channel", *(ch.number for ch in result.channels)])
    writer.writerow(["#setup_offset", *(_fmt_num(result.setup_offsets.get(ch.name)) for ch in result.channels)])
    writer.writerow(["time", *(ch.name for ch in result.channels)])
    writer.writerow(["s", *(ch.unit for ch in result.channels)])
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        f.write(head.getvalue().encode("utf-8"))
        for chunk in _data_rows(result.time, result.data):
            f.write(chunk)
    return path


DataRows = Callable[[np.ndarray, np.ndarray], "Iterator[bytes | memoryview] | None"]
DATA_ROWS: ContextVar[DataRows | None] = ContextVar("kcrig_csv_data_rows", default=None)
"""Who writes the data lines of the files written in this context, when set: a caller that renders
the same numbers elsewhere too (the write-back's sheet rows: kcengine/writeback/file_writer.py) formats
each once for both. It is given (time, data) and returns the lines as :func:`write_csv` writes them
(its tests check that against this writer), or None to leave them to the writer here."""


def _data_rows(time: np.ndarray, data: np.ndarray) -> Iterator[bytes | memoryview]:
    """The data lines, exact (see :func:`write_csv`), in chunks of bytes."""
    from ... import native

    other = DATA_ROWS.get()
    lines = other(time, data) if other is not None else None
    if lines is not None:
        yield from lines
        return

    lib = native.load()
    if lib is not None:
        from ...native import text_on_two_cpus

        if data.ndim == 2 and text_on_two_cpus.wanted(data.size):
            yield from text_on_two_cpus.format_rows_on_two_cpus(lib, time, np.ascontiguousarray(data))
        else:
            yield from native.format_rows(lib, time, data)
        return
    table = np.column_stack([time, data]) if data.size else time[:, None]
    for start in range(0, table.shape[0], 1024):
        yield "".join(",".join(map(repr, row)) + "\n" for row in table[start : start + 1024].tolist()).encode()


def read_csv(path: str | os.PathLike[str]) -> KCResult:
    """Read a file written by :func:`write_csv`."""
    path = Path(path)
    metadata: dict[str, Any] = {}
    phases: dict[str, tuple[float, float]] = {}
    numbers: list[int] = []
    offsets_text: list[str] = []
    vehicle = ""
    header: list[list[str]] = []
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        for row in reader:
            if not row:
                continue
            tag = row[0]
            if tag.startswith("#"):
                key = tag[1:]
                if key == "kcrig result":
                    continue
                if key == "vehicle":
                    vehicle = row[1] if len(row) > 1 else ""
                elif key == "phase":
                    phases[row[1]] = (float(row[2]), float(row[3]))
                elif key == "channel":
                    numbers = [int(v) for v in row[1:]]
                elif key == "setup_offset":
                    offsets_text = row[1:]
                else:
                    metadata[key] = _maybe_json(row[1] if len(row) > 1 else "")
                continue
            header.append(row)
            if len(header) == 2:
                break
        table = np.loadtxt(f, delimiter=",", ndmin=2)
    if len(header) < 2 or header[0][0] != "time":
        raise ValueError(f"{path}: not a kcrig result file (no names and units rows)")
    names = header[0][1:]
    if not numbers:
        numbers = [CHANNELS.lookup(n).number for n in names]
    channels = []
    for number, name in zip(numbers, names):
        ch = CHANNELS.lookup(number)
        if ch.name != name:
            raise ValueError(
                f"{path}: channel {number} is named {name!r} in the file, {ch.name!r} in the table"
            )
        channels.append(ch)
    offsets = {
        ch.name: float(text)
        for ch, text in zip(channels, offsets_text + [""] * len(channels))
        if text != ""
    }
    if table.size == 0:
        table = np.empty((0, len(channels) + 1))
    metadata["vehicle"] = vehicle
    return KCResult(
        table[:, 0],
        table[:, 1:],
        channels,
        setup_offsets=offsets,
        phases=phases,
        vehicle_name=vehicle,
        metadata=metadata,
    )


def _fmt_num(value: float | None) -> str:
    return "" if value is None else repr(float(value))


def _maybe_json(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, TypeError):
        return text
