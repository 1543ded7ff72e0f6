"""A new user's own scenarios, written apart from the shipped ones: what `check`, `run` and
the summary say about them must agree with what the runs do."""

from __future__ import annotations

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.cli import main
from uwoc_mj.design.check import CLIFF_BAND_FRACTION_PER_PERIOD, check
from uwoc_mj.scenario import Scenario

#: The default LED 1 m from a bare photodiode behind the physical chain at a fixed
#: transimpedance of 1e8 V/A: 1 W on-state, coastal water, 0.77 m between the sites. By hand:
#: Lambertian order m = -ln 2 / ln cos 30 deg = 4.82, I(0) = (m + 1) / (2 pi) = 0.926 W/sr;
#: the S1223-01's 13 mm^2 at 0.77 m collects 2.0e-5 W, e^{-0.408 x 0.77} and the filter's
#: 0.9 leave 1.33e-5 W (-18.8 dBm), 0.356 A/W gives 4.7 uA and 474 V at 1e8 V/A: 47 times
#: the ADC's 10 V.
CLOSE_FIXED_GAIN = {"name": "close_fixed_gain", "duration_s": 2.0,
                    "transmitter": {"position_m": [1.0, 0.0, 2.0], "optical_power_w": 1.0},
                    "channel": {"model": "physical", "gain_control": "fixed",
                                "transimpedance_v_a": 1e8}}


def _scenario(table: dict, **overrides) -> Scenario:
    from uwoc_mj.scenario import from_dict

    return from_dict(table, "test").with_(overrides) if overrides else from_dict(table, "test")


def test_a_fixed_gain_that_clips_when_aligned_is_refused_as_the_run_shows():
    """A fixed transimpedance that clips every aligned sample (the data link down all run) is
    refused: the check names the clipping and a transimpedance that fits, and the runs on
    both sides of the boundary agree with it."""
    s = _scenario(CLOSE_FIXED_GAIN)
    result = check(s, motion=False)
    assert not result.feasible
    text = " ".join(result.verdict_lines())
    assert "clips the ADC: 474 V at the fixed transimpedance 1e+08 V/A" in text
    assert "channel.transimpedance_v_a to about 8.44e+05 V/A" in text
    m = uwoc_mj.simulate(s).metrics
    assert m["saturated_fraction"] == 1.0 and m["link_up_fraction"] == 0.0
    # 10 V / 474 V of 1e8 V/A is 2.11e6 V/A: just under it the link works and passes, just
    # over it clips and is refused.
    below = s.with_({"channel.transimpedance_v_a": 2.0e6})
    above = s.with_({"channel.transimpedance_v_a": 2.2e6})
    assert check(below, motion=False).feasible
    assert uwoc_mj.simulate(below).metrics["link_up_fraction"] == 1.0
    assert not check(above, motion=False).feasible
    assert uwoc_mj.simulate(above).metrics["saturated_fraction"] == 1.0


def test_a_quadrant_detector_clipping_at_a_fixed_gain_is_refused():
    s = _scenario(CLOSE_FIXED_GAIN, **{"receiver.optics": "quadrant", "estimator.kind": "quadrant",
                                       "channel.transimpedance_v_a": 3e6})
    assert "clips the ADC" in " ".join(check(s, motion=False).verdict_lines())
    assert uwoc_mj.simulate(s).metrics["saturated_fraction"] == 1.0


def test_light_beyond_the_automatic_gains_range_is_refused():
    """A 1 W, 0.5 deg laser into a lens at 0.77 m: even the automatic gain's lowest
    transimpedance (100 V/A) puts it past the ADC's range."""
    s = _scenario(CLOSE_FIXED_GAIN, **{"channel.gain_control": "auto", "receiver.optics": "lens",
                                       "transmitter.beam": "gaussian",
                                       "transmitter.divergence_deg": 0.5})
    text = " ".join(check(s, motion=False).verdict_lines())
    assert "even at the automatic gain's lowest transimpedance 100 V/A" in text
    assert "lower transmitter.optical_power_w" in text
    assert uwoc_mj.simulate(s).metrics["link_up_fraction"] == 0.0


def test_the_automatic_gain_that_fits_the_light_is_not_refused():
    s = _scenario(CLOSE_FIXED_GAIN, **{"channel.gain_control": "auto"})
    assert check(s, motion=False).feasible
    assert uwoc_mj.simulate(s).metrics["saturated_fraction"] == 0.0


