"""`uwoc-mj run` and `bench` from the command line: outputs, bad input, interruption."""

import csv
import json
import math
import os
import subprocess
import sys

import pytest
from helpers import import_root
from test_optics import BAD_OPTICS

from uwoc_mj import runner
from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.optics import seawater
from uwoc_mj.outputs import rundir
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.scenario import Scenario, dumps, load
from uwoc_mj.sim.loop import TRACE_COLUMNS

REQUIRED_COLUMNS = {"t_s", "d_m", "theta_rad", "phi_rad", "v_d", "x1", "x1_hat", "phi_hat_rad",
                    "u", "psi_rad", "los"}
REQUIRED_METRICS = {"rmse_phi_deg", "rmse_phi_rate_deg_s", "settling_time_s",
                    "link_availability", "mean_v_d", "estimation_rmse_phi_deg",
                    "control_effort", "sim_time_s", "wall_time_s", "realtime_factor", "name",
                    "controller", "seed"}


def test_run_writes_the_contracted_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "3", "--seed", "7",
                 "--controller", "p"]) == 0
    values = json.loads((out / "metrics.json").read_text())
    assert REQUIRED_METRICS <= set(values)
    assert (values["seed"], values["controller"], values["name"]) == (7, "p", "default")
    assert values["complete"] is True and values["sim_time_s"] == pytest.approx(3.0)
    with (out / "trace.csv").open() as handle:
        rows = list(csv.reader(handle))
    assert REQUIRED_COLUMNS <= set(rows[0]) and len(rows) == 1 + 30
    resolved = load(out / "scenario.toml")
    assert resolved.seed == 7 and resolved.controller.kind == "p" and resolved.duration_s == 3
    # The coastal preset's c at the default 520 nm (its published 0.398 /m is at 530 nm).
    assert resolved.water.attenuation_per_m == pytest.approx(
        seawater.attenuation_per_m("coastal", 520.0), rel=1e-15)
    assert 0.398 < resolved.water.attenuation_per_m < 0.42
    assert "misalignment" in capsys.readouterr().out


def test_rerunning_the_resolved_scenario_reproduces_the_trace(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    assert main(["run", "--out", str(first), "--duration-s", "2"]) == 0
    assert main(["run", str(first / "scenario.toml"), "--out", str(second)]) == 0
    assert (first / "trace.csv").read_bytes() == (second / "trace.csv").read_bytes()


def test_run_never_overwrites_an_earlier_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0
    before = (out / "trace.csv").read_bytes()
    assert main(["run", "--out", str(out), "--duration-s", "2"]) == 2
    assert "already holds" in capsys.readouterr().err
    assert (out / "trace.csv").read_bytes() == before


def test_a_run_into_a_folder_another_run_is_writing_says_so(tmp_path, capsys):
    """A run still going holds rundir.RUNNING_FILE (its pid, here this live process's): a
    second run into that --out is refused naming the pid, not "from an earlier run"; the
    claim is removed when a run ends, and one a dead process left is taken over."""
    out = tmp_path / "run"
    out.mkdir()
    (out / rundir.RUNNING_FILE).write_text(f"{os.getpid()}\n")
    assert main(["run", "--out", str(out), "--duration-s", "0.5"]) == 2
    err = capsys.readouterr().err
    assert f"another run (pid {os.getpid()}) is writing there now" in err
    assert "earlier run" not in err and "Traceback" not in err
    with pytest.raises(UserInputError, match="another run"), rundir.claimed_run_dir(out):
        pass
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / rundir.RUNNING_FILE).write_text(f"{dead.pid}\n")
    assert main(["run", "--out", str(out), "--duration-s", "0.5"]) == 0
    assert not (out / rundir.RUNNING_FILE).exists() and (out / "metrics.json").exists()


