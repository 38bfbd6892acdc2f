"""Metrics take everything from the result: its schedule, the inputs it recorded, the vehicle data it
was run with. Nothing is re-read after the run (workbook, vehicle file, FMU archive), and a result
read back from a file gives the same metrics."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig, load_vehicle
from kcengine.analysis.metrics import bounce_metrics, longitudinal_compliance_metrics
from kcengine.plan.standard import bounce_schedule
from kcengine.results.files import load, save
from tests.conftest import FMU_PATH, require_built

EXAMPLE = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
CORNERS = ("FL", "FR", "RL", "RR")


def _value(frame, metric: str, location: str) -> float:
    rows = frame[(frame["metric"] == metric) & (frame["location"] == location)]
    assert len(rows) == 1, (metric, location, frame["metric"].unique())
    return float(rows["value"].iloc[0])


@pytest.fixture(scope="module")
def traction():
    """Test 2.5 (hub Fx, +-A x static load at all four hubs) at half its workbook amplitude."""
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = CreateKCTest("2.5").replace(amplitude=0.15, cycle_time=8.0)
    with VirtualKCTestRig(FMU_PATH) as rig:
        return test, rig.run(test), rig.run(test, record_inputs=True)


def test_traction_compliance_at_a_non_default_amplitude_is_the_closed_form_ratio(traction):
    """Closed form: each hub carries F = A x (its static pad load) x weight at the +A and -A points of
    the loop (T/4 and 3T/4 into the phase); the compliance is the wheel-centre x travel between those
    points over the force between them. Before, the metric rebuilt the loads from the workbook's
    amplitude (0.3) and reported half the compliance."""
    test, result, _ = traction
    frame = longitudinal_compliance_metrics(result)
    p0, _ = result.phases["traction"]
    k_plus = int(np.argmin(np.abs(result.time - (p0 + test.cycle_time / 4))))
    k_minus = int(np.argmin(np.abs(result.time - (p0 + 3 * test.cycle_time / 4))))
    static = result.metadata["setup_values"]["fz"]
    for c in CORNERS:
        force_kn = 2 * test.amplitude * static[c] * test.weight(c) / 1000.0  # +A to -A
        x = result.get_channel(f"{c} wheel centre x")
        secant = (x[k_plus] - x[k_minus]) / force_kn  # mm/kN
        metric = _value(frame, "traction compliance (in phase)", c)
        assert secant > 0.1  # the hubs do move under a traction load
        assert metric == pytest.approx(secant, rel=0.01), c


def test_the_schedule_gives_the_loads_the_fmu_was_given(traction):
    """The hub forces rebuilt from the result's schedule equal those read back from the FMU."""
    _, result, recorded = traction
    assert not result.inputs and recorded.inputs  # one without recorded inputs, one with
    for c in CORNERS:
        np.testing.assert_allclose(
            result.schedule.real_values([f"{c}.hub_Fx"], [0.0])[:, 0], recorded.inputs[f"{c}.hub_Fx"],
            rtol=1e-12, atol=1e-9,
        )
    a, b = longitudinal_compliance_metrics(result), longitudinal_compliance_metrics(recorded)
    np.testing.assert_allclose(a["value"].to_numpy(), b["value"].to_numpy(), rtol=1e-9, equal_nan=True)


@pytest.mark.parametrize("suffix", [".xml", ".mat", ".mf4", ".csv"])
def test_a_result_read_back_gives_the_same_traction_metrics(traction, tmp_path, suffix):
    _, result, _ = traction
    back = load(save(result, tmp_path / f"r{suffix}"))
    assert back.schedule is not None and back.schedule.to_record() == result.schedule.to_record()
    a, b = longitudinal_compliance_metrics(result), longitudinal_compliance_metrics(back)
    assert a["value"].notna().sum() >= 8
    np.testing.assert_allclose(a["value"].to_numpy(), b["value"].to_numpy(), rtol=1e-12, equal_nan=True)


def test_vehicle_metrics_survive_the_vehicle_file_being_deleted(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    car = Path(shutil.copy(EXAMPLE, tmp_path / "car.json"))
    with VirtualKCTestRig(FMU_PATH, vehicle=car) as rig:
        bounce = rig.run(bounce_schedule(amplitude_m=0.02, period_s=4.0))
    given = bounce_metrics(bounce, vehicle=load_vehicle(car))  # the data passed in explicitly
    car.unlink()
    frame = bounce_metrics(bounce)
    back = bounce_metrics(load(save(bounce, tmp_path / "bounce.xml")))
    for metric, location in (("ride frequency", "FL"), ("ride frequency", "RR"), ("anti-dive", "F"),
                             ("anti-squat", "R")):
        expected = _value(given, metric, location)
        assert math.isfinite(expected), (metric, location)
        assert _value(frame, metric, location) == pytest.approx(expected, rel=1e-12)
        assert _value(back, metric, location) == pytest.approx(expected, rel=1e-12)
