"""Closed-form kinematics of the twist-beam rear axle (independent of the FMU).

The body is fixed in the design frame (ISO 8855: x forward, y left, z up). The vehicle is the raw dict
of a vehicle JSON file (mm, deg, left-side hardpoints); everything returned is SI (m, rad).

Each trailing arm is one rigid piece carrying its pivot, wheel centre, lower spring seat and wheel. The
beam joins the arms at its shear centre S (``rear.twist_beam.shear_centre_x_mm`` / ``_z_mm``, on the
centre line), where it twists and is otherwise rigid. So (the classic construction of the twist-beam
axle, e.g. Heissing and Ersoy, Chassis Handbook, and Lee and Yang, Finite Elements in Analysis and
Design 63, 2013):

- **parallel travel**: both arms turn as one about the pivot axis (y through the two pivots);
- **opposite travel**: each arm turns about the line through its own pivot and S, the two by mirror
  angles; the beam twists about y by twice the y part of that turn.

A turn about a fixed axis is a Rodrigues rotation, and the angle for a wheel travel (wheel-centre z
relative to its design z, + = bump) is found by ``scipy.optimize.brentq``. Toe (+ toe-in) and camber
(+ top outward) of the outward spin axis a, per side: left toe = atan2(a_x, a_y), right
toe = atan2(a_x, -a_y), camber = -asin(a_z) for either (written here from those definitions, not taken
from the FMU or the MacPherson reference).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

MODES = ("parallel", "opposite")
SIDES = ("left", "right")


def _sign(side: str) -> float:
    if side not in SIDES:
        raise ValueError(f"side: expected 'left' or 'right', got {side!r}")
    return 1.0 if side == "left" else -1.0


def hardpoints(vehicle: dict[str, Any], side: str = "left") -> dict[str, np.ndarray]:
    """The rear hardpoints of one side (m, design frame) and the beam's shear centre ``shear_centre``."""
    sign = _sign(side)
    rear = vehicle["rear"]
    out = {k: np.array(p, dtype=float) * 1e-3 * np.array([1.0, sign, 1.0]) for k, p in rear["hardpoints"].items()}
    beam = rear["twist_beam"]
    out["shear_centre"] = np.array([beam["shear_centre_x_mm"], 0.0, beam["shear_centre_z_mm"]]) * 1e-3
    return out


def design_axle(vehicle: dict[str, Any], side: str = "left") -> np.ndarray:
    """Outward unit spin axis at design from the file's static toe t and camber c:
    (sin t cos c, +-cos t cos c, -sin c)."""
    sign = _sign(side)
    t, c = (math.radians(vehicle["rear"]["wheel"][k]) for k in ("toe_deg", "camber_deg"))
    return np.array([math.sin(t) * math.cos(c), sign * math.cos(t) * math.cos(c), -math.sin(c)])


def toe_camber(axle: np.ndarray, side: str = "left") -> tuple[float, float]:
    """(toe, camber) in rad of an outward spin axis in body axes."""
    sign = _sign(side)
    return math.atan2(axle[0], sign * axle[1]), -math.asin(float(axle[2]))


def turn_axis(vehicle: dict[str, Any], mode: str, side: str = "left") -> np.ndarray:
    """Unit axis the arm turns about: y (parallel) or pivot to shear centre (opposite)."""
    if mode == "parallel":
        return np.array([0.0, 1.0, 0.0])
    if mode != "opposite":
        raise ValueError(f"mode: expected one of {MODES}, got {mode!r}")
    hp = hardpoints(vehicle, side)
    d = hp["shear_centre"] - hp["pivot"]
    return d / np.linalg.norm(d)


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def pose(vehicle: dict[str, Any], travel: float, mode: str, side: str = "left") -> dict[str, Any]:
    """The arm of ``side`` at wheel travel ``travel`` (m) in ``mode``: ``angle`` about ``axis`` (through
    the pivot), ``rotation``, ``wheel_center``, ``spring_lower``, ``axle``, ``toe`` and ``camber``."""
    hp = hardpoints(vehicle, side)
    axis = turn_axis(vehicle, mode, side)
    arm = hp["wheel_center"] - hp["pivot"]

    def rise(angle: float) -> float:
        return float((rotation(axis, angle) @ arm)[2] - arm[2]) - travel

    angle = brentq(rise, -0.5, 0.5, xtol=1e-15)
    rot = rotation(axis, angle)
    axle = rot @ design_axle(vehicle, side)
    toe, camber = toe_camber(axle, side)
    return {"angle": angle, "axis": axis, "rotation": rot, "wheel_center": hp["pivot"] + rot @ arm,
            "spring_lower": hp["pivot"] + rot @ (hp["spring_lower"] - hp["pivot"]), "axle": axle,
            "toe": toe, "camber": camber}


