"""kcrig XML result files: :func:`write_xml` and :func:`read_xml` (schema in docs/result-files.md).

Layout (format version 1)::

    <kcrigResult format="kcrig result" version="1">
      <header>
        <vehicle>kcrig example compact car</vehicle>
        <test name="bounce" number="3.3.1"/>
        <date>2026-01-02T03:04:05+00:00</date>
        <software name="kcrig" version="0.1.0"/>
        <fmu version="0.1.0" guid="{...}"/>
        <sampleRate unit="Hz">100.0</sampleRate>
        <sampling mode="per loop" samplesPerLoop="1024" loopTime="60.0"/>  mode "rate": no loop attributes
      </header>
      <metadata><entry key="schedule">"bounce"</entry> ...</metadata>   JSON value per key
      <phases><phase name="bounce" t0="1.0" t1="3.0"/> ...</phases>      s
      <channels count="2">
        <channel number="4" name="FL toe" rigName="FrontLHwheeltoeindeg" unit="deg" description="..."/>
        <channel number="10" name="FL Fz" ... setupOffset="3000.5"/>    absent: no set-up offset
      </channels>
      <data samples="3">
        <time unit="s">0.0 0.01 0.02</time>
        <values channel="4">0.0 0.001 0.002</values>                    one per channel
      </data>
      <inputs><input name="table_z">...</input></inputs>                  only when recorded
      <log><line>...</line></log>
    </kcrigResult>

Numbers are written as in CSV (:mod:`kcengine.native`'s C number text: the digits of Python's
shortest ``repr``; ``-0``, ``nan``, ``inf``, ``-inf``; ``repr`` itself where the C library cannot be
built), so a round trip is bit-exact.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO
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

if TYPE_CHECKING:
    from ..result import KCResult

__all__ = ["ROOT_TAG", "read_xml", "write_xml"]

ROOT_TAG = "kcrigResult"
VALUES_PER_LINE = 10

# Characters XML 1.0 cannot carry at all; a carriage return in element text is turned into a line
# feed by every XML parser, so it cannot be carried there either (attributes escape it).
_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")
_ILLEGAL_TEXT = re.compile("[\x00-\x08\x0b\x0c\x0d\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _checked(path: Path, text: str, what: str, element_text: bool) -> str:
    pattern = _ILLEGAL_TEXT if element_text else _ILLEGAL
    found = pattern.search(text)
    if found:
        raise ResultFileError(
            path,
            f"{what} without control characters (XML cannot carry them)",
            f"{text!r} with U+{ord(found.group()):04X}",
        )
    return text


_PLACE = "\x01"
"""The text of an element whose numbers are written straight into the file (:func:`_write_samples`):
a character no checked text can hold (:data:`_ILLEGAL`), so the serialized tree splits at it."""


def _numbers(values: np.ndarray) -> str:
    """``VALUES_PER_LINE`` numbers a line by Python's ``repr`` (when the C library is missing)."""
    items = [repr_float(v) for v in np.asarray(values, dtype=np.float64).tolist()]
    return "\n".join(" ".join(items[i : i + VALUES_PER_LINE]) for i in range(0, len(items), VALUES_PER_LINE))


def _write_samples(f: BinaryIO, tree: ET.ElementTree, columns: list[np.ndarray], lib: Any) -> None:
    """The serialized ``tree`` and the final line end into ``f`` with each placeholder text
    (:data:`_PLACE`, in document order) replaced by the numbers of its column, ``VALUES_PER_LINE`` a
    line, in the C number text of :mod:`kcengine.native` (as in CSV): the pieces of the document and
    the columns' text written by one C call (:func:`kcengine.native.write_columns`)."""
    from ... import native

    text = io.BytesIO()
    tree.write(text, encoding="utf-8", xml_declaration=True)
    text.write(b"\n")
    pieces = text.getvalue().split(_PLACE.encode())
    if len(pieces) != len(columns) + 1:  # cannot happen: checked text holds no placeholder
        raise ValueError(f"write_xml: {len(pieces) - 1} number places for {len(columns)} columns")
    f.flush()  # the C call writes to the file descriptor
    from ...native import text_on_two_cpus

    if len(columns) >= 2 and text_on_two_cpus.wanted(sum(c.size for c in columns)):
        text_on_two_cpus.write_columns_on_two_cpus(lib, f.fileno(), pieces, columns, VALUES_PER_LINE)
    else:
        native.write_columns(lib, f.fileno(), pieces, columns, VALUES_PER_LINE)


