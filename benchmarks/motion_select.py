"""Which motion is this? Still, a trend, a random walk or a sway, told apart by how well each
predicts the newest of the bearings a tracker was sure of from the ones before them: a
diagnostic (tried in the supervisor on branch motion18 and not kept: docs/history/zoo.md, "Which
motion is this?").

The supervisor follows a sway's fitted path through a loss (``tracking/sway.py``) and
otherwise coasts the posterior's constant rate (``tracking/belief.py``), or follows the last
lit rate in the dark (``tracking/dark_follow.py``). A sinusoid of a long period fits most
curves, a random walk's among them, to well within an in-view radius (docs/zoo.md: the tune
half's 92, a walk fitted as a sway of 399 periods), so a fit's rms does not say which motion
made the bearings. What does is prediction, the thing a follow through a loss needs: the
last :data:`HOLDOUT_SHARE` of the bearings' span held out, each model fitted to the bearings
before the cut and scored by the rms of its prediction of the held-out ones (the axes
pooled, in in-view radii):

- **still**: the fitted bearings' mean;
- **trend**: a straight line through all of them (a constant rate);
- **walk**: a straight line through the newest :data:`WALK_WINDOW_SHARE` of them (the rate a
  walk has now; its rate wanders, so only the recent one predicts);
- **sway**: ``sway.fit_sway``'s sinusoid, where its period is inside the grid's ends.

The models are ranked by complexity (still, trend, walk, sway): the simplest that predicts
to :data:`FLOOR_RADII` of the radius is the motion; else, from the simplest up, a model is
taken over the one chosen so far where its error is under :data:`OCCAM` times that one's.
The confusion table on simulated bearings with known answers (``motion_confusion.py``) is
in docs/zoo.md; tests/test_motion_select.py holds it to bounds.

Numbers in, numbers out (the tracking room): degrees and control periods.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from uwoc_mj.tracking.sway import SWAY_MAX_PERIODS, SWAY_MIN_PERIODS, SWAY_PERIOD_STEP, fit_sway

STILL, TREND, WALK, SWAY = "still", "trend", "walk", "sway"
#: The models from the simplest (:func:`select_motion`'s tie-break).
MODELS = (STILL, TREND, WALK, SWAY)
#: The share of the bearings' span (the newest) held out to score the predictions.
HOLDOUT_SHARE = 0.25
#: The share of the bearings before the cut (the newest) the walk's line is fitted to.
WALK_WINDOW_SHARE = 0.25
#: A model is taken over a simpler one only where its held-out rms is below OCCAM times the
#: simpler one's.
OCCAM = 0.7
#: Held-out rms (in-view radii) at or under which a model predicts well enough: the simplest
#: such model is the motion.
FLOOR_RADII = 0.15
#: The fewest bearings before the cut and held out.
MIN_FIT_POINTS = 12
MIN_HELD_POINTS = 4


class MotionChoice(NamedTuple):
    """The motion chosen and each model's held-out rms (in-view radii; inf where it made no
    prediction)."""

    motion: str
    errors: dict[str, float]


def _line(k: np.ndarray, b: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The least-squares straight line per axis through (k, b), evaluated at ``at``."""
    k0 = float(k.mean())
    dk = k - k0
    mean = b.mean(axis=0)
    den = float((dk * dk).sum())
    slope = (dk @ (b - mean)) / den if den > 0.0 else np.zeros(b.shape[1])
    return mean + np.multiply.outer(at - k0, slope)


def prediction_errors(ks: Sequence[float], bearings: Sequence[Sequence[float]],
                      radius_deg: float) -> dict[str, float] | None:
    """Each model's rms prediction of the held-out bearings (in-view radii; module
    docstring); None where there are too few bearings either side of the cut."""
    k = np.asarray(ks, dtype=float)
    b = np.asarray(bearings, dtype=float)
    if b.ndim != 2 or len(k) != len(b) or len(k) < MIN_FIT_POINTS + MIN_HELD_POINTS:
        return None
    cut = k[-1] - HOLDOUT_SHARE * (k[-1] - k[0])
    fit = k <= cut
    n_fit = int(fit.sum())
    if n_fit < MIN_FIT_POINTS or len(k) - n_fit < MIN_HELD_POINTS:
        return None
    kf, bf, kh, bh = k[fit], b[fit], k[~fit], b[~fit]

    def rms(pred: np.ndarray) -> float:
        return math.sqrt(float(((pred - bh) ** 2).mean())) / radius_deg

    errors = {STILL: rms(np.broadcast_to(bf.mean(axis=0), bh.shape)),
              TREND: rms(_line(kf, bf, kh))}
    recent = kf >= kf[-1] - WALK_WINDOW_SHARE * (kf[-1] - kf[0])
    if int(recent.sum()) < 2:
        recent[-2:] = True
    errors[WALK] = rms(_line(kf[recent], bf[recent], kh))
    got = fit_sway(kf, bf)
    if got is None or not (SWAY_MIN_PERIODS * SWAY_PERIOD_STEP < got.period
                           < SWAY_MAX_PERIODS / SWAY_PERIOD_STEP):
        errors[SWAY] = math.inf
    else:
        errors[SWAY] = rms(np.array([got.bearing(j) for j in kh]))
    return errors


def choose(errors: dict[str, float]) -> str:
    """The simplest model that predicts to :data:`FLOOR_RADII`; else, from the simplest up,
    each model taken over the one chosen so far where its error is under :data:`OCCAM` times
    that one's."""
    for m in MODELS:
        if errors[m] <= FLOOR_RADII:
            return m
    chosen = MODELS[0]
    for m in MODELS[1:]:
        if errors[m] < OCCAM * errors[chosen]:
            chosen = m
    return chosen


def select_motion(ks: Sequence[float], bearings: Sequence[Sequence[float]],
                  radius_deg: float) -> MotionChoice | None:
    """The motion the bearings' held-out prediction supports (module docstring); None with
    too few bearings to tell."""
    errors = prediction_errors(ks, bearings, radius_deg)
    if errors is None:
        return None
    return MotionChoice(choose(errors), errors)
