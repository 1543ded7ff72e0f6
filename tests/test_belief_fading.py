"""The belief's fading estimate from its own samples (``BeliefTracker._learn_fading``): a burst
of samples the posterior's log g did not explain is not read as fading, while log-normal
fading is measured at its variance; the clip's constants against scipy."""

import math

import numpy as np
import pytest
from scipy import stats

import uwoc_mj
from uwoc_mj.tracking.belief import CHI2_1_MEDIAN, FADING_CLIP, FADING_LAG, BeliefTracker
from uwoc_mj.tracking.fading import FADING_MODES
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.registry import TRACKERS, fading_treatment


def _bare(theta_deg: float) -> float:
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _scan_fading(residuals) -> np.ndarray:
    """scan_fading after each residual (log V less the posterior's log g, here 0) of a
    one-axis belief on a bare photodiode."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0)
    out = []
    for r in residuals:
        t._learn_fading(Reading(v_d=math.exp(r), psi_deg=(0.0,), extra_variance=1e-6), 0.0)
        out.append(t.scan_fading)
    return np.array(out)


def test_a_burst_of_unexplained_samples_is_not_read_as_fading():
    """White fading of log-variance 0.01 (scan_fading, half a turn's mean square difference:
    0.01), and every 40 periods 4 samples 1.5 above what the posterior explains (a
    transmitter over a lens's edge): the running mean square read them as fading 23 times
    stronger (0.23 over periods 200-600, four seeds); clipped at 9 times the window's robust
    mean square, 0.044."""
    read = []
    for seed in range(4):
        rng = np.random.default_rng(seed)
        k = np.arange(600)
        residuals = 0.1 * rng.standard_normal(600) + np.where(k % 40 < 4, 1.5, 0.0)
        read.append(_scan_fading(residuals)[200:])
    assert float(np.mean(read)) < 0.08


@pytest.mark.parametrize("coherence, log_variance", [(0.0, 0.2), (15.0, 0.25), (2.0, 0.34)])
def test_log_normal_fading_is_still_measured_at_its_variance(coherence, log_variance):
    """Log V an AR(1) of ``log_variance`` and ``coherence`` periods (0: white; 2: the strong
    scintillation's 0.2 s, sigma_I^2 = 0.4 -> ln 1.4): scan_fading within 10 % of half the
    mean square difference over a turn, var (1 - rho^m), over periods 200-600, four seeds."""
    rho = math.exp(-1.0 / coherence) if coherence > 0.0 else 0.0
    truth = log_variance * (1.0 - rho ** FADING_LAG)
    read = []
    for seed in range(4):
        rng = np.random.default_rng(seed)
        x, residuals = 0.0, []
        for _ in range(600):
            x = rho * x + math.sqrt((1.0 - rho * rho) * log_variance) * rng.standard_normal()
            residuals.append(x)
        read.append(_scan_fading(residuals)[200:])
    assert float(np.mean(read)) == pytest.approx(truth, rel=0.1)


def test_the_clips_constants_against_scipy():
    """The median of a chi-square of one degree, and the clipped mean's share of the true one
    for a Gaussian difference: E[min(X, c)] = P(chi2_3 < c) + c P(chi2_1 > c), c = 9 (the
    clip at 9 robust mean squares, the median's own noise aside)."""
    assert CHI2_1_MEDIAN == pytest.approx(stats.chi2.ppf(0.5, 1), rel=1e-15)
    share = stats.chi2.cdf(FADING_CLIP, 3) + FADING_CLIP * stats.chi2.sf(FADING_CLIP, 1)
    assert share == pytest.approx(0.995, abs=5e-4)
    assert 1.0 / stats.chi2.sf(FADING_CLIP, 1) == pytest.approx(370.0, rel=0.01)


def test_the_metrics_say_the_belief_estimates_the_fading_and_every_kind_says_something():
    """metrics.json's ``estimator_fading`` for the belief, a kind without the ``fading``
    choice that learns the fading online: "estimated" (a fading it measured on turbulence,
    not the channel's sigma_I^2); every shipped kind's is one of the modes, none null."""
    run = uwoc_mj.simulate("turbulence", duration_s=0.5, overrides={"estimator.kind": "belief"})
    assert not hasattr(run.scenario.estimator, "fading")
    assert run.metrics["estimator_fading"] == "estimated"
    for kind in TRACKERS.names():
        assert fading_treatment(TRACKERS.config(kind)()) in FADING_MODES, kind


def _gapped(kernel: str, lit) -> BeliefTracker:
    """A one-axis belief on a bare photodiode (a stop inside the stage's reach: its darks
    leave a gap, ``_dark_residual``) fed residuals ``lit`` (None: a dark sample)."""
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      kernel=kernel)
    assert t.defers_darks
    for r in lit:
        if r is None:
            t._dark_residual()
        else:
            t._learn_fading(Reading(v_d=math.exp(r), psi_deg=(0.0,), extra_variance=1e-6),
                            0.0)
    return t


def _one_dark_a_turn(n: int, seed: int = 0) -> list:
    """n periods of white log-fading (std 0.1), the turn's far point (one period a turn,
    the same point of every turn) dark."""
    rng = np.random.default_rng(seed)
    return [None if k % FADING_LAG == FADING_LAG - 1 else 0.1 * float(rng.standard_normal())
            for k in range(n)]


def test_a_dark_far_point_each_turn_leaves_the_fading_measured():
    """A turn whose far point is past the stop every turn (fresh18's s03): the dark sample is
    a gap in the residuals, the lit samples a turn apart still compared, so the fading is
    measured (its prior's weight falls to FADING_MEASURED_WEIGHT) and read at its variance:
    white log-fading of variance 0.01, half a turn's mean square difference 0.01 (within 25 %
    over periods 200-600). Emptied at each dark sample (as until 25 Dec 2026) no difference
    a turn apart is ever taken, and the fading stays unmeasured."""
    read = []
    t = _gapped("c", [])
    for k, r in enumerate(_one_dark_a_turn(600)):
        if r is None:
            t._dark_residual()
        else:
            t._learn_fading(Reading(v_d=math.exp(r), psi_deg=(0.0,), extra_variance=1e-6),
                            0.0)
        if k >= 200:
            read.append(t.scan_fading)
    assert t._turn_fading()[1]
    assert float(np.mean(read)) == pytest.approx(0.01, rel=0.25)
    emptied = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0)
    for r in _one_dark_a_turn(600):
        if r is None:
            emptied._residuals = []
        else:
            emptied._learn_fading(Reading(v_d=math.exp(r), psi_deg=(0.0,),
                                          extra_variance=1e-6), 0.0)
    assert not emptied._turn_fading()[1]


def test_the_compiled_fading_takes_the_gaps_as_the_python_reference_bit_for_bit():
    """belief_module.c's ``fading`` against ``_fading_python`` on residuals with dark gaps
    (one a turn, and runs of several): the same residuals, D_1, D_m, walk, white part and
    the prior's weight, bit for bit."""
    rng = np.random.default_rng(3)
    lit = [None if rng.uniform() < 0.15 or 40 <= k < 52 else 0.3 * float(rng.standard_normal())
           for k in range(300)] + _one_dark_a_turn(200, seed=1)
    c, ref = _gapped("c", lit), _gapped("numpy", lit)
    assert c._native is not None and ref._native is None
    assert any(math.isnan(r) for r in c._residuals)
    np.testing.assert_array_equal(c._residuals, ref._residuals)
    for name in ("_d1", "_dm", "walk_L", "white", "scan_fading", "_d1_prior_weight"):
        assert getattr(c, name) == getattr(ref, name), name
    assert c._squares == ref._squares
