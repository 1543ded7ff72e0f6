"""The joint pan + tilt EKF: Jacobian, reduction to the paper's filter, an independent numpy
implementation, the closed loop, and why the tilt scan is a quarter period behind pan."""

import math

import numpy as np
import pytest

from uwoc_mj.shapes import DEG
from uwoc_mj.tracking.abstract import run_paper_plant
from uwoc_mj.tracking.control import DEFAULT_GAINS, StateFeedback, make_controller
from uwoc_mj.tracking.paper_ekf import SCAN_SEQUENCE_DEG, EKFSettings, PaperEKF
from uwoc_mj.tracking.paper_tracker import PaperTracker
from uwoc_mj.tracking.readings import REFERENCE_X1_V
from uwoc_mj.tracking.two_axis_ekf import (
    A_TWO_AXIS,
    B_TWO_AXIS,
    X1_RATE_Q_V2,
    TwoAxisEKF,
    TwoAxisEKFSettings,
    scan_observability_matrix,
    two_axis_measurement,
    two_axis_measurement_jacobian,
    two_axis_scan,
)

#: The embodied one-axis defaults (scenario.Estimator) on both axes, x1 nearly steady.
STEADY_X1 = TwoAxisEKFSettings(x0=(5.0, 0.0, 0.0, 0.0, 0.0),
                               p0_diag=(1.0, 100.0, 0.01, 100.0, 0.01),
                               q_diag=(1e-6, 1e-4, 1e-4, 1e-4, 1e-4), r_diag=(1e-3, 1e-3))
Q_SYS_RATES = (0.0, 0.0, 1e-4, 0.0, 1e-4)
R_SYS = 1e-3


def _lqr_pair():
    return tuple(make_controller("lqr", DEFAULT_GAINS["lqr"]) for _ in range(2))


def _rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.mark.parametrize("n", [5, 6])
def test_jacobian_matches_central_differences_of_h_in_degrees(n):
    rng = np.random.default_rng(1)
    for _ in range(50):
        x = np.array([rng.uniform(1, 8), *rng.uniform(-20, 20, 1), *rng.uniform(-3, 3, 1),
                      *rng.uniform(-20, 20, 1), *rng.uniform(-3, 3, 1),
                      *rng.uniform(-0.3, 0.3, 1)])[:n]
        u, psi, psi_prev = rng.uniform(-1, 1, 2), rng.uniform(-10, 10, 2), rng.uniform(-10, 10, 2)
        jac = two_axis_measurement_jacobian(x, u, psi, psi_prev)
        assert jac.shape == (2, n)
        numeric = np.empty((2, n))
        for j in range(n):
            step = np.zeros(n)
            step[j] = 1e-6
            numeric[:, j] = (two_axis_measurement(x + step, u, psi, psi_prev)
                             - two_axis_measurement(x - step, u, psi, psi_prev)) / 2e-6
        np.testing.assert_allclose(jac, numeric, rtol=1e-6, atol=1e-9)


def test_measurement_is_the_paper_one_axis_h_when_tilt_is_zero():
    x = np.array([5.0, 7.0, 0.5, 0.0, 0.0])
    h = two_axis_measurement(x, np.array([0.2, 0.0]), np.array([-4.0, 0.0]),
                             np.array([-2.0, 0.0]))
    assert h[0] == pytest.approx(5.0 * math.cos(3.0 * DEG))
    assert h[1] == pytest.approx(5.0 * math.cos((7.0 - 0.5 + 0.2 - 2.0) * DEG))


