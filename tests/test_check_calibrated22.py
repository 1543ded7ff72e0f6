"""The design check calibrated (check22, 25 Dec 2026; docs/design.md, "The check
calibrated"): each verdict it changed, on the link that showed the fault, with the key the
user should change."""

import math

import numpy as np
import pytest
from test_check import ZOO_030

import uwoc_mj
from uwoc_mj.design.check import check, servo_error_deg
from uwoc_mj.resources import find_scenario
from uwoc_mj.scenario import STILL_GIMBAL, Gimbal, load
from uwoc_mj.sim.gimbal import Servo


@pytest.mark.parametrize("backlash_deg", [0.25, 1.0])
@pytest.mark.parametrize(("amplitude", "noise"), [(0.6, 0.2), (0.1, 0.03), (0.02, 0.01),
                                                  (0.3, 0.0)])
def test_a_compensated_servo_turns_each_period_within_a_unit_of_the_travel_wanted(
        backlash_deg, amplitude, noise):
    """The bound the check gives a compensating servo, found by driving sim/gimbal.py's
    servo: a wanted output travel a period (a sway with reversals and noise, deg a period,
    within the rate limit) sent through the take-up and the error feedback, the output
    turned by the play operator. Each period's output travel is within one velocity unit's
    travel (0.137 deg at 0.1 s) of the travel wanted, whatever the backlash; without the
    take-up the travel the backlash eats shows (1 deg: 0.746 deg on the first drive). The
    loop re-aims each period on the encoder's reading, so a period's error is the servo's
    (check22)."""
    g = Gimbal(backlash_deg=backlash_deg)
    period = 0.1
    k = np.arange(3000)
    wanted = (amplitude * np.sin(2 * np.pi * k / 37.0)
              + noise * np.random.default_rng(7).standard_normal(k.size))  # deg a period
    worst = {}
    for compensate in (True, False):
        servo = Servo(g, period, 4.8, compensate=compensate)
        errors = []
        for w in wanted:
            rate = (servo.compensated(0, w)[0] if compensate
                    else servo.units(w) * servo.unit_rad_s)
            errors.append(abs(math.degrees(servo.output_rate(0, rate) * period) - w))
        worst[compensate] = max(errors)
    assert worst[True] <= servo.unit_deg + 1e-12
    if backlash_deg == 1.0 and amplitude >= 0.3:
        assert worst[False] > 1.8 * servo.unit_deg  # the dead band eaten on reversals
    count = 360.0 / g.encoder_counts_per_rev
    default = load(find_scenario("default"))
    belief = default.with_({"estimator.kind": "belief"}).estimator
    assert servo_error_deg(g, period, belief) == pytest.approx(count + servo.unit_deg)
    assert servo_error_deg(g, period, default.estimator) == pytest.approx(
        backlash_deg + count + servo.unit_deg)


def test_the_belief_s_compensated_backlash_is_not_counted_in_the_servo_bound(load_benchmark):
    """The zoo's tune case 30 (a quadrant receiver, 1.1 deg half field of view) with 1 deg of
    backlash (``zoo.py --stress backlash``) under the belief, whose servo takes it up: the
    check refused it ("at the error the servos allow ... none of the light reaches the
    detector", the backlash counted whole) while its run was in view all 60 s (stress20). The
    bound is now the encoder count and a velocity unit (0.225 deg): no refusal, and the run
    holds. With compensation off, refused as before (tests/test_check.py)."""
    zoo = load_benchmark("zoo")
    table = {**ZOO_030, "estimator": {"kind": "belief"}}
    table = zoo.apply_sets(table, zoo.stress_sets(table, ["backlash"]))
    result = check(table)
    assert not [line for line in result.verdict_lines() if "the servos allow" in line]
    assert result.feasible, result.verdict_lines()
    bound = result.pointing["receiver.gimbal: servo pointing error bound (deg)"]
    assert bound == pytest.approx(360 / 4096 + 0.229 * 360 / 60 * 0.1, rel=1e-3)  # 0.229 rpm
    run = uwoc_mj.simulate(table)
    assert run.metrics["in_view_fraction"] >= 0.9


def test_a_belief_held_still_keeps_its_circle_within_a_small_margin_and_is_warned_not_refused():
    """fresh14's s03b (+0.05 dB aligned; tests/test_check.py): the belief's 10 deg first-light
    turn loses 0.066 dB at 6 of its 8 samples, so the check refused it; but while the gimbal
    holds the belief keeps its circle within the margin less its reading error (margin21),
    and the calm run is up 89.3 % of its 30 s (seed 0). With the motion known to leave the
    line of sight within the servo's error bound it is a warning naming the first-light
    turn and the power; swayed 0.1 m the belief follows the sway, its circle the first
    turn's again, up 62 %: refused as before."""
    from test_check import S03B, _with

    calm = check(S03B)
    [line] = [v for v in calm.verdict_lines() if "the tracker's scan" in v]
    assert line.startswith("WARNING:") and "first-light turn (0.8 s)" in line
    assert "raise transmitter.optical_power_w from 1 W to >= 1.02 W" in line
    assert calm.feasible
    swayed = _with(S03B, transmitter={"drift": {"kind": "sway", "amplitude_m": [0.0, 0.1, 0.0],
                                                "period_s": 10.0}})
    result = check(swayed)
    [line] = [v for v in result.verdict_lines() if "the tracker's scan" in v]
    assert line.startswith("INFEASIBLE:") and "first light" not in line
    assert uwoc_mj.simulate(S03B).metrics["link_up_fraction"] > 0.85
    assert uwoc_mj.simulate(swayed).metrics["link_up_fraction"] < 0.7


