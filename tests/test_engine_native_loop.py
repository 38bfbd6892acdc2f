"""The C step loop (kcengine/native/steploop.c) against kcengine's Python step loop.

Both loops run the same schedules on the same instance and must give identical results bit for bit:
on the empty FMU (every input read back after each step) and on the real FMU (a bounce test with
its set-up events). Failures, warnings and discards are provoked by C-level test doubles: the plan
gets the address of a ctypes callback in place of one FMI function (a double set on the FMPy
instance instead makes the rig fall back to the Python loop, which is checked too).

``test_native_loop_under_sanitizers`` runs this file again in a child pytest with the library built
with -fsanitize=address,undefined (``KCRIG_TEST_NATIVE_LIBRARY`` names it there).
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import struct
import subprocess
import sys
from ctypes import CFUNCTYPE, POINTER, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import numpy as np
import pytest

from kcengine import FmuError, Schedule, VirtualKCTestRig, native
from kcengine.plan.standard import bounce_schedule
from tests.conftest import require_built

REPO = Path(__file__).resolve().parents[1]
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
FULL_FMU = REPO / "fmu" / "build" / "VirtualKCRig.fmu"
LIBRARY_ENV = "KCRIG_TEST_NATIVE_LIBRARY"
SANITIZE_FLAGS = ("-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")
SANITIZER_MARKERS = ("AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer", "runtime error:")

_ARRAY_FN = {
    "Real": CFUNCTYPE(c_int, c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)),
    "Integer": CFUNCTYPE(c_int, c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)),
}
PROTOTYPES = {
    "fmi2DoStep": CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int),
    "fmi2SetReal": _ARRAY_FN["Real"],
    "fmi2GetReal": _ARRAY_FN["Real"],
    "fmi2SetInteger": _ARRAY_FN["Integer"],
    "fmi2GetInteger": _ARRAY_FN["Integer"],
    "fmi2SetBoolean": _ARRAY_FN["Integer"],
    "fmi2GetBoolean": _ARRAY_FN["Integer"],
}


@pytest.fixture(scope="module")
def lib():
    """The library under test: the package's own, or the sanitizer build in the child run."""
    path = os.environ.get(LIBRARY_ENV)
    if path:
        loaded = native.load_library(path)
        saved = native.load
        native.load = lambda: loaded
        yield loaded
        native.load = saved
        return
    loaded = native.load()
    if loaded is None:
        pytest.fail(f"the native step loop is unavailable: {native.unavailable_reason()}")
    yield loaded


@pytest.fixture(scope="module")
def empty_rig(lib):
    with VirtualKCTestRig(require_built(EMPTY_FMU, ".venv/bin/python fmu/build.py --variant empty")) as rig:
        yield rig


@pytest.fixture
def loop_calls(monkeypatch):
    """The first steps of every call of the C loop (StepLoop.run) in this test."""
    calls: list[int] = []
    run = native.StepLoop.run

    def spy(self, first_step=0, end_step=None):
        calls.append(first_step)
        return run(self, first_step, end_step)

    monkeypatch.setattr(native.StepLoop, "run", spy)
    return calls


def replace_in_c(monkeypatch, name, make):
    """Give the C loop ``make(real)`` in place of the FMU's ``name``; ``real`` calls the FMU's own."""
    addresses = native.function_addresses
    keep = []

    def patched(dll):
        out = addresses(dll)
        real = PROTOTYPES[name](out[name])
        callback = PROTOTYPES[name](make(real))
        keep.append(callback)
        out[name] = ctypes.cast(callback, c_void_p).value
        return out

    monkeypatch.setattr(native, "function_addresses", patched)
    return keep


def bits(a):
    a = np.ascontiguousarray(a)
    return a.view(np.uint64 if a.dtype.itemsize == 8 else np.uint32)


def assert_identical(a, b):
    assert [ch.number for ch in a.channels] == [ch.number for ch in b.channels]
    for ch in a.channels:
        np.testing.assert_array_equal(bits(a.get_channel(ch.number)), bits(b.get_channel(ch.number)), ch.name)
    assert sorted(a.inputs) == sorted(b.inputs)
    for name in a.inputs:
        np.testing.assert_array_equal(bits(a.inputs[name]), bits(b.inputs[name]), name)
    assert a.setup_offsets.keys() == b.setup_offsets.keys()
    for name, value in a.setup_offsets.items():
        assert bits(np.array([value])) == bits(np.array([b.setup_offsets[name]])), name
    for key in ("setup_sample", "fmu_warnings", "discarded_steps", "substeps"):
        assert a.metadata[key] == b.metadata[key], key
    assert list(a.log) == list(b.log)


