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
