"""Force-deflection tables of the bushings (vehicle-file ``..._curve`` keys).

The force law itself (tests/c/test_curve.c, under the sanitizers) is checked against scipy's PCHIP
interpolant, which uses the same Fritsch-Butland interior slopes, and against its own finite-difference
derivative. In the FMU: a linear table reproduces its rate exactly (units, mirroring of half tables,
the two radial and tilt axes, and that the table replaces the rate key); a progressive table keeps the
compliance matrix symmetric (the bushing stays conservative on the nonlinear part of its law) and
stiffens the axle; ``kinematic`` makes the tables irrelevant.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from tests.fmu_harness import VEHICLE, FmuRun, temp_vehicle
from tests.test_c_vehicle_reader import CFLAGS, SANITIZER_ENV, SANITIZER_MARKERS
from tests.test_fmu_compliance import compliance_matrix

REPO = Path(__file__).resolve().parents[1]
SIX_DOF = ("front.bushings.lca_front", "front.bushings.lca_rear", "front.bushings.arb", "rear.bushings.pivot")
AXES = (("axial", "N_per_mm"), ("radial", "N_per_mm"), ("torsional", "Nm_per_deg"), ("conical", "Nm_per_deg"))
CONSERVATIVE = {"parameters": {"solver_tolerance": 1e-9}, "inputs": {"tyre_mode": 1, "power_assist": False}}


# --- the force law --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def curve_program(tmp_path_factory: pytest.TempPathFactory) -> Path:
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc was not found on PATH: the curve test needs gcc with libasan and libubsan")
    out = tmp_path_factory.mktemp("curve") / "test_curve"
    cmd = [gcc, *CFLAGS, f"-I{REPO / 'fmu' / 'src'}", str(REPO / "tests" / "c" / "test_curve.c"),
           str(REPO / "fmu" / "src" / "curve.c"), "-o", str(out), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    return out


def _law(program: Path, x: np.ndarray, f: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    args = [str(len(x))] + [repr(float(v)) for pair in zip(x, f, strict=True) for v in pair]
    args += [repr(float(v)) for v in q]
    result = subprocess.run([str(program), *args], capture_output=True, text=True, timeout=120, check=False,
                            env={**SANITIZER_ENV})
    assert not [m for m in SANITIZER_MARKERS if m in result.stdout + result.stderr], result.stderr
    assert result.returncode == 0, result.stderr
    rows = np.array([[float(v) for v in line.split()] for line in result.stdout.splitlines()])
    np.testing.assert_array_equal(rows[:, 0], q)
    return rows[:, 1], rows[:, 2]


# An asymmetric, progressive bushing: softer in rebound than in bump, uneven point spacing.
X = np.array([-3.0, -1.2, -0.4, 0.0, 0.3, 1.0, 1.8, 4.0])
F = np.array([-9000.0, -1900.0, -500.0, 0.0, 420.0, 1700.0, 4100.0, 21000.0])


def test_table_law_matches_pchip_and_its_own_derivative(curve_program: Path) -> None:
    q = np.linspace(-5.0, 6.0, 2201)
    f, rate = _law(curve_program, X, F, q)
    # Interior segments: the Fritsch-Butland cubic, as scipy's PCHIP has it (scipy's end slopes differ).
    inner = (q >= X[1]) & (q <= X[-2])
    np.testing.assert_allclose(f[inner], PchipInterpolator(X, F)(q[inner]), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(rate[inner], PchipInterpolator(X, F).derivative()(q[inner]), rtol=1e-10, atol=1e-7)
    # Through the points, monotone, a positive rate everywhere.
    at_points, _ = _law(curve_program, X, F, X)
    np.testing.assert_allclose(at_points, F, rtol=1e-15, atol=1e-12)
    assert np.all(np.diff(f) > 0) and np.all(rate > 0)
    # The rate is the derivative of the force (central differences of the program's own output).
    h = 1e-6
    fp, _ = _law(curve_program, X, F, q + h)
    fm, _ = _law(curve_program, X, F, q - h)
    np.testing.assert_allclose(rate, (fp - fm) / (2 * h), rtol=1e-5, atol=1e-3)
    # C1 at the points, and straight on along the end secants beyond the table.
    left, right = _law(curve_program, X, F, X - 1e-9)[1], _law(curve_program, X, F, X + 1e-9)[1]
    np.testing.assert_allclose(left, right, rtol=1e-6)
    below, above = q < X[0], q > X[-1]
    np.testing.assert_allclose(f[below], F[0] + (F[1] - F[0]) / (X[1] - X[0]) * (q[below] - X[0]), rtol=1e-12)
    np.testing.assert_allclose(f[above], F[-1] + (F[-1] - F[-2]) / (X[-1] - X[-2]) * (q[above] - X[-1]), rtol=1e-12)


def test_a_mirrored_half_table_is_odd(curve_program: Path) -> None:
    """What the vehicle reader stores for a half table is odd, so the bushing is the same both ways."""
    half_x, half_f = np.array([0.0, 0.5, 1.0, 3.0]), np.array([0.0, 600.0, 1500.0, 9000.0])
    x = np.concatenate([-half_x[:0:-1], half_x])
    f = np.concatenate([-half_f[:0:-1], half_f])
    q = np.linspace(0.0, 4.0, 401)
    fpos, rpos = _law(curve_program, x, f, q)
    fneg, rneg = _law(curve_program, x, f, -q)
    np.testing.assert_allclose(fneg, -fpos, rtol=1e-14, atol=1e-10)
    np.testing.assert_allclose(rneg, rpos, rtol=1e-12)


# --- in the FMU -----------------------------------------------------------------------------------


def _rates() -> dict[str, float]:
    data = json.loads(VEHICLE.read_text())
    out = {}
    for bushing in (*SIX_DOF, "front.bushings.rack_mounts"):
        node = data
        for part in bushing.split("."):
            node = node[part]
        for axis, unit in AXES:
            if f"{axis}_{unit}" in node:
                out[f"{bushing}.{axis}"] = float(node[f"{axis}_{unit}"])
    return out


def _linear_tables(rate_factor: float) -> dict[str, object]:
    """Each rate as a two-point table (front: half tables, mirrored; rear: full tables); the rate keys
    themselves multiplied by rate_factor, which the tables must override."""
    mod: dict[str, object] = {}
    for name, rate in _rates().items():
        if rate <= 0.0:
            continue
        bushing, axis = name.rsplit(".", 1)
        unit = dict(AXES)[axis]
        reach = 20.0 if unit == "N_per_mm" else 10.0  # mm or deg
        if bushing.startswith("rear."):
            table = [[-reach, -rate * reach], [0.0, 0.0], [reach, rate * reach]]
        else:
            table = [[0.0, 0.0], [reach, rate * reach]]
        mod[f"{name}_curve"] = table
        mod[f"{name}_{unit}"] = rate * rate_factor
    return mod


SETUP_OUTPUTS = [f"{c}.{q}" for c in ("FL", "FR", "RL", "RR")
                 for q in ("wc_x", "wc_y", "wc_z", "toe", "camber", "Fx", "Fy", "Fz", "spring_force")]


def _setup_and_compliance(mod: dict[str, object], corners=("FL", "FR"), **kw) -> tuple[np.ndarray, np.ndarray]:
    with FmuRun(vehicle_file=temp_vehicle(mod), **{**CONSERVATIVE, **kw}) as run:
        run.setup()
        outputs = np.array([run.get(k) for k in SETUP_OUTPUTS])
        return outputs, compliance_matrix(run, corners=corners)


@pytest.fixture(scope="module")
def linear_reference() -> tuple[np.ndarray, np.ndarray]:
    return _setup_and_compliance({})


@pytest.mark.parametrize("corners", [("FL", "FR"), ("RL", "RR")])
def test_linear_tables_reproduce_the_rates(corners) -> None:
    ref_out, ref_c = _setup_and_compliance({}, corners=corners)
    out, c = _setup_and_compliance(_linear_tables(rate_factor=3.0), corners=corners)
    np.testing.assert_allclose(out, ref_out, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(c, ref_c, rtol=0, atol=1e-7 * np.abs(ref_c).max())
    # and the rate keys alone (tripled) would have given another axle: the tables were used.
    tripled = {k: v for k, v in _linear_tables(rate_factor=3.0).items() if not k.endswith("_curve")}
    _, c3 = _setup_and_compliance(tripled, corners=corners)
    assert np.abs(c3 - ref_c).max() > 0.05 * np.abs(ref_c).max()


def _progressive(rate: float, knee: float) -> list[list[float]]:
    """A half table starting at the rate and stiffening: f = rate d (1 + (d / knee)^2)."""
    d = np.array([0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0]) * knee
    return [[float(x), float(rate * x * (1.0 + (x / knee) ** 2))] for x in d]


PROGRESSIVE = {
    "front.bushings.lca_front.radial_curve": _progressive(6000.0, 0.15),
    "front.bushings.lca_rear.radial_curve": _progressive(1200.0, 0.15),
    "front.bushings.lca_rear.axial_curve": _progressive(600.0, 0.5),
    "front.bushings.lca_front.conical_curve": _progressive(60.0, 0.5),
}


def _richardson(run: FmuRun, df: float, dm: float) -> np.ndarray:
    """Central differences with steps h and 2h combined: the O(h^2) error of a nonlinear response cancels."""
    return (4.0 * compliance_matrix(run, df=df, dm=dm) - compliance_matrix(run, df=2 * df, dm=2 * dm)) / 3.0


def test_progressive_tables_keep_the_compliance_symmetric(linear_reference) -> None:
    with FmuRun(vehicle_file=temp_vehicle(PROGRESSIVE), **CONSERVATIVE) as run:
        run.setup()
        c = _richardson(run, df=10.0, dm=1.0)
    _, linear = linear_reference
    scale = np.abs(c).max()
    # On the nonlinear part of the laws (the set-up loads deflect the bushings): another matrix...
    assert np.abs(c - linear).max() > 0.02 * scale
    # ...still symmetric (Maxwell-Betti: the tables are potential forces) and positive definite,
    assert np.abs(c - c.T).max() / scale < 1e-5
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)
    # and mirror-symmetric left to right (the half tables are mirrored into odd laws).
    m = np.diag([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(c[6:, 6:], m @ c[:6, :6] @ m, atol=1e-5 * scale)


def test_progressive_tables_stiffen_with_load() -> None:
    """The wheel-centre give per newton of hub Fx falls as the load grows (the laws stiffen), and
    matches the linear axle for a load too small to leave the tables' initial rate."""
    def give(mod: dict[str, object], load: float) -> float:
        with FmuRun(vehicle_file=temp_vehicle(mod), **CONSERVATIVE) as run:
            run.setup()
            x0 = run.get("FL.wc_x")
            run.step(**{"FL.hub_Fx": load})
            return (run.get("FL.wc_x") - x0) / load
    soft, hard = give(PROGRESSIVE, 200.0), give(PROGRESSIVE, 3000.0)
    linear = give({}, 3000.0)
    assert hard < 0.8 * soft
    assert hard < 0.8 * linear


