"""Independent tests in a pool of worker processes: ``kcrig run --jobs N`` and, from Python,
:func:`run_tests` (or a :class:`RigPool` kept open for several batches)::

    from kcengine.run.pool import run_tests
    from kcengine.spec import read_tests

    outcomes = run_tests(read_tests().values(), jobs=2)     # in the order given
    for o in outcomes:
        print(o.test_no, o.result.metadata["setup_reused"] if o.ok else o.message)

Each worker process opens one :class:`~kcengine.run.rig.VirtualKCTestRig` (the FMU extracted and
instantiated once, in the worker's initializer) and keeps it, with the states its rig saved after
each set-up, for every test it is given. Tests are handed out as workers finish, two per worker in
flight (:data:`_IN_FLIGHT`), preferring a test of the set-up just run, so a set-up is settled about
once per worker that needs it. A test's result does not depend on the worker, nor on whether its set-up
was reused (the saved state is the exact state), so the results equal a serial run's bit for bit;
only the metadata ``date`` and ``setup_reused`` may differ.

A test that fails (an FMU error, a bad row for this FMU, a file that cannot be written) comes back as
a :class:`TestOutcome` carrying the error and the other tests go on; an error of the pool itself
(the FMU cannot be opened, a worker died) stops the batch and is raised.

Result files (``paths``) are written by the workers: it parallelises the writing, which costs as much
as the simulation, and spares sending the result back when it is not wanted (``keep_results``). A
result that is sent back comes with its samples in a file in ``/dev/shm`` (RAM), mapped by the parent
without a copy, rather than pickled through the pool's pipe (the parent then spent ~0.3 s of CPU on
the standard suite's 212 MB); the rest of it is pickled. A foreign executor's results are pickled.

The workers run in processes started by ``forkserver`` (``spawn`` where there is none), never
``fork`` (:mod:`kcengine.run.processes`; its ``start_server`` starts them early). The executor is
any :class:`concurrent.futures.Executor` whose workers are Python processes that can import kcengine
(a Dask cluster's ``client.get_executor()``, say): a worker opens its rig lazily at its first test
when there was no initializer. With the pool's own executor, Ctrl-C reaches only the parent (the
workers ignore SIGINT); on it, or on any exception, the parent stops the workers with SIGTERM, which
unwinds the test running there (its temporary result file removed) and frees the rig (its extracted
FMU deleted).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import mmap
import os
import secrets
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    BrokenExecutor,
    Executor,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from dataclasses import dataclass
from multiprocessing import util as _mp_util
from multiprocessing.connection import Connection
from multiprocessing.queues import SimpleQueue
from pathlib import Path
from types import FrameType
from typing import NoReturn, Protocol, Self

import numpy as np

from ..errors import KcrigError
from ..plan.testplan import setup_schedule_of
from ..results.result import KCResult
from ..spec.kctest import KCTest
from ..vehicle import Vehicle, load_vehicle
from .processes import default_jobs, worker_context
from .rig import VirtualKCTestRig, run_test

__all__ = ["RigConfig", "RigPool", "TestOutcome", "default_jobs", "run_tests"]

_STOP_TIMEOUT_S = 10.0
"""How long a worker has to unwind after SIGTERM before it is killed."""

_IN_FLIGHT = 2
"""Tests handed out per worker at a time: the one it runs and the next, waiting in the pool's queue,
so that a worker never idles while the parent (woken by its last outcome, busy with the caller, or
descheduled on a loaded machine) hands out the next one: 124 empty-FMU tests on 2 workers 518 -> 419
ms (a round trip of ~1.6 ms a test spared); a set-up is then settled a little more often, as the
waiting test goes to whichever worker is free first (the suite: 19 settlings instead of 14, the
same CPU time, 3.0 s)."""


@dataclass(frozen=True)
class RigConfig:
    """What a worker opens its rig with (see :class:`~kcengine.run.rig.VirtualKCTestRig`); plain data,
    so that it pickles. ``parameters`` as sorted (name, value) pairs."""

    fmu_path: str | None = None
    vehicle: str | None = None
    parameters: tuple[tuple[str, float | int | bool], ...] = ()
    max_substeps: int = 16

    @classmethod
    def make(
        cls,
        fmu_path: str | os.PathLike[str] | None = None,
        vehicle: str | os.PathLike[str] | Vehicle | None = None,
        parameters: Mapping[str, float | int | bool] | None = None,
        max_substeps: int = 16,
    ) -> RigConfig:
        """A config with the vehicle checked here (:func:`~kcengine.vehicle.load_vehicle`), once,
        rather than in every worker."""
        if vehicle is not None and not isinstance(vehicle, Vehicle):
            vehicle = load_vehicle(vehicle)
        return cls(
            None if fmu_path is None else str(fmu_path),
            None if vehicle is None else str(vehicle.path),
            tuple(sorted((parameters or {}).items())),
            int(max_substeps),
        )

    def open(self) -> VirtualKCTestRig:
        """A rig with this config."""
        return VirtualKCTestRig(
            self.fmu_path, vehicle=self.vehicle, parameters=dict(self.parameters), max_substeps=self.max_substeps
        )


@dataclass(frozen=True)
class TestOutcome:
    """One test of a batch: its result (when kept) and file, or the error it failed with.

    ``index``: its position in the tests given; ``samples``: samples recorded (0 when it failed);
    ``path``: the result file written (None if none); ``worker``: the process id that ran it.
    """

    __test__ = False  # not a pytest test class

    index: int
    test_no: str
    name: str
    samples: int = 0
    path: Path | None = None
    result: KCResult | None = None
    setup_reused: bool = False
    error: BaseException | None = None
    worker: int = 0
    extra: object = None
    """What the ``save`` job of :meth:`RigPool.run` gave beside the file (None without one)."""

    @property
    def ok(self) -> bool:
        """Whether the test ran (and its file, if any, was written)."""
        return self.error is None

    @property
    def message(self) -> str:
        """The error's message ('' when the test ran)."""
        if self.error is None:
            return ""
        if isinstance(self.error, OSError) and self.error.filename is not None and self.error.strerror:
            return f"{self.error.filename}: {self.error.strerror}"
        return str(self.error)


