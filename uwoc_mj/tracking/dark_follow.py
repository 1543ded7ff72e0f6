"""The dark follow: light lost while tracking, the gimbal follows the bearing the tracker's
last lit posterior predicts, its rate decaying as a random walk's, until the light returns.

A random walk carries the transmitter, not its beam: the receiver goes dark when the bearing
leaves the beam's cone, and the bearing walks on in the dark at about the rate it had
(docs/history/zoo.md, "What a receiver can do in the dark": an idealised receiver that follows the
walk's prediction keeps seed 2026's quadrant case 6 in view 0.74 of the run where one held
at the last lit bearing keeps 0.41). A tracker asks for it with ``follows_in_dark`` (the
belief tracker); it gives the bearing and its rate at the last lit sample (its posterior's
``mean`` and its rate filters' ``omega``, deg and deg a period). Each dark period the
predicted bearing moves by the rate, the rate decays by e^(-T / tau) (an OU velocity), and
the gimbal is driven at the rate plus :data:`GAIN` of the predicted bearing's offset from its
axis. No gate and no search while it follows (supervisor.py): the posterior, spread by its
walk, would hold the gimbal, and a search turns it off the predicted bearing.

tau is learnt from the tracker's own lit periods where they bound it: the supervisor keeps
the bearings the posterior was sure of (:class:`WalkHistory`), and :func:`fit_walk` fits
them an OU velocity seen through white noise by maximum likelihood (a Kalman filter over a
grid of tau and the noise, :func:`walk_likelihood`), with tau's interval and sigma's; where
the samples are too few or do not bound tau (a walk slower than the record looks like a
constant rate: the interval reaches the grid's end), the prior's :data:`TAU_S` (the zoo's
walks draw their force's correlation time from 3-20 s, the drift's default is 10 s). The
rate the follow starts from is the tracker's fused with the same filter's at its maximum
likelihood (:func:`walk_rate`, :func:`fused_rate`: weighted by their inverse variances). The
follow's length stays :data:`MAX_S`: lengths learnt from the fit lost more than they won on
the tuning data (docs/history/zoo.md, "The dark follow learnt from the lit periods").
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: The correlation time (s) the follow gives the bearing's rate in the dark: the zoo's
#: walks draw tau_s over 3-20 s, the drift's default is 10 s.
TAU_S = 10.0
#: The share of the predicted bearing's offset from the gimbal's axis the command closes a
#: period, on top of the predicted rate.
GAIN = 0.3
#: How long (s) the gimbal follows the prediction: then it turns back to the last lit
#: bearing, the cone's edge, where the light returns if the walk comes back, and waits
#: there (the supervisor parks it). Without the limit a walk that turned back in the dark
#: found the gimbal 10 deg beyond it when its light returned (zoo seed 2027's 103:
#: 0.808 -> 0.307 in view).
MAX_S = 10.0


#: The bearings (sure, lit) a walk's fit keeps: the newest this many periods.
WALK_HISTORY_PERIODS = 600
#: A walk's fit needs sure bearings spanning this many of its own correlation times
#: (summed over the history's lit stretches) and :data:`WALK_MIN_POINTS` of them; else the
#: follow keeps the prior (:data:`TAU_S`, :data:`MAX_S`).
WALK_MIN_TAUS = 3.0
WALK_MIN_POINTS = 100
#: The correlation times (s) a walk's fit chooses among (geometric, a factor 1.1 apart),
#: and the samples' white noise over the velocity's std (s) it profiles over.
WALK_TAU_GRID_S = np.geomspace(0.5, 60.0, 51)
WALK_NOISE_GRID_S = np.geomspace(1e-3, 3.0, 13)
#: The drop of the log likelihood from its top that bounds a fit's interval (0.5: one std
#: where the likelihood is Gaussian).
WALK_INTERVAL_DLL = 0.5
#: New sure bearings after which a walk's fit is made again (till then the last is
#: reused: a loss at the cone's edge flickers, and each fit is a filter over the history).
WALK_REFIT = 50


@dataclass(frozen=True)
class WalkFit:
    """An OU velocity fitted to a bearing's sure samples (:func:`fit_walk`): the correlation
    time (s) and its interval (the log likelihood within :data:`WALK_INTERVAL_DLL` of its
    top), the velocity's stationary std per axis (deg/s) and its interval (over tau's), the
    samples' white noise per axis (deg), the samples used and the span (s) they cover."""

    tau_s: float
    tau_lo_s: float
    tau_hi_s: float
    sigma_deg_s: tuple[float, ...]
    sigma_lo_deg_s: tuple[float, ...]
    sigma_hi_deg_s: tuple[float, ...]
    noise_deg: tuple[float, ...]
    points: int
    span_s: float


