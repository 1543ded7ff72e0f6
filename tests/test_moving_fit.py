"""The first-light fit of a moving transmitter (supervisor.fit_moving_light), against the
still fit and a brute-force score over the same grid."""

import math

import numpy as np
import pytest

from uwoc_mj.tracking import supervisor
from uwoc_mj.tracking.supervisor import (
    FitSample,
    ResponseTable,
    chi2_quantile,
    fit_first_light,
    fit_moving_light,
)


def _lens(half_fov_deg=1.0, edge_deg=0.3):
    """A lens's relative response: 1 out to hf - edge, falling linearly to 0 at hf + edge."""
    def g(theta):
        return float(np.clip((half_fov_deg + edge_deg - theta) / (2 * edge_deg), 0.0, 1.0))
    return g


def _moving_samples(phi_last, rate, x1, g, radius, n=8, noise=0.0, rng=None, n_axes=2):
    """One turn of a circle of ``radius`` with the gimbal still and the bearing moving at
    ``rate`` (deg per sample, belief.py's sign: phi = G - b falls as b rises), the error at
    the last sample ``phi_last``."""
    out = []
    for j in range(n):
        w = 2 * math.pi * j / n
        psi = (radius * math.cos(w), radius * math.sin(w) if n_axes == 2 else 0.0)
        phi = [phi_last[a] + rate[a] * (n - 1 - j) for a in range(n_axes)]
        theta = math.hypot(*[phi[a] + psi[a] for a in range(n_axes)])
        v = x1 * g(theta) + (rng.normal() * noise if rng is not None else 0.0)
        out.append(FitSample(v_d=max(v, 0.0), psi_deg=psi[:n_axes], gimbal_deg=(0.0,) * n_axes,
                             qpd=None, variance=max(noise, 1e-4) ** 2))
    return out


@pytest.mark.parametrize("phi_last, rate", [((-1.0, 0.2), (0.2, 0.05)),
                                            ((0.8, -0.4), (-0.15, 0.1)),
                                            ((0.1, 0.9), (0.0, -0.2))])
def test_a_moving_transmitter_is_found_at_the_last_sample_with_its_rate(phi_last, rate):
    g = _lens()
    table = ResponseTable(g, 20.0)
    rng = np.random.default_rng(3)
    samples = _moving_samples(phi_last, rate, 40.0, g, 0.8, noise=0.05, rng=rng)
    still = fit_first_light(samples, table, 2, 1.0)
    moving = fit_moving_light(samples, table, 2, 1.0, 0.4, 0.025)
    # Within two of its own spreads (a turn whose last samples are dark leaves a region
    # beyond the edge, 0.29 deg wide in the second case) and never far.
    err = math.hypot(moving.phi_deg[0] - phi_last[0], moving.phi_deg[1] - phi_last[1])
    assert err < min(max(0.2, 2.0 * moving.phi_std_deg), 0.6)
    rate_err = math.hypot(moving.rate_deg[0] - rate[0], moving.rate_deg[1] - rate[1])
    assert rate_err < min(max(0.05, 2.0 * moving.rate_std_deg), 0.1)
    assert moving.x1 == pytest.approx(40.0, rel=0.1)
    # The grid holds the still fit's points at rate 0: its best is never worse.
    assert moving.score <= still.score + 1e-9
    if math.hypot(*rate) > 0.1:  # a clear motion: the still fit misreads, and loses the test
        assert math.hypot(still.phi_deg[0] - phi_last[0],
                          still.phi_deg[1] - phi_last[1]) > err
        assert still.score - moving.score > chi2_quantile(supervisor.MOVING_FIT_P, 2)


