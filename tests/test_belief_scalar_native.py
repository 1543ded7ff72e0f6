"""The belief tracker's per-period scalar state in its compiled module (``belief_module.c``:
``advance``, ``take_moments``, ``finish``, ``gate``, ``fading``, ``export``,
``process_scale``, ``window``, ``posterior``, ``take_rate``, ``coasted``) against the Python
reference methods of ``belief.py`` (``_advance``'s loop, ``RateFilter.take_moments``,
``_finish_python``, ``_gate_positions``, ``_fading_python``, ``_export_python``,
``_scale_python``, ``_moments``, ``take_rate``'s loop, ``coasted_bearing``) and
``light_evidence.py``
(``LightEvidence(kernel="python")``): on random states, one axis and two, every number equal
bit for bit (Python's float arithmetic, written out in C)."""

import copy
import math

import numpy as np
import pytest

from uwoc_mj.tracking import belief_native
from uwoc_mj.tracking.belief import (
    _FADING_CONSTANTS,
    _PROCESS_CONSTANTS,
    FADING_LAG,
    PROCESS_SCALE_MAX,
    BeliefTracker,
)
from uwoc_mj.tracking.light_evidence import LightEvidence
from uwoc_mj.tracking.readings import Reading


def gaussian_response(theta_deg: float) -> float:
    return math.exp(-0.5 * (theta_deg / 1.5) ** 2)


_BUILT: dict = {}


def _tracker(n_axes: int, rng) -> BeliefTracker:
    """A compiled tracker on a random grid, gimbal, moments and rate filters."""
    if n_axes not in _BUILT:
        _BUILT[n_axes] = BeliefTracker(n_axes=n_axes, half_fov_deg=3.0,
                                       response=gaussian_response, scan_reach_deg=5.0)
    t = copy.deepcopy(_BUILT[n_axes])
    t._lay_grid(rng.normal(0.0, 1.0, n_axes).tolist(), rng.uniform(0.5, 6.0, n_axes).tolist())
    t.G = rng.normal(0.0, 1.5, n_axes).tolist()
    t._g_next = rng.normal(0.0, 0.5, n_axes).tolist()
    t.mean = [c + float(rng.normal(0.0, 0.5)) for c in t.centre]
    t.var = (rng.uniform(0.01, 3.0, n_axes) ** 2).tolist()
    for f in t.rates:
        f.b, f.omega = float(rng.normal()), float(rng.normal(0.0, 0.1))
        f.var_b, f.var_omega = float(rng.uniform(0.01, 2.0)), float(rng.uniform(1e-4, 0.1))
        f.cov = float(rng.uniform(-0.5, 0.5)) * math.sqrt(f.var_b * f.var_omega)
    t.amplitude_deg = float(rng.uniform(0.3, 1.5))
    return t


def _python(t: BeliefTracker) -> BeliefTracker:
    """A copy of ``t`` that runs the Python reference."""
    ref = copy.deepcopy(t)
    ref._native = None
    return ref


def _state(t: BeliefTracker) -> tuple:
    return (t.G, t._g_next, t.centre, t.half_span, t.mean, t.var, t.confidence,
            t.amplitude_deg, [(f.b, f.omega, f.var_b, f.cov, f.var_omega) for f in t.rates])


def _everything(t: BeliefTracker) -> dict:
    """Every attribute of ``t`` but its kernel's functions (arrays by their bytes, the rate
    filters by their slots): a compiled path that leaves out a piece of state its reference
    keeps shows here."""
    out = {}
    for key, value in vars(t).items():
        if key == "_native":
            continue
        if isinstance(value, np.ndarray):
            value = (value.shape, value.tobytes())
        elif key == "rates":
            value = [(f.b, f.omega, f.var_b, f.cov, f.var_omega, f.q_omega) for f in value]
        elif key in ("_kernel_cache", "_view_tables", "_weights_pool", "_kernels",
                     "_hu", "_hu_hu2", "_qpd", "_update_fixed"):
            continue  # arrays the paths compared here do not write
        out[key] = value
    return out


def _same(a, b) -> None:
    """Equal bit for bit (repr of floats: nan equal to nan, -0.0 apart from 0.0)."""
    assert repr(a) == repr(b)


