"""The Gymnasium task's observations, rewards, flags and infos from two source trees, compared
bit for bit.

    python benchmarks/env_compare.py OLD_TREE NEW_TREE [--steps 400]

Runs the same rollouts in a child process with ``PYTHONPATH`` set to each tree (e.g. a clean
checkout of main and a worktree): ``uwoc_mj/Align-v1`` through ``gym.make`` with each
observation option (``privileged``, ``privileged="observation"`` with ``observe_estimate``,
the one-axis ``default`` scenario in rad/s), seeded resets and unseeded ones after each
truncation, random actions with some beyond the limit (clipped) and some refused (a NaN, a
wrong shape); and ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` of 8 worlds
with short episodes and a ``max_episode_steps`` (autoresets), seeded as a list and as one
seed. Every returned value is recorded with its type (arrays by dtype, shape and bytes;
floats by their bits; dicts key by key in order), then the two records are compared item by
item: prints the first step and key that differ, or that all are identical. Exit status 1 if
they differ. Asserts nothing about speed.
"""

from __future__ import annotations

import argparse
import os
import pickle
import struct
import subprocess
import sys
import tempfile
from pathlib import Path


def _canon(value):
    """``value`` as plain, exactly comparable data: its type named, floats as their bits."""
    import numpy as np

    if isinstance(value, np.ndarray):
        if value.dtype == object:
            return ("objects", value.shape, [_canon(v) for v in value.tolist()])
        return ("array", str(value.dtype), value.shape, value.tobytes())
    if isinstance(value, dict):
        return ("dict", [(k, _canon(v)) for k, v in value.items()])
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, [_canon(v) for v in value])
    if isinstance(value, (float, np.floating)):
        return (type(value).__name__, struct.pack("<d", float(value)))
    if isinstance(value, (bool, int, str, np.bool_, np.integer)) or value is None:
        return (type(value).__name__, value if not isinstance(value, np.generic)
                else value.item())
    return (type(value).__name__, repr(value))


def _single(kwargs: dict, steps: int, seed: int) -> list:
    """``steps`` steps of ``gym.make(**kwargs)``, reset after each truncation (seeded first,
    then not), every value returned recorded."""
    import warnings

    import gymnasium as gym
    import numpy as np

    import uwoc_mj  # noqa: F401 - registers the environments

    env = gym.make("uwoc_mj/Align-v1", **kwargs)
    n_axes = env.action_space.shape[0]
    out = [_canon(env.reset(seed=seed))]
    rng = np.random.default_rng(seed)
    for i in range(steps):
        action = rng.uniform(-1.3, 1.3, n_axes) * (1.0 if i % 11 else 4.0)
        if i % 29 == 7:
            action = np.array([np.nan] * n_axes)
        elif i % 31 == 9:
            action = np.zeros(n_axes + 1)  # the wrong shape: refused
        elif i % 13 == 3:
            action = action.tolist()  # a list, not an array
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            got = env.step(action)
        out.append(_canon(got))
        if got[2] or got[3]:
            out.append(_canon(env.reset()))
    env.close()
    return out


def _vector(kwargs: dict, steps: int, seed) -> list:
    """``steps`` steps of ``gym.make_vec`` with 8 worlds, every value returned recorded."""
    import warnings

    import gymnasium as gym
    import numpy as np

    import uwoc_mj  # noqa: F401 - registers the environments

    envs = gym.make_vec("uwoc_mj/Align-v1", num_envs=8,
                        vectorization_mode="vector_entry_point", **kwargs)
    out = [_canon(envs.reset(seed=seed))]
    rng = np.random.default_rng(1)
    for i in range(steps):
        actions = rng.uniform(-1.3, 1.3, envs.action_space.shape)
        if i % 17 == 5:
            actions[i % 8, 0] = np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out.append(_canon(envs.step(actions)))
    envs.close()
    return out


def record(steps: int) -> dict:
    """Every rollout's record, by name."""
    return {
        "narrow_privileged": _single({"privileged": True, "duration_s": 12.0}, steps, 3),
        "narrow_observation_estimate": _single(
            {"privileged": "observation", "observe_estimate": True, "duration_s": 8.0},
            steps, 5),
        "narrow_plain_big_seed": _single({"duration_s": 6.0}, steps // 2, 2**40 + 7),
        "default_rad_s": _single({"scenario": "default", "action_unit": "rad_s",
                                  "observe_estimate": True, "duration_s": 5.0}, steps // 2, 7),
        "vector_privileged": _vector({"privileged": True, "duration_s": 2.0,
                                      "max_episode_steps": 13}, steps // 4, 11),
        "vector_plain": _vector({"duration_s": 1.5}, steps // 4, list(range(20, 28))),
    }


def first_difference(a: dict, b: dict) -> str | None:
    """Where two records first differ, or None."""
    for name in a:
        if name not in b:
            return f"{name}: only in the old tree's record"
        if len(a[name]) != len(b[name]):
            return f"{name}: {len(a[name])} against {len(b[name])} items"
        for i, (x, y) in enumerate(zip(a[name], b[name], strict=True)):
            if x != y:
                return f"{name}: item {i} differs:\n  old {x!r:.600}\n  new {y!r:.600}"
    return None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old", type=Path, nargs="?")
    p.add_argument("new", type=Path, nargs="?")
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child is not None:
        args.child.write_bytes(pickle.dumps(record(args.steps)))
        return
    if args.old is None or args.new is None:
        p.error("expected OLD_TREE and NEW_TREE")
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for tree in (args.old, args.new):
            out = Path(tmp) / f"{len(records)}.pickle"
            env = dict(os.environ, PYTHONPATH=str(tree.resolve()), MUJOCO_GL="disable")
            done = subprocess.run([sys.executable, __file__, "--child", str(out), "--steps",
                                   str(args.steps)], env=env, cwd=tmp, capture_output=True,
                                  text=True)
            if done.returncode != 0:
                sys.exit(f"{tree}: the rollouts failed:\n{done.stderr[-3000:]}")
            records.append(pickle.loads(out.read_bytes()))
    old, new = records
    items = sum(len(v) for v in old.values())
    where = first_difference(old, new)
    if where is None:
        print(f"identical: {len(old)} rollouts, {items} reset and step results, every "
              "observation, reward, flag and info bit for bit")
        return
    print(where)
    sys.exit(1)


if __name__ == "__main__":
    main()
