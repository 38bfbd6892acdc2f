"""kcengine's C: the step loop (``steploop.c``) and the CSV number text (``numtext.c``), built into
one ``libkcsteploop.so`` that this module finds, builds, loads and wraps.

:meth:`VirtualKCTestRig.run <kcengine.VirtualKCTestRig.run>` spends most of a step of a cheap model
in Python: a handful of ctypes calls per step cost several microseconds. ``steploop.c`` runs the
same calls (set the input rows, ``fmi2DoStep``, read the output rows) for a whole run in C, through
the addresses of the FMU's own FMI functions, and stops at the first call worse than fmi2Warning, and
after any step in which a call warned, so that the caller can report or retry that step itself.

:func:`load` returns the library, compiling it first (``gcc``, :data:`CFLAGS`) when the ``.so`` is
missing or older than ``steploop.c``; when that cannot be done it returns None once and for all, logs
why on the ``kcengine.native`` logger, and kcengine keeps its Python loop. ``tools/build_native.py``
builds it ahead of time (``scripts/bootstrap.sh`` does).

``numtext.c`` writes rows of doubles as text that reads back bit for bit (:func:`format_rows`, the
CSV result file) and a table's column as lines of numbers (:func:`format_column`, the XML one):
Python's ``repr`` digits (Schubfach), ~50 times the speed of ``np.savetxt`` (~20 ns a value).
``columntext.c`` writes the XML file's columns with the document text between them to a file
descriptor in one call (:func:`write_columns`).
"""

from __future__ import annotations

import ctypes
import logging
import os
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from ctypes import POINTER, byref, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import KcrigError

__all__ = [
    "ABI",
    "CALL_DO_STEP",
    "CALL_GET",
    "CALL_NONE",
    "CALL_SET_BOOLEAN",
    "CALL_SET_INTEGER",
    "CALL_SET_REAL",
    "CFLAGS",
    "FMI_FUNCTIONS",
    "LIBRARY",
    "SOURCE",
    "NativeBuildError",
    "StepLoop",
    "StepReport",
    "build",
    "column_buffer",
    "format_column",
    "format_rows",
    "write_columns",
    "scale_runs",
    "function_addresses",
    "load",
    "load_library",
    "unavailable_reason",
]

_log = logging.getLogger("kcengine.native")

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "steploop.c"
SOURCES = (SOURCE, HERE / "numtext.c", HERE / "columntext.c")
"""Compiled together into :data:`LIBRARY`."""
LIBRARY = HERE / "libkcsteploop.so"
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror")
ABI = 2  # KC_STEPLOOP_ABI in steploop.c: the layout of the structures below and its functions
NUMTEXT_ABI = 3  # KC_NUMTEXT_ABI in numtext.c

BLOCK_REAL, BLOCK_INTEGER, BLOCK_BOOLEAN = 0, 1, 2
CALL_NONE, CALL_SET_REAL, CALL_SET_INTEGER, CALL_SET_BOOLEAN, CALL_DO_STEP, CALL_GET = range(6)
BAD_PLAN = -1

FMI_FUNCTIONS = (
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2DoStep",
)
"""The FMI functions the loop calls, in the order of the plan's function fields."""

_KINDS = {"Real": (BLOCK_REAL, np.float64), "Integer": (BLOCK_INTEGER, np.int32), "Boolean": (BLOCK_BOOLEAN, np.int32)}


class NativeBuildError(KcrigError, RuntimeError):
    """``steploop.c`` could not be compiled (the message carries the command and its output)."""


class _Block(ctypes.Structure):
    _fields_ = [
        ("kind", c_int),
        ("n", c_size_t),
        ("vr", c_void_p),
        ("table", c_void_p),
        ("row_bytes", c_size_t),
    ]


class _Plan(ctypes.Structure):
    _fields_ = [
        ("component", c_void_p),
        ("set_real", c_void_p),
        ("set_integer", c_void_p),
        ("set_boolean", c_void_p),
        ("get_real", c_void_p),
        ("get_integer", c_void_p),
        ("get_boolean", c_void_p),
        ("do_step", c_void_p),
        ("t0", c_double),
        ("h", c_double),
        ("n_steps", c_size_t),
        ("real_in", _Block),
        ("int_in", _Block),
        ("int_changes", c_void_p),
        ("n_int_changes", c_size_t),
        ("bool_in", _Block),
        ("bool_changes", c_void_p),
        ("n_bool_changes", c_size_t),
        ("gets", POINTER(_Block)),
        ("n_gets", c_size_t),
    ]


