"""A local sweep against the same runs in one process with the world compiled once.

    python benchmarks/sweep_reuse.py [--runs 20] [--duration-s 1] [--jobs 1] [--repeats 2]

The default scenario, ``--runs`` seeds of ``--duration-s`` each: ``sweep.run_sweep`` (a
process pool of ``--jobs`` workers, each reusing its compiled world across runs of the same
world, as Ray's workers do), then ``runner.run_scenario`` for the same seeds in this process
on one ``World``. Both write every run's files. Timed in CPU seconds, this process (all its
threads: the pool's own count) plus its reaped child processes (``resource.getrusage``), so
that other processes on a shared machine do not count; the fastest of ``--repeats``, and the
first repeat's too (the sweep's first pays the imports a ``uwoc-mj sweep`` command pays:
matplotlib's when it draws). Prints both and their ratio; asserts nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import resource
import shutil
import tempfile
from pathlib import Path

from uwoc_mj import runner, sweep
from uwoc_mj.resources import find_scenario
from uwoc_mj.scenario import load, with_overrides
from uwoc_mj.sim.world import World


def _cpu(who: int) -> float:
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def _children_cpu() -> float:
    return _cpu(resource.RUSAGE_CHILDREN)


def _own_cpu() -> float:
    return _cpu(resource.RUSAGE_SELF)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--duration-s", type=float, default=1.0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--check", action="store_true",
                        help="each sweep run checked first, as `uwoc-mj sweep` does (without "
                        "--no-check): the one process runs the same check before each run")
    args = parser.parse_args()
    head_check = None
    if args.check:
        from uwoc_mj.design.check import run_record as head_check
    s = with_overrides(load(find_scenario("default")), duration_s=args.duration_s,
                       where="default")
    seeds = list(range(args.runs))
    scratch = Path(tempfile.mkdtemp(prefix="uwoc-sweep-reuse-"))
    sweeps, ones = [], []
    try:
        for i in range(args.repeats):
            children, own = _children_cpu(), _own_cpu()
            sweep.run_sweep(s, scratch / f"sweep{i}", seeds, [s.controller.kind], args.jobs,
                            "<bench>", stream=io.StringIO(), head_check=head_check)
            sweeps.append(_children_cpu() - children + _own_cpu() - own)
            own = _own_cpu()
            world = World(s)
            for seed in seeds:
                if head_check is not None:
                    head_check(dataclasses.replace(s, seed=seed), world)
                runner.run_scenario(dataclasses.replace(s, seed=seed),
                                    scratch / f"one{i}" / str(seed), world=world)
            ones.append(_own_cpu() - own)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"{args.runs} runs of {args.duration_s:g} s, {args.jobs} worker(s)"
          f"{', each checked first' if args.check else ''}: sweep "
          f"{min(sweeps):.2f} CPU s, one process with one world {min(ones):.2f} CPU s, "
          f"ratio {min(sweeps) / min(ones):.2f} (first repeat: {sweeps[0]:.2f} against "
          f"{ones[0]:.2f}, {sweeps[0] / ones[0]:.2f})")


if __name__ == "__main__":
    main()
