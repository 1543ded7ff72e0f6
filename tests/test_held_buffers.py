"""Arrays bound once for the compiled per-tick helpers (``tick_native.hold``, py_buffer.h): a
held buffer reads and writes the array's own memory, bit for bit as the array does, keeps
the array alive (numpy's resize check refusing meanwhile), refuses what it cannot hold, and
a run binds MjData's arrays at its start."""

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


def test_holding_keeps_the_array_alive_and_numpys_resize_check_refuses():
    native = tick_native.module()
    b = np.arange(6, dtype=float)
    b.resize(12)  # nothing refers to it yet: numpy resizes it
    held_b = native.hold(b, True)
    with pytest.raises(ValueError, match="resize"):
        b.resize(24)  # the capsule's reference: numpy's check refuses
    del held_b
    a = np.arange(6, dtype=float)
    alive = weakref.ref(a)
    held = native.hold(a, True)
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


def test_a_row_cursor_writes_and_reads_the_row_it_was_moved_to():
    """A trace's row cursor (tick_native.Rows): put, attitude and take on the cursor after
    seek(k) write and read row k of the trace, bit for bit as on the numpy row, and no
    other row."""
    native = tick_native.module()
    rng = np.random.default_rng(5)
    data, ref = np.full((40, len(COLUMN)), np.nan), np.full((40, len(COLUMN)), np.nan)
    rows = tick_native.Rows(data)
    assert _is_held(rows.cursor)
    columns = attitude_columns("tx")
    quat, omega = rng.normal(size=4), rng.normal(size=3)
    for _ in range(300):
        k = int(rng.integers(0, 40))
        index = tuple(int(i) for i in rng.choice(len(COLUMN), 5, replace=False))
        values = tuple(rng.normal(scale=10.0 ** rng.uniform(-6, 6), size=5).tolist())
        rows.seek(rows.cursor, k)
        native.put(rows.cursor, index, values)
        native.put(ref[k], index, values)
        native.attitude(rows.cursor, columns, quat, omega)
        native.attitude(ref[k], columns, quat, omega)
        assert _bits(data) == _bits(ref)
        assert _bits(rows.take(rows.cursor, index)) == _bits(ref[k].take(index).tolist())
        assert rows.at(k) is rows.cursor
    assert rows.take(rows.cursor, ()) == []


def test_a_row_cursor_refuses_rows_outside_its_trace_and_what_it_cannot_hold():
    native = tick_native.module()
    data = np.zeros((3, 4))
    cursor = native.rows(data)
    for k in (-1, 3):
        with pytest.raises(IndexError, match="outside a trace of 3"):
            native.seek(cursor, k)
    with pytest.raises(IndexError, match="outside a row of 4"):
        native.put(cursor, (4,), (1.0,))
    with pytest.raises(IndexError, match="outside a row of 4"):
        native.take(cursor, (0, 4))
    with pytest.raises(TypeError, match="row cursor"):
        native.seek(native.hold(np.zeros(4), True), 0)
    with pytest.raises(ValueError, match="2-D float64"):
        native.rows(np.zeros(4))
    with pytest.raises(ValueError, match="2-D float64"):
        native.rows(np.zeros((3, 4), dtype=np.float32))
    frozen = np.zeros((3, 4))
    frozen.flags.writeable = False
    with pytest.raises((ValueError, BufferError)):
        native.rows(frozen)


def test_without_the_build_the_rows_are_the_numpy_rows(monkeypatch):
    monkeypatch.setitem(tick_native._loaded, "module", None)
    data = np.zeros((3, 4))
    rows = tick_native.Rows(data)
    assert rows.cursor is None and rows.take is tick_native.take_python
    row = rows.at(2)
    assert type(row) is np.ndarray and np.shares_memory(row, data[2])


def test_a_run_writes_its_trace_through_the_row_cursor():
    """After begin the loop's rows are a cursor on its trace; a trace put in place after
    begin is written in its turn (the cursor made again for it), the same rows as a run
    that had it from the start."""
    loop = Run(scenario(duration_s=1.0)).loop
    loop.begin()
    assert _is_held(loop._rows.cursor) and loop._rows.data is loop.trace.data
    first = loop.run().filled.copy()
    loop.begin()
    replaced = np.full_like(loop.trace.data, np.nan)
    loop.trace.data = replaced
    loop.step_tick()  # the physics step that carries tick 0
    assert loop.error is None and loop._rows.data is replaced and loop.trace.rows == 1
    assert _bits(replaced[0]) == _bits(first[0])
