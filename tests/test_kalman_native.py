"""The compiled predict and update (tracking/kalman.c) against numpy's arithmetic, to 1e-12."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import missing_build_problem
from test_kalman import SETTINGS, _drive, two_axis_settings

from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.kalman import singular
from uwoc_mj.tracking.paper_ekf import (
    EKFSettings,
    PaperEKF,
    measurement,
    measurement_jacobian,
    measurement_terms,
)
from uwoc_mj.tracking.two_axis_ekf import TwoAxisEKF, TwoAxisEKFSettings

predict, update, mix, paper_step, target_measure, two_axis_step = kalman_native.functions()[:6]


def _spd(rng, n, scale=1.0):
    a = rng.normal(0.0, scale, (n, n))
    return a @ a.T + scale * scale * 0.1 * np.eye(n)


def _close(ours, ref, tol=1e-12):
    """Within tol of the reference, relative to the reference's largest entry."""
    ref = np.asarray(ref, dtype=float)
    assert np.max(np.abs(np.asarray(ours) - ref)) <= tol * max(np.max(np.abs(ref)), 1e-300)


@pytest.mark.parametrize("n, m", [(3, 1), (3, 2), (5, 2), (7, 1), (7, 3), (9, 4)])
def test_predict_and_update_are_numpys_on_random_inputs(n, m):
    rng = np.random.default_rng(100 * n + m)
    for _ in range(200):
        k = int(rng.integers(1, 3))
        x, P = rng.normal(0.0, 3.0, n), _spd(rng, n)  # noqa: N806
        F, B, u, Q = rng.normal(size=(n, n)), rng.normal(size=(n, k)), rng.normal(size=k), _spd(  # noqa: N806
            rng, n, 0.1)
        x_ref, p_ref = F @ x + B @ u, F @ P @ F.T + Q
        predict(x, P, F, B, u, Q)
        _close(x, x_ref)
        _close(P, p_ref)
        H, y, R = rng.normal(size=(m, n)), rng.normal(size=m), _spd(rng, m, 0.3)  # noqa: N806
        extra = float(rng.uniform(0.0, 0.1))
        hold, symmetrize = bool(rng.uniform() < 0.3), bool(rng.uniform() < 0.5)
        r = R + extra * np.eye(m)
        S = H @ P @ H.T + r  # noqa: N806
        SI = np.linalg.inv(S)  # noqa: N806
        nis = float(y @ SI @ y)
        K = P @ H.T @ SI  # noqa: N806
        if hold:
            K[0, :] = 0.0
        ikh = np.eye(n) - K @ H
        x_new, p_new = x + K @ y, ikh @ P @ ikh.T + K @ r @ K.T
        if symmetrize:
            p_new = 0.5 * (p_new + p_new.T)
        gate = float(rng.choice([0.0, 0.5 * nis, 2.0 * nis]))
        x_in, p_in = x.copy(), P.copy()
        status, nis_c, y0, s00, logdet = update(x, P, H, y, R, extra, gate, hold, symmetrize)
        assert math.isclose(nis_c, nis, rel_tol=1e-12)
        assert y0 == y[0] and math.isclose(s00, S[0, 0], rel_tol=1e-12)
        assert math.isclose(logdet, np.linalg.slogdet(S)[1], rel_tol=1e-12, abs_tol=1e-12)
        if gate and nis > gate:
            assert status == kalman_native.REJECTED
            np.testing.assert_array_equal(x, x_in)  # untouched
            np.testing.assert_array_equal(P, p_in)
        else:
            assert status == kalman_native.UPDATED
            _close(x, x_new)
            _close(P, p_new)


def test_mix_is_the_imms_moments_bit_for_bit():
    """target_motion's mixing and combination in numpy (element-wise, no BLAS: the kernel's
    sums run in the same order, so the same bits), outputs in place of the inputs."""
    rng = np.random.default_rng(3)
    for r, c, n in [(2, 2, 4), (2, 1, 7), (3, 2, 5)]:
        w = rng.uniform(0.0, 1.0, (r, c))
        xs = [rng.normal(size=n) for _ in range(r)]
        ps = [_spd(rng, n) for _ in range(r)]
        ref = []
        for j in range(c):
            x = sum(w[i, j] * xs[i] for i in range(r))
            ref.append((x, sum(w[i, j] * (ps[i] + np.outer(xs[i] - x, xs[i] - x))
                               for i in range(r))))
        xo, po = xs[:c], ps[:c]  # in place
        mix(w, xs, ps, xo, po)
        for (x, p), xj, pj in zip(ref, xo, po, strict=True):
            np.testing.assert_array_equal(xj, x)
            np.testing.assert_array_equal(pj, p)
    with pytest.raises(ValueError, match="r x c"):
        mix(np.ones(3), [np.zeros(2)] * 2, [np.eye(2)] * 2, [np.zeros(2)], [np.eye(2)])


def test_a_singular_or_non_finite_s_leaves_x_and_p_alone():
    x, P = np.array([1.0, 2.0, 3.0]), np.diag([1e-30, 1.0, 1.0])  # noqa: N806
    H = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]  # noqa: N806 - both rows measure x1 only
    for R in (np.zeros((2, 2)), np.zeros((3, 3))):  # noqa: N806 - R's top-left block is used
        status, nis, *_ = update(x, P, H, (0.1, 0.2), R, 0.0, 0.0, False, False)
        assert status == kalman_native.SINGULAR and math.isnan(nis)
        assert singular(np.array([[1e-30, 1e-30], [1e-30, 1e-30]]))  # kalman.py agrees
    P[0, 0] = math.inf
    status, *_ = update(x, P, H, (0.1, 0.2), np.eye(2), 0.0, 0.0, False, False)
    assert status == kalman_native.NOT_FINITE
    np.testing.assert_array_equal(x, [1.0, 2.0, 3.0])


def test_sizes_that_do_not_fit_are_errors():
    x, P = np.zeros(3), np.eye(3)  # noqa: N806
    with pytest.raises(ValueError, match="sizes do not fit"):
        predict(x, P, np.eye(2), np.zeros((3, 1)), 0.5, np.eye(3))
    with pytest.raises(ValueError, match="sizes do not fit"):
        update(x, P, [1.0, 0.0], (0.1,), np.eye(1), 0.0, 0.0, False, False)
    with pytest.raises(TypeError, match="float64"):
        update(x, P, np.zeros(3, dtype=np.float32), (0.1,), np.eye(1), 0.0, 0.0, False, False)


