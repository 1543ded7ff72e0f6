"""Offscreen videos: frames read back, the beam follows the line of sight, errors leave no file.

Every test that renders skips (with the reason) only if no GL backend works here.
"""

import math
import os
import sys

import numpy as np
import pytest
from helpers import fresh_python, read_video, scenario

from uwoc_mj.errors import UserInputError
from uwoc_mj.outputs.gl import select_gl_backend_env
from uwoc_mj.outputs.video import (
    FrameRenderer,
    power_rgb,
    relative_power,
    render_video,
    trace_rows,
)
from uwoc_mj.sim.loop import TRACE_COLUMNS, ClosedLoop, FrameLog
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}


@pytest.fixture(scope="module")
def swaying_run():
    """2.5 s of a transmitter swaying 0.5 m sideways with a 4 s period, frames at 10 fps."""
    s = scenario(duration_s=2.5, transmitter={
        "drift": {"kind": "sway", "amplitude_m": [0.0, 0.5, 0.0], "period_s": 4.0}})
    world = World(s)
    frames = FrameLog(10.0)
    loop = ClosedLoop(world, np.random.default_rng(s.seed))
    loop.run(frames=frames)
    times, qpos = frames.arrays()
    return world, times, qpos, {name: loop.trace.column(name) for name in TRACE_COLUMNS}