@pytest.mark.parametrize("argv", [["check", "--no-motion"], ["run", "--duration-s", "0.2"]])
def test_a_study_files_grid_is_checked_by_check_and_run(tmp_path, capsys, argv):
    """`check` and `run` read a study file's scenario and check its [sweep] table; a grid key
    misspelt or a value out of range passed both (exit 0) and failed only at `sweep`."""
    for grid, expected in (('"link.lenght_m" = [3.0, 4.0]', "did you mean 'link.length_m'"),
                           ('"link.length_m" = [3.0, -4.0]', "link.length_m: expected a "
                            "value >= 0.5, got -4.0")):
        path = tmp_path / "study.toml"
        path.write_text(f'name = "study"\nduration_s = 1.0\n[sweep]\ngrid = {{ {grid} }}\n')
        out = ["--out", str(tmp_path / "r")] if argv[0] == "run" else []
        assert main([argv[0], str(path), *argv[1:], *out]) == 2
        err = capsys.readouterr().err
        assert str(path) in err and expected in err and "Traceback" not in err
        assert not (tmp_path / "r").exists()


def test_a_study_files_good_grid_still_checks_and_runs(tmp_path):
    """A grid whose keys need each other (a lens's focal length with the lens) passes: the
    grid is checked point by point, as the sweep applies it."""
    path = tmp_path / "study.toml"
    path.write_text('name = "study"\nduration_s = 1.0\n[sweep]\ncontrollers = ["pi"]\n'
                    'grid = { "receiver.optics" = ["lens"], '
                    '"receiver.focal_length_m" = [0.02, 0.03] }\n')
    assert main(["check", str(path), "--no-motion"]) in (0, 1)  # a verdict, not bad input
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 0


#: A green LED over 20 m of turbid harbour water (c = 2.17 /m: 186 dB of water): the paper's
#: loop never sees it; without a search its supervisor fits, finds nothing, and coasts.
HARBOUR_20M = {"name": "green_led_harbor_20m", "duration_s": 5.0,
               "water": {"preset": "turbid_harbor"},
               "transmitter": {"position_m": [20.0, 0.0, 2.0], "optical_power_w": 1.0,
                               "half_power_angle_deg": 15.0, "wavelength_nm": 530.0},
               "receiver": {"initial_pan_deg": 5.0},
               "channel": {"noise_model": "photodetector"}}


def test_a_link_never_seen_is_not_summarised_as_searching_throughout_or_as_diverged():
    """The summary said "never locked (searching or fitting throughout)" beside a WARNING that
    the supervisor "reported tracking for 62% of the run ... the estimate diverged
    unnoticed", of a run that never searched and never had a sample to track: it coasted,
    knowing it had no signal. It now says where the run went, with metrics.json's numbers."""
    from pathlib import Path

    from uwoc_mj import runner

    values = uwoc_mj.simulate(_scenario(HARBOUR_20M)).metrics
    assert values["in_view_fraction"] == 0.0 and values["time_to_lock_s"] is None
    assert values["searching_fraction"] == 0.0 and values["tracking_fraction"] > 0.5
    text = runner.summary(values, Path("out"))
    lock = next(line for line in text.splitlines() if line.startswith("  lock "))
    assert lock.endswith(f"never locked (fitting {100 * values['fitting_fraction']:.1f}%, "
                         f"coasting without signal {100 * values['tracking_fraction']:.1f}%)")
    assert "searching" not in lock
    assert "diverged unnoticed" not in text
    assert values["view_loss_count"] == 0 and ", never in view," in text  # none to lose


def test_a_lock_found_and_then_lost_unnoticed_is_still_warned_about():
    """The warning stays where the supervisor did track with signal: the same summary
    values with a lock time give it."""
    from pathlib import Path

    from uwoc_mj import runner

    values = uwoc_mj.simulate(_scenario(HARBOUR_20M)).metrics | {"time_to_lock_s": 0.5}
    assert "the estimate diverged unnoticed" in runner.summary(values, Path("out"))


ROV_SWAY = {"transmitter": {"vehicle": "bluerov2_heavy", "drift": {"kind": "sway"}}}


