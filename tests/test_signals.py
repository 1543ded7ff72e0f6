"""Ctrl-C and SIGTERM in each phase of `run --rerun --video` and of `sweep`: what is left is
valid and says whether it is complete, and no helper process outlives the command.

Each command runs in its own session (so its process group is its own), and a test looks
only at that group's processes. Signals are sent at observable moments, not after delays:
the run folder's scenario.toml appearing (the simulation has begun), the recording's helper
stopped (SIGSTOP) with its input pipe full (the run waits on the recording's write), the
video's partial file appearing, a sweep's progress line and a run folder that appears after
it. Ctrl-C is sent to the whole group, as a terminal does; SIGTERM to the command alone, as
`kill` does."""

import contextlib
import json
import os
import select
import signal
import time

import pytest
from helpers import process_group, start_command

from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.sim.trace import BASE_COLUMNS

SIGNALS = pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM],
                                  ids=["ctrl-c", "sigterm"])


_start = start_command  # tests/helpers.py


def _wait_until(process, condition, what):
    """Poll ``condition()`` until it holds; fail if the command exits first."""
    while not condition():
        if process.poll() is not None:
            pytest.fail(f"the command exited ({process.returncode}) before {what}: "
                        f"{process.stderr.read()[-2000:]}")
        time.sleep(0.002)


def _send(process, signum):
    if signum == signal.SIGINT:
        os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
    else:
        process.send_signal(signal.SIGTERM)


@contextlib.contextmanager
def _command(args, cwd, prelude=None, buffered=False):
    """The command; at the end its whole group is gone (killed if a test failed)."""
    process = _start(args, cwd, prelude, buffered)
    try:
        yield process
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        for pid in process_group(process.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def _finish(process, timeout=120):
    """The rest of its output once it exits (read on from what the test read), its status;
    killed if it outlives ``timeout``."""
    import threading

    killer = threading.Timer(timeout, os.killpg, (process.pid, signal.SIGKILL))
    killer.start()
    try:
        out, err = process.stdout.read(), process.stderr.read()
        process.wait()
    finally:
        killer.cancel()
    assert process.returncode != -signal.SIGKILL, f"still running after {timeout} s: {err}"
    assert process_group(process.pid) == {}, "a helper or worker outlived the command"
    assert "Traceback" not in err, err
    return process.returncode, out, err


def _check_run_folder(folder, steps):
    """A run folder left by a finished or stopped run: valid, and it says which."""
    assert not [p.name for p in folder.rglob("*partial*")], "partial files left behind"
    values = json.loads((folder / "metrics.json").read_text())
    header, *body = (folder / "trace.csv").read_text().splitlines()
    assert header == ",".join(c.name for c in BASE_COLUMNS)  # one way: no transceiver
    rows = read_trace_csv(folder / "trace.csv")["t_s"].size if body else 0  # stopped at once
    assert values["control_steps"] == rows
    # Stopped, it may still have every row: the signal came after its last step.
    assert (rows == steps) if values["complete"] else (0 <= rows <= steps)
    return values


def _kind(signum):
    return "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted"


RUN = ["--rerun", "--video", "--size", "96x64", "--fps", "5"]


def _signal_run_when(tmp_path, signum, duration_s, appears, what):
    """`run` a scenario with RUN's outputs; send ``signum`` once the run folder's file
    ``appears``; (the folder, exit status, stderr)."""
    out = tmp_path / "run"
    with _command(["run", "--out", str(out), "--duration-s", str(duration_s), *RUN],
                  tmp_path) as process:
        _wait_until(process, (out / appears).exists, what)
        _send(process, signum)
        rc, _, err = _finish(process)
    return out, rc, err


@SIGNALS
def test_a_signal_during_the_simulation_keeps_the_rows_done(backend, tmp_path, signum):
    out, rc, err = _signal_run_when(tmp_path, signum, 300, "scenario.toml",
                                    "the simulation began")
    assert rc == 130 and f"uwoc-mj: {_kind(signum)} at t = " in err, err
    values = _check_run_folder(out, 3000)
    assert values["complete"] is False
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                      "trace.csv"]


