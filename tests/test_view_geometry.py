"""The data behind the picture of the car on the rig (kcengine.view.geometry) against the real FMU: the
hardpoints at set-up against the vehicle file and the static balance, the wheel centres against the
wheel-centre channels, the rigid links' lengths and the springs' against their channels."""

from __future__ import annotations

import itertools
import math
import pickle

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.plan.standard import bounce_schedule, steering_schedule
from kcengine.view import ViewError, car_geometry
from kcengine.view.geometry import rotation_matrix, sample_at
from tests.conftest import FMU_PATH, require_built

G = 9.80665
CORNERS = ("FL", "FR", "RL", "RR")
AXLE = {"FL": "front", "FR": "front", "RL": "rear", "RR": "rear"}


@pytest.fixture(scope="module")
def bounce():
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), geometry=True) as rig:
        return rig.run(bounce_schedule(amplitude_m=0.05, period_s=8.0, sample_rate=25.0))


@pytest.fixture(scope="module")
def kinematic_steer():
    """A steering sweep on the kinematic vehicle: every link, the tie rod included, is rigid there."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"),
                          parameters={"kinematic": True}) as rig:
        return rig.run(steering_schedule(period_s=4.0, sample_rate=25.0), geometry=True)


def _design(data, corner: str, hardpoint: str) -> np.ndarray:
    side = 1.0 if corner[1] == "L" else -1.0
    return np.array(data[AXLE[corner]]["hardpoints"][hardpoint], dtype=float) * [1.0, side, 1.0]


def test_rotation_vector_to_matrix_is_rodrigues():
    """Against rotations built from elementary ones: about z by 30 deg, and a composed one's log map."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(rotation_matrix([0.0, 0.0, math.radians(30)]), [[c, -s, 0], [s, c, 0], [0, 0, 1]],
                               atol=1e-15)
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    R = rotation_matrix(0.7 * axis)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-15) and math.isclose(np.linalg.det(R), 1.0, rel_tol=1e-14)
    np.testing.assert_allclose(R @ axis, axis, atol=1e-15)  # the axis stays
    assert math.isclose(math.acos((np.trace(R) - 1.0) / 2.0), 0.7, rel_tol=1e-12)