@pytest.mark.parametrize(("table", "key", "value", "default"), [
    ({}, "receiver.station_time_constant_s", 2.0, 0.5),
    ({"receiver": {"mount": "floating", "vehicle": "bluerov2_heavy"}},
     "receiver.station_time_constant_s", 2.0, 0.5),
    ({}, "transmitter.gimbal.backlash_deg", 0.0, 0.25),
    ({}, "link.beacon_power_w", 2.0, 0.5),
    ({}, "link.pointing", "beam", "beacon"),
    ({"channel": {"model": "physical", "gain_control": "fixed"}},
     "channel.agc_time_constant_s", 0.5, 0.001),
    ({}, "channel.coherence_time_s", 2.0, 0.5),
    ({"channel": {"noise_model": "photodetector", "ambient_w_m2": 1.0}},
     "channel.sunlight", 0.3, 1.0),
    ({"channel": {"noise_model": "photodetector", "background_power_w": 1e-7}},
     "receiver.filter.bandwidth_nm", 10.0, 40.0),
    ({"channel": {"noise_model": "photodetector", "ambient_w_m2": 1.0}},
     "water.diffuse_attenuation_per_m", 1.0, None),
    ({"estimator": {"kind": "target_motion", "search": False}},
     "estimator.search_after_s", 5.0, 2.0),
    # A BlueROV2's own pilot follows the sway and holds the attitude (tidy16, 24 Dec 2026:
    # these were accepted without a word, documented in docs/vehicles.md only)
    (ROV_SWAY, "transmitter.drift.stiffness_n_m", 100.0, 60.0),
    (ROV_SWAY, "transmitter.drift.damping_n_s_m", 10.0, 60.0),
    (ROV_SWAY, "transmitter.drift.max_thrust_n", 10.0, 40.0),
    (ROV_SWAY, "transmitter.drift.attitude_stiffness_n_m_rad", 10.0, 5.0),
    ({"transmitter": {"vehicle": "bluerov2_heavy", "drift": {"kind": "waves"}}},
     "transmitter.drift.attitude_damping_n_m_s_rad", 3.0, 2.0),
])
def test_a_setting_the_scenario_never_reads_is_warned_about(table, key, value, default):
    """Each of these settings changes nothing (the trace is the default's bit for bit); the
    check, whose verdicts head every run, names it as not read."""
    s = _scenario({"name": "unread", "duration_s": 1.0} | table).with_({key: value})
    lines = [line for line in check(s, motion=False).verdict_lines() if "is not read" in line]
    assert len(lines) == 1 and lines[0].startswith(f"WARNING: {key} = ")
    ran = uwoc_mj.simulate(s)._trace
    reference = uwoc_mj.simulate(s.with_({key: default}))._trace
    assert ran.rows == reference.rows == 10
    assert np.array_equal(ran.data, reference.data, equal_nan=True)
    assert not any("is not read" in line
                   for line in check(s.with_({key: default}), motion=False).verdict_lines())


def test_the_same_settings_where_they_are_read_get_no_warning():
    steered = _scenario({"name": "read", "duration_s": 1.0,
                         "transmitter": {"steering": "gimbal", "gimbal": {"backlash_deg": 0.0}},
                         "link": {"beacon_power_w": 2.0},
                         "receiver": {"mount": "floating", "station_time_constant_s": 2.0,
                                      "optics": "quadrant", "filter": {"bandwidth_nm": 10.0}},
                         "channel": {"model": "physical", "agc_time_constant_s": 0.5,
                                     "scintillation_index": 0.01, "coherence_time_s": 2.0,
                                     "sunlight": 0.3},
                         "water": {"diffuse_attenuation_per_m": 1.0},
                         "estimator": {"kind": "quadrant", "search_after_s": 5.0}})
    assert not any("is not read" in line
                   for line in check(steered, motion=False).verdict_lines())



@pytest.mark.parametrize("transmitter", [
    {"drift": {"kind": "sway", "stiffness_n_m": 100.0, "damping_n_s_m": 10.0,
               "max_thrust_n": 10.0, "attitude_stiffness_n_m_rad": 10.0}},
    {"vehicle": "bluerov2_heavy", "drift": {"kind": "random_walk", "max_thrust_n": 10.0}},
], ids=["the default hull's drift", "a random walk's force limit on a BlueROV2"])
def test_the_drifts_keys_where_the_hull_reads_them_get_no_warning(transmitter):
    s = _scenario({"name": "read", "duration_s": 1.0, "transmitter": transmitter})
    assert not any("is not read" in line for line in check(s, motion=False).verdict_lines())


