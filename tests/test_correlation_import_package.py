"""An installed kcengine (not a checkout) carries kcengine.correlation and the SPMM channel map, and
reads a measurement with it (the package is built with setuptools' build_py as in
test_engine_package_data, and imported from the build in a fresh interpreter)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

from tests.test_engine_package_data import _build

REPO = Path(__file__).resolve().parents[1]


def test_the_installed_package_carries_the_spmm_map(tmp_path):
    lib = _build(tmp_path)
    installed = lib / "kcengine" / "workbooks" / "channel_map_spmm.csv"
    assert installed.read_bytes() == (REPO / "workbooks" / "channel_map_spmm.csv").read_bytes()
    measurement = tmp_path / "m.csv"
    measurement.write_text("Time,FrontLHwheeltoeindeg,Other\ns,rad,V\n0,0.5,1\n1,0.25,2\n", encoding="utf-8")
    script = (
        "import sys\n"
        "from kcengine.correlation import read_measurement, spmm_map_path\n"
        "m = read_measurement(sys.argv[1])\n"
        "print(spmm_map_path())\n"
        "print(m.result.get_channel('FL toe').tolist(), m.unmapped)\n"
    )
    env = {"PYTHONPATH": str(lib), "PATH": "/usr/bin:/bin"}
    run = subprocess.run(
        [sys.executable, "-c", script, str(measurement)], cwd=tmp_path, env=env, capture_output=True, text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    path, values = run.stdout.splitlines()
    assert Path(path) == installed
    assert values == f"{[0.5 * 180 / math.pi, 0.25 * 180 / math.pi]} ('Other',)"
