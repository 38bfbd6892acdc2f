"""ASAM MDF4 result files (.mf4): :func:`write_mdf` (the blocks by :mod:`.mdf_blocks`) and
:func:`read_mdf` (through asammdf).

Layout (MDF 4.10; details in docs/result-files.md):

- header comment (``HDcomment``): ``<TX>`` a one-line description; ``<common_properties>`` with
  the header fields (``kcrig_format``, ``kcrig_format_version``, ``vehicle``, ``test_name``,
  ``test_number``, ``date``, ``software``, ``software_version``, ``fmu_version``, ``fmu_guid``,
  ``sample_rate``) and ``kcrig_result``: one line of JSON with ``vehicle_name``, ``metadata``,
  ``phases`` (``[[name, t0, t1], ...]``) and ``log``, the exact record the reader uses;
- channel group 0 (acquisition name ``kcrig channels``): master channel ``time`` (s, float64), then
  one float64 channel per result channel in the result's order, named by the channel name, with its
  unit, and a ``CNcomment``: ``<TX>`` the description; ``<common_properties>`` with ``number``,
  ``rig_name`` and, when the channel has one, ``setup_offset`` (repr-exact, in the channel unit);
- channel group 1 (``kcrig inputs``), only when inputs were recorded: one channel per FMU input (SI).
"""

from __future__ import annotations

import datetime as _dt
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.etree import ElementTree as ET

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
    parse_float,
    repr_float,
    to_json,
)
from .mdf_blocks import MDF_VERSION, ChannelSpec, GroupSpec, write_blocks

if TYPE_CHECKING:
    from ..result import KCResult

__all__ = ["CHANNEL_GROUP", "INPUT_GROUP", "MDF_VERSION", "read_mdf", "write_mdf"]

CHANNEL_GROUP = "kcrig channels"
INPUT_GROUP = "kcrig inputs"


def _comment(tag: str, text: str, properties: dict[str, tuple[str, str]]) -> str:
    """An MDF4 XML comment: ``<tag><TX>text</TX><common_properties><e name type>value</e>...``."""
    root = ET.Element(tag)
    ET.SubElement(root, "TX").text = text
    common = ET.SubElement(root, "common_properties")
    for name, (kind, value) in properties.items():
        ET.SubElement(common, "e", {"name": name, "type": kind}).text = value
    return ET.tostring(root, encoding="unicode")


def _start_time(date: str) -> _dt.datetime | None:
    try:
        start = _dt.datetime.fromisoformat(date)
    except (TypeError, ValueError):
        return None
    return start if start.tzinfo else start.replace(tzinfo=_dt.UTC)


def write_mdf(result: KCResult, path: str | os.PathLike[str]) -> Path:
    """Write ``result`` as an ASAM MDF 4.10 file, atomically; returns the path.

    The blocks are written by :mod:`.mdf_blocks` (asammdf's writer compresses and decompresses its own
    copy of the samples: three times the cost). A result without channels cannot be written (an
    MDF4 channel group needs a channel besides its master): ResultFileError.
    """
    path = Path(path)
    if not result.channels:
        raise ResultFileError(path, "a result with at least one channel for MDF4", "no channels")
    head = header_fields(result)
    time = np.ascontiguousarray(result.time, dtype=np.float64)
    channels = []
    for ch in result.channels:
        props = {"number": ("integer", str(ch.number)), "rig_name": ("string", ch.rig_name)}
        offset = result.setup_offsets.get(ch.name)
        if offset is not None:
            props["setup_offset"] = ("float", repr_float(offset))
        channels.append(ChannelSpec(ch.name, ch.unit, _comment("CNcomment", ch.description, props)))
    master = ChannelSpec("time", "s", "")
    groups = [GroupSpec(CHANNEL_GROUP, "kcrig result channels", master, channels, time,
                        np.asarray(result.data, dtype=np.float64).reshape(time.size, len(channels)))]
    if result.inputs:
        names = list(result.inputs)
        inputs = [ChannelSpec(name, "", "FMU input (SI) read back after each step") for name in names]
        values = np.column_stack([np.asarray(result.inputs[n], dtype=np.float64) for n in names])
        groups.append(GroupSpec(INPUT_GROUP, "kcrig recorded FMU inputs", master, inputs, time, values))
    record = {
        "vehicle_name": result.vehicle_name,
        "metadata": result.metadata,
        "phases": [[name, t0, t1] for name, (t0, t1) in result.phases.items()],
        "log": list(result.log),
    }
    header_props = {
        "kcrig_format": ("string", FORMAT_NAME),
        "kcrig_format_version": ("string", FORMAT_VERSION),
        **{
            key: ("string", repr_float(value) if key == "sample_rate" else value)
            for key, value in head.items()
            if not (key == "sample_rate" and math.isnan(value))
        },
        "kcrig_result": ("string", to_json(record)),
    }
    comment = _comment("HDcomment", f"kcrig result: {head['test_name']} on {head['vehicle']}", header_props)
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        write_blocks(f, comment, _start_time(head["date"]), groups, "kcrig", head["software_version"])
    return path


