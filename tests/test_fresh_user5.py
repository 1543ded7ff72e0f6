"""A fifth new user's own scenarios (a random walk and waves at the budget's edge): the
check's budget must follow the link where the motion carries it, not only the start."""

from __future__ import annotations

import pytest

import uwoc_mj
from uwoc_mj.design.check import check
from uwoc_mj.scenario import Scenario, from_dict

#: The default LED into the bare photodiode at 4.77 m, 8 m down in daylight: +0.19 dB of
#: margin at the start (range 4.83 m aligned). A 0.2 N random walk carries the hull out to
#: 8.6 m in 60 s (seed 0): beyond the range 97 % of the run, its data link down 98 %
#: (below the SNR), the belief tracker in view 99.7 %.
RANDOM_WALK_EDGE = {
    "name": "random_walk_edge", "duration_s": 60.0,
    "transmitter": {"drift": {"kind": "random_walk", "sigma_n": 0.2}},
    "receiver": {"initial_pan_deg": 12.0},
    "estimator": {"kind": "belief"},
}

#: A BlueROV2 Heavy in 1 m waves carrying the default LED 4.70-4.78 m from the bare
#: photodiode (+0.45 dB at the start): the distance and the beam's angle together spend the
#: margin 10 % of the time (each alone never does: the range is 4.83 m, the angle's limit
#: 11.8 deg against at most 10.4); its 60 s run (paper tracker, seed 0) down 18 %.
WAVES_EDGE = {
    "name": "waves_edge", "duration_s": 60.0,
    "transmitter": {"vehicle": "bluerov2_heavy",
                    "drift": {"kind": "waves", "height_m": 1.0, "wave_period_s": 9.0}},
    "receiver": {"initial_pan_deg": 5.0},
}


def _scenario(table: dict, **overrides) -> Scenario:
    s = from_dict(table, "test")
    return s.with_(overrides) if overrides else s


def _budget_lines(result) -> list[str]:
    return [line for line in result.verdict_lines() if "budget does not close" in line]


def test_a_random_walk_beyond_the_range_is_refused_as_its_run_fails():
    """The start's margin closes; the walk's distance does not: refused, naming the
    distance and the keys, and the run's data link is down most of the time."""
    s = _scenario(RANDOM_WALK_EDGE)
    result = check(s)
    (line,) = _budget_lines(result)
    assert not result.feasible
    assert line.startswith("INFEASIBLE: the motion carries the link")
    assert "4.77-8.61 m" in line and "97%" in line
    assert "transmitter.optical_power_w" in line
    assert result.pointing["budget along the motion: time it does not close"] == "97%"
    run = uwoc_mj.simulate(s)
    assert run.metrics["link_up_fraction"] < 0.05


def test_waves_at_the_budget_edge_warn_of_the_share_their_run_is_down():
    """Distance and angle together: a warning of 10 %, a lower bound on the run's 18 %."""
    s = _scenario(WAVES_EDGE)
    result = check(s)
    (line,) = _budget_lines(result)
    assert result.feasible
    assert line.startswith("WARNING: ") and "10%" in line
    assert "widen transmitter.half_power_angle_deg" in line
    down = 1.0 - uwoc_mj.simulate(s).metrics["link_up_fraction"]
    assert down >= 0.10


def test_a_link_the_motion_keeps_in_budget_gets_no_such_verdict():
    """The shipped default (20 m down, +27 dB): the budget closes along all its motion."""
    result = check("default")
    assert _budget_lines(result) == []
    assert result.pointing["budget along the motion: time it does not close"] == "0%"


@pytest.mark.parametrize("name", ["drift_none", "drift_current", "drift_random_walk"])
def test_shipped_links_the_motion_carries_out_of_budget_are_refused_as_their_runs_fail(name):
    """drift_none (a 0.05 m/s current carrying the free hull, 60 s), drift_current (0.02
    m/s varying by 0.04, 80 s) and drift_random_walk (80 s): +0.19 dB at the start, the
    budget along each whole run's motion fails 56 %, 66 % and 97 % of the time; their runs
    (seed 0) are down below the SNR 58.5 %, 67.6 % and 97.6 %."""
    result = check(name)
    (line,) = _budget_lines(result)
    assert not result.feasible and line.startswith("INFEASIBLE: the motion carries the link")
    share = float(line.split("%")[0].rsplit(" ", 1)[1]) / 100.0
    metrics = uwoc_mj.simulate(name).metrics
    assert metrics["down_below_snr_fraction"] >= share - 0.01


