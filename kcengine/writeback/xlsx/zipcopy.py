"""A zip writer that copies members of another archive raw and adds new ones (the .xlsx container).

An unchanged member of the source archive is copied as its stored bytes (no decompression, no
recompression: byte for byte, and fast); a new member is deflated here. Zip64 records are written
when a size, an offset or the member count needs them, as ``zipfile`` reads them.
"""

from __future__ import annotations

import io
import os
import struct
import zipfile
import zlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

try:  # ISA-L's deflate (python-isal, installed with asammdf): 3-4x zlib's speed at level 1, as small
    from isal import isal_zlib as _fast_zlib
except ImportError:  # pragma: no cover - zlib is always there
    _fast_zlib = None

_LOCAL = struct.Struct("<IHHHHHIIIHH")
_CENTRAL = struct.Struct("<IHHHHHHIIIHHHHHII")
_END = struct.Struct("<IHHHHIIH")
_END64 = struct.Struct("<IQHHIIQQQQ")
_LOCATOR64 = struct.Struct("<IIQI")
_MARK = 0xFFFFFFFF
"""What a 32-bit field holds when its value is in the zip64 extra field instead."""
_LIMIT = _MARK
"""Sizes and offsets from here on go into zip64 records (a test lowers it)."""
_VERSION_ZIP64 = 45
_VERSION_DEFLATE = 20
_COPY_CHUNK = 1 << 20


def _dos_time(date_time: tuple[int, int, int, int, int, int]) -> tuple[int, int]:
    year, month, day, hour, minute, second = date_time
    year = min(max(year, 1980), 2107)
    return (year - 1980) << 9 | month << 5 | day, hour << 11 | minute << 5 | second // 2


class _Entry:
    __slots__ = ("name", "crc", "csize", "size", "method", "flags", "date_time", "offset", "external", "internal")

    def __init__(self, name: bytes, crc: int, csize: int, size: int, method: int, flags: int,
                 date_time: tuple[int, int, int, int, int, int], offset: int, external: int = 0,
                 internal: int = 0) -> None:
        self.name, self.crc, self.csize, self.size = name, crc, csize, size
        self.method, self.flags, self.date_time, self.offset = method, flags, date_time, offset
        self.external, self.internal = external, internal


FAST_DEFLATE = _fast_zlib is not None
"""Whether new members are deflated by ISA-L (levels 0-3) rather than zlib (levels 0-9)."""


class Deflater:
    """Raw deflate data of the chunks given to :meth:`add`, into ``sink`` piece by piece; :meth:`end`
    gives (compressed bytes, CRC-32, size). ``final`` False ends on a sync flush (see
    :func:`deflate_chunks`)."""

    def __init__(self, level: int, sink: Callable[[bytes], object], *, final: bool = True) -> None:
        self._lib = _fast_zlib if _fast_zlib is not None else zlib
        self._c = self._lib.compressobj(min(level, 3) if self._lib is _fast_zlib else level, self._lib.DEFLATED, -15)
        self._sink, self._final = sink, final
        self._clear = _clear_upper()
        self.crc = self.size = self.length = 0

    def add(self, chunk: bytes | memoryview) -> None:
        self.crc = self._lib.crc32(chunk, self.crc)
        self.size += len(chunk)
        piece = self._c.compress(chunk)
        self._clear()  # before the next chunk is made (its number text is SSE arithmetic)
        self.length += len(piece)
        self._sink(piece)

    def end(self) -> tuple[int, int, int]:
        piece = self._c.flush() if self._final else self._c.flush(self._lib.Z_SYNC_FLUSH)
        self._clear()
        self.length += len(piece)
        self._sink(piece)
        return self.length, self.crc & 0xFFFFFFFF, self.size


def _deflate(chunks: Iterable[bytes | memoryview], level: int, final: bool, sink: Callable[[bytes], object]
             ) -> tuple[int, int, int]:
    """Deflate ``chunks`` into ``sink`` (raw deflate data, piece by piece): (compressed bytes, CRC-32, size)."""
    deflater = Deflater(level, sink, final=final)
    for chunk in chunks:
        deflater.add(chunk)
    return deflater.end()


