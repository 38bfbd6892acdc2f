"""How the pool's worker processes start (:mod:`kcengine.run.pool`), importable without numpy or FMPy.

Workers are started by ``forkserver`` (``spawn`` where there is none), never ``fork``: FMPy loads
native libraries, which must not be copied in a forked state. The server imports the pool and the
result writers once (its preload); each worker is forked from it. :func:`start_server` starts it at
once, so that its imports run on another CPU while the caller still imports and reads its workbook
(``kcrig run --jobs``): the workers were ready ~0.55 s after start, ~0.2 s after the parent's own
imports, when the server was started only by the first worker.
"""

from __future__ import annotations

import multiprocessing
import os
from multiprocessing.context import BaseContext

__all__ = ["PRELOAD", "default_jobs", "start_server", "worker_context"]

PRELOAD = ("kcengine.run.pool", "kcengine.results.files")
"""What the forkserver imports before it forks any worker."""


def default_jobs() -> int:
    """The number of CPUs this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def worker_context() -> BaseContext:
    """The multiprocessing context of the pool's workers (``forkserver`` with :data:`PRELOAD`, else
    ``spawn``)."""
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":  # imported once in the server; each worker is forked from it
        ctx.set_forkserver_preload(list(PRELOAD))
    return ctx


def start_server() -> None:
    """Start the forkserver now (with ``spawn`` there is none: nothing to do). Returns as soon as the
    server process is started; it imports :data:`PRELOAD` meanwhile, and a worker asked for waits
    until it is ready."""
    if worker_context().get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()
