"""Alignment of a measurement with its simulation by the excitation (kcengine.correlation.align)."""

from __future__ import annotations

import numpy as np
import pytest

from kcengine import CreateKCTest, KCResult, KcrigError
from kcengine.correlation.align import align, estimate_shift, excitation_channel
from tests.correlation_measure import measure


def triangle(t: np.ndarray, period: float, cycles: int) -> np.ndarray:
    """0 -> 1 -> -1 -> 0 per period from t = 0 for ``cycles`` cycles, 0 before and after."""
    phase = np.clip(t / period, 0.0, cycles)
    return np.interp(np.mod(phase, 1.0), [0.0, 0.25, 0.75, 1.0], [0.0, 1.0, -1.0, 0.0]) * (phase < cycles)


@pytest.mark.parametrize("wave", ["triangle", "sine"])
def test_a_known_shift_is_recovered_within_a_fraction_of_a_sample(wave):
    """The simulation at 100 Hz, one cycle after a short hold; the measurement at 37 Hz, three cycles, its
    clock started 3.217 s before its own sweep, with noise and an offset."""
    rng = np.random.default_rng(2)
    period, lead = 60.0, 3.217

    def signal(t, cycles):
        if wave == "triangle":
            return triangle(t, period, cycles)
        return np.sin(2 * np.pi * np.clip(t, 0, None) / period) * (t >= 0) * (t <= cycles * period)

    ts = np.arange(0, 6021) / 100.0
    xs = 50.0 * signal(ts - 0.2, 1)
    tm = np.arange(0, int(190 * 37)) / 37.0
    xm = 49.0 * signal(tm - lead, 3) + 0.3 + rng.normal(0.0, 0.05, tm.size)
    shift = estimate_shift(tm, xm, ts, xs)
    assert abs(shift - (lead - 0.2)) < 0.25 / 100.0  # a quarter of the finer sample interval


def test_the_first_cycle_is_matched_with_the_first():
    """Three measured cycles against one simulated: every cycle correlates as well, the onset picks the first."""
    ts = np.arange(0, 4501) / 100.0
    xs = triangle(ts - 0.5, 45.0, 1)
    tm = np.arange(0, 150 * 50) / 50.0
    xm = triangle(tm - 7.0, 45.0, 3)
    assert estimate_shift(tm, xm, ts, xs) == pytest.approx(6.5, abs=1e-3)


@pytest.mark.parametrize("test_no", ["1.1", "4.1", "5.1", "7.1"])
def test_a_rig_run_shifted_resampled_and_noisy_is_aligned_within_one_sample(rig, test_no):
    """The real FMU measures the test as a physical rig would (1024 samples a loop, two loops, a longer
    hold, its own clock, noise): the shift is found within one sample of either side, and one cycle
    (the simulation's only one) is compared."""
    test = CreateKCTest(test_no)
    simulated = rig.run(test)
    made = measure(rig, test, simulated, toe_offset_deg=0.02, setup_z_offset_mm=1.5, seed=int(float(test_no) * 10))
    a = align(made.result, simulated, test)
    step_sim = 1.0 / a.rate_simulated
    step_meas = 1.0 / a.rate_measured
    assert abs(a.shift - made.shift) < min(step_sim, step_meas)
    assert a.excitation == excitation_channel(test)
    assert (a.cycles_measured, a.cycles_simulated, a.cycles_compared) == (2, 1, 1)
    assert a.window == pytest.approx(simulated.phases[test.phase])
    lo, hi = a.measured.phases[test.phase]
    assert (lo, hi) == pytest.approx((a.window[0] + a.shift, a.window[1] + a.shift))
    assert a.rate_measured == pytest.approx(1024 / test.cycle_time)
    # The excitation measured at the simulation's times repeats the simulated one up to the noise.
    x_sim = simulated.get_channel(a.excitation)[np.isin(simulated.time, a.simulated_times())]
    error = a.measured_at(a.excitation) - x_sim
    amplitude = float(np.max(np.abs(x_sim)))
    assert np.sqrt(np.nanmean(error**2)) < 0.01 * amplitude


def test_the_simulation_with_more_loops_is_compared_over_the_measured_one(rig):
    test = CreateKCTest("4.1")
    simulated = rig.run(test.replace(cycles=3))
    made = measure(rig, test, simulated, cycles=1, samples_per_loop=0, hold_time=0.5, clock_start=-2.0)
    a = align(made.result, simulated, test)
    assert (a.cycles_measured, a.cycles_simulated, a.cycles_compared) == (1, 3, 1)
    t0 = simulated.phases["bounce"][0]
    assert a.window == pytest.approx((t0, t0 + test.cycle_time))
    assert a.simulated.phases["bounce"] == pytest.approx(a.window)
    assert "1 cycle compared (measured 1, simulated 3" in a.describe()


def test_what_cannot_be_aligned_is_said(rig):
    test = CreateKCTest("4.1")
    simulated = rig.run(test)
    made = measure(rig, test, simulated, cycles=1, samples_per_loop=0)
    m = made.result
    without = KCResult(m.time, m.data[:, [j for j, ch in enumerate(m.channels) if ch.name != "table z"]],
                       [ch for ch in m.channels if ch.name != "table z"])
    with pytest.raises(KcrigError, match="measured result has no excitation channel 'table z'"):
        align(without, simulated, test)
    late = m.time > m.time[0] + made.raw.phases["bounce"][0] + 5.0  # the recording starts in the sweep
    cut = KCResult(m.time[late], m.data[late], m.channels)
    with pytest.raises(KcrigError, match="first cycle is incomplete"):
        align(cut, simulated, test)
    short = m.time < m.time[0] + made.raw.phases["bounce"][0] + 0.8 * test.cycle_time
    with pytest.raises(KcrigError, match="no whole cycle"):
        align(KCResult(m.time[short], m.data[short], m.channels), simulated, test)
    with pytest.raises(KcrigError, match="no channel to align by"):
        align(m, simulated, CreateKCTest("0"))
    with pytest.raises(KcrigError, match="has no phase 'roll'"):
        align(m, simulated, CreateKCTest("5.1"))


def test_a_measurement_of_another_cycle_time_is_refused(rig):
    test = CreateKCTest("4.1")
    simulated = rig.run(test)
    made = measure(rig, test.replace(cycle_time=50.0), simulated, cycles=2, samples_per_loop=0)
    with pytest.raises(KcrigError, match=r"the measured loops last (49\.99|50) s, the test's cycle time is 60 s"):
        align(made.result, simulated, test)


def test_what_the_measurement_lacks_comes_from_the_simulation_and_is_said(rig):
    """A rig file without set-up offsets: the Ackermann of the steering test needs wheelbase and track,
    the measured view takes them (and the masses) from the simulation and the alignment says so."""
    test = CreateKCTest("7.1")
    simulated = rig.run(test)
    m = measure(rig, test, simulated).result
    bare = KCResult(m.time, m.data, m.channels)
    a = align(bare, simulated, test)
    text = a.describe()
    assert "wheel-centre positions at set-up (wheelbase, track, heights) for the measured metrics from the " \
           "simulation's set-up" in text
    assert "masses and CoG height for the measured metrics from the simulated vehicle" in text
    wheelbase = a.measured.metadata["setup_values"]["wc_x"]
    assert wheelbase["FL"] == pytest.approx(simulated.setup_offset("FL wheel centre x") / 1000.0)
    assert "setup_values" not in align(m, simulated, test).measured.metadata  # its own offsets serve