# ---------------------------------------------------------------------------------------------- worker side
_RIGS: dict[RigConfig, VirtualKCTestRig] = {}  # the rigs of this worker process, by config
_BUSY = False  # a test is running in this worker (SIGTERM then unwinds it instead of exiting)


class SaveJob(Protocol):
    """What a worker calls to write a test's result file (and more) instead of saving it itself."""

    def write(self, result: KCResult, test: KCTest, path: Path | None, index: int) -> tuple[Path | None, object]:
        ...


class _Stopped(BaseException):
    """Raised in a worker by SIGTERM while a test runs: unwinds it like Ctrl-C does a serial run."""


class _Capture(logging.Handler):
    """Keeps the records of kcengine's loggers in a worker (FMU warnings), to be logged again in the
    parent, where the application's handlers are."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[tuple[str, int, str]] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append((record.name, record.levelno, record.getMessage()))


_CAPTURE = _Capture()


def _close_rigs() -> None:
    """Free this worker's rigs (their extracted FMUs deleted), not to be cut short by a SIGTERM (the
    pool's own shutdown sends them to every worker when one ends)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        _quiet_alarm()
    while _RIGS:
        _, rig = _RIGS.popitem()
        with contextlib.suppress(Exception):
            rig.close()


def _quiet_alarm() -> None:
    """No more alarms of a stop deferred while a result was sent: one firing in the middle of a clean-up
    (an unwinding test, the rigs' closing) would stop the process from its handler, the clean-up cut short
    (an extracted FMU half removed)."""
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, signal.SIG_IGN)


def _exit_worker() -> NoReturn:
    _close_rigs()
    os._exit(0)


_SENDING = frozenset(f.__code__ for f in (SimpleQueue.put, Connection.send_bytes, Connection._send_bytes,
                                          Connection._send))
"""The functions a worker is in while it sends a result to the parent (header, then payload)."""

_RESEND_CHECK_S = 0.005
"""How often a worker stopped while sending a result looks again whether it is done (a repeating alarm:
one that fires just before the worker blocks again, in a read or a sleep, does not wake it; the next does)."""