def ou_structure(lag_s, tau_s: float):
    """The mean square change of an OU velocity's integral over ``lag_s`` per unit velocity
    variance: 2 tau^2 (x - 1 + e^-x), x = lag / tau (its variance over the lag)."""
    x = np.asarray(lag_s, float) / tau_s
    return 2.0 * tau_s * tau_s * (x - 1.0 + np.exp(-x))


def walk_likelihood(ks: Sequence[int], bearings, period_s: float, state: bool = False):
    """The profile log likelihood of the walk's model over :data:`WALK_TAU_GRID_S` (tau) x
    :data:`WALK_NOISE_GRID_S` (r) per axis, and the velocity's variance at its top for
    each (arrays (taus, rs, axes)): the bearing b_k+1 = b_k + T v_k, the velocity an OU
    (v_k+1 = a v_k + sigma sqrt(1 - a^2) xi, a = e^(-T / tau)), each sample b + white
    noise of std r sigma; a Kalman filter over every period from the first sample to the
    last (a period without a sample predicted only), run with sigma = 1 and sigma^2 then
    the innovations' mean normalised square (its maximum likelihood), the first sample's
    bearing taken as known to its noise. ``state``: also the filter's velocity (deg/s) and
    its variance (at that sigma^2) after the last sample, (taus, rs, axes) each."""
    ks = np.asarray(ks, int)
    y = np.asarray(bearings, float).reshape(len(ks), -1)
    n_axes = y.shape[1]
    rows = np.full((int(ks[-1] - ks[0]) + 1, n_axes), np.nan)
    rows[ks - ks[0]] = y
    tau = WALK_TAU_GRID_S[:, None, None]
    r2 = (WALK_NOISE_GRID_S ** 2)[None, :, None]
    shape = (len(WALK_TAU_GRID_S), len(WALK_NOISE_GRID_S), n_axes)
    a = np.broadcast_to(np.exp(-period_s / tau), shape)
    q = 1.0 - a * a
    b = np.broadcast_to(rows[0][None, None, :], shape).copy()
    v = np.zeros(shape)
    pbb = np.broadcast_to(r2, shape).copy()
    pbv = np.zeros(shape)
    pvv = np.ones(shape)
    log_s = np.zeros(shape)
    e2s = np.zeros(shape)
    n = 0
    for row in rows[1:]:
        # Predict: b += T v; v *= a.
        pbb = pbb + 2.0 * period_s * pbv + period_s * period_s * pvv
        pbv = a * (pbv + period_s * pvv)
        pvv = a * a * pvv + q
        b = b + period_s * v
        v = a * v
        if np.isnan(row[0]):
            continue
        s = pbb + r2
        e = row[None, None, :] - b
        kb, kv = pbb / s, pbv / s
        b = b + kb * e
        v = v + kv * e
        pvv = pvv - kv * pbv
        pbv = pbv - kv * pbb
        pbb = pbb - kb * pbb
        log_s += np.log(s)
        e2s += e * e / s
        n += 1
    var = np.maximum(e2s / max(n, 1), 1e-300)
    ll = -0.5 * (log_s + n * np.log(var) + n)
    return (ll, var, v, pvv * var) if state else (ll, var)


