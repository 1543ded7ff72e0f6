"""Which motion is this (``tracking/motion_select.py``): each model's held-out prediction
against a hand calculation, the selector's confusion table on simulated bearings whose
motion is known (``benchmarks/motion_confusion.py``: still, trend, walk, sway, each with
noise), the sway fit's ``accept`` and ``min_span`` hooks, and the supervisor's use of it: a
walk the sway fit's gates alone would follow is not followed, a sway seen over 0.7 of its
period is (docs/zoo.md, "Which motion is this?")."""

import math

import numpy as np
import pytest
from test_supervisor import _Follow
from test_sway import DARK, HALF_FOV, LIT, _history, _OnSway, _sway

from uwoc_mj.tracking import motion_select
from uwoc_mj.tracking.motion_select import (
    HOLDOUT_SHARE,
    STILL,
    SWAY,
    TREND,
    WALK,
    choose,
    prediction_errors,
    select_motion,
)
from uwoc_mj.tracking.supervisor import COAST, Supervisor
from uwoc_mj.tracking.supervisor import SWAY as SWAY_DRIVE


@pytest.fixture(scope="module")
def confusion(load_benchmark):
    return load_benchmark("motion_confusion")


def test_each_models_held_out_error_is_the_hand_calculation():
    """Bearings 0..99 (one axis) b = 0.1 k for k < 50 and then 5 + 0.3 (k - 50): the cut at
    k = 99 - 0.25 99 = 74.25, so 75..99 held out; still predicts the mean of 0..74, the trend
    the least-squares line through them, the walk the line through 0.25 of the span before
    the cut (56.0..74, where b is exactly 5 + 0.3 (k - 50))."""
    k = np.arange(100.0)
    b = np.where(k < 50, 0.1 * k, 5.0 + 0.3 * (k - 50))[:, None]
    radius = 2.0
    got = prediction_errors(k, b, radius)
    fit, held = k <= 99 - HOLDOUT_SHARE * 99, k > 99 - HOLDOUT_SHARE * 99
    assert held.sum() == 25
    mean = b[fit, 0].mean()
    assert got[STILL] == pytest.approx(
        math.sqrt(np.mean((b[held, 0] - mean) ** 2)) / radius, rel=1e-12)
    slope, icpt = np.polyfit(k[fit], b[fit, 0], 1)
    assert got[TREND] == pytest.approx(
        math.sqrt(np.mean((b[held, 0] - (icpt + slope * k[held])) ** 2)) / radius, rel=1e-9)
    assert got[WALK] == pytest.approx(0.0, abs=1e-9)  # the recent line is the held-out line


def test_a_clean_sway_is_predicted_by_its_sinusoid_and_too_few_bearings_say_nothing():
    """No noise: the sinusoid's held-out error is the period grid's (its refined step of
    0.2 %: a phase error of 2 pi 0.002 1.5 over the 4.1 deg swing, under 0.08 deg)."""
    k = np.arange(150.0)
    b = _sway(k, 100.0, [0.5], [4.0], [1.0])
    got = prediction_errors(k, b, 1.0)
    assert got[SWAY] < 0.08 and min(got[STILL], got[TREND], got[WALK]) > 0.5
    assert select_motion(k, b, 1.0).motion == SWAY
    assert select_motion(k[:15], b[:15], 1.0) is None


def test_the_simplest_model_within_the_margin_is_chosen():
    e = {STILL: 1.0, TREND: 0.8, WALK: 0.5, SWAY: 0.4}
    assert choose(e) == WALK  # the trend is not 0.7 of still; the walk is; the sway not of it
    assert choose({**e, SWAY: 0.3}) == SWAY
    assert choose({STILL: 0.14, TREND: 0.01, WALK: 0.01, SWAY: 0.0}) == STILL  # all good
    assert choose({STILL: 1.0, TREND: 1.0, WALK: 1.0, SWAY: math.inf}) == STILL


