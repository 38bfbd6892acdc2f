"""Vehicle files of the multi-link rear: a MultiLink car missing one of its keys and a TwistBeam car carrying
one are refused naming the key, in the same words by the C reader (tests/c/test_vehicle_file.c under the
sanitizers) and kcengine.load_vehicle; what the schema cannot say (an optional twist-beam key, the links'
geometry) the FMU's build refuses by key; and the multi-link sedan cycles clean under the sanitizers."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from kcengine import VehicleFileError, load_vehicle
from tests.fmu_harness import ROOT, temp_vehicle
from tests.test_c_vehicle_reader import COMPACT_CAR, Build
from tests.test_c_vehicle_reader import build as build  # noqa: F401  (the module's fixture, shared)
from tests.test_fmu_double_wishbone import _init_error
from tests.test_fmu_model_behaviour import run_model_cycles, sanitized_fmu
from tests.test_vehicle_loaders_agree import _both, _encoded

SEDAN = ROOT / "vehicles" / "sedan_multilink.json"


def test_template_keys_are_required_and_refused_by_both_loaders(build: Build, tmp_path: Path) -> None:
    sedan = json.loads(SEDAN.read_text(encoding="utf-8"))
    compact = json.loads(COMPACT_CAR.read_text(encoding="utf-8"))
    missing_link = copy.deepcopy(sedan)
    del missing_link["rear"]["multilink"]["hardpoints"]["toe_link_body"]
    missing_bushing = copy.deepcopy(sedan)
    del missing_bushing["rear"]["multilink"]["bushings"]["lower_rear_upright"]["conical_Nm_per_deg"]
    twist_with_multilink = copy.deepcopy(compact)
    twist_with_multilink["rear"]["multilink"] = {"spring_on": "upright"}
    multilink_with_twist = copy.deepcopy(sedan)
    multilink_with_twist["rear"]["twist_beam"] = {"shear_centre_x_mm": -2400.0}
    multilink_with_pivot = copy.deepcopy(sedan)
    multilink_with_pivot["rear"]["hardpoints"]["pivot"] = [-2300.0, 650.0, 330.0]
    results = _both(build, tmp_path, [_encoded(d) for d in (sedan, missing_link, missing_bushing, twist_with_multilink,
                                                             multilink_with_twist, multilink_with_pivot)])
    for c_text, py_text in results:
        assert c_text == py_text, (c_text, py_text)
    texts = [c for c, _ in results]
    assert texts[0] == "OK"
    required = ", required when 'rear.template' is 'MultiLink'"
    assert texts[1].startswith("missing key 'rear.multilink.hardpoints.toe_link_body' (") and texts[1].endswith(required)
    assert texts[2].startswith("missing key 'rear.multilink.bushings.lower_rear_upright.conical_Nm_per_deg' (")
    assert texts[2].endswith(required)
    assert texts[3] == ("key 'rear.multilink.spring_on': not used when 'rear.template' is 'TwistBeam' (it belongs "
                        "to 'rear.template' = MultiLink); remove it")
    assert texts[4] == ("key 'rear.twist_beam.shear_centre_x_mm': not used when 'rear.template' is 'MultiLink' "
                        "(it belongs to 'rear.template' = TwistBeam); remove it")
    assert texts[5] == ("key 'rear.hardpoints.pivot': not used when 'rear.template' is 'MultiLink' "
                        "(it belongs to 'rear.template' = TwistBeam); remove it")
    with pytest.raises(VehicleFileError) as info:
        load_vehicle(tmp_path / "car_01.json")
    assert info.value.key == "rear.multilink.hardpoints.toe_link_body"


HP = "rear.multilink.hardpoints."


@pytest.mark.parametrize(("modify", "expected"), [
    # an optional key of the twist beam's pivot bushing the schema cannot refuse: the template does
    ({"rear.bushings.pivot.friction_N": 50.0},
     "key 'rear.bushings.pivot.friction_N': a TwistBeam key, not allowed for rear.template MultiLink"),
    # three links on one upright point
    ({HP + "lower_rear_upright": [-2694.0, 714.0, 465.0]}, "three links share one upright point"),
    # a link of no length
    ({HP + "toe_link_upright": [-3007.0, 170.0, 200.0]}, f"keys '{HP}toe_link_body' and '{HP}toe_link_upright'"),
    # a right-side point
    ({HP + "lower_front_body": [-2027.0, -449.0, 242.0]}, f"key '{HP}lower_front_body': expected a left-side point"),
    # the toe link on the lateral link's line: two constraints the same, the upright's steer free
    ({HP + "toe_link_body": [-2715.75, 314.0, 191.0], HP + "toe_link_upright": [-2720.3, 641.6, 217.0]},
     "the five link lines do not locate the upright"),
    # a compliant link end that cannot hold the link's turn about its length
    ({"rear.multilink.bushings.toe_link_body.conical_Nm_per_deg": 0.0,
      "rear.multilink.bushings.toe_link_upright.conical_Nm_per_deg": 0.0},
     "key 'rear.multilink.bushings.toe_link_body.conical_Nm_per_deg': 0"),
    # a link in two bushings neither of which holds it along their axis (across the link), or along it
    ({"rear.multilink.bushings.toe_link_body.axial_N_per_mm": 0.0,
      "rear.multilink.bushings.toe_link_upright.axial_N_per_mm": 0.0},
     "keys 'rear.multilink.bushings.toe_link_body.axial_N_per_mm' and "
     "'rear.multilink.bushings.toe_link_upright.axial_N_per_mm': both 0"),
    ({"rear.multilink.bushings.lower_rear_body.radial_N_per_mm": 0.0,
      "rear.multilink.bushings.lower_rear_upright.radial_N_per_mm": 0.0},
     "keys 'rear.multilink.bushings.lower_rear_body.radial_N_per_mm' and "
     "'rear.multilink.bushings.lower_rear_upright.radial_N_per_mm': both 0"),
    # the bar's arm on its own axis
    ({HP + "arb_arm_end": [-2920.0, 600.0, 330.0]}, f"key '{HP}arb_arm_end': the anti-roll bar arm is 0.0 mm"),
    # the drop link along the bar arm: it cannot turn the bar
    ({HP + "droplink_lower": [-2620.0, 600.0, 330.0]}, "the drop link passes 0.0 mm from the anti-roll bar axis"),
])
def test_bad_multilink_file_names_the_key(tmp_path, modify, expected):
    doc = json.loads(SEDAN.read_text(encoding="utf-8"))
    for key, value in modify.items():
        *parents, last = key.split(".")
        node = doc
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    path = tmp_path / "car.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    message = _init_error(path)
    assert expected in message, message


@pytest.fixture(scope="module")
def asan_build(tmp_path_factory) -> Path:
    return sanitized_fmu(tmp_path_factory)


def test_cycles_under_sanitizers(asan_build, tmp_path):
    """tests/c/model_cycles.c: 40 cycles of instantiate, settle (or refuse a bad multi-link sedan), set-up,
    steps, state replay and free, every tenth on the compliant multi-link sedan; AddressSanitizer and UBSan."""
    bad = temp_vehicle({HP + "lower_rear_upright": [-2694.0, 714.0, 465.0]}, base=SEDAN)
    run_model_cycles(asan_build, tmp_path, bad, 40, SEDAN)
