"""Figures, animations and the HTML viewer drawn from a (synthetic) results file."""

from __future__ import annotations

import base64
import html
import json
import re
import shutil
import subprocess
import tempfile
import warnings

import numpy as np
import pytest
from PIL import Image

import _fake_results as fake
from flexitube.case import Case
from flexitube.case.runner import run_case
from flexitube.errors import ParameterError
from flexitube.io.netcdf import ResultsWriter, load
from flexitube.viz._viewer_template import TEMPLATE as _TEMPLATE
from flexitube.viz.animate import animate, frame_indices, playback_indices
from flexitube.viz.plots import (
    KINDS,
    drawing_frame,
    drift_velocity,
    figure,
    plot_snapshots,
    project,
    save_figure,
    snapshot_times,
    time_labels,
    view_basis,
)
from flexitube.viz.viewer import TUBE_RGB, grid_step, render_page, viewer_data, write_viewer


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
    # the test's reader (imageio-ffmpeg's read_frames) forks its ffmpeg, which warns in a
    # process where JAX runs; the export itself does not (test_mp4_after_jax_started_...)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="os.fork", category=RuntimeWarning)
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


def test_mp4_after_jax_started_forks_nothing(results, tmp_path):
    """Encoding an MP4 in a process where JAX runs (a notebook after a simulation) gives no
    "os.fork() ... JAX ... deadlock" warning: ffmpeg is spawned, not forked with Python in
    the child."""
    import warnings

    pytest.importorskip("imageio_ffmpeg")
    from flexitube._jax import jnp

    jnp.ones(3).block_until_ready()  # JAX's backend (and its fork warning) is up
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = animate(load(results), tmp_path / "a.mp4", max_frames=10)
    assert not [w for w in caught if "fork" in str(w.message)], [str(w.message) for w in caught]
    # an MP4 (its frames are decoded in test_gif_and_mp4; a reader here would fork itself)
    data = path.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 2000


def _results(path, *, move=None, attrs=None, t_end=2.0, dt=0.02):
    """A synthetic results file: the fake flutter, its positions mapped by ``move(t, pos)``
    (m), with extra global attributes (a recorded case, a wave speed)."""
    path.mkdir(parents=True, exist_ok=True)
    times = np.arange(0.0, t_end + 0.5 * dt, dt)
    static = fake.static(12)
    if move is not None:
        static["reference_position"] = move(0.0, static["reference_position"])
    w = ResultsWriter(path / "results.nc", static=static,
                      attrs={"tube_length": fake.L, "title": "synthetic", **(attrs or {})})
    for chunk in fake.chunks(times, 12, chunk=20):
        if move is not None:
            chunk["position"] = np.stack([move(t, p) for t, p in zip(chunk["time"],
                                                                     chunk["position"],
                                                                     strict=True)])
        w.append(chunk)
    w.close("completed")
    return load(path)


def _drawn(ax):
    """(x, y) of every drawn curve of a snapshot axes, m."""
    return [(ln.get_xdata(), ln.get_ydata()) for ln in ax.get_lines()]


def test_comoving_frame_removes_a_uniform_drift(tmp_path):
    # the material of a travelling wave slides at -8 m/s: 16 m over the run
    def drift(t, p):
        return p + np.array([-8.0 * t, 0.0, 0.0])

    ds = _results(tmp_path, move=drift, attrs={"wave_speed_m_s": 8.0})
    np.testing.assert_allclose(drift_velocity(ds), [-8.0, 0.0, 0.0], atol=1e-9)
    lab = plot_snapshots(ds, frame="lab")
    span_lab = np.ptp(np.concatenate([x for x, _ in _drawn(lab)]))
    ax = plot_snapshots(ds)  # a travelling wave: co-moving by default
    span = np.ptp(np.concatenate([x for x, _ in _drawn(ax)]))
    assert span_lab > 10 and span == pytest.approx(fake.L, abs=1e-9)
    assert "co-moving frame" in ax.get_title() and "8 m/s" in ax.get_title()
    assert "co-moving" not in lab.get_title()
    # the drawn curves are the positions less the drift, in the view plane
    fr = drawing_frame(ds, "comoving")
    t = ds["time"].values
    idx = snapshot_times(ds, 8)
    p = (ds["position"].values + 8.0 * t[:, None, None] * np.array([1.0, 0, 0])) @ fr.basis.T
    np.testing.assert_allclose(_drawn(ax)[-1][1], p[idx[-1], :, 1], atol=1e-9)
    # not a wave: the laboratory frame unless asked
    plain = _results(tmp_path / "plain", move=drift)
    assert drawing_frame(plain).note == ""
    assert "co-moving" in drawing_frame(plain, "comoving").note