def test_the_measurement_terms_are_the_numpy_functions_bit_for_bit():
    rng = np.random.default_rng(5)
    for _ in range(500):
        x = rng.normal(0.0, [3.0, 20.0, 2.0])
        u, psi, psi_prev = rng.normal(0.0, [0.5, 10.0, 10.0])
        scale = float(rng.choice([math.pi / 180.0, 1.0]))
        hx, H = measurement_terms(x.tolist(), u, psi, psi_prev, scale, True)  # noqa: N806
        assert list(hx) == measurement(x, u, psi, psi_prev, scale).tolist()
        assert list(H) == measurement_jacobian(x, u, psi, psi_prev, scale).ravel().tolist()
        hx, H = measurement_terms(x.tolist(), 0.0, psi, psi, scale, False)  # noqa: N806
        assert list(hx) == measurement(x, 0.0, psi, psi, scale)[:1].tolist()
        assert list(H) == measurement_jacobian(x, 0.0, psi, psi, scale)[0].tolist()


@pytest.mark.parametrize("terms_name, x_std, seed", [
    ("two_axis_terms", (3.0, 20.0, 2.0, 20.0, 2.0), 6),
    ("two_axis_rate_terms", (3.0, 20.0, 2.0, 20.0, 2.0, 0.2), 16)])
def test_the_two_axis_terms_are_the_numpy_functions_bit_for_bit(terms_name, x_std, seed):
    """The joint filter's float terms, five states or six with x1's change per period."""
    from uwoc_mj.tracking import two_axis_ekf
    from uwoc_mj.tracking.two_axis_ekf import two_axis_measurement, two_axis_measurement_jacobian

    terms = getattr(two_axis_ekf, terms_name)
    rng = np.random.default_rng(seed)
    for _ in range(500):
        x = rng.normal(0.0, x_std)
        u, psi, psi_prev = (rng.normal(0.0, s, 2) for s in (0.5, 10.0, 10.0))
        scale = float(rng.choice([math.pi / 180.0, 1.0]))
        hx, H = terms(x.tolist(), u, psi, psi_prev, scale, True)  # noqa: N806
        assert list(hx) == two_axis_measurement(x, u, psi, psi_prev, scale).tolist()
        assert list(H) == two_axis_measurement_jacobian(
            x, u, psi, psi_prev, scale).ravel().tolist()
        hx, H = terms(x.tolist(), u, psi, psi_prev, scale, False)  # noqa: N806
        assert list(hx) == two_axis_measurement(x, u, psi, psi_prev, scale)[:1].tolist()
        assert list(H) == two_axis_measurement_jacobian(x, u, psi, psi_prev, scale)[0].tolist()


@pytest.mark.parametrize("n_axes, order", [(1, 1), (1, 2), (2, 2)])
def test_the_target_motion_terms_are_h_and_its_jacobian_bit_for_bit(n_axes, order):
    from uwoc_mj.tracking.target_motion import TargetMotionEKF

    f = TargetMotionEKF(n_axes=n_axes, order=order)
    rng = np.random.default_rng(9)
    for _ in range(300):
        z = rng.normal(0.0, 1.0, f.n) * 10.0
        psi, psi_prev, g_prev = (tuple(rng.normal(0.0, 8.0, n_axes)) for _ in range(3))
        for prev in (None, psi_prev):
            hx, H = f.terms(z.tolist(), psi, prev, g_prev)  # noqa: N806
            assert hx == f.h(z, psi, prev, g_prev).tolist()
            assert H == f.jacobian(z, psi, prev, g_prev).ravel().tolist()


def _target_reading(rng, g):
    """A target-motion sample: a level of 5 V that dims fivefold (a gain jump) or goes dark
    now and then, noisy, on a wide scan, with extra variance."""
    from uwoc_mj.tracking.readings import Reading

    level = 5.0 * (0.2 if rng.uniform() < 0.05 else 1.0) * (
        0.0 if rng.uniform() < 0.03 else 1.0)
    v_d = max(level + rng.normal(0.0, 0.1), 0.0)
    return Reading(v_d=v_d, psi_deg=tuple(rng.normal(0.0, 6.0, 2)), gimbal_rate_deg=g,
                   extra_variance=float(rng.uniform(0.0, 1e-3)))


@pytest.mark.parametrize("n_axes, order, two_sample, gate", [
    (1, 2, True, 0.0), (1, 1, True, 9.0), (2, 2, True, 0.0), (2, 2, False, 6.0)])
def test_a_target_motion_sample_in_one_call_is_the_three_steps_bit_for_bit(
        n_axes, order, two_sample, gate):
    """A target-motion model's sample on the kernel in one ``target_measure`` (terms, the
    gain-jump test, R, the update) gives the three steps' numbers bit for bit: random levels
    (dips below the floor, jumps), scans, gimbal rates, extra variance and fading, coasts,
    with and without the previous sample, with the gate: z, P, NIS, its rows, the
    log-likelihood, jumps, rejections and the innovation."""
    from uwoc_mj.tracking.target_motion import TargetMotionEKF

    def drive(f, seed):
        rng = np.random.default_rng(seed)
        f.use_fading("estimated")
        out = []
        for _ in range(400):
            u = tuple(rng.normal(0.0, 0.3, n_axes))
            g = tuple(rng.normal(0.0, 0.5, 2))
            if rng.uniform() < 0.08:
                f.coast(u, g)
            else:
                reading = _target_reading(rng, g)
                f.step(reading, u)
            out.append((f.z.tobytes(), f.P.tobytes(), repr(f.nis), f.nis_dim,
                        repr(f.log_likelihood), f.jumped, f.rejected, f.last_innovation))
        return out

    kwargs = {"n_axes": n_axes, "order": order, "two_sample": two_sample, "gate": gate}
    assert TargetMotionEKF.measure_in_one_call  # a run's filter takes the one call
    seen = set()
    for seed in (3, 4):
        three = TargetMotionEKF(**kwargs)
        three.measure_in_one_call = False
        ours, theirs = drive(TargetMotionEKF(**kwargs), seed), drive(three, seed)
        assert ours == theirs
        seen |= {("rows", rows) for _, _, _, rows, *_ in ours}
        seen |= {("jumped", j) for *_, j, _, _ in ours} | {("rejected", r) for *_, r, _ in ours}
    # Every path was taken: one and two rows, a jump, a rejection where gated.
    assert {("rows", 1), ("jumped", True)} <= seen
    assert ("rows", 2) in seen or not two_sample
    assert ("rejected", True) in seen or not gate