#: The default LED carried along waypoints 1 m either side and 0.5 m up and down at 5 m, a
#: two-axis PID on the paper's tracker: its fixed beam swings off the receiver.
PATH_TWO_AXIS = {"name": "path_two_axis", "duration_s": 15.0,
                 "transmitter": {"drift": {"kind": "path", "speed_m_s": 0.3,
                                           "waypoints_m": [[5.0, 1.0, 2.5], [5.0, -1.0, 1.5]]}},
                 "receiver": {"axes": ["pan", "tilt"]}, "controller": {"kind": "pid"}}


def test_a_fixed_beam_off_the_margin_part_of_the_time_is_warned_about():
    """The motion turns the beam past the margin's angle 41 % of the time, under the half
    that makes it infeasible: the check said nothing at all and the run's data link was up
    18 % of the time. It now warns with the share, which the run's outage is at least; the
    path's distance (4.77-4.90 m) and the angle together spend the +0.20 dB margin 56 % of
    the time, which refuses the link (its run: up 15 %, tests/test_fresh_user5.py)."""
    s = _scenario(PATH_TWO_AXIS)
    result = check(s)
    warning = next(line for line in result.verdict_lines() if "fixed to the hull" in line)
    assert warning.startswith("WARNING:") and not result.feasible
    assert any(line.startswith("INFEASIBLE: the motion carries the link")
               for line in result.verdict_lines())
    share = float(warning.split("(where the margin is spent) ")[1].split("%")[0]) / 100
    assert 0.3 < share < 0.5
    assert f"{share:.0%} of the 15 s simulated: the data link is down at least" in warning
    assert uwoc_mj.simulate(s).metrics["link_up_fraction"] <= 1.0 - share


def test_check_takes_the_dict_that_simulate_takes():
    """``uwoc_mj.simulate`` takes a scenario as a dict in the TOML's shape; ``uwoc_mj.check``
    refused the same dict. A bad value in it names the key as the loader does."""
    from uwoc_mj.errors import UserInputError

    table = {"name": "mine", "transmitter": {"position_m": [6.0, 0.0, 2.0]}}
    assert uwoc_mj.check(table, motion=False).to_dict() == \
        uwoc_mj.check(_scenario(table), motion=False).to_dict()
    with pytest.raises(UserInputError, match="<dict>: water.preset: expected one of"):
        uwoc_mj.check({"water": {"preset": "mud"}}, motion=False)


def _box(**keys) -> dict:
    return {"name": "box", "duration_s": 10.0,
            "obstacles": [{"position_m": [2.5, 0.0, 2.0], "half_size_m": [0.3, 0.3, 0.3]} | keys]}


def test_a_box_that_comes_into_the_line_of_sight_and_stays_is_refused():
    """A box appearing at 1 s in the middle of the default link and staying: the check looked
    only at the start (clear) and called it feasible; the run is blocked 90 % of the time."""
    s = _scenario(_box(appear_s=1.0))
    text = " ".join(check(s, motion=False).verdict_lines())
    assert text.startswith("INFEASIBLE: obstacles[0] stands in the line of sight (at the "
                           "start geometry) 90% of the 10 s")
    assert uwoc_mj.simulate(s).metrics["down_blocked_fraction"] == pytest.approx(0.9)


def test_a_box_that_comes_late_and_stays_is_warned_about():
    s = _scenario(_box(appear_s=6.0))
    result = check(s, motion=False)
    assert result.feasible
    assert result.verdict_lines() == [
        "WARNING: obstacles[0] stands in the line of sight (at the start geometry) from 6 s "
        "to the end of the run (40% of it): nothing is in view after; move or shrink it, "
        "or set its disappear_s"]
    assert uwoc_mj.simulate(s).metrics["down_blocked_fraction"] == pytest.approx(0.4)


