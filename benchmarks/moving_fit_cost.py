"""What the first-light fit of a moving transmitter costs (``supervisor.fit_moving_light``),
compiled (belief.c's ``moving_scores`` over its grid) and in numpy (the reference,
``supervisor._moving_scores_python``), on the fits a shipped scenario's run makes.

    PYTHONPATH=$PWD python benchmarks/moving_fit_cost.py [--duration-s 11] [--repeats 5]
        [--integrator mjINT_EULER] [--callgrind] [NAME]

Runs NAME (default ``belief_lens``) for ``--duration-s`` stepping with ``--integrator``
(Euler by default, as ``tick_callgrind.py``'s runs: with its own integrator ``belief_lens``'s
one fit scores within the chi-square quantile and the moving fit is not made), keeps the
arguments of every moving fit its supervisor makes, checks that both paths give the same
result to the bit, and prints each fit's thread CPU time on both (the least of
``--repeats``); with ``--callgrind`` also the instructions of each path over those fits,
counted by callgrind (``valgrind --tool=callgrind``, collection toggled around the calls
only: ``tick_callgrind.py``'s client requests), which do not depend on the machine's load.
"""

from __future__ import annotations

import argparse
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


def recorded_fits(name: str, duration_s: float, integrator: str) -> list[tuple]:
    """The (args, kwargs) of every ``fit_moving_light`` call of NAME's run."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.runner import Run
    from uwoc_mj.tracking import supervisor as sv

    if integrator != "own":
        tick_callgrind.step_with(integrator)
    calls: list[tuple] = []
    fit = sv.fit_moving_light

    def recorded(*args, **kwargs):
        calls.append((args, kwargs))
        return fit(*args, **kwargs)

    sv.fit_moving_light = recorded
    try:
        base = sc.load(scenarios_dir() / f"{name}.toml")
        Run(sc.with_overrides(base, duration_s=duration_s, where=name)).loop.run()
    finally:
        sv.fit_moving_light = fit
    return calls


def run_fits(calls: list[tuple], compiled: bool, around=None) -> list:
    """Each recorded fit on the compiled path or numpy's, ``around`` (a context's enter and
    exit, callgrind's toggle) around each call only."""
    from uwoc_mj.tracking import supervisor as sv

    grid = sv._MOVING_GRID[0] if sv._MOVING_GRID else sv._compiled_grid(None, None)
    sv._MOVING_GRID[:] = [grid if compiled else None]
    results = []
    try:
        for args, kwargs in calls:
            if around is not None:
                around()
            results.append(sv.fit_moving_light(*args, **kwargs))
            if around is not None:
                around()
    finally:
        sv._MOVING_GRID[:] = [grid]
    return results


def child(path: str, compiled: bool) -> None:
    """Inside valgrind: the pickled fits, collected around each call."""
    import cgtoggle

    with open(path, "rb") as f:
        calls = pickle.load(f)
    run_fits(calls, compiled)  # once uncollected: imports and first calls out of the count
    run_fits(calls, compiled, cgtoggle.toggle)
    print(f"FITS {len(calls)}")


def counted(path: Path, compiled: bool, folder: Path) -> int:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(folder)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    out = subprocess.run(
        ["valgrind", "--tool=callgrind", "--collect-atstart=no",
         f"--callgrind-out-file={folder / 'fit.out'}", sys.executable, __file__, "--child",
         str(path), "--compiled", "1" if compiled else "0"],
        env=env, capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", out.stderr).group(1))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration-s", type=float, default=11.0)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--integrator", default="mjINT_EULER",
                   choices=tick_callgrind.INTEGRATORS + ("own",),
                   help="the integrator the run steps with (own: the scenario's)")
    p.add_argument("--callgrind", action="store_true", help="count instructions too")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--compiled", help=argparse.SUPPRESS)
    p.add_argument("name", nargs="?", default="belief_lens")
    args = p.parse_args()
    if args.child:
        child(args.child, args.compiled == "1")
        return
    calls = recorded_fits(args.name, args.duration_s, args.integrator)
    print(f"{args.name}: {len(calls)} moving fits in {args.duration_s:g} s "
          f"({args.integrator})")
    if not calls:
        return
    same = run_fits(calls, True) == run_fits(calls, False)
    print(f"compiled and numpy results the same to the bit: {same}")
    for label, compiled in (("compiled", True), ("numpy", False)):
        best = []
        for _ in range(args.repeats):
            start = time.thread_time()
            run_fits(calls, compiled)
            best.append(time.thread_time() - start)
        print(f"{label}: {min(best) * 1e3 / len(calls):.2f} ms a fit (least of "
              f"{args.repeats}, thread CPU)")
    if args.callgrind:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            tick_callgrind.build_toggle(folder)
            path = folder / "fits.pkl"
            with open(path, "wb") as f:
                pickle.dump(calls, f)
            for label, compiled in (("compiled", True), ("numpy", False)):
                n = counted(path, compiled, folder)
                print(f"{label}: {n / len(calls):.0f} instructions a fit (callgrind)")


if __name__ == "__main__":
    main()
