"""Fast per-step I/O over FMPy's ``FMU2Slave`` and capture of the FMU's log.

FMPy's ``getReal``/``setReal`` build ctypes arrays and Python lists on every call. Here each block
of variables gets its value-reference array once and its values live in numpy memory passed to
``fmu.fmi2SetReal(fmu.component, vr, n, values)`` (and the Integer/Boolean/String variants)
directly; a run can even point the call at a row of a preallocated input or output table, so a
step costs a handful of C calls and no Python lists.

FMPy raises ``FMICallException`` for a status worse than warning; :func:`fmi_call` turns it into
:class:`~kcengine.errors.FmuError` carrying the function, status, time and the lines the FMU
logged during the call (captured by :class:`FmuLog`).

Log routing: each FMU instance gets its own ``fmi2CallbackFunctions`` whose logger is a ctypes
callback bound to that instance's :class:`FmuLog` (:func:`make_callbacks`). Nothing is shared between
instances or set for the whole process, so two rigs in one process, in one thread or several, and any
other FMPy user beside them (which routes its FMUs through FMPy's process-wide native logger proxy)
each keep their own messages. FMPy's proxy is not used: it forwards every instance's messages to the
one Python logger registered last. It exists to format variadic arguments, which kcrig's FMU never
passes: its shim formats each message itself and hands it over as the format string with every
``%`` doubled and no arguments, so undoing the doubling gives the message exactly as written.
"""

from __future__ import annotations

import ctypes
import itertools
import logging
import threading
from collections import deque
from collections.abc import Callable, Sequence
from ctypes import POINTER, c_char_p, c_double, c_int, c_uint
from typing import Any

import numpy as np
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .errors import FMI2_STATUS_NAMES, FmuError

__all__ = [
    "FmuLog",
    "StringBlock",
    "ValueBlock",
    "fmi_call",
    "make_callbacks",
    "row_pointer",
]

_log = logging.getLogger("kcengine.fmu")

P_DOUBLE = POINTER(c_double)
P_INT = POINTER(c_int)

_CTYPE = {
    "Real": (c_double, np.float64, P_DOUBLE),
    "Integer": (c_int, np.int32, P_INT),
    "Boolean": (c_int, np.int32, P_INT),
}


class FmuLog:
    """Lines logged by one FMU instance: a bounded history plus a running count.

    Every line is kept (up to ``maxlen``, oldest dropped); lines with status warning or worse are
    also sent to the ``kcengine.fmu`` Python logger, and all lines when ``forward`` is true.
    """

    def __init__(self, forward: bool = False, maxlen: int = 2000) -> None:
        self.forward = forward
        self.lines: deque[str] = deque(maxlen=maxlen)
        self.count = 0
        self._lock = threading.Lock()

    def __call__(self, instance_name: str, status: int, category: str, message: str) -> None:
        label = FMI2_STATUS_NAMES[status] if 0 <= status < len(FMI2_STATUS_NAMES) else str(status)
        line = f"[{label}] {category}: {message}" if category else f"[{label}] {message}"
        with self._lock:
            self.lines.append(line)
            self.count += 1
        if status >= 1 or self.forward:
            level = logging.INFO if status == 0 else (logging.WARNING if status <= 2 else logging.ERROR)
            _log.log(level, "%s: %s", instance_name, line)

    def mark(self) -> int:
        """A position in the log; :meth:`since` returns the lines logged after it."""
        return self.count

    def since(self, mark: int) -> list[str]:
        """Lines logged after ``mark`` (as many as the history still holds)."""
        with self._lock:
            n = min(self.count - mark, len(self.lines))
            return list(itertools.islice(self.lines, len(self.lines) - n, None)) if n > 0 else []

    def tail(self, n: int = 20) -> list[str]:
        """The last ``n`` lines."""
        with self._lock:
            return list(self.lines)[-n:]


def _decode(value: bytes | None) -> str:
    return value.decode("utf-8", "replace") if value else ""


_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)  # stateless C functions: one pair serves all
_FREE = fmi2CallbackFreeMemoryTYPE(free)


def make_callbacks(log: FmuLog) -> fmi2CallbackFunctions:
    """Callbacks for ``fmi2Instantiate`` that send this instance's messages to ``log``, and only its.

    Keep the returned struct while the instance lives: it holds the ctypes logger callback (ctypes
    keeps a reference to an object assigned to a field), which must outlive every call of the FMU.
    The message arrives as kcrig's shim wrote it (module docstring): ``%%`` stands for ``%``.
    """

    def receive(env: Any, instance_name: bytes, status: int, category: bytes, message: bytes) -> None:
        try:
            log(_decode(instance_name), int(status), _decode(category), _decode(message).replace("%%", "%"))
        except Exception:  # noqa: BLE001 -- a logger callback must never raise into C
            _log.exception("kcengine FMU logger failed")

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(receive)
    callbacks.allocateMemory = _ALLOCATE
    callbacks.freeMemory = _FREE
    callbacks.componentEnvironment = None
    return callbacks


def fmi_call(
    log: FmuLog | None,
    function: str,
    call: Callable[..., Any],
    *args: Any,
    time: float | None = None,
    detail: str = "",
) -> Any:
    """Call an FMI function; on a status worse than warning raise :class:`FmuError` with the log."""
    mark = log.mark() if log is not None else 0
    try:
        return call(*args)
    except FMICallException as exc:
        messages = log.since(mark) if log is not None else []
        if not messages and log is not None:
            messages = log.tail(10)
        raise FmuError(function, exc.status, time, messages, detail) from None


