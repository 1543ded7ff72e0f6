"""The trackers without a fading estimate of their own (target_motion, circular_scan, the
paper's EKF) under strong scintillation: the supervisor estimates the fading over a turn from
their samples (turn_fading.py, the belief's estimate) and holds the gimbal where no turn of
the scan could carry the bearing above it."""

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking import belief, turn_fading
from uwoc_mj.tracking.belief import FADING_LAG, BeliefTracker
from uwoc_mj.tracking.readings import SCAN_SEQUENCE_DEG
from uwoc_mj.tracking.supervisor import ResponseTable, _turn_signal
from uwoc_mj.tracking.turn_fading import TurnFading

#: A new user's bare photodiode under sigma_I^2 = 0.5 (coherence 0.3 s) in coastal water,
#: the transmitter swaying 0.4 m at 5 m, tracked by target_motion.
BARE_TARGET_MOTION = {
    "name": "turb_bare_target_motion", "duration_s": 40.0,
    "water": {"preset": "coastal"},
    "transmitter": {"drift": {"kind": "sway", "amplitude_m": [0.0, 0.4, 0.0],
                              "period_s": 15.0}},
    "receiver": {"initial_pan_deg": 5.0},
    "channel": {"scintillation_index": 0.5, "coherence_time_s": 0.3},
    "estimator": {"kind": "target_motion"},
}


def _in_view(seed: int, **overrides) -> float:
    r = uwoc_mj.simulate(BARE_TARGET_MOTION, seed=seed, overrides=overrides or None)
    return float(np.mean(r.trace["in_view"]))


def test_target_motion_under_strong_scintillation_stays_in_view_as_a_still_gimbal():
    """Seed 2: in view 0.568 while the filter read the fading as pointing and walked the
    gimbal off a view a still gimbal never leaves; now the paper's scan of +-10 deg (|h|^2 of
    0.004 at most on the cosine) stands nowhere near the fading's D_m of about 0.8, and the
    gimbal holds."""
    still = _in_view(2, **{"controller.kind": "none"})
    assert still == 1.0
    assert _in_view(2) == still


def test_the_turn_fading_is_the_belief_trackers_own_estimate():
    """The same residuals into a belief tracker's fading estimate and into TurnFading over
    the belief's lag and its floor of the gain's walk: the same D_m and the same 'measured', bit
    for bit, at every period."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0,
                      response=lambda d: math.cos(math.radians(d)) if d <= 30.0 else 0.0,
                      scan_reach_deg=20.0)
    assert turn_fading.WINDOW_PERIODS == belief.FADING_WINDOW
    assert turn_fading.GAIN_WALK == belief.GAIN_WALK
    assert turn_fading.CLIP_OVER_MEDIAN == belief.FADING_CLIP / belief.CHI2_1_MEDIAN
    own = TurnFading(FADING_LAG, gain_walk=t._gain_walk, white_prior=t.white)
    assert own.turn_fading() == t._turn_fading()
    rng = np.random.default_rng(7)
    for r in rng.normal(0.0, 0.6, 300) + np.repeat(rng.normal(0.0, 3.0, 30), 10):
        t._fading_python(float(r))
        if len(t._residuals) >= FADING_LAG + 1:
            t._d1_prior_weight *= 1.0 - 1.0 / belief.FADING_WINDOW
        own.update(float(r))
        assert own.turn_fading() == t._turn_fading()


def test_white_log_normal_fading_is_measured_at_twice_its_log_variance():
    """Independent residuals of variance v (white fading of var log h = v): a difference's
    mean square is 2 v, the clip at 9 medians keeps 0.995 of it; over 20 000 periods the
    running mean (window 50) is within 15 % of 2 v, measured."""
    v = math.log1p(0.5)
    fading = TurnFading(20)
    rng = np.random.default_rng(3)
    values = []
    for k, r in enumerate(rng.normal(0.0, math.sqrt(v), 20000)):
        fading.update(float(r))
        if k > 200:
            values.append(fading.turn_fading()[0])
    d1, measured = fading.turn_fading()
    assert measured
    assert np.mean(values) == pytest.approx(0.995 * 2.0 * v, rel=0.05)
    assert d1 == pytest.approx(2.0 * v, rel=0.5)


def test_the_turn_signal_of_the_papers_scan_is_the_fits_first_harmonic_by_least_squares():
    """The bare cosine in a 30 deg view, the paper's 20-angle scan: the largest |h|^2 of
    log cos(r + psi_j) fitted on [1, j - mean j, psi_j / 10] (numpy's least squares), over
    the offsets r that keep the turn in view (g >= 0.1), 0 to 20 deg (within 5 %: the
    supervisor's table puts the view's edge a step short of 30 deg, so its last offset,
    the steepest, falls out)."""
    cosine = ResponseTable(lambda d: math.cos(math.radians(d)) if d <= 30.0 else 0.0, 60.0,
                           points=60001)
    psi = np.array(SCAN_SEQUENCE_DEG, dtype=float)
    j = np.arange(psi.size) - 0.5 * (psi.size - 1)
    best = 0.0
    for r in np.linspace(0.0, 20.0, 65):
        log_g = np.log(np.cos(np.radians(np.abs(r + psi))))
        coef = np.linalg.lstsq(np.column_stack([np.ones_like(j), j, psi / 10.0]), log_g,
                               rcond=None)[0]
        best = max(best, coef[2] ** 2)
    signal = _turn_signal(tuple((float(p),) for p in psi), cosine, 1)
    assert signal == pytest.approx(best, rel=0.05)
    assert 0.003 < signal < 0.005


def test_a_gain_that_changes_smoothly_is_no_white_fading():
    """A ramp of log V (a beam on a turning hull, 0.01 a period): D_m = (m s)^2 and D_2m =
    (2 m s)^2 give the walk q = 3 m s^2 and the white part max((D_m - m q) / 2, 0) = 0, so
    the hold's fading is none; white residuals of variance v give 2 w = D_m = 2 v."""
    ramp = TurnFading(20)
    for k in range(400):
        ramp.update(0.01 * k)
    white, measured = ramp.samples_fading()
    assert measured and white == 0.0
    assert ramp.turn_fading()[0] == pytest.approx((20 * 0.01) ** 2, rel=1e-3)  # prior 0.98^380
    v = 0.3
    fading = TurnFading(20)
    values = []
    for k, r in enumerate(np.random.default_rng(5).normal(0.0, math.sqrt(v), 20000)):
        fading.update(float(r))
        if k > 200:
            values.append(fading.samples_fading()[0])
    assert np.mean(values) == pytest.approx(0.995 * 2.0 * v, rel=0.1)
