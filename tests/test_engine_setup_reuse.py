"""Runs reuse the FMU state saved after an identical set-up, and only then: the same model, the same
vehicle data (re-read at each run) and parameters, the same set-up inputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcengine import CreateKCTest, VehicleFileError, VirtualKCTestRig, load_vehicle
from kcengine.plan.standard import bounce_schedule, roll_schedule
from tests.conftest import FMU_PATH, require_built

EXAMPLE = Path(__file__).resolve().parents[1] / "vehicles" / "compact_car.json"
G = 9.80665  # m/s^2, standard gravity (ISO 80000-3), as the vehicle file's masses are weighed


def test_second_run_reuses_the_setup_and_gives_identical_results():
    s = bounce_schedule(period_s=4.0)
    with VirtualKCTestRig() as rig:
        first, second = rig.run(s), rig.run(s)
        other = rig.run(roll_schedule(period_s=4.0))  # same set-up, another test: reused too
    assert first.metadata["setup_reused"] is False
    assert second.metadata["setup_reused"] is True and other.metadata["setup_reused"] is True
    for name in ("FL toe", "FL Fz", "RR wheel centre z", "body z"):
        assert np.array_equal(first.get_channel(name), second.get_channel(name))
    assert first.setup_offsets == second.setup_offsets


def test_a_different_setup_settles_again():
    with VirtualKCTestRig() as rig:
        bounce = rig.run(bounce_schedule(period_s=4.0))
        lateral = rig.run(CreateKCTest("1.1"))  # its set-up has other pad and tyre modes
        assert lateral.metadata["setup_reused"] is False
        again = rig.run(CreateKCTest("1.1"))
        assert again.metadata["setup_reused"] is True
        np.testing.assert_array_equal(lateral.get_channel("FL Fy"), again.get_channel("FL Fy"))
    assert bounce.metadata["setup_reused"] is False
    with VirtualKCTestRig() as fresh:
        assert fresh.run(bounce_schedule(period_s=4.0)).metadata["setup_reused"] is False


def _car(path: Path, total_kg: float, name: str) -> Path:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["mass"]["total_kg"] = total_kg
    data["name"] = name
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return path


def _pad_load_at_setup(result) -> float:
    """The total vertical pad load at the set-up sample (N): the car's weight, since the table holds
    it alone (a conservation law: nothing else carries the car)."""
    k = result.metadata["setup_sample"]
    return sum(float(result.get_channel(f"{c} Fz")[k]) for c in ("FL", "FR", "RL", "RR"))


@pytest.mark.parametrize("how", ["edited in place", "rig.vehicle assigned"])
def test_another_car_never_gets_the_saved_setup_of_the_first(tmp_path, how):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    light = _car(tmp_path / "car.json", 1100.0, "light car")
    schedule = bounce_schedule(amplitude_m=0.01, period_s=2.0)
    with VirtualKCTestRig(FMU_PATH, vehicle=light) as rig:
        first = rig.run(schedule)
        if how == "edited in place":
            _car(light, 1600.0, "heavy car")
        else:
            rig.vehicle = load_vehicle(_car(tmp_path / "heavy.json", 1600.0, "heavy car"))
        second = rig.run(schedule)
        third = rig.run(schedule)  # the heavy car's own set-up is reused
    assert _pad_load_at_setup(first) == pytest.approx(1100.0 * G, rel=1e-6)
    assert second.metadata["setup_reused"] is False
    assert _pad_load_at_setup(second) == pytest.approx(1600.0 * G, rel=1e-6)
    assert second.metadata["vehicle"] == second.vehicle_name == "heavy car"
    assert second.metadata["vehicle_data"]["mass"]["total_kg"] == 1600.0
    assert third.metadata["setup_reused"] is True
    np.testing.assert_array_equal(third.get_channel("FL Fz"), second.get_channel("FL Fz"))



def test_a_vehicle_file_gone_before_a_run_is_an_error_naming_it(tmp_path):
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    car = _car(tmp_path / "car.json", 1250.0, "car")
    schedule = bounce_schedule(amplitude_m=0.01, period_s=2.0)
    with VirtualKCTestRig(FMU_PATH, vehicle=car) as rig:
        rig.run(schedule)
        car.unlink()
        with pytest.raises(VehicleFileError) as info:
            rig.run(schedule)  # never the saved set-up of a file that is gone
        assert info.value.path == str(car.resolve())
        _car(car, 1250.0, "car")
        assert rig.run(schedule).metadata["setup_reused"] is True  # the same content again



def test_the_set_up_alone_is_saved_so_the_next_test_measuring_it_does_not_settle_again():
    """Tests 1.1 and 1.2 both measure their static tyre loads on a set-up run first (their amplitudes
    are fractions of them): the same set-up, so the second measuring run starts from the state the
    first saved, with or without recorded inputs (before, a schedule that is its set-up alone was never
    saved, and every such test settled twice)."""
    from kcengine.plan.testplan import setup_schedule_of

    first, second = CreateKCTest("1.1"), CreateKCTest("1.2")
    assert first.needs_setup_values and second.needs_setup_values
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        for record in (False, True):
            a = rig.run(setup_schedule_of(first), record_inputs=record)
            b = rig.run(setup_schedule_of(second), record_inputs=record)
            assert a.metadata["setup_reused"] is False and b.metadata["setup_reused"] is True
            assert np.array_equal(a.data, b.data)