def test_a_still_transmitter_seldom_passes_the_moving_fits_test():
    """A still transmitter's turns, noisy: the moving fit's better score stays under the
    chi-square's quantile in nearly every turn (the test's 1e-3, with the grid's points for
    the two extra parameters: allow two in 60), and its rate is near 0."""
    g = _lens()
    table = ResponseTable(g, 20.0)
    rng = np.random.default_rng(5)
    passed, rates = 0, []
    for _ in range(60):
        phi = rng.uniform(-0.5, 0.5, size=2)
        samples = _moving_samples(phi, (0.0, 0.0), 40.0, g, 0.8, noise=0.4, rng=rng)
        still = fit_first_light(samples, table, 2, 1.0)
        moving = fit_moving_light(samples, table, 2, 1.0, 0.4, 0.025)
        passed += still.score - moving.score > chi2_quantile(supervisor.MOVING_FIT_P, 2)
        rates.append(math.hypot(*moving.rate_deg))
    assert passed <= 2
    assert float(np.median(rates)) < 0.05


def _brute_force(samples, table, n_axes, axis, rates):
    """The best score and its (p, omega) over the full grid, one point at a time."""
    j_count = len(samples)
    centre = 0.5 * (j_count - 1)
    g_last = samples[-1].gimbal_deg
    vmax = max(s.v_d for s in samples)
    best = (math.inf, None)
    grid = [(p, w) for p in axis for w in rates]
    points = grid if n_axes == 1 else [(a, b) for a in grid for b in grid]
    for point in points:
        axes = [point] if n_axes == 1 else list(point)
        gs, vs, ws = [], [], []
        for j, s in enumerate(samples):
            ang = [axes[a][0] + s.gimbal_deg[a] - g_last[a] + s.psi_deg[a]
                   + axes[a][1] * (centre - j) for a in range(n_axes)]
            gs.append(table.at(math.sqrt(sum(x * x for x in ang))))
            vs.append(s.v_d)
            ws.append(1.0 / (max(s.variance, 1e-30) + (supervisor.FIT_SIGNAL_CHANGE * vmax) ** 2))
        den = sum(w * x * x for w, x in zip(ws, gs, strict=True))
        x1 = max(sum(w * v * x for w, v, x in zip(ws, vs, gs, strict=True)) / max(den, 1e-300),
                 0.0)
        score = sum(w * (v - x1 * x) ** 2 for w, v, x in zip(ws, vs, gs, strict=True))
        if score < best[0]:
            best = (score, axes)
    return best


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_moving_fits_best_score_is_the_brute_force_one(n_axes):
    g = _lens()
    table = ResponseTable(g, 20.0)
    rng = np.random.default_rng(7)
    samples = _moving_samples((0.6, -0.3)[:n_axes], (-0.2, 0.1)[:n_axes], 30.0, g, 0.8,
                              noise=0.1, rng=rng, n_axes=n_axes)
    span, step = 0.3, 0.1  # a coarse grid: the brute force stays quick
    moving = fit_moving_light(samples, table, n_axes, 1.0, span, step)
    _, _, _, _, grid_step, axis = supervisor._fit_inputs(samples, n_axes, 1.0, None)
    rates = step * np.arange(-3, 4)
    score, _ = _brute_force(samples, table, n_axes, axis, rates)
    assert moving.score == pytest.approx(score, rel=1e-9, abs=1e-12)


def _supervisor(half_fov_deg=1.0):
    """A two-axis belief and its supervisor on the test lens (for the decision's numbers:
    the table, the axes, the half field of view, the rates the belief asks for)."""
    from uwoc_mj.tracking.belief import BeliefTracker
    from uwoc_mj.tracking.supervisor import Supervisor
    from uwoc_mj.tracking.trackers import make_tracker_controllers

    g = _lens(half_fov_deg)
    tracker = BeliefTracker(n_axes=2, half_fov_deg=half_fov_deg, response=g, scan_reach_deg=5.0)
    return Supervisor(tracker, make_tracker_controllers(tracker), None, n_axes=2,
                      half_fov_deg=half_fov_deg, response=g, rate_limit_deg=27.5,
                      search_after_periods=20, fit_periods=8, fit_at_start=True), g


def _decide(sup, samples):
    args = (samples, sup.table, 2, sup.half_fov)
    still = fit_first_light(*args)
    moving = fit_moving_light(*args, sup._fit_rate * sup.half_fov,
                              supervisor.MOVING_FIT_STEP_FOVS * sup.half_fov)
    return sup._moving_fit_taken(still, moving, samples), still, moving


