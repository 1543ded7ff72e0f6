"""A sway's bearing fitted and followed (``tracking/sway.py``, ``Supervisor._sway_follow``,
``BeliefTracker.take_rate``): the fit against scipy's nonlinear least squares, the fits
refused (too short a span, too small a swing, a random walk, a gap), the fitted rate's
update against the Kalman filter's matrices, and the supervisor's coast on the path with a
stand-in tracker (the zoo cases it was chosen on: docs/zoo.md)."""

import math

import numpy as np
import pytest
from scipy.optimize import least_squares
from test_supervisor import _Follow, _StuckTracker

from uwoc_mj.tracking import sway
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import COAST, SWAY, TRACK, Supervisor
from uwoc_mj.tracking.sway import (
    SWAY_MAX_GAP,
    SWAY_MAX_PERIODS,
    SWAY_MIN_SPAN,
    SWAY_SPELLS_SPAN,
    SwayHistory,
    fit_sway,
)


def _blas_as_written():
    """Whether numpy's BLAS is the one ``solve_normal``'s order was written out from
    (OpenBLAS 0.3.31 on a machine with AVX-512, whose kernels it picks at run time):
    there the compiled solve is numpy's bit for bit; under another BLAS or its kernels for
    another processor, numpy may round in another order, and the two agree to rounding."""
    from numpy._core._multiarray_umath import __cpu_features__

    blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    version = str(blas.get("version", ""))
    return (blas.get("name") == "scipy-openblas" and version.startswith("0.3.31")
            and bool(__cpu_features__.get("AVX512F")))


BLAS_AS_WRITTEN = _blas_as_written()


def _same_as_numpys(got, want):
    if BLAS_AS_WRITTEN:
        return got.tobytes() == want.tobytes()
    return np.allclose(got, want, rtol=1e-10, atol=1e-12 * float(np.max(np.abs(want), initial=0.0)))


def _sway(k, period, c, p, q):
    w = 2.0 * math.pi / period
    return np.column_stack([ci + pi * np.cos(w * k) + qi * np.sin(w * k)
                            for ci, pi, qi in zip(c, p, q, strict=True)])


@pytest.mark.parametrize("period", [57.3, 123.4, 301.0])
def test_a_noisy_sway_is_fitted_as_scipys_nonlinear_least_squares_fits_it(period):
    """Two axes, one period, noise of 0.1 deg, over 1.5 periods: the grid's fit and scipy's
    least_squares over (T, c, p, q) started from the truth give the same period to 0.2 %
    (the grid's refined step) and the same path to 0.05 deg over the next half period (the
    step's phase over two periods of a 3.6 deg swing: 2 pi 0.001 2 3.6 = 0.045)."""
    rng = np.random.default_rng(int(period))
    k = np.arange(1000.0, 1000.0 + 1.5 * period)
    truth = (period, [0.4, -1.0], [3.0, 0.9], [-2.0, -0.6])
    b = _sway(k, *truth) + rng.normal(0.0, 0.1, (len(k), 2))
    got = fit_sway(k, b)

    def residuals(x):
        return (_sway(k, x[0], x[1:3], x[3:5], x[5:7]) - b).ravel()

    ref = least_squares(residuals, [period, *truth[1], *truth[2], *truth[3]]).x
    assert got.period == pytest.approx(ref[0], rel=2e-3)
    ahead = np.arange(k[-1], k[-1] + 0.5 * period)
    path = np.array([got.bearing(j) for j in ahead])
    assert np.max(np.abs(path - _sway(ahead, ref[0], ref[1:3], ref[3:5], ref[5:7]))) < 0.05
    assert got.rms_deg == pytest.approx(0.1, rel=0.15)


def test_the_fitted_rate_is_the_paths_derivative():
    got = fit_sway(np.arange(200.0), _sway(np.arange(200.0), 90.0, [0.0], [2.0], [1.0]))
    for j in (10.0, 77.5, 250.0):
        fd = (got.bearing(j + 1e-4)[0] - got.bearing(j - 1e-4)[0]) / 2e-4
        assert got.rate(j)[0] == pytest.approx(fd, abs=1e-6)


def _history(k, b):
    h = SwayHistory()
    for kk, bb in zip(k, b, strict=True):
        h.add(int(kk), bb)
    return h


