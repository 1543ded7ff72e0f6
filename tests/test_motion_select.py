"""Which motion is this (``benchmarks/motion_select.py``, a diagnostic): each model's
held-out prediction against a hand calculation, the choice's margin, and the selector's
confusion table on simulated bearings whose motion is known (``benchmarks/motion_confusion.py``:
still, trend, walk, sway, each with noise; docs/history/zoo.md, "Which motion is this?")."""

import math

import numpy as np
import pytest
from test_sway import _sway


@pytest.fixture(scope="module")
def sel(load_benchmark):
    return load_benchmark("motion_select")


@pytest.fixture(scope="module")
def confusion(load_benchmark):
    return load_benchmark("motion_confusion")


def test_each_models_held_out_error_is_the_hand_calculation(sel):
    """Bearings 0..99 (one axis) b = 0.1 k for k < 50 and then 5 + 0.3 (k - 50): the cut at
    k = 99 - 0.25 99 = 74.25, so 75..99 held out; still predicts the mean of 0..74, the trend
    the least-squares line through them, the walk the line through 0.25 of the span before
    the cut (56.0..74, where b is exactly 5 + 0.3 (k - 50))."""
    k = np.arange(100.0)
    b = np.where(k < 50, 0.1 * k, 5.0 + 0.3 * (k - 50))[:, None]
    radius = 2.0
    got = sel.prediction_errors(k, b, radius)
    fit, held = k <= 99 - sel.HOLDOUT_SHARE * 99, k > 99 - sel.HOLDOUT_SHARE * 99
    assert held.sum() == 25
    mean = b[fit, 0].mean()
    assert got[sel.STILL] == pytest.approx(
        math.sqrt(np.mean((b[held, 0] - mean) ** 2)) / radius, rel=1e-12)
    slope, icpt = np.polyfit(k[fit], b[fit, 0], 1)
    assert got[sel.TREND] == pytest.approx(
        math.sqrt(np.mean((b[held, 0] - (icpt + slope * k[held])) ** 2)) / radius, rel=1e-9)
    assert got[sel.WALK] == pytest.approx(0.0, abs=1e-9)  # the recent line is the held-out's


def test_a_clean_sway_is_predicted_by_its_sinusoid_and_too_few_bearings_say_nothing(sel):
    """No noise: the sinusoid's held-out error is the period grid's (its refined step of
    0.2 %: a phase error of 2 pi 0.002 1.5 over the 4.1 deg swing, under 0.08 deg)."""
    k = np.arange(150.0)
    b = _sway(k, 100.0, [0.5], [4.0], [1.0])
    got = sel.prediction_errors(k, b, 1.0)
    assert got[sel.SWAY] < 0.08
    assert min(got[sel.STILL], got[sel.TREND], got[sel.WALK]) > 0.5
    assert sel.select_motion(k, b, 1.0).motion == sel.SWAY
    assert sel.select_motion(k[:15], b[:15], 1.0) is None


def test_the_simplest_model_within_the_margin_is_chosen(sel):
    still, trend, walk, sway = sel.STILL, sel.TREND, sel.WALK, sel.SWAY
    e = {still: 1.0, trend: 0.8, walk: 0.5, sway: 0.4}
    assert sel.choose(e) == walk  # the trend is not 0.7 of still; the walk is; the sway not
    assert sel.choose({**e, sway: 0.3}) == sway
    assert sel.choose({still: 0.14, trend: 0.01, walk: 0.01, sway: 0.0}) == still
    assert sel.choose({still: 1.0, trend: 1.0, walk: 1.0, sway: math.inf}) == still


def test_the_confusion_table_on_simulated_bearings(confusion):
    """100 draws a motion over 240 periods (a sway over 240 periods of its 60-300), noise
    0.05-0.2 R (the benchmark's draws, seed 0): measured 25 Dec 2026, still 100 still, trend
    100 trend, walk 4 called a sway (the false alarm), sway 98 a sway; the gates alone follow
    4 of the walks, 1 of them called a sway."""
    table, gates, both = confusion.confusion(100, 0, 240, None)
    assert table["still"]["still"] >= 98
    assert table["trend"]["trend"] >= 95
    assert table["walk"]["sway"] <= 6  # the false-alarm rate of "sway" on walks
    assert table["sway"]["sway"] >= 95
    assert both["walk"] <= 2 and both["walk"] <= gates["walk"]


def test_over_half_a_period_a_sway_is_told_from_a_walk_more_often_than_not(confusion):
    """Half a sway's period of bearings (the first period of a fast sway): measured 75 of 100
    called a sway, the rest a walk or a trend (a curve there), none still; walks over 240
    periods with the gates at half a period: 9 followed, 1 of them called a sway."""
    table, gates, both = confusion.confusion(100, 0, 240, 0.5, min_span=0.5)
    assert table["sway"]["sway"] >= 65 and table["sway"]["still"] == 0
    assert both["walk"] <= 2 < gates["walk"]
