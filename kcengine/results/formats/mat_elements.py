"""The elements of a MATLAB 5.0 MAT-file (uncompressed), written straight from the variables.

``scipy.io.savemat`` spent ~25 ms of writing test 4.1 (~31 ms) in its per-element machinery (a
numpy array, a dtype lookup and two seeks for every text cell of the channel table and every
header field); the file kcrig writes holds only a few kinds of value, so their elements are put
together here and the samples go from the columns to the file as they are. The bytes are those
``savemat(f, variables, do_compression=False, oned_as="column", long_field_names=True)`` writes
(little-endian, as scipy writes on a little-endian machine), the header's creation time aside, so
what read savemat's files (MATLAB, Octave, ``loadmat``) reads these (tests compare the two writers
byte for byte and through ``loadmat``; MATLAB itself is not run here).

Layout (MAT-file level 5: every element a tag ``mdtype, byte_count`` (two uint32) and its data
padded to 8 bytes, or, for 4 bytes of data or fewer, ``byte_count << 16 | mdtype`` and the data
in one 8-byte "small data" element)::

    header (128 bytes)  text 'MATLAB 5.0 MAT-file ...' (116, NUL padded), 8 zero bytes, 0x0100, 'IM'
    per variable        miMATRIX: array flags (class, logical bit), dimensions (int32), name (int8),
                        then by class:
      double, logical   the values in column order (miDOUBLE; logical: miUINT8)
      char              the text as UTF-8 (miUTF8), 1 x (characters); '' is 0 x 0 without data, a NUL
                        is written as a space (savemat's char arrays)
      cell              each element an unnamed miMATRIX, in column order
      struct (1 x 1)    the longest field name + 1 (int32), the names in that many bytes each
                        (int8, NUL padded), each field an unnamed miMATRIX

Values: ``str`` (char), ``float`` (1 x 1 double), 2-D numpy arrays of float64 (double), bool
(logical) or object holding ``str`` (cell), and ``dict`` of field name -> value (struct).
"""

from __future__ import annotations

import os
import struct
import time as _time
from collections.abc import Mapping
from typing import Any, BinaryIO

import numpy as np

__all__ = ["MatElementError", "write_variables"]

_MI_INT8, _MI_UINT8, _MI_INT32, _MI_UINT32, _MI_DOUBLE, _MI_MATRIX, _MI_UTF8 = 1, 2, 5, 6, 9, 14, 16
_MX_CELL, _MX_STRUCT, _MX_CHAR, _MX_DOUBLE, _MX_UINT8 = 1, 2, 4, 6, 9
_LOGICAL = 2 << 8  # the array flags' logical bit, above the class byte
_FIELD_NAME_MAX = 64  # longest field name + 1 (MATLAB 7.x's long field names, savemat's long_field_names)
_ELEMENT_MAX = 2**32  # a tag's byte count is a uint32


class MatElementError(ValueError):
    """A value the file cannot hold; ``what`` names the variable or field, ``expected`` and ``got``."""

    def __init__(self, what: str, expected: str, got: str) -> None:
        self.what, self.expected, self.got = what, expected, got
        super().__init__(f"{what}: expected {expected}, got {got}")


def _header() -> bytes:
    text = f"MATLAB 5.0 MAT-file Platform: {os.name}, Created on: {_time.asctime()}".encode("ascii")
    return struct.pack("<116sqH2s", text, 0, 0x0100, b"IM")


def _small(mdtype: int, data: bytes) -> bytes:
    return struct.pack("<I4s", len(data) << 16 | mdtype, data)


def _data(mdtype: int, data: bytes) -> bytes:
    """One data element of ``data`` (bytes), small when it fits."""
    if len(data) <= 4:
        return _small(mdtype, data)
    return struct.pack("<II", mdtype, len(data)) + data + bytes(-len(data) % 8)


def _array_head(mclass: int, rows: int, cols: int, name: bytes) -> bytes:
    """Array flags, dimensions and name (the part of every miMATRIX before its data)."""
    return struct.pack("<IIIIIIii", _MI_UINT32, 8, mclass, 0, _MI_INT32, 8, rows, cols) + _data(_MI_INT8, name)


