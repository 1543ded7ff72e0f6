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
SEEDS = range(4)  # the sway comparison
NIS_SEEDS = range(3)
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
            num = _numeric(lambda zz, p=prev, s=psi, g=g_prev: f.h(zz, s, p, g), z)
            np.testing.assert_allclose(jac, num, rtol=1e-5, atol=1e-8)


def test_quadrant_jacobian_matches_central_differences():
    rng = np.random.default_rng(2)
    f = QuadrantKF(response=qpd, response_slope=qpd_slope)
    rows = ["sum", ("q", 0), ("q", 1), ("edge", 0)]
    for _ in range(20):
        z = rng.uniform(-0.8, 0.8, f.n)
        z[0] = rng.uniform(1, 8)
        psi = rng.uniform(-0.1, 0.1, 2)
        num = _numeric(lambda zz, s=psi: f.h(zz, s, rows), z)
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
        num = _numeric(lambda zz, s=psi: f.h(zz, s), z)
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
    c = StateFeedback((1.0, 10.0, 100.0), f.controller_indices())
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
    """Measured: mean NIS 0.956 (dim 1) over 3 x 550 updates."""
    f = TargetMotionEKF(two_sample=False)
    runs = [run_abstract(f, [tracker_lqr(f)], AbstractLink(),
                         model_bearing(np.random.default_rng(50 + s), N, q_alpha=1e-5), N,
                         np.random.default_rng(s)) for s in NIS_SEEDS]
    nis = _nis(runs)
    lo, hi = chi2_band(1, nis.size)
    assert lo < nis.mean() < hi, nis.mean()


def test_target_motion_two_sample_nis_near_two():
    """The paper's two-sample vector re-uses V_d,k-1, so consecutive innovations share a
    sample and the filter is a little conservative: measured mean NIS 1.86 (dim 2); the
    chi-square band of independent samples does not apply, a wider one does."""
    f = TargetMotionEKF()
    runs = [run_abstract(f, [tracker_lqr(f)], AbstractLink(),
                         model_bearing(np.random.default_rng(50 + s), N, q_alpha=1e-5), N,
                         np.random.default_rng(s)) for s in NIS_SEEDS]
    assert 1.6 < _nis(runs).mean() < 2.3


def test_quadrant_is_consistent_on_its_own_model():
    """Measured: mean NIS 3.04 (dim 3: V_d and both QPD rows)."""
    std = 0.01
    f = QuadrantKF(response=qpd, response_slope=qpd_slope, r_qpd=std ** 2)
    runs = []
    for s in NIS_SEEDS:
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
    1.035 with the circle's radius at 0.6 deg once locked; 1.17 at 0.3 deg, where the response
    is nearly quadratic across the circle and the linearisation understates the spread."""
    f = CircularScanEKF(response=lens, response_slope=lens_slope, a_max_deg=1.5,
                        a_min_deg=a_min)
    runs = []
    for s in NIS_SEEDS:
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


# ---- closed loop on the abstract sway: 0.4 m sideways at 5 m, 12 s period (+-4.6 deg) -------


@pytest.fixture(scope="module")
def sway_numbers():
    """RMS phi (deg) over the second half, per seed, on the sway. Measured (4 seeds): the
    paper's EKF + LQR (Table 1) 3.60 (worse than open loop, 3.24: the paper's filter lags the
    sway and its estimate wanders); target_motion + LQR 1.74 (0.48 x), per seed 1.57-1.88."""
    link, sway = AbstractLink(), sway_bearing()
    imm = TargetMotionIMM()
    out = {}
    for name, tracker, ctrl in (("paper", PaperTracker(), paper_lqr()),
                                ("open", PaperTracker(), StateFeedback((0.0, 0.0))),
                                ("target_motion", imm, tracker_lqr(imm))):
        _, runs = rms_over_seeds(tracker, [ctrl], link, sway)
        out[name] = np.array([r.rms_phi() for r in runs])
    return out


def test_target_motion_beats_the_papers_filter_on_the_sway(sway_numbers):
    paper, open_loop, tm = (sway_numbers[k] for k in ("paper", "open", "target_motion"))
    assert tm.mean() <= 0.6 * paper.mean()  # measured 0.48
    assert np.all(tm < 0.75 * open_loop)  # never worse than open loop; measured <= 0.58
    assert np.all(tm < 2.3)  # measured 1.57-1.88


@pytest.mark.parametrize("name,bearing,ratio", [
    ("crossing", crossing_bearing(), 0.80),  # 0.1 m/s at 5 m; measured 0.69 vs 0.86 deg
    ("static", lambda t: 0.0 * t, 0.80),  # measured 0.70 vs 0.87
])
def test_target_motion_is_no_worse_than_the_paper_on_a_steady_target(name, bearing, ratio):
    """The IMM's steady model keeps target_motion at least as good as the paper's filter
    where the paper's filter works (measured ratio in the parameters; asserted <= 1.05)."""
    link = AbstractLink()
    seeds = range(2)
    paper, _ = rms_over_seeds(PaperTracker(), [paper_lqr()], link, bearing, seeds)
    imm = TargetMotionIMM()
    tm, _ = rms_over_seeds(imm, [tracker_lqr(imm)], link, bearing, seeds)
    assert tm <= 1.05 * paper, (tm, paper, ratio)