def _pipe_full(reader, writer):
    """Is the pipe on ``reader``'s standard input full, so that ``writer`` waits on it? Full
    is when no write can go in (poll says it is not writable), not when it holds its size in
    bytes: a write that does not fit in a page's rest takes a new page, so a pipe whose
    reader stopped mid-message never holds that many."""
    pipe = os.readlink(f"/proc/{reader}/fd/0")
    for name in os.listdir(f"/proc/{writer}/fd"):
        with contextlib.suppress(OSError):
            if os.readlink(f"/proc/{writer}/fd/{name}") == pipe:
                fd = os.open(f"/proc/{writer}/fd/{name}", os.O_WRONLY | os.O_NONBLOCK)
                try:
                    return not select.select([], [fd], [], 0)[1]
                finally:
                    os.close(fd)
    return False


@SIGNALS
def test_a_signal_during_the_recording_write_keeps_the_complete_run(backend, tmp_path,
                                                                     signum):
    out = tmp_path / "run"
    with _command(["run", "--out", str(out), "--duration-s", "60", *RUN], tmp_path) as process:
        _wait_until(process, (out / "scenario.toml").exists, "the simulation began")
        helper, = (pid for pid, cmd in process_group(process.pid).items()
                   if "uwoc_mj.outputs.recording_process" in cmd)
        os.kill(helper, signal.SIGSTOP)  # it has the model; the run's job must wait for it
        try:
            _wait_until(process, lambda: (out / "metrics.json").exists()
                        and _pipe_full(helper, process.pid), "the run waited on the recording")
            _send(process, signum)
        finally:
            os.kill(helper, signal.SIGCONT)
        rc, _, err = _finish(process)
    assert rc == 130, err
    assert f"uwoc-mj: {_kind(signum)}: the run in {out} is complete" in err
    assert "not finished: recording, video" in err
    assert _check_run_folder(out, 600)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                      "trace.csv"]


@SIGNALS
def test_a_signal_during_the_video_keeps_the_run_and_its_recording(backend, tmp_path, signum):
    out, rc, err = _signal_run_when(tmp_path, signum, 60, "video.partial.mp4",
                                    "the video began")
    assert rc == 130, err
    assert f"uwoc-mj: {_kind(signum)}: the run in {out} is complete" in err
    assert "recording.rrd written; not finished: video" in err
    assert _check_run_folder(out, 600)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "recording.rrd",
                                                      "scenario.toml", "trace.csv"]


@SIGNALS
def test_a_signal_during_a_sweep_stops_it_and_summarises_what_ran(tmp_path, signum):
    out = tmp_path / "sweep"
    with _command(["sweep", "--seeds", "0-5", "--controllers", "lqr", "--jobs", "2",
                   "--duration-s", "100", "--out", str(out)], tmp_path) as process:
        for line in process.stderr:
            if line.startswith("[sweep] 1/6"):  # e.g. "[sweep] 1/6 lqr seed 1: RMS phi ..."
                first = "lqr-seed" + line.split(":")[0].rsplit(" ", 1)[1]
                break
        begun = {p.parent for p in out.glob("*/scenario.toml")}
        fresh = []  # a run that began after the first finished: seconds from its end

        def a_new_run_began():
            fresh.extend(p.parent for p in out.glob("*/scenario.toml") if p.parent not in begun)
            return bool(fresh)

        _wait_until(process, a_new_run_began, "a run began after the first finished")
        _send(process, signum)
        rc, _, err = _finish(process)
    assert rc == 130 and _kind(signum) in err, err
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) < 6, "queued runs started after the signal"
    runs = {f.name: _check_run_folder(f, 1000) for f in folders
            if (f / "metrics.json").exists()}
    assert runs[first]["complete"] and runs[fresh[0].name]["complete"] is False
    summary = (out / "summary.csv").read_text().splitlines()
    assert len(summary) == 1 + len(runs)
    assert f"{fresh[0].name} (" in (out / "summary.md").read_text()


