"""Named random streams: one ``numpy.random.Generator`` per component of a run.

Each component draws from its own stream, spawned from the run's seed by the component's
name,

    SeedSequence(seed, spawn_key=(crc32(name),))

(``zlib.crc32`` of the name's UTF-8 bytes: stable across processes and Python versions, as
``hash()`` is not), so adding a noise source, or one drawing more, leaves every other
component's draws as they were. The names in use (``sim/loop.py``, ``sim/end.py``):
``channel.noise``, ``channel.fading``, ``channel.quadrant_noise``, ``drift``, ``bubbles``,
and the transmitter's end's ``uplink.channel.noise``, ``uplink.channel.fading``,
``uplink.channel.quadrant_noise``. A name is handed out once per run.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream_key(name: str) -> int:
    """The spawn key of stream ``name``: the CRC-32 of its UTF-8 bytes."""
    return zlib.crc32(name.encode("utf-8"))


class Streams:
    """The named streams of one run, from its seed (an int, or a ``SeedSequence``)."""

    def __init__(self, seed: int | np.random.SeedSequence) -> None:
        self.root = (seed if isinstance(seed, np.random.SeedSequence)
                     else np.random.SeedSequence(int(seed)))
        self.names: list[str] = []

    @classmethod
    def of(cls, source: Streams | np.random.Generator | int) -> Streams:
        """Streams from a seed, or from a generator's seed (its seed sequence, not its
        state: ``np.random.default_rng(7)`` gives the streams of seed 7)."""
        if isinstance(source, Streams):
            return source
        if isinstance(source, np.random.Generator):
            return cls(source.bit_generator.seed_seq)
        return cls(source)

    def __call__(self, name: str) -> np.random.Generator:
        """The generator of stream ``name`` (ValueError if it was handed out already)."""
        if name in self.names:
            raise ValueError(f"random stream {name!r} is handed out already: each component "
                             "needs a name of its own")
        self.names.append(name)
        root = self.root
        return np.random.default_rng(np.random.SeedSequence(
            root.entropy, spawn_key=(*root.spawn_key, stream_key(name))))