def _drawn_rates(rng, n_axes: int):
    """(u_{k-1}, the gimbal's rate) drawn as a period's callers may pass them: tuples of
    floats, of numpy's floats, lists longer than the axes, a scalar u, a tuple of n_axes."""
    u, g = rng.normal(0.0, 0.3, 3), rng.normal(0.0, 0.5, 3)
    kind = rng.integers(5)
    u = (tuple(u.tolist()) if kind == 0 else tuple(u) if kind == 1
         else u.tolist() if kind == 2 else float(u[0]) if kind == 3
         else tuple(u[:n_axes].tolist()))
    return u, tuple(g[:2].tolist()) if kind != 2 else g.tolist()


@pytest.mark.parametrize("n_axes, x1_0, p_stay, gated", [
    (1, 5.0, 0.999, False), (2, 5.0, 0.999, False), (1, None, 0.9, True), (2, None, 0.98, True)])
def test_a_target_motion_period_in_one_call_is_the_imms_steps_bit_for_bit(
        n_axes, x1_0, p_stay, gated):
    """The target-motion IMM's period on the kernel in one ``target_step`` (the mixing, both
    models' prediction and measurement, the probabilities, the combination) gives the steps'
    numbers bit for bit on random samples: dips below the floor, gain jumps, scans, gimbal
    rates and u_{k-1} as tuples, lists, numpy floats and a scalar, extra variance, the
    estimated fading, coasts, restarts from a fit and reacquisitions, the gain unknown at
    the start, the gate: the mixture's z, P, mu, NIS and x, and each model's z, P, NIS,
    log-likelihood, jump, rejections, previous sample and rates."""
    from uwoc_mj.tracking.target_motion import TargetMotionIMM

    def drive(f, seed):
        rng = np.random.default_rng(seed)
        for model in f.models:
            model.use_fading("estimated")
            model.gate = 4.0 if gated else 0.0
        out = []
        for _ in range(400):
            u, g = _drawn_rates(rng, n_axes)
            what = rng.uniform()
            if what < 0.06:
                x = f.coast(u, g)
            elif what < 0.07:
                f.start_from(5.0, (0.5, -0.3), 1.0)
                x = f.x
            else:
                reading = _target_reading(rng, g)
                x = f.step(reading, u)
                if rng.uniform() < 0.01:
                    x = f.reacquire(reading, 1.0)
            models = tuple((m.z.tobytes(), m.P.tobytes(), repr(m.nis), m.nis_dim,
                            repr(m.log_likelihood), m.jumped, m.rejected, m._rejections,
                            repr(m._prev), repr(m._g_prev), repr(m._g_next),
                            repr(m.fading_variance())) for m in f.models)
            out.append((x.tobytes(), f.z.tobytes(), f.P.tobytes(), f.mu.tobytes(),
                        repr(f.nis), f.nis_dim, models))
        return out

    kwargs = {"n_axes": n_axes, "x1_0": x1_0, "p_stay": p_stay}
    calls = []
    for seed in (7, 8):
        one, steps = TargetMotionIMM(**kwargs), TargetMotionIMM(**kwargs)
        assert one.step_in_one_call  # a run's path
        native = list(one._native)
        kernel = native[9]
        native[9] = lambda *a, kernel=kernel: calls.append(1) or kernel(*a)
        one._native = tuple(native)
        steps.step_in_one_call = False
        ours, theirs = drive(one, seed), drive(steps, seed)
        assert ours == theirs
        rows = {m[3] for *_, models in ours for m in models}
        assert {1, 2} <= rows and any(m[5] for *_, models in ours for m in models)  # a jump
        assert not gated or any(m[6] for *_, models in ours for m in models)  # a rejection
    assert len(calls) > 600  # the one call was taken


def test_a_target_motion_sample_in_one_call_computes_its_terms_only_in_the_kernel():
    """The one ``target_measure`` call takes the sample's terms, level and R itself: the
    Python steps that computed them before it (``_now_terms``, h) are not run as well."""
    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.target_motion import TargetMotionEKF

    f = TargetMotionEKF(n_axes=2)
    calls = []
    f._now_terms = lambda *a: calls.append(a) or TargetMotionEKF._now_terms(f, *a)
    f.h = lambda *a: calls.append(a) or TargetMotionEKF.h(f, *a)
    for v_d in (5.0, 4.9, 5.1):
        f.step(Reading(v_d=v_d, psi_deg=(1.0, -2.0), gimbal_rate_deg=(0.0, 0.0)), (0.0, 0.0))
    assert calls == []


@pytest.mark.parametrize("name", ["quadrant", "narrow_link"])
def test_the_quadrant_terms_are_h_and_its_jacobian_bit_for_bit(name):
    import tomllib

    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict

    path = find_scenario(name)
    loop = Run(from_dict(tomllib.loads(path.read_text()), str(path))).loop
    end = getattr(loop, "receiver", None)  # the receiver's End, where the loop has one
    f = end.tracker if end is not None else loop.pointing.supervisor.tracker
    rng = np.random.default_rng(12)
    every = ["sum"] + [(kind, a) for kind in ("q", "edge") for a in range(f.n_axes)]
    for _ in range(300):
        z = rng.normal(0.0, 1.0, f.n) * 2.0
        psi = tuple(rng.normal(0.0, 1.0, f.n_axes))
        rows = [r for r in every if rng.uniform() < 0.6] or ["sum"]
        hx, H = f.terms(z.tolist(), psi, rows)  # noqa: N806
        # exact, NaN (a difference with nothing on the detector) where the numpy one has it
        np.testing.assert_array_equal(hx, f.h(z, psi, rows))
        np.testing.assert_array_equal(H, f.jacobian(z, psi, rows).ravel())


def _same_path(a, b, tol):
    for (xa, pa, na, ra), (xb, pb, nb, rb) in zip(a, b, strict=True):
        _close(xa, xb, tol)
        _close(pa, pb, tol)
        assert ra == rb
        assert (math.isnan(na) and math.isnan(nb)) or math.isclose(na, nb, rel_tol=1e-9)