def test_a_fast_rate_is_taken_a_slow_one_and_the_fadings_pattern_are_not():
    sup, g = _supervisor()
    assert sup._fit_rate == pytest.approx(0.4)  # the belief on a lens asks for the moving fit
    rng = np.random.default_rng(11)
    # A sway at 0.2 h a period, well over the bound and read from a clean turn: taken.
    fast = _moving_samples((-0.6, 0.1), (0.2, 0.05), 40.0, g, 0.8, noise=0.05, rng=rng)
    assert _decide(sup, fast)[0]
    # A motion at 0.11 h a period, read as such and past the chi-square's test, but under
    # MOVING_FIT_MIN_FOVS (the half field of view is 1 deg): the still fit stands.
    slow = _moving_samples((-0.6, 0.1), (0.11, 0.0), 40.0, g, 0.8, noise=0.05, rng=rng)
    taken, still, moving = _decide(sup, slow)
    assert not taken and still.score - moving.score > chi2_quantile(supervisor.MOVING_FIT_P, 2)
    assert max(abs(r) for r in moving.rate_deg) < supervisor.MOVING_FIT_MIN_FOVS
    # A still transmitter under strong log-normal fading (sigma of log V 0.5, fresh every
    # sample): the chi-square's test, which takes the spread as the noise's and the 5 %
    # model error's, passes a fast rate in many turns (10 of 20 here); the F test, which
    # does not take the spread as known, refuses them all.
    chi2_only, taken = 0, 0
    for _ in range(20):
        phi = rng.uniform(-0.3, 0.3, size=2)
        samples = _moving_samples(phi, (0.0, 0.0), 40.0, g, 0.8, rng=rng)
        samples = [FitSample(v_d=s.v_d * math.exp(0.5 * rng.standard_normal()),
                             psi_deg=s.psi_deg, gimbal_deg=s.gimbal_deg, qpd=None,
                             variance=s.variance) for s in samples]
        ok, still, moving = _decide(sup, samples)
        fast_rate = max(abs(r) for r in moving.rate_deg) >= supervisor.MOVING_FIT_MIN_FOVS
        chi2_only += fast_rate and still.score - moving.score > chi2_quantile(
            supervisor.MOVING_FIT_P, 2)
        taken += ok
    assert chi2_only >= 5 and taken == 0


def test_a_still_fit_within_the_quantile_never_leaves_a_moving_fit_to_take(monkeypatch):
    """_finish_fit makes the moving fit only where the still fit scores above the chi-square
    quantile _moving_fit_taken asks it to be bettered by: sound only because a moving fit's
    score is never negative. Over turns of moving and still transmitters, noisy and not, on
    one axis and two: every moving score >= 0, and no still fit within the quantile has a
    moving fit that _moving_fit_taken would take."""
    g = _lens()
    table = ResponseTable(g, 20.0)
    rng = np.random.default_rng(11)
    sup = supervisor.Supervisor.__new__(supervisor.Supervisor)
    within = 0
    for trial in range(80):
        n_axes = 1 + trial % 2
        sup.n_axes, sup.half_fov, sup.qpd_table = n_axes, 1.0, None
        phi = tuple(rng.uniform(-0.8, 0.8, size=n_axes))
        rate = tuple(rng.uniform(-0.3, 0.3, size=n_axes) * (trial % 3 != 0))
        samples = _moving_samples(phi, rate, 40.0, g, 0.8, noise=float(rng.uniform(0.01, 0.5)),
                                  rng=rng, n_axes=n_axes)
        if sum(s.v_d > 0.0 for s in samples) == 0:
            continue
        still = fit_first_light(samples, table, n_axes, 1.0)
        moving = fit_moving_light(samples, table, n_axes, 1.0, 0.4, 0.025)
        if still is None or moving is None:
            continue
        assert moving.score >= 0.0
        if still.score <= chi2_quantile(supervisor.MOVING_FIT_P, n_axes):
            within += 1
            assert not sup._moving_fit_taken(still, moving, samples)
    assert within >= 10  # the shortcut's side is exercised
