"""Riccati gain against scipy-free references, and each controller's behaviour."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


# --------------------------------------------------------------------------- every in-range weight

def _table1_recursion(q_diag, r, n=5000):
    """K of the (x2, x3) LQR by iterating the Riccati recursion (no scipy)."""
    Q, R = np.diag(q_diag), np.array([[r]])
    X = Q.copy()
    for _ in range(n):
        K = np.linalg.solve(B_PHI.T @ X @ B_PHI + R, B_PHI.T @ X @ A_PHI)
        X = Q + A_PHI.T @ X @ (A_PHI - B_PHI @ K)
    return K


def test_lqr_at_the_largest_r_the_schema_allows_matches_the_riccati_recursion():
    # scipy's solver fails on (Q, 1e8) on some BLAS builds; the scaled problem has the same K.
    for r in (1e8, 1e10):
        np.testing.assert_allclose(lqr_gain((30.0, 1.0), r), _table1_recursion((30.0, 1.0), r)[0],
                                   rtol=1e-9)


def test_table1_gain_is_scipys_to_the_last_bits():
    """The doubling solve (numpy) gives Table 1's gain as scipy's Schur solver does, but for
    the last bits (scipy 1.17: 0.12872738772832104, 0.5763693760164169)."""
    k = lqr_gain((30.0, 1.0), 1000.0)
    assert k == pytest.approx((0.12872738772832104, 0.5763693760164169), rel=1e-13)
    assert (round(k[0], 4), round(k[1], 4)) == (0.1287, 0.5764)


def _plants():
    from uwoc_mj.tracking.control import AxisPlant
    from uwoc_mj.tracking.registry import TRACKERS
    from uwoc_mj.tracking.trackers import make_tracker

    optics = {"quadrant": {"response": lambda e: e, "response_slope": lambda e: 1.0}}
    return {kind: AxisPlant.of(make_tracker(kind, **optics.get(kind, {})))
            for kind in TRACKERS.names()}


PLANTS = _plants()

# Weights over the whole schema range (q_diag and q_integral 0 ... 1e9, r above 0 ... 1e8),
# with the values a fuzzer tries first: 0, the smallest subnormal, tiny and huge ones.
_weight = st.one_of(st.sampled_from([0.0, 5e-324, 1e-300, 1e-12, 1.0, 30.0, 1e9]),
                    st.floats(0.0, 1e9), st.floats(0.0, 1e-6))
_r = st.one_of(st.none(), st.sampled_from([5e-324, 1e-300, 1e-12, 10.0, 1000.0, 1e8]),
               st.floats(5e-324, 1e8), st.floats(5e-324, 1e-6))


@settings(deadline=None)
@given(kind=st.sampled_from(sorted(PLANTS)), controller=st.sampled_from(["lqr", "lqi"]),
       q1=_weight, q2=_weight, r=_r, q_integral=_weight)
def test_every_in_range_weight_designs_a_stabilising_gain_or_is_refused_by_name(
        kind, controller, q1, q2, r, q_integral):
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.tracking.control import CONTROLLERS, lqi_model, make_controllers

    table = {"q_diag": [q1, q2]} | ({} if r is None else {"r": r}) | (
        {"q_integral": q_integral} if controller == "lqi" else {})
    try:
        s = from_dict({"estimator": {"kind": kind}, "receiver": {
            "optics": "quadrant" if kind == "quadrant" else "bare"},
            "controller": {"kind": controller, **table}}, "<fuzz>")
    except UserInputError as error:  # refused: the message names the controller's keys
        assert any(f"controller.{key}" in str(error) for key in table), error
        return
    plant = PLANTS[kind]
    assert CONTROLLERS.of(s.controller) is CONTROLLERS[controller]
    (c,) = make_controllers(s.controller, plant, 1)
    A, B = (plant.A, plant.B) if controller == "lqr" else lqi_model(plant.A, plant.B)
    K = np.array([c.gain], dtype=float)  # alpha's feed-forward (scaled) moves no pole: B's
    assert np.all(np.isfinite(K))  # alpha row is 0, so A - B K stays block triangular
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0


def test_weights_below_the_floor_count_as_the_floor_and_the_rest_as_given():
    from uwoc_mj.tracking.control import WEIGHT_FLOOR, floored_weights

    assert floored_weights((30.0, 1.0), 1000.0, 1.0) == ((30.0, 1.0), 1000.0, 1.0)
    q, r, qi = floored_weights((0.0, 1.0), 10.0, None)
    assert q == (WEIGHT_FLOOR, 0.1) and r == 1.0 and qi is None
    q, r, qi = floored_weights((5e-324, 5e-324), 5e-324, 0.0)  # no floor a product can reach
    assert q == (1.0, 1.0) and r == 1.0 and qi == WEIGHT_FLOOR


def test_a_target_motion_tracker_with_an_unweighted_pointing_error_runs(tmp_path, capsys):
    from uwoc_mj.cli import main

    path = tmp_path / "s.toml"
    path.write_text('name = "w"\nduration_s = 1.0\n[estimator]\nkind = "target_motion"\n'
                    '[controller]\nq_diag = [0.0, 1.0]\nr = 10.0\n')
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 0
    assert "Traceback" not in capsys.readouterr().err


def test_one_default_lqr_weight_for_every_tracker_but_the_papers():
    from uwoc_mj.tracking.control import DEFAULT_LQR_R, TABLE1_LQR_R, AxisPlant
    from uwoc_mj.tracking.registry import TRACKERS, TrackerKind

    class Bare:  # a user's tracker that says nothing of R
        def axis_model(self):
            return A_PHI, B_PHI

        def controller_indices(self):
            return (1, 2)

    assert AxisPlant.of(Bare()).lqr_r == TrackerKind.default_lqr_r == DEFAULT_LQR_R == 10.0
    assert AxisPlant(A_PHI, B_PHI).lqr_r == DEFAULT_LQR_R
    assert {k: TRACKERS[k].default_lqr_r for k in TRACKERS.names()} == {
        k: TABLE1_LQR_R if k == "paper" else DEFAULT_LQR_R for k in TRACKERS.names()}
    assert DEFAULT_GAINS["lqr"]["r"] == TABLE1_LQR_R == 1000.0


def test_weights_with_no_stabilising_gain_on_the_trackers_own_model_are_refused_by_name(
        monkeypatch):
    import uwoc_mj
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.tracking import control

    solve = control._stabilising  # the paper's (x2, x3) solves; target_motion's model cannot
    monkeypatch.setattr(control, "_stabilising",
                        lambda A, *a: None if A.shape[0] > 2 else solve(A, *a))
    control._dlqr_gain.cache_clear()
    with pytest.raises(UserInputError, match=r"controller.r: the LQR Riccati equation has "
                       r"no stabilising solution .*\(q_diag, r\)"):
        uwoc_mj.simulate("default", duration_s=0.5, overrides={
            "estimator.kind": "target_motion", "controller.r": 7.0})
    control._dlqr_gain.cache_clear()
