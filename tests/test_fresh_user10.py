"""A tenth new user's round (scenarios of their own, then misuse): what it found wrong.

A transmitter carried off by a current (0.08 m/s across a 6 m link, target_motion) left the
receiver's gimbal searching in circles for minutes. ``phi`` in the trace is wrapped to
+-180 deg but ``phi_hat`` is not (the search turns it by whole turns), and metrics.json took
both differences raw: 600 s gave ``estimation_rmse_phi_deg`` 4502 deg (5000 s: 44511) and
``rmse_phi_rate_deg_s`` 479 deg/s for a gimbal turning at 69 deg/s (each wrap of phi read as
a jump of 360 deg in one period). The phase portrait and the Rerun recording drew the same
jumps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import run

from uwoc_mj.outputs import metrics
from uwoc_mj.outputs.metrics import angle_difference_deg
from uwoc_mj.sim.trace import COLUMN


def test_an_angle_difference_is_taken_the_short_way_round():
    a = np.array([179.0, -179.0, 0.25, 725.0, -540.0, 180.0, 0.1234567])
    b = np.array([-179.0, 179.0, -0.5, 0.0, 0.0, -180.0, -0.7654321])
    got = angle_difference_deg(a, b)
    want = np.array([-2.0, 2.0, 0.75, 5.0, -180.0, 0.0, 0.1234567 + 0.7654321])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.all((got >= -180.0) & (got < 180.0))
    # exactly a - b, to the bit, wherever that is already within +-180 deg
    near = np.abs(a - b) <= 180.0
    assert np.array_equal(got[near], (a - b)[near])


def _wrapped_run():
    """A short run whose trace is then given a gimbal turning whole turns at 60 deg/s, the
    estimate unwrapped and 1 deg behind the truth (as a search in circles leaves them)."""
    _, r = run(duration_s=3.0)
    trace = r.trace
    n = trace.rows
    period = r.scenario.controller.period_s
    unwrapped = np.radians(60.0) * period * np.arange(n) * 3.0  # 180 deg/s: wraps every 2 s
    truth = np.angle(np.exp(1j * unwrapped))                     # wrapped to (-pi, pi]
    trace.data[:n, COLUMN["phi_rad"]] = truth
    trace.data[:n, COLUMN["phi_hat_rad"]] = unwrapped - np.radians(1.0)
    return r, trace, np.degrees(unwrapped)


def test_metrics_of_a_gimbal_turning_whole_turns_are_the_short_way_round():
    r, trace, unwrapped_deg = _wrapped_run()
    assert np.ptp(np.degrees(trace.column("phi_rad"))) > 300.0  # it did wrap
    m = metrics.compute(trace, r.scenario, 1.0, 3.0)
    # the estimate is 1 deg behind everywhere: whole turns between it and phi do not count
    assert math.isclose(m["estimation_rmse_phi_deg"], 1.0, rel_tol=1e-9)
    # the true rate is 180 deg/s at every step: a wrap of phi is not a jump of -3600 deg/s
    assert math.isclose(m["rmse_phi_rate_deg_s"], 180.0, rel_tol=1e-9)


def test_a_run_that_never_wraps_keeps_its_metrics_to_the_bit():
    """The short way round changes nothing where there is no wrap (every shipped scenario)."""
    _, r = run(duration_s=3.0)
    trace = r.trace
    m = metrics.compute(trace, r.scenario, 1.0, 3.0)
    phi = np.degrees(trace.column("phi_rad"))
    phi_hat = np.degrees(trace.column("phi_hat_rad"))
    assert m["estimation_rmse_phi_deg"] == float(np.sqrt(np.mean(np.square(phi_hat - phi))))
    rate = np.diff(phi) / r.scenario.controller.period_s
    assert m["rmse_phi_rate_deg_s"] == float(np.sqrt(np.mean(np.square(rate))))


#: A docking approach: a 5 deg laser carried 15 m -> 3 m onto a quadrant receiver, ending
#: 0.3 m to the side; the transmitter's hull holds its attitude, so its fixed beam ends 6 deg
#: off the receiver, where the margin at 3 m is still tens of dB.
DOCKING = {"name": "docking", "duration_s": 30.0,
           "transmitter": {"position_m": [15.0, 0.0, 2.0], "beam": "gaussian",
                           "divergence_deg": 5.0,
                           "drift": {"kind": "path", "waypoints_m": [[3.0, 0.3, 2.0]],
                                     "speed_m_s": 0.5, "loop": False}},
           "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"]},
           "channel": {"model": "physical"}, "estimator": {"kind": "quadrant"}}


def test_a_fixed_beam_on_an_approach_is_judged_at_each_distance():
    """The check judged the fixed beam's angle against the margin at the start's 14.8 m
    (3.5 deg) and warned that the data link would be down at least 29 % of the time as the
    approach turned it past that; the margin grows as the link shortens, and the run's data
    link was up all the time. The angle counts only where the budget at that period's own
    distance does not close."""
    import uwoc_mj
    from uwoc_mj.design.check import check
    from uwoc_mj.scenario import from_dict

    s = from_dict(DOCKING, "<test>")
    result = check(s)
    assert not any("fixed to the hull" in line for line in result.verdict_lines())
    assert result.pointing["fixed beam: time the hull turns it past the margin"] == "0%"
    assert result.feasible
    # the angle does pass the start's limit, yet the link holds
    limit = result.pointing["beam error that spends the aligned margin (deg)"]
    run = uwoc_mj.simulate(s)
    assert np.mean(np.degrees(run.trace["theta_rad"]) > limit) > 0.2
    assert run.metrics["link_up_fraction"] == 1.0


def test_plots_of_a_one_period_run_are_refused_before_it_runs(tmp_path, capsys):
    """``uwoc-mj run --duration-s 0.1 --plots`` ran the one control period, wrote a complete
    run folder (metrics.json "complete": true) and only then failed with exit 2, "trace.csv:
    expected at least two control steps to plot": bad input, yet a folder made that claims
    a run whose plots were asked for and are missing."""
    from uwoc_mj.cli import main

    out = tmp_path / "one"
    assert main(["run", "default", "--duration-s", "0.1", "--plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "default (with command-line flags): --plots: expected a run of at least two " \
           "control periods to plot (duration_s >= 0.2 s at controller.period_s = 0.1 s), " \
           "got duration_s = 0.1 s (1 period)" in err
    assert "Traceback" not in err and not out.exists()
    # two periods plot
    assert main(["run", "default", "--duration-s", "0.2", "--plots", "--out", str(out)]) == 0
    assert (out / "plots" / "states.png").is_file()


def test_an_output_that_fails_otherwise_leaves_no_complete_metrics(tmp_path, monkeypatch):
    """Only a failed write (the disk full) removed metrics.json; any other failure of the
    plots, the video or the recording (here the plots' own error) left metrics.json saying
    "complete": true beside the missing output the run was asked for."""
    from uwoc_mj.outputs import plots
    from uwoc_mj.runner import Sinks, run_scenario
    from uwoc_mj.scenario import from_dict

    def broken(run_dir):
        raise RuntimeError("a plotting bug")

    monkeypatch.setattr(plots, "plot_run", broken)
    out = tmp_path / "r"
    out.mkdir()
    s = from_dict({"duration_s": 0.5}, "<test>")
    with pytest.raises(RuntimeError, match="a plotting bug"):
        run_scenario(s, out, None, Sinks(plots=True))
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml", "trace.csv"]


def test_render_says_when_the_window_runs_past_the_run(tmp_path, capsys):
    """``render DIR --from-s 25 --to-s 40`` of a 30 s run rendered 25-30 s and said only "151
    frames"; a window wholly past the end is refused, one partly past it was cut silently."""
    from uwoc_mj.cli import main

    run_dir = tmp_path / "r"
    assert main(["run", "still_water", "--duration-s", "1", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    args = ["render", str(run_dir), "--from-s", "0.5", "--size", "32x18", "--fps", "10"]
    assert main([*args, "--to-s", "3", "--out", str(tmp_path / "a.mp4")]) == 0
    assert "--to-s 3 is past the run's last frame at 1.00 s: the video ends there" in \
        capsys.readouterr().out
    assert main([*args, "--to-s", "1", "--out", str(tmp_path / "b.mp4")]) == 0
    assert "past the run's last frame" not in capsys.readouterr().out


def test_the_lock_line_says_how_long_the_gimbal_was_held():
    """The paper's loop under turbulence (sigma_I^2 = 0.4) and bubbles, started 8 deg off:
    its first-light fit turned the gimbal the wrong way, to 20 deg, and the gate then refused
    the controllers' moves for 82.5 % of the run (``held_fraction``), the gimbal kept 23 deg
    off; the summary said only "tracking from 1.9 s, lost 0 times"."""
    from uwoc_mj.runner import _lock_text

    values = {"time_to_lock_s": 1.9, "lock_losses": 0, "divergences": 0,
              "coasting_fraction": 0.0, "held_fraction": 0.825, "final_lock_state": "held"}
    assert _lock_text(values) == ("tracking from 1.9 s, lost 0 times; held (the controllers' "
                                  "moves refused) 82.5% of the run")
    assert _lock_text(values | {"held_fraction": 0.45}) == "tracking from 1.9 s, lost 0 times"
