"""The geometry behind the picture of the car on the rig: every hardpoint of the vehicle file where a
result's pose channels put it, and the parts drawn between them.

A run with ``geometry=True`` records the pose of each rigid body (the on-request channels 201-306 of the
channel table): for the vehicle axes their origin and orientation in ground axes, for every other body
the rigid motion from the vehicle file's design frame to vehicle axes, ``x_v = R x_design + t``
(translation in mm, rotation vector in deg). A hardpoint's position is that motion applied to the
point the vehicle file gives (``metadata['vehicle_data']``, which every result carries): nothing about
the model's bodies but their names and which points each carries is known here.

Ground axes: level, origin on the pad plane between the contact points at set-up. Everything is in mm.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import KcrigError
from ..results.result import KCResult

__all__ = ["BODIES", "CarGeometry", "Part", "ViewError", "car_geometry", "pose_channel", "rotation_matrix",
           "sample_at"]

BODIES = ("body", "upright_FL", "upright_FR", "trailing_arm_RL", "trailing_arm_RR", "lca_FL", "lca_FR",
          "arb_half_FL", "arb_half_FR", "rack")
"""The rigid bodies with a pose in the channel table (``pose.<body>.x`` ...), besides the vehicle axes."""

_FRONT_POINTS = {  # left-side hardpoint -> the bodies it belongs to ({c}: the corner's own body)
    "lca_front": ("body", "lca_{c}"),
    "lca_rear": ("body", "lca_{c}"),
    "lca_outer": ("lca_{c}", "upright_{c}"),
    "strut_top": ("body",),
    "strut_lower": ("upright_{c}",),
    "spring_lower_seat": ("upright_{c}",),
    "tierod_inner": ("rack",),
    "tierod_outer": ("upright_{c}",),
    "wheel_center": ("upright_{c}",),
    "arb_pivot": ("body", "arb_half_{c}"),
    "arb_arm_end": ("arb_half_{c}",),
    "droplink_upper": ("upright_{c}",),
}
_TWO_LINK_POINTS = {  # the two-link lower arm (front.lower_arm = two_link): each link from the body to the upright
    **{k: v for k, v in _FRONT_POINTS.items() if k not in ("lca_front", "lca_rear", "lca_outer")},
    "lca_front": ("body",),
    "lca_rear": ("body",),
    "front_link_outer": ("upright_{c}",),
    "rear_link_outer": ("upright_{c}",),
}
"""A link's inner end is drawn where the body carries its bushing (its deflection, below a millimetre,
is not drawn); the links have no pose outputs of their own."""
_DOUBLE_WISHBONE_POINTS = {  # front.template = DoubleWishbone; the upper arm has no pose output: its points
    # are drawn on the body (pivots) and the upright (ball joint), and a coilover seat on it is placed by
    # the arm's pose fitted to those three points
    "lca_front": ("body", "lca_{c}"),
    "lca_rear": ("body", "lca_{c}"),
    "lca_outer": ("lca_{c}", "upright_{c}"),
    "uca_front": ("body",),
    "uca_rear": ("body",),
    "uca_outer": ("upright_{c}",),
    "spring_upper": ("body",),
    "tierod_inner": ("rack",),
    "tierod_outer": ("upright_{c}",),
    "wheel_center": ("upright_{c}",),
    "arb_pivot": ("body", "arb_half_{c}"),
    "arb_arm_end": ("arb_half_{c}",),
    "droplink_upper": ("lca_{c}",),
}
_REAR_POINTS = {
    "pivot": ("body", "trailing_arm_{c}"),
    "spring_upper": ("body",),
    "spring_lower": ("trailing_arm_{c}",),
    "wheel_center": ("trailing_arm_{c}",),
}
_MULTILINK_LINKS = ("lower_front", "lower_rear", "upper_front", "upper_rear", "toe_link")
"""The multi-link rear's links (``rear.template`` = ``MultiLink``): each drawn from its body point to its
upright point (``rear.multilink.hardpoints.<link>_body``, ``_upright``); the links have no pose outputs, so
a seat on one (the spring's, the drop link's) moves with the link's turn about its body point (the least
rotation from its design direction to its current one), or with an A-arm's pose fitted to its three points."""
_SOLID_AXLE_POINTS = {  # rear.template = SolidAxle: the axle's pose is both rear carriers' (geometry_outputs.c);
    # a path with a dot is under rear., the rest under rear.hardpoints.; the links have no pose outputs (drawn
    # from the body's point to the axle's, their bushings' deflections not drawn), nor the bar's halves
    "spring_upper": ("body",),
    "spring_lower": ("trailing_arm_{c}",),
    "wheel_center": ("trailing_arm_{c}",),
    "solid_axle.lower_link_body": ("body",),
    "solid_axle.lower_link_axle": ("trailing_arm_{c}",),
    "solid_axle.upper_link_body": ("body",),
    "solid_axle.upper_link_axle": ("trailing_arm_{c}",),
    "solid_axle.arb_pivot": ("body",),
    "solid_axle.droplink_axle": ("trailing_arm_{c}",),
}
_CORNERS = {"FL": ("front", 1), "FR": ("front", -1), "RL": ("rear", 1), "RR": ("rear", -1)}
_CARRIER = {"FL": "upright_FL", "FR": "upright_FR", "RL": "trailing_arm_RL", "RR": "trailing_arm_RR"}
"""The wheel carrier's pose channels per corner: the rear's are named for the twist beam's trailing arms and
carry the multi-link's upright."""

