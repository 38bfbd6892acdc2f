"""kcengine.Schedule and kcengine.plan.standard: validation, time grid, segments, events."""

import math
from pathlib import Path

import numpy as np
import pytest

from kcengine import Schedule, ScheduleError, Segment
from kcengine.plan.standard import (
    TABLE_MODES,
    bounce_schedule,
    roll_schedule,
    setup_schedule,
    steering_schedule,
)
from kcengine.variables import catalog_from_csv

REPO = Path(__file__).resolve().parents[1]
CATALOG = catalog_from_csv(REPO / "fmu" / "variables.csv")


def make(**kwargs):
    args = {"stop_time": 1.0, "sample_rate": 10.0, "variables": CATALOG}
    args.update(kwargs)
    return Schedule(**args)


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "name", "expected"),
    [
        ({"inputs": {"table_zz": ([0, 1], [0, 0])}}, "table_zz", "Real input"),
        ({"inputs": {"table_z": ([0, 0.5, 0.4], [0, 0, 0])}}, "table_z", "strictly increasing"),
        ({"inputs": {"table_z": ([0, 1], [0, math.nan])}}, "table_z", "finite values"),
        ({"inputs": {"table_z": ([0, math.inf], [0, 0])}}, "table_z", "finite times"),
        ({"inputs": {"table_z": ([0, 1], [0, 0.5])}}, "table_z", "within [-0.3, 0.3] m"),
        ({"inputs": {"table_z": ([0, 1], [0])}}, "table_z", "same length"),
        ({"inputs": {"table_z_mode": ([0, 1], [0, 1])}}, "table_z_mode", "use events"),
        ({"inputs": {"FL.toe": ([0, 1], [0, 0])}}, "FL.toe", "input of the FMU"),
        ({"events": [(0.5, "table_z", 1)]}, "table_z", "Integer or Boolean input"),
        ({"events": [(0.5, "table_z_mode", 3)]}, "table_z_mode", "within [0, 2]"),
        ({"events": [(0.5, "coord_system_set", 3)]}, "coord_system_set", "boolean"),
        ({"events": [(0.5, "table_z_mode", 0.5)]}, "table_z_mode", "integer or boolean event value"),
        ({"events": [(2.0, "table_z_mode", 1)]}, "events[0] (table_z_mode)", "within [0, 1] s"),
        ({"stop_time": 1.05}, "stop_time", "whole number of samples"),
        ({"stop_time": 0.0}, "stop_time", "a time after start_time"),
        ({"sample_rate": 0.0}, "sample_rate", "> 0 Hz"),
        ({"sample_rate": math.nan}, "sample_rate", "finite"),
        ({"phases": {"bounce": (0.5, 0.2)}}, "phases['bounce']", "t0 <= t1"),
    ],
)
def test_invalid_schedules_name_the_input_and_the_expectation(kwargs, name, expected):
    with pytest.raises(ScheduleError) as info:
        make(**kwargs)
    assert info.value.name == name
    assert expected in info.value.expected
    assert name in str(info.value)


def test_unknown_input_suggests_the_nearest_name():
    with pytest.raises(ScheduleError) as info:
        make(inputs={"table_zz": ([0, 1], [0, 0])})
    assert "did you mean 'table_z'" in info.value.got


def test_without_a_catalog_only_structure_is_checked(monkeypatch):
    monkeypatch.setattr("kcengine.plan.schedule.default_catalog", lambda: None)
    schedule = Schedule(stop_time=1.0, sample_rate=10.0, inputs={"anything": ([0, 1], [5, 5])})
    assert "anything" in schedule.inputs
    with pytest.raises(ScheduleError):
        schedule.validate(CATALOG)


def test_validated_against_the_default_catalog_when_none_given():
    with pytest.raises(ScheduleError):
        Schedule(stop_time=1.0, sample_rate=10.0, inputs={"table_zz": ([0, 1], [0, 0])})


# ---------------------------------------------------------------------- time grid and values
def test_time_grid_is_computed_from_the_index_without_drift():
    schedule = make(stop_time=3600.0, sample_rate=100.0)
    times = schedule.times
    assert schedule.n_steps == 360000 and times.size == 360001
    k = np.arange(times.size)
    assert np.array_equal(times, k * 0.01)
    assert times[-1] == pytest.approx(3600.0, abs=1e-9)
    accumulated = np.cumsum(np.full(360000, 0.01))[-1]
    assert abs(times[-1] - 3600.0) < abs(accumulated - 3600.0)


def test_real_values_interpolate_and_hold_outside_the_table():
    schedule = make(inputs={"table_z": ([0.2, 0.6], [0.0, 0.1])})
    values = schedule.real_values(["table_z", "table_roll"], [0.0, 0.01])
    np.testing.assert_allclose(values[:, 0], np.interp(schedule.times, [0.2, 0.6], [0.0, 0.1]))
    assert values[0, 0] == 0.0 and values[-1, 0] == 0.1
    assert np.all(values[:, 1] == 0.01)


def test_events_take_effect_at_the_first_sample_at_or_after_their_time():
    schedule = make(
        events=[(0.25, "table_z_mode", 1), (0.3, "coord_system_set", True), (0.7, "table_z_mode", 0)],
    )
    values = schedule.discrete_values(["table_z_mode", "coord_system_set"], [0, 0])
    assert list(values[:, 0]) == [0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0]  # 0.25 -> sample 3 (t = 0.3)
    assert list(values[:, 1]) == [0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1]  # exactly on a sample
    assert schedule.sample_index(0.3) == 3
    assert schedule.sample_index(0.30000000000000004) == 3
    assert schedule.sample_index(-1.0) == 0


