"""The Gymnasium task's compiled read of a step and its action (``uwoc_mj.api._env``'s
``observe`` and ``act``, ``uwoc_mj/api/env_module.c``) give their Python references' numbers
bit for bit (``uwoc_mj.api.env.observe_python``, ``act_python``): the observation written (NaN
made 0, signed zeros and infinities kept), the reward and the info columns, on drawn rows with
NaN, infinities, signed zeros and huge values, one and two axes, with and without the servo's
velocity units, into a batch's row; the rate command taken (clipped, or refused when not
finite); and the environments stepped with the references return what the compiled ones
do."""

import math
import struct
import warnings

import numpy as np
import pytest

from uwoc_mj.api import env as env_module
from uwoc_mj.api.env import AlignEnv, act_python, observe_python
from uwoc_mj.api.vector_env import AlignVectorEnv
from uwoc_mj.sim.trace import TRACE_COLUMNS

native = env_module._native
pytestmark = pytest.mark.skipif(native is None, reason="uwoc_mj.api._env is not built")

SPECIAL = (math.nan, -math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324)


def _bits(values) -> list[bytes]:
    return [struct.pack("<d", float(v)) for v in values]


def _drawn(rng: np.random.Generator, shape) -> np.ndarray:
    """Normal draws at several scales, some entries special values."""
    a = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 4, size=shape)
    special = rng.random(shape) < 0.08
    a[special] = rng.choice(SPECIAL, size=int(special.sum()))
    return a


def _case(rng: np.random.Generator, two: bool):
    n_columns = len(TRACE_COLUMNS)
    data = _drawn(rng, (6, n_columns))
    k = int(rng.integers(0, 6))
    n_info = int(rng.integers(0, 14))
    n_head = int(rng.integers(0, 4))
    n_tail = int(rng.integers(0, 12))
    index = tuple(int(i) for i in rng.integers(0, n_columns, size=4 + n_info + n_head + n_tail))
    # The reward's columns: a loss that is mostly a pointing loss in dB, a line of sight 0 or
    # 1 (sometimes neither), commands about the rate limit.
    data[k, index[0]] = rng.choice([rng.uniform(0.0, 60.0), 0.0, -0.0, math.nan,
                                    rng.uniform(-30.0, 0.0)])
    data[k, index[1]] = rng.choice([0.0, 1.0, 0.5, math.nan, 0.7])
    spans = (4, 4 + n_info, 4 + n_info + n_head)
    qpos, qvel = _drawn(rng, 14), _drawn(rng, 13)
    gimbal = (tuple(int(i) for i in rng.integers(0, 14, 2))
              + tuple(int(i) for i in rng.integers(0, 13, 2))) if two else (
        int(rng.integers(0, 14)), int(rng.integers(0, 13)))
    unit = float(rng.choice([0.0, 0.02398, 1e-3, 3.0]))
    encoder = (float(_drawn(rng, 1)[0]), float(_drawn(rng, 1)[0]))
    rate_limit = float(rng.choice([4.8, 1.0, 0.37]))
    effort = float(rng.choice([1e-3, 0.0, 2.5]))
    n_obs = n_head + (6 if two else 3) + n_tail
    return (data, k, index, qpos, qvel, gimbal, unit, encoder, spans, rate_limit, effort), n_obs


@pytest.mark.parametrize("two", [True, False])
def test_observe_gives_the_python_reference_bit_for_bit(two):
    rng = np.random.default_rng(7 if two else 8)
    for case in range(3000):
        args, n_obs = _case(rng, two)
        offset = int(rng.integers(0, 3)) * n_obs
        outs = [np.full(4 * max(n_obs, 1), 7.5) for _ in range(2)]
        try:
            got_py = observe_python(outs[1], offset, *args)
        except OverflowError as error:  # a finite rate of too many whole units
            with pytest.raises(OverflowError, match=str(error)):
                native.observe(outs[0], offset, *args)
            continue
        got_c = native.observe(outs[0], offset, *args)
        assert outs[0].tobytes() == outs[1].tobytes(), case
        assert _bits([got_c[0]]) == _bits([got_py[0]]), (case, got_c[0], got_py[0])
        assert type(got_c[1]) is list and _bits(got_c[1]) == _bits(got_py[1]), case
        assert all(type(v) is float for v in got_c[1])