def _clear_upper() -> Callable[[], object]:
    """What to call after an ISA-L call: it leaves the AVX registers' upper halves dirty, and every
    legacy-SSE instruction of the thread after it (the C number text, an FMU's arithmetic, Python's
    floats) then runs ~3.5x slower until they are cleared (kcengine/native/sheetxml.c's
    ``kc_clear_upper``; nothing to do without ISA-L or without the C library)."""
    if _fast_zlib is None:
        return _nothing
    from . import native_rows

    lib = native_rows.load()
    return _nothing if lib is None else lib.kc_clear_upper


def _nothing() -> None:
    return None


def deflate_chunks(chunks: Iterable[bytes | memoryview], level: int, *, final: bool = True
                   ) -> tuple[bytes, int, int]:
    """The chunks' bytes as raw deflate data (what a zip member holds): (data, CRC-32, size).

    ``final`` False ends the data on a byte boundary without closing the stream (a sync flush), so
    that the next segment's data, compressed on its own, follows it: segments compressed side by
    side and joined make one stream (their CRCs joined by :func:`crc32_combine`). ``level`` 1 is the
    fast level of either library; ISA-L takes levels up to 3 (higher ones are 3). Each chunk is used
    before the next is asked for (a chunk may be a view of a reused buffer).
    """
    out: list[bytes] = []
    _, crc, size = _deflate(chunks, level, final, out.append)
    return b"".join(out), crc, size


def zlib_stream(data: bytes | memoryview, level: int) -> bytes:
    """``data`` as a zlib stream (header, deflate data, Adler-32: what a PNG's IDAT holds), by ISA-L
    where it is there."""
    if _fast_zlib is None:
        return zlib.compress(data, level)
    out = _fast_zlib.compress(data, min(level, 3))
    _clear_upper()()
    return out


def crc32(data: bytes | memoryview, start: int = 0) -> int:
    """CRC-32 of ``data`` (ISA-L's where it is there: ~10 GB/s)."""
    value = (_fast_zlib or zlib).crc32(data, start) & 0xFFFFFFFF
    _clear_upper()()
    return value


@dataclass(frozen=True)
class Deflated:
    """A segment of a member deflated beforehand: ``length`` bytes of raw deflate data at ``offset`` of
    the file ``path`` (ended by a sync flush, or the stream's end), inflating to ``size`` bytes whose
    CRC-32 is ``crc``. Called, it yields those bytes inflated (to read the part back)."""

    path: Path
    offset: int
    length: int
    crc: int
    size: int

    def __call__(self) -> Iterator[bytes]:
        inflate = zlib.decompressobj(-15)
        with open(self.path, "rb") as f:
            f.seek(self.offset)
            left = self.length
            while left:
                block = f.read(min(left, _COPY_CHUNK))
                if not block:
                    raise zipfile.BadZipFile(f"{self.path}: the deflated segment is truncated")
                left -= len(block)
                yield inflate.decompress(block)
        yield inflate.flush()


def crc32_combine(crc1: int, crc2: int, len2: int) -> int:
    """The CRC-32 of A + B from A's, B's and B's length."""
    if _fast_zlib is not None:
        value = _fast_zlib.crc32_combine(crc1, crc2, len2) & 0xFFFFFFFF
        _clear_upper()()
        return value
    zeros = bytes(len2)  # the CRC is affine in its start value: shift A's over B's length of zeros
    return (zlib.crc32(zeros, crc1) ^ zlib.crc32(zeros, 0) ^ crc2) & 0xFFFFFFFF


