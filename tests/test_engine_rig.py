"""VirtualKCTestRig plumbing against the EMPTY FMU (same variables, a model that computes nothing).

The empty model leaves every output at zero, so alignment is checked on the inputs: with
``record_inputs=True`` the rig reads every input back from the FMU after each step.
"""

import logging
import math
import os
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from kcengine import CHANNELS, FmuError, KcrigError, Schedule, ScheduleError, VirtualKCTestRig, load_vehicle
from kcengine.fmi_io import fmi_call
from kcengine.plan.standard import bounce_schedule, setup_schedule
from tests.conftest import require_built

REPO = Path(__file__).resolve().parents[1]
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
VEHICLE = REPO / "vehicles" / "compact_car.json"


@pytest.fixture(scope="module")
def fmu_path():
    return require_built(EMPTY_FMU, ".venv/bin/python fmu/build.py --variant empty")


@pytest.fixture(scope="module")
def rig(fmu_path):
    with VirtualKCTestRig(fmu_path) as rig:
        yield rig


@pytest.fixture(scope="module")
def catalog(rig):
    return rig.catalog


def test_rig_properties(rig):
    assert rig.model_description.fmiVersion == "2.0"
    assert rig.fmi_version == "2.0"
    assert isinstance(rig.fmu_version, str)
    assert rig.guid.startswith("{")
    assert rig.vehicle_name == "kcrig example compact car"  # from the FMU's resources/vehicle.json
    assert [ch.number for ch in rig.channels] == [ch.number for ch in CHANNELS.recorded()]  # not on request


def test_sample_k_gets_the_inputs_at_t_k(rig, catalog):
    times = [0.0, 0.3, 0.7, 1.0]
    schedule = Schedule(
        stop_time=1.0,
        sample_rate=20.0,
        inputs={"table_z": (times, [0.0, 0.05, -0.02, 0.01]), "handwheel_angle": ([0.0, 1.0], [0.0, 2.0])},
        events=[(0.0, "table_z_mode", 1), (0.42, "table_roll_mode", 1), (0.5, "coord_system_set", True)],
        variables=catalog,
    )
    result = rig.run(schedule, record_inputs=True)
    t = schedule.times
    np.testing.assert_array_equal(result.time, t)
    np.testing.assert_allclose(
        result.inputs["table_z"], np.interp(t, times, [0.0, 0.05, -0.02, 0.01]), atol=0
    )
    np.testing.assert_allclose(result.inputs["handwheel_angle"], 2.0 * t, atol=1e-15)
    assert np.all(result.inputs["table_z_mode"] == 1)  # event at t0: already set for sample 0
    roll_mode = result.inputs["table_roll_mode"]
    assert np.all(roll_mode[t < 0.45 - 1e-9] == 0) and np.all(
        roll_mode[t >= 0.45 - 1e-9] == 1
    )  # 0.42 -> 0.45
    lock = result.inputs["coord_system_set"]
    assert np.all(lock[:10] == 0) and np.all(lock[10:] == 1)  # exactly on sample 10
    assert np.all(result.inputs["table_roll"] == 0.0) and np.all(result.inputs["table_pitch"] == 0.0)


def test_each_run_starts_from_a_reset_instance(rig, catalog):
    first = Schedule(
        stop_time=0.1,
        sample_rate=100.0,
        inputs={"table_z": ([0, 0.1], [0.1, 0.1])},
        events=[(0.0, "table_z_mode", 1)],
        variables=catalog,
    )
    rig.run(first)
    second = rig.run(Schedule(stop_time=0.1, sample_rate=100.0, variables=catalog), record_inputs=True)
    assert np.all(second.inputs["table_z"] == 0.0)  # start value again
    assert np.all(second.inputs["table_z_mode"] == 0)
    for _ in range(3):
        again = rig.run(first, record_inputs=True)
        assert np.all(again.inputs["table_z"] == 0.1)


def test_result_shape_channels_metadata_and_setup_offsets(rig):
    schedule = bounce_schedule(period_s=1.0, sample_rate=50.0)
    result = rig.run(schedule)
    assert len(result) == schedule.n_samples
    assert result.to_dataframe().shape == (schedule.n_samples, len(CHANNELS.recorded()))
    assert result.get_channel("FL toe").shape == (schedule.n_samples,)
    assert result.phases == schedule.phases
    assert result.vehicle_name == "kcrig example compact car"
    meta = result.metadata
    assert meta["fmu_guid"] == rig.guid and meta["schedule"] == "bounce" and meta["sample_rate"] == 50.0
    assert meta["setup_sample"] == 1  # the empty model never sets setup.locked: coord_system_set decides
    with_offsets = [ch.name for ch in CHANNELS.recorded() if ch.setup_variable]
    assert sorted(result.setup_offsets) == sorted(with_offsets)
    assert all(value == 0.0 for value in result.setup_offsets.values())  # empty model: zeros


