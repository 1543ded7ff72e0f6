"""What a tracker and its supervisor cost per control period, in thread CPU time.

    python benchmarks/tracker_cost.py [--kinds belief,circular_scan] [--duration-s 30]
                                      [--repeats 1] [SCENARIO ...]

Each scenario runs once per tracker kind (``estimator.kind`` overridden) and the loop's own
``timer`` hook (``sim/loop.py``) brackets the tick's "estimator" part (the supervisor's tick:
the tracker's step or coast, the first-light fit, the search's bookkeeping) and its
"controller" part (the supervisor's command: the controllers or the search). Each part is
timed with ``time.thread_time_ns`` (CPU time of this thread: a shared machine's other load
does not count). Printed per run: mean, median and 99th percentile of the two parts' sum per
control period (us), and their share of the tick. With ``--repeats R`` each run is made R
times (the same seed: the same periods) and each period's least time over the R is kept,
which leaves out most of what a shared machine's other load adds to a period.
docs/performance.md quotes it.
"""

from __future__ import annotations

import argparse
import time
import tomllib

import numpy as np


class ThreadTimer:
    """The loop's ``timer``: thread CPU time per part, one entry per tick."""

    PARTS = ("estimator", "controller")

    def __init__(self) -> None:
        self.ns: dict[str, list[int]] = {p: [] for p in self.PARTS}
        self._started: dict[str, int] = {}

    def start(self, part: str) -> None:
        self._started[part] = time.thread_time_ns()

    def stop(self, part: str) -> None:
        if part in self.ns:
            self.ns[part].append(time.thread_time_ns() - self._started[part])


def _per_period_ns(scenario: str, kind: str, duration_s: float) -> np.ndarray:
    """One run's estimator + supervisor thread CPU time per control period (ns)."""
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict

    path = find_scenario(scenario)
    table = tomllib.loads(path.read_text())
    table["duration_s"] = duration_s
    table["estimator"] = {"kind": kind}
    run = Run(from_dict(table, str(path)))
    timer = ThreadTimer()
    run.loop.timer = timer
    run.simulate()
    return np.array(timer.ns["estimator"]) + np.array(timer.ns["controller"])


def measure(scenario: str, kind: str, duration_s: float, repeats: int = 1) -> dict:
    per_tick = np.min([_per_period_ns(scenario, kind, duration_s) for _ in range(repeats)],
                      axis=0)
    us = per_tick / 1e3
    return {"scenario": scenario, "kind": kind, "ticks": int(us.size),
            "mean_us": float(us.mean()), "median_us": float(np.median(us)),
            "p99_us": float(np.percentile(us, 99))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*",
                        default=["laser_narrow_fov", "quadrant", "two_axis"])
    parser.add_argument("--kinds", default="belief,circular_scan")
    parser.add_argument("--duration-s", type=float, default=30.0)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    print("| scenario | tracker | ticks | estimator + supervisor, mean (us) | median | "
          "99th percentile |")
    print("|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        for kind in args.kinds.split(","):
            r = measure(scenario, kind, args.duration_s, max(args.repeats, 1))
            print(f"| {scenario} | {kind} | {r['ticks']} | {r['mean_us']:.0f} | "
                  f"{r['median_us']:.0f} | {r['p99_us']:.0f} |")


if __name__ == "__main__":
    main()