class ZipCopier:
    """Writes a zip archive into ``out`` (a seekable file open for binary writing, positioned at 0)."""

    def __init__(self, out: BinaryIO) -> None:
        self._out = out
        self._entries: list[_Entry] = []
        self._names: set[bytes] = set()
        self._pos = 0
        self._run: tuple[BinaryIO, int, int] | None = None  # (file, start, length) still to copy
        self._spools: dict[Path, BinaryIO] = {}  # the files of Deflated pieces, open until close()

    def _write(self, data: bytes | memoryview) -> None:
        self._flush_run()
        self._out.write(data)
        self._pos += len(data)

    def _local_header(self, entry: _Entry) -> None:
        date, time = _dos_time(entry.date_time)
        extra = b""
        csize, size = entry.csize, entry.size
        version = _VERSION_DEFLATE
        if csize >= _LIMIT or size >= _LIMIT:
            extra = struct.pack("<HHQQ", 1, 16, size, csize)
            csize = size = _MARK
            version = _VERSION_ZIP64
        self._write(_LOCAL.pack(0x04034B50, version, entry.flags, entry.method, time, date, entry.crc, csize,
                                size, len(entry.name), len(extra)))
        self._write(entry.name + extra)

    def _add(self, entry: _Entry) -> None:
        if entry.name in self._names:
            raise ValueError(f"zip member {entry.name.decode('utf-8', 'replace')!r} written twice")
        self._names.add(entry.name)
        self._entries.append(entry)

    def copy(self, source: zipfile.ZipFile, info: zipfile.ZipInfo) -> None:
        """Copy the member ``info`` of ``source`` as stored: its local header and compressed bytes
        verbatim (runs of members that lie one after the other are copied in one go, by the kernel
        where it can), or, for a member followed by a data descriptor, its bytes under a new header."""
        fp = source.fp
        if fp is None:
            raise ValueError("the source archive is closed")
        fp.seek(info.header_offset)
        head = fp.read(_LOCAL.size)
        if len(head) != _LOCAL.size or head[:4] != b"PK\x03\x04":
            raise zipfile.BadZipFile(f"member {info.filename!r}: no local file header at its offset")
        flags, = struct.unpack("<H", head[6:8])
        name_len, extra_len = struct.unpack("<HH", head[26:30])
        name = fp.read(name_len)
        data_start = info.header_offset + _LOCAL.size + name_len + extra_len
        if not flags & 0x08:
            entry = _Entry(name, info.CRC, info.compress_size, info.file_size, info.compress_type, flags,
                           info.date_time, self._pos, info.external_attr, info.internal_attr)
            self._add(entry)
            self._copy_range(fp, info.header_offset, data_start + info.compress_size - info.header_offset)
            return
        # a data descriptor after the data (flag bit 3) is not copied: the sizes go into the header
        entry = _Entry(name, info.CRC, info.compress_size, info.file_size, info.compress_type,
                       flags & ~0x08, info.date_time, self._pos, info.external_attr, info.internal_attr)
        self._add(entry)
        self._local_header(entry)
        self._copy_range(fp, data_start, info.compress_size)

    def _copy_range(self, fp: BinaryIO, start: int, length: int) -> None:
        """Bytes ``start`` .. ``start + length`` of ``fp`` to the output, joined to the run before when
        they follow it in the same file."""
        run = self._run
        if run is not None and run[0] is fp and run[1] + run[2] == start:
            self._run = (fp, run[1], run[2] + length)
        else:
            self._flush_run()
            self._run = (fp, start, length)
        self._pos += length

    def _flush_run(self) -> None:
        if self._run is None:
            return
        fp, start, length = self._run
        self._run = None
        out_at = self._pos - length
        self._out.flush()
        done = 0
        try:  # in the kernel: no copy through this process (a reflink on file systems that share blocks)
            src, dst = fp.fileno(), self._out.fileno()
            while done < length:
                n = os.copy_file_range(src, dst, length - done, start + done, out_at + done)
                if n == 0:
                    break
                done += n
        except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
            pass  # not a plain file, another file system, an old kernel: through user space
        if done < length:
            fp.seek(start + done)
            self._out.seek(out_at + done)
            left = length - done
            while left:
                chunk = fp.read(min(left, _COPY_CHUNK))
                if not chunk:
                    raise zipfile.BadZipFile("a member is truncated")
                self._out.write(chunk)
                left -= len(chunk)
        self._out.seek(self._pos)

    def add(self, name: str, data: bytes | memoryview, *, level: int = 6,
            date_time: tuple[int, int, int, int, int, int] = (1980, 1, 1, 0, 0, 0)) -> None:
        """Add a new member ``name`` holding ``data``, deflated at ``level``."""
        compressed, crc, size = deflate_chunks([data], level)
        self.add_deflated(name, compressed, crc, size, date_time=date_time)

    def add_deflated(self, name: str, compressed: bytes | memoryview | Sequence[bytes | Deflated], crc: int,
                     size: int, *, date_time: tuple[int, int, int, int, int, int] = (1980, 1, 1, 0, 0, 0)) -> None:
        """Add a member already deflated: a raw deflate stream (or its pieces in order; a
        :class:`Deflated` piece copied from its file, by the kernel where it can) of ``size`` bytes
        whose CRC-32 is ``crc``."""
        pieces = [compressed] if isinstance(compressed, (bytes, bytearray, memoryview)) else list(compressed)
        raw = name.encode("utf-8")
        flags = 0x800 if not name.isascii() else 0
        entry = _Entry(raw, crc & 0xFFFFFFFF, sum(p.length if isinstance(p, Deflated) else len(p) for p in pieces),
                       size, zipfile.ZIP_DEFLATED, flags, date_time, self._pos, 0o600 << 16)
        self._add(entry)
        self._local_header(entry)
        for piece in pieces:
            if isinstance(piece, Deflated):
                fp = self._spools.get(piece.path)
                if fp is None:
                    fp = self._spools[piece.path] = open(piece.path, "rb")  # noqa: SIM115 -- closed by release()
                fp.seek(0, os.SEEK_END)
                if fp.tell() < piece.offset + piece.length:
                    raise zipfile.BadZipFile(f"{piece.path}: the deflated segment is truncated")
                self._copy_range(fp, piece.offset, piece.length)
            else:
                self._write(piece)

    def release(self) -> None:
        """Close the files of the Deflated pieces (after :meth:`close`, or when the write is given up)."""
        spools, self._spools = self._spools, {}
        for fp in spools.values():
            fp.close()

    def close(self) -> None:
        """Write the central directory (and the zip64 end records when needed)."""
        self._flush_run()
        self.release()
        start = self._pos
        for e in self._entries:
            date, time = _dos_time(e.date_time)
            fields = []
            csize, size, offset = e.csize, e.size, e.offset
            if size >= _LIMIT:
                fields.append(size)
                size = _MARK
            if csize >= _LIMIT:
                fields.append(csize)
                csize = _MARK
            if offset >= _LIMIT:
                fields.append(offset)
                offset = _MARK
            extra = struct.pack(f"<HH{len(fields)}Q", 1, 8 * len(fields), *fields) if fields else b""
            version = _VERSION_ZIP64 if fields else _VERSION_DEFLATE
            self._write(_CENTRAL.pack(0x02014B50, version, version, e.flags, e.method, time, date, e.crc, csize,
                                      size, len(e.name), len(extra), 0, 0, e.internal, e.external, offset))
            self._write(e.name + extra)
        size = self._pos - start
        count = len(self._entries)
        if count >= 0xFFFF or size >= _LIMIT or start >= _LIMIT:
            end64 = self._pos
            self._write(_END64.pack(0x06064B50, _END64.size - 12, _VERSION_ZIP64, _VERSION_ZIP64, 0, 0, count,
                                    count, size, start))
            self._write(_LOCATOR64.pack(0x07064B50, 0, end64, 1))
            self._write(_END.pack(0x06054B50, 0, 0, min(count, 0xFFFF), min(count, 0xFFFF),
                                  _MARK if size >= _LIMIT else size, _MARK if start >= _LIMIT else start, 0))
        else:
            self._write(_END.pack(0x06054B50, 0, 0, count, count, size, start, 0))