def test_the_confusion_table_on_simulated_bearings(confusion):
    """100 draws a motion over 240 periods (a sway over 240 periods of its 60-300), noise
    0.05-0.2 R (the benchmark's draws, seed 0): measured 25 Dec 2026 at this commit, still
    100 still, trend 100 trend, walk 4 called a sway (the false alarm), sway 98 a sway. The
    bounds below leave room for nothing but a change of the selector."""
    table, gates, both = confusion.confusion(100, 0, 240, None)
    assert table[STILL][STILL] >= 98
    assert table[TREND][TREND] >= 95
    assert table[WALK][SWAY] <= 6  # a stated false-alarm rate of "sway" on walks
    assert table[SWAY][SWAY] >= 95
    assert both[WALK] <= gates[WALK]  # the selector only removes follows


def test_over_half_a_period_a_sway_is_told_from_a_walk_more_often_than_not(confusion):
    """Half a sway's period of bearings (the first period of a fast sway): measured 75 of 100
    called a sway, the rest a walk or a trend (it is a curve there), none still; walks over
    240 periods at the half-period span: 4 called a sway, 1 followed with the gates."""
    table, gates, both = confusion.confusion(100, 0, 240, 0.5, min_span=0.5)
    assert table[SWAY][SWAY] >= 65 and table[SWAY][STILL] == 0
    assert both[WALK] <= 2


def test_the_sway_fits_accept_and_min_span_hooks():
    period = 110.0
    k = np.arange(0, int(0.6 * period))
    b = _sway(k, period, [0.0], [5.0], [0.0])
    h = _history(k, b)
    assert h.fit(1.5) is None  # under SWAY_MIN_SPAN
    assert h.fit(1.5, min_span=0.5) is not None
    assert h.fit(1.5, min_span=0.65) is None
    seen = []
    assert h.fit(1.5, accept=lambda ks, bs: seen.append(len(ks)) or False,
                 min_span=0.5) is None
    assert seen == [len(k)]


def _walk_the_gates_follow(confusion):
    """The first draw of the benchmark's walks (seed 0, 240 periods, in-view radius 1 deg)
    that the sway fit's gates follow and the selector does not call a sway."""
    rng = np.random.default_rng(0)
    for _ in range(400):
        k, b = confusion.simulate(WALK, rng, 240)
        if confusion.gates_follow(k, b) and select_motion(k, b, 1.0).motion != SWAY:
            return k, b[:, :1]
    raise AssertionError("no walk the gates follow")


def _coast_drives(path, lit):
    """The drives of the first 5 dark periods after ``lit`` periods lit with the gimbal on
    ``path`` (one axis, test_sway's stand-in tracker, in-view radius 1.5 deg)."""
    tracker = _OnSway()
    sup = Supervisor(tracker, [_Follow()], None, n_axes=1, half_fov_deg=HALF_FOV,
                     response=lambda t: float(np.clip((HALF_FOV + 0.3 - t) / 0.6, 0.0, 1.0)),
                     rate_limit_deg=27.5, search_after_periods=3, fit_periods=4,
                     fit_at_start=False)
    for k in range(lit):
        tracker.offset = 0.0
        sup.command(sup.tick(LIT, True, [0.0], [0.0], [path(k)], 1e-4), [0.0])
    drives = []
    for _ in range(5):
        tick = sup.tick(DARK, False, [0.0], [0.0], [path(lit - 1)], 1e-4)
        sup.command(tick, [0.0])
        assert sup.state == COAST
        drives.append(tick.drive)
    return drives


def test_a_walk_the_gates_alone_would_follow_is_not_followed(monkeypatch, confusion):
    k, b = _walk_the_gates_follow(confusion)
    scale = 1.5  # the stand-in's in-view radius against the draw's 1 deg
    path = lambda j: scale * float(b[int(j) - int(k[0]), 0])  # noqa: E731
    assert SWAY_DRIVE not in _coast_drives(path, len(k))
    monkeypatch.setattr(motion_select, "choose", lambda errors: SWAY)
    assert _coast_drives(path, len(k))[0] == SWAY_DRIVE  # the gates' own verdict: followed


def test_a_sway_over_seven_tenths_of_its_period_is_followed():
    """0.7 of a 100-period sway of 5 deg lit: under sway.SWAY_MIN_SPAN (0.75), followed on
    the selector's word (the supervisor's SWAY_SELECT_MIN_SPAN, 0.65)."""
    drives = _coast_drives(lambda j: 5.0 * math.sin(2.0 * math.pi * j / 100.0), 70)
    assert drives[0] == SWAY_DRIVE