def test_the_paper_filter_on_the_kernel_follows_numpy():
    """Every path of step (gaps, extra variance, the gate, outliers), 400 periods of a filter
    that stays on track: the kernel's estimate and P stay within 1e-11 of numpy's."""
    ours = _drive(PaperEKF(SETTINGS, engine="c"), np.random.default_rng(7), 400)
    theirs = _drive(PaperEKF(SETTINGS, engine="numpy"), np.random.default_rng(7), 400)
    _same_path(ours, theirs, 1e-11)
    assert any(rejected for *_, rejected in ours)  # the gate was exercised


def test_the_two_axis_filter_on_the_kernel_follows_numpy():
    settings = two_axis_settings()
    ours = _drive(TwoAxisEKF(settings, engine="c"), np.random.default_rng(8), 300, True)
    theirs = _drive(TwoAxisEKF(settings, engine="numpy"), np.random.default_rng(8), 300, True)
    _same_path(ours, theirs, 1e-10)


def test_the_two_axis_filter_with_the_x1_rate_on_the_kernel_follows_numpy():
    """The six-state layout of a steered partner (x1's change per period appended)."""
    from uwoc_mj.tracking.two_axis_ekf import X1_RATE_Q_V2

    def both(v):
        return (v[0], v[1], v[2], v[1], v[2])
    settings = TwoAxisEKFSettings(x0=None, p0_diag=both(SETTINGS.p0_diag),
                                  q_diag=both(SETTINGS.q_diag), r_diag=SETTINGS.r_diag,
                                  x1_rate_q=X1_RATE_Q_V2)
    ours = _drive(TwoAxisEKF(settings, engine="c"), np.random.default_rng(9), 300, True)
    theirs = _drive(TwoAxisEKF(settings, engine="numpy"), np.random.default_rng(9), 300, True)
    assert ours[0][0].shape == (6,)
    _same_path(ours, theirs, 1e-10)


def test_one_step_of_the_paper_filter_from_random_states_is_numpys():
    """From the same random state and sample, one step of each engine: 1e-12."""
    rng = np.random.default_rng(11)
    settings = EKFSettings(**{**SETTINGS.__dict__, "angle_unit": "rad"})
    for _ in range(300):
        x, P = rng.normal(0.0, [2.0, 0.3, 0.05]) + [5.0, 0.0, 0.0], _spd(rng, 3, 0.1)  # noqa: N806
        v_prev, psi_prev = float(rng.normal(5.0, 0.5)), float(rng.normal(0.0, 0.2))
        args = (float(rng.normal(5.0, 0.5)), float(rng.normal(0.0, 0.1)),
                float(rng.normal(0.0, 0.2)), float(rng.uniform(0.0, 1e-3)),
                float(rng.choice([0.0, 9.0])))
        out = []
        for engine in ("c", "numpy"):
            f = PaperEKF(settings, engine=engine)
            f._kf.x, f._kf.P = x.copy(), P.copy()
            f._x1_unknown, f._started = False, True
            f._prev_vd, f._prev_psi = v_prev, psi_prev
            out.append((f.step(*args), f.P, f.nis, f.rejected, f.last_innovation))
        (xa, pa, na, ra, ia), (xb, pb, nb, rb, ib) = out
        _close(xa, xb)
        _close(pa, pb)
        assert ra == rb and math.isclose(na, nb, rel_tol=1e-12)
        assert ia[0] == pytest.approx(ib[0], rel=1e-12, abs=1e-15)
        assert ia[1] == pytest.approx(ib[1], rel=1e-12)


def _three_calls(ekf):
    """``ekf`` on the kernel's three calls a period (predict, measurement_terms in Python
    floats, update) instead of its one ``paper_step``."""
    assert ekf._paper_step is not None  # the paper's filter takes the one call by default
    ekf._paper_step = None
    return ekf


@pytest.mark.parametrize("settings", [
    SETTINGS, EKFSettings(**{**SETTINGS.__dict__, "x0": None}),
    EKFSettings(**{**SETTINGS.__dict__, "angle_unit": "rad"}),
    EKFSettings(**{**SETTINGS.__dict__, "r_diag": (0.0, 0.0)})])
def test_a_period_in_one_call_is_the_three_calls_bit_for_bit(settings):
    """The paper's period in one ``paper_step`` gives the three calls' numbers bit for bit on
    every path of step (gaps, extra variance, the gate, outliers; x1 from the first sample;
    the literal radians; R = 0, whose S can be singular): estimate, P, NIS, rejections, the
    innovation the fading estimator reads, the skips."""
    def drive(ekf, seed):
        out = _drive(ekf, np.random.default_rng(seed), 400)
        return out, ekf.last_innovation, ekf.skipped, ekf.update_rows

    for seed in (7, 8):
        one = PaperEKF(settings)
        ours, theirs = drive(one, seed), drive(_three_calls(PaperEKF(settings)), seed)
        for (xa, pa, na, ra), (xb, pb, nb, rb) in zip(ours[0], theirs[0], strict=True):
            assert xa.tobytes() == xb.tobytes() and pa.tobytes() == pb.tobytes()
            assert ra == rb and (na == nb or (math.isnan(na) and math.isnan(nb)))
        assert ours[1:] == theirs[1:]
    # A zero signal without noise: S singular, the update skipped alike.
    if settings.r_diag == (0.0, 0.0):
        a, b = PaperEKF(settings), _three_calls(PaperEKF(settings))
        for f in (a, b):
            f._kf.x[:] = (0.0, 0.0, 0.0)
            f._kf.P[:] = np.diag([0.0, 1.0, 1.0])
            f._x1_unknown = False
            f.step(0.0, 0.0, 0.0)
        assert a.skipped and b.skipped and a.x.tobytes() == b.x.tobytes()


def _one_step(f, x, P, started, prev, args):  # noqa: N803
    """One step of filter ``f`` from state (x, P), started or not, with the previous sample
    ``prev`` = (V_d, psi) or (None, None): what it returns and keeps, as bytes and floats."""
    f._kf.x, f._kf.P = x.copy(), P.copy()
    f._x1_unknown, f._started = False, started
    f._prev_vd, f._prev_psi = prev
    return (f.step(*args).tobytes(), f.P.tobytes(), repr(f.nis), f.rejected,
            f.last_innovation, f.update_rows)


