"""Progress of ``kcrig run``: the line itself, and the CLI in a subprocess (piped, forced, on a terminal)."""

from __future__ import annotations

import io
import os
import pty
import subprocess
import sys
from pathlib import Path

import pytest

from kcengine.progress import ProgressLine, wants_progress
from tests.conftest import FMU_PATH as FMU
from tests.conftest import require_built

REPO = Path(__file__).resolve().parents[1]
BUILD = ".venv/bin/python fmu/build.py"
WORKBOOK = REPO / "workbooks" / "KC_TestSpec.xlsx"
ERASE = "\r\x1b[K"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


# ---------------------------------------------------------------------------------------------- the line
def test_progress_is_shown_on_a_terminal_only_unless_forced_or_quiet():
    assert wants_progress(_Terminal()) is True
    assert wants_progress(io.StringIO()) is False
    assert wants_progress(io.StringIO(), force=True) is True
    assert wants_progress(_Terminal(), quiet=True) is False
    line = ProgressLine(io.StringIO())
    line.start("x")
    line.update(1.0, 2.0)
    line.finish()
    assert line.stream.getvalue() == ""


def test_the_line_shows_label_bar_percentage_and_simulated_time():
    line = ProgressLine(io.StringIO(), enabled=True, width=8)
    line.start("[1/2] 4.1 Bounce")
    assert line.render(15.0, 60.0) == "[1/2] 4.1 Bounce [##......]  25% 15.0/60.0 s"
    assert line.render(59.0, 60.0).endswith("[#######.]  98% 59.0/60.0 s")  # full only when done
    assert line.render(60.0, 60.0).endswith("[########] 100% 60.0/60.0 s")
    assert line.render(0.0, 0.0) == "[1/2] 4.1 Bounce [........]   0%"


def test_a_line_counting_tests_starts_at_its_count_and_shows_no_seconds():
    """``kcrig run --jobs``: the line is redrawn as tests finish, at [k/n], with no time unit."""
    term = _Terminal()
    line = ProgressLine(term, width=10, clock=_Clock(), unit="")
    line.start("[3/4] tests done", 3, 4)
    line.start("[4/4] tests done", 4, 4)  # at once: a new task is drawn whatever the interval
    assert term.getvalue() == f"{ERASE}[3/4] tests done [#######...]  75%{ERASE}[4/4] tests done [##########] 100%"


def test_redraws_are_throttled_but_the_end_is_always_drawn():
    clock = _Clock()
    stream = _Terminal()
    line = ProgressLine(stream, width=4, min_interval=0.5, clock=clock)
    line.start("t")
    for k in range(1, 10):  # 9 updates within 0.09 s: none drawn
        clock.now = 0.01 * k
        line.update(float(k), 10.0)
    clock.now = 0.1
    line.update(10.0, 10.0)
    assert stream.getvalue().count(ERASE) == 2  # the start and the end
    line.finish()
    assert stream.getvalue().endswith("100% 10.0/10.0 s" + ERASE)  # erased on a terminal


def test_off_a_terminal_a_forced_line_ends_with_a_newline():
    stream = io.StringIO()
    line = ProgressLine(stream, enabled=True, width=4)
    line.start("t")
    line.update(1.0, 1.0)
    line.clear()  # e.g. before a warning: the line is ended, not erased
    line.update(1.0, 1.0)
    line.finish()
    assert stream.getvalue() == "\rt [....]   0%\rt [####] 100% 1.0/1.0 s\n\rt [####] 100% 1.0/1.0 s\n"
    assert "\x1b" not in stream.getvalue()