def test_video_has_one_frame_per_state_at_the_asked_size_and_shows_the_sway(
        backend, swaying_run, tmp_path):
    world, times, qpos, trace = swaying_run
    out = tmp_path / "video.mp4"
    calls = []
    stats = render_video(world.model, times, qpos, trace, out, camera="overview", width=320,
                         height=240, fps=10.0, progress=lambda i, n: calls.append((i, n)))
    frames, _ = read_video(out)
    n = len(times)
    assert n == 26  # t = 0, 0.1, ..., 2.5 s
    assert len(frames) == n
    assert all(f.shape == (240, 320, 3) for f in frames)
    assert calls == [(i, n) for i in range(n)]
    assert stats["frames"] == n and stats["backend"] == backend
    assert stats["seconds_of_video"] == pytest.approx(n / 10.0)
    assert stats["frames_per_s"] > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["video.mp4"]  # no partial file
    # H.264 in MP4, yuv420p, at the asked rate: what browsers and slides play.
    import av

    with av.open(str(out)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert stream.codec_context.pix_fmt == "yuv420p"
        assert float(stream.average_rate) == pytest.approx(10.0)
    # The transmitter moved about 0.25 m sideways: the right half of the picture (the TX, the beam;
    # away from the text box) changes well beyond the codec's noise.
    first, last = (f[:, 160:].astype(float) for f in (frames[0], frames[-1]))
    assert np.mean(np.abs(last - first)) > 0.5
    second = frames[1][:, 160:].astype(float)
    assert np.mean(np.abs(second - first)) < np.mean(np.abs(last - first))


def test_the_video_has_the_frames_colours_not_their_channels_swapped(backend, tmp_path):
    """Videos are encoded from the renderer's RGB buffer: decoded (BGR, by OpenCV) they must
    match the BGR frame within the codec's noise, and swapping red and blue must not."""
    world = World(scenario(duration_s=1.0, **STILL))
    trace = _one_step_trace(1)
    qpos = np.stack([world.start_qpos] * 3)
    out = tmp_path / "v.mp4"
    render_video(world.model, np.zeros(3), qpos, trace, out, width=320, height=240, fps=10.0,
                 crf=10)
    decoded = read_video(out)[0][1].astype(float)
    with FrameRenderer(world.model, trace, width=320, height=240) as renderer:
        expected = renderer.frame(world.start_qpos, 0.0).astype(float)
    same = np.mean(np.abs(decoded - expected))
    swapped = np.mean(np.abs(decoded - expected[..., ::-1]))
    assert same < 4.0 and swapped > 3 * same, (same, swapped)


def _pixel(model, data, cam, point, width, height):
    """(column, row) of a world point in the image of a perspective camera."""
    rot = data.cam_xmat[cam].reshape(3, 3)  # columns: camera x (right), y (up), z (backward)
    local = rot.T @ (point - data.cam_xpos[cam])
    f = 0.5 * height / math.tan(math.radians(model.cam_fovy[cam]) / 2)
    return 0.5 * width + f * local[0] / -local[2], 0.5 * height - f * local[1] / -local[2]


def _one_step_trace(los):
    return {"t_s": np.array([0.0]), "v_d": np.array([5.0]), "phi_rad": np.array([0.02]),
            "los": np.array([float(los)]), "pointing_loss_db": np.array([0.0]),
            "in_view": np.array([float(los)]), "link_state": np.array([0.0 if los else 1.0]),
            "rate_bps": np.array([1e6 * los])}


def test_beam_is_drawn_when_the_line_of_sight_is_clear_and_not_when_blocked(backend):
    world = World(scenario(duration_s=1.0, **STILL))
    width, height = 480, 360
    images = {}
    for los in (1, 0):
        with FrameRenderer(world.model, _one_step_trace(los), camera="overview", width=width,
                           height=height) as renderer:
            images[los] = renderer.frame(world.start_qpos, 0.0).astype(int)
            data, cam = renderer.data, renderer.camera_id
    led = data.site_xpos[world.ids.tx_led_site]
    photodiode = data.site_xpos[world.ids.rx_photodiode_site]
    diff = np.abs(images[1] - images[0]).sum(axis=2)
    # Along the beam, past the red stub at the LED: every sample differs strongly.
    for s in np.linspace(0.3, 0.9, 13):
        u, v = _pixel(world.model, data, cam, led + s * (photodiode - led), width, height)
        assert diff[round(v), round(u)] > 60, (s, u, v)
    # Clear: the core there has the beam's colour (aligned, no pointing loss: yellow), through fog;
    # against the blocked picture's water, red and green rise, blue hardly.
    u, v = _pixel(world.model, data, cam, (led + photodiode) / 2, width, height)
    rise = images[1][round(v), round(u)] - images[0][round(v), round(u)]  # B, G, R
    assert rise[2] > 80 and rise[1] > 80 and rise[0] < 30, rise
    # Blocked: the short red stub at the LED instead.
    u, v = _pixel(world.model, data, cam, led + 0.02 * (photodiode - led), width, height)
    window = images[0][round(v) - 1: round(v) + 2, round(u) - 1: round(u) + 2]
    assert np.any((window[..., 2] > 120) & (window[..., 2] > 2 * window[..., 1])), window
    # Away from the beam's line and the text box, the two pictures are the same.
    a = np.array(_pixel(world.model, data, cam, led, width, height))
    c = np.array(_pixel(world.model, data, cam, photodiode, width, height))
    rows, cols = np.mgrid[0:height, 0:width]
    p = np.stack([cols, rows], axis=-1) - a
    t = np.clip((p @ (c - a)) / np.dot(c - a, c - a), 0.0, 1.0)
    distance = np.linalg.norm(p - t[..., None] * (c - a), axis=-1)
    far = (distance > 12) & ~((rows < 0.35 * height) & (cols < 0.45 * width))
    assert np.count_nonzero(diff[far]) == 0
    assert np.count_nonzero(diff[~far]) > 300
    # The text box says so: green "link UP" text, red "link BLOCKED" text.
    box = (slice(0, int(0.35 * height)), slice(0, int(0.45 * width)))

    def count(image, text_colour):
        g, r = image[box][..., 1], image[box][..., 2]
        return np.count_nonzero((g > 150) & (r < 120) if text_colour == "green"
                                else (r > 150) & (g < 100))

    assert count(images[1], "green") > 20 and count(images[1], "red") == 0
    assert count(images[0], "red") > 20 and count(images[0], "green") == 0


def test_frame_renderer_leaves_the_callers_model_unchanged(backend):
    world = World(scenario(duration_s=1.0, **STILL))
    size = (world.model.vis.global_.offwidth, world.model.vis.global_.offheight)
    with FrameRenderer(world.model, _one_step_trace(1), width=size[0] + 320,
                       height=size[1] + 180, shadows=True) as renderer:
        image = renderer.frame(world.start_qpos, 0.0)
    assert image.shape == (size[1] + 180, size[0] + 320, 3)
    assert (world.model.vis.global_.offwidth, world.model.vis.global_.offheight) == size


def test_unknown_camera_is_named_and_leaves_no_file(backend, swaying_run, tmp_path):
    world, times, qpos, trace = swaying_run
    out = tmp_path / "video.mp4"
    with pytest.raises(UserInputError, match=r"'periscope'.*overview, chase, rx_head_cam"):
        render_video(world.model, times, qpos, trace, out, camera="periscope", width=320,
                     height=240)
    assert list(tmp_path.iterdir()) == []


def test_interrupted_render_leaves_no_file(backend, swaying_run, tmp_path):
    world, times, qpos, trace = swaying_run

    def interrupt(i, n):
        if i == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_video(world.model, times, qpos, trace, tmp_path / "video.mp4", width=320,
                     height=240, progress=interrupt)
    assert list(tmp_path.iterdir()) == []


def test_lower_crf_gives_a_larger_file_and_a_bad_crf_is_refused(backend, swaying_run, tmp_path):
    world, times, qpos, trace = swaying_run
    sizes = {}
    for crf in (12, 35):
        out = tmp_path / f"v{crf}.mp4"
        render_video(world.model, times[:8], qpos[:8], trace, out, width=320, height=240,
                     crf=crf)
        sizes[crf] = out.stat().st_size
    assert sizes[12] > 1.5 * sizes[35]
    with pytest.raises(UserInputError, match="crf"):
        render_video(world.model, times[:2], qpos[:2], trace, tmp_path / "bad.mp4", width=320,
                     height=240, crf=99)
    assert not (tmp_path / "bad.mp4").exists() and not (tmp_path / "bad.partial.mp4").exists()


def test_odd_size_is_refused_before_anything_is_written(swaying_run, tmp_path):
    world, times, qpos, trace = swaying_run
    with pytest.raises(UserInputError, match="even"):
        render_video(world.model, times, qpos, trace, tmp_path / "v.mp4", width=321, height=240)
    assert list(tmp_path.iterdir()) == []


def test_frame_sees_the_last_control_step_at_or_before_it():
    t_s = np.arange(3) * 0.1  # 0, 0.1, 0.2 s
    times = np.array([0.0, 0.05, 0.3 - 0.2, 0.25, -0.01])  # 0.3 - 0.2 is just below 0.1
    assert trace_rows(t_s, times).tolist() == [0, 0, 1, 2, -1]


def test_power_colormap_runs_dark_blue_cyan_yellow():
    assert power_rgb(0.0) == pytest.approx((0.05, 0.15, 0.55))
    assert power_rgb(0.5) == pytest.approx((0.0, 0.85, 1.0))
    assert power_rgb(1.0) == pytest.approx((1.0, 0.95, 0.15))
    assert power_rgb(2.0) == power_rgb(1.0) and power_rgb(-1.0) == power_rgb(0.0)
    assert power_rgb(float("nan")) == power_rgb(0.0)
    # The beam's colour is the received power relative to aligned, from the pointing loss.
    assert relative_power(0.0) == 1.0 and relative_power(3.0103) == pytest.approx(0.5, rel=1e-4)
    assert relative_power(60.0) == pytest.approx(1e-6) and relative_power(float("nan")) == 0.0
    assert relative_power(float("inf")) == 0.0  # the channel's capped loss of a dark spot


def test_select_gl_backend_env_sets_egl_only_when_headless_and_unset(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    select_gl_backend_env()
    assert os.environ["MUJOCO_GL"] in ("egl", "osmesa")  # osmesa only if libEGL is missing
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    with monkeypatch.context() as patch:  # an explicit backend whose library loads: kept
        patch.setattr("uwoc_mj.outputs.gl._loadable", lambda names: True)
        select_gl_backend_env()
    assert os.environ["MUJOCO_GL"] == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setenv("DISPLAY", ":0")
    select_gl_backend_env()
    assert "MUJOCO_GL" not in os.environ


def test_what_draws_nothing_asks_mujoco_for_no_gl_unless_told_otherwise(monkeypatch):
    import uwoc_mj.outputs.gl as gl

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delitem(sys.modules, "mujoco")  # as in a fresh CLI process
    gl.select_gl_backend_env(renders=False)
    assert os.environ["MUJOCO_GL"] == "disable"
    monkeypatch.setenv("MUJOCO_GL", "osmesa")  # the user's choice stands (its library checked)
    monkeypatch.setattr(gl, "_loadable", lambda names: True)
    gl.select_gl_backend_env(renders=False)
    assert os.environ["MUJOCO_GL"] == "osmesa"


def test_select_gl_backend_env_runs_before_mujoco_is_imported():
    done = fresh_python("import sys, os\n"
                   "from uwoc_mj.outputs.gl import select_gl_backend_env\n"
                   "select_gl_backend_env()\n"
                   "print('mujoco' in sys.modules, os.environ['MUJOCO_GL'])")
    assert done.returncode == 0, done.stderr
    loaded, chosen = done.stdout.split()
    assert loaded == "False" and chosen in ("egl", "osmesa")


def test_failed_egl_falls_back_to_osmesa_or_says_what_was_tried_and_how_to_fix():
    # PyOpenGL set to OSMesa before mujoco is imported makes mujoco's EGL backend unusable, in
    # a fresh process: ensure_gl_backend must then try OSMesa in the same process.
    done = fresh_python("from uwoc_mj.outputs.gl import ensure_gl_backend, RenderingUnavailable\n"
                   "try:\n"
                   "    print('backend', ensure_gl_backend())\n"
                   "except RenderingUnavailable as error:\n"
                   "    print('unavailable', error)\n",
                   MUJOCO_GL="egl", PYOPENGL_PLATFORM="osmesa")
    assert done.returncode == 0, done.stderr
    if done.stdout.startswith("backend"):
        assert done.stdout.split()[1] == "osmesa"
    else:
        message = done.stdout
        assert "MUJOCO_GL=egl" in message and "MUJOCO_GL=osmesa" in message
        assert "apt-get install" in message and "libosmesa6" in message


@pytest.fixture(scope="module")
def six_second_run(tmp_path_factory):
    """A 6 s run folder of a swaying transmitter (uwoc-mj run)."""
    from uwoc_mj import runner

    out = tmp_path_factory.mktemp("window") / "run"
    runner.run_scenario(scenario(duration_s=6.0, transmitter={
        "drift": {"kind": "sway", "amplitude_m": [0.0, 0.5, 0.0], "period_s": 4.0}}), out)
    return out


def _counting_replays(monkeypatch):
    """Each replay's (control periods done, simulated time reached in s, trace rows held)."""
    from uwoc_mj import runner

    replays, simulate = [], runner.Run.simulate

    def counted(self, *args, **kwargs):
        try:
            return simulate(self, *args, **kwargs)
        finally:
            replays.append((self.loop.trace.rows, float(self.world.data.time),
                            len(self.loop.trace.data)))

    monkeypatch.setattr(runner.Run, "simulate", counted)
    return replays


def test_a_window_is_replayed_only_up_to_its_end_with_the_full_replays_frames(
        six_second_run, monkeypatch):
    from uwoc_mj import runner

    replays = _counting_replays(monkeypatch)
    _, s, full_trace, full = runner.rerun_for_frames(six_second_run, 10.0)
    _, _, trace, window = runner.rerun_for_frames(six_second_run, 10.0, (0.5, 1.0))
    period_s = s.controller.period_s
    # the whole run (6 s), then only up to the period that holds the 1.0 s frame
    assert replays[0][:2] == (round(6.0 / period_s), pytest.approx(6.0))
    ticks = math.floor(1.0 / period_s + 1e-9) + 1
    assert replays[1] == (ticks, pytest.approx(ticks * period_s), ticks)
    times, qpos = window.arrays()
    assert np.allclose(times, np.arange(5, 11) / 10.0)  # the window's frames only
    full_times, full_qpos = full.arrays()
    same = np.flatnonzero((full_times >= 0.5 - 1e-9) & (full_times <= 1.0 + 1e-9))
    assert np.array_equal(times, full_times[same])
    assert np.array_equal(qpos, full_qpos[same])  # bit for bit
    assert np.array_equal(window.mocap_array(), full.mocap_array()[same])
    assert np.array_equal(trace.filled, full_trace.filled[:ticks], equal_nan=True)


def test_render_of_a_window_replays_only_up_to_its_end(backend, six_second_run, tmp_path,
                                                       monkeypatch, capsys):
    from uwoc_mj.cli import main

    replays = _counting_replays(monkeypatch)
    clip = tmp_path / "clip.mp4"
    assert main(["render", str(six_second_run), "--out", str(clip), "--fps", "10",
                 "--from-s", "0.5", "--to-s", "1.0", "--size", "64x48"]) == 0
    (rows, reached_s, held), = replays
    assert reached_s <= 1.0 + 0.2 and held == rows < 60  # of the run's 6 s
    frames, _ = read_video(clip)
    assert len(frames) == 6  # t = 0.5, 0.6, ..., 1.0
    # a window past the run's end: refused before any replay
    assert main(["render", str(six_second_run), "--out", str(tmp_path / "late.mp4"),
                 "--from-s", "7", "--size", "64x48"]) == 2
    assert "expected a window inside the run's 0-6.00 s" in capsys.readouterr().err
    assert len(replays) == 1


def test_memory_of_a_replay_counts_its_window_not_the_run():
    from uwoc_mj.scenario import Scenario
    from uwoc_mj.sim.loop import memory_needed_bytes

    s = Scenario(duration_s=15530.0)
    period_s = s.controller.period_s
    ticks = math.floor(15530.0 / period_s + 1e-9)
    full = memory_needed_bytes(s, 30.0)
    window = memory_needed_bytes(s, 30.0, window_s=(1.0, 2.0))
    # by hand: the trace and its copy up to 2 s, the randomness of every period, 31 frames
    traced = math.floor(2.0 / period_s + 1e-9) + 1
    mocap = len(s.obstacles) + 2 * len(s.bubble_plumes) * 500
    frame_bytes = (24 + 3 * mocap + 1) * 8 * 2 + 250
    assert window == (traced * len(TRACE_COLUMNS) * 2 * 8 + ticks * 10 * 8
                      + 31 * frame_bytes)
    assert full == (ticks * (len(TRACE_COLUMNS) * 2 + 10) * 8
                    + (math.floor(15530.0 * 30.0) + 1) * frame_bytes)
    assert window < full / 10


def test_a_windows_replay_shows_its_progress_up_to_the_windows_end(six_second_run):
    import io

    from uwoc_mj import runner

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    runner.rerun_for_frames(six_second_run, 10.0, (2.0, 3.0), runner.Progress(stream))
    shown = stream.getvalue()
    assert "[run] simulated" in shown and "/3.1 s" in shown and "/6.0 s" not in shown
