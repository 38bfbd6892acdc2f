"""The printed report: a real PDF from real FMU runs, read back by poppler (pdfinfo, pdffonts,
pdftotext, pdftoppm: independent of matplotlib, which wrote it)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kcengine import CreateKCTest, VirtualKCTestRig
from kcengine.analysis.metrics import suite_metrics
from kcengine.analysis.plot_set import standard_plots
from kcengine.report import report_test, write_report
from kcengine.report.pages import Frame, overlay_boxes
from kcengine.results import files as resultfiles
from kcengine.results.formats.common import software_version

ROOT = Path(__file__).resolve().parents[1]
WORKBOOK = ROOT / "workbooks" / "KC_TestSpec.xlsx"
TESTS = ("0", "1.1", "4.1", "7.1")

pytestmark = pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="poppler-utils (pdftoppm) not installed")


@pytest.fixture(scope="module")
def runs():
    with VirtualKCTestRig() as rig:
        return [(t, rig.run(t)) for t in (CreateKCTest(n, workbook=WORKBOOK) for n in TESTS)]


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory) -> Path:
    return write_report([report_test(r) for _, r in runs], tmp_path_factory.mktemp("rep") / "report.pdf",
                        date="2026-12-17T00:00:00+00:00")


def _pages_text(pdf: Path) -> list[str]:
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], check=True, capture_output=True, text=True).stdout
    return text.split("\f")[:-1]


def _info(pdf: Path) -> dict[str, str]:
    out = subprocess.run(["pdfinfo", str(pdf)], check=True, capture_output=True, text=True).stdout
    return dict(line.split(":", 1) for line in out.splitlines() if ":" in line)


def test_pages_are_the_cover_metrics_one_per_test_with_plots_and_notes(report: Path, runs) -> None:
    pages = _pages_text(report)
    assert int(_info(report)["Pages"]) == len(pages)
    for k, text in enumerate(pages, 1):
        assert f"page {k} of {len(pages)}" in text
    assert "K&C report" in pages[0] and "kcrig example compact car" in pages[0]
    for test, _ in runs:
        assert re.search(rf"{re.escape(test.test_no)}\s+{re.escape(test.name)}", pages[0]), test.test_no
    overlay = [p for p in pages if " samples, ran " in p]
    with_plots = [t for t, _ in runs if standard_plots(t)]
    assert len(overlay) == len(with_plots) == 3  # test 0 (set-up) has no standard plots
    metrics = [p for p in pages if "K&C metrics" in p]
    assert pages[1] in metrics and re.search(r"^\s*Notes\s*$", pages[-1], re.M)
    assert len(pages) == 1 + len(metrics) + len(overlay) + 1


def test_the_cover_names_the_fmu_and_vehicle_by_checksum(report: Path, runs) -> None:
    import hashlib

    cover = _pages_text(report)[0]
    _, result = runs[0]
    fmu_digest = hashlib.sha256(Path(result.metadata["fmu"]).read_bytes()).hexdigest()
    assert f"sha256 {fmu_digest}" in cover
    assert f"sha256 {result.metadata['vehicle_sha256']}" in cover
    assert "2026-12-17T00:00:00+00:00" in cover


def test_the_metrics_table_prints_every_metric_of_the_results(report: Path, runs) -> None:
    text = "\n".join(p for p in _pages_text(report) if "K&C metrics" in p)
    frame = suite_metrics({t.test_no: r for t, r in runs})
    assert len(frame) > 20
    for row in frame.to_dict("records"):
        value = float(row["value"])
        shown = f"{value:.4g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.3e}"
        pattern = rf"^\s*{re.escape(str(row['test']))}\s+{re.escape(row['metric'][:20])}.*\s{re.escape(row['location'])}\s+.*{re.escape(shown)}\s*$"
        assert re.search(pattern, text, re.M), (row["test"], row["metric"], row["location"], shown)


def test_fonts_are_embedded(report: Path) -> None:
    out = subprocess.run(["pdffonts", str(report)], check=True, capture_output=True, text=True).stdout
    rows = out.splitlines()[2:]
    assert rows
    for row in rows:
        # columns: name type encoding emb sub uni object ID: emb is the fourth from the right
        assert row.split()[-5] == "yes", row


@pytest.mark.parametrize(("paper", "points"), [("a4", (595, 842)), ("letter", (612, 792))])
def test_paper_sizes(runs, tmp_path: Path, paper: str, points: tuple[int, int]) -> None:
    path = write_report([report_test(runs[1][1])], tmp_path / f"{paper}.pdf", paper=paper)
    w, h = (round(float(v)) for v in re.findall(r"[\d.]+", _info(path)["Page size"])[:2])
    assert (w, h) == points


def test_plot_areas_are_drawn(report: Path, runs, tmp_path: Path) -> None:
    pages = _pages_text(report)
    dpi = 50
    for test, _ in runs:
        plots = standard_plots(test)
        if not plots:
            continue
        number = next(k for k, p in enumerate(pages, 1)
                      if " samples, ran " in p and re.search(rf"^\s*Test {re.escape(test.test_no)}: ", p, re.M))
        stem = tmp_path / f"p{number}"
        subprocess.run(["pdftoppm", "-r", str(dpi), "-png", "-f", str(number), "-l", str(number), "-singlefile",
                        str(report), str(stem)], check=True)
        from PIL import Image

        image = np.asarray(Image.open(f"{stem}.png").convert("RGB")).astype(int)
        height, width, _ = image.shape
        for box in overlay_boxes(Frame("a4", "", "", ""), len(plots)):
            left, bottom, w, h = box
            x0, x1 = int(left * width) + 2, int((left + w) * width) - 2
            y0, y1 = int((1 - bottom - h) * height) + 2, int((1 - bottom) * height) - 2
            region = image[y0:y1, x0:x1]
            # the simulated lines' colours (matplotlib's C0 #1f77b4, C1 #ff7f0e: a symmetric car's right
            # wheel covers its left) are inside every plot's axes
            drawn = np.zeros(region.shape[:2], bool)
            for rgb in ([0x1F, 0x77, 0xB4], [0xFF, 0x7F, 0x0E]):
                drawn |= np.all(np.abs(region - np.array(rgb)) < 40, axis=-1)
            assert drawn.mean() > 0.002, (test.test_no, box)


def test_a_failed_write_keeps_the_old_report(runs, tmp_path: Path, monkeypatch) -> None:
    from kcengine.report import pdf as pdf_module

    target = tmp_path / "r.pdf"
    target.write_bytes(b"old report")

    def broken(*args, **kwargs):
        frame, pages = real(*args, **kwargs)

        def boom(fig, frame) -> None:
            raise RuntimeError("drawing failed")

        return frame, pages[:1] + [type(pages[0])("broken", boom)]

    real = pdf_module.report_pages
    monkeypatch.setattr(pdf_module, "report_pages", broken)
    with pytest.raises(RuntimeError, match="drawing failed"):
        write_report([report_test(runs[1][1])], target)
    assert target.read_bytes() == b"old report"
    assert [p.name for p in tmp_path.iterdir()] == ["r.pdf"]


def test_cli_reports_a_folder_of_result_files(runs, report: Path, tmp_path: Path) -> None:
    for test, result in runs:
        resultfiles.save(result, tmp_path / "results" / f"test_{test.test_no}.csv")
    out = tmp_path / "report.pdf"
    done = subprocess.run([sys.executable, "-m", "kcengine", "report", str(tmp_path / "results"), "-o", str(out)],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert f"report: {len(runs)} tests (0 compared with a measurement) -> {out}" in done.stdout
    # read back from the files (in test-number order from the folder), the same pages as from the runs
    footer = f"kcrig {software_version()}"
    assert [p.split(footer)[0] for p in _pages_text(out)][1:] == [p.split(footer)[0] for p in _pages_text(report)][1:]
    missing = subprocess.run([sys.executable, "-m", "kcengine", "report", str(tmp_path / "nope"), "-o", str(out)],
                             capture_output=True, text=True, cwd=ROOT)
    assert missing.returncode == 1 and "nope: expected a result file or a folder of them" in missing.stderr


def test_the_cover_draws_the_car_on_the_rig_from_a_geometry_run(runs, tmp_path: Path) -> None:
    from PIL import Image

    from kcengine.view.geometry import car_geometry

    with VirtualKCTestRig(geometry=True) as rig:
        setup = rig.run(CreateKCTest("0", workbook=WORKBOOK))
    geo_file = resultfiles.save(setup, tmp_path / "test_0_geometry.csv")
    plain = resultfiles.save(runs[1][1], tmp_path / "test_1.1.csv")
    out = tmp_path / "r.pdf"
    done = subprocess.run([sys.executable, "-m", "kcengine", "report", str(plain), "--picture", str(geo_file),
                           "-o", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "The car on the rig" in _pages_text(out)[0]
    # the data behind the picture: the wheel centres where the set-up put them
    entry = report_test(resultfiles.load(geo_file))
    expected = car_geometry(setup)
    for corner, point in expected.wheel_centres.items():
        assert np.allclose(entry.car.wheel_centres[corner], point, atol=1e-6)
    subprocess.run(["pdftoppm", "-r", "40", "-png", "-f", "1", "-l", "1", "-singlefile", str(out), str(tmp_path / "c")],
                   check=True)
    image = np.asarray(Image.open(tmp_path / "c.png").convert("RGB")).astype(int)
    lower = image[int(0.6 * image.shape[0]):int(0.93 * image.shape[0])]
    assert np.mean(np.any(lower < 200, axis=-1)) > 0.02  # the picture's lines in the lower part of the cover
    refused = subprocess.run([sys.executable, "-m", "kcengine", "report", str(plain), "--picture", str(plain),
                              "-o", str(tmp_path / "x.pdf")], capture_output=True, text=True, cwd=ROOT)
    assert refused.returncode == 1 and "expected a result with its geometry" in refused.stderr
