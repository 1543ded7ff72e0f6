"""The belief tracker under scintillation stronger than the zoo draws: where the samples cannot
carry the bearing above the fading, the gimbal holds, and is in view as long as a still one."""

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking.belief import FADING_LAG, BeliefTracker

#: A user's link written outside the zoo: coastal water, sigma_I^2 = 0.4 with a 0.2 s
#: coherence (the zoo draws at most 0.3 and at least 0.2 s), the bare photodiode at 4 m, a
#: 0.3 m sway over 12 s.
STRONG_SCINTILLATION = {
    "name": "strong_scintillation", "duration_s": 20.0,
    "water": {"preset": "coastal"},
    "transmitter": {"position_m": [4.0, 0.0, 2.0],
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.3, 0.0],
                              "period_s": 12.0}},
    "channel": {"scintillation_index": 0.4, "coherence_time_s": 0.2,
                "aperture_radius_m": 0.01},
    "estimator": {"kind": "belief"},
}


def _in_view(seed: int, **overrides) -> float:
    r = uwoc_mj.simulate(STRONG_SCINTILLATION, seed=seed, overrides=overrides or None)
    return float(np.mean(r.trace["in_view"]))


@pytest.mark.parametrize("seed", range(8))
def test_strong_fast_scintillation_does_not_walk_the_belief_off_a_bare_photodiode(seed):
    """Seeds 0-7: in view all the time, as the still gimbal. Seeds 0 and 4 were in view 0.925
    and 0.95 while a fading the prior had not yet learnt passed for a gradient (the cosine's
    gradient, 0.004 in |h|^2, never stands above the fading's 0.5); seed 0 again 0.990 and
    seed 6 0.995 while the first-light fit read the fading's side of a 10 deg turn (9.4 deg
    against -1.3): the fit the response cannot explain is now refused and the gimbal held
    (``supervisor.FIT_MISFIT_P``)."""
    still = _in_view(seed, **{"controller.kind": "none"})
    assert still == 1.0
    assert _in_view(seed) == still


def test_the_turn_signal_is_the_responses_first_harmonic_by_hand():
    """The bare photodiode's cosine, a 20 deg circle on one axis, the view 30 deg: the largest
    |h|^2 over the offsets that keep the circle in view is at the edge (r = 10 deg), h =
    (2 / 8) sum_j ln cos(r + 20 cos w_j) cos w_j, computed here with math.cos (within 5 %:
    the tracker tries 65 offsets, the steepest just short of the edge)."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0,
                      response=lambda d: math.cos(math.radians(d)) if d <= 30.0 else 0.0,
                      scan_reach_deg=20.0)
    t.amplitude_deg = 20.0
    best = 0.0
    for r in np.linspace(0.0, 9.99, 200):
        h = sum(math.log(math.cos(math.radians(abs(r + 20.0 * math.cos(w)))))
                * math.cos(w) for w in 2.0 * math.pi * np.arange(8) / 8) * 2.0 / 8
        best = max(best, h * h)
    assert abs(t.turn_signal() - best) < 0.05 * best
    assert 0.003 < best < 0.005


def test_an_unmeasured_fading_is_taken_as_the_strongest_the_kind_holds():
    """Before a turn of differences the fading's prior (D_m = 0.044, weak) would let the first
    turns' fading pass for a gradient: the test of a move takes the strongest fading the kind
    was measured to hold, 2 ln(1 + 0.3), where its response's best turn is below that; once
    measured, the samples' own D_m with the prior taken out."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0,
                      response=lambda d: math.cos(math.radians(d)) if d <= 30.0 else 0.0,
                      scan_reach_deg=20.0)
    t.amplitude_deg = 20.0
    assert t.tolerates_scintillation == 0.3  # sigma_I^2 the belief kind is registered to hold
    # log-normal: var ln I = ln(1 + sigma_I^2), a turn's difference twice that.
    assert t.level_variance(FADING_LAG) == pytest.approx(2.0 * math.log(1.3), rel=1e-12)
    alpha = 1.0 / 50.0
    for _ in range(FADING_LAG):  # a turn of differences of mean square 0.6
        t._d1 += alpha * (0.6 - t._d1)
        t._d1_prior_weight *= 1.0 - alpha
    assert abs(t.level_variance(FADING_LAG) - 0.6) < 1e-12


def test_a_move_on_the_posteriors_word_is_tested_on_one_fit_of_the_turn():
    """The light's test of a move the view needs without the light's evidence and the test
    of the samples against the fading take the same fit of the last turn, taken once, and
    the fading's bound is the light evidence's own."""
    from uwoc_mj.tracking.light_evidence import LightEvidence
    from uwoc_mj.tracking.supervisor import EVIDENCE_TURNS, Supervisor

    response = lambda d: math.exp(-0.5 * (d / 2.0) ** 2)  # noqa: E731
    tracker = BeliefTracker(n_axes=2, half_fov_deg=3.0, response=response,
                            scan_reach_deg=5.0, gain_v=0.8)
    s = Supervisor(tracker, [], None, n_axes=2, half_fov_deg=3.0, response=response,
                   rate_limit_deg=1.0, search_after_periods=5, fit_periods=8,
                   fit_at_start=False)
    for k in range(8):  # a flat turn: no gradient beyond the fading
        w = 2.0 * math.pi * k / 8
        s._light.sample(-1.0, [1.5 * math.cos(w), 1.5 * math.sin(w)])
    s._view_margin = -math.inf  # the view needs every move
    fits = []
    fit = s._light.fit
    s._light.fit = lambda: fits.append(1) or fit()
    allowed = s._light_allows([0.1, 0.0], [0.0, 0.0])
    assert len(fits) == 1
    spread = fit()[1]
    assert allowed == (EVIDENCE_TURNS * tracker.turn_snr() > LightEvidence.bound(spread, 1.0))
    assert LightEvidence.bound(spread, 1.0) == 0.5 * spread
