"""Rigid-constraint reference kinematics of one MacPherson front corner (independent of the FMU).

The body is fixed in the design frame (ISO 8855: x forward, y left, z up; origin on the ground). The
vehicle is the raw dict of a vehicle JSON file (hardpoints in mm, angles in deg, left side given);
everything returned is SI (m, rad).

Bodies and joints (ideal, rigid):

- lower control arm (LCA): revolute about the line through ``lca_front`` and ``lca_rear`` (body);
- upright (knuckle with the lower strut tube): carries ``lca_outer``, ``wheel_center``,
  ``tierod_outer``, ``strut_lower``, ``spring_lower_seat``, ``droplink_upper`` and the wheel spin axis;
  ``lca_outer`` is a ball joint shared by the LCA and the upright;
- strut: the top mount ``strut_top`` (body) lies on the strut axis, the line fixed in the upright
  through ``strut_lower`` with the design direction ``strut_top - strut_lower`` (a ball joint at the top
  plus a cylindrical joint along the strut: two scalar constraints);
- tie rod: distance constraint ``|tierod_outer - tierod_inner| = const``; the inner point moves along
  vehicle y by the rack displacement (``rack_m``, + = towards +y, to the left, on both sides);
- driving condition: wheel-centre z relative to its design z (wheel travel, + = bump).

Coordinates (minimal set, 4 unknowns for 4 scalar constraints): the LCA rotation angle ``theta`` about
the unit axis ``(lca_front - lca_rear)/|...|`` (right-handed) and the upright rotation vector ``r``
(axis times angle, relative to the design orientation). A point X fixed in the upright is at
``lca_outer(theta) + R(r) (X_design - lca_outer_design)``, so the ball joint holds by construction.
Solved by ``scipy.optimize.least_squares`` (Levenberg-Marquardt, tolerances 1e-15) and checked: the
largest residual must be below 1e-12 m or a ``RuntimeError`` is raised.

Static toe and camber (design axle). With toe ``t`` (+ toe-in) and camber ``c`` (+ top outward) from
``front.wheel.toe_deg`` / ``front.wheel.camber_deg``, the outward unit spin axis at design is

- left  (outward = +y): ``a = ( sin t cos c,  cos t cos c, -sin c)``
- right (outward = -y): ``a = ( sin t cos c, -cos t cos c, -sin c)`` (the mirror image, y -> -y)

i.e. for the left wheel ``a = Rz(-t) Rx(-c) (0, 1, 0)``: first camber about the vehicle x axis, then
toe about the vehicle z axis (equivalently toe first, then camber about the wheel's heading). For the
right wheel ``a = Rz(+t) Rx(+c) (0, -1, 0)``. The axle is fixed in the upright.

Angles measured from the outward axle ``a`` (unit, in vehicle axes):

- steer (about z, + = to the left): left ``atan2(-a_x, a_y)``, right ``atan2(a_x, -a_y)``;
- toe (+ = toe-in): left ``-steer``, right ``+steer``;
- camber (+ = top outward): ``-asin(a_z)`` on both sides.

These invert the construction above exactly: at design, toe and camber are those of the file.

Two-link lower arm (``front.lower_arm`` = ``two_link``; ``solve_two_link_corner``, ``two_link_sweep``,
``two_link_steering_axis``): coded apart from the A-arm solve, the upright alone in six coordinates (its
translation and rotation vector about the design wheel centre) held by six scalar constraints: the front
link ``|front_link_outer - lca_front|`` and rear link ``|rear_link_outer - lca_rear|`` lengths, the strut
line through ``strut_top`` (two), the tie-rod length and the wheel-centre z. The steering axis is taken
from the motion: the rotation and wheel-centre displacement between two solves at rack +-10 um with the
strut length held.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import least_squares

__all__ = [
    "BODY_POINTS",
    "TWO_LINK_BODY_POINTS",
    "TWO_LINK_UPRIGHT_POINTS",
    "UPRIGHT_POINTS",
    "ackermann_percent",
    "axle_angles",
    "constraint_residuals",
    "corner_hardpoints",
    "design_axle",
    "solve_corner",
    "steer_pair",
    "sweep",
    "two_link_hardpoints",
    "two_link_steering_axis",
    "two_link_sweep",
    "solve_two_link_corner",
]

MM = 1.0e-3
DEG = math.pi / 180.0

UPRIGHT_POINTS = (
    "lca_outer",
    "wheel_center",
    "tierod_outer",
    "strut_lower",
    "spring_lower_seat",
    "droplink_upper",
)
BODY_POINTS = ("lca_front", "lca_rear", "strut_top", "tierod_inner")
TWO_LINK_UPRIGHT_POINTS = (
    "front_link_outer",
    "rear_link_outer",
    "wheel_center",
    "tierod_outer",
    "strut_lower",
    "spring_lower_seat",
    "droplink_upper",
)
TWO_LINK_BODY_POINTS = BODY_POINTS
_SIDES = ("left", "right")
_MAX_RESIDUAL_M = 1.0e-12
_TOL = 1.0e-15


# ----------------------------------------------------------------------------------------------
# vehicle data
# ----------------------------------------------------------------------------------------------
def _check_side(side: str) -> None:
    if side not in _SIDES:
        raise ValueError(f"side: expected 'left' or 'right', got {side!r}")


def _front(vehicle: dict[str, Any]) -> dict[str, Any]:
    try:
        front = vehicle["front"]
    except (KeyError, TypeError) as exc:
        raise KeyError("vehicle: key 'front' missing (expected the raw vehicle JSON dict)") from exc
    template = front.get("template")
    if template != "MacPhersonStrut":
        raise ValueError(f"front.template: expected 'MacPhersonStrut', got {template!r}")
    return front


def corner_hardpoints(vehicle: dict[str, Any], side: str = "left") -> dict[str, np.ndarray]:
    """Front hardpoints of one corner in m, design frame; the right side is the mirror (y -> -y)."""
    return _hardpoints(vehicle, UPRIGHT_POINTS + BODY_POINTS, side)


def _hardpoints(vehicle: dict[str, Any], names: Sequence[str], side: str) -> dict[str, np.ndarray]:
    _check_side(side)
    hardpoints = _front(vehicle).get("hardpoints")
    if not isinstance(hardpoints, dict):
        raise KeyError("front.hardpoints: missing or not an object")
    points: dict[str, np.ndarray] = {}
    for name in names:
        key = f"front.hardpoints.{name}"
        if name not in hardpoints:
            raise KeyError(f"{key}: missing")
        value = hardpoints[name]
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise ValueError(f"{key}: expected a list of 3 numbers (mm), got {value!r}")
        p = np.array([float(c) for c in value]) * MM
        if side == "right":
            p[1] = -p[1]
        points[name] = p
    return points


def _static_angles(vehicle: dict[str, Any]) -> tuple[float, float]:
    wheel = _front(vehicle).get("wheel", {})
    try:
        toe = float(wheel["toe_deg"]) * DEG
        camber = float(wheel["camber_deg"]) * DEG
    except KeyError as exc:
        raise KeyError(f"front.wheel.{exc.args[0]}: missing") from exc
    return toe, camber


def design_axle(vehicle: dict[str, Any], side: str = "left") -> np.ndarray:
    """Outward unit spin axis at design from the static toe and camber (see the module docstring)."""
    _check_side(side)
    toe, camber = _static_angles(vehicle)
    outward = 1.0 if side == "left" else -1.0
    return np.array(
        [math.sin(toe) * math.cos(camber), outward * math.cos(toe) * math.cos(camber), -math.sin(camber)]
    )


def axle_angles(axle: np.ndarray, side: str = "left") -> tuple[float, float, float]:
    """(toe, camber, steer) in rad from the outward axle (toe + in, camber + top out, steer + left)."""
    _check_side(side)
    a = np.asarray(axle, dtype=float)
    a = a / np.linalg.norm(a)
    if side == "left":
        steer = math.atan2(-a[0], a[1])
        toe = -steer
    else:
        steer = math.atan2(a[0], -a[1])
        toe = steer
    camber = -math.asin(max(-1.0, min(1.0, float(a[2]))))
    return toe, camber, steer


# ----------------------------------------------------------------------------------------------
# rotations
# ----------------------------------------------------------------------------------------------
def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rotvec_matrix(r: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for a rotation vector (axis times angle), with series near zero."""
    theta2 = float(r @ r)
    if theta2 < 1.0e-12:
        a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0
        b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0
    else:
        theta = math.sqrt(theta2)
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / theta2
    k = _skew(r)
    return np.eye(3) + a * k + b * (k @ k)


