"""The two vehicle-file loaders (kcengine.load_vehicle and the FMU's C reader, fmu/src/vehicle_file.c and
json.c) agree on the inputs where they once parted: a leading UTF-8 byte order mark, an escaped lone
surrogate, a huge unknown key, and the rules that join several keys (a wheel centre far below the tyre's
loaded radius, rack housing mounts without a radial or torsional rate). Each case is loaded by both, and
the FMU's own messages are checked where the model used to fail later and elsewhere.

The C reader runs as tests/c/test_vehicle_file.c under AddressSanitizer and UBSan (the fixture of
tests/test_c_vehicle_reader.py).
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import pytest

from kcengine import VehicleFileError, load_vehicle
from tests.fmu_harness import FmuRun
from tests.test_c_vehicle_reader import COMPACT_CAR, Build, check_paths
from tests.test_c_vehicle_reader import build as build  # noqa: F401  (the module's fixture, shared)

BASE: dict[str, Any] = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
GRAVITY = 9.80665
BOM = b"\xef\xbb\xbf"


def _doc(**changes: Any) -> dict[str, Any]:
    """The example vehicle with dotted keys (written with '__' for '.') replaced."""
    doc = copy.deepcopy(BASE)
    for dotted, value in changes.items():
        node = doc
        *parents, last = dotted.split("__")
        for part in parents:
            node = node[part]
        node[last] = value
    return doc


def _both(build: Build, tmp_path: Path, contents: list[bytes]) -> list[tuple[str, str]]:
    """(C reader's message, Python loader's message) per file: 'OK' or the text after the file name."""
    paths = []
    for i, data in enumerate(contents):
        path = tmp_path / f"car_{i:02d}.json"
        path.write_bytes(data)
        paths.append(path)
    out = []
    for path, c_text in zip(paths, check_paths(build, tmp_path, paths), strict=True):
        try:
            load_vehicle(path)
            py_text = "OK"
        except VehicleFileError as exc:
            py_text = str(exc).removeprefix(f"vehicle file '{path}': ")
        out.append((c_text, py_text))
    return out


def _encoded(doc: Any) -> bytes:
    return json.dumps(doc, indent=2).encode("utf-8")


def test_a_leading_byte_order_mark_is_skipped_by_both_loaders(build: Build, tmp_path: Path) -> None:
    broken = _encoded(BASE).replace(b'"mass": {', b'"mass": {,', 1)
    results = _both(build, tmp_path, [BOM + _encoded(BASE), BOM + broken, broken])
    assert results[0] == ("OK", "OK")
    assert dict(load_vehicle(tmp_path / "car_00.json").si) == dict(load_vehicle(COMPACT_CAR).si)
    # a syntax error after the mark: the same position in both, counted as if the mark were not there
    line = 1 + next(i for i, t in enumerate(broken.decode().splitlines()) if '"mass": {,' in t)
    for c_text, py_text in results[1:]:
        assert c_text.startswith(f"JSON syntax error at line {line}, column 12: ")
        assert py_text.startswith(f"JSON syntax error at line {line}, column 12: ")
    assert results[1] == results[2]


@pytest.mark.parametrize(
    ("escaped", "code", "why"),
    [
        ("\\ud800", "D800", "a high surrogate must be followed by a \\uDC00-\\uDFFF escape"),
        ("\\udc00", "DC00", "a low surrogate without a high one before it"),
        ("\\ud800\\u0041", "D800", "a high surrogate must be followed by a \\uDC00-\\uDFFF escape"),
        ("ok \\\\ud800 \\udbff", "DBFF", "a high surrogate must be followed by a \\uDC00-\\uDFFF escape"),
    ],
)
def test_an_escaped_lone_surrogate_is_a_one_line_error_in_both_loaders(
    build: Build, tmp_path: Path, escaped: str, code: str, why: str
) -> None:
    text = json.dumps(BASE, indent=2).replace('"kcrig example compact car"', f'"car {escaped}"', 1)
    line = next(i for i, t in enumerate(text.splitlines(), start=1) if '"name"' in t and "car " in t)
    [(c_line, py_line)] = _both(build, tmp_path, [text.encode("ascii")])
    assert c_line == py_line, (c_line, py_line)
    assert "\n" not in py_line and py_line.startswith(f"JSON syntax error at line {line}, column ")
    assert py_line.endswith(f"unpaired UTF-16 surrogate \\u{code} in a string ({why})")


def test_an_escaped_surrogate_pair_is_one_character_in_both_loaders(build: Build, tmp_path: Path) -> None:
    text = json.dumps(BASE).replace('"kcrig example compact car"', '"car \\ud83d\\ude97"', 1)
    assert _both(build, tmp_path, [text.encode("ascii")]) == [("OK", "OK")]
    assert load_vehicle(tmp_path / "car_00.json").name == "car \U0001f697"


def test_a_huge_unknown_key_is_reported_quickly_with_a_suggestion(build: Build, tmp_path: Path) -> None:
    doc = copy.deepcopy(BASE)
    doc["mass"]["t" + "x" * 100_000] = 1
    path = tmp_path / "huge.json"
    path.write_bytes(_encoded(doc))
    start = time.perf_counter()
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(path)
    elapsed = time.perf_counter() - start
    assert elapsed < 10.0, f"{elapsed:.1f} s for one unknown key"  # it took 69 s when the whole key was compared
    assert info.value.key.startswith("mass.txxx")
    assert str(info.value).endswith(f"unknown key 'mass.t{'x' * 79}...' (did you mean 'mass.total_kg'?)")
    [(c_line, py_line)] = _both(build, tmp_path, [_encoded(doc)])
    assert c_line == py_line


@pytest.mark.parametrize(
    ("where", "name", "suggestion"),
    [
        ("", "spring", "front.spring"),  # nothing close at the top level: the same name further down
        ("front", "lca_front", "front.hardpoints.lca_front"),
        ("front", "spirng", "front.spring"),
        ("mass", "totl_kg", "mass.total_kg"),
        ("", "zzzzzz", "name"),  # no such name anywhere: the nearest one
    ],
)
def test_both_loaders_suggest_the_same_key(build: Build, tmp_path: Path, where: str, name: str, suggestion: str) -> None:
    doc = copy.deepcopy(BASE)
    node = doc
    for part in filter(None, where.split(".")):
        node = node[part]
    node[name] = 1
    full = f"{where}.{name}" if where else name
    [(c_text, py_text)] = _both(build, tmp_path, [_encoded(doc)])
    assert c_text == py_text == f"unknown key '{full}' (did you mean '{suggestion}'?)"


def _static_corner_load(axle: str) -> float:
    """The heavier side's share of the weight on one axle, by the lever rule on the file's numbers."""
    mass = BASE["mass"]
    x_front = BASE["front"]["hardpoints"]["wheel_center"][0]
    x_rear = BASE["rear"]["hardpoints"]["wheel_center"][0]
    weight = mass["total_kg"] * GRAVITY
    axle_load = weight * ((mass["cog_x_mm"] - x_rear) if axle == "front" else (x_front - mass["cog_x_mm"]))
    axle_load /= x_front - x_rear
    track_half = BASE[axle]["hardpoints"]["wheel_center"][1]
    return axle_load * (track_half + abs(mass["cog_y_mm"])) / (2 * track_half)


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_a_wheel_centre_far_below_the_loaded_radius_is_refused_by_both_loaders(
    build: Build, tmp_path: Path, axle: str
) -> None:
    tyre = BASE[axle]["tyre"]
    deflection = _static_corner_load(axle) / tyre["vertical_rate_N_per_mm"]  # mm
    lowest = tyre["unloaded_radius_mm"] - 3.0 * deflection
    x, y, _ = BASE[axle]["hardpoints"]["wheel_center"]
    key = f"{axle}.hardpoints.wheel_center"
    docs = [_doc(**{f"{axle}__hardpoints__wheel_center": [x, y, z]}) for z in (lowest + 0.5, lowest - 0.5, -20.0)]
    results = _both(build, tmp_path, [_encoded(d) for d in docs])
    assert results[0] == ("OK", "OK")
    for (c_line, py_line), z in zip(results[1:], (lowest - 0.5, -20.0), strict=True):
        assert c_line == py_line
        assert f"key '{key}', component 3 (z): expected a wheel-centre height of at least {lowest:.1f} mm" in py_line
        assert f"got {z:.1f} mm" in py_line and f"static deflection of {deflection:.1f} mm" in py_line
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(tmp_path / "car_02.json")
    assert info.value.key == key


def test_the_fmu_refuses_a_wheel_centre_below_the_ground_naming_the_key(tmp_path: Path) -> None:
    x, y, _ = BASE["front"]["hardpoints"]["wheel_center"]
    path = tmp_path / "low.json"
    path.write_bytes(_encoded(_doc(front__hardpoints__wheel_center=[x, y, 79.0])))
    log: list[str] = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        FmuRun(path, log=log)
    assert any("key 'front.hardpoints.wheel_center', component 3 (z)" in m for m in log), log


RACK = "front__bushings__rack_mounts__"


@pytest.mark.parametrize(
    ("changes", "key", "holds"),
    [
        ({RACK + "torsional_Nm_per_deg": 0.0}, "torsional_Nm_per_deg", "turning about its axis"),
        ({RACK + "radial_N_per_mm": 0.0}, "radial_N_per_mm", "across its axis"),
        ({RACK + "radial_N_per_mm": 0.0, RACK + "torsional_Nm_per_deg": 0.0}, "radial_N_per_mm", "across its axis"),
    ],
)
def test_compliant_rack_mounts_without_a_holding_rate_are_refused_by_key(
    build: Build, tmp_path: Path, changes: dict[str, float], key: str, holds: str
) -> None:
    [(c_line, py_line)] = _both(build, tmp_path, [_encoded(_doc(**changes))])
    assert c_line == py_line
    assert f"key 'front.bushings.rack_mounts.{key}': expected a rate > 0" in py_line
    assert py_line.endswith(f"got 0: nothing else holds the rack {holds}")
    log: list[str] = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        FmuRun(tmp_path / "car_00.json", log=log)
    assert any(f"key 'front.bushings.rack_mounts.{key}'" in m for m in log), log
    assert not any("cannot settle" in m for m in log), log


def test_rack_mounts_with_a_table_or_all_rates_zero_load_and_settle(build: Build, tmp_path: Path) -> None:
    ideal = {RACK + "radial_N_per_mm": 0.0, RACK + "torsional_Nm_per_deg": 0.0, RACK + "conical_Nm_per_deg": 0.0}
    table = {RACK + "torsional_Nm_per_deg": 0.0, RACK + "torsional_curve": [[0.0, 0.0], [1.0, 200.0], [2.0, 500.0]]}
    no_conical = {RACK + "conical_Nm_per_deg": 0.0}
    docs = [_doc(**ideal), _doc(**table), _doc(**no_conical)]
    assert _both(build, tmp_path, [_encoded(d) for d in docs]) == [("OK", "OK")] * 3
    for i in range(3):
        with FmuRun(tmp_path / f"car_{i:02d}.json") as run:
            run.setup()
            assert abs(run.get("solver.residual")) < 1e-3


TWO_LINK_CAR = COMPACT_CAR.parent / "compact_car_two_link.json"


def test_keys_of_another_variant_are_refused_and_its_own_required_by_both_loaders(build: Build, tmp_path: Path) -> None:
    """A key whose schema row says 'when front.lower_arm=...' is required for that variant and refused for
    the other, in the same words by both loaders; an absent chooser counts as its first value (a_arm)."""
    two_link = json.loads(TWO_LINK_CAR.read_text(encoding="utf-8"))
    assert two_link["front"]["lower_arm"] == "two_link" and "lca_outer" not in two_link["front"]["hardpoints"]
    a_arm_with_link = _doc(front__hardpoints__front_link_outer=[0.0, 700.0, 160.0])
    a_arm_without_outer = copy.deepcopy(BASE)
    del a_arm_without_outer["front"]["hardpoints"]["lca_outer"]
    two_link_with_outer = copy.deepcopy(two_link)
    two_link_with_outer["front"]["hardpoints"]["lca_outer"] = [0.0, 700.0, 160.0]
    two_link_without_rear = copy.deepcopy(two_link)
    del two_link_without_rear["front"]["hardpoints"]["rear_link_outer"]
    explicit_a_arm = _doc(front__lower_arm="a_arm")
    results = _both(build, tmp_path, [_encoded(d) for d in (two_link, explicit_a_arm, a_arm_with_link,
                                                             a_arm_without_outer, two_link_with_outer,
                                                             two_link_without_rear)])
    for c_text, py_text in results:
        assert c_text == py_text, (c_text, py_text)
    texts = [c for c, _ in results]
    assert texts[:2] == ["OK", "OK"]
    assert texts[2] == ("key 'front.hardpoints.front_link_outer': not used when 'front.lower_arm' is 'a_arm' "
                        "(it belongs to 'front.lower_arm' = two_link); remove it")
    assert texts[3].startswith("missing key 'front.hardpoints.lca_outer' (")
    assert texts[3].endswith(", required when 'front.lower_arm' is 'a_arm'")
    assert texts[4] == ("key 'front.hardpoints.lca_outer': not used when 'front.lower_arm' is 'two_link' "
                        "(it belongs to 'front.lower_arm' = a_arm); remove it")
    assert texts[5].startswith("missing key 'front.hardpoints.rear_link_outer' (")
    assert texts[5].endswith(", required when 'front.lower_arm' is 'two_link'")
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(tmp_path / "car_02.json")
    assert info.value.key == "front.hardpoints.front_link_outer"