class _Report(ctypes.Structure):
    _fields_ = [
        ("next_step", c_size_t),
        ("status", c_int),
        ("call", c_int),
        ("block", c_size_t),
    ]


@dataclass(frozen=True)
class StepReport:
    """Where a call of the loop stopped.

    ``next_step``: the first step not completed (the failing step; ``n_steps`` when all are done);
    ``status``: fmi2OK, fmi2Warning (step ``next_step - 1`` completed with a warning: resume at
    ``next_step``) or the status of the failing call; ``call``: which call failed (``CALL_*``);
    ``block``: with ``CALL_GET``, the index of the failing get block.
    """

    next_step: int
    status: int
    call: int
    block: int

    @property
    def failed(self) -> bool:
        return self.status > 1 or self.status < 0


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc")


def compile_library(sources: Sequence[Path], output: Path, what: str, error: type[Exception],
                    extra_flags: Sequence[str] = ()) -> Path:
    """Compile ``sources`` with :data:`CFLAGS` into the shared library ``output``, atomically (other
    processes see the old or the new file); ``error(message)`` naming ``what`` when there is no
    compiler or it fails. Every kcengine C library is built through here."""
    cc = _compiler()
    if cc is None:
        raise error(f"building {what}: no C compiler (gcc not on PATH, CC not set)")
    output.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=output.name + ".", suffix=".tmp", dir=output.parent)
    os.close(fd)
    command = [cc, *CFLAGS, *extra_flags, "-o", tmp, *(str(p) for p in sources), "-lm"]
    try:
        proc = subprocess.run(command, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise error(f"building {what} failed (exit {proc.returncode}): {' '.join(command)}\n"
                        + (proc.stdout + proc.stderr).strip())
        os.chmod(tmp, 0o755)
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return output


def build(output: str | os.PathLike[str] = LIBRARY, extra_flags: Sequence[str] = ()) -> Path:
    """Compile :data:`SOURCES` into ``output`` (atomically: other processes see the old or the new file).

    ``extra_flags`` are appended to :data:`CFLAGS` (e.g. ``-fsanitize=address,undefined``). Raises
    :class:`NativeBuildError` when there is no compiler or it fails.
    """
    return compile_library(SOURCES, Path(output), "the native step loop", NativeBuildError, extra_flags)


def _stale(library: Path) -> bool:
    try:
        return library.stat().st_mtime < max(p.stat().st_mtime for p in SOURCES)
    except FileNotFoundError:
        return True


def load_library(path: str | os.PathLike[str]) -> ctypes.CDLL:
    """Load a built library and declare its functions; :class:`NativeBuildError` if its ABI differs or
    a function is missing (a library built from older sources: rebuilt, never half used)."""
    lib = ctypes.CDLL(str(path))
    try:
        return _declare(lib, path)
    except AttributeError as exc:  # ctypes: an undefined symbol
        raise NativeBuildError(
            f"native library {path}: {exc}; rebuild it with tools/build_native.py"
        ) from None


def _declare(lib: ctypes.CDLL, path: str | os.PathLike[str]) -> ctypes.CDLL:
    lib.kc_steploop_abi.argtypes = []
    lib.kc_steploop_abi.restype = c_int
    abi = lib.kc_steploop_abi()
    if abi != ABI:
        raise NativeBuildError(
            f"native step loop {path}: ABI {abi}, expected {ABI}; rebuild it with tools/build_native.py"
        )
    lib.kc_step_loop.argtypes = [POINTER(_Plan), c_size_t, c_size_t, POINTER(_Report)]
    lib.kc_step_loop.restype = c_int
    lib.kc_read_sample.argtypes = [POINTER(_Plan), c_size_t, POINTER(_Report)]
    lib.kc_read_sample.restype = c_int
    lib.kc_scale_runs.argtypes = [c_void_p, c_size_t, c_void_p, c_size_t, c_size_t, c_void_p, c_size_t, c_void_p]
    lib.kc_scale_runs.restype = None
    lib.kc_numtext_abi.argtypes = []
    lib.kc_numtext_abi.restype = c_int
    if lib.kc_numtext_abi() != NUMTEXT_ABI:
        raise NativeBuildError(
            f"native library {path}: number text ABI {lib.kc_numtext_abi()}, expected {NUMTEXT_ABI}; "
            "rebuild it with tools/build_native.py"
        )
    lib.kc_numtext_max.argtypes = []
    lib.kc_numtext_max.restype = c_size_t
    lib.kc_format_rows.argtypes = [c_void_p, c_void_p, c_size_t, c_size_t, ctypes.c_char, ctypes.c_char,
                                   c_void_p, c_void_p, c_size_t]
    lib.kc_format_rows.restype = c_size_t
    lib.kc_format_column.argtypes = [c_void_p, c_size_t, c_size_t, c_size_t, ctypes.c_char, ctypes.c_char,
                                     c_void_p, c_size_t]
    lib.kc_format_column.restype = c_size_t
    lib.kc_columns_buffer_min.argtypes = [c_size_t]
    lib.kc_columns_buffer_min.restype = c_size_t
    lib.kc_write_columns.argtypes = [c_int, c_void_p, c_void_p, c_void_p, c_size_t, ctypes.c_char_p, c_void_p, c_size_t,
                                     ctypes.c_char, ctypes.c_char, c_void_p, c_size_t]
    lib.kc_write_columns.restype = c_int
    return lib


_LOCK = threading.Lock()
_STATE: dict[str, Any] = {}


def load() -> ctypes.CDLL | None:
    """The step-loop library of this package, built first if missing or stale; None if unavailable.

    Tried once per process; :func:`unavailable_reason` says why it is None.
    """
    with _LOCK:
        if "lib" not in _STATE:
            lib = None
            reason = ""
            try:
                if _stale(LIBRARY):
                    build(LIBRARY)
                try:
                    lib = load_library(LIBRARY)
                except NativeBuildError:  # built from other sources (a copied .so, a kept mtime): once more
                    build(LIBRARY)
                    lib = load_library(LIBRARY)
            except (NativeBuildError, OSError) as exc:
                reason = str(exc)
                _log.warning("native step loop unavailable, using the Python loop: %s", reason)
            _STATE["lib"] = lib
            _STATE["reason"] = reason
        return _STATE["lib"]


def unavailable_reason() -> str:
    """Why :func:`load` returned None ('' if it did not, or was not called yet)."""
    return str(_STATE.get("reason", ""))


def function_addresses(dll: Any) -> dict[str, int]:
    """Addresses of :data:`FMI_FUNCTIONS` in a loaded FMU library (``FMU2Slave.dll``)."""
    out = {}
    for name in FMI_FUNCTIONS:
        address = ctypes.cast(getattr(dll, name), c_void_p).value
        if not address:
            raise NativeBuildError(f"the FMU library has no {name}")
        out[name] = address
    return out


def _table_block(type_: str, vr: Any, n: int, table: np.ndarray, rows: int, keep: list[Any]) -> _Block:
    """A block over ``table`` (rows x n, C-contiguous, of the type's dtype); checked, as C trusts it."""
    kind, dtype = _KINDS[type_]
    block = _Block(kind, n, None, None, 0)
    if n == 0:
        return block
    if (
        table.dtype != dtype
        or table.ndim != 2
        or table.shape[0] < rows
        or table.shape[1] != n
        or not table.flags.c_contiguous
        or len(vr) < n
    ):
        raise ValueError(
            f"StepLoop: a {type_} table of {rows} x {n} C-contiguous {np.dtype(dtype).name} values, "
            f"got {table.shape} {table.dtype}" + ("" if table.flags.c_contiguous else " (not contiguous)")
        )
    keep.extend((vr, table))
    block.vr = ctypes.addressof(vr)
    block.table = table.ctypes.data
    block.row_bytes = table.strides[0]
    return block


def _changes(samples: np.ndarray, keep: list[Any]) -> tuple[int | None, int]:
    array = np.ascontiguousarray(samples, dtype=np.uintp)
    if array.size > 1 and not np.all(array[1:] > array[:-1]):
        raise ValueError("StepLoop: change samples must be strictly increasing")
    keep.append(array)
    return (array.ctypes.data if array.size else None), int(array.size)


class StepLoop:
    """One run's plan for the C loop; the tables are shared with the caller (nothing is copied).

    Args:
        lib: from :func:`load` or :func:`load_library`.
        functions: :func:`function_addresses` of the FMU library.
        component: the FMU instance (``FMU2Slave.component``).
        t0, h, n_steps: step k goes from ``t0 + k * h`` to ``t0 + (k + 1) * h``.
        inputs: ``(type, vr, n, table, changes)`` for "Real", "Integer" and "Boolean" (exactly one
            each): ``vr`` a ctypes array of value references, ``table`` of ``n_steps + 1`` rows, and
            ``changes`` the samples at which the block is set (None: every sample; Real only).
        gets: ``(type, vr, n, table)`` read after each step, in order, into row k + 1.
    """

    def __init__(
        self,
        lib: ctypes.CDLL,
        functions: Mapping[str, int],
        component: Any,
        t0: float,
        h: float,
        n_steps: int,
        inputs: Sequence[tuple[str, Any, int, np.ndarray, np.ndarray | None]],
        gets: Sequence[tuple[str, Any, int, np.ndarray]],
    ) -> None:
        self._lib = lib
        self._keep: list[Any] = []
        rows = n_steps + 1
        plan = _Plan()
        plan.component = component.value if isinstance(component, c_void_p) else component
        for field, name in zip(
            ("set_real", "set_integer", "set_boolean", "get_real", "get_integer", "get_boolean", "do_step"),
            FMI_FUNCTIONS,
            strict=True,
        ):
            setattr(plan, field, functions[name])
        plan.t0 = t0
        plan.h = h
        plan.n_steps = n_steps
        by_type = {entry[0]: entry for entry in inputs}
        if sorted(by_type) != ["Boolean", "Integer", "Real"] or len(inputs) != 3:
            raise ValueError("StepLoop: expected one Real, one Integer and one Boolean input block")
        type_, vr, n, table, changes = by_type["Real"]
        if changes is not None:
            raise ValueError("StepLoop: the Real inputs are set at every sample")
        plan.real_in = _table_block(type_, vr, n, table, rows, self._keep)
        for type_, field, count in (("Integer", "int", "n_int"), ("Boolean", "bool", "n_bool")):
            _, vr, n, table, changes = by_type[type_]
            setattr(plan, f"{field}_in", _table_block(type_, vr, n, table, rows, self._keep))
            address, size = _changes(np.arange(1, rows) if changes is None else changes, self._keep)
            setattr(plan, f"{field}_changes", address)
            setattr(plan, f"{count}_changes", size)
        blocks = (_Block * max(len(gets), 1))(
            *(_table_block(type_, vr, n, table, rows, self._keep) for type_, vr, n, table in gets)
        )
        self._keep.append(blocks)
        plan.gets = ctypes.cast(blocks, POINTER(_Block))
        plan.n_gets = len(gets)
        self._plan = plan
        self.n_steps = n_steps

    def _report(self, raw: _Report) -> StepReport:
        if raw.status == BAD_PLAN:
            raise ValueError("StepLoop: the C loop rejected the plan")
        return StepReport(int(raw.next_step), int(raw.status), int(raw.call), int(raw.block))

    def run(self, first_step: int = 0, end_step: int | None = None) -> StepReport:
        """Do steps ``first_step`` .. ``end_step - 1`` (default: to the end) until done, a warning or a
        failing call."""
        raw = _Report()
        end = self.n_steps if end_step is None else end_step
        self._lib.kc_step_loop(byref(self._plan), first_step, end, byref(raw))
        return self._report(raw)

    def read_sample(self, sample: int) -> StepReport:
        """Only the gets of ``sample`` (after the caller completed step ``sample - 1`` itself)."""
        raw = _Report()
        self._lib.kc_read_sample(byref(self._plan), sample, byref(raw))
        return self._report(raw)


def scale_runs(
    lib: ctypes.CDLL | None, src: np.ndarray, dst: np.ndarray, runs: np.ndarray, scales: np.ndarray
) -> None:
    """``dst[:, a:a+n] = src[:, b:b+n] * scales[a:a+n]`` for each row ``(a, b, n)`` of ``runs``, in one
    pass over the rows in C (numpy's strided slice products when ``lib`` is None); the same values.

    ``src`` and ``dst``: float64 tables with the same number of rows, C-contiguous; ``scales``: one
    per column of ``dst``. Raises ValueError when a run does not fit.
    """
    runs = np.ascontiguousarray(runs, dtype=np.uintp).reshape(-1, 3)
    if (
        src.dtype != np.float64 or dst.dtype != np.float64 or src.ndim != 2 or dst.ndim != 2
        or src.shape[0] != dst.shape[0] or not src.flags.c_contiguous or not dst.flags.c_contiguous
        or scales.shape != (dst.shape[1],) or scales.dtype != np.float64 or not scales.flags.c_contiguous
        or np.any(runs[:, 0] + runs[:, 2] > dst.shape[1]) or np.any(runs[:, 1] + runs[:, 2] > src.shape[1])
    ):
        raise ValueError(f"scale_runs: runs {runs.tolist()} do not fit {src.shape} -> {dst.shape}")
    if lib is None or src.shape[0] == 0:
        for a, b, n in runs.tolist():
            np.multiply(src[:, b : b + n], scales[a : a + n], out=dst[:, a : a + n])
        return
    lib.kc_scale_runs(src.ctypes.data, src.shape[1], dst.ctypes.data, dst.shape[1], src.shape[0],
                      runs.ctypes.data, runs.shape[0], scales.ctypes.data)


_FORMAT_CHUNK_BYTES = 1 << 22
"""Text buffer of :func:`format_rows` (rows are formatted in chunks that fit it: memory stays flat)."""


def format_rows(
    lib: ctypes.CDLL, first_column: np.ndarray | None, table: np.ndarray, separator: str = ",", row_end: str = "\n"
) -> Iterator[memoryview]:
    """Text of ``first_column[i], table[i, 0], ..., table[i, -1]`` per row (CSV by default), in chunks
    of bytes; ``first_column`` None: the table's columns alone.

    Every value is written so that ``float(text) == value`` bit for bit (``-0``, ``nan``, ``inf``,
    ``-inf`` and subnormals included; see ``numtext.c``); a value with the bits of the one above it
    is copied from the row before, not formatted again. ``first_column``: n float64 values,
    ``table``: n x m float64. Each chunk is valid until the next one is asked for.
    """
    data = np.ascontiguousarray(table, dtype=np.float64)
    first = None if first_column is None else np.ascontiguousarray(first_column, dtype=np.float64)
    if data.ndim != 2 or (first is not None and (first.ndim != 1 or data.shape[0] != first.size)):
        shape = None if first is None else first.shape
        raise ValueError(f"format_rows: n values and n x m table, got {shape} and {data.shape}")
    if len(separator) != 1 or len(row_end) != 1 or not (separator + row_end).isascii():
        raise ValueError(f"format_rows: one ASCII character each, got {separator!r} and {row_end!r}")
    rows, cols = data.shape
    per_row = (cols + (first is not None)) * int(lib.kc_numtext_max())
    if per_row == 0:
        return
    chunk = max(1, _FORMAT_CHUNK_BYTES // per_row)
    buffer = np.empty(chunk * per_row, dtype=np.uint8)
    previous = np.empty(2 * cols, dtype=np.uintp)
    view = memoryview(buffer)
    row_bytes = data.strides[0] if rows else 0
    for start in range(0, rows, chunk):
        count = min(chunk, rows - start)
        written = lib.kc_format_rows(
            None if first is None else first.ctypes.data + start * first.itemsize,
            data.ctypes.data + start * row_bytes if cols else None,
            count,
            cols,
            separator.encode(),
            row_end.encode(),
            previous.ctypes.data if cols else None,
            buffer.ctypes.data,
            buffer.size,
        )
        if written == ctypes.c_size_t(-1).value:
            raise ValueError("format_rows: the text buffer is too small")  # cannot happen: sized above
        yield view[:written]


def column_buffer(lib: ctypes.CDLL, longest: int, per_line: int) -> np.ndarray:
    """A text buffer for :func:`format_column` of columns of up to ``longest`` values."""
    per_chunk = max(1, _FORMAT_CHUNK_BYTES // int(lib.kc_numtext_max()) // per_line) * per_line
    return np.empty(max(1, min(longest, per_chunk)) * int(lib.kc_numtext_max()), dtype=np.uint8)


def format_column(
    lib: ctypes.CDLL, values: np.ndarray, per_line: int, separator: str = " ", line_end: str = "\n",
    buffer: np.ndarray | None = None,
) -> Iterator[memoryview]:
    """Text of the n float64 ``values`` (a 1-D array or a column of a table, any stride), ``per_line``
    a line separated by ``separator``, lines ended by ``line_end`` (none after the last value), in
    chunks of bytes; exact as :func:`format_rows` (a value with the bits of the one before it is
    copied). Each chunk is valid until the next one is asked for. ``buffer``: a uint8 array the text
    is made in, for a caller writing many columns (a new buffer a column costs its pages' first
    touch); None, or one too small, and the call makes its own."""
    if values.ndim != 1 or per_line < 1:
        raise ValueError(f"format_column: n values and per_line >= 1, got {values.shape} and {per_line}")
    if len(separator) != 1 or len(line_end) != 1 or not (separator + line_end).isascii():
        raise ValueError(f"format_column: one ASCII character each, got {separator!r} and {line_end!r}")
    if values.dtype != np.float64 or values.strides[0] <= 0 or values.strides[0] % values.itemsize:
        values = np.ascontiguousarray(values, dtype=np.float64)
    count = values.size
    if count == 0:
        return
    stride = values.strides[0] // values.itemsize
    per_chunk = max(1, _FORMAT_CHUNK_BYTES // int(lib.kc_numtext_max()) // per_line) * per_line
    if buffer is None or buffer.dtype != np.uint8 or buffer.ndim != 1 or buffer.size < min(count, per_chunk) * int(
            lib.kc_numtext_max()):
        buffer = column_buffer(lib, count, per_line)
    view = memoryview(buffer)
    end = line_end.encode()
    for start in range(0, count, per_chunk):
        n = min(per_chunk, count - start)
        written = lib.kc_format_column(values.ctypes.data + start * values.strides[0], n, stride, per_line,
                                       separator.encode(), end, buffer.ctypes.data, buffer.size)
        if written == ctypes.c_size_t(-1).value:
            raise ValueError("format_column: the text buffer is too small")  # cannot happen: sized above
        if start:
            yield memoryview(end)
        yield view[:written]


_COLUMNS_BUFFER_BYTES = 1 << 18
"""Text buffer of :func:`write_columns`: written when full (large writes; it stays in the cache)."""


def _strided_column(values: np.ndarray) -> np.ndarray:
    """``values`` as float64 with a positive stride of whole values (a copy only where it is not)."""
    values = np.asarray(values)
    if values.dtype != np.float64 or values.ndim != 1 or values.strides[0] <= 0 or values.strides[0] % 8:
        values = np.ascontiguousarray(values, dtype=np.float64)
    return values


def write_columns(
    lib: ctypes.CDLL, fd: int, pieces: Sequence[bytes], columns: Sequence[np.ndarray], per_line: int,
    separator: str = " ", line_end: str = "\n",
) -> None:
    """Write ``pieces[0]``, the text of ``columns[0]``, ``pieces[1]``, ..., ``pieces[-1]`` to the file
    descriptor ``fd`` (at its position; flush a Python file object first), in C: each column's n
    float64 values (1-D; a table's column is read in place) as :func:`format_column` writes them. ``len(pieces) == len(columns) + 1``.
    Raises OSError when a write fails (what was written stays)."""
    if len(pieces) != len(columns) + 1 or per_line < 1:
        raise ValueError(f"write_columns: {len(pieces)} pieces for {len(columns)} columns, per_line {per_line}")
    if len(separator) != 1 or len(line_end) != 1 or not (separator + line_end).isascii():
        raise ValueError(f"write_columns: one ASCII character each, got {separator!r} and {line_end!r}")
    data = [_strided_column(values) for values in columns]
    if any(values.ndim != 1 for values in data):
        raise ValueError(f"write_columns: 1-D columns, got {[v.shape for v in data]}")
    addresses = np.array([values.ctypes.data for values in data] or [0], dtype=np.uintp)
    counts = np.array([values.size for values in data] or [0], dtype=np.uintp)
    strides = np.array([values.strides[0] // values.itemsize if values.size else 1 for values in data] or [0],
                       dtype=np.uintp)
    ends = np.cumsum([len(piece) for piece in pieces], dtype=np.uintp)
    buffer = np.empty(max(_COLUMNS_BUFFER_BYTES, int(lib.kc_columns_buffer_min(per_line))), dtype=np.uint8)
    status = lib.kc_write_columns(fd, addresses.ctypes.data, counts.ctypes.data, strides.ctypes.data, len(data),
                                  b"".join(pieces),
                                  ends.ctypes.data, per_line, separator.encode(), line_end.encode(),
                                  buffer.ctypes.data, buffer.size)
    if status < 0:
        raise ValueError("write_columns: the text buffer is too small")  # cannot happen: sized above
    if status:
        raise OSError(status, os.strerror(status))