def both_loops(rig, schedule, record_inputs=True):
    """(C loop result, Python loop result) of the same schedule on the same instance."""
    try:
        rig.native_loop = True
        native_result = rig.run(schedule, record_inputs=record_inputs)
        rig.native_loop = False
        python_result = rig.run(schedule, record_inputs=record_inputs)
    finally:
        rig.native_loop = True
    return native_result, python_result


def event_schedule(catalog):
    """Real inputs on ramps, Integer and Boolean events on and between samples."""
    times = [0.0, 0.3, 0.7, 1.0]
    return Schedule(
        stop_time=1.0,
        sample_rate=50.0,
        inputs={"table_z": (times, [0.0, 0.05, -0.02, 0.01]), "handwheel_angle": ([0.0, 1.0], [0.0, 2.0])},
        events=[
            (0.0, "table_z_mode", 1),
            (0.42, "table_roll_mode", 1),
            (0.5, "coord_system_set", True),
            (0.61, "table_roll_mode", 0),
            (0.8, "coord_system_set", False),
        ],
        variables=catalog,
    )


def small_schedule(rig, stop_time=0.1):
    return Schedule(
        stop_time=stop_time,
        sample_rate=100.0,
        inputs={"table_z": ([0, stop_time], [0, 0.01])},
        variables=rig.catalog,
    )


# ---------------------------------------------------------------------------------------------- build


def test_library_builds_from_a_clean_state(tmp_path, monkeypatch):
    if os.environ.get(LIBRARY_ENV):
        pytest.skip("the parent run builds the libraries")
    monkeypatch.setattr(native, "LIBRARY", tmp_path / "lib" / "libkcsteploop.so")
    monkeypatch.setattr(native, "_STATE", {})
    lib = native.load()  # nothing there yet: load builds it
    assert lib is not None, native.unavailable_reason()
    assert native.LIBRARY.is_file() and lib.kc_steploop_abi() == native.ABI
    assert not list(native.LIBRARY.parent.glob("*.tmp"))

    out = tmp_path / "cli" / "libkcsteploop.so"
    cli = [sys.executable, str(REPO / "tools" / "build_native.py"), "-o", str(out)]
    first = subprocess.run(cli, capture_output=True, text=True, check=False)
    assert first.returncode == 0 and out.is_file(), first.stdout + first.stderr
    again = subprocess.run(cli, capture_output=True, text=True, check=False)
    assert again.returncode == 0 and "up to date" in again.stdout
    assert native.load_library(out).kc_steploop_abi() == native.ABI


def test_build_failure_is_a_clear_error(tmp_path, monkeypatch):
    if os.environ.get(LIBRARY_ENV):
        pytest.skip("no compiler runs in the child")
    with pytest.raises(native.NativeBuildError, match="failed"):
        native.build(tmp_path / "x.so", ("-DKC_STEPLOOP_ABI=",))  # a bad macro breaks the compile
    assert not list(tmp_path.iterdir())  # no half-written library left behind
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(native.NativeBuildError, match="no C compiler"):
        native.build(tmp_path / "x.so")


# ---------------------------------------------------------------------------------------------- results


def test_identical_results_on_the_empty_fmu(empty_rig, loop_calls):
    schedule = event_schedule(empty_rig.catalog)
    c_result, py_result = both_loops(empty_rig, schedule)
    assert loop_calls == [0]  # the C loop ran the whole first run in one call, the second run not at all
    assert_identical(c_result, py_result)
    # the inputs really reached the FMU at the right samples (the empty model only echoes them)
    roll_mode, coord_set = c_result.inputs["table_roll_mode"], c_result.inputs["coord_system_set"]
    assert c_result.inputs["table_z_mode"][0] == 1
    assert (roll_mode[20], roll_mode[21], roll_mode[30], roll_mode[31]) == (0, 1, 1, 0)  # 0.42 s, 0.61 s
    assert (coord_set[24], coord_set[25], coord_set[39], coord_set[40]) == (0, 1, 1, 0)  # 0.5 s, 0.8 s
    np.testing.assert_array_equal(c_result.inputs["handwheel_angle"], 2.0 * schedule.times)


