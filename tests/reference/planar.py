"""Closed-form reference: a front-view (y-z plane) MacPherson corner.

``planar_vehicle`` builds the test vehicle from ``compact_car.json``: every front hardpoint gets x = 0
except three, so that the mechanism really moves in the plane x = 0:

- the LCA pivots: ``lca_front = (+d, y_p, z_p)``, ``lca_rear = (-d, y_p, z_p)`` with ``(y_p, z_p)`` the
  mean of the two original pivots, so that the pivot axis is parallel to x (two pivots with the same
  x would put the pivot axis in the y-z plane and swing ``lca_outer`` out of it);
- the tie rod: ``tierod_inner = (x_t, y_p, z_p)`` on the pivot axis and ``tierod_outer = (x_t, y_b,
  z_b)`` with ``(y_b, z_b)`` those of ``lca_outer``, i.e. the tie rod is the LCA radius shifted along x.
  Its length is then kept by every in-plane motion, so the wheel does not steer; a tie rod lying in
  the plane x = 0 itself would be tangent to the steer motion (singular) and would in general not keep
  its length in the plane.

Static toe is set to 0; static camber is kept.

Closed form (left side, 2-D points ``(y, z)``, ``Rot(a)`` the right-handed rotation about +x):

- ball joint ``B(theta) = P + Rot(theta) (B0 - P)`` (on a circle about the pivot line);
- the upright turns in the plane by ``phi`` about B. ``T`` (strut_top, body) must lie on the strut line
  fixed in the upright: in the upright's design frame the points of that line relative to ``B0`` are
  ``q + s d`` (``q = S0 - B0``, ``d`` the unit design strut direction). ``|T - B|`` is invariant, so
  ``|q + s d| = |T - B|`` gives ``s = -q.d + sqrt((q.d)^2 - q.q + |T - B|^2)`` (the root beyond the foot
  of the perpendicular, as at design), and ``phi = atan2(v x u, v . u)`` with ``v = q + s d``,
  ``u = T - B`` (the angle that turns the design direction ``v`` into ``u``);
- wheel centre ``W = B + Rot(phi) (W0 - B0)``, camber ``= camber_static - phi``.

Everything is explicit in the LCA angle (``planar_pose``). The driving condition, wheel-centre travel,
is turned into the LCA angle by bracketing and ``scipy.optimize.brentq`` on the scalar closed form
``W_z(theta)`` (``planar_lca_angle``); no multi-dimensional iteration is involved.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .macpherson import DEG, MM, UPRIGHT_POINTS, corner_hardpoints

__all__ = [
    "COMPACT_CAR",
    "planar_camber",
    "planar_lca_angle",
    "planar_pose",
    "planar_vehicle",
    "planar_wheel_center",
]

COMPACT_CAR = Path(__file__).resolve().parents[2] / "vehicles" / "compact_car.json"
_GEOM_TOL_M = 1.0e-12


def planar_vehicle(
    base: dict[str, Any] | None = None,
    pivot_half_length_mm: float = 175.0,
    tierod_x_mm: float = -130.0,
) -> dict[str, Any]:
    """A copy of ``base`` (default: vehicles/compact_car.json) with a planar front (module docstring)."""
    if base is None:
        with COMPACT_CAR.open(encoding="utf-8") as f:
            base = json.load(f)
    vehicle = copy.deepcopy(base)
    hp = vehicle["front"]["hardpoints"]
    for value in hp.values():
        value[0] = 0.0
    y_p = 0.5 * (float(hp["lca_front"][1]) + float(hp["lca_rear"][1]))
    z_p = 0.5 * (float(hp["lca_front"][2]) + float(hp["lca_rear"][2]))
    hp["lca_front"] = [float(pivot_half_length_mm), y_p, z_p]
    hp["lca_rear"] = [-float(pivot_half_length_mm), y_p, z_p]
    hp["tierod_inner"] = [float(tierod_x_mm), y_p, z_p]
    hp["tierod_outer"] = [float(tierod_x_mm), float(hp["lca_outer"][1]), float(hp["lca_outer"][2])]
    vehicle["front"]["wheel"]["toe_deg"] = 0.0
    vehicle["name"] = f"{vehicle.get('name', 'vehicle')} (planar front for reference tests)"
    return vehicle


class _Planar:
    """Validated 2-D (y, z) geometry of the left front corner of a planar vehicle."""

    def __init__(self, vehicle: dict[str, Any]) -> None:
        p = corner_hardpoints(vehicle, "left")
        x_plane = float(p["lca_outer"][0])
        for name in ("wheel_center", "strut_lower", "strut_top", "spring_lower_seat"):
            if abs(float(p[name][0]) - x_plane) > _GEOM_TOL_M:
                raise ValueError(
                    f"front.hardpoints.{name}: x must equal lca_outer x ({x_plane / MM:.6g} mm) for the "
                    f"planar closed form, got {p[name][0] / MM:.6g} mm"
                )
        if np.linalg.norm(p["lca_front"][1:] - p["lca_rear"][1:]) > _GEOM_TOL_M:
            raise ValueError(
                "front.hardpoints.lca_front/lca_rear: expected the same y and z (pivot axis parallel to x), "
                f"got {p['lca_front'] / MM} and {p['lca_rear'] / MM} mm"
            )
        if np.linalg.norm(p["tierod_inner"][1:] - p["lca_rear"][1:]) > _GEOM_TOL_M:
            raise ValueError(
                "front.hardpoints.tierod_inner: expected y, z on the LCA pivot axis "
                f"({p['lca_rear'][1:] / MM} mm), got {p['tierod_inner'][1:] / MM} mm"
            )
        if np.linalg.norm(p["tierod_outer"][1:] - p["lca_outer"][1:]) > _GEOM_TOL_M:
            raise ValueError(
                "front.hardpoints.tierod_outer: expected the y, z of lca_outer "
                f"({p['lca_outer'][1:] / MM} mm), got {p['tierod_outer'][1:] / MM} mm"
            )
        toe = float(vehicle["front"]["wheel"]["toe_deg"])
        if toe != 0.0:
            raise ValueError(f"front.wheel.toe_deg: expected 0 for the planar closed form, got {toe}")
        self.x_plane = x_plane
        self.camber0 = float(vehicle["front"]["wheel"]["camber_deg"]) * DEG
        self.pivot = p["lca_rear"][1:].copy()
        self.ball0 = p["lca_outer"][1:].copy()
        self.top = p["strut_top"][1:].copy()
        self.q = p["strut_lower"][1:] - self.ball0
        d = self.top - p["strut_lower"][1:]
        self.d = d / math.hypot(d[0], d[1])
        self.qd = float(self.q @ self.d)
        self.offsets = {name: p[name] - p["lca_outer"] for name in UPRIGHT_POINTS}
        self.wheel_z0 = float(p["wheel_center"][2])

    @staticmethod
    def rot(angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s], [s, c]])

    def pose(self, theta: float) -> dict[str, Any]:
        ball = self.pivot + self.rot(theta) @ (self.ball0 - self.pivot)
        u = self.top - ball
        disc = self.qd * self.qd - float(self.q @ self.q) + float(u @ u)
        if disc < 0.0:
            raise ValueError(f"LCA angle {theta:.6g} rad: strut top out of reach of the strut line")
        s = -self.qd + math.sqrt(disc)
        v = self.q + s * self.d
        phi = math.atan2(v[0] * u[1] - v[1] * u[0], float(v @ u))
        r = self.rot(phi)
        points = {}
        for name, off in self.offsets.items():
            yz = ball + r @ off[1:]
            points[name] = np.array([self.x_plane + off[0], yz[0], yz[1]])
        top3 = np.array([self.x_plane, self.top[0], self.top[1]])
        return {
            "lca_angle": float(theta),
            "upright_angle": float(phi),
            "camber": self.camber0 - phi,
            "wheel_center": points["wheel_center"],
            "wheel_travel": float(points["wheel_center"][2]) - self.wheel_z0,
            "spring_length": float(np.linalg.norm(top3 - points["spring_lower_seat"])),
            "points": points,
        }

    def travel(self, theta: float) -> float:
        return float(self.pose(theta)["wheel_travel"])

    def lca_angle(self, travel: float) -> float:
        if travel == 0.0:
            return 0.0
        slope = (self.travel(1.0e-4) - self.travel(-1.0e-4)) / 2.0e-4
        direction = 1.0 if slope * travel > 0.0 else -1.0
        lo, step = 0.0, 0.02
        f_lo = -travel
        for _ in range(100):
            hi = lo + direction * step
            f_hi = self.travel(hi) - travel
            if f_lo * f_hi <= 0.0:
                a, b = (lo, hi) if lo < hi else (hi, lo)
                return float(brentq(lambda t: self.travel(t) - travel, a, b, xtol=1.0e-16, rtol=1.0e-15))
            lo, f_lo = hi, f_hi
        raise ValueError(f"wheel travel {travel * 1e3:.3f} mm: not reached by the planar mechanism")


def planar_pose(vehicle: dict[str, Any], lca_angle: float) -> dict[str, Any]:
    """Closed-form pose of the left corner at an LCA angle (rad, right-handed about +x).

    Returns ``lca_angle``, ``upright_angle`` (rad, about +x), ``camber`` (rad, + top outward),
    ``wheel_center`` (3,) m, ``wheel_travel`` m, ``spring_length`` m and the upright ``points`` (m).
    """
    return _Planar(vehicle).pose(float(lca_angle))


def planar_lca_angle(vehicle: dict[str, Any], wheel_travel_m: float) -> float:
    """LCA angle (rad) at a wheel travel (m, + bump): scalar bracketing + brentq on the closed form."""
    return _Planar(vehicle).lca_angle(float(wheel_travel_m))


def planar_camber(vehicle: dict[str, Any], wheel_travel_m: float) -> float:
    """Camber (rad, + top outward) at a wheel travel (m); the same on both sides (mirror image)."""
    geom = _Planar(vehicle)
    return float(geom.pose(geom.lca_angle(float(wheel_travel_m)))["camber"])


def planar_wheel_center(vehicle: dict[str, Any], wheel_travel_m: float, side: str = "left") -> np.ndarray:
    """Wheel-centre position (m, design frame) at a wheel travel (m); right side = mirror (y -> -y)."""
    if side not in ("left", "right"):
        raise ValueError(f"side: expected 'left' or 'right', got {side!r}")
    geom = _Planar(vehicle)
    w = np.array(geom.pose(geom.lca_angle(float(wheel_travel_m)))["wheel_center"])
    if side == "right":
        w[1] = -w[1]
    return w
