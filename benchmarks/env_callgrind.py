"""Machine instructions of the Gymnasium task's steps and resets against bare MuJoCo stepping
of the same model, counted by callgrind: a count that repeats whatever else runs on the
machine, for comparing two versions of the environment.

    PYTHONPATH=TREE python benchmarks/env_callgrind.py [--duration-s 10] [--vector 8]
        [--vector-duration-s 3] [--without-tick]

Runs under ``valgrind --tool=callgrind --collect-atstart=no`` a child that makes
``uwoc_mj/Align-v1`` (``gym.make``, ``privileged=True``, episodes of ``--duration-s``), plays
one episode uncounted with benchmarks/env_speed.py's holding policy, then counts, each apart
(a callgrind client request toggled around it and its counters dumped after it): the next
episode's reset, its steps, and bare ``mujoco.mj_step(m, d, N)`` of the environment's own
model for the same physics steps (the ceiling), plain (MuJoCo's profiling timer on, as the
mujoco package leaves it) and with the timer off (``sim/mujoco_log.py``'s ``untimed``); the
environment's own step is printed with the timer as it has it (read inside its tick), and
the ratio to the bare stepping with the same timer is the one that compares like with
like. With ``--vector N`` also
``gym.make_vec(..., vectorization_mode="vector_entry_point")`` of N worlds, episodes of
``--vector-duration-s``: one step uncounted, then the steps until every world's episode
ended and the step that resets them, against bare ``mj_step`` of one world's model and of
the N worlds' models in turn, a period at a time, for the same periods (plain and with the
timer off).
Prints instructions per agent step and the ratios bare / environment. ``--without-tick``
leaves the loop's tick out of every count (collection off while ``ClosedLoop._tick`` runs):
what is left outside the physics is the environment's own work, Gymnasium's wrappers and the
vector environment's batching included.

The models step with ``integrator = RK4``: valgrind 3.19 cannot decode an instruction in
MuJoCo's implicit integrators' derivatives (``mjd_passive_vel``, the scenario's
``implicitfast``), and with ``Euler`` the gimbal's servo loop does not hold the link (in view
17 % of the steps against 100 % with RK4 and with ``implicitfast``), so the tracker's work
would be another's. RK4's step costs more than ``implicitfast``'s (1.7 against 1.3 ms an agent
step in thread CPU time), so its ceiling is higher and these ratios higher than the task's;
the instructions outside the physics (``mj_step``, ``mj_step1``, ``mj_step2``) are the
environment's and its tick's work as it is, the figure to compare between trees.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tick_callgrind  # noqa: E402 - the client requests' extension

#: Collection is on (inside :func:`counted`).
_COUNTING = [False]


def counted(call):
    """``call()`` with collection on, its counters dumped after it (one part file each)."""
    import cgtoggle

    _COUNTING[0] = True
    cgtoggle.toggle()
    try:
        return call()
    finally:
        cgtoggle.toggle()
        _COUNTING[0] = False
        cgtoggle.dump()


def leave_out_the_tick() -> None:
    """``ClosedLoop._tick`` with collection off while it runs: the parts then count the
    environment's own work and the physics only (``--without-tick``)."""
    import cgtoggle

    from uwoc_mj.sim.loop import ClosedLoop

    tick = ClosedLoop._tick

    def uncounted(loop) -> None:
        counting = _COUNTING[0]
        if counting:
            cgtoggle.toggle()
        try:
            tick(loop)
        finally:
            if counting:
                cgtoggle.toggle()

    ClosedLoop._tick = uncounted


def child(duration_s: float, n_vector: int, vector_duration_s: float,
          without_tick: bool = False) -> None:
    """Inside valgrind: the parts in order, their agent steps printed."""
    import mujoco

    tick_callgrind.step_with("mjINT_RK4")
    if without_tick:
        leave_out_the_tick()
    import gymnasium as gym
    import numpy as np
    from env_speed import holding_policy

    import uwoc_mj  # noqa: F401 - registers the environments
    from uwoc_mj.sim.mujoco_log import timer_callback, untimed

    env = gym.make("uwoc_mj/Align-v1", privileged=True, duration_s=duration_s)
    task = env.unwrapped
    policy = holding_policy(task)

    def episode() -> int:
        _, info = env.reset(seed=0)
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, info = env.step(policy(info))
            steps += 1
            done = terminated or truncated
        return steps

    episode()  # uncounted: imports, first calls
    _, info = counted(lambda: env.reset(seed=1))
    box = [info]

    def steps() -> int:
        count, done = 0, False
        while not done:
            _, _, terminated, truncated, box[0] = env.step(policy(box[0]))
            count += 1
            done = terminated or truncated
        return count

    timer, seen = timer_callback(), []
    task._loop.after_tick.append(lambda _loop, _k: seen.append(
        None if timer is None else timer.value))
    n = counted(steps)
    world = task.world
    world.reset()
    physics_steps = n * world.steps_per_period
    counted(lambda: mujoco.mj_step(world.model, world.data, physics_steps))
    world.reset()
    with untimed():
        counted(lambda: mujoco.mj_step(world.model, world.data, physics_steps))
    print(f"STEPS {n} {world.steps_per_period}")
    print(f"UNTIMED {int(timer is not None and set(seen) == {None})}")
    if not n_vector:
        return
    envs = gym.make_vec("uwoc_mj/Align-v1", num_envs=n_vector,
                        vectorization_mode="vector_entry_point", privileged=True,
                        duration_s=vector_duration_s)
    axes = ("phi_rad", "tilt_rad")[: task.n_axes]
    gain = 0.5 / task.scenario.controller.period_s / task.action_scale

    def vector_episode() -> int:
        """Steps until every world ended an episode and was reset by a step (the first
        observation of the next)."""
        calls = ended = 0
        while ended < n_vector:
            actions = np.stack([-gain * box[0]["truth"][a] for a in axes], axis=1)
            _, _, terminated, truncated, box[0] = envs.step(actions)
            calls += 1
            ended += int(np.count_nonzero(terminated | truncated))
        _, _, _, _, box[0] = envs.step(np.zeros(envs.action_space.shape))  # the resets
        return calls + 1

    _, box[0] = envs.reset(seed=0)
    _, _, _, _, box[0] = envs.step(np.zeros(envs.action_space.shape))  # uncounted
    calls = counted(vector_episode)
    for e in envs.envs:
        e.world.reset()

    def turns() -> None:
        for _ in range(calls):
            for e in envs.envs:
                mujoco.mj_step(e.world.model, e.world.data, world.steps_per_period)

    counted(turns)
    for e in envs.envs:
        e.world.reset()
    with untimed():
        counted(turns)
    print(f"VECTOR {calls}")