class _InterruptedOnce(io.StringIO):
    """A log file whose first write is cut short by Ctrl-C, after part of the text went out."""

    interrupted = False

    def write(self, text: str) -> int:
        if not self.interrupted:
            self.interrupted = True
            super().write(text[: len(text) // 2])
            raise KeyboardInterrupt
        return super().write(text)


def test_a_line_cut_short_by_an_interrupt_is_still_ended():
    """Ctrl-C or SIGTERM may land in the middle of a redraw; the CLI's one-line message after it must
    start on a line of its own."""
    stream = _InterruptedOnce()
    line = ProgressLine(stream, enabled=True)
    with pytest.raises(KeyboardInterrupt):
        line.start("[2/5] 6.1 Pitch")
    line.finish()
    assert stream.getvalue().endswith("\n")


# ---------------------------------------------------------------------------------------------- the rig
@pytest.mark.parametrize("native_loop", [True, False], ids=["C loop", "Python loop"])
def test_a_run_reports_its_simulated_time(native_loop):
    from kcengine import VirtualKCTestRig
    from kcengine.spec import CreateKCTest

    test = CreateKCTest("4.1")
    calls: list[tuple[float, float]] = []
    with VirtualKCTestRig(require_built(FMU, BUILD)) as rig:
        rig.native_loop = native_loop
        result = rig.run(test, progress=lambda done, total: calls.append((done, total)))
    total = result.time[-1] - result.time[0]
    assert len(calls) >= 3
    assert all(t == pytest.approx(total) for _, t in calls)
    done = [d for d, _ in calls]
    assert done == sorted(done) and done[-1] == pytest.approx(total)


# ---------------------------------------------------------------------------------------------- the CLI
def _kcrig(tmp_path: Path, *extra: str, stderr=subprocess.PIPE) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "kcengine", "run", str(WORKBOOK), "--tests", "4.1", "6.1",
               "--out", str(tmp_path / "out"), "--fmu", str(require_built(FMU, BUILD)), "--jobs", "1", *extra]
    # bytes, decoded here: text mode would turn the progress line's carriage returns into newlines
    run = subprocess.run(command, cwd=REPO, stdout=subprocess.PIPE, stderr=stderr, timeout=300)
    return subprocess.CompletedProcess(
        run.args, run.returncode, run.stdout.decode(), run.stderr.decode() if run.stderr is not None else None
    )


def _expected_stdout(tmp_path: Path) -> list[str]:
    out = tmp_path / "out"
    return [
        f"[1/2] 4.1 Bounce, pads at zero Fx, Fy and Mz: 6021 samples -> {out / 'test_4.1.csv'}",
        f"[2/2] 6.1 Pitch, bounce and roll held: 6021 samples -> {out / 'test_6.1.csv'}",
    ]


def test_piped_stderr_gets_no_progress_and_stdout_one_line_per_test(tmp_path):
    run = _kcrig(tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    assert run.stdout.splitlines() == _expected_stdout(tmp_path)


def test_forced_progress_goes_to_stderr_and_leaves_stdout_clean(tmp_path):
    run = _kcrig(tmp_path, "--progress")
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == _expected_stdout(tmp_path)
    finals = [part.rsplit("\r", 1)[-1] for part in run.stderr.split("\n") if part]
    assert finals[0].startswith("[1/2] 4.1 Bounce") and finals[0].endswith("100% 60.2/60.2 s")
    assert finals[1].startswith("[2/2] 6.1 Pitch") and finals[1].endswith("100% 60.2/60.2 s")


def _on_a_terminal(tmp_path: Path, *extra: str) -> tuple[subprocess.CompletedProcess, str]:
    """Run with stderr on a pseudo-terminal (stdout piped); return the run and what the terminal got."""
    leader, follower = pty.openpty()
    try:
        run = _kcrig(tmp_path, *extra, stderr=follower)
        os.close(follower)
        follower = -1
        chunks = []
        while True:
            try:
                data = os.read(leader, 65536)
            except OSError:  # EIO: the terminal's other side is closed and drained
                break
            if not data:
                break
            chunks.append(data)
    finally:
        if follower >= 0:
            os.close(follower)
        os.close(leader)
    return run, b"".join(chunks).decode()


def test_on_a_terminal_the_line_is_redrawn_and_erased(tmp_path):
    run, terminal = _on_a_terminal(tmp_path)
    assert run.returncode == 0
    assert run.stdout.splitlines() == _expected_stdout(tmp_path)
    assert "[1/2] 4.1" in terminal and "[2/2] 6.1" in terminal and "100%" in terminal
    assert terminal.endswith(ERASE)  # nothing is left on the screen
    quiet, terminal = _on_a_terminal(tmp_path, "--quiet")
    assert quiet.returncode == 0 and quiet.stdout.splitlines() == _expected_stdout(tmp_path)
    assert terminal == ""


def test_quiet_and_progress_cannot_both_be_given(tmp_path):
    run = _kcrig(tmp_path, "--quiet", "--progress")
    assert run.returncode == 2 and "not allowed with argument" in run.stderr