def test_setup_offsets_are_nan_without_set_up(rig, catalog):
    result = rig.run(Schedule(stop_time=0.05, sample_rate=100.0, variables=catalog))
    assert result.metadata["setup_sample"] is None
    assert all(math.isnan(v) for v in result.setup_offsets.values())


def test_settle(rig):
    result = rig.settle()
    assert result.phases == {"setup": (0.0, pytest.approx(0.1))}
    assert len(result) == 11


def test_vehicle_file_is_passed_as_a_string_parameter(fmu_path):
    vehicle = load_vehicle(VEHICLE)
    with VirtualKCTestRig(fmu_path, vehicle=VEHICLE) as rig:
        assert rig.vehicle_name == vehicle.name
        rig.run(Schedule(stop_time=0.02, sample_rate=100.0, variables=rig.catalog))
        assert rig._par_str.get() == [str(VEHICLE.resolve())]
        assert rig.run(rig_schedule(rig)).metadata["vehicle_file"] == str(VEHICLE.resolve())


def rig_schedule(rig):
    return Schedule(stop_time=0.02, sample_rate=100.0, variables=rig.catalog)


def test_parameters_are_checked_and_set(fmu_path):
    with VirtualKCTestRig(
        fmu_path, parameters={"solver_tolerance": 1e-6, "solver_max_iterations": 50}
    ) as rig:
        rig.run(rig_schedule(rig))
        vr = rig.catalog["solver_tolerance"].value_reference
        assert rig._fmu.getReal([vr]) == [1e-6]
        vr = rig.catalog["solver_max_iterations"].value_reference
        assert rig._fmu.getInteger([vr]) == [50]
    with pytest.raises(ScheduleError, match="solver_tolerance"):
        VirtualKCTestRig(fmu_path, parameters={"solver_tolerance": 10.0})
    with pytest.raises(ScheduleError, match="table_z"):
        VirtualKCTestRig(fmu_path, parameters={"table_z": 0.0})


def test_schedule_checked_against_the_rigs_fmu(rig, monkeypatch):
    monkeypatch.setattr("kcengine.plan.schedule.default_catalog", lambda: None)
    schedule = Schedule(stop_time=0.1, sample_rate=10.0, inputs={"table_zz": ([0], [0])})
    with pytest.raises(ScheduleError, match="table_zz"):
        rig.run(schedule)
    with pytest.raises(ScheduleError):
        rig.run("not a schedule")


def test_missing_fmu_is_a_clear_error(tmp_path):
    with pytest.raises(FmuError, match="not found"):
        VirtualKCTestRig(tmp_path / "nothing.fmu")
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    with pytest.raises(FmuError, match="modelDescription"):
        VirtualKCTestRig(bad)


def test_default_fmu_path_from_environment(monkeypatch, fmu_path):
    monkeypatch.setenv("KCRIG_FMU", str(fmu_path))
    with VirtualKCTestRig() as rig:
        assert rig.fmu_path == fmu_path
    monkeypatch.setenv("KCRIG_FMU", str(fmu_path.parent / "missing.fmu"))
    with pytest.raises(FmuError, match="missing.fmu"):
        VirtualKCTestRig()


def test_close_is_idempotent_and_cleans_up(fmu_path):
    rig = VirtualKCTestRig(fmu_path)
    unzipdir = rig._unzipdir
    assert os.path.isdir(unzipdir)
    rig.run(rig_schedule(rig))
    rig.close()
    rig.close()
    assert not os.path.exists(unzipdir)
    with pytest.raises(KcrigError, match="closed"):
        rig.run(Schedule(stop_time=0.02, sample_rate=100.0))


def test_fmu_errors_carry_function_status_and_the_fmus_log(fmu_path):
    with VirtualKCTestRig(fmu_path) as rig, VirtualKCTestRig(fmu_path) as other:
        fmu = rig._fmu
        with pytest.raises(FmuError) as info:  # fmi2DoStep before initialisation: illegal call sequence
            fmi_call(rig.log, "fmi2DoStep", fmu.fmi2DoStep, fmu.component, 0.0, 0.1, 1, time=0.0)
        error = info.value
        assert error.function == "fmi2DoStep" and error.status == 3 and error.time == 0.0
        assert error.messages and "fmi2DoStep" in error.messages[-1]
        assert not any("fmi2DoStep" in line for line in other.log.lines)  # logs are per instance
        # the instance is usable again after the error: run resets it
        rig._needs_reset = True
        assert len(rig.run(rig_schedule(rig))) == 3


