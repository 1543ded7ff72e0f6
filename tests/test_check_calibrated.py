"""The backlash and focused-spot rules of the design check, set from runs that bracket their
boundaries (docs/design.md): a new user's steered 1 deg laser with 0.5 deg of backlash, once
refused while its runs were up all the time, and circular_scan on a focused 0.2 mm spot, once
only warned of while its run lost the transmitter."""

from __future__ import annotations

import math

import pytest

import uwoc_mj
from uwoc_mj.design.check import (
    BACKLASH_MARGIN_FRACTION,
    FLAT_TOP_HELD_FRACTION,
    check,
)
from uwoc_mj.scenario import Scenario, from_dict

#: A steered 1 deg laser 10 m away in clear ocean, its hull swaying 0.2 m, into the lens; both
#: gimbals with 0.5 deg of backlash; circular_scan at both ends, one way.
STEERED_LASER = {
    "name": "steered_laser", "duration_s": 20.0,
    "water": {"preset": "clear_ocean"},
    "transmitter": {"position_m": [10.0, 0.0, 2.0], "beam": "gaussian", "divergence_deg": 1.0,
                    "optical_power_w": 0.05, "wavelength_nm": 470.0, "steering": "gimbal",
                    "gimbal": {"backlash_deg": 0.5},
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.2, 0.0]}},
    "receiver": {"optics": "lens", "spot_diameter_m": 0.0011, "gimbal": {"backlash_deg": 0.5}},
    "estimator": {"kind": "circular_scan"},
    "channel": {"model": "physical", "sunlight": 0.0},
}


def _laser(**overrides) -> Scenario:
    s = from_dict(STEERED_LASER, "test")
    return s.with_(overrides) if overrides else s


def _lines(result, word: str) -> list[str]:
    return [line for line in result.verdict_lines() if word in line]


def _spend_by_hand_deg(result) -> float:
    """The Gaussian beam's error that spends the aligned margin M, in the far field: its 1/e^2
    half-angle w loses 10 log10(e) 2 (theta / w)^2 dB at theta, so theta = w sqrt(M / (20 /
    ln 10))."""
    w = result.pointing["beam half-angle (deg)"]
    return w * math.sqrt(result.aligned.margin_db / (20.0 / math.log(10.0)))


def test_one_way_backlash_within_the_margins_error_is_not_refused_and_the_run_holds():
    """0.5 deg of backlash on the 1 deg beam is half its half-angle, but a quarter of the
    2.04 deg error that spends the 36 dB margin: its 20 s run was up 100 %, the beam at most
    0.52 deg off."""
    result = check(_laser(), motion=False)
    assert _lines(result, "backlash") == [], result.verdict_lines()
    assert result.feasible, result.verdict_lines()
    spend = result.pointing["beam error that spends the aligned margin (deg)"]
    assert spend == pytest.approx(_spend_by_hand_deg(result), rel=2e-3)
    assert 0.5 / spend < 0.3
    run = uwoc_mj.simulate(_laser(), duration_s=8.0).metrics
    assert run["link_up_fraction"] == 1.0 and run["rmse_tx_pointing_deg"] < 0.5


def test_one_way_backlash_beyond_the_margins_error_is_refused_naming_that_error():
    """A 0.25 deg beam at 0.5 mW: 28 dB of margin, spent at 0.454 deg; 0.5 deg of backlash is
    1.10 of it (its 20 s run up 96.5 %, at 1.0 deg 44.5 %): refused, the limit named."""
    s = _laser(**{"transmitter.divergence_deg": 0.25, "transmitter.optical_power_w": 0.0005})
    result = check(s, motion=False)
    lines = _lines(result, "backlash 0.5 deg")
    spend = result.pointing["beam error that spends the aligned margin (deg)"]
    assert spend == pytest.approx(0.454, abs=1e-3)
    # by hand within 1.5 %: the narrow beam's footprint at 10 m is not its far field alone
    assert spend == pytest.approx(_spend_by_hand_deg(result), rel=0.015)
    assert len(lines) == 1 and lines[0].startswith("INFEASIBLE: ")
    assert f"is {0.5 / spend:.2f} of the" in lines[0] and "transmitter's gimbal" in lines[0]
    limit = float(lines[0].split("backlash_deg <= ")[1].split()[0])
    assert limit == pytest.approx(BACKLASH_MARGIN_FRACTION * spend, rel=1e-2)
    assert limit <= BACKLASH_MARGIN_FRACTION * spend  # rounded down
    fixed = check(s.with_({"transmitter.gimbal.backlash_deg": limit}), motion=False)
    assert _lines(fixed, "INFEASIBLE: backlash") == []  # the budget at the servos' error
    # (backlash, a count and a velocity unit: 0.68 deg) still refuses this one


def test_in_duplex_backlash_is_still_judged_against_the_beams_half_angle():
    """Both gimbals aim beams and each follows the other's beacon: the half-angle rule stays
    (the shipped duplex pair's quadrant trackers with 0.25 deg on 0.5 deg beams: up 92 %)."""
    result = check(_laser(**{"link.mode": "duplex"}), motion=False)
    lines = _lines(result, "backlash 0.5 deg is half the beam's 1 deg")
    assert len(lines) == 2 and all(line.startswith("INFEASIBLE: ") for line in lines)


#: circular_scan at both ends of the steered laser, on the lens's focused spot.
def _spot(spot_m: float) -> Scenario:
    return _laser(**{"receiver.spot_diameter_m": spot_m, "transmitter.gimbal.backlash_deg": 0.25,
                     "receiver.gimbal.backlash_deg": 0.25})


def test_a_focused_spot_flat_over_most_of_the_view_is_refused_though_the_motion_stays_on_it():
    """The 0.2 mm default spot is flat out to 2.59 of the 2.86 deg half field of view (0.91);
    the held swing and the servo's bound, 1.67 deg, stay on the flat top, which was a warning,
    but the transmitter's blind aim wandered off at 1.6 s and the run was in view 14 % of
    20 s: refused."""
    result = check(_spot(0.0002))
    flat = result.pointing["response flat (within 0.99 of its peak) out to (deg)"]
    half = result.pointing["receiver half field of view (deg)"]
    assert flat / half > FLAT_TOP_HELD_FRACTION
    lines = _lines(result, "focused spot")
    assert len(lines) == 1 and lines[0].startswith("INFEASIBLE: "), lines
    assert "within 1.67 deg" in lines[0] and "receiver.spot_diameter_m >=" in lines[0]
    run = uwoc_mj.simulate(_spot(0.0002), duration_s=6.0).metrics
    assert run["in_view_fraction"] < 0.5


def test_a_focused_spot_flat_over_less_stays_a_warning_and_its_run_holds():
    """A 0.4 mm spot is flat over 0.81 of the half field of view: the warning stands (its
    20 s runs up 100 % at sways of 0.15, 0.2 and 0.4 m)."""
    result = check(_spot(0.0004))
    flat = result.pointing["response flat (within 0.99 of its peak) out to (deg)"]
    assert flat / result.pointing["receiver half field of view (deg)"] < FLAT_TOP_HELD_FRACTION
    lines = _lines(result, "focused spot")
    assert len(lines) == 1 and lines[0].startswith("WARNING: "), lines
    assert uwoc_mj.simulate(_spot(0.0004), duration_s=6.0).metrics["link_up_fraction"] == 1.0