def test_a_sway_over_enough_of_its_period_is_one_to_follow_and_less_is_not():
    period = 110.0
    k = np.arange(0, int(0.8 * period))
    b = _sway(k, period, [0.0], [5.0], [0.0])
    assert _history(k, b).fit(1.5) is not None
    short = k[: int(0.9 * SWAY_MIN_SPAN * period)]
    assert _history(short, b[: len(short)]).fit(1.5) is None


def test_a_swing_under_the_in_view_radius_is_not_followed():
    k = np.arange(300)
    b = _sway(k, 100.0, [0.0], [1.2], [0.0])
    assert _history(k, b).fit(1.0) is not None
    assert _history(k, b).fit(1.5) is None


@pytest.mark.parametrize("seed", range(5))
def test_a_random_walk_is_not_taken_for_a_sway(seed):
    """A bearing random walk with the zoo's spread (several deg over 30 s): no sinusoid over
    most of a period fits it to 0.3 of an in-view radius of 1.5 deg."""
    rng = np.random.default_rng(seed)
    k = np.arange(300)
    b = np.cumsum(rng.normal(0.0, 0.3, (300, 1)), axis=0)
    assert _history(k, b).fit(1.5) is None


def test_a_fit_is_made_again_from_the_bearings_after_a_long_gap():
    """Bearings of another motion, a gap longer than SWAY_MAX_GAP of the sway's period, then
    more than a period of the sway: the fit is the sway's."""
    period = 100.0
    early = np.arange(0, 20)
    late = np.arange(20 + int(1.2 * SWAY_MAX_GAP * period), 200 + int(SWAY_MAX_GAP * period))
    b_late = _sway(late, period, [1.0], [4.0], [1.0])
    h = _history(np.concatenate([early, late]),
                 np.concatenate([np.full((len(early), 1), -6.0), b_late]))
    got = h.fit(1.5)
    assert got is not None and got.period == pytest.approx(period, rel=2e-3)
    assert got.bearing(late[-1] + 10)[0] == pytest.approx(
        _sway(np.array([late[-1] + 10.0]), period, [1.0], [4.0], [1.0])[0, 0], abs=0.05)


def test_take_rate_is_the_kalman_update_of_b_and_omega_by_omega_alone():
    """Against the filter's matrices: K = P H^T / (H P H^T + r), P' = (I - K H) P with H =
    (0, 1); omega and its variance and covariance as the update gives them, b and its
    variance left to the grid."""
    tracker = BeliefTracker(n_axes=1, half_fov_deg=3.0,
                            response=lambda t: math.exp(-0.5 * (t / 1.5) ** 2),
                            scan_reach_deg=5.0)
    f = tracker.rates[0]
    f.omega, f.var_b, f.cov, f.var_omega = 0.1, 0.04, 0.01, 0.02
    p = np.array([[0.04, 0.01], [0.01, 0.02]])
    h = np.array([[0.0, 1.0]])
    r = 0.03 ** 2
    gain = p @ h.T / (h @ p @ h.T + r)
    x = np.array([f.b, 0.1]) + (gain * (0.25 - 0.1)).ravel()
    p_new = (np.eye(2) - gain @ h) @ p
    b = f.b
    tracker.take_rate([0.25], [0.03])
    assert f.omega == pytest.approx(x[1], rel=1e-12)
    assert f.var_omega == pytest.approx(p_new[1, 1], rel=1e-12)
    assert f.cov == pytest.approx(p_new[0, 1], rel=1e-12)
    assert f.b == b and f.var_b == 0.04


HALF_FOV = 2.0
LIT, DARK = Reading(v_d=10.0), Reading(v_d=0.0)
PERIOD = 100.0
AMPLITUDE = 5.0


def _path(k):
    return AMPLITUDE * math.sin(2.0 * math.pi * k / PERIOD)


class _OnSway(_StuckTracker):
    """A one-axis tracker sure of the transmitter on the sway (``coasted_bearing``'s offset
    from the gimbal's axis, its confidence 1), told the path's rate (``take_rate``) and
    started (``start_from``) as the supervisor says."""

    fit_rate_span_fovs = 0.4
    in_view_deg = 1.5
    confidence = 1.0

    def __init__(self):
        super().__init__(0.0)
        self.offset, self.rates, self.started = 0.0, [], []
        self.gain_v = 10.0

    def coasted_bearing(self):
        return [self.offset], [0.0], [1.0]

    def take_rate(self, rate, std):
        self.rates.append((rate[0], std[0]))

    def start_from(self, x1, phi_deg, phi_std_deg, rate_deg=None, rate_std_deg=0.0):
        self.started.append((x1, phi_deg[0], rate_deg[0], rate_std_deg))


