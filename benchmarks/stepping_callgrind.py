"""Machine instructions a physics step of a closed-loop run outside its tick, against bare
``mj_step`` of the same model, counted by callgrind: what the loop's stepping adds to the
physics (the calls into MuJoCo and the Python between them), a count that repeats whatever
else runs on the machine.

    PYTHONPATH=TREE python benchmarks/stepping_callgrind.py [--duration-s 4]
        [--integrator mjINT_EULER] [--cache-sim] [--keep DIR] NAME ...

Runs each shipped scenario NAME under ``valgrind --tool=callgrind --collect-atstart=no``:
once uncounted (imports, first calls), then again counting inside ``ClosedLoop._step`` only
(the stepping: ``begin()``'s set-up left out) with collection off while ``ClosedLoop._tick``
runs; then bare ``mujoco.mj_step(m, d, N)`` of the same model from its reset for the same
physics steps, with MuJoCo's profiling timer off (as the loop steps, ``sim/mujoco_log.py``'s
``untimed``; where the tree has it) and on (as the mujoco package leaves it). Prints
instructions a physics step of each and what the loop adds over bare stepping, a step and a
period. ``--cache-sim`` has callgrind simulate the caches too (its D1 and LL read and write
misses a step, ``callgrind_annotate`` shows them per function in the part files kept with
``--keep``). The models step with the integrator valgrind 3.19 runs (``--integrator``,
tick_callgrind.py's ``step_with``). Takes about a minute a scenario.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tick_callgrind  # noqa: E402 - the client requests' extension


def child(name: str, duration_s: float, integrator: str) -> None:
    """Inside valgrind: the three counted parts, each dumped to its own part file."""
    import cgtoggle
    import mujoco

    tick_callgrind.step_with(integrator)
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.runner import Run

    try:
        from uwoc_mj.sim.mujoco_log import untimed
    except ImportError:  # a tree from before it: its runs step with the timer on
        untimed = contextlib.nullcontext
    run = Run(sc.with_overrides(sc.load(scenarios_dir() / f"{name}.toml"),
                                duration_s=duration_s, where=name))
    loop, world = run.loop, run.world
    loop.run()  # uncounted
    tick, step = loop._tick, loop._step

    def tick_uncounted() -> None:
        cgtoggle.toggle()
        try:
            tick()
        finally:
            cgtoggle.toggle()

    def step_counted(*args) -> None:
        cgtoggle.toggle()
        try:
            step(*args)
        finally:
            cgtoggle.toggle()

    loop._tick, loop._step = tick_uncounted, step_counted
    loop.run()
    cgtoggle.dump()
    steps = loop.n_ticks * world.steps_per_period
    for timer in (untimed, contextlib.nullcontext):
        world.reset()
        with timer():
            cgtoggle.toggle()
            mujoco.mj_step(world.model, world.data, steps)
            cgtoggle.toggle()
        cgtoggle.dump()
    print(f"STEPS {steps} {world.steps_per_period}")


def totals(part: Path) -> dict[str, int]:
    """The events of a dumped part (Ir, and the cache simulation's when on)."""
    text = part.read_text(errors="replace")
    events = re.search(r"^events: (.*)$", text, re.MULTILINE).group(1).split()
    values = re.search(r"^(?:summary|totals): (.*)$", text, re.MULTILINE).group(1).split()
    return dict(zip(events, map(int, values), strict=False))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration-s", type=float, default=4.0)
    p.add_argument("--integrator", default="mjINT_EULER", choices=tick_callgrind.INTEGRATORS)
    p.add_argument("--cache-sim", action="store_true", help="simulate the caches too")
    p.add_argument("--keep", type=Path, help="copy callgrind's part files here")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("names", nargs="*")
    args = p.parse_args()
    if args.child:
        child(args.child, args.duration_s, args.integrator)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tick_callgrind.build_toggle(folder)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [str(folder)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
        for name in args.names:
            out = folder / f"{name}.out"
            done = subprocess.run(
                ["valgrind", "--tool=callgrind", "--collect-atstart=no",
                 *(["--cache-sim=yes"] if args.cache_sim else []),
                 f"--callgrind-out-file={out}", sys.executable, __file__, "--child", name,
                 "--duration-s", str(args.duration_s), "--integrator", args.integrator],
                env=env, capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"{name}: the child failed:\n{done.stderr[-3000:]}")
            steps, period = map(int, re.search(r"STEPS (\d+) (\d+)", done.stdout).groups())
            loop, bare, plain = (totals(folder / f"{name}.out.{i}") for i in (1, 2, 3))
            print(f"{name}: instructions a physics step outside the tick {loop['Ir'] / steps:,.0f}"
                  f", bare mj_step {bare['Ir'] / steps:,.0f} (timer off), "
                  f"{plain['Ir'] / steps:,.0f} (timer on); the loop adds "
                  f"{(loop['Ir'] - bare['Ir']) / steps:,.0f} a step, "
                  f"{(loop['Ir'] - bare['Ir']) / steps * period:,.0f} a period")
            if args.cache_sim:
                for event in ("D1mr", "D1mw", "DLmr", "DLmw", "I1mr"):
                    if event in loop:
                        print(f"  {event} a step: {loop[event] / steps:,.1f} outside the tick, "
                              f"{bare[event] / steps:,.1f} bare")
            if args.keep is not None:
                args.keep.mkdir(parents=True, exist_ok=True)
                for part in folder.glob(f"{name}.out*"):
                    shutil.copy(part, args.keep / part.name)


if __name__ == "__main__":
    main()