def beam_twist(vehicle: dict[str, Any], travel: float) -> float:
    """Twist of the beam (rad, the right arm against the left about y) in opposite travel: the left wheel
    at ``travel``, the right at ``-travel``."""
    left, right = pose(vehicle, travel, "opposite", "left"), pose(vehicle, -travel, "opposite", "right")
    rel = right["rotation"] @ left["rotation"].T
    angle = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(rel) - 1.0))))
    vec = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    return float(angle * vec[1] / np.linalg.norm(vec)) if angle > 0.0 else 0.0


def gradients(vehicle: dict[str, Any], mode: str, side: str = "left", h: float = 1e-4) -> dict[str, float]:
    """Central differences at design: d(toe)/dz, d(camber)/dz (rad/m), d(spring length)/dz and, in opposite
    travel, d(beam twist)/dz (rad/m) per wheel travel of ``side``."""
    hi, lo = pose(vehicle, h, mode, side), pose(vehicle, -h, mode, side)
    upper = hardpoints(vehicle, side)["spring_upper"]
    out = {q: (hi[q] - lo[q]) / (2 * h) for q in ("toe", "camber")}
    out["spring_length"] = float(np.linalg.norm(hi["spring_lower"] - upper)
                                 - np.linalg.norm(lo["spring_lower"] - upper)) / (2 * h)
    if mode == "opposite":
        out["twist"] = (beam_twist(vehicle, h) - beam_twist(vehicle, -h)) / (2 * h)
    return out


def roll_gradients(vehicle: dict[str, Any], side: str, d_parallel: float, d_opposite: float) -> dict[str, float]:
    """d(toe)/d(roll) and d(camber)/d(roll) of ``side`` from the axle's travels per roll: ``d_parallel`` the
    parallel part (zL + zR)/2 and ``d_opposite`` the opposite part (zL - zR)/2 (m per unit of roll), each
    turning the arm by its own closed form (small motions superpose)."""
    par, opp = gradients(vehicle, "parallel", side), gradients(vehicle, "opposite", side)
    own = d_opposite * _sign(side)  # the side's own share of the opposite travel
    return {q: par[q] * d_parallel + opp[q] * own for q in ("toe", "camber")}


def contact_point(vehicle: dict[str, Any], travel: float, mode: str, side: str = "left",
                  radius: float | None = None) -> np.ndarray:
    """The wheel's lowest point (m, body frame) at ``travel`` in ``mode``: the wheel centre less ``radius``
    (default the file's unloaded radius) along the wheel plane's steepest downward direction."""
    p = pose(vehicle, travel, mode, side)
    r = vehicle["rear"]["tyre"]["unloaded_radius_mm"] * 1e-3 if radius is None else radius
    a, up = p["axle"], np.array([0.0, 0.0, 1.0])
    in_plane = up - np.dot(up, a) * a
    return p["wheel_center"] - r * in_plane / np.linalg.norm(in_plane)


def roll_centre_height(vehicle: dict[str, Any], radius: float | None = None, h: float = 1e-4) -> float:
    """Roll-centre height (m above the design ground) by the swing-arm construction on the contact point's
    path in opposite travel: d(contact-point y, outward)/dz times its |y| (left side; the right mirrors)."""
    hi, lo, mid = (contact_point(vehicle, z, "opposite", "left", radius) for z in (h, -h, 0.0))
    return float((hi[1] - lo[1]) / (2 * h) * abs(mid[1]))