_SEND_GRACE_S = 2.0
"""How long a stopped worker waits for its result to be out: longer, and the parent no longer reads (its
pool broke when another worker ended), so ending half-way hangs nobody."""

_STOP_DEFERRED: list[float] = []  # when the stop was first deferred in this worker (monotonic s)


def _sending(frame: FrameType | None) -> bool:
    """Whether the interrupted code is sending something to the parent (a frame of :data:`_SENDING`)."""
    while frame is not None:
        if frame.f_code in _SENDING:
            return True
        frame = frame.f_back
    return False


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    if _BUSY:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not cut the unwinding short
        _quiet_alarm()
        raise _Stopped  # caught where the task began, which then ends the process (_exit_worker)
    if _sending(frame):
        # Ending half-way through a result would leave the parent's reader waiting for the rest for
        # ever (the pipe stays open: the parent holds its write end too), and the parent's exit with
        # it: the stop waits until the result is out (an alarm looks again), for a while.
        if not _STOP_DEFERRED:
            _STOP_DEFERRED.append(time.monotonic())
        if time.monotonic() - _STOP_DEFERRED[0] < _SEND_GRACE_S:
            signal.signal(signal.SIGALRM, _on_sigterm)
            signal.setitimer(signal.ITIMER_REAL, _RESEND_CHECK_S, _RESEND_CHECK_S)
            return
    _exit_worker()  # idle, waiting for work: nothing to unwind


def _rig(config: RigConfig) -> VirtualKCTestRig:
    global _BUSY
    rig = _RIGS.get(config)
    if rig is None:
        if not _RIGS:  # the first in this process: closed when the process ends
            _mp_util.Finalize(None, _close_rigs, exitpriority=10)
            logging.getLogger("kcengine").addHandler(_CAPTURE)
        busy, _BUSY = _BUSY, True  # SIGTERM now unwinds the opening, which removes the extracted FMU
        try:
            rig = _RIGS[config] = config.open()
        finally:
            _BUSY = busy
    return rig


def _init_worker(config: RigConfig, text_cpus: int = 1) -> None:
    """Initializer of the pool's own processes: Ctrl-C is the parent's to handle; open the rig now,
    while the parent is still reading the workbook (an error is raised again by the first test).
    ``text_cpus``: the CPUs a result file's text may use here (one when the pool has a process per CPU:
    :mod:`kcengine.native.text_on_two_cpus`)."""
    from ..native import text_on_two_cpus

    text_on_two_cpus.set_text_cpus(text_cpus)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        _rig(config)
    except _Stopped:
        _exit_worker()
    except Exception:  # noqa: BLE001, S110 -- raised again, with its message, by the first test
        pass


def _warm(config: RigConfig) -> int:
    """Nothing but the start of a worker (and its rig)."""
    try:
        _rig(config)
    except _Stopped:
        _exit_worker()
    return os.getpid()


_SHARED = Path("/dev/shm")
"""Where a worker leaves a result's samples for the parent (a RAM file system), when it exists."""


@dataclass(frozen=True)
class _Shipped:
    """A result sent back with its samples in a file of :data:`_SHARED` (``path``, float64, ``shape``)
    and everything else pickled (``args``: its constructor's, the samples left out). The parent maps
    the file (no copy) and removes its name at once. Pickling the samples instead cost the parent
    ~1.5 ms of CPU a MB: 0.3 s for the standard suite's 212 MB."""

    cls: type
    args: tuple
    path: str
    shape: tuple[int, int]

    def receive(self) -> KCResult:
        """The result, its samples mapped from the file (read-only); the file's name is removed."""
        try:
            with open(self.path, "rb") as f:
                size = os.fstat(f.fileno()).st_size
                mapped = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) if size else b""
        finally:
            with contextlib.suppress(OSError):
                os.unlink(self.path)
        data = np.frombuffer(mapped, dtype=np.float64).reshape(self.shape)
        return self.cls(self.args[0], data, *self.args[2:])


