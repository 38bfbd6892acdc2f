"""Independent tests in a process pool (:mod:`kcengine.run.pool`, ``kcrig run --jobs``), on the real FMU
through FMPy in the workers: the same results as a serial run bit for bit, a failed test reported
beside the others, and Ctrl-C / SIGTERM stopping the workers without leaving files behind."""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook

from kcengine import CreateKCTest, FmuError, KcrigError, VirtualKCTestRig, run_test
from kcengine.analysis.metrics import standard_metrics
from kcengine.cli import main
from kcengine.results.formats.csv import read_csv
from kcengine.run.pool import RigPool, run_tests
from kcengine.spec import layout
from tests.conftest import FMU_PATH, default_sigint, require_built

REPO = Path(__file__).resolve().parents[1]
WORKBOOK = REPO / "workbooks" / "KC_TestSpec.xlsx"
BUILD = ".venv/bin/python fmu/build.py --variant all"
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"

# Tests sharing set-ups (1.1-1.3; 4.1 and 5.1) and not (8.1), with amplitudes relative to the
# measured set-up (1.x, in FZS) and absolute (4.1, 5.1, 8.1).
STANDARD = ["1.1", "4.1", "1.2", "5.1", "8.1", "1.3"]
VARYING_METADATA = {"date", "setup_reused"}  # when it ran, and whether its worker had the set-up


def _bad_workbook(tmp_path: Path, changes: dict[str, dict[str, object]]) -> Path:
    """A copy of the standard workbook with cells of some tests changed: {test_no: {column key: value}}."""
    path = tmp_path / "book.xlsx"
    wb = load_workbook(WORKBOOK)
    ws = wb[layout.TESTS_SHEET]
    keys = list(layout.COLUMNS)
    for row in range(layout.FIRST_ROW, ws.max_row + 1):
        for key, value in changes.get(str(ws.cell(row=row, column=1).value), {}).items():
            ws.cell(row=row, column=keys.index(key) + 1).value = value
    wb.save(path)
    return path


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_parallel_results_equal_a_serial_run_bit_for_bit():
    require_built(FMU_PATH, BUILD)
    tests = [CreateKCTest(no) for no in STANDARD]
    with VirtualKCTestRig(FMU_PATH) as rig:
        serial = [run_test(rig, t) for t in tests]
    outcomes = run_tests(tests, jobs=2, fmu_path=FMU_PATH)

    assert [o.test_no for o in outcomes] == STANDARD and all(o.ok for o in outcomes)
    assert len({o.worker for o in outcomes}) == 2  # both workers ran tests
    assert any(o.setup_reused for o in outcomes)  # and a worker continued from a set-up it saved
    for s, o in zip(serial, outcomes, strict=True):
        p = o.result
        assert o.samples == len(s.time) and o.path is None
        assert _same_bits(p.time, s.time) and _same_bits(p.data, s.data)
        assert [ch.number for ch in p.channels] == [ch.number for ch in s.channels]
        assert _same_bits(np.array(list(p.setup_offsets.values())), np.array(list(s.setup_offsets.values())))
        assert list(p.setup_offsets) == list(s.setup_offsets)
        assert dict(p.phases) == dict(s.phases) and p.vehicle_name == s.vehicle_name and p.log == s.log
        assert p.inputs.keys() == s.inputs.keys()
        assert {k: v for k, v in p.metadata.items() if k not in VARYING_METADATA} == {
            k: v for k, v in s.metadata.items() if k not in VARYING_METADATA
        }
        assert _same_bits(p.schedule.times, s.schedule.times)
        pd.testing.assert_frame_equal(standard_metrics(p), standard_metrics(s), check_exact=True)


