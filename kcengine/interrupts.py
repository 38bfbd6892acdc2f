"""Ctrl-C and SIGTERM that stop a run even where Python loses their exception.

Python runs a signal's handler wherever the main thread is. Where that is code whose errors are
discarded, the handler's exception (KeyboardInterrupt, :class:`Terminated`) is lost and the run goes on:
a weakref callback or ``__del__`` (importlib's module-lock clean-up during a lazy import), a ctypes
callback, a C extension that clears an error it did not expect (seen: a Ctrl-C during ``import pandas``
lost in ``abc.register``, after which the run wrote the workbook). So the handlers :func:`install` sets
also note the signal, and the places where a run would go on or write something call :func:`check`,
which raises the noted signal's exception again. A lost Ctrl-C then stops the run at the next test, or
before the workbook is written, at worst.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

__all__ = ["Terminated", "check", "install", "restore"]


class Terminated(BaseException):
    """SIGTERM, raised where the main thread is (like KeyboardInterrupt for SIGINT), so that every
    ``with`` and ``finally`` on the way out runs; not an Exception, so no handler swallows it."""


_noted: type[BaseException] | None = None


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    global _noted
    _noted = KeyboardInterrupt
    raise KeyboardInterrupt


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    global _noted
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not cut the clean-up short
    _noted = Terminated
    raise Terminated


def _quiet_when_noted(previous: Callable[[Any], object]) -> Callable[[Any], object]:
    """A ``sys.unraisablehook``: the exception of a noted signal that Python discarded is not printed
    (its traceback would reach the user's terminal; :func:`check` raises it again); any other goes to
    ``previous``."""

    def hook(unraisable: Any) -> None:
        kind = unraisable.exc_type
        if _noted is not None and kind is not None and issubclass(kind, _noted):
            return
        previous(unraisable)

    return hook


def install() -> dict[int | str, Any] | None:
    """Set the noting handlers (in the main thread; elsewhere nothing, None returned): SIGTERM's
    always, SIGINT's only where Python's default handles it (a process started with Ctrl-C ignored,
    as a shell's background job, keeps ignoring it); and a ``sys.unraisablehook`` that does not print
    a noted signal's exception Python discarded. Returns what :func:`restore` puts back."""
    global _noted
    if threading.current_thread() is not threading.main_thread():
        return None
    _noted = None
    previous: dict[int | str, Any] = {signal.SIGTERM: signal.signal(signal.SIGTERM, _on_sigterm)}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_sigint)
    previous["unraisablehook"] = sys.unraisablehook
    sys.unraisablehook = _quiet_when_noted(sys.unraisablehook)
    return previous


def restore(previous: dict[int | str, Any] | None, keep_sigterm_ignored: bool = False) -> None:
    """Put back the handlers :func:`install` replaced, and forget a noted signal; with
    ``keep_sigterm_ignored`` SIGTERM stays ignored (the caller is about to exit after one)."""
    global _noted
    _noted = None
    for signum, handler in (previous or {}).items():
        if signum == "unraisablehook":
            sys.unraisablehook = handler
        elif signum != signal.SIGTERM or not keep_sigterm_ignored:
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)


def check() -> None:
    """Raise the exception of a Ctrl-C or SIGTERM that arrived since :func:`install` (KeyboardInterrupt
    or :class:`Terminated`), e.g. one Python lost; nothing when none did. Called between a run's tests
    and before it writes a workbook."""
    if _noted is not None:
        raise _noted()