def test_ctrl_c_while_mujoco_is_imported_exits_130_quietly(tmp_path):
    # Ctrl-C when `import mujoco` looks up one of its modules from inside a C extension's
    # initialisation: Python raises ImportError('initialization failed') from it.
    marker = tmp_path / "sent"
    prelude = (
        "import os, signal, sys\n"
        "class SigintAtMujocosEnums:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'mujoco._enums':\n"
        f"            open({str(marker)!r}, 'w').close()\n"
        "            os.killpg(os.getpgrp(), signal.SIGINT)\n"
        "        return None\n"
        "sys.meta_path.insert(0, SigintAtMujocosEnums())")
    with _command(["run", "--out", str(tmp_path / "run"), "--duration-s", "1"], tmp_path,
                  prelude) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "the interrupt was not sent while mujoco was imported"
    assert rc == 130 and err == "uwoc-mj: interrupted\n", err
    assert not (tmp_path / "run").exists()


def test_sigterm_while_mujoco_is_imported_exits_130_quietly(tmp_path):
    # The same moment with SIGTERM, which the command turns into an interrupt of its own.
    marker = tmp_path / "sent"
    prelude = (
        "import os, signal, sys\n"
        "class SigtermAtMujocosEnums:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'mujoco._enums':\n"
        f"            open({str(marker)!r}, 'w').close()\n"
        "            os.kill(os.getpid(), signal.SIGTERM)\n"
        "        return None\n"
        "sys.meta_path.insert(0, SigtermAtMujocosEnums())")
    with _command(["run", "--out", str(tmp_path / "run"), "--duration-s", "1"], tmp_path,
                  prelude) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "SIGTERM was not sent while mujoco was imported"
    assert rc == 130 and err == "uwoc-mj: terminated (SIGTERM)\n", err
    assert not (tmp_path / "run").exists()


def _signal_while_importing(module, signum, marker):
    """A prelude that sends ``signum`` when ``module`` is first looked up (its import begins)
    and marks that it did."""
    send = ("os.killpg(os.getpgrp(), signal.SIGINT)" if signum == signal.SIGINT
            else "os.kill(os.getpid(), signal.SIGTERM)")
    return (
        "import os, signal, sys\n"
        "class SignalAtImport:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name == {module!r}:\n"
        f"            open({str(marker)!r}, 'w').close()\n"
        f"            {send}\n"
        "        return None\n"
        "sys.meta_path.insert(0, SignalAtImport())")


@SIGNALS
@pytest.mark.parametrize("module", ["argparse", "uwoc_mj.cli"])
@pytest.mark.parametrize("entry", ["python -m", "script"])
def test_a_signal_while_the_command_loads_exits_130_with_one_line(tmp_path, signum, module,
                                                                  entry):
    # Before cli.py's main runs: while Python imports the command's modules, from
    # uwoc_mj/__main__.py's first statement on (`python -m uwoc_mj`, or the `uwoc-mj`
    # script, which calls uwoc_mj.__main__:console_main as pyproject.toml says).
    marker = tmp_path / "sent"
    prelude = _signal_while_importing(module, signum, marker)
    if entry == "script":  # what pip's generated script does, argv as it sets it
        prelude += ("\nsys.argv = ['uwoc-mj', 'run', '--out', 'run', '--duration-s', '1']"
                    "\nfrom uwoc_mj.__main__ import console_main\nsys.exit(console_main())")
    with _command(["run", "--out", str(tmp_path / "run"), "--duration-s", "1"], tmp_path,
                  prelude) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), f"the signal was not sent while {module} was imported"
    assert rc == 130 and err == f"uwoc-mj: {_kind(signum)}\n", (rc, err)
    assert not (tmp_path / "run").exists()


@SIGNALS
def test_a_signal_while_numpy_initialises_exits_130_with_one_line(tmp_path, signum):
    # numpy's C initialisation imports datetime through PyCapsule_Import: the interrupt
    # raised there comes out as an ImportError whose message, not its cause, names it.
    marker = tmp_path / "sent"
    with _command(["run", "--out", str(tmp_path / "run"), "--duration-s", "1"], tmp_path,
                  _signal_while_importing("datetime", signum, marker)) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "the signal was not sent while datetime was imported"
    assert rc == 130 and err == f"uwoc-mj: {_kind(signum)}\n", (rc, err)
    assert not (tmp_path / "run").exists()


