"""A run folder on disk: claiming it, and writing and reading its files.

Nothing looks complete before it is: each file is written under a ``.partial`` name and
renamed into place; ``runner`` writes scenario.toml first and metrics.json last. Plots,
render and sweeps read runs back through :func:`read_trace_csv`.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from datetime import datetime
from pathlib import Path

import numpy as np

from uwoc_mj.errors import UserInputError
from uwoc_mj.outputs.partial import create_partial  # noqa: F401 - part of this module's API
from uwoc_mj.scenario import Scenario
from uwoc_mj.sim.trace import INTEGER_COLUMNS, Trace

RUN_FILES = ("metrics.json", "trace.csv", "scenario.toml")
#: What a run writes besides, on request (--rerun, --video, --plots): never over a file of
#: that name already there (a user's own, or an earlier run's whose RUN_FILES are gone).
RUN_OUTPUTS = ("recording.rrd", "video.mp4", "plots")


def default_run_dir(scenario: Scenario, root: Path = Path("runs")) -> Path:
    """Create and return runs/<name>-<timestamp>, with a counter if that exists already.

    The folder is claimed with an exclusive mkdir, so runs started at the same second (many
    at once, say) never share one.
    """
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    n = 1
    try:
        root.mkdir(parents=True, exist_ok=True)
        while True:
            candidate = root / (f"{scenario.name}-{stamp}" + (f"-{n}" if n > 1 else ""))
            try:
                candidate.mkdir()
                return candidate
            except FileExistsError:
                n += 1
    except OSError as error:
        raise UserInputError(f"{root}: cannot make a run folder there ({error.strerror}); "
                             "choose one with --out") from None


#: A run writing into its folder holds this file (its process id and, on Linux, the process's
#: start time: :func:`process_start`) until it ends: a second run into the same --out is told
#: another run is writing there, not that an earlier one did.
RUNNING_FILE = ".running.pid"


def process_start(pid: int) -> str | None:
    """Process ``pid``'s start time, in clock ticks after boot (field 22 of Linux's
    /proc/PID/stat), or None where that cannot be read (no such process, no /proc). With the
    pid it names one process: a pid the kernel hands to another process after the first
    died comes with a later start time."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as handle:
            stat = handle.read()
    except OSError:
        return None
    # pid (comm) state ...: comm may hold spaces and parentheses, so split after the last ')'
    fields = stat[stat.rfind(b")") + 2:].split()
    return fields[19].decode("ascii") if len(fields) > 19 else None  # field 3 is fields[0]


def running_pid(path: Path) -> int | None:
    """The process id of a live run writing into folder ``path`` (its :data:`RUNNING_FILE`),
    else None (none there, unreadable, or the process gone: a run killed outright, and its
    pid since given to another process, whose start time differs from the one recorded)."""
    try:
        words = (path / RUNNING_FILE).read_text(encoding="ascii").split()
        pid = int(words[0])
        os.kill(pid, 0)
    except PermissionError:  # alive, another user's
        pass
    except (OSError, ValueError, UnicodeDecodeError, IndexError):
        return None
    if len(words) > 1 and (start := process_start(pid)) is not None and start != words[1]:
        return None  # the pid is another process's now
    return pid


def _another_run(path: Path, pid: int) -> UserInputError:
    return UserInputError(
        f"{path}: --out: another run (pid {pid}) is writing there now; wait for it to end, "
        "or choose another --out")


