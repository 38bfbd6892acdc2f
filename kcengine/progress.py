"""A one-line progress display for long runs, written to a terminal (stderr) without a dependency.

::

    line = ProgressLine(sys.stderr)                      # on when the stream is a terminal
    line.start("[1/3] 4.1 Bounce")
    rig.run(test, progress=line.update)                  # called with (simulated s, total s)
    line.finish()

On a terminal the line is redrawn in place (carriage return, then erase to the end of the line) and
erased by :meth:`ProgressLine.finish`, so that what the program prints to stdout is not mixed into it.
When forced onto a stream that is not a terminal (a log file), redraws are still carriage returns
but :meth:`finish` ends the line with a newline, so the last state of each task stays readable.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["ProgressLine", "wants_progress"]

_ERASE = "\r\x1b[K"  # carriage return, erase to the end of the line (VT100, every terminal since)


def wants_progress(stream: TextIO, quiet: bool = False, force: bool = False) -> bool:
    """Whether to show progress on ``stream``: never when ``quiet``, always when ``force``, else only
    on a terminal (not when redirected into a file or a pipe)."""
    if quiet:
        return False
    if force:
        return True
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (OSError, ValueError):  # a closed or detached stream
        return False


class ProgressLine:
    """One progress line: a label, a bar, the percentage and the simulated time done / total.

    Args:
        stream: where to write (stderr for a CLI).
        enabled: None decides with :func:`wants_progress` (on for a terminal); False writes nothing.
        width: characters of the bar.
        min_interval: seconds between redraws (the callback may come far more often).
        clock: monotonic time source (for tests).
        unit: the unit of done / total, shown after them ("s": simulated seconds; "": not shown, e.g.
            when they count tests).
    """

    def __init__(
        self,
        stream: TextIO,
        enabled: bool | None = None,
        width: int = 24,
        min_interval: float = 0.1,
        clock: Callable[[], float] = time.monotonic,
        unit: str = "s",
    ) -> None:
        self.stream = stream
        self.enabled = wants_progress(stream) if enabled is None else bool(enabled)
        self.width = int(width)
        self.min_interval = float(min_interval)
        self._clock = clock
        self.unit = unit
        self._tty = wants_progress(stream)
        self._label = ""
        self._last_draw = -float("inf")
        self._shown = False  # a line is on screen and not yet finished

    def start(self, label: str, done: float = 0.0, total: float = 0.0) -> None:
        """Begin a task: show ``label`` at ``done`` of ``total`` (0 %)."""
        self._label = label
        self._last_draw = -float("inf")
        self.update(done, total)

    def update(self, done: float, total: float) -> None:
        """Progress of the current task: ``done`` of ``total`` (simulated seconds); redraw at most every
        ``min_interval`` s, and always at the end."""
        if not self.enabled:
            return
        now = self._clock()
        finished = total > 0 and done >= total
        if not finished and now - self._last_draw < self.min_interval:
            return
        self._last_draw = now
        self._draw(self.render(done, total))

    def render(self, done: float, total: float) -> str:
        """The text of the line for ``done`` of ``total`` s."""
        fraction = min(max(done / total, 0.0), 1.0) if total > 0 else 0.0
        filled = int(fraction * self.width)  # full only when done
        bar = "#" * filled + "." * (self.width - filled)
        times = f" {done:.1f}/{total:.1f} {self.unit}" if total > 0 and self.unit else ""
        return f"{self._label} [{bar}] {100 * fraction:3.0f}%{times}"

    def clear(self) -> None:
        """Make room for other output on the stream (a warning): erase the line on a terminal, end it
        elsewhere; the next update redraws."""
        if self.enabled and self._shown:
            self.stream.write(_ERASE if self._tty else "\n")
            self.stream.flush()
            self._shown = False
            self._last_draw = -float("inf")

    def finish(self) -> None:
        """End the current task: erase the line on a terminal, end it with a newline elsewhere."""
        if not (self.enabled and self._shown):
            return
        self.stream.write(_ERASE if self._tty else "\n")
        self.stream.flush()
        self._shown = False

    def _draw(self, text: str) -> None:
        if self._tty:  # a line longer than the terminal would wrap, and \r only rewinds its last row
            text = text[: max(10, shutil.get_terminal_size().columns - 1)]
        # Marked before writing: a Ctrl-C or SIGTERM raised during the write must still find the line
        # to end (finish), or the program's last message would be glued to it.
        self._shown = True
        self.stream.write((_ERASE if self._tty else "\r") + text)
        self.stream.flush()
