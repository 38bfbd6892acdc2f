"""The compliant multi-link sedan (vehicles/sedan_multilink.json) through the engine: the rear compliance
matrix (Maxwell-Betti, positive definite, mirrored), the lateral and braking compliance tests against the
rear contact-patch matrix, a stiffer toe-link bushing moving the lateral-force toe compliance the way a
spring in series does, and the standard tests' rear metrics in the published range (kc-reference section
4: rear bump steer 0 to +4 deg/m)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.compliance import compliance_matrix
from kcengine.analysis.metrics import standard_metrics
from tests.compliance_checks import PADS_HELD_IN_X, assert_matrix_symmetric_mirrored_positive, metric
from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH, ROOT, temp_vehicle

SEDAN = ROOT / "vehicles" / "sedan_multilink.json"
RATES = ("radial_N_per_mm", "axial_N_per_mm", "torsional_Nm_per_deg", "conical_Nm_per_deg")


@pytest.fixture(scope="module")
def rig():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    with VirtualKCTestRig(FMU_PATH, vehicle=SEDAN, parameters={"solver_tolerance": 1e-9}) as r:
        yield r


@pytest.mark.parametrize("axle", ["F", "R"])
def test_matrix_is_symmetric_mirrored_and_positive(rig, axle):
    assert_matrix_symmetric_mirrored_positive(rig, axle)


def _rear_patch(rig, held: bool):
    return (compliance_matrix(rig, "R", at="contact patch", inputs=PADS_HELD_IN_X if held else None)
            .derived().set_index(["corner", "response", "load"]))


@pytest.mark.parametrize(("test_no", "name", "response", "load"), [
    ("1.1", "lateral force toe (in phase)", "toe", "Fy"),
    ("1.1", "lateral force camber (in phase)", "camber", "Fy"),
    ("2.1", "braking force toe (in phase)", "toe", "Fx"),
])
def test_rear_compliance_tests_match_the_matrix(rig, test_no, name, response, load):
    """The test's in-phase compliance at both rear corners (large loads over a loop) within 5 % of the
    rear contact-patch matrix's (small steps at set-up)."""
    patch = _rear_patch(rig, held=load == "Fy")
    frame = standard_metrics(rig.run(CreateKCTest(test_no).replace(power_assist=False)))
    for corner in ("RL", "RR"):
        value = patch.loc[(corner, response, load), "in phase"]
        assert abs(value) > 1e-3
        assert metric(frame, name, corner) == pytest.approx(value, rel=0.05), corner


def _toe_link(scale: float) -> dict[str, float]:
    """The toe link's bushings at both ends with every rate times ``scale`` (0: an ideal rod)."""
    import json

    base = json.loads(SEDAN.read_text())["rear"]["multilink"]["bushings"]
    return {f"rear.multilink.bushings.toe_link_{end}.{r}": scale * base[f"toe_link_{end}"][r]
            for end in ("body", "upright") for r in RATES}


def _lateral(scale: float) -> tuple[float, float]:
    """(in-phase lateral-force toe, lateral compliance at the contact patch's left corner) of the rear."""
    path = temp_vehicle(_toe_link(scale), base=SEDAN)
    with VirtualKCTestRig(FMU_PATH, vehicle=path, parameters={"solver_tolerance": 1e-9}) as r:
        cm = compliance_matrix(r, "R", at="contact patch", inputs=PADS_HELD_IN_X)
        toe = cm.derived().set_index(["corner", "response", "load"]).loc[("RL", "toe", "Fy"), "in phase"]
        return float(toe), float(cm.si()[1, 1])


def test_a_stiffer_toe_link_bushing_moves_the_compliances_as_a_spring_does():
    """The toe link's bushings add s K1 to the stiffness (K1 positive semi-definite, s their scale): the
    compliance C(s) = (K0 + s K1)^-1 has dC/ds = -C K1 C, so a diagonal term (the lateral compliance at the
    contact patch) falls with every doubling, and an off-diagonal one (the lateral-force toe) moves one way
    by less each time (its series part a / (s + b)). The toe link's give is a measurable part of the toe
    compliance; an ideal rod there (no bushings at all) is stiffer laterally still."""
    toe = {s: _lateral(s) for s in (1.0, 2.0, 4.0, 0.0)}
    print({s: v for s, v in toe.items()})
    steps = [toe[2.0][0] - toe[1.0][0], toe[4.0][0] - toe[2.0][0]]
    assert abs(steps[0]) > 0.02 * abs(toe[1.0][0])  # the toe link's give is a measurable part
    assert steps[0] * steps[1] > 0 and abs(steps[1]) < abs(steps[0])
    lateral = [toe[s][1] for s in (1.0, 2.0, 4.0)]
    assert lateral[0] > lateral[1] > lateral[2]
    assert toe[0.0][1] < lateral[0]


