"""The belief tracker's compiled grid arithmetic (``tracking/belief.c``) against its numpy
reference (``BeliefTracker(kernel="numpy")``): the same steps on random grids, gains and
readings (lit, dark, the first sample's gain, a quadrant detector; one axis and two) give the
same weights, gains, moments and output to 1e-12 relative; a missing build is refused with
the command that builds it. The brute-force Bayes oracle in test_belief.py checks the kernel
(a run's default) independently."""

import math

import numpy as np
import pytest
from helpers import missing_build_problem

from uwoc_mj.tracking import belief_native
from uwoc_mj.tracking.belief import PROCESS_NIS_CAP, BeliefTracker
from uwoc_mj.tracking.readings import Reading

RTOL = 1e-12


def gaussian_response(theta_deg: float) -> float:
    return math.exp(-0.5 * (theta_deg / 1.5) ** 2)


def qpd_response(e_rad: float) -> float:
    return math.tanh(math.degrees(e_rad) / 0.8)


def _pair(n_axes: int, quadrant: bool, **keys):
    def make(kernel):
        return BeliefTracker(n_axes=n_axes, half_fov_deg=3.0, response=gaussian_response,
                             qpd_response=qpd_response if quadrant else None,
                             scan_reach_deg=5.0, kernel=kernel, **keys)
    return make("c"), make("numpy")


def _randomise(trackers, rng) -> None:
    """The same random grid (centre, span), weights, gains and gimbal angle in each."""
    n = trackers[0].n_axes
    centre = rng.normal(0.0, 1.0, n).tolist()
    half_span = rng.uniform(0.5, 6.0, n).tolist()
    gimbal = rng.normal(0.0, 1.5, n).tolist()
    for t in trackers:
        t._lay_grid(centre, half_span)
    shape = trackers[0].W.shape
    w = rng.random(shape) ** 3
    w /= w.sum()
    gain = rng.normal(math.log(0.8), 0.3, shape)
    for t in trackers:
        t.W, t.L, t.G = w.copy(), gain.copy(), list(gimbal)
        t._moments()


def _reading(rng, n_axes: int, quadrant: bool, dark: bool) -> Reading:
    psi = tuple(rng.normal(0.0, 1.0, 2).tolist()) if n_axes == 2 else (rng.normal(), 0.0)
    v = 0.0 if dark else float(0.8 * math.exp(rng.normal(0.0, 0.5))
                               * gaussian_response(rng.uniform(0.0, 3.0)))
    qpd = tuple(rng.uniform(-0.9, 0.9, 2).tolist()) if quadrant else None
    return Reading(v_d=v, psi_deg=psi, gimbal_rate_deg=tuple(rng.normal(0.0, 0.05, 2)),
                   qpd=qpd, extra_variance=float(rng.uniform(1e-8, 1e-3)), dark=dark)


def _close(actual, desired, floor: float) -> None:
    """Equal to 1e-12 relative to the array's largest magnitude, at least ``floor``: a gain L
    or a mean at zero (deg, log V) has no relative error of its own."""
    desired = np.asarray(desired, dtype=float)
    scale = float(np.max(np.abs(desired), initial=floor))
    np.testing.assert_allclose(actual, desired, rtol=0.0, atol=RTOL * scale)


def _assert_same(c: BeliefTracker, ref: BeliefTracker) -> None:
    for name, floor in (("W", 0.0), ("var", 0.0), ("L", 1.0), ("mean", 1.0), ("x", 1.0),
                        ("_residuals", 1.0)):
        _close(getattr(c, name), getattr(ref, name), floor)
    assert c.P_L == pytest.approx(ref.P_L, rel=RTOL)
    # The sample's normalised innovation (its sums are the kernel's) and the scale it drives.
    assert c._nis == pytest.approx(ref._nis, rel=RTOL, nan_ok=True)
    assert math.isnan(c._nis) == math.isnan(ref._nis)
    # The predictive NIS (the learnt motion noise's drive without a quadrant detector), as
    # the drive takes it (capped: past the cap, ndtri of a CDF near 1 multiplies its last
    # bits many times over).
    assert min(c.nis, PROCESS_NIS_CAP) == pytest.approx(min(ref.nis, PROCESS_NIS_CAP),
                                                        rel=RTOL, nan_ok=True)
    assert math.isnan(c.nis) == math.isnan(ref.nis)
    assert c.process_scale == pytest.approx(ref.process_scale, rel=RTOL)
    assert c.confidence == pytest.approx(ref.confidence, rel=RTOL, abs=RTOL)


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("quadrant", [False, True])
def test_the_kernel_matches_the_numpy_reference_on_random_grids(n_axes, quadrant):
    """Three steps from each of 20 random states (the filter itself amplifies a last-bit
    difference over many steps of random readings, so each trial starts level)."""
    rng = np.random.default_rng(7 + n_axes + 10 * quadrant)
    for trial in range(20):
        trackers = _pair(n_axes, quadrant, gain_v=None if trial == 0 else 0.8)
        _randomise(trackers, rng)
        for k in range(3):
            reading = _reading(rng, n_axes, quadrant, dark=(trial % 2 == 1 and k == 1))
            u = rng.normal(0.0, 0.1, n_axes)
            for t in trackers:
                t.step(reading, u)
            _assert_same(*trackers)