def _two_axis_three_calls(ekf):
    """The joint two-axis filter on the kernel's three calls a period."""
    assert ekf._two_axis_step is not None  # the one call by default
    ekf._two_axis_step = None
    return ekf


@pytest.mark.parametrize("rate", [False, True])
@pytest.mark.parametrize("x0_unset", [False, True])
def test_a_two_axis_period_in_one_call_is_the_three_calls_bit_for_bit(rate, x0_unset):
    """The joint two-axis filter (five states, or six with x1's change per period) in one
    ``two_axis_step`` a period gives the three calls' numbers bit for bit on every path of
    step, and from random states."""
    from uwoc_mj.tracking.two_axis_ekf import X1_RATE_Q_V2

    base = two_axis_settings()
    settings = TwoAxisEKFSettings(x0=None if x0_unset else base.x0, p0_diag=base.p0_diag,
                                  q_diag=base.q_diag, r_diag=base.r_diag,
                                  x1_rate_q=X1_RATE_Q_V2 if rate else None)

    def drive(ekf, seed):
        out = _drive(ekf, np.random.default_rng(seed), 300, True)
        return ([(x.tobytes(), p.tobytes(), repr(nis), rejected) for x, p, nis, rejected in out],
                ekf.last_innovation, ekf.skipped, ekf.update_rows)

    for seed in (8, 9):
        ours = drive(TwoAxisEKF(settings), seed)
        assert ours == drive(_two_axis_three_calls(TwoAxisEKF(settings)), seed)
        assert any(rejected for *_, rejected in ours[0])
    rng = np.random.default_rng(13)
    n = 6 if rate else 5
    for _ in range(1000):
        x = rng.normal(0.0, 2.0, n) + np.eye(n)[0] * 5.0
        P = _spd(rng, n, 0.3)  # noqa: N806
        v_prev, psi_prev = float(rng.normal(5.0, 0.5)), rng.normal(0.0, 5.0, 2)
        args = (float(rng.normal(5.0, 0.5)), rng.normal(0.0, 0.5, 2), list(rng.normal(0, 5, 2)),
                float(rng.uniform(0.0, 1e-3)), float(rng.choice([0.0, 9.0])))
        started, both = bool(rng.uniform() < 0.9), bool(rng.uniform() < 0.8)
        prev = (v_prev, psi_prev) if both else (None, None)
        assert _one_step(TwoAxisEKF(settings), x, P, started, prev, args) == _one_step(
            _two_axis_three_calls(TwoAxisEKF(settings)), x, P, started, prev, args)


def test_a_period_in_one_call_from_random_states_is_the_three_calls_bit_for_bit():
    rng = np.random.default_rng(12)
    for _ in range(5000):
        x, P = rng.normal(0.0, [2.0, 3.0, 0.5]) + [5.0, 0.0, 0.0], _spd(rng, 3, 0.3)  # noqa: N806
        v_prev, psi_prev = float(rng.normal(5.0, 0.5)), float(rng.normal(0.0, 5.0))
        args = (float(rng.normal(5.0, 0.5)), float(rng.normal(0.0, 0.5)),
                float(rng.normal(0.0, 5.0)), float(rng.uniform(0.0, 1e-3)),
                float(rng.choice([0.0, 9.0])))
        started, both = bool(rng.uniform() < 0.9), bool(rng.uniform() < 0.8)
        prev = (v_prev, psi_prev) if both else (None, None)
        assert _one_step(PaperEKF(SETTINGS), x, P, started, prev, args) == _one_step(
            _three_calls(PaperEKF(SETTINGS)), x, P, started, prev, args)


def test_a_missing_build_is_refused_with_the_build_command(monkeypatch, tmp_path):
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.scenario import from_dict

    missing_build_problem(monkeypatch, kalman_native, "kalman.c")
    with pytest.raises(kalman_native.NativeBuildError, match="not built: run"):
        PaperEKF(SETTINGS)
    PaperEKF(SETTINGS, engine="numpy")  # the reference needs no build
    with pytest.raises(UserInputError, match=r"estimator\.kind: 'paper' cannot run.*not built"):
        from_dict({"estimator": {"kind": "paper"}}, str(tmp_path / "s.toml"))


@pytest.mark.parametrize("name", ["default", "two_axis", "laser_narrow_fov", "quadrant",
                                  "tracking_sway"])
def test_each_shipped_tracker_on_the_kernel_writes_numpys_trace(name, monkeypatch):
    """The closed loop of the scenario, 8 s, once on numpy's arithmetic and once on the
    kernel: every value of the trace within 1e-9 relative (of its column's scale)."""
    import tomllib

    from uwoc_mj.resources import find_scenario
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.sim.loop import ClosedLoop
    from uwoc_mj.sim.world import World
    from uwoc_mj.tracking import bearing_ekf, paper_ekf

    path = find_scenario(name)
    table = tomllib.loads(path.read_text()) | {"duration_s": 8.0}
    traces = []
    for kernel in ("numpy", "c"):
        monkeypatch.setattr(bearing_ekf, "DEFAULT_KERNEL", kernel)
        monkeypatch.setattr(paper_ekf, "DEFAULT_ENGINE", kernel)
        s = from_dict(table, str(path))
        loop = ClosedLoop(World(s), np.random.default_rng(s.seed))
        traces.append(loop.run().filled.copy())
    ref, ours = traces
    assert ref.shape == ours.shape
    scale = np.max(np.abs(np.nan_to_num(ref)), axis=0)
    diff = np.where(np.isnan(ref) & np.isnan(ours), 0.0, np.abs(ours - ref))
    assert np.all(diff <= 1e-9 * np.maximum(scale, 1e-300))


def test_the_circular_scans_two_axis_terms_are_the_general_formula_bit_for_bit():
    """The circular scan's two-axis h and Jacobian row, written out, against the loop over
    the axes (``_axis_terms``: _off_axis's sum of squares, a row entry per axis) on random
    states and scans, with the paper's cos and a lens-like response, near the axis too."""
    from uwoc_mj.tracking.circular_scan import CircularScanEKF

    rng = np.random.default_rng(21)
    for response, slope in ((None, None), (lambda t: 1.0 / (1.0 + t * t),
                                           lambda t: -2.0 * t / (1.0 + t * t) ** 2)):
        kwargs = {} if response is None else {"response": response, "response_slope": slope}
        f = CircularScanEKF(n_axes=2, **kwargs)
        for scale in (1e-10, 1e-3, 1.0, 10.0):
            for _ in range(200):
                z = (rng.normal(0.0, scale, f.n) + np.eye(f.n)[0] * 5.0).tolist()
                psi = tuple(rng.normal(0.0, scale, 2))
                assert f.terms(z, psi) == f._axis_terms(z, psi)