_TWIST_BEAM_SHARE = 0.4
"""Where the picture's twist-beam cross member joins each arm when the file gives no shear centre: this
share of the way from the pivot to the wheel centre."""

_WHEEL_SEGMENTS = 48


class ViewError(KcrigError, ValueError):
    """A picture that cannot be drawn from what it was given: ``what`` was expected, ``got`` found."""

    def __init__(self, what: str, expected: str, got: str) -> None:
        self.what, self.expected, self.got = what, expected, got
        super().__init__(f"{what}: expected {expected}, got {got}")

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        return (type(self), (self.what, self.expected, self.got))


def rotation_matrix(theta: Sequence[float]) -> np.ndarray:
    """The rotation matrix of a rotation vector (rad): Rodrigues' formula."""
    theta = np.asarray(theta, dtype=np.float64)
    angle = float(np.linalg.norm(theta))
    if angle < 1e-300:
        return np.eye(3)
    k = theta / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


def pose_channel(body: str, coordinate: str) -> str:
    """The FMU variable of a pose channel: ``pose.upright_FL.rx``."""
    return f"pose.{body}.{coordinate}"


def sample_at(result: KCResult, sample: int | None = None, time: float | None = None) -> int:
    """The sample to draw: ``sample`` (negative counts from the end), the one nearest ``time`` (s), or
    by default the set-up sample (the first when the run never locked its axes)."""
    n = len(result)
    if sample is not None and time is not None:
        raise ViewError("sample", "a sample or a time, not both", f"sample {sample} and time {time} s")
    if time is not None:
        t = result.time
        if not (math.isfinite(time) and t[0] - 1e-9 <= time <= t[-1] + 1e-9):
            raise ViewError("time", f"a time within the result, {t[0]:g} to {t[-1]:g} s", f"{time:g} s")
        return int(np.argmin(np.abs(t - time)))
    if sample is None:
        setup = result.metadata.get("setup_sample")
        return int(setup) if setup is not None else 0
    if not -n <= sample < n:
        raise ViewError("sample", f"a sample number from 0 to {n - 1} (or -1 for the last)", str(sample))
    return sample % n


def _vec(data: Mapping[str, Any], key: str) -> np.ndarray:
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise ViewError("vehicle data of the result", f"key {key!r}", "no such key")
        node = node[part]
    value = np.asarray(node, dtype=np.float64)
    if value.shape not in ((), (3,)) or not np.all(np.isfinite(value)):
        raise ViewError("vehicle data of the result", f"key {key!r}: a number or 3 numbers", repr(node))
    return value


def _number(data: Mapping[str, Any], key: str, default: float | None = None) -> float:
    try:
        return float(_vec(data, key))
    except ViewError:
        if default is None:
            raise
        return default


@dataclass(frozen=True)
class Part:
    """One thing drawn: a polyline (``points``, n x 3, ground axes, mm) of a kind (``link``, ``spring``,
    ``wheel``, ``body``, ``table``, ``pad``, ``strut``, ``bar``; ``bushing``: one point, drawn as a marker)
    with a name."""

    kind: str
    name: str
    points: np.ndarray


