"""The moving first-light fit's grid compiled (belief.c's ``moving_scores``, four points at
a time where the vector kernels run and in scalar code) against its numpy reference
(``supervisor._moving_scores_python``): the same x1 and scores to the bit, and so the same
fits, on random turns of one and two axes, lit and dark samples, quadrant differences,
angles at the table's nodes and beyond its end, and flat responses whose scores tie over
much of the grid; and the numpy path wherever the compiled one cannot stand in (a table's
look-up replaced, the kernels not built)."""

import math

import numpy as np
import pytest

from uwoc_mj.tracking import belief_native, supervisor
from uwoc_mj.tracking.supervisor import FitSample, ResponseTable, fit_moving_light

pytestmark = pytest.mark.skipif(belief_native.missing() is not None,
                                reason="the belief's kernels are not built")


def _lens(half_fov_deg=1.0, edge_deg=0.3):
    def g(theta):
        return float(np.clip((half_fov_deg + edge_deg - theta) / (2 * edge_deg), 0.0, 1.0))
    return g


def _gaussian(width_deg):
    return lambda theta: math.exp(-0.5 * (theta / width_deg) ** 2)


def _tanh(theta):
    return math.tanh(theta / 0.8)


def _turn(rng, n_axes, j_count, *, qpd=False, dark=0.3, flat=False):
    """A random turn: a scan circle, a gimbal that moved during it, V lit or dark."""
    radius = float(rng.uniform(0.2, 1.5))
    out = []
    gimbal = rng.uniform(-1.0, 1.0, size=2)
    for j in range(j_count):
        wj = 2 * math.pi * j / j_count
        psi = (radius * math.cos(wj), radius * math.sin(wj))
        gimbal = gimbal + rng.normal(0.0, 0.2, size=2) * (rng.random() < 0.3)
        lit = rng.random() >= dark
        v = float(rng.uniform(0.5, 40.0)) if lit and not flat else (10.0 if lit else 0.0)
        if lit and rng.random() < 0.1:
            v = -float(rng.uniform(0.0, 0.1))  # noise below zero
        q = None
        if qpd and rng.random() < 0.8:
            q = tuple(float(x) for x in rng.uniform(-1.0, 1.0, size=2))
        out.append(FitSample(v_d=v, psi_deg=psi[:n_axes],
                             gimbal_deg=tuple(float(x) for x in gimbal[:n_axes]), qpd=q,
                             variance=float(rng.choice([0.0, 1e-4, rng.uniform(0.01, 4.0)]))))
    if max(s.v_d for s in out) <= 0.0:
        out[-1] = FitSample(v_d=5.0, psi_deg=out[-1].psi_deg, gimbal_deg=out[-1].gimbal_deg,
                            qpd=out[-1].qpd, variance=out[-1].variance)
    return out


def _bits(x):
    return np.ascontiguousarray(x).view(np.int64)


def _grid_args(samples, n_axes, half_fov, span, step, resolution=None):
    inputs = supervisor._fit_inputs(samples, n_axes, half_fov, resolution)
    coarse = supervisor.MOVING_FIT_COARSE * step
    m = max(int(math.floor(span / coarse + 1e-9)), 0)
    rates = [coarse * np.arange(-m, m + 1, dtype=float)] * n_axes
    return inputs, rates


def _compare(native, samples, n_axes, table, qpd_table, *, half_fov=1.0, span=0.4,
             step=0.025, resolution=None, rates=None):
    """Both paths' (x1, score) on one grid, to the bit, with the vector kernels and without."""
    inputs, coarse = _grid_args(samples, n_axes, half_fov, span, step, resolution)
    rates = coarse if rates is None else rates
    want = supervisor._moving_scores_python(samples, inputs, rates, table, qpd_table, 1e-4)
    assert supervisor._compiled_grid(table, qpd_table) is not None
    for vector in (1, 0):
        native.vector(vector)
        got = supervisor._moving_scores(samples, inputs, rates, table, qpd_table, 1e-4)
        for g, w in zip(got, want, strict=True):
            assert g.shape == w.shape
            assert np.array_equal(_bits(g), _bits(w)), f"vector={vector}"
    native.vector(1)
    return want