def test_the_kernel_has_the_scalar_functions():
    assert len(belief_native.functions()) == 32  # solve_normal the last


@pytest.mark.parametrize("n_axes", [1, 2])
def test_advance_matches_the_python_loop(n_axes):
    rng = np.random.default_rng(3 + n_axes)
    for trial in range(200):
        t = _tracker(n_axes, rng)
        t._pending = 0  # no diffusion: the scalar state alone
        t._diffuse_every = 10 ** 6
        ref = _python(t)
        u = rng.normal(0.0, 30.0 if trial % 5 == 0 else 0.5, n_axes)  # past the rate limit too
        g = rng.normal(0.0, 1.0, n_axes)
        if trial % 3 == 0:
            u, g = u.tolist(), tuple(g.tolist())
        for x in (t, ref):
            x._advance(u, g)
        _same(_everything(t), _everything(ref))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_take_moments_matches_the_rate_filters(n_axes):
    rng = np.random.default_rng(11 + n_axes)
    take = belief_native.functions()[11]
    for trial in range(300):
        t = _tracker(n_axes, rng)
        ref = _python(t)
        prior_mean = rng.normal(0.0, 1.0, n_axes).tolist()
        prior_var = rng.uniform(0.0 if trial % 7 == 0 else 0.01, 2.0, n_axes).tolist()
        # Narrower (an update), the same (none) or wider (none) posteriors.
        shrink = (rng.uniform(0.05, 1.0, n_axes) if trial % 4 else np.ones(n_axes)
                  * rng.choice([1.0, 1.5]))
        mean = rng.normal(0.0, 1.0, n_axes).tolist()
        var = (np.array(prior_var) * shrink).tolist()
        take(t.rates, prior_mean, prior_var, mean, var)
        for a, f in enumerate(ref.rates):
            f.take_moments(prior_mean[a], prior_var[a], mean[a], var[a])
        _same(_state(t), _state(ref))


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("scan", [True, False])
def test_finish_matches_the_python_reference(n_axes, scan):
    """Re-zooms included (the mean far from the centre, the spread past the span or under
    it): most trials. The reference keeps the compiled re-zoom (its own tests are
    test_belief_native.py's)."""
    rng = np.random.default_rng(17 + n_axes + 5 * scan)
    zoomed = 0
    for _ in range(100):
        t = _tracker(n_axes, rng)
        t.scan = scan
        t._finish_constants = t._finish_constants[:5] + (float(scan),) + \
            t._finish_constants[6:]
        t.W = np.full(t.W.shape, 1.0 / t.W.size)
        t.L = np.zeros(t.W.shape)
        ref = copy.deepcopy(t)
        spans = list(t.half_span)
        t._finish()
        ref._finish_python()
        zoomed += t.half_span != spans
        _same(_everything(t), _everything(ref))
    assert 10 < zoomed < 90


