"""fresh15 (25 Dec 2026): a marine roboticist's first day, from README.md and docs/ alone
(/work/notes/fresh15/: 17 scenario files, a tracker plugin, a Gymnasium script). Each test
fails before its fix:

- the design check of a plugin's tracker that raises: ``uwoc-mj check`` ended with the
  simulator's whole traceback (exit 1), a run's head said only "check: skipped (ValueError:
  ...)"; both now name the kind, its plugin, the method, when (the check's motion simulation,
  at t = ..., or while it built the tracker) and the line of the kind's code (exit 3);
- a sweep whose plugin's kind raised stopped with the run's message alone: no summary, no
  word of the other runs; it now writes the summary (the runs that raised as partial, the
  rest not started) and says how to resume;
- a run's summary said "feasible before the run: it found no reason for the shortfall"
  where its head's check had simulated only the first 20 s of a 60 s run, whose motion
  (a hull the current turned) the full check refused: it now says so;
- "the estimate diverged unnoticed" of a run that tracked within 0.1 deg, noticed its loss
  and searched for the rest (the whole run's estimate error had counted the search): now
  judged on the periods in lock (metrics ``tracking_estimation_rmse_phi_deg``);
- a Gaussian beam below its waist's diffraction limit (M^2 < 1) passed the check unnamed;
- a tracker kind of one's own, unknown to the command, was refused with the list of kinds
  alone;
- a plugin's tracker whose x is one axis's three numbers (docs/architecture.md's toy
  tracker) stopped every two-axis run with "ValueError: _tick.steer: a sequence too short";
- benchmarks/trackers.py set its --set keys before the run's kind, which dropped a key the
  scenario's kind lacked, and took a --set of the keys it varies itself.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import plugin_folder, python_with_plugin

import uwoc_mj
from uwoc_mj import runner
from uwoc_mj.errors import UserInputError
from uwoc_mj.outputs import verdicts
from uwoc_mj.tracking.supervisor import COAST, HELD, HELD_STILL, TRACK

PLUGIN = '''
"""fresh15's kinds: a tracker that raises in step() at its sixth call or in from_config(), and
one whose x is one axis's [x1, phi, rate] whatever its axes (the toy tracker's layout)."""

import math
from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerKind


@TRACKERS.register("f15_three")
class Three(TrackerKind):
    """No scan; x = [v_d, 0.25 deg, 0] on every axis (axis_view: x itself)."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        search: bool = param(False, doc="search when lost")
        fail_in: str = param("nowhere", choices=("nowhere", "step", "from_config"),
                             doc="where it raises")

    def __init__(self, n_axes=1, fail_in="nowhere"):
        self.n_axes, self.fail_in, self.calls = n_axes, fail_in, 0
        self.reset()

    @classmethod
    def from_config(cls, config, context):
        if config.fail_in == "from_config":
            raise RuntimeError("no such lens")
        return cls(context.n_axes, config.fail_in)

    def reset(self):
        self.x, self.nis = np.zeros(3), math.nan

    def scan_deg(self, k):
        return 0.0, 0.0

    def step(self, reading, u_prev):
        self.calls += 1
        if self.fail_in == "step" and self.calls == 6:
            raise ValueError("boom in step")
        self.x = np.array([reading.v_d, 0.25, 0.0])
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None):
        return self.x

    def axis_view(self, x, axis=0):
        return x

    def controller_indices(self):
        return (1, 2)

    def axis_model(self):
        return np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    return plugin_folder(tmp_path_factory.mktemp("plugin15"), "uwoc_f15_kinds",
                         "uwoc-f15-kinds", PLUGIN)


_python = python_with_plugin


def _scenario(tmp_path: Path, fail_in: str, extra: str = "") -> Path:
    path = tmp_path / f"f15_{fail_in}.toml"
    path.write_text(f'name = "f15"\nduration_s = 2.0\n{extra}\n[estimator]\n'
                    f'kind = "f15_three"\nfail_in = "{fail_in}"\n')
    return path


PLUGIN_NAME = "estimator.kind = 'f15_three' (plugin uwoc-f15-kinds 0.1.0)"