@dataclass(frozen=True)
class CarGeometry:
    """The car on the rig at one sample of a result.

    ``hardpoints`` maps ``"<corner>.<hardpoint>@<body>"`` (e.g. ``"FL.lca_outer@lca_FL"``: the ball joint
    as the arm carries it) to its position in vehicle axes (mm); ``design`` the same names to where the
    vehicle file puts them, in the vehicle axes of the design position (the design frame moved to the
    ground-axes origin at set-up). ``to_ground`` maps vehicle axes to ground axes (R, o: x_g = R x_v + o).
    """

    sample: int
    time: float
    hardpoints: Mapping[str, np.ndarray]
    design: Mapping[str, np.ndarray]
    to_ground: tuple[np.ndarray, np.ndarray]
    parts: tuple[Part, ...] = field(repr=False)
    wheel_centres: Mapping[str, np.ndarray] = field(repr=False, default_factory=dict)

    def ground(self, name: str) -> np.ndarray:
        """A hardpoint in ground axes (mm)."""
        R, o = self.to_ground
        return R @ self.hardpoints[name] + o


class _Poses:
    """The pose channels of a result, read once: each body's (R, t) at a sample."""

    def __init__(self, result: KCResult) -> None:
        missing = [b for b in ("vehicle_axes", *BODIES) if pose_channel(b, "x") not in _channel_names(result)]
        if missing:
            raise ViewError(
                "result", "the geometry channels (run with geometry=True, or 'kcrig run --geometry')",
                f"none for {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}")
        self._columns = {
            b: np.column_stack([result.get_channel(pose_channel(b, c)) for c in ("x", "y", "z", "rx", "ry", "rz")])
            for b in ("vehicle_axes", *BODIES)
        }

    def at(self, body: str, k: int) -> tuple[np.ndarray, np.ndarray]:
        row = self._columns[body][k]
        return rotation_matrix(np.radians(row[3:])), row[:3].copy()


def _front_kind(data: Mapping[str, Any]) -> str:
    """What the front is drawn as: ``double_wishbone``, ``two_link`` (a MacPherson on two lower links,
    ``front.lower_arm``) or ``macpherson``."""
    front = data.get("front") if isinstance(data, Mapping) else None
    if not isinstance(front, Mapping):
        return "macpherson"
    if front.get("template") == "DoubleWishbone":
        return "double_wishbone"
    return "two_link" if front.get("lower_arm") == "two_link" else "macpherson"


def _shear_centre(data: Mapping[str, Any], pivot: np.ndarray) -> np.ndarray | None:
    """Where the twist beam crosses an arm: at the beam's shear centre (``rear.twist_beam.shear_centre_*``),
    in line with the arm's pivot across the car; None for a file without it."""
    beam = data.get("rear", {}).get("twist_beam", {}) if isinstance(data, Mapping) else {}
    x, z = beam.get("shear_centre_x_mm"), beam.get("shear_centre_z_mm")
    if not (isinstance(x, int | float) and isinstance(z, int | float)):
        return None
    return np.array([float(x), pivot[1], float(z)])