def _fits_agree(native, monkeypatch, samples, n_axes, table, qpd_table, span=0.4, step=0.025,
                **kwargs):
    """fit_moving_light on both paths (vector and scalar C, numpy): equal results."""
    args = (samples, table, n_axes, 1.0, span, step, qpd_table)
    got = []
    for vector in (1, 0):
        native.vector(vector)
        got.append(fit_moving_light(*args, **kwargs))
    native.vector(1)
    with monkeypatch.context() as m:
        m.setattr(supervisor, "_MOVING_GRID", [None])
        want = fit_moving_light(*args, **kwargs)
    assert got[0] == want and got[1] == want
    return want


@pytest.mark.parametrize("n_axes", [1, 2])
@pytest.mark.parametrize("qpd", [False, True])
def test_the_compiled_grid_is_numpys_to_the_bit_on_random_turns(native, monkeypatch, n_axes,
                                                                 qpd):
    rng = np.random.default_rng(100 + 10 * n_axes + qpd)
    tables = [ResponseTable(_lens(), 20.0), ResponseTable(_gaussian(1.5), 6.0)]
    qpd_table = ResponseTable(_tanh, 20.0) if qpd else None
    for trial in range(8 if n_axes == 2 else 30):
        j_count = [2, 3, 5, 8, 9, 13][trial % 6]
        samples = _turn(rng, n_axes, j_count, qpd=qpd, dark=[0.0, 0.3, 0.7][trial % 3])
        table = tables[trial % 2]
        _compare(native, samples, n_axes, table, qpd_table,
                 resolution=0.05 if qpd and trial % 2 else None)
        # Rates of any count (runs whose last points end inside a vector) and sign.
        rates = [np.array(rng.uniform(-0.5, 0.5, size=int(rng.integers(1, 6))))
                 for _ in range(n_axes)]
        _compare(native, samples, n_axes, table, qpd_table, rates=rates)
        if trial % 4 == 0:
            _fits_agree(native, monkeypatch, samples, n_axes, table, qpd_table)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_angles_on_the_tables_nodes_and_beyond_its_end(native, n_axes):
    """A turn without a scan, the gimbal still: the detector's angles are the grid's own
    points, many of them a node of a table whose step divides the grid's (numpy's index
    found at the node itself, not guessed), and on a table shorter than the reach beyond its
    end (its last value)."""
    samples = [FitSample(v_d=[3.0, 0.0, 2.0, 1.0][j], psi_deg=(0.0,) * n_axes,
                         gimbal_deg=(0.0,) * n_axes, qpd=None, variance=1e-4)
               for j in range(4)]
    rates = [np.array([0.0, 1.0 / 12.0, -0.25])] * n_axes
    for table in (ResponseTable(_lens(), 5.0, points=241), ResponseTable(_lens(), 0.6, 13),
                  ResponseTable(_gaussian(0.5), 0.9, points=10)):
        _compare(native, samples, n_axes, table, None, rates=rates)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_angles_at_every_node_and_a_bit_either_side(native, n_axes):
    """The grid's points set to every node of the table and the doubles either side of it
    (sqrt(x^2) is |x| exactly): the node guessed from the spacing is one off at many of
    them, and must be moved to numpy's (on a jagged table the neighbour's line gives other
    bits there); the table's last node, and beyond it."""
    def jagged(theta):
        return abs(math.sin(1000.0 * theta)) * 1e3

    for table in (ResponseTable(_gaussian(1.5), 6.0), ResponseTable(_gaussian(0.7), 3.3, 57),
                  ResponseTable(jagged, 20.0), ResponseTable(jagged, 3.3, 57)):
        nodes = table.theta if n_axes == 1 else table.theta[::40]
        axis = np.concatenate([nodes, np.nextafter(nodes, -1.0), np.nextafter(nodes, 1e9),
                               [table.theta[-1] * 1.01]])
        j_count = 3
        inputs = (np.zeros((j_count, n_axes)), np.zeros((j_count, n_axes)),
                  np.array([2.0, 0.5, 1.0]), np.array([1e-2, 1.0, 0.3]), 0.1, axis)
        rates = [np.array([0.0])] * n_axes
        samples = [FitSample(v_d=1.0, psi_deg=(0.0,) * n_axes, gimbal_deg=(0.0,) * n_axes,
                             qpd=None, variance=1.0)] * j_count
        want = supervisor._moving_scores_python(samples, inputs, rates, table, None, 1e-4)
        for vector in (1, 0):
            native.vector(vector)
            got = supervisor._moving_scores(samples, inputs, rates, table, None, 1e-4)
            for g, w in zip(got, want, strict=True):
                assert np.array_equal(_bits(g), _bits(w)), f"vector={vector}"
        native.vector(1)


