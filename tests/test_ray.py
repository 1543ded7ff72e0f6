"""Sweeps on Ray when things go wrong: an address where no cluster is, Ctrl-C and SIGTERM, a
worker killed under a run. One local 2-CPU Ray serves the module (started here, in this
process; the sweeps join it with --address); each sweep runs as a command in its own session,
and the tests look only at its processes and at this process's Ray."""

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

ray = pytest.importorskip("ray")

from helpers import process_group, start_command  # noqa: E402

from uwoc_mj.outputs.rundir import read_trace_csv  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    """The address of a local Ray with 2 CPUs, shut down after the module."""
    started = not ray.is_initialized()
    if started:
        from uwoc_mj.api.ray_engine import init_local

        context = init_local(ray, num_cpus=2, include_dashboard=False, log_to_driver=False)
    address = ray.get_runtime_context().gcs_address if not started else (
        context.address_info["gcs_address"])
    yield address
    if started:
        ray.shutdown()


_start = start_command  # tests/helpers.py


def _finish(process, timeout=120):
    """Its exit status and output; killed (its own session) if it outlives ``timeout``."""
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        out, err = process.communicate()
        pytest.fail(f"still running after {timeout} s; stderr: {err[-2000:]}")
    return process.returncode, out, err


def _wait_for_line(process, start, lines):
    """Read stderr until a line starting with ``start``; the lines read go to ``lines``."""
    for line in process.stderr:
        lines.append(line)
        if line.startswith(start):
            return line
    pytest.fail("no line starting with " + repr(start) + ": " + "".join(lines)[-2000:])


