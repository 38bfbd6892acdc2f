"""The blocks of an ASAM MDF 4.10 file of float64 channel groups, written straight from the tables.

asammdf's writer spent ~70 % of writing test 4.1 (~56 ms) in lz4: ``MDF.append`` compresses every
appended record block into its temporary file and ``MDF.save`` decompresses it again, which no
option turns off. The file kcrig writes is simple (per group: a master channel ``time`` and float64
channels, no conversions, no invalidation bits), so its blocks are written here and the records
go from the tables to the file in chunks; asammdf still reads the files (kcengine's reader, tests).

Layout (MDF 4.10, all little-endian, every block at an 8-byte boundary, a block = a 24-byte header
``##XX``, reserved, length, link count; the links; the data)::

    ID (64 bytes)  HD -> DG..., FH, MD(HDcomment)  FH -> MD(FHcomment)
    per group:     DG -> CG, DT     CG -> CN..., TX(acquisition name), TX or MD(comment)
                   CN -> next CN, TX(name), TX(unit), TX or MD(comment)
    the DT blocks last: the records of each group, master first (cn_byte_offset 0, 8, 16, ...)
"""

from __future__ import annotations

import datetime as _dt
import struct
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np

__all__ = ["ChannelSpec", "GroupSpec", "write_blocks"]

MDF_VERSION = "4.10"
_ROWS_A_CHUNK = 2048
"""Records put together and written at a time (memory stays flat; the chunk stays in the cache)."""

_CN_MASTER, _CN_VALUE = 2, 0  # cn_type: master channel, fixed-length value channel
_SYNC_TIME, _SYNC_NONE = 1, 0
_FLOAT_LE = 4  # cn_data_type: IEEE 754 float, little-endian
_HD_OFFSETS_VALID = 2  # hd_time_flags: tz and dst offsets are valid (time in UTC)


@dataclass(frozen=True)
class ChannelSpec:
    """A channel's name, unit and comment (XML starting with ``<CNcomment`` goes into an MD block)."""

    name: str
    unit: str
    comment: str


@dataclass(frozen=True)
class GroupSpec:
    """One data group: its acquisition name and comment, the master channel (time) and the value
    channels, and their samples: ``master`` n float64, ``values`` n x len(channels) float64."""

    acq_name: str
    comment: str
    master: ChannelSpec
    channels: Sequence[ChannelSpec]
    time: np.ndarray
    values: np.ndarray


class _Blocks:
    """Blocks laid out one after the other from ``start``; links to blocks placed later are patched."""

    def __init__(self, start: int) -> None:
        self.parts: list[bytearray] = []
        self.addresses: list[int] = []
        self.end = start

    def add(self, block_id: bytes, links: Sequence[int], data: bytes) -> int:
        """Place a block (its data padded to the next 8-byte boundary); returns its address."""
        padded = data + bytes((-len(data)) % 8)
        raw = bytearray(struct.pack(f"<4sIQQ{len(links)}Q", block_id, 0, 24 + 8 * len(links) + len(padded),
                                    len(links), *links))
        raw += padded
        address = self.end
        self.parts.append(raw)
        self.addresses.append(address)
        self.end += len(raw)
        return address

    def link(self, address: int, index: int, target: int) -> None:
        """Set link ``index`` of the block at ``address`` to ``target``."""
        part = self.parts[self.addresses.index(address)]
        struct.pack_into("<Q", part, 24 + 8 * index, target)

    def text(self, text: str) -> int:
        """A TX block (plain text) or, for XML (``<...``), an MD block; 0 (no block) for ''."""
        if not text:
            return 0
        return self.add(b"##MD" if text.startswith("<") else b"##TX", (), text.encode("utf-8") + b"\0")


def _start(start: _dt.datetime | None) -> tuple[int, int, int]:
    """(hd_start_time_ns, tz offset min, dst offset min) as asammdf's ``header.start_time`` sets them."""
    if start is None:
        start = _dt.datetime.now(_dt.UTC)
    dst = start.tzinfo.dst(start) if start.tzinfo else None
    dst_min = int(dst.total_seconds() / 60) if dst is not None else 0
    offset = start.utcoffset()
    tz_min = int(offset.total_seconds() / 60) - dst_min if offset is not None else 0
    return int(start.timestamp() * 10**9), tz_min, dst_min