def test_the_console_script_is_the_entry_that_takes_signals_first():
    import tomllib
    from pathlib import Path

    pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
    scripts = tomllib.loads(pyproject.read_text())["project"]["scripts"]
    assert scripts == {"uwoc-mj": "uwoc_mj.__main__:console_main"}


def test_ctrl_c_as_the_command_exits_is_ignored(tmp_path):
    # A buffered stdout reaches the pipe only when Python flushes it on the way out: main()
    # has returned its status, the recording's helper is stopped, the interpreter tears down.
    out = tmp_path / "run"
    with _command(["run", "--out", str(out), "--duration-s", "1", "--rerun"], tmp_path,
                  buffered=True) as process:
        first = process.stdout.readline()
        os.killpg(process.pid, signal.SIGINT)
        rc, rest, err = _finish(process)
    assert rc == 0 and err == "", (rc, err)
    assert first.startswith("default: estimator paper, controller lqr, seed 0"), first
    assert "open with: rerun" in rest and (out / "recording.rrd").exists()


def _signal_at(moment, signum):
    """Python code that sends ``signum`` to the command itself at ``moment`` of its run's
    write: "open FILE" (its .partial file just created), "savetxt" (trace.csv's rows half
    written), "replace FILE" (just renamed into place). raise_signal runs the handler at
    once, in the main thread: the signal comes exactly then, not after a delay."""
    return (
        "import os, signal, numpy\n"
        f"WHAT, FILE = {moment.split()[0]!r}, {moment.split()[-1]!r}\n"
        f"SIGNUM = {int(signum)}\n"
        "real_open, real_replace, real_savetxt = os.open, os.replace, numpy.savetxt\n"
        "def opened(path, *args, **kwargs):\n"
        "    fd = real_open(path, *args, **kwargs)\n"
        "    if WHAT == 'open' and str(path).endswith(FILE + '.partial'):\n"
        "        signal.raise_signal(SIGNUM)\n"
        "    return fd\n"
        "def replaced(src, dst, *args, **kwargs):\n"
        "    real_replace(src, dst, *args, **kwargs)\n"
        "    if WHAT == 'replace' and str(dst).endswith(FILE):\n"
        "        signal.raise_signal(SIGNUM)\n"
        "def savetxt(handle, rows, *args, **kwargs):\n"
        "    real_savetxt(handle, rows[: len(rows) // 2], *args, **kwargs)\n"
        "    if WHAT == 'savetxt':\n"
        "        signal.raise_signal(SIGNUM)\n"
        "    kwargs['header'] = ''\n"
        "    real_savetxt(handle, rows[len(rows) // 2:], *args, **kwargs)\n"
        "os.open, os.replace, numpy.savetxt = opened, replaced, savetxt\n")


@pytest.mark.parametrize(("moment", "signum"), [
    ("open trace.csv", signal.SIGTERM), ("savetxt", signal.SIGINT),
    ("savetxt", signal.SIGTERM), ("replace trace.csv", signal.SIGTERM),
    ("open metrics.json", signal.SIGINT), ("replace metrics.json", signal.SIGTERM)],
    ids=lambda v: v.replace(" ", "-") if isinstance(v, str) else v.name)
def test_a_signal_during_the_finished_runs_write_keeps_every_row(tmp_path, moment, signum):
    out = tmp_path / "run"
    with _command(["run", "--out", str(out), "--duration-s", "2"], tmp_path,
                  _signal_at(moment, signum)) as process:
        rc, _, err = _finish(process)
    assert rc == 130, err
    assert err == (f"uwoc-mj: {_kind(signum)}: the run in {out} is complete (metrics.json, "
                   "trace.csv, scenario.toml)\n")
    assert _check_run_folder(out, 20)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                      "trace.csv"]


@SIGNALS
def test_a_second_signal_during_the_kept_rows_write_does_not_lose_them(tmp_path, signum):
    # The first signal stops the simulation; the second comes while its rows are written.
    out = tmp_path / "run"
    with _command(["run", "--out", str(out), "--duration-s", "300"], tmp_path,
                  _signal_at("savetxt", signum)) as process:
        _wait_until(process, (out / "scenario.toml").exists, "the simulation began")
        _send(process, signum)
        rc, _, err = _finish(process)
    assert rc == 130 and f"uwoc-mj: {_kind(signum)} at t = " in err, err
    values = _check_run_folder(out, 3000)
    assert values["complete"] is False
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                      "trace.csv"]


