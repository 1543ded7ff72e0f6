"""What the sway's bearing history costs (``tracking/sway.py``: ``SwayHistory.add`` at each
sure lit period, ``SwayHistory.fit`` at every SWAY_REFIT bearings and at a loss), on the
operations a shipped scenario's run makes, replayed in the tree on PYTHONPATH.

    PYTHONPATH=TREE python benchmarks/sway_fit_cost.py --ops OPS [--duration-s 60]
        [--integrator own] [--repeats 5] [--callgrind] [--results OUT] [NAME]

Where OPS does not exist, runs NAME (default ``belief_lens``) for ``--duration-s`` (with its
own integrator, or ``--integrator mjINT_EULER`` / ``mjINT_RK4`` as ``tick_callgrind.py``'s
runs step) and writes every history's operations to OPS (a pickle: the history's number,
the operation, its arguments, in the run's order). Then replays OPS on the tree's
``SwayHistory``: prints the thread CPU time of the whole replay (the least of ``--repeats``,
the tables made in a first replay not counted) and, with ``--callgrind``, the instructions
of the adds and of the fits over one replay (``valgrind --tool=callgrind``, collection
toggled around those calls only: ``tick_callgrind.py``'s client requests), a count that does
not depend on the machine's load: cold, the process's first replay (the grids' tables made
in it, as in a run from the command line), and warm, a second (as in a process that ran
other runs first: a sweep's, the zoo's). ``--results OUT`` writes every fit's
result (the fields of its ``SwayFit``, or None) to OUT, to compare two trees' with ``cmp``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import pickle
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tick_callgrind  # noqa: E402 - the client requests' extension and the integrator


def record(name: str, duration_s: float, integrator: str) -> list[tuple]:
    """(history, operation, args) of every SwayHistory call of NAME's run, in order."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.runner import Run
    from uwoc_mj.tracking import sway

    if integrator != "own":
        tick_callgrind.step_with(integrator)
    ops: list[tuple] = []
    numbers: dict[int, int] = {}
    originals = {op: getattr(sway.SwayHistory, op) for op in ("add", "fit", "clear")}

    def logged(op):
        def call(self, *args):
            ops.append((numbers.setdefault(id(self), len(numbers)), op,
                        tuple(list(a) if isinstance(a, list | tuple) else a for a in args)))
            return originals[op](self, *args)
        return call

    for op in originals:
        setattr(sway.SwayHistory, op, logged(op))
    try:
        base = sc.load(scenarios_dir() / f"{name}.toml")
        Run(sc.with_overrides(base, duration_s=duration_s, where=name)).loop.run()
    finally:
        for op, f in originals.items():
            setattr(sway.SwayHistory, op, f)
    return ops


def replay(ops: list[tuple], around=None) -> list:
    """Every operation on fresh histories, ``around`` (a pair of callables, or None) called
    before and after each one it names ({"add": (on, off), ...}); the fits' results."""
    from uwoc_mj.tracking.sway import SwayHistory

    histories: dict[int, SwayHistory] = {}
    results = []
    around = around or {}
    for number, op, args in ops:
        h = histories.get(number)
        if h is None:
            h = histories[number] = SwayHistory()
        pair = around.get(op)
        if pair is not None:
            pair[0]()
        got = getattr(h, op)(*args)
        if pair is not None:
            pair[1]()
        if op == "fit":
            results.append(None if got is None else dataclasses.astuple(got))
    return results


def child(ops_file: str, what: str, warm: bool) -> None:
    """Inside valgrind: one replay with ``what`` collected, the first in the process (the
    tables made in it, as in a run) or, ``warm``, after one that made them."""
    import cgtoggle
    ops = pickle.loads(Path(ops_file).read_bytes())
    if warm:
        replay(ops)
    replay(ops, {what: (cgtoggle.toggle, cgtoggle.toggle)})
    print(f"CALLS {sum(1 for op in ops if op[1] == what)}")


def counted(ops_file: Path, what: str, folder: Path, warm: bool) -> tuple[int, int]:
    """(instructions collected, calls) of ``what`` ("add" or "fit") over one replay, the
    process's first or (``warm``) its second."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(folder)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    out = subprocess.run(
        ["valgrind", "--tool=callgrind", "--collect-atstart=no",
         f"--callgrind-out-file={folder / (what + '.out')}", sys.executable, __file__,
         "--child", what, "--ops", str(ops_file)] + (["--warm"] if warm else []),
        env=env, capture_output=True, text=True, check=True)
    calls = int(re.search(r"CALLS (\d+)", out.stdout).group(1))
    return int(re.search(r"Collected : (\d+)", out.stderr).group(1)), calls


def _thread_s(f, *args) -> float:
    """The thread CPU time (s) of one call of ``f(*args)``."""
    start = time.thread_time()
    f(*args)
    return time.thread_time() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ops", required=True, help="the recorded operations (made if missing)")
    p.add_argument("--duration-s", type=float, default=60.0)
    p.add_argument("--integrator", default="own",
                   choices=("own",) + tick_callgrind.INTEGRATORS)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--callgrind", action="store_true")
    p.add_argument("--results", help="write the fits' results here (a pickle)")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("name", nargs="?", default="belief_lens")
    args = p.parse_args()
    if args.child:
        child(args.ops, args.child, args.warm)
        return
    ops_file = Path(args.ops)
    if not ops_file.exists():
        ops_file.write_bytes(pickle.dumps(record(args.name, args.duration_s, args.integrator)))
    ops = pickle.loads(ops_file.read_bytes())
    fits = sum(1 for op in ops if op[1] == "fit")
    results = replay(ops)  # the tables made
    if args.results:
        Path(args.results).write_bytes(pickle.dumps(results))
    best = min(_thread_s(replay, ops) for _ in range(args.repeats))
    found = sum(r is not None for r in results)
    print(f"{len(ops)} operations, {fits} fits ({found} sways): {1e3 * best:.2f} ms thread CPU"
          f" a replay (least of {args.repeats})")
    if args.callgrind:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            tick_callgrind.build_toggle(folder)
            for warm in (False, True):
                for what in ("add", "fit"):
                    n, calls = counted(ops_file, what, folder, warm)
                    print(f"  {what} ({'warm: a second replay' if warm else 'cold: a run'}):"
                          f" {n} instructions over {calls} calls ({n // max(calls, 1)} a call)")


if __name__ == "__main__":
    main()