def test_a_failed_test_comes_back_with_its_error_and_the_others_run():
    """Test 3.1 with a 5000 N.m aligning torque: no equilibrium, the FMU discards the step even in
    16 substeps. Its error comes back as the serial run raises it (it pickles with its fields)."""
    require_built(FMU_PATH, BUILD)
    bad = CreateKCTest("3.1").replace(amplitude=5000.0)
    tests = [CreateKCTest("4.1"), bad, CreateKCTest("1.1")]
    with VirtualKCTestRig(FMU_PATH) as rig, pytest.raises(FmuError) as serial:
        run_test(rig, bad)
    seen = []
    outcomes = run_tests(tests, jobs=2, fmu_path=FMU_PATH, keep_results=False,
                         progress=lambda o, k, n: seen.append((o.test_no, k, n)))
    assert [o.ok for o in outcomes] == [True, False, True]
    error = outcomes[1].error
    assert isinstance(error, FmuError) and error.function == "fmi2DoStep" and error.status == 2
    assert str(error) == str(serial.value) and "no equilibrium" in outcomes[1].message
    assert [o.samples for o in outcomes] == [6021, 0, 4521] and all(o.result is None for o in outcomes)
    assert sorted(k for _, k, _ in seen) == [1, 2, 3] and {n for _, _, n in seen} == {3}
    assert pickle.loads(pickle.dumps(outcomes[1])).message == outcomes[1].message


def test_any_executor_serves_and_its_workers_open_their_rig_at_the_first_test():
    """The plug-in point for a Dask cluster (``client.get_executor()``): an executor of plain worker
    processes, without the pool's initializer, gives the same results."""
    require_built(FMU_PATH, BUILD)
    tests = [CreateKCTest(no) for no in ("1.1", "1.2", "4.1")]
    with VirtualKCTestRig(FMU_PATH) as rig:
        serial = [run_test(rig, t) for t in tests]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as executor:
        outcomes = run_tests(tests, jobs=2, fmu_path=FMU_PATH, executor=executor)
        assert executor.submit(int, "7").result() == 7  # not shut down by the pool
    for s, o in zip(serial, outcomes, strict=True):
        assert _same_bits(o.result.data, s.data) and o.test_no == s.metadata["test_no"]


def test_a_pool_that_cannot_open_its_fmu_raises_the_error(tmp_path):
    with pytest.raises(FmuError, match="not found"):
        run_tests([CreateKCTest("4.1")], jobs=2, fmu_path=tmp_path / "missing.fmu")
    with pytest.raises(KcrigError, match="jobs: expected a whole number"):
        RigPool(0)
    with ThreadPoolExecutor(2) as threads, pytest.raises(KcrigError, match="executor: expected one of worker processes"):
        RigPool(2, fmu_path=FMU_PATH, executor=threads)


def test_cli_jobs_reports_a_failed_test_and_writes_the_others(tmp_path, capsys):
    require_built(FMU_PATH, BUILD)
    book = _bad_workbook(tmp_path, {"3.1": {"amplitude": 5000}})
    out = tmp_path / "out"
    argv = ["run", str(book), "--tests", "4.1", "3.1", "1.1", "--out", str(out), "--fmu", str(FMU_PATH),
            "--jobs", "2"]
    assert main(argv) == 1
    captured = capsys.readouterr()
    errors = [line for line in captured.err.splitlines() if line.startswith("kcrig run: error: ")]
    assert len(errors) == 1 and errors[0].startswith("kcrig run: error: test 3.1 Aligning torque compliance")
    assert "fmi2DoStep failed with status fmi2Discard" in errors[0]
    assert captured.err.splitlines()[-1] == "kcrig run: 1 of 3 tests failed: 3.1"
    done = captured.out.splitlines()
    assert len(done) == 2 and len({line[:5] for line in done} & {"[1/3]", "[2/3]", "[3/3]"}) == 2  # k counts
    assert all(" samples -> " in line for line in done)  # every finished test, failed or not
    assert sorted(p.name for p in out.iterdir()) == ["test_1.1.csv", "test_4.1.csv"]
    assert len(read_csv(out / "test_4.1.csv").time) == 6021 and len(read_csv(out / "test_1.1.csv").time) == 4521


