"""Bushing deflection outputs ({corner}.<bushing>_bushing_dx, dy, dz, torsion, conical) checked by
statics: with the tyres carrying only vertical load, a longitudinal hub load on both rear wheels can
reach the body only through the two trailing-arm pivot bushings and the coil springs, so the change of
the bushings' radial force (rate x deflection in x, the pivot axis being y) and of the springs' x
component balance the load (the twist beam's torsion is a pure moment)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.fmu_harness import VEHICLE, FmuRun

V = json.loads(VEHICLE.read_text())
OUTPUTS = [f"{c}.{b}_bushing_{q}" for c, bs in (("FL", ("lca_front", "lca_rear")), ("FR", ("lca_front", "lca_rear")),
                                                ("RL", ("pivot",)), ("RR", ("pivot",)))
           for b in bs for q in ("dx", "dy", "dz", "torsion", "conical")]


def test_rear_pivot_bushings_and_springs_carry_the_longitudinal_hub_load():
    load = 600.0  # N at each rear hub, + forward
    k_radial = V["rear"]["bushings"]["pivot"]["radial_N_per_mm"] * 1e3
    hp = {k: np.array(p) * 1e-3 for k, p in V["rear"]["hardpoints"].items()}
    names = ["RL.pivot_bushing_dx", "RR.pivot_bushing_dx", "RL.spring_force", "RR.spring_force"]
    with FmuRun(parameters={"solver_tolerance": 1e-9}, inputs={"tyre_mode": 1, "power_assist": False}) as run:
        run.setup()
        before = run.get_many(names)
        for _ in range(30):  # the bushing damping dies out
            run.step(**{"RL.hub_Fx": load, "RR.hub_Fx": load})
        after = run.get_many(names)
    delta = {k: after[k] - before[k] for k in names}
    assert abs(delta["RL.pivot_bushing_dx"]) > 1e-5  # m: the bushings gave
    spring_dir = hp["spring_lower"] - hp["spring_upper"]  # body seat -> arm seat: a compressed spring pushes the arm this way
    ux = spring_dir[0] / np.linalg.norm(spring_dir)
    on_arms = (-k_radial * (delta["RL.pivot_bushing_dx"] + delta["RR.pivot_bushing_dx"])
               + ux * (delta["RL.spring_force"] + delta["RR.spring_force"]))
    assert on_arms == pytest.approx(-2 * load, rel=0.01)
    # Left and right alike (the load is in phase, the axle mirror-symmetric).
    assert after["RL.pivot_bushing_dx"] == pytest.approx(after["RR.pivot_bushing_dx"], rel=1e-6)


def test_ideal_joints_report_no_deflection():
    with FmuRun(parameters={"kinematic": True}) as run:
        run.setup()
        run.step(**{"FL.hub_Fy": 2000.0, "RL.hub_Fx": 1000.0})
        values = run.get_many(OUTPUTS)
    assert all(v == 0.0 for v in values.values()), values


def test_compliant_bushings_deflect_under_their_static_load():
    with FmuRun() as run:
        run.setup()
        values = run.get_many(OUTPUTS)
    for c in ("FL", "FR"):
        deflection = np.hypot(values[f"{c}.lca_rear_bushing_dx"], values[f"{c}.lca_rear_bushing_dz"])
        assert 1e-6 < deflection < 5e-3  # m: loaded, within a bushing's travel
    # The mirror image: x and z alike, y opposite, on both sides of each axle.
    for b in ("FL.lca_front", "RL.pivot"):
        other = b.replace("FL", "FR").replace("RL", "RR")
        for q, sign in (("dx", 1), ("dy", -1), ("dz", 1), ("conical", 1)):
            assert values[f"{other}_bushing_{q}"] == pytest.approx(sign * values[f"{b}_bushing_{q}"], rel=1e-6, abs=1e-12)
