"""A start out of view that the motion brings into view: the verdicts judged on how far off
the detector's axis the light is in view (a held gimbal's view, a fixed scan's angles, the
search's reach) are judged where the light is brightest along the motion, not skipped. The
straight approach of tests/test_check_approach.py, a 0.2 W LED into a defocused lens (a
response with a tail past its 2.86 deg half field of view), the gimbal held 2.5 deg off."""

from __future__ import annotations

import math
import tomllib

import pytest
from test_check_approach import APPROACH

from uwoc_mj.design.check import (
    _BRIGHTEST_KEY,
    _EDGE_BRIGHTEST_KEY,
    _SAMPLE_KEY,
    _level_key,
    _receiver_response,
    check,
    view_edge_deg,
)
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.world import World


@pytest.fixture(scope="module")
def held():
    table = tomllib.loads(APPROACH)
    table["receiver"] = {"optics": "lens", "spot_diameter_m": 0.0016, "initial_pan_deg": 2.5}
    table["transmitter"]["optical_power_w"] = 0.2
    s = from_dict(table, "<approach>").with_({"controller.kind": "none",
                                              "estimator.kind": "still"})
    return s, check(s, motion_s=45.0)


def test_a_held_gimbal_on_an_approach_is_judged_where_the_light_is_brightest(held):
    s, result = held
    lines = result.verdict_lines()
    # The start is out of view: the approach's verdict, a warning (seen from 1.7 s on).
    assert any(line.startswith("WARNING: the pointing sample aligned") for line in lines)
    # Judged, not skipped: the held gimbal's view against the light's widest reach.
    view = [line for line in lines if "the gimbals are held still" in line]
    assert len(view) == 1, lines
    edge = result.pointing[_EDGE_BRIGHTEST_KEY]
    assert f"beyond {edge:.2f} deg of the receiver's axis" in view[0]
    assert result.pointing["held gimbal: time beyond where the light is in view"] != "0%"
    # That reach is the response's own at the brightest sample over the level.
    level = result.pointing[_level_key(s)]
    brightest = result.pointing[_BRIGHTEST_KEY]
    assert edge == pytest.approx(view_edge_deg(_receiver_response(s, World(s)),
                                               level / brightest), rel=1e-12)
    assert edge > 2.86  # the defocused spot's tail past the half field of view


def test_the_brightest_sample_is_the_start_s_carried_to_the_nearest_point(held):
    """By hand: the aligned sample scales as cos^m(theta) e^{-c d} / d^2 (the Lambertian's
    m = ln 2 / -ln cos 30 deg), so at the path's end, 17 m nearer along x with the ends'
    0.5 m height step, it is the start's times that ratio."""
    s, result = held
    c = s.water.attenuation_at(s.transmitter.wavelength_nm)
    d0, start_v = result.distance_m, result.pointing[_SAMPLE_KEY]
    dz = 0.5
    x0 = math.sqrt(d0 ** 2 - dz ** 2)
    x = x0 - (s.transmitter.position_m[0] - 3.0)
    d = math.hypot(x, dz)
    m = math.log(2.0) / -math.log(math.cos(math.radians(30.0)))
    lambertian = (math.cos(math.atan2(dz, x)) / math.cos(math.atan2(dz, x0))) ** m
    by_hand = start_v * lambertian * (d0 / d) ** 2 * math.exp(-c * (d - d0))
    assert result.pointing[_BRIGHTEST_KEY] == pytest.approx(by_hand, rel=0.05)


def test_a_scan_within_the_lights_reach_there_is_not_refused(held):
    s, _ = held
    scan = s.with_({"controller.kind": "lqr", "estimator.kind": "paper",
                    "estimator.scan_deg": [2.5, -2.5, 0.0]})
    result = check(scan, motion_s=45.0)
    edge = result.pointing[_EDGE_BRIGHTEST_KEY]
    assert 2.5 < edge
    assert not [line for line in result.verdict_lines() if "the scan (estimator.scan_deg" in line]
    wide = check(scan.with_({"estimator.scan_deg": [8.0, -8.0, 0.0]}), motion_s=45.0)
    dark = [line for line in wide.verdict_lines() if "the scan (estimator.scan_deg" in line]
    assert len(dark) == 1 and dark[0].startswith("INFEASIBLE")  # 2 of 3 angles dark
    assert f"beyond {edge:.2f} deg" in dark[0]


def test_the_search_s_reach_is_the_lights_there_too(held):
    """Started 10 deg off (outside the 2.86 deg half field of view) with a tracker that
    searches: the search is planned to see the light out to its reach at its brightest
    (past the half field of view, the defocused spot's tail), not the half field of view."""
    s, _ = held
    searching = s.with_({"controller.kind": "lqr", "estimator.kind": "target_motion",
                         "receiver.initial_pan_deg": 10.0})
    result = check(searching, motion_s=45.0)
    edge = result.pointing[_EDGE_BRIGHTEST_KEY]
    assert result.pointing["the light in view out to, off the detector's axis (deg)"] == edge
    assert edge > result.pointing["receiver half field of view (deg)"]
    assert any("the receiver's gimbal starts 10.0 deg off the line of sight" in line
               for line in result.verdict_lines())
