"""The belief at a slow control rate (docs/history/zoo.md, the section of that name): a
quadrant detector's first-light fit is a time, not eight periods, since the gimbal holds
while the transmitter moves on."""

from __future__ import annotations

import math

import pytest

from uwoc_mj.tracking.belief import QPD_FIT_MIN_PERIODS, QPD_FIT_S, BeliefTracker
from uwoc_mj.tracking.circular_scan import POINTS_PER_CIRCLE


def _quadrant(e_rad):
    return math.tanh(math.degrees(e_rad) / 0.8)


@pytest.mark.parametrize("period_s,periods", [(0.1, 8), (0.2, 4), (0.05, 8), (0.25, 3),
                                              (1.0, 3)])
def test_a_quadrant_detectors_first_light_fit_holds_at_most_its_time(period_s, periods):
    """At most QPD_FIT_S (0.8 s: eight samples at the zoo's 0.1 s, as before) and never
    more samples than the kind's turn, nor fewer than QPD_FIT_MIN_PERIODS; a scanned
    response's (a lens's, a bare photodiode's) turn is whole at every period."""
    quadrant = BeliefTracker(n_axes=2, half_fov_deg=2.0, qpd_response=_quadrant,
                             period_s=period_s)
    assert quadrant.held_fit_periods(POINTS_PER_CIRCLE) == periods
    assert periods * period_s <= QPD_FIT_S + 1e-9 or periods == QPD_FIT_MIN_PERIODS
    scanned = BeliefTracker(n_axes=2, half_fov_deg=2.0, period_s=period_s)
    assert scanned.held_fit_periods(POINTS_PER_CIRCLE) == POINTS_PER_CIRCLE


def test_a_5_hz_quadrant_sway_is_held_through_its_first_light(load_benchmark):
    """The zoo's tune case 6 (a quadrant detector, 2 deg half field of view, two axes, a
    sway started inside) at controller.period_s 0.2: eight samples held (1.6 s) let the sway
    carry the transmitter off the view before the fit read it, and the run was in view
    0.400 (0.997 at 0.1 s); four (0.8 s) hold it 0.993 (measured 25 Dec 2026)."""
    zoo = load_benchmark("zoo")
    (case,) = zoo.development_cases(zoo.ZOO_SEED, "tune", [6], ["slow"])
    case["table"]["estimator"] = {"kind": "belief"}
    assert case["table"]["controller"]["period_s"] == 0.2
    assert case["table"]["receiver"]["optics"] == "quadrant"
    result = zoo.run_case(case)
    assert result["light_available"] == 1.0 and result["in_view"] >= 0.95
