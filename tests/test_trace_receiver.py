"""Where the receiver was: the trace's receiver position columns (``rx_x_m``, ``rx_y_m``,
``rx_z_m``), and the pictures that draw it from them (geometry.png, the Rerun scene, the
video's framing)."""

import numpy as np
import pytest

from uwoc_mj.resources import find_scenario
from uwoc_mj.scenario import load, with_overrides
from uwoc_mj.sim.loop import TRACE_COLUMNS, ClosedLoop, FrameLog
from uwoc_mj.sim.world import World

RX = ("rx_x_m", "rx_y_m", "rx_z_m")


def _run(name: str, duration_s: float, fps: float | None = None):
    """(world, scenario, trace columns, MuJoCo's xpos of the gimbal's pan link at each tick,
    frames)."""
    s = with_overrides(load(find_scenario(name)), duration_s=duration_s, where=name)
    world = World(s)
    loop = ClosedLoop(world, np.random.default_rng(s.seed))
    body = world.model.body("rx_pan_link").id
    xpos = []
    loop.after_tick.append(lambda lp, k: xpos.append(lp.world.data.xpos[body].copy()))
    frames = None if fps is None else FrameLog(fps)
    trace = loop.run(frames=frames)
    columns = {name: trace.column(name) for name in TRACE_COLUMNS}
    return world, s, columns, np.array(xpos), frames


@pytest.fixture(scope="module")
def floating():
    """floating_receiver.toml for 4 s: its hull drifts with the 5 cm/s current."""
    return _run("floating_receiver", 4.0, fps=10.0)


def test_a_floating_receivers_trace_has_its_position_as_mujoco_puts_it(floating):
    """Each row's receiver position is MuJoCo's xpos of the gimbal (its pan link, on the
    hull's free joint) at that tick, to the bit; the hull moves by centimetres in 4 s."""
    _, _, trace, xpos, _ = floating
    path = np.stack([trace[name] for name in RX], axis=1)
    assert path.shape == xpos.shape == (40, 3)
    np.testing.assert_array_equal(path, xpos)
    assert np.ptp(path[:, 1]) > 0.01  # the current pushes it along y
    assert np.isfinite(trace["rx_roll_rad"]).all()  # its attitude beside it


def test_a_bluerov2_receiver_is_traced_at_its_gimbal_not_its_hulls_centre():
    """bluerov2_waves.toml's receiver rides a BlueROV2, whose hull origin sits 0.42 m from
    the gimbal: the trace follows the gimbal, which starts at receiver.position_m."""
    world, s, trace, xpos, _ = _run("bluerov2_waves", 2.0)
    path = np.stack([trace[name] for name in RX], axis=1)
    np.testing.assert_array_equal(path, xpos)
    np.testing.assert_allclose(path[0], s.receiver.position_m, rtol=0, atol=1e-12)
    hull = world.data.xpos[world.ids.rx_base_body]
    assert np.linalg.norm(hull - path[-1]) > 0.3


def test_a_fixed_receivers_position_is_its_scenario_position_all_run():
    _, s, trace, xpos, _ = _run("default", 1.0)
    path = np.stack([trace[name] for name in RX], axis=1)
    np.testing.assert_array_equal(path, xpos)
    np.testing.assert_array_equal(path, np.tile(s.receiver.position_m, (len(path), 1)))


def test_the_geometry_plot_draws_the_receiver_where_it_was(floating):
    """The receiver's path is the trace's, its markers sit at the pointing instants' rows,
    each pointing line starts there, and the field-of-view wedge at the worst step's row."""
    from matplotlib.patches import Wedge

    from uwoc_mj.outputs.plots import geometry_axes, pointing_lines

    _, s, trace, _, _ = floating
    path = np.stack([trace[name] for name in RX], axis=1)
    fig = geometry_axes(trace, s, half_fov_deg=30.0)
    steps, ends = pointing_lines(trace, path)
    worst = int(np.nanargmax(np.abs(trace["off_axis_rad"])))
    for ax, (h, v) in zip(fig.axes[:2], ((0, 1), (0, 2)), strict=True):
        lines = {line.get_label(): line.get_xydata() for line in ax.lines}
        np.testing.assert_array_equal(lines["receiver path"], path[:, [h, v]])
        np.testing.assert_array_equal(lines["receiver at the pointing instants"],
                                      path[steps][:, [h, v]])
        beams = [line.get_xydata() for line in ax.lines if line.get_color() == "tab:orange"]
        np.testing.assert_array_equal([b[0] for b in beams], path[steps][:, [h, v]])
        np.testing.assert_allclose([b[1] for b in beams], ends[:, [h, v]], atol=1e-12)
        (wedge,) = [p for p in ax.patches if isinstance(p, Wedge)]
        np.testing.assert_array_equal(wedge.center, path[worst, [h, v]])