def test_joint_filter_with_tilt_held_at_zero_reduces_to_paper_ekf():
    one_axis = EKFSettings(x0=(5.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01),
                           q_diag=(1e-4, 1e-3, 1e-4), r_diag=(1e-3, 1e-3))
    run = run_paper_plant(PaperEKF(one_axis), [StateFeedback((0.1287, 0.5764))],
                          (5.0, 6.0, 0.0), 120, (1e-4, 0.0, 1e-4), R_SYS,
                          np.random.default_rng(4))
    tiny = 1e-12
    joint = TwoAxisEKF(TwoAxisEKFSettings(
        x0=(5.0, 0.0, 0.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01, tiny, tiny),
        q_diag=(1e-4, 1e-3, 1e-4, tiny, tiny), r_diag=(1e-3, 1e-3)))
    paper = PaperEKF(one_axis)
    estimates = []
    for k in range(120):
        u_prev = run.u[k - 1] if k else 0.0
        paper.step(run.v_d[k], u_prev, run.psi_deg[k])
        estimates.append(joint.step(run.v_d[k], (u_prev, 0.0), (run.psi_deg[k], 0.0)))
    estimates = np.array(estimates)
    # Exact in practice: the tilt columns of C are zero at phi_t_hat = 0, so no gain reaches tilt.
    np.testing.assert_allclose(estimates[:, :3], run.x_hat, rtol=0, atol=1e-10)
    np.testing.assert_allclose(joint.P[:3, :3], paper.P, rtol=1e-9, atol=1e-15)
    assert np.max(np.abs(estimates[:, 3:])) < 1e-10
    assert abs(run.x[-1, 1]) < 3.0  # LQR did steer pan from 6 deg: the match is not trivial


def _numpy_joint_ekf(settings, run):
    """The joint equations written out without filterpy, with eq. 20's (I - K C) P."""
    x = np.array(settings.x0, float)
    P = np.diag(settings.p0_diag)
    Q, R = np.diag(settings.q_diag), np.diag(settings.r_diag)
    F = np.eye(5)
    F[1, 2] = F[3, 4] = 1.0
    out = []
    for k, (v_d, psi) in enumerate(zip(run.v_d, run.psi_deg, strict=True)):
        angles = [((x[1] + psi[0]) * DEG, (x[3] + psi[1]) * DEG)]
        if k > 0:
            u, psi_prev = run.u[k - 1], run.psi_deg[k - 1]
            x = F @ x + np.array([0.0, 0.0, u[0], 0.0, u[1]])
            P = F @ P @ F.T + Q
            angles = [((x[1] + psi[0]) * DEG, (x[3] + psi[1]) * DEG),
                      ((x[1] - x[2] + u[0] + psi_prev[0]) * DEG,
                       (x[3] - x[4] + u[1] + psi_prev[1]) * DEG)]
        yhat, C = [], []
        for row, (a, b) in enumerate(angles):
            yhat.append(x[0] * math.cos(a) * math.cos(b))
            d_a = -x[0] * math.sin(a) * math.cos(b) * DEG
            d_b = -x[0] * math.cos(a) * math.sin(b) * DEG
            rate = -1.0 if row else 0.0
            C.append([math.cos(a) * math.cos(b), d_a, rate * d_a, d_b, rate * d_b])
        C, yhat = np.array(C), np.array(yhat)
        y = np.array([v_d, run.v_d[k - 1]])[: len(yhat)]
        r = R[: len(yhat), : len(yhat)]
        K = P @ C.T @ np.linalg.inv(C @ P @ C.T + r)
        x = x + K @ (y - yhat)
        P = (np.eye(5) - K @ C) @ P
        out.append(x.copy())
    return np.array(out)


def test_filterpy_joint_ekf_equals_plain_numpy_equations_over_50_steps():
    run = run_paper_plant(TwoAxisEKF(STEADY_X1), _lqr_pair(), (5.0, 8.0, 0.0, -6.0, 0.0), 50,
                            (1e-4, 0.0, 1e-4, 0.0, 1e-4), R_SYS, np.random.default_rng(3))
    np.testing.assert_allclose(run.x_hat, _numpy_joint_ekf(STEADY_X1, run), rtol=0, atol=1e-8)


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_first_step_uses_one_sample_and_later_steps_two(engine):
    ekf = TwoAxisEKF(STEADY_X1, engine=engine)
    ekf.step(5.0, (0.0, 0.0), two_axis_scan(SCAN_SEQUENCE_DEG, 0))
    assert ekf.update_rows == 1
    ekf.step(5.0, (0.0, 0.0), two_axis_scan(SCAN_SEQUENCE_DEG, 1))
    assert ekf.update_rows == 2
    assert np.isfinite(ekf.nis)
    ekf.reset()
    np.testing.assert_array_equal(ekf.x, STEADY_X1.x0)
    assert math.isnan(ekf.nis)