@pytest.mark.parametrize("quadrant", [False, True])
def test_the_updates_kept_arguments_follow_a_new_grid_and_a_new_gain_array(quadrant):
    """The compiled update's arguments kept between periods (``_update_fixed``) are made
    again after a grid is laid or L is set anew: the steps after each match the numpy
    reference's (kept from before, the update would read the old grid and write the old
    L)."""
    rng = np.random.default_rng(5 + quadrant)
    trackers = _pair(2, quadrant, gain_v=0.8)
    for _ in range(4):
        _randomise(trackers, rng)  # a new grid (its offsets, widening) and a new L
        for _ in range(2):
            reading = _reading(rng, 2, quadrant, dark=False)
            u = rng.normal(0.0, 0.1, 2)
            for t in trackers:
                t.step(reading, u)
            _assert_same(*trackers)
            shift = rng.normal(0.0, 0.1)
            for t in trackers:  # L anew on the same grid
                t.L = t.L + shift


def test_the_update_takes_its_kept_arguments_as_a_tuple_or_one_by_one():
    """update(fixed, 15 more) is update(31 arguments) with the tuple's in their places; with
    three more it returns posterior's (mean, var) of the sums written; with three more the
    rate filters take those moments (take_moments)."""
    update = belief_native.functions()[0]
    rng = np.random.default_rng(3)
    t = _pair(2, False)[0]
    _randomise([t], rng)
    fixed = list(t._fixed_update_arguments())
    moving = [0.3, -0.2, t.W, np.empty_like(t.W), 0, 0, math.log(0.5), 0.05, 0, 0.0, 0.0,
              0.0, 0.1, 1, 1.0 / math.sqrt(0.04)]
    results = []
    for one_by_one in (False, True):
        fixed[6] = t.L.copy()
        fixed[13] = out = np.zeros(9)
        moving[3] = post = np.empty_like(t.W)
        if one_by_one:
            full = [None] * 31
            for at, item in zip((0, 1, 2, 3, 6, 7, 9, 11, 17, 18, 22, 23, 27, 28, 29, 30),
                                fixed, strict=True):
                full[at] = item
            for at, item in zip((4, 5, 8, 10, 12, 13, 14, 15, 16, 19, 20, 21, 24, 25, 26),
                                moving, strict=True):
                full[at] = item
            update(*full)
        else:
            update(tuple(fixed), *moving)
        results.append((out.tolist(), post.tobytes(), fixed[6].tobytes()))
    assert results[0] == results[1]
    # With the grid's centre, cells and pending walk: the posterior's moments of the sums.
    posterior = belief_native.functions()[18]
    fixed[6], fixed[13] = t.L.copy(), np.zeros(9)
    moving[3] = np.empty_like(t.W)
    got = update(tuple(fixed), *moving, t.centre, t._cell_var, 0.01)
    assert fixed[13].tolist() == results[0][0]
    assert repr(got) == repr(posterior(fixed[13], t.centre, t._cell_var, 0.01))
    # With the rate filters and the prior's moments too: take_moments of those and got.
    take_moments, twin = belief_native.functions()[11], _pair(2, False)[0]
    names = ("b", "omega", "var_b", "cov", "var_omega", "q_omega")
    for f, g in zip(twin.rates, t.rates, strict=True):
        for name in names:
            setattr(f, name, getattr(g, name) + 0.01)
            setattr(g, name, getattr(f, name))
    fixed[6], fixed[13] = t.L.copy(), np.zeros(9)
    moving[3] = np.empty_like(t.W)
    prior = (list(t.mean), list(t.var))
    again = update(tuple(fixed), *moving, t.centre, t._cell_var, 0.01, t.rates, *prior)
    take_moments(twin.rates, *prior, *got)
    assert repr(again) == repr(got)
    assert [[getattr(f, k) for k in names] for f in t.rates] == \
        [[getattr(f, k) for k in names] for f in twin.rates]
    with pytest.raises(TypeError, match="31 arguments, or a tuple of 16"):
        update(tuple(fixed[:15]), *moving)


def test_the_first_lit_sample_sets_each_nodes_gain_in_both():
    """gain_v None: the first lit sample sets L = log V - log g per node, in both."""
    rng = np.random.default_rng(1)
    trackers = _pair(2, False)
    assert all(t._gain_unknown for t in trackers)
    reading = _reading(rng, 2, False, dark=False)
    for t in trackers:
        t.step(reading, 0.0)
    assert not any(t._gain_unknown for t in trackers)
    _assert_same(*trackers)
    assert float(np.ptp(trackers[0].L)) > 0.1  # a gain per node, not one number