def test_body_hardpoints_at_setup_follow_the_table_channels(bounce):
    """The body's points in the picture at set-up equal the design points moved by the table's pose (the
    body z, roll and pitch channels: rotation about the rig centre, then bounce) and expressed in ground
    axes (origin: the setup.origin channels): another path through the FMU than the pose channels."""
    k, data = bounce.metadata["setup_sample"], bounce.vehicle_data
    geometry = car_geometry(bounce, k)
    z, roll, pitch = (float(bounce.get_channel(n)[k]) for n in ("body z", "body roll", "body pitch"))
    roll, pitch = math.radians(roll), math.radians(pitch)
    rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    centre = np.array([0.5 * (data["front"]["hardpoints"]["wheel_center"][0]
                              + data["rear"]["hardpoints"]["wheel_center"][0]), 0.0, 0.0])
    origin = np.array([bounce.get_channel("setup.origin_x")[k], bounce.get_channel("setup.origin_y")[k], 0.0])
    body = [name for name in geometry.hardpoints if name.endswith("@body")]
    assert len(body) == 2 * 4 + 2 * 2
    for name in body:
        corner, hardpoint = name.split("@")[0].split(".")
        expected = ry @ rx @ (_design(data, corner, hardpoint) - centre) + centre + [0.0, 0.0, z] - origin
        np.testing.assert_allclose(geometry.hardpoints[name], expected, rtol=0, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(geometry.ground(name), geometry.hardpoints[name], atol=1e-9)  # axes agree at set-up


def test_wheel_centres_at_setup_stand_on_the_loaded_tyres(bounce):
    """The stand-still tyre is a vertical spring at the wheel plane's lowest point: at set-up the wheel
    centre stands r0 cos(camber) - Fz / k_tyre above the pads (the camber and Fz channels). So where the
    vehicle file's design height differs from that (its rear z = 300 mm, the rear tyres' share of the
    test weight deflects them by only 10.9 mm: 5 mm higher), the picture shows it, to 0.001 mm (the
    tyre's lift-off smoothing, eps^2 / 4 deflection, is below 0.0002 mm)."""
    k, data = bounce.metadata["setup_sample"], bounce.vehicle_data
    geometry = car_geometry(bounce, k)
    for c in CORNERS:
        tyre = data[AXLE[c]]["tyre"]
        fz, camber = bounce.get_channel(f"{c} Fz")[k], math.radians(bounce.get_channel(f"{c} camber")[k])
        expected = tyre["unloaded_radius_mm"] * math.cos(camber) - fz / tyre["vertical_rate_N_per_mm"]
        assert geometry.wheel_centres[c][2] == pytest.approx(expected, abs=1e-3), c
    rear = geometry.wheel_centres["RL"][2] - _design(data, "RL", "wheel_center")[2]
    assert 4.5 < rear < 5.5


def _settle_estimates(result, k: int) -> dict[str, tuple[float, float, float]]:
    """Per axle, from the vehicle file and measured static loads, independent of the pose channels:
    (the body's vertical settle at the axle from the design position, the wheel centre's, the bound on
    what the estimate leaves out), mm.

    The wheel centre moves by the tyre's deflection against the design (r0 cos(camber) - Fz/k_t - z);
    the body moves with it less the suspension's travel: the spring's design length leaves it a force
    k (L0 - L) that reaches the wheel through the motion ratio MR (measured as d spring length / d
    wheel travel over +-20 mm of the bounce), and the suspension moves until it carries the static load
    less the unsprung weight: by (Fz - m_u g - F MR) / (k MR^2). Left out: the bushings' static
    deflection, at most the corner load over the softest radial rate of the axle's body bushings."""
    data = result.vehicle_data
    mask = result.phase_mask("bounce")
    out = {}
    for c in ("FL", "RL"):
        axle = data[AXLE[c]]
        hp = axle["hardpoints"]
        travel, length = result.get_channel(f"{c} wheel travel")[mask], result.get_channel(f"{c} spring length")[mask]
        near = np.abs(travel) < 20.0
        mr = -np.polyfit(travel[near], length[near], 1)[0]
        rate = axle["spring"]["rate_N_per_mm"]
        if AXLE[c] == "front":
            mount = axle["bushings"]["top_mount_axial_N_per_mm"]
            rate = rate * mount / (rate + mount)  # the spring seats on the top mount: in series
            design_length = np.linalg.norm(np.subtract(hp["strut_top"], hp["spring_lower_seat"]))
            unsprung = axle["unsprung_mass_kg"] + 0.5 * axle["lca_mass_kg"]
            softest = min(axle["bushings"][b]["radial_N_per_mm"] for b in ("lca_front", "lca_rear"))
        else:
            design_length = np.linalg.norm(np.subtract(hp["spring_upper"], hp["spring_lower"]))
            unsprung = axle["unsprung_mass_kg"]
            softest = axle["bushings"]["pivot"]["radial_N_per_mm"]
        spring = rate * (axle["spring"]["free_length_mm"] - design_length)
        fz = result.get_channel(f"{c} Fz")[k]
        travel_setup = (fz - unsprung * G - spring * mr) / (rate * mr * mr)  # + bump
        camber = math.radians(result.get_channel(f"{c} camber")[k])
        tyre = axle["tyre"]
        wheel = tyre["unloaded_radius_mm"] * math.cos(camber) - fz / tyre["vertical_rate_N_per_mm"] - hp["wheel_center"][2]
        out[AXLE[c]] = (wheel - travel_setup, wheel, fz / softest)
    return out


def test_every_hardpoint_at_setup_is_where_the_vehicle_file_puts_it_within_the_static_settle(bounce):
    """The example vehicle's design position is the static ride height with the test weight, so at set-up
    the picture's hardpoints sit at the file's points but for how far the file's springs and tyres are off
    balance under that weight. Body points: their vertical offset is the estimated settle of the body
    (:func:`_settle_estimates`, linear between the axles: the body is rigid), within the bushings' share;
    every point, on any body: no further from its design position than the largest settle of a wheel or
    the body plus that share. The settle is a few mm (front -3.5, rear +4.7 mm), so it is seen."""
    k, data = bounce.metadata["setup_sample"], bounce.vehicle_data
    geometry = car_geometry(bounce, k)
    settle = _settle_estimates(bounce, k)
    x_front = data["front"]["hardpoints"]["wheel_center"][0]
    x_rear = data["rear"]["hardpoints"]["wheel_center"][0]
    share = max(s[2] for s in settle.values())
    for name, x in geometry.hardpoints.items():
        if not name.endswith("@body"):
            continue
        xd = _design(data, *name.split("@")[0].split("."))[0]
        f = (xd - x_rear) / (x_front - x_rear)
        expected = f * settle["front"][0] + (1.0 - f) * settle["rear"][0]
        assert abs((x - geometry.design[name])[2] - expected) <= share, name
    largest = max(abs(v) for s in settle.values() for v in s[:2]) + share
    offsets = {name: float(np.linalg.norm(x - geometry.design[name])) for name, x in geometry.hardpoints.items()}
    assert max(offsets.values()) <= largest, max(offsets, key=offsets.get)
    assert max(offsets.values()) > 2.0  # the settle is there to be seen
    # every hardpoint of the file, once per body it joins (front: the LCA pivots, ball joint and bar
    # pivot are on two; rear: the arm pivot)
    assert len(offsets) == 2 * (len(data["front"]["hardpoints"]) + 4) + 2 * (len(data["rear"]["hardpoints"]) + 1)


def test_wheel_centre_of_the_picture_is_the_wheel_centre_channels_through_a_bounce(bounce):
    """At the bounce's extremes (and one sample between), the picture's wheel centre (the carrier's pose
    applied to the file's wheel centre) equals the wheel-centre channels plus their set-up offsets."""
    table = bounce.get_channel("table z")
    samples = [int(np.argmax(table)), int(np.argmin(table)), int(np.argmax(table)) // 2]
    assert table[samples[0]] > 45.0 and table[samples[1]] < -45.0
    for k in samples:
        geometry = car_geometry(bounce, k)
        for c in CORNERS:
            channels = [bounce.get_channel(f"{c} wheel centre {a}")[k] + bounce.setup_offsets[f"{c} wheel centre {a}"]
                        for a in "xyz"]
            np.testing.assert_allclose(geometry.wheel_centres[c], channels, rtol=0, atol=1e-9, err_msg=f"{c} {k}")


def test_spring_lengths_of_the_picture_are_the_spring_length_channels(bounce):
    """Each coil spring drawn runs from its body seat to its seat on the wheel carrier: its length at every
    sample is the spring-length channel's."""
    for k in range(0, len(bounce), 7):
        geometry = car_geometry(bounce, k)
        for c in CORNERS:
            top, low = (("strut_top@body", f"spring_lower_seat@upright_{c}") if c[0] == "F"
                        else ("spring_upper@body", f"spring_lower@trailing_arm_{c}"))
            length = np.linalg.norm(geometry.hardpoints[f"{c}.{top}"] - geometry.hardpoints[f"{c}.{low}"])
            assert length == pytest.approx(bounce.get_channel(f"{c} spring length")[k], abs=1e-9), (c, k)


def _lengths(result, pairs) -> np.ndarray:
    out = []
    for k in range(len(result)):
        points = car_geometry(result, k).hardpoints
        out.append([np.linalg.norm(points[a] - points[b]) for a, b in pairs])
    return np.array(out)


def test_rigid_links_keep_their_lengths_over_a_test(bounce, kinematic_steer):
    """A conservation check over whole tests: the LCA's three points (one rigid body) and the drop link
    (a distance constraint; on the solver's tolerance, 1e-9 m at the constraint scale) keep their
    lengths through the bounce; the tie rods, rigid on the kinematic vehicle, through a steering sweep.
    Springs and strut, drawn between bodies, do change: the motion is there."""
    lca = [(f"{c}.{a}@lca_{c}", f"{c}.{b}@lca_{c}") for c in ("FL", "FR")
           for a, b in itertools.combinations(("lca_front", "lca_rear", "lca_outer"), 2)]
    drop = [(f"{c}.arb_arm_end@arb_half_{c}", f"{c}.droplink_upper@upright_{c}") for c in ("FL", "FR")]
    spring = [("FL.strut_top@body", "FL.spring_lower_seat@upright_FL")]
    lengths = _lengths(bounce, lca + drop + spring)
    spread = lengths.max(axis=0) - lengths.min(axis=0)
    assert np.all(spread[: len(lca)] < 1e-9), spread
    assert np.all(spread[len(lca): len(lca) + len(drop)] < 1e-5), spread
    assert spread[-1] > 30.0  # the spring works through +-50 mm of table travel
    tie = [(f"{c}.tierod_inner@rack", f"{c}.tierod_outer@upright_{c}") for c in ("FL", "FR")]
    steer = _lengths(kinematic_steer, tie + [("FL.tierod_inner@rack", "FR.tierod_inner@rack")])
    spread = steer.max(axis=0) - steer.min(axis=0)
    assert np.all(spread[:2] < 1e-5), spread
    rack = kinematic_steer.get_channel("rack travel")
    assert np.ptp(rack) > 20.0  # the rack moved: the tie rods turned the wheels
    design = np.linalg.norm(np.subtract(kinematic_steer.vehicle_data["front"]["hardpoints"]["tierod_inner"],
                                        kinematic_steer.vehicle_data["front"]["hardpoints"]["tierod_outer"]))
    assert steer[0, 0] == pytest.approx(design, abs=1e-5)


def test_exaggeration_scales_the_motion_from_setup_in_the_drawn_parts_only(bounce):
    k = int(np.argmax(bounce.get_channel("table z")))
    true = car_geometry(bounce, k)
    base = car_geometry(bounce)  # the set-up sample
    big = car_geometry(bounce, k, exaggerate=4.0)
    assert big.hardpoints.keys() == true.hardpoints.keys()
    for name in true.hardpoints:
        np.testing.assert_array_equal(big.hardpoints[name], true.hardpoints[name])
    for p_big, p_true, p_base in zip(big.parts, true.parts, base.parts):
        assert p_big.name == p_true.name
        np.testing.assert_allclose(p_big.points - p_base.points, 4.0 * (p_true.points - p_base.points), atol=1e-9)


def test_bad_requests_name_what_was_expected(bounce, tmp_path):
    with pytest.raises(ViewError, match="sample number from 0 to"):
        car_geometry(bounce, len(bounce))
    with pytest.raises(ViewError, match="exaggeration factor"):
        car_geometry(bounce, 0, exaggerate=0.0)
    with pytest.raises(ViewError, match="time within the result"):
        sample_at(bounce, time=1e6)
    assert sample_at(bounce, time=float(bounce.time[5]) + 1e-4) == 5
    assert sample_at(bounce, -1) == len(bounce) - 1
    assert sample_at(bounce) == bounce.metadata["setup_sample"]
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        plain = rig.run(bounce_schedule(period_s=1.0, sample_rate=10.0))
    with pytest.raises(ViewError, match="--geometry") as info:
        car_geometry(plain)
    again = pickle.loads(pickle.dumps(info.value))  # as from a worker process
    assert isinstance(again, ValueError) and str(again) == str(info.value) and again.expected == info.value.expected


TWO_LINK_CAR = FMU_PATH.parents[2] / "vehicles" / "compact_car_two_link.json"


def test_two_link_lower_arm_is_drawn_as_two_links_that_keep_their_lengths():
    """The two-link front (front.lower_arm = two_link) is drawn as two links from the body to the
    upright; on the kinematic car each is a distance joint, so through a bounce with steer each drawn
    link keeps the length between its two hardpoints in the vehicle file (the poses of the body and
    upright the FMU gives, applied to the file's points), while the upright moves."""
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), vehicle=TWO_LINK_CAR,
                          parameters={"kinematic": True}) as rig:
        result = rig.run(bounce_schedule(amplitude_m=0.04, period_s=4.0, sample_rate=10.0), geometry=True)
    front = result.vehicle_data["front"]
    assert front["lower_arm"] == "two_link"
    geometry = car_geometry(result)
    names = {p.name for p in geometry.parts}
    assert {"FL front lower link", "FL rear lower link", "FR front lower link", "FR rear lower link"} <= names
    assert "FL LCA" not in names
    hp = front["hardpoints"]
    pairs = [(f"{c}.{inner}@body", f"{c}.{outer}@upright_{c}") for c in ("FL", "FR")
             for inner, outer in (("lca_front", "front_link_outer"), ("lca_rear", "rear_link_outer"))]
    design = [np.linalg.norm(np.subtract(hp[inner], hp[outer]))
              for _ in ("FL", "FR") for inner, outer in (("lca_front", "front_link_outer"), ("lca_rear", "rear_link_outer"))]
    lengths = _lengths(result, pairs)
    np.testing.assert_allclose(lengths, np.broadcast_to(design, lengths.shape), rtol=0, atol=1e-5)
    wc = np.array([car_geometry(result, k).wheel_centres["FL"] for k in range(len(result))])
    assert np.ptp(wc[:, 2]) > 30.0  # the wheel went through the bounce