def test_chunks_of_steps_give_the_same_results(empty_rig, loop_calls, monkeypatch):
    """The rig runs the C loop in chunks; the Integer/Boolean change lists resume mid-list (steps 20
    and 30 start chunks of 5 and set the changes of samples 21 and 31)."""
    schedule = event_schedule(empty_rig.catalog)
    whole = empty_rig.run(schedule, record_inputs=True)
    monkeypatch.setattr("kcengine.run.rig._NATIVE_CHUNK", 5)
    chunked = empty_rig.run(schedule, record_inputs=True)
    assert loop_calls == [0, *range(0, schedule.n_steps, 5)]
    assert_identical(chunked, whole)


def test_identical_results_on_the_real_fmu_bounce(lib, loop_calls):
    with VirtualKCTestRig(require_built(FULL_FMU, ".venv/bin/python fmu/build.py")) as rig:
        schedule = bounce_schedule(amplitude_m=0.05, period_s=4.0, cycles=1, sample_rate=50.0)
        assert any(name == "coord_system_set" for _, name, _ in schedule.events)
        c_result, py_result = both_loops(rig, schedule)
        assert_identical(c_result, py_result)
        c_plain, py_plain = both_loops(rig, schedule, record_inputs=False)
        assert_identical(c_plain, py_plain)
        assert loop_calls.count(0) == 2  # both first runs went through the C loop
    for ch in c_result.channels:  # reading the inputs back changes no output
        np.testing.assert_array_equal(bits(c_plain.get_channel(ch.number)), bits(c_result.get_channel(ch.number)))
    assert np.ptp(c_result.get_channel("FL toe")) > 0.0  # the vehicle moved: the comparison is not of zeros


def test_python_loop_is_used_when_the_c_loop_cannot_be(empty_rig, lib, loop_calls, monkeypatch):
    schedule = small_schedule(empty_rig)
    empty_rig.run(schedule)
    assert loop_calls == [0]
    real_step = empty_rig._fmu.fmi2DoStep
    monkeypatch.setattr(empty_rig._fmu, "fmi2DoStep", lambda *args: real_step(*args))  # a double on the instance
    empty_rig.run(schedule)
    monkeypatch.delattr(empty_rig._fmu, "fmi2DoStep")
    monkeypatch.setattr(empty_rig, "native_loop", False)
    empty_rig.run(schedule)
    assert loop_calls == [0]
    with VirtualKCTestRig(EMPTY_FMU, logging=True) as logging_rig:  # per-step debug lines: Python loop
        logging_rig.run(schedule)
    assert loop_calls == [0]


# ---------------------------------------------------------------------------------------------- failures


def wrong_time_at(call_number):
    """A doStep double: call ``call_number`` passes a wrong time, so the FMU fails and logs why."""

    def make(real):
        calls = {"n": 0}

        def do_step(component, t, h, flag):
            calls["n"] += 1
            return real(component, t + (1.0 if calls["n"] == call_number else 0.0), h, flag)

        return do_step

    return make


def test_step_error_mid_run_names_the_step_like_the_python_loop(empty_rig, monkeypatch, loop_calls):
    schedule = small_schedule(empty_rig)
    raw = PROTOTYPES["fmi2DoStep"](native.function_addresses(empty_rig._fmu.dll)["fmi2DoStep"])
    replace_in_c(monkeypatch, "fmi2DoStep", wrong_time_at(3))
    with pytest.raises(FmuError) as c_info:
        empty_rig.run(schedule)
    error = c_info.value
    assert error.function == "fmi2DoStep" and error.status == 3 and error.time == pytest.approx(0.02)
    assert "step 3 of 10" in error.detail and "from t = 0.02 s to t = 0.03 s" in error.detail
    assert error.messages and "currentCommunicationPoint" in error.messages[-1]
    assert loop_calls == [0]

    # the same failure through the Python loop (a double on the instance) gives the same error
    monkeypatch.setattr(empty_rig._fmu, "fmi2DoStep", wrong_time_at(3)(raw))
    with pytest.raises(FmuError) as py_info:
        empty_rig.run(schedule)
    assert str(py_info.value) == str(error)
    assert py_info.value.messages == error.messages and py_info.value.detail == error.detail

    monkeypatch.undo()
    assert len(empty_rig.run(schedule)) == 11  # the next run resets the instance and works


