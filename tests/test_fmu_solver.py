"""The equilibrium solver: its kernels against known answers, every accepted step's residual
re-measured, and non-convergence as a recoverable fmi2Discard that the engine retries (capacity: the storage is
sized from the model, tests/test_fmu_capacity.py).

The C programs in tests/c are built from fmu/src with -fsanitize=address,undefined and must run
without a sanitizer report: test_lu.c (the dense LU), test_newton_linkage.c (Newton on a four-bar
linkage against its closed form), test_rotation_series.c (the rotation helpers' series against their
closed forms) and test_solver_residual.c (every accepted step of the model re-evaluated).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from kcengine import FmuError, Schedule, Segment, VirtualKCTestRig
from tests.conftest import FMU_PATH, require_built
from tests.fmu_harness import VEHICLE, FmuRun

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


def test_lu_factorisation_against_known_answers(tmp_path):
    """Hand-worked factors, known solutions (with row swaps, banded, arrow and dense up to the
    largest size) and the singular cases reported by the index of the vanishing pivot."""
    res = _run(_build(tmp_path, "test_lu.c"))
    assert res.returncode == 0 and re.search(r"lu: \d+ checks, 0 failed", res.stdout), res.stdout


def test_rotation_helpers_match_their_closed_forms_across_the_series_thresholds(tmp_path):
    """m3_exp, m3_log_sc and kc_asin_ratio (series below an angle: no sin, cos, atan2 on the step's hot
    path) against Rodrigues' formula, atan2 and asin, from 1e-9 to 1 rad, to a few units of round-off."""
    res = _run(_build(tmp_path, "test_rotation_series.c"))
    assert res.returncode == 0 and re.search(r"rotation series: \d+ checks, 0 failed", res.stdout), res.stdout


def test_newton_on_a_four_bar_linkage_matches_the_closed_form(tmp_path):
    """Rocker angle, coupler and pivot forces over a full crank revolution, with modified and full
    Newton; the reported residual is the measured one; a linkage left free is named as singular."""
    res = _run(_build(tmp_path, "test_newton_linkage.c"))
    assert res.returncode == 0 and re.search(r"linkage: \d+ checks, 0 failed", res.stdout), res.stdout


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


def _roll_jump(rate: float, roll: float) -> Schedule:
    """Set-up, then the table rolled by `roll` within one 10 ms sample, then held."""
    hold = {"coord_system_set": True, "table_z_mode": 1, "table_roll_mode": 1, "table_pitch_mode": 1}
    return Schedule.segments(
        [Segment("settle", 0.05), Segment("setup", 0.05, hold), Segment("roll", 0.01, {"table_roll": roll}),
         Segment("hold", 0.1, {"table_roll": roll})],
        sample_rate=rate,
    )


ROLL_JUMP = 0.05  # rad in one step: more than ITERATION_CAP Newton iterations from a held state, fewer in halves
ITERATION_CAP = {"solver_max_iterations": 15}
"""A lowered cap, so that a jump well inside the rig's range needs the retry: larger jumps (0.15 rad and
more) lift wheels off their pads, where the equilibrium the solver reaches depends on the path."""