SEDAN = FMU_PATH.parents[2] / "vehicles" / "sedan_dw_front.json"


@pytest.mark.parametrize("coilover_arm", ["lower_arm", "upper_arm"])
def test_double_wishbone_is_drawn_with_both_arms_and_its_coilover_on_the_right_arm(tmp_path, coilover_arm):
    """The double-wishbone front: both arms and the coilover drawn; on the kinematic car each arm is rigid
    on ideal pivots, so the upper arm's pivot-to-ball-joint lengths (the body's and the upright's poses
    applied to the file's points) stay the file's through a bounce; the drawn coilover's length is the
    damper-length channel at every sample, on whichever arm it sits (the upper arm's pose fitted)."""
    import json

    doc = json.loads(SEDAN.read_text(encoding="utf-8"))
    if coilover_arm == "upper_arm":  # as the FMU's own test of the upper-arm coilover places it
        doc["front"].update(coilover_arm="upper_arm")
        doc["front"]["hardpoints"].update(spring_lower=[-80.0, 620.0, 540.0], spring_upper=[-80.0, 560.0, 760.0])
        doc["front"]["spring"].update(free_length_mm=330.0, rate_N_per_mm=200.0)
        doc["front"]["bump_stop"]["length_mm"] = 150.0
        doc["front"]["rebound_stop"]["length_mm"] = 300.0
    vehicle = tmp_path / "sedan.json"
    vehicle.write_text(json.dumps(doc), encoding="utf-8")
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), vehicle=vehicle,
                          parameters={"kinematic": True}) as rig:
        result = rig.run(bounce_schedule(amplitude_m=0.04, period_s=4.0, sample_rate=10.0), geometry=True)
    names = {p.name for p in car_geometry(result).parts}
    assert {"FL LCA", "FL UCA", "FR UCA", "FL spring", "FL damper"} <= names
    hp = doc["front"]["hardpoints"]
    pairs = [(f"{c}.{inner}@body", f"{c}.uca_outer@upright_{c}") for c in ("FL", "FR") for inner in ("uca_front", "uca_rear")]
    design = [np.linalg.norm(np.subtract(hp[inner], hp["uca_outer"])) for _ in ("FL", "FR")
              for inner in ("uca_front", "uca_rear")]
    lengths = _lengths(result, pairs)
    np.testing.assert_allclose(lengths, np.broadcast_to(design, lengths.shape), rtol=0, atol=1e-5)
    seat = "lca" if coilover_arm == "lower_arm" else "uca"
    damper = result.get_channel("FL damper length")
    drawn = _lengths(result, [("FL.spring_upper@body", f"FL.spring_lower@{seat}_FL")])[:, 0]
    assert np.ptp(drawn) > 10.0  # the coilover works
    np.testing.assert_allclose(drawn, damper, rtol=0, atol=1e-4)


def test_twist_beam_is_drawn_through_its_shear_centre(bounce):
    """The picture's twist beam crosses each arm at the file's shear centre (moved with that arm)."""
    beam = next(p for p in car_geometry(bounce, 0).parts if p.name == "twist beam")
    data = bounce.vehicle_data["rear"]
    tb, piv = data["twist_beam"], data["hardpoints"]["pivot"]
    geometry = car_geometry(bounce, 0)
    for end, (c, side) in zip(beam.points, (("RL", 1.0), ("RR", -1.0)), strict=True):
        design = np.array([tb["shear_centre_x_mm"], side * piv[1], tb["shear_centre_z_mm"]])
        pivot_now = geometry.ground(f"{c}.pivot@trailing_arm_{c}")
        # rigid on its arm: as far from the arm's pivot as in the file
        assert np.linalg.norm(end - pivot_now) == pytest.approx(np.linalg.norm(design - np.multiply(piv, [1, side, 1])),
                                                                abs=1e-9)
