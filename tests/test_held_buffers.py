"""Arrays bound once for the compiled per-tick helpers (``tick_native.hold``, py_buffer.h): a
held buffer reads and writes the array's own memory, bit for bit as the array does, keeps
the array alive and unresizable, refuses what it cannot hold, and a run binds MjData's
arrays at its start."""

import gc
import math
import weakref

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.runner import Run
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.trace import COLUMN, attitude_columns

pytestmark = pytest.mark.skipif(tick_native.module() is None,
                                reason="uwoc_mj.sim._tick is not built")


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _is_held(obj) -> bool:
    return type(obj).__name__ == "PyCapsule"


def test_a_held_array_is_read_and_written_as_the_array_is():
    """encoder and attitude read a held qpos, quaternion and body rates; put and first
    write a held row and ctrl: the same floats as through the arrays, bit for bit, and the
    array changed in place is what the held buffer reads next."""
    native = tick_native.module()
    rng = np.random.default_rng(3)
    qpos, quat, omega = rng.normal(size=9), rng.normal(size=4), rng.normal(size=3)
    held_qpos, held_quat = native.hold(qpos, False), native.hold(quat, False)
    held_omega = native.hold(omega, False)
    columns = attitude_columns("rx")
    for _ in range(500):
        qpos[:] = rng.normal(scale=10.0 ** rng.uniform(-4, 2), size=9)
        quat[:], omega[:] = rng.normal(size=4), rng.normal(size=3)
        count = rng.choice([0.0, 2 * math.pi / 4096])
        assert _bits(native.encoder(held_qpos, 2, 5, count)) == \
            _bits(native.encoder(qpos, 2, 5, count))
        row_held, row = np.full(len(COLUMN), np.nan), np.full(len(COLUMN), np.nan)
        native.attitude(row_held, columns, held_quat, held_omega)
        native.attitude(row, columns, quat, omega)
        assert _bits(row_held) == _bits(row)
    row, values = np.zeros(8), tuple(rng.normal(size=3).tolist())
    native.put(native.hold(row, True), (1, 4, 7), values)
    assert _bits(row[[1, 4, 7]]) == _bits(values) and _bits(row[[0, 2, 3, 5, 6]]) == [0] * 5


def test_holding_keeps_the_array_alive_and_unresizable():
    native = tick_native.module()
    a = np.arange(6, dtype=float)
    alive = weakref.ref(a)
    held = native.hold(a, True)
    with pytest.raises((ValueError, BufferError)):
        a.resize(12, refcheck=False)
    del a
    gc.collect()
    assert alive() is not None  # the capsule owns the export
    row = alive()
    native.put(held, (0,), (9.5,))
    assert row[0] == 9.5
    del held, row
    gc.collect()
    assert alive() is None  # released with the capsule


def test_hold_refuses_what_it_cannot_hold():
    native = tick_native.module()
    with pytest.raises(ValueError, match="float64"):
        native.hold(np.arange(4), True)
    with pytest.raises(ValueError, match="contiguous"):
        native.hold(np.zeros((4, 4))[:, 0], True)
    frozen = np.zeros(4)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        native.hold(frozen, True)
    read_only = native.hold(np.zeros(8), False)
    with pytest.raises(BufferError, match="read-only"):
        native.put(read_only, (0,), (1.0,))
    with pytest.raises(TypeError, match="held buffer"):
        native.hold(read_only, False)


def test_without_the_build_hold_gives_the_array_itself(monkeypatch):
    monkeypatch.setitem(tick_native._loaded, "module", None)
    a = np.zeros(3)
    assert tick_native.hold(a) is a


@pytest.mark.parametrize("drift", ["sway", "waves"])
def test_a_run_binds_mjdatas_arrays_and_the_drifts_at_its_start(drift):
    """After begin, the end's ctrl, qpos and qvel, the command stage's block, the hulls'
    attitude views and the drift's compiled stage's arrays are held buffers."""
    loop = Run(scenario(duration_s=1.0, transmitter={"drift": {"kind": drift}})).loop
    loop.begin()
    end = loop.receiver
    assert all(map(_is_held, (end._send_args[0], end._qpos_held, end._qvel_held)))
    assert end._steer_out is None or _is_held(end._block_held)
    assert loop._hulls and all(_is_held(q) and _is_held(w) for q, w, _ in loop._hulls)
    assert loop._sway is not None and all(map(_is_held, loop._sway.args[:4]))
