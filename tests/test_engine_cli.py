"""The kcrig command line (plumbing with the empty FMU; the real demo is in test_engine_real_fmu.py)."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from kcengine import CHANNELS
from kcengine.cli import main
from kcengine.results.formats.csv import read_csv
from kcengine.results.formats.xml import read_xml

REPO = Path(__file__).resolve().parents[1]
EMPTY_FMU = REPO / "fmu" / "build" / "VirtualKCRigEmpty.fmu"


@pytest.fixture(scope="module")
def empty_fmu():
    if not EMPTY_FMU.is_file():
        pytest.fail(f"{EMPTY_FMU} not built: run '.venv/bin/python fmu/build.py --variant empty'")
    return EMPTY_FMU


def test_channels_command_lists_every_channel(capsys):
    assert main(["channels"]) == 0
    out = capsys.readouterr().out
    for ch in CHANNELS:
        assert ch.rig_name in out
    assert main(["channels", "--csv"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("number,name,rig_name,unit,fmu_variable")
    assert len(out.splitlines()) == len(CHANNELS) + 1


def test_demo_with_a_missing_fmu_fails_with_the_message(tmp_path, capsys):
    code = main(["demo", "--fmu", str(tmp_path / "none.fmu"), "--out", str(tmp_path / "out")])
    assert code == 1
    err = capsys.readouterr().err
    assert err.startswith("kcrig demo: error: open FMU failed: FMU file") and "none.fmu" in err


def test_demo_plumbing_with_the_empty_fmu(tmp_path, capsys, empty_fmu):
    out = tmp_path / "out"
    code = main(["demo", "--fmu", str(empty_fmu), "--out", str(out), "--period", "1", "--sample-rate", "50"])
    assert code == 0
    for name in ("setup", "bounce", "roll"):
        result = read_csv(out / f"{name}.csv")
        assert result.metadata["schedule"] == name
    metrics = pd.read_csv(out / "metrics.csv")
    assert list(metrics.columns) == ["metric", "location", "value", "unit", "description"]
    assert metrics["value"].isna().all()  # the empty model moves nothing: no gradient, NaN not a crash
    printed = capsys.readouterr().out
    assert "bump steer [deg/m]" in printed and "roll stiffness [N.m/deg]" in printed


def test_python_dash_m_entry_point():
    run = subprocess.run(
        [sys.executable, "-m", "kcengine", "channels", "--csv"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert "FrontLHwheeltoeindeg" in run.stdout


def test_cli_list_and_run_workbook_tests(tmp_path, capsys):
    from kcengine.cli import main as cli_main

    assert cli_main(["list"]) == 0
    listed = capsys.readouterr().out
    assert "1.1" in listed and "5.1" in listed
    out = tmp_path / "results"
    assert cli_main(["run", "workbooks/KC_TestSpec.xlsx", "--tests", "4.1", "--out", str(out), "--format", "xml"]) == 0
    result = read_xml(out / "test_4.1.xml")
    assert result.metadata["test_no"] == "4.1" and len(result.time) > 100
    # An unknown test number fails before anything runs, with the valid numbers in the message.
    assert cli_main(["run", "workbooks/KC_TestSpec.xlsx", "--tests", "99.9", "--out", str(out)]) == 1
    assert "1.1" in capsys.readouterr().err
