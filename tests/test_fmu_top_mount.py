"""The strut top mount's axial and conical rates (vehicle keys front.bushings.top_mount_axial_N_per_mm
and top_mount_conical_Nm_per_deg), against the reference kinematics (tests/reference/macpherson.py).

With every other front connection ideal, a bounce test's wheel rate changes by exactly what each
rate adds to the potential along the kinematic path: the axial rate puts the coil k in series,
k_eff = k k_a / (k + k_a), and with the free length shortened to carry the set-up load at the same
length (the same set-up position) the wheel rate changes by (k_eff - k) L'^2; the conical
rate adds 0.5 k_c theta(z)^2 with theta the strut axis's tilt from its design direction in the body,
whose wheel rate is k_c (theta'^2 + theta theta''). The compliance matrix stays symmetric with both.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kcengine import VirtualKCTestRig
from kcengine.analysis.metrics import bounce_metrics
from kcengine.plan.standard import bounce_schedule
from tests.fmu_harness import VEHICLE, FmuRun, ideal_front, temp_vehicle
from tests.reference import macpherson
from tests.test_fmu_compliance import compliance_matrix

V = json.loads(VEHICLE.read_text())
DEG = math.pi / 180.0
IDEAL_FRONT = ideal_front()
K_AXIAL = 1500.0   # N/mm
K_CONICAL = 40.0   # N.m/deg
H = 1e-3           # m, central-difference half step of the reference kinematics


def _wheel_rate(mod: dict) -> tuple[float, float]:
    """FL wheel rate (N/m) over +-2 mm around set-up, and the set-up travel from design (m)."""
    with VirtualKCTestRig(vehicle=temp_vehicle(IDEAL_FRONT | mod), parameters={"solver_tolerance": 1e-8}) as rig:
        result = rig.run(bounce_schedule(amplitude_m=0.01, period_s=8.0))
    frame = bounce_metrics(result, window_mm=(-2.0, 2.0))
    rate = float(frame[(frame["metric"] == "wheel rate") & (frame["location"] == "FL")]["value"].iloc[0]) * 1e3
    travel0 = result.setup_offsets["FL wheel centre z"] * 1e-3 - V["front"]["hardpoints"]["wheel_center"][2] * 1e-3
    return rate, travel0


@pytest.fixture(scope="module")
def plain():
    return _wheel_rate({})


def test_axial_rate_acts_in_series_with_the_coil(plain):
    """The free length is shortened so that the softer unit carries the set-up load at the same length:
    the vehicle settles where it did, and the wheel rate changes by (k_eff - k) L'^2 alone."""
    rate0, travel0 = plain
    k = V["front"]["spring"]["rate_N_per_mm"] * 1e3
    k_eff = k * K_AXIAL * 1e3 / (k + K_AXIAL * 1e3)
    free = V["front"]["spring"]["free_length_mm"] * 1e-3
    length = macpherson.solve_corner(V, travel0, side="left")["spring_length"]
    free_eff = length - k * (length - free) / k_eff
    rate, travel = _wheel_rate({"front.bushings.top_mount_axial_N_per_mm": K_AXIAL,
                                "front.spring.free_length_mm": free_eff * 1e3})
    assert travel == pytest.approx(travel0, abs=1e-5)  # the same set-up position
    sols = [macpherson.solve_corner(V, travel0 + z, side="left") for z in (-H, H)]
    slope = (sols[1]["spring_length"] - sols[0]["spring_length"]) / (2 * H)
    expected = (k_eff - k) * slope**2
    assert expected < -100.0
    assert rate - rate0 == pytest.approx(expected, rel=0.03)


def test_conical_rate_adds_its_tilt_energy(plain):
    rate, travel0 = _wheel_rate({"front.bushings.top_mount_conical_Nm_per_deg": K_CONICAL})
    design = macpherson.solve_corner(V, 0.0, side="left")["strut_axis"]

    def tilt(z: float) -> float:
        axis = macpherson.solve_corner(V, z, side="left")["strut_axis"]
        return math.atan2(np.linalg.norm(np.cross(axis, design)), float(np.dot(axis, design)))

    th = [tilt(travel0 + z) for z in (-H, 0.0, H)]
    d1, d2 = (th[2] - th[0]) / (2 * H), (th[2] - 2 * th[1] + th[0]) / H**2
    expected = K_CONICAL / DEG * (d1**2 + th[1] * d2)
    assert expected > 100.0  # N/m: measurable against the ~25 N/mm wheel rate
    assert rate - plain[0] == pytest.approx(expected, rel=0.05)


def test_compliance_stays_symmetric_with_the_top_mount_rates():
    mod = {"front.bushings.top_mount_axial_N_per_mm": K_AXIAL, "front.bushings.top_mount_conical_Nm_per_deg": K_CONICAL}
    with FmuRun(vehicle_file=temp_vehicle(mod), parameters={"solver_tolerance": 1e-9},
                inputs={"tyre_mode": 1, "power_assist": False}) as run:
        run.setup()
        c = compliance_matrix(run, df=10.0, dm=1.0)
    assert np.abs(c - c.T).max() / np.abs(c).max() < 1e-6
