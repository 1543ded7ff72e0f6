"""A bare photodiode's belief keeps a dark sample until the next lit one of its scan cycle
(``BeliefTracker._defer_dark``, ``_take_darks``): a dark sample says where the transmitter is
not only among lit ones; a whole dark cycle (the supervisor coasts) is a blockage or a loss
and its darks are dropped. The compiled kernel and the numpy reference the same over it; a
lens takes its darks at once; and fresh14's s07 (a box across the line of sight,
benchmarks/unseen/) is held through where the gimbal slewed 41 deg on main (a1ce049)."""

import math
from pathlib import Path

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "unseen"


def _bare(theta_deg: float) -> float:
    return math.cos(math.radians(theta_deg)) if theta_deg <= 30.0 else 0.0


def _lens(theta_deg: float) -> float:
    return 0.5 * (1.0 - math.tanh((theta_deg - 2.5) / 0.3))


def _started(kernel: str = "c", std_deg: float = 9.0) -> BeliefTracker:
    t = BeliefTracker(n_axes=1, half_fov_deg=30.0, response=_bare, scan_reach_deg=20.0,
                      kernel=kernel)
    t.start_from(1.0, [0.0], std_deg)
    return t


def _lit(psi: float = 2.0, rate: float = 0.0) -> Reading:
    return Reading(v_d=math.cos(math.radians(psi)), psi_deg=(psi, 0.0),
                   extra_variance=1e-6, gimbal_rate_deg=(rate, 0.0))


def _dark(psi: float = -1.3, rate: float = 0.0) -> Reading:
    return Reading(v_d=0.0, psi_deg=(psi, 0.0), extra_variance=1e-6, dark=True,
                   gimbal_rate_deg=(rate, 0.0))


def _state(t: BeliefTracker) -> tuple:
    return (t.W.copy(), list(t.mean), list(t.var), t.confidence, t.process_scale,
            list(t.centre))


def test_a_dark_sample_is_kept_and_the_period_predicted_only():
    """Each dark period is what a coast makes of it (the same bits), the samples kept."""
    t, coasted = _started(), _started()
    for x in (t, coasted):
        x.step(_lit(), [0.0])
    for k in range(3):
        t.step(_dark(), [0.0])
        coasted._advance([0.0], (0.0, 0.0))
        coasted._moments()
        coasted._finish()
        for a, b in zip(_state(t), _state(coasted), strict=True):
            np.testing.assert_array_equal(a, b)
        assert len(t._darks) == k + 1


