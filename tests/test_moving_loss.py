"""The supervisor with a posterior on a fast sway (tracking/supervisor.py): lit samples the
posterior says cannot be lit take it as diverged (``Supervisor._contradicted_by_light``),
and light lost while its rate was fast is searched for where the coasted posterior puts the
transmitter (``Supervisor._moving_loss``), not held on the last sure bearing. Stand-in
trackers, so each rule is seen alone (the zoo cases it was chosen on: docs/zoo.md)."""

import math

import numpy as np
import pytest
from test_supervisor import _Follow, _StuckTracker

from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import COAST, FIT, MOVING_LOSS_FOVS, SEARCH, TRACK, Supervisor

HALF_FOV = 2.0
LIT, DARK = Reading(v_d=10.0), Reading(v_d=0.0)


def _lens(theta):
    return float(np.clip((HALF_FOV + 0.3 - theta) / 0.6, 0.0, 1.0))


class _Posterior(_StuckTracker):
    """A one-axis tracker with a posterior's answers set by the test: the estimate's error
    (x = [x1, phi, phidot, omega], 0), U_hold and U_move - U_hold of the gate
    (``view_hold``, ``view_gain``), the coasted bearing and rate with its std
    (``coasted_bearing``), whether it was sure of the view (``sure_in_view``), and a
    first-light fit that tries moving transmitters where ``fit_rate`` > 0."""

    def __init__(self, fit_rate=0.4):
        super().__init__(0.0)
        self.fit_rate_span_fovs = fit_rate
        self.view_hold, self.view_gain = 1.0, 0.0
        self.sure_in_view = False
        self.coasted = ([0.0], [0.0], [1.0])
        self.in_view = True

    def start_from(self, x1, phi_deg, phi_std_deg, **rate):
        self.x = np.array([x1, phi_deg[0], 0.0, 0.0])

    def supports_move(self, u, rate_now):
        return True

    def believes_in_view(self):
        return self.in_view

    def sure_periods(self):
        return math.inf

    def coasted_bearing(self):
        return self.coasted


class _Search:
    """Records where each search starts and its drift."""

    top_speed = 1.0

    def __init__(self):
        self.started = []

    def start_at(self, centre, drift, revisit=True, speed_deg=None):
        self.started.append((list(centre), list(drift)))

    def periods_to_cover(self, radius):
        return 100

    def u_command(self, j, rate_now):
        return np.zeros(1)

    def rate_command(self, j):
        return np.zeros(1)


def _supervisor(tracker, search=None, lost_periods=5):
    return Supervisor(tracker, [_Follow()], search, n_axes=1, half_fov_deg=HALF_FOV,
                      response=_lens, rate_limit_deg=27.5, search_after_periods=3,
                      fit_periods=4, fit_at_start=False, lost_periods=lost_periods)


def _period(sup, reading, signal):
    tick = sup.tick(reading, signal, [0.0], [0.0], [0.0], 1e-4)
    return sup.command(tick, [0.0])


@pytest.mark.parametrize("view", [(0.1, 0.0), (0.2, 0.2), (0.45, -0.3)])
def test_lit_samples_the_posterior_expects_out_of_view_either_way_start_a_fit(view):
    """U_hold and U_move both under a half while the samples are lit: after lost_periods of
    them in a row the posterior is taken as diverged and a first-light fit starts, the
    gimbal held (its estimate's error is 0, so the divergence check on it never fires)."""
    tracker = _Posterior()
    tracker.view_hold, tracker.view_gain = view
    sup = _supervisor(tracker)
    states = []
    for _ in range(5):
        _period(sup, LIT, True)
        states.append(sup.state)
    assert states == [TRACK] * 4 + [FIT]
    assert sup.divergences == 1 and sup.losses == 1


@pytest.mark.parametrize("view", [(0.5, 0.0), (0.1, 0.4), (1.0, 0.0)])
def test_a_posterior_that_keeps_half_its_view_either_way_is_not_contradicted(view):
    tracker = _Posterior()
    tracker.view_hold, tracker.view_gain = view
    sup = _supervisor(tracker)
    for _ in range(20):
        _period(sup, LIT, True)
    assert sup.state == TRACK and sup.divergences == 0


