"""Beyond the quadrant detector's linear range (tracking/quadrant_recovery.py): the bounded
step towards a saturated difference's sign, the quadrant filter re-centred when the
difference is back in range, the search when the light has left, and the closed loop."""

import math

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.tracking.quadrant import QuadrantKF, linear_response
from uwoc_mj.tracking.quadrant_recovery import DELAY, GROWTH, LinearRange
from uwoc_mj.tracking.readings import Reading


def test_the_step_goes_towards_the_sign_grows_while_saturated_and_stops_in_range():
    edge, hf = 0.25, 2.9
    lr = LinearRange(2, edge, hf)
    views = [[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
    assert not lr.observe((0.5, -0.2), views)  # in range: nothing to do
    assert lr.command([0.1, -0.1], [0.0, 0.0]) == [0.1, -0.1]
    assert lr.observe((1.0, -0.3), views) and lr.signs == [1, 0]
    # q = +1: the error is positive, the gimbal turns negative by e_edge over the period
    # after the coming one (eq. 6: u = g - rate now), whatever the controllers asked; tilt
    # keeps the controllers' u. Where the rate in force already closes on the light by
    # e_edge, the controllers' u stands (it knows of that rate and may brake).
    assert lr.command([0.7, -0.1], [0.05, 0.0]) == pytest.approx([-edge - 0.05, -0.1])
    assert lr.command([-5.0, -0.1], [0.0, 0.0]) == pytest.approx([-edge, -0.1])
    assert lr.command([0.4, 0.0], [-edge, 0.0]) == pytest.approx([0.4, 0.0])
    steps = []
    for _ in range(16):
        lr.observe((1.0, -0.3), views)
        steps.append(-lr.command([0.0, 0.0], [0.0, 0.0])[0])
    assert steps[:DELAY] == pytest.approx([edge] * DELAY)
    assert steps[DELAY] == pytest.approx(edge * (1.0 + GROWTH))
    assert steps[-1] == pytest.approx(0.5 * hf)  # at most half a field of view a period
    assert all(b >= a for a, b in zip(steps, steps[1:], strict=False))
    assert lr.exit_offset_deg(0) == pytest.approx(hf) and lr.exit_offset_deg(1) is None
    lr.observe((-0.99, 0.0), views)  # across the range: the other side starts afresh
    assert lr.command([0.0, 0.0], [0.0, 0.0])[0] == pytest.approx(edge)
    assert not lr.observe((0.2, 0.0), views) and lr.exit_offset_deg(0) is None


def test_a_target_running_away_adds_its_last_rate_up_to_one_linear_range():
    """omega (view[3]) from the last sample in range: running away from the gimbal on the
    saturated side it adds to the step, at most e_edge; running towards it, nothing."""
    edge = 0.25
    lr = LinearRange(1, edge, 2.9)
    lr.observe((0.1,), [[1.0, 0.0, 0.0, -0.1]])  # the bearing falls 0.1 deg a period
    lr.observe((1.0,), [[1.0, 0.0, 0.0, 5.0]])  # beyond the range the view is not read
    assert lr.command([0.0], [0.0])[0] == pytest.approx(-(edge + 0.1))
    lr.observe((-1.0,), [[1.0, 0.0, 0.0, 5.0]])  # the other side: omega runs towards it
    assert lr.command([0.0], [0.0])[0] == pytest.approx(edge)
    lr.observe((0.1,), [[1.0, 0.0, 0.0, 3.0]])
    lr.observe((-1.0,), [[1.0, 0.0, 0.0, 0.0]])
    assert lr.command([0.0], [0.0])[0] == pytest.approx(2.0 * edge)  # capped at e_edge


def test_the_quadrant_filter_recentres_on_the_first_difference_back_in_range():
    """A linear QPD (slope 200 per rad): after a saturated sample the filter's angle sits
    where h is flat; the next sample in range puts it at h^-1(q) - psi = q / slope - psi
    (deg), with the variance of q through the slope, whatever the estimate was."""
    slope = 200.0
    h, dh = linear_response(slope)
    f = QuadrantKF(response=h, response_slope=dh, r_qpd=1e-4, n_axes=1, use_sum=False,
                   half_fov_deg=2.9)
    f.reset()
    f.start_from(5.0, [0.0], 0.1)
    for _ in range(3):
        f.step(Reading(v_d=5.0, qpd=(1.0,)), 0.0)
    f.z[f.i_phi[0]] = 9.0  # far beyond the range, as an estimate left there can be
    x = f.step(Reading(v_d=5.0, qpd=(0.5,), psi_deg=(0.1,)), 0.0)
    # The re-centred angle, then one update on the same sample: at it, no innovation.
    assert f.axis_view(x, 0)[1] == pytest.approx(math.degrees(0.5 / slope) - 0.1, abs=1e-6)
    std = math.sqrt(f.P[f.i_phi[0], f.i_phi[0]])
    assert std < math.degrees(math.sqrt(1e-4) / slope)  # q's std through the slope, updated


def test_light_lost_beyond_the_linear_range_is_searched_for_at_once_on_its_side():
    """A saturated difference, then no light: the search starts at the first dark period
    (not after search_after_periods of coasting), its centre half a field of view beyond the
    gimbal on the side the difference said, whatever the estimate says."""
    from test_supervisor import _StuckTracker

    from uwoc_mj.tracking.acquisition import SpiralSearch
    from uwoc_mj.tracking.supervisor import SEARCH, STEP, Supervisor

    class Rest:
        def command(self, view):
            return 0.0

        def reset(self):
            pass

    h, _ = linear_response(math.degrees(1.0) / 0.25)  # saturates at 0.25 deg
    search = SpiralSearch(n_axes=1, pitch_deg=4.0, speed_deg=1.0, slew_deg=1.0)
    sup = Supervisor(_StuckTracker(0.1), [Rest()], search, n_axes=1, half_fov_deg=2.9,
                     response=lambda t: 1.0 if t < 2.9 else 0.0, qpd_response=h,
                     rate_limit_deg=27.5, search_after_periods=20, fit_periods=2,
                     fit_at_start=False)
    assert sup.linear_range.edge_deg == pytest.approx(0.98 * 0.25, rel=0.02)
    tick = sup.tick(Reading(v_d=10.0, qpd=(-1.0, 0.0)), True, [0.0], [0.0], [0.0], 1e-4)
    assert tick.drive == STEP
    assert sup.command(tick, [0.0])[0] > 0.0  # q < 0: the light is on the positive side
    sup.tick(Reading(v_d=0.0), False, [0.0], [0.0], [0.3], 1e-4)
    assert sup.state == SEARCH
    assert search.centre[0] == pytest.approx(0.0 - 0.3 + 2.9)


@pytest.mark.parametrize(("kind", "amplitude_m", "period_s"),
                         [("quadrant", 0.4, 6.0), ("belief", 0.3, 5.0)])
def test_a_transmitter_swaying_beyond_the_linear_range_stays_in_view(kind, amplitude_m,
                                                                     period_s):
    """The shipped quadrant link with a faster sway: the line of sight moves 0.44 deg (0.4 m
    at 6 s) or 0.39 deg (0.3 m at 5 s) a period, beyond the 0.27 deg linear range (the design
    check warns), so the differences saturate much of the time. Measured over 20 s (seed 0):
    in view 7.5 % with the quadrant tracker, 65 % with the belief tracker, when a saturated
    difference was read on the linear law; with the step towards its sign, 100 % either."""
    r = uwoc_mj.simulate("quadrant", duration_s=20.0, overrides={
        "transmitter.drift.amplitude_m": [0.0, amplitude_m, 0.0],
        "transmitter.drift.period_s": period_s, "estimator.kind": kind})
    tr = r.trace
    q = np.abs(tr["qpd_pan"][np.isfinite(tr["qpd_pan"])])
    assert np.mean(q >= 0.98) > 0.3  # beyond the linear range much of the time
    assert r.metrics["in_view_fraction"] == 1.0
    assert r.metrics["lock_losses"] == 0


def _observed(lr: LinearRange, samples, one_call: bool) -> list:
    """The returns and the state after each sample, on the kernel or the reference."""
    lr.observe_in_one_call = one_call
    lr.reset()
    out = []
    for qpd, views in samples:
        got = lr.observe(qpd, views)
        out.append((got, list(lr.signs), list(lr._held), [x.hex() for x in lr._omega]))
    return out


@pytest.mark.parametrize("n_axes", [1, 2])
def test_the_kernels_observe_is_the_python_reference_bit_for_bit(n_axes):
    """``range_observe`` (kalman_module.c) against ``_observe_python`` on random samples:
    saturated on either side, in range, at the level itself, not finite, none; views as lists,
    arrays, short or None."""
    rng = np.random.default_rng(7 + n_axes)
    lr = LinearRange(n_axes, 0.25, 2.9)
    assert lr._native_observe.__name__ == "range_observe"
    samples = []
    for _ in range(4000):
        kind = rng.integers(6)
        if kind == 0:
            qpd = None
        else:
            q = rng.choice([-1.0, 1.0], size=2) * rng.choice(
                [rng.uniform(0.0, 1.2), lr.level, 1.0, math.nan, math.inf], size=2,
                p=[0.6, 0.1, 0.2, 0.05, 0.05])
            qpd = tuple(q.tolist()) if kind < 4 else (q if kind == 4 else list(q.tolist()))
        v = rng.normal(size=(2, 5))
        views = (None if rng.random() < 0.1 else
                 [v[a] if kind == 5 else v[a, : rng.integers(3, 6)].tolist()
                  for a in range(n_axes)])
        samples.append((qpd, views))
    assert _observed(lr, samples, True) == _observed(lr, samples, False)


def test_without_the_kernels_the_range_observes_in_python(monkeypatch):
    """A tracker of the user's own on a quadrant receiver needs no build: without the Kalman
    kernels the range takes its Python reference."""
    from uwoc_mj.tracking import kalman_native

    monkeypatch.setattr(kalman_native, "missing", lambda: "not built")
    lr = LinearRange(2, 0.25, 2.9)
    assert not lr.observe_in_one_call
    assert lr.observe((1.0, 0.1), [[1.0, 0.0, 0.0, 0.3]] * 2) and lr.signs == [1, 0]
    assert lr._omega == [0.0, 0.3]
