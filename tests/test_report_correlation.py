"""The correlation report: a measurement of a perturbed car (made by the rig itself, written as a
kcrig file) beside the simulation, through `kcrig report --measurement`; read back with poppler."""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.correlation.compare import compare
from kcengine.results import files as resultfiles
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, vehicle_file, write_spmm

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(shutil.which("pdftotext") is None, reason="poppler-utils not installed")


def _tie_rod_up(data) -> None:
    data["front"]["hardpoints"]["tierod_inner"][2] += 3.0


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    folder = tmp_path_factory.mktemp("corr")
    tests = [CreateKCTest(n) for n in ("4.1", "7.1")]
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "example")) as rig:
        simulated = {t.test_no: rig.run(t) for t in tests}
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "measured", _tie_rod_up)) as rig:
        made = measure(rig, tests[0], simulated["4.1"], seed=3)
    for no, result in simulated.items():
        resultfiles.save(result, folder / "sim" / f"test_{no}.csv")
    measured = resultfiles.save(made.result, folder / "bounce_measured.mat")
    flagged = {(m.metric, m.location) for m in compare(made.result, simulated["4.1"], tests[0]).out_of_band}
    return folder, measured, flagged


def _pages(pdf: Path) -> list[str]:
    out = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], check=True, capture_output=True, text=True).stdout
    return out.split("\f")[:-1]


def test_the_report_puts_the_measurement_beside_the_simulation(files) -> None:
    folder, measured, flagged = files
    out = folder / "corr.pdf"
    done = subprocess.run([sys.executable, "-m", "kcengine", "report", str(folder / "sim"), "--measurement",
                           f"4.1={measured}", "-o", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "(1 compared with a measurement)" in done.stdout
    pages = _pages(out)
    cover = pages[0]
    assert "K&C correlation report" in cover
    digest = hashlib.sha256(measured.read_bytes()).hexdigest()
    assert f"sha256 {digest}" in cover and measured.name in cover
    table = "\n".join(p for p in pages if "K&C metrics, measured against simulated" in p)
    out_rows = {m.group(1) for m in re.finditer(r"^\s*4\.1\s+(.+?)\s{2,}.*\bOUT\s*$", table, re.M)}
    assert flagged  # the tie rod moved 3 mm: bump steer at least
    assert {metric[:26] for metric, _ in flagged} == {row[:26].strip() for row in out_rows}
    assert not re.search(r"^\s*7\.1\s.*\bOUT\s*$", table, re.M)  # 7.1 had no measurement: nothing compared
    overlay = next(p for p in pages if re.search(r"^\s*Test 4\.1: ", p, re.M) and " samples, ran " in p)
    assert "FL meas" in overlay and "FL sim" in overlay and "measured:" in overlay


def test_a_measurement_of_no_test_in_the_results_is_refused(files) -> None:
    folder, measured, _ = files
    done = subprocess.run([sys.executable, "-m", "kcengine", "report", str(folder / "sim"), "--measurement",
                           f"9.9={measured}", "-o", str(folder / "x.pdf")], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 1
    assert "expected the number of a test in the results (4.1, 7.1), got '9.9'" in done.stderr
    assert not (folder / "x.pdf").exists()


@pytest.mark.parametrize("fmt", ["csv", "mat", "mf4"])
def test_an_spmm_file_of_the_perturbed_car_is_imported_and_flags_the_perturbation(fmt, tmp_path) -> None:
    """Import and comparison together: the tie rod moved 3 mm, written as a rig's SPMM-named file (7
    digits, noise, a toe sensor zero, its own clock), read with the shipped map: the flags are the
    geometry's (bump steer, recession, the side-view angle and anti-lift that follow), nothing else."""
    from kcengine.correlation import read_measurement

    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = CreateKCTest("4.1")
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "example")) as rig:
        simulated = rig.run(test)
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "measured", _tie_rod_up)) as rig:
        made = measure(rig, test, simulated, toe_offset_deg=0.03, seed=4)
    path = write_spmm(made, tmp_path)[fmt]
    measurement = read_measurement(path)
    assert not measurement.unmapped
    comparison = compare(measurement.result, simulated, test)
    assert abs(comparison.alignment.shift - made.shift) < 1.0 / comparison.alignment.rate_simulated
    flagged = {(m.metric, m.location) for m in comparison.out_of_band}
    expected = {*((m, c) for m in ("bump steer", "recession", "side-view angle, drive") for c in ("FL", "FR")),
                ("anti-lift (drive)", "F")}
    assert flagged == expected


def test_two_results_of_one_test_and_a_measurement_of_it_are_refused(files, tmp_path) -> None:
    folder, measured, _ = files
    twin = tmp_path / "twin"
    twin.mkdir()
    shutil.copyfile(folder / "sim" / "test_4.1.csv", twin / "test_4.1.csv")
    done = subprocess.run([sys.executable, "-m", "kcengine", "report", str(folder / "sim" / "test_4.1.csv"),
                           str(twin / "test_4.1.csv"), "--measurement", f"4.1={measured}", "-o", str(tmp_path / "r.pdf")],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 1 and "2 of the results are test 4.1" in done.stderr
    assert not (tmp_path / "r.pdf").exists()


def test_compare_reads_a_file_sampled_per_loop_without_a_time_channel(tmp_path) -> None:
    """An SPMM export without a time channel, 1024 samples a loop: --samples-per-loop says so, the loop
    lasting the test's cycle time."""
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = CreateKCTest("4.1")
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(tmp_path, "example")) as rig:
        simulated = rig.run(test)
        made = measure(rig, test, simulated, seed=2, noise=0.0)  # sampled per loop: 1024 a loop
    sim_file = resultfiles.save(simulated, tmp_path / "test_4.1.csv")
    csv = write_spmm(made, tmp_path)["csv"]
    lines = csv.read_text().splitlines()
    rows = [line.split(",")[1:] for line in lines]  # the Time column dropped
    (tmp_path / "notime.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    refused = subprocess.run([sys.executable, "-m", "kcengine", "compare", str(tmp_path / "notime.csv"), str(sim_file)],
                             capture_output=True, text=True, cwd=ROOT)
    assert refused.returncode == 1 and "samples_per_loop" in refused.stderr
    done = subprocess.run([sys.executable, "-m", "kcengine", "compare", str(tmp_path / "notime.csv"), str(sim_file),
                           "--samples-per-loop", "1024"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "every metric within its band" in done.stdout
