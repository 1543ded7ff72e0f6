"""Reliability: every failure a clear error, no silent wrong result, no lost rows."""

import dataclasses
import json
import math
import re

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj import runner
from uwoc_mj.cli import main
from uwoc_mj.motion.drift import DRIFTS
from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.scenario import Physics, Scenario, Transmitter, from_dict
from uwoc_mj.sim.loop import TRACE_COLUMNS, ClosedLoop, FrameLog, PhysicsUnstable
from uwoc_mj.sim.world import World


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _unvalidated(timestep_s=None, drift=None):
    """A scenario past the schema's ranges (dataclasses.replace skips validation)."""
    s = Scenario(duration_s=5.0)
    if timestep_s is not None:
        s = dataclasses.replace(s, physics=Physics(timestep_s=timestep_s))
    if drift is not None:
        drift = dict(drift)
        config = DRIFTS.config(drift.pop("kind"))(**drift)
        s = dataclasses.replace(s, transmitter=Transmitter(drift=config))
    return s


@pytest.mark.parametrize("scenario", [
    _unvalidated(timestep_s=0.05),
    _unvalidated(drift={"kind": "sway", "stiffness_n_m": 1e9, "max_thrust_n": 1e12}),
], ids=["timestep", "sway_stiffness"])
def test_unstable_physics_stops_the_run_and_keeps_the_rows_before(tmp_path, scenario, capsys):
    out = tmp_path / "run"
    with pytest.raises(PhysicsUnstable, match="smaller physics.timestep_s"):
        runner.run_scenario(scenario, out)
    values = json.loads((out / "metrics.json").read_text())
    trace = read_trace_csv(out / "trace.csv")
    t = trace["t_s"]
    assert values["complete"] is False
    assert 0 < t.size < 50 and np.all(np.diff(t) > 0) and np.isfinite(trace["phi_rad"]).all()
    assert values["sim_time_s"] == pytest.approx(t[-1]) and values["control_steps"] == t.size


def test_unstable_run_exits_1_from_the_command_line(tmp_path, monkeypatch, capsys):
    unstable = _unvalidated(drift={"kind": "sway", "stiffness_n_m": 1e9, "max_thrust_n": 1e12})
    monkeypatch.setattr("uwoc_mj.cli._load_scenario", lambda args: unstable)
    assert main(["run", "--out", str(tmp_path / "run")]) == 1
    err = capsys.readouterr().err
    assert "physics became unstable" in err and "Traceback" not in err
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["complete"] is False


@pytest.mark.parametrize("text, key", [
    ("[physics]\ntimestep_s = 0.05\n", "physics.timestep_s"),
    ('[transmitter.drift]\nkind = "sway"\nattitude_damping_n_m_s_rad = 100000.0\n',
     "transmitter.drift.attitude_damping_n_m_s_rad"),
])
def test_ranges_that_cannot_be_stable_are_refused(tmp_path, text, key, capsys):
    assert main(["run", str(_write(tmp_path, text)), "--out", str(tmp_path / "r")]) == 2
    assert key in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


HOSTILE_NAMES = ["../x", "/abs/path", "a/b", "a\\b", "nul\x00here", "x" * 300, "", ".", "..",
                 " padded", "tab\there", ".hidden"]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_a_name_must_be_one_safe_path_component(tmp_path, monkeypatch, name, capsys):
    monkeypatch.chdir(tmp_path)
    escaped = name.replace("\\", "\\\\").replace("\x00", "\\u0000").replace("\t", "\\t")
    path = _write(tmp_path, f'name = "{escaped}"\nduration_s = 0.2\n')
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: name: expected a single file-name component" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # nothing written


@pytest.mark.parametrize("name", ["😀", "ü-é", "double $x^^2$ superscript",
                                  "a" * 100])
def test_every_resolved_scenario_loads_again_and_plots(tmp_path, name, capsys):
    from uwoc_mj.scenario import dumps, load

    s = from_dict({"name": name, "duration_s": 0.5})
    text = dumps(s)
    assert "\\ud83d" not in text.lower()
    path = _write(tmp_path, text, "resolved.toml")
    assert load(path) == s.resolved()
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--plots"]) == 0
    assert load(out / "scenario.toml") == s.resolved()
    assert main(["plot", str(out)]) == 0
    assert (out / "plots" / "states.png").stat().st_size > 0


