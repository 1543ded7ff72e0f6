"""The design check against a fixed scan (the paper tracker's, ``estimator.scan_deg``) that
turns a narrow receiver's detector out of the light's view: refused from
``SCAN_DARK_FRACTION`` of its angles, where the runs lose the link (docs/design.md)."""

import pytest

import uwoc_mj
from uwoc_mj.design.check import SCAN_DARK_FRACTION, check
from uwoc_mj.scenario import from_dict
from uwoc_mj.tracking.readings import SCAN_SEQUENCE_DEG

#: A 4 deg laser 7 m away in clear ocean into a defocused lens (a 1.2 mm spot on the 2 mm
#: detector: 2.86 deg half field of view, the light in view out to 4.57 deg off its axis),
#: a random walk, the paper tracker (the default kind) with its +-10 deg scan.
DEFOCUSED_WALK = {
    "name": "defocused_walk", "duration_s": 20.0, "water": {"preset": "clear_ocean"},
    "transmitter": {"position_m": [7.0, 0.0, 2.0], "beam": "gaussian", "divergence_deg": 4.0,
                    "optical_power_w": 0.1,
                    "drift": {"kind": "random_walk", "sigma_n": 0.3, "tau_s": 5.0}},
    "receiver": {"optics": "lens", "spot_diameter_m": 0.0012, "axes": ["pan", "tilt"],
                 "initial_pan_deg": -1.0, "initial_tilt_deg": 0.5},
    "channel": {"model": "physical"},
}
EDGE_KEY = "the light in view out to, off the detector's axis (deg)"


def _scan_line(s) -> str:
    (line,) = [v for v in check(s, motion=False).verdict_lines() if "the scan (" in v]
    return line


def test_the_paper_scan_out_of_view_at_half_its_angles_is_refused_naming_the_kinds_that_fit():
    """A new user's link: the check warned, the paper tracker's run was in view under 1 % of
    the time (the still gimbal 100 %, the belief tracker 100 %). Refused now, the advice
    naming the tracker kinds without a fixed scan that the lens serves."""
    s = from_dict(DEFOCUSED_WALK, "<test>")
    assert s.estimator.kind == "paper"
    line = _scan_line(s)
    assert line.startswith("INFEASIBLE: the scan (estimator.scan_deg, up to 10 deg) turns the "
                           "detector beyond 4.57 deg, where it no longer sees the aligned "
                           "light, at 10 of its 20 angles")
    assert "keep estimator.scan_deg within 4.57 deg" in line
    assert 'estimator.kind = "circular_scan" or "belief"' in line
    assert uwoc_mj.simulate(s).metrics["in_view_fraction"] < 0.1
    belief = s.with_({"estimator.kind": "belief"})
    assert check(belief, motion=False).feasible
    assert uwoc_mj.simulate(belief).metrics["in_view_fraction"] > 0.9


def _scaled(s, sequence, widest_deg: float):
    top = max(abs(a) for a in sequence)
    return s.with_({"estimator.scan_deg": [a * widest_deg / top for a in sequence]})


def test_the_boundary_lies_between_a_tenth_and_a_fifth_of_the_angles_out_of_view():
    """The paper's sequence scaled so its two +-widest angles alone leave the view (0.1 of
    them): a warning, its run in view over half the time; a sequence of the same shape with
    its four widest angles beyond (0.2): refused, its run in view under half."""
    s = from_dict(DEFOCUSED_WALK, "<test>")
    edge = check(s, motion=False).pointing[EDGE_KEY]
    assert edge == pytest.approx(4.57, abs=0.005)
    assert 0.1 < SCAN_DARK_FRACTION < 0.2
    tenth = _scaled(s, SCAN_SEQUENCE_DEG, edge / 0.9)
    assert _scan_line(tenth).startswith("WARNING: the scan") and "at 2 of its 20" in \
        _scan_line(tenth)
    assert uwoc_mj.simulate(tenth).metrics["in_view_fraction"] > 0.5
    even = (-1, -3, -5, -7, -9, -9, -7, -5, -3, -1, 1, 3, 5, 7, 9, 9, 7, 5, 3, 1)
    fifth = _scaled(s, even, edge / 0.85)
    assert _scan_line(fifth).startswith("INFEASIBLE: the scan") and "at 4 of its 20" in \
        _scan_line(fifth)
    assert uwoc_mj.simulate(fifth).metrics["in_view_fraction"] < 0.5
