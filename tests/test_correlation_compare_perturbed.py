"""Comparison finds a perturbed vehicle: synthetic measurements made by the rig itself (the real FMU).

The measured car is the example car with one change, run as a physical rig records (two loops of 1024
samples, a longer hold, its own clock, noise on every channel, toe sensors reading 0.03 deg high, the
set-up wheel-centre heights 2 mm off); the simulation is the example car as it is, one loop at 100 Hz.
Each comparison must flag exactly the metrics the change moves, with the default bands
(kcengine/data/tolerances.csv):

- Front tie rod's inner point 3 mm up (tests 4.1 bounce, 5.1 roll). The tie rod's angle to the lower arm
  changes, so does the steer it imposes as the wheel moves up: bump steer (-4.3 -> +0.6 deg/m) and roll
  steer (the wheels moving against each other) at the front. The wheel centre sits ahead of the steering
  axis, so the extra toe moves it fore and aft: front recession (+5.7 mm/m, 22 %), with it the drive
  side-view angle (atan of recession) and the front anti-lift under drive (its tangent). Camber, track
  change, the rates, the roll stiffnesses and the rear do not move (camber is set by the strut and the
  lower arm, which did not move; < 1 % in the model).
- Front lower arm's rear bushing 30 % softer in every rate (tests 1.1 lateral, 2.1 braking, 4.1 bounce).
  A fore-aft force at the contact patch turns the arm about its stiff front bushing against the rear
  one: the braking compliance (+20 %) and the braking force toe (-21 %) at the front change. In bounce
  the spring carries the load change (the bushing hardly sees it), and the lateral force goes mostly
  through the front bushing's radial rate and the tie rod: neither moves beyond its band (lateral force
  toe -5 %, the rest < 1 %).
- The car itself (no change): nothing is flagged.
"""

from __future__ import annotations

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.correlation.compare import compare
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, vehicle_file

TESTS = ("1.1", "2.1", "4.1", "5.1")


def _tie_rod_up(data):
    data["front"]["hardpoints"]["tierod_inner"][2] += 3.0


def _softer_bushing(data):
    bushing = data["front"]["bushings"]["lca_rear"]
    for rate in ("radial_N_per_mm", "axial_N_per_mm", "torsional_Nm_per_deg", "conical_Nm_per_deg"):
        bushing[rate] *= 0.7


FRONT = ("FL", "FR")
CASES = {
    "none": (None, TESTS, set()),
    "tie rod inner 3 mm up": (_tie_rod_up, ("4.1", "5.1"), {
        *(("4.1", m, c) for m in ("bump steer", "recession", "side-view angle, drive") for c in FRONT),
        ("4.1", "anti-lift (drive)", "F"),
        *(("5.1", "roll steer", c) for c in FRONT),
    }),
    "lower arm rear bushing 30 % softer": (_softer_bushing, ("1.1", "2.1", "4.1"), {
        *(("2.1", m, c) for m in ("braking force toe (in phase)", "braking compliance (in phase)") for c in FRONT),
    }),
}


@pytest.fixture(scope="module")
def fmu():
    return require_built(FMU_PATH, ".venv/bin/python fmu/build.py")


@pytest.fixture(scope="module")
def simulated(fmu, tmp_path_factory):
    """The example car through every test, as the simulation runs it."""
    folder = tmp_path_factory.mktemp("vehicles")
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "example")) as rig:
        return {no: rig.run(CreateKCTest(no)) for no in TESTS}


@pytest.mark.parametrize("case", list(CASES))
def test_the_comparison_flags_what_the_perturbation_moves_and_nothing_else(case, fmu, simulated, tmp_path):
    change, tests, expected = CASES[case]
    flagged, checked = set(), 0
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "measured", change)) as rig:
        for seed, no in enumerate(tests):
            test = CreateKCTest(no)
            made = measure(rig, test, simulated[no], toe_offset_deg=0.03, setup_z_offset_mm=2.0, seed=seed)
            result = compare(made.result, simulated[no], test)
            assert abs(result.alignment.shift - made.shift) < 1.0 / result.alignment.rate_simulated
            flagged |= {(no, m.metric, m.location) for m in result.out_of_band}
            checked += sum(m.flag in ("ok", "OUT") for m in result.metrics)
            for m in result.metrics:
                if m.flag in ("ok", "OUT"):
                    assert m.delta == pytest.approx(m.simulated - m.measured)
                    assert (abs(m.delta) > m.allowed) == (m.flag == "OUT")
    assert checked > 40 * len(tests) // 2  # most metrics of each test were compared, not n/a
    assert flagged == expected


def test_channel_rows_carry_the_sensor_and_set_up_offsets(fmu, simulated, tmp_path):
    """The same car measured at the simulation's own rate, without noise, toe sensors 0.03 deg high and
    the set-up heights 2 mm off: the toe channels' RMS and largest error are the 0.03 deg, every other
    continuous channel's error is round-off, the gradients agree, and each side's set-up offset is kept."""
    test = CreateKCTest("4.1")
    sim = simulated["4.1"]
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "same")) as rig:
        made = measure(rig, test, sim, cycles=1, samples_per_loop=0, noise=0.0, toe_offset_deg=0.03,
                       setup_z_offset_mm=2.0, clock_start=11.0)
    result = compare(made.result, sim, test)
    assert result.alignment.shift == pytest.approx(made.shift, abs=1e-4)
    for row in result.channels:
        assert row.n_samples == 6001
        if row.channel.endswith(" toe"):
            assert row.rms_error == pytest.approx(0.03, abs=1e-4)
            assert row.max_error == pytest.approx(0.03, abs=1e-4)
        else:
            assert row.rms_error < 1e-3 * max(1.0, abs(row.gradient_simulated) * 50.0), row.channel
        assert row.gradient_measured == pytest.approx(row.gradient_simulated, rel=1e-3, abs=1e-6), row.channel
        assert row.gradient_unit == f"{row.unit}/mm"
        if row.channel.endswith("wheel centre z"):
            assert row.setup_offset_measured - row.setup_offset_simulated == pytest.approx(2.0, abs=1e-9)
    toe = result.channel("FL toe")
    assert toe.unit == "deg" and toe.gradient_unit == "deg/mm"
    assert result.metric("bump steer", "FL").flag == "ok"
    assert result.metrics_table().shape[0] == len(result.metrics)
    assert list(result.channel_table()["channel"]) == [c.channel for c in result.channels]


def test_a_traction_test_takes_the_commanded_hub_loads(fmu, tmp_path):
    """The rig records no hub load channel: the measured traction metrics use the commanded hub Fx (the
    simulation's schedule, shifted onto the measurement's clock) and agree with the simulated ones."""
    test = CreateKCTest("2.5")
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "example")) as rig:
        sim = rig.run(test)
        made = measure(rig, test, sim, seed=9)
    result = compare(made.result, sim, test)
    assert result.alignment.excitation == "FL wheel centre x"
    assert "hub Fx of the measurement: the commanded one" in result.alignment.describe()
    traction = [m for m in result.metrics if m.metric.startswith("traction")]
    assert len(traction) == 8 and all(m.flag == "ok" for m in traction)
    hub = result.alignment.measured.inputs["FL.hub_Fx"]
    commanded = sim.schedule.real_values(["FL.hub_Fx"], [0.0])[:, 0]
    assert float(np.max(np.abs(hub))) == pytest.approx(float(np.max(np.abs(commanded))), rel=1e-3)
