"""Five-link (multi-link) rear corner kinematics, coded separately from the FMU (numpy/scipy only).

The upright is one rigid body with six coordinates (a rotation vector from its design orientation and its
wheel-centre position). Each link keeps its design length between its body point and its upright point
(five equations), and the wheel centre is at the asked height (one): six equations for six unknowns. Two
links sharing their upright point (an A-arm) are simply two of those equations at the same point.

Ideal joints throughout (the kinematic car); the points are the vehicle file's (``rear.multilink.hardpoints``,
``rear.hardpoints.wheel_center``), in mm, mirrored for the right side. Angles: toe + in, camber + top out,
from the outward axle as in kc-reference section 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

LINKS = ("lower_front", "lower_rear", "upper_front", "upper_rear", "toe_link")


def _mirror(p: Sequence[float], sign: float) -> np.ndarray:
    return np.array([p[0], sign * p[1], p[2]], dtype=float) * 1e-3


def design_axle(vehicle: Mapping, side: str) -> np.ndarray:
    """The outward unit axle at design from the file's static rear toe and camber."""
    s = 1.0 if side == "left" else -1.0
    t = math.radians(vehicle["rear"]["wheel"]["toe_deg"])
    c = math.radians(vehicle["rear"]["wheel"]["camber_deg"])
    return np.array([math.sin(t) * math.cos(c), s * math.cos(t) * math.cos(c), -math.sin(c)])


def toe_camber(axle: np.ndarray, side: str) -> tuple[float, float]:
    """(toe, camber) in rad of an outward axle in the design frame."""
    toe = math.atan2(axle[0], axle[1]) if side == "left" else math.atan2(axle[0], -axle[1])
    return toe, -math.asin(axle[2])


class Corner:
    """One multi-link rear corner of a vehicle file (a dict as the JSON reads)."""

    def __init__(self, vehicle: Mapping, side: str = "left") -> None:
        if vehicle["rear"]["template"] != "MultiLink":
            raise ValueError(f"rear.template: expected 'MultiLink', got {vehicle['rear']['template']!r}")
        sign = 1.0 if side == "left" else -1.0
        hp = vehicle["rear"]["multilink"]["hardpoints"]
        self.side = side
        self.wc0 = _mirror(vehicle["rear"]["hardpoints"]["wheel_center"], sign)
        self.body = np.array([_mirror(hp[f"{k}_body"], sign) for k in LINKS])
        self.upright = np.array([_mirror(hp[f"{k}_upright"], sign) for k in LINKS])
        self.length = np.linalg.norm(self.upright - self.body, axis=1)
        self.axle0 = design_axle(vehicle, side)
        self.guess = np.zeros(6)

    def residual(self, x: np.ndarray, wc_z: float) -> np.ndarray:
        rot, wc = Rotation.from_rotvec(x[:3]), self.wc0 + x[3:]
        ends = wc + rot.apply(self.upright - self.wc0)
        return np.concatenate([np.linalg.norm(ends - self.body, axis=1) - self.length, [wc[2] - wc_z]])

    def solve(self, wc_z: float) -> dict[str, object]:
        """The corner with its wheel centre at height wc_z (m, design frame): ``x`` (the six coordinates),
        ``axle``, ``wheel_center`` (m), ``toe``, ``camber`` (rad)."""
        sol = least_squares(self.residual, self.guess, args=(wc_z,), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            method="lm")
        worst = float(np.abs(sol.fun).max())
        if worst > 1e-11:
            raise RuntimeError(f"multi-link solve did not close: residual {worst:.3g} m at wc_z {wc_z}")
        self.guess = sol.x
        axle = Rotation.from_rotvec(sol.x[:3]).apply(self.axle0)
        toe, camber = toe_camber(axle, self.side)
        return {"x": sol.x, "axle": axle, "wheel_center": self.wc0 + sol.x[3:], "toe": toe, "camber": camber}


def sweep(vehicle: Mapping, wc_z: Sequence[float], side: str = "left") -> dict[str, np.ndarray]:
    """Corner.solve over wheel-centre heights (m): arrays of toe, camber (rad) and wheel_center (n x 3, m)."""
    corner = Corner(vehicle, side)
    order = np.argsort(np.abs(np.asarray(wc_z) - corner.wc0[2]), kind="stable")
    rows: list[dict] = [{}] * len(order)
    for i in order:  # from design outwards, each solve starting where a near one ended
        rows[i] = corner.solve(float(wc_z[i]))
    return {k: np.array([r[k] for r in rows]) for k in ("toe", "camber", "wheel_center")}