def test_a_box_that_crosses_the_line_of_sight_gets_no_verdict():
    """0.5 m/s across the link, in the way about a tenth of the run: the user's blockage."""
    s = _scenario(_box(position_m=[2.5, -1.0, 2.0], velocity_m_s=[0.0, 0.5, 0.0]))
    assert check(s, motion=False).verdict_lines() == []
    assert 0.0 < uwoc_mj.simulate(s).metrics["down_blocked_fraction"] < 0.2


#: The shipped quadrant link (a 5 deg laser, the quadrant detector and tracker on two axes)
#: with its 0.4 m sway twice as fast: a 6 s period, 4.4 deg/s of bearing (95th percentile).
FAST_QUADRANT = {"name": "fast_quadrant", "duration_s": 20.0,
                 "transmitter": {"beam": "gaussian", "divergence_deg": 5.0,
                                 "optical_power_w": 0.1,
                                 "drift": {"kind": "sway", "amplitude_m": [0.0, 0.4, 0.0],
                                           "period_s": 6.0}},
                 "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"]},
                 "channel": {"model": "physical"}, "estimator": {"kind": "quadrant"}}


def test_a_bearing_faster_than_the_quadrants_linear_range_a_period_is_warned_about():
    """The check said nothing (4.4 deg/s is under its 7.2 deg/s field-of-view rule) and the
    tracker lost the transmitter within 3 s, in view 17 % of the run: the line of sight moves
    0.44 deg a period, past the detector's 0.27 deg linear range, so most readings saturate.
    The step towards a saturated difference's sign (tracking/quadrant_recovery.py) now keeps
    it in view, the differences saturated much of the time. Each change the warning names
    gives a run in view throughout."""
    s = _scenario(FAST_QUADRANT)
    result = check(s)
    assert result.feasible
    warning = next(line for line in result.verdict_lines() if "linear range" in line)
    assert warning.startswith("WARNING: the line of sight moves 0.437 deg a control period")
    assert "beyond the quadrant detector's 0.268 deg linear range" in warning
    run = uwoc_mj.simulate(s)
    q = np.abs(run.trace["qpd_pan"][np.isfinite(run.trace["qpd_pan"])])
    assert run.metrics["in_view_fraction"] == 1.0 and np.mean(q >= 0.98) > 0.3
    for change in ({"controller.period_s": 0.05}, {"receiver.spot_diameter_m": 0.0006}):
        changed = s.with_(change)
        assert not any("linear range" in line for line in check(changed).verdict_lines())
        assert uwoc_mj.simulate(changed).metrics["in_view_fraction"] == 1.0


@pytest.mark.parametrize("name", ["quadrant", "duplex"])
def test_the_belief_tracker_on_a_quadrant_detector_is_not_refused_for_the_focused_spot(name):
    """The belief tracker reads a quadrant detector's differences when it has them (and does
    not scan): the check refused the shipped quadrant and duplex links with it for the focused
    spot's flat response, and both runs keep the transmitter in view throughout."""
    from uwoc_mj.resources import find_scenario
    from uwoc_mj.scenario import load

    s = load(find_scenario(name)).with_({"estimator.kind": "belief", "duration_s": 10.0})
    result = check(s, motion=False)
    assert result.feasible, result.verdict_lines()
    assert uwoc_mj.simulate(s).metrics["in_view_fraction"] == 1.0


def test_the_belief_tracker_on_a_focused_lens_is_judged_on_the_motion_not_the_spot_alone():
    """The belief reads the bearing where a focused lens's response falls: the spot alone
    refuses a scanning tracker, the belief only by how fast the line of sight crosses that
    band (tests/test_check.py measures the runs)."""
    s = _scenario({"name": "lens", "receiver": {"optics": "lens"},
                   "estimator": {"kind": "belief"}, "channel": {"model": "physical"}})
    assert "focused spot" not in " ".join(check(s, motion=False).verdict_lines())
    scan = s.with_({"estimator.kind": "circular_scan"})
    assert "focused spot" in " ".join(check(scan, motion=False).verdict_lines())
    judged = check(s.with_({"duration_s": 10.0}))
    step = judged.pointing["line of sight a period over that band (95th percentile)"]
    refused = any("band where it falls" in line for line in judged.verdict_lines())
    assert step > 0.0 and refused == (step > CLIFF_BAND_FRACTION_PER_PERIOD)