@pytest.mark.parametrize("start", [-8.0, 8.0])
def test_target_motion_converges_from_where_the_paper_converges(start):
    link = AbstractLink()
    for tracker, ctrl in ((PaperTracker(), paper_lqr()),
                          (TargetMotionIMM(), tracker_lqr(TargetMotionIMM()))):
        run = run_abstract(tracker, [ctrl], link, lambda t: 0.0 * t, 300,
                           np.random.default_rng(5), start_pointing_deg=(start, 0.0))
        assert np.abs(run.phi[150:]).max() < 3.0  # both settle from +-8 deg


def test_dimming_is_not_read_as_misalignment():
    """The signal halves for 10 s (35-45 s) and stays at 80 % from 50 s, on the sway.
    Measured RMS phi (second half): the paper's filter 197 deg (it reads the dimming as
    misalignment and spins away); target_motion 2.30 (2 seeds); target_motion without its
    gain-jump detection 1357 (so the detection, not the log gain alone, does it)."""
    link = AbstractLink(dimming=lambda t: 0.5 if 35 <= t < 45 else (0.8 if t >= 50 else 1.0))
    sway = sway_bearing()
    imm = TargetMotionIMM()
    tm, _ = rms_over_seeds(imm, [tracker_lqr(imm)], link, sway, range(2))
    paper, _ = rms_over_seeds(PaperTracker(), [paper_lqr()], link, sway, range(1))
    blind = TargetMotionIMM(jump_gate=0.0)
    no_jump, _ = rms_over_seeds(blind, [tracker_lqr(blind)], link, sway, range(1))
    assert tm < 3.0
    assert paper > 10 * tm and no_jump > 10 * tm


def test_lqi_does_not_help_target_motion_on_a_random_walk_target():
    """Integral action on phi, measured on a random-walk bearing (rate steps 0.05 deg/s per
    period, 2 seeds): LQR 0.946 deg, LQI (q_integral 1) 0.954; on the sway (4 seeds) 1.74
    against 1.82. The
    estimator already feeds the target's rate and acceleration forward, so there is no
    steady error left to integrate and the integral only adds noise."""
    link = AbstractLink()
    imm = TargetMotionIMM()
    lqr, lqi = tracker_lqr(imm), design_lqi(*imm.axis_model(), (30.0, 1.0, 0.0), 1.0, 10.0,
                                            imm.controller_indices())
    out = []
    for ctrl in (lqr, lqi):
        out.append(np.mean([run_abstract(imm, [ctrl], link, random_walk_bearing(
            0.05, 0.1, N, np.random.default_rng(100 + s)), N, np.random.default_rng(s)).rms_phi()
            for s in range(2)]))
    assert out[1] > 0.98 * out[0]


