"""What the pictures show on a long docking approach: the overlay's numbers read what happened
(SI prefixes instead of rows of zeros), and the overview of a 20 m link sees both robots
through the haze (the camera's numbers: fog set in the GL context against each robot's depth
along the view, no pixels)."""

import math

import mujoco
import numpy as np
import pytest
from test_overview_camera import SHOWN_BODIES, SHOWN_SITES, _projected

from uwoc_mj.outputs.look import si_text
from uwoc_mj.outputs.video import FrameRenderer, overview_fog_shift_m
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.world import World

#: A docking approach (an AUV with a wide LED, 20 m -> 3 m onto a dock's bare photodiode).
DOCK = {"transmitter": {"position_m": [20.0, 0.0, 2.5],
                        "drift": {"kind": "path", "waypoints_m": [[12.0, 1.0, 2.3],
                                                                  [3.0, 0.3, 2.0]],
                                  "speed_m_s": 0.4, "loop": False}}}
DOCK_PATH_M = np.array([[20.0, 0.0, 2.5], [12.0, 1.0, 2.3], [3.0, 0.3, 2.0]])


@pytest.mark.parametrize(("value", "unit", "args", "text"), [
    (0.002, "V", (), "2.0 mV"), (-0.002, "V", (), "-2.0 mV"), (2.4e-6, "V", (), "2.4 uV"),
    (0.0999, "V", (), "100 mV"), (5.03, "V", (), "5.03 V"), (0.35, "V", (), "0.35 V"),
    (0.0, "V", (), "0.00 V"), (1e-15, "V", (), "1.0e-15 V"), (math.nan, "V", (), "n/a"),
    (1e4, "b/s", (6, 1), "10 kb/s"), (5e5, "b/s", (6, 1), "500 kb/s"),
    (999.6, "b/s", (6, 1), "1.0 kb/s"), (1.6e6, "b/s", (6, 1), "1.6 Mb/s"),
    (1.59e6, "b/s", (6, 1), "1.6 Mb/s"), (0.0, "b/s", (6, 1), "0.0 Mb/s")])
def test_a_value_reads_with_an_si_prefix_where_fixed_places_would_show_zeros(value, unit, args,
                                                                             text):
    assert si_text(value, unit, *args) == text


def _trace(n: int, v_d: float, rate_bps: float, path_m: np.ndarray) -> dict[str, np.ndarray]:
    idx = np.linspace(0, len(path_m) - 1, n)
    tx = np.stack([np.interp(idx, np.arange(len(path_m)), path_m[:, a]) for a in range(3)])
    return {"t_s": np.arange(n, dtype=float), "v_d": np.full(n, v_d), "phi_rad": np.zeros(n),
            "los": np.ones(n), "pointing_loss_db": np.zeros(n), "in_view": np.ones(n),
            "link_state": np.zeros(n), "rate_bps": np.full(n, rate_bps),
            "tx_x_m": tx[0], "tx_y_m": tx[1], "tx_z_m": tx[2]}


def test_the_overlay_shows_millivolts_and_kilobits_of_a_weak_slow_link(backend):
    world = World(from_dict(DOCK))
    with FrameRenderer(world.model, _trace(3, 0.002, 1e4, DOCK_PATH_M), width=320,
                       height=180) as renderer:
        lines = [text for text, _ in renderer._text_lines(1.0, 1)]
    assert "V_d = 2.0 mV" in lines and "DATA UP 10 kb/s" in lines


def _fog_kept(renderer: FrameRenderer, world: World) -> list[float]:
    """Each shown point's colour fraction left by the linear fog of the renderer's GL context,
    (fogEnd - depth) / (fogEnd - fogStart) clipped to 0..1, from MuJoCo's own camera pose."""
    m, d = world.model, world.data
    scene = mujoco.MjvScene(m, maxgeom=1000)
    mujoco.mjv_updateScene(m, d, mujoco.MjvOption(), mujoco.MjvPerturb(),
                           renderer.view(renderer.data), mujoco.mjtCatBit.mjCAT_ALL, scene)
    gl = scene.camera[0]
    pos, forward = np.array(gl.pos), np.array(gl.forward)
    context = renderer._renderer._mjr_context
    points = [d.xpos[m.body(name).id] for name in SHOWN_BODIES]
    points += [d.site_xpos[m.site(name).id] for name in SHOWN_SITES]
    return [float(np.clip((context.fogEnd - (p - pos) @ forward)
                          / (context.fogEnd - context.fogStart), 0.0, 1.0)) for p in points]


@pytest.mark.parametrize(("width", "height"), [(640, 360), (1280, 720)])
def test_the_overview_of_a_20_m_approach_sees_both_robots_through_the_haze(backend, width,
                                                                          height):
    world = World(from_dict(DOCK))
    with FrameRenderer(world.model, _trace(3, 0.002, 1e4, DOCK_PATH_M), width=width,
                       height=height) as renderer:
        renderer.frame(world.start_qpos, 0.0)
        cam = renderer.view(renderer.data)
        assert cam.distance > 15.0
        for x, y in _projected(world, cam, width / height):
            assert abs(x) < 0.95 and abs(y) < 0.95, (x, y)
        # as much of each robot's colour as the default 5 m link keeps (0.59), not fog only
        assert min(_fog_kept(renderer, world)) > 0.5
        assert renderer._scale == pytest.approx(cam.distance / math.hypot(3.0, 6.0))


