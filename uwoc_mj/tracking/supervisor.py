"""Lock and loss: the pointing supervisor that acquires, fits, tracks, coasts and searches.

A tracker (``registry.py``) estimates the pointing error from its samples; on its own it cannot
tell that it has lost the transmitter, nor where to look for it. The supervisor wraps one
tracker, its controllers and the search (``acquisition.py``) and decides each control period
what drives the gimbal. Its states (the trace's ``lock_state``):

- ``FIT`` (3): the gimbal holds still while the scan stage runs through one cycle of its
  pattern (``fit_periods`` samples); then :func:`fit_first_light` finds the aligned signal x1
  and the pointing error that best explain the samples on the receiver's own response (the
  quadrant differences too, with a quadrant detector), and the tracker starts from them
  (``start_from``). This is how a run begins when the estimator's x0 is not given, and how
  tracking resumes after a search or a loss of lock: nothing is assumed of where the
  transmitter is but what the samples say. For a tracker that asks
  (``refits_unexplained_light``) a fit of a turn lit at every sample that no pointing on the
  response explains (:data:`FIT_MISFIT_P`) is refused: the gimbal held, the turn taken again.
  For a tracker that asks (``fit_rate_span_fovs``: the belief on a lens or a quadrant
  detector) the turn is also fitted with the transmitter moving at a constant rate
  (:func:`fit_moving_light`), and the tracker starts from that fit, at the last sample and
  with the rate, where it explains the turn better than a still transmitter beyond chance
  (:data:`MOVING_FIT_P`) and the rate is fast (:data:`MOVING_FIT_MIN_FOVS`): a fast sway
  crosses a narrow view within a turn.
- ``TRACK`` (0): the tracker steps on each sample with signal and the controllers drive the
  gimbal (a tracker with ``supports_move``, one that keeps a posterior, is asked first
  whether it supports their command; if not, the gimbal holds: ``gated`` counts those; one
  that also says its fading's ``level_variance`` has each move checked against the light the
  last turn of the scan measured, ``light_evidence.py``; one with no fading estimate of its
  own has the fading estimated here from its samples, ``turn_fading.py``, and the gimbal
  held where no turn of its scan could carry the bearing above it; a period so held is
  ``HELD`` (4) in the trace, and the next takes up ``TRACK`` or ``COAST`` again); it
  coasts (predicts only) through periods without signal, except that a tracker
  whose response covers the edge of the field of view (``uses_dark_samples``: the circular
  scan) takes a dark sample among the lit ones of the same scan cycle, since it says where
  the transmitter is not.
  With a quadrant detector, a sample whose difference is saturated on an axis (beyond the
  linear range) has the gimbal stepped towards its sign on that axis (``STEP``,
  ``quadrant_recovery.py``) until the difference is in range again; light lost after such a
  sample left on that side: the search starts at once, centred there.
- ``COAST`` (1): tracking without signal; after ``search_after_periods`` of it, ``SEARCH``
  (a tracker with ``believes_in_view``, one that keeps a posterior, holds on while its
  coasted posterior puts the transmitter in view more likely than not: light lost at every
  bearing alike is a fade, a blockage or a beam turned away, not a transmitter gone; and
  one whose posterior was ``sure_in_view`` at a lit sample within its ``sure_periods()``
  of the light's loss has the gimbal turned back to that bearing and parked there instead).
  A tracker that ``follows_in_dark`` (the belief on a quadrant detector) has light lost
  while tracking, its posterior sure of the transmitter in view at the last lit sample,
  followed instead (:data:`FOLLOW`, ``dark_follow.py``): the gimbal turns with the bearing
  its last lit posterior predicts, no gate, no search, for at most ``dark_follow.MAX_S``,
  then back to the last lit bearing, parked there until light returns.
- ``SEARCH`` (2): the search's pattern drives the gimbal (around the last known bearing,
  moving with its last rate; at the pattern's top speed for a tracker that
  ``searches_at_top_speed``), the scan stage at rest; the first sample with signal starts a
  ``FIT``. After a loss, a tracker with ``search_radius_deg`` (one that keeps a posterior)
  bounds it: the pattern runs until it has covered that radius, then the gimbal turns back to
  the last confident bearing (the search's centre) and holds there, ``parked`` (``COAST``),
  until light comes back and starts a ``FIT``: light lost at every bearing the posterior
  allows is the beam's (its gain), and a search that wanders on only carries the gimbal off
  the transmitter's bearing.

Loss of lock while the signal is there (the estimate has diverged): the filter's numbers are
no longer finite, or the estimate puts the
transmitter outside the detector's field of view although the detector sees it (|phi_hat +
psi| beyond ``divergence_margin`` half fields of view for ``lost_periods`` samples in a row;
from the first such sample the gimbal holds still, so the light stays on the detector while
the samples confirm or clear the suspicion), or the estimated rate of the pointing error
exceeds the gimbal's rate limit. (Large
innovations alone are not taken for a loss: a fading or dimming signal gives them to a filter
that is still on target.) Then the gimbal is stopped and a ``FIT`` starts
from the samples: an estimate that has run away never drives the gimbal into its stop. Every
loss of lock is counted (``losses``, and ``divergences`` for those detected from the
estimate).

Numbers in, numbers out (the tracking room): angles in degrees, rates in degrees per control
period, V_d in volts; the response functions come in the :class:`~uwoc_mj.tracking.registry.
TrackerContext`.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import NamedTuple

import numpy as np

from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.control import StateFeedback
from uwoc_mj.tracking.dark_follow import WalkHistory
from uwoc_mj.tracking.light_evidence import COMPILED, REFERENCE, LightEvidence
from uwoc_mj.tracking.paper_ekf import MAX_REJECTIONS
from uwoc_mj.tracking.quadrant_recovery import DELAY as RANGE_DELAY
from uwoc_mj.tracking.quadrant_recovery import GROWTH as RANGE_GROWTH
from uwoc_mj.tracking.quadrant_recovery import SATURATION_LEVEL, LinearRange
from uwoc_mj.tracking.registry import control_holds_still
from uwoc_mj.tracking.sway import SwayFit, SwayHistory
from uwoc_mj.tracking.turn_fading import TurnFading

TRACK, COAST, SEARCH, FIT, HELD = 0, 1, 2, 3, 4
#: The trace's code of a ``HELD`` period while the tracker holds the gimbal as a still gimbal
#: (its ``held_still``: the belief's ``estimator.hold_still``, every move refused); a code of
#: the trace only, the supervisor's state stays ``HELD`` (``sim/end.py`` writes it).
HELD_STILL = 5
#: The trace's ``lock_state`` names of those codes (summary, metrics, plots, overlay, recording).
LOCK_STATES = {TRACK: "tracking", COAST: "coasting", SEARCH: "searching", FIT: "fitting",
               HELD: "held", HELD_STILL: "held still"}
#: The fastest the search pattern follows the last bearing rate, in half fields of view per
#: control period.
SEARCH_DRIFT_FOVS = 0.1
#: A tracker that says how much of the view its posterior expects to keep either way
#: (``view_hold``, U_hold, and ``view_gain``, U_move - U_hold, of the move it was last asked
#: about, ``supports_move``) is contradicted by the light where a lit sample comes while the
#: posterior expects less than CONTRADICTED_VIEW of its scan in view whether the gimbal moves
#: or holds: the transmitter is where the detector is, the posterior says it is not. After
#: ``lost_periods`` such lit periods in a row the posterior is taken as diverged (a
#: first-light fit, :meth:`Supervisor._contradicted_by_light`).
CONTRADICTED_VIEW = 0.5
#: How long (s) without signal the controllers keep following the tracker's prediction (a
#: short blockage of a moving target); after it the gimbal holds until the search starts.
#: A time, not a count of periods: the prediction's error grows with the time coasted (its
#: rate's error times it), and at 5 Hz (controller.period_s 0.2) five periods followed
#: carried fresh19's s09 (a lens at 15 m, its beam swept off by a sway) 3.4 deg off a
#: first-light rate read wrong and the search, then parked, off the lens's view
#: (docs/history/zoo.md, "The belief at a slow control rate").
COAST_FOLLOW_S = 0.5


def coast_follow_periods(period_s: float) -> int:
    """The dark periods in :data:`COAST_FOLLOW_S` at a control period of ``period_s`` (s):
    whole periods, at least one (5 at 0.1 s, 2 at 0.2 s, 10 at 0.05 s)."""
    return max(1, math.floor(COAST_FOLLOW_S / float(period_s) + 1e-9))


#: ... as periods at the zoo's 0.1 s (the supervisor's default where no period is told).
COAST_FOLLOW_PERIODS = coast_follow_periods(0.1)
#: The chi-square band above the best score that the first-light fit averages over.
FIT_CHI2_BAND = 4.0
#: The relative change of the aligned signal over a fit's samples that the fit allows for
#: (a swaying Gaussian beam's x1 changes by several % per period).
FIT_SIGNAL_CHANGE = 0.05
#: The chance that a still transmitter's samples score past the first-light fit's refusal:
#: where the tracker asks for it (``refits_unexplained_light``), a fit of a turn lit at every
#: sample whose best score exceeds the chi-square's 1 - FIT_MISFIT_P quantile at its
#: degrees of freedom (samples less x1 and phi's axes, :func:`chi2_quantile`) is not acted
#: on: the turn is taken again with the gimbal held (:meth:`Supervisor._finish_fit`).
FIT_MISFIT_P = 1e-3
#: A tracker that asks for it (``fit_rate_span_fovs``, half fields of view per period: the
#: rates the fit tries either side of 0) has its first-light turn fitted also with the
#: transmitter moving (:func:`fit_moving_light`, its rates in steps of MOVING_FIT_STEP_FOVS
#: half fields of view per period, more than a share MOVING_FIT_LIT of the turn's samples
#: lit: a glimpse's few lit samples leave the rate to where on the circle they fell, zoo
#: seed 2032's 133 took 0.16 h a period from 4 of 8 with the truth at 0.03 and fell from
#: 0.942 to 0.782 in view), and starts from the
#: moving fit where its score is better than the still one's by more than the chi-square's
#: 1 - MOVING_FIT_P quantile at one degree per axis (the rate's: a still transmitter's
#: samples pass it once in 1 / MOVING_FIT_P fits) and its rate is fast
#: (:meth:`Supervisor._moving_fit_taken`).
MOVING_FIT_STEP_FOVS = 0.025
#: ... and only where the moving fit's rate is at least MOVING_FIT_MIN_FOVS half fields of
#: view a period on some axis: slower, the still fit's error (half a turn's motion, under
#: 0.45 half fields of view) is what the belief was tuned with, and the zoo's lens and
#: quadrant sways peaking under 0.14 are held (docs/zoo.md). Without the bound a slow
#: focused sway's loop (tests/test_belief.py, peak 0.095) fell from 0.755 to 0.693 in view
#: on rates of 0.09-0.1 taken, and the shipped quadrant link on a 0.3 m, 5 s sway
#: (tests/test_quadrant_recovery.py) from 1.0 to 0.965 on one of 0.100.
MOVING_FIT_MIN_FOVS = 0.125
#: A posterior's bearing rate at which light lost is taken as lost with the bearing (a
#: sway carrying the transmitter off) rather than by the beam: at least MOVING_LOSS_FOVS
#: half fields of view a period on some axis and MOVING_LOSS_SIGMAS of its own std
#: (:meth:`Supervisor._moving_loss`).
MOVING_LOSS_FOVS = MOVING_FIT_MIN_FOVS
MOVING_LOSS_SIGMAS = 2.0
#: The moving fit's first stage tries the rates in steps of this many MOVING_FIT_STEP_FOVS
#: (0.1 half fields of view per period), its second the fine steps around the best of them
#: (:func:`fit_moving_light`): on two axes 81 rate pairs and those the first stage leaves
#: (25 where it is sure of the rate), not the fine grid's 1089.
MOVING_FIT_COARSE = 4
MOVING_FIT_LIT = 0.5
MOVING_FIT_P = 1e-3
#: ... and by the F test's 1 - MOVING_FIT_F_P quantile, which does not take the samples'
#: spread as known (:meth:`Supervisor._moving_fit_taken`): under scintillation the still
#: fit's score is far above its chi-square and a rate passes that test by fitting the
#: fading's pattern (zoo seed 2032's 146, a still transmitter under turbulence, took a rate
#: of 0.27 h a period and fell from 0.995 to 0.472 in view, below the still gimbal's 1.0;
#: its F 2.0 against the 30.8 of this quantile at (2, 3); the sways whose moving fits
#: read them right give 43 and more, docs/zoo.md).
MOVING_FIT_F_P = 0.01
#: The turns of the scan a posterior gathers the light's evidence over, for the test of a
#: move made on its word against the fading (:meth:`Supervisor._bearing_above_fading`).
EVIDENCE_TURNS = 6.0
#: A tracker that says where its coasted posterior puts the transmitter (``coasted_bearing``)
#: and reads moving transmitters at first light (``fit_rate_span_fovs``) has the bearings of
#: its lit periods at a ``confidence`` of at least SWAY_CONFIDENCE kept (``sway.py``): light
#: lost where they make a sway (:meth:`SwayHistory.fit`) is coasted on the sway's fitted path,
#: the gimbal turned to where it puts the transmitter, for up to one of its periods
#: (:meth:`Supervisor._sway_follow`), and light found on it starts the posterior there, at
#: the path's rate (:meth:`Supervisor._start_on_sway`).
SWAY_CONFIDENCE = 0.5
#: While tracking, the sway is fitted again every SWAY_REFIT bearings kept, and where one fits
#: (and its last bearing is within SWAY_RECENT of its period) the tracker is told the path's
#: rate (``take_rate``) at SWAY_RATE_SIGMAS times w times the fit's rms (w = 2 pi / T: the
#: rate of a residual at the sway's own frequency) at each lit period: the periodic motion
#: model's word on the rate, which the posterior's constant-rate model does not have.
SWAY_REFIT = 16
SWAY_RECENT = 0.25
SWAY_RATE_SIGMAS = 1.0
#: What drives the gimbal in a period (:class:`Tick`): the controllers on the estimate, the
#: search's pattern, a re-centring slew, a hold, or the step towards a saturated quadrant
#: difference's sign (``quadrant_recovery.py``).
CONTROL, SEARCHING, SLEW, HOLD, STEP = "control", "search", "slew", "hold", "step"
#: ... or the dark follow of the last lit posterior's bearing (``dark_follow.py``).
FOLLOW = "follow"
#: The drive of a coast on a sway's fitted path (:meth:`Supervisor._sway_step`).
SWAY = "sway"


class Tick(NamedTuple):
    """What :meth:`Supervisor.tick` decided for one control period, handed to
    :meth:`Supervisor.command`: the estimate and what drives the gimbal (:data:`CONTROL`,
    :data:`SEARCHING`, :data:`SLEW` or :data:`HOLD`), and each axis's view of the estimate
    (``tracker.axis_view``'s numbers) where :meth:`Supervisor.tick` took them already."""

    x_hat: np.ndarray
    drive: str
    views: list | None = None


@dataclass(frozen=True)
class FitSample:
    """One sample of a first-light fit: V_d (V), the scan stage's angles and the gimbal's
    encoder angles (deg, per axis), the quadrant differences (or None), its noise (V^2)."""

    v_d: float
    psi_deg: tuple[float, ...]
    gimbal_deg: tuple[float, ...]
    qpd: tuple[float, float] | None
    variance: float


class ResponseTable:
    """A scalar response g(theta) (relative, 1 on axis) tabulated for vectorised use."""

    def __init__(self, response: Callable[[float], float], max_deg: float,
                 points: int = 2001) -> None:
        self.theta = np.linspace(0.0, max_deg, points)
        values = np.array([response(float(t)) for t in self.theta], dtype=float)
        # Where the response is undefined (a quadrant difference with nothing on the
        # detector) it keeps its last defined value.
        for i in range(1, values.size):
            if not np.isfinite(values[i]):
                values[i] = values[i - 1] if np.isfinite(values[i - 1]) else 0.0
        self.values = np.nan_to_num(values)
        self._nodes = (self.theta.tolist(), self.values.tolist())  # for at(), as floats
        # The compiled look-up, resolved (and imported) here once, not in a period's call.
        self._interp = _compiled_interp()

    def __call__(self, theta_deg: np.ndarray) -> np.ndarray:
        interp = self._interp
        if (interp is not None and type(theta_deg) is np.ndarray and theta_deg.ndim
                and theta_deg.dtype == np.float64 and theta_deg.flags.c_contiguous):
            out = np.empty(theta_deg.shape)  # np.interp's numbers, its search's work saved
            interp(theta_deg, self.theta, self.values, float(self.values[-1]), out)
            return out
        return np.interp(theta_deg, self.theta, self.values, right=self.values[-1])

    def at(self, theta_deg: float) -> float:
        """``float(self(theta_deg))`` for one float, in floats: numpy's ``interp`` for one
        point (its node j with x_j <= theta < x_j+1 by bisection, the first value below the
        table, the last at and beyond its end, the node's value on a node, else slope (theta -
        x_j) + y_j with the slope (y_j+1 - y_j) / (x_j+1 - x_j), from the other node where
        that is nan), without its array conversions of the table, every period."""
        xs, ys = self._nodes
        if theta_deg != theta_deg:
            return theta_deg
        j = bisect_right(xs, theta_deg) - 1
        if j < 0:
            return ys[0]
        if j >= len(xs) - 1 or xs[j] == theta_deg:
            return ys[j]
        slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
        g = slope * (theta_deg - xs[j]) + ys[j]
        if g != g:
            g = slope * (theta_deg - xs[j + 1]) + ys[j + 1]
            if g != g and ys[j] == ys[j + 1]:
                g = ys[j]
        return g


#: [belief.c's numpy.interp on a response table, or None where it is not built], once asked.
_INTERP: list = []


def _compiled_interp():
    """belief.c's ``table_interp`` (numpy.interp's bits: tests/test_supervisor.py), or None
    where the belief tracker's compiled arithmetic is not built (numpy's then)."""
    if not _INTERP:
        from uwoc_mj.tracking import belief_native

        _INTERP.append(None if belief_native.missing() else belief_native.functions()[22])
    return _INTERP[0]


#: Tables of pure responses, shared by every supervisor of the process (bounded).
_TABLES: dict = {}
_MAX_TABLES = 32


def shared_table(response: Callable[[float], float], key, build: Callable[[], ResponseTable]
                 ) -> ResponseTable:
    """``build()``, or the table already built for (``response``, ``key``) when the response
    says it is ``pure`` (an attribute: its values never change, as the constant optics'
    do not), so that a new episode of the same world does not tabulate it again. A shared
    table's arrays are read-only."""
    if not getattr(response, "pure", False):
        return build()
    table = _TABLES.get((response, key))
    if table is None:
        if len(_TABLES) >= _MAX_TABLES:
            _TABLES.clear()
        table = _TABLES[(response, key)] = build()
        table.theta.setflags(write=False)
        table.values.setflags(write=False)
    return table


@dataclass(frozen=True)
class FitResult:
    x1: float
    phi_deg: tuple[float, ...]  # the pointing error at the last sample, per axis
    phi_std_deg: float
    score: float = 0.0  # the best weighted residual: chi-square over the samples
    # A moving transmitter's fit (:func:`fit_moving_light`): its bearing rate per axis (deg
    # per sample, belief.py's sign) and that rate's spread; None for a still fit.
    rate_deg: tuple[float, ...] | None = None
    rate_std_deg: float = 0.0


def chi2_quantile(p: float, dof: int) -> float:
    """The chi-square's upper ``p`` quantile at ``dof`` degrees of freedom, x with P(X > x)
    = p, by Wilson and Hilferty's cube root (X / k)^(1/3) ~ N(1 - 2 / (9k), 2 / (9k)): for
    p = 1e-3 within 2 % of the exact quantile at k >= 3 and 1 % at k >= 6 (above it: the
    refusal a little rarer; tests/test_first_light_fading.py, against scipy.stats.chi2)."""
    k = max(int(dof), 1)
    z = NormalDist().inv_cdf(1.0 - p)
    c = 2.0 / (9.0 * k)
    return k * (1.0 - c + z * math.sqrt(c)) ** 3


_F_QUANTILES: dict = {}


def f_quantile(p: float, dfn: int, dfd: int) -> float:
    """The F distribution's upper ``p`` quantile at (``dfn``, ``dfd``) degrees of freedom,
    x with P(X > x) = p (``scipy.special.fdtri``), kept for each it is asked with."""
    key = (p, dfn, dfd)
    if key not in _F_QUANTILES:
        from scipy.special import fdtri
        _F_QUANTILES[key] = float(fdtri(dfn, dfd, 1.0 - p))
    return _F_QUANTILES[key]


def _median(values: np.ndarray) -> float:
    """``np.median(values)`` to the bit (the middle value, or the two middle values' sum
    over 2; NaN if any is NaN or there are none), without the ``numpy.ma`` import that
    ``np.median`` makes on its first call (about 25 ms, inside the period that first fits)."""
    ordered = np.sort(values)
    n = ordered.size
    if n == 0 or math.isnan(ordered[-1]):
        return math.nan
    h = n // 2
    return float(ordered[h] if n % 2 else (ordered[h - 1] + ordered[h]) / 2.0)


def fit_first_light(samples: Sequence[FitSample], response: ResponseTable, n_axes: int,
                    half_fov_deg: float, qpd_response: ResponseTable | None = None,
                    qpd_variance: float = 1e-4, resolution_deg: float | None = None
                    ) -> FitResult | None:
    """The aligned signal and the pointing error that best explain ``samples``.

    Model: the target is still over the samples; at sample j the pointing error is phi +
    (G_j - G_last) per axis (G the gimbal's encoder angle, phi the error at the last sample),
    the detector's off-axis angle theta_j = |phi_j + psi_j| and V_j = x1 g(theta_j) + noise.
    For each phi on a grid over the reachable field (the field of view around every sample),
    x1 is the least-squares value (>= 0); the score is the weighted residual. phi is the mean
    of the grid points whose score is within :data:`FIT_CHI2_BAND` of the best (about two
    standard deviations), and its spread the std of those points (a flat response leaves a
    region, not a point: the region's centre). None without any sample above zero signal."""
    if not samples or max(s.v_d for s in samples) <= 0.0:
        return None
    psi, g_rel, v, var, step, axis = _fit_inputs(samples, n_axes, half_fov_deg,
                                                 resolution_deg)
    # Per axis the angles phi_a + G_j + psi_j over the axis's own points (J, n): the grid's
    # P = n^n points take only those, so the squares and the quadrant's differences are
    # made per axis and spread onto the grid (the same numbers as over (P, J, n_axes)).
    # Arrays run over the points along their last axis (J, P): numpy's elementwise loops
    # then go over the points, not over the few samples.
    ang = [axis[None, :] + (g_rel + psi)[:, a, None] for a in range(n_axes)]
    squares = [x * x for x in ang]
    if n_axes == 2:
        squares = (squares[0][:, :, None] + squares[1][:, None, :]).reshape(v.size, -1)
    else:
        squares = squares[0]
    g = response(np.sqrt(squares))  # (J, P)
    w = 1.0 / var
    wv, w1 = (w * v)[:, None], w[:, None]
    x1 = np.maximum(_sample_sums(wv * g) / np.maximum(_sample_sums(w1 * g * g), 1e-300), 0.0)
    score = _sample_sums(w1 * (v[:, None] - x1[None, :] * g) ** 2)
    if qpd_response is not None:
        q = [qpd_response(np.abs(x)) * np.sign(x) for x in ang]  # (J, n) per axis
        n = axis.size
        # On two axes the score as the (n, n) grid it is: point p = (p // n, p % n).
        grid = score.reshape(n, n) if n_axes == 2 else score
        for j, s in enumerate(samples):
            if s.qpd is None or s.v_d <= 0.0:
                continue
            for a in range(n_axes):
                term = (s.qpd[a] - q[a][j]) ** 2 / qpd_variance  # per point of the axis
                if n_axes == 2:  # spread along the grid's other axis
                    term = term[:, None] if a == 0 else term[None, :]
                grid += term
    best = float(np.min(score))
    near = score <= best + FIT_CHI2_BAND
    chosen = _grid_points(axis, n_axes, np.flatnonzero(near))  # the grid's phi[near]
    centre = chosen.mean(axis=0)
    spread = float(np.sqrt(np.mean(_sample_sums(((chosen - centre) ** 2).T)) / n_axes))
    # x1 at the chosen centre (the region's points share about the same x1).
    x1_c = _median(x1[near])
    if not (np.all(np.isfinite(centre)) and math.isfinite(x1_c) and x1_c > 0.0):
        return None
    # tolist(), not a loop over the array: iterating an ndarray ends in an IndexError that
    # numpy formats and Python clears.
    return FitResult(x1=x1_c, phi_deg=tuple(centre.tolist()),
                     phi_std_deg=max(spread, step), score=best)


def _fit_inputs(samples: Sequence[FitSample], n_axes: int, half_fov_deg: float,
                resolution_deg: float | None) -> tuple:
    """The first-light fits' inputs (:func:`fit_first_light`, :func:`fit_moving_light`):
    each sample's scan angle psi and gimbal angle less the last sample's (J, n_axes), V and
    its variance (J,), and the grid of the pointing error per axis (its step, its points)."""
    psi = np.array([s.psi_deg[:n_axes] for s in samples], dtype=float)
    g_rel = np.array([s.gimbal_deg[:n_axes] for s in samples], dtype=float)
    g_rel -= g_rel[-1]
    v = np.array([s.v_d for s in samples], dtype=float)
    # Each sample's variance: its noise, and what the model leaves out, FIT_SIGNAL_CHANGE of
    # the signal (x1 itself changes over a cycle as the transmitter moves).
    var = np.array([max(s.variance, 1e-30) for s in samples], dtype=float) + (
        FIT_SIGNAL_CHANGE * np.max(v)) ** 2
    reach = half_fov_deg + float(np.max(np.abs(psi + g_rel)))
    step = max(half_fov_deg / 12.0, reach / 80.0)
    if resolution_deg is not None:  # a quadrant detector's linear range wants a finer grid
        step = max(min(step, resolution_deg), reach / 400.0)
    axis = np.arange(-reach, reach + 0.5 * step, step)
    return psi, g_rel, v, var, step, axis


def fit_moving_light(samples: Sequence[FitSample], response: ResponseTable, n_axes: int,
                     half_fov_deg: float, rate_span_deg: float, rate_step_deg: float,
                     qpd_response: ResponseTable | None = None, qpd_variance: float = 1e-4,
                     resolution_deg: float | None = None) -> FitResult | None:
    """:func:`fit_first_light` with the transmitter moving at a constant rate over the
    samples: at sample j the pointing error is p + (G_j - G_last) + omega (c - j) per axis,
    c = (J - 1) / 2 the samples' middle (where p and omega are least correlated), omega the
    bearing's rate (deg per sample, ``belief.py``'s sign: the bearing b_j = b_c + omega (j -
    c), phi = G - b), p on the grid of :func:`fit_first_light`'s pointing errors. The rates
    in two stages: from -``rate_span_deg`` to +``rate_span_deg`` in steps of
    :data:`MOVING_FIT_COARSE` times ``rate_step_deg`` (0 among them: the still fit's points
    are this grid's at omega = 0, so its best score is at most the still fit's), then per
    axis in steps of ``rate_step_deg`` over the first stage's rates within
    :data:`FIT_CHI2_BAND` of its best score and half a coarse step beyond (its best score at
    most the first stage's). The result's phi is the error at the last sample,
    p - omega (J - 1 - c), averaged as the still fit's over the second stage's points within
    :data:`FIT_CHI2_BAND` of its best score, ``rate_deg`` the rates' mean there
    (``rate_std_deg`` their spread, at least ``rate_step_deg``). A fast sway crosses a narrow
    view within a turn of the scan (docs/zoo.md): a still fit reads its mean bearing over
    the turn, behind the last sample by half a turn's motion, and no rate. None where
    :func:`fit_first_light` gives none."""
    if not samples or max(s.v_d for s in samples) <= 0.0:
        return None
    inputs = _fit_inputs(samples, n_axes, half_fov_deg, resolution_deg)
    step, axis = inputs[4], inputs[5]
    coarse = MOVING_FIT_COARSE * rate_step_deg
    m = max(int(math.floor(rate_span_deg / coarse + 1e-9)), 0)
    rates = [coarse * np.arange(-m, m + 1, dtype=float)] * n_axes
    x1, score = _moving_scores(samples, inputs, rates, response, qpd_response, qpd_variance)
    index = np.unravel_index(np.flatnonzero(score.ravel() <= float(np.min(score))
                                            + FIT_CHI2_BAND), score.shape)
    half = MOVING_FIT_COARSE // 2
    fine = []
    for a in range(n_axes):  # the coarse band's rates, and half a coarse step either side
        chosen = rates[a][index[2 * a]]
        lo = int(round(float(np.min(chosen)) / rate_step_deg)) - half
        hi = int(round(float(np.max(chosen)) / rate_step_deg)) + half
        fine.append(rate_step_deg * np.arange(lo, hi + 1, dtype=float))
    rates = fine
    x1, score = _moving_scores(samples, inputs, rates, response, qpd_response, qpd_variance)
    j_count = len(samples)
    centre = 0.5 * (j_count - 1)
    best = float(np.min(score))
    near = np.flatnonzero(score.ravel() <= best + FIT_CHI2_BAND)
    index = np.unravel_index(near, score.shape)
    omega = np.stack([rates[a][index[2 * a]] for a in range(n_axes)], axis=1)
    phi = np.stack([axis[index[2 * a + 1]] for a in range(n_axes)], axis=1) - \
        omega * (j_count - 1 - centre)
    phi_c, omega_c = phi.mean(axis=0), omega.mean(axis=0)
    spread = float(np.sqrt(np.mean(np.sum((phi - phi_c) ** 2, axis=1)) / n_axes))
    rate_spread = float(np.sqrt(np.mean(np.sum((omega - omega_c) ** 2, axis=1)) / n_axes))
    x1_c = _median(x1.ravel()[near])
    if not (np.all(np.isfinite(phi_c)) and math.isfinite(x1_c) and x1_c > 0.0):
        return None
    return FitResult(x1=x1_c, phi_deg=tuple(phi_c.tolist()), phi_std_deg=max(spread, step),
                     score=best, rate_deg=tuple(omega_c.tolist()),
                     rate_std_deg=max(rate_spread, rate_step_deg))


def _moving_scores(samples: Sequence[FitSample], inputs: tuple, rates: list[np.ndarray],
                   response: ResponseTable, qpd_response: ResponseTable | None,
                   qpd_variance: float) -> tuple[np.ndarray, np.ndarray]:
    """(x1, score) of :func:`fit_moving_light`'s model over each axis's ``rates`` and the
    grid's points: arrays of shape (R, N) on one axis, (R_pan, N, R_tilt, N) on two (rate,
    point per axis), x1 the least-squares aligned signal (>= 0) and the score the weighted
    residual (with a quadrant detector's differences, as :func:`fit_first_light`'s).
    belief.c's ``moving_scores`` over the grid (one pass per point, its sums in numpy's
    order: the same bits, tests/test_moving_fit_native.py) where the belief's kernels are
    built and both tables are :class:`ResponseTable`'s own (:func:`_compiled_grid`); else
    :func:`_moving_scores_python`, the reference."""
    grid = _compiled_grid(response, qpd_response)
    if grid is None:
        return _moving_scores_python(samples, inputs, rates, response, qpd_response,
                                     qpd_variance)
    ang, w, wv, qpd_terms = _moving_terms(samples, inputs, rates, qpd_response, qpd_variance)
    v, n_axes, j_count, n = inputs[2], len(rates), inputs[2].size, inputs[5].size
    shape = (rates[0].size, n) if n_axes == 1 else (rates[0].size, n, rates[1].size, n)
    x1, score = np.empty(shape), np.empty(shape)
    grid(ang[0] * ang[0], ang[1] * ang[1] if n_axes == 2 else None, j_count, rates[0].size,
         rates[-1].size, n, v, np.ascontiguousarray(w.ravel()), np.ascontiguousarray(
             wv.ravel()), response.theta, response.values, float(response.values[-1]),
         qpd_terms[0] if qpd_terms else None, qpd_terms[1] if len(qpd_terms) == 2 else None,
         x1, score)
    return x1, score


#: [belief.c's moving_scores, or None where the belief's kernels are not built], once asked.
_MOVING_GRID: list = []
_TABLE_CALL = {"__call__": ResponseTable.__call__}


def _compiled_grid(response, qpd_response):
    """belief.c's ``moving_scores`` where it can stand in for :func:`_moving_scores_python`:
    the belief's kernels built and each table a :class:`ResponseTable` looking values up
    with them (its ``__call__`` as defined, not replaced on its class or the object:
    :func:`as_defined`; float64 tables); else None."""
    if not _MOVING_GRID:
        from uwoc_mj.tracking import belief_native

        _MOVING_GRID.append(None if belief_native.missing() else belief_native.functions()[24])
    for table in (response, qpd_response):
        if table is None:
            continue
        if not (isinstance(table, ResponseTable) and as_defined(table, _TABLE_CALL)
                and getattr(table, "_interp", None) is not None):
            return None
        if not all(type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1
                   and x.flags.c_contiguous for x in (table.theta, table.values)):
            return None
        if table.theta.size < 2 or table.theta.size != table.values.size:
            return None
    return _MOVING_GRID[0]


def _moving_terms(samples: Sequence[FitSample], inputs: tuple, rates: list[np.ndarray],
                  qpd_response: ResponseTable | None, qpd_variance: float) -> tuple:
    """:func:`_moving_scores`'s pieces over (sample, rate, point): per axis the detector's
    angle off the transmitter (J, R, N), the weights 1 / var and w V (J, 1), and per axis a
    quadrant detector's terms of the score (R, N; none without one)."""
    psi, g_rel, v, var, _, axis = inputs
    n_axes, j_count = len(rates), v.size
    lag = 0.5 * (j_count - 1) - np.arange(j_count, dtype=float)  # c - j
    # Per axis the detector's angle off the transmitter (J, R, N): sample, rate, point.
    ang = [axis[None, None, :] + (g_rel + psi)[:, a, None, None]
           + rates[a][None, :, None] * lag[:, None, None] for a in range(n_axes)]
    w = (1.0 / var)[:, None]
    wv = w * v[:, None]
    qpd_terms = []
    if qpd_response is not None:
        for a in range(n_axes):
            q = qpd_response(np.ascontiguousarray(np.abs(ang[a]))) * np.sign(ang[a])
            term = np.zeros(ang[a].shape[1:])
            for j, s in enumerate(samples):
                if s.qpd is not None and s.v_d > 0.0:
                    term += (s.qpd[a] - q[j]) ** 2 / qpd_variance
            qpd_terms.append(term)
    return ang, w, wv, qpd_terms


def _moving_scores_python(samples: Sequence[FitSample], inputs: tuple,
                          rates: list[np.ndarray], response: ResponseTable,
                          qpd_response: ResponseTable | None,
                          qpd_variance: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_moving_scores` in numpy: the reference belief.c's ``moving_scores`` is held
    to bit for bit (tests/test_moving_fit_native.py), and what runs where that is not
    built or a table's look-up is not :class:`ResponseTable`'s own."""
    v, n = inputs[2], inputs[5].size
    n_axes, j_count = len(rates), v.size
    ang, w, wv, qpd_terms = _moving_terms(samples, inputs, rates, qpd_response, qpd_variance)

    def scored(squares: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g = response(np.sqrt(squares.reshape(j_count, -1)))  # (J, points)
        x1 = np.maximum(np.sum(wv * g, axis=0)
                        / np.maximum(np.sum(w * g * g, axis=0), 1e-300), 0.0)
        return x1, np.sum(w * (v[:, None] - x1[None, :] * g) ** 2, axis=0)

    if n_axes == 1:
        x1, score = scored(ang[0] * ang[0])
        shape = (rates[0].size, n)
        x1, score = x1.reshape(shape), score.reshape(shape)
        if qpd_terms:
            score = score + qpd_terms[0]
        return x1, score
    shape = (rates[0].size, n, rates[1].size, n)
    x1, score = np.empty(shape), np.empty(shape)
    tilt2 = ang[1] * ang[1]  # (J, R, N)
    for i in range(shape[0]):  # the pan's rate i: (J, N, R, N) at a time
        pan2 = ang[0][:, i, :] ** 2
        x1_i, score_i = scored(pan2[:, :, None, None] + tilt2[:, None, :, :])
        x1[i], score[i] = x1_i.reshape(shape[1:]), score_i.reshape(shape[1:])
        if qpd_terms:
            score[i] += qpd_terms[0][i][:, None, None] + qpd_terms[1][None, :, :]
    return x1, score


def _sample_sums(values: np.ndarray) -> np.ndarray:
    """The sums over the first axis of a (J, P) float array, to the bit as numpy's
    ``np.sum(M, axis=1)`` of M, its transpose in rows (P, J): for rows of fewer than 8
    entries numpy adds each row's entries in order onto 0.0 (its pairwise sum's short case),
    which adds along the points repeat without a reduction's set-up per point (the
    first-light fit's J is its samples: 2 for a quadrant detector); longer rows go to numpy
    on that contiguous transpose."""
    if values.shape[0] >= 8:
        return np.sum(np.ascontiguousarray(values.T), axis=1)
    out = np.zeros(values.shape[1])
    for j in range(values.shape[0]):  # by index: iterating an array ends in an IndexError
        out += values[j]
    return out


def _grid_points(axis: np.ndarray, n_axes: int, index: np.ndarray) -> np.ndarray:
    """Rows ``index`` of the fit's grid of pointing errors, (len(index), n_axes): the points
    of ``np.meshgrid(axis, ..., indexing="ij")`` raveled (point p = (axis[p // n], axis[p %
    n]) on two axes), without building the whole grid."""
    if n_axes == 1:
        return axis[index][:, None]
    n = axis.size
    return np.stack([axis[index // n], axis[index % n]], axis=1)


#: A :class:`Tick` made without its Python ``__new__`` (``_new_tick(Tick, (x, drive,
#: views))``: the same tuple), on the path every tracking period takes.
_new_tick = tuple.__new__


#: In view: the response at least this (a pointing loss under 10 dB, docs/zoo.md); the
#: belief's too (``belief.py``).
IN_VIEW_RESPONSE = 0.1
#: Offsets of the transmitter from the axis a turn's signal is tried at (:func:`_turn_signal`,
#: ``belief.py``'s ``turn_signal``), evenly spaced from 0 to where the scan leaves the view.
TURN_SIGNAL_OFFSETS = 65


def _turn_signal(pattern, table: ResponseTable, n_axes: int) -> float:
    """:meth:`Supervisor._own_turn_signal` for the turn's scan ``pattern`` (deg per tick, per
    axis) on the response ``table``."""
    psi = np.array(pattern, dtype=float).reshape(len(pattern), n_axes)
    a = float(np.max(np.abs(psi))) if psi.size else 0.0
    outside = table.theta[table.values < IN_VIEW_RESPONSE]
    in_view = float(outside[0]) if outside.size else float(table.theta[-1])
    if a <= 0.0 or in_view - a <= 0.0:
        return math.inf
    best = -1.0
    for r in np.linspace(0.0, in_view - a, TURN_SIGNAL_OFFSETS):
        theta = (np.abs(r + psi[:, 0]) if n_axes == 1
                 else np.hypot(r + psi[:, 0], psi[:, 1]))
        g = table(theta)
        if np.any(g < IN_VIEW_RESPONSE):
            continue
        turn = LightEvidence(n_axes, len(pattern), kernel=REFERENCE)
        for log_g, angles in zip(np.log(g).tolist(), psi.tolist(), strict=True):
            turn.sample(log_g, angles)
        fitted = turn.fit()
        if fitted is not None:
            best = max(best, sum(h * h for h in fitted[0]))
    return best if best >= 0.0 else math.inf


#: No scan_key() taken (:meth:`Supervisor._own_turn_signal`): equal to nothing a tracker says.
_NO_KEY = object()


def _finite(x) -> bool:
    """Whether every entry of the estimate ``x`` is finite: in floats for a flat array (this
    runs every period; ``np.all(np.isfinite(x))`` costs several microseconds)."""
    if type(x) is np.ndarray and x.ndim == 1:
        isfinite = math.isfinite
        for v in x.tolist():
            if not isfinite(v):
                return False
        return True
    return bool(np.all(np.isfinite(x)))


class Supervisor:
    """One tracker, its controllers and the search, through the states of the module."""

    def __init__(self, tracker, controllers: list, search, *, n_axes: int, half_fov_deg: float,
                 response: Callable[[float], float], rate_limit_deg: float,
                 search_after_periods: int, fit_periods: int, fit_at_start: bool,
                 qpd_response: Callable[[float], float] | None = None,
                 lost_periods: int = 5, divergence_margin: float = 1.5,
                 scan_reach_deg: float = 0.0,
                 coast_follow: int = COAST_FOLLOW_PERIODS) -> None:
        self.tracker, self.controllers, self.search = tracker, controllers, search
        self.n_axes, self.half_fov = n_axes, float(half_fov_deg)
        self.rate_limit = float(rate_limit_deg)
        self.search_after = max(1, int(search_after_periods))
        self.fit_periods = max(1, int(fit_periods))
        self.fit_at_start = bool(fit_at_start)
        self.lost_periods, self.margin = int(lost_periods), float(divergence_margin)
        # The dark periods the controllers follow the prediction (coast_follow_periods).
        self.coast_follow = max(1, int(coast_follow))
        self._uses_dark = bool(getattr(tracker, "uses_dark_samples", False))
        # Each axis's view as floats (``axis_floats(x, axis)``, the bearing filters'), and the
        # controllers that take floats (``reads_floats``, the shipped ones): else arrays.
        self._axis_floats = getattr(tracker, "axis_floats", None)
        self._controls = [(c.command, bool(getattr(c, "reads_floats", False)))
                          for c in controllers]
        self._float_commands = ([command for command, _ in self._controls]
                                if all(floats for _, floats in self._controls) else None)
        # A tracker that keeps a posterior says whether it supports the controllers' move
        # (``supports_move(u, rate_now)``); a move it does not support becomes a hold.
        self._supports_move = getattr(tracker, "supports_move", None)
        # And is told whether the move was made or refused (``move_decided(made)``): its probe is
        # worth its cost only while it can change what the gimbal does.
        self._move_decided = getattr(tracker, "move_decided", None)
        # And whether it still believes the transmitter in view through a loss of light
        # (``believes_in_view()``): the search waits until it does not.
        self._believes_in_view = getattr(tracker, "believes_in_view", None)
        # And whether its posterior was sure of the transmitter in view at the move it was
        # last asked about (``sure_in_view``), and for how many periods such a bearing stays
        # credible without light (``sure_periods()``): light lost within them is held
        # through on that bearing instead of searched for (:meth:`_hold_where_sure`). The
        # hold needs both: a kind with one of them runs without it.
        self._sure_periods = (getattr(tracker, "sure_periods", None)
                              if hasattr(tracker, "sure_in_view") else None)
        # And how far from the last bearing its coasted posterior puts the transmitter
        # (``search_radius_deg()``): a search after a loss covers that far, then the gimbal
        # returns to the last confident bearing and holds (is parked) until light returns.
        self._search_radius = getattr(tracker, "search_radius_deg", None)
        # And where its coasted posterior puts the transmitter, with its rate and the
        # rate's std (``coasted_bearing()``): light lost while the posterior reads a fast
        # rate (:data:`MOVING_LOSS_FOVS`, :data:`MOVING_LOSS_SIGMAS`) went with the
        # bearing, not the beam: no hold on the last sure bearing, and the search starts
        # where the posterior has carried the transmitter, moving at its rate.
        self._coasted = getattr(tracker, "coasted_bearing", None)
        # And the fading's variance of log V's change over a lag (``level_variance(lag)``):
        # then each move is checked against the light the last turn of the scan measured
        # (``light_evidence.py``): never against it, and without it only where the
        # posterior's expected in-view fraction gains ``view_margin`` (its ``view_gain`` of
        # the move just asked about); a move the view needs that the samples contradict
        # widens the posterior (``widen()``).
        self._level_variance = getattr(tracker, "level_variance", None)
        self._view_margin = float(getattr(tracker, "view_margin", math.inf))
        # And what a turn of its scan can say of the bearing against the fading
        # (``turn_snr()``): a move the view needs without the light's evidence is made only
        # where the samples could carry it above the fading (:data:`EVIDENCE_TURNS`).
        self._turn_snr = getattr(tracker, "turn_snr", None)
        # A tracker with neither (no fading estimate of its own: the paper's EKF,
        # target_motion, circular_scan) has the fading over a turn estimated here from its
        # samples (``turn_fading.py``) and the same test of a move against it
        # (:meth:`_own_fading_allows`).
        self._own_fading = self._level_variance is None and self._turn_snr is None
        # What its scan pattern is made from (``scan_key()``), where it says: the pattern of a
        # turn is asked of ``scan_deg`` again only when that changes.
        self._scan_key = getattr(tracker, "scan_key", None)
        # And the turn of a first-light fit, where it differs from its tracking scan
        # (``first_light_scan_deg(k, in_view)``, in_view: the transmitter in view of the
        # gimbal's axis): the fit's samples are taken on it.
        self._fit_scan = getattr(tracker, "first_light_scan_deg", None)
        # And whether a first-light fit whose samples its response cannot explain is refused
        # (``refits_unexplained_light``): the turn is taken again, the gimbal held
        # (:data:`FIT_MISFIT_P`, :meth:`_finish_fit`).
        self._refits = bool(getattr(tracker, "refits_unexplained_light", False))
        # And the rates its first-light fit tries for a moving transmitter
        # (``fit_rate_span_fovs``, :data:`MOVING_FIT_P`; 0: the still fit alone).
        self._fit_rate = float(getattr(tracker, "fit_rate_span_fovs", 0.0))
        if self._fit_rate <= 0.0:  # the fast-loss rule is for moving fits only: no rate
            self._coasted = None   # asked of the tracker at each lit period (_moving_loss)
        # The in-view radius a sway's fit is judged by (SWAY_CONFIDENCE, sway.py), where the
        # tracker keeps the bearings it is sure of (None: no sway followed).
        self._sway_radius = (float(getattr(tracker, "in_view_deg", self.half_fov))
                             if self._coasted is not None and hasattr(tracker, "confidence")
                             else None)
        self._take_rate = (getattr(tracker, "take_rate", None) if self._sway_radius is not None
                           else None)
        # And whether its searches run at the pattern's top speed (``searches_at_top_speed``:
        # a half field of view per period up to the gimbal's whole rate limit, where the
        # others' run at a quarter of it).
        self._top_speed = bool(getattr(tracker, "searches_at_top_speed", False))
        # And what it is told when the gimbal leaves the axis a still gimbal would keep
        # (``left_still_axis``: a search, a slew, a fit that found the light off the axis).
        self._left_still_axis = getattr(tracker, "left_still_axis", None)
        # And, where it ``follows_in_dark``, light lost while tracking, the bearing its last
        # lit posterior predicts (``dark_follow()``: a ``dark_follow.DarkFollow``), which
        # the gimbal follows until the light returns, no gate and no search (:data:`FOLLOW`,
        # ``dark_follow.py``).
        self._dark_follow = (getattr(tracker, "dark_follow", None)
                             if getattr(tracker, "follows_in_dark", False) else None)
        self._follow = None
        reach = 4.0 * self.half_fov + 2.0 * scan_reach_deg + 10.0
        self.table = shared_table(response, reach, lambda: ResponseTable(response, reach))
        self.qpd_table = None
        self.fit_resolution = None
        self.linear_range = None
        if qpd_response is not None:  # |qpd| against |error| (deg): odd, so tabulate one side
            self.qpd_table = shared_table(qpd_response, ("abs, deg", reach), lambda: ResponseTable(
                lambda t: abs(qpd_response(math.radians(t))), reach))
            table = self.qpd_table
            linear = table.theta[np.argmax(table.values >= SATURATION_LEVEL)]
            self.fit_resolution = max(float(linear), 1e-4) / 5.0
            if not control_holds_still(tracker, controllers):  # an open loop, a still gimbal
                self.linear_range = LinearRange(n_axes, max(float(linear), 1e-4),
                                                self.half_fov)
        self.begin()

    def begin(self) -> None:
        self.state = FIT if self.fit_at_start else TRACK
        self._follow = None
        self._samples: list[FitSample] = []
        self._dark = 0
        self._bad = 0
        self._search_j = 0
        self.losses = 0
        self.divergences = 0
        self.gated = 0
        self.contradicted = 0
        # Lit periods in a row at which the posterior expected the transmitter out of view
        # either way (:data:`CONTRADICTED_VIEW`).
        self._unexplained_lit = 0
        # First-light fits refused as unexplained (:meth:`_finish_fit`), and whether the turn
        # under way follows one (its first sample then taken on the in-view turn too).
        self.refits = 0
        self._refitting = False
        # Periods since the scan stage was last sent a pattern, and whether it ever was.
        self._unscanned, self._scanned = 0, False
        # The turn's sums compiled as the tracker's own arithmetic is (its ``kernel``).
        compiled = getattr(self.tracker, "kernel", COMPILED) == COMPILED
        kernel = COMPILED if compiled else REFERENCE
        self._light = (None if self._level_variance is None
                       else LightEvidence(self.n_axes, self.fit_periods, kernel=kernel))
        self._fading = self._fading_light = None
        if self._own_fading:
            self._fading = TurnFading(self.fit_periods)
            self._fading_light = LightEvidence(self.n_axes, self.fit_periods, kernel=kernel)
        # The turn sampled every period: the light's evidence, or the fading's (never both).
        self._turn = self._light if self._light is not None else self._fading_light
        self._own_signal = (None, math.inf)  # (the turn's scan pattern, its turn signal)
        self._own_key = _NO_KEY  # the tracker's scan_key() when _own_signal was taken
        # The tracker's period with this one's steady path in one call, where it has one
        # (:meth:`_compiled_plan`): ``compiled_period(self, reading, signal, applied_u,
        # gimbal_deg, variance, saturated, rate_now_deg, k_next, period_plan)`` -> None (not
        # its path: :meth:`tick`, :meth:`command` and :meth:`scan_deg` then, nothing
        # changed) or (the Tick of :meth:`tick`, :meth:`command`'s u, then
        # ``scan_deg(k_next)``; u and the scan None: command(tick, rate_now_deg) and
        # scan_deg(k_next) to call). None: those methods every period, the reference.
        self.compiled_period, self.period_plan = self._compiled_plan()
        # The plan's own step of the tracker, for tick (None: the tracker's step).
        self._own_step = (kalman_native.compiled_own_step()
                          if self.period_plan is not None and self.period_plan[-1] is not None
                          else None)
        self.acquired = not self.fit_at_start
        self._last_seen = None
        self._lit_rate = None  # (rate, its std) per axis at the last lit sample (_moving_loss)
        # The control periods ticked (this tick's index; counted only with a history), the
        # bearings the posterior was sure of (SWAY_CONFIDENCE), the sway followed through
        # this loss (None: none) and the period its follow started, and whether this loss
        # has been offered one (one fit a loss).
        self._k = -1
        self._sways = SwayHistory() if self._sway_radius is not None else None
        # The same sure bearings kept for the dark follow's walk (``dark_follow.py``'s
        # WalkHistory: its correlation time and step learnt from them at a loss).
        self._walks = (WalkHistory() if self._sways is not None
                       and self._dark_follow is not None else None)
        self._sway: SwayFit | None = None
        self._sway_from = 0
        self._sway_tried = False
        self._sway_target: list[float] = []
        # The sway fitted while tracking (refitted every SWAY_REFIT bearings kept) whose rate
        # the tracker takes (``take_rate``), and the bearings until the next fit.
        self._path: SwayFit | None = None
        self._path_due = SWAY_REFIT
        self._slew: list[np.ndarray] = []
        self._recentred = 0
        # TRACK and COAST periods since the last one with signal (this one's 0): one lit
        # within the last scan cycle (fit_periods) when below fit_periods.
        self._since_lit = math.inf
        # Where the posterior last said the transmitter surely in view (``sure_in_view``,
        # after a move it was asked about): the gimbal's encoder angles then and each axis's
        # view of the estimate (deg), and TRACK and COAST periods since.
        self._sure_at = None
        self._sure_since = math.inf
        self._gimbal_now = None
        self._search_end = None
        self._home = None
        self.parked = False
        # Whether a search ran since the last fit: a fit then starts from the search's glimpse
        # at the edge of the view (where a circle crosses the stop whatever its radius, and
        # the widest finds the side soonest), not in view of the axis.
        self._searched = False
        if self.linear_range is not None:
            self.linear_range.reset()

    def _compiled_plan(self) -> tuple:
        """(the tracker's compiled period, its plan: the objects it reads and updates, in
        ``period.c``'s order) where the tracker offers one
        (``compiled_period()``: the paper tracker's, ``period.c``, its filter's step
        compiled; the target-motion and circular-scan trackers', their own ``step`` called
        from it, ``kalman_native.steady_period``; the quadrant tracker's too) and this
        supervisor's steady period is the one it computes: one axis or two, a quadrant's
        linear range with its own methods (``LinearRange.observe`` and ``command``) or none,
        the fading estimated here (no posterior's own tests of a move), one state feedback
        per axis, the turn's sums and fading compiled; else (None, None)."""
        offer = getattr(self.tracker, "compiled_period", None)
        got = offer() if offer is not None else None
        light, fading = self._fading_light, self._fading
        controllers = self.controllers
        linear = self.linear_range
        if (got is None or self.n_axes not in (1, 2)
                or linear is not None and (type(linear) is not LinearRange
                                           or linear.n_axes != self.n_axes
                                           or not as_defined(linear, _RANGE_METHODS))
                or fading is None or self._turn is not light or self._light is not None
                or self._supports_move is not None or light._window is None
                or light._native is None or len(controllers) != self.n_axes
                or any(type(c) is not StateFeedback or not c.gain
                       or not as_defined(c, _FEEDBACK_METHODS) for c in controllers)
                or self._float_commands is None
                or not (as_defined(self, _SUPERVISOR_METHODS)
                        and as_defined(fading, _FADING_METHODS)
                        and as_defined(light, _LIGHT_METHODS)
                        and as_defined(self.table, _TABLE_METHODS))):
            return None, None
        function, tracker, ekf, kf, estimator, *own = got
        # The offer's tracker is this supervisor's own (not one that a wrapper, such as a
        # user's object delegating to a shipped tracker, passes the call on to); another
        # kind's step has its views as floats; the lock states are period.c's.
        if (tracker is not self.tracker or ekf is None and self._axis_floats is None
                or kalman_native.lock_states() != (TRACK, HELD)):
            return None, None
        # Another kind's step compiled too (the quadrant tracker's, period.c's
        # quadrant_own_step), where this supervisor's views are that tracker's own
        # axis_floats on its axes.
        own_step = own[0] if own else None
        if own_step is not None and (self._axis_floats != getattr(tracker, "axis_floats", None)
                                     or getattr(tracker, "n_axes", None) != self.n_axes):
            own_step = None
        xs, ys = self.table._nodes
        plan = (tracker, ekf, kf, estimator, fading, fading._kernel, light, light._window,
                light._native, xs, ys, controllers[0], Tick, CONTROL, HOLD, MAX_REJECTIONS,
                float(EVIDENCE_TURNS), controllers[1] if self.n_axes == 2 else None,
                math.hypot, linear, getattr(linear, "_native_observe", None), STEP,
                float(RANGE_GROWTH), int(RANGE_DELAY), own_step)
        return function, plan

    # ---- the tick ----------------------------------------------------------------------
    def tick(self, reading, signal: bool, applied_u: Sequence[float], encoder_rate,
             gimbal_deg: Sequence[float], variance: float, saturated: bool = False) -> Tick:
        """One control period's estimate, and what will drive the gimbal: a :class:`Tick`
        for :meth:`command`. ``reading`` is this period's sample (its V_d whatever the
        signal), ``signal`` whether it is usable, ``applied_u`` the u the gimbal got (eq. 6),
        ``encoder_rate`` the gimbal's rate over the period that ended, ``gimbal_deg`` its
        encoder angles now, ``variance`` V_d's noise variance (V^2), ``saturated`` whether the
        sample clipped (it says nothing then, light or dark)."""
        tracker = self.tracker
        if self._sways is not None:  # the periods counted only where a sway can be fitted:
            self._k += 1             # the compiled period (period.c) keeps no count
        if self.state == HELD:  # the last period's gated hold: the state it was held in
            self.state = self._held_from
        self._gimbal_now = gimbal_deg
        if self._turn is not None:
            self._sample_light(self._turn, reading, signal, variance, saturated)
        if self.parked and signal:  # the light is back where the gimbal waits: fit it
            self._start_fit()
        if self.state == TRACK or self.state == COAST:
            self._since_lit = 0 if signal else self._since_lit + 1
            self._sure_since += 1
            if not signal and self._uses_dark and not saturated and \
                    self._since_lit < self.fit_periods:
                # A dark sample among lit ones of the same scan cycle says where the
                # transmitter is not: a tracker whose response covers the field of view's
                # edge takes it (a whole dark cycle is a blockage or a loss: coast).
                self._dark += 1
                return Tick(tracker.step(reading._replace(dark=True), applied_u), CONTROL)
            if signal:
                self._follow = None
                if self._sway is not None:  # found again on the sway's path: start there
                    self._start_on_sway(gimbal_deg)
                # The tracker's own step compiled (its plan's, Supervisor._compiled_plan)
                # where the compiled period has one and left this period to these methods
                # (an agent's action drives the gimbal; a period off its path); else, and
                # always without the compiled period, the tracker's step and the views.
                stepped = (None if self._own_step is None or self.compiled_period is None
                           else self._own_step(self.period_plan, reading, applied_u))
                if stepped is None:
                    x = tracker.step(reading, applied_u)
                    views = self._views(x)
                else:
                    x, views = stepped
                if views is None:  # the filter broke down: start it afresh
                    tracker.reset()
                    self._lose(divergence=True)
                    return Tick(tracker.x, HOLD)
                self._dark = 0
                self.state = TRACK
                self._last_seen = (tuple(gimbal_deg[: self.n_axes]), x)
                if self._coasted is not None:  # the rate and its std at the last lit sample
                    coasted = self._coasted()
                    self._lit_rate = coasted[1:]
                    if self._sways is not None:
                        self._keep_bearing(coasted[0], gimbal_deg)
                if self.linear_range is not None and self.linear_range.observe(reading.qpd,
                                                                               views):
                    self._bad = 0  # the differences' sign says where the light is
                    return Tick(x, STEP, views)
                if self._fading is not None:
                    self._fading.update(self._residual(reading, views))
                if self._diverged(views, reading):
                    self._lose(divergence=True)
                    return Tick(x, HOLD)
                if self._bad:
                    # Suspect: the estimate is outside the view that sees the light. The
                    # gimbal holds while the next samples confirm or clear it; following the
                    # estimate would turn the light off the detector in a period or two and
                    # leave the divergence to be taken for a loss of signal.
                    return Tick(x, HOLD)
                return _new_tick(Tick, (x, CONTROL, views))  # Tick(x, CONTROL, views)
            if self._dark_follow is not None and not saturated and (
                    self._follow is not None or self.state == TRACK and self.acquired
                    and not self.parked and self._sure_since <= self._since_lit) and not (
                    self._follow is None and self._sways is not None and self._sway_fitted()):
                # Light lost while the posterior was sure of the transmitter in view at the
                # last lit sample (the beam's cone passed, not the view's edge): followed,
                # unless a sway fits the bearings (its path is followed: _sway_follow).
                return self._follow_tick(applied_u, encoder_rate)
            x = tracker.coast(applied_u, encoder_rate)
            self._dark += 1
            self.state = COAST
            if self._sways is not None and self._sway_follow(gimbal_deg):
                return Tick(x, SWAY)
            if self.parked:  # back to the last bearing, then held there
                return Tick(x, SLEW if self._slew else HOLD)
            left = self.linear_range is not None and self.linear_range.saturated
            if (left or self._dark >= self.search_after) and not (
                    self._believes_in_view is not None and self._believes_in_view()):
                if self._sure_periods is not None and \
                        self._sure_since - self._since_lit <= self._sure_periods() and \
                        self._moving_loss() is None:
                    self._hold_where_sure(gimbal_deg)
                    return Tick(x, SLEW if self._slew else HOLD)
                self._lose(divergence=False)
                if self.search is not None:
                    self._start_search(gimbal_deg)
                return Tick(x, SEARCHING)
            if self._dark > self.coast_follow:
                return Tick(x, HOLD)  # a prediction is worth following only briefly
            return Tick(x, CONTROL)
        x = tracker.coast(applied_u, encoder_rate)
        if self.state == SEARCH:
            if not signal:
                if self._search_end is not None and self._search_j >= self._search_end:
                    self._park(gimbal_deg)
                    return Tick(x, SLEW if self._slew else HOLD)
                return Tick(x, SEARCHING)
            self._start_fit()
        # FIT: first any re-centring slew, then gather this period's sample with the gimbal
        # held still (a clipped one is skipped).
        if self._slew:
            return Tick(x, SLEW)
        if saturated:
            return Tick(x, HOLD)
        self._samples.append(FitSample(
            v_d=float(reading.v_d) if signal else 0.0, psi_deg=tuple(reading.psi_deg),
            gimbal_deg=tuple(gimbal_deg), qpd=reading.qpd if signal else None,
            variance=variance))
        if len(self._samples) >= self.fit_periods and self._finish_fit():
            return Tick(tracker.x, CONTROL)
        return Tick(x, SEARCHING if self.state == SEARCH else HOLD)

    def _follow_tick(self, applied_u, encoder_rate) -> Tick:
        """A dark period followed (``dark_follow.py``): started from the tracker's last lit
        posterior at the light's loss, stepped on; the tracker coasts, the state COAST."""
        if self._follow is None:
            # (The sure bearings kept, where there are: a tracker's ``dark_follow`` without
            # them is asked as before.)
            walks = self._walks
            self._follow = self._dark_follow(walks) if walks is not None else self._dark_follow()
        x = self.tracker.coast(applied_u, encoder_rate)
        follow = self._follow
        follow.step()
        self.state = COAST
        self._dark += 1
        if follow.done:  # back to the last lit bearing, parked there until light returns
            if self.acquired:
                self.losses += 1
            self._plan_slew(follow.back_deg())
            self._follow, self._dark, self.parked = None, 0, True
            return Tick(x, SLEW if self._slew else HOLD)
        return Tick(x, FOLLOW)

    def command(self, tick: Tick, rate_now_deg: Sequence[float]) -> list[float]:
        """u per axis for ``tick`` (this period's, from :meth:`tick`): the controllers on its
        estimate, the search, a re-centring slew or a hold; ``rate_now_deg`` is the rate in
        force over the coming period (deg per period)."""
        drive = tick.drive
        if drive == CONTROL:
            views = tick.views
            if views is None:
                x_hat, axis_view = tick.x_hat, self.tracker.axis_view
                views = [axis_view(x_hat, a) for a in range(len(self._controls))]
            commands = self._float_commands
            if commands is not None and len(views) == len(commands) <= 2:  # written out
                u = [float(commands[0](views[0]))]
                if len(commands) == 2:
                    u.append(float(commands[1](views[1])))
            else:
                u = [float(command(view if floats or type(view) is np.ndarray
                                   else np.array(view)))
                     for (command, floats), view in zip(self._controls, views, strict=True)]
            if self._supports_move is not None:
                supported = self._supports_move(u, rate_now_deg)
                if self._since_lit == 0 and self._contradicted_by_light():
                    if self._move_decided is not None:  # refused: the posterior is not held
                        self._move_decided(False)
                    return self._hold(rate_now_deg)
                if self._since_lit == 0 and self._sure_periods is not None and \
                        self.tracker.sure_in_view:  # the gimbal's angles and the views
                    self._sure_at, self._sure_since = (list(self._gimbal_now), views), 0
                if not supported:
                    return self._gated_hold(rate_now_deg)
            if self._light is not None and not self._light_allows(u, rate_now_deg):
                return self._gated_hold(rate_now_deg)
            if self._fading is not None and not self._own_fading_allows(u, rate_now_deg):
                return self._gated_hold(rate_now_deg)
            if self._move_decided is not None:
                self._move_decided(True)
            return u
        if drive == STEP:  # the controllers on the axes in range, the step on the others
            views = tick.views
            u = [float(command(view if floats or type(view) is np.ndarray else np.array(view)))
                 for (command, floats), view in zip(self._controls, views, strict=True)]
            for a, s in enumerate(self.linear_range.signs):
                if s:
                    self.controllers[a].reset()
            return self.linear_range.command(u, rate_now_deg)
        if drive == SEARCHING:
            return self._search_or_hold(rate_now_deg)
        if drive == SLEW:
            return self._slew_step(rate_now_deg)
        if drive == FOLLOW:
            self._reset_controllers()
            return self._follow.command(rate_now_deg)
        if drive == SWAY:
            return self._sway_step(rate_now_deg)
        return self._hold(rate_now_deg)

    # ---- the light's own evidence for a move (light_evidence.py) ------------------------
    def _sample_light(self, light: LightEvidence, reading, signal: bool, variance: float,
                      saturated: bool) -> None:
        """This period's sample into the last turn ``light`` (a dark one at twice the detector's
        noise; a clipped one, and one with the scan stage sent no pattern, a search's or a
        tracker's without a scan, start the turn afresh)."""
        idle = self._unscanned >= (self.fit_periods if self._scanned else 1)
        if self.state == SEARCH or saturated or idle:
            light.clear()
            return
        variance = float(variance)  # max(variance, 0.0) and max(v_d, dark) as conditionals
        dark = 2.0 * math.sqrt(0.0 if 0.0 > variance else variance)
        level = dark
        if signal:
            v_d = float(reading.v_d)
            level = dark if dark > v_d else v_d
        light.sample(math.log(level) if level > 0.0 else -math.inf,
                     reading.psi_deg)

    def _light_allows(self, u, rate_now_deg) -> bool:
        """Whether the controllers' ``u`` may be sent. A move (the rate after the coming
        period, r + u, not zero) is made towards light the last turn measured; against it
        (or across it) never; without the light's evidence only where the tracker says the
        view needs it (``view_gain``); else the gimbal holds, as a still one does. A move
        the view needs against the light widens the tracker's posterior (``widen()``): the
        samples contradict it. Without a whole turn of scan to test (a quadrant detector,
        which has none) every move is made."""
        if self.n_axes == 2:  # the comprehension's sums, written out
            step = [float(rate_now_deg[0]) + float(u[0]), float(rate_now_deg[1]) + float(u[1])]
        else:
            step = [float(rate_now_deg[a]) + float(u[a]) for a in range(self.n_axes)]
        if not any(step):
            return True
        fitted = self._light.fit()
        if fitted is None:
            return True
        said = self._light.evidence_of(fitted, step, self._level_variance)
        if said > 0:
            return True
        needed = getattr(self.tracker, "view_gain", 0.0) >= self._view_margin
        if said < 0:
            if needed:
                self.contradicted += 1
                widen = getattr(self.tracker, "widen", None)
                if widen is not None:
                    widen()
            return False
        return needed and self._bearing_above_fading(fitted)

    def _bearing_above_fading(self, fitted) -> bool:
        """Whether the samples can carry the bearing a move on the posterior's word needs:
        the most the tracker's response puts into a turn of the scan against the fading
        (``turn_snr()``: the largest |h|^2 without fading over the fading's D_m), gathered
        over :data:`EVIDENCE_TURNS` turns (the bound falls as one over the turns), above
        ``light_evidence.py``'s bound for one turn (|h|^2 > s^2 N D_m / 2; ``fitted``, the
        turn's fit the move was tested on). Where it is not, whatever the posterior learnt
        from the samples the fading could have written, and the gimbal holds, as a still
        one does: a bare photodiode's cosine under strong scintillation."""
        if self._turn_snr is None:
            return True
        return EVIDENCE_TURNS * float(self._turn_snr()) > self._light.bound(fitted[1], 1.0)

    # ---- the fading, for a tracker without an estimate of its own (turn_fading.py) ------
    def _residual(self, reading, views) -> float:
        """r_k of ``turn_fading.py``: log V less log g at the tracker's estimate of the
        pointing error plus the scan's angle (each axis's view has phi at index 1)."""
        psi, n = reading.psi_deg, self.n_axes
        if n == 1:  # the comprehension below, written out
            theta = abs(float(views[0][1]) + float(psi[0]))
        elif n == 2:
            theta = math.hypot(float(views[0][1]) + float(psi[0]),
                               float(views[1][1]) + float(psi[1]))
        else:
            theta = math.hypot(*[float(views[a][1]) + float(psi[a]) for a in range(n)])
        g = self.table.at(theta)
        v = float(reading.v_d)
        return math.log(v / g) if v > 0.0 and g > 0.0 else math.nan

    def _own_fading_allows(self, u, rate_now_deg) -> bool:
        """Whether the controllers' ``u`` may be sent, for a tracker without a fading
        estimate of its own: a move (the rate after the coming period not zero) is made
        where :data:`EVIDENCE_TURNS` turns of the most the response can put into one
        (:meth:`_own_turn_signal`) stand above the fading's bound for the last turn (the
        test of :meth:`_bearing_above_fading`, D_m from ``turn_fading.py``); else the
        gimbal holds, as a still one does: no turn the fading leaves can carry the bearing,
        so whatever the tracker read from the samples, and any gradient the turn shows,
        the fading could have written. Before a turn of differences has measured the
        fading, and without a whole turn of scan, every move is made."""
        if self.n_axes == 1:  # the comprehension's sums, written out
            step = [float(rate_now_deg[0]) + float(u[0])]
        elif self.n_axes == 2:
            step = [float(rate_now_deg[0]) + float(u[0]), float(rate_now_deg[1]) + float(u[1])]
        else:
            step = [float(rate_now_deg[a]) + float(u[a]) for a in range(self.n_axes)]
        if not any(step):
            return True
        d1, measured = self._fading.samples_fading()  # 2 w: the white fading over a turn
        light = self._fading_light
        fitted = light.fit() if measured and d1 > 0.0 else None
        if fitted is None:
            return True
        return EVIDENCE_TURNS * self._own_turn_signal() / d1 > light.bound(fitted[1], 1.0)

    def _own_turn_signal(self) -> float:
        """The most a turn of the tracker's scan (``scan_deg`` over ``fit_periods``
        ticks) can say of the bearing without fading: the largest |h|^2 of
        ``light_evidence.py``'s fit of log g over the turn, over the transmitter's offsets
        from the axis (along the pan) where every point of the turn is in view (g >= 0.1,
        :data:`IN_VIEW_RESPONSE` and :data:`TURN_SIGNAL_OFFSETS`); inf where no turn fits in
        view or the scan does not determine h. Kept for the pattern it was taken on (and for
        the tracker's ``scan_key()`` then, where it has one)."""
        key_of = self._scan_key
        key = _NO_KEY if key_of is None else key_of()
        if key is not _NO_KEY and key == self._own_key:
            return self._own_signal[1]
        self._own_key = key
        pattern = tuple(tuple(self.tracker.scan_deg(k))[: self.n_axes]
                        for k in range(self.fit_periods))
        if pattern == self._own_signal[0]:
            return self._own_signal[1]
        signal = _turn_signal(pattern, self.table, self.n_axes)
        self._own_signal = (pattern, signal)
        return signal

    # ---- transitions --------------------------------------------------------------------
    def _contradicted_by_light(self) -> bool:
        """After a lit period's ``supports_move``: whether the posterior has now been
        contradicted by the light for ``lost_periods`` lit periods in a row (it expected less
        than :data:`CONTRADICTED_VIEW` of its scan in view, moving or held, each time): then
        it has diverged, and a first-light fit starts (the gimbal held for it). A posterior
        carried off by a wrong rate, whose confidence has fallen to 0, hands the controllers
        no error, so :meth:`_diverged` never sees it; the gate then holds the gimbal while
        the transmitter is still in view, and the samples that would correct the posterior
        are past every node it keeps (zoo seed 2032's 91, docs/zoo.md). Only where the
        first-light fit reads moving transmitters (``fit_rate_span_fovs``: a lens or a
        quadrant detector, whose light is the field of view's): a bare photodiode's cosine
        gives light well past the in-view radius, and under turbulence the rule took zoo
        seed 2026's 168 from 1.000 to 0.997 in view, below the still gimbal's 1.000."""
        hold = getattr(self.tracker, "view_hold", None)
        if hold is None or self._fit_rate <= 0.0:
            return False
        gain = float(self.tracker.view_gain)
        if max(hold, hold + gain) >= CONTRADICTED_VIEW:
            self._unexplained_lit = 0
            return False
        self._unexplained_lit += 1
        if self._unexplained_lit < self.lost_periods:
            return False
        self._lose(divergence=True)
        return True

    def _lose(self, divergence: bool) -> None:
        if self.acquired:
            self.losses += 1
            self.divergences += int(divergence)
        self._bad = 0
        if divergence:
            self._start_fit()
        else:
            self.state = SEARCH if self.search is not None else COAST
            self._dark = 0 if self.search is None else self._dark

    def _hold_where_sure(self, gimbal_deg) -> None:
        """Light lost within the tracker's ``sure_periods()`` of a sample at which the
        posterior was sure of the transmitter in view (``sure_in_view``: off the view with
        less probability than a sample no bearing explains): the light went at every bearing
        (the transmitter's narrow beam turned away, a blockage, a deep fade), not the bearing
        from the view, which in that time its motion model moves by less than the view's
        radius. Whatever the posterior read into the falling samples since (a
        gain that falls over a few samples reads as the bearing walking to the view's edge),
        the gimbal turns back to that bearing and holds there (parked, as after a bounded
        search) until light returns and starts a fit. A loss of lock all the same."""
        if self.acquired:
            self.losses += 1
        self._bad = 0
        gimbal, views = self._sure_at  # the bearing: the gimbal then less the error then
        self._plan_slew([float(gimbal[a]) - float(views[a][1]) - float(gimbal_deg[a])
                         for a in range(self.n_axes)])
        self.state, self._dark, self.parked = COAST, 0, True
        self._sure_since = math.inf

    def _start_search(self, gimbal_deg) -> None:
        """Around the last known bearing: where the gimbal was at the last sample with
        signal, less the estimate's error there; the pattern moving with the estimate's last
        bearing rate, at most :data:`SEARCH_DRIFT_FOVS` half fields of view per period (a
        diverged estimate's rate is not to be followed far)."""
        centre, drift = [0.0] * self.n_axes, [0.0] * self.n_axes
        moving = self._moving_loss() if self._last_seen is not None else None
        if moving is not None:
            centre, rate = moving
            cap = self._fit_rate * self.half_fov
            drift = [max(-cap, min(cap, r)) for r in rate]
        elif self._last_seen is not None:
            seen_at, x = self._last_seen
            exits = self.linear_range
            for a in range(self.n_axes):
                view = self.tracker.axis_view(x, a)
                # Light lost beyond the quadrant's linear range left on the side it said.
                exit_deg = None if exits is None else exits.exit_offset_deg(a)
                centre[a] = seen_at[a] - gimbal_deg[a] - (view[1] if exit_deg is None
                                                          else exit_deg)
                omega = view[3] if len(view) > 3 else 0.0
                cap = SEARCH_DRIFT_FOVS * self.half_fov
                drift[a] = max(-cap, min(cap, omega))
        self.search.start_at(centre, drift, revisit=self._last_seen is not None,
                             speed_deg=(getattr(self.search, "top_speed", None)
                                        if self._top_speed else None))
        self.state, self._search_j = SEARCH, 0
        self._searched = True
        self._leave_still_axis()
        self._search_end = None
        if self._search_radius is not None and self.acquired:
            self._search_end = self.search.periods_to_cover(float(self._search_radius()))
            self._home = [gimbal_deg[a] + centre[a] for a in range(self.n_axes)]

    def _moving_loss(self) -> tuple[list[float], list[float]] | None:
        """(the coasted posterior's offset from the axis, its rate; per axis, deg and deg a
        period) where the tracker says them (``coasted_bearing``), its first-light fit
        tries moving transmitters (``fit_rate_span_fovs``) and the rate at the last lit
        sample was fast on some axis (:data:`MOVING_LOSS_FOVS`, and
        :data:`MOVING_LOSS_SIGMAS` of its std then: the coast's walk widens it since; the
        rate the dark samples among lit ones make, taken too, lost zoo seed 2032's 19 and
        2027's 85: 0.59 -> 0.18 and 0.72 -> 0.03 in view); else None."""
        if self._coasted is None or self._lit_rate is None:  # None: no moving fit either
            return None
        fast = MOVING_LOSS_FOVS * self.half_fov
        lit_rate, lit_std = self._lit_rate
        if any(abs(r) >= fast and abs(r) >= MOVING_LOSS_SIGMAS * s
               for r, s in zip(lit_rate, lit_std, strict=True)):
            offset, rate, _ = self._coasted()
            return offset, rate
        return None

    # ---- a sway's path through a loss (sway.py) -----------------------------------------
    def _keep_bearing(self, offset_deg, gimbal_deg) -> None:
        """This lit period's bearing in the encoder's frame (the gimbal's angle plus the
        posterior's offset ``offset_deg``, b - G), kept where the posterior is sure of it
        (:data:`SWAY_CONFIDENCE`); a lit period also ends the loss a sway was fitted for."""
        self._sway_tried = False
        if float(self.tracker.confidence) >= SWAY_CONFIDENCE:
            if self.n_axes == 2:  # the comprehension below, written out (no frame)
                bearing = [float(gimbal_deg[0]) + float(offset_deg[0]),
                           float(gimbal_deg[1]) + float(offset_deg[1])]
            else:
                bearing = [float(gimbal_deg[a]) + float(offset_deg[a])
                           for a in range(self.n_axes)]
            self._sways.add(self._k, bearing)
            if self._walks is not None:
                self._walks.add(self._k, bearing)
            self._path_due -= 1
        if self._take_rate is None:
            return
        if self._path_due <= 0:
            self._path_due = SWAY_REFIT
            self._path = self._sways.fit(self._sway_radius)
        path = self._path
        if path is not None and self._k - path.last_k <= SWAY_RECENT * path.period:
            std = SWAY_RATE_SIGMAS * 2.0 * math.pi / path.period * path.rms_deg
            self._take_rate(path.rate(self._k), [std] * self.n_axes)

    def _sway_fitted(self) -> bool:
        """Whether this loss has a sway to follow: fitted once a loss, at its first coasting
        period (:meth:`SwayHistory.fit`; asked first by the dark follow, which a fitted sway
        takes precedence over)."""
        if self._sway is None:
            if self._sway_tried or self.parked or self.searching:
                return False
            self._sway_tried = True
            self._sway = self._sways.fit(self._sway_radius)
            if self._sway is None:
                return False
            self._sway_from = self._k
            self._leave_still_axis()
        return True

    def _sway_follow(self, gimbal_deg) -> bool:
        """Whether this coasting period follows a sway's fitted path (:data:`SWAY`, the
        gimbal turned to where the path puts the transmitter two periods on: eq. 6's u sets
        the rate after the coming period). The sway is fitted once a loss, at its first
        coasting period (:meth:`SwayHistory.fit`), and followed for up to one of its periods;
        then, and where none fits, the coast goes on as before (the hold, the park, the
        search)."""
        if not self._sway_fitted():
            return False
        if self._k - self._sway_from > self._sway.period:
            self._sway = None
            return False
        path = self._sway.bearing(self._k + 2)
        self._sway_target = [path[a] - float(gimbal_deg[a]) for a in range(self.n_axes)]
        return True

    def _sway_step(self, rate_now_deg) -> list[float]:
        """u that puts the gimbal on the sway's path after the coming period and the next
        (:meth:`_sway_follow`'s offset less the coming period's turn), its rate within a half
        field of view a period (a slew's)."""
        self._reset_controllers()
        h = self.half_fov
        u = []
        for a in range(self.n_axes):
            rate = float(rate_now_deg[a])
            target = max(-h, min(h, self._sway_target[a] - rate))
            u.append(target - rate)
        return u

    def _start_on_sway(self, gimbal_deg) -> None:
        """Light found while coasting on a sway's path (:meth:`_sway_follow`): the tracker
        starts where the path puts the transmitter now, at the path's rate (its std half of
        it, ``start_from``'s share), the gain as it was; the follow ends."""
        sway, self._sway = self._sway, None
        tracker = self.tracker
        k = self._k
        path, rate = sway.bearing(k), sway.rate(k)
        gain = float(tracker.gain_v)
        tracker.reset()
        self._start_tracker(gain, [float(gimbal_deg[a]) - path[a] for a in range(self.n_axes)],
                            sway.rms_deg, rate_deg=rate,
                            rate_std_deg=0.5 * max(abs(r) for r in rate))
        self._reset_controllers()
        self._dark, self._bad = 0, 0

    def _park(self, gimbal_deg) -> None:
        """The bounded search has covered what the posterior allows without light: turn back
        to the last confident bearing (the search's centre: where the gimbal was at the last
        sample with signal, less the estimate's error there) and hold there. Light lost at
        every bearing the posterior allows is the beam's (its gain), not the bearing's, and
        a gimbal that wanders after it only leaves the transmitter's bearing."""
        # The search's last command (its tick _search_j - 1) sets the rate over the coming
        # period (eq. 6): the slew starts where that leaves the gimbal.
        coming = self.search.rate_command(self._search_j - 1)
        self._plan_slew([self._home[a] - float(gimbal_deg[a]) - float(coming[a])
                         for a in range(self.n_axes)])
        self.state, self._dark, self.parked = COAST, 0, True
        self._search_end = None

    def _start_fit(self) -> None:
        self.state, self._samples, self._slew = FIT, [], []
        self._unexplained_lit = 0
        self._refitting = False
        self.parked = False
        self._sure_since = math.inf  # a bearing from before the fit is not held on
        if self.linear_range is not None:  # light again: where it left says nothing now
            self.linear_range.reset()

    def _plan_slew(self, offset_deg: Sequence[float]) -> None:
        """Rates (deg per period, per axis) that turn the gimbal by ``offset_deg`` at up to a
        half field of view per period, then two periods at rest before sampling again."""
        offset = np.asarray(offset_deg, dtype=float)[: self.n_axes]
        n = max(1, int(math.ceil(float(np.max(np.abs(offset))) / self.half_fov)))
        self._slew = [offset / n] * n + [np.zeros(self.n_axes)] * 2
        self._leave_still_axis()

    def _leave_still_axis(self) -> None:
        """Tell the tracker (``left_still_axis``, where it has one) the supervisor turns the
        gimbal off the axis where it was left (a search, a slew) or found the light off it
        (a fit whose first sample was dark): a gimbal held still from now on is not the
        still gimbal, which keeps the axis it started on."""
        if self._left_still_axis is not None:
            self._left_still_axis()

    def _slew_step(self, rate_now_deg) -> list[float]:
        """u for the slew's next period (eq. 6: it sets the rate after the coming one)."""
        target = self._slew.pop(0)
        self._reset_controllers()
        return [float(target[a]) - float(rate_now_deg[a]) for a in range(self.n_axes)]

    def _finish_fit(self) -> bool:
        samples, self._samples = self._samples, []
        lit = sum(s.v_d > 0.0 for s in samples)
        result = None
        if lit:
            result = fit_first_light(samples, self.table, self.n_axes, self.half_fov,
                                     self.qpd_table, resolution_deg=self.fit_resolution)
        if result is not None and self._refits and lit == len(samples) and result.score > \
                chi2_quantile(FIT_MISFIT_P, len(samples) - 1 - self.n_axes):
            # Lit at every sample, yet no pointing on the response explains the turn: what
            # moved V is not the bearing but the fading (a bare photodiode's cosine puts a
            # few % into a turn; strong scintillation tens), and a fit that reads it reads
            # the fading's side. The gimbal holds, as a still one, and the turn is taken
            # again (in view: every sample of this one was lit), until one is explained.
            self.refits += 1
            self._refitting = True
            self.state = FIT
            return False
        if result is not None and self._fit_rate > 0.0 and lit > MOVING_FIT_LIT * len(samples) \
                and result.score > chi2_quantile(MOVING_FIT_P, self.n_axes):
            # A moving fit's score is a sum of squares (>= 0): where the still one scores at
            # most the quantile _moving_fit_taken asks the moving fit to better it by, no rate
            # can be taken, and the fit (35 ms on two axes) is not made.
            moving = fit_moving_light(samples, self.table, self.n_axes, self.half_fov,
                                      self._fit_rate * self.half_fov,
                                      MOVING_FIT_STEP_FOVS * self.half_fov, self.qpd_table,
                                      resolution_deg=self.fit_resolution)
            if moving is not None and self._moving_fit_taken(result, moving, samples):
                result = moving
        if result is not None and lit < 0.5 * len(samples) and self._recentred < 2:
            # Only a glimpse (the search caught the transmitter at the edge of the field of
            # view): turn towards it and fit again there.
            self._plan_slew([-p for p in result.phi_deg])
            self._recentred += 1
            self.state = FIT
            return False
        if result is None:  # nothing seen: search (or wait) for it
            if self.search is not None:
                self._start_search(samples[-1].gimbal_deg if samples else (0.0, 0.0))
                self.state, self._search_j = SEARCH, 0
            else:
                self.state, self._dark = COAST, 0
            return False
        if not samples[0].v_d > 0.0:  # found off the axis where the gimbal was left
            self._leave_still_axis()
        self._recentred = 0
        self._searched = False
        self.tracker.reset()
        if result.rate_deg is None:
            self._start_tracker(result.x1, result.phi_deg, result.phi_std_deg)
        else:
            self._start_tracker(result.x1, result.phi_deg, result.phi_std_deg,
                                rate_deg=result.rate_deg, rate_std_deg=result.rate_std_deg)
        self._reset_controllers()
        self.state, self._dark, self._bad = TRACK, 0, 0
        self.acquired = True
        return True

    def _start_tracker(self, x1: float, phi_deg, phi_std_deg: float, **rate) -> None:
        """The (just reset) tracker started from a fit: its ``start_from``, which the contract
        leaves optional (``registry.TrackerContract``). A kind without it (docs/architecture.md's
        toy tracker, a user's dither) restarts from its own prior, its ``reset()``, as it
        started the run: until fresh20 (25 Dec 2026) the first search that found the light,
        or a caught divergence, stopped its run with "AttributeError: ... no attribute
        'start_from'" (tests/test_fresh_user20.py)."""
        start = getattr(self.tracker, "start_from", None)
        if start is not None:
            start(x1, phi_deg, phi_std_deg, **rate)

    def _moving_fit_taken(self, still: FitResult, moving: FitResult,
                          samples: Sequence[FitSample]) -> bool:
        """Whether the tracker starts from the moving fit of ``samples`` (a turn) rather
        than the still one: its score better by more than the chi-square's 1 -
        :data:`MOVING_FIT_P` quantile at one degree per axis; better also by more than the
        F test's 1 - :data:`MOVING_FIT_F_P` quantile allows where the samples' spread is not
        known (the fading's: F = (S_still - S_moving) / n over S_moving / d, n the axes, d
        the observations, V and a quadrant's differences, less x1 and the moving fit's
        2 n; a turn under scintillation scores both fits far above their chi-square, and
        the rate then only fits the fading's pattern); and its rate on some axis at least
        :data:`MOVING_FIT_MIN_FOVS` half fields of view a period."""
        fast = MOVING_FIT_MIN_FOVS * self.half_fov
        n = self.n_axes
        if not (still.score - moving.score > chi2_quantile(MOVING_FIT_P, n)
                and max(abs(r) for r in moving.rate_deg) >= fast):
            return False
        differences = sum(s.qpd is not None and s.v_d > 0.0 for s in samples) \
            if self.qpd_table is not None else 0
        dof = len(samples) + n * differences - 1 - 2 * n
        if dof <= 0:
            return False
        if moving.score <= 0.0:
            return True
        return (still.score - moving.score) / n > f_quantile(MOVING_FIT_F_P, n, dof) * (
            moving.score / dof)

    # ---- what drives the gimbal when the controllers do not -----------------------------
    def _gated_hold(self, rate_now_deg) -> list[float]:
        """The controllers' move refused by the gate (:meth:`command`): the gimbal held, the
        period counted in ``gated`` and its state :data:`HELD` (the trace's ``lock_state``)
        until :meth:`tick` takes up the state it was held in."""
        self.gated += 1
        if self._move_decided is not None:
            self._move_decided(False)
        self._held_from, self.state = self.state, HELD
        return self._hold(rate_now_deg)

    def _reset_controllers(self) -> None:
        """Every drive but the controllers' own (a hold, a search, a slew, a follow, a sway,
        a new start) leaves their state behind: they start afresh when they drive again."""
        for c in self.controllers:
            c.reset()

    def _hold(self, rate_now_deg) -> list[float]:
        """u that stops the gimbal over the period after the coming one (eq. 6)."""
        self._reset_controllers()
        if self.n_axes == 2:  # the comprehension below, written out (most periods hold)
            return [-float(rate_now_deg[0]), -float(rate_now_deg[1])]
        return [-float(r) for r in rate_now_deg[: self.n_axes]]

    def _search_or_hold(self, rate_now_deg) -> list[float]:
        if self.search is None or self.state != SEARCH:
            return self._hold(rate_now_deg)
        u = self.search.u_command(self._search_j, rate_now_deg)
        self._search_j += 1
        self._reset_controllers()
        return np.asarray(u, dtype=float).tolist()  # no loop over the array (fit_first_light)

    @property
    def searching(self) -> bool:
        return self.state == SEARCH

    def scan_deg(self, k: int) -> tuple[float, float]:
        """Where the scan stage goes for tick k: the tracker's pattern (its first-light turn
        during a fit, where it has one), at rest while the search drives the gimbal (its
        spiral is laid out for the detector on the gimbal's axis)."""
        if self.state == SEARCH:
            psi = (0.0, 0.0)
        elif self.state == FIT and self._fit_scan is not None:
            # In view on the fit's first sample with the gimbal where it was left (no search
            # since the last fit): where a still gimbal keeps the transmitter in view.
            psi = self._fit_scan(k, not self._searched and (self._refitting or bool(
                self._samples) and self._samples[0].v_d > 0.0))
        else:
            psi = self.tracker.scan_deg(k)
        # Scanning: a pattern sent within the last turn (a one-axis circle passes through
        # zero twice a turn).
        self._unscanned = 0 if any(psi) else self._unscanned + 1
        self._scanned = self._scanned or self._unscanned == 0
        return psi

    # ---- loss of lock with the signal there ---------------------------------------------
    def _views(self, x) -> list | None:
        """Each axis's view of the estimate ``x`` (floats where the tracker gives them,
        ``axis_floats``), or None if an entry of ``x`` is not finite."""
        axis_floats = self._axis_floats
        if axis_floats is None or type(x) is not np.ndarray or x.ndim != 1:
            if not _finite(x):
                return None
            return [self.tracker.axis_view(x, a) for a in range(self.n_axes)]
        values = x.tolist()
        if not all(map(math.isfinite, values)):
            return None
        if self.n_axes == 1:
            return [axis_floats(values, 0)]
        if self.n_axes == 2:
            return [axis_floats(values, 0), axis_floats(values, 1)]
        return [axis_floats(values, a) for a in range(self.n_axes)]

    def _diverged(self, views, reading) -> bool:
        """Whether the estimate (each axis's view, :meth:`_views`) has diverged (the module
        docstring); counts the suspect samples in a row."""
        psi = reading.psi_deg
        if len(views) == 2:  # the loop below, written out
            pan, tilt = views
            off = 0.0 + (float(pan[1]) + psi[0]) ** 2
            off += (float(tilt[1]) + psi[1]) ** 2
            rate = max(0.0, abs(float(pan[2])), abs(float(tilt[2])))  # max's order of choice
        elif len(views) == 1:
            pan = views[0]
            off = 0.0 + (float(pan[1]) + psi[0]) ** 2
            rate = max(0.0, abs(float(pan[2])))
        else:
            off = 0.0
            rate = 0.0
            for a, view in enumerate(views):
                off += (float(view[1]) + psi[a]) ** 2  # floats: no numpy scalars
                rate = max(rate, abs(float(view[2])))
        self._bad = self._bad + 1 if math.sqrt(off) > self.margin * self.half_fov else 0
        return self._bad >= self.lost_periods or rate > self.rate_limit


def as_defined_python(obj, methods: dict) -> bool:
    """Whether ``obj``'s attributes ``methods`` (names to the functions its class defines
    them as, taken when the module was imported) are those functions still: none replaced on
    its class or set on ``obj`` itself (a recording wrapper, a test's or a user's patch), so
    that a compiled call doing what they do may stand in for them. The reference of
    :func:`as_defined` (for functions and properties, the methods it is given)."""
    own = getattr(obj, "__dict__", {})
    cls = type(obj)
    return all(getattr(cls, name, None) is f and name not in own for name, f in methods.items())


#: :func:`as_defined_python` in one call (``period.c``'s, which the circular scan asks every
#: period; tests/test_paper_period.py holds the two to the same answers), or the Python
#: where the Kalman kernels are not built.
as_defined = kalman_native.compiled_as_defined() or as_defined_python


#: What a compiled period (:meth:`Supervisor._compiled_plan`) does in these methods' place,
#: as defined when the module was imported: a replaced one (a recording, a patch) turns it
#: off (:func:`as_defined`).
_SUPERVISOR_METHODS = {name: getattr(Supervisor, name) for name in (
    "tick", "command", "scan_deg", "_sample_light", "_views", "_residual", "_diverged",
    "_own_fading_allows", "_own_turn_signal", "_compiled_plan")}
_FEEDBACK_METHODS = {"command": StateFeedback.command, "reset": StateFeedback.reset}
_RANGE_METHODS = {name: getattr(LinearRange, name) for name in ("observe", "_observe_python",
                                                                 "command")}
_FADING_METHODS = {name: getattr(TurnFading, name) for name in ("update", "samples_fading")}
_LIGHT_METHODS = {name: getattr(LightEvidence, name) for name in ("sample", "fit",
                                                                   "_turn_sums", "bound")}
_TABLE_METHODS = {"at": ResponseTable.at}
