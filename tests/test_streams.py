"""Named random streams (sim/streams.py): adding a noise source changes no other draws.

A toy drift that draws from its own stream but pushes nothing is a new noise source: with it
in place of "none", every trace column of a scenario with bubbles, a quadrant detector and
the transmitter's own end (whose draws all came after the drift's from one generator) must
be the same, bit for bit.
"""

import zlib
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.config import param
from uwoc_mj.motion.drift import DRIFTS, Drift
from uwoc_mj.runner import Run
from uwoc_mj.sim.streams import Streams, stream_key


class Dice(Drift):
    """A toy drift: draws noise of its own and pushes nothing."""

    @dataclass(frozen=True)
    class Config:
        draws: int = param(1000, lo=0, hi=10**6, doc="normals drawn at the start")

    def __init__(self, config, context):
        super().__init__(config, context)
        self.drawn = context.rng.standard_normal(config.draws)


@pytest.fixture
def dice():
    DRIFTS.register("dice")(Dice)
    yield
    DRIFTS.unregister("dice")


#: Every component that draws: the receiver's channel (noise, quadrant noise, fading), the
#: bubbles, and the transmitter's end with its own channel (a duplex link).
NOISY = {
    "duration_s": 2.0,
    "receiver": {"optics": "quadrant"},
    "estimator": {"kind": "quadrant"},
    "channel": {"scintillation_index": 0.05},
    "link": {"mode": "duplex"},
    "bubble_plumes": [{"position_m": [2.5, 0.0, 0.0], "rate_hz": 20.0, "radius_m": 0.01}],
}


def test_a_new_noise_source_leaves_every_other_components_draws_unchanged(dice):
    plain = Run(scenario(**NOISY, transmitter={"drift": {"kind": "none"}}))
    plain_trace = plain.simulate()
    noisy = Run(scenario(**NOISY, transmitter={"drift": {"kind": "dice"}}))
    noisy_trace = noisy.simulate()
    assert noisy.loop.disturbance.drawn.size == 1000
    assert plain.loop.occluders.plumes and plain.loop.transmitter is not None
    for name in ("unit_noise", "fading", "quadrant_noise"):
        np.testing.assert_array_equal(getattr(noisy.loop.receiver, name),
                                      getattr(plain.loop.receiver, name))
        np.testing.assert_array_equal(getattr(noisy.loop.transmitter, name),
                                      getattr(plain.loop.transmitter, name))
    a, b = plain.loop.occluders.plumes[0], noisy.loop.occluders.plumes[0]
    np.testing.assert_array_equal(a.release_s, b.release_s)
    np.testing.assert_array_equal(a.offset_m, b.offset_m)
    assert noisy_trace.columns().keys() == plain_trace.columns().keys()
    np.testing.assert_array_equal(noisy_trace.filled, plain_trace.filled)  # every column


def test_each_stream_is_the_seed_spawned_by_its_names_crc32():
    # The formula, written out independently: SeedSequence(seed, spawn_key=(crc32(name),)).
    # gzip's trailer holds the same CRC-32: `printf channel.noise | gzip | tail -c8` starts
    # d5 40 f6 8a (little-endian).
    assert stream_key("channel.noise") == zlib.crc32(b"channel.noise") == 0x8AF640D5
    for seed in (0, 7, 2**32 - 1):
        streams = Streams(seed)
        got = streams("channel.noise").standard_normal(5)
        want = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            seed, spawn_key=(zlib.crc32(b"channel.noise"),)))).standard_normal(5)
        np.testing.assert_array_equal(got, want)
        assert not np.array_equal(streams("drift").standard_normal(5), got)
    assert Streams.of(np.random.default_rng(7)).root.entropy == 7


def test_a_run_hands_each_name_out_once_and_the_same_seed_repeats_bit_for_bit():
    s = scenario(**NOISY)
    first, again = Run(s), Run(s)
    np.testing.assert_array_equal(first.simulate().filled, again.simulate().filled)
    names = first.loop.streams.names
    assert len(names) == len(set(names)) and "uplink.channel.noise" in names
    with pytest.raises(ValueError, match="'drift' is handed out already"):
        first.loop.streams("drift")
