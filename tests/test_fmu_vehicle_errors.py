"""Bad vehicle files: the FMU refuses them with fmi2Error and a message naming the key."""

from __future__ import annotations

import pytest
from fmpy.fmi1 import FMICallException

from tests.fmu_harness import FmuRun, temp_vehicle


def _init_error(path) -> str:
    log: list[str] = []
    with pytest.raises(FMICallException) as info:
        FmuRun(vehicle_file=path, log=log)
    assert "fmi2ExitInitializationMode" in str(info.value)
    return "\n".join(log)


@pytest.mark.parametrize(
    "modify,drop,expected",
    [
        ({}, ["front.spring.rate_N_per_mm"], "missing key 'front.spring.rate_N_per_mm'"),
        ({"front.spring.rat_N_per_mm": 20.0}, [], "unknown key 'front.spring.rat_N_per_mm'"),
        ({"front.spring.rate_N_per_mm": "stiff"}, [], "front.spring.rate_N_per_mm"),
        ({"front.spring.rate_N_per_mm": -5.0}, [], "front.spring.rate_N_per_mm"),
        ({"rear.tyre.vertical_rate_N_per_mm": 0.0}, [], "rear.tyre.vertical_rate_N_per_mm"),
        ({"front.template": "MultiLink"}, [], "front.template"),
        ({"front.hardpoints.lca_front": [1.0, 2.0]}, [], "front.hardpoints.lca_front"),
        # Zero-length link: the tie rod's two ends coincide.
        ({"front.hardpoints.tierod_outer": [-140.0, 370.0, 341.0]}, [], "tie rod"),
        # Cannot be assembled: the ball joint on the arm's own pivot axis.
        ({"front.hardpoints.lca_outer": [-155.0, 390.0, 235.0]}, [], "front.hardpoints.lca_outer"),
        # Coincident arm pivots: no pivot axis.
        ({"front.hardpoints.lca_rear": [20.0, 380.0, 230.0]}, [], "front.hardpoints.lca_rear"),
        # A right-side point where the left side is expected.
        ({"rear.hardpoints.wheel_center": [-2550.0, -730.0, 300.0]}, [], "rear.hardpoints.wheel_center"),
        # A drop link that cannot turn the bar (it passes through the bar axis).
        ({"front.hardpoints.arb_arm_end": [-280.0, 590.0, 250.0]}, [], "anti-roll bar"),
        # More unsprung mass than vehicle.
        ({"mass.total_kg": 150.0}, [], "mass.total_kg"),
    ],
)
def test_bad_vehicle_file_names_the_key(modify, drop, expected):
    message = _init_error(temp_vehicle(modify, drop))
    assert expected in message, message


def test_missing_vehicle_file_is_named(tmp_path):
    missing = tmp_path / "nope.json"
    message = _init_error(missing)
    assert "nope.json" in message


def test_syntax_error_gives_line(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{\n  "name": "x",\n  "mass": {,}\n}\n')
    message = _init_error(bad)
    assert "line 3" in message, message


def test_file_uri_with_percent_encoding(tmp_path):
    d = tmp_path / "dir with space"
    d.mkdir()
    src = temp_vehicle()
    target = d / "vehicle.json"
    target.write_text(src.read_text())
    uri = "file://" + str(target).replace(" ", "%20")
    with FmuRun(vehicle_file=uri) as run:
        assert run.get("FL.Fz") > 1000.0
