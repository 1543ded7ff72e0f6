"""``uwoc-mj bench``: the closed loop against bare MuJoCo stepping of the same model.

Both run in one process on one compiled model: the closed loop (callback, channel, EKF,
controller, drift, trace) for the scenario's duration, then ``mj_step(m, d, N)`` for the same
number of steps with no callback. The two alternate ``repeats`` times and the fastest of each
counts (this machine's timings wander by tens of per cent from run to run).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from uwoc_mj.scenario import Scenario
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.world import World


def _timed(fn) -> float:
    started = time.perf_counter()
    fn()
    return time.perf_counter() - started


def run(scenario: Scenario, repeats: int = 3) -> dict:
    """Steps per second of the closed loop and of bare physics, and their ratio."""
    world = World(scenario)
    m, d = world.model, world.data
    loop = ClosedLoop(world, np.random.default_rng(scenario.seed))
    steps = loop.n_ticks * world.steps_per_period

    def bare() -> None:
        world.reset()
        mujoco.mj_step(m, d, steps)

    # Interleaved, so that a burst of load on the machine hits both alike; fastest counts.
    closed, bare_times = [], []
    for _ in range(repeats):
        closed.append(_timed(loop.run))
        bare_times.append(_timed(bare))
    closed_s, bare_s = min(closed), min(bare_times)
    return {
        "scenario": scenario.name,
        "steps": steps,
        "timestep_s": m.opt.timestep,
        "control_period_s": scenario.controller.period_s,
        "closed_loop_steps_per_s": steps / closed_s,
        "bare_steps_per_s": steps / bare_s,
        "closed_loop_us_per_step": 1e6 * closed_s / steps,
        "bare_us_per_step": 1e6 * bare_s / steps,
        "repeats": repeats,
        "ratio_to_bare_physics": bare_s / closed_s,
    }


def breakdown(scenario: Scenario, periods: int = 200) -> dict:
    """Where a control period's time goes, in microseconds per physics step: bare stepping, the
    callback (installed for one step a period, as the loop does), and the parts of one period
    (channel, estimator, controller, the whole tick with its trace row), each timed on its own
    and spread over the period's steps. Medians of ``periods`` repeats, after a run to a
    steady state."""
    world = World(scenario)
    m, d = world.model, world.data
    loop = ClosedLoop(world, np.random.default_rng(scenario.seed))
    loop.run()
    steps = world.steps_per_period
    n = min(periods, loop.n_ticks)

    def per_step(fn, repeats: int = n) -> float:
        times = []
        for _ in range(repeats):
            started = time.perf_counter()
            fn()
            times.append(time.perf_counter() - started)
        return 1e6 * float(np.median(times)) / steps

    world.reset()
    bare = 1e6 * _timed(lambda: mujoco.mj_step(m, d, steps * n)) / (steps * n)
    from uwoc_mj.sim.loop import installed_callback

    def no_op(model, data) -> None:
        pass

    def with_callback_per_period() -> None:  # as ClosedLoop.run steps: installed for 1 step
        for _ in range(n):
            with installed_callback(no_op):
                mujoco.mj_step(m, d, 1)
            mujoco.mj_step(m, d, steps - 1)

    world.reset()
    with_callback = 1e6 * _timed(with_callback_per_period) / (steps * n)
    mujoco.mj_forward(m, d)
    x_hat = loop.estimator.x
    channel = per_step(lambda: loop.channel.measure(0.0, 1.0, np.zeros(4)))
    from uwoc_mj.tracking.readings import Reading

    estimator = per_step(lambda: loop.estimator.step(Reading(5.0), [0.0]))
    controller = per_step(lambda: loop.controllers[0].command(x_hat))

    def whole_tick():
        loop.trace.rows = 0
        loop._control_period()

    tick = per_step(whole_tick)
    return {"scenario": scenario.name, "bare_us_per_step": bare,
            "callback_us_per_step": with_callback - bare,
            "channel_us_per_step": channel, "estimator_us_per_step": estimator,
            "controller_us_per_step": controller, "control_period_us_per_step": tick,
            "rest_of_period_us_per_step": tick - channel - estimator - controller,
            "steps_per_period": steps}


def scene_growth(seconds: float = 20.0) -> list[dict]:
    """Cost of the closed loop as the scene grows: obstacles (boxes off the beam, in the
    MuJoCo model) 0/10/100 and bubble plumes releasing 0/20/200 bubbles a second (outside the
    model, ray-tested analytically). Wall time per control period and per physics step."""
    from uwoc_mj.scenario import from_dict

    rows = []
    for obstacles, rate in ((0, 0), (10, 0), (100, 0), (0, 20), (0, 200)):
        table = {"duration_s": seconds, "water": {"surface_z_m": 4.0},
                 "obstacles": [{"position_m": [2.5, 3.0 + 0.5 * (i % 10), 0.5 + 0.4 * (i // 10)],
                                "half_size_m": [0.1, 0.1, 0.1]} for i in range(obstacles)]}
        if rate:
            table["bubble_plumes"] = [{"position_m": [2.5, 0.0, 0.0], "rate_hz": rate / 2},
                                      {"position_m": [2.0, 0.2, 0.0], "rate_hz": rate / 2}]
        s = from_dict(table, "<bench>")
        world = World(s)
        loop = ClosedLoop(world, np.random.default_rng(0))
        best = min(_timed(loop.run) for _ in range(3))
        ticks = loop.n_ticks
        rows.append({"obstacles": obstacles, "bubbles_per_s": rate,
                     "us_per_control_period": 1e6 * best / ticks,
                     "us_per_step": 1e6 * best / (ticks * world.steps_per_period)})
    return rows
