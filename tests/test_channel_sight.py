"""The channel's ray casts from C (``channel_native.sight``: MuJoCo's own ``mj_ray`` through
the model's and data's pointers) against the Python binding's casts: the same geometry, the
same verdict of the central ray and the same mask of the aperture's seven rays, on random
poses of the LED and the photodiode among the robots' hulls and an obstacle, blocked and
clear."""

import mujoco
import numpy as np
import pytest
from helpers import scenario
from scipy.spatial.transform import Rotation

from uwoc_mj.optics import channel as channel_module
from uwoc_mj.optics import channel_native
from uwoc_mj.runner import Run

pytestmark = pytest.mark.skipif(channel_native.mj_ray_address() is None,
                                reason="uwoc_mj.optics._channel is not built for this MuJoCo")

#: A box between the robots (blocked scenario's), so that random rays meet geoms.
BOX = [{"shape": "box", "position_m": [2.5, 0.0, 2.0], "half_size_m": [0.2, 0.4, 0.4]}]


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _loop(**extra):
    loop = Run(scenario(duration_s=0.5, obstacles=BOX, **extra)).loop
    loop.begin()
    return loop


def _random_pose(d, ids, rng, i) -> None:
    """The LED and the photodiode somewhere around the box and the hulls."""
    d.site_xpos[ids.tx_led_site] = rng.uniform([1.5, -1.0, 1.0], [5.5, 1.0, 3.0])
    d.site_xpos[ids.rx_photodiode_site] = rng.uniform([-0.5, -1.0, 1.0], [3.5, 1.0, 3.0])
    for site in (ids.tx_led_site, ids.rx_photodiode_site, ids.rx_boresight_site):
        d.site_xmat[site] = Rotation.random(random_state=i + site).as_matrix().ravel()
    d.xmat[ids.rx_base_body] = Rotation.random(random_state=i).as_matrix().ravel()


def test_the_central_ray_from_c_is_the_bindings_on_random_poses():
    loop = _loop()
    ch, d, ids = loop.receiver.channel, loop.world.data, loop.world.ids
    assert ch._sight is not None  # the channel casts from C where it can
    rng = np.random.default_rng(11)
    verdicts = []
    for i in range(2000):
        _random_pose(d, ids, rng, i)
        got = ch.geometry()
        ray = ch._ray_dir.copy()
        want = ch._geometry_python()  # the arithmetic in Python, the cast through the binding
        assert _bits(ray) == _bits(ch._ray_dir)
        assert _bits(got[:5]) == _bits(want[:5]) and got.response == want.response
        assert got.clear_fraction == want.clear_fraction
        verdicts.append(got.clear_fraction)
    assert 100 < verdicts.count(0.0) < 1900  # both verdicts met


def test_the_aperture_rays_from_c_are_the_bindings_on_random_poses():
    loop = _loop(channel={"aperture_radius_m": 0.05})
    ch, d, ids = loop.receiver.channel, loop.world.data, loop.world.ids
    assert ch._rays_clear is not None and ch._sight is not None
    assert ch._sight() is not None and ch._sight()[7] is None  # no central cast of its own
    starts, directions, lengths = ch._rays
    rng = np.random.default_rng(5)
    masks = set()
    for i in range(2000):
        _random_pose(d, ids, rng, i)
        dist = ch.geometry().distance_m
        ch._native.aperture_rays(d.site_xpos, d.site_xmat, ids.rx_photodiode_site,
                                 ids.tx_led_site, ch._ray_dir, dist, ch._ring, starts,
                                 directions, lengths, ch._source_scale)
        got = ch._rays_clear(starts, directions, lengths)
        geom = np.zeros(1, dtype=np.int32)
        want = 0
        for k in range(7):
            hit = mujoco.mj_ray(loop.world.model, d, starts[k], directions[k],
                                channel_module.BLOCKING_GROUPS, 1, ids.rx_scan_body, geom)
            if hit < 0 or geom[0] == ids.tx_led_lens_geom or hit >= lengths[k]:
                want |= 1 << k
        assert got == want
        masks.add(got)
    assert 0 in masks and 127 in masks and len(masks) > 2  # blocked, clear and partly


def test_a_run_casts_from_c_and_through_the_binding_alike():
    """blockage's box drops into the beam at 10 s: a run with the casts from C and one with
    the binding's give the same trace, bit for bit, dark periods and lit."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.sim.trace import COL

    s = sc.with_overrides(sc.load(scenarios_dir() / "blockage.toml"), duration_s=12.0,
                          where="blockage")
    fast = Run(s).loop
    fast.run()
    slow = Run(s).loop
    for ch in slow._channels:
        ch._sight = ch._rays_clear = None
    slow.run()
    rows = fast.trace.data[: fast.trace.rows]
    assert set(rows[:, COL.los].tolist()) == {0.0, 1.0}
    assert _bits(rows) == _bits(slow.trace.data[: slow.trace.rows])
