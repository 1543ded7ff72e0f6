"""The link-design check on a closing approach: an AUV's straight path from 19.8 m to about
3 m at 0.4 m/s, a 1 W, 30 deg LED into the bare photodiode in coastal water by day. The
start is out of budget and out of view; the check says when along the motion the trackers
first see the transmitter and the budget first closes, and for what share of the run, against
a hand calculation on the straight path."""

from __future__ import annotations

import math
import re

import pytest
from scipy.optimize import brentq

from uwoc_mj.design.check import _SAMPLE_KEY, _level_key, check
from uwoc_mj.scenario import load

SPEED_M_S = 0.4
DURATION_S = 45.0
APPROACH = f"""\
name = "straight_approach"
duration_s = {DURATION_S}
[water]
preset = "coastal"
[transmitter]
position_m = [20.0, 0.0, 2.5]
beam = "lambertian"
half_power_angle_deg = 30.0
optical_power_w = 1.0
[transmitter.drift]
kind = "path"
waypoints_m = [[3.0, 0.0, 2.5]]
speed_m_s = {SPEED_M_S}
loop = false
[receiver]
optics = "bare"
initial_pan_deg = 5.0
[channel]
model = "physical"
"""
#: The path's own lag behind d0 - v t (the hull accelerates from rest; about 0.2 s at
#: 0.4 m/s) and the height step between the ends (0.5 m) leave the crossings within this.
TIME_TOLERANCE_S = 0.5


@pytest.fixture(scope="module")
def approach(tmp_path_factory):
    path = tmp_path_factory.mktemp("approach") / "approach.toml"
    path.write_text(APPROACH)
    return load(path), check(str(path))


def _numbers(line: str, pattern: str) -> tuple[float, ...]:
    found = re.search(pattern, line)
    assert found, line
    return tuple(float(g) for g in found.groups())


def test_the_light_is_seen_where_the_path_brings_it_above_the_in_view_level(approach):
    """Not "no tracker ever sees the transmitter": the aligned sample rises as
    e^{-c d} / d^2 along the path (the Lambertian's cos^m of a few degrees aside) and
    crosses the in-view level at d_seen; the path reaches it at (d0 - d_seen) / v."""
    s, result = approach
    line = next(v for v in result.verdict_lines() if "below the in-view level" in v)
    assert "no tracker ever sees" not in line
    assert line.startswith("WARNING")  # seen most of the run
    t_s, d_m, share = _numbers(line, r"brings it above at ([\d.]+) s \(([\d.]+) m\): the "
                               r"trackers see the transmitter at most (\d+)%")
    c = s.water.attenuation_at(s.transmitter.wavelength_nm)  # the preset at the LED's 520 nm
    d0, sample_v = result.distance_m, result.pointing[_SAMPLE_KEY]
    level_v = result.pointing[_level_key(s)]
    d_seen = brentq(lambda d: sample_v * (d0 / d) ** 2 * math.exp(-c * (d - d0)) - level_v,
                    1.0, d0)
    t_seen = (d0 - d_seen) / SPEED_M_S
    assert t_s == pytest.approx(t_seen, abs=TIME_TOLERANCE_S)
    assert d_m == pytest.approx(d_seen, abs=SPEED_M_S * TIME_TOLERANCE_S)
    assert share / 100 == pytest.approx(1 - t_seen / DURATION_S, abs=0.015)


def test_the_budget_says_when_the_path_brings_it_within_range(approach):
    """The budget closes within its range R (on axis): the path reaches it at
    (d0 - R) / v, and the data link is up at most the rest of the run."""
    _, result = approach
    line = next(v for v in result.verdict_lines() if "closes only within" in v)
    assert line.startswith("INFEASIBLE")  # within range only the last quarter of the run
    t_s, d_m, share = _numbers(line, r"brings it within at ([\d.]+) s \(([\d.]+) m\): the "
                               r"data link up at most (\d+)%")
    t_range = (result.distance_m - result.range_m) / SPEED_M_S
    assert t_s == pytest.approx(t_range, abs=TIME_TOLERANCE_S)
    assert d_m == pytest.approx(result.range_m, abs=SPEED_M_S * TIME_TOLERANCE_S)
    assert share / 100 == pytest.approx(1 - t_range / DURATION_S, abs=0.015)
    assert not result.feasible


def test_a_link_the_motion_never_brings_within_range_says_so(approach, tmp_path):
    """Held at the start (no drift), nothing comes within: both verdicts stay refusals."""
    path = tmp_path / "still.toml"
    path.write_text(APPROACH.split("[transmitter.drift]")[0] + '[receiver]\noptics = "bare"\n'
                    '[channel]\nmodel = "physical"\n')
    lines = check(str(path), motion_s=2.0).verdict_lines()
    assert any(v.startswith("INFEASIBLE") and "never brings it within 6.97 m" in v
               for v in lines), lines
    assert any(v.startswith("INFEASIBLE") and "no tracker ever sees the transmitter" in v
               and "stays below" in v for v in lines), lines