def _lens_like(t):
    """A narrow response that falls to an int 0 past its edge (a user's may)."""
    return 1.0 / (1.0 + t * t) if t < 2.5 else 0


@pytest.mark.parametrize("n_axes, lens, gated, x1_0", [
    (2, False, False, 5.0), (2, True, True, 5.0), (1, True, False, None), (1, False, True, 5.0)])
def test_a_circular_scan_period_in_one_call_is_the_steps_bit_for_bit(n_axes, lens, gated, x1_0):
    """The circular scan's period on the kernel in one ``circular_step`` (Q's gain entry with
    the level's walk, the prediction, eq. 6's saturated rate, the terms through the
    response, the update) gives BearingEKF's steps' numbers bit for bit on random samples:
    u_{k-1} and the gimbal's rate as tuples, numpy's floats, lists and a scalar, dark and
    faded samples, the estimated fading, coasts, the gain unknown at the start, the gate,
    the paper's cos and a lens-like response: z, P, NIS, log-likelihood, rejections, the
    rates, the level's walk and the scan's radius."""
    from uwoc_mj.tracking.circular_scan import CircularScanEKF
    from uwoc_mj.tracking.readings import Reading

    def drive(f, seed):
        rng = np.random.default_rng(seed)
        f.use_fading("estimated")
        out = []
        for _ in range(400):
            u, g = _drawn_rates(rng, n_axes)
            if rng.uniform() < 0.05:
                x = f.coast(u, g)
            else:
                dark = rng.uniform() < 0.05
                v_d = 0.0 if dark else max(5.0 * rng.uniform(0.3, 1.0) + rng.normal(0.0, 0.1),
                                           0.0)
                reading = Reading(v_d=v_d, psi_deg=tuple(rng.normal(0.0, 1.5, 2).tolist()),
                                  gimbal_rate_deg=g, dark=dark,
                                  extra_variance=float(rng.uniform(0.0, 1e-3)))
                x = f.step(reading, u)
            out.append((x.tobytes(), f.z.tobytes(), f.P.tobytes(), repr(f.nis), f.nis_dim,
                        repr(f.log_likelihood), f.rejected, f._rejections, repr(f._g_prev),
                        repr(f._g_next), repr(f._level_walk), repr(f.amplitude_deg),
                        repr(f.fading_variance())))
        return out

    kwargs = {"n_axes": n_axes, "x1_0": x1_0, "gate": 3.0 if gated else 0.0}
    if lens:
        kwargs |= {"response": _lens_like,
                   "response_slope": lambda t: -2.0 * t / (1.0 + t * t) ** 2 if t < 2.5 else 0.0}
    calls = []
    for seed in (9, 10):
        one, steps = CircularScanEKF(**kwargs), CircularScanEKF(**kwargs)
        assert one.step_in_one_call and one._one_call_fits  # a run's path
        native = list(one._native)
        kernel = native[10]
        native[10] = lambda *a, kernel=kernel: calls.append(1) or kernel(*a)
        one._native = tuple(native)
        steps.step_in_one_call = False
        ours, theirs = drive(one, seed), drive(steps, seed)
        assert ours == theirs
        assert not gated or any(rejected for *_, rejected, _, _, _, _, _, _ in ours)
    assert len(calls) > 500  # the one call was taken (a scalar u falls back to the steps)


def test_a_circular_scan_of_the_users_own_terms_keeps_the_steps():
    """A subclass with its own terms is measured by them (BearingEKF's steps), not by the
    one call's copy of the class's."""
    from uwoc_mj.tracking.circular_scan import CircularScanEKF
    from uwoc_mj.tracking.readings import Reading

    class Doubled(CircularScanEKF):
        def terms(self, z, psi):
            predicted, row = super().terms(z, psi)
            return 2.0 * predicted, [2.0 * h for h in row]

    own, plain = Doubled(n_axes=2), CircularScanEKF(n_axes=2)
    assert not own._one_call_fits and plain._one_call_fits
    # a method set on the object, or replaced on the class after it was made, too
    patched = CircularScanEKF(n_axes=2)
    patched.terms = lambda z, psi: CircularScanEKF.terms(patched, z, psi)
    assert not patched._one_call_fits
    del patched.terms
    assert patched._one_call_fits
    original = CircularScanEKF._measure
    try:
        CircularScanEKF._measure = lambda self, *a, **k: original(self, *a, **k)
        assert not plain._one_call_fits
    finally:
        CircularScanEKF._measure = original
    assert plain._one_call_fits
    reading = Reading(v_d=8.0, psi_deg=(1.0, 0.5), gimbal_rate_deg=(0.0, 0.0))
    for f in (own, plain):
        for _ in range(3):
            f.step(reading, (0.0, 0.0))
    assert abs(own.z[0] - 4.0) < abs(plain.z[0] - 4.0)  # its gain reads half the level


def _quadrant_trackers():
    """Quadrant trackers over their options: the narrow link's own (the receiver's compiled
    cuts, the radial sum), and linear responses with the cos sum, R of q given or from the
    noise, without the sum, on one axis, with the gate."""
    import tomllib

    from uwoc_mj.resources import find_scenario
    from uwoc_mj.runner import Run
    from uwoc_mj.scenario import from_dict
    from uwoc_mj.tracking.quadrant import QuadrantKF, linear_response

    path = find_scenario("narrow_link")
    scenario = from_dict(tomllib.loads(path.read_text()), str(path))

    def own(**changes):
        f = Run(scenario).loop.receiver.tracker
        for key, value in changes.items():
            setattr(f, key, value)
        return f

    h, slope = linear_response(1.8 / math.radians(0.5))
    yield "narrow_link", own
    yield "narrow_link gated", lambda: own(gate=4.0)
    yield "linear", lambda: QuadrantKF(response=h, response_slope=slope, r_qpd=None)
    yield "linear r_qpd", lambda: QuadrantKF(response=h, response_slope=slope, r_qpd=1e-3)
    yield "linear no sum", lambda: QuadrantKF(response=h, response_slope=slope,
                                              use_sum=False, gate=6.0)
    yield "linear one axis", lambda: QuadrantKF(response=h, response_slope=slope, n_axes=1,
                                                r_qpd=None, order=1)