def test_the_contradiction_counts_lit_periods_in_a_row_only():
    """A lit period at which the posterior keeps its view starts the count again; a dark
    one (the posterior is not contradicted by it) leaves it."""
    tracker = _Posterior()
    sup = _supervisor(tracker)
    for held in (0.1, 0.1, 0.1, 0.1, 0.9, 0.1, 0.1, 0.1, 0.1):
        tracker.view_hold = held
        _period(sup, LIT, True)
    assert sup.state == TRACK
    _period(sup, DARK, False)
    assert sup.state in (TRACK, COAST) and sup.divergences == 0
    tracker.view_hold = 0.1
    _period(sup, LIT, True)
    assert sup.state == FIT and sup.divergences == 1


def test_a_bare_photodiodes_posterior_is_not_held_to_the_light():
    """Without a fit of moving transmitters (a bare photodiode's belief: its cosine lights the
    detector well past the in-view radius) the rule does not apply."""
    tracker = _Posterior(fit_rate=0.0)
    tracker.view_hold = 0.0
    sup = _supervisor(tracker)
    for _ in range(20):
        _period(sup, LIT, True)
    assert sup.state == TRACK and sup.divergences == 0


def _lose_light(sup, tracker, lit_rate, lit_std, periods=6):
    """Lit once with the posterior's rate at ``lit_rate`` +- ``lit_std``, then dark with the
    coasted posterior 1.5 deg off and moving at 0.6 deg a period, no longer in view."""
    tracker.coasted = ([0.0], [lit_rate], [lit_std])
    tracker.sure_in_view = True
    _period(sup, LIT, True)
    tracker.coasted = ([1.5], [0.6], [5.0])  # the coast's walk has widened the rate since
    tracker.in_view = False
    for _ in range(periods):
        _period(sup, DARK, False)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_light_lost_at_a_fast_rate_is_searched_for_where_the_posterior_carried_it(sign):
    """The rate at the last lit sample fast (at least MOVING_LOSS_FOVS half fields of view a
    period, two of its stds): no hold on the sure bearing; the search starts at the coasted
    posterior's offset, drifting at its rate (within the fit's rate span)."""
    tracker, search = _Posterior(), _Search()
    sup = _supervisor(tracker, search)
    fast = sign * MOVING_LOSS_FOVS * HALF_FOV
    _lose_light(sup, tracker, fast, abs(fast) / 2.0)
    assert sup.state == SEARCH and not sup.parked
    assert search.started == [([1.5], [0.6])]


def test_the_searchs_drift_is_capped_at_the_fits_rate_span():
    tracker, search = _Posterior(fit_rate=0.2), _Search()
    sup = _supervisor(tracker, search)
    tracker.coasted = ([0.0], [1.0], [0.1])
    tracker.sure_in_view = True
    _period(sup, LIT, True)
    tracker.coasted = ([1.5], [3.0], [5.0])
    tracker.in_view = False
    for _ in range(6):
        _period(sup, DARK, False)
    assert search.started == [([1.5], [pytest.approx(0.2 * HALF_FOV)])]


@pytest.mark.parametrize("rate, std", [(0.9 * MOVING_LOSS_FOVS * HALF_FOV, 0.01),
                                       (2.0 * MOVING_LOSS_FOVS * HALF_FOV, 0.6 * MOVING_LOSS_FOVS
                                        * 2.0 * HALF_FOV)])
def test_light_lost_at_a_slow_or_unsure_rate_is_held_on_the_sure_bearing(rate, std):
    """Slower than the bound, or within two stds of still: the loss is the beam's, and the
    gimbal turns back to the sure bearing and is parked there, as before."""
    tracker, search = _Posterior(), _Search()
    sup = _supervisor(tracker, search)
    _lose_light(sup, tracker, rate, std)
    assert sup.parked and sup.state == COAST and search.started == []