@pytest.mark.parametrize(
    ("name", "call_number", "sample", "function"),
    [
        ("fmi2SetReal", 4, 4, "fmi2SetReal"),  # one call per sample
        ("fmi2SetInteger", 1, 4, "fmi2SetInteger"),  # only at the change, sample 4
        ("fmi2GetReal", 7, 4, "fmi2GetReal"),  # per sample: the outputs, then the inputs read back
        ("fmi2GetInteger", 8, 4, "fmi2Get (inputs)"),
    ],
)
def test_set_and_get_errors_name_the_sample(empty_rig, monkeypatch, name, call_number, sample, function):
    """A failing call of a sample: the FMU's own message, the function and the sample in the error."""
    bad_vr = (c_uint * 1)(10**6)
    scratch = (c_double * 1)() if "Real" in name else (c_int * 1)()

    def make(real):
        calls = {"n": 0}

        def fn(component, vr, nvr, values):
            calls["n"] += 1
            if calls["n"] == call_number:
                return real(component, bad_vr, 1, scratch)  # the FMU refuses and logs the reason
            return real(component, vr, nvr, values)

        return fn

    keep = replace_in_c(monkeypatch, name, make)
    schedule = Schedule(
        stop_time=0.1,
        sample_rate=100.0,
        inputs={"table_z": ([0, 0.1], [0, 0.01])},
        events=[(0.0, "table_z_mode", 1), (0.035, "table_z_mode", 0)],
        variables=empty_rig.catalog,
    )
    # only the C loop calls the double (initialisation goes through FMPy), so the counts start at step 0
    with pytest.raises(FmuError) as info:
        empty_rig.run(schedule, record_inputs=True)
    assert keep, "the C loop did not get the double"
    error = info.value
    assert (error.function, error.status) == (function, 3)
    assert f"sample {sample} of 10 (t = {schedule.times[sample]:.6g} s)" == error.detail
    assert error.time == pytest.approx(schedule.times[sample - 1])
    assert error.messages and "is not a" in error.messages[-1] and "value reference" in error.messages[-1]
    monkeypatch.undo()
    assert len(empty_rig.run(schedule)) == 11


def test_warning_steps_hand_back_and_resume(empty_rig, monkeypatch, loop_calls):
    def make(real):
        calls = {"n": 0}

        def do_step(component, t, h, flag):
            calls["n"] += 1
            status = real(component, t, h, flag)
            return 1 if calls["n"] in (3, 7) and status == 0 else status

        return do_step

    schedule = small_schedule(empty_rig)
    expected = empty_rig.run(schedule, record_inputs=True)
    loop_calls.clear()
    replace_in_c(monkeypatch, "fmi2DoStep", make)
    result = empty_rig.run(schedule, record_inputs=True)
    assert loop_calls == [0, 3, 7]
    assert_identical(result, expected)


def discard_at(call_number):
    """A doStep double that discards call ``call_number`` without stepping (the FMU time stays)."""

    def make(real):
        calls = {"n": 0}

        def do_step(component, t, h, flag):
            calls["n"] += 1
            return 2 if calls["n"] == call_number else real(component, t, h, flag)

        return do_step

    return make


def test_discarded_step_is_retried_then_the_c_loop_resumes(empty_rig, monkeypatch, loop_calls):
    schedule = small_schedule(empty_rig)
    raw = PROTOTYPES["fmi2DoStep"](native.function_addresses(empty_rig._fmu.dll)["fmi2DoStep"])
    retried = []
    retry = VirtualKCTestRig._retry_step

    def spy(self, k, t_list, real_in):
        retried.append(k)
        return retry(self, k, t_list, real_in)

    monkeypatch.setattr(VirtualKCTestRig, "_retry_step", spy)
    replace_in_c(monkeypatch, "fmi2DoStep", discard_at(5))
    c_result = empty_rig.run(schedule, record_inputs=True)
    assert retried == [4] and loop_calls == [0, 5]
    assert c_result.metadata["discarded_steps"] == 1 and c_result.metadata["substeps"] == 2
    np.testing.assert_allclose(c_result.inputs["table_z"], 0.1 * schedule.times, atol=1e-15)

    # the Python loop with the same double on the instance: the same result, bit for bit
    monkeypatch.setattr(empty_rig._fmu, "fmi2DoStep", discard_at(5)(raw))
    py_result = empty_rig.run(schedule, record_inputs=True)
    assert retried == [4, 4] and loop_calls == [0, 5]
    assert_identical(c_result, py_result)