def _swallowed_signal(signum, marker, where, out=None):
    """A prelude that, at ``where``, raises ``signum`` inside a weakref callback, where
    Python prints the handler's exception as "Exception ignored in ..." and drops it (as it
    does in importlib's module-lock clean-up during a lazy import), and marks that it did.
    ``where``: "import av" (the video's encoder loads its modules), "tick N" (the N-th
    control step of the simulation that writes the run folder ``out``, as its row is checked;
    the link-design check's short simulation before it does not count), "progress N" (a
    sweep reports its N-th finished run) or "call MODULE:NAME" (as the function or method
    NAME of MODULE is first called, before it runs); "convert MODULE:NAME" raises it there
    and turns its exception into ValueError('Invalid bounding box'), as C code that runs the
    handler does (matplotlib's Agg renderer, converting its arguments)."""
    what, at = where.split()
    begun = str(out / "scenario.toml") if out is not None else ""
    return (
        "import os, signal, sys, weakref\n"
        f"MARKER, SIGNUM, WHAT, AT = {str(marker)!r}, {int(signum)}, {what!r}, {at!r}\n"
        f"BEGUN = {begun!r}\n"
        "class Box:\n"
        "    pass\n"
        "def swallowed(_):\n"
        "    open(MARKER, 'w').close()\n"
        "    signal.raise_signal(SIGNUM)  # the handler raises here, and Python drops it\n"
        "def swallow():\n"
        "    box = Box()\n"
        "    ref = weakref.ref(box, swallowed)\n"
        "    del box  # the callback runs now\n"
        "class SwallowAtImport:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if WHAT == 'import' and name == AT:\n"
        "            swallow()\n"
        "        return None\n"
        "sys.meta_path.insert(0, SwallowAtImport())\n"
        "if WHAT == 'tick':\n"
        "    from uwoc_mj.sim import loop\n"
        "    real, calls = loop.ClosedLoop._check_row, []\n"
        "    def checked(self, *args):\n"
        "        if os.path.exists(BEGUN):\n"
        "            calls.append(1)\n"
        "        if len(calls) == int(AT):\n"
        "            swallow()\n"
        "        return real(self, *args)\n"
        "    loop.ClosedLoop._check_row = checked\n"
        "if WHAT == 'progress':\n"
        "    from uwoc_mj import sweep\n"
        "    report, reports = sweep.report_progress, []\n"
        "    def reported(*args):\n"
        "        report(*args)\n"
        "        reports.append(1)\n"
        "        if len(reports) == int(AT):\n"
        "            swallow()\n"
        "    sweep.report_progress = reported\n"
        "def converted():\n"
        "    open(MARKER, 'w').close()\n"
        "    try:\n"
        "        signal.raise_signal(SIGNUM)\n"
        "    except KeyboardInterrupt:\n"
        "        pass\n"
        "    raise ValueError('Invalid bounding box')\n"
        "if WHAT in ('call', 'convert'):\n"
        "    import importlib\n"
        "    module, _, qualname = AT.partition(':')\n"
        "    *path, name = qualname.split('.')\n"
        "    owner = importlib.import_module(module)\n"
        "    for part in path:\n"
        "        owner = getattr(owner, part)\n"
        "    real, done = getattr(owner, name), []\n"
        "    def called(*args, **kwargs):\n"
        "        if not done:\n"
        "            done.append(1)\n"
        "            swallow() if WHAT == 'call' else converted()\n"
        "        return real(*args, **kwargs)\n"
        "    setattr(owner, name, called)\n")


