"""Start-up and recording cost, as whole processes: prints figures, asserts nothing.

- start-up: ``uwoc-mj run --duration-s 0.1`` against ``python -c "import mujoco, numpy"``;
- recording: the default 60 s run with and without ``--rerun``, against the run's own
  simulation time (metrics.json's wall_time_s), and ``import rerun`` on its own.

Each pair alternates ``--repeats`` times (this machine's timings wander by tens of per cent);
medians and minima are printed, of wall time and, for the start-up, of the child's CPU time
(user + system, ``os.wait4``: other processes on a shared machine do not count). Run from a
venv with uwoc-mj installed:

    python benchmarks/startup.py [--repeats 9]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(command: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of ``command`` as a child process."""
    started = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    if status != 0:
        raise subprocess.CalledProcessError(status, command)
    return time.perf_counter() - started, usage.ru_utime + usage.ru_stime


def _wall(command: list[str]) -> float:
    return _timed(command)[0]


def _summary(name: str, values: list[float]) -> str:
    return f"{name} median {statistics.median(values):.3f} s (min {min(values):.3f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    cli = [sys.executable, "-m", "uwoc_mj"]
    scratch = Path(tempfile.mkdtemp(prefix="uwoc-startup-"))
    # The children start in the scratch folder: ``python -m uwoc_mj`` from a checkout's root
    # would import the checkout (its C extensions unbuilt) instead of the installed package.
    os.chdir(scratch)
    try:
        bare, short, plain, rerun, sim, rerun_import = [], [], [], [], [], []
        bare_cpu, short_cpu = [], []
        for i in range(args.repeats):
            for times, cpus, command in (
                    (bare, bare_cpu, [sys.executable, "-c", "import mujoco, numpy"]),
                    (short, short_cpu, cli + ["run", "--duration-s", "0.1",
                                              "--out", str(scratch / f"s{i}")])):
                wall, cpu = _timed(command)
                times.append(wall)
                cpus.append(cpu)
        ratio = statistics.median(short) / statistics.median(bare)
        print(_summary("import mujoco, numpy:", bare))
        print(_summary("uwoc-mj run --duration-s 0.1:", short))
        print(f"start-up ratio {ratio:.2f} (medians; minima {min(short) / min(bare):.2f})")
        print(f"in CPU time: {statistics.median(short_cpu):.3f} s against "
              f"{statistics.median(bare_cpu):.3f} s, ratio "
              f"{statistics.median(short_cpu) / statistics.median(bare_cpu):.2f} (medians; "
              f"minima {min(short_cpu) / min(bare_cpu):.2f})")
        for i in range(args.repeats):
            plain.append(_wall(cli + ["run", "--out", str(scratch / f"p{i}")]))
            rerun.append(_wall(cli + ["run", "--rerun", "--out", str(scratch / f"r{i}")]))
            sim.append(json.loads((scratch / f"p{i}" / "metrics.json").read_text())["wall_time_s"])
            rerun_import.append(_wall([sys.executable, "-c", "import mujoco, numpy, rerun"])
                                - bare[i % len(bare)])
        extra = statistics.median(rerun) - statistics.median(plain)
        print(_summary("default 60 s run:", plain))
        print(_summary("default 60 s run --rerun:", rerun))
        print(_summary("its simulation (wall_time_s):", sim))
        print(_summary("import rerun (beyond mujoco, numpy):", rerun_import))
        print(f"--rerun adds {extra:.3f} s = {extra / statistics.median(sim):.2f} of the "
              "simulation's own time (medians)")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
