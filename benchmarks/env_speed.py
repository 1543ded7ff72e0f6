"""The Gymnasium task's speed against bare MuJoCo stepping of the same model.

    python benchmarks/env_speed.py [--episodes 3] [--repeats 3] [--env uwoc_mj/Align-v1]

Plays whole episodes of the environment made by ``gym.make`` (its wrappers included, resets
counted), then steps the environment's own compiled model with
``mj_step(m, d, N)`` and no callback for the same number of physics steps: the ceiling that
``uwoc-mj bench`` measures for a run (uwoc_mj/bench.py), twice: with MuJoCo's profiling timer
off (``sim/mujoco_log.py``'s ``untimed``, as a run and the environment step) and plain
(``mj_step`` as the mujoco package leaves it, its clock read some 38 times a physics step).
They alternate ``--repeats`` times and the fastest of each counts, in the thread's CPU time
(``time.thread_time``: on a shared machine wall time also counts other processes' turns).
Prints agent steps per second, physics steps per second and the ratios to both bare
physics, with and without the resets, and whether the environment steps with the timer off
(read inside its tick): the ratio that compares like with like is the one with the timer as
the environment has it; the other is labelled as what it is. The policy matters: a tick
costs more while the tracker has the transmitter in view (its update) or finds it again
than while it coasts. ``--policy hold`` (the default) holds the link with a proportional law
on the true misalignment (``privileged=True``: for timing, not a receiver's policy);
``zero`` holds the gimbal still and loses the link more than half of the time.

``--bytecodes`` also counts the Python bytecodes the environment executes outside the loop's
tick (``sys.settrace``, as benchmarks/tick_bytecodes.py counts the tick's), per agent step and
per reset: a count that repeats whatever else runs on the machine, for comparing two versions
of the environment's own work. ``--parts`` splits an agent step's thread CPU time into the
tick, the physics and the environment's own work (``mujoco.mj_step``, ``mj_step1``,
``mj_step2`` and ``ClosedLoop._tick`` timed in place), fastest of ``--repeats`` episodes, and
times the closed loop's own run of the same episode (``ClosedLoop.run``: the scenario's
tracker and controller instead of the agent) beside it; with ``--vector`` also a world's step
of the vector environment split the same way (its autoresets included), from repeats timed
in place between the untimed ones that give its ratio.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

import uwoc_mj  # noqa: F401 - registers the environments
from uwoc_mj.sim.mujoco_log import timer_callback, untimed


def bare_seconds(model, data, steps: int, reset) -> tuple[float, float]:
    """Thread CPU time of ``steps`` bare ``mj_step`` calls (one call, no callback), each from
    ``reset()``: with MuJoCo's profiling timer off, then plain (the package's clock)."""
    times = []
    for timer_off in (True, False):
        reset()
        with untimed() if timer_off else contextlib.nullcontext():
            started = time.thread_time()
            mujoco.mj_step(model, data, steps)
            times.append(time.thread_time() - started)
    return times[0], times[1]


def steps_untimed(task, step=None) -> bool | None:
    """Whether the environment's physics runs with MuJoCo's profiling timer off: read inside
    the tick of one step (``task``: the unwrapped environment, reset; ``step()`` steps it, by
    default ``task.step`` with a zero action); None where libmujoco's ``mjcb_time`` is not
    found."""
    timer = timer_callback()
    if timer is None:
        return None
    seen = []
    hook = lambda _loop, _k: seen.append(timer.value)  # noqa: E731
    task._loop.after_tick.append(hook)
    try:
        if step is None:
            task.step(np.zeros(task.action_space.shape))
        else:
            step()
    finally:
        task._loop.after_tick.remove(hook)
    return seen == [None]


def ratios_line(what: str, off_s: float, plain_s: float, env_s: list[tuple[str, float]],
                untimed_env: bool | None) -> str:
    """The environment's ratios to bare physics with the timer off and to plain mj_step,
    the like-for-like one named."""
    like = ("timer off" if untimed_env else "plain" if untimed_env is False else "unknown")
    off = ", ".join(f"{off_s / t:.2f} ({label})" for label, t in env_s)
    plain = ", ".join(f"{plain_s / t:.2f} ({label})" for label, t in env_s)
    return (f"{what} ratio to bare mj_step with MuJoCo's timer off: {off}; to plain mj_step "
            f"(timer on): {plain}; the environment steps with the timer "
            f"{'off' if untimed_env else 'on' if untimed_env is False else '?'}: like for "
            f"like is {like}")


def holding_policy(task):
    """Half the true misalignment taken out per control period (``info["truth"]``): a stand-in
    for a policy that holds the link, for timing only."""
    gain = 0.5 / task.scenario.controller.period_s / task.action_scale
    axes = ("phi_rad", "tilt_rad")[: task.n_axes]

    def policy(info):
        return np.array([-gain * info["truth"][axis] for axis in axes])

    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="uwoc_mj/Align-v1")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--policy", choices=("hold", "zero"), default="hold")
    parser.add_argument("--vector", type=int, default=0,
                        help="also: gym.make_vec with this many worlds per call")
    parser.add_argument("--bytecodes", action="store_true",
                        help="also: Python bytecodes outside the tick per step and per reset")
    parser.add_argument("--parts", action="store_true",
                        help="also: an agent step's tick, physics and glue; the closed loop")
    args = parser.parse_args()
    if args.vector:
        vector(args)
    env = gym.make(args.env, privileged=True)
    task = env.unwrapped
    policy = (holding_policy(task) if args.policy == "hold"
              else lambda info: np.zeros(env.action_space.shape))
    per_period = task.world.steps_per_period

    def episodes() -> tuple[float, float, int]:
        """CPU time of the episodes, of their resets, and the agent steps taken."""
        total = resets = 0.0
        steps = 0
        in_view.clear()
        for seed in range(args.episodes):
            started = time.thread_time()
            _, info = env.reset(seed=seed)
            resets += time.thread_time() - started
            done = False
            while not done:
                _, _, terminated, truncated, info = env.step(policy(info))
                in_view.append(info["in_view"])
                steps += 1
                done = terminated or truncated
            total += time.thread_time() - started
        return total, resets, steps

    in_view: list[bool] = []
    env.reset(seed=0)  # compile and warm up
    world = task.world
    m, d = world.model, world.data
    untimed_env = steps_untimed(task)
    best_env = best_steps_only = best_bare = best_plain = float("inf")
    for _ in range(args.repeats):
        total, resets, steps = episodes()
        physics_steps = steps * per_period + args.episodes  # each reset's tick 0 steps once
        best_env = min(best_env, total)
        best_steps_only = min(best_steps_only, total - resets)
        off, plain = bare_seconds(m, d, physics_steps, world.reset)
        best_bare, best_plain = min(best_bare, off), min(best_plain, plain)
    print(f"{args.env}: scenario {task.base_scenario.name}, {steps} agent steps of "
          f"{per_period} physics steps ({args.episodes} episodes), fastest of {args.repeats}; "
          f"policy {args.policy}: in view {np.mean(in_view):.0%} of the steps")
    print(f"environment, resets included: {steps / best_env:7.0f} agent steps/s, "
          f"{physics_steps / best_env:8.0f} physics steps/s")
    print(f"environment, steps only:      {steps / best_steps_only:7.0f} agent steps/s, "
          f"{physics_steps / best_steps_only:8.0f} physics steps/s")
    print(f"bare mj_step, timer off:      {steps / best_bare:7.0f} agent steps/s, "
          f"{physics_steps / best_bare:8.0f} physics steps/s")
    print(f"plain mj_step (timer on):     {steps / best_plain:7.0f} agent steps/s, "
          f"{physics_steps / best_plain:8.0f} physics steps/s")
    print(ratios_line("", best_bare, best_plain, [("resets included", best_env),
                                                  ("steps only", best_steps_only)],
                      untimed_env).lstrip())
    resets = []
    for seed in range(10):
        started = time.thread_time()
        env.reset(seed=seed)
        resets.append(time.thread_time() - started)
    print(f"a reset: {1e3 * np.mean(resets):.2f} ms of thread CPU time (mean of 10)")
    if args.bytecodes:
        step, tick = bytecodes(lambda: env.step(np.zeros(env.action_space.shape)), 20)
        reset, _ = bytecodes(lambda: env.reset(seed=1), 5)
        print(f"Python bytecodes outside the tick: {step:.0f} a step, {reset:.0f} a reset; "
              f"in the tick {tick:.0f} a step")
    if args.parts:
        parts(env, policy, args.repeats)
    env.close()


class TimedParts:
    """``mujoco.mj_step``, ``mj_step1``, ``mj_step2`` and ``ClosedLoop._tick`` timed in place
    while on (a context manager): :attr:`physics_s` the thread CPU time in the physics calls
    less a tick run inside one as its control callback, :attr:`tick_s` in the ticks."""

    def __init__(self) -> None:
        self.spent = [0.0, 0.0, 0.0]  # in the physics calls, in the tick, in a tick inside them
        self._inside = False

    @property
    def physics_s(self) -> float:
        return self.spent[0] - self.spent[2]

    @property
    def tick_s(self) -> float:
        return self.spent[1] + self.spent[2]

    def __enter__(self):
        from uwoc_mj.sim.loop import ClosedLoop

        self.spent[:] = [0.0, 0.0, 0.0]
        self._saved = (mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2, ClosedLoop._tick)
        # The compiled stepping calls MuJoCo from C, past these wrappers: while timed, the
        # environment steps through its Python reference (the same physics, bit for bit).
        self._across = ClosedLoop.step_across if hasattr(ClosedLoop, "step_across") else None
        if self._across is not None:
            ClosedLoop.step_across = _across_reference
        step, step1, step2, tick = self._saved

        def timed(physics_call):
            """``physics_call`` wrapped to add its thread CPU time to ``spent[0]``."""
            def call(*args) -> None:
                started, self._inside = time.thread_time(), True
                try:
                    physics_call(*args)
                finally:
                    self._inside = False
                self.spent[0] += time.thread_time() - started
            return call

        def timed_tick(loop) -> None:
            started = time.thread_time()
            tick(loop)
            self.spent[1 if not self._inside else 2] += time.thread_time() - started

        mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2 = timed(step), timed(step1), \
            timed(step2)
        ClosedLoop._tick = timed_tick
        return self

    def __exit__(self, *exc) -> None:
        from uwoc_mj.sim.loop import ClosedLoop

        mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2, ClosedLoop._tick = self._saved
        if self._across is not None:
            ClosedLoop.step_across = self._across


def _across_reference(loop) -> None:
    """``ClosedLoop.step_across`` through its Python reference (the binding's calls)."""
    loop.step_between_ticks(1, loop.world.steps_per_period)
    loop.step_tick()


def parts(env, policy, repeats: int) -> None:
    """An agent step's thread CPU time split in place: the tick (``ClosedLoop._tick``), the
    physics (``mujoco.mj_step``, ``mj_step1``, ``mj_step2``, less a tick run inside one as its
    control callback) and the rest (the environment's own work and its wrappers'), fastest of
    ``repeats`` episodes; then the closed loop's run of the same episode and bare ``mj_step``,
    per control period."""
    from uwoc_mj.runner import Run

    task = env.unwrapped
    best = None
    for _ in range(repeats):
        _, info = env.reset(seed=0)
        with TimedParts() as timer:
            total, steps = 0.0, 0
            done = False
            while not done:
                action = policy(info)
                started = time.thread_time()
                _, _, terminated, truncated, info = env.step(action)
                total += time.thread_time() - started
                steps += 1
                done = terminated or truncated
        tick_s, physics_s = timer.tick_s, timer.physics_s
        one = (total / steps, tick_s / steps, physics_s / steps,
               (total - physics_s - tick_s) / steps)
        best = one if best is None or one[0] < best[0] else best
    loop_s = bare_s = plain_s = float("inf")
    world = task.world
    for _ in range(repeats):
        run = Run(task.scenario, world=world, seed=task.episode_seed)
        started = time.thread_time()
        run.loop.run()
        loop_s = min(loop_s, time.thread_time() - started)
        off, plain = bare_seconds(world.model, world.data, steps * world.steps_per_period + 1,
                                  world.reset)
        bare_s, plain_s = min(bare_s, off), min(plain_s, plain)
    total_us, tick_us, physics_us, rest_us = (1e6 * v for v in best)
    print(f"an agent step: {total_us:.0f} us = tick {tick_us:.0f} + physics {physics_us:.0f} + "
          f"environment {rest_us:.0f} (thread CPU time, timed in place, fastest of {repeats}; "
          f"the physics through the binding, as the compiled stepping's Python reference "
          f"steps it)")
    loop_us, bare_us, plain_us = (1e6 * v / steps for v in (loop_s, bare_s, plain_s))
    print(f"per control period: closed loop's run {loop_us:.0f} us (timer off), bare mj_step "
          f"timer off {bare_us:.0f} us: the loop at {bare_us / loop_us:.2f} of bare physics; "
          f"plain mj_step {plain_us:.0f} us")


def bytecodes(call, repeats: int) -> tuple[float, float]:
    """Python bytecodes executed per ``call()`` outside the loop's tick and inside it
    (``ClosedLoop._tick``, as benchmarks/tick_bytecodes.py counts it), means of ``repeats``
    after one uncounted."""
    from uwoc_mj.sim.loop import ClosedLoop

    call()
    ops = [0, 0]  # outside the tick, inside
    where = [0]

    def local(frame, event, arg):
        if event == "opcode":
            ops[where[0]] += 1
        return local

    def start(frame, event, arg):
        frame.f_trace_opcodes = True
        return local

    tick = ClosedLoop._tick

    def counted(loop) -> None:
        where[0] = 1
        try:
            tick(loop)
        finally:
            where[0] = 0

    ClosedLoop._tick = counted
    try:
        sys.settrace(start)
        for _ in range(repeats):
            call()
    finally:
        sys.settrace(None)
        ClosedLoop._tick = tick
    return ops[0] / repeats, ops[1] / repeats


def vector(args) -> None:
    """``gym.make_vec(..., vectorization_mode="vector_entry_point")`` with ``--vector`` worlds:
    agent steps per second summed over the worlds, resets included (the next step's), against
    bare ``mj_step`` of one world's model for the same physics steps, and against bare
    ``mj_step`` of every world's own model in turn, a period at a time (on one core the worlds'
    data then share the caches, as they do in the vector environment); fastest of
    ``--repeats`` of ``--episodes`` episodes of every world."""
    envs = gym.make_vec(args.env, num_envs=args.vector,
                        vectorization_mode="vector_entry_point", privileged=True)
    task = envs.envs[0]
    per_period, n = task.world.steps_per_period, args.vector
    axes = ("phi_rad", "tilt_rad")[: task.n_axes]
    gain = 0.5 / task.scenario.controller.period_s / task.action_scale
    envs.reset(seed=0)
    untimed_env = steps_untimed(task, lambda: envs.step(np.zeros(envs.action_space.shape)))
    best_env = best_bare = best_turns = best_plain = best_plain_turns = float("inf")
    steps = 0
    timer = TimedParts()
    best_parts = None
    for repeat in range(2 * args.repeats if args.parts else args.repeats):
        timed = args.parts and repeat % 2 == 1  # every other repeat timed in place
        started = time.thread_time()
        _, info = envs.reset(seed=0)
        steps = ended = 0
        stepping = 0.0  # in the steps (the autoresets included)
        if timed:
            timer.__enter__()
        while ended < args.episodes * n:
            if args.policy == "hold":
                actions = np.stack([-gain * info["truth"][a] for a in axes], axis=1)
            else:
                actions = np.zeros(envs.action_space.shape)
            stepped = time.thread_time()
            _, _, terminated, truncated, info = envs.step(actions)
            stepping += time.thread_time() - stepped
            steps += n
            ended += int(np.count_nonzero(terminated | truncated))
        if timed:
            timer.__exit__()
            one = tuple(v / steps for v in (stepping, timer.tick_s, timer.physics_s,
                                            stepping - timer.tick_s - timer.physics_s))
            best_parts = one if best_parts is None or one[0] < best_parts[0] else best_parts
            continue
        best_env = min(best_env, time.thread_time() - started)
        world = task.world
        off, plain = bare_seconds(world.model, world.data, steps * per_period, world.reset)
        best_bare, best_plain = min(best_bare, off), min(best_plain, plain)
        # The same physics steps on each world's own model in turn, a period at a time.
        for timer_off in (True, False):
            for env in envs.envs:
                env.world.reset()
            with untimed() if timer_off else contextlib.nullcontext():
                started = time.thread_time()
                for _ in range(steps // n):
                    for env in envs.envs:
                        mujoco.mj_step(env.world.model, env.world.data, per_period)
                spent = time.thread_time() - started
            if timer_off:
                best_turns = min(best_turns, spent)
            else:
                best_plain_turns = min(best_plain_turns, spent)
    print(f"make_vec, {n} worlds per call: {steps / best_env:7.0f} agent steps/s summed; "
          f"bare mj_step timer off {steps / best_bare:7.0f}, plain {steps / best_plain:7.0f}; "
          f"the {n} worlds in turn timer off {steps / best_turns:7.0f}, plain "
          f"{steps / best_plain_turns:7.0f}")
    print(ratios_line("make_vec's", best_bare, best_plain, [("one world's model", best_env)],
                      untimed_env))
    print(ratios_line("make_vec's", best_turns, best_plain_turns,
                      [(f"the {n} worlds in turn", best_env)], untimed_env))
    if best_parts is not None:
        total_us, tick_us, physics_us, rest_us = (1e6 * v for v in best_parts)
        print(f"a world's step: {total_us:.0f} us = tick {tick_us:.0f} + physics "
              f"{physics_us:.0f} + environment {rest_us:.0f} (its autoresets included; "
              f"thread CPU time, timed in place, fastest of {args.repeats}); bare mj_step of "
              f"one world {1e6 * best_bare / steps:.0f} us a period")
    if args.bytecodes:
        zeros = np.zeros(envs.action_space.shape)
        outside, _ = bytecodes(lambda: envs.step(zeros), 5)
        print(f"Python bytecodes outside the tick: {outside / n:.0f} a world's step")
    envs.close()


if __name__ == "__main__":
    main()
