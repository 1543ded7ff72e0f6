"""Issue 10's trackers on their own abstract models (tracking/abstract.py; no MuJoCo).

Numbers asserted here were measured first (see each test); the margins say how far they may
drift. Angles in degrees, one step = one control period of 0.1 s, R = 0.001 V^2 on V_d ~ 5 V.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from uwoc_mj.tracking.abstract import (
    AbstractLink,
    crossing_bearing,
    random_walk_bearing,
    run_abstract,
    sway_bearing,
)
from uwoc_mj.tracking.acquisition import SpiralSearch
from uwoc_mj.tracking.bearing_ekf import axis_model
from uwoc_mj.tracking.circular_scan import CircularScanEKF
from uwoc_mj.tracking.control import (
    A_PHI,
    B_PHI,
    LinearFeedback,
    StateFeedback,
    design_lqi,
    design_lqr,
    lqi_model,
    lqr_gain,
)
from uwoc_mj.tracking.paper_tracker import PaperTracker
from uwoc_mj.tracking.quadrant import QuadrantKF, linear_response
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.target_motion import TargetMotionEKF, TargetMotionIMM, fading_q_log

N = 600  # 60 s; RMS over the second half
SEEDS = range(4)
FOV_DEG = 2.9


# ---- responses defined here (the optics room owns the real ones) ---------------------------
QPD_F_OVER_RHO = 1.0 / math.tan(math.radians(1.0))  # linear range +-1 deg


def qpd(e_rad: float) -> float:
    """Uniform disc spot on a 4-quadrant disc: (2/pi)(asin s + s sqrt(1 - s^2))."""
    s = QPD_F_OVER_RHO * math.tan(e_rad)
    if abs(s) >= 1.0:
        return math.copysign(1.0, s)
    return 2.0 / math.pi * (math.asin(s) + s * math.sqrt(1.0 - s * s))


def qpd_slope(e_rad: float) -> float:
    s = QPD_F_OVER_RHO * math.tan(e_rad)
    if abs(s) >= 1.0:
        return 0.0
    return 4.0 / math.pi * math.sqrt(1.0 - s * s) * QPD_F_OVER_RHO / math.cos(e_rad) ** 2


def lens(theta_deg: float) -> float:
    """A lens-coupled detector with a narrow field of view: zero beyond 2.9 deg."""
    return math.cos(math.pi * theta_deg / (2 * FOV_DEG)) ** 2 if theta_deg < FOV_DEG else 0.0


def lens_slope(theta_deg: float) -> float:
    if theta_deg >= FOV_DEG:
        return 0.0
    return -math.pi / (2 * FOV_DEG) * math.sin(math.pi * theta_deg / FOV_DEG)


LENS_LINK = AbstractLink(response=lambda a, b: lens(math.hypot(a, b)))


def model_bearing(rng, n, q_omega=0.0, q_alpha=0.0, decay=0.98, period_s=0.1):
    """A bearing drawn from the trackers' own kinematics (bearing_ekf): omega, alpha random."""
    angle, omega, alpha = np.zeros(n + 1), 0.0, 0.0
    for k in range(n):
        angle[k + 1] = angle[k] + omega
        omega += alpha + rng.standard_normal() * math.sqrt(q_omega)
        alpha = decay * alpha + rng.standard_normal() * math.sqrt(q_alpha)
    times = np.arange(n + 1) * period_s
    return lambda t: np.interp(np.asarray(t), times, angle)


def gain_walk(rng, n, q_relative, period_s=0.1):
    """x1's relative random walk as a dimming factor of time."""
    log = np.concatenate([[0.0], np.cumsum(rng.standard_normal(n) * math.sqrt(q_relative))])
    times = np.arange(n + 1) * period_s
    return lambda t: float(np.exp(np.interp(t, times, log)))


def paper_lqr():
    return StateFeedback(lqr_gain((30.0, 1.0), 1000.0))  # Table 1


def tracker_lqr(tracker, q=(30.0, 1.0, 0.0), r=10.0):
    A, B = tracker.axis_model()  # noqa: N806
    return design_lqr(A, B, q[: A.shape[0]], r, tracker.controller_indices())


def rms_over_seeds(tracker, controllers, link, bearing, seeds=SEEDS, **kw):
    runs = [run_abstract(tracker, controllers, link, bearing, N, np.random.default_rng(s), **kw)
            for s in seeds]
    return float(np.mean([r.rms_phi() for r in runs])), runs


def chi2_band(dim: int, samples: int, z: float = 3.3) -> tuple[float, float]:
    """Band for the mean of ``samples`` independent chi-square(dim) values (~99.9 %)."""
    half = z * math.sqrt(2.0 * dim / samples)
    return dim - half, dim + half