def test_light_lost_on_a_fitted_sway_is_coasted_on_its_path_and_found_there():
    """A period and a half lit with the gimbal on the transmitter, then dark: the supervisor
    drives the gimbal (eq. 6: u sets the rate after the coming period) so that two periods on
    it is where the path puts the transmitter; light found starts the tracker there, at the
    path's rate. While lit, the tracker was told the path's rate."""
    tracker = _OnSway()
    sup = Supervisor(tracker, [_Follow()], None, n_axes=1, half_fov_deg=HALF_FOV,
                     response=lambda t: float(np.clip((HALF_FOV + 0.3 - t) / 0.6, 0.0, 1.0)),
                     rate_limit_deg=27.5, search_after_periods=3, fit_periods=4,
                     fit_at_start=False)
    lit = int(1.5 * PERIOD)
    for k in range(lit):  # the gimbal kept on the path (the stand-in's controller aside)
        tracker.offset = 0.0
        sup.command(sup.tick(LIT, True, [0.0], [0.0], [_path(k)], 1e-4), [0.0])
    assert sup.state == TRACK and tracker.rates
    w = 2.0 * math.pi / PERIOD
    assert tracker.rates[-1][0] == pytest.approx(
        w * AMPLITUDE * math.cos(w * (lit - 1)), abs=1e-3)
    # Dark from period lit on: the gimbal on the path then, at the path's rate.
    gimbal, rate_now = _path(lit), _path(lit + 1) - _path(lit)
    positions = {}
    for k in range(lit, lit + 30):
        positions[k] = gimbal
        tick = sup.tick(DARK, False, [0.0], [rate_now], [gimbal], 1e-4)
        u = sup.command(tick, [rate_now])
        assert sup.state == COAST and tick.drive == SWAY
        gimbal += rate_now  # over the coming period
        rate_now += u[0]  # eq. 6: u sets the rate after it
    for k in range(lit + 2, lit + 30):
        assert positions[k] == pytest.approx(_path(k), abs=0.05)  # the fit's grid of T
    k = lit + 30
    sup.command(sup.tick(LIT, True, [0.0], [rate_now], [gimbal], 1e-4), [rate_now])
    x1, phi, start_rate, rate_std = tracker.started[-1]
    assert x1 == 10.0
    assert phi == pytest.approx(gimbal - _path(k), abs=0.05)
    assert start_rate == pytest.approx(w * AMPLITUDE * math.cos(w * k), abs=5e-3)
    assert rate_std == pytest.approx(0.5 * abs(start_rate))
    assert sup.state == TRACK


def test_a_period_at_the_grids_end_is_not_one_to_follow():
    """A slow curve (a sway of 2000 periods seen over 450 of them) fits best at the grid's
    longest period, to a tiny rms: not a period the bearings resolve."""
    k = np.arange(450)
    b = _sway(k, 2000.0, [0.0], [6.0], [0.0])
    got = fit_sway(k, b)
    assert got.period == pytest.approx(SWAY_MAX_PERIODS, rel=0.01)
    assert _history(k, b).fit(1.5) is None


def _random_fits(rng, count, gapped):
    """(ks, bearings) of random sways on one or two axes, every period kept or gapped."""
    fits = []
    for _ in range(count):
        n = int(rng.integers(10, 601))
        ks = (np.sort(rng.choice(601, size=n, replace=False)) if gapped else np.arange(n))
        ks = ks.astype(float) + float(rng.integers(0, 5000))
        period = rng.uniform(40.0, 400.0)
        bearings = np.stack([3.0 * np.sin(2 * np.pi * ks / period + 1.0)
                             + rng.normal(0.0, 0.3, n), np.cos(2 * np.pi * ks / period)], 1)
        fits.append((list(ks), bearings[:, : int(rng.integers(1, 3))].tolist()))
    return fits


