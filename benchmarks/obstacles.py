"""What obstacles cost the closed loop, per physics step: 0, 10, 100 and 1000 boxes off the
beam that only block light (the default), and 100 that collide (``collides = true``).

    python benchmarks/obstacles.py [--seconds 5] [--repeats 3]

The default scenario with the boxes on a grid beside the link (static and always there, so
built into the world body), and the same 100 boxes timed (appearing at 0.5 s: mocap bodies,
placed when they appear). The cases' closed loops run in rounds, each case once a round
(``uwoc_mj/bench.py``'s ``rounds``, the order turned each round), ``--repeats`` rounds, in
the thread's CPU time (``time.thread_time``), so that other processes' turns on a shared
machine do not count; then bare ``mj_step`` of each model (MuJoCo's timer off, as the loop
steps) the same way. Prints microseconds per physics step (the fastest of each) and the
ratio to no obstacles: the median over the rounds of the case's run over the bare scene's
run of the same round (cases run one after another's repeats met different states of this
machine, which moved the ratio by tenths: docs/performance.md). Asserts nothing.
"""

from __future__ import annotations

import argparse

import mujoco

from uwoc_mj.bench import median_ratios, rounds
from uwoc_mj.runner import Run
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.mujoco_log import untimed


def scenario(n: int, seconds: float, *, collides: bool = False, appear_s: float = 0.0):
    boxes = [{"position_m": [2.5, 3.0 + 0.5 * (i % 10), 0.5 + 0.4 * (i // 10 % 10)
                             + 4.5 * (i // 100)],
              "half_size_m": [0.1, 0.1, 0.1], "collides": collides, "appear_s": appear_s}
             for i in range(n)]
    # Water deep enough for the 1000 boxes' ten layers (up to z = 45 m), in every case alike.
    return from_dict({"duration_s": seconds, "water": {"surface_z_m": 50.0},
                      "obstacles": boxes}, "<obstacles>")


def measure(cases, repeats: int) -> list[tuple[float, float, float]]:
    """(closed loop, bare mj_step) microseconds per physics step, fastest of ``repeats``
    rounds, and the closed loop's ratio to the first case's (the median of the rounds')."""
    runs = [Run(s) for s in cases]

    def bare(world, steps):
        def step() -> None:
            world.reset()
            with untimed():
                mujoco.mj_step(world.model, world.data, steps)
        return step

    steps = [run.loop.n_ticks * run.world.steps_per_period for run in runs]
    closed = rounds([run.loop.run for run in runs], repeats)
    physics = rounds([bare(run.world, n) for run, n in zip(runs, steps, strict=True)], repeats)
    return [(1e6 * min(c) / n, 1e6 * min(p) / n, ratio) for c, p, n, ratio in
            zip(closed, physics, steps, median_ratios(closed), strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cases = [("none", scenario(0, args.seconds))]
    cases += [(f"{n} light only", scenario(n, args.seconds)) for n in (10, 100, 1000)]
    cases.append(("100 timed, light only", scenario(100, args.seconds, appear_s=0.5)))
    cases.append(("100 colliding", scenario(100, args.seconds, collides=True)))
    print("| obstacles | closed loop us/step | ratio to none | bare mj_step us/step |")
    print("|---|---|---|---|")
    measured = measure([s for _, s in cases], args.repeats)
    for (name, _), (closed, physics, ratio) in zip(cases, measured, strict=True):
        print(f"| {name} | {closed:.1f} | {ratio:.2f} | {physics:.1f} |", flush=True)


if __name__ == "__main__":
    main()