def test_closed_loop_lqr_aligns_both_axes_from_8_and_minus_6_degrees():
    # Steady x1, rate noise 1e-4: the |phi| RMS over steps 200-299, pooled over 10 seeds.
    # Single runs range 0.6-1.64 deg (pan, seed 1); perfect state knowledge gives ~0.03 deg,
    # so what is left is the estimator's error.
    tails = []
    for seed in range(10):
        run = run_paper_plant(TwoAxisEKF(STEADY_X1), _lqr_pair(), (5.0, 8.0, 0.0, -6.0, 0.0),
                                300, Q_SYS_RATES, R_SYS, np.random.default_rng(seed))
        assert np.all(np.isfinite(run.x_hat)) and np.all(np.isfinite(run.nis))
        tails.append(run.x[-100:, [1, 3]])
        assert max(_rms(run.x[-100:, 1]), _rms(run.x[-100:, 3])) < 2.0
    tails = np.concatenate(tails)
    assert _rms(tails[:, 0]) < 1.5
    assert _rms(tails[:, 1]) < 1.5


def test_two_axis_scan_tilt_is_pan_a_quarter_period_later():
    pairs = [two_axis_scan(SCAN_SEQUENCE_DEG, k) for k in range(20)]
    assert pairs[0] == (-2.0, -8.0)
    assert pairs[9] == (0.0, 10.0)  # pan crosses zero while tilt is at its extreme
    assert pairs[4] == (-10.0, 0.0)
    assert all(abs(p) + abs(t) == 10.0 for p, t in pairs)  # a diamond: never both near zero


def _singular_values(x0, phase_steps):
    return np.linalg.svd(scan_observability_matrix(x0, phase_steps=phase_steps),
                         compute_uv=False)


def test_quarter_shifted_scan_is_observable_where_the_in_phase_scan_is_not():
    aligned = (5.0, 0.0, 0.0, 0.0, 0.0)
    in_phase, quarter = _singular_values(aligned, 0), _singular_values(aligned, 5)
    # In phase, pan and tilt columns coincide at phi_p = phi_t: rank 3 of 5.
    assert in_phase[2] > 1e-3 and in_phase[3] < 1e-12
    # A quarter shift: full rank, condition number ~433 in the filter's units (V, deg).
    assert quarter[-1] > 0.009
    assert quarter[0] / quarter[-1] < 500
    # Just off alignment the in-phase scan is observable only in name: ~500x worse conditioned.
    near = (5.0, 0.5, 0.0, -0.3, 0.0)
    cond_in_phase = _singular_values(near, 0)[0] / _singular_values(near, 0)[-1]
    cond_quarter = _singular_values(near, 5)[0] / _singular_values(near, 5)[-1]
    assert cond_in_phase > 1e5 and cond_quarter < 500
    # Half a period is no better: psi_tilt = -psi_pan is symmetric in (phi_p, -phi_t).
    assert _singular_values(aligned, 10)[3] < 1e-12


def test_in_phase_scan_loses_the_closed_loop_the_quarter_shift_keeps():
    worst = {}
    for phase in (0, 5):
        run = run_paper_plant(TwoAxisEKF(STEADY_X1), _lqr_pair(), (5.0, 8.0, 0.0, -6.0, 0.0),
                                300, Q_SYS_RATES, R_SYS, np.random.default_rng(0),
                                phase_steps=phase)
        worst[phase] = max(_rms(run.x[-100:, 1]), _rms(run.x[-100:, 3]))
    assert worst[5] < 2.0
    assert worst[0] > 5 * worst[5]


def _two_paper_filters(seed, n_steps=300):
    """Pan and tilt each with its own PaperEKF on the same V_d, quarter-shifted scan."""
    settings = EKFSettings(x0=(5.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01),
                           q_diag=(1e-6, 1e-4, 1e-4), r_diag=(1e-3, 1e-3))
    rng = np.random.default_rng(seed)
    w = rng.standard_normal((n_steps, 5)) * np.sqrt(Q_SYS_RATES)
    v = rng.standard_normal(n_steps) * math.sqrt(R_SYS)
    filters, controllers = (PaperEKF(settings), PaperEKF(settings)), _lqr_pair()
    x, u = np.array([5.0, 8.0, 0.0, -6.0, 0.0]), np.zeros(2)
    x1_error, nis = [], []
    for k in range(n_steps):
        psi = two_axis_scan(SCAN_SEQUENCE_DEG, k)
        v_d = x[0] * math.cos((x[1] + psi[0]) * DEG) * math.cos((x[3] + psi[1]) * DEG) + v[k]
        x_hat = [f.step(v_d, u[i], psi[i]) for i, f in enumerate(filters)]
        nis.append([f.nis for f in filters])
        x1_error.append(x_hat[0][0] - x[0])
        u = np.array([c.command(h) for c, h in zip(controllers, x_hat, strict=True)])
        x = A_TWO_AXIS @ x + B_TWO_AXIS @ u + w[k]
    return np.array(x1_error), np.array(nis)


