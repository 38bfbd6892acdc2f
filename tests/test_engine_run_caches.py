"""A rig plans a test, builds its schedule and the schedule's input tables once, and keeps them for
the runs that follow; what a cached run returns equals a run on a fresh rig bit for bit, and a cached
plan still follows the set-up values the current vehicle gives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.plan.schedule import Schedule
from kcengine.plan.standard import bounce_schedule
from kcengine.run import rig as rig_module
from tests.conftest import FMU_PATH, require_built

REPO = Path(__file__).resolve().parents[1]
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
EXAMPLE = REPO / "vehicles" / "compact_car.json"


def _same(a, b) -> None:
    np.testing.assert_array_equal(a.data.view(np.uint64), b.data.view(np.uint64))
    np.testing.assert_array_equal(a.time.view(np.uint64), b.time.view(np.uint64))
    assert a.setup_offsets.keys() == b.setup_offsets.keys()
    assert all(np.array_equal(a.setup_offsets[k], b.setup_offsets[k], equal_nan=True) for k in a.setup_offsets)
    skip = {"date", "setup_reused"}
    assert {k: v for k, v in a.metadata.items() if k not in skip} == {
        k: v for k, v in b.metadata.items() if k not in skip}


def test_a_test_run_again_is_planned_and_tabled_once(monkeypatch):
    """Running test 4.1 three times plans it once and builds its input tables once (counted on the
    functions that do it); every run equals the run of a fresh rig, bit for bit."""
    counts = {"plan_test": 0, "real_values": 0}
    plan_test, real_values = rig_module.plan_test, Schedule.real_values

    def counted_plan(*args, **kwargs):
        counts["plan_test"] += 1
        return plan_test(*args, **kwargs)

    def counted_values(self, *args, **kwargs):
        counts["real_values"] += 1
        return real_values(self, *args, **kwargs)

    monkeypatch.setattr(rig_module, "plan_test", counted_plan)
    monkeypatch.setattr(Schedule, "real_values", counted_values)
    fmu = require_built(EMPTY_FMU, ".venv/bin/python fmu/build.py --variant all")
    test = CreateKCTest("4.1")
    with VirtualKCTestRig(fmu) as rig:
        runs = [rig.run(test) for _ in range(2)] + [rig.run(CreateKCTest("4.1"))]  # an equal test too
    assert counts == {"plan_test": 1, "real_values": 1}
    with VirtualKCTestRig(fmu) as fresh:
        reference = fresh.run(test)
    for result in runs:
        _same(result, reference)
    assert not runs[0].time.flags.writeable and not runs[0].data.flags.writeable


def test_kept_tables_are_bounded_and_a_schedule_dropped_is_built_again(monkeypatch):
    """A rig keeps the tables of its last few schedules only; one pushed out is built again (and
    still gives the same result)."""
    fmu = require_built(EMPTY_FMU, ".venv/bin/python fmu/build.py --variant all")
    schedules = [bounce_schedule(period_s=1.0 + k / 10, sample_rate=50.0) for k in range(rig_module._SCHEDULES_KEPT + 1)]
    with VirtualKCTestRig(fmu) as rig:
        first = rig.run(schedules[0])
        for s in schedules[1:]:
            rig.run(s)
        assert len(rig._inputs) == rig_module._SCHEDULES_KEPT and id(schedules[0]) not in rig._inputs
        _same(rig.run(schedules[0]), first)


def _car(path: Path, total_kg: float) -> Path:
    data = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    data["mass"]["total_kg"] = total_kg
    data["name"] = f"car of {total_kg:g} kg"
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return path


@pytest.mark.parametrize("test_no", ["1.1"])
def test_a_kept_plan_follows_the_set_up_values_of_the_current_vehicle(tmp_path, test_no):
    """Test 1.1's amplitudes refer to the static loads: after the car gets heavier, the rig that ran it
    before builds its schedule from the new loads, and its result equals a fresh rig's with that car."""
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    light, heavy = _car(tmp_path / "light.json", 1200.0), _car(tmp_path / "heavy.json", 1500.0)
    test = CreateKCTest(test_no)
    with VirtualKCTestRig(fmu, vehicle=light) as rig:
        before = rig.run(test)
        rig.vehicle = heavy
        after = rig.run(test)
    with VirtualKCTestRig(fmu, vehicle=heavy) as fresh:
        reference = fresh.run(test)
    assert before.metadata["setup_values"]["fz"] != after.metadata["setup_values"]["fz"]
    _same(after, reference)


def test_output_tables_kept_between_runs_leave_nothing_behind():
    """The rig reads outputs into tables it keeps from run to run: a short run after a long one, and
    the long one again after it, equal runs on fresh rigs bit for bit (on the real FMU, whose outputs
    differ from run to run), and the result holds none of the kept memory."""
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    long, short = bounce_schedule(period_s=3.0), bounce_schedule(period_s=1.5, amplitude_m=0.02)
    with VirtualKCTestRig(fmu) as rig:
        runs = [rig.run(long), rig.run(short), rig.run(long)]
        kept = [table for table in rig._scratch.values()]
    for schedule, result in zip((long, short, long), runs, strict=True):
        with VirtualKCTestRig(fmu) as fresh:
            _same(result, fresh.run(schedule))
        assert not any(np.shares_memory(result.data, table) for table in kept)
