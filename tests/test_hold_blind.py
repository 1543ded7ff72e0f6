"""A bare photodiode's belief held as a still gimbal (``estimator.hold_still``) reads its lit
samples as carrying no bearing (``tracking/belief.py``'s ``BeliefTracker._blind``): the
bearing's posterior is the motion model's prediction, bit for bit what a coast (predict only)
gives, the rates and the learnt process noise untouched (the sample's surprise not computed),
while the gain per node learns the level; a dark sample still moves the posterior (at the
next lit sample: ``BeliefTracker._defer_dark``), and off the hold a lit sample does. The rate
filters are put to their prior (rate 0) when the hold is made. Both kernels (the compiled one
and its numpy reference) alike, to test_belief_native.py's 1e-12."""

import copy
import math

import numpy as np
import pytest
from test_belief_native import RTOL

from uwoc_mj.tracking import belief
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading


def _bare(theta_deg: float) -> float:
    """A bare photodiode: cos theta inside its 30 deg field stop, dark beyond."""
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _held(kernel: str, n_axes: int = 2) -> BeliefTracker:
    """A bare belief 12 deg (and -7 deg) off, moving at 0.2 deg a period by its rate filters,
    held under a fading that swamps the turn (``tests/test_belief_scan_view.py``'s recipe)."""
    t = BeliefTracker(n_axes=n_axes, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      hold_still=True, kernel=kernel)
    t.start_from(1.0, [12.0, -7.0][:n_axes], 8.0, rate_deg=[0.2, -0.1][:n_axes],
                 rate_std_deg=0.05)
    t._d1_prior_weight = 0.0
    t._d1 *= 100.0
    t.white = 0.5 * t._d1
    assert all(f.omega != 0.0 for f in t.rates)
    for _ in range(belief.HOLD_LEVEL_PERIODS):
        t._g_next = [0.0] * n_axes
        t._take_level(1.0)
        t._hold_still()
    assert t.held_still
    return t


def _state(t: BeliefTracker) -> tuple:
    return (t.W.copy(), list(t.mean), list(t.var), list(t.centre),
            [(f.b, f.omega, f.var_b, f.cov, f.var_omega) for f in t.rates], t.process_scale)


def _same(a: tuple, b: tuple) -> bool:
    return (np.array_equal(a[0], b[0]) and a[1:] == b[1:])


@pytest.mark.parametrize("kernel", ["c", "numpy"])
def test_a_held_lit_sample_leaves_the_bearing_to_the_motion_models_prediction(kernel):
    t = _held(kernel)
    assert all(f.omega == 0.0 and f.cov == 0.0 for f in t.rates)  # the rate to its prior
    assert all(f.var_omega == t.rate_prior_deg ** 2 for f in t.rates)
    for f in t.rates:  # a rate the motion model carries the grid by
        f.omega = 0.15
    still = (0.0, 0.0)
    for level in (0.3, 1.4, 0.05, 1.0):  # fades and surges on the axis
        predicted = copy.deepcopy(t)
        predicted.coast([0.0, 0.0], still)
        gain_before = t.L.copy()
        t.step(Reading(v_d=level, psi_deg=still, extra_variance=1e-6), [0.0, 0.0])
        assert t.held_still
        assert _same(_state(t), _state(predicted))
        assert not np.array_equal(t.L, gain_before)  # the gain took the level
        assert math.isnan(t.nis)  # its surprise not computed: no process noise learnt
    # A dark sample says the transmitter may have left: it moves the posterior, at the next
    # lit sample of its cycle (kept until then, the period a coast's:
    # BeliefTracker._defer_dark), the lit one itself carrying no bearing.
    predicted = copy.deepcopy(t)
    predicted.coast([0.0, 0.0], still)
    t.step(Reading(v_d=0.0, psi_deg=still, dark=True), [0.0, 0.0])
    assert _same(_state(t), _state(predicted)) and len(t._darks) == 1
    lit = Reading(v_d=1.0, psi_deg=still, extra_variance=1e-6)
    predicted.step(lit, [0.0, 0.0])
    t.step(lit, [0.0, 0.0])
    assert t.held_still and predicted.held_still and t._darks == []
    assert not _same(_state(t), _state(predicted))


@pytest.mark.parametrize("kernel", ["c", "numpy"])
def test_off_the_hold_the_same_lit_sample_moves_the_posterior(kernel):
    t = _held(kernel)
    t.held_still = False
    predicted = copy.deepcopy(t)
    predicted.coast([0.0, 0.0], (0.0, 0.0))
    t.step(Reading(v_d=0.3, psi_deg=(0.0, 0.0), extra_variance=1e-6), [0.0, 0.0])
    assert not _same(_state(t), _state(predicted))
    assert math.isfinite(t.nis)


def _close(a: tuple, b: tuple) -> None:
    """Two states equal to test_belief_native.py's 1e-12 (the kernels' sums differ in the
    last bits)."""
    np.testing.assert_allclose(a[0], b[0], rtol=0.0, atol=RTOL * float(np.max(b[0])))
    for x, y in zip(a[1:4], b[1:4], strict=True):
        assert x == pytest.approx(y, rel=RTOL, abs=RTOL)
    for x, y in zip(a[4], b[4], strict=True):
        assert x == pytest.approx(y, rel=RTOL, abs=RTOL)
    assert a[5] == b[5]


def test_the_held_step_is_the_same_with_either_kernel():
    native, numpy_ = _held("c"), _held("numpy")
    _close(_state(native), _state(numpy_))
    rng = np.random.default_rng(5)
    for level in np.exp(rng.normal(0.0, 0.5, 40)):
        for t in (native, numpy_):
            t.step(Reading(v_d=float(level), psi_deg=(0.0, 0.0), extra_variance=1e-6),
                   [0.0, 0.0])
        assert native.held_still and numpy_.held_still
        _close(_state(native), _state(numpy_))
        np.testing.assert_allclose(native.L, numpy_.L, rtol=RTOL)
