"""load_vehicle: the example loads; each kind of mistake gives a VehicleFileError naming the key."""

import copy
import json
import math
from pathlib import Path

import pytest

from kcengine import VehicleFileError, check_assembly, load_vehicle
from kcengine.vehicle import vehicle_schema

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "vehicles" / "compact_car.json"
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"
BASE = json.loads(EXAMPLE.read_text())


def write(tmp_path, data=None, text=None):
    path = tmp_path / "car.json"
    path.write_text(text if text is not None else json.dumps(data, indent=2))
    return path


def modified(change):
    data = copy.deepcopy(BASE)
    change(data)
    return data


def error_for(tmp_path, change=None, text=None):
    path = write(tmp_path, modified(change) if change else None, text)
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(path)
    error = info.value
    assert error.path == str(path)
    assert str(error).startswith(f"vehicle file '{path}': ")
    return error


def test_example_loads_with_si_values():
    vehicle = load_vehicle(EXAMPLE)
    assert vehicle.name == "kcrig example compact car"
    assert vehicle.source.startswith("Representative")
    assert vehicle["mass.total_kg"] == 1250.0
    assert vehicle["mass.cog_z_mm"] == pytest.approx(0.54)
    assert vehicle["front.spring.rate_N_per_mm"] == pytest.approx(28000.0)
    assert vehicle["front.wheel.toe_deg"] == pytest.approx(math.radians(0.1))
    assert vehicle["front.anti_roll_bar.torsional_rate_Nm_per_deg"] == pytest.approx(15.0 * 180 / math.pi)
    assert vehicle["front.hardpoints.wheel_center"] == pytest.approx((0.0, 0.74, 0.3))
    assert vehicle.values["front.hardpoints.wheel_center"] == (0.0, 740.0, 300.0)
    assert vehicle["front.template"] == "MacPhersonStrut"
    # every key of the schema but the other variants' (the two-link lower arm's points, the double wishbone's,
    # the multi-link's)
    others = {k for k, spec in vehicle_schema().items() if spec.when_key is not None
              and not {"a_arm", "MacPhersonStrut", "TwistBeam"} & set(spec.when_values)}
    double_wishbone = {k for k, spec in vehicle_schema().items() if spec.when_values == ("DoubleWishbone",)}
    multilink = {k for k, spec in vehicle_schema().items() if spec.when_values == ("MultiLink",)}
    assert "front.hardpoints.uca_outer" in double_wishbone
    assert "rear.multilink.hardpoints.toe_link_body" in multilink
    solid_axle = {k for k, spec in vehicle_schema().items()
                  if spec.when_values in (("SolidAxle",), ("Panhard",), ("Watt",))}
    assert {"rear.solid_axle.lower_link_axle", "rear.solid_axle.panhard_axle", "rear.solid_axle.watt_pivot"} <= solid_axle
    assert others == ({"front.hardpoints.front_link_outer", "front.hardpoints.rear_link_outer"} | double_wishbone
                      | multilink | solid_axle)
    # (an other variant's number or choice left out reads as 0 or its first value, as in C; a point is not read)
    assert set(vehicle.si) == set(vehicle_schema()) - {k for k in others if vehicle_schema()[k].type == "vec3"}
    assert vehicle.raw["mass"]["total_kg"] == 1250.0


def test_missing_key(tmp_path):
    error = error_for(tmp_path, lambda d: d["front"]["spring"].pop("rate_N_per_mm"))
    assert error.key == "front.spring.rate_N_per_mm"
    assert str(error).endswith(
        "missing key 'front.spring.rate_N_per_mm' (Coil spring rate: a number in N/mm)"
    )


def test_several_missing_keys_reports_the_first_and_the_count(tmp_path):
    error = error_for(tmp_path, lambda d: d.pop("rear"))
    assert error.key == "rear.template"
    # the keys of one rear template (or of a choice within it) are left out: their chooser is missing
    n_rear = sum(1 for key, spec in vehicle_schema().items()
                 if key.startswith("rear.") and spec.required and spec.when_key is None)
    assert f"and {n_rear - 1} more required keys are missing" in str(error)


def test_unknown_key_with_suggestion(tmp_path):
    error = error_for(tmp_path, lambda d: d["front"]["spring"].update(rate_N_per_mn=1.0))
    assert error.key == "front.spring.rate_N_per_mn"
    assert str(error).endswith(
        "unknown key 'front.spring.rate_N_per_mn' (did you mean 'front.spring.rate_N_per_mm'?)"
    )
    error = error_for(tmp_path, lambda d: d.update(frnt={}))
    assert "(did you mean 'front'?)" in str(error)


