"""Solid-axle kinematics, coded separately from the FMU (numpy/scipy only).

The axle is one rigid body with six coordinates: a rotation vector from its design orientation and the
position of its centre (midway between the design wheel centres). Each of the four links (two lower, two
upper, ``rear.solid_axle.*_link_body`` to ``*_link_axle``, mirrored for the right side) keeps its design
length between its body point and its axle point: four equations. The two wheel centres' heights are the
other two (the rig's pads set them). Ideal joints (the kinematic car), no Panhard rod (the triangulated
layout: with one, the ideal axle could not roll). Everything is in the body's frame (the design frame of the
file; the rig's vehicle axes locked at set-up), in metres and radians; angles from the outward axle as in
kc-reference section 1 (toe + in, camber + top out).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

SIDES = {"left": 1.0, "right": -1.0}
LINKS = ("lower_link", "upper_link")


def _mirror(p, sign: float) -> np.ndarray:
    return np.array([p[0], sign * p[1], p[2]], dtype=float) * 1e-3


class SolidAxle:
    """The rear solid axle of a vehicle file (a dict as the JSON reads)."""

    def __init__(self, vehicle: Mapping) -> None:
        rear = vehicle["rear"]
        sa = rear["solid_axle"]
        wc = rear["hardpoints"]["wheel_center"]
        self.centre = np.array([wc[0], 0.0, wc[2]]) * 1e-3
        self.wheel = {s: _mirror(wc, k) for s, k in SIDES.items()}
        self.body_points = [_mirror(sa[f"{n}_body"], k) for n in LINKS for k in SIDES.values()]
        self.axle_points = [_mirror(sa[f"{n}_axle"], k) for n in LINKS for k in SIDES.values()]
        self.length = [float(np.linalg.norm(a - b)) for a, b in zip(self.axle_points, self.body_points, strict=True)]
        t, c = math.radians(rear["wheel"]["toe_deg"]), math.radians(rear["wheel"]["camber_deg"])
        self.axle_dir = {s: np.array([math.sin(t) * math.cos(c), k * math.cos(t) * math.cos(c), -math.sin(c)])
                         for s, k in SIDES.items()}

    def _place(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        return q[3:] + Rotation.from_rotvec(q[:3]).apply(p - self.centre)

    def _residual(self, q: np.ndarray, z_left: float, z_right: float) -> np.ndarray:
        r = [np.linalg.norm(self._place(q, a) - b) - n
             for a, b, n in zip(self.axle_points, self.body_points, self.length, strict=True)]
        r.append(self._place(q, self.wheel["left"])[2] - z_left)
        r.append(self._place(q, self.wheel["right"])[2] - z_right)
        return np.asarray(r)

    def pose(self, z_left: float, z_right: float, guess: np.ndarray | None = None) -> np.ndarray:
        """The six coordinates (rotation vector, centre) with the wheel centres at these heights (m)."""
        q0 = np.concatenate([np.zeros(3), self.centre]) if guess is None else guess
        sol = least_squares(self._residual, q0, args=(z_left, z_right), method="lm", xtol=1e-15, ftol=1e-15,
                            gtol=1e-15)
        if np.max(np.abs(sol.fun)) > 1e-12:
            raise ValueError(f"no axle pose for wheel-centre heights {z_left} and {z_right} m: "
                             f"residual {np.max(np.abs(sol.fun)):.3g}")
        return sol.x

    def sweep(self, z_left: np.ndarray, z_right: np.ndarray) -> dict[str, np.ndarray]:
        """Per pair of wheel-centre heights: each wheel centre (``wc_left``, ``wc_right``, N x 3, m), each
        wheel's ``toe_*`` and ``camber_*`` (rad), and the axle's ``roll`` (about x, + left side up) and ``yaw``
        (about z, + left wheel rearward) from the line through its wheel centres."""
        out: dict[str, list] = {k: [] for k in ("wc_left", "wc_right", "toe_left", "toe_right", "camber_left",
                                                 "camber_right", "roll", "yaw")}
        q = None
        for zl, zr in zip(np.atleast_1d(z_left), np.atleast_1d(z_right), strict=True):
            q = self.pose(float(zl), float(zr), q)
            rot = Rotation.from_rotvec(q[:3])
            for side in SIDES:
                out[f"wc_{side}"].append(self._place(q, self.wheel[side]))
                a = rot.apply(self.axle_dir[side])
                toe = math.atan2(a[0], a[1]) if side == "left" else math.atan2(a[0], -a[1])
                out[f"toe_{side}"].append(toe)
                out[f"camber_{side}"].append(-math.asin(a[2]))
            d = out["wc_left"][-1] - out["wc_right"][-1]
            out["roll"].append(math.atan2(d[2], d[1]))
            out["yaw"].append(math.atan2(-d[0], d[1]))
        return {k: np.asarray(v) for k, v in out.items()}


class WattLinkage:
    """The axle-mounted Watt's linkage of a vehicle file (``rear.solid_axle.lateral`` = ``Watt``), as a
    linkage alone: the crank turns on its pivot about the axle's x axis, and each rod (crank end to body
    joint, ``watt_upper_*``, ``watt_lower_*``, as placed) keeps its design length. Given where the axle puts
    the pivot fore-aft and vertically and how the axle is turned, the rods set the pivot's lateral place and
    the crank's angle (two equations, two unknowns). In metres and radians, in the body's frame."""

    def __init__(self, vehicle: Mapping) -> None:
        sa = vehicle["rear"]["solid_axle"]
        self.pivot = np.asarray(sa["watt_pivot"], dtype=float) * 1e-3
        self.crank = [np.asarray(sa[f"watt_{e}_crank"], dtype=float) * 1e-3 - self.pivot for e in ("upper", "lower")]
        self.body = [np.asarray(sa[f"watt_{e}_body"], dtype=float) * 1e-3 for e in ("upper", "lower")]
        self.length = [float(np.linalg.norm(self.pivot + c - b)) for c, b in zip(self.crank, self.body, strict=True)]

    def _ends(self, pivot: np.ndarray, turn: Rotation, angle: float) -> list[np.ndarray]:
        crank = turn * Rotation.from_rotvec([angle, 0.0, 0.0])
        return [pivot + crank.apply(c) for c in self.crank]

    def place(self, x: float, z: float, rotvec=(0.0, 0.0, 0.0)) -> tuple[float, float]:
        """The pivot's y (m) and the crank's angle on the axle (rad, about x) with the pivot at this x and z
        (m) and the axle turned by ``rotvec`` (rotation vector from design)."""
        turn = Rotation.from_rotvec(rotvec)

        def residual(u: np.ndarray) -> np.ndarray:
            ends = self._ends(np.array([x, u[0], z]), turn, u[1])
            return np.array([np.linalg.norm(e - b) - n for e, b, n in zip(ends, self.body, self.length, strict=True)])

        sol = least_squares(residual, [self.pivot[1], 0.0], method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(sol.fun)) > 1e-12:
            raise ValueError(f"no Watt's linkage pose with its pivot at x {x}, z {z} m: residual "
                             f"{np.max(np.abs(sol.fun)):.3g}")
        return float(sol.x[0]), float(sol.x[1])