def test_a_probe_that_takes_the_paper_chains_sample_under_the_in_view_level_is_warned_of():
    """fresh17's s04 (a 0.1 W 1 deg green laser 15 m off on a random walk into a 1.9 deg
    lens, the paper's chain, circular_scan, 40 s) passed without a word, and every tracker
    kind was less in view than the still gimbal: the lumped gain leaves the strong laser's
    pointing sample a few dB over the in-view level, and the walk to 17 m brings it near the
    level, where the circle's far samples fall under it. Now a warning naming the
    share and the chain; on the physical chain (the key it names) every run is in view."""
    path = "benchmarks/unseen/fresh17_s04_green_laser_lens_15m.toml"
    result = check(path)
    [line] = [v for v in result.verdict_lines() if "the tracker's probe" in v]
    assert line.startswith("WARNING:") and "circular_scan: up to 0.955 deg" in line
    assert 'set channel.model = "physical"' in line and "channel.gain_v_m2" in line
    scenario = load(path)
    still = uwoc_mj.simulate(scenario.with_(STILL_GIMBAL)).metrics["in_view_fraction"]
    scan = uwoc_mj.simulate(scenario).metrics["in_view_fraction"]
    physical = scenario.with_({"channel.model": "physical"})
    assert scan < still  # 0.910 against 0.940 (seed 0)
    assert uwoc_mj.simulate(physical).metrics["in_view_fraction"] > 0.99
    assert not [v for v in check(physical).verdict_lines() if "the tracker's probe" in v]


def test_a_scanning_tracker_on_a_flat_top_it_may_wander_off_is_told_so_with_the_spot_to_set():
    """fresh18's s12 at 20 m (a 0.5 deg laser into the lens and the APD, flat over 0.81 of
    the 1.43 deg half field of view, a 5 cm sway): circular_scan drove the pan from 0.5 to
    4.3 deg off at 8.1 s and lost the light (in view 0.883, seeds 0-3 alike), the still
    gimbal 1.000, and the check's warning said only that the tracker cannot centre it. The
    warning stays a warning (the band holds at 10 and 30 m) and now says a scanning tracker
    wandered off there, naming the spot that gives the response a slope."""
    s = load("benchmarks/unseen/fresh18_s12_laser_apd_clear_20m.toml").with_(
        {"estimator.kind": "circular_scan"})
    result = check(s)
    [line] = [v for v in result.verdict_lines() if "focused spot" in v]
    assert line.startswith("WARNING:") and "wandered off where a still gimbal held" in line
    assert "circular_scan needs receiver.spot_diameter_m >= " in line
    scan = uwoc_mj.simulate(s).metrics["in_view_fraction"]
    still = uwoc_mj.simulate(s.with_(STILL_GIMBAL)).metrics["in_view_fraction"]
    assert scan < 0.9 < still


def test_a_first_light_turn_the_motion_outruns_after_a_search_is_warned_of(load_benchmark):
    """The zoo's seed 2027 case 174 (a quadrant receiver, 2.41 deg half field of view,
    started 8.9 deg off, a 0.3 m sway at 3.9 m): passed with only the start's warning (out of
    view 4-7 % of the run) while its run was in view 0.777: the search found the light at
    4.7 s and the belief's first-light turn (8 periods, the gimbal still) lost it at 5.3 s,
    the line of sight moving 3.05 deg/s (2.44 deg over the turn). Now a warning naming the
    control period that keeps the turn within the half field of view; at that period the run
    is in view more (0.861)."""
    zoo = load_benchmark("zoo")
    [case] = [c for c in zoo.draw_zoo(175, 2027) if c["info"]["index"] == 174]
    table = {**case["table"], "estimator": {"kind": "belief"}}
    [line] = [v for v in check(table).verdict_lines() if "first-light turn (8 periods" in v]
    assert line.startswith("WARNING:") and "shorten controller.period_s to <= 0.098 s" in line
    base = zoo.run_case({**case, "table": table})["in_view"]
    named = zoo.run_case({**case, "table": {**table, "controller": {
        **table.get("controller", {}), "period_s": 0.098}}})["in_view"]
    assert base < 0.8 < named