def _ship(result: KCResult, prefix: str | None) -> KCResult | _Shipped:
    """``result`` as it goes back to the parent: its samples in a file named ``prefix...`` in
    :data:`_SHARED` when a prefix is given (the pool's own processes, on this machine), else whole;
    whole too when that file cannot be written (/dev/shm full): the transport never fails a test."""
    if prefix is None:
        return result
    cls, args = result.__reduce__()
    try:
        fd, name = tempfile.mkstemp(prefix=prefix, dir=_SHARED)
    except OSError:
        return result
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(memoryview(np.ascontiguousarray(result.data)).cast("B"))
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(name)
        if isinstance(exc, OSError):
            return result
        raise
    return _Shipped(cls, (args[0], None, *args[2:]), name, tuple(result.data.shape))


def _run_one(
    config: RigConfig, index: int, test: KCTest, path: str | None, keep_result: bool, shared: str | None = None,
    save: SaveJob | None = None, vehicle: Vehicle | None = None,
) -> tuple[TestOutcome, list[tuple[str, int, str]]]:
    """Run one test in a worker; (its outcome, the log records it made). ``shared``: the prefix of the
    files its result's samples go back in (:func:`_ship`; None: pickled); ``save``: see :meth:`RigPool.run`;
    ``vehicle``: this test's car instead of the pool's (a variant; checked in the parent)."""
    global _BUSY
    try:
        rig = _rig(config)  # an error here is the pool's, not the test's: raised in the parent
    except _Stopped:
        _exit_worker()
    _CAPTURE.records = []
    pool_vehicle = rig.vehicle
    try:
        _BUSY = True
        if vehicle is not None:
            rig.vehicle = vehicle
        result = run_test(rig, test)
        written, extra = None, None
        if save is not None:
            written, extra = save.write(result, test, None if path is None else Path(path), index)
        elif path is not None:
            from ..results import files

            written = files.save(result, path)
        outcome = TestOutcome(
            index, test.test_no, test.name, len(result.time), written, _ship(result, shared) if keep_result else None,
            bool(result.metadata.get("setup_reused")), None, os.getpid(), extra,
        )
    except (KcrigError, OSError) as exc:
        outcome = TestOutcome(index, test.test_no, test.name, error=exc, worker=os.getpid())
    except _Stopped:  # unwound: its temporary result file is gone; the rig goes with the process
        _exit_worker()
    finally:
        _BUSY = False
        rig.vehicle = pool_vehicle
    return outcome, _CAPTURE.records


# ---------------------------------------------------------------------------------------------- parent side
def _setup_group(test: KCTest) -> str:
    """What tells tests with the same set-up apart: the test's set-up alone, less its name. (A hint
    for handing out the tests; the rig decides reuse on the inputs it actually gets.)"""
    record = setup_schedule_of(test).to_record()
    record.pop("name", None)
    return json.dumps(record, sort_keys=True)


def _cost(test: KCTest) -> float:
    """Samples the test will record, roughly (its excitation and hold; the set-up is alike for all)."""
    return (test.cycles * test.cycle_time + test.hold_duration) * test.rate


class _Dispatch:
    """Which test to give a free worker: one of the set-up it ran last if any is left, else one of a
    set-up no busy worker has, else one of the set-up with the most work left; within a set-up the
    longest first, so that the short ones fill the end."""

    def __init__(self, tests: Sequence[KCTest]) -> None:
        self._groups: dict[str, list[int]] = {}
        for i in sorted(range(len(tests)), key=lambda i: _cost(tests[i])):  # longest last: popped first
            self._groups.setdefault(_setup_group(tests[i]), []).append(i)
        self._group_of = {i: g for g, members in self._groups.items() for i in members}
        self._cost = [_cost(t) for t in tests]
        self._busy: dict[str, int] = {}  # set-up -> tests of it being run

    def next(self, last: int | None) -> int | None:
        """The index of the next test for a worker whose last test was ``last`` (None: a new worker)."""
        if last is not None:
            group = self._group_of[last]
            self._busy[group] -= 1
            if self._groups.get(group):
                return self._take(group)
        left = [g for g, members in self._groups.items() if members]
        if not left:
            return None
        idle = [g for g in left if not self._busy.get(g)]

        def work(g: str) -> float:
            return sum(self._cost[i] for i in self._groups[g])

        return self._take(max(idle or left, key=work))

    def _take(self, group: str) -> int:
        self._busy[group] = self._busy.get(group, 0) + 1
        return self._groups[group].pop()