def test_rear_bump_steer_and_metrics_in_the_published_range(rig):
    """Rear bump steer 0 to +4 deg/m (kc-reference section 4); roll and bounce metrics finite at the rear."""
    frame = standard_metrics(rig.run(CreateKCTest("4.1")))
    for corner in ("RL", "RR"):
        for name in ("bump steer", "bump camber", "wheel rate"):
            assert math.isfinite(metric(frame, name, corner)), (name, corner)
        rows = frame[(frame["metric"] == "bump steer") & (frame["location"] == corner)]
        per_m = float(rows["value"].iloc[0]) * {"deg/m": 1.0, "deg/mm": 1e3}[rows["unit"].iloc[0]]
        print(corner, per_m)
        assert 0.0 <= per_m <= 4.0
    roll = standard_metrics(rig.run(CreateKCTest("5.1")))
    rows = roll[(roll["metric"].isin(("roll camber", "roll steer"))) & roll["location"].isin(("RL", "RR"))]
    assert len(rows) == 4 and np.all(np.isfinite(rows["value"].to_numpy(dtype=float)))


def test_rear_pivot_bushing_channels_report_the_trailing_link_body_bushing():
    """The rig's rear 'pivot bushing' channels carry the lower front (trailing) link's body bushing: under a
    braking force at the contact patch the link's force along its length is radial in that bushing, so its
    deflection grows with the force on the compliant car (in the link's direction to within its bolt
    geometry) and stays zero on the kinematic car (ideal joints, no bushing)."""
    import json

    hp = json.loads(SEDAN.read_text())["rear"]["multilink"]["hardpoints"]
    link = np.subtract(hp["lower_front_upright"], hp["lower_front_body"])
    link /= np.linalg.norm(link)
    moved = {}
    for kinematic in (False, True):
        with VirtualKCTestRig(FMU_PATH, vehicle=SEDAN, parameters={"kinematic": kinematic}) as r:
            result = r.run(CreateKCTest("2.1"))
        d = np.column_stack([result.get_channel(f"RL pivot bushing {q}") for q in "xyz"])
        fx = result.get_channel("RL Fx")
        moved[kinematic] = (d, fx)
    d, fx = moved[False]
    slope = np.array([np.polyfit(fx, d[:, q], 1)[0] for q in range(3)])  # mm per N
    assert np.linalg.norm(slope) > 1e-5
    assert abs(np.dot(slope / np.linalg.norm(slope), link)) > 0.99
    assert np.all(moved[True][0] == 0.0)


def _bushing(radial: float, axial: float, torsional: float, conical: float) -> dict[str, float]:
    return dict(zip(RATES, (radial, axial, torsional, conical), strict=True))


# Other ways the build goes: the A-arm's upright joint as its two links' bushings in parallel; the spring
# and the drop link on the upright, with a link on ideal joints at both ends (a distance joint on the
# compliant car).
VARIANTS = {
    "A-arm on two upright bushings": {
        **{f"rear.multilink.bushings.upper_{e}_upright.{r}": v for e in ("front", "rear")
           for r, v in _bushing(9000.0, 2000.0, 3.0, 60.0).items()}},
    "spring and drop link on the upright, an ideal toe link": {
        "rear.multilink.spring_on": "upright", "rear.multilink.droplink_on": "upright",
        "rear.hardpoints.spring_lower": [-2700.0, 700.0, 250.0], "rear.hardpoints.spring_upper": [-2700.0, 640.0, 520.0],
        "rear.spring.free_length_mm": 330.0, "rear.bump_stop.length_mm": 150.0, "rear.rebound_stop.length_mm": 320.0,
        **{f"rear.multilink.bushings.toe_link_{e}.{r}": 0.0 for e in ("body", "upright") for r in RATES}},
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_other_builds_give_a_positive_definite_mirrored_matrix(variant):
    path = temp_vehicle(VARIANTS[variant], base=SEDAN)
    with VirtualKCTestRig(FMU_PATH, vehicle=path, parameters={"solver_tolerance": 1e-9}) as r:
        assert_matrix_symmetric_mirrored_positive(r, "R")