def _tree(result: KCResult, path: Path, columns: list[np.ndarray] | None) -> ET.ElementTree:
    """The document; with ``columns`` a list, the numbers' elements get the placeholder text and
    their columns are appended to it (in document order), else the numbers are set as text."""
    def sub(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
        for key, value in attrib.items():
            _checked(path, value, f"{tag} {key}", element_text=False)
        element = ET.SubElement(parent, tag, attrib)
        if text is not None:
            element.text = _checked(path, text, tag, element_text=True)
        return element

    head = header_fields(result)
    root = ET.Element(ROOT_TAG, {"format": FORMAT_NAME, "version": FORMAT_VERSION})
    header = sub(root, "header")
    sub(header, "vehicle", head["vehicle"])
    sub(header, "test", name=head["test_name"], number=head["test_number"])
    sub(header, "date", head["date"])
    sub(header, "software", name=head["software"], version=head["software_version"])
    sub(header, "fmu", version=head["fmu_version"], guid=head["fmu_guid"])
    rate = head["sample_rate"]
    sub(header, "sampleRate", "" if math.isnan(rate) else repr_float(rate), unit="Hz")
    sub(header, "sampling", **_sampling_attributes(result.metadata))

    metadata = sub(root, "metadata")
    for key, value in result.metadata.items():
        sub(metadata, "entry", to_json(value), key=str(key))

    phases = sub(root, "phases")
    for name, (t0, t1) in result.phases.items():
        sub(phases, "phase", name=name, t0=repr_float(t0), t1=repr_float(t1))

    channels = sub(root, "channels", count=str(len(result.channels)))
    for ch in result.channels:
        attrib = {
            "number": str(ch.number),
            "name": ch.name,
            "rigName": ch.rig_name,
            "unit": ch.unit,
            "description": ch.description,
        }
        offset = result.setup_offsets.get(ch.name)
        if offset is not None:
            attrib["setupOffset"] = repr_float(offset)
        sub(channels, "channel", **attrib)

    def numbers(element: ET.Element, values: np.ndarray) -> None:
        # number text is digits, signs, '.', 'e', "nan", "inf" and spaces: set without the character check
        if columns is None:
            element.text = _numbers(values)
        else:
            element.text = _PLACE
            columns.append(values)

    data = sub(root, "data", samples=str(len(result)))
    numbers(sub(data, "time", unit="s"), result.time)
    for ch, values in zip(result.channels, result.data.T, strict=True):  # data's columns: channel order
        numbers(sub(data, "values", channel=str(ch.number)), values)

    if result.inputs:
        inputs = sub(root, "inputs")
        for name, values in result.inputs.items():
            numbers(sub(inputs, "input", name=name), values)
    log = sub(root, "log")
    for line in result.log:
        sub(log, "line", line)

    tree = ET.ElementTree(root)
    ET.indent(tree, space="  ")
    return tree


def write_xml(result: KCResult, path: str | os.PathLike[str]) -> Path:
    """Write ``result`` as kcrig XML, atomically; returns the path."""
    from ... import native

    path = Path(path)
    lib = native.load()
    columns: list[np.ndarray] | None = None if lib is None else []
    tree = _tree(result, path, columns)  # built (and checked) before anything is written
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        if columns is None:
            tree.write(f, encoding="utf-8", xml_declaration=True)
            f.write(b"\n")
        else:
            _write_samples(f, tree, columns, lib)
    return path


# ---------------------------------------------------------------------- reading
def _require(path: Path, parent: ET.Element, tag: str, where: str) -> ET.Element:
    element = parent.find(tag)
    if element is None:
        raise ResultFileError(path, f"a <{tag}> element in {where}", "none")
    return element


def _attr(path: Path, element: ET.Element, key: str, where: str) -> str:
    value = element.get(key)
    if value is None:
        raise ResultFileError(path, f"attribute {key!r} on {where}", "none")
    return value


def _int(path: Path, text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ResultFileError(path, f"an integer for {what}", repr(text)) from None


def _array(path: Path, element: ET.Element, what: str, samples: int) -> np.ndarray:
    words = (element.text or "").split()
    try:
        values = np.array([float(w) for w in words], dtype=np.float64)
    except ValueError as exc:
        raise ResultFileError(path, f"numbers in {what}", str(exc)) from None
    if values.size != samples:
        raise ResultFileError(path, f"{samples} values in {what} (data samples)", f"{values.size}")
    return values


def _sampling_attributes(meta: dict[str, Any]) -> dict[str, str]:
    """The <sampling> header attributes: per loop (samples per loop, loop time in s) or at a rate."""
    n, loop = meta.get("samples_per_loop"), meta.get("loop_time")
    if meta.get("sampling") == "per loop" and n and loop:
        return {"mode": "per loop", "samplesPerLoop": str(int(n)), "loopTime": repr_float(float(loop))}
    return {"mode": "rate"}


def _metadata_from_header(header: ET.Element | None) -> dict[str, Any]:
    """Metadata for a file without a <metadata> element: the header fields that are filled in."""
    if header is None:
        return {}
    meta: dict[str, Any] = {}
    vehicle = header.findtext("vehicle")
    if vehicle:
        meta["vehicle"] = vehicle
    test = header.find("test")
    if test is not None:
        if test.get("name"):
            meta["test_name"] = test.get("name")
        if test.get("number"):
            meta["test_no"] = test.get("number")
    if header.findtext("date"):
        meta["date"] = header.findtext("date")
    fmu = header.find("fmu")
    if fmu is not None:
        if fmu.get("version"):
            meta["fmu_version"] = fmu.get("version")
        if fmu.get("guid"):
            meta["fmu_guid"] = fmu.get("guid")
    rate = (header.findtext("sampleRate") or "").strip()
    if rate:
        with contextlib.suppress(ValueError):
            meta["sample_rate"] = float(rate)
    sampling = header.find("sampling")
    if sampling is not None and sampling.get("mode") == "per loop":
        with contextlib.suppress(TypeError, ValueError):
            meta["samples_per_loop"] = int(sampling.get("samplesPerLoop"))
            meta["loop_time"] = float(sampling.get("loopTime"))
            meta["sampling"] = "per loop"
    return meta


def read_xml(path: str | os.PathLike[str], cls: type[KCResult] | None = None) -> KCResult:
    """Read a kcrig XML result file (written by :func:`write_xml` or to the documented schema)."""
    if cls is None:
        from ..result import KCResult as cls
    path = Path(path)
    check_readable(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ResultFileError(
            path, "a kcrig XML result file (well-formed XML)", f"an XML error: {exc}"
        ) from None
    if root.tag != ROOT_TAG or root.get("format") != FORMAT_NAME:
        raise ResultFileError(
            path,
            f'a kcrig result: root element <{ROOT_TAG} format="{FORMAT_NAME}">',
            f"<{root.tag}> with format {root.get('format')!r}",
        )
    if root.get("version") != FORMAT_VERSION:
        raise ResultFileError(path, f"format version {FORMAT_VERSION}", repr(root.get("version")))

    header = root.find("header")
    vehicle = header.findtext("vehicle", "") if header is not None else ""
    meta_element = root.find("metadata")
    if meta_element is None:
        metadata = _metadata_from_header(header)
    else:
        metadata = {}
        for entry in meta_element.findall("entry"):
            key = _attr(path, entry, "key", "<metadata><entry>")
            metadata[key] = from_json(path, entry.text or "", f"metadata entry {key!r}")

    phases: dict[str, tuple[float, float]] = {}
    for phase in root.findall("phases/phase"):
        name = _attr(path, phase, "name", "<phase>")
        phases[name] = (
            parse_float(path, _attr(path, phase, "t0", f"phase {name!r}"), f"phase {name!r} t0"),
            parse_float(path, _attr(path, phase, "t1", f"phase {name!r}"), f"phase {name!r} t1"),
        )

    table = root.find("channels")
    if table is None:
        raise ResultFileError(path, "a channel table (<channels> element) in the kcrig result", "none")
    entries: list[tuple[int, str, str]] = []
    offsets_text: dict[int, str] = {}
    for element in table.findall("channel"):
        number = _int(path, _attr(path, element, "number", "<channel>"), "channel number")
        where = f"<channel number={number}>"
        entries.append((number, _attr(path, element, "name", where), _attr(path, element, "unit", where)))
        if element.get("setupOffset") is not None:
            offsets_text[number] = element.get("setupOffset", "")
    channels = file_channels(path, entries)
    offsets = {
        ch.name: parse_float(path, offsets_text[ch.number], f"set-up offset of channel {ch.number}")
        for ch in channels
        if ch.number in offsets_text
    }

    data = _require(path, root, "data", f"<{ROOT_TAG}>")
    time_element = _require(path, data, "time", "<data>")
    samples_text = data.get("samples")
    samples = (
        _int(path, samples_text, "<data samples>")
        if samples_text is not None
        else len((time_element.text or "").split())
    )
    time = _array(path, time_element, "<time>", samples)
    by_number: dict[int, ET.Element] = {}
    for element in data.findall("values"):
        by_number[_int(path, _attr(path, element, "channel", "<values>"), "<values channel>")] = element
    columns = []
    for ch in channels:
        element = by_number.get(ch.number)
        if element is None:
            raise ResultFileError(path, f'a <values channel="{ch.number}"> element ({ch.name})', "none")
        columns.append(_array(path, element, f"the values of channel {ch.number} ({ch.name})", samples))
    values = np.column_stack(columns) if columns else np.empty((samples, 0))

    inputs = {
        _attr(path, element, "name", "<input>"): _array(
            path, element, f"input {element.get('name')!r}", samples
        )
        for element in root.findall("inputs/input")
    }
    log = [line.text or "" for line in root.findall("log/line")]
    return cls(
        time,
        values,
        channels,
        setup_offsets=offsets,
        phases=phases,
        vehicle_name=vehicle,
        metadata=metadata,
        log=log,
        inputs=inputs,
    )
