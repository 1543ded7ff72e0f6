"""Faults from outside: damaged sweep folders, colliding grid values, sweep files that say
the wrong thing, files the user did not mean, and what the docs promise about them."""

import io
import json
import shutil

import pytest

from uwoc_mj.cli import main

FLAGS = ["--controllers", "none", "--duration-s", "0.5", "--jobs", "1"]


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- resume


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("resume") / "sweep"
    assert main(["sweep", "still_water", "--seeds", "0-1", *FLAGS, "--out", str(out)]) == 0
    return out


def _copy(finished_sweep, tmp_path):
    out = tmp_path / "sweep"
    shutil.copytree(finished_sweep, out)
    return out


def _resume(out):
    return main(["sweep", "still_water", "--seeds", "0-1", *FLAGS, "--out", str(out),
                 "--resume"])


@pytest.mark.parametrize("content", ["[]", '"x"', "null", "{not json"])
def test_resume_refuses_a_damaged_sweep_json_naming_it(finished_sweep, tmp_path, content,
                                                       capsys):
    out = _copy(finished_sweep, tmp_path)
    (out / "sweep.json").write_text(content)
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    assert _resume(out) == 2
    err = capsys.readouterr().err
    assert f"{out / 'sweep.json'}: --resume: expected" in err and "Traceback" not in err
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before


@pytest.mark.parametrize("damage", ["metrics []", "metrics only complete", "metrics garbage",
                                    "no trace", "truncated trace", "no scenario",
                                    "other seed", "garbage middle row", "edited metric",
                                    "metrics nested deep"])