def _descendants(root):
    """Processes below ``root`` (by parent links in /proc), with their command lines."""
    children, titles = {}, {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as handle:
                ppid = int(handle.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as handle:
                titles[int(entry)] = handle.read().replace(b"\0", b" ").decode().strip()
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    found, stack = {}, [root]
    while stack:
        for child in children.get(stack.pop(), []):
            found[child] = titles.get(child, "")
            stack.append(child)
    return found


def _running_worker(root, exclude=(), timeout=60):
    """The pid of a sweep worker below ``root`` that is executing a run (Ray titles the
    process ray::SweepWorker.run while it does), other than ``exclude``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for pid, title in _descendants(root).items():
            if title.startswith("ray::SweepWorker.run") and pid not in exclude:
                return pid
        time.sleep(0.01)
    pytest.fail("no worker started a run")


def _check_folders(out, steps):
    """Every run folder valid and saying what it is; (finished, partial) folder names."""
    finished, partial = [], []
    for metrics in sorted(out.glob("*/metrics.json")):
        values = json.loads(metrics.read_text())
        rows = read_trace_csv(metrics.parent / "trace.csv")["t_s"].size
        assert values["control_steps"] == rows
        assert (rows == steps) if values["complete"] else (0 <= rows <= steps)
        (finished if values["complete"] else partial).append(metrics.parent.name)
    assert not [p for p in out.rglob("*") if "partial" in p.name]
    return finished, partial


# --------------------------------------------------------------------------- --address


def _free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class _Server:
    """A loopback server that is not Ray: it greets each connection with ``greeting`` and
    then reads (and ignores) what the client says, until stopped."""

    def __init__(self, greeting: bytes):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.greeting = greeting
        self.connections = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.connections.append(conn)
            threading.Thread(target=self._talk, args=(conn,), daemon=True).start()

    def _talk(self, conn):
        try:
            conn.sendall(self.greeting)
            while conn.recv(65536):
                pass
        except OSError:
            pass

    def close(self):
        self.sock.close()
        for conn in self.connections:
            conn.close()


@pytest.mark.parametrize("listener", ["nothing", "http"])
def test_an_address_without_a_cluster_fails_at_once_and_makes_nothing(tmp_path, listener):
    server = _Server(b"HTTP/1.0 400 Bad Request\r\n\r\n") if listener == "http" else None
    address = f"127.0.0.1:{server.port if server else _free_port()}"
    try:
        started = time.monotonic()
        rc, _, err = _finish(_start(["sweep", "--engine", "ray", "--address", address,
                                     "--seeds", "0", "--controllers", "lqr", "--duration-s",
                                     "0.5", "--out", "o"], tmp_path), timeout=60)
    finally:
        if server:
            server.close()
    assert rc == 2 and f"--address {address}: " in err and "Traceback" not in err, err
    assert ("nothing accepts connections there" if listener == "nothing"
            else "does not answer as Ray's GCS") in err
    assert time.monotonic() - started < 30
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("signum, when", [
    (signal.SIGINT, "Connecting to existing Ray cluster"),  # ray.init's Python code
    (signal.SIGTERM, "Failed to connect to GCS"),  # its C++ retries: no Python handler runs
], ids=["ctrl-c", "sigterm-in-c++"])
def test_a_signal_while_ray_init_hangs_ends_the_sweep(tmp_path, signum, when):
    # It greets as a gRPC server does (an HTTP/2 SETTINGS frame), then never answers: the
    # probes pass and ray.init retries it for over ten minutes.
    server = _Server(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))
    try:
        process = _start(["sweep", "--engine", "ray", "--address", f"127.0.0.1:{server.port}",
                          "--seeds", "0", "--controllers", "lqr", "--duration-s", "0.5",
                          "--out", "o"], tmp_path)
        lines = []
        while when not in _wait_for_line(process, "", lines):
            pass
        if signum == signal.SIGINT:
            os.killpg(process.pid, signum)  # what a terminal's Ctrl-C does
        else:
            process.send_signal(signum)
        signalled = time.monotonic()
        rc, _, err = _finish(process, timeout=60)
    finally:
        server.close()
    assert rc == 130, err
    kind = "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted"
    assert f"uwoc-mj: {kind} while connecting to the Ray cluster at" in err
    assert time.monotonic() - signalled < 20
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- signals


SWEEP = ["sweep", "still_water", "--engine", "ray", "--controllers", "lqr", "--jobs", "1"]
LONG = 300.0  # simulated seconds: about 3 s of wall time a run


@pytest.mark.parametrize("local_ray", [False, True], ids=["sigterm-cluster", "ctrl-c-local"])
def test_a_signal_during_a_ray_sweep_stops_it_and_summarises(cluster, tmp_path, local_ray):
    """Two short runs, then long ones: once the short ones have finished and a long one runs,
    SIGTERM to the command (or Ctrl-C to its process group, with a Ray it started itself):
    exit 130, the running run kept as partial, the queued ones never started, a summary."""
    out = tmp_path / "sweep"
    args = [*SWEEP, "--grid", f"duration_s=[1.0,{LONG}]", "--seeds", "0-1", "--out", str(out)]
    process = _start(args if local_ray else [*args, "--address", cluster], tmp_path)
    lines = []
    try:
        _wait_for_line(process, "[sweep] 2/4", lines)
        _running_worker(process.pid if local_ray else os.getpid())
        if local_ray:
            os.killpg(process.pid, signal.SIGINT)
        else:
            process.send_signal(signal.SIGTERM)
        rc, _, err = _finish(process)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    err = "".join(lines) + err
    assert rc == 130 and "Traceback" not in err and "SIGTERM received" not in err, err
    assert ("interrupted" if local_ray else "terminated (SIGTERM)") in err
    finished = _check_folders(out / "duration_s=1", 10)[0]
    _, partial = _check_folders(out / "duration_s=300", int(LONG / 0.1))
    assert finished == ["lqr-seed0", "lqr-seed1"]
    assert len(partial) == 1, "the run under way should be kept as partial"
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 1 + len(finished) + len(partial)
    assert f"{partial[0]} (" in (out / "summary.md").read_text()
    if local_ray:
        assert _descendants(process.pid) == {}


def test_a_cancelled_run_keeps_its_rows(cluster, tmp_path):
    from uwoc_mj.api.ray_engine import RaySession
    from uwoc_mj.scenario import Scenario

    session = RaySession(ray, 1)
    worker = session._actor.remote()
    pid = ray.get(worker.__ray_call__.remote(lambda self: os.getpid()))
    plan = {"point": {}, "controller": "lqr", "seed": 0, "folder": "lqr-seed0",
            "scenario": Scenario(duration_s=LONG)}
    ref = worker.run.remote(plan["scenario"], 7)
    assert _running_worker(os.getpid()) == pid
    (kept_plan, values), = session._stop({ref: (worker, 7, plan)}, tmp_path)
    assert kept_plan is plan and values["complete"] is False
    assert _check_folders(tmp_path, int(LONG / 0.1))[1] == ["lqr-seed0"]
    ray.kill(worker)


# --------------------------------------------------------------------------- dead workers


def test_a_killed_worker_s_run_is_run_again_on_a_new_worker(cluster, tmp_path):
    out = tmp_path / "sweep"
    process = _start([*SWEEP, "--seeds", "0-1", "--duration-s", "100", "--jobs", "2",
                      "--address", cluster, "--out", str(out)], tmp_path)
    try:
        os.kill(_running_worker(os.getpid()), signal.SIGKILL)
        rc, _, err = _finish(process)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert rc == 0 and "Traceback" not in err, err
    assert "its worker died" in err and "running it again on a new worker" in err
    finished, partial = _check_folders(out, 1000)
    assert finished == ["lqr-seed0", "lqr-seed1"] and partial == []
    assert len((out / "summary.csv").read_text().splitlines()) == 3


def test_a_run_whose_worker_dies_twice_is_recorded_as_failed(cluster, tmp_path):
    out = tmp_path / "sweep"
    process = _start([*SWEEP, "--seeds", "0", "--duration-s", str(LONG), "--address", cluster,
                      "--out", str(out)], tmp_path)
    try:
        first = _running_worker(os.getpid())
        os.kill(first, signal.SIGKILL)
        os.kill(_running_worker(os.getpid(), exclude={first}), signal.SIGKILL)
        rc, _, err = _finish(process)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert rc == 1 and "Traceback" not in err, err
    assert "1 of 1 runs failed (lqr-seed0: its worker died 2 times)" in err
    assert "recorded as failed" in err
    assert "Failed runs" in (out / "summary.md").read_text()
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[1].endswith(",false")
    assert not (out / "lqr-seed0").exists()


# --------------------------------------------------------------------------- a local Ray


#: Code run before the command that sends it a signal at a named moment of a local Ray's
#: life: Ray's processes started (inside ray.init), a worker's actor handle dropped (as the
#: sweep ends), Ray's processes about to be stopped (inside ray.shutdown), or the cluster's
#: state about to be left (inside ray.shutdown, after the C++ core went). Ctrl-C goes to
#: the command's process group, as a terminal's does (Ray's processes are in it).
_SIGNAL_AT = {
    "start": ("ray._private.node", "Node", "start_raylet", "after"),
    "handle dropped": ("ray.actor", "ActorHandle", "__del__", "before"),
    "shutdown": ("ray._private.node", "Node", "kill_all_processes", "before"),
    # after ray.shutdown has removed the driver's C++ core, on a cluster the sweep joined
    "leaving": ("ray._private.state", "GlobalState", "disconnect", "before"),
}


def _signal_at(moment, signum):
    """Prelude code that sends ``signum`` at ``moment`` (a key of ``_SIGNAL_AT``)."""
    module, cls, name, when = _SIGNAL_AT[moment]
    send = ("os.killpg(os.getpgrp(), signal.SIGINT)" if signum == signal.SIGINT
            else "os.kill(os.getpid(), signal.SIGTERM)")
    call = "original(self, *args, **kwargs)"
    body = (f"        {send}\n        return {call}\n" if when == "before" else
            f"        value = {call}\n        {send}\n        return value\n")
    return ("import os, signal, importlib\n"
            "def hook(owner, original):\n"
            "    def hooked(self, *args, **kwargs):\n"
            + body
            + "    return hooked\n"
            f"owner = getattr(importlib.import_module({module!r}), {cls!r})\n"
            f"setattr(owner, {name!r}, hook(owner, getattr(owner, {name!r})))\n")


def test_sigterm_while_leaving_a_joined_cluster_exits_130_with_the_summary(cluster, tmp_path):
    out = tmp_path / "sweep"
    process = _start([*SWEEP, "--seeds", "0", "--duration-s", "1", "--address", cluster,
                      "--out", str(out)], tmp_path, prelude=_signal_at("leaving", signal.SIGTERM))
    try:
        rc, _, err = _finish(process)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
    assert rc == 130 and "Traceback" not in err and "*** " not in err, err
    assert ("uwoc-mj: terminated (SIGTERM) while leaving the Ray cluster, after the sweep had "
            f"ended; summary in {out / 'summary.md'}") in err, err
    assert _check_folders(out, 10) == (["lqr-seed0"], [])


@pytest.mark.parametrize("moments, signum", [
    (["start"], signal.SIGTERM),
    (["start"], signal.SIGINT),
    (["handle dropped", "shutdown"], signal.SIGTERM),  # two signals: one at each
], ids=["sigterm-while-starting", "ctrl-c-while-starting", "sigterm-as-the-sweep-ends"])
def test_a_signal_while_a_local_ray_starts_or_stops_exits_130_leaving_nothing_running(
        tmp_path, moments, signum):
    """Whenever the signal comes, the command says what it did (a summary, if the sweep
    had ended), exits 130 with no traceback, and no process of its Ray outlives it."""
    out = tmp_path / "sweep"
    process = _start([*SWEEP, "--seeds", "0", "--duration-s", "1", "--out", str(out)],
                     tmp_path, prelude="".join(_signal_at(m, signum) for m in moments))
    try:
        rc, _, err = _finish(process)
        deadline = time.monotonic() + 1.0  # a process Ray killed just now may linger
        while process_group(process.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = process_group(process.pid)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
    assert rc == 130, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert "SIGTERM received" not in err and "*** " not in err, err  # no C++ stack dump
    kind = "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted"
    if moments == ["start"]:
        assert f"uwoc-mj: {kind} while connecting to a local Ray; nothing was written" in err
        assert list(tmp_path.iterdir()) == []
    else:
        assert f"uwoc-mj: {kind} while the local Ray shut down, after the sweep had " \
               f"ended; summary in {out / 'summary.md'}" in err, err
        assert _check_folders(out, 10) == (["lqr-seed0"], [])
        assert (out / "summary.md").is_file()
    assert left == {}, f"left running: {left}"


def test_only_the_processes_started_since_the_snapshot_are_ended():
    psutil = pytest.importorskip("psutil")
    from uwoc_mj.api.ray_engine import _descendants, _end_processes

    sleep = [sys.executable, "-c", "import time; time.sleep(60)"]
    earlier = subprocess.Popen(sleep)
    try:
        before = _descendants()
        later = subprocess.Popen(sleep)
        started = time.monotonic()
        _end_processes(before)
        assert not psutil.pid_exists(later.pid)  # ended and reaped (psutil waited for it)
        assert time.monotonic() - started < 5
        assert earlier.poll() is None, "a process from before the snapshot was ended"
    finally:
        earlier.kill()
        earlier.wait()


def test_a_local_ray_start_that_never_returns_after_a_signal_exits_130_writing_nothing(
        tmp_path):
    """ray.init stuck after Ray's processes started (here: it sleeps) and SIGTERM: once
    START_GRACE_S has passed (1 s here) the watchdog ends the processes it finds below the
    command and exits 130, nothing written. Which processes are left is not asserted here: on a
    loaded machine the raylet may start its agents after the watchdog has looked, and they
    then outlive it for tens of seconds (measured); the sweeps that end normally or by a
    signal after ray.init has returned are held to "nothing left" by the tests above."""
    prelude = (_signal_at("start", signal.SIGTERM).replace(
        "        return value\n", "        import time; time.sleep(60)\n        return value\n")
        + "import uwoc_mj.api.ray_engine as engine\nengine.START_GRACE_S = 1.0\n")
    assert "time.sleep(60)" in prelude
    process = _start([*SWEEP, "--seeds", "0", "--duration-s", "1", "--out", "o"], tmp_path,
                     prelude=prelude)
    try:
        rc, _, err = _finish(process, timeout=50)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
    assert rc == 130 and "Traceback" not in err, err
    assert ("uwoc-mj: terminated (SIGTERM) while connecting to a local Ray; nothing was "
            "written") in err
    assert list(tmp_path.iterdir()) == []


def test_a_signal_python_swallows_in_a_ray_sweep_stops_it_at_the_next_dispatch(cluster,
                                                                              tmp_path):
    # Swallowed as the first run is reported: the second is never dispatched.
    from test_signals import _swallowed_signal

    out, marker = tmp_path / "sweep", tmp_path / "sent"
    prelude = _swallowed_signal(signal.SIGTERM, marker, "progress 1")
    rc, _, err = _finish(_start([*SWEEP, "--address", cluster, "--seeds", "0-3",
                                 "--duration-s", "1", "--out", str(out)], tmp_path, prelude))
    assert marker.exists(), "the signal was not raised in a weakref callback"
    assert rc == 130 and "Traceback" not in err and "Exception ignored" not in err, err
    assert "[sweep] 1/4" in err and "[sweep] 2/4" not in err, err
    assert err.splitlines()[-1].startswith(
        "uwoc-mj: terminated (SIGTERM): 1 of 4 runs finished, 0 partial"), err
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["lqr-seed0"]
    assert len((out / "summary.csv").read_text().splitlines()) == 2