@pytest.mark.skipif(not os.path.exists(f"/proc/{os.getpid()}/stat"), reason="Linux's /proc")
def test_a_claim_whose_pid_another_process_has_now_is_taken_over(tmp_path, capsys):
    """A run killed outright (kill -9) leaves its RUNNING_FILE; when the kernel hands its pid
    to another process, that process is alive but started later: the file records the
    start time (/proc/PID/stat field 22) beside the pid, and a different one is read as the
    run gone. Here a fake file names this live process with another start time."""
    out = tmp_path / "run"
    out.mkdir()
    me, start = os.getpid(), rundir.process_start(os.getpid())
    assert start is not None and start.isdigit()
    (out / rundir.RUNNING_FILE).write_text(f"{me} {start}\n")  # this very process: busy
    assert rundir.running_pid(out) == me
    assert main(["run", "--out", str(out), "--duration-s", "0.5"]) == 2
    assert f"another run (pid {me}) is writing there now" in capsys.readouterr().err
    (out / rundir.RUNNING_FILE).write_text(f"{me} {int(start) + 1}\n")  # the pid reused
    assert rundir.running_pid(out) is None
    assert main(["run", "--out", str(out), "--duration-s", "0.5"]) == 0
    assert not (out / rundir.RUNNING_FILE).exists() and (out / "metrics.json").exists()


@pytest.mark.skipif(not os.path.exists(f"/proc/{os.getpid()}/stat"), reason="Linux's /proc")
def test_the_start_time_is_field_22_whatever_the_process_is_called(tmp_path):
    """Field 22 counted from the left in this process's stat (its name has no spaces) is a
    fixed count from the right on this kernel; a child named "a) b (c" (the name may hold
    both parentheses and spaces) has its start time that count from the right, later than
    this process's; the claim a run writes holds its pid and its start time."""
    own = open(f"/proc/{os.getpid()}/stat", encoding="ascii").read().split()
    assert len(own) >= 22 and own[1].count(" ") == 0
    from_right = len(own) - 21  # field 22 is own[21]
    assert rundir.process_start(os.getpid()) == own[21]
    named = ("import sys; open('/proc/self/comm', 'w').write('a) b (c'); print(flush=True); "
             "sys.stdin.read()")
    child = subprocess.Popen([sys.executable, "-c", named], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE)
    try:
        child.stdout.readline()  # named
        stat = open(f"/proc/{child.pid}/stat", encoding="ascii").read()
        assert "(a) b (c)" in stat
        got = rundir.process_start(child.pid)
        assert got == stat.split()[-from_right] and int(got) >= int(own[21])
    finally:
        child.communicate(b"")
    assert rundir.process_start(child.pid) is None  # gone
    with rundir.claimed_run_dir(tmp_path):
        assert (tmp_path / rundir.RUNNING_FILE).read_text().split() == [str(os.getpid()),
                                                                       own[21]]


def test_default_run_folders_are_named_and_never_shared(tmp_path):
    folders = {rundir.default_run_dir(Scenario(), tmp_path) for _ in range(5)}
    assert len(folders) == 5 and all(f.is_dir() for f in folders)
    assert all(f.name.startswith("default-") for f in folders)


BAD = [
    ('controler = {}\n', "controler", "did you mean 'controller'"),
    ('[controller]\nkind = "lqrr"\n', "controller.kind", "did you mean 'lqr'"),
    ('duration_s = "long"\n', "duration_s", "expected a number"),
    ('duration_s = -3.0\n', "duration_s", "expected a value > 0"),
    ('duration_s = nan\n', "duration_s", "finite"),
    ('[water]\ncurrent_m_s = [0.1, 0.0]\n', "water.current_m_s", "array of 3 numbers"),
    ('[water]\ncurrent_m_s = [0.1, inf, 0.0]\n', "water.current_m_s[1]", "finite"),
    ('[water]\npreset = "muddy"\n', "water.preset", "expected one of"),
    ('[receiver]\nfov_deg = 500.0\n', "receiver.fov_deg", "<= 180"),
    ('seed = 1.5\n', "seed", "integer"),
    ('[controller]\nperiod_s = 0.0113\n', "controller.period_s", "integer multiple"),
    ('[transmitter.drift]\nkind = "sway"\nperiod = 3.0\n', "transmitter.drift.period",
     "did you mean 'transmitter.drift.period_s'"),
    ('[[obstacles]]\nshape = "sphere"\n', "obstacles[0].shape", "expected one of"),
    ('name = "x"\nname = "y"\n', "", "not valid TOML"),
    ('[[bubble_plumes]]\nrate_hz = 200.0\n', "bubble_plumes[0].rate_hz", "at most 5000"),
    ('[receiver]\naxes = ["tilt"]\n', "receiver.axes", "pan"),
    ('[receiver]\naxes = ["pan", "roll"]\n', "receiver.axes[1]", "expected one of"),
    ('[[obstacles]]\nappear_s = 5.0\ndisappear_s = 2.0\n', "obstacles[0].disappear_s",
     "after appear_s"),
    ('[transmitter.drift]\nkind = "path"\n', "transmitter.drift.waypoints_m", "waypoint"),
    ('[transmitter.drift]\nloop = 1\n', "transmitter.drift.loop", "true or false"),
]


