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

from kcengine import FmuError, Schedule, Vehicle, VehicleFileError, check_assembly, load_vehicle
from kcengine.cli import main
from kcengine.plan.standard import bounce_schedule
from kcengine.results.formats.csv import read_csv
from tests.conftest import require_built

REPO = Path(__file__).resolve().parents[1]
REAL_FMU = REPO / "fmu" / "build" / "VirtualKCRig.fmu"
EXAMPLE = REPO / "vehicles" / "compact_car.json"


@pytest.fixture(scope="module")
def real_fmu():
    return require_built(REAL_FMU, ".venv/bin/python fmu/build.py")



def _demo(real_fmu: Path, out: Path, capsys, *extra: str) -> tuple[str, pd.DataFrame]:
    """Run ``kcrig demo``; check that its files read back to the metrics it wrote and printed; return
    what it printed and its metrics.csv."""
    from kcengine.analysis.metrics import bounce_metrics, roll_metrics
    from kcengine.cli import _format_value, summary_table

    assert main(["demo", "--out", str(out), "--fmu", str(real_fmu), "--period", "12", *extra]) == 0
    printed = capsys.readouterr().out
    written = pd.read_csv(out / "metrics.csv")
    assert len(written) == 58 + 18  # bounce: 24 gradients and rates + 34 geometry rows; roll: 18 (3 stiffnesses)
    assert np.isfinite(written["value"]).all(), written[~np.isfinite(written["value"])]
    results = {name: read_csv(out / f"{name}.csv") for name in ("setup", "bounce", "roll")}
    for result in results.values():
        assert len(result) > 3 and all(math.isfinite(v) for v in result.setup_offsets.values())
    again = pd.concat([bounce_metrics(results["bounce"]), roll_metrics(results["roll"])], ignore_index=True)
    pd.testing.assert_frame_equal(again[["metric", "location", "unit"]], written[["metric", "location", "unit"]])
    np.testing.assert_allclose(again["value"], written["value"], rtol=1e-9)  # CSV round trip of the channels
    table = summary_table(written).to_string(float_format=_format_value, na_rep="")
    assert table in printed  # the summary shows the numbers of metrics.csv
    return printed, written


def _metric(frame: pd.DataFrame, metric: str, location: str) -> float:
    row = frame[(frame["metric"] == metric) & (frame["location"] == location)]
    assert len(row) == 1, (metric, location)
    return float(row["value"].iloc[0])


def test_the_kinematic_demo_prints_the_reference_bump_steer_and_wheel_rate(real_fmu, tmp_path, capsys):
    """``kcrig demo --kinematic``: bump steer against the reference kinematics (front) and the twist
    beam's closed form (rear), wheel rate against the closed form of spring, tyre lean spring and
    contact-point geometry along them (tests/test_engine_metrics_physics.py), over the demo's window."""
    from tests.reference import macpherson
    from tests.test_engine_metrics_physics import (
        TwistBeamCorner,
        body_transform,
        closed_form_wheel_rate,
        fitted_slope,
        rig_toe,
        setup_travel,
    )
    from tests.test_engine_metrics_physics import V as vehicle

    out = tmp_path / "out"
    printed, metrics = _demo(real_fmu, out, capsys, "--kinematic")
    assert "(kinematic: ideal joints)" in printed
    bounce = read_csv(out / "bounce.csv")
    to_rig, rot = body_transform(bounce)
    window = (-20.0, 20.0)  # bounce_metrics' default, the demo's
    front = setup_travel(bounce, to_rig)
    for corner, side in (("FL", "left"), ("FR", "right")):
        expected = fitted_slope(lambda z, side=side: rig_toe(macpherson.solve_corner(vehicle, z, side=side)["axle"],
                                                              rot, side), front, window, 101)
        assert _metric(metrics, "bump steer", corner) == pytest.approx(expected, rel=1e-3)
    for corner, side in (("RL", "left"), ("RR", "right")):
        beam = TwistBeamCorner(bounce, to_rig, side)
        expected = fitted_slope(lambda z, beam=beam, side=side: rig_toe(beam.pose(z)["axle"], rot, side),
                                beam.travel0, window, 101)
        assert _metric(metrics, "bump steer", corner) == pytest.approx(expected, rel=1e-3)
    for corner, pose, travel0, key in (
        ("FL", lambda z: macpherson.solve_corner(vehicle, z, side="left"), front, "front"),
        ("RL", TwistBeamCorner(bounce, to_rig, "left").pose, TwistBeamCorner(bounce, to_rig, "left").travel0, "rear"),
    ):
        fz = bounce.setup_offsets[f"{corner} Fz"]
        expected = closed_form_wheel_rate(pose, travel0, key, fz, to_rig, rot) / 1e3  # N/mm
        assert _metric(metrics, "wheel rate", corner) == pytest.approx(expected, rel=5e-3)


def test_the_demo_of_the_compliant_car_writes_and_prints_the_same_numbers(real_fmu, tmp_path, capsys):
    """The example car as ``kcrig demo`` runs it: its files read back to the numbers it wrote
    and printed (its bump steer is checked by physics in test_engine_metrics_physics.py)."""
    printed, _ = _demo(real_fmu, tmp_path / "out", capsys)
    assert "(kinematic: ideal joints)" not in printed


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
    vehicle = check_assembly(EXAMPLE, fmu_path=real_fmu)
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
    "enum": lambda d: d["front"].update(template="MultiLink"),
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