def raw_function(fmu: FMU2Slave, name: str) -> Callable[..., int]:
    """The bare ctypes function behind FMPy's wrapper ``fmu.<name>``, returning the FMI status.

    FMPy's wrapper adds two Python call levels and a dictionary look-up per call; in the per-step
    loop that is a fifth of the floor cost, so the loop calls the C function directly and checks
    the status itself (:func:`check_status`). Falls back to the wrapper (which raises by itself and
    returns the status) when this FMPy version keeps its functions elsewhere.
    """
    functions = getattr(fmu, "_functions", None)
    if name in vars(fmu):  # a replacement set on the instance (a wrapper or test double) wins
        return getattr(fmu, name)
    if isinstance(functions, dict) and name in functions:
        return functions[name]
    return getattr(fmu, name)


def _address_function(fmu: FMU2Slave, name: str) -> Callable[..., int]:
    """A second ctypes handle on fmi2Get/Set<Type> whose value array is a plain address.

    The per-step loop passes rows of preallocated numpy tables; taking the address as an integer
    avoids building a ctypes pointer object for every row (about a microsecond each).
    """
    fn = fmu.dll[name]
    fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(c_uint), ctypes.c_size_t, ctypes.c_void_p]
    fn.restype = ctypes.c_int
    return fn


def check_status(function: str, status: int) -> None:
    """Raise FMPy's exception for a status worse than fmi2Warning, as its wrapper would."""
    if status > 1:
        raise FMICallException(function=function, status=status)


def row_pointer(base: int, row_bytes: int, k: int, ptype: Any) -> Any:
    """Pointer to row ``k`` of a C-contiguous array whose data starts at address ``base``."""
    return ctypes.cast(base + k * row_bytes, ptype)


class ValueBlock:
    """A fixed set of Real, Integer or Boolean variables read or written with one FMI call.

    ``values`` is a numpy array (float64 for Real, int32 for Integer/Boolean) whose memory is
    passed to the FMU. :meth:`set_ptr`/:meth:`get_ptr` take a pointer to other memory of the same
    layout (e.g. a row of a table; see :func:`row_pointer`).
    """

    def __init__(self, fmu: FMU2Slave, type_: str, value_references: Sequence[int]) -> None:
        if type_ not in _CTYPE:
            raise ValueError(f"ValueBlock: unsupported type {type_!r}")
        _, dtype, ptype = _CTYPE[type_]
        self.type = type_
        self.fmu = fmu
        self.n = len(value_references)
        self.vr = (c_uint * max(self.n, 1))(*value_references)
        self.values = np.zeros(max(self.n, 1), dtype=dtype)[: self.n]
        self.ptype = ptype
        self.dtype = dtype
        self._ptr = self.values.ctypes.data_as(ptype) if self.n else None
        self.set_name = f"fmi2Set{type_}"
        self.get_name = f"fmi2Get{type_}"
        self._set = raw_function(fmu, self.set_name)
        self._get = raw_function(fmu, self.get_name)
        self._set_addr = _address_function(fmu, self.set_name)
        self._get_addr = _address_function(fmu, self.get_name)

    def set(self) -> None:
        """Write ``values`` to the FMU (raises FMICallException on error; wrap with :func:`fmi_call`)."""
        if self.n:
            check_status(self.set_name, self._set(self.fmu.component, self.vr, self.n, self._ptr))

    def get(self) -> np.ndarray:
        """Read the FMU's values into ``values`` and return it."""
        if self.n:
            check_status(self.get_name, self._get(self.fmu.component, self.vr, self.n, self._ptr))
        return self.values

    def set_at(self, address: int) -> None:
        """Write the values stored at a raw memory address (a row of a table) to the FMU."""
        if self.n:
            check_status(self.set_name, self._set_addr(self.fmu.component, self.vr, self.n, address))

    def get_at(self, address: int) -> None:
        """Read the FMU's values into memory at a raw address (a row of a table)."""
        if self.n:
            check_status(self.get_name, self._get_addr(self.fmu.component, self.vr, self.n, address))

    def set_ptr(self, ptr: Any) -> None:
        if self.n:
            check_status(self.set_name, self._set(self.fmu.component, self.vr, self.n, ptr))

    def get_ptr(self, ptr: Any) -> None:
        if self.n:
            check_status(self.get_name, self._get(self.fmu.component, self.vr, self.n, ptr))


class StringBlock:
    """String variables (parameters such as ``vehicle_file``), set and read by value reference."""

    def __init__(self, fmu: FMU2Slave, value_references: Sequence[int]) -> None:
        self.fmu = fmu
        self.n = len(value_references)
        self.vr = (c_uint * max(self.n, 1))(*value_references)

    def set(self, values: Sequence[str]) -> None:
        if len(values) != self.n:
            raise ValueError(f"StringBlock.set: expected {self.n} values, got {len(values)}")
        if self.n:
            buf = (c_char_p * self.n)(*(v.encode("utf-8") for v in values))
            self.fmu.fmi2SetString(self.fmu.component, self.vr, self.n, buf)

    def get(self) -> list[str]:
        if not self.n:
            return []
        buf = (c_char_p * self.n)()
        self.fmu.fmi2GetString(self.fmu.component, self.vr, self.n, buf)
        return [_decode(v) for v in buf]
