"""Smoke tests of kcengine with the REAL FMU (fmu/build/VirtualKCRig.fmu).

These fail, not skip, when the FMU is missing: the suite always builds it. They check plumbing
that needs the real model (the demo end to end, I/O alignment on a real output, reset between
runs, the C vehicle loader's messages against load_vehicle's); the physics tests are elsewhere.
"""

import copy
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kcengine import FmuError, KCResult, Schedule, Vehicle, VehicleFileError, load_vehicle
from kcengine.cli import main
from kcengine.schedules import bounce_schedule
from tests.conftest import require_built

REPO = Path(__file__).resolve().parents[1]
REAL_FMU = REPO / "fmu" / "build" / "VirtualKCRig.fmu"
EXAMPLE = REPO / "vehicles" / "compact_car.json"


@pytest.fixture(scope="module")
def real_fmu():
    return require_built(REAL_FMU, ".venv/bin/python fmu/build.py")



def test_demo_runs_and_writes_results(real_fmu, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--fmu", str(real_fmu), "--period", "4"]) == 0
    printed = capsys.readouterr().out
    for label in (
        "bump steer [deg/m]",
        "bump camber [deg/m]",
        "wheel rate [N/mm]",
        "roll stiffness [N.m/deg]",
    ):
        assert label in printed
    metrics = pd.read_csv(out / "metrics.csv")
    assert len(metrics) == 58 + 18  # bounce: 24 gradients and rates + 34 geometry rows; roll: 18 (3 stiffnesses)
    assert np.isfinite(metrics["value"]).all(), metrics[~np.isfinite(metrics["value"])]
    for name in ("setup", "bounce", "roll"):
        result = KCResult.read_csv(out / f"{name}.csv")
        assert len(result) > 3
        assert all(math.isfinite(v) for v in result.setup_offsets.values())


def test_output_sample_comes_from_the_inputs_at_the_same_time(rig):
    schedule = bounce_schedule(period_s=2.0)
    result = rig.run(schedule)
    mask = result.phase_mask("bounce")
    commanded = schedule.real_values(["table_z"], [0.0])[:, 0] * 1000.0
    np.testing.assert_allclose(result.get_channel("table z")[mask], commanded[mask], rtol=0, atol=1e-9)
    assert result.metadata["setup_sample"] == 1
    assert result.get_channel("setup locked")[1] == 1


def test_runs_are_repeatable_after_reset(rig):
    schedule = bounce_schedule(period_s=1.0)
    first = rig.run(schedule).to_dataframe()
    rig.settle()
    again = rig.run(schedule).to_dataframe()
    pd.testing.assert_frame_equal(first, again)


def test_example_vehicle_passes_the_assembly_check(real_fmu):
    vehicle = load_vehicle(EXAMPLE, check_assembly=True, fmu_path=real_fmu)
    assert vehicle.name == "kcrig example compact car"


BAD_VEHICLES = {
    "missing": lambda d: d["front"]["spring"].pop("rate_N_per_mm"),
    "several missing": lambda d: d.pop("rear"),
    "unknown": lambda d: d["front"]["spring"].update(rate_N_per_mn=1.0),
    "unknown top": lambda d: d.update(frnt={}),
    "range": lambda d: d["mass"].update(total_kg=50),
    "type": lambda d: d["mass"].update(total_kg="1250"),
    "vec3 length": lambda d: d["front"]["hardpoints"].update(lca_front=[1.0, 2.0]),
    "vec3 component": lambda d: d["front"]["hardpoints"].update(lca_front=[1.0, "a", 3.0]),
    "enum": lambda d: d["front"].update(template="DoubleWishbone"),
    "group": lambda d: d["front"].update(spring=28.0),
    "string": lambda d: d.update(name=5),
}


@pytest.mark.parametrize("case", sorted(BAD_VEHICLES))
def test_load_vehicle_messages_match_the_fmus_c_loader(rig, tmp_path, case):
    data = copy.deepcopy(json.loads(EXAMPLE.read_text()))
    BAD_VEHICLES[case](data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data, indent=2))
    with pytest.raises(VehicleFileError) as python_error:
        load_vehicle(path)
    rig.vehicle = Vehicle(name="", source="", path=path, raw={}, values={}, si={})  # bypass the Python check
    try:
        with pytest.raises(FmuError) as fmu_error:
            rig.run(Schedule(stop_time=0.01, sample_rate=100.0, variables=rig.catalog))
    finally:
        rig.vehicle = None
    assert fmu_error.value.function == "fmi2ExitInitializationMode"
    assert any(line.endswith(str(python_error.value)) for line in fmu_error.value.messages), (
        str(python_error.value),
        fmu_error.value.messages,
    )
