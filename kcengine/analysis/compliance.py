"""The compliance matrix of an axle, as in Adams/Car: small loads at both wheels, one at a time.

From the set-up state (the rig's cached settle) each load is applied in turn, +amplitude and
-amplitude, held until the bushing damping has died out, and the responses are differenced:
``C[response i, load j] = (r_i(+a_j) - r_i(-a_j)) / (2 a_j)``, a central difference, so the
matrix is the tangent compliance at set-up.

- ``at="wheel centre"``: hub-clamp loads Fx, Fy, Fz, Mx, My, Mz at each wheel centre; responses the
  wheel-centre displacements x, y, z and the wheel rotations about x, y, z (vehicle axes) of both
  wheels: a square 12 x 12 matrix. For a linear elastic suspension it is symmetric (Maxwell-Betti),
  which :attr:`ComplianceMatrix.asymmetry` measures. The pads stay force-controlled at zero in x, y
  and yaw (the rig's default), so the tyres carry the vertical load and their lean moment, and the
  power assist (an actuator, not an elastic element) is off.
- ``at="contact patch"``: pad loads Fx, Fy, Mz at each contact patch (the pads force-controlled, as
  the compliance tests 1.x-3.x load them; brakes on); responses as above plus toe and camber: the
  matrix behind the lateral, braking and aligning-torque compliance metrics.

Units: mm or deg per kN or per kN.m (the rig's report units). :meth:`ComplianceMatrix.derived` gives
the Adams-style combinations per wheel, e.g. lateral-force steer in phase = C(toe, Fy left) +
C(toe, Fy right).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import KcrigError
from ..plan.schedule import Schedule, Segment
from ..plan.standard import setup_segments
from ..run.rig import VirtualKCTestRig

__all__ = ["ComplianceMatrix", "compliance_matrix"]

AXLE_CORNERS = {"F": ("FL", "FR"), "R": ("RL", "RR")}
WHEEL_CENTRE_LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
CONTACT_PATCH_LOADS = ("Fx", "Fy", "Mz")
DISPLACEMENTS = (("x", "wheel centre x", "mm"), ("y", "wheel centre y", "mm"), ("z", "wheel centre z", "mm"),
                 ("rx", "rotation x", "deg"), ("ry", "rotation y", "deg"), ("rz", "rotation z", "deg"))
ANGLES = (("toe", "toe", "deg"), ("camber", "camber", "deg"))


@dataclass(frozen=True)
class ComplianceMatrix:
    """A compliance matrix: ``matrix`` (rows: (corner, response), columns: (corner, load)), per kN or
    kN.m; ``units`` the unit of each entry in the same layout; ``at`` where the loads act."""

    matrix: pd.DataFrame
    units: pd.DataFrame
    at: str
    axle: str

    @property
    def asymmetry(self) -> float:
        """max |C - C^T| / max |C| over the square displacement block (wheel-centre loads only; in
        SI the conjugate pairs are m/N and rad/N.m, so the comparison is made in SI)."""
        if self.at != "wheel centre":
            raise KcrigError("asymmetry: only the wheel-centre matrix pairs each load with its displacement")
        c = self.si()
        return float(np.abs(c - c.T).max() / np.abs(c).max())

    def si(self) -> np.ndarray:
        """The wheel-centre displacement block in SI (m/N, m/(N.m), rad/N, rad/(N.m))."""
        rows = [(c, r) for c in AXLE_CORNERS[self.axle] for r, _, _ in DISPLACEMENTS]
        values = self.matrix.loc[rows].to_numpy(dtype=float)
        row_scale = np.array([1e-3 if u == "mm" else np.pi / 180.0 for _, _, u in DISPLACEMENTS] * 2)
        return values * row_scale[:, None] * 1e-3  # per kN -> per N

    def derived(self) -> pd.DataFrame:
        """Adams-style combinations per wheel of the axle: for each load the in-phase (both wheels
        loaded alike) and anti-phase (left +, right -) response of toe and camber (contact-patch
        matrix) or of the rotation about z and x (wheel-centre matrix): in phase = C(r, load left) +
        C(r, load right), anti phase = C(r, load left) - C(r, load right)."""
        left, right = AXLE_CORNERS[self.axle]
        responses = ("toe", "camber") if self.at == "contact patch" else ("rz", "rx")
        loads = CONTACT_PATCH_LOADS if self.at == "contact patch" else WHEEL_CENTRE_LOADS
        rows = []
        for c in (left, right):
            for r in responses:
                for load in loads:
                    a, b = self.matrix.loc[(c, r), (left, load)], self.matrix.loc[(c, r), (right, load)]
                    unit = self.units.loc[(c, r), (left, load)]
                    rows.append({"corner": c, "response": r, "load": load, "in phase": a + b,
                                 "anti phase": a - b, "unit": unit})
        return pd.DataFrame(rows)


def _difference(plus: np.ndarray, minus: np.ndarray, responses: tuple, n_corners: int) -> np.ndarray:
    """plus - minus per response, but the wheel rotations as the rotation from the one state to the other.

    The rotation channels are log maps from the set-up pose (R = exp(rot) R_setup). Once other inputs
    have moved the wheels from set-up, the difference of two log maps is not the rotation between the
    states (it is off by the SO(3) Jacobian at the base pose, a first-order error that breaks the
    matrix's symmetry); log(exp(rot+) exp(rot-)^T) is, and it is what a hub moment does work on."""
    out = plus - minus
    per = len(responses)
    names = [r for r, _, _ in responses]
    i = names.index("rx")
    for k in range(n_corners):
        s = slice(k * per + i, k * per + i + 3)
        relative = rotation_matrix(np.radians(plus[s])) @ rotation_matrix(np.radians(minus[s])).T
        out[s] = np.degrees(rotation_vector(relative))
    return out


def rotation_matrix(rotvec: np.ndarray) -> np.ndarray:
    """The rotation matrix exp([v]x) of a rotation vector (rad), by Rodrigues' formula; the series
    of its coefficients near zero, where sin(t)/t and (1 - cos t)/t^2 lose their digits."""
    v = np.asarray(rotvec, dtype=float)
    t2 = float(v @ v)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    if t2 < 1e-8:
        a, b = 1.0 - t2 / 6.0 + t2 * t2 / 120.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    else:
        t = np.sqrt(t2)
        a, b = np.sin(t) / t, (1.0 - np.cos(t)) / t2
    return np.eye(3) + a * k + b * (k @ k)


def rotation_vector(matrix: np.ndarray) -> np.ndarray:
    """The rotation vector (rad, angle in [0, pi]) of a rotation matrix: its unit quaternion by
    Shepperd's method (from the largest of the trace and the diagonal, stable at any angle), then
    angle 2 atan2(|q_v|, q_w) about q_v."""
    r = np.asarray(matrix, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2], trace]))
    if i == 3:
        w = np.sqrt(1.0 + trace) / 2.0
        q = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (4.0 * w)
    else:
        j, k = (i + 1) % 3, (i + 2) % 3
        q = np.empty(3)
        q[i] = np.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 0.0)) / 2.0
        q[j] = (r[j, i] + r[i, j]) / (4.0 * q[i])
        q[k] = (r[k, i] + r[i, k]) / (4.0 * q[i])
        w = (r[k, j] - r[j, k]) / (4.0 * q[i])
    if w < 0.0:  # the same rotation; w >= 0 gives the angle in [0, pi]
        w, q = -w, -q
    n = float(np.linalg.norm(q))
    if n < 1e-12:
        return 2.0 * q / w  # angle 2 atan(n / w) ~ 2 n / w: the series, as n / n is lost
    return 2.0 * np.arctan2(n, w) * q / n