def test_discard_without_retry_fails(lib, monkeypatch):
    with VirtualKCTestRig(EMPTY_FMU, max_substeps=0) as rig:
        replace_in_c(monkeypatch, "fmi2DoStep", discard_at(5))
        with pytest.raises(FmuError) as info:
            rig.run(small_schedule(rig))
    assert info.value.status == 2 and info.value.status_name == "fmi2Discard"
    assert info.value.function == "fmi2DoStep" and "step 5 of 10" in info.value.detail


def test_a_failing_retry_names_the_step(empty_rig, monkeypatch):
    def retry_fails(self, k, t_list, real_in):
        from fmpy.fmi1 import FMICallException

        raise FMICallException("fmi2DoStep", 3)

    monkeypatch.setattr(VirtualKCTestRig, "_retry_step", retry_fails)
    replace_in_c(monkeypatch, "fmi2DoStep", discard_at(2))
    with pytest.raises(FmuError) as info:
        empty_rig.run(small_schedule(empty_rig))
    assert (info.value.function, info.value.status) == ("fmi2DoStep", 3)
    assert "step 2 of 10" in info.value.detail


# ---------------------------------------------------------------------------------------------- the C API


def test_plan_checks(empty_rig, lib):
    """Plans the C loop must refuse (it trusts the memory it is given, so Python checks shapes)."""
    vr = (c_uint * 2)(0, 1)
    functions = native.function_addresses(empty_rig._fmu.dll)
    table = np.zeros((3, 2))
    ints = np.zeros((3, 0), dtype=np.int32)
    inputs = [("Real", vr, 2, table, None), ("Integer", vr, 0, ints, None), ("Boolean", vr, 0, ints, None)]
    with pytest.raises(ValueError, match="C-contiguous"):
        native.StepLoop(lib, functions, 1, 0.0, 0.1, 5, inputs, [])  # 3 rows for 5 steps
    with pytest.raises(ValueError, match="float64"):
        native.StepLoop(lib, functions, 1, 0.0, 0.1, 2, [("Real", vr, 2, table.astype(np.float32), None),
                                                         *inputs[1:]], [])
    with pytest.raises(ValueError, match="increasing"):
        native.StepLoop(lib, functions, 1, 0.0, 0.1, 2,
                        [inputs[0], ("Integer", vr, 0, ints, np.array([2, 1])), inputs[2]], [])
    loop = native.StepLoop(lib, functions, None, 0.0, 0.1, 2, inputs, [])  # no component
    with pytest.raises(ValueError, match="rejected"):
        loop.run(0)
    loop = native.StepLoop(lib, functions, empty_rig._fmu.component, 0.0, 0.1, 2, inputs, [])
    with pytest.raises(ValueError, match="rejected"):
        loop.run(3)  # past the last step
    with pytest.raises(ValueError, match="rejected"):
        loop.read_sample(3)
    assert lib.kc_step_loop(None, 0, 1, None) == -1
    with pytest.raises(ValueError, match="rejected"):
        loop.run(2, 1)  # ends before it starts


def test_native_loop_under_sanitizers(tmp_path):
    """This file and tests/test_native_numtext.py again, in a child pytest, with the library built with
    -fsanitize=address,undefined."""
    if os.environ.get(LIBRARY_ENV):
        pytest.skip("already the sanitizer run")
    if shutil.which("gcc") is None:
        pytest.fail("gcc was not found on PATH: the sanitizer run needs gcc with libasan and libubsan")
    asan_lib = native.build(tmp_path / "libkcsteploop-asan.so", SANITIZE_FLAGS)
    runtime = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True,
                             check=True).stdout.strip()
    env = dict(
        os.environ,
        LD_PRELOAD=runtime,
        ASAN_OPTIONS="detect_leaks=0:halt_on_error=1",  # the interpreter itself does not free everything
        UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1",
        **{LIBRARY_ENV: str(asan_lib)},
    )
    proc = subprocess.run(
        # --capture=sys: a sanitizer report written to fd 2 as the child dies must reach this pipe
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--capture=sys", str(Path(__file__)),
         str(REPO / "tests" / "test_native_numtext.py")],  # numtext.c's own tests, in the same library
        capture_output=True, text=True, env=env, cwd=REPO, check=False, timeout=900,
    )
    output = proc.stdout + proc.stderr
    markers = [m for m in SANITIZER_MARKERS if m in output]
    assert not markers, f"sanitizer report ({', '.join(markers)}):\n{output[-6000:]}"
    assert proc.returncode == 0, output[-6000:]
    assert " passed" in output and " failed" not in output


