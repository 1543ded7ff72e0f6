"""The channel's compiled geometry (optics/channel.c) against its Python reference
(``Channel._geometry_python``): the same distance, angles, misalignment, response and ray,
bit for bit, on random site positions and rotations, and the reference's error for a zero
distance."""

import numpy as np
import pytest
from helpers import scenario
from scipy.spatial.transform import Rotation

from uwoc_mj.optics import channel as channel_module
from uwoc_mj.runner import Run

pytestmark = pytest.mark.skipif(channel_module.native_geometry() is None,
                                reason="uwoc_mj.optics._channel is not built")


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _loop():
    loop = Run(scenario(duration_s=0.5)).loop
    loop.begin()
    return loop


def test_the_compiled_geometry_is_the_references_on_random_poses():
    loop = _loop()
    ch, d, ids = loop.receiver.channel, loop.world.data, loop.world.ids
    rng = np.random.default_rng(3)
    for i in range(3000):
        d.site_xpos[ids.tx_led_site] = rng.normal(0.0, 3.0, 3)
        d.site_xpos[ids.rx_photodiode_site] = rng.normal(0.0, 3.0, 3)
        for site in (ids.tx_led_site, ids.rx_photodiode_site, ids.rx_boresight_site):
            d.site_xmat[site] = Rotation.random(random_state=i + site).as_matrix().ravel()
        d.xmat[ids.rx_base_body] = Rotation.random(random_state=i).as_matrix().ravel()
        if i % 7 == 0:  # exactly aligned components: atan2's zeros and signs
            d.site_xmat[ids.rx_boresight_site] = d.xmat[ids.rx_base_body]
        got = ch.geometry()
        ray = ch._ray_dir.copy()
        want = ch._geometry_python()
        assert _bits(ray) == _bits(ch._ray_dir)
        assert _bits(got[:5]) == _bits(want[:5]) and got.response == want.response
        assert got.clear_fraction == want.clear_fraction


def test_a_zero_distance_meets_the_references_error():
    loop = _loop()
    ch, d, ids = loop.receiver.channel, loop.world.data, loop.world.ids
    d.site_xpos[ids.tx_led_site] = d.site_xpos[ids.rx_photodiode_site]
    with pytest.raises(ZeroDivisionError):
        ch.geometry()