@pytest.mark.parametrize("n_axes", [1, 2])
def test_gate_positions_match_the_python_reference(n_axes):
    """Both outcomes: inside the table's flat part (None) and past it."""
    rng = np.random.default_rng(23 + n_axes)
    gate = belief_native.functions()[13]
    outcomes = set()
    for trial in range(300):
        t = _tracker(n_axes, rng)
        u = rng.normal(0.0, 2.0, n_axes)
        rate = rng.normal(0.0, 1.0, n_axes)
        if trial % 2:
            u, rate = u.tolist(), tuple(rate.tolist())
        flat_r2 = float(rng.uniform(0.0, 200.0))
        got = gate(t.G, t.centre, t.rates, rate, u, t.half_span, flat_r2)
        want = t._gate_positions(u, rate, flat_r2)
        _same(got, want)
        outcomes.add(got is None)
    assert outcomes == {True, False}


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_gate_with_the_grid_sums_the_in_view_fractions_of_its_positions(n_axes):
    """gate given the grid and the in-view table (supports_move's one call) returns None
    where it does and else the expected in-view fractions ``_fractions`` sums at the
    positions (the compiled sums), bit for bit; supports_move decides on them and keeps their
    difference as view_gain."""
    from uwoc_mj.tracking.belief import IN_VIEW_TABLE_POINTS

    rng = np.random.default_rng(31 + n_axes)
    gate = belief_native.functions()[13]
    outcomes = set()
    for trial in range(200):
        t = _tracker(n_axes, rng)
        t.amplitude_deg = float(rng.uniform(0.0, 2.0))
        spread = 2.0
        if trial % 3 == 0:  # a narrow grid about the gimbal's axis: the flat part's shortcut
            t._lay_grid(list(t.G), [0.3] * n_axes)
            for f in t.rates:
                f.omega = 0.0
            spread = 0.05
        w = rng.random(t.W.shape) ** 3
        t.W = w / w.sum()
        u = rng.normal(0.0, spread, n_axes).tolist()
        rate = tuple(rng.normal(0.0, 0.5 * spread, n_axes).tolist())
        table, amplitude, flat_r2 = t._in_view_table(t.amplitude_deg)
        reach = t.in_view_deg + amplitude
        hu = t._hu
        got = gate(t.G, t.centre, t.rates, rate, u, t.half_span, flat_r2, t.W, hu[0], hu[-1],
                   table, (IN_VIEW_TABLE_POINTS - 1) / (reach * reach))
        positions = t._gate_positions(u, rate, flat_r2)
        want = None if positions is None else t._fractions(*positions, table, amplitude)
        _same(got, want)
        _same(t.supports_move(u, rate), True if want is None else t._decide(*want))
        _same(t.view_gain, 0.0 if want is None else want[0] - want[1])
        outcomes.add(got is None)
    assert outcomes == {True, False}


def test_fading_matches_the_python_reference():
    """Over a run of residuals longer than the windows (the residuals' list and the clip's
    windows of squared differences full and dropping; every ninth residual far out, so that
    the clip takes some differences), every list and number equal."""
    rng = np.random.default_rng(29)
    fading = belief_native.functions()[14]
    t = _tracker(2, rng)
    ref = _python(t)
    for k in range(12 * FADING_LAG):
        residual = float(rng.normal(0.0, 0.3 if k % 9 else 2.0))
        t._d1, t._dm, t.walk_L, t.white, t.scan_fading = fading(
            t._residuals, t._squares, residual, _FADING_CONSTANTS, t._d1, t._dm)
        ref._fading_python(residual)
        _same((t._residuals, t._squares, t._d1, t._dm, t.walk_L, t.white, t.scan_fading),
              (ref._residuals, ref._squares, ref._d1, ref._dm, ref.walk_L, ref.white,
               ref.scan_fading))
    # And through the tracker's own method (the compiled branch of _learn_fading), every
    # attribute: the fading's bookkeeping besides the function's numbers included.
    reading = Reading(v_d=0.5, psi_deg=(0.0, 0.0), gimbal_rate_deg=(0.0, 0.0), qpd=None,
                      extra_variance=1e-6, dark=False)
    t = _tracker(2, rng)
    ref = _python(t)
    for _ in range(12 * FADING_LAG):
        mean_log_g = float(rng.normal(-0.5, 0.3))
        t._learn_fading(reading, mean_log_g)
        ref._learn_fading(reading, mean_log_g)
        _same(_everything(t), _everything(ref))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_export_matches_the_python_reference(n_axes):
    rng = np.random.default_rng(31 + n_axes)
    for _ in range(200):
        t = _tracker(n_axes, rng)
        t.confidence = float(rng.choice([0.0, 1.0, rng.uniform()]))
        t._log_gain = float(rng.normal(0.0, 2.0))
        x = t._export()
        assert type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (3 * n_axes + 1,)
        _same(x.tolist(), t._export_python().tolist())
        # The list form (no out buffer) is the same numbers.
        _same(t._native[15](t.confidence, t._log_gain, t.G, t.mean, t._g_next, t.rates),
              x.tolist())
    with pytest.raises(ValueError, match="needs"):  # an out buffer too short
        t._native[15](t.confidence, t._log_gain, t.G, t.mean, t._g_next, t.rates,
                      np.empty(3 * n_axes))


