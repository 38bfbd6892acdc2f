"""The kcrig command line (plumbing with the empty FMU; the real demo is in test_engine_real_fmu.py)."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from kcengine import CHANNELS
from kcengine.cli import main
from kcengine.results.formats.csv import read_csv
from kcengine.results.formats.xml import read_xml
from tests.conftest import FMU_PATH, default_sigint, require_built

REPO = Path(__file__).resolve().parents[1]
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
WORKBOOK = REPO / "workbooks" / "KC_TestSpec.xlsx"
BUILD = ".venv/bin/python fmu/build.py --variant all"


@pytest.fixture(scope="module")
def empty_fmu():
    if not EMPTY_FMU.is_file():
        pytest.fail(f"{EMPTY_FMU} not built: run '.venv/bin/python fmu/build.py --variant empty'")
    return EMPTY_FMU


def test_channels_command_lists_every_channel(capsys):
    assert main(["channels"]) == 0
    out = capsys.readouterr().out
    for ch in CHANNELS:
        assert ch.rig_name in out
    assert main(["channels", "--csv"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("number,name,rig_name,unit,fmu_variable")
    assert len(out.splitlines()) == len(CHANNELS) + 1


def test_demo_with_a_missing_fmu_fails_with_the_message(tmp_path, capsys):
    code = main(["demo", "--fmu", str(tmp_path / "none.fmu"), "--out", str(tmp_path / "out")])
    assert code == 1
    err = capsys.readouterr().err
    assert err.startswith("kcrig demo: error: open FMU failed: FMU file") and "none.fmu" in err


def test_demo_plumbing_with_the_empty_fmu(tmp_path, capsys, empty_fmu):
    out = tmp_path / "out"
    code = main(["demo", "--fmu", str(empty_fmu), "--out", str(out), "--period", "1", "--sample-rate", "50"])
    assert code == 0
    for name in ("setup", "bounce", "roll"):
        result = read_csv(out / f"{name}.csv")
        assert result.metadata["schedule"] == name
    metrics = pd.read_csv(out / "metrics.csv")
    assert list(metrics.columns) == ["metric", "location", "value", "unit", "description"]
    assert metrics["value"].isna().all()  # the empty model moves nothing: no gradient, NaN not a crash
    printed = capsys.readouterr().out
    assert "bump steer [deg/m]" in printed and "roll stiffness [N.m/deg]" in printed
    # each line tells simulating and writing apart
    for name in ("setup", "bounce", "roll"):
        line = next(x for x in printed.splitlines() if x.strip().startswith(f"{name}:"))
        assert re.fullmatch(rf"  {name}: \d+ samples: simulated in \d+\.\d\d s, written in \d+\.\d\d s -> "
                            + re.escape(str(out / f"{name}.csv")), line), line


def test_help_imports_no_heavy_package():
    """``kcrig --help`` (and ``import kcengine``) start without numpy, pandas, scipy, asammdf,
    matplotlib, FMPy or openpyxl: each command imports what it uses. ``from kcengine import X`` still
    gives every public name."""
    code = (
        "import sys, contextlib, io\n"
        "from kcengine.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "    main(['--help'])\n"
        "heavy = {'numpy', 'pandas', 'scipy', 'asammdf', 'matplotlib', 'fmpy', 'openpyxl'}\n"
        "print(sorted(heavy & {m.split('.')[0] for m in sys.modules}))\n"
        "import kcengine\n"
        "print(all(getattr(kcengine, n) is not None for n in kcengine.__all__))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=False,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["[]", "True"]


def test_run_reads_the_workbook_once_and_runs_every_test_by_default(tmp_path, capsys, monkeypatch, empty_fmu):
    """``kcrig run WORKBOOK`` without --tests runs every test in row order, the workbook read once."""
    from kcengine.spec import list_tests, workbook

    expected = list(list_tests(WORKBOOK))
    reads = []
    real_sheet = workbook._Sheet

    def counting_sheet(book):
        reads.append(book)
        return real_sheet(book)

    monkeypatch.setattr(workbook, "_Sheet", counting_sheet)
    out = tmp_path / "out"
    assert main(["run", str(WORKBOOK), "--out", str(out), "--fmu", str(empty_fmu), "--quiet", "--jobs", "1"]) == 0
    assert len(reads) == 1
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[1] for line in lines] == expected
    # each file written while the next test ran (kcengine.cli._BackgroundWriter), then moved into place
    assert sorted(p.name for p in out.iterdir()) == sorted(f"test_{no}.csv" for no in expected)
    assert read_csv(out / "test_8.4.csv").metadata["test_no"] == "8.4"
    reads.clear()
    assert main(["run", str(WORKBOOK), "--tests", "5.1", "4.1", "--out", str(out), "--fmu", str(empty_fmu),
                 "-j", "1"]) == 0
    assert len(reads) == 1 and [line.split()[1] for line in capsys.readouterr().out.splitlines()] == ["5.1", "4.1"]


@pytest.mark.parametrize(("cpus", "tests", "jobs", "pooled"), [
    (2, None, None, 2),  # the default: every CPU, the whole workbook
    (4, ["5.1", "4.1"], None, 2),  # no more workers than tests
    (2, ["5.1", "4.1"], "auto", 2),
    (2, ["4.1"], None, 0),  # one test: in this process
    (1, ["5.1", "4.1"], None, 0),  # one CPU: in this process
    (2, ["5.1", "4.1"], "1", 0),
    (1, ["5.1", "4.1"], "2", 2),
])
def test_run_uses_the_usable_cpus_by_default(tmp_path, capsys, monkeypatch, empty_fmu, cpus, tests, jobs, pooled):
    """``--jobs auto`` (the default): os.sched_getaffinity's CPUs in worker processes, at most one a test;
    a single job in this process, in the order given."""
    from kcengine.run import pool
    from kcengine.spec import list_tests

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(cpus)))
    started = []
    real_pool = pool.RigPool

    def counting_pool(jobs, *args, **kwargs):
        started.append(jobs)
        return real_pool(jobs, *args, **kwargs)

    monkeypatch.setattr(pool, "RigPool", counting_pool)
    out = tmp_path / "out"
    argv = ["run", str(WORKBOOK), "--out", str(out), "--fmu", str(empty_fmu), "--quiet"]
    argv += ["--tests", *tests] if tests else []
    argv += ["--jobs", jobs] if jobs else []
    assert main(argv) == 0
    assert started == ([pooled] if pooled else [])
    expected = tests or list(list_tests(WORKBOOK))
    done = [line.split()[1] for line in capsys.readouterr().out.splitlines()]
    assert sorted(done) == sorted(expected) and (pooled or done == expected)
    assert sorted(p.name for p in out.iterdir()) == sorted(f"test_{no}.csv" for no in expected)


def test_python_dash_m_entry_point():
    run = subprocess.run(
        [sys.executable, "-m", "kcengine", "channels", "--csv"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert "FrontLHwheeltoeindeg" in run.stdout


def test_cli_list_and_run_workbook_tests(tmp_path, capsys):
    from kcengine.cli import main as cli_main

    assert cli_main(["list"]) == 0
    listed = capsys.readouterr().out
    assert "1.1" in listed and "5.1" in listed
    out = tmp_path / "results"
    assert cli_main(["run", "workbooks/KC_TestSpec.xlsx", "--tests", "4.1", "--out", str(out), "--format", "xml"]) == 0
    result = read_xml(out / "test_4.1.xml")
    assert result.metadata["test_no"] == "4.1" and len(result.time) > 100
    # An unknown test number fails before anything runs, with the valid numbers in the message.
    assert cli_main(["run", "workbooks/KC_TestSpec.xlsx", "--tests", "99.9", "--out", str(out)]) == 1
    assert "1.1" in capsys.readouterr().err


# ------------------------------------------------------------------ failures a user meets: one line, no run lost
def _unwritable_folder(tmp_path: Path) -> Path:
    """A folder nobody can create files in: read-only by mode, or /sys for root (whom modes do not stop)."""
    if os.geteuid() == 0:
        return Path("/sys")
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


def _no_rig(*args, **kwargs):
    raise AssertionError("a rig was opened before the --out check")


@pytest.mark.parametrize("target", ["a file", "an unwritable folder", "below a file"])
@pytest.mark.parametrize("command", ["run", "demo"])
def test_an_out_folder_that_cannot_be_written_fails_before_any_simulation(
    tmp_path, capsys, monkeypatch, command, target
):
    import kcengine.cli as cli

    monkeypatch.setattr(cli, "VirtualKCTestRig", _no_rig)
    a_file = tmp_path / "results.csv"
    a_file.write_text("keep me\n")
    out = {"a file": a_file, "an unwritable folder": _unwritable_folder(tmp_path),
           "below a file": a_file / "out"}[target]
    argv = ["run", str(WORKBOOK), "--tests", "4.1"] if command == "run" else ["demo"]
    assert main([*argv, "--out", str(out)]) == 1
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kcrig {command}: error: --out {out}: expected a folder")
    assert captured.out == ""
    assert a_file.read_text() == "keep me\n"


@pytest.mark.parametrize("command", ["metrics", "compliance"])
def test_an_out_file_that_cannot_be_written_fails_before_any_work(tmp_path, capsys, monkeypatch, command):
    import kcengine.cli as cli

    monkeypatch.setattr(cli, "VirtualKCTestRig", _no_rig)
    argv = ["metrics", str(tmp_path / "never_read.csv")] if command == "metrics" else ["compliance"]
    for out, expected in ((tmp_path, "expected a file name, got a folder"),
                          (_unwritable_folder(tmp_path) / "m.csv", "expected a folder kcrig can write into")):
        assert main([*argv, "--out", str(out)]) == 1
        lines = capsys.readouterr().err.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"kcrig {command}: error: --out ") and expected in lines[0]


def test_an_os_error_on_an_input_file_is_one_line(tmp_path, capsys):
    folder = tmp_path / "results.csv"  # a folder where a result file is expected
    folder.mkdir()
    assert main(["metrics", str(folder)]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("kcrig metrics: error: ") and str(folder) in lines[0]


def test_an_os_error_while_writing_results_is_one_line(tmp_path, capsys, monkeypatch, empty_fmu):
    """A disk that fills up during a run: the error names the file, no traceback."""
    import errno

    import kcengine.cli as cli

    def full(result, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(cli.resultfiles, "save", full)
    out = tmp_path / "out"
    argv = ["run", str(WORKBOOK), "--tests", "4.1", "--out", str(out), "--fmu", str(empty_fmu)]
    assert main(argv) == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines == [f"kcrig run: error: {out / 'test_4.1.csv'}: {os.strerror(errno.ENOSPC)}"]


def _temporary_files(*folders: Path) -> list[Path]:
    return [p for folder in folders for p in folder.rglob("*") if ".tmp" in p.name or p.name.startswith(".")]


def _cli_env(tmp_path: Path) -> dict[str, str]:
    """The environment of a kcrig subprocess: this checkout's kcengine, and a TMPDIR of its own (to see
    that the extracted FMU is removed)."""
    tmpdir = tmp_path / "tmpdir"
    tmpdir.mkdir()
    return {**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(tmpdir)}


@pytest.mark.parametrize(("signum", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                      (signal.SIGTERM, 143, "terminated")],
                         ids=["Ctrl-C", "SIGTERM"])
@pytest.mark.parametrize("command", ["run", "demo"])
def test_a_signal_while_a_result_file_is_written_leaves_no_temporary_file(tmp_path, signum, code, word, command):
    """The signal arrives deterministically while the writer has its temporary file open: the run stops
    with one line and the exit status, and neither the temporary nor a partial result file is left."""
    out = tmp_path / "out"
    script = (
        "import os, sys, kcengine.results.formats.csv as c\n"
        "rows = c._data_rows\n"
        "def signalled_rows(time, data):\n"  # write_csv's temporary file is open and half written
        "    yield from rows(time, data)\n"
        f"    os.kill(os.getpid(), {int(signum)})\n"
        "    for _ in range(10**7): pass\n"  # the handler runs here, before the temporary file is moved
        "c._data_rows = signalled_rows\n"
        "from kcengine.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    env = _cli_env(tmp_path)
    argv = ["run", str(WORKBOOK), "--tests", "4.1"] if command == "run" else ["demo", "--period", "1"]
    run = subprocess.run(
        [sys.executable, "-c", script, *argv, "--out", str(out), "--fmu", str(require_built(EMPTY_FMU, BUILD))],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300, preexec_fn=default_sigint,
    )
    assert run.returncode == code, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kcrig {command}: {word}"), run.stderr
    assert list(out.iterdir()) == []
    assert list(Path(env["TMPDIR"]).iterdir()) == []


@pytest.mark.parametrize(("signum", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                      (signal.SIGTERM, 143, "terminated")],
                         ids=["Ctrl-C", "SIGTERM"])
def test_a_signal_during_a_long_run_stops_it_cleanly(tmp_path, signum, code, word):
    """The real CLI on the real FMU, signalled from outside while it simulates its second test."""
    out = tmp_path / "out"
    env = _cli_env(tmp_path)
    tests = ["4.1", "6.1", "5.1", "4.2", "6.2"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "kcengine", "run", str(WORKBOOK), "--tests", *tests, "--out", str(out),
         "--fmu", str(require_built(FMU_PATH, BUILD)), "--progress", "--jobs", "1"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_sigint,
    )
    seen = b""
    deadline = time.monotonic() + 120
    try:
        while b"[2/5]" not in seen and time.monotonic() < deadline:  # the first file is written
            chunk = os.read(proc.stderr.fileno(), 4096)
            if not chunk:
                break
            seen += chunk
        assert b"[2/5]" in seen, seen
        proc.send_signal(signum)
        if signum == signal.SIGTERM:  # a second one (an impatient service manager) during the clean-up
            time.sleep(0.01)
            proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, stderr
    last = (seen + stderr).decode().replace("\r", "\n").splitlines()[-1]
    assert last.startswith(f"kcrig run: {word}") and "Traceback" not in (seen + stderr).decode()
    written = sorted(p.name for p in out.iterdir())
    assert "test_4.1.csv" in written and _temporary_files(out) == []
    assert len(written) < len(tests)  # stopped before the end
    assert len(read_csv(out / "test_4.1.csv").time) == 6021  # the finished file is whole
    assert stdout.decode().count(" samples -> ") == len(written)
    assert list(Path(env["TMPDIR"]).iterdir()) == []


@pytest.mark.parametrize(("signum", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                      (signal.SIGTERM, 143, "terminated")],
                         ids=["Ctrl-C", "SIGTERM"])
def test_a_signal_whose_exception_python_swallows_still_stops_the_run(tmp_path, signum, code, word):
    """The signal's handler runs inside a weakref callback, where Python discards its exception (as a C
    extension clearing it during ``import pandas`` was seen to lose a Ctrl-C) during the first of two
    tests: the run still stops before the second, with its one line and status; the finished test's
    file is whole, as after any signal between tests."""
    out = tmp_path / "out"
    script = (
        "import os, signal, sys, weakref, kcengine.run.rig as r\n"
        "class Held: pass\n"
        "def swallowed(_):\n"
        f"    os.kill(os.getpid(), {int(signum)})\n"  # its handler runs here: the exception is 'ignored'
        "run = r.VirtualKCTestRig.run\n"
        "def signalled_run(self, *args, **kwargs):\n"  # in the main thread, before the test simulates
        "    held = Held(); ref = weakref.ref(held, swallowed); del held\n"  # the callback runs at the del
        "    return run(self, *args, **kwargs)\n"
        "r.VirtualKCTestRig.run = signalled_run\n"
        "from kcengine.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    env = _cli_env(tmp_path)
    run = subprocess.run(
        [sys.executable, "-c", script, "run", str(WORKBOOK), "--tests", "4.1", "6.1", "--jobs", "1", "--out", str(out),
         "--fmu", str(require_built(FMU_PATH, BUILD))],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300, preexec_fn=default_sigint,
    )
    assert run.returncode == code, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kcrig run: {word}"), run.stderr
    assert sorted(p.name for p in out.iterdir()) == ["test_4.1.csv"] and _temporary_files(out) == []
    assert len(read_csv(out / "test_4.1.csv").time) == 6021


@pytest.mark.parametrize("command", [["list"], ["run", "--tests", "4.1"]])
def test_a_workbook_with_corrupt_sheet_xml_is_one_line_and_exit_1(tmp_path, capsys, command):
    """The real CLI on a damaged .xlsx (its Tests sheet cut in half): one line naming the file, no
    traceback, exit 1, and no result written."""
    from tests.test_engine_workbook_reader import _rewrite_sheet

    bad = tmp_path / "bad.xlsx"
    _rewrite_sheet(WORKBOOK, bad, lambda xml: xml[: len(xml) // 2])
    out = tmp_path / "out"
    argv = [command[0], str(bad), *command[1:]]
    if command[0] == "run":
        argv += ["--out", str(out), "--fmu", str(require_built(EMPTY_FMU, BUILD))]
    assert main(argv) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kcrig {command[0]}: error: ") and str(bad) in lines[0], lines
    assert not out.exists() or list(out.iterdir()) == []


def test_repeated_interrupts_while_a_file_is_written_still_remove_it(tmp_path):
    """Three Ctrl-C while the main thread waits for the background writer: the writer is waited for
    to its end and its pending file removed, then the first interrupt is raised (before, a second one
    escaped the clean-up and the interpreter cut the writer off, leaving its files)."""
    import threading

    from kcengine.cli import _BackgroundWriter

    started = threading.Event()

    def slow_save(result: object, path: Path) -> None:
        started.set()
        time.sleep(0.6)
        path.write_text("data", encoding="utf-8")

    fired = []

    def interrupt(signum, frame):
        fired.append(signum)
        if len(fired) >= 3:
            signal.setitimer(signal.ITIMER_REAL, 0)
        raise KeyboardInterrupt

    writer = _BackgroundWriter(slow_save)
    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        writer.submit(object(), tmp_path / "test_4.1.csv", "done")
        assert started.wait(5)
        signal.setitimer(signal.ITIMER_REAL, 0.1, 0.1)
        with pytest.raises(KeyboardInterrupt):
            writer.finish()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert len(fired) == 3
    time.sleep(0.8)  # past the writer's end, had it been left running
    assert list(tmp_path.iterdir()) == []  # neither the pending file nor the result
    assert writer.close() is None
