"""Figures, animations and the HTML viewer drawn from a (synthetic) results file."""

from __future__ import annotations

import base64
import html
import json
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest
from PIL import Image

import _fake_results as fake
from flexitube.case import Case
from flexitube.case.runner import run_case
from flexitube.errors import ParameterError
from flexitube.io.netcdf import load
from flexitube.viz._viewer_template import TEMPLATE as _TEMPLATE
from flexitube.viz.animate import animate, frame_indices, playback_indices
from flexitube.viz.plots import (
    KINDS,
    figure,
    plot_snapshots,
    project,
    save_figure,
    snapshot_times,
    view_basis,
)
from flexitube.viz.viewer import TUBE_RGB, render_page, viewer_data, write_viewer


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    run_case(Case.from_dict({"title": "synthetic hose"}), out,
             engine=fake.FakeEngine(n_elements=12, t_end=3.0, dt_save=0.02))
    return out


def test_view_basis_is_axis_and_motion(results):
    ds = load(results)
    basis = view_basis(ds)
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.abs(basis[0]), [1, 0, 0], atol=1e-12)  # tube along x
    np.testing.assert_allclose(np.abs(basis[1]), [0, 1, 0], atol=1e-9)  # motion along y


@pytest.mark.parametrize("what", KINDS)
def test_every_plot_kind_draws_something(results, tmp_path, what):
    path = save_figure(load(results), tmp_path / f"{what}.png", what, dpi=50)
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    assert img.std() > 5  # not blank


def test_snapshot_lines_are_the_projected_positions(results):
    ds = load(results)
    ax = plot_snapshots(ds, count=4)
    p = project(ds)
    lines = ax.get_lines()
    # a limit cycle: four snapshots over its last period (0.4 s at 2.5 Hz), after the start
    assert len(lines) == 5 and lines[0].get_linestyle() == "--"
    np.testing.assert_allclose(lines[0].get_ydata(), p[0, :, 1])
    t = ds["time"].values
    idx = snapshot_times(ds, 4)
    assert t[-1] - t[idx[0]] <= 0.4 + 1e-9 and len(idx) == 4
    np.testing.assert_allclose(lines[-1].get_ydata(), p[idx[-1], :, 1])
    with pytest.raises(ParameterError, match="^--what: must be one of"):
        figure(ds, "pressure")


def test_gif_and_mp4(results, tmp_path):
    ds = load(results)
    gif = animate(ds, tmp_path / "a.gif", max_frames=12, fps=10)
    with Image.open(gif) as im:
        assert im.n_frames == 12 and im.size == (512, 320)
    pytest.importorskip("imageio_ffmpeg")
    import imageio_ffmpeg

    mp4 = animate(ds, tmp_path / "a.mp4", max_frames=12, fps=10)
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert tuple(meta["size"]) == (512, 320)
    assert sum(1 for _ in reader) == 12
    with pytest.raises(ParameterError, match=r"^--out: must end in .gif or .mp4"):
        animate(ds, tmp_path / "a.avi")
    part = animate(ds, tmp_path / "part.gif", fps=10, start=2.0)  # the last second
    with Image.open(part) as im:
        assert im.n_frames == 11
    with pytest.raises(ParameterError, match="^--start: no saved state"):
        animate(ds, tmp_path / "none.gif", start=99.0)
    np.testing.assert_array_equal(frame_indices(10, 4), [0, 3, 6, 9])
    t = np.arange(0.0, 2.0001, 0.01)  # 2 s saved every 10 ms
    idx, speed = playback_indices(t, 25, 300)  # real time: every 40 ms
    assert len(idx) == 51 and speed == pytest.approx(1.0) and idx[1] == 4
    idx, speed = playback_indices(t, 25, 26)  # too many: twice as fast
    assert len(idx) == 26 and speed == pytest.approx(2.0)


def test_viewer_is_self_contained_and_holds_the_frames(results, tmp_path):
    ds = load(results)
    page = write_viewer(ds, tmp_path / "view.html", max_frames=40).read_text()
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", page)  # nothing to fetch
    assert "synthetic hose" in page
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    pos = np.frombuffer(base64.b64decode(data["positions"]), "<f4").reshape(
        data["n_frames"], data["n_nodes"], 3)
    idx = frame_indices(ds.sizes["time"], 40)
    np.testing.assert_allclose(pos, ds["position"].values[idx], atol=1e-6)
    assert data["times"] == pytest.approx(ds["time"].values[idx])
    assert viewer_data(ds, 5)["n_frames"] == 5