def test_same_time_events_last_listed_wins():
    schedule = make(events=[(0.5, "table_z_mode", 1), (0.5, "table_z_mode", 0)])
    assert schedule.discrete_values(["table_z_mode"], [0])[-1, 0] == 0


def test_schedule_is_frozen_and_tables_read_only():
    schedule = make(inputs={"table_z": ([0, 1], [0, 0.1])})
    with pytest.raises(AttributeError):
        schedule.stop_time = 2.0
    with pytest.raises(ValueError):
        schedule.inputs["table_z"][1][0] = 5.0
    with pytest.raises(TypeError):
        schedule.inputs["table_roll"] = ([0], [0])


# ---------------------------------------------------------------------- segments
def test_segments_timeline_ramps_holds_and_phases():
    schedule = Schedule.segments(
        [
            Segment("setup", 0.2, {"table_z_mode": 1}),
            ("up", 0.4, {"table_z": 0.02, "table_roll": 0.01}),
            ("hold", 0.2, {}),
            ("up", 0.2, {"table_z": 0.0}),
        ],
        sample_rate=10.0,
        variables=CATALOG,
        name="demo",
    )
    assert schedule.stop_time == pytest.approx(1.0) and schedule.n_steps == 10
    assert schedule.phases == {
        "setup": (0.0, 0.2),
        "up": (pytest.approx(0.2), 1.0),
        "hold": (pytest.approx(0.6), pytest.approx(0.8)),
    }
    z = schedule.real_values(["table_z"], [0.0])[:, 0]
    np.testing.assert_allclose(z, [0, 0, 0, 0.005, 0.01, 0.015, 0.02, 0.02, 0.02, 0.01, 0.0], atol=1e-15)
    roll = schedule.real_values(["table_roll"], [0.0])[:, 0]
    assert roll[-1] == pytest.approx(0.01)  # not targeted later: holds
    assert schedule.events == ((0.0, "table_z_mode", 1),)
    assert schedule.name == "demo"


def test_segments_initial_values_and_callable_targets():
    schedule = Schedule.segments(
        [("sweep", 1.0, {"handwheel_angle": lambda tau: math.sin(2 * math.pi * tau)})],
        sample_rate=8.0,
        initial={"table_z": 0.01},
        variables=CATALOG,
    )
    values = schedule.real_values(["handwheel_angle"], [0.0])[:, 0]
    np.testing.assert_allclose(values, np.sin(2 * np.pi * schedule.times), atol=1e-12)


@pytest.mark.parametrize(
    ("segments", "name"),
    [
        ([], "segments"),
        ([("a", 0.0, {})], "segment 'a'"),
        ([("a", -1.0, {})], "segment 'a'"),
        ([("a", 1.0, {"table_z_mode": 0.5})], "table_z_mode"),
        ([("a", 1.0, {"table_z": "high"})], "table_z"),
        ([("a", 1.0, {"table_z": 0.9})], "table_z"),
        ([("a", 0.05, {})], "stop_time"),
    ],
)
def test_invalid_segments(segments, name):
    with pytest.raises(ScheduleError) as info:
        Schedule.segments(segments, sample_rate=10.0, variables=CATALOG)
    assert info.value.name == name


# ---------------------------------------------------------------------- standard schedules
def test_setup_schedule_releases_locks_then_holds():
    schedule = setup_schedule(sample_rate=100.0, duration_s=0.05)
    assert schedule.n_samples == 6
    modes = schedule.discrete_values(list(TABLE_MODES), [9, 9, 9])
    lock = schedule.discrete_values(["coord_system_set"], [0])[:, 0]
    assert modes[:2].tolist() == [[0, 0, 0], [0, 0, 0]]
    assert np.all(modes[2:] == 1)
    assert lock.tolist() == [0, 1, 1, 1, 1, 1]
    assert schedule.phases == {"setup": (0.0, pytest.approx(0.05))}
    with pytest.raises(ScheduleError):
        setup_schedule(sample_rate=100.0, duration_s=0.02)


@pytest.mark.parametrize(
    ("factory", "input_name", "phase", "amplitude"),
    [
        (bounce_schedule, "table_z", "bounce", 0.05),
        (roll_schedule, "table_roll", "roll", math.radians(3.0)),
        (steering_schedule, "handwheel_angle", "steering", math.radians(180.0)),
    ],
)
@pytest.mark.parametrize("waveform", ["triangle", "sine"])
def test_standard_test_schedules(factory, input_name, phase, amplitude, waveform):
    schedule = factory(period_s=4.0, cycles=2, sample_rate=100.0, waveform=waveform)
    assert set(schedule.phases) == {"setup", phase}
    t0, t1 = schedule.phases[phase]
    assert t0 == pytest.approx(0.1) and t1 == pytest.approx(8.1) == schedule.stop_time
    values = schedule.real_values([input_name], [0.0])[:, 0]
    times = schedule.times
    assert np.all(values[times <= t0 + 1e-9] == 0.0)
    assert values.max() == pytest.approx(amplitude) and values.min() == pytest.approx(-amplitude)
    assert values[-1] == pytest.approx(0.0, abs=1e-12)
    quarter = schedule.sample_index(t0 + 1.0)
    assert values[quarter] == pytest.approx(amplitude)
    modes = schedule.discrete_values(list(TABLE_MODES), [0, 0, 0])
    assert np.all(modes[times >= t0 - 1e-9] == 1)


def test_standard_schedule_arguments_are_checked():
    with pytest.raises(ScheduleError):
        bounce_schedule(cycles=0)
    with pytest.raises(ScheduleError):
        roll_schedule(waveform="square")
    with pytest.raises(ScheduleError):
        bounce_schedule(amplitude_m=0.5)  # outside table_z's range
