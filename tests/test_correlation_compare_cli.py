"""``kcrig compare MEASUREMENT RESULT``: result files through the real FMU, the printed table, the CSV
written, the exit status (0 within the bands, 3 out of band, 1 on an error)."""

from __future__ import annotations

import csv

import pytest
from openpyxl import Workbook

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.cli import COMPARE_OUT_OF_BAND, main
from kcengine.correlation.compare import compare
from kcengine.results.files import load, save
from tests.conftest import FMU_PATH, require_built
from tests.correlation_measure import measure, vehicle_file


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The simulated bounce test (kcrig CSV, with its metadata) and two measurements as kcrig files without
    any: the same car, and the car with its front tie rods' inner points 3 mm up."""
    folder = tmp_path_factory.mktemp("compare")
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    test = CreateKCTest("4.1")

    def tie_rod_up(data):
        data["front"]["hardpoints"]["tierod_inner"][2] += 3.0

    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "example")) as rig:
        simulated = rig.run(test)
        same = measure(rig, test, simulated, seed=1).result
    with VirtualKCTestRig(fmu, vehicle=vehicle_file(folder, "tie_rod", tie_rod_up)) as rig:
        moved = measure(rig, test, simulated, seed=2).result
    return {
        "simulated": save(simulated, folder / "sim_4.1.csv"),
        "same": save(same, folder / "measured_same.csv"),
        "moved": save(moved, folder / "measured_tie_rod.mf4"),
        "test": test,
    }


def test_the_same_car_is_within_its_bands(files, capsys):
    assert main(["compare", str(files["same"]), str(files["simulated"])]) == 0
    out = capsys.readouterr().out
    assert out.startswith("test 4.1 Bounce, pads at zero Fx, Fy and Mz: aligned by table z [mm]")
    assert "bump steer [deg/m]" in out and "every metric within its band" in out


def test_a_moved_tie_rod_is_out_of_band_and_the_table_is_written(files, tmp_path, capsys):
    out_csv, channels_csv = tmp_path / "compare.csv", tmp_path / "channels.csv"
    status = main(["compare", str(files["moved"]), str(files["simulated"]), "--out", str(out_csv),
                   "--channels-out", str(channels_csv)])
    assert status == COMPARE_OUT_OF_BAND == 3
    out = capsys.readouterr().out
    assert "7 metrics out of band: bump steer FL; bump steer FR; recession FL" in out
    # The file, read with the csv module, holds what the Python API gives for the same files.
    with out_csv.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    api = compare(load(files["moved"]), load(files["simulated"]), files["test"])
    assert [(r["metric"], r["location"], r["flag"]) for r in rows] == [(m.metric, m.location, m.flag)
                                                                        for m in api.metrics]
    steer = next(r for r in rows if r["metric"] == "bump steer" and r["location"] == "FL")
    assert steer["unit"] == "deg/m" and steer["flag"] == "OUT"
    assert float(steer["delta"]) == pytest.approx(float(steer["simulated"]) - float(steer["measured"]))
    assert float(steer["delta %"]) == pytest.approx(100 * float(steer["delta"]) / abs(float(steer["measured"])))
    with channels_csv.open(newline="", encoding="utf-8") as f:
        channel_rows = list(csv.DictReader(f))
    assert {"FL toe", "table z", "FL Fz"} <= {r["channel"] for r in channel_rows}


def test_wider_bands_from_a_workbook_clear_the_flags(files, tmp_path, capsys):
    book = Workbook()
    sheet = book.active
    sheet.title = "Tolerances"
    sheet.append(["metric", "location", "abs", "rel"])
    for metric in ("bump steer", "recession", "side-view angle, drive", "anti-lift (drive)"):
        sheet.append([metric, None, 10.0, None])
    path = tmp_path / "targets.xlsx"
    book.save(path)
    assert main(["compare", str(files["moved"]), str(files["simulated"]), "--tolerances", str(path)]) == 0
    assert "+-10 deg/m" in capsys.readouterr().out


def test_errors_give_status_1_with_one_line(files, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("metric,location,abs,rel\nbump steer,,,\n", encoding="utf-8")
    assert main(["compare", str(files["same"]), str(files["simulated"]), "--tolerances", str(bad)]) == 1
    assert "row 2, column 'abs': expected an absolute or a relative band" in capsys.readouterr().err
    assert main(["compare", str(files["simulated"]), str(files["same"])]) == 1  # the measurement names no test
    assert "names no test (metadata test_no); give --test" in capsys.readouterr().err
    assert main(["compare", str(files["same"]), str(files["simulated"]), "--test", "5.1"]) == 1
    assert "has no phase 'roll'" in capsys.readouterr().err
    missing = tmp_path / "none.csv"
    assert main(["compare", str(missing), str(files["simulated"])]) == 1
    assert str(missing) in capsys.readouterr().err


def test_help_names_the_exit_status(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    assert "3 when one or more are out of band" in capsys.readouterr().out