def _channel(blocks: _Blocks, spec: ChannelSpec, kind: int, sync: int, offset: int, following: int) -> int:
    name, unit, comment = blocks.text(spec.name), blocks.text(spec.unit), blocks.text(spec.comment)
    data = struct.pack("<BBBBIIIIBBH6d", kind, sync, _FLOAT_LE, 0, offset, 64, 0, 0, 0, 0, 0, *([0.0] * 6))
    # links: next, composition, name, source, conversion, data, unit, comment
    return blocks.add(b"##CN", (following, 0, name, 0, 0, 0, unit, comment), data)


def write_blocks(f: BinaryIO, header_comment: str, start: _dt.datetime | None, groups: Sequence[GroupSpec],
                 software: str = "kcrig", software_version: str = "") -> None:
    """The whole MDF 4.10 file into ``f`` (opened for writing at its start): ``header_comment`` (XML,
    ``<HDcomment>``), the start time (tz-aware; None: now) and each group's channels and records."""
    now_ns = _time.time_ns()
    start_ns, tz_min, dst_min = _start(start)
    ident = struct.pack("<8s8s8s4sH30sHH", b"MDF     ", f"{MDF_VERSION:<8}".encode(),
                        f"{software[:8]:<8}".encode(), b"", int(MDF_VERSION.replace(".", "")), b"", 0, 0)
    blocks = _Blocks(len(ident))
    # links: first DG, first FH, first CH, first AT, first EV, comment
    hd = blocks.add(b"##HD", (0, 0, 0, 0, 0, 0),
                    struct.pack("<QhhBBBBdd", start_ns, tz_min, dst_min, _HD_OFFSETS_VALID, 0, 0, 0, 0.0, 0.0))
    blocks.link(hd, 5, blocks.text(header_comment))
    history = (f"<FHcomment><TX>created</TX><tool_id>{software}</tool_id><tool_vendor>{software}</tool_vendor>"
               f"<tool_version>{software_version}</tool_version></FHcomment>")
    fh_comment = blocks.text(history)
    blocks.link(hd, 1, blocks.add(b"##FH", (0, fh_comment), struct.pack("<QhhB3s", now_ns, 0, 0, _HD_OFFSETS_VALID, b"")))

    dgs = []
    for group in groups:
        count = group.values.shape[1]
        following = 0
        for j in range(count - 1, -1, -1):  # last first: each channel links to the next
            following = _channel(blocks, group.channels[j], _CN_VALUE, _SYNC_NONE, 8 * (j + 1), following)
        first = _channel(blocks, group.master, _CN_MASTER, _SYNC_TIME, 0, following)
        acq, comment = blocks.text(group.acq_name), blocks.text(group.comment)
        cg = blocks.add(b"##CG", (0, first, acq, 0, 0, comment),
                        struct.pack("<QQHH4sII", 0, group.time.size, 0, ord("."), b"", 8 * (count + 1), 0))
        dgs.append(blocks.add(b"##DG", (0, cg, 0, 0), bytes(8)))  # links: next DG, first CG, data, comment
    for dg, following in zip(dgs, [*dgs[1:], 0], strict=True):
        blocks.link(dg, 0, following)
    if dgs:
        blocks.link(hd, 0, dgs[0])
    at = blocks.end  # the DT blocks after the metadata, one per group
    sizes = [24 + group.values.shape[0] * 8 * (group.values.shape[1] + 1) for group in groups]
    for dg, size in zip(dgs, sizes, strict=True):
        blocks.link(dg, 2, at)
        at += size + (-size) % 8

    f.write(ident)
    for part in blocks.parts:
        f.write(part)
    for group, size in zip(groups, sizes, strict=True):
        f.write(struct.pack("<4sIQQ", b"##DT", 0, size, 0))
        _write_records(f, group.time, group.values)
        f.write(bytes((-size) % 8))


def _write_records(f: BinaryIO, time: np.ndarray, values: np.ndarray) -> None:
    """Records time, values[i, 0], values[i, 1], ... as little-endian float64, a chunk at a time."""
    rows, count = values.shape
    chunk = np.empty((min(rows, _ROWS_A_CHUNK), count + 1), dtype="<f8")
    for start in range(0, rows, _ROWS_A_CHUNK):
        n = min(_ROWS_A_CHUNK, rows - start)
        chunk[:n, 0] = time[start : start + n]
        chunk[:n, 1:] = values[start : start + n]
        f.write(memoryview(chunk[:n]).cast("B"))