@pytest.mark.parametrize("n_axes", [1, 2])
def test_flat_responses_tie_and_the_same_points_are_chosen(native, monkeypatch, n_axes):
    """A response flat over the whole reach (and a lens with a wide flat top) leaves the
    scores equal over much of the grid: the band, its centre and the median x1 chosen from
    the same ties."""
    rng = np.random.default_rng(7 + n_axes)
    for response in (lambda t: 1.0, _lens(3.0, 0.1)):
        table = ResponseTable(response, 20.0)
        for _ in range(2):
            samples = _turn(rng, n_axes, 8, dark=0.0, flat=True)
            want = _compare(native, samples, n_axes, table, None, span=0.2, step=0.05)
            assert np.sum(want[1] == np.min(want[1])) > 1  # ties at the best score
            _fits_agree(native, monkeypatch, samples, n_axes, table, None, span=0.2, step=0.05)


def test_a_replaced_look_up_or_no_build_takes_numpy(monkeypatch):
    """The compiled grid stands in only for a ResponseTable's own look-up: a subclass that
    replaces ``__call__``, or an object given one, is called (numpy's path); so is every
    table where the kernels are not built."""
    calls = []

    class Recorded(ResponseTable):
        def __call__(self, theta_deg):
            calls.append(1)
            return super().__call__(theta_deg)

    rng = np.random.default_rng(3)
    samples = _turn(rng, 2, 8, dark=0.0)
    plain = ResponseTable(_lens(), 20.0)
    assert supervisor._compiled_grid(plain, None) is belief_native.functions()[24]
    recorded = Recorded(_lens(), 20.0)
    assert supervisor._compiled_grid(recorded, None) is None
    assert supervisor._compiled_grid(plain, recorded) is None
    fit = fit_moving_light(samples, recorded, 2, 1.0, 0.4, 0.025)
    assert calls and fit == fit_moving_light(samples, plain, 2, 1.0, 0.4, 0.025)
    patched = ResponseTable(_lens(), 20.0)
    patched.__call__ = lambda theta: calls.append(2)  # set on the object: as_defined says no
    assert supervisor._compiled_grid(patched, None) is None
    monkeypatch.setattr(supervisor, "_MOVING_GRID", [None])
    assert supervisor._compiled_grid(plain, None) is None


def test_the_kernel_refuses_buffers_of_the_wrong_size():
    grid = belief_native.functions()[24]
    sq = np.ones((2, 3, 4))
    v = w = np.ones(2)
    xp, fp = np.linspace(0.0, 5.0, 11), np.ones(11)
    x1, score = np.empty((3, 4)), np.empty((3, 4))
    grid(sq, None, 2, 3, 1, 4, v, w, w, xp, fp, 1.0, None, None, x1, score)
    assert np.all(x1 == 1.0) and np.all(score == 0.0)
    with pytest.raises(ValueError, match="buffer"):
        grid(sq, None, 2, 3, 1, 4, v, w, w, xp, fp, 1.0, None, None, x1, np.empty(3))
    with pytest.raises(ValueError, match="buffer"):
        grid(sq, sq, 2, 3, 3, 4, v, w, w, xp, fp, 1.0, None, None, x1, score)
    with pytest.raises(ValueError, match="table"):
        grid(sq, None, 2, 3, 1, 4, v, w, w, xp[:1], fp[:1], 1.0, None, None, x1, score)