def _unit(response_unit: str, load: str) -> str:
    return f"{response_unit}/{'kN' if load.startswith('F') else 'kN.m'}"


def _load_input(at: str, corner: str, load: str) -> str:
    return f"{corner}.hub_{load}" if at == "wheel centre" else f"{corner}.pad_{load}"


def compliance_matrix(
    rig: VirtualKCTestRig,
    axle: str = "F",
    at: str = "wheel centre",
    force_N: float = 100.0,
    moment_Nm: float = 10.0,
    hold_s: float = 0.3,
    sample_rate: float = 100.0,
    inputs: Mapping[str, float | int | bool] | None = None,
) -> ComplianceMatrix:
    """The compliance matrix of ``axle`` ("F" or "R") with loads at the wheel centres or at the contact
    patches (see the module docstring); ``force_N`` / ``moment_Nm`` are the load steps (small: the
    tangent), ``inputs`` extra FMU inputs set after the set-up and held (e.g. ``{"arb_connected_F": False}``,
    or pads held in x as test 1.1 has them)."""
    if axle not in AXLE_CORNERS:
        raise KcrigError(f"compliance_matrix: axle must be 'F' or 'R', got {axle!r}")
    if at not in ("wheel centre", "contact patch"):
        raise KcrigError(f"compliance_matrix: at must be 'wheel centre' or 'contact patch', got {at!r}")
    if not (force_N > 0 and moment_Nm > 0 and hold_s > 0):
        raise KcrigError("compliance_matrix: force_N, moment_Nm and hold_s must be > 0")
    corners = AXLE_CORNERS[axle]
    loads = WHEEL_CENTRE_LOADS if at == "wheel centre" else CONTACT_PATCH_LOADS
    responses = DISPLACEMENTS + (ANGLES if at == "contact patch" else ())
    held: dict[str, float | int | bool] = {"power_assist": False}
    held.update(inputs or {})
    dt = 1.0 / sample_rate
    columns = []
    for c in corners:
        for load in loads:
            amplitude = force_N if load.startswith("F") else moment_Nm
            name = _load_input(at, c, load)
            ends: list[np.ndarray] = []
            for sign in (1.0, -1.0):
                # The standard set-up (one settle, cached by the rig for every load), then the held
                # inputs and the load; what the held inputs shift is the same for +a and -a.
                segments = [*setup_segments(sample_rate), Segment("load", 5 * dt, {**held, name: sign * amplitude}),
                            Segment("hold", hold_s, {})]
                result = rig.run(Schedule.segments(segments, sample_rate, name=f"compliance {name}"))
                ends.append(np.array([result.get_channel(f"{cc} {ch}")[-1] for cc in corners for _, ch, _ in responses]))
            scale = 1e3  # per N -> per kN (per N.m -> per kN.m)
            columns.append(_difference(ends[0], ends[1], responses, len(corners)) / (2.0 * amplitude) * scale)
    row_index = pd.MultiIndex.from_tuples([(c, r) for c in corners for r, _, _ in responses], names=["corner", "response"])
    col_index = pd.MultiIndex.from_tuples([(c, load) for c in corners for load in loads], names=["corner", "load"])
    matrix = pd.DataFrame(np.array(columns).T, index=row_index, columns=col_index)
    units = pd.DataFrame([[_unit(u, load) for _, load in col_index] for _ in corners for _, _, u in responses],
                         index=row_index, columns=col_index)
    return ComplianceMatrix(matrix, units, at, axle)