@pytest.mark.parametrize("name, make", list(_quadrant_trackers()))
def test_a_quadrant_sample_in_one_call_is_the_python_steps_bit_for_bit(name, make):
    """A quadrant sample on the kernel in one ``quadrant_measure`` (the saturation rule, the
    rows, R, h and its Jacobian, the update) gives the Python steps' numbers (terms in
    floats, then the kernel's update) bit for bit: stretches of saturated and in-range
    differences (re-centring after them), NaN and missing differences, dark and faded sums,
    scans, gimbal rates, extra variance, the estimated fading, coasts: z, P, NIS, its rows,
    the log-likelihood, rejections, the innovation and the saturation flags."""
    from uwoc_mj.tracking.readings import Reading

    def drive(f, seed):
        rng = np.random.default_rng(seed)
        f.use_fading("estimated")
        recentred = []
        recentre = f._recentre
        f._recentre = lambda *a: recentred.append(a[0]) or recentre(*a)
        out, saturated = [], [False, False]
        for _ in range(500):
            u = tuple(rng.normal(0.0, 0.3, f.n_axes))
            g = tuple(rng.normal(0.0, 0.5, 2))
            if rng.uniform() < 0.05:
                f.coast(u, g)
            else:
                qpd = []
                for a in range(2):
                    if rng.uniform() < 0.1:
                        saturated[a] = not saturated[a]
                    side = 1.0 if rng.uniform() < 0.5 else -1.0
                    qpd.append(side * rng.uniform(0.98, 1.0) if saturated[a]
                               else rng.uniform(-0.95, 0.95))
                if rng.uniform() < 0.03 and f.r_qpd is None:  # (with R of q given, a NaN
                    qpd[int(rng.integers(2))] = math.nan  # difference makes the state NaN)
                v_d = max(5.0 * (0.0 if rng.uniform() < 0.03 else 1.0)
                          + rng.normal(0.0, 0.2), 0.0)
                reading = Reading(v_d=v_d, psi_deg=tuple(rng.normal(0.0, 0.2, 2)),
                                  gimbal_rate_deg=g,
                                  qpd=None if rng.uniform() < 0.05 else tuple(qpd),
                                  extra_variance=float(rng.uniform(0.0, 1e-3)))
                f.step(reading, u)
            out.append((f.z.tobytes(), f.P.tobytes(), repr(f.nis), f.nis_dim,
                        repr(f.log_likelihood), f.rejected, repr(f.last_innovation),
                        tuple(f._saturated)))
        return out, recentred

    ours_f = make()
    assert ours_f.measure_in_one_call and ours_f._responses is not None  # a run's path
    seen_recentred, seen_rejected = False, False
    calls = []
    for seed in (5, 6):
        three = make()
        three.measure_in_one_call = False
        one = make()
        one.terms = lambda *a: calls.append(a)  # the one call computes its terms itself
        (ours, ours_recentred), (theirs, their_recentred) = drive(one, seed), drive(three, seed)
        assert ours == theirs
        assert calls == [] and ours_recentred == []  # the kernel re-centres by itself
        seen_recentred |= bool(their_recentred)
        seen_rejected |= any(rejected for *_, rejected, _, _ in ours)
    assert seen_recentred  # the re-centring path was taken (by the reference, so by both)
    assert seen_rejected or not ours_f.gate  # and the gate's rejection where gated


@pytest.mark.parametrize("name, make", list(_quadrant_trackers()))
def test_a_quadrant_period_in_one_call_is_the_steps_bit_for_bit(name, make):
    """A quadrant period on the kernel in one ``quadrant_step`` (Q's gain entry, the
    prediction, eq. 6's saturated rate, the one-call sample) gives BearingEKF's steps'
    numbers bit for bit on random samples: u_{k-1} and the gimbal's rate as tuples of floats,
    of numpy's floats, lists, longer than the axes, and a scalar (the steps take that one);
    coasts and the first period unstarted: z, P, the NIS, the rejections, g and g_next."""
    from uwoc_mj.tracking.readings import Reading

    def drive(f, seed):
        rng = np.random.default_rng(seed)
        f.use_fading("estimated")
        out = []
        for _ in range(400):
            u, g = _drawn_rates(rng, f.n_axes)
            if rng.uniform() < 0.05:
                f.coast(u, g)
            else:
                qpd = tuple((rng.uniform(-1.0, 1.0, 2) * 1.02).tolist())
                reading = Reading(v_d=max(5.0 + rng.normal(0.0, 0.5), 0.0),
                                  psi_deg=tuple(rng.normal(0.0, 0.2, 2)), gimbal_rate_deg=g,
                                  qpd=None if rng.uniform() < 0.05 else qpd,
                                  extra_variance=float(rng.uniform(0.0, 1e-3)))
                f.step(reading, u)
            out.append((f.z.tobytes(), f.P.tobytes(), repr(f.nis), f.nis_dim,
                        repr(f.log_likelihood), f.rejected, f._rejections,
                        repr(f._g_prev), repr(f._g_next), tuple(f._saturated)))
        return out

    calls = []
    for seed in (3, 4):
        one, steps = make(), make()
        assert one.step_in_one_call  # a run's path
        native = list(one._native)
        kernel = native[8]
        native[8] = lambda *a, kernel=kernel: calls.append(1) or kernel(*a)
        one._native = tuple(native)
        steps.step_in_one_call = False
        assert drive(one, seed) == drive(steps, seed)
    assert len(calls) > 500  # the one call was taken (a scalar u falls back to the steps)