def test_the_default_link_keeps_the_scenes_haze_and_beam(backend):
    world = World(from_dict({}))
    path = np.array([[5.0, 0.0, 2.0], [5.0, 0.0, 2.0]])
    with FrameRenderer(world.model, _trace(2, 5.0, 1e6, path), width=320,
                       height=180) as renderer:
        renderer.frame(world.start_qpos, 0.0)
        context = renderer._renderer._mjr_context
        extent = world.model.stat.extent
        assert (context.fogStart, context.fogEnd) == pytest.approx(
            (0.5 * extent, 2.0 * extent))  # scene.xml's map fogstart / fogend
        assert renderer._scale == 1.0 and min(_fog_kept(renderer, world)) > 0.5
    assert overview_fog_shift_m(math.hypot(3.0, 6.0)) == 0.0
    assert overview_fog_shift_m(20.0) == pytest.approx(20.0 - math.hypot(3.0, 6.0))


def _approach_run(duration_s: float, speed_m_s: float):
    from uwoc_mj.api.library import simulate
    drift = {**DOCK["transmitter"]["drift"], "speed_m_s": speed_m_s}
    return simulate(from_dict({**DOCK, "duration_s": duration_s,
                               "transmitter": {**DOCK["transmitter"], "drift": drift}}))


def _labelled(fig, label: str):
    return [ax for ax in fig.axes if ax.get_ylabel() == label]


def test_states_png_of_an_approach_draws_the_distance_and_the_margin():
    import scipy.optimize

    from uwoc_mj.optics.photodetector import required_snr, snr
    from uwoc_mj.outputs.plots import states_axes
    from uwoc_mj.sim.hardware import build_link

    run = _approach_run(2.0, 2.0)  # 20 m -> about 16 m: an approach
    trace = {name: np.asarray(run.trace[name]) for name in run.trace}
    link = build_link(run.scenario)
    sensitivity_w = link.sensitivity_w()
    # independently: the on-state power at which the detector's SNR meets the target BER's
    target = required_snr(run.scenario.channel.target_ber)
    root = scipy.optimize.brentq(lambda p: snr(link.data_detector, p) - target, 1e-15, 1.0,
                                 xtol=1e-30, rtol=1e-12)
    assert sensitivity_w == pytest.approx(root, rel=1e-9)
    fig = states_axes(trace, run.scenario, 30.0, sensitivity_w)
    (distance,) = _labelled(fig, "distance d (m)")
    np.testing.assert_array_equal(distance.lines[0].get_ydata(), trace["d_m"])
    (margin,) = _labelled(fig, "margin (dB)")
    with np.errstate(divide="ignore"):
        expected = 10.0 * np.log10(trace["received_power_w"] / root)
    np.testing.assert_allclose(margin.lines[0].get_ydata(), expected, rtol=1e-9, atol=1e-9)
    assert margin.lines[1].get_ydata()[0] == 0.0  # the target BER's line
    # far out of range: the data link is down wherever the margin is below 0 dB
    below = np.isfinite(expected) & (expected < 0.0)
    assert below.any() and not np.any(trace["link_up"][below] > 0.5)


def test_states_png_of_a_steady_link_has_no_distance_panel():
    from uwoc_mj.api.library import simulate
    from uwoc_mj.outputs.plots import STATES_PANELS, states_axes

    run = simulate("default", duration_s=1.0)
    trace = {name: np.asarray(run.trace[name]) for name in run.trace}
    fig = states_axes(trace, run.scenario, 30.0, 1e-8)
    assert not _labelled(fig, "distance d (m)")
    assert len(fig.axes) == len(STATES_PANELS) - 2  # no tilt, no distance


def test_the_video_of_a_long_link_makes_its_gl_context_once(backend, tmp_path, monkeypatch):
    """Framed on the first frame's state when it is made (render_video passes it), the
    renderer of a 20 m link makes its GL context once, with the fog moved back, where it
    was made at the scene's fog and again at the first frame; the frames are the same."""
    from uwoc_mj.outputs import video

    made = []
    real = video._make_renderer
    monkeypatch.setattr(video, "_make_renderer",
                        lambda *args: made.append(args[-1]) or real(*args))
    world = World(from_dict(DOCK))
    trace = _trace(3, 0.002, 1e4, DOCK_PATH_M)
    with FrameRenderer(world.model, trace, width=320, height=180) as late:
        before = late.frame(world.start_qpos, 0.0).copy()
    assert len(made) == 2 and made[0] == 0.0 < made[1]  # the scene's fog, then moved back
    made.clear()
    with FrameRenderer(world.model, trace, width=320, height=180,
                       first_qpos=world.start_qpos) as framed:
        assert len(made) == 1 and made[0] > 0.0
        assert np.array_equal(framed.frame(world.start_qpos, 0.0), before)
    assert len(made) == 1
    made.clear()
    video.render_video(world.model, np.array([0.0, 0.5]),
                       np.stack([world.start_qpos] * 2), trace, tmp_path / "v.mp4",
                       width=320, height=180, fps=2.0)
    assert len(made) == 1 and (tmp_path / "v.mp4").stat().st_size > 0
