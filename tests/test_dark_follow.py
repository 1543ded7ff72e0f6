"""The dark follow (uwoc_mj/tracking/dark_follow.py): light lost while a quadrant detector's
belief tracks a transmitter walking past the beam's cone, the gimbal follows the last lit
posterior's bearing and rate (docs/history/zoo.md, "What a receiver can do in the dark")."""

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking import belief as belief_module
from uwoc_mj.tracking import dark_follow
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.supervisor import COAST, TRACK


def test_the_prediction_steps_by_the_rate_and_decays_it():
    gimbal = [0.5, -1.0]
    f = dark_follow.DarkFollow([1.0, 2.0], [0.1, -0.2], 0.1, lambda: gimbal)
    a = math.exp(-0.1 / dark_follow.TAU_S)
    f.step()
    f.step()
    assert f.bearing == pytest.approx([1.0 + 0.1 * (1 + a), 2.0 - 0.2 * (1 + a)], abs=1e-15)
    assert f.rate == pytest.approx([0.1 * a * a, -0.2 * a * a], abs=1e-15)
    u = f.command([0.05, 0.0])
    g = dark_follow.GAIN
    assert u == pytest.approx([0.1 * a * a + g * (f.bearing[0] - 0.5) - 0.05,
                               -0.2 * a * a + g * (f.bearing[1] + 1.0)], abs=1e-15)


def _walk_past() -> dict:
    """A quadrant detector 5 m from a 2.5 deg laser whose hull runs sideways at 5 cm/s
    holding its attitude: its beam leaves the receiver after 11.5 s, the bearing walks on."""
    return {"name": "walk_past", "seed": 5, "duration_s": 25.0,
            "water": {"preset": "clear_ocean"},
            "transmitter": {"position_m": [5.0, 0.0, 2.0], "wavelength_nm": 530.0,
                            "beam": "gaussian", "divergence_deg": 2.5, "beam_waist_m": 1.5e-3,
                            "optical_power_w": 0.1,
                            "drift": {"kind": "path", "waypoints_m": [[5.0, 3.0, 2.0]],
                                      "speed_m_s": 0.05, "loop": False}},
            "receiver": {"optics": "quadrant", "focal_length_m": 0.0195,
                         "detector_diameter_m": 0.0019, "spot_diameter_m": 0.00021,
                         "aperture_diameter_m": 0.0134, "axes": ["pan", "tilt"],
                         "initial_pan_deg": 0.0},
            "channel": {"model": "physical"}, "estimator": {"kind": "belief"},
            "controller": {"kind": "lqr"}}