# ---------------------------------------------------------------------- numtext.c: the CSV number text
def _significant_digits(text: str) -> int:
    mantissa = text.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa.rstrip("0")) or 1


def test_number_text_reads_back_bit_for_bit(lib):
    """numtext.c: every double's text reads back to the same bits through Python's float (an
    independent, correctly rounding reader), with at most 17 significant digits, and with the digits
    of the shortest text (Python's repr) when that has at most 16."""
    rng = np.random.default_rng(9)
    powers = np.concatenate([2.0 ** np.arange(-150.0, 150.0), 10.0 ** np.arange(-45.0, 46.0)])
    values = np.concatenate([
        rng.integers(0, 2**64, 20000, dtype=np.uint64).view(np.float64),  # any bit pattern
        rng.standard_normal(20000) * 10.0 ** rng.integers(-45, 46, 20000),  # inside and outside the fast path
        [round(v, d) for v, d in zip(rng.standard_normal(5000) * 1e3, rng.integers(0, 12, 5000))],  # short
        powers, np.nextafter(powers, 0.0), np.nextafter(powers, np.inf),  # where the gaps change
        [0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -5e-324, 2.2250738585072014e-308,
         2.225073858507201e-308, 1.7976931348623157e308, 0.1, 0.3, 1 / 3, 1e16, 1e17, 9.999999999999999e16,
         99999999999999990.0, 1e-5, 1e-4, 123456789012345680.0, 1e23, 8.41e21, 5e-310],
    ])
    text = b"".join(bytes(chunk) for chunk in native.format_rows(lib, values, np.empty((values.size, 0))))
    lines = text.decode("ascii").split("\n")
    assert lines[-1] == "" and len(lines) == values.size + 1
    bad = []
    for value, line in zip(values.tolist(), lines):
        back = float(line)
        same = math.isnan(back) if math.isnan(value) else struct.pack("<d", back) == struct.pack("<d", value)
        if not same:
            bad.append((value, line))
            continue
        if math.isfinite(value) and value != 0.0:
            digits, shortest = _significant_digits(line), _significant_digits(repr(value))
            assert digits <= 17, (value, line)
            # the fast path (1e-30 .. 2^52: no value there lies halfway between short decimals) finds
            # the shortest text whenever it has at most 16 digits; at a power of two it looks only
            # within the smaller gap below (repr also uses the larger one above)
            if shortest <= 16 and 1e-30 < abs(value) < 2.0**52 and math.frexp(value)[0] not in (0.5, -0.5):
                assert digits == shortest, (value, line)
    assert not bad, f"{len(bad)} values do not read back, e.g. {bad[:5]}"
    assert lines[values.size - 24 : values.size - 18] == ["0", "-0", "nan", "nan", "inf", "-inf"]


_DIGITS_CHECK = r"""
#include <stdio.h>
#include "%s"
int main(void) {
    char slow[8];
    for (uint32_t v = 0; v < 100000000u; v++) {
        uint32_t w = v;
        for (int i = 7; i >= 0; i--) { slow[i] = (char)('0' + w %% 10u); w /= 10u; }
        uint64_t word = digit_word(v), a, b;
        digits16(v, 99999999u - v, &a, &b);
        uint32_t u = 99999999u - v;
        char other[8];
        for (int i = 7; i >= 0; i--) { other[i] = (char)('0' + u %% 10u); u /= 10u; }
        if (memcmp(&word, slow, 8) != 0 || memcmp(&a, slow, 8) != 0 || memcmp(&b, other, 8) != 0) {
            printf("%%u\n", v);
            return 1;
        }
    }
    return 0;
}
"""