@pytest.mark.parametrize(("text", "key", "expected"), BAD + BAD_OPTICS)
def test_bad_scenario_exits_2_naming_file_and_key(tmp_path, capsys, text, key, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and key in err and expected in err
    assert "Traceback" not in err
    assert not out.exists()


def test_bad_flags_exit_2(tmp_path, capsys):
    assert main(["run", "--controller", "mpc", "--out", str(tmp_path / "o")]) == 2
    assert "controller.kind" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "no such scenario file" in capsys.readouterr().err


def test_an_interrupted_run_keeps_what_it_had_done(tmp_path, monkeypatch):
    calls = {"n": 0}

    class Interrupting(runner.Progress):
        def __call__(self, loop):
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt

    monkeypatch.setattr(runner, "Progress", Interrupting)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "20"]) == 130
    values = json.loads((out / "metrics.json").read_text())
    assert values["complete"] is False
    assert values["control_steps"] == 30  # three 1 s chunks of ten control periods
    assert len((out / "trace.csv").read_text().strip().splitlines()) == 31
    assert not list(out.glob("*.partial"))


def test_every_shipped_scenario_loads_and_round_trips():
    paths = sorted(scenarios_dir().glob("*.toml"))
    assert {"default", "paper_table1", "drift_none", "drift_sway"} <= {p.stem for p in paths}
    for path in paths:
        scenario = load(path)
        assert load_text(dumps(scenario), path) == scenario.resolved()


def load_text(text, path):
    import tomllib

    from uwoc_mj.scenario import from_dict

    return from_dict(tomllib.loads(text), str(path))


