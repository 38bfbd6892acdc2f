"""Double wishbone corner kinematics, coded separately from the FMU (numpy/scipy only).

The upright is one rigid body with six coordinates (a rotation vector from its design orientation and its
wheel-centre position); each arm adds its angle about its own body pivot axis (``lca_front``-``lca_rear``,
``uca_front``-``uca_rear``). Solved together, eight equations for eight unknowns:

- the upright's lower (upper) ball joint point is the lower (upper) arm's outer point turned by its angle (3 + 3);
- the tie rod keeps its design length from the rack end ``tierod_inner`` moved by the rack travel along y (1);
- the wheel centre is at the asked height (1).

Ideal joints throughout (the kinematic car); the points are the vehicle file's, in mm, mirrored for the right
side. Angles: toe + in, camber + top out, steer + left, from the outward axle as in kc-reference section 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

UPRIGHT_POINTS = ("lca_outer", "uca_outer", "tierod_outer", "wheel_center")


def _points(vehicle: Mapping, side: str) -> dict[str, np.ndarray]:
    """The front hardpoints of one side in metres (the file gives the left side)."""
    sign = {"left": 1.0, "right": -1.0}[side]
    hp = vehicle["front"]["hardpoints"]
    return {k: np.array([v[0], sign * v[1], v[2]], dtype=float) * 1e-3 for k, v in hp.items()}


def _rotate_about(point: np.ndarray, a: np.ndarray, b: np.ndarray, angle: float) -> np.ndarray:
    axis = (b - a) / np.linalg.norm(b - a)
    return a + Rotation.from_rotvec(angle * axis).apply(point - a)


def design_axle(vehicle: Mapping, side: str) -> np.ndarray:
    """The outward unit axle at design from the file's static toe and camber."""
    s = 1.0 if side == "left" else -1.0
    t = math.radians(vehicle["front"]["wheel"]["toe_deg"])
    c = math.radians(vehicle["front"]["wheel"]["camber_deg"])
    return np.array([math.sin(t) * math.cos(c), s * math.cos(t) * math.cos(c), -math.sin(c)])


def angles(axle: np.ndarray, side: str) -> tuple[float, float, float]:
    """(steer, toe, camber) in rad of an outward axle in the design frame."""
    if side == "left":
        steer = math.atan2(-axle[0], axle[1])
        toe = -steer
    else:
        steer = math.atan2(axle[0], -axle[1])
        toe = steer
    return steer, toe, -math.asin(axle[2])


class Corner:
    """One double wishbone corner of a vehicle file (a dict as the JSON reads)."""

    def __init__(self, vehicle: Mapping, side: str = "left") -> None:
        if vehicle["front"]["template"] != "DoubleWishbone":
            raise ValueError(f"front.template: expected 'DoubleWishbone', got {vehicle['front']['template']!r}")
        self.side = side
        self.p = _points(vehicle, side)
        self.axle0 = design_axle(vehicle, side)
        self.tie_rod = float(np.linalg.norm(self.p["tierod_outer"] - self.p["tierod_inner"]))
        self.guess = np.zeros(8)

    def upright(self, x: np.ndarray) -> tuple[Rotation, np.ndarray]:
        return Rotation.from_rotvec(x[:3]), x[3:6] + self.p["wheel_center"]

    def at(self, x: np.ndarray, name: str) -> np.ndarray:
        """A point of the upright at the coordinates x."""
        rot, wc = self.upright(x)
        return wc + rot.apply(self.p[name] - self.p["wheel_center"])

    def residual(self, x: np.ndarray, wc_z: float, rack: float) -> np.ndarray:
        p = self.p
        lower = _rotate_about(p["lca_outer"], p["lca_front"], p["lca_rear"], x[6])
        upper = _rotate_about(p["uca_outer"], p["uca_front"], p["uca_rear"], x[7])
        inner = p["tierod_inner"] + np.array([0.0, rack, 0.0])
        return np.concatenate([
            self.at(x, "lca_outer") - lower,
            self.at(x, "uca_outer") - upper,
            [np.linalg.norm(self.at(x, "tierod_outer") - inner) - self.tie_rod],
            [self.at(x, "wheel_center")[2] - wc_z],
        ])

    def solve(self, wc_z: float, rack: float = 0.0) -> dict[str, object]:
        """The corner with its wheel centre at height wc_z (m, design frame) and the rack moved by rack (m,
        + left): ``x`` (the eight coordinates), ``axle``, ``wheel_center``, ``steer``, ``toe``, ``camber``
        (rad) and the ``lower`` and ``upper`` ball joints (m)."""
        sol = least_squares(self.residual, self.guess, args=(wc_z, rack), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            method="lm")
        worst = float(np.abs(sol.fun).max())
        if worst > 1e-11:
            raise RuntimeError(f"double wishbone solve did not close: residual {worst:.3g} m at wc_z {wc_z}")
        self.guess = sol.x
        rot, wc = self.upright(sol.x)
        axle = rot.apply(self.axle0)
        steer, toe, camber = angles(axle, self.side)
        return {"x": sol.x, "axle": axle, "wheel_center": wc, "steer": steer, "toe": toe, "camber": camber,
                "lower": self.at(sol.x, "lca_outer"), "upper": self.at(sol.x, "uca_outer")}


def sweep(vehicle: Mapping, wc_z: Sequence[float], rack: Sequence[float] | float = 0.0,
          side: str = "left") -> dict[str, np.ndarray]:
    """Corner.solve over paired wheel-centre heights and rack travels (m): arrays of toe, camber, steer
    (rad), wheel_center (n x 3, m), lower and upper ball joints (n x 3)."""
    corner = Corner(vehicle, side)
    racks = np.broadcast_to(np.asarray(rack, dtype=float), np.shape(wc_z))
    order = np.argsort(np.abs(np.asarray(wc_z) - corner.p["wheel_center"][2]) + np.abs(racks), kind="stable")
    rows: list[dict] = [{}] * len(order)
    for i in order:  # from design outwards, each solve starting where a near one ended
        rows[i] = corner.solve(float(wc_z[i]), float(racks[i]))
    return {k: np.array([r[k] for r in rows]) for k in ("toe", "camber", "steer", "wheel_center", "lower", "upper")}