#: A quadrant link started 10 deg off, outside its 2.86 deg half field of view: the shipped
#: quadrant tracker searches. With --controller none alone (the "open loop" the README names)
#: its search still turned the gimbal at up to 29 deg/s and found the transmitter, in view
#: 92.5 % of 60 s: no still gimbal to judge the tracker against.
OUTSIDE_QUADRANT = """name = "outside_quadrant"
duration_s = 5.0
[transmitter]
beam = "gaussian"
optical_power_w = 0.1
[receiver]
optics = "quadrant"
axes = ["pan", "tilt"]
initial_pan_deg = -10.0
[channel]
model = "physical"
[estimator]
kind = "quadrant"
"""


def test_run_still_holds_the_gimbal_the_search_would_turn(tmp_path):
    """``run --still``: controller none, no scan, no search (STILL_GIMBAL), written to the
    resolved scenario; the gimbal never turns and the transmitter outside the view is never
    seen; on a tracker that scans (the belief's circle) the scan stage stays at rest."""
    import csv
    import math

    from uwoc_mj.cli import main
    from uwoc_mj.scenario import load

    path = tmp_path / "outside.toml"
    path.write_text(OUTSIDE_QUADRANT)
    out = tmp_path / "still"
    assert main(["run", str(path), "--still", "--out", str(out)]) == 0
    resolved = load(out / "scenario.toml")
    assert resolved.controller.kind == "none" and resolved.estimator.search is False
    assert resolved.estimator.kind == "still"
    with open(out / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert all(abs(float(r["gimbal_rate_rad_s"])) < 1e-12 for r in rows)
    assert all(abs(math.degrees(float(r["phi_rad"])) + 10.1) < 0.05 for r in rows)
    assert not any(float(r["in_view"]) for r in rows)
    scanning = tmp_path / "belief_lens_still"
    assert main(["run", "belief_lens", "--still", "--duration-s", "1", "--out",
                 str(scanning)]) == 0
    with open(scanning / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert all(abs(float(r["psi_rad"])) < 1e-12 and abs(float(r["psi_tilt_rad"])) < 1e-12
               for r in rows)


def test_run_still_with_another_controller_is_refused(tmp_path, capsys):
    from uwoc_mj.cli import main

    out = tmp_path / "r"
    assert main(["run", "default", "--still", "--controller", "lqr", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--still" in err and "--controller lqr" in err and "Traceback" not in err
    assert not out.exists()
    assert main(["run", "default", "--still", "--estimator", "belief", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--still" in err and "--estimator belief" in err and "Traceback" not in err
    assert not out.exists()


def test_a_key_given_twice_names_its_line(tmp_path, capsys):
    """tomllib says only "Cannot overwrite a value (at line 3, column 9)": the message now
    quotes the line, which names the key, and says it is given twice."""
    from uwoc_mj.cli import main

    path = tmp_path / "twice.toml"
    path.write_text('name = "twice"\nseed = 1\nseed = 2\n')
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "line 3" in err and "'seed = 2'" in err
    assert "given twice" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()


def test_a_transmittance_that_leaves_no_power_is_refused_naming_the_key(tmp_path, capsys):
    """optics_transmittance is in (0, 1], so 5e-324 passed the range; times 0.2 W it is 0 W
    and the beam's constructor raised a ValueError (a traceback; found by tests/test_fuzz.py).
    The launched power must be at least the 1 nW an optical power may be."""
    from uwoc_mj.cli import main

    path = tmp_path / "dim.toml"
    path.write_text("duration_s = 0.5\n[transmitter]\noptics_transmittance = 5e-324\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: transmitter.optics_transmittance: expected the power" in err
    assert "at least 1e-09 W" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()
    path.write_text("duration_s = 0.5\n[transmitter]\noptical_power_w = 2e-9\n"
                    "optics_transmittance = 0.6\n")
    assert main(["run", str(path), "--out", str(tmp_path / "ok")]) == 0


def test_the_still_gimbal_does_not_search_where_the_scenario_asks_the_papers_search():
    """A scenario on the paper's tracker with its search and scan on: STILL_GIMBAL puts it on
    the still kind, whose search is off and which has no scan to keep; on a scenario already
    on the still kind it changes nothing."""
    from uwoc_mj.scenario import STILL_GIMBAL, with_dotted

    s = from_dict({"estimator": {"kind": "paper", "search": True, "scan_deg": [1.0, -1.0]}},
                  "test")
    still = with_dotted(s, STILL_GIMBAL, "test")
    assert still.estimator.kind == "still" and not hasattr(still.estimator, "scan_deg")
    assert still.estimator.search is False
    assert with_dotted(still, STILL_GIMBAL, "test") == still