@contextlib.contextmanager
def claimed_run_dir(path: Path):
    """Inside, folder ``path`` holds :data:`RUNNING_FILE` with this process's id and start
    time (made exclusively: of two runs claiming it at once, the second is refused); removed
    on the way out, whatever stops the run. A file a dead process left is taken over, and
    one whose pid another process has now (a different start time)."""
    pid_path = path / RUNNING_FILE
    for _ in range(2):
        try:
            fd = os.open(pid_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            break
        except FileExistsError:
            if (pid := running_pid(path)) is not None:
                raise _another_run(path, pid) from None
            pid_path.unlink(missing_ok=True)
    else:
        raise _another_run(path, running_pid(path) or 0)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as handle:
            pid = os.getpid()
            handle.write(f"{pid} {process_start(pid) or ''}".rstrip() + "\n")
        yield path
    finally:
        pid_path.unlink(missing_ok=True)


def prepare_run_dir(path: Path) -> Path:
    """Create ``path``, refusing one that already holds a run's files or outputs, or that a
    live run is writing into (:func:`claimed_run_dir`)."""
    if path.exists() and not path.is_dir():
        raise UserInputError(f"{path}: --out: expected a folder, found a file")
    if path.is_dir():
        if (pid := running_pid(path)) is not None:
            raise _another_run(path, pid)
        taken = [name for name in RUN_FILES if (path / name).exists()]
        if taken:
            raise UserInputError(
                f"{path}: --out: expected a new or empty folder; it already holds "
                f"{', '.join(taken)} from an earlier run (choose another --out)")
        taken = [name for name in RUN_OUTPUTS if os.path.lexists(path / name)]
        if taken:
            raise UserInputError(
                f"{path}: --out: expected a new or empty folder, or one without a run's "
                f"outputs; it already holds {', '.join(taken)}, which a run writes (choose "
                "another --out)")
    existed = path.is_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            if not existed:
                path.rmdir()
            raise PermissionError(13, "Permission denied")
    except OSError as error:
        raise UserInputError(f"{path}: --out: expected a folder you can write "
                             f"({error.strerror})") from None
    return path


def _publish(path: Path, write) -> None:
    """Write ``path``'s ``.partial`` file with ``write(handle)`` (a text handle), then rename
    it to ``path``; on any failure (or an interrupt at any moment) nothing is left of it."""
    tmp = path.with_name(path.name + ".partial")
    try:
        tmp.unlink(missing_ok=True)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            write(handle)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, text: str) -> None:
    _publish(path, lambda handle: handle.write(text))


def write_trace_csv(path: Path, trace: Trace) -> None:
    """trace.csv: a header and one row per control step, full float precision."""
    names = trace.written_columns()
    fmt = ["%d" if name in INTEGER_COLUMNS else "%.17g" for name in names]
    _publish(path, lambda handle: np.savetxt(handle, trace.filled[:, : len(names)],
                                             delimiter=",", header=",".join(names),
                                             comments="", fmt=fmt))


#: Columns a trace.csv must have for plots and render to read it.
NEEDED_COLUMNS = ("t_s", "phi_rad", "phi_hat_rad", "v_d", "los")


def read_trace_csv(path: Path, max_rows: int | None = None) -> dict[str, np.ndarray]:
    """trace.csv back as columns; :class:`UserInputError` naming the file if it is not one
    (garbage, truncated mid-row, a missing column, times not increasing). ``max_rows`` reads
    only the first rows (the rest of the file is neither read nor checked)."""
    def bad(why: str) -> UserInputError:
        return UserInputError(f"{path}: expected a trace.csv written by uwoc-mj run; {why}")

    try:
        with path.open(encoding="utf-8") as file:
            lines = [file.readline()]
            for line in file:
                if max_rows is not None and len(lines) > max_rows:
                    break
                lines.append(line)
    except UnicodeDecodeError:
        raise bad("it is not UTF-8 text") from None
    header = lines[0].strip().split(",")
    missing = [name for name in NEEDED_COLUMNS if name not in header]
    if missing:
        raise bad(f"its header lacks {', '.join(missing)}")
    if len(set(header)) != len(header):
        raise bad("its header repeats a column")
    body = [line.rstrip("\n") for line in lines[1:] if line.strip()]
    if not body:
        raise bad("it has no rows")
    widths = {len(line.split(",")) for line in body}
    if widths != {len(header)}:
        raise bad(f"its rows do not all have the header's {len(header)} values "
                  "(truncated or edited?)")
    try:
        data = np.atleast_2d(np.loadtxt(body, delimiter=",", ndmin=2))
    except ValueError as error:
        raise bad(f"a value is not a number ({error})") from None
    columns = {name: data[:, i] for i, name in enumerate(header)}
    t = columns["t_s"]
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise bad("its times t_s are not finite and increasing")
    return columns


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_metrics(path: Path, values: dict) -> None:
    write_atomic(path, json.dumps({k: _json_safe(v) for k, v in values.items()}, indent=2)
                  + "\n")


def as_written(values: dict) -> dict:
    """``values`` as metrics.json gives them back (non-finite floats null, tuples lists)."""
    return json.loads(json.dumps({k: _json_safe(v) for k, v in values.items()}))
