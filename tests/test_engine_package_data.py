"""An installed kcengine (not a checkout) finds the workbook and its sources, and the FMU's variable
table that describes the channels.

kcengine.spec reads ``columns.csv`` and ``amplitude_codes.csv`` on import and ``CreateKCTest``
the default workbook, so they must be in the package: pyproject maps ``workbooks/`` to
``kcengine/workbooks``. The package is built here with setuptools' ``build_py`` from a copy of the
project (so the checkout gets no build files) and imported from the build in a fresh interpreter.
"""

from __future__ import annotations

import csv
import io
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _build(tmp_path: Path) -> Path:
    project = tmp_path / "project"
    project.mkdir()
    shutil.copy2(REPO / "pyproject.toml", project)
    skip = shutil.ignore_patterns("__pycache__", "*.so", "*.pyc")
    for folder in ("kcengine", "workbooks"):
        shutil.copytree(REPO / folder, project / folder, ignore=skip)
    (project / "fmu").mkdir()
    shutil.copy2(REPO / "fmu" / "variables.csv", project / "fmu")
    lib = tmp_path / "lib"
    run = subprocess.run(
        [sys.executable, "-c", "from setuptools import setup; setup()", "-q", "build_py", "--build-lib", str(lib)],
        cwd=project,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if run.returncode != 0:
        pytest.fail(f"build_py failed:\n{run.stderr}")
    return lib


def test_the_installed_package_carries_the_workbook_and_its_sources(tmp_path):
    lib = _build(tmp_path)
    data = lib / "kcengine" / "workbooks"
    for name in ("KC_TestSpec.xlsx", "src/columns.csv", "src/amplitude_codes.csv", "src/tests.csv"):
        assert (data / name).is_file(), name
        assert (data / name).read_bytes() == (REPO / "workbooks" / name).read_bytes()
    script = (
        "import kcengine.spec as ts\n"
        "print(ts.__file__)\n"
        "print(ts.default_workbook())\n"
        "print(ts.CreateKCTest('8.1').excitation)\n"
        "print(len(ts.read_source_tests()) == len(ts.list_tests()))\n"
    )
    env = {"PYTHONPATH": str(lib), "PATH": "/usr/bin:/bin"}
    run = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    module, workbook, excitation, same = run.stdout.splitlines()
    assert Path(module).is_relative_to(lib)  # not the checkout's kcengine
    assert Path(workbook) == data / "KC_TestSpec.xlsx"
    assert (excitation, same) == ("wheel_travel", "True")


def test_the_installed_package_describes_its_channels_from_the_variable_table(tmp_path):
    """``kcrig channels --csv`` of an installed kcengine, with no checkout and no FMU: every channel has
    a description, its own or its FMU variable's from the installed copy of fmu/variables.csv."""
    from kcengine.channels import CHANNELS
    from kcengine.variables import catalog_from_csv

    lib = _build(tmp_path)
    installed = lib / "kcengine" / "fmu" / "variables.csv"
    assert installed.read_bytes() == (REPO / "fmu" / "variables.csv").read_bytes()
    env = {"PYTHONPATH": str(lib), "PATH": "/usr/bin:/bin"}
    run = subprocess.run(
        [sys.executable, "-m", "kcengine", "channels", "--csv"], cwd=tmp_path, env=env,
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    rows = {int(r["number"]): r for r in csv.DictReader(io.StringIO(run.stdout))}
    variables = catalog_from_csv(REPO / "fmu" / "variables.csv")
    assert sorted(rows) == list(CHANNELS.numbers)
    for ch in CHANNELS:
        expected = ch.description if ch.own_description else variables[ch.fmu_variable].description
        assert expected and rows[ch.number]["description"] == expected, ch.number