def test_a_trace_without_the_receivers_columns_draws_it_at_its_start(floating):
    """A run folder written before the columns: the receiver at receiver.position_m."""
    from uwoc_mj.outputs.plots import geometry_axes

    _, s, trace, _, _ = floating
    old = {name: values for name, values in trace.items() if name not in RX}
    ax = geometry_axes(old, s).axes[0]
    (marker,) = [line.get_xydata() for line in ax.lines if line.get_label() == "receiver"]
    np.testing.assert_array_equal(marker[0], s.receiver.position_m[:2])


def test_the_recording_poses_a_floating_receiver_along_its_traced_path(floating, tmp_path):
    """The Rerun scene: the gimbal (``world/rx_pan_link``) posed at each frame where the
    trace says the receiver was (frames at the control ticks' times), and its path drawn."""
    import rerun.chunk

    from uwoc_mj.outputs.recording import write_recording
    from uwoc_mj.outputs.recording_process import scenario_view

    world, s, trace, _, frames = floating
    times, qpos = frames.arrays()
    write_recording(tmp_path / "r.rrd", world.model, scenario_view(s), times, qpos, trace,
                    frames.mocap_array(), frames.spheres)
    poses, path = [], None
    for chunk in rerun.chunk.RrdReader(tmp_path / "r.rrd").store().stream().to_chunks():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/world/rx_pan_link":
            column = next(n for n in batch.schema.names if "translation" in n)
            poses += [row[0] for row in batch.column(column).to_pylist()]
        elif chunk.entity_path == "/world/rx_path":
            column = next(n for n in batch.schema.names if "strips" in n)
            path = batch.column(column).to_pylist()[0][0]
    traced = np.stack([trace[name] for name in RX], axis=1)
    rows = np.searchsorted(trace["t_s"], times + 1e-9, side="right") - 1
    at_tick = np.abs(trace["t_s"][rows] - times) < 1e-9  # all but the frame at the end
    assert len(poses) == len(times) == 41 and at_tick.sum() == 40
    # Rerun keeps translations in float32: 2 m to within 2.4e-7 m.
    np.testing.assert_allclose(np.array(poses)[at_tick], traced[rows[at_tick]], rtol=0,
                               atol=1e-6)
    assert np.ptp(traced[:, 1]) > 1e4 * 1e-6  # the hull moves far more than that
    assert path is not None and len(path) == len(times)


def test_the_videos_overview_frames_the_receivers_path(backend):
    """A floating receiver that drifts 30 m off along x in the trace stays in the framed
    overview, as the transmitter's path does."""
    import mujoco
    from test_overview_camera import _projected_point

    from uwoc_mj.outputs.video import FrameRenderer
    from uwoc_mj.scenario import from_dict

    world = World(from_dict({}))
    trace = {"t_s": np.array([0.0, 1.0]), "v_d": np.zeros(2), "phi_rad": np.zeros(2),
             "los": np.ones(2), "pointing_loss_db": np.zeros(2), "in_view": np.ones(2),
             "link_state": np.zeros(2), "rate_bps": np.zeros(2),
             "tx_x_m": np.full(2, 5.0), "tx_y_m": np.zeros(2), "tx_z_m": np.full(2, 2.0),
             "rx_x_m": np.array([0.0, -30.0]), "rx_y_m": np.zeros(2), "rx_z_m": np.full(2, 2.0)}
    with FrameRenderer(world.model, trace, width=320, height=180) as renderer:
        renderer.frame(world.start_qpos, 0.0)
        cam = renderer.view(renderer.data)
        assert isinstance(cam, mujoco.MjvCamera)
        for point in ([-30.0, 0.0, 2.0], [5.0, 0.0, 2.0]):  # both robots' far ends
            assert abs(_projected_point(world, cam, np.array(point), 320 / 180)) < 0.95
