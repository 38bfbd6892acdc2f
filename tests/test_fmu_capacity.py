"""Storage sized from the assembled model (issue 12): no fixed cap on bodies, elements or unknowns.

- The example vehicle's unknown count (kinematic, table released), printed; it is the table-held count plus
  the table's three coordinates (counted by the FMU for each numbering it logs).
- tests/c/test_storage.c under AddressSanitizer and UBSan: a chain of bodies with bushings, joints and springs
  beyond every former cap (32 bodies, 160 elements, 256 unknowns) on the closed form of springs in series; a
  copy of its storage solving on to the same bits; out of memory at every allocation of an initialisation an
  error with a message, nothing leaked.
- FMU states of variable size: a state's bytes do not depend on the instance they came from (its pointers are
  not saved), and states of a model before and after initialisation restore into each other's instance.
"""

from __future__ import annotations

import os
import re
import subprocess
import zipfile
from pathlib import Path

from tests.conftest import FMU_PATH, require_built
from tests.fmu_harness import FmuRun, corner_names

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu" / "src"
GEN = ROOT / "fmu" / "build" / "gen"
SAN_FLAGS = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
             "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror"]
HELD = {"table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}


def _settled_unknowns(inputs: dict[str, int]) -> int:
    log: list[str] = []
    with FmuRun(parameters={"kinematic": True}, inputs=inputs, log=log):
        pass
    settled = [m for m in log if "settled:" in m]
    assert settled, log[-5:]
    return int(re.search(r"settled: (\d+) unknowns", settled[-1]).group(1))


def test_unknown_count_of_the_example_vehicle_is_printed() -> None:
    """Kinematic, table released: the most unknowns the example vehicle has (the issue quotes 107)."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    released = _settled_unknowns({})
    held = _settled_unknowns(HELD)
    print(f"example vehicle, kinematic: {released} unknowns with the table released, {held} with it held")
    assert released == held + 3


def _c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def test_a_model_beyond_every_former_cap_solves_on_the_closed_form(tmp_path: Path) -> None:
    """tests/c/test_storage.c (see the module's docstring) passes with no sanitizer report."""
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")

    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "fmu")
    exe = tmp_path / "test_storage"
    sources = [str(p) for p in sorted(SRC.glob("*.c"))] + [str(p) for p in sorted(GEN.glob("*.c"))]
    subprocess.run(["gcc", *SAN_FLAGS, f"-I{SRC}", f"-I{GEN}", f"-I{_c_code()}", str(ROOT / "tests" / "c" / "test_storage.c"),
                    *sources, "-lm", "-o", str(exe)], check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    env.pop("LD_PRELOAD", None)
    res = subprocess.run([str(exe), str(tmp_path / "fmu" / "resources"), "90"], capture_output=True, text=True,
                         env=env, timeout=600, check=False)
    out = res.stdout + res.stderr
    print(res.stdout)
    assert "AddressSanitizer" not in out and "LeakSanitizer" not in out and "runtime error" not in out, out[-4000:]
    assert res.returncode == 0 and re.search(r"storage: \d+ checks, 0 failed", res.stdout), out[-4000:]
    counts = re.search(r"chain: (\d+) bodies, (\d+) elements, (\d+) unknowns", res.stdout)
    assert counts and int(counts.group(1)) > 32 and int(counts.group(2)) > 160 and int(counts.group(3)) > 256


def _first_part(run: FmuRun) -> None:
    run.setup()
    for k in range(8):
        run.step(table_z=0.003 * k, handwheel_angle=0.04 * k)


def _rest(run: FmuRun) -> list[float]:
    for k in range(8, 20):
        run.step(table_z=0.003 * k, handwheel_angle=0.04 * k)
    return [run.get(n) for n in corner_names("toe") + corner_names("Fz") + ["solver.iterations"]]


def test_a_state_is_the_same_bytes_whatever_instance_holds_it() -> None:
    """Serialized in one instance, restored into another and serialized again: the same bytes (the pointers
    inside the model's block are re-fixed on restore, never saved), and the run goes on to the same bits."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with FmuRun() as a:
        _first_part(a)
        state = a.fmu.getFMUstate()
        blob = bytes(a.fmu.serializeFMUstate(state))
        a.fmu.freeFMUstate(state)
        t_saved, n_saved = a.time, a.step_count
        first = _rest(a)
    with FmuRun() as b:
        restored = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(restored)
        b.fmu.freeFMUstate(restored)
        again = b.fmu.getFMUstate()
        blob_b = bytes(b.fmu.serializeFMUstate(again))
        b.fmu.freeFMUstate(again)
        b.time, b.step_count = t_saved, n_saved
        second = _rest(b)
    assert blob_b == blob
    assert first == second


def test_states_before_and_after_initialisation_restore_into_each_others_instance() -> None:
    """A state of the model before initialisation (its header only) restored into an initialised instance
    and initialised again, and a settled state restored into an instance whose block is still the small one:
    each instance's block is resized to the state it takes, and the runs repeat bit for bit."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with FmuRun() as a:
        _first_part(a)
        settled = a.fmu.getFMUstate()
        settled_blob = bytes(a.fmu.serializeFMUstate(settled))
        a.fmu.freeFMUstate(settled)
        t_saved, n_saved = a.time, a.step_count
        first = _rest(a)
        # A fresh instance, its state taken before initialisation: restored here, then initialised again.
        from fmpy.fmi2 import FMU2Slave

        fresh = FMU2Slave(guid=a.md.guid, unzipDirectory=a._dir, modelIdentifier=a.md.coSimulation.modelIdentifier,
                          instanceName="fresh")
        fresh.instantiate(callbacks=a._callbacks, loggingOn=True)
        early = fresh.getFMUstate()
        early_blob = bytes(fresh.serializeFMUstate(early))
        fresh.freeFMUstate(early)
        assert len(early_blob) < len(settled_blob) / 2
        # The settled state into the instance that has only the small block.
        restored = fresh.deSerializeFMUstate(settled_blob)
        fresh.setFMUstate(restored)
        fresh.freeFMUstate(restored)
        state_b = fresh.getFMUstate()
        assert bytes(fresh.serializeFMUstate(state_b)) == settled_blob
        fresh.freeFMUstate(state_b)
        fresh.terminate()
        fresh.freeInstance()
        # The early state into the settled instance: back to before initialisation, then settle and run again.
        restored = a.fmu.deSerializeFMUstate(early_blob)
        a.fmu.setFMUstate(restored)
        a.fmu.freeFMUstate(restored)
        a.fmu.setupExperiment(startTime=0.0)
        a.fmu.enterInitializationMode()
        a.fmu.exitInitializationMode()
        a.time, a.step_count = 0.0, 0
        _first_part(a)
        assert (a.time, a.step_count) == (t_saved, n_saved)
        assert _rest(a) == first
