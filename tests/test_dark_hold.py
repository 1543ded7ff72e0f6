"""The supervisor's search decision when the light goes dark with a tracker that keeps a
posterior (``supervisor.py``, "Lock and loss"): a dark spell as long as the light's absence
the run has seen is held through, a longer one is searched for, and light found with the
gimbal turned away from the last bearing teaches nothing."""

from __future__ import annotations

import math

from uwoc_mj.tracking.acquisition import SpiralSearch
from uwoc_mj.tracking.belief import BeliefTracker
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import ABSENCE_HOLD, COAST, SEARCH, Supervisor

HALF_FOV_DEG = 3.0
SEARCH_AFTER = 10
#: A scan cycle: the dark samples of the cycle a light was seen in are the tracker's.
FIT = 4


def _response(theta_deg: float) -> float:
    return math.exp(-0.5 * (theta_deg / 1.5) ** 2)


class _Still:
    """A controller that asks for nothing."""

    def command(self, x) -> float:
        return 0.0

    def reset(self) -> None:
        pass


def _supervisor() -> Supervisor:
    """One axis, the transmitter believed on the axis (std 0.2 deg, in-view radius 3.22 deg),
    the gimbal at 0 and still."""
    tracker = BeliefTracker(n_axes=1, half_fov_deg=HALF_FOV_DEG, response=_response,
                            scan_reach_deg=5.0, scan=False)
    tracker.start_from(1.0, (0.0,), 0.2)
    tracker._gaussian([0.0], [0.2], 0.0)
    search = SpiralSearch(n_axes=1, pitch_deg=4.5, speed_deg=3.0, slew_deg=10.0,
                          max_radius_deg=90.0)
    return Supervisor(tracker, [_Still()], search, n_axes=1, half_fov_deg=HALF_FOV_DEG,
                      response=_response, rate_limit_deg=27.5,
                      search_after_periods=SEARCH_AFTER, fit_periods=FIT, fit_at_start=False)


DARK = Reading(v_d=0.0, psi_deg=(0.0, 0.0), gimbal_rate_deg=(0.0, 0.0), extra_variance=1e-4)
LIT = Reading(v_d=1.0, psi_deg=(0.0, 0.0), gimbal_rate_deg=(0.0, 0.0), extra_variance=1e-4)


def _dark_spell(supervisor: Supervisor, periods: int, angle: float = 0.0) -> list[int]:
    return [supervisor.tick(DARK, False, [0.0], [0.0], [angle], 1e-4) and supervisor.state
            for _ in range(periods)]


def test_a_dark_spell_the_light_came_back_from_is_held_through_once_more():
    """A still transmitter seen on the axis: the light goes for 30 periods (past
    search_after_periods; the coasted posterior keeps it in view, so the gimbal holds) and
    comes back where the gimbal waited: an absence of 30 periods. Then the posterior takes
    the transmitter as moving out at 0.3 deg a period (a dimming light's samples can leave
    it so) and the light goes again: without the absence the search would start once the
    coasted posterior leaves the view (about 11 periods, the next test); with it the gimbal
    holds up to ABSENCE_HOLD times 30 periods and searches only after that."""
    supervisor = _supervisor()
    supervisor.tick(LIT, True, [0.0], [0.0], [0.0], 1e-4)  # seen with the gimbal at 0
    assert SEARCH not in _dark_spell(supervisor, 30)
    supervisor.tick(LIT, True, [0.0], [0.0], [0.0], 1e-4)
    supervisor.tracker.rates[0].omega = 0.3
    states = _dark_spell(supervisor, 60)
    assert states.index(SEARCH) == math.floor(ABSENCE_HOLD * 30)  # dark 46 periods > 45
    assert supervisor.absence_periods == 30


def test_without_an_absence_seen_a_transmitter_believed_gone_is_searched_for():
    """The same posterior moving out at 0.3 deg a period, no spell seen before: the search
    starts once the coasted posterior has left the view, as for a transmitter that really
    left (reacquisition stays as prompt)."""
    supervisor = _supervisor()
    supervisor.tracker.rates[0].omega = 0.3
    states = _dark_spell(supervisor, 40)
    first = states.index(SEARCH)
    assert SEARCH_AFTER <= first <= 14 and set(states[:first]) == {COAST}


def test_light_found_with_the_gimbal_turned_away_is_not_an_absence():
    """Light back with the gimbal more than a half field of view from where it last saw
    it (a search found the transmitter elsewhere): the bearing had moved, and the spell
    is not taken for the light's absence."""
    supervisor = _supervisor()
    supervisor.tick(LIT, True, [0.0], [0.0], [0.0], 1e-4)  # seen with the gimbal at 0
    _dark_spell(supervisor, 15)
    supervisor.tick(LIT, True, [0.0], [0.0], [1.5 * HALF_FOV_DEG], 1e-4)
    assert supervisor.absence_periods == 0