def test_no_convergence_is_a_discard_naming_the_worst_residual(undamped):
    """Without the engine's retry the step fails with fmi2Discard (not fmi2Error), and the FMU's message
    names the worst residual, its unknown and the element contributing most."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), vehicle=undamped,
                          max_substeps=1, parameters=ITERATION_CAP) as rig:
        with pytest.raises(FmuError) as info:
            rig.run(_roll_jump(100.0, ROLL_JUMP))
        error = info.value
        assert error.function == "fmi2DoStep" and error.status_name == "fmi2Discard"
        assert error.time == pytest.approx(0.1)
        text = "\n".join(error.messages)
        assert re.search(r"t = 0\.11 s: no equilibrium after \d+ iterations: worst residual [-+.e\d]+ at \S+ .*"
                         r"largest contribution from element '\w+'", text), text
        # The instance is usable again: the next run starts from a reset.
        assert len(rig.run(_roll_jump(100.0, 0.0))) == 22


def test_a_discarded_step_is_retried_by_the_engine_and_equals_a_fine_run(undamped):
    """The roll jump through kcengine's default retry (fmi2Discard -> the step again in 2, 4, ...
    pieces from the restored state) gives, from the jump on, what a run at 1 kHz gives at the same
    times, to the solver's tolerance."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), vehicle=undamped,
                          parameters=ITERATION_CAP) as rig:
        coarse = rig.run(_roll_jump(100.0, ROLL_JUMP))
        fine = rig.run(_roll_jump(1000.0, ROLL_JUMP))
    assert coarse.metadata["discarded_steps"] > 0 and coarse.metadata["substeps"] > 0
    assert fine.metadata["discarded_steps"] == 0
    jump = 11  # sample index at t = 0.11 s, the end of the jump
    for quantity, atol in (("Fz", 1e-3), ("toe", 1e-6), ("camber", 1e-6), ("wc_z", 1e-5)):  # N, deg, mm
        for c in CORNERS:
            a = coarse.get_channel(f"{c}.{quantity}")[jump:]
            b = fine.get_channel(f"{c}.{quantity}")[10 * jump::10]
            np.testing.assert_allclose(a, b, rtol=0, atol=atol, err_msg=f"{c}.{quantity}")
    roll = coarse.get_channel("FL.Fz")[jump:] - coarse.get_channel("FR.Fz")[jump:]
    assert np.all(np.abs(roll) > 1000.0)  # the roll did transfer load: not a trivial comparison


def test_a_fatal_input_stays_an_error(undamped):
    """A communication step of more than 100000 table-controller periods is bad input, not a step
    size the importer should shrink: fmi2Error."""
    with FmuRun(vehicle_file=undamped, parameters={"ctrl_period": 1e-4}) as run:
        run.setup()
        run.set("table_z_mode", 2)
        run.set("ctrl_kind", 0)
        with pytest.raises(FMICallException) as info:
            run.fmu.doStep(currentCommunicationPoint=run.time, communicationStepSize=20.0)
        assert info.value.status == 3
    assert any("table-controller periods" in m for m in run.log)


def test_a_held_input_after_a_jump_is_not_predicted_to_jump_again(undamped):
    """The predictor extrapolates the last increments only while the inputs change as they did: after
    the roll jump the held table is predicted to stay, so the equilibrium of the held steps is found
    with no Newton iteration (before: each held step was predicted to jump on, and back, and took 14-21
    iterations from there)."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), vehicle=undamped) as rig:
        result = rig.run(_roll_jump(100.0, 0.03))
    iterations = result.get_channel("solver.iterations")
    assert iterations[11] > 0  # the jump itself is solved
    assert np.all(iterations[12:] == 0), iterations
    assert np.all(result.get_channel("solver.residual")[12:] <= 1e-4)


@pytest.mark.parametrize("roll", [0.01, -0.02])
def test_a_stale_tangent_that_contracts_poorly_is_refreshed(roll):
    """After a roll jump the tangent the jump ended with was built far from its answer (the steering
    assist's curve bends there): reused, it contracted the residual by only about 0.15 an iteration,
    just inside the refresh threshold, and each held step after the jump took 4 iterations with it. The
    solver now refreshes a stale tangent that would still need more than 3 iterations at the rate it
    shows, and the tangent built near the answer converges the held steps (the bushings' damping still
    moves them) in at most 2; every one within the tolerance, measured."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        result = rig.run(_roll_jump(100.0, roll))
    iterations = result.get_channel("solver.iterations")
    assert iterations[11] > 0  # the jump itself is solved
    assert iterations[12:].max() <= 2, iterations
    assert np.all(result.get_channel("solver.residual")[11:] <= 1e-4)
    load = result.get_channel("FL.Fz")[11:] - result.get_channel("FR.Fz")[11:]
    # The roll moved load: the body's left side up (+) lifts it off the left pads.
    assert np.all(np.sign(load) == -np.sign(roll)) and np.all(np.abs(load) > 50.0)