# ---- Jacobians against finite differences -----------------------------------------------------


def _numeric(f, z, eps=1e-6):
    cols = []
    for j in range(len(z)):
        d = np.zeros(len(z))
        d[j] = eps
        cols.append((f(z + d) - f(z - d)) / (2 * eps))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("n_axes,order", [(1, 1), (1, 2), (2, 1), (2, 2)])
def test_target_motion_jacobian_matches_central_differences(n_axes, order):
    rng = np.random.default_rng(1)
    f = TargetMotionEKF(n_axes=n_axes, order=order)
    for _ in range(20):
        z = rng.uniform(-1, 1, f.n) * 3
        z[0] = math.log(rng.uniform(1, 8))
        psi, psi_prev = rng.uniform(-10, 10, n_axes), rng.uniform(-10, 10, n_axes)
        g_prev = rng.uniform(-1, 1, n_axes)
        for prev in (None, psi_prev):
            jac = f.jacobian(z, psi, prev, g_prev)
            num = _numeric(lambda zz, prev=prev: f.h(zz, psi, prev, g_prev), z)
            np.testing.assert_allclose(jac, num, rtol=1e-5, atol=1e-8)


def test_quadrant_jacobian_matches_central_differences():
    rng = np.random.default_rng(2)
    f = QuadrantKF(response=qpd, response_slope=qpd_slope)
    rows = ["sum", ("q", 0), ("q", 1), ("edge", 0)]
    for _ in range(20):
        z = rng.uniform(-0.8, 0.8, f.n)
        z[0] = rng.uniform(1, 8)
        psi = rng.uniform(-0.1, 0.1, 2)
        num = _numeric(lambda zz: f.h(zz, psi, rows), z)
        np.testing.assert_allclose(f.jacobian(z, psi, rows), num, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("narrow", [False, True])
def test_circular_scan_jacobian_matches_central_differences(n_axes, narrow):
    rng = np.random.default_rng(3)
    kw = {"response": lens, "response_slope": lens_slope} if narrow else {}
    f = CircularScanEKF(n_axes=n_axes, **kw)
    for _ in range(20):
        z = rng.uniform(-1.5, 1.5, f.n)
        z[0] = rng.uniform(1, 8)
        psi = rng.uniform(-0.5, 0.5, n_axes)
        num = _numeric(lambda zz: f.h(zz, psi), z)
        np.testing.assert_allclose(f.jacobian(z, psi), num, rtol=1e-5, atol=1e-7)


# ---- LQR and LQI against python-control ------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("q,r", [((30.0, 1.0), 1000.0), ((30.0, 1.0), 10.0), ((5.0, 0.1), 1.0)])
def test_lqr_gains_match_python_control(order, q, r):
    A, B = axis_model(order, 0.98)  # noqa: N806
    q_full = q + (0.0,) * (A.shape[0] - 2)
    ours = design_lqr(A, B, q_full, r)
    K, _, _ = control.dlqr(A, B, np.diag(q_full), np.array([[r]]))  # noqa: N806
    np.testing.assert_allclose(ours.gain, np.asarray(K)[0], rtol=1e-8)
    if order == 1:  # the paper's own subsystem: Table 1's K_LQR = [0.1287, 0.5764]
        np.testing.assert_allclose(A, A_PHI)
        np.testing.assert_allclose(B, B_PHI)
        if r == 1000.0:
            np.testing.assert_allclose(ours.gain, (0.1287, 0.5764), atol=1e-4)
    else:  # the target's acceleration is fed forward, gain ~ -1 (u = ... + alpha)
        assert ours.gain[2] == pytest.approx(-1.0, abs=0.01)


def test_lqi_gains_match_python_control():
    A, B = axis_model(2, 0.98)  # noqa: N806
    ours = design_lqi(A, B, (30.0, 1.0, 0.0), 1.0, 10.0)
    Aa, Ba = lqi_model(A, B)  # noqa: N806
    K, _, _ = control.dlqr(Aa, Ba, np.diag((30.0, 1.0, 0.0, 1.0)), np.array([[10.0]]))  # noqa: N806
    np.testing.assert_allclose(ours.gain, np.asarray(K)[0], rtol=1e-8)
    assert ours.indices == (1, 2, 3)


def test_linear_feedback_reads_the_axis_view():
    f = TargetMotionEKF(n_axes=2)
    x = np.arange(9.0)  # [x1, pp, pdp, pt, pdt, wp, ap, wt, at]
    np.testing.assert_array_equal(f.axis_view(x, 0), [0, 1, 2, 5, 6])
    np.testing.assert_array_equal(f.axis_view(x, 1), [0, 3, 4, 7, 8])
    c = LinearFeedback((1.0, 10.0, 100.0), f.controller_indices())
    assert c.command(f.axis_view(x, 1)) == -(3 + 40 + 800)


# ---- the kinematics: the export's phidot is eq. 6's x3 ---------------------------------------


def test_exported_phidot_is_gimbal_rate_minus_bearing_rate():
    f = TargetMotionEKF(rate_limit_deg=1.0)
    f.z[f.i_omega[0]] = 0.2
    x = f.coast(u_prev=0.5, gimbal_rate_deg=(0.3, 0.0))
    assert x[2] == pytest.approx(0.8 - 0.2)  # clip(0.3 + 0.5) - omega
    x = f.coast(u_prev=5.0, gimbal_rate_deg=(0.8, 0.0))
    assert x[2] == pytest.approx(1.0 - 0.2)  # the gimbal's rate limit


# ---- consistency: NIS on each tracker's own model --------------------------------------------


def _nis(runs, start=50):
    vals = np.concatenate([r.nis[start:] for r in runs])
    return vals[np.isfinite(vals)]


def test_target_motion_single_sample_is_consistent_on_its_own_model():
    """Measured: mean NIS 0.96 (dim 1) over 4 x 550 updates."""
    f = TargetMotionEKF(two_sample=False)
    runs = [run_abstract(f, [tracker_lqr(f)], AbstractLink(),
                         model_bearing(np.random.default_rng(50 + s), N, q_alpha=1e-5), N,
                         np.random.default_rng(s)) for s in SEEDS]
    nis = _nis(runs)
    lo, hi = chi2_band(1, nis.size)
    assert lo < nis.mean() < hi, nis.mean()


def test_target_motion_two_sample_nis_near_two():
    """The paper's two-sample vector re-uses V_d,k-1, so consecutive innovations share a
    sample and the filter is a little conservative: measured mean NIS 1.85 (dim 2); the
    chi-square band of independent samples does not apply, a wider one does."""
    f = TargetMotionEKF()
    runs = [run_abstract(f, [tracker_lqr(f)], AbstractLink(),
                         model_bearing(np.random.default_rng(50 + s), N, q_alpha=1e-5), N,
                         np.random.default_rng(s)) for s in SEEDS]
    assert 1.6 < _nis(runs).mean() < 2.3


def test_quadrant_is_consistent_on_its_own_model():
    """Measured: mean NIS ~3 (dim 3: V_d and both QPD rows)."""
    std = 0.01
    f = QuadrantKF(response=qpd, response_slope=qpd_slope, r_qpd=std ** 2)
    runs = []
    for s in SEEDS:
        rng = np.random.default_rng(60 + s)
        link = AbstractLink(qpd_response=qpd, qpd_noise_std=std,
                            dimming=gain_walk(rng, N, 1e-4))
        runs.append(run_abstract(f, [tracker_lqr(f), tracker_lqr(f)], link,
                                 model_bearing(rng, N, q_omega=1e-6, q_alpha=1e-5), N,
                                 np.random.default_rng(s), tilt_bearing=model_bearing(
                                     rng, N, q_omega=1e-6, q_alpha=1e-5),
                                 start_pointing_deg=(0.3, -0.2)))
    nis = _nis(runs)
    lo, hi = chi2_band(3, nis.size)
    assert lo < nis.mean() < hi, nis.mean()


@pytest.mark.parametrize("a_min", [0.6, 0.3])
def test_circular_scan_is_consistent_on_its_own_model(a_min):
    """Narrow-field lens, the mount's jitter = the filter's q_phi. Measured mean NIS (dim 1):
    1.03 with the circle's radius at 0.6 deg once locked; 1.18 at 0.3 deg, where the response
    is nearly quadratic across the circle and the linearisation understates the spread."""
    f = CircularScanEKF(response=lens, response_slope=lens_slope, a_max_deg=1.5,
                        a_min_deg=a_min)
    runs = []
    for s in SEEDS:
        rng = np.random.default_rng(70 + s)
        link = AbstractLink(response=LENS_LINK.response, dimming=gain_walk(rng, N, 1e-5),
                            jitter_std_deg=math.sqrt(1e-3))
        runs.append(run_abstract(f, [tracker_lqr(f), tracker_lqr(f)], link,
                                 model_bearing(rng, N, q_omega=1e-5, q_alpha=1e-6), N,
                                 np.random.default_rng(s), tilt_bearing=model_bearing(
                                     rng, N, q_omega=1e-5, q_alpha=1e-6)))
    assert all(r.signal.all() for r in runs)
    nis = _nis(runs)
    lo, hi = chi2_band(1, nis.size) if a_min == 0.6 else (0.9, 1.35)
    assert lo < nis.mean() < hi, nis.mean()