def test_wrong_types(tmp_path):
    error = error_for(tmp_path, lambda d: d["mass"].update(total_kg="1250"))
    assert error.key == "mass.total_kg"
    assert str(error).endswith("key 'mass.total_kg': expected a number in [100, 10000] kg, got a string")
    error = error_for(tmp_path, lambda d: d["mass"].update(total_kg=True))
    assert error.got == "a boolean"
    error = error_for(tmp_path, lambda d: d["front"]["hardpoints"].update(lca_front=[1.0, 2.0]))
    assert str(error).endswith(
        "key 'front.hardpoints.lca_front': expected an array of 3 numbers (mm), got an array of 2 values"
    )
    error = error_for(tmp_path, lambda d: d["front"]["hardpoints"].update(lca_front=[1.0, "a", 3.0]))
    assert str(error).endswith(
        "key 'front.hardpoints.lca_front', component 2 (y): expected a number in [-10000, 10000] mm, got a string"
    )
    error = error_for(tmp_path, lambda d: d.update(name=5))
    assert str(error).endswith("key 'name': expected a string, got a number")
    error = error_for(tmp_path, lambda d: d["front"].update(spring=28.0))
    assert error.key == "front.spring"
    assert "expected an object (holding keys such as 'front.spring.rate_N_per_mm'), got a number" in str(
        error
    )
    error = error_for(tmp_path, text="[1, 2]")
    assert error.key is None and "expected a JSON object at the top level, got an array" in str(error)


def test_out_of_range_gives_range_and_unit(tmp_path):
    error = error_for(tmp_path, lambda d: d["mass"].update(total_kg=50))
    assert error.key == "mass.total_kg"
    assert (error.expected, error.got) == ("a number in [100, 10000] kg", "50")
    error = error_for(tmp_path, lambda d: d["front"]["hardpoints"].update(wheel_center=[0.0, 740.0, 1e5]))
    assert "component 3 (z): expected a number in [-10000, 10000] mm, got 100000.0" in str(error)


def test_enum(tmp_path):
    error = error_for(tmp_path, lambda d: d["front"].update(template="MultiLink"))
    assert error.key == "front.template"
    assert str(error).endswith(
        "key 'front.template': expected one of 'MacPhersonStrut', 'DoubleWishbone', got 'MultiLink'"
    )


def test_non_finite(tmp_path):
    text = EXAMPLE.read_text().replace('"total_kg": 1250.0', '"total_kg": NaN')
    error = error_for(tmp_path, text=text)
    assert error.key == "mass.total_kg" and "expected a finite number, got NaN" in str(error)
    text = EXAMPLE.read_text().replace('"cog_x_mm": -995.0', '"cog_x_mm": -1e999')
    error = error_for(tmp_path, text=text)
    assert error.key == "mass.cog_x_mm" and "got -1e999 (beyond the range of a double)" in str(error)


def test_syntax_duplicates_dotted_names_and_unreadable_files(tmp_path):
    error = error_for(tmp_path, text='{"name": "x",}')
    assert error.key is None and "JSON syntax error at line 1, column" in str(error)
    text = EXAMPLE.read_text().replace('"total_kg": 1250.0,', '"total_kg": 1250.0, "total_kg": 1300.0,')
    error = error_for(tmp_path, text=text)
    assert error.key == "mass.total_kg" and "duplicate member name 'total_kg' in 'mass'" in str(error)
    error = error_for(tmp_path, lambda d: d.update({"mass.total_kg": 1.0}))
    assert "member name 'mass.total_kg' contains '.'" in str(error)
    with pytest.raises(VehicleFileError, match="cannot open the file"):
        load_vehicle(tmp_path / "missing.json")


def test_check_assembly_plumbing_with_the_empty_fmu():
    if not EMPTY_FMU.is_file():
        pytest.fail(f"{EMPTY_FMU} not built: run '.venv/bin/python fmu/build.py --variant empty'")
    vehicle = check_assembly(EXAMPLE, fmu_path=EMPTY_FMU)
    assert vehicle.name == "kcrig example compact car"


def test_check_assembly_turns_an_fmu_error_into_a_vehicle_file_error(monkeypatch):
    from kcengine import FmuError
    from kcengine.run.rig import VirtualKCTestRig

    def failing_run(self, schedule, record_inputs=False, progress=None):
        raise FmuError(
            "fmi2ExitInitializationMode",
            3,
            0.0,
            [
                "[Error] logStatusError: front.hardpoints.tierod_outer: the tie rod cannot reach the steering arm"
            ],
        )

    monkeypatch.setattr(VirtualKCTestRig, "run", failing_run)
    with pytest.raises(VehicleFileError) as info:
        check_assembly(EXAMPLE, fmu_path=EMPTY_FMU)
    assert info.value.key == "front.hardpoints.tierod_outer"
    assert "tie rod cannot reach" in info.value.got
