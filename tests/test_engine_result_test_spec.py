"""A result carries the test it was run from (metadata ``test_spec``), in every file format, so that
its plots, metrics and reports rebuild the test without the workbook."""

from __future__ import annotations

from pathlib import Path

import pytest

from kcengine import CreateKCTest, KCResult, KcrigError, VirtualKCTestRig
from kcengine.analysis.plot_set import quantity, standard_plots
from kcengine.results import files as resultfiles
from kcengine.spec.kctest import KCTest

WORKBOOK = Path(__file__).resolve().parents[1] / "workbooks" / "KC_TestSpec.xlsx"


@pytest.fixture(scope="module")
def run() -> tuple[KCTest, KCResult]:
    # A changed copy: nothing the workbook's row says could stand in for what the result carries.
    test = CreateKCTest("1.1", workbook=WORKBOOK).replace(cycles=1, amplitude=0.45, weight_FR=0.0, weight_RL=0.0, weight_RR=0.0)
    with VirtualKCTestRig() as rig:
        return test, rig.run(test)


@pytest.mark.parametrize("suffix", [".csv", ".mat", ".mf4", ".xml"])
def test_every_format_carries_the_test(run: tuple[KCTest, KCResult], tmp_path: Path, suffix: str) -> None:
    test, result = run
    assert KCTest.from_result(result) == test
    back = resultfiles.load(resultfiles.save(result, tmp_path / f"r{suffix}"))
    rebuilt = KCTest.from_result(back)
    assert rebuilt == test
    assert rebuilt.amplitude == 0.45 and rebuilt.loaded_corners() == ("FL",)


def test_plots_of_the_rebuilt_test_find_their_quantities(run: tuple[KCTest, KCResult]) -> None:
    test, result = run
    plots = standard_plots(KCTest.from_result(result))
    # lateral compliance, only FL loaded: toe and camber against FL's pad Fy, front axle only
    assert [p.title for p in plots] == ["Front toe vs pad lateral force", "Front camber vs pad lateral force"]
    for p in plots:
        for line in p.lines:
            assert line.label == "FL"
            x, y = quantity(result, test, line.x), quantity(result, test, line.y)
            assert x is not None and y is not None and x.shape == y.shape == result.time.shape


def test_a_result_without_its_test_says_so() -> None:
    bare = KCResult.from_channels([0.0, 0.01], {"FL toe": [0.0, 0.1]}, metadata={"test_no": "9.9"})
    with pytest.raises(KcrigError, match=r"9\.9: the result carries no test_spec"):
        KCTest.from_result(bare)