@SIGNALS
def test_a_signal_python_swallows_during_the_simulation_stops_it_at_the_next_chunk(
        tmp_path, signum):
    # One chunk is 1 s of simulated time (10 control steps of 0.1 s): the signal comes in
    # the 15th step, and the run stops as that chunk ends, with the rows of those 2 s.
    out, marker = tmp_path / "run", tmp_path / "sent"
    with _command(["run", "--out", str(out), "--duration-s", "20"], tmp_path,
                  _swallowed_signal(signum, marker, "tick 15", out)) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "the signal was not raised in a weakref callback"
    assert rc == 130, (rc, err)
    assert f"uwoc-mj: {_kind(signum)} at t = " in err and "Exception ignored" not in err, err
    values = _check_run_folder(out, 200)
    assert values["complete"] is False and values["control_steps"] == 20


@SIGNALS
def test_a_signal_python_swallows_as_the_video_begins_stops_it_at_the_next_frame(
        backend, tmp_path, signum):
    out, marker = tmp_path / "run", tmp_path / "sent"
    with _command(["run", "--out", str(out), "--duration-s", "4", *RUN], tmp_path,
                  _swallowed_signal(signum, marker, "import av")) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "the signal was not raised in a weakref callback"
    assert rc == 130, (rc, err)
    assert f"uwoc-mj: {_kind(signum)}: the run in {out} is complete" in err, err
    assert "recording.rrd written; not finished: video" in err and "Exception" not in err
    assert _check_run_folder(out, 40)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "recording.rrd",
                                                      "scenario.toml", "trace.csv"]


@SIGNALS
def test_a_signal_python_swallows_in_a_sweep_stops_it_as_the_next_run_arrives(tmp_path,
                                                                               signum):
    out, marker = tmp_path / "sweep", tmp_path / "sent"
    with _command(["sweep", "--seeds", "0-4", "--controllers", "lqr", "--jobs", "1",
                   "--duration-s", "2", "--out", str(out)], tmp_path,
                  _swallowed_signal(signum, marker, "progress 1")) as process:
        rc, _, err = _finish(process)
    assert marker.exists(), "the signal was not raised in a weakref callback"
    assert rc == 130, (rc, err)
    assert f"uwoc-mj: {_kind(signum)}: " in err and "Exception ignored" not in err, err
    assert "[sweep] 1/5" in err and "[sweep] 2/5" not in err, err
    runs = [_check_run_folder(f, 20) for f in out.iterdir() if (f / "metrics.json").exists()]
    assert 2 <= len(runs) < 5 and sum(r["complete"] for r in runs) >= 2
    assert len((out / "summary.csv").read_text().splitlines()) == 1 + len(runs)


# After the last poll of a long loop: a stop Python swallowed while the plots are drawn, the
# recording is written, a sweep's last run arrives or the command finishes still ends the
# command with 130 and its one line, and no output it did not finish is left looking whole.

def _swallowed_in(args, tmp_path, signum, where):
    """Run the command ``args`` with a stop swallowed (or converted) at ``where``: (status,
    stdout, stderr)."""
    marker = tmp_path / "sent"
    with _command(args, tmp_path, _swallowed_signal(signum, marker, where)) as process:
        rc, out, err = _finish(process)
    assert marker.exists(), "the signal was not raised"
    assert "Exception" not in err and "Error" not in err, err
    return rc, out, err


def _complete(out, signum, rest=""):
    return (f"uwoc-mj: {_kind(signum)}: the run in {out} is complete (metrics.json, "
            f"trace.csv, scenario.toml){rest}\n")


@SIGNALS
@pytest.mark.parametrize("how", ["call", "convert"], ids=["swallowed", "turned-into-an-error"])
def test_a_signal_python_swallows_during_the_plots_leaves_none_drawn(tmp_path, signum, how):
    # As the second of the three figures begins: swallowed, the third is never drawn and none
    # is renamed into place; turned into an error (see below), the same.
    out = tmp_path / "run"
    rc, _, err = _swallowed_in(["run", "--out", str(out), "--duration-s", "2", "--plots"],
                               tmp_path, signum, f"{how} uwoc_mj.outputs.plots:phase_figure")
    assert (rc, err) == (130, _complete(out, signum, "; not finished: plots"))
    assert _check_run_folder(out, 20)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "plots", "scenario.toml",
                                                      "trace.csv"]
    assert list((out / "plots").iterdir()) == []


