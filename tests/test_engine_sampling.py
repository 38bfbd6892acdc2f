"""Sampling per loop (N samples per excitation cycle, as on a physical rig) or at a rate.

The phase points t = p0 + k T / N and the triangle command at them are computed here from the test
row, not taken from the schedule.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from kcengine.plan.testplan import schedule_of, sequence_schedule
from kcengine.results import files as resultfiles
from kcengine.run import run_test
from kcengine.spec import COLUMNS, CreateKCTest, KCTest, TestSpecError


def _bounce(samples_per_loop: int = 64, cycle_time: float = 4.0, cycles: int = 2) -> KCTest:
    test = CreateKCTest("4.1")  # +-50 mm table bounce
    test = test.replace(samples_per_loop=samples_per_loop, cycle_time=cycle_time, cycles=cycles)
    return test


def _triangle(phase: np.ndarray) -> np.ndarray:
    """The unit cycle 0 -> +1 at 1/4 -> -1 at 3/4 -> 0 at 1, of the cycle phase in [0, 1)."""
    return np.where(phase < 0.25, 4 * phase, np.where(phase < 0.75, 2 - 4 * phase, 4 * phase - 4))


def test_a_per_loop_schedule_has_n_samples_per_cycle_at_the_phase_points():
    test = _bounce(samples_per_loop=64, cycle_time=4.0, cycles=3)
    schedule = schedule_of(test)
    assert schedule.sample_rate == pytest.approx(64 / 4.0)
    assert schedule.samples_per_loop == 64 and schedule.loop_time == pytest.approx(4.0)
    p0, p1 = schedule.phases["bounce"]
    assert p1 - p0 == pytest.approx(3 * 4.0)
    t = schedule.times[schedule.phase_indices("bounce")]
    k = np.arange(3 * 64 + 1)
    np.testing.assert_allclose(t, p0 + k * 4.0 / 64, rtol=0, atol=1e-9)
    for cycle in range(3):
        in_cycle = (t >= p0 + cycle * 4.0 - 1e-9) & (t < p0 + (cycle + 1) * 4.0 - 1e-9)
        assert in_cycle.sum() == 64


def test_the_hold_of_a_per_loop_test_is_rounded_up_to_whole_samples():
    test = _bounce(samples_per_loop=1024, cycle_time=60.0, cycles=1)  # dt = 58.59375 ms
    schedule = schedule_of(test)
    h0, h1 = schedule.phases["hold"]
    dt = 60.0 / 1024
    assert h1 - h0 == pytest.approx(math.ceil(test.hold_time / dt) * dt)
    assert h1 - h0 >= test.hold_time


def test_a_per_loop_run_samples_the_excitation_at_the_phase_points(rig, tmp_path):
    test = _bounce(samples_per_loop=64, cycle_time=4.0, cycles=2)
    result = run_test(rig, test)
    p0, p1 = result.phases["bounce"]
    inside = (result.time >= p0 - 1e-9) & (result.time <= p1 + 1e-9)
    k = np.arange(2 * 64 + 1)
    t_expected = p0 + k * 4.0 / 64
    np.testing.assert_allclose(result.time[inside], t_expected, rtol=0, atol=1e-9)
    command = test.amplitude * _triangle(np.mod(k, 64) / 64)  # mm
    np.testing.assert_allclose(result.get_channel("table z")[inside], command, atol=1e-9)
    # the peaks are sampled: N is a multiple of 4
    assert result.get_channel("table z")[inside].max() == pytest.approx(test.amplitude)
    meta = result.metadata
    assert (meta["sampling"], meta["samples_per_loop"], meta["loop_time"]) == ("per loop", 64, 4.0)
    assert meta["sample_rate"] == pytest.approx(16.0)
    path = resultfiles.save(result, tmp_path / "per_loop.xml")
    sampling = ET.parse(path).getroot().find("header/sampling")
    assert sampling.attrib == {"mode": "per loop", "samplesPerLoop": "64", "loopTime": "4.0"}
    assert resultfiles.load(path).metadata["samples_per_loop"] == 64


def test_rate_sampling_still_works(rig, tmp_path):
    test = _bounce(samples_per_loop=0, cycle_time=4.0, cycles=1)
    test = test.replace(sample_rate=50.0)
    result = run_test(rig, test)
    np.testing.assert_allclose(np.diff(result.time), 1 / 50.0, rtol=1e-9)
    p0, _ = result.phases["bounce"]
    inside = result.time >= p0 - 1e-9
    assert inside.sum() == 4.0 * 50 + 1
    tau = (result.time[inside] - p0) / 4.0
    np.testing.assert_allclose(
        result.get_channel("table z")[inside], test.amplitude * _triangle(np.mod(tau, 1.0)), atol=1e-9
    )
    meta = result.metadata
    assert (meta["sampling"], meta["samples_per_loop"], meta["loop_time"]) == ("rate", None, None)
    path = resultfiles.save(result, tmp_path / "rate.xml")
    assert ET.parse(path).getroot().find("header/sampling").attrib == {"mode": "rate"}


def test_samples_per_loop_must_be_a_multiple_of_four():
    with pytest.raises(TestSpecError) as info:
        _bounce(samples_per_loop=1022)
    assert info.value.column == COLUMNS["samples_per_loop"].heading == "Samples per loop [samples]"
    assert "multiple of 4" in info.value.expected and info.value.got.startswith("1022 (set on the KCTest")


def test_the_set_up_test_has_no_loop():
    test = CreateKCTest("0")
    with pytest.raises(TestSpecError, match="0 for a set-up test"):
        test.replace(samples_per_loop=1024)


def test_a_sequence_needs_one_rate():
    per_loop = _bounce(samples_per_loop=64, cycle_time=4.0)  # 16 Hz
    at_rate = CreateKCTest("6.1")  # 100 Hz
    with pytest.raises(TestSpecError) as info:
        sequence_schedule([at_rate, per_loop])
    assert info.value.column == "Samples per loop [samples]"
    assert "64 samples per 4 s loop" in info.value.got
    same = _bounce(samples_per_loop=64, cycle_time=4.0)
    schedule = sequence_schedule([per_loop, same])
    assert schedule.samples_per_loop == 64 and schedule.sample_rate == pytest.approx(16.0)


def test_the_pi_controller_holds_the_axle_loads_at_a_coarse_per_loop_sampling(rig):
    """1024 samples per 30 s loop is a 29 ms communication step, longer than the PI controller's
    10 ms period: the FMU takes it in controller steps, and roll with constant axle load (5.1) still
    holds both axle loads within 0.5 % of their set-up values (the issue's criterion)."""
    test = CreateKCTest("5.1")
    test = test.replace(ctrl_kind=0, cycle_time=30.0, samples_per_loop=1024)
    result = run_test(rig, test)
    p0, p1 = result.phases[test.phase]
    inside = (result.time >= p0) & (result.time <= p1)
    assert np.diff(result.time[inside]).min() > 0.02
    for axle in ("F", "R"):
        load = result.get_channel(f"{axle}L Fz") + result.get_channel(f"{axle}R Fz")
        ref = result.setup_offsets[f"{axle}L Fz"] + result.setup_offsets[f"{axle}R Fz"]
        assert np.abs(load[inside] / ref - 1).max() < 0.005, axle
    assert np.ptp(result.get_channel("table roll")[inside]) > 1.0  # deg: the roll was done