def parts(out_file: Path) -> list[int]:
    """The instructions of each dumped part, in order."""
    found = []
    for part in sorted(out_file.parent.glob(out_file.name + ".*"),
                       key=lambda p: int(p.suffix[1:])):
        text = part.read_text(errors="replace")
        match = re.search(r"^(?:summary|totals): (\d+)", text, re.MULTILINE)
        found.append(int(match.group(1)) if match else 0)
    return found


def physics_in(part: Path) -> int:
    """The instructions of a part inside ``mj_step``, ``mj_step1`` and ``mj_step2``
    (inclusive, callgrind_annotate's)."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100",
                           str(part)], capture_output=True, text=True, check=True).stdout
    total = 0
    for name in ("mj_step", "mj_step1", "mj_step2"):
        match = re.search(rf"^\s*([\d,]+) \([^)]*\)\s+\S*:{name} \[", text, re.MULTILINE)
        total += int(match.group(1).replace(",", "")) if match else 0
    return total


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration-s", type=float, default=10.0)
    p.add_argument("--vector", type=int, default=0)
    p.add_argument("--vector-duration-s", type=float, default=3.0)
    p.add_argument("--keep", type=Path, help="also: copy callgrind's part files here (for "
                   "callgrind_annotate)")
    p.add_argument("--without-tick", action="store_true", help="leave the loop's tick "
                   "out of every count: the environment's own work and the physics")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        child(args.duration_s, args.vector, args.vector_duration_s, args.without_tick)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tick_callgrind.build_toggle(folder)
        here = str(Path(__file__).resolve().parent)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [str(folder), here] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
        out_file = folder / "env.out"
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", "--collect-atstart=no",
             f"--callgrind-out-file={out_file}", sys.executable, __file__, "--child",
             "--duration-s", str(args.duration_s), "--vector", str(args.vector),
             "--vector-duration-s", str(args.vector_duration_s)]
            + (["--without-tick"] if args.without_tick else []),
            env=env, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"the child failed:\n{run.stdout[-2000:]}\n{run.stderr[-4000:]}")
        steps, per_period = map(int, re.search(r"STEPS (\d+) (\d+)", run.stdout).groups())
        counts = parts(out_file)
        physics = physics_in(out_file.parent / (out_file.name + ".2"))
        if args.keep is not None:
            args.keep.mkdir(parents=True, exist_ok=True)
            for part in folder.glob(out_file.name + ".*"):
                shutil.copy(part, args.keep / part.name)
        reset, stepped, plain, bare = counts[:4]
        timer_off = re.search(r"UNTIMED (\d)", run.stdout).group(1) == "1"
        like = "timer off" if timer_off else "plain"
        print(f"uwoc_mj/Align-v1, {args.duration_s:g} s episodes: {steps} agent steps of "
              f"{per_period} physics steps; the environment steps with MuJoCo's timer "
              f"{'off' if timer_off else 'on'}: like for like is {like}"
              + (" (the tick left out of every count: the ratios are not the task's)"
                 if args.without_tick else ""))
        print(f"a reset {reset:,} instructions; a step {stepped / steps:,.0f}; bare mj_step "
              f"timer off {bare / steps:,.0f} a period, plain {plain / steps:,.0f}")
        print(f"outside the physics: {(stepped - physics) / steps:,.0f} a step (the physics "
              f"{physics / steps:,.0f})")
        for name, ceiling in (("bare mj_step, timer off", bare), ("plain mj_step", plain)):
            print(f"ratio to {name}: {ceiling / stepped:.3f} (steps only), "
                  f"{ceiling * (1 + 1 / (steps * per_period)) / (stepped + reset):.3f} (the "
                  f"reset included, its tick 0's physics step in the ceiling)")
        if args.vector:
            calls = int(re.search(r"VECTOR (\d+)", run.stdout).group(1))
            vec, turns, turns_off = counts[4:7]
            worlds = calls * args.vector
            vec_physics = physics_in(out_file.parent / (out_file.name + ".5"))
            print(f"make_vec, {args.vector} worlds: {calls} calls, a world's step "
                  f"{vec / worlds:,.0f} instructions (resets included; outside the physics "
                  f"{(vec - vec_physics) / worlds:,.0f})")
            for name, one, many in (("bare mj_step, timer off", bare, turns_off),
                                    ("plain mj_step", plain, turns)):
                print(f"  ratio to {name}: of one world {one / steps * worlds / vec:.3f}, of "
                      f"the worlds in turn ({many / worlds:,.0f} a period) {many / vec:.3f}")


if __name__ == "__main__":
    main()
