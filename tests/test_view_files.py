"""The picture and animation files of kcengine.view and the ``kcrig view`` command, read back with other
libraries (Pillow for PNG and GIF, poppler's pdftoppm for PDF)."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from kcengine import VirtualKCTestRig
from kcengine.cli import main
from kcengine.plan.standard import bounce_schedule
from kcengine.results.files import load
from kcengine.view import ViewError, draw_car, write_animation, write_picture
from kcengine.view.files import FIGURE_SIZE, animation_samples
from tests.conftest import FMU_PATH, require_built

REPO_WORKBOOK = "workbooks/KC_TestSpec.xlsx"


@pytest.fixture(scope="module")
def bounce():
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py"), geometry=True) as rig:
        return rig.run(bounce_schedule(period_s=2.0, sample_rate=25.0))


def test_picture_files_png_and_pdf(bounce, tmp_path):
    png = write_picture(bounce, tmp_path / "car.png", dpi=50)
    with Image.open(png) as image:
        assert image.format == "PNG"
        assert image.size == (round(FIGURE_SIZE[0] * 50), round(FIGURE_SIZE[1] * 50))
        pixels = np.asarray(image.convert("L"))
        assert pixels.min() < 100 and pixels.max() > 200  # something drawn on a light background
    pdf = write_picture(bounce, tmp_path / "car.pdf", sample=-1, exaggerate=5.0)
    run = subprocess.run(["pdftoppm", "-r", "20", "-png", str(pdf), str(tmp_path / "page")], capture_output=True,
                         check=False)
    assert run.returncode == 0, run.stderr
    pages = sorted(tmp_path.glob("page*.png"))
    assert len(pages) == 1
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []  # no temporary left


def test_picture_png_bytes_for_embedding(bounce):
    import io

    from kcengine.view import picture_png

    data = picture_png(bounce, sample=2, size=(6.0, 4.0), dpi=50)
    with Image.open(io.BytesIO(data)) as image:
        assert image.format == "PNG" and image.size == (300, 200)


def test_gif_has_one_frame_per_stride_of_samples(bounce, tmp_path):
    stride = 7
    gif = write_animation(bounce, tmp_path / "bounce.gif", exaggerate=3.0, stride=stride, fps=5, dpi=30)
    with Image.open(gif) as image:
        assert image.format == "GIF"
        assert image.n_frames == math.ceil(len(bounce) / stride)
        assert image.info.get("duration") == 200  # 5 frames per second
        frames = []
        for k in (0, image.n_frames // 2):
            image.seek(k)
            frames.append(np.asarray(image.convert("L"), dtype=np.int16))
    assert np.abs(frames[1] - frames[0]).max() > 100  # the car moved (and the caption's time changed)
    assert list(animation_samples(bounce, stride)) == list(range(0, len(bounce), stride))
    assert len(animation_samples(bounce)) <= 100


def test_mp4_needs_ffmpeg(bounce, tmp_path):
    from matplotlib import animation

    target = tmp_path / "bounce.mp4"
    if animation.writers.is_available("ffmpeg"):
        write_animation(bounce, target, stride=20, dpi=30)
        assert target.stat().st_size > 0
    else:
        with pytest.raises(ViewError, match="ffmpeg"):
            write_animation(bounce, target, stride=20)
        assert not target.exists()
    assert list(tmp_path.iterdir()) == ([target] if target.exists() else [])


def test_bad_file_names_and_arguments(bounce, tmp_path):
    with pytest.raises(ViewError, match=r"\.png, \.pdf, \.svg"):
        write_picture(bounce, tmp_path / "car.jpg")
    with pytest.raises(ViewError, match=r"\.gif, \.mp4"):
        write_animation(bounce, tmp_path / "car.avi")
    with pytest.raises(ViewError, match="stride"):
        write_animation(bounce, tmp_path / "car.gif", stride=0)
    assert list(tmp_path.iterdir()) == []


def test_draw_car_into_a_region_of_a_figure(bounce):
    """As the report's cover would: the four views into one subfigure of a page, the data returned."""
    fig = Figure(figsize=(8.27, 11.69))
    top, bottom = fig.subfigures(2, 1)
    geometry = draw_car(bottom, bounce, sample=3)
    assert geometry.sample == 3
    assert len(bottom.axes) == 4 and len(top.axes) == 0
    assert [ax.name for ax in bottom.axes].count("3d") == 1
    assert all(ax.lines for ax in bottom.axes)
    single = Figure().add_subplot(projection="3d")
    draw_car(single, bounce)
    assert single.lines


def test_kcrig_run_geometry_then_kcrig_view(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["run", REPO_WORKBOOK, "--tests", "4.1", "--geometry", "--out", str(out), "--format", "mf4",
                 "--fmu", str(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")), "-q"])
    assert code == 0, capsys.readouterr().err
    result_file = out / "test_4.1.mf4"
    result = load(result_file)
    assert "FL upright pose x" in {ch.name for ch in result.channels}
    picture = tmp_path / "bump.png"
    assert main(["view", str(result_file), "--time", "15", "--exaggerate", "2", "-o", str(picture)]) == 0
    said = capsys.readouterr().out
    assert "sample 1500" in said and picture.is_file()  # 100 Hz: t = 15 s is sample 1500
    with Image.open(picture) as image:
        assert image.format == "PNG"
    gif = tmp_path / "bounce.gif"
    assert main(["view", str(result_file), "--stride", "1000", "-o", str(gif)]) == 0
    with Image.open(gif) as image:
        assert image.n_frames == math.ceil(len(result) / 1000)


def test_kcrig_view_of_a_result_without_geometry_says_how_to_get_it(tmp_path, capsys):
    with VirtualKCTestRig(require_built(FMU_PATH, ".venv/bin/python fmu/build.py")) as rig:
        plain = rig.run(bounce_schedule(period_s=1.0, sample_rate=10.0))
    path = plain.save(tmp_path / "plain.csv")
    assert main(["view", str(path), "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert "kcrig view: error:" in err and "--geometry" in err
    assert not (tmp_path / "x.png").exists()
    assert main(["run", REPO_WORKBOOK, "--tests", "4.1", "--geometry", "--write-back"]) == 1
    assert "--geometry" in capsys.readouterr().err


def test_an_animation_frame_is_the_picture_of_its_sample(bounce):
    """Frames move the first frame's lines: after the move they hold what a fresh drawing of that
    sample holds."""
    from kcengine.view import car_geometry, draw_geometry, move_view

    first, later = car_geometry(bounce, 0, exaggerate=3.0), car_geometry(bounce, len(bounce) // 2, exaggerate=3.0)
    moved = draw_geometry(Figure(), first)
    for view, lines in moved.items():
        move_view(lines, later, view)
    fresh = draw_geometry(Figure(), later)
    for view in fresh:
        for a, b in zip(moved[view], fresh[view], strict=True):
            data = (lambda line: np.array(line.get_data_3d())) if view == "3d" else (lambda line: np.array(line.get_data()))
            np.testing.assert_array_equal(data(a), data(b))
