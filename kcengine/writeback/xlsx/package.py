"""An OPC package (the .xlsx zip) edited part by part: parts, relationships, content types.

A part read and not changed is copied raw by :meth:`Package.write`; changed and new parts are
deflated (in threads: zlib releases the GIL); removed parts are left out, with their content-type
overrides. Part names carry no leading slash ("xl/worksheets/sheet1.xml").
"""

from __future__ import annotations

import io
import posixpath
import threading
import zipfile
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial
from typing import BinaryIO

from lxml import etree

from .zipcopy import Deflated, ZipCopier, crc32_combine, deflate_chunks

CT_NS = "http://schemas.openxmlformats.org/package/2006/content-types"
PKG_REL_NS = "http://schemas.openxmlformats.org/package/2006/relationships"
REL_NS = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
MAIN_NS = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"

REL_WORKSHEET = REL_NS + "/worksheet"
REL_DRAWING = REL_NS + "/drawing"
REL_STYLES = REL_NS + "/styles"
REL_CALC_CHAIN = REL_NS + "/calcChain"
CT_WORKSHEET = "application/vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml"
CT_DRAWING = "application/vnd.openxmlformats-officedocument.drawing+xml"

_TYPES = "[Content_Types].xml"
_AHEAD = 4
"""Segments in hand per thread while a package is written."""

Producer = Callable[[], Iterable[bytes | memoryview]]
"""What yields (a segment of) a part's bytes in chunks when called."""

DEFAULT_LEVEL = 1
"""zlib level of new parts: level 1 by measurement (benchmarks/bench_workbook.py): a channel sheet
compresses to about the size level 6 gives, at a third of the time."""


@dataclass(frozen=True)
class Relationship:
    """One relationship of a part: its id, type, target as written and the part it names (None: external)."""

    rid: str
    type: str
    target: str
    part: str | None


def rels_name(part: str) -> str:
    """The relationships part of ``part`` ("xl/workbook.xml" -> "xl/_rels/workbook.xml.rels")."""
    folder, base = posixpath.split(part)
    return posixpath.join(folder, "_rels", base + ".rels")


def resolve(source_part: str, target: str) -> str:
    """The part a relationship target names, relative to the folder of ``source_part``."""
    if target.startswith("/"):
        return posixpath.normpath(target[1:])
    return posixpath.normpath(posixpath.join(posixpath.dirname(source_part), target))


def relative(source_part: str, part: str) -> str:
    """``part`` as a target relative to the folder of ``source_part`` (as Excel writes targets)."""
    return posixpath.relpath(part, posixpath.dirname(source_part) or ".")