def test_a_missing_build_is_refused_with_the_build_command(monkeypatch):
    missing_build_problem(monkeypatch, belief_native, "belief.c")
    with pytest.raises(belief_native.NativeBuildError, match="not built: run"):
        BeliefTracker(n_axes=1)
    BeliefTracker(n_axes=1, kernel="numpy")  # the reference needs no build


def test_a_scenario_with_the_belief_and_no_build_is_a_clear_input_error(monkeypatch, tmp_path):
    from uwoc_mj.errors import UserInputError
    from uwoc_mj.scenario import from_dict

    monkeypatch.setattr(belief_native, "_module", lambda: (_ for _ in ()).throw(ImportError))
    with pytest.raises(UserInputError, match=r"estimator\.kind: 'belief' cannot run.*not built"):
        from_dict({"estimator": {"kind": "belief"}}, str(tmp_path / "s.toml"))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_in_view_fractions_match_the_numpy_reference(n_axes):
    """The posterior's expected in-view fraction at two positions of the gimbal's axis
    (``in_view_fractions``, what the gating compares) on random grids and scan radii."""
    rng = np.random.default_rng(31 + n_axes)
    for _ in range(20):
        trackers = _pair(n_axes, False, gain_v=0.8)
        _randomise(trackers, rng)
        amplitude = float(rng.uniform(0.0, 2.0))
        a, b = rng.normal(0.0, 2.0, n_axes).tolist(), rng.normal(0.0, 2.0, n_axes).tolist()
        got = []
        for t in trackers:
            t.amplitude_deg = amplitude
            got.append(t.in_view_fractions(a, b))
        np.testing.assert_allclose(got[0], got[1], rtol=RTOL, atol=RTOL)
        assert 0.0 <= min(got[1]) and max(got[1]) <= 1.0 + 1e-12


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_gates_shortcut_decides_as_the_sum_over_the_nodes(n_axes):
    """supports_move skips the pass over the nodes when every node lies where the in-view
    fraction is 1 for both positions: its decision is the rule's on the full sums."""
    rng = np.random.default_rng(53 + n_axes)
    shortcuts = 0
    t = _pair(n_axes, False, gain_v=0.8)[0]
    for _ in range(200):
        _randomise([t], rng)
        t._lay_grid(t.centre, [float(rng.uniform(0.05, 2.0))] * n_axes)
        t.W = np.full(t.W.shape, 1.0 / t.W.size)
        t.amplitude_deg = float(rng.uniform(0.0, 1.5))
        u, rate = rng.normal(0.0, 0.3, n_axes), rng.normal(0.0, 0.3, n_axes)
        base = [t.G[a] - t.centre[a] - 2.0 * t.rates[a].omega for a in range(n_axes)]
        move = [base[a] + 2.0 * rate[a] + u[a] for a in range(n_axes)]
        hold = [base[a] + rate[a] for a in range(n_axes)]
        full = t._decide(*t.in_view_fractions(move, hold))
        assert t.supports_move(list(u), list(rate)) == full
        far = max(sum((abs(p[a]) + t.half_span[a]) ** 2 for a in range(n_axes))
                  for p in (move, hold))
        shortcuts += far < t._in_view_table(t.amplitude_deg)[2]
    assert shortcuts > 20  # the shortcut was taken, and decided as the sums do


