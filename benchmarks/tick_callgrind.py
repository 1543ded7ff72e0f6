"""Machine instructions executed per control period inside the loop's tick, counted by
callgrind: a count that repeats whatever else runs on the machine, for comparing two
versions of the tick.

    PYTHONPATH=TREE python benchmarks/tick_callgrind.py [--duration-s 3] [--skip-s 0]
        [--warmup-s D] [--integrator mjINT_EULER] NAME ...

Runs each shipped scenario NAME under ``valgrind --tool=callgrind --collect-atstart=no``, once
for ``--warmup-s`` (default: ``--duration-s``) to warm up, then for ``--duration-s``, and
collects only inside ``ClosedLoop._tick`` of that second run's ticks after its first
``--skip-s`` seconds: a callgrind client request (``CALLGRIND_TOGGLE_COLLECT``) toggled
around it, from a small extension this script compiles with the C compiler into a temporary
folder. Prints the instructions per collected tick. The first 3 s of a run are mostly the
first-light fit; steady tracking is e.g. ``--warmup-s 3 --duration-s 11 --skip-s 8`` (the
ticks from 8 s to 11 s). Those runs step with ``integrator = Euler``:
valgrind 3.19 cannot decode an instruction in MuJoCo's implicit integrator's derivatives
(``mjd_passive_vel``), so the physics differs from the scenario's, the same for every tree
compared; ``--integrator mjINT_RK4`` (which valgrind also runs) keeps the quadrant
detector's scenarios (``quadrant``, ``narrow_link``) tracking where under Euler they lose the
light and search. Takes about a minute a scenario.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

TOGGLE_C = """#include <Python.h>
#include <valgrind/callgrind.h>
static PyObject *toggle(PyObject *s, PyObject *a) { CALLGRIND_TOGGLE_COLLECT; Py_RETURN_NONE; }
static PyObject *dump(PyObject *s, PyObject *a) { CALLGRIND_DUMP_STATS; Py_RETURN_NONE; }
static PyMethodDef M[] = {{"toggle", toggle, METH_NOARGS, ""}, {"dump", dump, METH_NOARGS, ""},
                          {0}};
static struct PyModuleDef D = {PyModuleDef_HEAD_INIT, "cgtoggle", 0, -1, M};
PyMODINIT_FUNC PyInit_cgtoggle(void) { return PyModule_Create(&D); }
"""

#: The integrators valgrind 3.19 runs (not MuJoCo's implicit ones).
INTEGRATORS = ("mjINT_EULER", "mjINT_RK4")


def build_toggle(folder: Path) -> None:
    """The client requests' extension, ``cgtoggle`` (``toggle()`` switches collection on or
    off, ``dump()`` writes the counts so far to a part file), compiled into ``folder``; also
    env_callgrind.py's and tracker_callgrind.py's."""
    source = folder / "cgtoggle.c"
    source.write_text(TOGGLE_C)
    target = folder / f"cgtoggle{sysconfig.get_config_var('EXT_SUFFIX')}"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", f"-I{sysconfig.get_paths()['include']}",
                    str(source), "-o", str(target)], check=True)


def step_with(integrator: str) -> None:
    """Every MuJoCo model compiled from here on steps with ``mujoco.mjtIntegrator.<integrator>``
    (``"mjINT_EULER"``, ``"mjINT_RK4"``): the integrator valgrind can run, for every tree
    compared alike."""
    import mujoco

    compile_spec = mujoco.MjSpec.compile
    chosen = getattr(mujoco.mjtIntegrator, integrator)

    def compile_with(spec, *args, **kwargs):
        spec.option.integrator = chosen
        return compile_spec(spec, *args, **kwargs)

    mujoco.MjSpec.compile = compile_with


def child(name: str, duration_s: float, warmup_s: float, skip_s: float,
          integrator: str = "mjINT_EULER") -> None:
    """Inside valgrind: run ``name`` for ``warmup_s``, then for ``duration_s``, collecting that
    run's ticks after its first ``skip_s`` seconds, stepping with ``integrator``."""
    import cgtoggle
    step_with(integrator)
    from uwoc_mj import scenario as sc
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.runner import Run

    base = sc.load(scenarios_dir() / f"{name}.toml")
    Run(sc.with_overrides(base, duration_s=warmup_s, where=name)).loop.run()
    loop = Run(sc.with_overrides(base, duration_s=duration_s, where=name)).loop
    tick = loop._tick
    skip = int(math.floor(skip_s / loop.period_s + 1e-9))  # ticks not collected
    seen = [0]

    def collected() -> None:
        seen[0] += 1
        if seen[0] <= skip:
            tick()
            return
        cgtoggle.toggle()
        try:
            tick()
        finally:
            cgtoggle.toggle()

    loop._tick = collected
    loop.run()
    print(f"TICKS {max(0, loop.n_ticks - skip)}")


def measure(name: str, duration_s: float, folder: Path, warmup_s: float | None = None,
            skip_s: float = 0.0, integrator: str = "mjINT_EULER") -> tuple[int, int]:
    """(instructions collected, ticks) of one scenario under callgrind."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(folder)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    out = subprocess.run(
        ["valgrind", "--tool=callgrind", "--collect-atstart=no",
         f"--callgrind-out-file={folder / (name + '.out')}", sys.executable, __file__,
         "--child", name, "--duration-s", str(duration_s), "--warmup-s",
         str(duration_s if warmup_s is None else warmup_s), "--skip-s", str(skip_s),
         "--integrator", integrator],
        env=env, capture_output=True, text=True, check=True)
    ticks = int(re.search(r"TICKS (\d+)", out.stdout).group(1))
    collected = int(re.search(r"Collected : (\d+)", out.stderr).group(1))
    return collected, ticks


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration-s", type=float, default=3.0)
    p.add_argument("--warmup-s", type=float, default=None,
                   help="the warm-up run's duration (default: --duration-s)")
    p.add_argument("--skip-s", type=float, default=0.0,
                   help="seconds of the measured run before collecting starts")
    p.add_argument("--integrator", default="mjINT_EULER", choices=INTEGRATORS,
                   help="the integrator every tree compared steps with under valgrind")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("names", nargs="*")
    args = p.parse_args()
    if args.child:
        child(args.child, args.duration_s,
              args.duration_s if args.warmup_s is None else args.warmup_s, args.skip_s,
              args.integrator)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        build_toggle(folder)
        for name in args.names:
            collected, ticks = measure(name, args.duration_s, folder, args.warmup_s,
                                       args.skip_s, args.integrator)
            print(f"{name}: {collected / ticks:.0f} instructions a tick ({ticks} ticks, "
                  f"{args.duration_s:g} s from {args.skip_s:g} s)")


if __name__ == "__main__":
    main()
