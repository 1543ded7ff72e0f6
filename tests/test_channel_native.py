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


def _not_stood_in_for_when_replaced(chain) -> None:
    """noise_variances_of binds no compiled pair for ``chain`` with its noise_variance
    replaced on it, nor for it as a subclass of its class (both undone after)."""
    import types

    from uwoc_mj.sim.end import noise_variances_of

    cls = type(chain)
    chain.noise_variance = types.MethodType(lambda self, s: 1.0, chain)
    assert noise_variances_of(chain) is None
    del chain.noise_variance
    chain.__class__ = type("Louder", (cls,), {})
    assert noise_variances_of(chain) is None
    chain.__class__ = cls


def test_the_compiled_noise_variances_are_the_physical_chains_own():
    """The physical chain's noise variance at two signals in one call (channel.c's
    noise_variances, End._steer's x1_hat and v_d) against PhysicalChain.noise_variance, bit
    for bit, at gains across the AGC's range and signals from below zero (max(s, 0)) to
    clipping, nan included; None (the method asked) where the method would divide by zero;
    and not bound for a chain whose method is replaced or of another class."""
    import math

    from uwoc_mj import scenario as sc
    from uwoc_mj.optics.chains import AGC_RANGE_V_A, PhysicalChain
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.sim.end import noise_variances_of

    loop = Run(sc.load(scenarios_dir() / "reacquire.toml")).loop
    loop.begin()
    end = loop.receiver
    chain = end.channel.chain
    pair = noise_variances_of(chain)
    assert pair is not None and end._noise_variances is pair  # the tick's path uses it
    rng = np.random.default_rng(30)
    lo, hi = AGC_RANGE_V_A
    signals = [0.0, -0.0, -1.0, math.nan, math.inf, 5e-324]
    for i in range(2000):
        chain._set_gain(float(np.exp(rng.uniform(np.log(lo), np.log(hi)))))
        a, b = (signals[i % len(signals)] if i < 2 * len(signals) else
                float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-9, 2)),
                float(10.0 ** rng.uniform(-9, 2)))
        got = pair(chain, a, b)
        want = (PhysicalChain.noise_variance(chain, a), PhysicalChain.noise_variance(chain, b))
        assert _bits(got) == _bits(want), (a, b)
    # where Python raises ZeroDivisionError: None, for the caller to ask the method
    held = chain.volts_per_watt
    chain.volts_per_watt = 0.0
    assert pair(chain, 1.0, 2.0) is None
    chain.volts_per_watt = held
    _not_stood_in_for_when_replaced(chain)


def test_the_compiled_paper_noise_variances_are_the_paper_chains_own():
    """The paper chain's noise variance with the detector's noise at two signals in one call
    (channel.c's paper_noise_variances, End._steer's x1_hat and v_d in
    scenarios/photodetector.toml) against PaperChain.noise_variance, bit for bit, at
    signals from below zero (max(s, 0)) to far above clipping, nan and inf included, and at
    other detector constants; None (the method asked) where the method would divide by zero
    or would return its constant R_sys; not bound for a replaced method or a subclass."""
    import math

    from uwoc_mj import scenario as sc
    from uwoc_mj.optics.chains import PaperChain
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.sim.end import noise_variances_of

    loop = Run(sc.load(scenarios_dir() / "photodetector.toml")).loop
    loop.begin()
    end = loop.receiver
    chain = end.channel.chain
    assert type(chain) is PaperChain and chain.detector_noise
    pair = noise_variances_of(chain)
    assert pair is not None and end._noise_variances is pair  # the tick's path uses it
    names = ("_shot_a2_per_w_hz", "_bandwidth_hz", "_background_a2", "_dark_a2",
             "_thermal_a2", "_volts_per_amp", "volts_per_watt")
    held = {name: getattr(chain, name) for name in names}
    rng = np.random.default_rng(31)
    signals = [0.0, -0.0, -1.0, math.nan, math.inf, -math.inf, 5e-324]
    for i in range(3000):
        if i >= 2 * len(signals) and i % 3 == 0:  # other constants, each within 1e-3..1e3
            for name in names:
                setattr(chain, name, held[name] * float(10.0 ** rng.uniform(-3, 3)))
        a, b = (signals[i % len(signals)], signals[(i * 3) % len(signals)])\
            if i < 2 * len(signals) else (
                float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-9, 2)),
                float(10.0 ** rng.uniform(-9, 2)))
        got = pair(chain, a, b)
        want = (PaperChain.noise_variance(chain, a), PaperChain.noise_variance(chain, b))
        assert _bits(got) == _bits(want), (a, b)
    for name, value in held.items():
        setattr(chain, name, value)
    # where Python raises ZeroDivisionError, or takes the constant R_sys: None
    chain.volts_per_watt = 0.0
    with pytest.raises(ZeroDivisionError):
        PaperChain.noise_variance(chain, 1.0)
    assert pair(chain, 1.0, 2.0) is None
    chain.volts_per_watt = held["volts_per_watt"]
    chain.detector_noise = False
    assert pair(chain, 1.0, 2.0) is None
    chain.detector_noise = True
    with pytest.raises(TypeError):
        pair(chain, 1.0)
    _not_stood_in_for_when_replaced(chain)
    assert noise_variances_of(chain) is pair
