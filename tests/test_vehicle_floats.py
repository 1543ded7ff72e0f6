"""The hulls' per-period arithmetic in floats: the thruster allocation's sums through
``map`` are its generator reference's bit for bit (signed zeros included), within and beyond
the thrusters' limits; the waterline's hull heights read through views resolved once."""

import numpy as np

from uwoc_mj.motion.vehicles import BLUEROV2_HEAVY, Allocation


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def test_the_allocation_is_its_reference_bit_for_bit():
    allocation = Allocation(BLUEROV2_HEAVY)
    rng = np.random.default_rng(4)
    wrenches = [[0.0] * 6, [-0.0] * 6, [0.0, -0.0, 0.0, -0.0, 0.0, -0.0]]
    wrenches += (rng.normal(size=(3000, 6)) * 10.0 ** rng.uniform(-3, 3, (3000, 1))).tolist()
    saturated = 0
    for w in wrenches:
        want = allocation.apply_python(w)
        got = allocation.apply(w)
        assert _bits(got) == _bits(want)
        saturated += max(map(abs, allocation.forces)) >= allocation.max_n * (1 - 1e-12)
    assert 100 < saturated < len(wrenches) - 100


class _Counting:
    """An MjData that counts how often ``subtree_com`` is looked up on it."""

    def __init__(self, data) -> None:
        self._data, self.lookups = data, 0

    @property
    def subtree_com(self):
        self.lookups += 1
        return self._data.subtree_com


def test_the_waterline_reads_each_hull_through_a_view_resolved_once():
    from helpers import scenario

    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.5)).loop
    loop.begin()
    data = _Counting(loop.world.data)
    for k in range(5):
        loop.waterline.tick(data, 0.1 * k)
    assert data.lookups == len(loop.waterline._hulls) >= 1
