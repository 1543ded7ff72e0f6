"""The vector environment's one pass over its worlds: the same numbers as the worlds alone.

- Over several episodes with autoresets (``max_episode_steps`` and the scenario's own end),
  seeded, every observation, reward, flag and info of :class:`AlignVectorEnv` is the single
  environment's of the same world, bit for bit.
- MuJoCo's warning handler is read once a step for all the worlds and put back after them,
  an error included; each world's warnings still go to its own log.
"""

import warnings

import mujoco
import numpy as np
import pytest

from uwoc_mj.api.env import AlignEnv
from uwoc_mj.api.vector_env import AlignVectorEnv


def _alone(seed: int, actions: list[np.ndarray], limit: int) -> list[tuple]:
    """The single environment's (obs, reward, truncated, info) after each action, reset as
    the vector environment resets a world (the step after the end: its first observation,
    reward 0, the reset's info)."""
    env = AlignEnv(duration_s=0.8, privileged=True)
    seen, steps, ended = [], 0, False
    obs, info = env.reset(seed=seed)
    for action in actions:
        if ended:
            obs, info = env.reset()
            seen.append((obs, 0.0, False, info))
            steps, ended = 0, False
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            obs, reward, _, truncated, info = env.step(action)
        steps += 1
        ended = truncated or steps >= limit
        seen.append((obs, reward, ended, info))
    env.close()
    return seen


def _item(value):
    """A world's entry of a vector info as a Python value (strings are kept as objects)."""
    return value.item() if isinstance(value, np.generic) else value


def _same(got, expected) -> bool:
    """Equal bit for bit (NaN equal to NaN, signed zeros apart), the same types."""
    if isinstance(expected, dict):
        return list(got) == list(expected) and all(_same(got[k], v) for k, v in expected.items())
    if isinstance(expected, float):
        return np.float64(got).tobytes() == np.float64(expected).tobytes()
    return got == expected and type(got) is type(expected)


def test_worlds_stepped_together_over_episodes_with_resets_are_the_worlds_alone():
    n, limit, steps = 3, 5, 20  # episodes of 5 steps (max_episode_steps) and of 7 (0.8 s)
    vec = AlignVectorEnv(num_envs=n, duration_s=0.8, privileged=True, max_episode_steps=limit)
    rng = np.random.default_rng(4)
    batches = [rng.uniform(-1.2, 1.2, (n, 2)) for _ in range(steps)]
    batches[6][1] = np.nan  # a refused row: that world holds its command
    batches[9] = batches[9][:, :1]  # a batch of the wrong shape: each world's row refused
    obs, infos = vec.reset(seed=[21, 22, 23])
    got = []
    for actions in batches:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            got.append(vec.step(actions))
    vec.close()
    for i, seed in enumerate((21, 22, 23)):
        alone = _alone(seed, [b[i] for b in batches], limit)
        for step, ((o, r, te, tr, info), (o1, r1, tr1, info1)) in enumerate(
                zip(got, alone, strict=True)):
            assert o[i].tobytes() == o1.tobytes(), (i, step)
            assert np.float64(r[i]).tobytes() == np.float64(r1).tobytes(), (i, step)
            assert not te[i] and bool(tr[i]) == tr1, (i, step)
            world = {key: (_item(info[key][i]) if key != "truth" else
                           {name: _item(info[key][name][i]) for name in info[key]
                            if not name.startswith("_")})
                     for key in info if not key.startswith("_")}
            assert _same(world, info1), (i, step, world, info1)
            assert all(info[f"_{key}"][i] for key in info1)


