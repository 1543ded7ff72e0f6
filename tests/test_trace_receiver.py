"""Where the receiver was: the trace's receiver position columns (``rx_x_m``, ``rx_y_m``,
``rx_z_m``)."""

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