def test_quadrant_holds_the_sway_on_both_axes():
    """qpd noise std 0.01 per axis (0.5-2 % of full scale is typical of a QPD at this SNR);
    linear range +-1 deg. Measured RMS over both axes: 0.019 deg (0.012 at std 0.005, 0.029
    at 0.02); with Table 1's LQR gains instead, 0.07."""
    std = 0.01
    f = QuadrantKF(response=qpd, response_slope=qpd_slope, r_qpd=std ** 2)
    link = AbstractLink(qpd_response=qpd, qpd_noise_std=std)
    m, runs = rms_over_seeds(f, [tracker_lqr(f), tracker_lqr(f)], link, sway_bearing(),
                             range(2), tilt_bearing=sway_bearing(0.2, 9.0))
    assert m < 0.1  # docs/trackers.md's target is < 0.2
    assert f.scan_deg(7) == (0.0, 0.0)


def test_quadrant_pulls_in_from_beyond_its_linear_range():
    """From (4, -3) deg, four times the linear range: the saturated rows' pseudo-measurement
    brings phi within 0.2 deg in about 16 periods and within 0.05 after 20 (measured)."""
    f = QuadrantKF(response=qpd, response_slope=qpd_slope, r_qpd=1e-4)
    link = AbstractLink(qpd_response=qpd, qpd_noise_std=0.01)
    run = run_abstract(f, [tracker_lqr(f), tracker_lqr(f)], link, lambda t: 0.0 * t, 60,
                       np.random.default_rng(0), start_pointing_deg=(4.0, -3.0))
    assert np.abs(run.phi[25:]).max() < 0.2
    h, slope = linear_response(72.9)
    assert h(1.0) == 1.0 and slope(0.0) == 72.9 and slope(1.0) == 0.0


@pytest.mark.parametrize("n_axes", [2, 1])
def test_circular_scan_locks_with_a_narrow_field_of_view(n_axes):
    """Lens-coupled detector, zero beyond 2.9 deg, on the sway (tilt 0.2 m / 9 s). Measured:
    RMS phi 0.13 deg (pan only 0.11), the circle's radius 1.5 deg while searching and 0.3 once
    locked, the detector itself 0.26 deg off the target RMS (V_d 4.81 V of 5: the scan costs
    4 %), link up throughout."""
    f = CircularScanEKF(response=lens, response_slope=lens_slope, a_max_deg=1.5,
                        n_axes=n_axes)
    assert f.amplitude_deg == 1.5  # P0 is wide: search with the widest circle
    ctrls = [tracker_lqr(f) for _ in range(n_axes)]
    m, runs = rms_over_seeds(f, ctrls, LENS_LINK, sway_bearing(), range(2),
                             tilt_bearing=sway_bearing(0.2, 9.0))
    assert m < 0.25
    assert f.amplitude_deg < 0.4
    assert all(r.signal.all() for r in runs)
    assert np.mean([r.rms_detector_angle() for r in runs]) < 0.4
    psi = np.array([f.scan_deg(k) for k in range(8)])
    radius = np.hypot(psi[:, 0], psi[:, 1])
    np.testing.assert_allclose(radius if n_axes == 2 else np.abs(psi[:, 0]).max(),
                               f.amplitude_deg)


# ---- acquisition ------------------------------------------------------------------------------