def test_the_toml_writer_escapes_control_characters():
    import tomllib

    from uwoc_mj.config import toml_string

    for text in ["\x00\x01\x1f\x7f", "line\nbreak\r\t\b\f", "😀\U0010FFFF", '"\\']:
        assert tomllib.loads(f"k = {toml_string(text)}")["k"] == text


# --------------------------------------------------------------------------- files


def test_partial_files_are_created_exclusively_not_through_a_symlink(tmp_path):
    from uwoc_mj.outputs.rundir import write_atomic, write_metrics

    out = tmp_path / "run"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "metrics.json.partial").symlink_to(victim)
    (out / "scenario.toml.partial").symlink_to(tmp_path / "dangling")
    write_metrics(out / "metrics.json", {"a": 1.0})
    write_atomic(out / "scenario.toml", "x = 1\n")
    assert victim.read_text() == "precious" and not (tmp_path / "dangling").exists()
    assert json.loads((out / "metrics.json").read_text()) == {"a": 1.0}
    assert not list(out.glob("*.partial"))


def test_an_interrupted_recording_leaves_no_partial_file(tmp_path, monkeypatch):
    from uwoc_mj.outputs import recording_process

    out = tmp_path / "run"
    helpers = []
    real_init = recording_process.RecordingProcess.__init__

    def init(self):
        real_init(self)
        helpers.append(self)

        def communicate(job):  # Ctrl-C while the helper process writes
            (out / "recording.rrd.partial").write_bytes(b"half a recording")
            raise KeyboardInterrupt

        self._proc.communicate = communicate

    monkeypatch.setattr(recording_process.RecordingProcess, "__init__", init)
    with pytest.raises(KeyboardInterrupt):
        runner.run_scenario(Scenario(duration_s=1.0), out, sinks=runner.Sinks(rerun=True))
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                      "trace.csv"]
    assert helpers and helpers[0]._proc.poll() is not None  # the helper was stopped


def test_an_interrupted_write_recording_removes_its_partial_file(tmp_path, monkeypatch):
    from uwoc_mj.outputs import recording
    from uwoc_mj.outputs.recording_process import scenario_view

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(recording, "_log_poses", interrupt)
    s = Scenario(duration_s=1.0)
    world = World(s)
    frames = FrameLog(10.0)
    trace = ClosedLoop(world, np.random.default_rng(0)).run(frames=frames)
    with pytest.raises(KeyboardInterrupt):
        recording.write_recording(tmp_path / "r.rrd", world.model, scenario_view(s),
                                  *frames.arrays(),
                                  {n: trace.column(n) for n in TRACE_COLUMNS})
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_writing_outputs_keeps_the_complete_run_and_says_so(tmp_path,
                                                                        monkeypatch, capsys):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("uwoc_mj.outputs.plots.plot_run", interrupt)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1", "--plots"]) == 130
    err = capsys.readouterr().err
    assert "is complete" in err and "not finished: plots" in err
    assert json.loads((out / "metrics.json").read_text())["complete"] is True


GARBAGE_TRACES = {
    "empty": b"",
    "binary": b"\xff\xfe\x00garbage\x80",
    "no header": b"1,2,3\n4,5,6\n",
    "truncated": None,  # the real header and rows, cut mid-row
    "text": None,  # a value replaced by text
}