def fit_walk(ks: Sequence[int], bearings: Sequence[Sequence[float]],
             period_s: float) -> WalkFit | None:
    """The bearing's walk as an OU velocity (correlation time tau, one for every axis: the
    hull's walk; stationary std sigma per axis) seen through white noise, from its samples
    at periods ``ks`` (gaps allowed; deg per axis), by maximum likelihood
    (:func:`walk_likelihood`, the noise profiled per axis): tau at the top on the grid,
    its interval where the profile is within :data:`WALK_INTERVAL_DLL` of the top
    (linearly between grid points), sigma at tau and its range over the interval widened
    by a record's own sampling of a stationary variance (sqrt(tau / 2 span) relative). None
    where the samples are too few or span too little of the fitted tau
    (:data:`WALK_MIN_POINTS`, :data:`WALK_MIN_TAUS`) or the interval reaches the grid's
    ends (the data do not bound tau)."""
    if len(ks) < WALK_MIN_POINTS:
        return None
    ll, var = walk_likelihood(ks, bearings, period_s)
    best_r = np.argmax(ll, axis=1)  # (taus, axes)
    axes = np.arange(ll.shape[2])
    taus = np.arange(ll.shape[0])[:, None]
    prof = ll[taus, best_r, axes[None, :]].sum(axis=1)
    sig = np.sqrt(var[taus, best_r, axes[None, :]])  # (taus, axes)
    top = int(np.argmax(prof))
    inside = prof >= prof[top] - WALK_INTERVAL_DLL
    lo, hi = top, top
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < len(prof) - 1 and inside[hi + 1]:
        hi += 1
    if lo == 0 or hi == len(prof) - 1:
        return None
    grid = WALK_TAU_GRID_S
    cut = prof[top] - WALK_INTERVAL_DLL
    tau_lo = _cross(grid[lo - 1], grid[lo], prof[lo - 1], prof[lo], cut)
    tau_hi = _cross(grid[hi], grid[hi + 1], prof[hi], prof[hi + 1], cut)
    tau = float(grid[top])
    span_s = len(ks) * period_s
    if span_s < WALK_MIN_TAUS * tau:
        return None
    band = sig[lo:hi + 1]
    r = WALK_NOISE_GRID_S[best_r[top]]
    rel = math.sqrt(tau / (2.0 * span_s))  # a record's own variance: 2 tau / span on sigma^2
    return WalkFit(tau, tau_lo, tau_hi, tuple(float(x) for x in sig[top]),
                   tuple(float(x) * (1.0 - rel) for x in band.min(axis=0)),
                   tuple(float(x) * (1.0 + rel) for x in band.max(axis=0)),
                   tuple(float(x) for x in r * sig[top]), len(ks), span_s)


def walk_rate(ks: Sequence[int], bearings: Sequence[Sequence[float]], period_s: float
              ) -> tuple[list[float], list[float]] | None:
    """The walk's filter at its maximum likelihood (:func:`walk_likelihood`; tau, bounded
    or not, and each axis's noise on their grids) after the last sample: the bearing's
    velocity (deg/s) and its std per axis; None under :data:`WALK_MIN_POINTS` samples."""
    if len(ks) < WALK_MIN_POINTS:
        return None
    ll, _, v, pvv = walk_likelihood(ks, bearings, period_s, state=True)
    best_r = np.argmax(ll, axis=1)
    axes = range(ll.shape[2])
    top = int(np.argmax(sum(ll[:, :, a].max(axis=1) for a in axes)))
    return ([float(v[top, best_r[top, a], a]) for a in axes],
            [math.sqrt(float(pvv[top, best_r[top, a], a])) for a in axes])


def fused_rate(omega: Sequence[float], var_omega: Sequence[float],
               walks: WalkHistory | None, period_s: float) -> list[float]:
    """The rate (deg a period per axis) a follow starts from: the tracker's own
    (``omega``, its variance ``var_omega``) and the walk filter's over the sure bearings
    (:func:`walk_rate`, where there are enough), each weighted by the inverse of its
    variance (two estimates of one rate, taken as independent); the tracker's alone
    without the walk's."""
    rows = walks.rows() if walks is not None else ()
    got = walk_rate([r[0] for r in rows], [r[1] for r in rows], period_s) if rows else None
    if got is None:
        return [float(w) for w in omega]
    out = []
    for w1, v1, w2, s2 in zip(omega, var_omega, *got, strict=False):
        p1 = 1.0 / max(float(v1), 1e-30)
        p2 = 1.0 / max((s2 * period_s) ** 2, 1e-30)
        out.append((float(w1) * p1 + w2 * period_s * p2) / (p1 + p2))
    return out


