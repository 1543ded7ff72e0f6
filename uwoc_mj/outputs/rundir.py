"""A run folder on disk: claiming it, and writing and reading its files.

Nothing looks complete before it is: each file is written under a ``.partial`` name and
renamed into place; ``runner`` writes scenario.toml first and metrics.json last. Plots,
render and sweeps read runs back through :func:`read_trace_csv`.
"""

from __future__ import annotations

import json
import math
import os
from datetime import datetime
from pathlib import Path

import numpy as np

from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import Scenario
from uwoc_mj.sim.loop import TRACE_COLUMNS, Trace

RUN_FILES = ("metrics.json", "trace.csv", "scenario.toml")


def default_run_dir(scenario: Scenario, root: Path = Path("runs")) -> Path:
    """Create and return runs/<name>-<timestamp>, with a counter if that exists already.

    The folder is claimed with an exclusive mkdir, so runs started at the same second (many
    at once, say) never share one.
    """
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    root.mkdir(parents=True, exist_ok=True)
    n = 1
    while True:
        candidate = root / (f"{scenario.name}-{stamp}" + (f"-{n}" if n > 1 else ""))
        try:
            candidate.mkdir()
            return candidate
        except FileExistsError:
            n += 1


def prepare_run_dir(path: Path) -> Path:
    """Create ``path``, refusing one that already holds a run's files."""
    if path.exists() and not path.is_dir():
        raise UserInputError(f"{path}: --out: expected a folder, found a file")
    if path.is_dir():
        taken = [name for name in RUN_FILES if (path / name).exists()]
        if taken:
            raise UserInputError(
                f"{path}: --out: expected a new or empty folder; it already holds "
                f"{', '.join(taken)} from an earlier run (choose another --out)")
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_trace_csv(path: Path, trace: Trace) -> None:
    """trace.csv: a header and one row per control step, full float precision."""
    tmp = path.with_name(path.name + ".partial")
    fmt = ["%d" if name == "los" else "%.17g" for name in TRACE_COLUMNS]
    np.savetxt(tmp, trace.filled, delimiter=",", header=",".join(TRACE_COLUMNS),
               comments="", fmt=fmt)
    os.replace(tmp, path)


def read_trace_csv(path: Path) -> dict[str, np.ndarray]:
    """trace.csv back as columns."""
    data = np.atleast_2d(np.loadtxt(path, delimiter=",", skiprows=1))
    header = path.read_text().split("\n", 1)[0].split(",")
    return {name: data[:, i] for i, name in enumerate(header)}


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_metrics(path: Path, values: dict) -> None:
    write_atomic(path, json.dumps({k: _json_safe(v) for k, v in values.items()}, indent=2)
                  + "\n")