def _zoo():
    """benchmarks/zoo.py, imported (its in-view level and light at the receiver)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "zoo_bench", Path(__file__).resolve().parents[1] / "benchmarks" / "zoo.py")
    zoo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(zoo)
    return zoo


def _dark_in_view(monkeypatch, follows: bool) -> tuple[float, np.ndarray]:
    zoo = _zoo()
    if not follows:
        monkeypatch.setattr(BeliefTracker, "follows_in_dark", property(lambda self: False))
    run = uwoc_mj.simulate(_walk_past())
    lit = zoo.light_at_receiver(run.trace, run.scenario)
    seen = run.trace["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    return float(seen[~lit].mean()), run.trace["lock_state"][~lit]


def test_a_transmitter_walked_past_the_cone_is_followed_in_the_dark(monkeypatch):
    followed, states = _dark_in_view(monkeypatch, True)
    held, _ = _dark_in_view(monkeypatch, False)
    # Measured (25 Dec 2026): in view 0.81 of the dark periods followed, 0.40 held.
    assert followed > held + 0.3
    # The follow coasts the tracker (the first dark periods of the trace's light are above
    # the tracker's own signal threshold: tracked): no search, no hold, no fit.
    assert set(np.unique(states).astype(int)) == {TRACK, COAST}


# ---- the walk learnt from the lit periods (dark_follow.fit_walk) ----------------------------

def _ou_bearings(rng, n, period_s, tau_s, sigma, noise, axes=2):
    """Bearings (n, axes) of an OU velocity (std sigma deg/s, correlation time tau_s) summed
    each period, b_k = b_k-1 + T v_k, plus white noise: drawn here, apart from the fit's
    own model."""
    a = math.exp(-period_s / tau_s)
    v = np.empty((n, axes))
    v[0] = sigma * rng.standard_normal(axes)
    for k in range(1, n):
        v[k] = a * v[k - 1] + sigma * math.sqrt(1.0 - a * a) * rng.standard_normal(axes)
    return np.cumsum(v * period_s, axis=0) + noise * rng.standard_normal((n, axes))


def test_the_walks_likelihood_is_the_dense_gaussians():
    # The Kalman filter's profile likelihood against the covariance of the samples' changes
    # from the first written out (the bearing's sum of the OU's velocities, its noise),
    # scipy's multivariate normal at the variance's maximum likelihood, with a gap.
    from scipy.stats import multivariate_normal

    rng = np.random.default_rng(3)
    period = 0.1
    ks = [0, 1, 2, 3, 5, 6, 9, 10, 11, 12, 13, 15, 16, 17, 18, 19, 20, 22, 23, 24]
    b = _ou_bearings(rng, 25, period, 2.0, 0.7, 0.05, axes=1)[ks]
    ll, var = dark_follow.walk_likelihood(ks, b, period)
    z = b[1:, 0] - b[0, 0]
    steps = np.asarray(ks)
    for i_tau in (3, 20, 40):
        for i_r in (0, 6, 12):
            tau = dark_follow.WALK_TAU_GRID_S[i_tau]
            r = dark_follow.WALK_NOISE_GRID_S[i_r]
            a = math.exp(-period / tau)
            lags = np.arange(steps[-1] + 1)
            cv = a ** np.abs(lags[:, None] - lags[None, :])  # the velocity's, sigma = 1
            # b_k - b_0 = T (v_0 + ... + v_k-1)
            s = np.zeros((len(ks) - 1, steps[-1]))
            for row, k in enumerate(steps[1:]):
                s[row, :k] = period
            cov = s @ cv[:-1, :-1] @ s.T + r * r * (np.eye(len(z)) + 1.0)
            sigma2 = float(z @ np.linalg.solve(cov, z)) / len(z)
            dense = multivariate_normal(np.zeros(len(z)), sigma2 * cov).logpdf(z)
            dense += 0.5 * len(z) * math.log(2.0 * math.pi)  # the filter leaves out 2 pi
            assert ll[i_tau, i_r, 0] == pytest.approx(dense, rel=1e-9, abs=1e-9)
            assert var[i_tau, i_r, 0] == pytest.approx(sigma2, rel=1e-9)


@pytest.mark.parametrize("tau_s", [1.5, 4.0])
def test_the_walks_time_and_step_are_found_within_their_stated_uncertainty(tau_s):
    # 16 records of 120 s, 0.1 s periods, two axes (0.5 and 0.3 deg/s), 0.03 deg of noise:
    # the truth inside the stated interval (one std) in at least half of them, inside
    # three times its half-widths in all but one, the estimates' median within 20 %.
    rng = np.random.default_rng(11)
    sigma = (0.5, 0.3)
    inside = inside3 = sig_inside = 0
    ratios = []
    n = 16
    for _ in range(n):
        b = np.stack([_ou_bearings(rng, 1200, 0.1, tau_s, s, 0.03, axes=1)[:, 0]
                      for s in sigma], axis=1)
        fit = dark_follow.fit_walk(range(1200), b, 0.1)
        assert fit is not None
        ratios.append(fit.tau_s / tau_s)
        inside += fit.tau_lo_s <= tau_s <= fit.tau_hi_s
        inside3 += (fit.tau_s - 3 * (fit.tau_s - fit.tau_lo_s) <= tau_s
                    <= fit.tau_s + 3 * (fit.tau_hi_s - fit.tau_s))
        sig_inside += all(lo <= s <= hi for lo, s, hi in
                          zip(fit.sigma_lo_deg_s, sigma, fit.sigma_hi_deg_s, strict=True))
        assert fit.noise_deg == pytest.approx((0.03, 0.03), rel=0.3)
    assert inside >= n // 2
    assert inside3 >= n - 1
    assert sig_inside >= n // 2
    assert 0.8 < float(np.median(ratios)) < 1.2


def test_thin_or_unbounded_data_keep_the_prior():
    rng = np.random.default_rng(5)
    walks = dark_follow.WalkHistory()
    for k, row in enumerate(_ou_bearings(rng, dark_follow.WALK_MIN_POINTS - 1, 0.1, 3.0,
                                         0.5, 0.03)):
        walks.add(k, row)
    assert dark_follow.learnt_tau_s(walks, 0.1) == dark_follow.TAU_S
    assert dark_follow.learnt_tau_s(None, 0.1) == dark_follow.TAU_S
    # A constant rate (a walk far slower than the record) does not bound tau: the prior.
    line = [[0.01 * k + 1e-4 * rng.standard_normal()] for k in range(600)]
    assert dark_follow.fit_walk(range(600), line, 0.1) is None


def test_a_learnt_walk_sets_the_decay_and_is_refitted_only_every_so_many_bearings():
    rng = np.random.default_rng(7)
    walks = dark_follow.WalkHistory()
    rows = _ou_bearings(rng, 800, 0.1, 2.0, 0.5, 0.03)
    for k, row in enumerate(rows[:600]):
        walks.add(k, row)
    fit = dark_follow.fit_walk(range(600), rows[:600], 0.1)
    assert fit is not None
    assert dark_follow.learnt_tau_s(walks, 0.1) == fit.tau_s
    first = walks.fit(0.1)
    assert first == fit
    follow = dark_follow.DarkFollow([0.0], [0.1], 0.1, lambda: [0.0],
                                    tau_s=dark_follow.learnt_tau_s(walks, 0.1))
    assert follow.decay == math.exp(-0.1 / fit.tau_s)
    for k in range(600, 600 + dark_follow.WALK_REFIT - 1):
        walks.add(k, rows[k])
    assert walks.fit(0.1) is first  # the last fit, reused
    walks.add(600 + dark_follow.WALK_REFIT - 1, rows[600 + dark_follow.WALK_REFIT - 1])
    assert walks.fit(0.1) is not first


def test_the_walk_filters_rate_is_the_truths_within_its_std():
    # 24 records of 60 s (tau 3 s, 0.5 deg/s, 0.03 deg of noise): the filter's velocity
    # after the last sample against the velocity that moves the bearing on (the generator's
    # next, a v_last: its own draw left out), within two stds in at least 80 % of them, the
    # std under half the walk's own.
    rng = np.random.default_rng(13)
    a = math.exp(-0.1 / 3.0)
    within, n = 0, 24
    for _ in range(n):
        v = np.empty(600)
        v[0] = 0.5 * rng.standard_normal()
        for k in range(1, 600):
            v[k] = a * v[k - 1] + 0.5 * math.sqrt(1 - a * a) * rng.standard_normal()
        b = np.cumsum(v * 0.1) + 0.03 * rng.standard_normal(600)
        rate, std = dark_follow.walk_rate(range(600), b[:, None], 0.1)
        assert std[0] < 0.25
        within += abs(rate[0] - a * v[-1]) < 2.0 * math.hypot(std[0], 0.5 * math.sqrt(1 - a * a))
    assert within >= 0.8 * n


def test_the_follows_rate_is_the_two_rates_weighted_by_their_inverse_variances():
    rng = np.random.default_rng(17)
    walks = dark_follow.WalkHistory()
    rows = _ou_bearings(rng, 300, 0.1, 3.0, 0.5, 0.03)
    for k, row in enumerate(rows):
        walks.add(k, row)
    rate, std = dark_follow.walk_rate(range(300), rows, 0.1)
    omega, var = [0.02, -0.01], [0.004, 1e-4]
    got = dark_follow.fused_rate(omega, var, walks, 0.1)
    for a in range(2):
        w2, v2 = rate[a] * 0.1, (std[a] * 0.1) ** 2
        assert got[a] == pytest.approx((omega[a] / var[a] + w2 / v2) / (1 / var[a] + 1 / v2),
                                       rel=1e-12)
    assert dark_follow.fused_rate(omega, var, None, 0.1) == omega
    assert dark_follow.fused_rate(omega, var, dark_follow.WalkHistory(), 0.1) == omega


def _fading_still() -> dict:
    """The quadrant of :func:`_walk_past` 20 m from a still transmitter of 10 uW under
    strong scintillation (index 1, 1 s coherence): the light fades below the tracker's
    level about half the time (zoo.light_at_receiver 0.52, measured) while the bearing
    stays where it was."""
    table = _walk_past()
    del table["transmitter"]["drift"]
    table["duration_s"] = 60.0
    table["seed"] = 1
    table["transmitter"].update({"position_m": [20.0, 0.0, 2.0], "optical_power_w": 1e-5})
    table["channel"].update({"scintillation_index": 1.0, "coherence_time_s": 1.0})
    return table


def test_a_fade_with_the_transmitter_still_is_not_walked_away_from(monkeypatch):
    # A fade is not a bearing leaving the cone: the follow runs through the fades (they
    # are light lost while sure) and must keep the gimbal where a still gimbal keeps the
    # transmitter, in view all the run.
    from uwoc_mj.scenario import STILL_GIMBAL

    zoo = _zoo()
    steps = []
    step = dark_follow.DarkFollow.step
    monkeypatch.setattr(dark_follow.DarkFollow, "step",
                        lambda self: (steps.append(list(self.gimbal)), step(self))[1])
    starts = []
    fuse = belief_module.fused_rate
    monkeypatch.setattr(belief_module, "fused_rate", lambda omega, var, walks, period: (
        starts.append((list(omega), fuse(omega, var, walks, period))), starts[-1][1])[1])
    run = uwoc_mj.simulate(_fading_still())
    still = uwoc_mj.simulate(_fading_still(), overrides=STILL_GIMBAL)
    seen = run.trace["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    seen_still = still.trace["pointing_loss_db"] < zoo.IN_VIEW_LOSS_DB
    lit = zoo.light_at_receiver(run.trace, run.scenario)
    assert 0.2 < lit.mean() < 0.8  # the fades are dark
    assert len(steps) > 20  # and followed
    assert seen.mean() >= seen_still.mean()
    assert seen.all()
    # The walk learnt from the sure bearings of a still bearing pulls the follow's rate
    # toward 0 (measured 25 Dec 2026: mean |rate| 0.0078 the rate filters', 0.0035 fused).
    own = np.abs([o for o, _ in starts]).mean()
    fused = np.abs([f for _, f in starts]).mean()
    assert fused < 0.7 * own