def test_observe_reads_held_buffers_as_their_arrays_and_refuses_what_does_not_fit():
    rng = np.random.default_rng(3)
    (data, k, index, qpos, qvel, gimbal, unit, encoder, spans, rate, effort), n_obs = \
        _case(rng, True)
    a, b = np.empty(n_obs), np.empty(n_obs)
    got = native.observe(a, 0, data, k, index, qpos, qvel, gimbal, unit, encoder, spans,
                         rate, effort)
    held = native.observe(b, 0, native.hold(data, False), k, index, native.hold(qpos, False),
                          native.hold(qvel, False), gimbal, unit, encoder, spans, rate, effort)
    assert a.tobytes() == b.tobytes() and _bits([got[0]]) == _bits([held[0]])
    with pytest.raises(IndexError, match="outside out's"):
        native.observe(np.empty(n_obs - 1), 0, data, k, index, qpos, qvel, gimbal, unit,
                       encoder, spans, rate, effort)
    with pytest.raises(IndexError, match="row 6 outside"):
        native.observe(a, 0, data, 6, index, qpos, qvel, gimbal, unit, encoder, spans, rate,
                       effort)
    with pytest.raises(IndexError, match="index 999 outside"):
        native.observe(a, 0, data, k, (999,) + index[1:], qpos, qvel, gimbal, unit, encoder,
                       spans, rate, effort)
    with pytest.raises(ValueError, match="trace: expected a float64"):
        native.observe(a, 0, np.zeros(data.shape, np.float32), k, index, qpos, qvel, gimbal, unit,
                       encoder, spans, rate, effort)
    with pytest.raises(TypeError, match="expected 13 arguments"):
        native.observe(a, 0, data)


@pytest.mark.parametrize("n", [1, 2])
def test_act_gives_the_python_reference_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for case in range(3000):
        with np.errstate(over="ignore"):
            batch = _drawn(rng, (3, n)) * rng.choice([1.0, 0.1, 3.0])
        offset = int(rng.integers(0, 3)) * n
        scale, limit = float(rng.choice([4.8, 1.0, 1e300])), float(rng.choice([4.8, 0.5]))
        to_deg = float(rng.choice([5.729577951308232, 1.0, -0.0]))
        got = native.act(batch, offset, n, scale, limit, to_deg)
        expected = act_python(batch, offset, n, scale, limit, to_deg)
        if expected is None:
            assert got is None, case
            continue
        assert _bits(got[0]) == _bits(expected[0]) and got[1] is expected[1], case
    strided = np.zeros((2, 4))[:, ::2]
    assert native.act(strided, 0, 2, 1.0, 1.0, 1.0) is None
    assert act_python(strided, 0, 2, 1.0, 1.0, 1.0) is None
    assert native.act([0.1, 0.2], 0, 2, 1.0, 1.0, 1.0) is None  # not an array: left to the env
    with pytest.raises(IndexError, match="outside"):
        native.act(np.zeros(3), 2, 2, 1.0, 1.0, 1.0)


def _rollout(monkeypatch, reference: bool) -> list:
    """Every value a single environment and a vector one return, with the compiled read or
    its reference."""
    if reference:
        monkeypatch.setattr(env_module, "observe", observe_python)
        monkeypatch.setattr(env_module, "act", act_python)
        monkeypatch.setattr(env_module, "_hold", lambda array, writable: array)
    out = []
    env = AlignEnv(duration_s=3.0, privileged=True)
    out.append(env.reset(seed=4))
    rng = np.random.default_rng(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(35):
            action = rng.uniform(-1.5, 1.5, 2) if i % 9 else np.array([np.nan, 0.0])
            if i % 7 == 3:
                action = np.repeat(action, 2)[::2]  # a strided view: the general path
            out.append(env.step(action))
            if out[-1][3]:
                out.append(env.reset())
        vec = AlignVectorEnv(num_envs=3, duration_s=0.5)
        out.append(vec.reset(seed=1))
        for _ in range(12):
            out.append(vec.step(rng.uniform(-1, 1, (3, 2))))
    return out


def _flat(value):
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes() if value.dtype != object
                else repr(value.tolist()))
    if isinstance(value, dict):
        return tuple((k, _flat(v)) for k, v in value.items())
    if isinstance(value, (tuple, list)):
        return tuple(_flat(v) for v in value)
    if isinstance(value, float):
        return ("float", struct.pack("<d", value))
    return (type(value).__name__, value)


def test_the_environments_return_the_same_with_the_reference(monkeypatch):
    compiled = _flat(_rollout(monkeypatch, False))
    assert _flat(_rollout(monkeypatch, True)) == compiled