def test_number_text_digits_of_every_eight_digit_number(tmp_path):
    """numtext.c's digits by fixed-point multiplication (digit_word, and digits16 two numbers at a
    time) against division by ten, for every one of the 10^8 values they are given (numtext.c
    itself included into a small C program)."""
    source = tmp_path / "digits.c"
    source.write_text(_DIGITS_CHECK % (REPO / "kcengine" / "native" / "numtext.c"), encoding="utf-8")
    program = tmp_path / "digits"
    subprocess.run(["gcc", *[f for f in native.CFLAGS if f not in ("-shared", "-fPIC")], "-Wno-unused-function",
                    str(source), "-o", str(program), "-lm"], check=True, capture_output=True, text=True)
    done = subprocess.run([str(program)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"digits8 differs at {done.stdout.strip()}"


def test_number_text_of_whole_numbers_is_their_decimal_digits(lib):
    """Whole numbers below 2^53 (each digit position random) come out as Python's int text: every digit
    in its place."""
    rng = np.random.default_rng(21)
    values = np.concatenate([
        rng.integers(0, 10 ** rng.integers(1, 16, 200000), dtype=np.int64),  # 1 .. 15 digits
        rng.integers(10**15, 2**53, 20000, dtype=np.int64),  # 16 digits
    ]).astype(np.float64)
    text = b"".join(bytes(c) for c in native.format_rows(lib, values, np.empty((values.size, 0)))).decode()
    assert text.split("\n")[:-1] == [str(int(v)) for v in values.tolist()]


def test_number_text_rows_and_capacity(lib):
    """Rows are the first column, then the table's, comma-separated, one line each; a buffer smaller
    than the documented bound is refused before anything is written."""
    table = np.array([[1.5, -2.0], [0.25, 1e-300]])
    text = b"".join(bytes(c) for c in native.format_rows(lib, np.array([0.0, 0.01]), table)).decode()
    assert text == "0,1.5,-2\n0.01,0.25,1e-300\n"
    assert b"".join(bytes(c) for c in native.format_rows(lib, np.empty(0), np.empty((0, 3)))) == b""
    buffer = ctypes.create_string_buffer(64)
    values = (c_double * 3)(1.0, 2.0, 3.0)
    size = int(lib.kc_numtext_max())
    assert lib.kc_format_rows(values, values, 1, 2, b",", b"\n", None, buffer, 3 * size - 1) == ctypes.c_size_t(-1).value
    assert buffer.raw == b"\0" * 64
    assert lib.kc_format_rows(values, values, 1, 0, b",", b"\n", None, buffer, size) == 2 and buffer.raw[:2] == b"1\n"
    with pytest.raises(ValueError, match="n values and n x m"):
        list(native.format_rows(lib, np.zeros(3), np.zeros((2, 2))))
    assert b"".join(bytes(c) for c in native.format_rows(lib, None, table, " ", ";")) == b"1.5 -2;0.25 1e-300;"
    with pytest.raises(ValueError, match="one ASCII character each"):
        list(native.format_rows(lib, None, table, ", "))


def test_number_text_of_repeated_values_is_copied_exactly(lib, monkeypatch):
    """A value with the bits of the one above it is copied from the row before (constant channels,
    held segments), across the text buffer's chunks too: every cell still reads back to its own bits,
    the text equals the cell's own text (formatted alone), and a value equal to its left neighbour
    or equal in value but not in bits (0 and -0, two NaN payloads) is not mistaken for a repeat."""
    monkeypatch.setattr(native, "_FORMAT_CHUNK_BYTES", 7 * 5 * int(lib.kc_numtext_max()))  # 7 rows a chunk
    rng = np.random.default_rng(5)
    pool = np.array([0.0, -0.0, np.nan, 1.0, 0.1, -2.5e-7, 1e300, 5e-324, np.inf])
    pool = np.concatenate([pool, np.array([0x7FF8000000000001], dtype=np.uint64).view(np.float64)])
    table = pool[rng.integers(0, pool.size, (200, 4))]
    table[rng.random((200, 4)) < 0.7] = np.nan  # runs of repeats
    table[:, 1] = table[:, 0]  # equal to the left neighbour
    table[::3, 3] = rng.standard_normal(67)
    time = np.arange(200) * 0.01
    lines = b"".join(bytes(c) for c in native.format_rows(lib, time, table)).decode().splitlines()
    assert len(lines) == 200
    for row, line in zip(table, lines, strict=True):
        cells = line.split(",")
        back = np.array([float(c) for c in cells[1:]])
        assert np.array_equal(back.view(np.uint64), row.view(np.uint64)) or all(
            (math.isnan(a) and math.isnan(b)) or struct.pack("<d", a) == struct.pack("<d", b)
            for a, b in zip(back.tolist(), row.tolist(), strict=True)
        ), (row, line)
        alone = [b"".join(bytes(c) for c in native.format_rows(lib, None, np.array([[v]]))).decode().strip()
                 for v in row.tolist()]
        assert cells[1:] == alone, (row, line)


def test_number_text_of_a_column_is_python_repr_laid_out_in_lines(lib, monkeypatch):
    """kc_format_column (the XML writer's numbers): a strided column of a table, N values a line, reads
    back bit for bit; its text is each value's own text (formatted alone) joined by Python, including
    repeats (copied from the value before) across the buffer's chunks, 0 and -0 and NaN payloads
    side by side; a buffer below the bound is refused before anything is written."""
    monkeypatch.setattr(native, "_FORMAT_CHUNK_BYTES", 3 * 4 * int(lib.kc_numtext_max()))  # 3 lines a chunk
    rng = np.random.default_rng(11)
    pool = np.array([0.0, -0.0, np.nan, 1.0, 0.1, -2.5e-7, 1e300, 5e-324, -np.inf])
    pool = np.concatenate([pool, np.array([0x7FF8000000000001], dtype=np.uint64).view(np.float64)])
    table = pool[rng.integers(0, pool.size, (101, 5))]
    table[rng.random((101, 5)) < 0.5] = 0.1  # runs of repeats
    table[::4, 2] = rng.standard_normal(26)
    for column in (table[:, 2], np.ascontiguousarray(table[:, 2]), table[::-1, 2]):  # strided, contiguous, reversed
        text = b"".join(bytes(c) for c in native.format_column(lib, column, 4)).decode("ascii")
        values = np.asarray(column, dtype=np.float64).tolist()
        alone = [b"".join(bytes(c) for c in native.format_rows(lib, None, np.array([[v]]))).decode().strip()
                 for v in values]
        assert text == "\n".join(" ".join(alone[i : i + 4]) for i in range(0, len(alone), 4))
        back = [float(t) for t in text.split()]
        assert all((math.isnan(a) and math.isnan(b)) or struct.pack("<d", a) == struct.pack("<d", b)
                   for a, b in zip(back, values, strict=True))
    assert b"".join(bytes(c) for c in native.format_column(lib, np.empty(0), 4)) == b""
    buffer = ctypes.create_string_buffer(64)
    values = (c_double * 2)(1.0, 2.0)
    size = int(lib.kc_numtext_max())
    assert lib.kc_format_column(values, 2, 1, 4, b" ", b"\n", buffer, 2 * size - 1) == ctypes.c_size_t(-1).value
    assert buffer.raw == b"\0" * 64
    assert lib.kc_format_column(values, 2, 1, 1, b" ", b";", buffer, 2 * size) == 3 and buffer.raw[:3] == b"1;2"
    with pytest.raises(ValueError, match="n values and per_line"):
        list(native.format_column(lib, table, 4))


def test_scale_runs_matches_the_column_by_column_product(lib):
    """steploop.c's kc_scale_runs (the result's channels from an output table in one pass) gives the
    values of the product taken column by column, the Python fallback too; a run that does not fit
    is refused before C sees it."""
    rng = np.random.default_rng(3)
    src = rng.standard_normal((57, 9))
    scales = rng.standard_normal(7)
    runs = np.array([(0, 2, 3), (3, 0, 1), (5, 7, 2)])
    expected = np.full((57, 7), np.nan)
    for a, b, n in runs:
        for c in range(n):
            expected[:, a + c] = src[:, b + c] * scales[a + c]
    for library in (lib, None):
        dst = np.full((57, 7), np.nan)
        native.scale_runs(library, src, dst, runs, scales)
        np.testing.assert_array_equal(dst.view(np.uint64), expected.view(np.uint64))  # column 4 untouched
    with pytest.raises(ValueError, match="do not fit"):
        native.scale_runs(lib, src, np.empty((57, 7)), np.array([(5, 7, 3)]), scales)


def test_a_library_from_older_sources_is_refused_not_half_used(tmp_path):
    """A library with the right ABI number but a function missing (built from older sources and
    copied, or with a kept mtime) is a NativeBuildError, which load() turns into a rebuild or the
    Python loop; before, ctypes' AttributeError escaped from every run."""
    from kcengine import native

    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a C compiler is part of the set-up"
    src = tmp_path / "old.c"
    src.write_text(f"int kc_steploop_abi(void) {{ return {native.ABI}; }}\n", encoding="utf-8")
    lib = tmp_path / "libold.so"
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    with pytest.raises(native.NativeBuildError, match="rebuild it"):
        native.load_library(lib)
