"""A tracker and its supervisor replayed without the simulator: their cost per control period
with the caches warm, and a run that valgrind can measure (MuJoCo's model compile dies under
it).

    python benchmarks/tracker_replay.py record SCENARIO FILE [--kind belief] [--duration-s 30]
    python benchmarks/tracker_replay.py replay FILE [--reps 5] [--outputs OUT]

``record`` runs SCENARIO (``estimator.kind`` overridden) and pickles the receiver's supervisor
as built, before the run (its tracker, controllers and search), with the arguments of every
``Supervisor.tick`` and ``Supervisor.command`` call of the run. ``replay`` imports no MuJoCo:
it unpickles a fresh copy of the supervisor ``--reps`` times and makes the same calls (the
tracker's ``x`` read first, as the loop's end reads it), timing each period's calls with
``time.thread_time_ns``; printed: the median and mean over the periods of each period's least
time over the reps. ``--outputs`` pickles every period's estimate, drive, command and the
tracker's moments, to compare two versions of the code bit for bit. Record and replay with the
same source tree (the pickle holds that tree's objects); replaying the recorded inputs is the
closed loop's own only while the outputs stay the same. docs/performance.md quotes it.
"""

from __future__ import annotations

import argparse
import pickle
import time
import tomllib


def record(scenario: str, path: str, kind: str, duration_s: float) -> None:
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.tracking import supervisor as module

    source = find_scenario(scenario)
    table = tomllib.loads(source.read_text())
    table["duration_s"] = duration_s
    table["estimator"] = {"kind": kind}
    run = Run(from_dict(table, str(source)))
    watched = run.loop.receiver.pointing.supervisor
    fresh = pickle.dumps(watched)
    calls = []
    tick, command = module.Supervisor.tick, module.Supervisor.command

    def recorded_tick(self, *args):
        if self is watched:
            calls.append(("tick", pickle.loads(pickle.dumps(args))))
        return tick(self, *args)

    def recorded_command(self, decided, rate_now_deg):
        if self is watched:
            calls.append(("command", (list(rate_now_deg),)))
        return command(self, decided, rate_now_deg)

    module.Supervisor.tick, module.Supervisor.command = recorded_tick, recorded_command
    try:
        run.simulate()
    finally:
        module.Supervisor.tick, module.Supervisor.command = tick, command
    with open(path, "wb") as f:
        pickle.dump({"scenario": scenario, "kind": kind, "supervisor": fresh, "calls": calls}, f)
    print(f"{scenario} ({kind}): {sum(c[0] == 'tick' for c in calls)} periods recorded")


def replay(path: str, reps: int, outputs: str | None) -> None:
    import numpy as np

    with open(path, "rb") as f:
        rec = pickle.load(f)
    clock = time.thread_time_ns
    per_rep, outs = [], []
    for _ in range(reps):
        supervisor = pickle.loads(rec["supervisor"])
        tracker = supervisor.tracker
        tracker.reset()
        for c in supervisor.controllers:
            c.reset()
        supervisor.begin()
        times, outs, decided, spent = [], [], None, 0
        for name, args in rec["calls"]:
            if name == "tick":
                t0 = clock()
                _ = tracker.x
                decided = supervisor.tick(*args)
                spent = clock() - t0
                outs += [decided.x_hat.tobytes(), decided.drive]
            else:
                t0 = clock()
                u = supervisor.command(decided, *args)
                times.append(spent + clock() - t0)
                outs += [repr(u), repr((getattr(tracker, "mean", None),
                                        getattr(tracker, "var", None)))]
        per_rep.append(times)
    us = np.min(np.array(per_rep), axis=0) / 1e3
    print(f"| {rec['scenario']} | {rec['kind']} | {us.size} | {np.median(us):.0f} | "
          f"{us.mean():.0f} |")
    if outputs:
        with open(outputs, "wb") as f:
            pickle.dump(outs, f)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("scenario")
    rec.add_argument("file")
    rec.add_argument("--kind", default="belief")
    rec.add_argument("--duration-s", type=float, default=30.0)
    rep = sub.add_parser("replay")
    rep.add_argument("file")
    rep.add_argument("--reps", type=int, default=5)
    rep.add_argument("--outputs")
    args = parser.parse_args()
    if args.command == "record":
        record(args.scenario, args.file, args.kind, args.duration_s)
    else:
        replay(args.file, args.reps, args.outputs)


if __name__ == "__main__":
    main()