def test_the_rate_filters_take_the_moments_as_set_b_update_set_b_bit_for_bit():
    """RateFilter.take_moments (the step's one call per axis) is set_b(b-, v-), the update
    with the equivalent measurement when the grid sharpened b, then set_b(b+, v+): the same
    floats, with and without the update."""
    from uwoc_mj.tracking.belief import RateFilter

    rng = np.random.default_rng(5)
    updated = 0
    for _ in range(200):
        start = (float(rng.normal()), float(rng.uniform(0.01, 2.0)), float(rng.uniform(1e-4, 0.1)))
        one, two = RateFilter(*start, 1e-4), RateFilter(*start, 1e-4)
        for f in (one, two):
            f.omega = 0.1
            f.predict()
        b_minus, b_plus = float(rng.normal()), float(rng.normal())
        v_minus = float(rng.uniform(0.01, 2.0))
        v_plus = v_minus * float(rng.choice([rng.uniform(0.1, 1.0), rng.uniform(1.0, 1.5)]))
        one.take_moments(b_minus, v_minus, b_plus, v_plus)
        two.set_b(b_minus, v_minus)
        if v_plus < v_minus * (1.0 - 1e-9):
            r = 1.0 / (1.0 / v_plus - 1.0 / v_minus)
            two.update(r * (b_plus / v_plus - b_minus / v_minus), r)
            updated += 1
        two.set_b(b_plus, v_plus)
        assert (one.b, one.omega, one.p) == (two.b, two.omega, two.p)
    assert 50 < updated < 190


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("dark", [False, True])
def test_the_updates_moments_are_the_moments_functions_bit_for_bit(n_axes, dark):
    """The update's own moments of the weights it keeps (out[1:6]) are uwoc_belief_moments'
    on them; lit, its predictive CDF and NIS (out[6], out[7]) are numpy's and scipy's on the
    prior's L (``_predictive_of``)."""
    from scipy.special import ndtr, ndtri

    update, moments = belief_native.functions()[:2]
    rng = np.random.default_rng(11 + n_axes + 2 * dark)
    t = _pair(n_axes, False, gain_v=0.8)[0]
    for _ in range(10):
        _randomise([t], rng)
        n, hu = t.n_points, t._hu
        w, L = t.W.copy(), t.L.copy()  # noqa: N806
        post, log_g, out = np.empty_like(w), np.empty_like(w), np.zeros(9)
        base0, base1 = rng.normal(0.0, 1.0, 2).tolist()
        log_v, inv_sd0 = float(np.log(0.5)), 1.0 / math.sqrt(0.04)
        L_prior = L.copy()  # noqa: N806 - the update moves L in place (P_L = 0.1)
        update(n_axes, n, t._log_g, t._per_theta, base0, base1, hu[0], hu[-1], w, L, post,
               log_g, int(dark), 0, log_v, 0.05, 0, hu[0], hu[0], 0.0, 0.0,
               0.0, hu[0], 1e-3, 0.1, 1, inv_sd0, np.empty_like(w), out, t._widen,
               np.empty_like(w))
        ref = np.zeros(5)
        moments(n_axes, n, post, hu[0], hu[-1], True, log_g, ref)
        assert out[1:6].tolist() == ref.tolist()
        if not dark:
            u = float(np.vdot(w, ndtr(((log_v - L_prior) - log_g) * inv_sd0)))
            assert out[6] == pytest.approx(u, rel=1e-12)
            clipped = min(max(u, 1e-12), 1.0 - 1e-12)
            assert out[7] == pytest.approx(float(ndtri(clipped)) ** 2, rel=1e-9)
        else:
            assert math.isnan(out[6]) and math.isnan(out[7])


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_diffusion_is_the_kernels_matrix_product_bit_for_bit(n_axes):
    """The prediction's diffusion (np.dot, for its lower overhead) gives the bits of
    K_p W K_t^T written with the @ operator (the same BLAS product)."""
    rng = np.random.default_rng(3 + n_axes)
    t = _pair(n_axes, False, gain_v=0.8)[0]
    for _ in range(5):
        _randomise([t], rng)
        t._pending = t._diffuse_every - 1
        w = t.W.copy()
        k = t._kernels
        want = k[0] @ w if n_axes == 1 else k[0] @ w @ k[1]
        t._advance([0.0] * n_axes, [0.0, 0.0])
        assert t.W.tobytes() == want.tobytes()


@pytest.mark.parametrize("portable", [False, True])
def test_the_compiled_diffusion_is_numpys_dot_bit_for_bit_on_every_grid_it_takes(portable):
    """belief.c's diffusion (K_p W) K_t^T gives numpy's np.dot bits (OpenBLAS's summation
    order, the last row of an odd grid's included) on every grid of 2 to
    DIFFUSE_NATIVE_POINTS points per axis: the kernels of narrow and wide walks and random
    matrices; with the processor's vectors and with libm's fused multiply-add alone."""
    from uwoc_mj.tracking.belief import DIFFUSE_NATIVE_POINTS, _diffusion_matrix

    diffuse = belief_native.functions()[19]
    rng = np.random.default_rng(23)
    for n in range(2, DIFFUSE_NATIVE_POINTS + 1):
        index = np.arange(n)
        distance = np.abs(index[:, None] - index[None, :])
        for trial in range(3):
            if trial < 2:
                k0 = _diffusion_matrix(index.astype(float) ** 2, distance,
                                       0.25 if trial == 0 else rng.uniform(0.25, 40.0))
                k1 = np.ascontiguousarray(_diffusion_matrix(
                    index.astype(float) ** 2, distance, rng.uniform(0.25, 10.0)).T)
            else:
                k0, k1 = rng.standard_normal((n, n)), rng.standard_normal((n, n))
            w = rng.random((n, n)) ** 3
            w /= w.sum()
            tmp, out = np.empty((n, n)), np.empty((n, n))
            diffuse(k0, k1, w, tmp, out, portable)
            want = np.dot(k0, w)
            assert tmp.tobytes() == want.tobytes(), (n, trial)
            assert out.tobytes() == np.dot(want, k1).tobytes(), (n, trial)