def _cross(x0, x1, y0, y1, level) -> float:
    """Where the line through (x0, y0) and (x1, y1) crosses ``level`` (log x)."""
    f = (level - y0) / (y1 - y0) if y1 != y0 else 0.5
    return float(math.exp(math.log(x0) + f * (math.log(x1) - math.log(x0))))


def learnt_tau_s(walks: WalkHistory | None, period_s: float) -> float:
    """The correlation time (s) a follow decays its rate by: the walk's fitted tau where
    ``walks`` bound it (:meth:`WalkHistory.fit`), else the prior's :data:`TAU_S`."""
    fit = walks.fit(period_s) if walks is not None else None
    return TAU_S if fit is None else fit.tau_s


class WalkHistory:
    """The sure bearings (period, deg per axis) a walk's fit reads, the newest
    :data:`WALK_HISTORY_PERIODS` periods of them, and their last fit."""

    def __init__(self) -> None:
        self._rows: deque[tuple[int, tuple[float, ...]]] = deque()
        self._fit: WalkFit | None = None
        self._due = 0  # new bearings before the next fit (0: fit at the next ask)

    def __len__(self) -> int:
        return len(self._rows)

    def rows(self) -> list[tuple[int, tuple[float, ...]]]:
        """The kept (period, bearing) rows, oldest first."""
        return list(self._rows)

    def add(self, k: int, bearing: Sequence[float]) -> None:
        rows = self._rows
        rows.append((int(k), tuple(float(v) for v in bearing)))
        while rows[0][0] < k - WALK_HISTORY_PERIODS:
            rows.popleft()
        self._due -= 1

    def fit(self, period_s: float) -> WalkFit | None:
        """:func:`fit_walk` of the kept bearings, made again once :data:`WALK_REFIT` new
        ones came since the last (None while under :data:`WALK_MIN_POINTS`)."""
        rows = self._rows
        if len(rows) < WALK_MIN_POINTS:
            return None
        if self._due <= 0:
            self._fit = fit_walk([r[0] for r in rows], [r[1] for r in rows], period_s)
            self._due = WALK_REFIT
        return self._fit


class DarkFollow:
    """The predicted bearing and rate per axis (deg, deg a period) from the last lit sample,
    stepped each dark period (:meth:`step`), and the command that follows it; ``gimbal()``
    gives the gimbal's angles in the frame of the bearing (the tracker's own)."""

    def __init__(self, bearing_deg: Sequence[float], rate_deg: Sequence[float],
                 period_s: float, gimbal: Callable[[], Sequence[float]],
                 tau_s: float = TAU_S, max_s: float = MAX_S) -> None:
        self.bearing = [float(b) for b in bearing_deg]
        #: The last lit bearing, where the gimbal returns after :data:`MAX_S`.
        self.start = list(self.bearing)
        self.rate = [float(w) for w in rate_deg]
        self.decay = math.exp(-period_s / tau_s)
        self.periods_left = max_s / period_s
        self._gimbal = gimbal
        self.gimbal = [float(g) for g in gimbal()]

    def step(self) -> None:
        """One dark period on: the bearing moved by the rate, the rate decayed; the
        gimbal's angles read now."""
        self.bearing = [b + w for b, w in zip(self.bearing, self.rate, strict=True)]
        self.rate = [w * self.decay for w in self.rate]
        self.gimbal = [float(g) for g in self._gimbal()]
        self.periods_left -= 1

    @property
    def done(self) -> bool:
        """Whether the follow has run :data:`MAX_S`."""
        return self.periods_left < 0.5

    def back_deg(self) -> list[float]:
        """The turn (deg per axis) from the gimbal's axis now back to the last lit bearing."""
        return [b - g for b, g in zip(self.start, self._gimbal(), strict=False)]

    def command(self, rate_now_deg: Sequence[float]) -> list[float]:
        """u per axis (eq. 6: the rate after the coming period changes by u): the predicted
        rate plus :data:`GAIN` of the predicted bearing's offset from the axis."""
        return [w + GAIN * (b - g) - float(r) for w, b, g, r in
                zip(self.rate, self.bearing, self.gimbal, rate_now_deg, strict=False)]