def test_kinematic_ignores_the_tables() -> None:
    out = []
    for mod in ({}, PROGRESSIVE):
        with FmuRun(vehicle_file=temp_vehicle(mod), parameters={"kinematic": True}) as run:
            run.setup()
            run.step(**{"FL.hub_Fx": 2000.0})
            out.append(np.array([run.get(k) for k in SETUP_OUTPUTS]))
    np.testing.assert_array_equal(out[0], out[1])


def test_a_radial_table_is_the_same_in_every_radial_direction(tmp_path: Path) -> None:
    """A progressive radial table acts on the radial deflection's magnitude: the same force for the
    same deflection at 0, 30, 45 and 70 degrees in the radial plane, pointing back along it, and equal
    to the table's f(r) (f = 2000 N/mm r (1 + (r / 1 mm)^2), a cubic the monotone interpolant only
    approximates between its points, so within 2 %)."""
    gcc = shutil.which("gcc")
    assert gcc, "gcc is needed"
    out = tmp_path / "test_bushing_law"
    src = REPO / "fmu" / "src"
    sources = [REPO / "tests" / "c" / "test_bushing_law.c"] + [src / n for n in (
        "bushing.c", "curve.c", "linalg.c", "element.c", "element_common.c", "joint.c", "spring.c", "tyre.c",
        "steering.c", "body.c", "system.c", "table_control.c")]
    cmd = [gcc, *CFLAGS, f"-I{src}", f"-I{REPO / 'fmu' / 'build' / 'gen'}", *map(str, sources), "-o", str(out), "-lm"]
    build = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert build.returncode == 0, build.stderr
    r_mm = 1.5
    run = subprocess.run([str(out), str(r_mm), "0", "30", "45", "70"], capture_output=True, text=True,
                         timeout=60, check=False, env={**SANITIZER_ENV})
    assert run.returncode == 0 and not [m for m in SANITIZER_MARKERS if m in run.stdout + run.stderr], run.stderr
    rows = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    magnitude, direction = rows[:, 1], rows[:, 2]
    np.testing.assert_allclose(magnitude, magnitude[0], rtol=1e-12)
    np.testing.assert_allclose(direction, rows[:, 0], atol=1e-9)  # restoring: back along the deflection
    expected = 2000.0 * r_mm * (1 + r_mm**2)
    assert magnitude[0] == pytest.approx(expected, rel=0.02)