def test_step_error_mid_run_then_next_run_works(rig, monkeypatch):
    real_step = rig._fmu.fmi2DoStep
    calls = {"n": 0}

    def failing(component, t, h, flag):
        calls["n"] += 1
        if calls["n"] == 3:
            raise FMICallException("fmi2DoStep", 3)
        return real_step(component, t, h, flag)

    monkeypatch.setattr(rig._fmu, "fmi2DoStep", failing)
    schedule = Schedule(stop_time=0.1, sample_rate=100.0, variables=rig.catalog)
    with pytest.raises(FmuError) as info:
        rig.run(schedule)
    assert info.value.function == "fmi2DoStep" and info.value.status == 3
    assert info.value.time == pytest.approx(0.02)
    assert "step 3 of 10" in info.value.detail
    monkeypatch.setattr(rig._fmu, "fmi2DoStep", real_step)
    assert len(rig.run(schedule)) == 11


def test_discarded_step_is_retried_in_smaller_steps(rig, monkeypatch):
    real_step = rig._fmu.fmi2DoStep
    seen = []

    def discard_once(component, t, h, flag):
        seen.append((t, h))
        if len(seen) == 5:
            raise FMICallException("fmi2DoStep", 2)  # FMU time stays at t
        return real_step(component, t, h, flag)

    monkeypatch.setattr(rig._fmu, "fmi2DoStep", discard_once)
    schedule = Schedule(
        stop_time=0.1, sample_rate=100.0, inputs={"table_z": ([0, 0.1], [0, 0.01])}, variables=rig.catalog
    )
    result = rig.run(schedule, record_inputs=True)
    assert result.metadata["discarded_steps"] == 1
    assert seen[5] == (pytest.approx(0.04), pytest.approx(0.005)) and seen[6][0] == pytest.approx(0.045)
    np.testing.assert_allclose(result.inputs["table_z"], 0.1 * schedule.times, atol=1e-15)


def test_discard_without_retry_fails(fmu_path, monkeypatch):
    with VirtualKCTestRig(fmu_path, max_substeps=0) as rig:
        real_step = rig._fmu.fmi2DoStep

        def discard(component, t, h, flag):
            if t > 0.005:
                raise FMICallException("fmi2DoStep", 2)
            return real_step(component, t, h, flag)

        monkeypatch.setattr(rig._fmu, "fmi2DoStep", discard)
        with pytest.raises(FmuError) as info:
            rig.run(rig_schedule(rig))
        assert info.value.status == 2 and info.value.status_name == "fmi2Discard"


def test_logging_forwards_fmu_messages(fmu_path, caplog):
    with (
        caplog.at_level(logging.INFO, logger="kcengine.fmu"),
        VirtualKCTestRig(fmu_path, logging=True) as rig,
    ):
        rig.run(rig_schedule(rig))
        assert any("fmi2Instantiate" in line for line in rig.log.lines)
    assert any("fmi2Instantiate" in r.getMessage() for r in caplog.records)


def test_io_is_fast_enough(rig):
    """Plumbing cost per step with the empty model (generous bound: catches per-step Python lists)."""
    import time

    schedule = setup_schedule(sample_rate=1000.0, duration_s=2.0)
    started = time.perf_counter()
    rig.run(schedule)
    per_step = (time.perf_counter() - started) / schedule.n_steps
    assert per_step < 200e-6


def test_log_capture_survives_another_fmpy_logger(fmu_path):
    from ctypes import byref

    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    foreign = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda *args: foreign.append(args))
    with VirtualKCTestRig(fmu_path, logging=True) as rig:
        addLoggerProxy(byref(callbacks))  # someone else takes FMPy's process-wide logger
        rig.run(rig_schedule(rig))  # the rig logs through its own callbacks, not the proxy
        fmu = rig._fmu
        with pytest.raises(FmuError) as info:  # fmi2DoStep after fmi2Terminate: illegal, logged
            fmi_call(rig.log, "fmi2DoStep", fmu.fmi2DoStep, fmu.component, 0.02, 0.01, 1)
        assert info.value.messages and "fmi2DoStep" in info.value.messages[-1]
    assert foreign == []


def test_results_and_schedules_pickle(rig):
    import pickle

    schedule = bounce_schedule(period_s=1.0, sample_rate=20.0)  # set-up: 3 samples of 0.05 s
    copy = pickle.loads(pickle.dumps(schedule))
    np.testing.assert_array_equal(copy.times, schedule.times)
    assert copy.phases == schedule.phases and copy.events == schedule.events
    result = rig.run(schedule, record_inputs=True)
    back = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(back.get_channel("FL toe"), result.get_channel("FL toe"))
    assert back.metadata == result.metadata and dict(back.setup_offsets) == dict(result.setup_offsets)
    np.testing.assert_array_equal(back.inputs["table_z"], result.inputs["table_z"])
    vehicle = load_vehicle(VEHICLE)
    again = pickle.loads(pickle.dumps(vehicle))
    assert again.si == vehicle.si and again.raw == vehicle.raw
    assert type(again.raw["mass"]["total_kg"]) is float