@pytest.mark.parametrize("gapped", [False, True])
def test_the_grids_tables_give_the_computed_fits_bits(monkeypatch, gapped):
    """The coarse and the refined grids' terms made once (``sway._coarse_table``,
    ``sway._fine_table``) and gathered (or, with every period kept, sliced) give every fit the
    same bits as computing them at each fit (the path a bearing history too long or not in
    whole periods takes), the refined grids' tables made anew or kept (two kept at most
    here, so most are made again)."""
    monkeypatch.setattr(sway, "_FINE", {})
    monkeypatch.setattr(sway, "_MAX_FINE", 2)
    fits = _random_fits(np.random.default_rng(7 + gapped), 60, gapped)
    tabled = [sway.fit_sway(ks, bearings) for ks, bearings in fits]
    again = [sway.fit_sway(ks, bearings) for ks, bearings in reversed(fits)][::-1]
    assert len(sway._FINE) == 2
    monkeypatch.setattr(sway, "SWAY_HISTORY_PERIODS", -1)  # no table fits: computed
    for (ks, bearings), one, two in zip(fits, tabled, again, strict=True):
        assert sway.fit_sway(ks, bearings) == one == two


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_compiled_gathers_and_sums_are_numpys_bit_for_bit(monkeypatch, n_axes):
    """A gapped history's tabled fit compiled (``belief_module.c``'s ``row_sums`` and
    ``gather_columns``, a run's) against numpy's (``kernel="numpy"``, the reference): the
    coarse grid's sums down the gathered rows and its cos and sin rows, the refined grid's
    gathered columns, the coarse grid's coefficients and squares from them (OpenBLAS's
    products of the cos and sin rows, laid out with another row stride) and every fit, equal
    bit for bit on 80 random gapped histories (10 to 600 bearings)."""
    monkeypatch.setattr(sway, "_FINE", {})
    gather, row_sums, _ = sway._native_functions()
    rng = np.random.default_rng(31 + n_axes)
    for ks, bearings in _random_fits(rng, 80, gapped=True):
        b = np.asarray(bearings)[:, :1] if n_axes == 1 else np.asarray(bearings)
        if b.shape[1] != n_axes:
            b = np.column_stack([b[:, 0], rng.normal(0.0, 1.0, len(b))])
        k_rel = np.asarray(ks) - ks[0]
        whole = k_rel.astype(np.intp)
        b_rel = b - b.mean(axis=0)
        coarse, table, _ = sway._coarse_table(sway.SWAY_MIN_PERIODS, sway.SWAY_MAX_PERIODS)
        t = len(coarse)
        columns = table[whole]
        sums, heads = np.empty(5 * t), np.empty((len(whole), 2 * t))
        row_sums(table, 5 * t, whole, sums, 2 * t, heads)
        assert sums.tobytes() == columns.sum(axis=0).tobytes()
        assert heads.tobytes() == columns[:, : 2 * t].tobytes()
        compiled = sway._solve(k_rel, b_rel, coarse,
                               summed=(sums.reshape(5, t), heads[:, :t].T, heads[:, t:].T))
        reference = sway._solve(k_rel, b_rel, coarse, columns=columns)
        for got, want in zip(compiled, reference, strict=True):
            assert got.tobytes() == want.tobytes()
        best = int(np.argmin(reference[1]))
        _, fine_table = sway._fine_table(sway.SWAY_MIN_PERIODS, sway.SWAY_MAX_PERIODS, best,
                                         whole)
        gathered = np.empty((len(fine_table), len(whole)))
        gather(fine_table, len(fine_table), whole, gathered)
        assert gathered.tobytes() == fine_table.take(whole, axis=1).tobytes()
        assert sway.fit_sway(ks, b.tolist()) == sway.fit_sway(ks, b.tolist(), kernel="numpy")


def test_the_compiled_gathers_refuse_an_index_outside_the_table_and_kernels_are_named():
    gather, row_sums, _ = sway._native_functions()
    table = np.zeros((3, 4))
    with pytest.raises(ValueError, match="outside the table"):
        gather(table, 3, np.array([0, 4], dtype=np.intp), np.empty((3, 2)))
    with pytest.raises(ValueError, match="outside the table"):
        row_sums(table, 4, np.array([3], dtype=np.intp), np.empty(4), 2, np.empty((1, 2)))
    with pytest.raises(ValueError, match="kernel must be 'c' or 'numpy'"):
        sway.fit_sway([0.0, 1.0, 2.0, 3.0], [[0.0]] * 4, kernel="python")


