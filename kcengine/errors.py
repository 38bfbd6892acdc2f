"""Exceptions raised by kcengine.

Every error derives from :class:`KcrigError`; the specific ones also derive from the builtin they
resemble (``ValueError``, ``RuntimeError``, ``KeyError``) so generic handlers keep working. Each
keeps its fields (what was expected, what was got, where), formats them in ``__str__`` and pickles
across processes (``__reduce__`` rebuilds it from its fields).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = [
    "FMI2_STATUS_NAMES",
    "ChannelError",
    "FmuError",
    "KcrigError",
    "PlanError",
    "ScheduleError",
    "VehicleFileError",
    "WorkbookChangedError",
    "WorkbookFileError",
    "WorkbookLockedError",
]

FMI2_STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
"""Names of the fmi2Status values 0..5, indexed by status."""


def _status_name(status: int | None) -> str:
    if status is None:
        return "n/a"
    if 0 <= status < len(FMI2_STATUS_NAMES):
        return f"fmi2{FMI2_STATUS_NAMES[status]}"
    return f"illegal status {status}"


class KcrigError(Exception):
    """Base class of every error kcengine raises on purpose."""

    _fields: tuple[str, ...] = ("message",)

    def __init__(self, message: str = "") -> None:
        super().__init__(message)
        self.message = message

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        return (self.__class__, tuple(getattr(self, name) for name in self._fields))

    def __str__(self) -> str:
        return self.message


class VehicleFileError(KcrigError, ValueError):
    """A vehicle file that cannot be used.

    Fields: ``path`` (the file), ``key`` (dotted key path, or None when the problem is the file as a
    whole), ``expected`` and ``got`` (plain-text descriptions) and ``text`` (the whole message after
    the file name when it does not read "key '...': expected ..., got ..."; None otherwise). The
    wording follows the FMU's C loader: ``vehicle file '<path>': key '<key>': expected ..., got ...``.
    """

    _fields = ("path", "key", "expected", "got", "text")

    def __init__(self, path: str, key: str | None, expected: str, got: str, text: str | None = None) -> None:
        self.path = str(path)
        self.key = key
        self.expected = expected
        self.got = got
        self.text = text
        super().__init__(self._format())

    def _format(self) -> str:
        head = f"vehicle file '{self.path}': "
        if self.text:
            return head + self.text
        if self.key:
            head += f"key '{self.key}': "
        return f"{head}expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


class FmuError(KcrigError, RuntimeError):
    """An FMI call failed, or the FMU file cannot be used.

    Fields: ``function`` (FMI function or step, e.g. ``fmi2DoStep``), ``status`` (fmi2Status as an
    int, None when no FMI call was involved), ``time`` (simulation time in s, None if not known),
    ``messages`` (the lines the FMU logged for this call, oldest first) and ``detail`` (extra text).
    """

    _fields = ("function", "status", "time", "messages", "detail")

    def __init__(
        self,
        function: str,
        status: int | None = None,
        time: float | None = None,
        messages: Sequence[str] = (),
        detail: str = "",
    ) -> None:
        self.function = function
        self.status = status
        self.time = time
        self.messages = tuple(messages)
        self.detail = detail
        super().__init__(self._format())

    @property
    def status_name(self) -> str:
        """The status as text (``fmi2Error``), ``n/a`` if no status."""
        return _status_name(self.status)

    def _format(self) -> str:
        text = f"{self.function} failed"
        if self.status is not None:
            text += f" with status {self.status_name}"
        if self.time is not None:
            text += f" at t = {self.time:.6g} s"
        if self.detail:
            text += f": {self.detail}"
        if self.messages:
            text += "\nFMU log:\n" + "\n".join(f"  {line}" for line in self.messages)
        return text

    def __str__(self) -> str:
        return self._format()


class ScheduleError(KcrigError, ValueError):
    """A schedule that cannot be run.

    Fields: ``name`` (the schedule field or FMU input concerned), ``expected`` and ``got``.
    """

    _fields = ("name", "expected", "got")

    def __init__(self, name: str, expected: str, got: str) -> None:
        self.name = name
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        return f"schedule '{self.name}': expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


class ChannelError(KcrigError, KeyError):
    """An unknown channel (number, name, rig-style name or FMU variable).

    Fields: ``query`` (what was asked for) and ``close_matches`` (suggestions, best first).
    """

    _fields = ("query", "close_matches")

    def __init__(self, query: object, close_matches: Sequence[str] = ()) -> None:
        self.query = query
        self.close_matches = tuple(close_matches)
        super().__init__(self._format())

    def _format(self) -> str:
        text = f"unknown channel {self.query!r}"
        if self.close_matches:
            text += "; close matches: " + ", ".join(self.close_matches)
        else:
            text += "; see kcengine.channel_table() or 'kcrig channels'"
        return text

    def __str__(self) -> str:
        return self._format()


class PlanError(KcrigError, ValueError):
    """A write-back plan (:mod:`kcengine.writeback.plan`) that an adapter cannot render.

    Fields: ``sheet`` (the sheet the item belongs to), ``item`` (what is wrong in it, e.g.
    ``chart 'Toe' series 'FL'``), ``expected`` and ``got``.
    """

    _fields = ("sheet", "item", "expected", "got")

    def __init__(self, sheet: str, item: str, expected: str, got: str) -> None:
        self.sheet = sheet
        self.item = item
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        return f"sheet '{self.sheet}': {self.item}: expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()


class WorkbookLockedError(KcrigError, PermissionError):
    """A workbook that cannot be written now: open in Excel (its owner file ``~$<name>`` is beside it) or
    not writable (the file or its folder refuses it).

    Fields: ``path`` (the workbook that was to be written) and ``reason`` (what was found). Nothing has
    been written when this is raised; the write-back flow then writes the results to a copy.
    """

    _fields = ("path", "reason")

    def __init__(self, path: str, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(self._format())

    def _format(self) -> str:
        return (f"workbook '{self.path}' cannot be written: {self.reason}; close it in Excel (or make it "
                "writable) and run again, or write the results into another file")

    def __str__(self) -> str:
        return self._format()


class WorkbookChangedError(KcrigError):
    """A workbook saved by someone else while a write-back ran on it: its rows may have moved, and the
    run's status and result cells are by row, so nothing was written (the result files stay as the
    book names them). Field: ``path``."""

    _fields = ("path",)

    def __init__(self, path: str) -> None:
        self.path = str(path)
        super().__init__(self._format())

    def _format(self) -> str:
        return (f"workbook '{self.path}' was saved by someone else while kcrig ran on it (its test rows may have "
                "moved); nothing was written into it: run again")

    def __str__(self) -> str:
        return self._format()


class WorkbookFileError(KcrigError, ValueError):
    """A workbook file that cannot be read or written as an .xlsx package, or an update it cannot take.

    Fields: ``path`` (the workbook), ``where`` (the sheet, cell or part concerned; '' for the file as a
    whole), ``expected`` and ``got``.
    """

    _fields = ("path", "where", "expected", "got")

    def __init__(self, path: str, where: str, expected: str, got: str) -> None:
        self.path = str(path)
        self.where = where
        self.expected = expected
        self.got = got
        super().__init__(self._format())

    def _format(self) -> str:
        where = f" {self.where}:" if self.where else ":"
        return f"workbook '{self.path}'{where} expected {self.expected}, got {self.got}"

    def __str__(self) -> str:
        return self._format()