def test_spiral_search_starts_at_the_estimate_and_widens_by_its_pitch():
    s = SpiralSearch(pitch_deg=2.0, speed_deg=0.5, slew_deg=1.0)
    s.start([np.array([5.0, 2.0, 0.0, 0.0, 0.0]), np.array([5.0, -1.0, 0.0, 0.0, 0.0])])
    np.testing.assert_allclose(s.centre, (-2.0, 1.0))  # where the estimate puts the target
    assert s.slew_periods == 3
    np.testing.assert_allclose(s.offset_deg(s.slew_periods), s.centre)
    # Archimedean: one turn later the radius is one pitch larger.
    b = 2.0 / (2 * math.pi)
    for theta in (4 * math.pi, 6 * math.pi):
        j = s.slew_periods + round(b * theta ** 2 / 2 / 0.5)
        assert s.covered_radius_deg(j) == pytest.approx(b * theta, abs=0.1)
    rates = np.array([s.rate_command(j) for j in range(400)])
    assert np.abs(rates).max() <= 1.0 + 1e-9  # the slew is the fastest part
    assert np.linalg.norm(rates[10:], axis=1).max() < 0.6  # about speed_deg along the path
    u = s.u_command(7, (0.3, -0.2))
    np.testing.assert_allclose(np.array((0.3, -0.2)) + u, s.rate_command(7))  # eq. 6


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_gimbal_runs_the_search_from_its_first_planned_period(n_axes):
    """Eq. 6 closed around u_command: u at tick k sets the rate over [k+1, k+2]. The first
    tick's command is the pattern's first period, so the gimbal's pointing, one period
    behind, is the planned offset at every tick (the slew reaches the estimate's bearing),
    and the first rate sent after the coming period is rate_command(0)."""
    s = SpiralSearch(n_axes=n_axes, pitch_deg=2.0, speed_deg=0.5, slew_deg=1.0)
    s.start_at([2.4, -1.8][:n_axes], [0.0] * n_axes)
    assert s.slew_periods == 3
    rate_now, pointing = np.zeros(n_axes), np.zeros(n_axes)  # the coming period at rest
    sent = []
    for j in range(40):
        u = s.u_command(j, rate_now)
        pointing = pointing + rate_now  # the period [k, k+1] runs
        rate_now = rate_now + u  # eq. 6: the rate over [k+1, k+2]
        sent.append(rate_now.copy())
        np.testing.assert_allclose(pointing, s.offset_deg(j), atol=1e-12)
    np.testing.assert_allclose(sent[0], s.rate_command(0))
    np.testing.assert_allclose(pointing + rate_now, s.offset_deg(40), atol=1e-12)


def test_search_rates_respect_the_gimbal_limit_and_one_axis_sweeps_wider():
    s = SpiralSearch(n_axes=1, pitch_deg=2.0, speed_deg=3.0, rate_limit_deg=0.5)
    s.start([np.array([5.0, 0.0, 0.0])])
    assert max(abs(s.rate_command(j)[0]) for j in range(300)) <= 0.5
    path = np.array([s.offset_deg(j)[0] for j in range(300)])
    extremes = [abs(path[j]) for j in range(1, 299)
                if abs(path[j]) >= abs(path[j - 1]) and abs(path[j]) >= abs(path[j + 1])]
    assert extremes[-1] > extremes[0] + 2.0  # the sweep widens


def test_spiral_search_finds_a_target_outside_the_field_of_view():
    """A static target 7.2 deg off, the lens sees 2.9: no signal without a search; the spiral
    (pitch 2 deg, 0.8 deg per period) finds it in 38 periods (measured; 29 of search after
    the 10-period loss delay). Locking after that first glimpse is not reliable yet with this
    narrow a field (see the report)."""
    f = CircularScanEKF(response=lens, response_slope=lens_slope, a_max_deg=1.5)
    ctrls = [tracker_lqr(f), tracker_lqr(f)]
    target = (lambda t: 0.0 * t + 6.0, lambda t: 0.0 * t - 4.0)
    blind = run_abstract(f, ctrls, LENS_LINK, target[0], 80, np.random.default_rng(0),
                         tilt_bearing=target[1])
    assert not blind.signal.any()
    found = run_abstract(f, ctrls, LENS_LINK, target[0], 80, np.random.default_rng(0),
                         tilt_bearing=target[1],
                         search=SpiralSearch(pitch_deg=2.0, speed_deg=0.8))
    first = int(np.argmax(found.signal))
    assert found.signal.any() and first < 60
    assert found.searching[first - 1] and not found.searching[first]  # stops on reacquisition


# ---- determinism and the interface --------------------------------------------------------------


def test_same_seed_same_numbers():
    def once(seed):
        imm = TargetMotionIMM()
        link = AbstractLink(scintillation_index=0.01)
        return run_abstract(imm, [tracker_lqr(imm)], link, sway_bearing(), 200,
                            np.random.default_rng(seed))
    a, b, c = once(3), once(3), once(4)
    np.testing.assert_array_equal(a.phi, b.phi)
    np.testing.assert_array_equal(a.x_hat, b.x_hat)
    assert not np.array_equal(a.phi, c.phi)