def test_the_compiled_normal_solve_is_numpys_bit_for_bit():
    """``solve_normal`` (belief.c: OpenBLAS's dgesv as numpy calls it, written out) against
    ``np.linalg.solve`` on the same matrices: 3000 batches of 1 to 140 matrices, one, two
    and three right-hand sides (trsv's path and trsm's), the sway's normal equations and
    general ones (every pivot order, entries from 1e-4 to 1e4, a row nearly zero): every
    coefficient the same bits (where numpy's BLAS is the one it was written from, else to
    rounding: ``_blas_as_written``). Where a matrix is not finite or a pivot is zero it declines
    (False) and numpy's solve is taken."""
    solve = sway._native_functions()[2]
    rng = np.random.default_rng(2022)
    for trial in range(3000):
        t, k = int(rng.integers(1, 141)), int(rng.integers(1, 4))
        kind = trial % 3
        if kind == 0:  # the sway's: n bearings' sums of cos, sin and their products
            n = float(rng.integers(4, 601))
            sums = rng.normal(size=(5, t)) * n / 3.0
            sums[2:4] = np.abs(sums[2:4]) + n / 4.0
        else:
            n = float(rng.normal())
            sums = rng.normal(size=(5, t)) * 10.0 ** rng.integers(-4, 5, size=(5, t))
            if kind == 2:
                sums[:, rng.integers(t)] *= 1e-9
        rhs = rng.normal(size=(t, 3, k)) * 10.0 ** float(rng.integers(-3, 4))
        coef = np.empty_like(rhs)
        assert solve(n, np.ascontiguousarray(sums), rhs, coef, k)
        want = np.linalg.solve(sway._normal_matrices(sums, n, t), rhs)
        assert _same_as_numpys(coef, want), trial
    rhs, coef = np.ones((1, 3, 2)), np.empty((1, 3, 2))
    assert not solve(0.0, np.zeros(5), rhs, coef, 2)  # singular: numpy's (it raises)
    assert not solve(1.0, np.array([0.5, np.nan, 1.0, 1.0, 0.0]), rhs, coef, 2)
    with pytest.raises(ValueError, match="rhs of t x 3 x k"):
        solve(1.0, np.zeros(5), np.ones((1, 3, 2)), np.empty((1, 3, 2)), 3)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_fits_solves_compiled_are_the_references(n_axes):
    """``_solve`` with the compiled solve against numpy's on 60 random histories (gapped and
    not, computed terms): coefficients and squares the same bits; a singular system (every
    bearing at one period's phase) still raises numpy's error."""
    solve = sway._native_functions()[2]
    rng = np.random.default_rng(77 + n_axes)
    for gapped in (False, True):
        for ks, bearings in _random_fits(rng, 30, gapped):
            b = np.asarray(bearings)
            b = np.column_stack([b[:, 0]] * n_axes) + rng.normal(0.0, 0.1, (len(b), n_axes))
            k_rel = np.asarray(ks) - ks[0]
            periods = sway._coarse_table(sway.SWAY_MIN_PERIODS, sway.SWAY_MAX_PERIODS)[0]
            got = sway._solve(k_rel, b - b.mean(axis=0), periods, solve=solve)
            want = sway._solve(k_rel, b - b.mean(axis=0), periods)
            for g, w in zip(got, want, strict=True):
                assert _same_as_numpys(g, w)
    with pytest.raises(np.linalg.LinAlgError):
        sway._solve(np.zeros(5), np.ones((5, n_axes)), np.array([50.0]), solve=solve)


def _reference_history_fit(rows, radius_deg):
    """:meth:`SwayHistory.fit` on (k, bearing) rows as it was written on lists (before its
    arrays, 25 Dec): every gap tested in Python; then, where no run makes a sway so, the
    same from several spells (sway22: SWAY_SPELLS_SPAN, the spells counted in Python)."""
    return (_reference_runs_fit(rows, radius_deg, SWAY_MAX_GAP, SWAY_MIN_SPAN, 1,
                                sway.SWAY_MAX_RMS_RADII)
            or _reference_runs_fit(rows, radius_deg, sway.SWAY_SPELLS_MAX_GAP,
                                   SWAY_SPELLS_SPAN, sway.SWAY_MIN_SPELLS,
                                   sway.SWAY_SPELLS_MAX_RMS_RADII)
            or _reference_runs_fit(rows, radius_deg, sway.SWAY_ALIAS_MAX_GAP,
                                   SWAY_SPELLS_SPAN, sway.SWAY_ALIAS_MIN_SPELLS,
                                   sway.SWAY_SPELLS_MAX_RMS_RADII, sway.SWAY_ALIAS_RATIO))