@pytest.mark.parametrize("portable", [False, True])
def test_the_compiled_re_zoom_is_numpys_bit_for_bit_on_every_grid_it_takes(portable):
    """belief.c's re-zoom of the weights and gains (``_resample``, two axes: the
    interpolation matrices' products, the total as numpy's pairwise sum, the gains where the
    weight is above 1e-300 and the mean gain elsewhere) gives the numpy reference's bits on
    every grid of 2 to DIFFUSE_NATIVE_POINTS points per axis, weights underflowing in part;
    with the processor's vectors and with libm's fused multiply-add alone."""
    from uwoc_mj.tracking.belief import DIFFUSE_NATIVE_POINTS, _interpolation_matrix

    resample = belief_native.functions()[21]
    rng = np.random.default_rng(29)
    for n in range(2, DIFFUSE_NATIVE_POINTS + 1):
        u = np.linspace(-1.0, 1.0, n)
        for trial in range(3):
            old = [float(rng.normal()) + float(rng.uniform(0.5, 6.0)) * u for _ in range(2)]
            new = [float(rng.normal()) + float(rng.uniform(0.5, 6.0)) * u for _ in range(2)]
            m0, m1 = (_interpolation_matrix(new[a], old[a]) for a in range(2))
            w = rng.random((n, n)) ** 3
            if trial == 2:
                w[: n // 2] = 1e-310
            w /= w.sum()
            gain = rng.normal(0.0, 2.0, (n, n))
            mean_l = float(np.vdot(w, gain))
            want_w, want_wl = m0 @ w @ m1.T, m0 @ (w * gain) @ m1.T
            total = float(want_w.sum())
            out_w, out_l = np.empty((n, n)), np.empty((n, n))
            got = resample(m0, np.ascontiguousarray(m1.T), w, gain, mean_l, np.empty((n, n)),
                           np.empty((n, n)), out_w, out_l, portable)
            assert got == total, (n, trial)
            if total > 0.0:
                want_l = np.where(want_w > 1e-300, want_wl / np.maximum(want_w, 1e-300),
                                  mean_l)
                assert out_w.tobytes() == (want_w / total).tobytes(), (n, trial)
                assert out_l.tobytes() == want_l.tobytes(), (n, trial)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_a_re_zoom_is_the_numpy_references_bit_for_bit(n_axes):
    """A re-zoom of random weights and gains onto random grids (moved, zoomed in and out,
    partly off the old one) leaves the compiled kernel's W and L the numpy reference's to the
    last bit (its moments are the compiled sums', to 1e-12 as everywhere)."""
    rng = np.random.default_rng(31 + n_axes)
    pair = _pair(n_axes, False, gain_v=0.8)
    for _ in range(30):
        _randomise(pair, rng)
        centre = rng.normal(0.0, 1.0, n_axes).tolist()
        span = rng.uniform(0.3, 8.0, n_axes).tolist()
        for t in pair:
            t._resample(list(centre), list(span))
        c, ref = pair
        assert c.W.tobytes() == ref.W.tobytes()
        assert c.L.tobytes() == ref.L.tobytes()
        _close(c.mean, ref.mean, 1.0)
        _close(c.var, ref.var, 0.0)


def test_a_grid_past_the_compiled_diffusions_size_diffuses_with_numpy():
    """Past DIFFUSE_NATIVE_POINTS points per axis (where OpenBLAS may share a product
    between threads, in another order) the prediction's diffusion is numpy's dot."""
    from uwoc_mj.tracking.belief import DIFFUSE_NATIVE_POINTS

    rng = np.random.default_rng(29)
    t = BeliefTracker(n_axes=2, half_fov_deg=3.0, response=gaussian_response,
                      grid_points=DIFFUSE_NATIVE_POINTS + 17, gain_v=0.8)
    _randomise([t], rng)
    t._pending = t._diffuse_every - 1
    w, k = t.W.copy(), t._kernels
    t._advance([0.0, 0.0], [0.0, 0.0])
    assert t.W.tobytes() == np.dot(np.dot(k[0], w), k[1]).tobytes()


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("dark", [False, True])
def test_the_updates_mean_gain_is_numpys_vdot_of_the_weights_and_gains_bit_for_bit(
        n_axes, dark, monkeypatch):
    """The posterior mean of L (log_gain) is the update's, np.vdot of the weights and gains
    it leaves bit for bit (lit, dark and first samples, one axis and two), the export's
    after a lit sample (after a dark one, the level the light left: _go_dark), and a step
    without a re-zoom calls no vdot of its own for it."""
    vdot, calls = np.vdot, []

    def counted(*args):
        calls.append(1)
        return vdot(*args)

    rng = np.random.default_rng(37 + n_axes + 5 * dark)
    checked = 0
    for trial in range(30):
        t = _pair(n_axes, False, gain_v=None if trial == 0 else 0.8)[0]
        _randomise([t], rng)
        t._finish()  # the grid zoomed to the posterior: the step seldom re-zooms
        grid = (list(t.centre), list(t.half_span))
        held = t.log_gain  # what a dark period exports (BeliefTracker._go_dark)
        calls.clear()
        monkeypatch.setattr(np, "vdot", counted)
        reading = _reading(rng, n_axes, False, dark=dark and trial % 2 == 1)
        x = t.step(reading, [0.0] * n_axes)
        monkeypatch.setattr(np, "vdot", vdot)
        if (t.centre, t.half_span) != grid:  # re-zoomed: the mean of L taken afresh
            continue
        checked += 1
        assert not calls
        want = float(np.vdot(t.W, t.L))
        assert repr(t._log_gain) == repr(want)
        assert repr(float(x[0])) == repr(math.exp(held if reading.dark else want))
    assert checked >= 10


def test_the_diffusion_kernel_taken_per_distance_is_the_full_formula_bit_for_bit():
    """_diffusion_matrix's exponential once per index distance gives the bits of exp((i -
    j)^2 (-0.5 / v)) over every entry, normalised per column."""
    from uwoc_mj.tracking.belief import _diffusion_matrix

    rng = np.random.default_rng(17)
    for n in (31, 61, 11):
        index = np.arange(n, dtype=float)
        d2 = (index[:, None] - index[None, :]) ** 2
        for v in rng.uniform(0.25, 40.0, 10):
            k = np.exp(d2 * (-0.5 / v))
            want = k * (1.0 / k.sum(axis=0))
            got = _diffusion_matrix(index ** 2, np.abs(np.arange(n)[:, None] - np.arange(n)), v)
            assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_re_zooms_matrices_are_the_numpy_references_bit_for_bit(n_axes):
    """The re-zoom's interpolation matrix and the diffusion's kernel, built in belief.c with
    the compiled kernel, are the numpy functions' to the last bit (random grids moved,
    zoomed in and out, partly off the old one; variances from a hundredth of a step to many
    grid widths), so a run's weights do not move."""
    from uwoc_mj.tracking.belief import _diffusion_matrix, _interpolation_matrix

    rng = np.random.default_rng(23 + n_axes)
    t = _pair(n_axes, False, gain_v=0.8)[0]
    u = t._u
    for _ in range(200):
        old = float(rng.normal(0.0, 2.0)) + float(rng.uniform(0.05, 6.0)) * u
        new = float(rng.normal(0.0, 2.0)) + float(rng.uniform(0.05, 6.0)) * u
        assert np.array_equal(t._interpolation(new, old), _interpolation_matrix(new, old))
        variance = float(10.0 ** rng.uniform(-2.0, 3.0))
        assert np.array_equal(t._diffusion(variance),
                              _diffusion_matrix(t._distance_d2, t._distance, variance))
    same = t._interpolation(old, old)  # onto itself: each inner row's weights sum to 1
    assert np.array_equal(same, _interpolation_matrix(old, old))
    np.testing.assert_allclose(same.sum(axis=1)[1:-1], 1.0, rtol=1e-12)


def _flat_top(theta_deg: float) -> float:
    """A focused lens's response: flat to 1 deg, a cliff to nothing at 1.2 deg."""
    return 1.0 if theta_deg < 1.0 else max(0.0, 1.0 - (theta_deg - 1.0) / 0.2)


@pytest.mark.parametrize("response", [gaussian_response, _flat_top])
def test_the_widening_tables_are_the_numpy_references_bit_for_bit(response):
    """The likelihood's widening per response-table entry (``_widen_table``: a new one for
    each grid cell a re-zoom lays), built in belief.c with the compiled kernel, is the numpy
    reference's to the last bit, from a cell of one table step to half the table, on a
    smooth response and on a cliff."""
    def make(kernel):
        return BeliefTracker(n_axes=2, half_fov_deg=3.0, response=response, scan_reach_deg=5.0,
                             kernel=kernel, gain_v=0.8)
    c, ref = make("c"), make("numpy")
    step = 1.0 / c._per_theta
    cells = [step, 2.0 * step, 3.3 * step, 0.01, 0.1, 0.5, 2.0, 0.5 * c._log_g.size * step]
    for cell in cells:
        c._widen_tables, ref._widen_tables = {}, {}
        assert np.array_equal(c._widen_table(cell), ref._widen_table(cell))
    with pytest.raises(ValueError, match="h < entries"):
        c._native[20](c._log_g, c._log_g.size, 1.0, np.empty(c._log_g.size))


def _turn_signal_by_linspace(t: BeliefTracker) -> float:
    """``turn_signal`` written with the circle and np.linspace made afresh each call."""
    from uwoc_mj.tracking.belief import (
        IN_VIEW_RESPONSE,
        POINTS_PER_CIRCLE,
        RESPONSE_TABLE_POINTS,
        TURN_SIGNAL_OFFSETS,
    )

    a = t.amplitude_deg
    w = 2.0 * math.pi * np.arange(POINTS_PER_CIRCLE) / POINTS_PER_CIRCLE
    cos_w, sin_w = np.cos(w), np.sin(w)
    r = np.linspace(0.0, t.in_view_deg - a, TURN_SIGNAL_OFFSETS)[:, None]
    theta = np.abs(r + a * cos_w) if t.n_axes == 1 else np.hypot(r + a * cos_w, a * sin_w)
    index = np.minimum((theta * t._per_theta + 0.5).astype(np.intp), RESPONSE_TABLE_POINTS - 1)
    log_g = t._log_g[index]
    log_g = log_g[np.all(log_g >= math.log(IN_VIEW_RESPONSE), axis=1)]
    h2 = (log_g @ cos_w * (2.0 / POINTS_PER_CIRCLE)) ** 2
    if t.n_axes == 2:
        h2 = h2 + (log_g @ sin_w * (2.0 / POINTS_PER_CIRCLE)) ** 2
    return float(np.max(h2))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_turn_signal_is_made_as_with_a_fresh_circle_and_linspace_bit_for_bit(n_axes):
    """The turn's signal (its circle kept, the offsets made with np.linspace's arithmetic)
    is the one made with the circle and np.linspace afresh, to the bit, at scan radii from a
    hundredth of the in-view radius to nearly all of it."""
    t = _pair(n_axes, False, gain_v=0.8)[0]
    rng = np.random.default_rng(43 + n_axes)
    for a in t.in_view_deg * np.concatenate([[0.5, 0.99], 10.0 ** rng.uniform(-2.0, 0.0, 50)]):
        t.amplitude_deg, t._turn_signal = float(a), None
        if t.in_view_deg - a > 0.0:
            assert t.turn_signal() == _turn_signal_by_linspace(t), a


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_in_view_tables_are_the_numpy_references_bit_for_bit(n_axes):
    """The in-view fraction's table (made in one pass in belief.c with the compiled kernel)
    is the numpy reference's to the last bit, for scan radii from a
    hundredth of the in-view radius to beyond it (every node out of view there), and its
    flat part and amplitude are the same; about the edge of belief.c's shortcut for the
    flat part's leading entries (no cosine made where r <= (R - a) (1 - 1e-6), none at all
    unless a < R (1 - 1e-6)) and at tiny radii (nearly every entry flat)."""
    c, ref = _pair(n_axes, False, gain_v=0.8)
    rng = np.random.default_rng(41 + n_axes)
    big_r = c.in_view_deg
    edge = [big_r * (1.0 - f) for f in (1e-6, 2e-6, 9e-7, 1.1e-6, 1e-9, 1e-4)]
    for a in [big_r, 0.999 * big_r, 1.2 * big_r, 3.0 * big_r, *edge, 1e-9 * big_r,
              1e-6 * big_r, *(big_r * 10.0 ** rng.uniform(-2.0, 0.3, 100))]:
        c._view_tables, ref._view_tables = {}, {}  # each built afresh
        got, want = c._in_view_table(float(a)), ref._in_view_table(float(a))
        assert got[0].tobytes() == want[0].tobytes()
        assert got[1:] == want[1:]


def test_the_supervisors_light_check_takes_the_trackers_kernel():
    """The supervisor's light evidence sums its turns compiled with the compiled tracker
    and in Python with the numpy reference, and both decide alike on the same samples."""
    from uwoc_mj.tracking.supervisor import Supervisor

    def supervisor(kernel):
        tracker = BeliefTracker(n_axes=2, half_fov_deg=3.0, response=gaussian_response,
                                scan_reach_deg=5.0, kernel=kernel, gain_v=0.8)
        return Supervisor(tracker, [], None, n_axes=2, half_fov_deg=3.0,
                          response=gaussian_response, rate_limit_deg=1.0,
                          search_after_periods=5, fit_periods=8, fit_at_start=False)

    c, ref = supervisor("c"), supervisor("numpy")
    assert c._light._native is not None and ref._light._native is None
    rng = np.random.default_rng(2)
    for k in range(8):
        psi = [1.5 * math.cos(2 * math.pi * k / 8), 1.5 * math.sin(2 * math.pi * k / 8)]
        log_v = float(rng.normal(-1.0, 0.3))
        for s in (c, ref):
            s._light.sample(log_v, psi)
    assert c._light.fit() == ref._light.fit() and c._light.fit() is not None


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_updates_predictive_nis_is_the_numpy_one_on_the_prior(n_axes):
    """The compiled update sums the predictive NIS itself (the prior predictive's CDF over
    the nodes with the prior's L, then ndtri): over a swaying run, each period's nodes equal
    ``_log_response`` at the sample's scan angle bit for bit, and the update's NIS equals
    ``_predictive_nis`` (scipy's ndtr and numpy's vdot) on the prior, to 1e-12 relative
    (bit for bit where OpenBLAS's dot adds as belief.c's blas_order_sum does)."""
    tracker = BeliefTracker(n_axes=n_axes, half_fov_deg=3.0, response=gaussian_response,
                            scan_reach_deg=5.0, gain_v=1.0, kernel="c")
    assert tracker._native is not None
    tracker.start_from(1.0, (0.3,) * n_axes, 0.4)
    rng = np.random.default_rng(5)
    checked = 0
    for k in range(120):
        psi = tracker.scan_deg(k)[:n_axes]
        phi = [0.8 * math.sin(0.1 * k + a) for a in range(n_axes)]
        theta = math.hypot(*[p + s for p, s in zip(phi, psi, strict=True)])
        reading = Reading(v_d=gaussian_response(theta) * (1.0 + 0.02 * rng.standard_normal()),
                          psi_deg=tuple(psi), extra_variance=1e-4)
        zeros = (0.0,) * n_axes
        tracker._advance(zeros, zeros)
        expected = tracker._predictive_nis(reading)
        _, got = tracker._update_native(reading, True, True)
        assert np.array_equal(tracker._log_g_nodes, tracker._log_response(psi))
        assert got == pytest.approx(expected, rel=RTOL, nan_ok=True)
        assert math.isnan(got) == math.isnan(expected)
        checked += math.isfinite(got)
    assert checked > 100


def test_the_compiled_ndtr_is_scipys_bit_for_bit_tails_included():
    """belief.c's ndtr (Cephes', as scipy carries it) against scipy.special.ndtr: a dense
    sweep over -45 .. 45 deg of z (both tails: scipy's 0 below -37.7, 1 above 8.29, the
    denormals between), random normal and Cauchy draws, and the special values."""
    from scipy.special import ndtr

    c_ndtr = belief_native.functions()[8]
    rng = np.random.default_rng(3)
    x = np.concatenate([np.linspace(-45.0, 45.0, 400_001), rng.normal(0.0, 10.0, 100_000),
                        rng.standard_cauchy(10_000), -10.0 ** rng.uniform(0.0, 300.0, 1000),
                        [0.0, -0.0, 1.0 / math.sqrt(2.0), -math.sqrt(2.0), 5e-324, 1e300,
                         -1e300, math.inf, -math.inf]])
    out = np.empty_like(x)
    c_ndtr(x, out)
    np.testing.assert_array_equal(out, ndtr(x))
    assert out[0] == 0.0 and 0.0 < float(ndtr(-37.5)) < 1e-300  # the tails are in the sweep
    nan = np.empty(1)
    c_ndtr(np.array([math.nan]), nan)
    assert math.isnan(nan[0])


def test_the_compiled_ndtri_is_scipys_bit_for_bit():
    """belief.c's ndtri against scipy.special.ndtri: uniform draws (the central branch), the
    lower tail down to 1e-300 (both tail approximations), the upper tail to 1 - 1e-16, the
    branch points and the ends."""
    from scipy.special import ndtri

    c_ndtri = belief_native.functions()[9]
    rng = np.random.default_rng(4)
    y = np.concatenate([rng.random(5000), 10.0 ** -rng.uniform(0.0, 300.0, 5000),
                        1.0 - 10.0 ** -rng.uniform(0.0, 16.0, 5000),
                        [0.0, 1.0, 0.5, 1e-12, 1.0 - 1e-12, math.exp(-2.0),
                         1.0 - math.exp(-2.0), math.exp(-32.0)]])
    got = np.array([c_ndtri(float(v)) for v in y])
    np.testing.assert_array_equal(got, ndtri(y))
    assert math.isnan(c_ndtri(1.5)) and math.isnan(c_ndtri(-0.1))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_axis_floats_are_the_axis_views_numbers_as_floats(n_axes):
    """What the supervisor hands the controllers and its divergence check each period
    (``axis_floats``, from the estimate's ``tolist()``) is ``axis_view``'s numbers, as Python
    floats: the controllers' products are the same without numpy's fancy indexing."""
    tracker = BeliefTracker(n_axes=n_axes, half_fov_deg=3.0, response=gaussian_response,
                            scan_reach_deg=5.0, gain_v=1.0)
    tracker.start_from(1.0, (0.3, -0.2)[:n_axes], 0.4)
    x = tracker.x + np.arange(tracker.x.size) * 0.1
    for axis in range(n_axes):
        floats = tracker.axis_floats(x.tolist(), axis)
        assert list(floats) == tracker.axis_view(x, axis).tolist()
        assert all(type(v) is float for v in floats)
        assert list(tracker.axis_floats(x, axis)) == list(floats)