def test_trackers_take_readings_and_coast():
    r = Reading(v_d=4.9, psi_deg=(2.0, -1.0), gimbal_rate_deg=(0.1, 0.0))
    for f in (TargetMotionIMM(), TargetMotionEKF(n_axes=2), CircularScanEKF(),
              QuadrantKF(response=qpd, response_slope=qpd_slope, n_axes=1),
              PaperTracker()):
        x = f.step(r if not isinstance(f, QuadrantKF) else r._replace(qpd=(0.1, 0.0)), 0.0)
        assert x[0] > 0 and np.all(np.isfinite(x))
        x = f.coast(0.0)
        assert np.all(np.isfinite(x))
    assert fading_q_log(0.0, 0.5, 0.1) == 0.0
    assert fading_q_log(0.1, 0.5, 0.1) == pytest.approx(
        (1 - math.exp(-0.4)) * math.log1p(0.1))


def test_factory_builds_every_kind_and_its_controllers():
    from uwoc_mj.tracking.trackers import TRACKERS, make_tracker, make_tracker_controllers

    for kind in TRACKERS:
        extra = {"response": qpd, "response_slope": qpd_slope} if kind == "quadrant" else {}
        tracker = make_tracker(kind, n_axes=2, **extra)
        for ckind, gains in (("lqr", None), ("lqi", None), ("p", {"gain": (0.1, 0.4)})):
            ctrls = make_tracker_controllers(tracker, ckind, gains)
            assert len(ctrls) == 2
            x = tracker.step(Reading(v_d=5.0, qpd=(0.0, 0.0)), (0.0, 0.0))
            assert np.isfinite(ctrls[1].command(tracker.axis_view(x, 1)))
    with pytest.raises(ValueError, match="tracker kind"):
        make_tracker("kalman")


@pytest.mark.parametrize("rate_per_period", [0.0, 0.05, -0.08])
def test_circular_scan_gains_walk_follows_the_level_its_samples_show(rate_per_period):
    """A still target on the axis, the link's level changing by ``rate_per_period`` (relative,
    per period) for three turns of the circle: the gain's variance per period in the filter's
    next prediction is the square of that change (ln of one turn's mean V_d over the turn
    before, over N periods), never below q_x1_relative: on a steady level it is that."""
    q_floor, x1_v = 1e-5, 10.0
    f = CircularScanEKF(a_min_deg=1.0, a_max_deg=1.0, q_x1_relative=q_floor, x1_0=x1_v,
                        r=1e-6)
    n = f.points_per_circle
    for k in range(3 * n):
        psi = f.scan_deg(k)
        v = x1_v * math.exp(rate_per_period * k) * math.cos(math.radians(math.hypot(*psi)))
        f.step(Reading(v_d=v, psi_deg=psi), (0.0, 0.0))
    x1_hat = float(f.x[0])
    p_before = float(f.P[0, 0])
    f.coast((0.0, 0.0), (0.0, 0.0))
    walk = (float(f.P[0, 0]) - p_before) / x1_hat ** 2  # F's gain row is [1, 0, ...]
    assert walk == pytest.approx(max(q_floor, rate_per_period ** 2), rel=0.02)


def test_a_coast_decays_the_acceleration_in_floats_as_numpy_does(monkeypatch):
    """The coast's decay of the target's acceleration, entry by entry in floats
    (``z.item(i) * COAST_ALPHA_DECAY``): the state numpy's ``z[i_alpha] *= COAST_ALPHA_DECAY``
    leaves (an intp index array), bit for bit; the reference is the same coast with the
    decay set to 1 (x * 1.0 is x) and numpy's decay after it."""
    from uwoc_mj.tracking import bearing_ekf

    def made():
        f = QuadrantKF(response=np.tanh, response_slope=lambda x: 1 - np.tanh(x) ** 2)
        f.z[:] = np.linspace(0.3, 2.1, f.z.size)
        return f

    decay = bearing_ekf.COAST_ALPHA_DECAY
    f, reference = made(), made()
    assert f.order == 2 and f.n_axes == 2
    f._coast(0.0, (0.3, -0.2))
    monkeypatch.setattr(bearing_ekf, "COAST_ALPHA_DECAY", 1.0)
    reference._coast(0.0, (0.3, -0.2))
    expected = reference.z.copy()
    expected[np.array(reference.i_alpha, dtype=np.intp)] *= decay
    assert f.z.tobytes() == expected.tobytes()
    assert f.z[f.i_alpha].tolist() != reference.z[f.i_alpha].tolist()  # decayed