class _Writer:
    """The variables' elements as a list of parts: bytes, and the arrays of samples as they are."""

    def __init__(self) -> None:
        self.parts: list[bytes | np.ndarray] = []

    def matrix(self, name: bytes, value: Any, what: str) -> int:
        """Add the miMATRIX element of ``value``; returns its size in bytes, its tag included."""
        at = len(self.parts)
        self.parts.append(b"")
        size = self._content(name, value, what)
        if size >= _ELEMENT_MAX:
            raise MatElementError(what, "a variable of less than 4 GiB (MAT-file level 5)", f"{size} bytes")
        self.parts[at] = struct.pack("<II", _MI_MATRIX, size)
        return 8 + size

    def _add(self, raw: bytes | memoryview) -> int:
        self.parts.append(raw)
        return len(raw)

    def _content(self, name: bytes, value: Any, what: str) -> int:
        if isinstance(value, str):
            return self._char(name, value, what)
        if isinstance(value, float):
            return self._add(_array_head(_MX_DOUBLE, 1, 1, name) + _data(_MI_DOUBLE, struct.pack("<d", value)))
        if isinstance(value, dict):
            return self._struct(name, value, what)
        if isinstance(value, np.ndarray) and value.ndim == 2:
            if value.dtype == object:
                return self._cells(name, value, what)
            if value.dtype == np.float64:
                return self._numeric(name, value, _MX_DOUBLE, _MI_DOUBLE, value.astype("<f8", copy=False))
            if value.dtype == np.bool_:
                return self._numeric(name, value, _MX_UINT8 | _LOGICAL, _MI_UINT8, value.view(np.uint8))
        shape = getattr(value, "shape", "")
        raise MatElementError(what, "text, a float, a dict or a 2-D float64, bool or object array",
                              f"{type(value).__name__} {getattr(value, 'dtype', '')}{shape}".strip())

    def _numeric(self, name: bytes, value: np.ndarray, mclass: int, mdtype: int, raw: np.ndarray) -> int:
        rows, cols = value.shape
        head = _array_head(mclass, rows, cols, name)
        size = raw.nbytes
        if size <= 4:
            return self._add(head + _small(mdtype, raw.tobytes(order="F")))
        self._add(head + struct.pack("<II", mdtype, size))
        self.parts.append(raw)  # put in column order as it is written (a table's column: in place)
        return len(head) + 8 + size + self._add(bytes(-size % 8))

    def _char(self, name: bytes, text: str, what: str) -> int:
        if not text.rstrip("\0"):  # numpy's str arrays (savemat) drop trailing NULs
            return self._add(_array_head(_MX_CHAR, 0, 0, name) + _small(_MI_UTF8, b""))
        text = text.replace("\0", " ")  # as savemat writes a NUL
        try:
            data = text.encode("utf-8")
        except UnicodeEncodeError as exc:
            raise MatElementError(what, "text that UTF-8 can carry", f"{text!r} ({exc.reason})") from None
        return self._add(_array_head(_MX_CHAR, 1, len(text), name) + _data(_MI_UTF8, data))

    def _cells(self, name: bytes, cells: np.ndarray, what: str) -> int:
        rows, cols = cells.shape
        size = self._add(_array_head(_MX_CELL, rows, cols, name))
        for i, item in enumerate(cells.ravel(order="F")):
            size += self.matrix(b"", item, f"{what}{{{i + 1}}}")
        return size

    def _struct(self, name: bytes, fields: Mapping[str, Any], what: str) -> int:
        names = [key.encode("ascii") for key in fields]
        width = max((len(key) for key in names), default=0) + 1
        if not names or width > _FIELD_NAME_MAX or any(not key or key[:1] in b"_0123456789" for key in names):
            raise MatElementError(what, f"one field or more, named by a letter and up to {_FIELD_NAME_MAX - 2} "
                                  "more characters", repr(list(fields)))
        size = self._add(_array_head(_MX_STRUCT, 1, 1, name) + _small(_MI_INT32, struct.pack("<i", width))
                         + _data(_MI_INT8, b"".join(key.ljust(width, b"\0") for key in names)))
        for key, value in fields.items():
            size += self.matrix(b"", value, f"{what}.{key}")
        return size


def write_variables(f: BinaryIO, variables: Mapping[str, Any]) -> None:
    """The whole MAT-file into ``f`` (opened for writing at its start): the header, then each variable
    (names of ASCII letters, digits and ``_``, as MATLAB takes them) in order. Everything is put
    together before the first byte is written (the samples are referred to, not copied): a
    :class:`MatElementError` leaves ``f`` empty."""
    writer = _Writer()
    for name, value in variables.items():
        writer.matrix(name.encode("ascii"), value, name)
    arrays = [part for part in writer.parts if isinstance(part, np.ndarray)]
    scratch = np.empty(max((a.size for a in arrays if a.dtype == np.float64), default=0), dtype="<f8")
    pending = [_header()]
    for part in writer.parts:
        if not isinstance(part, np.ndarray):
            pending.append(part)
            continue
        f.write(b"".join(pending))  # the elements' heads between two arrays, in one write
        pending.clear()
        if part.flags.f_contiguous:
            f.write(memoryview(part.ravel(order="F")).cast("B"))
        elif part.dtype == np.float64:  # a table's column (or columns) through one buffer, kept in the cache
            flat = scratch[: part.size]
            np.copyto(flat.reshape(part.shape, order="F"), part)
            f.write(memoryview(flat).cast("B"))
        else:
            f.write(part.tobytes(order="F"))
    f.write(b"".join(pending))
