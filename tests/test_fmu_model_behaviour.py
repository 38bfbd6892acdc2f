"""The full vehicle FMU as importers see it: validation, simulate_fmu, independent instances, exact
state save/restore, and the model code under AddressSanitizer/UBSan."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.validation import validate_fmu

from tests.fmu_harness import FMU_PATH, FmuRun, corner_names, temp_vehicle

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "fmu" / "build" / "gen"
ASAN_FMU = ROOT / "fmu" / "build" / "VirtualKCRig-asan.fmu"
SAN_FLAGS = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-omit-frame-pointer",
             "-Wall", "-Wextra", "-Werror"]


def _c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def test_full_fmu_validates():
    assert validate_fmu(str(FMU_PATH)) == []


def test_simulate_fmu_runs_the_full_vehicle():
    res = simulate_fmu(str(FMU_PATH), stop_time=0.5, output_interval=0.05,
                       output=["FL.Fz", "RR.Fz", "FL.toe", "body.z"])
    assert len(res) == 11
    assert np.all(res["FL.Fz"] > 1000.0) and np.all(np.isfinite(res["FL.toe"]))


def test_two_instances_of_one_loaded_library_in_two_threads_match_sequential_runs(tmp_path):
    """Two instances of the same loaded shared library (one extraction, one dlopen), stepped at the
    same time in two threads, give bit for bit what each gives alone: the model keeps no state in
    globals or statics, and nothing of one instance's step leaks into the other's."""
    unzip_dir = extract(str(FMU_PATH), str(tmp_path / "fmu"))
    heavy = temp_vehicle({"mass.total_kg": 1500.0})
    names = corner_names("Fz") + corner_names("toe") + corner_names("wc_z") + ["body.z", "solver.iterations"]
    n_steps = 40

    def drive(run: FmuRun, k: int) -> None:
        run.step(table_z=0.02 * np.sin(0.3 * k), table_roll=0.01 * np.sin(0.17 * k),
                 handwheel_angle=0.5 * np.sin(0.2 * k))

    def whole_run(run: FmuRun, barrier: threading.Barrier | None = None) -> list[dict[str, float]]:
        run.setup()
        history = []
        for k in range(n_steps):
            if barrier is not None:
                barrier.wait(timeout=60)  # both threads are inside the library at once, step by step
            drive(run, k)
            history.append(run.get_many(names))
        return history

    alone = []
    for path in (None, heavy):
        with FmuRun(vehicle_file=path, unzip_dir=unzip_dir) as run:
            alone.append(whole_run(run))

    barrier = threading.Barrier(2)
    together: list[list[dict[str, float]] | None] = [None, None]
    failures: list[BaseException] = []
    with FmuRun(unzip_dir=unzip_dir) as a, FmuRun(vehicle_file=heavy, unzip_dir=unzip_dir) as b:
        assert a.fmu.dll._handle == b.fmu.dll._handle  # one loaded library, two instances

        def work(i: int, run: FmuRun) -> None:
            try:
                together[i] = whole_run(run, barrier)
            except BaseException as exc:  # noqa: BLE001 -- reported by the main thread
                barrier.abort()
                failures.append(exc)

        threads = [threading.Thread(target=work, args=(i, run)) for i, run in enumerate((a, b))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=600)
    assert not failures, failures
    assert together[0] == alone[0] and together[1] == alone[1]  # bit for bit, every step
    assert alone[0][-1]["FL.Fz"] != pytest.approx(alone[1][-1]["FL.Fz"], rel=0.01)  # two different cars


def test_state_restore_reproduces_the_run_bit_for_bit():
    with FmuRun() as run:
        run.setup()
        for k in range(10):
            run.step(table_roll=0.002 * k)
        state = run.fmu.getFMUstate()
        blob = run.fmu.serializeFMUstate(state)
        t_saved, n_saved = run.time, run.step_count

        def rest() -> list[float]:
            for k in range(10, 30):
                run.step(table_roll=0.002 * k, handwheel_angle=0.05 * k)
            return [run.get(n) for n in corner_names("toe") + corner_names("Fz")]

        first = rest()
        run.fmu.setFMUstate(state)
        run.time, run.step_count = t_saved, n_saved
        second = rest()
        restored = run.fmu.deSerializeFMUstate(blob)
        run.fmu.setFMUstate(restored)
        run.time, run.step_count = t_saved, n_saved
        third = rest()
        run.fmu.freeFMUstate(state)
        run.fmu.freeFMUstate(restored)
    assert first == second == third


def test_state_leaves_the_solver_scratch_out_and_reset_and_restore_rerun_bit_for_bit():
    """A state holds the model but the solver's dense factorisation scratch and the unused room of its packed
    factors (about 1 MB of the 1.3 MB model): what is left out must never be read before it is written. So a
    run after fmi2Reset (which zeroes the state only), and a state restored into another instance (whose
    scratch holds nothing of the run), repeat the run bit for bit."""

    def first_part(run: FmuRun) -> None:
        run.setup()
        for k in range(10):
            run.step(table_z=0.003 * k, table_roll=0.002 * k)

    def rest(run: FmuRun) -> list[float]:
        for k in range(10, 30):
            run.step(table_z=0.003 * k, table_roll=0.002 * k, handwheel_angle=0.05 * k)
        return [run.get(n) for n in corner_names("toe") + corner_names("Fz") + ["solver.iterations"]]

    with FmuRun() as run:
        first_part(run)
        state = run.fmu.getFMUstate()
        blob = bytes(run.fmu.serializeFMUstate(state))
        run.fmu.freeFMUstate(state)
        t_saved, n_saved = run.time, run.step_count
        first = rest(run)
        run.fmu.reset()
        run.fmu.setupExperiment(startTime=0.0)
        run.fmu.enterInitializationMode()
        run.fmu.exitInitializationMode()
        run.time, run.step_count = 0.0, 0
        first_part(run)
        after_reset = rest(run)
    with FmuRun() as other:
        restored = other.fmu.deSerializeFMUstate(blob)
        other.fmu.setFMUstate(restored)
        other.fmu.freeFMUstate(restored)
        other.time, other.step_count = t_saved, n_saved
        elsewhere = rest(other)
    assert len(blob) < 400_000  # 1.31 MB with the scratch (281 KB without)
    assert first == after_reset == elsewhere


def sanitized_fmu(tmp_path_factory) -> Path:
    """The full FMU built with AddressSanitizer and UBSan, extracted: its folder."""
    subprocess.run([sys.executable, str(ROOT / "fmu" / "build.py"), "--variant", "full", "--sanitize"], check=True,
                   capture_output=True)
    d = tmp_path_factory.mktemp("asan full")
    extract(str(ASAN_FMU), str(d))
    return d


@pytest.fixture(scope="module")
def asan_build(tmp_path_factory) -> Path:
    return sanitized_fmu(tmp_path_factory)


def run_model_cycles(asan_dir: Path, tmp_path: Path, bad: Path, cycles: int, other: Path) -> None:
    """tests/c/model_cycles.c on the sanitized FMU in asan_dir: `cycles` cycles (a refused `bad` vehicle file
    among them, every tenth on `other`), clean under AddressSanitizer and UBSan."""
    exe = tmp_path / "model_cycles"
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{GEN}", f"-I{_c_code()}", str(ROOT / "tests" / "c" / "model_cycles.c"),
                    "-ldl", "-lm", "-o", str(exe)], check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    env.pop("LD_PRELOAD", None)
    res = subprocess.run([str(exe), str(asan_dir / "binaries" / "linux64" / "VirtualKCRig.so"),
                          (asan_dir / "resources").as_uri(), str(bad), str(cycles), str(other)],
                         capture_output=True, text=True, env=env, timeout=900)
    assert res.returncode == 0, res.stdout + res.stderr[-3000:]
    assert f"{cycles} passed, 0 failed" in res.stdout
    assert "AddressSanitizer" not in res.stderr and "runtime error" not in res.stderr


def test_model_cycles_under_sanitizers(asan_build, tmp_path):
    """1000 cycles: instantiate, settle (or refuse a bad vehicle file, or load one with force-deflection
    tables), set-up, 60 steps, state replay, free."""
    bad = temp_vehicle({"front.spring.rate_N_per_mm": -1.0})
    # Every tenth cycle another vehicle: force-deflection tables on every axis of every bushing.
    tables = {f"{b}.{axis}_curve": [[0, 0], [0.5, 400], [1, 1200], [3, 9000]]
              for b in ("front.bushings.lca_front", "front.bushings.lca_rear", "front.bushings.arb",
                        "rear.bushings.pivot", "front.bushings.rack_mounts")
              for axis in ("axial", "radial", "torsional", "conical") if not (b.endswith("rack_mounts") and axis == "axial")}
    other = temp_vehicle(tables)
    run_model_cycles(asan_build, tmp_path, bad, 1000, other)


def test_a_split_step_that_fails_part_way_leaves_the_model_as_it_was(tmp_path):
    """The PI controller's sub-steps commit element history as they go; tests/c/test_substep_undo.c makes
    a later sub-step fail and checks that every committed value, body pose and the predictor's step are
    back (model_api.h: a failed step leaves the model unchanged), under AddressSanitizer and UBSan."""
    exe = tmp_path / "test_substep_undo"
    src = ROOT / "fmu" / "src"
    sources = [str(p) for p in sorted(src.glob("*.c"))] + [str(p) for p in sorted(GEN.glob("*.c"))]
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{src}", f"-I{GEN}", f"-I{_c_code()}",
                    str(ROOT / "tests" / "c" / "test_substep_undo.c"), *sources, "-lm", "-o", str(exe)], check=True)
    with FmuRun() as run:  # the FMU's resources folder holds the example vehicle
        resources = Path(run._dir) / "resources"
        env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
        env.pop("LD_PRELOAD", None)
        res = subprocess.run([str(exe), str(resources)], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr[-3000:]
    assert "failed in sub-step" in res.stdout and "undo: ok" in res.stdout
    assert "AddressSanitizer" not in res.stderr and "runtime error" not in res.stderr
