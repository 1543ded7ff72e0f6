"""The belief's cliff bound (``check.CLIFF_BAND_FRACTION_PER_PERIOD``) measured again on the
belief of main 7c7c1f9 (check24, docs/design.md): the bound of 0.6 refused focused-lens links
the belief held (the zoo's tune-half 138: 0.605 of its band a period, in view 99.2 %); at
0.9 they pass, the fast sway still does not, and where the receiver starts outside its field
of view (the search, then the first-light fit) the bound stays 0.6 (seed 2027's 90: 0.88 of
its band, in view 89.2 %; seed 2031's 194: 0.82, 86.7 %)."""

from __future__ import annotations

import numpy as np
import pytest
from test_check import FOCUSED_BELIEF

import uwoc_mj
from uwoc_mj.design.check import (
    CLIFF_BAND_FRACTION_OUTSIDE,
    CLIFF_BAND_FRACTION_PER_PERIOD,
    check,
)
from uwoc_mj.scenario import from_dict

RATIO = "line of sight a period over that band (95th percentile)"

#: benchmarks/zoo.py's seed 2027 case 90 (the tune half), as drawn, with the belief: a
#: focused lens (1.17 deg half field of view) started 3.38 deg off a sway at 3.5 m.
ZOO_2027_090 = {
    "name": "zoo_090", "seed": 954, "duration_s": 60.0,
    "water": {"preset": "coastal", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 16.419679463951717},
    "transmitter": {"position_m": [3.4731776708339703, 0.0, 2.0],
                    "wavelength_nm": 480.1857526017289, "beam": "gaussian",
                    "divergence_deg": 7.215096987647512,
                    "beam_waist_m": 0.0008773525991729979,
                    "optical_power_w": 0.031128275035174745,
                    "drift": {"kind": "sway",
                              "amplitude_m": [0.0, 0.24947923520048512, 0.07484377056014553],
                              "period_s": 11.584583557474009}},
    "receiver": {"optics": "lens", "focal_length_m": 0.04210664911274355,
                 "detector_diameter_m": 0.0017160777532539387,
                 "spot_diameter_m": 0.0004283626462822008,
                 "aperture_diameter_m": 0.01897444895912844, "axes": ["pan", "tilt"],
                 "initial_pan_deg": 2.701125387693841, "initial_tilt_deg": 1.7884435351206818},
    "channel": {"model": "physical"}, "estimator": {"kind": "belief"},
    "controller": {"kind": "lqr"}}


#: The same, seed 2031's case 194 (held out until check24 ran it): a 1.72 deg half field of
#: view started 6.5 deg off a sway at 5.2 m.
ZOO_2031_194 = {
    "name": "zoo_194", "seed": 945, "duration_s": 60.0,
    "water": {"preset": "clear_ocean", "current_m_s": [0.0, 0.0, 0.0],
              "surface_z_m": 19.942948858779992},
    "transmitter": {"position_m": [5.235083545693948, 0.0, 2.0],
                    "wavelength_nm": 494.1216202401216, "beam": "lambertian",
                    "half_power_angle_deg": 12.685494100622511,
                    "optical_power_w": 0.10223636248652634,
                    "drift": {"kind": "sway",
                              "amplitude_m": [0.0, 0.27810891706835505, 0.08343267512050652],
                              "period_s": 10.898257217521033}},
    "receiver": {"optics": "lens", "focal_length_m": 0.033408258264655544,
                 "detector_diameter_m": 0.0020007681044781405,
                 "spot_diameter_m": 0.00028080814102428634,
                 "aperture_diameter_m": 0.04748581346291112, "axes": ["pan", "tilt"],
                 "initial_pan_deg": -5.228249602429551, "initial_tilt_deg": -1.269138146538795},
    "channel": {"model": "physical"}, "estimator": {"kind": "belief"},
    "controller": {"kind": "lqr"}}


def _cliff_lines(result) -> list[str]:
    return [line for line in result.verdict_lines() if "band where it falls" in line]


def test_a_sway_at_0_6_of_the_band_passes_and_the_belief_holds_it():
    """The test's focused sway at 0.3 m (0.61 of the 0.27 deg band a period): refused at
    0.6 before, in view 99.0 % (seed 0)."""
    s = from_dict({**FOCUSED_BELIEF, "transmitter": {
        **FOCUSED_BELIEF["transmitter"], "divergence_deg": 10.0,
        "drift": {**FOCUSED_BELIEF["transmitter"]["drift"], "amplitude_m": [0.0, 0.3, 0.15]}}},
        "<sway>")
    result = check(s)
    assert 0.6 < result.pointing[RATIO] < CLIFF_BAND_FRACTION_PER_PERIOD
    assert _cliff_lines(result) == [] and result.feasible, result.verdict_lines()
    in_view = float(np.mean(uwoc_mj.simulate(s).trace["pointing_loss_db"] < 10.0))
    assert in_view >= 0.9


@pytest.mark.parametrize(("table", "off"), [(ZOO_2027_090, "3.29"), (ZOO_2031_194, "5.43")])
def test_a_start_outside_the_field_of_view_keeps_the_tighter_bound(table, off):
    """Seed 2027's 90 (in view 0.892) and seed 2031's 194 (0.867), both started outside, both
    between 0.6 and 0.9 of their band a period: refused; started inside, passed."""
    s = from_dict(table, "<zoo>")
    result = check(s)
    assert CLIFF_BAND_FRACTION_OUTSIDE < result.pointing[RATIO] < CLIFF_BAND_FRACTION_PER_PERIOD
    (line,) = _cliff_lines(result)
    assert line.startswith("INFEASIBLE:")
    assert f"(at most 0.6 for a start outside the field of view, {off} deg off:" in line
    inside = s.with_({"receiver.initial_pan_deg": 0.3, "receiver.initial_tilt_deg": 0.2})
    assert _cliff_lines(check(inside)) == []
