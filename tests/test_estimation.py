"""The EKF of Section 3.1 against finite differences and an independent numpy implementation."""

import math

import numpy as np
import pytest

from uwoc_mj.tracking.abstract import run_paper_plant
from uwoc_mj.tracking.control import StateFeedback
from uwoc_mj.tracking.paper_ekf import (
    A_PAPER,
    ANGLE_SCALE,
    EKFSettings,
    PaperEKF,
    measurement,
    measurement_jacobian,
)

TABLE1 = EKFSettings(x0=(5.0, 2.0, 3.0), p0_diag=(100.0,) * 3, q_diag=(0.0025,) * 3,
                     r_diag=(1.0, 1.0))


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_jacobian_matches_central_differences_of_h(unit):
    scale = ANGLE_SCALE[unit]
    rng = np.random.default_rng(1)
    for _ in range(50):
        x = np.array([rng.uniform(1, 8), rng.uniform(-20, 20), rng.uniform(-3, 3)])
        u, psi, psi_prev = rng.uniform(-1, 1), rng.uniform(-10, 10), rng.uniform(-10, 10)
        jac = measurement_jacobian(x, u, psi, psi_prev, scale)
        numeric = np.empty((2, 3))
        for j in range(3):
            step = np.zeros(3)
            step[j] = 1e-6
            numeric[:, j] = (measurement(x + step, u, psi, psi_prev, scale)
                             - measurement(x - step, u, psi, psi_prev, scale)) / 2e-6
        np.testing.assert_allclose(jac, numeric, rtol=1e-6, atol=1e-9)


def test_jacobian_in_degrees_carries_pi_over_180():
    x = np.array([5.0, 30.0, 0.0])
    jac = measurement_jacobian(x, 0.0, 0.0, 0.0, ANGLE_SCALE["deg"])
    assert jac[0, 1] == pytest.approx(-5.0 * math.sin(math.radians(30)) * math.pi / 180)


def _numpy_ekf(settings, measurements, controls, scans, scale):
    """Eqs. 11-20 written out, independently of filterpy, with eq. 20's (I - KC) P."""
    x = np.array(settings.x0, float)
    P = np.diag(settings.p0_diag)
    Q, R = np.diag(settings.q_diag), np.diag(settings.r_diag)
    out = []
    for k, (v_d, psi) in enumerate(zip(measurements, scans, strict=True)):
        if k == 0:
            C = np.array([[math.cos((x[1] + psi) * scale),
                           -x[0] * math.sin((x[1] + psi) * scale) * scale, 0.0]])
            y, r = np.array([v_d]), R[:1, :1]
            yhat = np.array([x[0] * math.cos((x[1] + psi) * scale)])
        else:
            u_prev = controls[k - 1]
            x = np.array([x[0], x[1] + x[2], x[2] + u_prev])  # eq. 11
            P = A_PAPER @ P @ A_PAPER.T + Q  # eq. 12
            a_now = (x[1] + psi) * scale
            a_prev = (x[1] - x[2] + u_prev + scans[k - 1]) * scale
            yhat = np.array([x[0] * math.cos(a_now), x[0] * math.cos(a_prev)])  # eq. 15
            C = np.array([  # eq. 17
                [math.cos(a_now), -x[0] * math.sin(a_now) * scale, 0.0],
                [math.cos(a_prev), -x[0] * math.sin(a_prev) * scale,
                 x[0] * math.sin(a_prev) * scale],
            ])
            y, r = np.array([v_d, measurements[k - 1]]), R
        K = P @ C.T @ np.linalg.inv(C @ P @ C.T + r)  # eq. 18
        x = x + K @ (y - yhat)  # eq. 19
        P = (np.eye(3) - K @ C) @ P  # eq. 20
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_filterpy_ekf_equals_plain_numpy_equations(unit):
    settings = EKFSettings(**{**TABLE1.__dict__, "angle_unit": unit})
    run = run_paper_plant(PaperEKF(settings), [StateFeedback((0.1287, 0.5764))], (5, 2, 3), 60,
                   (0.0025,) * 3, 0.001, np.random.default_rng(3))
    reference = _numpy_ekf(settings, run.v_d, run.u, run.psi_deg, ANGLE_SCALE[unit])
    np.testing.assert_allclose(run.x_hat, reference, rtol=1e-7, atol=1e-9)


def test_ekf_tracks_the_radian_reading_of_the_paper():
    settings = EKFSettings(**{**TABLE1.__dict__, "angle_unit": "rad"})
    run = run_paper_plant(PaperEKF(settings), [StateFeedback((0.1, 0.4))], (5, 2, 3), 200,
                   (0.0025,) * 3, 0.001, np.random.default_rng(0))
    error = run.x_hat[50:] - run.x[50:]
    assert np.sqrt(np.mean(error[:, 1] ** 2)) < 0.2
    assert np.sqrt(np.mean(error[:, 0] ** 2)) < 0.3


def test_ekf_finds_a_still_misalignment_in_degrees_when_x1_is_steady():
    # Physically: a steady gain (no x1 random walk) and a 6 degree offset, open loop.
    settings = EKFSettings(x0=(5.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01),
                           q_diag=(1e-6, 1e-4, 1e-6), r_diag=(0.001, 0.001))
    run = run_paper_plant(PaperEKF(settings), [StateFeedback((0.0, 0.0))], (5, 6, 0), 300,
                   (0.0, 0.0, 0.0), 0.001, np.random.default_rng(2))
    assert abs(run.x_hat[-1, 1] - 6.0) < 1.5
    assert np.all(np.isfinite(run.x_hat))


@pytest.mark.parametrize("engine", ["c", "numpy"])
def test_first_step_uses_one_sample_and_later_steps_two(engine):
    ekf = PaperEKF(TABLE1, engine=engine)
    ekf.step(5.0, 0.0, -2.0)
    assert ekf.update_rows == 1
    ekf.step(5.0, 0.0, -4.0)
    assert ekf.update_rows == 2


def test_bad_settings_name_the_matrix():
    with pytest.raises(ValueError, match=r"estimator.q_diag must have shape \(3,\)"):
        PaperEKF(EKFSettings(x0=(5, 0, 0), p0_diag=(1, 1, 1), q_diag=(1, 1), r_diag=(1, 1)))
    with pytest.raises(ValueError, match="angle_unit"):
        PaperEKF(EKFSettings(**{**TABLE1.__dict__, "angle_unit": "grad"}))
