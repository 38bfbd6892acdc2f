"""DOE runs on the real FMU (kcengine.design.run_design): a serial run and a 2-worker pool give the same
table exactly; the metrics move with the parameters as the physics says; a variant that cannot settle
is reported with its parameters and message while the others run; the CSV reads back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kcengine.design import DesignParameter, full_factorial, latin_hypercube, run_design, table_design
from kcengine.spec import default_workbook
from kcengine.spec.workbook import read_tests
from tests.conftest import FMU_PATH, require_built

REPO = Path(__file__).resolve().parents[1]
CAR = REPO / "vehicles" / "compact_car.json"
SPRING = "front.spring.rate_N_per_mm"
TIE_ROD_Z = "front.hardpoints.tierod_outer.z"


@pytest.fixture(scope="module")
def bounce():
    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    return read_tests(default_workbook())["4.1"]


def test_a_doe_in_two_workers_equals_the_serial_run_and_follows_the_physics(bounce, tmp_path):
    design = full_factorial([DesignParameter(SPRING, 20.0, 36.0), DesignParameter(TIE_ROD_Z, 290.0, 310.0)], 2)
    seen = []
    serial = run_design(design, [bounce], CAR, fmu_path=FMU_PATH, jobs=1, progress=lambda d, n: seen.append((d, n)))
    pooled = run_design(design, [bounce], CAR, fmu_path=FMU_PATH, jobs=2)
    assert seen[-1] == (4, 4) and serial.failures == [] and pooled.failures == []
    table = serial.table()
    pd.testing.assert_frame_equal(table, pooled.table(), check_exact=True)
    wheel_rate = table["4.1 wheel rate FL [N/mm]"]
    # a stiffer coil spring: a stiffer wheel, at either tie-rod height (the rear untouched)
    for z in (290.0, 310.0):
        rows = table[table[TIE_ROD_Z] == z].sort_values(SPRING)
        assert rows["4.1 wheel rate FL [N/mm]"].is_monotonic_increasing and rows[SPRING].iloc[0] < rows[SPRING].iloc[1]
        assert rows["4.1 wheel rate FL [N/mm]"].iloc[1] > rows["4.1 wheel rate FL [N/mm]"].iloc[0] * 1.2
    assert table["4.1 wheel rate RL [N/mm]"].nunique() == 1 or np.ptp(table["4.1 wheel rate RL [N/mm]"]) < 0.02 * \
        table["4.1 wheel rate RL [N/mm]"].mean()
    # raising the outer tie-rod end lowers the bump steer by nearly the same amount at either spring
    # rate: the geometry's effect, with the spring's (compliance steer under its load) adding to it
    # with little interaction
    steer = table.pivot_table(index=SPRING, columns=TIE_ROD_Z, values="4.1 bump steer FL [deg/m]")
    raised = steer[310.0] - steer[290.0]
    assert (raised < -10.0).all() and np.ptp(raised) < 0.05 * abs(raised).mean()
    assert np.isfinite(wheel_rate).all()
    back = pd.read_csv(serial.to_csv(tmp_path / "doe.csv"), index_col="variant", keep_default_na=False,
                       na_values=["nan", "NaN", ""])
    numbers = table.drop(columns="failed")
    assert np.array_equal(back[numbers.columns].to_numpy(float), numbers.to_numpy(float), equal_nan=True)


def test_a_variant_that_cannot_settle_is_reported_and_the_others_run(bounce):
    radius = "front.tyre.unloaded_radius_mm"
    design = table_design([{radius: 316.0}, {radius: 250.0}, {radius: 318.0}])  # 250: the tyre off the ground
    run = run_design(design, [bounce], CAR, fmu_path=FMU_PATH, jobs=1)
    table = run.table()
    assert [v for v, _, _ in run.failures] == [2] and "equilibrium" in table.loc[2, "failed"]
    assert table.loc[2, radius] == 250.0 and table.loc[2].drop([radius, "failed"]).isna().all()
    assert table.loc[[1, 3], "failed"].tolist() == ["", ""] and table.loc[[1, 3]].drop(columns="failed").notna().all().all()


def test_kcrig_doe_writes_the_table_and_names_a_failed_variant(bounce, tmp_path, capsys):
    from kcengine.cli import main

    workbook = str(default_workbook())
    out = tmp_path / "doe.csv"
    code = main(["doe", workbook, "--tests", "4.1", "--vehicle", str(CAR), "--fmu", str(FMU_PATH),
                 "--param", f"{SPRING}=20:36", "--param", f"{TIE_ROD_Z}=290:310", "--lhs", "3", "--seed", "5",
                 "-o", str(out), "--progress"])
    assert code == 0
    same = latin_hypercube([DesignParameter(SPRING, 20, 36), DesignParameter(TIE_ROD_Z, 290, 310)], 3, seed=5)
    design = run_design(same, [bounce], CAR, fmu_path=FMU_PATH)
    back = pd.read_csv(out, index_col="variant", keep_default_na=False, na_values=["nan"])
    numbers = design.table().drop(columns="failed")
    assert np.array_equal(back[numbers.columns].to_numpy(float), numbers.to_numpy(float), equal_nan=True)
    captured = capsys.readouterr()
    assert "Latin hypercube design: 3 variants x 1 tests" in captured.out
    assert "variants: test runs [" in captured.err and "100%" in captured.err  # the progress line
    table = tmp_path / "variants.csv"
    table.write_text("front.tyre.unloaded_radius_mm\n316\n250\n")
    assert main(["doe", workbook, "--tests", "4.1", "--vehicle", str(CAR), "--fmu", str(FMU_PATH),
                 "--table", str(table), "-o", str(tmp_path / "t.csv")]) == 1
    err = capsys.readouterr().err
    assert "variant 2 (front.tyre.unloaded_radius_mm = 250), test 4.1:" in err and "variant 1" not in err


@pytest.mark.parametrize(("argv", "words"), [
    (["--param", "front.spring.rate_N_per_mm=20", "--lhs", "4"], "KEY=LOWER:UPPER"),
    (["--param", "front.spring.rate_N_per_mm=a:b", "--lhs", "4"], "expected numbers"),
    (["--param", "front.sprung.rate_N_per_mm=20:30", "--lhs", "4"], "no such vehicle-file key"),
    (["--param", "front.spring.rate_N_per_mm=20:30", "--sobol", "6"], "power of two"),
    (["--lhs", "4"], "at least one --param"),
])
def test_kcrig_doe_refuses_a_bad_design_naming_it(tmp_path, capsys, argv, words):
    from kcengine.cli import main

    base = ["doe", str(default_workbook()), "--tests", "4.1", "--vehicle", str(CAR), "-o", str(tmp_path / "x.csv")]
    try:
        code = main(base + argv)
    except SystemExit as exc:  # argparse: a malformed --param
        code = exc.code
    captured = capsys.readouterr()
    assert code in (1, 2) and words in captured.err, captured.err
    assert not (tmp_path / "x.csv").exists()


def test_a_doe_on_a_two_worker_local_dask_cluster_equals_the_serial_run(bounce):
    """The issue's test: the same design on a LocalCluster of two worker processes gives exactly the
    serial table, and a variant that cannot settle fails there too while the others run."""
    radius = "front.tyre.unloaded_radius_mm"
    design = table_design([{radius: 316.0, SPRING: 24.0}, {radius: 250.0, SPRING: 24.0},
                           {radius: 318.0, SPRING: 30.0}, {radius: 314.0, SPRING: 34.0}])
    serial = run_design(design, [bounce], CAR, fmu_path=FMU_PATH, jobs=1)
    seen = []
    on_dask = run_design(design, [bounce], CAR, fmu_path=FMU_PATH, jobs=2, dask=True,
                         progress=lambda d, n: seen.append((d, n)))
    pd.testing.assert_frame_equal(serial.table().drop(columns="failed"), on_dask.table().drop(columns="failed"),
                                  check_exact=True)
    assert [v for v, _, _ in on_dask.failures] == [2] and "equilibrium" in on_dask.failures[0][2]
    assert seen[-1] == (4, 4)


def test_a_design_with_a_key_of_another_template_is_refused_before_any_run(bounce):
    design = full_factorial([DesignParameter("front.hardpoints.uca_front.z", 480.0, 500.0)], 2)
    with pytest.raises(Exception, match="a key of front.template = DoubleWishbone"):
        run_design(design, [bounce], CAR, fmu_path=FMU_PATH)


def test_a_ctrl_c_python_loses_still_stops_kcrig_doe(tmp_path):
    """As for kcrig run (tests/test_engine_cli.py): the signal's exception discarded in a weakref callback
    during the first variant's test; the DOE stops before the next one and writes no table."""
    import os
    import subprocess
    import sys

    from tests.conftest import default_sigint

    require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    script = (
        "import os, signal, sys, weakref, kcengine.run.rig as r\n"
        "class Held: pass\n"
        "def swallowed(_):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "run_test = r.run_test\n"
        "def signalled(*args, **kwargs):\n"
        "    held = Held(); ref = weakref.ref(held, swallowed); del held\n"
        "    return run_test(*args, **kwargs)\n"
        "r.run_test = signalled\n"
        "from kcengine.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    out = tmp_path / "doe.csv"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.run([sys.executable, "-c", script, "doe", str(default_workbook()), "--tests", "4.1",
                          "--vehicle", str(CAR), "--fmu", str(FMU_PATH), "--param", f"{SPRING}=20:36",
                          "--factorial", "3", "-o", str(out)],
                         env=env, capture_output=True, text=True, timeout=300, preexec_fn=default_sigint)
    assert run.returncode == 130, run.stderr
    assert run.stderr.splitlines()[-1].startswith("kcrig doe: interrupted") and not out.exists()