def _fitted_pose(design: np.ndarray, now: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) taking the design points (n x 3) nearest to where they are now (Kabsch)."""
    a, b = design.mean(axis=0), now.mean(axis=0)
    u, _, vt = np.linalg.svd((design - a).T @ (now - b))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return R, b - R @ a


def _channel_names(result: KCResult) -> set[str]:
    return {ch.fmu_variable for ch in result.channels}


def car_geometry(result: KCResult, sample: int | None = None, exaggerate: float = 1.0,
                 reference: int | None = None) -> CarGeometry:
    """The car on the rig at ``sample`` of ``result`` (default: its set-up sample, see :func:`sample_at`).

    ``exaggerate`` scales every motion from the ``reference`` sample (default: the set-up sample) in the
    drawn parts (``parts``): a point drawn at ``x_ref + exaggerate * (x - x_ref)``, ground axes;
    ``hardpoints`` and ``to_ground`` are always the true ones.
    """
    if not (math.isfinite(exaggerate) and exaggerate > 0.0):
        raise ViewError("exaggeration factor", "a finite number > 0", repr(exaggerate))
    k = sample_at(result, sample)
    ref = sample_at(result, reference)
    data = result.vehicle_data
    if data is None:
        raise ViewError("result", "the vehicle data of its run (metadata 'vehicle_data')", "none")
    poses = _Poses(result)
    now = _Scene(data, poses, k)
    parts = now.parts()
    if exaggerate != 1.0 and ref != k:
        base = _Scene(data, poses, ref).parts()
        parts = tuple(Part(p.kind, p.name, b.points + exaggerate * (p.points - b.points)) for p, b in zip(parts, base))
    return CarGeometry(
        sample=k, time=float(result.time[k]), hardpoints=now.points, design=now.design_points(),
        to_ground=now.to_ground, parts=parts, wheel_centres={c: now.points[f"{c}.wheel_center@{_CARRIER[c]}"]
                                                             for c in _CORNERS})


class _Scene:
    """The hardpoints and parts at one sample."""

    def __init__(self, data: Mapping[str, Any], poses: _Poses, k: int) -> None:
        self.data = data
        self.poses = {b: poses.at(b, k) for b in BODIES}
        Rg, og = poses.at("vehicle_axes", k)
        self.to_ground = (Rg, og)
        # the ground-axes origin at set-up in the design frame: where the design frame's points sit in
        # vehicle axes at the design position (vehicle axes at set-up = ground axes)
        self.points: dict[str, np.ndarray] = {}
        self.local: dict[str, np.ndarray] = {}
        self.front = _front_kind(data)
        front_points = {"two_link": _TWO_LINK_POINTS, "double_wishbone": _DOUBLE_WISHBONE_POINTS}.get(
            self.front, _FRONT_POINTS)
        rear = data.get("rear") if isinstance(data.get("rear"), Mapping) else {}
        self.rear = {"MultiLink": "multilink", "SolidAxle": "solid_axle"}.get(rear.get("template"), "twist_beam")
        self.solid_axle = self.rear == "solid_axle"
        rear_points = _SOLID_AXLE_POINTS if self.solid_axle else _REAR_POINTS
        for corner, (axle, side) in _CORNERS.items():
            if axle == "rear" and self.rear == "multilink":
                self._multilink_points(data, corner, side)
                continue
            table = front_points if axle == "front" else rear_points
            for path, bodies in table.items():
                name = path.rsplit(".", 1)[-1]
                x = _vec(data, f"{axle}.{path}" if "." in path else f"{axle}.hardpoints.{path}") * np.array([1.0, side, 1.0])
                for body in bodies:
                    b = body.format(c=corner)
                    key = f"{corner}.{name}@{b}"
                    self.local[key] = x
                    self.points[key] = self._move(b, x)
            if axle == "front" and self.front == "double_wishbone":
                self._coilover_seat(data, corner, side)

    def _coilover_seat(self, data: Mapping[str, Any], c: str, side: int) -> None:
        """The double wishbone's lower coilover seat, on the arm ``front.coilover_arm`` names."""
        x = _vec(data, "front.hardpoints.spring_lower") * np.array([1.0, side, 1.0])
        arm = data["front"].get("coilover_arm", "lower_arm")
        if arm == "upper_arm":  # no pose output: the arm's pose from its three points
            names = (f"{c}.uca_front@body", f"{c}.uca_rear@body", f"{c}.uca_outer@upright_{c}")
            R, t = _fitted_pose(np.array([self.local[n] for n in names]), np.array([self.points[n] for n in names]))
            key = f"{c}.spring_lower@uca_{c}"
            self.points[key] = R @ x + t
        else:
            key = f"{c}.spring_lower@lca_{c}"
            self.points[key] = self._move(f"lca_{c}", x)
        self.local[key] = x

    def _put(self, key: str, x: np.ndarray, now: np.ndarray) -> None:
        self.local[key], self.points[key] = x, now

    def _multilink_points(self, data: Mapping[str, Any], c: str, side: int) -> None:
        """The multi-link corner's points: each link's ends on the body and the upright, the wheel centre, the
        spring's seats and the drop link's lower joint on the parts that carry them."""
        up, mirror = _CARRIER[c], np.array([1.0, side, 1.0])
        hp = "rear.multilink.hardpoints."
        for k in _MULTILINK_LINKS:
            b, u = _vec(data, f"{hp}{k}_body") * mirror, _vec(data, f"{hp}{k}_upright") * mirror
            self._put(f"{c}.{k}_body@body", b, self._move("body", b))
            self._put(f"{c}.{k}_upright@{up}", u, self._move(up, u))
        for name in ("wheel_center", "spring_lower"):
            x = _vec(data, f"rear.hardpoints.{name}") * mirror
            self._put(f"{c}.{name}@{up}", x, self._move(up, x))
        x = _vec(data, "rear.hardpoints.spring_upper") * mirror
        self._put(f"{c}.spring_upper@body", x, self._move("body", x))
        for name in ("arb_pivot", "arb_arm_end"):  # the rear bar halves have no pose outputs: drawn on the body
            x = _vec(data, f"{hp}{name}") * mirror
            self._put(f"{c}.{name}@body", x, self._move("body", x))
        x = _vec(data, f"{hp}droplink_lower") * mirror
        self._put(f"{c}.droplink_lower@{up}", x, self._move(up, x))
        ml = data["rear"].get("multilink", {})
        for seat, on in (("spring_lower", ml.get("spring_on", "lower_front")),
                         ("droplink_lower", ml.get("droplink_on", "lower_front"))):
            if on in _MULTILINK_LINKS:
                key = f"{c}.{seat}@{up}"
                self.points[key] = self._on_link(c, on, self.local[key])

    def _on_link(self, c: str, link: str, x: np.ndarray) -> np.ndarray:
        """Where a design point x carried by ``link`` of corner c is now."""
        up = _CARRIER[c]
        shared = [k for k in _MULTILINK_LINKS if k != link
                  and np.linalg.norm(self.local[f"{c}.{k}_upright@{up}"] - self.local[f"{c}.{link}_upright@{up}"]) < 1.0]
        names = [f"{c}.{link}_body@body", f"{c}.{link}_upright@{up}"] + [f"{c}.{k}_body@body" for k in shared]
        design = np.array([self.local[n] for n in names])
        now = np.array([self.points[n] for n in names])
        if shared:  # an A-arm: its pose from its three points
            R, t = _fitted_pose(design, now)
            return R @ x + t
        a, b = design[1] - design[0], now[1] - now[0]
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        axis, cos = np.cross(a, b), float(np.dot(a, b))
        sin = float(np.linalg.norm(axis))
        R = np.eye(3)
        if sin > 1e-15:
            n = axis / sin
            K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
            R = np.eye(3) + sin * K + (1.0 - cos) * K @ K
        return now[0] + R @ (x - design[0])

    def _move(self, body: str, x: np.ndarray) -> np.ndarray:
        """Design point(s) x (3 or n x 3) of ``body`` in vehicle axes."""
        R, t = self.poses[body]
        return x @ R.T + t

    def _ground(self, x_v: np.ndarray) -> np.ndarray:
        R, o = self.to_ground
        return x_v @ R.T + o

    def design_points(self) -> dict[str, np.ndarray]:
        """The hardpoints where the vehicle file puts them, in vehicle axes of the design position: the
        design frame shifted by the ground-axes origin (the centre of the design contact points, which
        sit below the wheel centres)."""
        shift = self.design_origin()
        return {key: x - shift for key, x in self.local.items()}

    def design_origin(self) -> np.ndarray:
        """The ground-axes origin of the design position in the design frame: the mean of the design
        wheel centres, on the pad plane."""
        wc = [self.local[f"{c}.wheel_center@{_CARRIER[c]}"] for c in _CORNERS]
        mean = np.mean(wc, axis=0)
        return np.array([mean[0], mean[1], 0.0])

    # -------------------------------------------------------------------------------------- parts
    def parts(self) -> tuple[Part, ...]:
        out: list[Part] = []
        P = self.points

        def line(kind: str, name: str, *keys: str) -> None:
            out.append(Part(kind, name, self._ground(np.array([P[k] for k in keys]))))

        for c in ("FL", "FR"):
            lca, up, arb = f"lca_{c}", f"upright_{c}", f"arb_half_{c}"
            if self.front == "double_wishbone":
                line("link", f"{c} LCA", f"{c}.lca_front@{lca}", f"{c}.lca_outer@{lca}", f"{c}.lca_rear@{lca}")
                line("link", f"{c} UCA", f"{c}.uca_front@body", f"{c}.uca_outer@{up}", f"{c}.uca_rear@body")
                line("link", f"{c} upright", f"{c}.lca_outer@{up}", f"{c}.wheel_center@{up}", f"{c}.uca_outer@{up}",
                     f"{c}.tierod_outer@{up}", f"{c}.lca_outer@{up}")
                line("link", f"{c} tie rod", f"{c}.tierod_inner@rack", f"{c}.tierod_outer@{up}")
                line("link", f"{c} drop link", f"{c}.arb_arm_end@{arb}", f"{c}.droplink_upper@{lca}")
                line("bar", f"{c} anti-roll bar arm", f"{c}.arb_pivot@{arb}", f"{c}.arb_arm_end@{arb}")
                seat = next(k for k in P if k.startswith(f"{c}.spring_lower@"))
                line("strut", f"{c} damper", seat, f"{c}.spring_upper@body")
                out.append(Part("spring", f"{c} spring", self._ground(_coil(P[f"{c}.spring_upper@body"], P[seat], 60.0))))
                for name in ("lca_front", "lca_rear", "uca_front", "uca_rear", "arb_pivot", "spring_upper"):
                    out.append(Part("bushing", f"{c} {name} bushing", self._ground(P[f"{c}.{name}@body"][None, :])))
                continue
            if self.front == "two_link":
                line("link", f"{c} front lower link", f"{c}.lca_front@body", f"{c}.front_link_outer@{up}")
                line("link", f"{c} rear lower link", f"{c}.lca_rear@body", f"{c}.rear_link_outer@{up}")
                line("link", f"{c} upright", f"{c}.front_link_outer@{up}", f"{c}.wheel_center@{up}",
                     f"{c}.strut_lower@{up}", f"{c}.tierod_outer@{up}", f"{c}.rear_link_outer@{up}",
                     f"{c}.front_link_outer@{up}")
            else:
                line("link", f"{c} LCA", f"{c}.lca_front@{lca}", f"{c}.lca_outer@{lca}", f"{c}.lca_rear@{lca}")
                line("link", f"{c} upright", f"{c}.lca_outer@{up}", f"{c}.wheel_center@{up}", f"{c}.strut_lower@{up}",
                     f"{c}.tierod_outer@{up}", f"{c}.lca_outer@{up}")
            line("link", f"{c} tie rod", f"{c}.tierod_inner@rack", f"{c}.tierod_outer@{up}")
            line("link", f"{c} drop link", f"{c}.arb_arm_end@{arb}", f"{c}.droplink_upper@{up}")
            line("bar", f"{c} anti-roll bar arm", f"{c}.arb_pivot@{arb}", f"{c}.arb_arm_end@{arb}")
            line("strut", f"{c} strut", f"{c}.strut_lower@{up}", f"{c}.strut_top@body")
            out.append(Part("spring", f"{c} spring", self._ground(_coil(P[f"{c}.strut_top@body"],
                                                                        P[f"{c}.spring_lower_seat@{up}"], 70.0))))
            for name in ("lca_front", "lca_rear", "arb_pivot", "strut_top"):
                out.append(Part("bushing", f"{c} {name} bushing", self._ground(P[f"{c}.{name}@body"][None, :])))
        line("bar", "anti-roll bar", "FL.arb_pivot@arb_half_FL", "FR.arb_pivot@arb_half_FR")
        line("link", "steering rack", "FL.tierod_inner@rack", "FR.tierod_inner@rack")
        if self.rear == "multilink":
            out += self._multilink_parts()
        else:
            (self._solid_axle if self.solid_axle else self._twist_beam)(out, line)
        for c, (axle, side) in _CORNERS.items():
            out.append(Part("wheel", f"{c} wheel", self._ground(self._wheel(c, axle, side))))
        out += self._body_and_table()
        return tuple(out)

    def _solid_axle(self, out: list[Part], line: Any) -> None:
        """The axle tube between the wheel centres, the four links, the springs, the Panhard rod (its ends as
        placed in the file, the body's and the axle's) or the Watt's linkage, and the bar across the body,
        onto ``out``."""
        P, ax = self.points, "trailing_arm_{c}"
        line("bar", "rear axle", "RL.wheel_center@trailing_arm_RL", "RR.wheel_center@trailing_arm_RR")
        for c in ("RL", "RR"):
            a = ax.format(c=c)
            line("link", f"{c} lower link", f"{c}.lower_link_body@body", f"{c}.lower_link_axle@{a}")
            line("link", f"{c} upper link", f"{c}.upper_link_body@body", f"{c}.upper_link_axle@{a}")
            out.append(Part("spring", f"{c} spring", self._ground(_coil(P[f"{c}.spring_upper@body"],
                                                                        P[f"{c}.spring_lower@{a}"], 60.0))))
            for name in ("lower_link_body", "upper_link_body"):
                out.append(Part("bushing", f"{c} {name} bushing", self._ground(P[f"{c}.{name}@body"][None, :])))
        line("bar", "rear anti-roll bar", "RL.arb_pivot@body", "RR.arb_pivot@body")
        sa = self.data["rear"]["solid_axle"]
        if sa.get("lateral") == "Panhard":
            ends = np.array([self._move("body", _vec(self.data, "rear.solid_axle.panhard_body")),
                             self._move("trailing_arm_RL", _vec(self.data, "rear.solid_axle.panhard_axle"))])
            out.append(Part("link", "Panhard rod", self._ground(ends)))
        elif sa.get("lateral") == "Watt":
            out += self._watt_parts()

    def _watt_parts(self) -> list[Part]:
        """The Watt's linkage: its crank on the axle and the two rods to the body. The crank's turn on the
        axle has no channel; it is the one that gives the upper rod its file length (closed form), which the
        lower rod then meets within its bushings' give."""
        key = "rear.solid_axle.watt_{}"
        pivot = _vec(self.data, key.format("pivot"))
        crank = {e: _vec(self.data, key.format(f"{e}_crank")) - pivot for e in ("upper", "lower")}
        body = {e: self._move("body", _vec(self.data, key.format(f"{e}_body"))) for e in ("upper", "lower")}
        R, _ = self.poses["trailing_arm_RL"]
        at = self._move("trailing_arm_RL", pivot)
        ex = np.array([1.0, 0.0, 0.0])

        def end(c: np.ndarray, phi: float) -> np.ndarray:
            # c turned by phi about the crank's axis (x on the axle): Rodrigues, then the axle's pose
            par = ex * c[0]
            return at + R @ (par + math.cos(phi) * (c - par) + math.sin(phi) * np.cross(ex, c))

        c, b = crank["upper"], body["upper"]
        length = np.linalg.norm(_vec(self.data, key.format("upper_crank")) - _vec(self.data, key.format("upper_body")))
        par = ex * c[0]
        a, p, q = at + R @ par - b, R @ (c - par), R @ np.cross(ex, c)
        A, B, D = 2.0 * a @ p, 2.0 * a @ q, length**2 - a @ a - p @ p
        base, spread = math.atan2(B, A), math.acos(max(-1.0, min(1.0, D / math.hypot(A, B))))
        phi = min((base - spread, base + spread), key=lambda x: abs(math.remainder(x, 2.0 * math.pi)))
        ends = {e: end(crank[e], phi) for e in ("upper", "lower")}
        return [Part("link", "Watt's crank", self._ground(np.array([ends["upper"], at, ends["lower"]]))),
                *(Part("link", f"Watt's {e} rod", self._ground(np.array([body[e], ends[e]]))) for e in ("upper", "lower"))]

    def _twist_beam(self, out: list[Part], line: Any) -> None:
        """The trailing arms, their springs and pivot bushings, and the beam between them, onto ``out``."""
        P = self.points
        for c in ("RL", "RR"):
            arm = f"trailing_arm_{c}"
            line("link", f"{c} trailing arm", f"{c}.pivot@{arm}", f"{c}.spring_lower@{arm}", f"{c}.wheel_center@{arm}",
                 f"{c}.pivot@{arm}")
            out.append(Part("spring", f"{c} spring", self._ground(_coil(P[f"{c}.spring_upper@body"],
                                                                        P[f"{c}.spring_lower@{arm}"], 60.0))))
            out.append(Part("bushing", f"{c} pivot bushing", self._ground(P[f"{c}.pivot@body"][None, :])))
        beam = []
        for c in ("RL", "RR"):
            piv, wc = self.local[f"{c}.pivot@trailing_arm_{c}"], self.local[f"{c}.wheel_center@trailing_arm_{c}"]
            centre = _shear_centre(self.data, piv)
            beam.append(self._move(f"trailing_arm_{c}", piv + _TWIST_BEAM_SHARE * (wc - piv) if centre is None
                                   else centre))
        out.append(Part("bar", "twist beam", self._ground(np.array(beam))))

    def _multilink_parts(self) -> list[Part]:
        out: list[Part] = []
        P = self.points
        for c in ("RL", "RR"):
            up = _CARRIER[c]
            for k in _MULTILINK_LINKS:
                name = k.replace("_", " ")
                out.append(Part("link", f"{c} {name}{'' if k == 'toe_link' else ' link'}",
                                self._ground(np.array([P[f"{c}.{k}_body@body"], P[f"{c}.{k}_upright@{up}"]]))))
                out.append(Part("bushing", f"{c} {k} bushing", self._ground(P[f"{c}.{k}_body@body"][None, :])))
            ring = [P[f"{c}.{k}_upright@{up}"] for k in _MULTILINK_LINKS] + [P[f"{c}.wheel_center@{up}"]]
            out.append(Part("link", f"{c} upright", self._ground(np.array(ring + ring[:1]))))
            out.append(Part("spring", f"{c} spring", self._ground(_coil(P[f"{c}.spring_upper@body"],
                                                                        P[f"{c}.spring_lower@{up}"], 60.0))))
            out.append(Part("link", f"{c} drop link", self._ground(np.array([P[f"{c}.arb_arm_end@body"],
                                                                             P[f"{c}.droplink_lower@{up}"]]))))
            out.append(Part("bar", f"{c} anti-roll bar arm", self._ground(np.array([P[f"{c}.arb_pivot@body"],
                                                                                    P[f"{c}.arb_arm_end@body"]]))))
        out.append(Part("bar", "rear anti-roll bar", self._ground(np.array([P["RL.arb_pivot@body"],
                                                                            P["RR.arb_pivot@body"]]))))
        return out

    def _wheel(self, corner: str, axle: str, side: int) -> np.ndarray:
        """The tyre's outline: a circle of the unloaded radius about the wheel centre, normal to the axle
        (the vehicle file's toe and camber, turned with the carrier)."""
        toe = math.radians(_number(self.data, f"{axle}.wheel.toe_deg", 0.0))
        camber = math.radians(_number(self.data, f"{axle}.wheel.camber_deg", 0.0))
        radius = _number(self.data, f"{axle}.tyre.unloaded_radius_mm")
        a0 = np.array([math.sin(toe) * math.cos(camber), side * math.cos(toe) * math.cos(camber), -math.sin(camber)])
        R, _ = self.poses[_CARRIER[corner]]
        return _ring(self.points[f"{corner}.wheel_center@{_CARRIER[corner]}"], radius, R @ a0)

    def _body_and_table(self) -> list[Part]:
        """The body as a box outline around the suspension's body points, the table under it (both
        carried by the body) and the four pads on the pad plane under the wheels (ground axes)."""
        body_pts = np.array([x for key, x in self.local.items() if key.endswith("@body")])
        wc_f = self.local["FL.wheel_center@upright_FL"]
        wc_r = self.local["RL.wheel_center@trailing_arm_RL"]
        radius = _number(self.data, "front.tyre.unloaded_radius_mm")
        x0, x1 = wc_r[0] - 1.8 * radius, wc_f[0] + 2.2 * radius
        half = max(wc_f[1], wc_r[1]) - 0.3 * radius
        z0, z1 = float(body_pts[:, 2].min()) + 40.0, float(body_pts[:, 2].max()) + 0.8 * radius
        corners = np.array([[x, y, z] for z in (z0, z1) for x, y in ((x0, -half), (x1, -half), (x1, half), (x0, half))])
        edges = [[0, 1, 2, 3, 0], [4, 5, 6, 7, 4], [0, 4], [1, 5], [2, 6], [3, 7]]
        out = [Part("body", f"body {i}", self._ground(self._move("body", corners[e]))) for i, e in enumerate(edges)]
        xc = 0.5 * (wc_f[0] + wc_r[0])
        tx, ty, tz = 0.25 * (wc_f[0] - wc_r[0]), 0.6 * half, z0 - 30.0
        plate = np.array([[xc - tx, -ty, tz], [xc + tx, -ty, tz], [xc + tx, ty, tz], [xc - tx, ty, tz], [xc - tx, -ty, tz]])
        top = self._ground(self._move("body", plate))
        out.append(Part("table", "table", top))
        centre = top[:4].mean(axis=0)
        out.append(Part("table", "table column", np.array([centre, [centre[0], centre[1], 0.0]])))
        for c, (axle, _) in _CORNERS.items():
            wc = self._ground(self.points[f"{c}.wheel_center@{_CARRIER[c]}"][None, :])[0]
            r = _number(self.data, f"{axle}.tyre.unloaded_radius_mm")
            px, py = 0.8 * r, 0.5 * r
            out.append(Part("pad", f"{c} pad", np.array([[wc[0] - px, wc[1] - py, 0.0], [wc[0] + px, wc[1] - py, 0.0],
                                                         [wc[0] + px, wc[1] + py, 0.0], [wc[0] - px, wc[1] + py, 0.0],
                                                         [wc[0] - px, wc[1] - py, 0.0]])))
        return out


def _ring(centre: np.ndarray, radius: float, normal: np.ndarray) -> np.ndarray:
    """A closed circle (n x 3) of ``radius`` about ``centre`` normal to ``normal``."""
    n = normal / np.linalg.norm(normal)
    u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    phi = np.linspace(0.0, 2.0 * math.pi, _WHEEL_SEGMENTS + 1)
    return centre + radius * (np.outer(np.cos(phi), u) + np.outer(np.sin(phi), w))


def _coil(a: np.ndarray, b: np.ndarray, radius: float, turns: int = 6) -> np.ndarray:
    """A coil spring's helix from seat a to seat b."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    n = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    s = np.linspace(0.0, 1.0, 16 * turns + 1)
    phi = 2.0 * math.pi * turns * s
    return a + np.outer(s, axis) + radius * (np.outer(np.cos(phi), u) + np.outer(np.sin(phi), w))