def test_exaggeration_scales_the_displacement_from_the_reference(results):
    ds = load(results)
    ax = plot_snapshots(ds, count=4, exaggerate=50)
    lines = ax.get_lines()
    assert lines[0].get_label() == "reference shape" and len(lines) == 6
    ref = ds["reference_position"].values @ view_basis(ds).T
    p = project(ds)
    idx = snapshot_times(ds, 4)
    for line, i in zip(lines[2:], idx, strict=True):
        np.testing.assert_allclose(line.get_ydata() - ref[:, 1], 50 * (p[i, :, 1] - ref[:, 1]),
                                   atol=1e-12)
    np.testing.assert_allclose(lines[0].get_ydata(), ref[:, 1])
    assert "displacement from the reference shape ×50" in ax.get_title()
    with pytest.raises(ParameterError, match="^--exaggerate: must be in"):
        figure(ds, "snapshots", exaggerate=0.0)
    with pytest.raises(ParameterError, match="^--frame: must be one of auto, lab, comoving"):
        figure(ds, "snapshots", frame="wave")


def test_legend_names_the_time_of_every_curve(results):
    ds = load(results)
    ax = plot_snapshots(ds, count=8)
    lines = ax.get_lines()
    texts = [x.get_text() for x in ax.get_legend().get_texts()]
    assert len(texts) == len(lines) == 9 and len(set(texts)) == 9  # the start and 8 snapshots
    t = ds["time"].values
    idx = snapshot_times(ds, 8)
    for text, i in zip(texts[1:], idx, strict=True):
        assert abs(float(text.split("=")[1].split()[0]) - t[i]) < 0.5 * np.diff(t).min()
    assert time_labels([12.02, 12.04, 12.06]) == ["t = 12.02 s", "t = 12.04 s", "t = 12.06 s"]
    assert time_labels([0.0, 0.5, 1.0]) == ["t = 0.0 s", "t = 0.5 s", "t = 1.0 s"]


def test_energy_figure_gives_each_energy_its_own_axes(results):
    ds = load(results)
    fig = figure(ds, "energy")
    axes = fig.get_axes()
    titles = [ax.get_title(loc="left") for ax in axes]
    # the fake has no gravity: kinetic, elastic, total and the budget error
    assert len(axes) == 4 and all(len(ax.get_lines()) == 1 for ax in axes)
    assert titles[0].startswith("kinetic") and titles[1].startswith("elastic")
    assert titles[3].startswith("energy-budget error")
    assert all(ax.get_ylabel() == "energy (J)" for ax in axes)
    np.testing.assert_allclose(axes[1].get_lines()[0].get_ydata(), ds["energy_elastic"].values)
    budget = (ds["energy_total"] - ds["energy_inflow_work"] - ds["energy_load_work"]
              + ds["energy_dissipated"]).values
    np.testing.assert_allclose(axes[3].get_lines()[0].get_ydata(), budget - budget[0])


GRAVITY_CASE = '[loads]\ngravity = [0.0, 0.0, -9.81]\n'


def test_gravity_points_down_the_page(tmp_path):
    # a hose hanging from the origin along -z, swinging in x (the fake flutter turned down)
    def hang(t, p):
        return np.stack([p[:, 1], 0 * p[:, 0], -p[:, 0]], axis=1)

    ds = _results(tmp_path, move=hang, attrs={"case_resolved": GRAVITY_CASE})
    fr = drawing_frame(ds)
    np.testing.assert_allclose(fr.basis @ np.array([0.0, 0.0, -1.0]), [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(np.abs(fr.basis[0]), [1, 0, 0], atol=1e-9)  # swing plane
    ax = plot_snapshots(ds)
    for _, y in _drawn(ax):
        assert y[0] == pytest.approx(0.0) and y[-1] == pytest.approx(-fake.L)  # hangs down
    assert "gravity" in ax.get_title() and ax.get_ylabel() == "vertical, up (m)"
    # without gravity the same run is drawn in its own plane, tube axis along the page
    flat = drawing_frame(_results(tmp_path / "g0", move=hang))
    np.testing.assert_allclose(np.abs(flat.basis[0]), [0, 0, 1], atol=1e-9)
    # a horizontal tube under gravity is seen from the side, running to the right
    side = drawing_frame(_results(tmp_path / "h", attrs={"case_resolved": GRAVITY_CASE}))
    np.testing.assert_allclose(side.basis[1], [0, 0, 1], atol=1e-12)
    assert side.basis[0, 0] > 0.999  # along the tube (tilted by its flutter's 0.1 m in y)


def test_viewer_grid_spacing_is_round_and_stated(results, tmp_path):
    assert [grid_step(x) for x in (1.0, 0.32, 17.0, 3e-3)] == pytest.approx(
        [0.1, 0.05, 2.0, 5e-4])
    ds = load(results)
    data = viewer_data(ds, 20)
    assert data["grid_step"] == pytest.approx(0.1) and data["grid_label"] == "grid 0.1 m"
    page = write_viewer(ds, tmp_path / "view.html", max_frames=20).read_text()
    assert "D.grid_step" in page and '"grid_label": "grid 0.1 m"' in page