def _reference_alias_ratio(squares):
    """alias_ratio written as loops: the least of the grid's other local minima (lower than
    the period before, no higher than the one after) over the least."""
    sq = [float(v) for v in squares]
    best = min(range(len(sq)), key=sq.__getitem__)
    others = [sq[i] for i in range(1, len(sq) - 1)
              if i != best and sq[i] < sq[i - 1] and sq[i] <= sq[i + 1]]
    return min(others) / sq[best] if others and sq[best] > 0.0 else math.inf


def _reference_runs_fit(rows, radius_deg, max_gap, min_span, min_spells, max_rms_radii,
                        min_alias=0.0):
    ks = [r[0] for r in rows]
    starts = [0] + [i for i in range(1, len(ks))
                    if ks[i] - ks[i - 1] > max_gap * sway.SWAY_MIN_PERIODS]
    for first in starts:
        if len(rows) - first < sway.SWAY_MIN_POINTS:
            return None
        coarse = []
        got = fit_sway(ks[first:], [r[1] for r in rows[first:]], coarse_out=coarse)
        if got is None or any(ks[i] - ks[i - 1] > max_gap * got.period
                              for i in range(first + 1, len(ks))):
            continue
        if not sway.SWAY_MIN_PERIODS * sway.SWAY_PERIOD_STEP < got.period \
                < SWAY_MAX_PERIODS / sway.SWAY_PERIOD_STEP \
                or got.span < min_span * got.period \
                or got.rms_deg > max_rms_radii * radius_deg \
                or max(got.amplitude_deg) < radius_deg:
            continue
        spells = 1 + sum(ks[i] - ks[i - 1] > sway.SWAY_SPELL_GAP * got.period
                         for i in range(first + 1, len(ks)))
        if spells < min_spells:
            continue
        if min_alias > 0.0 and _reference_alias_ratio(coarse[0]) < min_alias:
            continue
        return got
    return None


@pytest.mark.parametrize("seed", range(3))
def test_the_historys_arrays_fit_as_its_rows_did(seed):
    """SwayHistory's arrays (the oldest dropped by moving the first row, compacted when full)
    fit every history as the rows it holds fitted on lists: random sways on one or two axes,
    periods skipped (short and long gaps), the window sliding past SWAY_HISTORY_PERIODS,
    cleared now and then; the same fit (or None) field for field, the same length."""
    rng = np.random.default_rng(seed)
    fitted = found = 0
    for _ in range(12):
        axes = int(rng.integers(1, 3))
        period, amplitude = rng.uniform(35.0, 420.0), rng.uniform(0.5, 6.0, axes)
        noise, skip = rng.uniform(0.01, 1.5), rng.uniform(0.0, 0.5)
        history, rows = SwayHistory(), []
        k = int(rng.integers(0, 100))
        for _ in range(int(rng.integers(100, 2000))):
            k += 1
            if rng.random() < skip:
                k += int(rng.integers(10, 200)) if rng.random() < 0.05 else 0
                continue
            bearing = [float(amplitude[a] * np.sin(2 * np.pi * k / period + a)
                             + rng.normal(0.0, noise)) for a in range(axes)]
            history.add(k, bearing)
            rows = [r for r in rows + [(k, tuple(bearing))]
                    if r[0] >= k - sway.SWAY_HISTORY_PERIODS]
            assert len(history) == len(rows)
            if rng.random() < 0.05:
                radius = float(rng.uniform(0.3, 3.0))
                got = history.fit(radius)
                assert got == _reference_history_fit(rows, radius)
                fitted, found = fitted + 1, found + (got is not None)
            if rng.random() < 0.002:
                history.clear()
                rows = []
    assert fitted > 100 and found > 10  # fits made, and sways among them


def test_a_bearing_on_other_axes_than_the_historys_is_refused():
    history = SwayHistory()
    history.add(0, [1.0, 2.0])
    with pytest.raises(ValueError, match="1 axes in a sway history on 2"):
        history.add(1, [1.0])
    history.clear()
    history.add(2, [1.0])  # a cleared history takes any
    assert len(history) == 1


def _lit_spells(period, amplitude=4.0, radius=1.1, still_at=1.5, periods=600):
    """(ks, bearings) a gimbal held still at ``still_at`` keeps of a sway faster than its
    view: the periods the transmitter is within ``radius`` of it, spells of under a fifth
    of the sway's period each (docs/history/zoo.md, lens22's section: a quarter)."""
    k = np.arange(periods)
    b = _sway(k, period, [0.0], [amplitude], [0.0])
    lit = np.abs(b[:, 0] - still_at) < radius
    return k[lit], b[lit]