def test_a_whole_dark_cycle_coasted_drops_the_darks():
    """The supervisor coasts once a cycle has passed dark (a blockage or a loss): the darks
    kept are dropped, and the next lit sample is taken alone."""
    t, alone = _started(), _started()
    t.step(_lit(), [0.0])
    alone.step(_lit(), [0.0])
    for _ in range(3):
        t.step(_dark(), [0.0])
        alone.coast([0.0], (0.0, 0.0))
    t.coast([0.0], (0.0, 0.0))
    alone.coast([0.0], (0.0, 0.0))
    assert t._darks == []
    t.step(_lit(), [0.0])
    alone.step(_lit(), [0.0])
    for a, b in zip(_state(t), _state(alone), strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_darks_are_taken_at_the_lit_sample_on_the_direction_they_had():
    """Taken in their order before the lit sample, each on its detector direction G_k +
    psi_k moved by the grid's shift with the rate since: psi' = G_k + psi_k + drift - G."""
    t = _started()
    t.step(_lit(), [0.0])
    t.rates[0].omega = 0.3  # a moving bearing: the grid shifts 0.3 deg a period
    taken = []
    update = t._update_native

    def spy(reading, lit, predictive=False):
        taken.append((float(reading.psi_deg[0]), bool(reading.dark), lit, t.G[0]))
        return update(reading, lit, predictive)

    t._update_native = spy
    g0 = t.G[0]
    t.step(_dark(psi=5.0, rate=1.0), [0.0])   # G = g0 + 1, the dark at g0 + 1 + 5
    t.step(_dark(psi=-4.0, rate=2.0), [0.0])  # G = g0 + 3, the dark at g0 + 3 - 4
    assert taken == []
    omega = [t.rates[0].omega]
    t.step(_lit(psi=1.0, rate=0.5), [0.0])  # G = g0 + 3.5
    assert [d for _, d, _, _ in taken] == [True, True, False]
    assert all(not lit for _, _, lit, _ in taken[:2])
    assert all(g == pytest.approx(g0 + 3.5) for *_, g in taken)
    # the first dark: two periods' shift since (omega before each prediction), the second one
    first = (g0 + 1.0 + 5.0) + 0.3 + omega[0] - (g0 + 3.5)
    second = (g0 + 3.0 - 4.0) + omega[0] - (g0 + 3.5)
    assert taken[0][0] == pytest.approx(first, abs=1e-12)
    assert taken[1][0] == pytest.approx(second, abs=1e-12)
    assert taken[2][0] == 1.0
    assert t._darks == []


def test_a_run_of_dark_samples_leaves_a_wide_prior_wide():
    """Three dark samples with the detector near where the light was (a blockage): taken at
    once each multiplied in the outlier floor and the grid's tail beyond the 30 deg stop
    became the posterior, its std under a degree, confident; kept, the prior stays."""
    t = _started(std_deg=6.0)
    t.step(_lit(), [0.0])
    before, sure = math.sqrt(t.var[0]), t.confidence
    for _ in range(3):
        t.step(_dark(), [0.0])
    assert abs(t.mean[0]) < 1.0 and math.sqrt(t.var[0]) > 0.95 * before
    assert t.confidence <= sure
    at_once = _started(std_deg=6.0)
    at_once.defers_darks = False  # main's (a1ce049) rule: every dark taken as it comes
    at_once.step(_lit(), [0.0])
    for _ in range(3):
        at_once.step(_dark(), [0.0])
    assert math.sqrt(at_once.var[0]) < 0.3 * before  # the tail's sliver
    assert abs(at_once.mean[0]) > 25.0 and at_once.confidence == 1.0


def test_the_compiled_kernel_and_the_reference_agree_over_a_dark_run():
    c, ref = _started("c"), _started("numpy")
    for reading in (_lit(), _dark(rate=0.4), _dark(psi=20.0, rate=-0.2), _lit(psi=-3.0),
                    _dark(psi=19.0), _lit(psi=10.0, rate=0.1)):
        c.step(reading, [0.0])
        ref.step(reading, [0.0])
        np.testing.assert_allclose(c.W, ref.W, rtol=0.0, atol=1e-12 * float(np.max(ref.W)))
        assert c.mean[0] == pytest.approx(ref.mean[0], rel=1e-12, abs=1e-12)
        assert c.var[0] == pytest.approx(ref.var[0], rel=1e-12)
        assert len(c._darks) == len(ref._darks)


def test_a_lens_takes_its_dark_samples_at_once():
    """A lens's circle rides its edge: every turn crosses it, and a dark sample is taken as
    it comes."""
    t = BeliefTracker(n_axes=1, half_fov_deg=3.0, response=_lens, scan_reach_deg=5.0)
    t.start_from(1.0, [0.0], 0.5)
    assert not t.defers_darks
    before = t.W.copy()
    t.step(Reading(v_d=0.0, psi_deg=(1.0, 0.0), extra_variance=1e-6, dark=True,
                   gimbal_rate_deg=(0.0, 0.0)), [0.0])
    assert t._darks == [] and not np.array_equal(t.W, before)


def test_a_box_across_a_bare_photodiodes_line_of_sight_is_held_through():
    """fresh14's s07 with the belief: a box across the line of sight from 5.3 s. On main
    (a1ce049) three dark samples left the posterior at +30.03 deg, std 0.78 deg (c = 1) and
    the gimbal slewed 41.0 deg off in 0.4 s (in view 0.715 of the 20 s run, the still
    gimbal 1.000)."""
    result = uwoc_mj.simulate(str(CORPUS / "fresh14_s07_bubbles_obstacle.toml"),
                              overrides={"estimator.kind": "belief", "duration_s": 8.0})
    trace = result.trace
    assert int(np.sum(trace["clear_fraction"] == 0.0)) >= 5  # the box is across the sight
    assert float(np.max(np.abs(np.degrees(trace["phi_rad"])))) < 2.0
    assert float(np.mean(trace["pointing_loss_db"] < 10.0)) == 1.0