def test_bench_prints_the_ratio_as_the_last_json_line(capsys):
    assert main(["bench", "--duration-s", "2", "--repeats", "1", "--json"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(last)
    assert result["steps"] == 1000
    assert 0 < result["ratio_to_bare_physics"] < 2 and math.isfinite(result["bare_steps_per_s"])


def test_bench_breakdown_times_every_part_of_the_tick_in_place():
    from uwoc_mj import bench
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.scenario import load, with_dotted, with_overrides

    swaying = with_overrides(load(find_scenario("default")), duration_s=2.0, where="default")
    # x0 given: the filter tracks from the first tick (no first-light fit holding it still).
    swaying = with_dotted(swaying, {"estimator.x0": [5.0, 0.0, 0.0]})
    parts = bench.breakdown(swaying, repeats=1)
    # The end's steering as the run takes it: compiled whole, one part ("steer"), or the
    # Python reference's parts (the estimator and the controller) where it is not built.
    from uwoc_mj.sim import tick_native

    steering = ("steer",) if tick_native.module() is not None else ("estimator", "controller")
    for name in ("channel", *steering, "disturbance", "rest_of_tick"):
        assert parts[f"{name}_us_per_step"] > 0, name  # each wrapper was reached
    for name in {"estimator", "controller", "steer"} - set(steering):
        assert parts[f"{name}_us_per_step"] == 0, name  # not what the run runs
    # Which part costs more is the machine's and its load's to say (the compiled filter and
    # the tick are within the timer's noise of bare stepping): only that each was timed.
    assert parts["closed_loop_us_per_step"] > 0 and parts["bare_us_per_step"] > 0
    assert parts["tick_us_per_period"] > 0 and parts["steps_per_period"] == 50


def test_trace_columns_are_unique():
    assert len(set(TRACE_COLUMNS)) == len(TRACE_COLUMNS)


def test_docs_key_table_is_in_step_with_the_code():
    """In a fresh interpreter: the table is of the registries as the package and its
    installed plugins fill them, not of a kind another test registered in this process (the
    suite in another file order failed here)."""
    import subprocess
    import sys
    from pathlib import Path

    docs = (Path(__file__).resolve().parent.parent / "docs" / "scenarios.md").read_text()
    table = subprocess.run(
        [sys.executable, "-c",
         "import sys; from uwoc_mj.scenario import key_reference_markdown; "
         "sys.stdout.write(key_reference_markdown())"],
        capture_output=True, text=True, check=True).stdout
    assert table and table in docs, "run: python -m uwoc_mj.scenario docs/scenarios.md"


def test_docs_trace_table_is_in_step_with_the_columns_and_the_csv(tmp_path):
    from pathlib import Path

    from uwoc_mj.sim.trace import BASE_COLUMNS, columns_markdown

    docs = (Path(__file__).resolve().parent.parent / "docs" / "trace.md").read_text()
    assert columns_markdown() in docs, "run: python -m uwoc_mj.sim.trace docs/trace.md"
    assert main(["run", "--duration-s", "0.3", "--out", str(tmp_path / "r")]) == 0
    header = (tmp_path / "r" / "trace.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == tuple(c.name for c in BASE_COLUMNS)  # no transceiver: no twins


def test_the_uplink_columns_a_one_way_steered_link_leaves_nan_say_so():
    """A steered transmitter in a one-way link (duplex.toml with link.mode = "one_way"): the
    uplink's data-link twins are nan all run (the light from the receiver is a beacon), and
    each column's description says so; the columns with numbers do not."""
    import numpy as np

    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import with_dotted
    from uwoc_mj.sim.trace import COLUMNS

    s = with_dotted(load(scenarios_dir() / "duplex.toml"),
                    {"link.mode": "one_way", "duration_s": 0.5}, where="test")
    run = Run(s)
    run.simulate()
    meaning = {c.name: c.meaning for c in COLUMNS}
    uplink = [n for n in run.loop.trace.written_columns() if n.startswith("uplink_")]
    nan = {n for n in uplink if np.all(np.isnan(run.loop.trace.column(n)))}
    assert {"uplink_link_state", "uplink_link_up", "uplink_ber"} <= nan
    for name in uplink:
        assert ("nan in a one-way link" in meaning[name]) == (name in nan), name


def test_sweep_runs_every_combination_as_run_would(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--seeds", "0-1", "--controllers", "lqr,none", "--jobs", "2",
                 "--duration-s", "1", "--out", str(out)]) == 0
    folders = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert folders == ["lqr-seed0", "lqr-seed1", "none-seed0", "none-seed1", "plots"]
    assert [p.name for p in (out / "plots").iterdir()] == ["metrics_by_controller.png"]
    rows = (out / "summary.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 4 and rows[0].startswith("controller,seed,estimator,rmse_phi_deg")
    single = tmp_path / "single"
    assert main(["run", "--seed", "1", "--controller", "lqr", "--duration-s", "1",
                 "--out", str(single)]) == 0
    assert (single / "trace.csv").read_bytes() == (out / "lqr-seed1" / "trace.csv").read_bytes()
    assert "| lqr | paper | 2 |" in (out / "summary.md").read_text()


@pytest.mark.parametrize("flags", [["--seeds", "3-x"], ["--seeds", "-2"],
                                   ["--controllers", "lqr,mpc"]])
def test_sweep_rejects_bad_flags_with_exit_2(flags, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", *flags])
    assert exit_info.value.code == 2
    assert "expected" in capsys.readouterr().err


def test_the_run_summary_says_what_each_number_is(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["run", "blocked", "--duration-s", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "after never" not in text and "inf" not in text
    assert "never settled (|phi| <= 3.0 deg): the transmitter was never in view" in text
    assert "median SNR: no signal (no line of sight)" in text
    values = json.loads((out / "metrics.json").read_text())
    seen = values | {"in_view_fraction": 0.4, "los_fraction": 0.6, "throughput_bps": 1e5,
                     "link_up_fraction": 0.4}
    some = runner.summary(seen | {"snr_db": None, "settling_time_s": None}, out)
    assert "max 0.0 deg, never settled (|phi| <= 3.0 deg)\n" in some
    assert "median SNR: no signal (nothing received on most steps)" in some
    assert "up 40.0% at 0.1 Mb/s" in some and "throughput 0.1 Mb/s over the run" in some
    settled = runner.summary(seen | {"snr_db": 12.34, "settling_time_s": 2.5}, out)
    assert "settled (|phi| <= 3.0 deg) after 2.5 s" in settled
    assert "median SNR 12.3 dB" in settled
    assert "inf" not in runner.summary(seen | {"snr_db": -math.inf}, out)


def test_scenarios_shows_whole_descriptions_on_request(capsys):
    from uwoc_mj.resources import description, shipped_scenarios

    assert main(["scenarios"]) == 0
    listed = capsys.readouterr().out
    assert any(text.endswith("...") for text in shipped_scenarios().values())
    assert "uwoc-mj scenarios NAME" in listed
    cut = next(name for name, text in shipped_scenarios().items() if text.endswith("..."))
    assert main(["scenarios", cut]) == 0
    one = capsys.readouterr().out
    whole = description(scenarios_dir() / f"{cut}.toml")
    assert whole in " ".join(one.split()) and str(scenarios_dir() / f"{cut}.toml") in one
    assert main(["scenarios", "--long"]) == 0
    every = " ".join(capsys.readouterr().out.split())
    for name in shipped_scenarios():
        assert description(scenarios_dir() / f"{name}.toml") in every, name
    assert main(["scenarios", "nonesuch"]) == 2


def test_help_lists_every_registered_controller(capsys):
    from uwoc_mj.tracking.control import CONTROLLERS

    for command in ("run", "sweep"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert f"{', '.join(CONTROLLERS.names())}" in text, command
    assert "lqi" in CONTROLLERS.names()


def test_bench_all_json_prints_one_json_line_of_every_scenario(capsys, monkeypatch):
    from uwoc_mj import bench, resources

    measured = {"bare_us_per_step": 8.0, "closed_loop_us_per_step": 10.0,
                "ratio_to_bare_physics": 0.8}
    monkeypatch.setattr(resources, "shipped_scenarios", lambda: {"default": "", "still_water": ""})
    monkeypatch.setattr(bench, "run", lambda s, repeats: dict(measured))
    monkeypatch.setattr(bench, "scene_growth", lambda: [
        {"obstacles": 0, "bubbles_per_s": 0, "us_per_control_period": 900.0, "us_per_step": 9.0}])
    assert main(["bench", "--all", "--json", "--repeats", "1", "--duration-s", "1"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1, out
    result = json.loads(out)
    assert [r["name"] for r in result["scenarios"]] == ["default", "still_water"]
    assert result["scenarios"][0]["realtime_factor"] == pytest.approx(2e-3 * 1e6 / 10.0)
    assert result["scene_growth"][0]["us_per_step"] == 9.0


@pytest.mark.parametrize("flags, expected", [
    (["--address", "127.0.0.1:6379"], "--address: only used with --engine ray"),
    (["--engine", "ray", "--address", ""], "--address: expected HOST:PORT"),
    (["--engine", "ray", "--address", "  "], "--address: expected HOST:PORT")])
def test_sweep_address_flags_that_cannot_mean_a_cluster_exit_2(tmp_path, flags, expected,
                                                              capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--seeds", "0", "--controllers", "none", "--duration-s", "0.5",
                 *flags, "--out", str(out)]) == 2
    assert expected in capsys.readouterr().err
    assert not out.exists()


def test_an_empty_address_is_refused_by_the_library_too():
    from uwoc_mj.api.ray_engine import connect
    from uwoc_mj.errors import UserInputError

    with pytest.raises(UserInputError, match="expected HOST:PORT"), connect(1, ""):
        pass


def test_a_huge_unknown_key_is_named_but_not_echoed_in_full(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(f"[water]\n{'k' * 100_000} = 1\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"water.{'k' * 194}... (100007 characters)" in err, err[:400]
    assert len(err) < 1000 and f"{path}:" in err


@pytest.mark.parametrize("stop", [RuntimeError("a crash"), KeyboardInterrupt()],
                         ids=["crash", "ctrl-c"])
def test_a_run_stopped_while_its_world_compiles_leaves_no_empty_folder(tmp_path, monkeypatch,
                                                                      stop):
    def compiling(*args, **kwargs):
        raise stop

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("uwoc_mj.sim.world.World", compiling)  # the run's, and its check's
    for out in ([], ["--out", str(tmp_path / "mine")]):
        if isinstance(stop, KeyboardInterrupt):
            assert main(["run", "--duration-s", "1", *out]) == 130
        else:
            with pytest.raises(RuntimeError, match="a crash"):
                main(["run", "--duration-s", "1", *out])
    assert list((tmp_path / "runs").iterdir()) == [] and not (tmp_path / "mine").exists()


def test_the_command_ends_without_the_interpreters_teardown_but_runs_the_exit_hooks(tmp_path):
    """``console_main`` runs what is registered at exit and flushes the streams, then ends
    the process with the command's status: no object is freed one by one (a finaliser of a
    module-level object never runs), and a bad input still exits 2 with its message."""
    import subprocess
    import sys

    code = ("import atexit, sys\n"
            "class Freed:\n"
            "    def __del__(self):\n"
            "        print('freed', flush=True)\n"
            "kept = Freed()\n"
            "atexit.register(lambda: print('exit hook'))\n"
            "from uwoc_mj.cli import console_main\n"
            "sys.argv = ['uwoc-mj'] + sys.argv[1:]\n"
            "console_main()\n")

    def command(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                              text=True, cwd=tmp_path, timeout=120,
                              env={"PYTHONPATH": import_root(), "PATH": "/usr/bin:/bin"})

    done = command("run", "--duration-s", "0.2", "--out", str(tmp_path / "r"))
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert "misalignment" in done.stdout and lines[-1] == "exit hook"
    assert "freed" not in done.stdout
    assert (tmp_path / "r" / "metrics.json").is_file()
    bad = command("run", str(tmp_path / "missing.toml"))
    assert bad.returncode == 2 and "missing.toml" in bad.stderr and "Traceback" not in bad.stderr
    assert bad.stdout.splitlines()[-1] == "exit hook"


def test_the_readmes_run_usage_names_every_registered_tracker_and_controller():
    """README.md's ``uwoc-mj run`` usage lists ``--controller`` and ``--estimator``'s choices:
    every registered kind, as ``run --help`` lists them."""
    import re
    from pathlib import Path

    from uwoc_mj.tracking.control import CONTROLLERS
    from uwoc_mj.tracking.trackers import TRACKERS

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    for flag, registry in (("--controller", CONTROLLERS), ("--estimator", TRACKERS)):
        listed = re.search(rf"\[{flag} ([a-z_|]+)\]", readme).group(1).split("|")
        assert sorted(listed) == sorted(registry.names()), flag


@pytest.mark.parametrize("text", ["", "# only a comment\n\n# and another\n"])
def test_a_scenario_file_that_sets_nothing_warns_and_runs_the_defaults(tmp_path, capsys, text):
    """An empty file (or comments alone) ran the built-in defaults without a word: it still
    runs them, warning on stderr with the file's name; a file that sets a key says nothing."""
    path = tmp_path / "empty.toml"
    path.write_text(text)
    assert main(["run", str(path), "--duration-s", "0.5", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert f"warning: {path} sets nothing: the built-in defaults run" in err
    assert load(tmp_path / "a" / "scenario.toml").name == Scenario().name
    path.write_text(text + 'name = "set"\n')
    assert main(["run", str(path), "--duration-s", "0.5", "--out", str(tmp_path / "b")]) == 0
    assert "sets nothing" not in capsys.readouterr().err