def test_two_paper_filters_cannot_absorb_the_other_axis_scan_in_x1():
    # Each one-axis filter sees x1 cos(phi_other + psi_other), which swings 0.08-0.19 V over
    # a scan period (up to 0.045 V in one step); the joint filter models it.
    split_x1, split_nis, joint_x1, joint_nis = [], [], [], []
    for seed in range(5):
        x1_error, nis = _two_paper_filters(seed)
        split_x1.append(x1_error[-100:])
        split_nis.append(nis[-100:])
        run = run_paper_plant(TwoAxisEKF(STEADY_X1), _lqr_pair(), (5.0, 8.0, 0.0, -6.0, 0.0),
                                300, Q_SYS_RATES, R_SYS, np.random.default_rng(seed))
        joint_x1.append(run.x_hat[-100:, 0] - run.x[-100:, 0])
        joint_nis.append(run.nis[-100:])
    assert _rms(split_x1) > 3 * _rms(joint_x1)
    assert np.mean(split_nis) > 2.5  # inconsistent: a 2-sample NIS should average 2
    assert 1.5 < np.mean(joint_nis) < 2.3


def test_bad_inputs_name_the_matrix():
    with pytest.raises(ValueError, match=r"estimator.q_diag must have shape \(5,\)"):
        TwoAxisEKF(TwoAxisEKFSettings(**{**STEADY_X1.__dict__, "q_diag": (1, 1, 1)}))
    with pytest.raises(ValueError, match="angle_unit"):
        TwoAxisEKF(TwoAxisEKFSettings(**{**STEADY_X1.__dict__, "angle_unit": "grad"}))
    with pytest.raises(ValueError, match=r"psi_deg must have shape \(2,\)"):
        TwoAxisEKF(STEADY_X1).step(5.0, (0.0, 0.0), 3.0)


#: The case of a transmitter's gimbal starting 8 deg pan, 3 deg tilt off, as the receiver's
#: trace shows it right after first light: x1 rises 0.1 V per period for 6 periods (5.9 to
#: 6.5 V) while the receiver sits 3 deg pan, -1.4 deg tilt off; the first-light fit is 3 deg
#: off in pan. The embodied loop's one-axis defaults on both axes, R the chain's noise.
SLEW_SETTINGS = TwoAxisEKFSettings(x0=None, p0_diag=(1.0, 100.0, 0.01, 100.0, 0.01),
                                   q_diag=(1e-4, 1e-3, 1e-4, 1e-3, 1e-4),
                                   r_diag=(1.6e-3, 1.6e-3))


def _far_end_slew(ekf, n_steps=40):
    """The worst angle error (deg) of ``ekf`` over the slew above, on the filter's own model
    (cos cos, noise free), the gate at 13.8."""
    ekf.start_from(5.89, (0.0, 0.93), 3.0)
    truth = np.array([3.0, -1.4])
    worst = 0.0
    for k in range(n_steps):
        x1 = 5.89 + 0.1 * min(k, 6)
        psi = np.array(two_axis_scan(SCAN_SEQUENCE_DEG, k))
        v_d = x1 * math.cos((truth[0] + psi[0]) * DEG) * math.cos((truth[1] + psi[1]) * DEG)
        x = ekf.step(v_d, np.zeros(2), psi, 0.0, 13.8)
        worst = max(worst, float(np.max(np.abs(x[[1, 3]] - truth))))
    return worst


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_a_far_end_slew_raising_x1_does_not_pull_the_angle_estimates(engine):
    """With x1's change per period in the state (a steered partner) the ramp is x1's, and the
    angles stay within the first-light fit's 3 deg error. The paper's random-walk x1 reads the
    0.1 V between the two samples of each y_k as misalignment: the gate rejects twice, the
    forced third update moves the angles to 10.8 deg off."""
    rate = TwoAxisEKFSettings(**{**SLEW_SETTINGS.__dict__, "x1_rate_q": X1_RATE_Q_V2})
    assert _far_end_slew(TwoAxisEKF(rate, engine=engine)) < 3.1
    assert _far_end_slew(TwoAxisEKF(SLEW_SETTINGS, engine=engine)) > 8.0


