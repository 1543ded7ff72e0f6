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