@pytest.mark.parametrize("period", [60.0, 120.0, 270.0])
def test_a_fast_sway_is_fitted_from_the_short_lit_spells_it_leaves(period):
    """A sway of 4 deg past a view of 1.1 deg held at 1.5 deg: lit spells of 0.1-0.2 of its
    period, none spanning SWAY_MIN_SPAN of it, so no single run makes a sway; the spells
    together (one period and phase through them, SWAY_SPELLS_SPAN) give its period to the
    refined grid's step and its path half a period on to the phase that step's half (0.1 %)
    makes over the periods from the first bearing (2 pi 0.001 4 deg a period: 0.26 deg
    at T = 60, 10.5 periods; 0.08 measured)."""
    k, b = _lit_spells(period)
    runs = np.split(k, np.flatnonzero(np.diff(k) > 1) + 1)
    assert max(r[-1] - r[0] for r in runs) < 0.25 * period < SWAY_MIN_SPAN * period
    steps = np.diff(k).astype(float)
    assert SwayHistory._fit_from(k.astype(float), b, steps, 1.1, SWAY_MAX_GAP, SWAY_MIN_SPAN,
                                 1, sway.SWAY_MAX_RMS_RADII, {}) is None  # main's alone
    got = _history(k, b).fit(1.1)
    assert got is not None and got.period == pytest.approx(period, rel=2e-3)
    ahead = k[-1] + 0.5 * period
    assert got.bearing(ahead)[0] == pytest.approx(
        _sway(np.array([ahead]), period, [0.0], [4.0], [0.0])[0, 0],
        abs=2.0 * math.pi * 1e-3 * 4.0 * (ahead - k[0]) / period)


def test_spells_spanning_under_their_span_are_not_a_sway():
    """The same spells cut to under SWAY_SPELLS_SPAN of the period (two or three spells over
    less than a period and a quarter): a period is not told from a curve through them."""
    period = 120.0
    k, b = _lit_spells(period)
    short = k < (SWAY_SPELLS_SPAN - 0.1) * period
    assert _history(k[short], b[short]).fit(1.1) is None


@pytest.mark.parametrize("seed", range(10))
def test_a_random_walk_seen_in_spells_is_not_taken_for_a_sway(seed):
    """The random walk of :func:`test_a_random_walk_is_not_taken_for_a_sway` seen lit for 15
    periods in every 50 over 600: the spells' fit (SWAY_SPELLS_MAX_RMS_RADII, four spells)
    takes none of seeds 0-9 for a sway (the runs' fit, SWAY_MAX_GAP, takes seeds 0, 1, 5,
    6 and 9 itself, as on main: left as it was, docs/history/zoo.md's sway22 section)."""
    rng = np.random.default_rng(seed)
    k = np.arange(600)
    b = np.cumsum(rng.normal(0.0, 0.3, (600, 1)), axis=0)
    lit = k % 50 < 15
    h = _history(k[lit], b[lit])
    steps = np.diff(k[lit]).astype(float)
    assert SwayHistory._fit_from(k[lit].astype(float), b[lit], steps, 1.5,
                                 sway.SWAY_SPELLS_MAX_GAP, SWAY_SPELLS_SPAN,
                                 sway.SWAY_MIN_SPELLS, sway.SWAY_SPELLS_MAX_RMS_RADII,
                                 {}) is None
    if seed in (2, 3, 4, 7, 8):  # and where the runs' fit takes none, the history none
        assert h.fit(1.5) is None


def test_the_alias_ratio_is_the_next_minimum_over_the_least():
    """Two bowls (least 1 at index 2, the other's floor 3 at index 6): 3; one bowl: inf; the
    same as the loops' reference on a noisy grid."""
    assert sway.alias_ratio(np.array([5.0, 2.0, 1.0, 2.0, 4.0, 3.5, 3.0, 3.2, 6.0])) == 3.0
    assert sway.alias_ratio(np.array([5.0, 2.0, 1.0, 2.0, 4.0])) == math.inf
    rng = np.random.default_rng(3)
    sq = rng.uniform(1.0, 2.0, 117)
    assert sway.alias_ratio(sq) == _reference_alias_ratio(sq)