@pytest.mark.parametrize("kind", sorted(GARBAGE_TRACES))
def test_plot_and_render_refuse_a_broken_trace_naming_it(tmp_path, kind, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0
    good = (out / "trace.csv").read_bytes()
    broken = GARBAGE_TRACES[kind]
    if kind == "truncated":
        broken = good[: len(good) * 2 // 3]
    elif kind == "text":
        lines = good.split(b"\n")
        lines[3] = b"oops" + lines[3][lines[3].index(b","):]
        broken = b"\n".join(lines)
    (out / "trace.csv").write_bytes(broken)
    capsys.readouterr()
    for command in (["plot", str(out)], ["render", str(out), "--size", "64x48"]):
        assert main(command) == 2, command
        err = capsys.readouterr().err
        assert f"{out / 'trace.csv'}: expected a trace.csv" in err and "Traceback" not in err
    assert not (out / "plots").exists() and not (out / "video.mp4").exists()


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("content, expected", [
    (b'name = "caf\xe9"\n', "expected UTF-8 text (TOML), found the byte 0xe9 on line 1"),
    (b"a = " + b"[" * 2000 + b"\n", "nested too deeply"),
    (b"# padding\n" * 200_000, "expected a scenario file of at most 1024 KiB"),
])
def test_unreadable_scenario_files_exit_2_naming_the_file(tmp_path, content, expected, capsys):
    path = tmp_path / "s.toml"
    path.write_bytes(content)
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert f"{path}: " in (err := capsys.readouterr().err) and expected in err
    assert not (tmp_path / "r").exists()


def test_dev_zero_as_the_scenario_is_refused_quickly(tmp_path, capsys):
    assert main(["run", "/dev/zero", "--out", str(tmp_path / "r")]) == 2
    assert "/dev/zero: expected a scenario file of at most" in capsys.readouterr().err


@pytest.mark.parametrize("argv, expected", [
    (["run", "--video", "--fps", "1e-9"], "argument --fps: expected frames per simulated"),
    (["run", "--video", "--camera", "bogus"], "--camera: camera 'bogus'"),
    (["run", "--camera", "chase"], "--camera: only used with --video"),
    (["run", "--fps", "10"], "--fps: only used with --video"),
])
def test_video_flags_are_checked_before_any_folder_is_made(tmp_path, monkeypatch, argv,
                                                          expected, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        status = main([*argv, "--duration-s", "0.5"])
    except SystemExit as exit_info:  # argparse's own errors
        status = exit_info.code
    assert status == 2 and expected in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_paper_out_must_be_a_folder(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("")
    assert main(["paper", "--out", str(target), "--seeds", "1"]) == 2
    assert f"{target}: --out: expected a folder" in capsys.readouterr().err


def test_missing_gl_library_names_mujoco_gl_and_what_to_install(monkeypatch, capsys):
    from uwoc_mj.outputs import gl

    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(gl, "_loadable", lambda names: False)
    assert main(["run", "--duration-s", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "MUJOCO_GL=osmesa" in err and "apt-get install libosmesa6" in err


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("short") / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0
    return out


@pytest.mark.parametrize("argv, expected", [
    (["--from-s", "nan"], "--from-s: expected a finite time"),
    (["--from-s", "5"], "expected a window inside the run's 0-1.00 s"),
    (["--out", "nodir/v.mp4"], "nodir/v.mp4: --out: expected an existing folder"),
    (["--camera", "bogus"], "--camera: camera 'bogus'"),
])
def test_render_checks_its_flags(backend, short_run, argv, expected, capsys, monkeypatch,
                                 tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(short_run), "--size", "64x48", *argv]) == 2
    assert expected in capsys.readouterr().err
    assert not (short_run / "video.mp4").exists() and list(tmp_path.iterdir()) == []


def test_render_refuses_an_edited_run(backend, short_run, tmp_path, capsys):
    import shutil

    edited = tmp_path / "edited"
    shutil.copytree(short_run, edited)
    text = (edited / "scenario.toml").read_text()
    (edited / "scenario.toml").write_text(text.replace("seed = 0", "seed = 1"))
    assert main(["render", str(edited), "--size", "64x48"]) == 2
    assert "did not reproduce it" in capsys.readouterr().err
    assert not (edited / "video.mp4").exists()


def test_an_interrupted_run_renders_up_to_where_it_stopped(backend, tmp_path, monkeypatch):
    from helpers import read_video

    calls = []

    def interrupt_late(loop):
        calls.append(loop.trace.rows)
        if len(calls) == 2:
            raise KeyboardInterrupt

    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        runner.run_scenario(Scenario(duration_s=5.0), out, interrupt_late)
    rows = json.loads((out / "metrics.json").read_text())["control_steps"]
    assert 0 < rows < 50
    assert main(["render", str(out), "--size", "64x48", "--fps", "10"]) == 0
    frames, _ = read_video(out / "video.mp4")
    assert len(frames) == pytest.approx(rows, abs=1)  # 10 frames/s, one row per 0.1 s


# --------------------------------------------------------------------------- sweeps


def test_a_sweep_refuses_a_used_folder_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--seeds", "0", "--controllers", "none", "--jobs", "1",
                 "--duration-s", "0.5", "--out", str(out)]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in out.rglob("*")}
    summary = (out / "summary.md").read_text()
    assert main(["sweep", "--seeds", "1", "--controllers", "none", "--jobs", "1",
                 "--duration-s", "0.5", "--out", str(out)]) == 2
    assert f"{out}: --out: expected a new or empty folder" in capsys.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    assert (out / "summary.md").read_text() == summary


def test_a_sweep_runs_each_repeated_controller_and_seed_once(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--seeds", "0,0-1,1", "--controllers", "none,none", "--jobs", "1",
                 "--duration-s", "0.5", "--out", str(out)]) == 0
    # one controller without a grid: no figure (outputs/sweep_plots.py)
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["none-seed0", "none-seed1"]
    assert len((out / "summary.csv").read_text().splitlines()) == 3


@pytest.mark.parametrize("seeds", ["0-4294967296", "4294967296", "0-20000"])
def test_sweep_seeds_are_bounded_before_they_are_expanded(seeds, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--seeds", seeds])
    assert exit_info.value.code == 2 and "--seeds" in capsys.readouterr().err


# --------------------------------------------------------------------------- extreme values


@pytest.mark.parametrize("text, key", [
    ("[controller]\nr = 1e9\n", "controller.r"),
    ("[channel]\ngain_v_m2 = 5e-324\n", "channel.gain_v_m2"),
    ('[controller]\nkind = "p"\ngain = [1e9, 1e9]\n', "controller.gain[0]"),
    ("".join(f"[[obstacles]]\nposition_m = [2.5, {i}.0, 5.0]\n" for i in range(2200)),
     "obstacles"),
])
def test_values_that_cannot_work_are_refused(tmp_path, text, key, capsys):
    assert main(["run", str(_write(tmp_path, text)), "--out", str(tmp_path / "r"),
                 "--duration-s", "0.5"]) == 2
    assert f": {key}: expected" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_lqr_gains_the_riccati_equation_cannot_solve_are_refused(monkeypatch):
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.tracking import control

    _lqr_check(30.0, 1.0, 1e8)  # the largest r allowed works
    _lqr_check(0.0, 1.0, 1e-300)  # so do the extremes (tests/test_control.py: all of them)
    monkeypatch.setattr(control, "_stabilising", lambda *a: None)  # a solver that never can
    control._dlqr_gain.cache_clear()
    with pytest.raises(UserInputError, match="controller.r: the LQR Riccati equation has "
                       r"no stabilising solution .*\(q_diag, r\)"):
        _lqr_check(30.0, 1.0, 1e7)
    control._dlqr_gain.cache_clear()


def _lqr_check(q1, q2, r):
    """The consistency check alone (r = 1e9 is also past the range now)."""
    from uwoc_mj.scenario import _check_consistency

    s = dataclasses.replace(Scenario(), controller=dataclasses.replace(
        Scenario().controller, q_diag=(q1, q2), r=r))
    _check_consistency(s, "<t>")


def test_deep_water_waves_do_not_overflow(tmp_path):
    s = from_dict({"duration_s": 2.0, "water": {"surface_z_m": 100.0},
                   "transmitter": {"drift": {"kind": "waves", "wave_period_s": 0.5}}})
    values, _ = runner.run_scenario(s, tmp_path / "run")
    assert values["complete"] and math.isfinite(values["rmse_phi_deg"])


def test_a_runaway_loop_stops_with_finite_metrics(tmp_path, capsys, monkeypatch):
    # Extreme gains no longer run away: the filter is told the (saturated) command applied.
    # A controller whose command grows without bound still must stop the run cleanly.
    from uwoc_mj.tracking.control import StateFeedback

    calls = {"n": 0}

    def runaway(self, x_hat):
        calls["n"] += 1
        return 10.0 ** min(300, calls["n"])

    monkeypatch.setattr(StateFeedback, "command", runaway)
    path = _write(tmp_path, '[controller]\nkind = "p"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "r"), "--duration-s", "20"]) == 1
    assert "closed loop became unstable" in capsys.readouterr().err
    values = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert values["complete"] is False
    assert all(values[k] is not None for k in ("rmse_phi_deg", "control_effort", "mean_v_d",
                                               "estimation_rmse_phi_deg"))


def test_a_run_too_big_for_memory_is_refused_up_front(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("uwoc_mj.sim.loop.memory_available",
                        lambda: (2**30, "the machine has"))
    out = tmp_path / "r"
    assert main(["run", "--out", str(out), "--duration-s", "1e6", "--video"]) == 2
    err = capsys.readouterr().err
    assert "duration_s: this run needs about" in err and "1.0 GiB available" in err
    assert not out.exists()


def _fake_proc(tmp_path, cgroup, available_kb=64 * 2**20, vm_size_kb=400_000,
               vm_data_kb=300_000):
    proc = tmp_path / "proc"
    (proc / "self").mkdir(parents=True)
    (proc / "meminfo").write_text(f"MemTotal: {2 * available_kb} kB\n"
                                  f"MemAvailable: {available_kb} kB\n")
    (proc / "self" / "cgroup").write_text(cgroup)
    (proc / "self" / "status").write_text(f"VmSize:\t{vm_size_kb} kB\n"
                                          f"VmData:\t{vm_data_kb} kB\n")
    return proc


def test_the_memory_left_is_the_cgroup_v2_limit_less_its_use(tmp_path):
    from uwoc_mj.sim.memory import memory_available

    root = tmp_path / "cgroup"
    job = root / "batch" / "job7"
    job.mkdir(parents=True)
    (root / "cgroup.controllers").write_text("memory\n")
    (root / "batch" / "memory.max").write_text(f"{2 * 2**30}\n")  # the parent's binds
    (root / "batch" / "memory.current").write_text(f"{2**30}\n")
    (job / "memory.max").write_text("max\n")
    (job / "memory.current").write_text("1000\n")
    proc = _fake_proc(tmp_path, "0::/batch/job7\n")
    have, what = memory_available(proc, root)
    assert have == 2**30  # 2 GiB less 1 GiB used, far below the machine's 64 GiB
    assert what == (f"its cgroup's memory limit ({root / 'batch' / 'memory.max'}: 2.00 GiB) "
                    "leaves")


def test_the_memory_left_is_a_cgroup_v1_limit_seen_from_inside_a_container(tmp_path):
    from uwoc_mj.sim.memory import memory_available

    root = tmp_path / "cgroup"
    (root / "memory").mkdir(parents=True)  # the container's own cgroup is the mount's root
    (root / "memory" / "memory.limit_in_bytes").write_text(f"{600 * 2**20}\n")
    (root / "memory" / "memory.usage_in_bytes").write_text(f"{100 * 2**20}\n")
    proc = _fake_proc(tmp_path, "4:memory:/docker/abc\n3:cpu:/docker/abc\n0::/\n")
    assert memory_available(proc, root)[0] == 500 * 2**20
    (root / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert memory_available(proc, root) == (64 * 2**30, "the machine has")  # no limit


def test_the_memory_left_is_the_address_space_limit_less_its_use(tmp_path, monkeypatch):
    import resource

    from uwoc_mj.sim.memory import memory_available

    limits = {resource.RLIMIT_AS: 3 * 2**30, resource.RLIMIT_DATA: resource.RLIM_INFINITY}
    monkeypatch.setattr(resource, "getrlimit", lambda which: (limits[which], limits[which]))
    proc = _fake_proc(tmp_path, "0::/\n", vm_size_kb=2**20)  # 1 GiB of address space in use
    have, what = memory_available(proc, tmp_path / "no-cgroups")
    assert have == 2 * 2**30
    assert what == ("the process's limit on its address space (ulimit -v), 3.00 GiB, leaves")
    limits[resource.RLIMIT_DATA] = 2**30 + 2**29  # 1.5 GiB, 300,000 kB of data in use
    assert memory_available(proc, tmp_path / "no-cgroups")[0] == 2**30 + 2**29 - 300_000 * 1024


def test_a_run_too_big_for_the_processs_ulimit_is_refused_up_front(tmp_path):
    import os
    import resource
    import subprocess
    import sys

    from uwoc_mj.sim.memory import memory_available

    def limit():  # 2 GiB of address space: the run below needs more (about 2.7 GiB)
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    out = tmp_path / "r"
    done = subprocess.run([sys.executable, "-m", "uwoc_mj", "run", "--out", str(out),
                           "--duration-s", "2e5"], capture_output=True, text=True,
                          preexec_fn=limit, cwd=tmp_path, timeout=300,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert done.returncode == 2, done.stderr[-3000:]
    needs = re.search(r"duration_s: this run needs about ([0-9.]+) GiB of memory "
                      r"\(2000000 control steps\), ", done.stderr)
    assert needs and float(needs.group(1)) > 2.0, done.stderr  # the trace's rows, as counted
    if memory_available()[0] > 2 * 2**30:  # else the machine or a cgroup binds first
        assert "the process's limit on its address space (ulimit -v), 2.00 GiB, leaves" \
            in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and not out.exists()


def test_an_unwritable_out_folder_is_refused(tmp_path, monkeypatch, capsys, backend):
    import os as os_module

    real_access = os_module.access
    locked = tmp_path / "locked"
    locked.mkdir()

    def access(path, mode):  # as for a non-root user in a read-only folder
        return False if str(path).startswith(str(locked)) else real_access(path, mode)

    monkeypatch.setattr(os_module, "access", access)
    assert main(["run", "--out", str(locked / "x"), "--duration-s", "0.5"]) == 2
    assert "--out: expected a folder you can write" in capsys.readouterr().err
    assert not (locked / "x").exists()
    run = tmp_path / "run"
    assert main(["run", "--out", str(run), "--duration-s", "0.5"]) == 0
    capsys.readouterr()
    assert main(["render", str(run), "--out", str(locked / "v.mp4"), "--size", "64x48"]) == 2
    assert "--out: expected a folder you can write" in capsys.readouterr().err


def test_interrupted_plots_leave_no_half_written_png(tmp_path, monkeypatch):
    from uwoc_mj.outputs import plots

    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0

    def interrupted(trace, scenario, path):
        path.write_bytes(b"\\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "phase_figure", interrupted)
    with pytest.raises(KeyboardInterrupt):
        plots.plot_run(out)
    # states.png was drawn before, but is not renamed into place: no set of plots looks whole
    assert list((out / "plots").iterdir()) == []
    monkeypatch.undo()
    earlier = {p.name: p.read_bytes() for p in plots.plot_run(out)}
    monkeypatch.setattr(plots, "phase_figure", interrupted)
    with pytest.raises(KeyboardInterrupt):
        plots.plot_run(out)  # plotted again, interrupted: the earlier plots stay as they were
    assert {p.name: p.read_bytes() for p in (out / "plots").iterdir()} == earlier


def test_ctrl_c_during_the_video_of_a_complete_run_says_the_video_was_not_finished(
        backend, tmp_path, monkeypatch, capsys):
    from uwoc_mj.outputs import video

    def interrupted(*args, path=None, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(video, "render_video", interrupted)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1", "--rerun", "--video",
                 "--size", "64x48"]) == 130
    err = capsys.readouterr().err
    assert "is complete" in err and "recording.rrd written" in err
    assert "not finished: video" in err
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "recording.rrd",
                                                      "scenario.toml", "trace.csv"]


# --------------------------------------------------------------------------- timestep range


def test_the_largest_documented_timestep_runs_and_beyond_it_is_refused(tmp_path, capsys):
    """physics.timestep_s = 0.005 (the range's top) runs the default scenario as 0.002 does;
    0.01, where the gimbal's servo goes unstable, is refused naming the key; so is a control
    period below the scan stage's 10 ms settling."""
    from uwoc_mj.runner import Run

    top = uwoc_mj.simulate("default", duration_s=10.0,
                           overrides={"physics.timestep_s": 0.005})
    base = uwoc_mj.simulate("default", duration_s=10.0)
    assert top.metrics["in_view_fraction"] == 1.0
    assert abs(top.metrics["rmse_phi_deg"] - base.metrics["rmse_phi_deg"]) < 0.2
    for key, value in (("physics", "timestep_s = 0.01"), ("controller", "period_s = 0.0001")):
        path = tmp_path / f"{key}.toml"
        path.write_text(f"[{key}]\n{value}\n")
        assert main(["run", str(path), "--out", str(tmp_path / key)]) == 2
        assert f"{key}.{value.split(' ')[0]}" in capsys.readouterr().err
    # Past the range (built around the check): the receiver turning faster than its actuators
    # can is caught as instability, not recorded as a run.
    s = uwoc_mj.load_scenario("default").with_(duration_s=2.0)
    s = dataclasses.replace(s, physics=dataclasses.replace(s.physics, timestep_s=0.01))
    with pytest.raises(PhysicsUnstable, match="turned"):
        Run(s).simulate()


def test_running_out_of_memory_mid_run_exits_1_keeping_the_rows(tmp_path, monkeypatch,
                                                                 capsys):
    real = ClosedLoop.run

    def runs_out(self, *args, **kwargs):
        real(self, *args, max_ticks=5)
        raise MemoryError()

    monkeypatch.setattr(ClosedLoop, "run", runs_out)
    out = tmp_path / "r"
    assert main(["run", "--out", str(out), "--duration-s", "2"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("uwoc-mj: error: out of memory") and "Traceback" not in err
    values = json.loads((out / "metrics.json").read_text())
    assert values["complete"] is False and values["control_steps"] == 5