def _properties(comment: str) -> tuple[str, dict[str, str]]:
    """(TX text, {name: value}) of an MDF4 XML comment; ('', {}) for a plain-text comment."""
    try:
        root = ET.fromstring(comment)
    except ET.ParseError:
        return comment, {}
    props = {e.get("name", ""): e.text or "" for e in root.iter("e")}
    return root.findtext("TX") or "", props


def read_mdf(path: str | os.PathLike[str], cls: type[KCResult] | None = None) -> KCResult:
    """Read an MDF4 file written by :func:`write_mdf`."""
    from asammdf import MDF

    if cls is None:
        from ..result import KCResult as cls
    path = Path(path)
    check_readable(path)
    try:
        mdf = MDF(path)
    except Exception as exc:  # asammdf raises MdfException or plain errors from its block parsers
        raise ResultFileError(
            path, "an ASAM MDF4 file (kcrig result)", f"a file asammdf rejects: {exc}"
        ) from None
    try:
        return _read(path, mdf, cls)
    finally:
        mdf.close()


def _read(path: Path, mdf: Any, cls: type[KCResult]) -> KCResult:
    _, head = _properties(mdf.header.comment or "")
    if head.get("kcrig_format") != FORMAT_NAME:
        raise ResultFileError(
            path,
            f"a kcrig result MDF4 (header comment property kcrig_format = {FORMAT_NAME!r})",
            repr(head.get("kcrig_format")),
        )
    if head.get("kcrig_format_version") != FORMAT_VERSION:
        raise ResultFileError(
            path, f"format version {FORMAT_VERSION}", repr(head.get("kcrig_format_version"))
        )
    if "kcrig_result" not in head:
        raise ResultFileError(
            path, "the kcrig_result property (metadata, phases, log) in the header comment", "none"
        )
    record = from_json(path, head["kcrig_result"], "the header's kcrig_result property")
    if not isinstance(record, dict) or not isinstance(record.get("metadata"), dict):
        raise ResultFileError(
            path, "kcrig_result to be a JSON object with a metadata object", repr(record)[:80]
        )

    groups = {g.channel_group.acq_name: i for i, g in enumerate(mdf.groups)}
    if CHANNEL_GROUP not in groups:
        raise ResultFileError(
            path, f"a channel group named {CHANNEL_GROUP!r} (the channel table)", f"groups {sorted(groups)}"
        )
    index = groups[CHANNEL_GROUP]
    group = mdf.groups[index]
    master = mdf.masters_db.get(index)
    entries: list[tuple[int, str, str]] = []
    positions: list[int] = []
    offsets_text: dict[int, str] = {}
    for position, channel in enumerate(group.channels):
        if position == master:
            continue
        _, props = _properties(channel.comment or "")
        if "number" not in props:
            raise ResultFileError(
                path, f"a channel number in the comment of channel {channel.name!r}", "none"
            )
        try:
            number = int(props["number"])
        except ValueError:
            raise ResultFileError(
                path, f"an integer channel number for {channel.name!r}", repr(props["number"])
            ) from None
        entries.append((number, channel.name, channel.unit))
        positions.append(position)
        if "setup_offset" in props:
            offsets_text[number] = props["setup_offset"]
    channels = file_channels(path, entries)
    offsets = {
        ch.name: parse_float(path, offsets_text[ch.number], f"set-up offset of channel {ch.number}")
        for ch in channels
        if ch.number in offsets_text
    }
    if not positions:
        raise ResultFileError(path, f"at least one channel in group {CHANNEL_GROUP!r}", "none")
    # One select for the group: asammdf reads its records once (a get per channel reads them per
    # channel: 1.2 s against 60 ms for a 45 s test's 175 channels).
    signals = mdf.select([(None, index, position) for position in positions], raw=True)
    time = np.asarray(signals[0].timestamps, dtype=np.float64)
    values = np.column_stack([np.asarray(sig.samples, dtype=np.float64) for sig in signals])

    inputs: dict[str, np.ndarray] = {}
    if INPUT_GROUP in groups:
        k = groups[INPUT_GROUP]
        named = [(position, channel.name) for position, channel in enumerate(mdf.groups[k].channels)
                 if position != mdf.masters_db.get(k)]
        if named:
            picked = mdf.select([(None, k, position) for position, _ in named], raw=True)
            inputs = {name: np.asarray(sig.samples, dtype=np.float64)
                      for (_, name), sig in zip(named, picked, strict=True)}

    phases: dict[str, tuple[float, float]] = {}
    for item in record.get("phases", []):
        try:
            name, t0, t1 = item
            phases[str(name)] = (float(t0), float(t1))
        except (TypeError, ValueError):
            raise ResultFileError(path, "phases as [name, t0, t1]", repr(item)) from None
    return cls(
        time,
        values,
        channels,
        setup_offsets=offsets,
        phases=phases,
        vehicle_name=str(record.get("vehicle_name", "")),
        metadata=record["metadata"],
        log=[str(line) for line in record.get("log", [])],
        inputs=inputs,
    )
