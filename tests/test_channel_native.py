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


def test_the_compiled_quadrant_samples_are_the_chains_own():
    """The physical chain's four quadrant samples (channel.c's quadrants) against the chain's
    own Python (SignalChain.read_quadrants through _quadrant, _sample, digitise and
    _after_quadrants) after the same gain (automatic, or held): random levels from dark to
    clipping, bit for bit, the saturation flag and the gain too."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.optics.chains import SignalChain
    from uwoc_mj.resources import scenarios_dir

    loop = Run(sc.load(scenarios_dir() / "quadrant.toml")).loop
    chain = loop.receiver.channel.chain
    assert chain.read_quadrants.__func__ is not SignalChain.read_quadrants
    rng = np.random.default_rng(9)
    saturated = 0
    for i in range(3000):
        chain.auto = bool(i % 2)  # a fixed gain clips the strong samples
        x1 = float(10.0 ** rng.uniform(-6, 3))
        shares = tuple(rng.dirichlet(np.ones(4)).tolist())
        gain, noise = float(rng.uniform(0.0, 1.2)), rng.normal(size=4).tolist()
        start = chain.gain_v_a
        got = chain.read_quadrants(x1, shares, gain, noise)
        state = (chain.gain_v_a, chain.saturated)
        chain._set_gain(start)
        chain._settle(x1 * max(shares) * gain / chain.volts_per_watt)
        want = SignalChain.read_quadrants(chain, x1, shares, gain, noise)
        assert _bits(got) == _bits(want) and state == (chain.gain_v_a, chain.saturated)
        saturated += chain.saturated
        chain._set_gain(start)
        chain._settle(x1 * max(shares) * gain / chain.volts_per_watt)
        written_out = chain._read_quadrants_python(x1, shares, gain, noise)
        assert _bits(written_out) == _bits(want) and state[1] == chain.saturated
    assert 0 < saturated < 3000  # both sides of the ADC's range were met