class Package:
    """The parts of an .xlsx file, read lazily from ``archive`` (an open zip) and changed in memory."""

    def __init__(self, archive: zipfile.ZipFile) -> None:
        self.archive = archive
        self._infos = {i.filename: i for i in archive.infolist() if not i.is_dir()}
        self._order = list(self._infos)
        self._changed: dict[str, bytes] = {}
        self._streams: dict[str, Sequence[Producer]] = {}
        self._removed: set[str] = set()
        self._types: etree._Element | None = None

    # ------------------------------------------------------------------------------------------ parts
    def names(self) -> list[str]:
        """Every part, in archive order (new parts last)."""
        return [n for n in self._order if n not in self._removed]

    def __contains__(self, name: str) -> bool:
        return name not in self._removed and (name in self._changed or name in self._infos)

    def read(self, name: str) -> bytes:
        """A part's bytes (as changed here, else as stored); KeyError if there is none."""
        if name in self._removed:
            raise KeyError(name)
        if name == _TYPES and self._types is not None:
            return serialize(self._types)
        if name in self._streams:  # a chunk may be a view of a reused buffer: copied as it comes
            return b"".join(bytes(chunk) for produce in self._streams[name] for chunk in produce())
        if name in self._changed:
            return self._changed[name]
        return self.archive.read(self._infos[name])

    def open(self, name: str) -> BinaryIO:
        """A part's bytes as a stream: a part as stored is inflated as it is read (a look at the first
        rows of a big sheet need not inflate all of it)."""
        if name in self._removed or name in self._changed or name == _TYPES:
            return io.BytesIO(self.read(name))
        return self.archive.open(self._infos[name])

    def xml(self, name: str) -> etree._Element:
        """A part parsed (lxml; entities and network access off)."""
        return etree.fromstring(self.read(name), _PARSER)

    def set(self, name: str, data: bytes, content_type: str | None = None) -> None:
        """Write a part (new or replacing); ``content_type`` adds its Override (None: leave the types)."""
        if name not in self._infos and name not in self._changed:
            self._order.append(name)
        self._removed.discard(name)
        self._changed[name] = data
        self._streams.pop(name, None)
        if content_type is not None:
            self.set_override(name, content_type)

    def set_stream(self, name: str, segments: Sequence[Producer], content_type: str | None = None) -> None:
        """Write a part whose bytes the ``segments`` yield, one after the other, when the package is
        written: a big sheet is generated and compressed segment by segment, side by side in the
        threads, never whole in memory. A chunk may be a view of a buffer that the next one reuses.
        A segment that is a :class:`~.zipcopy.Deflated` was compressed beforehand: its data is copied."""
        self.set(name, b"", content_type)
        self._streams[name] = tuple(segments)

    def remove(self, name: str) -> None:
        """Leave a part out, with its relationships part and its content-type override."""
        for n in (name, rels_name(name)):
            if n in self:
                self._removed.add(n)
                self._changed.pop(n, None)
                self._streams.pop(n, None)
        self._drop_override(name)

    def unused_name(self, pattern: str, start: int = 1) -> tuple[str, int]:
        """The first ``pattern.format(k)`` (k >= start) that names no part, and k."""
        taken = set(self._infos) | set(self._changed)
        k = start
        while pattern.format(k) in taken:
            k += 1
        return pattern.format(k), k

    # ---------------------------------------------------------------------------------- relationships
    def rels(self, part: str) -> list[Relationship]:
        """The relationships of ``part`` (empty when it has none)."""
        name = rels_name(part)
        if name not in self:
            return []
        out = []
        for r in self.xml(name).iter(f"{{{PKG_REL_NS}}}Relationship"):
            external = r.get("TargetMode") == "External"
            target = r.get("Target", "")
            out.append(Relationship(r.get("Id", ""), r.get("Type", ""), target,
                                    None if external else resolve(part, target)))
        return out

    def add_rel(self, part: str, type_: str, target_part: str) -> str:
        """Add a relationship from ``part`` to ``target_part``; returns its new id."""
        name = rels_name(part)
        root = self.xml(name) if name in self else etree.Element(f"{{{PKG_REL_NS}}}Relationships",
                                                                    nsmap={None: PKG_REL_NS})
        ids = {r.get("Id") for r in root}
        k = 1
        while f"rId{k}" in ids:
            k += 1
        rid = f"rId{k}"
        etree.SubElement(root, f"{{{PKG_REL_NS}}}Relationship", Id=rid, Type=type_,
                         Target=relative(part, target_part))
        self.set(name, serialize(root))
        return rid

    def drop_rels(self, part: str, keep: Callable[[Relationship], bool]) -> list[Relationship]:
        """Remove the relationships of ``part`` that ``keep`` refuses; returns those removed."""
        name = rels_name(part)
        if name not in self:
            return []
        root = self.xml(name)
        dropped = []
        for r in list(root):
            rel = Relationship(r.get("Id", ""), r.get("Type", ""), r.get("Target", ""),
                               None if r.get("TargetMode") == "External" else resolve(part, r.get("Target", "")))
            if not keep(rel):
                root.remove(r)
                dropped.append(rel)
        if dropped:
            if len(root):
                self.set(name, serialize(root))
            else:
                self._removed.add(name)
                self._changed.pop(name, None)
        return dropped

    def remove_unreferenced(self, candidates: Iterable[str]) -> None:
        """Remove each candidate part (and, in turn, what only it referenced) that no kept part's
        relationships name: the drawings, charts and pictures of a sheet being replaced."""
        pending = [c for c in candidates if c in self]
        while pending:
            referenced = {r.part for n in self.names() if n.endswith(".rels")
                          for r in self.rels(_source_of(n)) if r.part}
            gone = [c for c in pending if c in self and c not in referenced]
            if not gone:
                return
            nxt = []
            for c in gone:
                nxt += [r.part for r in self.rels(c) if r.part]
                self.remove(c)
            pending = [c for c in set(pending) - set(gone) | set(nxt) if c in self]

    # ---------------------------------------------------------------------------------- content types
    def _types_root(self) -> etree._Element:
        if self._types is None:
            self._types = self.xml(_TYPES)
        return self._types

    def set_override(self, part: str, content_type: str) -> None:
        root = self._types_root()
        name = "/" + part
        for o in root.iter(f"{{{CT_NS}}}Override"):
            if o.get("PartName") == name:
                o.set("ContentType", content_type)
                break
        else:
            etree.SubElement(root, f"{{{CT_NS}}}Override", PartName=name, ContentType=content_type)
        self._changed[_TYPES] = b""  # serialised at write time

    def _drop_override(self, part: str) -> None:
        root = self._types_root()
        name = "/" + part
        for o in list(root.iter(f"{{{CT_NS}}}Override")):
            if o.get("PartName") == name:
                root.remove(o)
                self._changed[_TYPES] = b""

    def set_default(self, extension: str, content_type: str) -> None:
        root = self._types_root()
        if any(d.get("Extension", "").lower() == extension.lower() for d in root.iter(f"{{{CT_NS}}}Default")):
            return
        default = etree.Element(f"{{{CT_NS}}}Default", Extension=extension, ContentType=content_type)
        root.insert(0, default)  # the schema puts Defaults and Overrides in any order; Excel lists Defaults first
        self._changed[_TYPES] = b""

    # ---------------------------------------------------------------------------------------- writing
    def write(self, out: BinaryIO, *, level: int = DEFAULT_LEVEL, threads: int = 2,
              check: Callable[[], None] | None = None) -> None:
        """The package as a zip into ``out``: unchanged parts copied raw, in their order; changed and new
        parts deflated at ``level`` in ``threads`` threads. ``check`` is called between parts (a hook
        to stop a long write, e.g. on an interrupt)."""
        if self._types is not None:
            self._changed[_TYPES] = serialize(self._types)
        names = self.names()
        new = [n for n in names if n in self._changed]

        stop = threading.Event()

        def pack(produce: Producer, final: bool) -> tuple[bytes, int, int]:
            return deflate_chunks(_until(stop, produce()), level, final=final)

        def start(produce: Producer, final: bool) -> Future[tuple[bytes | Deflated, int, int]]:
            if isinstance(produce, Deflated):  # deflated ahead: copied from its file as it is
                done: Future[tuple[bytes | Deflated, int, int]] = Future()
                done.set_result((produce, produce.crc, produce.size))
                return done
            return pool.submit(pack, produce, final)

        writer = ZipCopier(out)
        pool = ThreadPoolExecutor(max_workers=max(1, threads))
        # every segment of every new part, in archive order: generated and compressed in the threads,
        # a few ahead of the writing (so that memory holds a few compressed segments, not the book);
        # each part is written here when its segments are ready, the parts between copied meanwhile
        counts = {}
        tasks = []
        for n in new:
            segments = self._streams.get(n) or (partial(iter, (self._changed[n],)),)
            if isinstance(segments[-1], Deflated):  # it ends on a sync flush: an empty last block closes the stream
                segments = (*segments, partial(iter, (b"",)))
            counts[n] = len(segments)
            tasks += [(seg, k == len(segments) - 1) for k, seg in enumerate(segments)]
        pending = iter(tasks)
        window: deque[Future[tuple[bytes | Deflated, int, int]]] = deque()

        def refill() -> None:
            while len(window) < _AHEAD * max(1, threads):
                task = next(pending, None)
                if task is None:
                    return
                window.append(start(*task))

        try:
            refill()
            for name in names:
                if check is not None:
                    check()
                if name in counts:
                    pieces, crc, size = [], 0, 0
                    for _ in range(counts[name]):
                        data, part_crc, part_size = window.popleft().result()
                        refill()
                        pieces.append(data)
                        crc = crc32_combine(crc, part_crc, part_size)
                        size += part_size
                    writer.add_deflated(name, pieces, crc, size)
                else:
                    writer.copy(self.archive, self._infos[name])
        except BaseException:
            stop.set()  # the parts being generated stop at their next chunk
            writer.release()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        writer.close()


class _Stopped(Exception):
    """The write was given up (another part failed, or an interrupt)."""


def _until(stop: threading.Event, chunks: Iterable[bytes | memoryview]) -> Iterator[bytes | memoryview]:
    for chunk in chunks:
        if stop.is_set():
            raise _Stopped
        yield chunk


def _source_of(rels_part: str) -> str:
    """The part a relationships part belongs to ("xl/_rels/workbook.xml.rels" -> "xl/workbook.xml")."""
    folder, base = posixpath.split(rels_part)
    return posixpath.join(posixpath.dirname(folder), base[: -len(".rels")])


_PARSER = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=True, remove_blank_text=False)


def serialize(root: etree._Element) -> bytes:
    """An XML part's bytes, with the declaration Excel writes."""
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", standalone=True)
