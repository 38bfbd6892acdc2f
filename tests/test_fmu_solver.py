"""The equilibrium solver: its kernels against known answers, every accepted step's residual
re-measured, non-convergence as a recoverable fmi2Discard that the engine retries, and capacity.

The C programs in tests/c are built from fmu/src with -fsanitize=address,undefined and must run
without a sanitizer report: test_lu.c (the dense LU), test_newton_linkage.c (Newton on a four-bar
linkage against its closed form), test_solver_residual.c (every accepted step of the model
re-evaluated) and test_capacity.c (the model built with a small KC_MAX_DOF).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

from tests.conftest import require_built
from tests.fmu_harness import VEHICLE

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu" / "src"
GEN = ROOT / "fmu" / "build" / "gen"
C_TESTS = ROOT / "tests" / "c"
SAN_FLAGS = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
             "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror"]
SANITIZER_MARKERS = ("AddressSanitizer", "LeakSanitizer", "runtime error:")
CORNERS = ("FL", "FR", "RL", "RR")


def _fmpy_c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def _build(out: Path, test: str, *defines: str) -> Path:
    """tests/c/<test> linked with every model source (and the generated tables), sanitizers on."""
    require_built(GEN / "kc_variables.c", ".venv/bin/python fmu/build.py")
    sources = [str(p) for p in sorted(SRC.glob("*.c"))] + [str(p) for p in sorted(GEN.glob("*.c"))]
    exe = out / Path(test).stem
    subprocess.run(["gcc", *SAN_FLAGS, *defines, f"-I{SRC}", f"-I{GEN}", f"-I{_fmpy_c_code()}",
                    str(C_TESTS / test), *sources, "-lm", "-o", str(exe)], check=True)
    return exe


def _run(*args: str | Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    env.pop("LD_PRELOAD", None)
    res = subprocess.run([str(a) for a in args], capture_output=True, text=True, env=env, timeout=timeout)
    assert not any(m in res.stderr for m in SANITIZER_MARKERS), res.stderr[-3000:]
    return res


def _vehicle(tmp: Path, data: dict) -> Path:
    """A resources folder holding `data` as vehicle.json (the model's default vehicle file)."""
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "vehicle.json").write_text(json.dumps(data, indent=1))
    return tmp


def _undamped() -> dict:
    """The example vehicle without bushing damping: the equilibrium then depends on the inputs only,
    not on the step history, so a re-evaluated residual and a finer run are exact references."""
    data = json.loads(VEHICLE.read_text())
    for b in ("lca_front", "lca_rear", "arb"):
        data["front"]["bushings"][b]["damping_time_s"] = 0.0
    data["rear"]["bushings"]["pivot"]["damping_time_s"] = 0.0
    return data


@pytest.fixture(scope="module")
def undamped(tmp_path_factory) -> Path:
    return _vehicle(tmp_path_factory.mktemp("undamped"), _undamped()) / "vehicle.json"


@pytest.fixture(scope="module")
def residual_check(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("residual"), "test_solver_residual.c")


@pytest.mark.parametrize(
    ("scenario", "kinematic"),
    [("bounce", 0), ("bounce", 1), ("roll", 0), ("roll", 1), ("handwheel", 0)],
)
def test_every_accepted_step_has_a_measured_residual_below_the_tolerance(
    residual_check, undamped, scenario, kinematic
):
    """After every step the model accepts, the residual of every unknown is evaluated afresh at the
    accepted state: it is within solver_tolerance, and solver.residual reports it (issue 8, item 4:
    before, steps were accepted on a residual predicted from the contraction, up to 40x too high)."""
    res = _run(residual_check, undamped.parent, undamped, scenario, kinematic)
    line = res.stdout.strip().splitlines()[-1]
    assert res.returncode == 0, res.stdout[-2000:]
    assert re.search(r"above tolerance 0,.*misreported 0$", line), line
