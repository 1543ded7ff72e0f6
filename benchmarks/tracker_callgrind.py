"""Machine instructions per control period in a tracker and its supervisor, counted by
callgrind: ``tracker_cost.py``'s two parts (the "estimator" and "controller" of the loop's
``timer``) as a count that repeats whatever else runs on the machine.

    PYTHONPATH=TREE python benchmarks/tracker_callgrind.py [--kind belief] [--duration-s 20]
                                                          SCENARIO ...

Runs each scenario (``estimator.kind`` overridden) once to warm up, then again under
``valgrind --tool=callgrind --collect-atstart=no`` with collection toggled on and off around
the two parts (``tick_callgrind.py``'s client request) and the counts dumped after each
period. Prints the median, mean and 90th percentile of the instructions a period. As in
``tick_callgrind.py`` the runs step with ``integrator = Euler`` (valgrind 3.19 cannot decode
MuJoCo's implicit integrator's derivatives): the same for every tree compared. About two
minutes a scenario on a quiet machine.
"""

from __future__ import annotations

import argparse
import glob
import os
import re
import statistics
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tick_callgrind  # noqa: E402 - the client requests' extension

PARTS = ("estimator", "controller")


def child(name: str, kind: str, duration_s: float) -> None:
    """Inside valgrind: run ``name`` twice, collecting the second run's two parts."""
    import cgtoggle
    tick_callgrind.step_with("mjINT_EULER")
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict

    path = find_scenario(name)

    def run():
        table = tomllib.loads(path.read_text())
        table["duration_s"] = duration_s
        table["estimator"] = {"kind": kind}
        return Run(from_dict(table, str(path)))

    run().simulate()

    class Toggle:
        periods = 0

        def start(self, part: str) -> None:
            if part in PARTS:
                cgtoggle.toggle()

        def stop(self, part: str) -> None:
            if part in PARTS:
                cgtoggle.toggle()
                if part == PARTS[-1]:
                    Toggle.periods += 1
                    cgtoggle.dump()

    measured = run()
    measured.loop.timer = Toggle()
    measured.simulate()
    print(f"PERIODS {Toggle.periods}")


def measure(name: str, kind: str, duration_s: float, folder: Path) -> list[int]:
    """The instructions of each period of one run of ``name`` under callgrind."""
    out = folder / f"{name}.out"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(folder)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no",
                    f"--callgrind-out-file={out}", sys.executable, __file__, "--child", name,
                    "--kind", kind, "--duration-s", str(duration_s)],
                   env=env, capture_output=True, text=True, check=True)
    counts = []
    for dump in glob.glob(f"{out}.*"):
        found = re.search(r"^summary: (\d+)", Path(dump).read_text(), re.MULTILINE)
        if found and int(found.group(1)) > 0:
            counts.append(int(found.group(1)))
    return counts


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kind", default="belief")
    p.add_argument("--duration-s", type=float, default=20.0)
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("names", nargs="*", default=["two_axis", "default"])
    args = p.parse_args()
    if args.child:
        child(args.child, args.kind, args.duration_s)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tick_callgrind.build_toggle(folder)
        print("| scenario | tracker | periods | median | mean | 90th percentile |")
        print("|---|---|---|---|---|---|")
        for name in args.names:
            counts = sorted(measure(name, args.kind, args.duration_s, folder))
            print(f"| {name} | {args.kind} | {len(counts)} | {statistics.median(counts):.0f} "
                  f"| {statistics.mean(counts):.0f} | {counts[int(0.9 * len(counts))]} |")


if __name__ == "__main__":
    main()