def test_the_x1_rate_enters_the_earlier_sample_as_eq_15_enters_the_angle():
    """h's second row by hand: x1_{k-1} = x1 - r, the angles one period back as eq. 15 has
    them (phi - phidot + u_{k-1} + psi_{k-1}); r's Jacobian column is (0, -cos a' cos b')."""
    x = np.array([6.0, 2.0, 0.5, -1.0, 0.2, 0.1])
    u, psi, psi_prev = np.array([0.3, -0.1]), np.array([4.0, -6.0]), np.array([2.0, -8.0])
    a_prev, b_prev = (2.0 - 0.5 + 0.3 + 2.0) * DEG, (-1.0 - 0.2 - 0.1 - 8.0) * DEG
    h = two_axis_measurement(x, u, psi, psi_prev)
    assert h[0] == pytest.approx(6.0 * math.cos(6.0 * DEG) * math.cos(-7.0 * DEG), rel=1e-15)
    assert h[1] == pytest.approx(5.9 * math.cos(a_prev) * math.cos(b_prev), rel=1e-15)
    jac = two_axis_measurement_jacobian(x, u, psi, psi_prev)
    assert jac[0, 5] == 0.0
    assert jac[1, 5] == pytest.approx(-math.cos(a_prev) * math.cos(b_prev), rel=1e-15)
    # Without r the same point is the paper's five-state h: x1_{k-1} = x1.
    assert two_axis_measurement(x[:5], u, psi, psi_prev)[1] == pytest.approx(
        6.0 * math.cos(a_prev) * math.cos(b_prev), rel=1e-15)


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_the_x1_rate_is_the_slope_of_a_ramp_and_scales_with_x1(engine):
    """A noise-free ramp of 0.05 V per period at fixed angles (1, -0.5) deg: the rate state
    settles on the slope and the angles on the truth. start_from(5.89 V) scales r's prior
    and process variances by (5.89 / 5)^2, as it does x1's Q."""
    rate = TwoAxisEKFSettings(**{**SLEW_SETTINGS.__dict__, "x1_rate_q": X1_RATE_Q_V2})
    ekf = TwoAxisEKF(rate, engine=engine)
    ekf.start_from(5.89, (0.0, 0.0), 3.0)
    factor = (5.89 / REFERENCE_X1_V) ** 2
    assert ekf.P[5, 5] == pytest.approx(X1_RATE_Q_V2 * factor, rel=1e-15)
    assert ekf._kf.Q[5, 5] == pytest.approx(X1_RATE_Q_V2 * factor, rel=1e-15)
    assert ekf._kf.Q[0, 0] == pytest.approx(1e-4 * factor, rel=1e-15)
    truth = (1.0, -0.5)
    for k in range(200):
        psi = two_axis_scan(SCAN_SEQUENCE_DEG, k)
        v_d = ((5.89 + 0.05 * k) * math.cos((truth[0] + psi[0]) * DEG)
               * math.cos((truth[1] + psi[1]) * DEG))
        x = ekf.step(v_d, (0.0, 0.0), psi)
    assert x.shape == (6,)
    assert x[5] == pytest.approx(0.05, abs=1e-3)
    assert x[0] == pytest.approx(5.89 + 0.05 * 199, abs=0.02)
    assert abs(x[1] - truth[0]) < 0.2 and abs(x[3] - truth[1]) < 0.2


def test_the_paper_tracker_adds_the_x1_rate_only_with_two_axes_and_a_steered_partner():
    assert PaperTracker(n_axes=2, partner_steered=True).x.shape == (6,)
    assert PaperTracker(n_axes=2).x.shape == (5,)
    assert PaperTracker(n_axes=1, partner_steered=True).x.shape == (3,)
    tracker = PaperTracker(n_axes=2, partner_steered=True)
    # The controllers read the same places as in the five-state layout.
    np.testing.assert_array_equal(tracker.axis_view(np.arange(6.0), 1), [0.0, 3.0, 4.0])