def test_process_scale_matches_the_python_reference():
    """From the floor to the cap, halves of a level included (round's halves to even)."""
    rng = np.random.default_rng(37)
    scale_of = belief_native.functions()[16]
    t = _tracker(2, rng)
    levels = set()
    for _ in range(2000):
        t.process_scale = float(rng.choice([1.0, PROCESS_SCALE_MAX, 1.25 ** 2.5, 1.25 ** 0.5,
                                            math.exp(rng.uniform(0.0, 5.0))]))
        nis = float(rng.choice([0.0, 1.0, 9.0, 50.0, rng.exponential(2.0)]))
        got = scale_of(t.process_scale, nis, _PROCESS_CONSTANTS)
        want = t._scale_python(nis)
        _same(got, want)
        assert type(got[1]) is int
        levels.add(got[1])
    assert len(levels) > 15


@pytest.mark.parametrize("n_axes", [1, 2])
def test_light_evidence_window_matches_the_python_lists(n_axes):
    rng = np.random.default_rng(41 + n_axes)
    c, ref = LightEvidence(n_axes, 8), LightEvidence(n_axes, 8, kernel="python")
    for k in range(40):
        log_v = float(rng.normal()) if k != 25 else math.nan  # a non-finite one clears
        psi = rng.normal(0.0, 1.0, n_axes)
        if k % 2:
            psi = tuple(psi.tolist())
        for e in (c, ref):
            e.sample(np.float64(log_v) if k % 3 == 0 else log_v, psi)
        _same((c._logs, c._psi), (ref._logs, ref._psi))
        assert all(type(v) is float for v in c._logs + sum(c._psi, []))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_posterior_matches_the_moments(n_axes):
    """Sums whose variance rounds below zero too (the floor at 0)."""
    rng = np.random.default_rng(43 + n_axes)
    posterior = belief_native.functions()[18]
    for trial in range(300):
        t = _tracker(n_axes, rng)
        out = rng.normal(0.0, 2.0, 10)
        if trial % 5 == 0:
            out[2] = out[1] * out[1] * (1.0 - 1e-16)
        t._pending = int(rng.integers(0, 4))
        pending = t._pending * t.q_bearing
        got = posterior(out, t.centre, t._cell_var, pending)
        t._moments(out[1:5].tolist())
        _same(got, (t.mean, t.var))


@pytest.mark.parametrize("n_axes", [1, 2])
def test_take_rate_matches_the_python_loop(n_axes):
    """BeliefTracker.take_rate compiled (a run's) against its Python loop (the numpy kernel's):
    random filters and measured rates, stds from 0 (var_omega + r = 0 where var_omega is 0 too:
    the filter left alone) to 10 deg a period, negative ones, numpy floats and ints, tuples
    and lists; every filter's state equal bit for bit after each of 300 updates in a row."""
    rng = np.random.default_rng(47 + n_axes)
    t = _tracker(n_axes, rng)
    ref = _python(t)
    for trial in range(300):
        if trial % 50 == 7:  # a filter with no variance left, measured exactly: s = 0
            for x in (t, ref):
                x.rates[0].var_omega = 0.0
            std = [0.0] * n_axes
        else:
            std = (rng.choice([-1.0, 1.0], n_axes) * 10.0 ** rng.uniform(-6.0, 1.0, n_axes))
            std = std.tolist() if trial % 3 else tuple(np.float64(v) for v in std)
        rate = rng.normal(0.0, 0.3, n_axes).tolist()
        if trial % 5 == 0:
            rate = [int(round(v)) for v in rate]
        t.take_rate(rate, std)
        ref.take_rate(rate, std)
        _same(_state(t), _state(ref))
    assert t._native is not None and ref._native is None


@pytest.mark.parametrize("n_axes", [1, 2])
def test_coasted_bearing_matches_the_python_floats(n_axes):
    """coasted_bearing compiled against its Python floats: random moments and filters, a
    var_omega of 0, -0.0, negative (its std 0) and nan (the moments are lists of floats, as
    the compiled update writes them)."""
    rng = np.random.default_rng(53 + n_axes)
    for trial in range(200):
        t = _tracker(n_axes, rng)
        odd = [0.0, -0.0, -1e-3, math.nan, float(rng.uniform(0.0, 1.0))][trial % 5]
        t.rates[-1].var_omega = odd
        ref = _python(t)
        _same(t.coasted_bearing(), ref.coasted_bearing())
        assert all(type(v) is float for part in t.coasted_bearing() for v in part)
