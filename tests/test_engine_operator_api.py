"""The operator-script API as the physical rig's scripts read, on the real FMU:

    rig = VirtualKCTestRig("VirtualKCRig.fmu")
    test = CreateKCTest("3.3", workbook="workbooks/KC_TestSpec.xlsx")
    result = rig.run(test)
    plt.plot(result.time, result.get_channel(57))
    result.save_xml("resultfile.xml")
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from kcengine import CreateKCTest, KCResult, VirtualKCTestRig
from kcengine.analysis.metrics import standard_metrics
from tests.conftest import FMU_PATH, require_built

REPO = Path(__file__).resolve().parents[1]
WORKBOOK = REPO / "workbooks" / "KC_TestSpec.xlsx"


@pytest.fixture(scope="module")
def operator_run(tmp_path_factory) -> tuple[KCResult, Path]:
    folder = tmp_path_factory.mktemp("operator")
    fmu = folder / "VirtualKCRig.fmu"
    fmu.write_bytes(require_built(FMU_PATH, ".venv/bin/python fmu/build.py").read_bytes())
    cwd = Path.cwd()
    os.chdir(folder)  # the script's relative FMU path
    try:
        rig = VirtualKCTestRig("VirtualKCRig.fmu")
        try:
            test = CreateKCTest("3.3", workbook=WORKBOOK)
            result = rig.run(test)
        finally:
            rig.close()
        result.save_xml("resultfile.xml")
    finally:
        os.chdir(cwd)
    return result, folder


def test_the_operator_script_runs_and_its_xml_reads_back_the_same(operator_run):
    result, folder = operator_run
    ch57 = result.get_channel(57)
    assert result.channel(57).name == "FR rotation x" and ch57.shape == result.time.shape
    back = KCResult.read_xml(folder / "resultfile.xml")
    np.testing.assert_array_equal(back.time, result.time)
    np.testing.assert_array_equal(back.data, result.data)
    assert [c.number for c in back.channels] == [c.number for c in result.channels]
    assert dict(back.setup_offsets) == pytest.approx(dict(result.setup_offsets), nan_ok=True)
    # the loaded (left) wheels carry the aligning torque, the right ones none: the run is test 3.3
    assert np.ptp(result.get_channel("FL Mz")) > 100.0
    assert np.ptp(result.get_channel("FR Mz")) < 1e-6 * np.ptp(result.get_channel("FL Mz")) + 1e-6


@pytest.mark.parametrize("suffix", [".xml", ".csv", ".mat", ".mf4"])
def test_save_and_load_by_suffix_keep_every_sample_and_the_metrics(operator_run, tmp_path, suffix):
    result, _ = operator_run
    path = result.save(tmp_path / f"r{suffix}")
    back = KCResult.load(path)
    np.testing.assert_array_equal(back.data, result.data)
    reader = {".xml": KCResult.read_xml, ".csv": KCResult.read_csv, ".mat": KCResult.read_mat,
              ".mf4": KCResult.read_mdf}[suffix]
    np.testing.assert_array_equal(reader(path).data, result.data)
    a, b = standard_metrics(result), standard_metrics(back)
    np.testing.assert_allclose(a["value"].to_numpy(float), b["value"].to_numpy(float), rtol=1e-12, equal_nan=True)


def test_the_format_methods_write_their_format_whatever_the_suffix(operator_run, tmp_path):
    result, _ = operator_run
    for save, read in ((result.save_xml, KCResult.read_xml), (result.save_csv, KCResult.read_csv),
                       (result.save_mat, KCResult.read_mat), (result.save_mdf, KCResult.read_mdf)):
        path = save(tmp_path / f"{save.__name__}.dat")
        np.testing.assert_array_equal(read(path).data, result.data)
