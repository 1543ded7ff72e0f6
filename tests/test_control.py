"""Riccati gain against scipy-free references, and each controller's behaviour."""

import control as ct
import numpy as np
import pytest

from uwoc_mj.tracking.control import (
    A_PHI,
    B_PHI,
    DEFAULT_GAINS,
    PID,
    PID_OVERSHOOT_GAINS,
    StateFeedback,
    dlqr,
    lqr_gain,
    make_controller,
)


def test_table1_lqr_gain_to_four_decimals():
    k = lqr_gain((30.0, 1.0), 1000.0)
    assert round(k[0], 4) == 0.1287
    assert round(k[1], 4) == 0.5764


def test_dlqr_matches_python_control():
    Q, R = np.diag([30.0, 1.0]), np.array([[1000.0]])
    K, X, poles = dlqr(A_PHI, B_PHI, Q, R)
    K_ref, X_ref, poles_ref = ct.dlqr(A_PHI, B_PHI, Q, R)
    np.testing.assert_allclose(K, K_ref, rtol=1e-10)
    np.testing.assert_allclose(X, X_ref, rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(poles_ref), rtol=1e-10)
    assert np.all(np.abs(poles) < 1)


def test_dlqr_matches_iterated_riccati_recursion():
    Q, R = np.diag([30.0, 1.0]), np.array([[1000.0]])
    X = Q.copy()
    for _ in range(5000):
        K = np.linalg.solve(B_PHI.T @ X @ B_PHI + R, B_PHI.T @ X @ A_PHI)
        X = Q + A_PHI.T @ X @ (A_PHI - B_PHI @ K)
    np.testing.assert_allclose(dlqr(A_PHI, B_PHI, Q, R)[0], K, rtol=1e-8)


def test_dlqr_scalar_case_by_hand():
    q, r = 2.0, 3.0  # x+ = x + u: X^2 - qX - qr = 0
    x_expected = (q + np.sqrt(q * q + 4 * q * r)) / 2
    K, X, _ = dlqr(1.0, 1.0, q, r)
    assert X[0, 0] == pytest.approx(x_expected)
    assert K[0, 0] == pytest.approx(x_expected / (x_expected + r))


def test_dlqr_shape_errors_name_the_matrix():
    with pytest.raises(ValueError, match=r"Q must have shape \(2, 2\), got \(3, 3\)"):
        dlqr(A_PHI, B_PHI, np.eye(3), 1.0)


def test_state_feedback_is_eq21():
    c = StateFeedback((0.1, 0.4))
    assert c.command(np.array([5.0, 2.0, 3.0])) == pytest.approx(-0.1 * 2 - 0.4 * 3)


def test_none_controller_commands_zero():
    assert make_controller("none", {}).command(np.array([5.0, 3.0, 1.0])) == 0.0


def test_pid_integrates_and_resets():
    c = PID(kp=0.0, ki=0.5, kd=0.0)
    x = np.array([5.0, 2.0, 0.0])
    assert c.command(x) == pytest.approx(-1.0)
    assert c.command(x) == pytest.approx(-2.0)
    c.reset()
    assert c.command(x) == pytest.approx(-1.0)


def _noise_free_response(controller, n=150):
    x = np.array([5.0, 2.0, 3.0])
    x2 = []
    for _ in range(n):
        x2.append(x[1])
        u = controller.command(x)
        x = np.array([x[0], x[1] + x[2], x[2] + u])
    x2 = np.array(x2)
    outside = np.nonzero(np.abs(x2) > 0.2)[0]
    return int(outside[-1] + 1), float(x2.min())


def test_controller_behaviours_documented_in_control_module():
    settle = {k: _noise_free_response(make_controller(k, DEFAULT_GAINS[k]))
              for k in ("lqr", "p", "pi", "pid")}
    overshoot = _noise_free_response(make_controller("pid", PID_OVERSHOOT_GAINS))
    assert settle["lqr"][0] < settle["p"][0]  # the paper: LQR converges faster than P
    assert settle["pid"][0] < settle["pi"][0]  # Fig. 7: the derivative term settles faster
    assert (settle["pi"][0], settle["pid"][0]) == (28, 18)
    assert settle["pi"][1] == pytest.approx(-1.47, abs=0.01)
    assert settle["pid"][1] == pytest.approx(-0.21, abs=0.01)
    assert overshoot[1] == pytest.approx(-0.98, abs=0.01)  # Fig. 8: larger ki overshoots


def test_unknown_controller_kind_is_an_error():
    with pytest.raises(ValueError, match="lqr"):
        make_controller("mpc", {})