def test_a_quadrant_sum_the_kernel_cannot_evaluate_keeps_the_python_steps():
    """A sum response of the user's own (neither the cos sum nor a radial one) is evaluated
    by the Python steps, which give what the one call gives for the same radial function."""
    from uwoc_mj.tracking.quadrant import QuadrantKF, linear_response, radial_sum
    from uwoc_mj.tracking.readings import Reading

    h, slope = linear_response(1.8 / math.radians(0.5))
    radial = radial_sum(lambda t: 1.0 / (1.0 + 0.01 * t * t),
                        lambda t: -0.02 * t / (1.0 + 0.01 * t * t) ** 2)
    own = QuadrantKF(response=h, response_slope=slope,
                     sum_response=lambda a, b: radial(a, b))  # the same, not marked radial
    ours = QuadrantKF(response=h, response_slope=slope, sum_response=radial)
    assert own._responses is None and ours._responses is not None
    for k in range(40):
        reading = Reading(v_d=5.0 + 0.01 * k, psi_deg=(0.1, -0.05), gimbal_rate_deg=(0.0, 0.0),
                          qpd=(0.3 * math.sin(k), 0.99 if k % 7 == 0 else -0.2))
        own.step(reading, (0.0, 0.0))
        ours.step(reading, (0.0, 0.0))
        assert own.z.tobytes() == ours.z.tobytes() and own.P.tobytes() == ours.P.tobytes()


def _unheld(ekf):
    """``ekf`` with its kernel given the arrays themselves each call (kalman_native.hold as
    the identity): the buffers acquired per call, the reference for the held ones."""
    def arrays():
        kf = ekf._kf
        return kf.x, kf.P, kf.Q, (kf.x, kf.P, kf.F, kf.B, kf.Q, kf.R)
    ekf._hold = arrays
    return ekf


@pytest.mark.parametrize("make", [lambda: PaperEKF(SETTINGS),
                                  lambda: TwoAxisEKF(two_axis_settings())],
                         ids=["paper", "two axis"])
def test_the_kernels_held_arrays_are_the_arrays_and_follow_their_rebinding(make):
    """The paper's one-call period (and a coasted period's prediction) reads x, P, F, B, Q
    and R through buffers held across periods (kalman_native.hold): bit for bit what it
    computes on the arrays themselves, and still so when the filter is reset, started
    from a fit, or a caller rebinds x, P or Q to new arrays between periods (the held
    buffers follow the arrays in use)."""
    rng = np.random.default_rng(21)
    held, unheld = make(), _unheld(make())
    two = isinstance(held, TwoAxisEKF)
    for k in range(600):
        event = rng.uniform()
        if event < 0.02:
            for f in (held, unheld):
                f.reset()
        elif event < 0.04:
            x1, phi = float(rng.uniform(1.0, 6.0)), rng.normal(0.0, 3.0, 2 if two else 1).tolist()
            for f in (held, unheld):
                f.start_from(x1, phi, 2.0)
        elif event < 0.08:
            x, P = held._kf.x.copy(), held._kf.P.copy()  # noqa: N806
            x[1] += float(rng.normal(0.0, 1.0))
            for f in (held, unheld):
                f._kf.x, f._kf.P, f._kf.Q = x.copy(), P.copy(), f._kf.Q.copy()
        psi = rng.normal(0.0, 5.0, 2).tolist() if two else float(rng.normal(0.0, 5.0))
        u = rng.normal(0.0, 0.3, 2).tolist() if two else float(rng.normal(0.0, 0.3))
        args = (float(rng.normal(5.0, 0.5)), u, psi, float(rng.uniform(0.0, 1e-3)), 13.8)
        if rng.uniform() < 0.1:  # a dark period: the prediction alone
            a, b = held.coast(u), unheld.coast(u)
        else:
            a, b = held.step(*args), unheld.step(*args)
        assert a.tobytes() == b.tobytes() and held.P.tobytes() == unheld.P.tobytes(), k
        assert repr(held.nis) == repr(unheld.nis) and held.rejected == unheld.rejected
    assert type(held._held[3][0]).__name__ == "PyCapsule"  # held, not the arrays
    assert held._held[0] is held._kf.x and held._held[1] is held._kf.P


def test_the_one_call_periods_refuse_buffers_that_do_not_fit():
    """``target_step`` and ``circular_step`` name themselves and what does not fit: held
    buffers too few, a P of the wrong size, an axis's states outside z."""
    from uwoc_mj.tracking.circular_scan import CircularScanEKF
    from uwoc_mj.tracking.target_motion import TargetMotionIMM

    imm = TargetMotionIMM(n_axes=2)
    held = imm._held_buffers()
    step = kalman_native.functions()[9]
    args = (0, 0, 0.0, 0.0, 0.0, 0.0, None, None, 0.5, 0.5, (0.0, 0.0), (1.0, 1.0), 1.6, 0.0)
    with pytest.raises(ValueError, match="target_step: 15 held buffers"):
        step(held[:-1], *args)
    wrong = list(held)
    wrong[1] = np.zeros((3, 3))
    with pytest.raises(ValueError, match="target_step: sizes do not fit"):
        step(tuple(wrong), *args)
    f = CircularScanEKF(n_axes=2)
    circular = kalman_native.functions()[10]

    def call(i_phi, P):  # noqa: N803
        return circular(2, 1, 1e-5, 1, 0.0, f.F, f.G, f._q_now, i_phi, f.z, P, (0.0, 0.0),
                        (0.0, 0.0), (1.0, 1.0), 27.5, 5.0, 1e-3, 0.0, 0, 0.0, f.response,
                        f.response_slope)
    assert call(f._i_phi, f.P)[0] == kalman_native.UPDATED
    with pytest.raises(ValueError, match="circular_step: sizes do not fit"):
        call(f._i_phi, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="circular_step: an axis's states do not fit"):
        call((1, f.n), f.P)


def test_a_stepped_target_motion_imm_pickles_and_its_copy_steps_alike():
    """The one call's held buffers (capsules) are left out of a copy's state and held again
    by the copy: a pickled and a deep-copied IMM step on as the original does."""
    import copy
    import pickle

    from uwoc_mj.tracking.readings import Reading
    from uwoc_mj.tracking.target_motion import TargetMotionIMM

    f = TargetMotionIMM(n_axes=2)
    reading = Reading(v_d=5.0, psi_deg=(1.0, 2.0), gimbal_rate_deg=(0.0, 0.0))
    for _ in range(3):
        f.step(reading, (0.0, 0.0))
    assert f._held is not None
    copies = [pickle.loads(pickle.dumps(f)), copy.deepcopy(f)]
    ours = f.step(reading, (0.1, 0.0)).tobytes()
    for g in copies:
        assert g.step(reading, (0.1, 0.0)).tobytes() == ours and g._held[4] is g.z