def test_a_signal_python_swallows_during_the_recording_write_stops_before_the_plots(
        tmp_path):
    out = tmp_path / "run"
    rc, _, err = _swallowed_in(
        ["run", "--out", str(out), "--duration-s", "2", "--rerun", "--plots"], tmp_path,
        signal.SIGTERM, "call uwoc_mj.outputs.recording_process:RecordingProcess.write")
    assert (rc, err) == (130, _complete(out, signal.SIGTERM,
                                        "; recording.rrd written; not finished: plots"))
    assert _check_run_folder(out, 20)["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "recording.rrd",
                                                      "scenario.toml", "trace.csv"]


def test_a_signal_python_swallows_as_the_run_is_summarised_ends_it_130(tmp_path):
    out = tmp_path / "run"
    rc, stdout, err = _swallowed_in(["run", "--out", str(out), "--duration-s", "2"],
                                    tmp_path, signal.SIGINT, "call uwoc_mj.runner:summary")
    assert (rc, err) == (130, _complete(out, signal.SIGINT))
    assert stdout.startswith("default: estimator paper, controller lqr, seed 0"), stdout
    assert _check_run_folder(out, 20)["complete"] is True


def test_a_signal_python_swallows_in_a_command_without_a_poll_ends_it_130(tmp_path):
    rc, stdout, err = _swallowed_in(["scenarios"], tmp_path, signal.SIGTERM,
                                    "call uwoc_mj.resources:shipped_scenarios")
    assert (rc, err) == (130, "uwoc-mj: terminated (SIGTERM)\n")
    assert "run one by name from any folder" in stdout


@SIGNALS
def test_a_signal_python_swallows_as_a_sweeps_last_run_arrives_ends_it_130(tmp_path,
                                                                          signum):
    out = tmp_path / "sweep"
    rc, _, err = _swallowed_in(["sweep", "--seeds", "0-1", "--controllers", "lqr", "--jobs",
                                "1", "--duration-s", "2", "--out", str(out)], tmp_path,
                               signum, "progress 2")
    assert rc == 130, (rc, err)
    assert "[sweep] 2/2" in err and err.splitlines()[-1] == (
        f"uwoc-mj: {_kind(signum)}: 2 of 2 runs finished, 0 partial (\"complete\": false), 0 not "
        f"started; "
        f"summary in {out / 'summary.md'}"), err
    runs = [_check_run_folder(f, 20) for f in out.iterdir() if (f / "metrics.json").exists()]
    assert len(runs) == 2 and all(r["complete"] for r in runs)
    assert len((out / "summary.csv").read_text().splitlines()) == 3


# A stop that C code turns into an error of its own (its handler ran inside the C call):
# the command ends as the stop, not with that error's traceback (the plots: above).

def test_a_stop_c_code_turns_into_an_error_during_the_simulation_keeps_the_rows(tmp_path):
    out = tmp_path / "run"
    rc, _, err = _swallowed_in(["run", "--out", str(out), "--duration-s", "2"], tmp_path,
                               signal.SIGTERM, "convert uwoc_mj.runner:Progress.__call__")
    assert rc == 130 and err.startswith("uwoc-mj: terminated (SIGTERM) at t = "), (rc, err)
    assert _check_run_folder(out, 20)["complete"] is False


def test_a_stop_c_code_turns_into_an_error_in_plot_ends_it_130(tmp_path):
    from uwoc_mj.cli import main

    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0
    rc, _, err = _swallowed_in(["plot", str(out)], tmp_path, signal.SIGINT,
                               "convert uwoc_mj.outputs.plots:geometry_figure")
    assert (rc, err) == (130, "uwoc-mj: interrupted\n")
    assert not (out / "plots").exists() or list((out / "plots").iterdir()) == []


def test_a_stop_c_code_turns_into_an_error_while_the_parser_loads_ends_it_130(tmp_path):
    # As the parser's choices import the registries (a class body's __set_name__ makes one a
    # RuntimeError, say): before any folder is made.
    rc, _, err = _swallowed_in(["run", "--out", str(tmp_path / "run"), "--duration-s", "1"],
                               tmp_path, signal.SIGINT, "convert uwoc_mj.cli:_controller_kinds")
    assert (rc, err) == (130, "uwoc-mj: interrupted\n")
    assert not (tmp_path / "run").exists()
