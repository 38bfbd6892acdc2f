"""A result file's number text made on two CPUs: its second half by a helper thread into an anonymous
file in memory while the caller writes the first half to the file, then appended to it.

The C number text (``numtext.c``, ~20 ns a value) is most of the time a CSV or XML result file costs,
and a file is written while the other CPU is idle (one test through the CLI, a serial run between its
tests' simulations). ctypes releases the GIL for each C call and ``os.write`` for each write, so two
Python threads make text side by side; the halves are made by the same calls as the whole (a half
begins as a new call would: its first row or value formatted in full, as it is anyway when the one
before differs), so the file is byte for byte the one a single call writes.

Used where it pays: :func:`halves_wanted` (a table of at least :data:`MIN_VALUES` values, and more than
one CPU for this process's text: :func:`set_text_cpus`, which a pool worker sets to 1 when the pool
already has a process per CPU).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from collections.abc import Callable, Iterable
from typing import BinaryIO

__all__ = ["MIN_VALUES", "halves_wanted", "set_text_cpus", "text_cpus", "write_chunks", "write_in_two_halves"]

MIN_VALUES = 200_000
"""Values a file needs before its text is split (below it a thread's start and the copy cost more
than half its text: ~4 ms)."""

_CPUS: list[int | None] = [None]


def set_text_cpus(cpus: int | None) -> None:
    """How many CPUs this process may use to make one file's text (None: those it may run on)."""
    _CPUS[0] = None if cpus is None else max(1, int(cpus))


def text_cpus() -> int:
    """The CPUs :func:`set_text_cpus` gave, else those this process may run on."""
    if _CPUS[0] is not None:
        return _CPUS[0]
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def halves_wanted(values: int) -> bool:
    """Whether a file of ``values`` numbers is worth making in two halves here."""
    return values >= MIN_VALUES and text_cpus() >= 2


def _memory_file() -> BinaryIO:
    """An anonymous file, in memory where the system has them (Linux memfd), else a temporary file."""
    if hasattr(os, "memfd_create"):
        with contextlib.suppress(OSError):
            return os.fdopen(os.memfd_create("kcrig-text", os.MFD_CLOEXEC), "w+b", buffering=0)
    return tempfile.TemporaryFile()


def _append(f: BinaryIO, part: BinaryIO, size: int) -> None:
    """``size`` bytes of ``part`` (from its start) after what ``f`` holds (``f`` flushed)."""
    out, src = f.fileno(), part.fileno()
    offset = 0
    try:
        while offset < size:  # in the kernel, no copy through Python
            sent = os.sendfile(out, src, offset, size - offset)
            if sent == 0:
                raise OSError("sendfile: no progress")
            offset += sent
        return
    except (AttributeError, OSError):
        if offset:
            raise
    part.seek(0)
    while chunk := part.read(1 << 22):
        os.write(out, chunk)


def write_in_two_halves(f: BinaryIO, first: Callable[[BinaryIO], object], second: Callable[[BinaryIO], object]
                        ) -> None:
    """``first(f)`` here and ``second(memory file)`` on a helper thread side by side; then the second's
    bytes after the first's in ``f``. An error of either is raised here (the second's after the first
    finished); ``f`` then holds a part only: the caller's file is a temporary one it removes."""
    part = _memory_file()
    failed: list[BaseException] = []

    def make_second() -> None:
        try:
            second(part)
            part.flush()
        except BaseException as exc:  # noqa: BLE001 -- raised again in the caller's thread
            failed.append(exc)

    helper = threading.Thread(target=make_second, name="kcrig-text-half", daemon=True)
    with part:
        helper.start()
        try:
            first(f)
        finally:
            helper.join()
        if failed:
            raise failed[0]
        f.flush()
        _append(f, part, part.seek(0, os.SEEK_END))


def write_chunks(f: BinaryIO, chunks: Iterable[bytes | memoryview]) -> None:
    """Every chunk into ``f`` in turn (each is valid only until the next one is made)."""
    for chunk in chunks:
        f.write(chunk)
