"""Python bytecodes executed per control period, by module: a count that repeats whatever else
runs on the machine (unlike a timing), for comparing two versions of the tick.

    PYTHONPATH=TREE python benchmarks/tick_bytecodes.py [--duration-s 5] [--skip-s 0] [NAME ...]

Runs each shipped scenario (or the NAMEs) once to warm up (imports on first use), then again
with ``sys.settrace`` counting every bytecode executed inside the loop's tick
(``ClosedLoop._tick``: the ends, the checks, the trace row, the disturbances, the occluders),
and prints the mean per tick (over the ticks after the first ``--skip-s`` seconds: steady
tracking is e.g. ``--duration-s 11 --skip-s 8``, as ``tick_callgrind.py``'s), the share of
the sim's and the channel's modules, and the modules that execute most. A bytecode is not a
unit of time (a numpy call counts as one), so this ranks Python work; ``uwoc-mj bench`` times
it and ``benchmarks/tick_callgrind.py`` counts its machine instructions.
"""

from __future__ import annotations

import argparse
import collections
import math
import sys

from uwoc_mj import scenario as sc
from uwoc_mj.resources import scenarios_dir, shipped_scenarios
from uwoc_mj.runner import Run

#: The tick's own modules (the rest: trackers, drifts, vehicles, optics models, numpy).
TICK_MODULES = ("sim/end.py", "sim/loop.py", "sim/trace.py", "sim/servo_command.py",
                "sim/gimbal.py", "sim/occluders.py", "sim/transceiver.py", "optics/channel.py")


def count(name: str, duration_s: float, skip_s: float = 0.0, functions: bool = False
          ) -> tuple[int, collections.Counter]:
    """(ticks counted, bytecodes by module, or by function with ``functions``) of one run of
    scenario ``name``, over its ticks after the first ``skip_s`` seconds."""
    s = sc.with_overrides(sc.load(scenarios_dir() / f"{name}.toml"), duration_s=duration_s,
                          where=name)
    loop = Run(s).loop
    loop.run()
    ops: collections.Counter = collections.Counter()

    def local(frame, event, arg):
        if event == "opcode":
            code = frame.f_code
            path = code.co_filename.split("uwoc_mj/")[-1].split("site-packages/")[-1]
            ops[f"{path}:{code.co_qualname}" if functions else path] += 1
        return local

    def start(frame, event, arg):
        frame.f_trace_opcodes = True
        return local

    tick = loop._tick
    skip = int(math.floor(skip_s / loop.period_s + 1e-9))
    done = [0]

    def traced() -> None:
        done[0] += 1
        if done[0] <= skip:
            tick()
            return
        sys.settrace(start)
        try:
            tick()
        finally:
            sys.settrace(None)

    loop._tick = traced
    loop.run()
    return max(0, loop.n_ticks - skip), ops


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration-s", type=float, default=5.0)
    p.add_argument("--skip-s", type=float, default=0.0,
                   help="count only the ticks after this many seconds (default: all)")
    p.add_argument("--functions", type=int, default=0, metavar="N",
                   help="also list the N functions that execute most (module:qualname)")
    p.add_argument("names", nargs="*")
    args = p.parse_args()
    for name in args.names or shipped_scenarios():
        ticks, ops = count(name, args.duration_s, args.skip_s)
        total = sum(ops.values()) / ticks
        tick = sum(v for k, v in ops.items() if k in TICK_MODULES) / ticks
        top = ", ".join(f"{k} {v / ticks:.0f}" for k, v in ops.most_common(6))
        print(f"{name}: {total:.0f} bytecodes a tick, {tick:.0f} in the tick's modules; {top}")
        if args.functions:
            ticks, ops = count(name, args.duration_s, args.skip_s, functions=True)
            for k, v in ops.most_common(args.functions):
                print(f"    {v / ticks:7.1f}  {k}")


if __name__ == "__main__":
    main()