@pytest.mark.parametrize(("fail_in", "said", "error"), [
    ("from_config", "raised in from_config() while the link-design check built it to probe "
                    "its scan", "RuntimeError: no such lens"),
])
def test_check_names_the_kind_that_raised_where_and_when_and_exits_3(plugin_path, tmp_path,
                                                                     fail_in, said, error):
    done = _python(plugin_path, "-m", "uwoc_mj", "check", str(_scenario(tmp_path, fail_in)),
                   cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    line = str(plugin_path / "uwoc_f15_kinds.py")
    first, _, frames = done.stderr.partition("\n")
    assert first.startswith(f"uwoc-mj: error: {PLUGIN_NAME} {said}, out of {line}, line ")
    assert first.endswith(f": {error}; the link-design check could not be made.")
    # the traceback from the kind's own code on, the simulator's frames left out, no note twice
    assert frames.startswith(f'Traceback (most recent call last):\n  File "{line}", line ')
    assert "uwoc_mj/" not in frames and frames.rstrip().endswith(error)
    # a run's head: the same sentence, then the run's own failure (exit 3 either way)
    out = tmp_path / f"out_{fail_in}"
    ran = _python(plugin_path, "-m", "uwoc_mj", "run", str(_scenario(tmp_path, fail_in)),
                  "--out", str(out), cwd=tmp_path)
    assert ran.returncode == 3, ran.stderr
    head = ran.stdout.splitlines()[0]
    assert head.startswith(f"check: skipped ({PLUGIN_NAME} {said}, out of {line}, line ")
    assert head.endswith(f": {error})")


def test_a_kind_that_raises_in_step_is_the_runs_failure_not_the_checks(plugin_path, tmp_path):
    """The check's motion simulation holds the gimbal with the still kind (whatever the run's
    tracker), so a kind that raises in step() is not run there: the check judges the hardware
    and the motion (exit 0, its record complete), and the run names the kind, the method and
    when it raised (exit 3)."""
    path = _scenario(tmp_path, "step")
    assert _python(plugin_path, "-m", "uwoc_mj", "check", str(path),
                   cwd=tmp_path).returncode == 0
    out = tmp_path / "out_step"
    ran = _python(plugin_path, "-m", "uwoc_mj", "run", str(path), "--out", str(out),
                  cwd=tmp_path)
    assert ran.returncode == 3, ran.stderr
    assert "check: skipped" not in ran.stdout + ran.stderr
    assert ran.stderr.startswith(f"uwoc-mj: error: {PLUGIN_NAME} raised in step() at t = "), \
        ran.stderr
    assert json.loads((out / "metrics.json").read_text())["check"]["feasible"] is True


def test_a_sweep_whose_kind_raised_summarises_its_runs_and_says_how_to_resume(plugin_path,
                                                                            tmp_path):
    out = tmp_path / "sweep"
    done = _python(plugin_path, "-m", "uwoc_mj", "sweep", str(_scenario(tmp_path, "step")),
                   "--grid", "receiver.initial_pan_deg=[2.0, 5.0]", "--seeds", "0",
                   "--controllers", "lqr", "--jobs", "1", "--out", str(out), cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    lines = done.stderr.splitlines()
    assert lines[0].startswith(f"uwoc-mj: error: {PLUGIN_NAME} raised in step() at t = 0.500 s")
    assert lines[1] == (f"The sweep stopped: 0 of 2 runs finished, 1 partial (\"complete\": "
                        f"false), 1 not started; summary in {out / 'summary.md'}. Once the "
                        "kind is fixed, the same command with --resume runs the rest.")
    assert lines[2] == "Traceback (most recent call last):"
    md = (out / "summary.md").read_text()
    assert "receiver.initial_pan_deg=2/lqr-seed0 (5 control steps)" in md
    assert "Not started" in md and "receiver.initial_pan_deg=5/lqr-seed0" in md
    values = json.loads((out / "receiver.initial_pan_deg=2" / "lqr-seed0" / "metrics.json")
                        .read_text())
    assert values["complete"] is False and values["control_steps"] == 5


def test_a_ray_sweep_whose_kind_raised_keeps_its_rows_and_says_the_same(plugin_path, tmp_path):
    """On Ray the worker's message named its temporary folder and the summary counted the run
    that raised as not started; its rows now come back, in the run's own folder."""
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    done = _python(plugin_path, "-m", "uwoc_mj", "sweep", str(_scenario(tmp_path, "step")),
                   "--grid", "receiver.initial_pan_deg=[2.0, 5.0]", "--seeds", "0",
                   "--controllers", "lqr", "--jobs", "1", "--engine", "ray", "--out", str(out),
                   cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.startswith(("uwoc-mj", "The"))]
    folder = out / "receiver.initial_pan_deg=2" / "lqr-seed0"
    assert lines[0].startswith(f"uwoc-mj: error: {PLUGIN_NAME} raised in step() at t = 0.500 s")
    assert lines[0].endswith(f"{folder} keeps the 5 control steps before it (\"complete\": "
                             "false in metrics.json).")
    assert lines[1].startswith("The sweep stopped: 0 of 2 runs finished, 1 partial")
    assert json.loads((folder / "metrics.json").read_text())["control_steps"] == 5


def test_a_plugin_tracker_of_one_axis_layout_runs_on_two_axes(plugin_path, tmp_path):
    """Its x [x1, phi, rate] on two axes: the trace takes tilt's from its axis_view (here x
    itself: 0.25 deg on both axes), where the run stopped in the compiled steer before."""
    out = tmp_path / "two"
    done = _python(plugin_path, "-m", "uwoc_mj", "run",
                   str(_scenario(tmp_path, "nowhere", '[receiver]\naxes = ["pan", "tilt"]\n')),
                   "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    tracked = rows["lock_state"] == TRACK
    assert tracked.any()
    assert np.allclose(np.degrees(rows["phi_hat_rad"][tracked]), 0.25)
    assert np.allclose(np.degrees(rows["tilt_hat_rad"][tracked]), 0.25)


def test_a_feasible_check_of_part_of_the_motion_says_it_saw_only_that_part():
    values = {"in_view_fraction": 0.39, "link_up_fraction": 0.37, "sim_time_s": 60.0,
              "check": verdicts.record(True, [], 20.0)}
    assert verdicts.summary_lines(values) == [
        "  check         feasible before the run: it found no reason for the shortfall (in view "
        "39.0%, data link up 37.0%); but it simulated only the run's first 20 s of motion, of "
        "60 s: `uwoc-mj check --motion-s 60` judges it all"]
    # the whole run simulated: nothing more to say
    whole = values | {"check": verdicts.record(True, [], 60.0)}
    assert verdicts.summary_lines(whole)[0].endswith("(in view 39.0%, data link up 37.0%)")


def _diverged_values(**changes) -> dict:
    values = {"tracking_fraction": 0.62, "rmse_phi_deg": 3.45, "receiver_half_fov_deg": 1.15,
              "in_view_fraction": 0.64, "estimator": "belief", "time_to_lock_s": 0.7,
              "coasting_fraction": 0.0, "lock_losses": 1, "estimation_rmse_phi_deg": 3.44,
              "tracking_estimation_rmse_phi_deg": 0.099, "settle_band_deg": 3.0}
    return values | changes


def test_a_search_after_a_noticed_loss_is_no_divergence_unnoticed():
    """fresh15's s03 (a 0.5 deg laser on a random walk into a 1.15 deg lens): tracked within
    0.1 deg while in lock, then the hull turned the beam away; the search that followed had
    made the whole run's estimate error 3.4 deg and the summary said "diverged unnoticed"."""
    assert runner._diverged_text(_diverged_values()) is None
    said = runner._diverged_text(_diverged_values(tracking_estimation_rmse_phi_deg=2.0))
    assert said.endswith("the estimate RMS 2.0 deg from the truth while it did (beyond 1.15 "
                         "deg): the estimate diverged unnoticed")
    # a folder from before the metric: the whole run's error, as then
    old = _diverged_values()
    del old["tracking_estimation_rmse_phi_deg"]
    assert "diverged unnoticed" in runner._diverged_text(old)


def test_the_tracking_estimate_error_is_the_rms_over_the_periods_in_lock():
    r = uwoc_mj.simulate("reacquire", duration_s=8.0)
    t = r.trace
    state = t["lock_state"]
    locked = (state == TRACK) | (state == COAST) | (state == HELD) | (state == HELD_STILL)
    assert locked.any() and not locked.all()
    error = np.angle(np.exp(1j * (t["phi_hat_rad"] - t["phi_rad"])))[locked]
    assert r.metrics["tracking_estimation_rmse_phi_deg"] == pytest.approx(
        math.degrees(math.sqrt(np.mean(error ** 2))), rel=1e-12)
    still = uwoc_mj.simulate("default", duration_s=1.0, overrides={"controller.kind": "none",
                                                                   "estimator.kind": "still"})
    assert (still.metrics["tracking_estimation_rmse_phi_deg"] is None) == (
        not np.isin(still.trace["lock_state"], [TRACK, COAST, HELD, HELD_STILL]).any())


def test_a_beam_below_its_waists_diffraction_limit_is_named():
    """theta_min = lambda / (pi n w0): 520 nm, n = 1.342 (Quan & Fry, 35 PSU, 20 C), 0.5 mm:
    by hand 2.467e-4 rad = 0.01414 deg; M^2 = 0.001 / 0.01414 = 0.0707-0.0708."""
    n = 1.3419  # Quan & Fry at 520 nm, to 1e-4 (the check takes the full formula)
    by_hand = math.degrees(520e-9 / (math.pi * n * 0.0005))
    assert by_hand == pytest.approx(0.01414, abs=2e-5)
    checked = uwoc_mj.check({"duration_s": 1.0, "transmitter": {
        "beam": "gaussian", "divergence_deg": 0.001, "beam_waist_m": 0.0005}}, motion=False)
    [line] = [v for v in checked.verdict_lines() if "diffraction" in v]
    assert line.startswith("WARNING: transmitter.divergence_deg = 0.001 deg is below the "
                           "diffraction limit of a 0.0005 m waist at 520 nm in the water")
    assert "(n = 1.342): 0.0141 deg, beam quality M^2 = 0.0708 < 1" in line  # 0.001 / 0.01414
    assert "set transmitter.divergence_deg >= 0.0141 or transmitter.beam_waist_m >= 0.00707" in line
    # the shipped lasers (M^2 71 and 708) are not
    for name in ("duplex", "laser_narrow_fov"):
        assert not any("diffraction" in v for v in
                       uwoc_mj.check(name, motion=False).verdict_lines())


def test_an_unknown_kind_near_none_says_how_a_kind_of_ones_own_is_known():
    with pytest.raises(UserInputError) as caught:
        uwoc_mj.load_scenario({"estimator": {"kind": "zzz"}})
    assert "got 'zzz'; a kind of your own is known once its module is imported" in str(
        caught.value)
    assert "entry point in the group uwoc_mj.kinds" in str(caught.value)
    with pytest.raises(UserInputError) as near:  # a near name keeps its one hint
        uwoc_mj.load_scenario({"estimator": {"kind": "belef"}})
    assert "did you mean 'belief'" in str(near.value) and "your own" not in str(near.value)


def test_trackers_py_sets_its_keys_after_the_kind_and_refuses_the_ones_it_varies(
        load_benchmark, monkeypatch, capsys):
    module = load_benchmark("trackers")
    extra = (("estimator.innovation_gate", 5.0),)
    overrides = module._overrides("default", "target_motion", "lqr", extra)
    assert list(overrides) == ["estimator.kind", "controller.kind", "estimator.innovation_gate"]
    # the paper's key on target_motion: refused (exit 2), no longer dropped unsaid
    with pytest.raises(SystemExit) as stop:
        module.zoo.check_overrides("default", overrides, "trackers.py")
    assert stop.value.code == 2
    assert "estimator.innovation_gate: expected only with estimator.kind" in capsys.readouterr().err
    # on the paper's own runs it is set
    paper = uwoc_mj.load_scenario("default").with_(
        module._overrides("default", "paper", "lqr", extra))
    assert paper.estimator.innovation_gate == 5.0
    monkeypatch.setattr("sys.argv", ["trackers.py", "drift_none", "--seeds", "1", "--set",
                                     'estimator.kind="belief"'])
    with pytest.raises(SystemExit) as stop:
        module.main()
    assert stop.value.code == 2
    assert capsys.readouterr().err.startswith(
        "trackers.py: --set estimator.kind: the tool sets it in each run")


def test_the_v_d_panel_says_the_reference_its_volts_are_at():
    """fresh15's s14 (a quadrant link, physical chain) plotted V_d from 320 V down under a bare
    "V_d (V)" beside a +-10 V ADC: the trace's V_d is scaled to the reference transimpedance."""
    import matplotlib.pyplot as plt

    from uwoc_mj.outputs.plots import states_axes

    for name, label in (("quadrant", "V_d (V at the\nreference 1e+08 V/A)"),
                        ("default", "V_d (V)")):
        r = uwoc_mj.simulate(name, duration_s=0.5)
        trace = {key: r.trace[key] for key in r.trace}
        fig = states_axes(trace, r.scenario)
        assert label in [ax.get_ylabel() for ax in fig.axes]
        plt.close(fig)