#: A 5 deg laser on a transmitter bobbing 0.5 m (or 1 m) up and down at 5 m, 20 s a period,
#: into the defocused lens (1.6 mm spot) on a gimbal that turns in pan only.
def _bobbing(height_m: float, axes: list[str]) -> Scenario:
    return _scenario({"name": "bobbing", "duration_s": 20.0,
                      "transmitter": {"beam": "gaussian", "divergence_deg": 5.0,
                                      "optical_power_w": 0.1,
                                      "drift": {"kind": "sway", "period_s": 20.0,
                                                "amplitude_m": [0.0, 0.1, height_m]}},
                      "receiver": {"optics": "lens", "spot_diameter_m": 0.0016, "axes": axes},
                      "channel": {"model": "physical"}, "estimator": {"kind": "circular_scan"}})


def test_a_tilt_the_pan_only_gimbal_never_corrects_is_judged():
    """The check said nothing of the tilt a pan-only gimbal leaves as it is: bobbing 0.5 m at
    5 m (6.0 deg) the run was out of view 54 % of the time. The lens's response reaches 0 at
    atan((1 mm + 0.8 mm) / 20 mm) = 5.14 deg by hand (the detector's radius plus the blur
    spot's, over the focal length), and the in-view level cuts it at 5.13 deg, beyond which
    the motion puts the light 34 % of the time: a warning, and the run out of view at least
    that long. Bobbing 1 m it is refused; with the tilt axis it is not judged."""
    s = _bobbing(0.5, ["pan"])
    result = check(s)
    assert result.pointing["the light in view out to, aligned sample over the in-view level "
                           "(deg)"] == pytest.approx(5.13, abs=0.005)
    warning = next(line for line in result.verdict_lines() if "does not control tilt" in line)
    assert warning.startswith("WARNING:") and "beyond 5.13 deg in tilt" in warning
    share = float(warning.split("sees the light no more, ")[1].split("%")[0]) / 100
    assert 0.3 < share < 0.4
    assert 1.0 - uwoc_mj.simulate(s).metrics["in_view_fraction"] >= share
    refused = check(_bobbing(1.0, ["pan"]))
    assert not refused.feasible
    assert any(line.startswith("INFEASIBLE: the gimbal does not control tilt")
               for line in refused.verdict_lines())
    assert not any("tilt" in line for line in check(_bobbing(0.5, ["pan", "tilt"])).verdict_lines())


def test_a_hull_that_spins_in_the_motion_is_warned_about_before_the_run():
    """A BlueROV2 Heavy on waypoints 2 m either side against a 0.6 m/s current at 6 m: its
    run's summary warned after 20 s that the hull rolled or pitched at up to 94 deg/s; the
    check's motion-only simulation sees the same spin and says so first."""
    s = _scenario({"name": "rov_current", "duration_s": 20.0,
                   "water": {"current_m_s": [0.0, 0.6, 0.0]},
                   "transmitter": {"position_m": [6.0, 0.0, 3.0], "vehicle": "bluerov2_heavy",
                                   "drift": {"kind": "path", "speed_m_s": 0.5,
                                             "waypoints_m": [[6.0, 2.0, 3.0],
                                                             [6.0, -2.0, 3.0]]}},
                   "receiver": {"position_m": [0.0, 0.0, 3.0], "axes": ["pan", "tilt"]},
                   "estimator": {"kind": "target_motion"}})
    warning = next(line for line in check(s).verdict_lines() if "free hull" in line)
    checked = float(warning.split("up to ")[1].split()[0])
    ran = uwoc_mj.simulate(s).metrics["max_hull_rate_deg_s"]
    assert checked > 60 and ran > 60 and checked == pytest.approx(ran, rel=0.2)
    assert not any("free hull" in line for line in check(
        s.with_({"water.current_m_s": [0.0, 0.05, 0.0]})).verdict_lines())


