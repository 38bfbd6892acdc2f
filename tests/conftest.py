"""Shared test helpers."""

from __future__ import annotations

import multiprocessing
import signal
import threading
import time
from pathlib import Path

import pytest


def default_sigint() -> None:
    """``preexec_fn`` of a kcrig subprocess a test sends Ctrl-C to: Ctrl-C handled as Python's default,
    whatever this run inherited (a shell or CI runner may start it with SIGINT ignored, which a child
    inherits, and Python then installs no KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def require_built(path: Path, how: str) -> Path:
    """The built artefact at path; a clear failure (never a skip) when the suite runs without it."""
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with '{how}'")
    return path


FMU_PATH = Path(__file__).resolve().parents[1] / "fmu" / "build" / "VirtualKCRig.fmu"


@pytest.fixture(scope="module")
def rig():
    """A VirtualKCTestRig on the built FMU, one per test module (a module may define its own)."""
    from kcengine import VirtualKCTestRig

    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as r:
        yield r


_LEFT_GRACE_S = 10.0
"""How long a test's worker processes and process-pool threads have to end after it."""


def _pool_threads() -> set[threading.Thread]:
    """The live reader threads of process-pool executors (concurrent.futures' manager threads)."""
    return {t for t in threading.enumerate() if type(t).__name__ == "_ExecutorManagerThread" and t.is_alive()}


@pytest.fixture(autouse=True)
def _no_pool_left_running():
    """Fails a test that leaves a process pool behind: its worker processes or its executor's reader
    thread still running after it. One left waiting for the rest of a result from a worker that ended
    half-way through sending it hung the interpreter's exit after a full run (twice) before the pool's
    stop was mended; this names the test instead."""
    threads = _pool_threads()
    children = {p.pid for p in multiprocessing.active_children()}
    yield
    deadline = time.monotonic() + _LEFT_GRACE_S
    while True:
        left_threads = _pool_threads() - threads
        left_children = [p for p in multiprocessing.active_children() if p.pid not in children]
        if not left_threads and not left_children:
            return
        if time.monotonic() > deadline:
            pytest.fail(f"the test left {len(left_children)} worker process(es) and {len(left_threads)} process-pool "
                        f"reader thread(s) running {_LEFT_GRACE_S:.0f} s after it", pytrace=False)
        time.sleep(0.05)


_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session, exitstatus):  # noqa: ANN001, ANN201 -- pytest's hook signature
    _EXIT_STATUS.append(int(exitstatus))


def pytest_unconfigure(config):  # noqa: ANN001, ANN201
    import os
    import sys

    """Leave with pytest's status once everything is reported. A process-pool executor leaked by a test
    whose worker ended half-way through sending a result (seen twice at the end of a full run: its
    manager thread waits for the rest) would otherwise hang the interpreter's exit for good; the
    results are all in by now."""
    if _EXIT_STATUS and os.environ.get("KCRIG_TEST_HARD_EXIT", "1") == "1":
        left = [t.name for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
        if left:  # what the interpreter's exit would wait for: named, so that a new leak is seen
            print(f"conftest: leaving with {len(left)} thread(s) still running: {', '.join(left)}", file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1])
