"""The loops pictures of a write-back, drawn in a process of their own while the flow goes on.

A picture (:func:`kcengine.writeback.charts.draw_loops`, ~80 ms of matplotlib per test, plus ~0.5 s
to import matplotlib once) is Python work that holds the GIL; drawn in the flow's process it adds to
the metrics and sheets made there while the pool's workers, done simulating, leave a core idle. So the
flow hands each test's :class:`~kcengine.writeback.charts.LoopPicture` (the few channels it draws, not
the result) to one picture process and takes the PNG when it applies that test's sheets. A picture the
process cannot give (it died, it could not start) is drawn in the flow's process instead, so a run
never loses a picture to this.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from types import TracebackType

from .charts import LoopPicture, draw_loops

__all__ = ["PictureProcess"]


def _warm() -> None:
    """Import matplotlib in the picture process before the first picture is asked for. Ctrl-C is
    the flow's to handle (it stops this process), so the process ignores it, as the pool's workers do."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.figure  # noqa: F401


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def _stop_signals_deferred() -> Iterator[None]:
    """Ctrl-C and SIGTERM noted, and raised again on leaving, while the executor starts its process.

    An interrupt inside ``ProcessPoolExecutor.submit`` between starting the process and starting the
    executor's manager thread leaves a process no shutdown reaches: it waits for work for ever, holding
    the run's stdout and stderr open, or, unpickled after the run ended, prints a traceback there.
    Deferred at the Python level, not with a signal mask: Python runs its handlers in the main thread
    whichever thread the kernel chose, so masking the main thread alone would not keep them out."""
    if threading.current_thread() is not threading.main_thread():  # handlers can only be set there
        yield
        return
    caught: list[int] = []
    previous = {s: signal.getsignal(s) for s in _STOP_SIGNALS}
    previous = {s: h for s, h in previous.items() if h is not None}  # None: a handler Python did not set
    for signum in previous:
        signal.signal(signum, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in caught:
            signal.raise_signal(signum)  # to the handler just put back: KeyboardInterrupt here, typically


class PictureProcess:
    """One process drawing loops pictures, in the order given; started at the first :meth:`submit`.
    Use as a context manager: leaving it stops the process (pictures not taken are dropped)."""

    def __init__(self) -> None:
        self._pool: ProcessPoolExecutor | None = None

    def start(self) -> None:
        """Start the process now (it imports matplotlib meanwhile); nothing when it runs already."""
        if self._pool is None:
            from ..run.processes import worker_context

            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=worker_context(), initializer=_warm)

    def submit(self, picture: LoopPicture) -> Future[bytes]:
        """Start drawing ``picture``; :meth:`png` takes it."""
        try:
            self.start()
            assert self._pool is not None
            with _stop_signals_deferred():
                return self._pool.submit(draw_loops, picture)
        except Exception as exc:  # noqa: BLE001 -- a pool that broke or could not start: png() draws it here
            failed: Future[bytes] = Future()
            failed.set_exception(exc)
            return failed

    @staticmethod
    def png(picture: LoopPicture, drawn: Future[bytes]) -> bytes:
        """The PNG drawn for ``picture``; drawn here when the process could not."""
        try:
            return drawn.result()
        except Exception:  # noqa: BLE001 -- the process broke or failed: the picture is drawn here (errors and all)
            return draw_loops(picture)

    def __enter__(self) -> PictureProcess:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._pool is not None:
            # Wait even after an error: a picture is ~60 ms, and a process left sending one (~150 kB) when
            # it ends leaves the executor's reader half-way through it, which hangs the interpreter's exit.
            self._pool.shutdown(wait=True, cancel_futures=True)