def _axis_angle_matrix(unit_axis: np.ndarray, angle: float) -> np.ndarray:
    k = _skew(unit_axis)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1.0e-9:
        raise ValueError(f"{what}: degenerate (length {n:.3g} m), check the hardpoints")
    return v / n


# ----------------------------------------------------------------------------------------------
# the corner
# ----------------------------------------------------------------------------------------------
class _Corner:
    """Design geometry of one corner, precomputed for the residual."""

    def __init__(self, vehicle: dict[str, Any], side: str) -> None:
        self.side = side
        self.p0 = corner_hardpoints(vehicle, side)
        p = self.p0
        self.pivot = p["lca_rear"]
        self.lca_axis = _unit(p["lca_front"] - p["lca_rear"], "lca_front - lca_rear (LCA pivot axis)")
        self.ball0 = p["lca_outer"]
        self.offsets = {name: p[name] - self.ball0 for name in UPRIGHT_POINTS}
        self.strut_top = p["strut_top"]
        self.strut_dir0 = _unit(p["strut_top"] - p["strut_lower"], "strut_top - strut_lower (strut axis)")
        helper = np.array([1.0, 0.0, 0.0]) if abs(self.strut_dir0[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        self.e1 = _unit(np.cross(self.strut_dir0, helper), "strut normal")
        self.e2 = np.cross(self.strut_dir0, self.e1)
        self.tierod_inner0 = p["tierod_inner"]
        self.tierod_length = float(np.linalg.norm(p["tierod_outer"] - p["tierod_inner"]))
        self.wheel_z0 = float(p["wheel_center"][2])
        self.axle0 = design_axle(vehicle, side)

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ball-joint position and upright rotation matrix for the coordinates q."""
        r_lca = _axis_angle_matrix(self.lca_axis, float(q[0]))
        ball = self.pivot + r_lca @ (self.ball0 - self.pivot)
        return ball, _rotvec_matrix(np.asarray(q[1:4], dtype=float))

    def residual(self, q: np.ndarray, travel: float, rack: float) -> np.ndarray:
        ball, rot = self.pose(q)
        # strut_top expressed in the upright's design frame, relative to strut_lower: on the strut axis
        top_local = rot.T @ (self.strut_top - ball) - self.offsets["strut_lower"]
        tierod_outer = ball + rot @ self.offsets["tierod_outer"]
        tierod_inner = self.tierod_inner0 + np.array([0.0, rack, 0.0])
        wheel = ball + rot @ self.offsets["wheel_center"]
        return np.array(
            [
                self.e1 @ top_local,
                self.e2 @ top_local,
                float(np.linalg.norm(tierod_outer - tierod_inner)) - self.tierod_length,
                wheel[2] - (self.wheel_z0 + travel),
            ]
        )


def _solve(corner: _Corner, travel: float, rack: float, guess: np.ndarray | None) -> np.ndarray:
    x0 = np.zeros(4) if guess is None else np.asarray(guess, dtype=float).copy()
    if x0.shape != (4,):
        raise ValueError(f"guess: expected 4 coordinates (theta, r_x, r_y, r_z), got shape {x0.shape}")
    res = corner.residual(x0, travel, rack)
    if float(np.max(np.abs(res))) == 0.0:
        return x0
    sol = least_squares(
        corner.residual,
        x0,
        args=(travel, rack),
        method="lm",
        jac="3-point",
        xtol=_TOL,
        ftol=_TOL,
        gtol=_TOL,
        max_nfev=2000,
    )
    worst = float(np.max(np.abs(corner.residual(sol.x, travel, rack))))
    if not np.isfinite(worst) or worst > _MAX_RESIDUAL_M:
        raise RuntimeError(
            f"MacPherson {corner.side} corner: no assembly at wheel travel {travel * 1e3:.3f} mm, "
            f"rack {rack * 1e3:.3f} mm (largest constraint residual {worst:.3e} m, expected "
            f"< {_MAX_RESIDUAL_M:.0e} m; {sol.message})"
        )
    return np.asarray(sol.x)


def _result(corner: _Corner, q: np.ndarray, travel: float, rack: float) -> dict[str, Any]:
    ball, rot = corner.pose(q)
    points = {name: ball + rot @ off for name, off in corner.offsets.items()}
    points["lca_front"] = corner.p0["lca_front"].copy()
    points["lca_rear"] = corner.p0["lca_rear"].copy()
    points["strut_top"] = corner.strut_top.copy()
    points["tierod_inner"] = corner.tierod_inner0 + np.array([0.0, rack, 0.0])
    axle = rot @ corner.axle0
    toe, camber, steer = axle_angles(axle, corner.side)
    return {
        "side": corner.side,
        "wheel_travel": float(travel),
        "rack": float(rack),
        "wheel_center": points["wheel_center"],
        "axle": axle,
        "toe": toe,
        "camber": camber,
        "steer": steer,
        "spring_length": float(np.linalg.norm(corner.strut_top - points["spring_lower_seat"])),
        "strut_axis": rot @ corner.strut_dir0,
        "points": points,
        "lca_angle": float(q[0]),
        "upright_rotvec": np.asarray(q[1:4], dtype=float).copy(),
        "coordinates": np.asarray(q, dtype=float).copy(),
        "max_residual": float(np.max(np.abs(corner.residual(q, travel, rack)))),
    }


def solve_corner(
    vehicle: dict[str, Any],
    wheel_travel_m: float,
    rack_m: float = 0.0,
    side: str = "left",
    *,
    guess: np.ndarray | None = None,
) -> dict[str, Any]:
    """Assemble one front corner at a wheel travel (m, + bump) and rack displacement (m, + to the left).

    Returns a dict (SI, design frame):

    - ``wheel_center`` (3,) m, ``axle`` (3,) outward unit spin axis;
    - ``toe`` (rad, + toe-in), ``camber`` (rad, + top outward), ``steer`` (rad, + left);
    - ``spring_length`` m, ``|strut_top - spring_lower_seat|``;
    - ``strut_axis`` (3,) unit, from strut_lower towards strut_top, fixed in the upright;
    - ``points``: every upright point and the body points (``tierod_inner`` moved by the rack), m;
    - ``lca_angle`` rad, ``upright_rotvec`` (3,), ``coordinates`` (4,) (pass as ``guess`` to warm
      start another solve), ``max_residual`` m; and ``side``, ``wheel_travel``, ``rack`` as given.
    """
    _check_side(side)
    corner = _Corner(vehicle, side)
    q = _solve(corner, float(wheel_travel_m), float(rack_m), guess)
    return _result(corner, q, float(wheel_travel_m), float(rack_m))


def sweep(
    vehicle: dict[str, Any],
    travels: Sequence[float] | np.ndarray,
    rack: float = 0.0,
    side: str = "left",
) -> dict[str, np.ndarray]:
    """Solve many wheel travels (m), each warm-started from its neighbour, outward from the design.

    Returns arrays in the order of ``travels``: ``wheel_travel`` (N,), ``wheel_center`` (N, 3),
    ``axle`` (N, 3), ``toe``, ``camber``, ``steer``, ``spring_length``, ``lca_angle``, ``max_residual``.
    """
    _check_side(side)
    h = np.asarray(travels, dtype=float).ravel()
    n = h.size
    corner = _Corner(vehicle, side)
    order = np.argsort(h, kind="stable")
    start = int(np.argmin(np.abs(h[order])))
    results: list[dict[str, Any] | None] = [None] * n
    for branch in (order[start:], order[:start][::-1]):
        q = np.zeros(4)
        for i in branch:
            q = _solve(corner, float(h[i]), float(rack), q)
            results[i] = _result(corner, q, float(h[i]), float(rack))
    done = [r for r in results if r is not None]
    out: dict[str, np.ndarray] = {"wheel_travel": h.copy()}
    for key in ("wheel_center", "axle"):
        out[key] = np.array([r[key] for r in done]).reshape(n, 3)
    for key in ("toe", "camber", "steer", "spring_length", "lca_angle", "max_residual"):
        out[key] = np.array([r[key] for r in done], dtype=float)
    return out


def steer_pair(vehicle: dict[str, Any], rack_m: float) -> tuple[float, float]:
    """(left steer, right steer) in rad (+ left) at zero wheel travel for a rack displacement (m)."""
    left = solve_corner(vehicle, 0.0, rack_m, "left")["steer"]
    right = solve_corner(vehicle, 0.0, rack_m, "right")["steer"]
    return float(left), float(right)


def ackermann_percent(vehicle: dict[str, Any], rack_m: float) -> float:
    """Ackermann (%) at a rack displacement: 0 = parallel steer, 100 = ideal, < 0 = anti-Ackermann.

    Uses the steer changes from zero rack (static toe removed), the inner wheel being the one on the
    side of the turn, the front track ``2 y`` of ``front.hardpoints.wheel_center`` and the wheelbase
    ``x_front - x_rear`` of the wheel centres. Ideal: ``cot(outer) - cot(inner) = track / wheelbase``;
    result ``100 (inner - outer) / (inner - ideal_outer)`` with angle magnitudes.
    """
    left0, right0 = steer_pair(vehicle, 0.0)
    left, right = steer_pair(vehicle, rack_m)
    d_left, d_right = left - left0, right - right0
    if d_left * d_right <= 0.0:
        raise ValueError(
            f"rack {rack_m * 1e3:.3f} mm: the wheels do not steer the same way "
            f"(left {d_left / DEG:.4f} deg, right {d_right / DEG:.4f} deg)"
        )
    inner, outer = (abs(d_left), abs(d_right)) if d_left > 0.0 else (abs(d_right), abs(d_left))
    front_wc = corner_hardpoints(vehicle, "left")["wheel_center"]
    try:
        rear_wc = np.array(vehicle["rear"]["hardpoints"]["wheel_center"], dtype=float) * MM
    except (KeyError, TypeError) as exc:
        raise KeyError("rear.hardpoints.wheel_center: missing") from exc
    track = 2.0 * float(front_wc[1])
    wheelbase = float(front_wc[0] - rear_wc[0])
    ideal_outer = math.atan(1.0 / (1.0 / math.tan(inner) + track / wheelbase))
    return 100.0 * (inner - outer) / (inner - ideal_outer)


# ----------------------------------------------------------------------------------------------
# independent check of a solution
# ----------------------------------------------------------------------------------------------
def constraint_residuals(vehicle: dict[str, Any], solution: dict[str, Any]) -> np.ndarray:
    """All rigid-constraint residuals (m, or - for unit vectors) of a solution, from its points only.

    Redundant on purpose and independent of the coordinates used by the solve: LCA distances to both
    pivots, all pairwise distances of the upright points, the axle and strut axis fixed in the upright
    (dot products with the upright edges), unit axle and strut axis, strut_top on the strut axis, tie-rod
    length with the rack-moved inner point, and the prescribed wheel-centre z.
    """
    side = solution["side"]
    p0 = corner_hardpoints(vehicle, side)
    pts = solution["points"]
    axle = np.asarray(solution["axle"], dtype=float)
    strut = np.asarray(solution["strut_axis"], dtype=float)
    axle0 = design_axle(vehicle, side)
    strut0 = _unit(p0["strut_top"] - p0["strut_lower"], "strut axis")
    out: list[float] = []

    def dist(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(a - b))

    for pivot in ("lca_front", "lca_rear"):
        out.append(dist(pts["lca_outer"], p0[pivot]) - dist(p0["lca_outer"], p0[pivot]))
    names = list(UPRIGHT_POINTS)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            out.append(dist(pts[a], pts[b]) - dist(p0[a], p0[b]))
        if a != "lca_outer":
            edge, edge0 = pts[a] - pts["lca_outer"], p0[a] - p0["lca_outer"]
            out.append(float(axle @ edge - axle0 @ edge0))
            out.append(float(strut @ edge - strut0 @ edge0))
    # orientation (not a mirror image): triple product of three upright edges
    e = [pts[n] - pts["lca_outer"] for n in ("wheel_center", "tierod_outer", "strut_lower")]
    e0 = [p0[n] - p0["lca_outer"] for n in ("wheel_center", "tierod_outer", "strut_lower")]
    out.append(float(np.dot(e[0], np.cross(e[1], e[2])) - np.dot(e0[0], np.cross(e0[1], e0[2]))))
    out.append(float(axle @ strut - axle0 @ strut0))
    out.append(float(np.linalg.norm(axle)) - 1.0)
    out.append(float(np.linalg.norm(strut)) - 1.0)
    out.extend(np.cross(p0["strut_top"] - pts["strut_lower"], strut).tolist())
    rack = float(solution["rack"])
    tierod_inner = p0["tierod_inner"] + np.array([0.0, rack, 0.0])
    out.append(dist(pts["tierod_outer"], tierod_inner) - dist(p0["tierod_outer"], p0["tierod_inner"]))
    out.append(float(pts["wheel_center"][2] - p0["wheel_center"][2] - float(solution["wheel_travel"])))
    out.append(dist(pts["tierod_inner"], tierod_inner))
    return np.array(out)


# ----------------------------------------------------------------------------------------------
# two-link lower arm (front.lower_arm = two_link)
# ----------------------------------------------------------------------------------------------
def two_link_hardpoints(vehicle: dict[str, Any], side: str = "left") -> dict[str, np.ndarray]:
    """Hardpoints of one corner of a two-link front in m, design frame (right side mirrored)."""
    lower_arm = _front(vehicle).get("lower_arm", "a_arm")
    if lower_arm != "two_link":
        raise ValueError(f"front.lower_arm: expected 'two_link', got {lower_arm!r}")
    return _hardpoints(vehicle, TWO_LINK_UPRIGHT_POINTS + TWO_LINK_BODY_POINTS, side)


class _TwoLinkCorner:
    """One corner of a two-link front: the upright alone, six coordinates, six scalar constraints.

    Coordinates ``q = (d, r)``: a design point ``X`` of the upright is at ``W + d + R(r) (X - W)``, ``W``
    the design wheel centre. Constraints: the two link lengths (front link ``lca_front`` to
    ``front_link_outer``, rear link ``lca_rear`` to ``rear_link_outer``), ``strut_top`` on the strut axis
    (two), the tie-rod length, and the driving condition: the wheel-centre z (``hold="travel"``) or the
    strut length from ``strut_lower`` to ``strut_top`` along the axis (``hold="strut"``).
    """

    def __init__(self, vehicle: dict[str, Any], side: str) -> None:
        self.side = side
        self.p0 = two_link_hardpoints(vehicle, side)
        p = self.p0
        self.w0 = p["wheel_center"]
        self.links = [
            (p[inner], outer, float(np.linalg.norm(p[outer] - p[inner])))
            for inner, outer in (("lca_front", "front_link_outer"), ("lca_rear", "rear_link_outer"))
        ]
        self.strut_top = p["strut_top"]
        self.strut_dir0 = _unit(p["strut_top"] - p["strut_lower"], "strut_top - strut_lower (strut axis)")
        helper = np.array([1.0, 0.0, 0.0]) if abs(self.strut_dir0[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        self.e1 = _unit(np.cross(self.strut_dir0, helper), "strut normal")
        self.e2 = np.cross(self.strut_dir0, self.e1)
        self.tierod_inner0 = p["tierod_inner"]
        self.tierod_length = float(np.linalg.norm(p["tierod_outer"] - p["tierod_inner"]))
        self.axle0 = design_axle(vehicle, side)

    def at(self, q: np.ndarray, name: str) -> np.ndarray:
        """Position of upright point ``name`` for the coordinates q."""
        return self.w0 + q[:3] + _rotvec_matrix(np.asarray(q[3:6], dtype=float)) @ (self.p0[name] - self.w0)

    def residual(self, q: np.ndarray, value: float, rack: float, hold: str = "travel") -> np.ndarray:
        rot = _rotvec_matrix(np.asarray(q[3:6], dtype=float))
        out = [float(np.linalg.norm(self.at(q, outer) - inner)) - length for inner, outer, length in self.links]
        rel = self.strut_top - self.at(q, "strut_lower")
        out += [float((rot @ self.e1) @ rel), float((rot @ self.e2) @ rel)]
        tierod_inner = self.tierod_inner0 + np.array([0.0, rack, 0.0])
        out.append(float(np.linalg.norm(self.at(q, "tierod_outer") - tierod_inner)) - self.tierod_length)
        if hold == "travel":
            out.append(float(self.at(q, "wheel_center")[2] - (self.w0[2] + value)))
        else:
            out.append(float((rot @ self.strut_dir0) @ rel) - value)
        return np.array(out)

    def solve(self, value: float, rack: float, guess: np.ndarray | None, hold: str = "travel") -> np.ndarray:
        x0 = np.zeros(6) if guess is None else np.asarray(guess, dtype=float).copy()
        if float(np.max(np.abs(self.residual(x0, value, rack, hold)))) == 0.0:
            return x0
        sol = least_squares(self.residual, x0, args=(value, rack, hold), method="lm", jac="3-point",
                            xtol=_TOL, ftol=_TOL, gtol=_TOL, max_nfev=4000)
        worst = float(np.max(np.abs(self.residual(sol.x, value, rack, hold))))
        if not np.isfinite(worst) or worst > _MAX_RESIDUAL_M:
            raise RuntimeError(
                f"two-link MacPherson {self.side} corner: no assembly at {hold} {value * 1e3:.3f} mm, rack "
                f"{rack * 1e3:.3f} mm (largest constraint residual {worst:.3e} m, expected < "
                f"{_MAX_RESIDUAL_M:.0e} m; {sol.message})"
            )
        return np.asarray(sol.x)

    def result(self, q: np.ndarray, travel: float, rack: float) -> dict[str, Any]:
        rot = _rotvec_matrix(np.asarray(q[3:6], dtype=float))
        axle = rot @ self.axle0
        toe, camber, steer = axle_angles(axle, self.side)
        return {
            "side": self.side,
            "wheel_travel": float(travel),
            "rack": float(rack),
            "wheel_center": self.at(q, "wheel_center"),
            "axle": axle,
            "toe": toe,
            "camber": camber,
            "steer": steer,
            "points": {name: self.at(q, name) for name in TWO_LINK_UPRIGHT_POINTS},
            "coordinates": np.asarray(q, dtype=float).copy(),
            "max_residual": float(np.max(np.abs(self.residual(q, travel, rack)))),
        }


def solve_two_link_corner(
    vehicle: dict[str, Any], wheel_travel_m: float, rack_m: float = 0.0, side: str = "left",
    *, guess: np.ndarray | None = None,
) -> dict[str, Any]:
    """Assemble one corner of a two-link front at a wheel travel (m, + bump) and rack displacement (m).

    Returns (SI, design frame) ``wheel_center``, ``axle``, ``toe``, ``camber``, ``steer`` as
    :func:`solve_corner`, the upright ``points``, ``coordinates`` (6: pass as ``guess``) and
    ``max_residual``.
    """
    corner = _TwoLinkCorner(vehicle, side)
    q = corner.solve(float(wheel_travel_m), float(rack_m), guess)
    return corner.result(q, float(wheel_travel_m), float(rack_m))


def two_link_sweep(
    vehicle: dict[str, Any], travels: Sequence[float] | np.ndarray, rack: float = 0.0, side: str = "left",
) -> dict[str, np.ndarray]:
    """:func:`sweep` for a two-link front: ``wheel_travel``, ``wheel_center`` (N, 3), ``axle`` (N, 3),
    ``toe``, ``camber``, ``steer``, ``max_residual``, each solve warm-started from its neighbour."""
    h = np.asarray(travels, dtype=float).ravel()
    corner = _TwoLinkCorner(vehicle, side)
    order = np.argsort(h, kind="stable")
    start = int(np.argmin(np.abs(h[order])))
    results: list[dict[str, Any]] = [{}] * h.size
    for branch in (order[start:], order[:start][::-1]):
        q = np.zeros(6)
        for i in branch:
            q = corner.solve(float(h[i]), float(rack), q)
            results[i] = corner.result(q, float(h[i]), float(rack))
    out: dict[str, np.ndarray] = {"wheel_travel": h.copy()}
    for key in ("wheel_center", "axle"):
        out[key] = np.array([r[key] for r in results]).reshape(h.size, 3)
    for key in ("toe", "camber", "steer", "max_residual"):
        out[key] = np.array([r[key] for r in results], dtype=float)
    return out


def two_link_steering_axis(
    vehicle: dict[str, Any], wheel_travel_m: float = 0.0, rack_m: float = 0.0, side: str = "left",
    step_m: float = 1.0e-5,
) -> dict[str, Any]:
    """The instantaneous steering axis of a two-link corner, from the motion itself.

    The upright is assembled at the wheel travel and rack given; then, with the strut length held
    instead of the wheel-centre height, the rack is moved by +-``step_m`` and the upright's rotation
    and the wheel centre's motion between the two solves (central differences) give the axis: its
    direction is that of the rotation, its point the foot of the perpendicular from the wheel centre.
    Returns ``direction`` (unit, z up), ``point`` (m), and ``caster`` (+ top rearward) and ``kpi``
    (+ top inboard) in rad, design frame.
    """
    corner = _TwoLinkCorner(vehicle, side)
    q0 = corner.solve(float(wheel_travel_m), float(rack_m), None)
    rot0 = _rotvec_matrix(q0[3:6])
    slide = float((rot0 @ corner.strut_dir0) @ (corner.strut_top - corner.at(q0, "strut_lower")))
    qp = corner.solve(slide, rack_m + step_m, q0, hold="strut")
    qm = corner.solve(slide, rack_m - step_m, q0, hold="strut")
    d_rot = _rotvec_matrix(qp[3:6]) @ _rotvec_matrix(qm[3:6]).T
    # rotation vector of d_rot (small angle: the skew part is exact to third order in the angle)
    angle = math.acos(max(-1.0, min(1.0, 0.5 * (float(np.trace(d_rot)) - 1.0))))
    w = np.array([d_rot[2, 1] - d_rot[1, 2], d_rot[0, 2] - d_rot[2, 0], d_rot[1, 0] - d_rot[0, 1]])
    w *= angle / (2.0 * math.sin(angle)) if angle > 0.0 else 0.5
    v = corner.at(qp, "wheel_center") - corner.at(qm, "wheel_center")
    x = 0.5 * (corner.at(qp, "wheel_center") + corner.at(qm, "wheel_center"))
    point = x + np.cross(w, v) / float(w @ w)
    direction = w / float(np.linalg.norm(w))
    if direction[2] < 0.0:
        direction = -direction
    outward = 1.0 if side == "left" else -1.0
    return {
        "direction": direction,
        "point": point,
        "caster": math.atan2(-direction[0], direction[2]),
        "kpi": math.atan2(-outward * direction[1], direction[2]),
    }