def test_the_library_reads_a_study_file_as_the_command_does(tmp_path):
    """`uwoc-mj run study.toml` runs a study file's scenario; `uwoc_mj.simulate`,
    `uwoc_mj.check` and the Gymnasium task refused the same file with "sweep: unknown key;
    did you mean 'seed'?". They run its scenario now, the same trace as the file without its
    [sweep]; the check also checks its grid as `uwoc-mj check` does."""
    import gymnasium as gym

    from uwoc_mj.errors import UserInputError

    scenario = 'name = "study"\nduration_s = 1.0\n[water]\npreset = "clear_ocean"\n'
    study, plain = tmp_path / "study.toml", tmp_path / "plain.toml"
    study.write_text(scenario + '[sweep]\ngrid = { "link.length_m" = [3.0, 6.0] }\n')
    plain.write_text(scenario)
    ran = uwoc_mj.simulate(str(study))
    assert np.array_equal(ran._trace.data, uwoc_mj.simulate(str(plain))._trace.data,
                          equal_nan=True)
    assert uwoc_mj.check(str(study), motion=False).to_dict() == \
        uwoc_mj.check(str(plain), motion=False).to_dict()
    gym.make("uwoc_mj/Align-v1", scenario=str(study)).close()
    study.write_text(scenario + '[sweep]\ngrid = { "link.lenght_m" = [3.0] }\n')
    with pytest.raises(UserInputError, match="did you mean 'link.length_m'"):
        uwoc_mj.check(str(study), motion=False)


def test_a_bit_rate_beyond_what_the_receiver_can_run_is_refused():
    """100 Mb/s of OOK into the bare photodiode at 2 m (its 796 kHz RC bandwidth: at most
    1.59 Mb/s, Nyquist): the check passed it, and the run reported the data link "up 100 % at
    100 Mb/s" beside a throughput of 1.59 Mb/s. The check now names the fastest rate."""
    s = _scenario({"name": "fast_bits", "duration_s": 1.0,
                   "transmitter": {"position_m": [2.0, 0.0, 2.0]},
                   "channel": {"bit_rate_bps": 1e8, "sunlight": 0.0}})
    text = " ".join(check(s, motion=False).verdict_lines())
    assert ("channel.bit_rate_bps = 1e+08 b/s is beyond the fastest rate the link can run, "
            "1.592e+06 b/s (twice the receiver's 7.958e+05 Hz bandwidth (Nyquist))") in text
    assert "lower channel.bit_rate_bps to at most 1.592e+06" in text
    assert uwoc_mj.simulate(s).metrics["throughput_bps"] == pytest.approx(1.5915e6, rel=1e-3)
    assert check(s.with_({"channel.bit_rate_bps": 1.5e6}), motion=False).feasible


def test_a_light_never_in_view_gets_one_verdict_not_a_tilt_one_too():
    """A fixed 5 deg laser aimed 20 deg away: the pointing sample is far below the in-view
    level, said once; the tilt verdict read an edge of 0 deg from it and added a second,
    wrong, refusal ("beyond 0.00 deg in tilt ... 100 %")."""
    s = _scenario({"name": "aim_off", "duration_s": 5.0,
                   "transmitter": {"beam": "gaussian", "divergence_deg": 5.0,
                                   "optical_power_w": 0.1, "aim_offset_deg": 20.0},
                   "channel": {"model": "physical"}})
    lines = check(s).verdict_lines()
    assert any("below the in-view level" in line for line in lines)
    assert not any("tilt" in line for line in lines)


def test_a_thousand_obstacles_are_judged_at_a_runs_head_and_named_briefly(monkeypatch):
    """The check heads every run: a thousand small still boxes appearing at 1 s (16 of them
    in the line of sight) are each tested against the line of sight once, not at each of
    the run's 600 periods, and the verdict names five of them and counts the rest."""
    from uwoc_mj.design import check as check_module

    tested = []
    slab = check_module._segment_hits_boxes

    def counted(a, b, centres, half):
        tested.append(centres.shape[0])
        return slab(a, b, centres, half)

    monkeypatch.setattr(check_module, "_segment_hits_boxes", counted)
    rng = np.random.default_rng(0)
    xs, ys = rng.uniform(1, 4, 1000), rng.uniform(-3, 3, 1000)
    boxes = [{"position_m": [float(x), float(y), 2.0], "half_size_m": [0.05, 0.05, 0.05],
              "appear_s": 1.0} for x, y in zip(xs, ys, strict=True)]
    s = _scenario({"name": "many", "obstacles": boxes})
    lines = check(s, motion=False).verdict_lines()
    assert len(tested) == 1000 and set(tested) == {1}
    assert lines[0].startswith("INFEASIBLE: obstacles[2], obstacles[33], obstacles[51], "
                               "obstacles[117], obstacles[215] and 11 more stand in the line")