def test_two_stretches_a_period_apart_make_a_sway_where_no_alias_fits_them():
    """A 4 deg sway of T = 100 seen in two stretches (24 and 45 periods) 1.07 T apart, as
    zoo seed 2032's 186 left its bearings by its loss at period 200 (turn23): the spells'
    fit refuses the gap (over SWAY_SPELLS_MAX_GAP) and counts two spells; the coarse grid
    has no other period near the best's squares (alias_ratio over SWAY_ALIAS_RATIO), so the
    history fits the sway, its period to 0.5 % and its path a quarter period on to 0.3 deg."""
    period = 100.0
    k = np.concatenate([np.arange(0, 24), np.arange(131, 176)])
    b = _sway(k, period, [0.0], [0.0], [4.0]) + np.random.default_rng(0).normal(
        0.0, 0.05, (len(k), 1))
    steps = np.diff(k).astype(float)
    assert SwayHistory._fit_from(k.astype(float), b, steps, 1.1, sway.SWAY_SPELLS_MAX_GAP,
                                 SWAY_SPELLS_SPAN, sway.SWAY_MIN_SPELLS,
                                 sway.SWAY_SPELLS_MAX_RMS_RADII, {}) is None
    coarse = []
    fit_sway(k, b, coarse_out=coarse)
    assert sway.alias_ratio(coarse[0]) > sway.SWAY_ALIAS_RATIO
    got = _history(k, b).fit(1.1)
    assert got is not None and got.period == pytest.approx(period, rel=5e-3)
    ahead = k[-1] + 0.25 * period
    assert got.bearing(ahead)[0] == pytest.approx(
        _sway(np.array([ahead]), period, [0.0], [0.0], [4.0])[0, 0], abs=0.3)


def test_a_spell_a_cycle_at_one_phase_is_an_alias_and_not_a_sway():
    """Ten periods lit at the same phase of each of five cycles of a T = 100 sway: T / 2
    fits them as T does (alias_ratio near 1), so the alias test refuses the fit even where
    the gap allowed is twice the fitted period's; without it the fit is taken."""
    period = 100.0
    k = np.concatenate([np.arange(n * 100, n * 100 + 10) for n in range(5)]).astype(float)
    b = _sway(k, period, [0.0], [0.0], [4.0]) + np.random.default_rng(0).normal(
        0.0, 0.1, (len(k), 1))
    steps = np.diff(k)
    coarse = []
    fit_sway(k, b, coarse_out=coarse)
    assert sway.alias_ratio(coarse[0]) < 1.5
    args = (k, b, steps, 1.1, 2.0, SWAY_SPELLS_SPAN, 2, sway.SWAY_SPELLS_MAX_RMS_RADII)
    assert SwayHistory._fit_from(*args, {}) is not None
    assert SwayHistory._fit_from(*args, {}, sway.SWAY_ALIAS_RATIO) is None
    assert _history(k, b).fit(1.1) is None


@pytest.mark.parametrize("on, every", [(15, 50), (15, 100), (30, 120), (20, 150)])
def test_a_random_walk_seen_in_spells_a_period_apart_is_rarely_taken(on, every):
    """The random walk of :func:`test_a_random_walk_is_not_taken_for_a_sway` (0.3 deg a
    period, radius 1.5 deg) seen ``on`` periods in every ``every`` over 600, seeds 0-19: the
    alias path (SWAY_ALIAS_MAX_GAP, two spells) takes none that the other two paths leave
    (over seeds 0-99 and two more patterns, 1 of 600: sway.py's comment)."""
    added = 0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        k = np.arange(600)
        b = np.cumsum(rng.normal(0.0, 0.3, (600, 1)), axis=0)
        lit = k % every < on
        kk, bb = k[lit].astype(float), b[lit]
        steps = np.diff(kk)
        before = (SwayHistory._fit_from(kk, bb, steps, 1.5, SWAY_MAX_GAP, SWAY_MIN_SPAN, 1,
                                        sway.SWAY_MAX_RMS_RADII, {})
                  or SwayHistory._fit_from(kk, bb, steps, 1.5, sway.SWAY_SPELLS_MAX_GAP,
                                           SWAY_SPELLS_SPAN, sway.SWAY_MIN_SPELLS,
                                           sway.SWAY_SPELLS_MAX_RMS_RADII, {}))
        added += before is None and _history(kk, bb).fit(1.5) is not None
    assert added == 0