def test_a_step_reads_the_warning_handler_once_and_puts_it_back(monkeypatch):
    vec = AlignVectorEnv(num_envs=4, duration_s=1.0)
    vec.reset(seed=0)
    reads = []
    get = mujoco.get_mju_user_warning
    monkeypatch.setattr(mujoco, "get_mju_user_warning", lambda: reads.append(1) or get())
    mine = []
    handler = mine.append
    mujoco.set_mju_user_warning(handler)
    try:
        for _ in range(3):
            reads.clear()
            vec.step(np.zeros((4, 2)))
            assert len(reads) == 1
            assert mujoco.get_mju_user_warning() is handler
        logs = [env._warnings for env in vec.envs]
        assert len({id(log) for log in logs}) == 4  # each world its own
        # An error in a world's step: the handler is put back all the same.
        monkeypatch.setattr(vec.envs[2]._loop, "step_across",
                            lambda: (_ for _ in ()).throw(RuntimeError("boom")))
        with pytest.raises(RuntimeError, match="boom"):
            vec.step(np.zeros((4, 2)))
        assert mujoco.get_mju_user_warning() is handler
    finally:
        mujoco.set_mju_user_warning(None)
        vec.close()
    assert mine == []


def test_a_reset_places_the_world_without_building_a_scenario_to_compare(monkeypatch):
    """``World.place`` tells a start that differs only in its placement field by field, with
    no scenario built for the comparison (a reset's: ``dataclasses.replace`` is not called)."""
    import dataclasses

    from uwoc_mj.sim import world as world_module

    env = AlignEnv(duration_s=0.3)
    env.reset(seed=0)
    placed = env._episode_scenario({"start_error_deg": [1.5, -0.5],
                                    "tx_offset_m": [0.1, 0.0, -0.1]})
    built = []
    replace = dataclasses.replace
    monkeypatch.setattr(world_module.dataclasses, "replace",
                        lambda *a, **k: built.append(a[0]) or replace(*a, **k))
    env.world.place(placed)
    monkeypatch.undo()
    assert built == []
    env.close()


def test_same_but_placement_is_the_equality_of_the_unplaced_scenarios():
    """``same_but_placement`` answers as ``_unplaced``'s equality does, on starts that differ
    in the placement only and in one more field of the scenario, its transmitter or its
    receiver."""
    import dataclasses

    from uwoc_mj.sim.world import _unplaced, same_but_placement

    env = AlignEnv(duration_s=0.3)
    base = env.base_scenario
    placed = env._episode_scenario({"start_error_deg": [1.5, -0.5],
                                    "tx_offset_m": [0.1, 0.0, -0.1]})
    t, r = base.transmitter, base.receiver
    others = [dataclasses.replace(base, duration_s=base.duration_s + 1.0),
              dataclasses.replace(base, transmitter=dataclasses.replace(
                  t, aim_offset_deg=t.aim_offset_deg + 1.0)),
              dataclasses.replace(base, receiver=dataclasses.replace(
                  r, position_m=(r.position_m[0] + 0.1, *r.position_m[1:])))]
    assert same_but_placement(placed, base) and _unplaced(placed) == _unplaced(base)
    for other in others:
        assert _unplaced(other) != _unplaced(placed)
        assert not same_but_placement(other, placed) and not same_but_placement(placed, other)
    env.close()


def test_the_info_columns_are_read_by_name_from_one_definition():
    """The single environment reads env.py's INFO_COLUMNS (the privileged truth after them)
    and the vector environment takes its flags and values by those names, not by place."""
    from uwoc_mj.api import env as single
    from uwoc_mj.api import vector_env
    from uwoc_mj.sim.trace import TRACE_COLUMNS

    env = AlignEnv(duration_s=0.3, privileged=True)
    env.reset(seed=0)
    read = [TRACE_COLUMNS[i] for i in env._step_columns[env._reward_end:env._info_end]]
    assert read == [*single.INFO_COLUMNS, *(c for _, c in single._TRUTH)]
    assert [single.INFO_COLUMNS[i] for i in vector_env._FLAG_ROWS] == [
        "in_view", "link_up", "saturated"]
    assert [single.INFO_COLUMNS[i] for i in (single.T_S, single.POINTING_LOSS,
                                             single.RECEIVED_POWER, single.LINK_STATE)] == [
        "t_s", "pointing_loss_db", "received_power_w", "link_state"]
    env.close()