class RigPool:
    """Worker processes with a rig each, for batches of independent tests (:meth:`run`).

    Args:
        jobs: worker processes (default: the CPUs available, :func:`default_jobs`).
        fmu_path, vehicle, parameters, max_substeps: the rig of every worker (as
            :class:`~kcengine.run.rig.VirtualKCTestRig` takes them).
        executor: run on this executor instead of the pool's own processes (e.g. a Dask client's
            ``get_executor()``); ``jobs`` then says how many tests are handed out at a time. The pool
            does not shut it down.

    The workers start at once, so that they load the FMU while the caller still reads its tests.
    Use as a context manager (or call :meth:`close`).
    """

    def __init__(
        self,
        jobs: int | None = None,
        fmu_path: str | os.PathLike[str] | None = None,
        vehicle: str | os.PathLike[str] | Vehicle | None = None,
        parameters: Mapping[str, float | int | bool] | None = None,
        max_substeps: int = 16,
        executor: Executor | None = None,
    ) -> None:
        jobs = default_jobs() if jobs is None else jobs
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise KcrigError(f"jobs: expected a whole number of worker processes >= 1, got {jobs!r}")
        if isinstance(executor, ThreadPoolExecutor):  # the workers' rigs are per process
            raise KcrigError("executor: expected one of worker processes, got a ThreadPoolExecutor")
        self.jobs = jobs
        self.config = RigConfig.make(fmu_path, vehicle, parameters, max_substeps)
        self._own = executor is None
        self._executor: Executor = executor or ProcessPoolExecutor(
            jobs, mp_context=worker_context(), initializer=_init_worker,
            initargs=(self.config, max(1, default_jobs() // jobs))
        )
        self._closed = False
        # the files results come back in (own processes only: a foreign executor's may be elsewhere)
        self._shared = (f"kcrig-{os.getpid()}-{secrets.token_hex(4)}-"
                        if self._own and _SHARED.is_dir() and os.access(_SHARED, os.W_OK) else None)
        self._starter: threading.Thread | None = None
        if self._own:
            # Processes start on demand, one per task submitted while none is idle, and each start
            # waits for the forkserver to be ready: started from a thread, so that the caller goes on
            # (reads its tests) meanwhile.
            self._starter = threading.Thread(target=self._start_workers, name="kcrig-pool-start", daemon=True)
            self._starter.start()

    def _start_workers(self) -> None:
        with contextlib.suppress(Exception):  # a pool that cannot start fails at its first test
            for _ in range(self.jobs):
                self._executor.submit(_warm, self.config)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(stop=exc_type is not None)

    def close(self, stop: bool = False) -> None:
        """Shut the workers down (idempotent): after their current test, or with ``stop`` at once
        (SIGTERM: a running test unwinds, its temporary files removed). Returns when they are gone."""
        if self._closed:
            return
        self._closed = True
        if not self._own:
            return
        try:
            self._stop_workers(stop)
        finally:
            if self._shared is not None:  # results of tests stopped or never received
                for leftover in _SHARED.glob(f"{self._shared}*"):
                    with contextlib.suppress(OSError):
                        leftover.unlink()

    def _stop_workers(self, stop: bool) -> None:
        """:meth:`close` of the pool's own processes."""
        if self._starter is not None:
            self._starter.join()  # every process started, so that every one is stopped
        executor = self._executor
        assert isinstance(executor, ProcessPoolExecutor)
        processes = list((getattr(executor, "_processes", None) or {}).values())
        # a first shutdown(wait=False) forgets the executor's reader thread: joined here, so that the
        # pool is gone when close returns (and no thread of it is left for the interpreter's exit)
        reader = getattr(executor, "_executor_manager_thread", None)
        in_main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main else None  # a 2nd Ctrl-C: no half clean-up
        try:
            executor.shutdown(wait=not stop, cancel_futures=True)
            if stop:
                for process in processes:
                    with contextlib.suppress(Exception):
                        process.terminate()
            for process in processes:
                process.join(_STOP_TIMEOUT_S)
                if process.is_alive():
                    process.kill()
                    process.join()
            if stop:
                executor.shutdown(wait=True)
            if reader is not None:
                reader.join(_STOP_TIMEOUT_S)
        finally:
            if in_main:
                signal.signal(signal.SIGINT, previous)

    def run(
        self,
        tests: Iterable[KCTest],
        paths: Sequence[str | os.PathLike[str] | None] | None = None,
        keep_results: bool = True,
        save: SaveJob | None = None,
        vehicles: Sequence[Vehicle | None] | None = None,
    ) -> Iterator[TestOutcome]:
        """Run ``tests``, yielding each :class:`TestOutcome` as it finishes (completion order; its
        ``index`` is its place in ``tests``). ``paths``: where each test's result file is written by
        its worker (the format by the suffix, as :func:`kcengine.results.files.save`; None: no file).
        ``keep_results=False`` leaves ``result`` None (only the file is wanted), saving its transfer.
        ``save``: a picklable job whose ``write(result, test, path, index)`` the worker calls instead of
        saving the file itself; it returns (the file written, something more: the outcome's ``extra``).

        An error of the pool (a worker that cannot open the FMU, or died) stops the batch and is raised;
        so is an interruption (the workers are stopped first).
        """
        if self._closed:
            raise KcrigError("RigPool.run: the pool is closed")
        tests = list(tests)
        if paths is not None and len(paths) != len(tests):
            raise KcrigError(f"RigPool.run: expected {len(tests)} paths, one per test, got {len(paths)}")
        if vehicles is not None and len(vehicles) != len(tests):
            raise KcrigError(f"RigPool.run: expected {len(tests)} vehicles, one per test, got {len(vehicles)}")
        dispatch = _Dispatch(tests)
        running: dict[Future, int] = {}

        def submit(index: int | None) -> None:
            if index is not None:
                path = None if paths is None or paths[index] is None else str(paths[index])
                future = self._executor.submit(
                    _run_one, self.config, index, tests[index], path, keep_results, self._shared, save,
                    None if vehicles is None else vehicles[index],
                )
                running[future] = index

        try:
            for _ in range(min(self.jobs * _IN_FLIGHT, len(tests))):
                submit(dispatch.next(None))
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    index = running.pop(future)
                    outcome, records = future.result()
                    if isinstance(outcome.result, _Shipped):
                        outcome = dataclasses.replace(outcome, result=outcome.result.receive())
                    submit(dispatch.next(index))  # before the caller's work on the outcome
                    for name, level, message in records:
                        logging.getLogger(name).log(level, "%s", message)
                    yield outcome
        except BrokenExecutor as exc:  # a worker died (killed, out of memory): the batch stops, one message
            self.close(stop=True)
            raise KcrigError(
                f"a worker process ended abruptly ({exc}); the tests not yet finished were not run"
            ) from None
        except BaseException:
            self.close(stop=True)
            raise


def run_tests(
    tests: Iterable[KCTest],
    jobs: int | None = None,
    *,
    fmu_path: str | os.PathLike[str] | None = None,
    vehicle: str | os.PathLike[str] | Vehicle | None = None,
    parameters: Mapping[str, float | int | bool] | None = None,
    max_substeps: int = 16,
    paths: Sequence[str | os.PathLike[str] | None] | None = None,
    keep_results: bool = True,
    progress: Callable[[TestOutcome, int, int], object] | None = None,
    executor: Executor | None = None,
    save: SaveJob | None = None,
    vehicles: Sequence[Vehicle | None] | None = None,
) -> list[TestOutcome]:
    """Run independent tests in ``jobs`` worker processes (a :class:`RigPool`); the outcomes in the
    order of ``tests``. ``progress(outcome, done, total)`` is called as each test finishes. A failed
    test is an outcome with its error (``outcome.ok`` false); the others still run. ``vehicles``: a
    car per test (None: ``vehicle``), e.g. the variants of a design."""
    tests = list(tests)
    outcomes: list[TestOutcome | None] = [None] * len(tests)
    with RigPool(jobs, fmu_path, vehicle, parameters, max_substeps, executor) as pool:
        for k, outcome in enumerate(pool.run(tests, paths, keep_results, save, vehicles), 1):
            outcomes[outcome.index] = outcome
            if progress is not None:
                progress(outcome, k, len(tests))
    return [o for o in outcomes if o is not None]

