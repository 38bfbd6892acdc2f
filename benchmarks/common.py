"""What the benchmarks share: a figure printed with its target and the ratio, a child process timed
with its peak memory, and the time spent inside kcengine's C step loop.

The machine is shared and noisy: every figure is the best of several repeats, and the benchmarks that
compare (model against empty FMU, CSV against MAT and MDF4) alternate their candidates so that a load
on the machine hits all alike.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
FULL_FMU = ROOT / "fmu" / "build" / "VirtualKCRig.fmu"
EMPTY_FMU = ROOT / "fmu" / "build" / "VirtualKCRigEmpty.fmu"


def figure(label: str, value: float, unit: str, target: float, *, higher_is_better: bool = False,
           note: str = "") -> str:
    """One line: the figure, its target and the ratio (>= 1 meets the target either way round)."""
    ratio = value / target if higher_is_better else target / value if value > 0 else float("inf")
    sign = ">=" if higher_is_better else "<="
    verdict = "meets" if ratio >= 1.0 else "misses"
    text = f"  {label:<38}: {value:10.4g} {unit:<4} (target {sign} {target:.4g} {unit}: ratio {ratio:5.2f}, {verdict})"
    return text + (f"  {note}" if note else "")


def kcrig_command(*args: str) -> list[str]:
    """The command line of ``kcrig ARGS`` for this checkout (``python -m kcengine``, this tree first)."""
    return [sys.executable, "-m", "kcengine", *args]


def child_env() -> dict[str, str]:
    """The environment of a timed child: this tree first, and bytecode cached as in any installation
    (PYTHONDONTWRITEBYTECODE, set in some sandboxes, would recompile kcengine's ~30 modules on every
    start: ~0.08 s that no user pays)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def run_child(argv: Sequence[str]) -> tuple[float, float]:
    """Run ``argv`` to its end: (wall time in s, the child's peak resident memory in MB, ru_maxrss).

    Raises RuntimeError with the child's stderr when it fails."""
    with tempfile.TemporaryFile() as err:
        started = time.perf_counter()
        proc = subprocess.Popen(list(argv), cwd=ROOT, env=child_env(), stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - started
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            raise RuntimeError(f"{' '.join(argv)} failed ({proc.returncode}): {err.read().decode()[-2000:]}")
    return wall, usage.ru_maxrss / 1024.0  # KB on Linux


def _descendants(pid: int) -> list[int]:
    """``pid`` and every process below it (from /proc's children lists)."""
    found, todo = [], [pid]
    while todo:
        current = todo.pop()
        found.append(current)
        with contextlib.suppress(OSError):
            for task in os.listdir(f"/proc/{current}/task"):
                with open(f"/proc/{current}/task/{task}/children") as f:
                    todo.extend(int(c) for c in f.read().split())
    return found


def _memory_kb(pid: int) -> tuple[int, int]:
    """(proportional set size, peak resident size) of a process in kB; (0, 0) when it is gone (a zombie
    has neither line: StopIteration)."""
    pss = hwm = 0
    with contextlib.suppress(OSError, ValueError, StopIteration):
        with open(f"/proc/{pid}/smaps_rollup") as f:
            pss = next(int(line.split()[1]) for line in f if line.startswith("Pss:"))
        with open(f"/proc/{pid}/status") as f:
            hwm = next(int(line.split()[1]) for line in f if line.startswith("VmHWM:"))
    return pss, hwm


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far, in s (0 when it is gone)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return 0.0


@dataclass(frozen=True)
class TreeUsage:
    """What a child process and every process below it used: ``wall`` s; ``cpu`` s of CPU time, all
    processes together (sampled: a process's last interval may be missed); ``largest`` MB, the largest
    peak resident memory of any one process; ``together`` MB, the peak of their proportional set sizes
    summed (shared pages counted once)."""

    wall: float
    cpu: float
    largest: float
    together: float


def tree_usage(argv: Sequence[str], interval_s: float = 0.02, cwd: Path = ROOT,
               env: dict[str, str] | None = None) -> TreeUsage:
    """Run ``argv`` to its end, sampling its process tree from /proc (a ``--jobs`` run's workers are
    children of the forkserver, not of the CLI: ru_maxrss and the CLI's rusage do not see them)."""
    import threading

    largest = together = 0
    cpu: dict[int, float] = {}
    with tempfile.TemporaryFile() as err:
        started = time.perf_counter()
        proc = subprocess.Popen(list(argv), cwd=cwd, env=env or child_env(), stdout=subprocess.DEVNULL, stderr=err)
        done = threading.Event()

        def sample() -> None:
            nonlocal largest, together
            while not done.is_set():
                total = 0
                for pid in _descendants(proc.pid):
                    pss, hwm = _memory_kb(pid)
                    total += pss
                    largest = max(largest, hwm)
                    if pid != proc.pid:
                        cpu[pid] = max(cpu.get(pid, 0.0), _cpu_seconds(pid))
                together = max(together, total)
                done.wait(interval_s)

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - started
        done.set()
        sampler.join()
        if os.waitstatus_to_exitcode(status) != 0:
            err.seek(0)
            raise RuntimeError(f"{' '.join(argv)} failed: {err.read().decode()[-2000:]}")
    # the CLI's own time exactly (rusage), its descendants' as last sampled
    own = usage.ru_utime + usage.ru_stime
    return TreeUsage(wall, own + sum(cpu.values()), max(largest, usage.ru_maxrss) / 1024.0, together / 1024.0)


def tree_memory(argv: Sequence[str], interval_s: float = 0.02) -> tuple[float, float, float]:
    """:func:`tree_usage`'s (wall time in s, largest peak resident memory of one process in MB, peak of
    all processes together in MB)."""
    usage = tree_usage(argv, interval_s)
    return usage.wall, usage.largest, usage.together


def best_child(argv: Sequence[str], repeats: int) -> tuple[float, float]:
    """:func:`run_child` ``repeats`` times: (best wall time, largest peak memory)."""
    runs = [run_child(argv) for _ in range(repeats)]
    return min(w for w, _ in runs), max(m for _, m in runs)


class LoopClock:
    """Time spent inside the C step loop (``kcengine.native.StepLoop.run``) and the steps it did,
    so that a model's step is timed in the same C loop as the empty FMU's, without the engine's
    Python around it."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.steps = 0

    @contextlib.contextmanager
    def installed(self) -> Iterator[LoopClock]:
        from kcengine import native

        original = native.StepLoop.run
        clock = self

        def timed(loop: native.StepLoop, first_step: int = 0, end_step: int | None = None) -> native.StepReport:
            started = time.perf_counter()
            report = original(loop, first_step, end_step)
            clock.seconds += time.perf_counter() - started
            clock.steps += report.next_step - first_step
            return report

        native.StepLoop.run = timed  # type: ignore[method-assign]
        try:
            yield self
        finally:
            native.StepLoop.run = original  # type: ignore[method-assign]

    def reset(self) -> None:
        self.seconds = 0.0
        self.steps = 0