def test_viewer_page_cannot_be_broken_by_its_title(results, tmp_path):
    # a title that would end or comment out the script, or be substituted a second time
    title = 'evil <!--<script> __DATA__ __TITLE__ </script> & "end"'
    ds = load(results)
    ds.attrs["title"] = title
    page = write_viewer(ds, tmp_path / "view.html", max_frames=5).read_text()
    template = _TEMPLATE
    # the page's markup is the template's: no tag, comment or payload added by the title
    for token in ("<script", "</script", "<!--", "const D = ", "<title>"):
        assert page.count(token) == template.count(token), token
    assert re.search(r"<title>(.*?)</title>", page).group(1) == (
        html.escape(title) + " — flexitube viewer")
    data = json.loads(re.search(r"const D = (\{.*?\});\n", page).group(1))
    assert data["title"] == title and data["n_frames"] == 5


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(url: str, out) -> np.ndarray:
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", f"--screenshot={out}",
             "--window-size=800,600", "--virtual-time-budget=3000", url],
            check=True, capture_output=True, timeout=120,
        )
    return np.asarray(Image.open(out).convert("RGB"), dtype=int)


def tube_pixels(img: np.ndarray) -> np.ndarray:
    return np.all(np.abs(img - np.array(TUBE_RGB)) <= 25, axis=-1)


@pytest.mark.skipif(CHROMIUM is None, reason="needs Chromium (apt-get install -y chromium)")
def test_viewer_renders_the_tube_in_headless_chromium(results, tmp_path):
    page = write_viewer(load(results), tmp_path / "view.html", max_frames=60)
    url = page.resolve().as_uri()
    last = tube_pixels(screenshot(url, tmp_path / "last.png"))
    first = tube_pixels(screenshot(url + "#frame=0", tmp_path / "first.png"))
    assert last.sum() > 500 and first.sum() > 500  # the tube was drawn
    # frame 0 is straight, the last frame is bent: the drawn tube differs
    assert (last ^ first).sum() > 100


def test_mp4_without_ffmpeg_is_a_clear_error(results, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # as if not installed
    with pytest.raises(ParameterError, match="^--out: MP4 needs ffmpeg: pip install"):
        animate(load(results), tmp_path / "a.mp4")


@pytest.mark.parametrize("step, decimals", [(0.02, 2), (0.025, 3), (0.5, 1), (2.0, 0),
                                            (1 / 3, 3), (1e-4, 4), (0.1, 1)])
def test_time_decimals_follow_the_save_interval(step, decimals):
    from flexitube.viz.viewer import time_decimals

    t = np.cumsum(np.full(200, step)) - step  # accumulated, as a run's clock is
    assert time_decimals(t) == decimals


def test_viewer_times_are_rounded_to_the_save_interval(results):
    data = viewer_data(load(results), max_frames=300)  # saved every 0.02 s over 3 s
    assert data["time_decimals"] == 2
    times = data["times"]
    assert all(len(repr(x)) <= 4 for x in times), [x for x in times if len(repr(x)) > 4]
    assert times[0] == 0.0 and times[-1] == 3.0 and 2.8 in times
    page = render_page(data)
    assert "toFixed(D.time_decimals)" in page and "toFixed(3)" not in page


@pytest.mark.skipif(CHROMIUM is None, reason="needs Chromium (apt-get install -y chromium)")
def test_viewer_shows_the_time_with_the_save_interval_decimals(results, tmp_path):
    page = write_viewer(load(results), tmp_path / "view.html", max_frames=300)
    with tempfile.TemporaryDirectory() as profile:
        dom = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", "--virtual-time-budget=2000", "--dump-dom",
             page.resolve().as_uri() + "#frame=140"],
            check=True, capture_output=True, text=True, timeout=120).stdout
    assert re.search(r'<span id="time"[^>]*>t = 2\.80 s</span>', dom), dom[-500:]