def test_resume_runs_a_damaged_run_folder_again(finished_sweep, tmp_path, damage, capsys):
    out = _copy(finished_sweep, tmp_path)
    run, kept = out / "none-seed0", out / "none-seed1"
    good = {name: (run / name).read_bytes() for name in ("trace.csv", "scenario.toml")}
    kept_time = (kept / "metrics.json").stat().st_mtime_ns
    if damage == "metrics []":
        (run / "metrics.json").write_text("[]")
    elif damage == "metrics only complete":
        (run / "metrics.json").write_text('{"complete": true}')
    elif damage == "metrics garbage":
        (run / "metrics.json").write_bytes(b"\xff\x00")
    elif damage == "no trace":
        (run / "trace.csv").unlink()
    elif damage == "truncated trace":
        (run / "trace.csv").write_bytes(good["trace.csv"][: len(good["trace.csv"]) // 2])
    elif damage == "no scenario":
        (run / "scenario.toml").unlink()
    elif damage == "other seed":  # a finished run's files, but not this run's
        values = json.loads((run / "metrics.json").read_text())
        (run / "metrics.json").write_text(json.dumps(values | {"seed": 7}))
    elif damage == "garbage middle row":  # every row still has the header's width
        header, *rows = good["trace.csv"].decode().splitlines(keepends=True)
        rows[len(rows) // 2] = ",".join(["x"] * len(header.split(","))) + "\n"
        (run / "trace.csv").write_text(header + "".join(rows))
    elif damage == "edited metric":
        values = json.loads((run / "metrics.json").read_text())
        (run / "metrics.json").write_text(json.dumps(values | {"rmse_phi_deg": 0.001}))
    elif damage == "metrics nested deep":
        (run / "metrics.json").write_text("[" * 100_000 + "]" * 100_000)
    capsys.readouterr()
    assert _resume(out) == 0
    err = capsys.readouterr().err
    assert "1 to run" in err and "Traceback" not in err
    assert json.loads((run / "metrics.json").read_text())["complete"] is True
    assert {name: (run / name).read_bytes() for name in good} == good
    assert (kept / "metrics.json").stat().st_mtime_ns == kept_time


def _resume_alone(out):
    return main(["sweep", "--out", str(out), "--resume"])


@pytest.mark.parametrize("damage", ["trace.csv a folder", "metrics.json a folder",
                                    "run folder a file"])
def test_resume_refuses_a_file_or_folder_in_a_runs_place_naming_it(finished_sweep, tmp_path,
                                                                   damage, capsys):
    out = _copy(finished_sweep, tmp_path)
    run = out / "none-seed0"
    if damage == "run folder a file":
        shutil.rmtree(run)
        run.write_text("mine\n")
        named = run
    else:
        named = run / damage.split()[0]
        named.unlink()
        (named / "inside").mkdir(parents=True)
    capsys.readouterr()
    assert _resume(out) == 2
    err = capsys.readouterr().err
    assert f"uwoc-mj: error: {named}: --resume: expected a run's" in err, err
    assert "Traceback" not in err


def test_resume_refuses_a_grid_folder_that_became_a_file(tmp_path, capsys):
    out = tmp_path / "sweep"
    grid = ["--grid", "receiver.initial_pan_deg=[3.0,5.0]"]
    assert main(["sweep", "still_water", *grid, "--seeds", "0", *FLAGS, "--out",
                 str(out)]) == 0
    point = out / "receiver.initial_pan_deg=3"
    shutil.rmtree(point)
    point.write_text("mine\n")
    capsys.readouterr()
    assert _resume_alone(out) == 2
    err = capsys.readouterr().err
    assert f"uwoc-mj: error: {point}: --resume: expected a run's folder" in err, err
    assert point.read_text() == "mine\n"


@pytest.mark.parametrize("damage, named", [
    ({"seeds": []}, "seeds: expected a non-empty array"),
    ({"controllers": []}, "controllers: expected a non-empty array"),
    ({"controllers": ["nope"]}, "controllers: expected a non-empty array"),
    ({"seeds": [-1]}, "seeds: expected a non-empty array"),
    ({"grid": {"seed": [1, 2]}}, "grid.seed: expected a scenario key other than seed"),
    ({"grid": {"controller.kind": ["p"]}}, "grid.controller.kind: expected a scenario key"),
    ("nested", "--resume: expected the sweep's plan")])
def test_resume_from_the_folder_refuses_a_plan_that_cannot_be_its_own(
        finished_sweep, tmp_path, damage, named, capsys):
    out = _copy(finished_sweep, tmp_path)
    plan = json.loads((out / "sweep.json").read_text())
    if damage == "nested":
        text = "[" * 100_000 + "]" * 100_000
    else:
        text = json.dumps(plan | damage)
    (out / "sweep.json").write_text(text)
    summary = (out / "summary.csv").read_bytes()
    capsys.readouterr()
    assert _resume_alone(out) == 2
    err = capsys.readouterr().err
    assert f"{out / 'sweep.json'}: " in err and named in err, err
    assert "Traceback" not in err
    assert (out / "summary.csv").read_bytes() == summary


# --------------------------------------------------------------------------- grids


def test_grid_values_that_format_alike_get_their_own_folders(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["sweep", "still_water", "--grid",
                 "transmitter.optical_power_w=[0.1234561,0.1234562]", "--seeds", "0", *FLAGS,
                 "--out", str(out)]) == 0
    folders = sorted(p.name for p in out.iterdir() if p.is_dir() and p.name != "plots")
    assert folders == ["transmitter.optical_power_w=0.1234561",
                       "transmitter.optical_power_w=0.1234562"]
    rows = (out / "summary.csv").read_text().splitlines()[1:]
    assert sorted(r.split(",")[0] for r in rows) == ["0.1234561", "0.1234562"]


@pytest.mark.parametrize("scenario, grid, named", [
    ("still_water", "receiver.initial_pan_deg=[2,2.0]", "2 and 2.0"),
    ("still_water", "receiver.initial_pan_deg=[3.0,3.0]", "3.0 and 3.0"),
    ("still_water", 'name=["a b","a_b"]', "'a b' and 'a_b'"),
    ("drift_path", "transmitter.drift.waypoints_m=[" + ",".join(  # the path kind's key
        "[" + "[1.5,0.25,2.0]," * 12 + f"[1.5,0.25,{z}]]" for z in (2.5, 3.5)) + "]",
     "[[1.5, 0.25, 2.0], [1.5, 0.25, 2.0]"),
])
def test_grid_values_that_would_share_a_folder_are_refused_before_anything_runs(
        tmp_path, scenario, grid, named, capsys):
    out = tmp_path / "g"
    assert main(["sweep", scenario, "--grid", grid, "--seeds", "0", *FLAGS,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "the same run folder" in err and named in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("grid, flag", [("seed=[1,2]", "--seeds"),
                                        ('controller.kind=["p","pi"]', "--controllers")])
def test_seed_and_controller_are_not_grid_keys(tmp_path, grid, flag, capsys):
    out = tmp_path / "g"
    assert main(["sweep", "--grid", grid, "--seeds", "0", *FLAGS, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert grid.split("=")[0] in err and flag in err and not out.exists()
    study = _write(tmp_path, f'duration_s = 0.5\n[sweep]\ngrid = {{ "{grid.split("=")[0]}" '
                   f'= {grid.split("=")[1]} }}\n')
    assert main(["sweep", str(study), "--out", str(out)]) == 2
    assert f"{study}: sweep.grid.{grid.split('=')[0]}" in capsys.readouterr().err
    assert not out.exists()


def test_a_grid_key_given_twice_is_refused(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["sweep", "--grid", "receiver.initial_pan_deg=[1]", "--grid",
                 "receiver.initial_pan_deg=[2]", "--seeds", "0", *FLAGS,
                 "--out", str(out)]) == 2
    assert "--grid receiver.initial_pan_deg: given twice" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("seeds", ["[inf]", "[1.7, 2.2]", "[true]", "[-1]", '["0"]', "[]",
                                   "3"])
def test_sweep_file_seeds_must_be_integers(tmp_path, seeds, capsys):
    study = _write(tmp_path, f"duration_s = 0.5\n[sweep]\nseeds = {seeds}\n")
    assert main(["sweep", str(study), "--out", str(tmp_path / "g")]) == 2
    err = capsys.readouterr().err
    assert f"{study}: sweep.seeds: expected" in err and "Traceback" not in err
    assert not (tmp_path / "g").exists()


# --------------------------------------------------------------------------- files and docs


def test_a_scenario_file_with_a_utf8_byte_order_mark_loads(tmp_path):
    from uwoc_mj.scenario import load

    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbfname = \"bom\"\nduration_s = 0.5\n")
    assert load(path).name == "bom"


def test_the_key_table_prints_integer_ranges_exactly():
    from uwoc_mj.scenario import key_reference_markdown

    table = key_reference_markdown()
    assert "| `seed` | `0` | [0, 4294967295] |" in table


def test_the_documented_duration_range_says_one_control_period(tmp_path, capsys):
    from uwoc_mj.scenario import key_reference_markdown

    row = next(r for r in key_reference_markdown().splitlines() if r.startswith("| `duration_s`"))
    assert "controller.period_s" in row
    assert main(["run", "--duration-s", "1e-9", "--out", str(tmp_path / "r")]) == 2
    assert "duration_s: expected at least one control period" in capsys.readouterr().err


def test_the_readme_states_both_limits_of_a_name():
    from pathlib import Path

    from uwoc_mj.scenario import MAX_NAME_BYTES, MAX_NAME_CHARS

    readme = " ".join((Path(__file__).resolve().parent.parent / "README.md").read_text().split())
    assert f"1-{MAX_NAME_CHARS} characters and at most {MAX_NAME_BYTES} bytes in UTF-8" in readme


def test_a_name_too_long_in_bytes_says_so(tmp_path, capsys):
    path = _write(tmp_path, 'name = "' + "é" * 101 + '"\n')  # 101 characters, 202 bytes
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "at most 200 bytes in UTF-8" in capsys.readouterr().err
    path = _write(tmp_path, 'name = "' + "😀" * 60 + '"\n')  # 60 characters, 240 bytes
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "at most 200 bytes in UTF-8" in capsys.readouterr().err


# --------------------------------------------------------------------------- a full disk


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs (as root; the test is skipped where mounting is not permitted)."""
    import subprocess

    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def _fill(folder):
    """Fill the file system of ``folder`` to the last byte."""
    import errno

    with open(folder / "filler", "wb", buffering=0) as handle:
        try:
            while True:
                handle.write(b"\0" * 4096)
        except OSError as error:
            assert error.errno == errno.ENOSPC


def _raise(code):
    import errno
    import os

    def fail(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    fail.errno_name = errno.errorcode[code]
    return fail


@pytest.mark.parametrize("code, meaning", [(28, "the disk is full"),
                                           (122, "the disk quota is exceeded"),
                                           (5, "an input/output error")])
def test_a_trace_that_cannot_be_written_exits_1_and_leaves_nothing_complete(
        tmp_path, monkeypatch, code, meaning, capsys):
    import numpy as np

    fail = _raise(code)
    monkeypatch.setattr(np, "savetxt", fail)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 1
    err = capsys.readouterr().err
    assert f"cannot write {out / 'trace.csv'}: " in err and f"({fail.errno_name}): {meaning}" in err
    assert "Traceback" not in err and "control steps are lost" in err
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml"]


def test_plots_that_cannot_be_written_exit_1_and_metrics_json_goes(tmp_path, monkeypatch,
                                                                    capsys):
    import errno

    from matplotlib.figure import Figure

    def full(self, path, **kwargs):  # as PIL fails: part of the file, then ENOSPC
        open(path, "wb").write(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1", "--plots"]) == 1
    err = capsys.readouterr().err
    assert f"cannot write {out}/plots/: No space left on device (ENOSPC): the disk is full" in err
    assert "metrics.json is removed" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["plots", "scenario.toml", "trace.csv"]
    assert list((out / "plots").iterdir()) == []


def test_a_recording_on_a_full_disk_exits_1_and_metrics_json_goes(tiny_disk, capsys):
    out = tiny_disk / "run"
    assert main(["run", "--out", str(out), "--duration-s", "5", "--rerun"]) == 1
    err = capsys.readouterr().err
    assert f"cannot write {out / 'recording.rrd'}: No space left on device (ENOSPC): the " \
           "disk is full" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml", "trace.csv"]


def test_a_sweep_that_fills_the_disk_stops_and_leaves_no_half_summary(tiny_disk, capsys):
    out = tiny_disk / "sweep"
    assert main(["sweep", "--seeds", "0-19", "--controllers", "lqr", "--duration-s", "5",
                 "--jobs", "2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "No space left on device (ENOSPC): the disk is full" in err
    assert "The sweep stopped:" in err and "--resume runs the rest" in err
    assert "Traceback" not in err
    assert not [p for p in out.rglob("*") if "partial" in p.name]
    for metrics in out.glob("*/metrics.json"):  # what is there says what it is
        values = json.loads(metrics.read_text())
        # A run the stop caught before its first period has a header and no rows (which
        # read_trace_csv, for plots, refuses): count the lines whichever the timing was.
        lines = (metrics.parent / "trace.csv").read_text().splitlines()
        assert lines and lines[0].startswith("t_s,")
        rows = len(lines) - 1
        assert values["control_steps"] == rows and (rows == 50) == values["complete"]
    if (out / "summary.csv").exists():
        assert (out / "summary.csv").stat().st_size > 0


def test_a_summary_that_cannot_be_written_is_not_left_half_written(tiny_disk, capsys):
    from uwoc_mj import scenario as sc
    from uwoc_mj.errors import OutputFailed
    from uwoc_mj.sweep import run_sweep

    out = tiny_disk / "sweep"

    class FillsTheDiskAtTheEnd:
        def write(self, text):
            if text.startswith("[sweep] 2/2"):
                _fill(tiny_disk)

        def flush(self):
            pass

    s = sc.with_overrides(sc.Scenario(), duration_s=0.5)
    with pytest.raises(OutputFailed, match="the summary could not be written") as info:
        run_sweep(s, out, [0, 1], ["none"], 1, "<test>", stream=FillsTheDiskAtTheEnd())
    assert "No space left on device (ENOSPC): the disk is full" in str(info.value)
    assert not (out / "summary.csv").exists() and not (out / "summary.md").exists()
    assert not [p for p in out.rglob("*") if "partial" in p.name]


# --------------------------------------------------------------------------- MuJoCo's log


def test_a_blow_up_writes_no_mujoco_log_and_says_mujocos_time(tmp_path, monkeypatch):
    import dataclasses

    import numpy as np

    from uwoc_mj.errors import PhysicsUnstable
    from uwoc_mj.motion.drift import DRIFTS
    from uwoc_mj.scenario import Physics, Scenario, Transmitter
    from uwoc_mj.sim.loop import ClosedLoop
    from uwoc_mj.sim.world import World

    monkeypatch.chdir(tmp_path)
    sway = DRIFTS.config("sway")(stiffness_n_m=1e7, max_thrust_n=1e12)
    s = dataclasses.replace(  # past the schema's ranges: it blows up mid-period, at 0.25 s
        Scenario(duration_s=2.0), physics=Physics(timestep_s=0.05),
        transmitter=Transmitter(drift=sway))
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    with pytest.raises(PhysicsUnstable) as info:
        loop.run()
    message = str(info.value)
    assert "became unstable at t = 0.250 s" in message
    assert "MuJoCo: Nan, Inf or huge value in QACC at DOF 5" in message
    assert "the rows before it (to t = 0.200 s) are kept" in message
    assert loop.sim_time_s == pytest.approx(0.2) == loop.trace.column("t_s")[-1]
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    import mujoco

    assert mujoco.get_mju_user_warning() is None  # MuJoCo's own handler is back


def test_a_video_on_a_full_disk_leaves_no_partial_file(backend, tmp_path, monkeypatch, capsys):
    import errno

    from uwoc_mj.outputs import video

    def full(self, *args):  # the encoder's writes fail, and so does its flush on close
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(video.H264Writer, "write", full)
    monkeypatch.setattr(video.H264Writer, "close", full)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1", "--video", "--size",
                 "64x48"]) == 1
    err = capsys.readouterr().err
    assert f"cannot write {out / 'video.mp4'}: No space left on device (ENOSPC)" in err
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml", "trace.csv"]


def test_plot_on_a_full_disk_exits_1_without_a_traceback(tmp_path, monkeypatch, capsys):
    import errno

    from matplotlib.figure import Figure

    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "1"]) == 0
    capsys.readouterr()

    def full(self, path, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(Figure, "savefig", full)
    assert main(["plot", str(out)]) == 1
    err = capsys.readouterr().err
    assert "uwoc-mj: error: cannot write " in err and "(ENOSPC): the disk is full" in err
    assert "Traceback" not in err and not list((out / "plots").iterdir())


def test_a_blow_up_in_the_gymnasium_env_writes_no_mujoco_log(tmp_path, monkeypatch):
    """The env steps the physics itself: MuJoCo's warnings are kept there too (no
    MUJOCO_LOG.TXT in the working directory), and the error gives MuJoCo's words."""
    import dataclasses

    import mujoco

    from uwoc_mj.api.env import AlignEnv
    from uwoc_mj.errors import PhysicsUnstable
    from uwoc_mj.motion.drift import DRIFTS
    from uwoc_mj.scenario import Physics, Scenario, Transmitter

    monkeypatch.chdir(tmp_path)
    sway = DRIFTS.config("sway")(stiffness_n_m=1e7, max_thrust_n=1e12)
    s = dataclasses.replace(  # past the schema's ranges, as in the test above
        Scenario(duration_s=2.0), physics=Physics(timestep_s=0.05),
        transmitter=Transmitter(drift=sway))
    # the episode's start is checked against the schema at reset: keep the wrecked one
    monkeypatch.setattr(AlignEnv, "_episode_scenario", lambda self, options: self.base_scenario)
    env = AlignEnv(s, start_error_deg=0.0, placement_noise_m=0.0, action_unit="rad_s")
    env.reset(seed=0)
    with pytest.raises(PhysicsUnstable) as info:
        for _ in range(40):
            env.step([0.0])
    assert "MuJoCo: Nan, Inf or huge value in QACC" in str(info.value)
    env.close()
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    assert mujoco.get_mju_user_warning() is None


def _plots_fill_the_disk(monkeypatch):
    import errno

    from uwoc_mj.outputs import sweep_plots

    def full(fig, path):
        sweep_plots._pyplot().close(fig)
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(sweep_plots, "_save", full)


def test_a_sweep_whose_plots_fill_the_disk_says_the_summary_is_written(tmp_path, capsys,
                                                                        monkeypatch):
    _plots_fill_the_disk(monkeypatch)
    out = tmp_path / "sweep"
    assert main(["sweep", "still_water", "--seeds", "0", *FLAGS, "--controllers", "none,p",
                 "--out", str(out)]) == 1  # two controllers: a figure to draw
    err = capsys.readouterr().err
    assert (f"and the summary is written ({out / 'summary.md'}), but its plots could not be "
            "(No space left on device (ENOSPC): the disk is full") in err, err
    assert "the summary could not be written" not in err
    assert f"uwoc-mj plot {out} draws them again" in err
    assert (out / "summary.csv").read_text().count("\n") == 3 and (out / "summary.md").exists()


def test_a_stopped_sweep_whose_plots_fail_says_the_summary_is_written(tmp_path, monkeypatch):
    from uwoc_mj import scenario as sc
    from uwoc_mj import sweep

    out = tmp_path / "sweep"
    s = sc.with_overrides(sc.Scenario(), duration_s=0.5)
    results = sweep.run_sweep(s, out, [0], ["none", "p"], 1, "<test>", stream=io.StringIO())
    _plots_fill_the_disk(monkeypatch)
    said = sweep._summarise(out, results, s.name, [])
    assert said.startswith(f"summary in {out / 'summary.md'}; its plots could not be written "
                           "(No space left on device (ENOSPC)"), said


def test_a_stop_while_a_finished_sweeps_summary_is_drawn_says_the_runs_are_complete(
        tmp_path, capsys, monkeypatch):
    from uwoc_mj.outputs import sweep_plots

    def stopped(fig, path):
        sweep_plots._pyplot().close(fig)
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_plots, "_save", stopped)
    out = tmp_path / "sweep"
    assert main(["sweep", "still_water", "--seeds", "0", *FLAGS, "--controllers", "none,p",
                 "--out", str(out)]) == 130  # two controllers: a figure to draw
    err = capsys.readouterr().err
    assert err.splitlines()[-1] == (
        "uwoc-mj: interrupted: all 2 runs that could finish did (their folders are complete), "
        "but the summary was not finished (each of its files is whole or absent); the same "
        "command with --resume writes it"), err
    assert (out / "summary.csv").read_text().count("\n") == 3 and (out / "summary.md").exists()
    assert not list(out.rglob("*partial*"))