def test_cli_jobs_writes_the_files_of_a_serial_run(tmp_path, capsys):
    """The same names and contents, line for line, but the run's date and whether its set-up was reused."""
    require_built(FMU_PATH, BUILD)
    tests = ["1.1", "4.1", "1.2"]
    for jobs in ("1", "2"):
        assert main(["run", str(WORKBOOK), "--tests", *tests, "--out", str(tmp_path / jobs), "--fmu",
                     str(FMU_PATH), "--jobs", jobs, "--format", "xml"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2 * len(tests)
    names = sorted(p.name for p in (tmp_path / "1").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "2").iterdir()) == [f"test_{no}.xml" for no in sorted(tests)]
    for name in names:
        serial = (tmp_path / "1" / name).read_text().splitlines()
        parallel = (tmp_path / "2" / name).read_text().splitlines()
        assert len(serial) == len(parallel) > 4521
        differ = [(a, b) for a, b in zip(serial, parallel, strict=True) if a != b]
        assert all(("date" in a and "date" in b) or ("setup_reused" in a and "setup_reused" in b)
                   for a, b in differ), differ[:3]


def test_cli_jobs_must_be_a_positive_number(capsys):
    with pytest.raises(SystemExit):
        main(["run", str(WORKBOOK), "--tests", "4.1", "--jobs", "0"])
    assert "expected 'auto' or a whole number of worker processes >= 1, got '0'" in capsys.readouterr().err


def _processes_with(marker: str) -> list[int]:
    """Processes of this user whose environment holds ``marker`` (a worker left running)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if marker.encode() in (entry / "environ").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                pass
    return found


@pytest.mark.parametrize(("signum", "code", "word", "group"), [
    (signal.SIGINT, 130, "interrupted", True),  # Ctrl-C on a terminal: to every process of the group
    (signal.SIGTERM, 143, "terminated", False),  # kill: to the parent alone
], ids=["Ctrl-C", "SIGTERM"])
def test_a_signal_stops_the_workers_and_leaves_no_files(tmp_path, signum, code, word, group):
    require_built(FMU_PATH, BUILD)
    tests = ["4.1", "5.1", "6.1", "4.2", "6.2", "5.2", "8.1", "8.2"]
    book = _bad_workbook(tmp_path, {no: {"sample_rate": 1000} for no in tests})  # long enough to interrupt, loaded or not
    out = tmp_path / "out"
    tmpdir = tmp_path / "tmpdir"
    tmpdir.mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(tmpdir)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "kcengine", "run", str(book), "--tests", *tests, "--out", str(out),
         "--fmu", str(FMU_PATH), "--jobs", "2"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
        preexec_fn=default_sigint,
    )
    try:
        first = proc.stdout.readline()  # a test is done: the others are running or waiting
        assert b" samples -> " in first, proc.stderr.read()
        os.killpg(proc.pid, signum) if group else proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    text = stderr.decode()
    assert proc.returncode == code, text
    # multiprocessing's resource tracker is a process of its own that shares this stderr; after a
    # killed pool it may warn about a semaphore the pool already removed (a CPython shutdown race,
    # seen once in a loaded full run). Its lines are not kcrig's: kcrig's own last line must say why.
    ours = [line for line in text.splitlines() if "resource_tracker" not in line]
    assert ours[-1].startswith(f"kcrig run: {word}") and "Traceback" not in text
    written = sorted(p.name for p in out.iterdir())
    assert 1 <= len(written) < len(tests) and all(p.startswith("test_") for p in written)  # no temporary file
    # Each line names a file written; a file may be finished by its worker while the signal is on
    # its way, before the parent prints its line (as in a serial run between the writing and the line).
    named = sorted(Path(line.split(" samples -> ")[1]).name for line in (first + stdout).decode().splitlines())
    assert set(named) <= set(written) and named
    for name in written:
        assert len(read_csv(out / name).time) > 6021  # every file there is whole
    deadline = time.monotonic() + 10
    while _processes_with(f"TMPDIR={tmpdir}") and time.monotonic() < deadline:
        time.sleep(0.05)  # the forkserver ends when it sees its parent gone
    assert _processes_with(f"TMPDIR={tmpdir}") == []
    assert list(tmpdir.iterdir()) == []  # the workers' extracted FMUs and the pool's sockets are gone


def test_a_worker_that_dies_is_one_kcrig_error_not_a_traceback():
    """A worker killed from outside (the OOM killer, a user) breaks the executor: the batch stops with
    a KcrigError, which the CLI prints as one line (before: BrokenProcessPool escaped)."""
    require_built(FMU_PATH, BUILD)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as executor:
        executor.submit(int, "1").result()  # the worker is up
        for pid in list(executor._processes):
            os.kill(pid, signal.SIGKILL)
        time.sleep(0.5)  # the executor's manager thread notices the death
        with pytest.raises(KcrigError, match="worker process ended abruptly"):
            run_tests([CreateKCTest("4.1")], jobs=1, fmu_path=FMU_PATH, executor=executor)


def test_the_workers_server_starts_before_numpy_is_imported_and_serves_the_pool(tmp_path):
    """``kcrig run --jobs`` starts the forkserver first (kcengine.run.processes imports neither numpy
    nor FMPy, nor does ``import kcengine.run``), so its preload imports overlap the parent's; a pool made
    afterwards uses that very server, with the pool and the result writers already imported there."""
    script = (
        "import sys\n"
        "def preloaded():\n"
        "    import os, sys\n"
        "    from kcengine.run import processes\n"
        "    return os.getppid(), all(m in sys.modules for m in processes.PRELOAD)\n"
        "if __name__ == '__main__':\n"
        "    import kcengine.run\n"
        "    from kcengine.run import processes\n"
        "    processes.start_server()\n"
        "    heavy = sorted(m for m in ('numpy', 'fmpy', 'kcengine.run.rig') if m in sys.modules)\n"
        "    from multiprocessing import forkserver\n"
        "    server = forkserver._forkserver._forkserver_pid\n"
        "    assert server, 'no forkserver started'\n"
        "    from kcengine.run.pool import RigPool\n"
        f"    with RigPool(1, {str(require_built(EMPTY_FMU, BUILD))!r}) as pool:\n"
        "        parent, loaded = pool._executor.submit(preloaded).result()\n"
        "    print(heavy, parent == server, loaded)\n"
    )
    path = tmp_path / "early.py"
    path.write_text(script, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["[]", "True", "True"], done.stdout


def _shared_files() -> list[str]:
    from kcengine.run import pool as pool_module

    return sorted(p.name for p in pool_module._SHARED.glob(f"kcrig-{os.getpid()}-*"))


def test_results_come_back_through_shared_memory_equal_and_leave_no_file():
    """A kept result's samples come back in a RAM file the parent maps (read-only, no copy): they equal
    the serial run's bit for bit, and no file is left, neither after a batch nor after one stopped
    while results were still on their way."""
    from kcengine.run import pool as pool_module

    if not pool_module._SHARED.is_dir():
        pytest.skip("no /dev/shm here: results are pickled")  # the pickled path is the foreign executor's test
    fmu = require_built(EMPTY_FMU, BUILD)
    tests = [CreateKCTest(no) for no in ("4.1", "5.1", "8.1", "1.1")]
    with VirtualKCTestRig(fmu) as rig:
        serial = [run_test(rig, t) for t in tests]
    outcomes = run_tests(tests, jobs=2, fmu_path=fmu)
    for s, o in zip(serial, outcomes, strict=True):
        assert _same_bits(o.result.data, s.data) and _same_bits(o.result.time, s.time)
        assert not o.result.data.flags.writeable
        assert o.result.get_channel("FL toe").base is not None  # a view of the mapping, not a copy
    assert _shared_files() == []
    with RigPool(2, fmu) as pool:
        for _ in pool.run(tests * 3):
            break  # the others still running or on their way back
    assert _shared_files() == []


def test_a_result_that_cannot_go_through_shared_memory_is_pickled(monkeypatch, tmp_path):
    """When the RAM file cannot be made or filled (/dev/shm full), the result comes back whole by
    pickle and no file is left: the transport never fails a test. A shipped one reads back equal."""
    import errno
    import io

    from kcengine.run import pool as pool_module

    fmu = require_built(EMPTY_FMU, BUILD)
    with VirtualKCTestRig(fmu) as rig:
        result = run_test(rig, CreateKCTest("4.1"))
    monkeypatch.setattr(pool_module, "_SHARED", tmp_path)
    full = OSError(errno.ENOSPC, "No space left on device")

    class FullFile(io.BytesIO):
        def write(self, data):
            raise full

    with monkeypatch.context() as patch:
        patch.setattr(pool_module.tempfile, "mkstemp", lambda **kw: (_ for _ in ()).throw(full))
        assert pool_module._ship(result, "kcrig-test-") is result
    with monkeypatch.context() as patch:
        patch.setattr(pool_module.os, "fdopen", lambda fd, mode: (os.close(fd), FullFile())[1])
        assert pool_module._ship(result, "kcrig-test-") is result
    assert list(tmp_path.iterdir()) == []
    shipped = pool_module._ship(result, "kcrig-test-")
    back = pickle.loads(pickle.dumps(shipped)).receive()
    assert _same_bits(back.data, result.data) and list(tmp_path.iterdir()) == []
