"""The receiver gimbal's velocity unit judged against what its link lets a control period
turn (check25). fresh20 wrote the XM430's 0.229 rpm as 0.229 rad/s (its m12): the absolute
bound (tidy19's ``MAX_VELOCITY_UNIT_RAD_S``) warns of it. Within that bound, a unit whose
smallest command a period crosses a focused lens's cliff band passed silent: on
tests/test_check.py's focused sway at 0.2 s periods the belief was in view 0.933 with a
0.012 rad/s unit (0.51 of the 0.269 deg band a period) and 0.800 with 0.035 rad/s (1.49)."""

import sys
from pathlib import Path

import uwoc_mj
from uwoc_mj.design import check as C

sys.path.insert(0, str(Path(__file__).parent))
from test_check import FOCUSED_BELIEF  # noqa: E402


def _focused(unit: float, period_s: float) -> dict:
    return {**FOCUSED_BELIEF, "duration_s": 20.0, "controller": {"period_s": period_s},
            "receiver": {**FOCUSED_BELIEF["receiver"],
                         "gimbal": {"velocity_unit_rad_s": unit}}}


def _unit_lines(found):
    return [v for v in found.verdicts if "velocity_unit_rad_s" in v.reason]


def test_a_unit_crossing_the_band_a_period_is_warned_with_the_key_and_the_xm430():
    found = uwoc_mj.check(_focused(0.035, 0.2), motion=False)
    lines = _unit_lines(found)
    assert len(lines) == 1, found.verdict_lines()  # before check25: none
    v = lines[0]
    assert v.level == C.WARNING and "receiver.gimbal.velocity_unit_rad_s" in v.change
    assert "0.401 deg a control period" in v.reason  # 0.035 rad/s x 0.2 s, by hand 0.4011
    assert "0.269 deg band" in v.reason
    assert "0.0240 rad/s" in v.reason  # the XM430-W350's 0.229 rpm in rad/s
    assert "controller.period_s" in v.change
    # The unit named: the band a period, rounded down (0.269 deg / 0.2 s = 0.0235 rad/s).
    assert "<= 0.0234 rad/s" in v.change or "<= 0.0235 rad/s" in v.change


def test_a_fine_unit_and_a_short_period_are_silent():
    assert not _unit_lines(uwoc_mj.check(_focused(0.012, 0.2), motion=False))
    assert not _unit_lines(uwoc_mj.check(_focused(0.024, 0.1), motion=False))  # the XM430


def test_the_rpm_figure_is_warned_once_by_the_absolute_bound():
    lines = _unit_lines(uwoc_mj.check(_focused(0.229, 0.1), motion=False))
    assert len(lines) == 1 and "rate limit" in lines[0].reason


def test_a_slope_is_judged_against_a_quarter_of_the_half_field_of_view():
    # A defocused lens (1.5 mm spot on the 2 mm detector: 2.86 deg half field of view, no
    # flat top) at 0.5 s periods: 0.25 of it is 0.716 deg a period, 0.0250 rad/s.
    def lens(unit):
        return {"duration_s": 20.0, "controller": {"period_s": 0.5},
                "receiver": {"optics": "lens", "spot_diameter_m": 0.0015,
                             "gimbal": {"velocity_unit_rad_s": unit}},
                "estimator": {"kind": "circular_scan"}}
    lines = _unit_lines(uwoc_mj.check(lens(0.03), motion=False))
    assert len(lines) == 1 and "0.859 deg a control period" in lines[0].reason, lines
    assert "half field of view" in lines[0].reason
    assert not _unit_lines(uwoc_mj.check(lens(0.024), motion=False))
