"""The "circular_scan" estimator: one detector, two axes, an adaptive circular scan.

After Solanki and Tan (Michigan State University), IEEE/ASME Transactions on Mechatronics: an
EKF on a 2-DOF gimbal whose scan stage circles the pointing axis, psi_k = A_k (cos, sin)(2 pi
k / N), with the circle's radius A_k following the filter's uncertainty: wide while the
estimate is poor (the scan must reach the target's side of the response to see the gradient),
small once locked (the scan costs signal: the detector sits A_k off the pointing axis). Pan
only is the special case psi_k = A_k cos(2 pi k / N).

Measurement: one sample V_d,k = x1 * g(theta_k) + v, theta the detector's off-axis angle,
sqrt(a^2 + b^2) with a = phi_p + psi_p, b = phi_t + psi_t (|a| on one axis; small angles).
The response g(theta_deg) and its slope are constructor arguments (default: the paper's cos; a
lens-coupled detector with a narrow field of view falls to zero beyond ~2.9 deg). No two-sample
vector: the circle already moves the detector every period, so each sample carries the
gradient's direction; the filter stays consistent (each sample used once, NIS ~ 1).

Amplitude law: A_k = clip(kappa * sigma_k, a_min, a_max), sigma_k = the largest axis's phi
standard deviation after the update at tick k, smoothed (``amplitude_smoothing``, a fraction
per period) so the scan does not jump. kappa = 2 keeps the target inside the circle at
about 2 sigma; the bounds keep it within the detector's field of view (``a_max_deg``; 1.5 deg
for the 2.9 deg lens) and above the level where the gradient drowns in noise (``a_min_deg``);
near the peak the response is quadratic across a small circle, and with the paper's cos
response the information is weak and the radius stays wide (docs/trackers.md has the
measurements). State and kinematics are ``bearing_ekf``'s; x1 in volts with a relative
random walk.

The gain's walk follows what the samples show (``level_walk``): a Gaussian beam on a swaying
transmitter brightens and dims the link fivefold within seconds, faster than a fixed walk lets
x1 follow, and the lag then reads as misalignment and as fading. Over a whole turn of the
circle the scan's modulation averages out, so the mean V_d of the last N samples, M_k, is the
link's level whatever the phase; the change from the turn before, ln(M_k / M_{k-N}), over N
periods is the mean change per period, and its square, less what the samples' noise puts into
it (var(ln M) = mean(R) / (N M^2) for each mean), is a sample of the per-period relative
variance. Its running mean over one turn (N samples) is the walk's variance per period
whenever it exceeds the fixed ``q_x1_relative``. Both turns must have a sample every period
(a period without one starts the count again). On a steady link (the abstract model, a still
transmitter) the estimate is about zero and the fixed walk stands.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.shapes import DEG
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.bearing_ekf import MAX_REJECTIONS, BearingEKF, _floats, _pair
from uwoc_mj.tracking.registry import (
    TRACKERS,
    TrackerConfig,
    TrackerContext,
    TrackerKind,
    Vec3,
    fading_param,
    first_r,
    first_x1,
    r_diag_param,
    x0_param,
)
from uwoc_mj.tracking.supervisor import as_defined

#: Relative variance per control period of the gain's random walk in the embodied filter,
#: the floor under the walk the samples' level shows (``level_walk``): it stands before the
#: first two turns of samples and on a steady link. A Gaussian beam on a swaying transmitter
#: changes the received gain by up to 30 % a second (docs/trackers.md compares values).
EMBODIED_GAIN_WALK = 3e-3

#: A remembered sample's level (V) and its noise variance (V^2), ``_observe_level``'s entries.
_LEVEL, _VARIANCE = operator.itemgetter(0), operator.itemgetter(1)


def cos_response(theta_deg: float) -> float:
    return math.cos(theta_deg * DEG)


def cos_response_slope(theta_deg: float) -> float:
    return -math.sin(theta_deg * DEG) * DEG


#: Samples per turn of the circle.
POINTS_PER_CIRCLE = 8
#: The response level the circle's smallest radius sits at: a 10 % (0.46 dB) signal cost
#: buys a slope that tells the direction of the target.
EDGE_RESPONSE = 0.9


def edge_radius_deg(response: Callable[[float], float], half_fov_deg: float,
                    reach_deg: float) -> float:
    """The smallest off-axis angle where ``response`` falls to :data:`EDGE_RESPONSE`, at most
    0.9 of the half field of view and the scan stage's reach (bisection)."""
    top = min(0.9 * half_fov_deg, reach_deg)
    if response(top) > EDGE_RESPONSE:
        return top
    return falls_to_deg(response, EDGE_RESPONSE, top)


def falls_to_deg(response: Callable[[float], float], level: float, top_deg: float) -> float:
    """The smallest off-axis angle in [0, ``top_deg``] where ``response`` is at or under
    ``level`` (bisection, 50 halvings; ``response(top_deg)`` is at or under it)."""
    lo, hi = 0.0, top_deg
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if response(mid) > level else (lo, mid)
    return hi


@TRACKERS.register("circular_scan")
class CircularScanEKF(BearingEKF, TrackerKind):
    """EKF on [x1, (phi, omega, alpha) per axis] with an adaptive circular scan.

    Keyword arguments: ``response(theta_deg)`` (relative, 1 on axis) and
    ``response_slope(theta_deg)`` (per degree); ``r`` (V^2); ``n_axes`` (2, or 1 for pan
    only); ``points_per_circle`` N; ``kappa``, ``a_min_deg``, ``a_max_deg``,
    ``amplitude_smoothing``; ``order``, ``alpha_decay``; ``x1_0``, ``p0_x1``,
    ``q_x1_relative``; ``level_walk`` (the walk follows the samples' level, module
    docstring); ``p0_angle``, ``q_angle``; ``rate_limit_deg``; ``gate``.

    ``amplitude_deg`` is the scan's current radius; :meth:`scan_deg` (k) the stage's target.
    """

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        x0: Vec3 = x0_param()
        r_diag: tuple[float, float] = r_diag_param()
        fading: str = fading_param()

    #: Its bearing-acceleration estimate comes from a detector that the circle moves every
    #: period, and is noisy: half its feed-forward (docs/trackers.md, Controllers, compares).
    alpha_feedforward = 0.5
    reacquires_on_first_light = True
    #: Its response model covers the field of view's edge: a dark sample is a measurement.
    uses_dark_samples = True

    @classmethod
    def first_light_periods(cls, config, n_axes: int) -> int:
        return POINTS_PER_CIRCLE

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> CircularScanEKF:
        """Through the receiver's own response, the radius never below where that response
        has a slope (:func:`edge_radius_deg`: a focused lens is flat inside its field of view)
        and at most half the half field of view unless the edge is farther; no innovation gate
        (a target that speeds up must not be gated out)."""
        edge = edge_radius_deg(context.response, context.half_fov_deg, context.scan_reach_deg)
        a_min = max(0.3, edge)
        tracker = cls(n_axes=context.n_axes, x1_0=first_x1(config), r=first_r(config),
                   rate_limit_deg=context.rate_limit_deg, response=context.response,
                   response_slope=context.response_slope, a_min_deg=a_min,
                   a_max_deg=max(a_min, min(10.0, 0.5 * context.half_fov_deg)),
                   q_x1_relative=EMBODIED_GAIN_WALK, encoder_step_deg=context.encoder_step_deg)
        tracker.use_fading(config.fading, context.scintillation_index)
        return tracker

    def __init__(self, *, response: Callable[[float], float] = cos_response,
                 response_slope: Callable[[float], float] = cos_response_slope,
                 r: float = 1e-3, n_axes: int = 2, points_per_circle: int = POINTS_PER_CIRCLE,
                 kappa: float = 2.0, a_min_deg: float = 0.3, a_max_deg: float = 10.0,
                 amplitude_smoothing: float = 0.1, order: int = 2,
                 alpha_decay: float = 0.98, x1_0: float = 5.0, p0_x1: float = 1.0,
                 q_x1_relative: float = 1e-5, level_walk: bool = True,
                 p0_angle: Sequence[float] = (4.0, 0.1, 1e-3),
                 q_angle: Sequence[float] = (1e-3, 1e-5, 1e-6), rate_limit_deg: float = 27.5,
                 gate: float = 0.0, x0_phi: Sequence[float] = (0.0, 0.0),
                 encoder_step_deg: float = 0.0) -> None:
        if not 0 < a_min_deg <= a_max_deg:
            raise ValueError(f"need 0 < a_min_deg <= a_max_deg, got {a_min_deg}, {a_max_deg}")
        if points_per_circle < 3:
            raise ValueError(f"points_per_circle must be >= 3, got {points_per_circle}")
        self.response, self.response_slope = response, response_slope
        self.r = float(r)
        self.points_per_circle = int(points_per_circle)
        self.kappa, self.a_min_deg, self.a_max_deg = float(kappa), float(a_min_deg), float(
            a_max_deg)
        self.amplitude_smoothing = float(amplitude_smoothing)
        self.level_walk = bool(level_walk)
        super().__init__(n_axes=n_axes, order=order, alpha_decay=alpha_decay, x0_gain=x1_0,
                         p0_gain=p0_x1, q_gain=q_x1_relative, p0_angle=p0_angle,
                         q_angle=q_angle, rate_limit_deg=rate_limit_deg,
                         q_gain_relative=True, x0_phi=x0_phi, gate=gate,
                         encoder_step_deg=encoder_step_deg)
        self._i_phi = tuple(self.i_phi)  # for the kernel's circular_step

    @property
    def _one_call_fits(self) -> bool:
        """Whether the one call may stand in for this object's Q, terms and measurement
        (:data:`_ONE_CALL_METHODS`): none of them a subclass's own, replaced on the class or
        set on the object (``supervisor.as_defined``); else the steps compute them."""
        return as_defined(self, _ONE_CALL_METHODS)

    #: On the kernel, with the gain known: a period in one call (``circular_step``: Q's gain
    #: entry, the prediction, eq. 6's saturated rate, the terms through the response and the
    #: update), else BearingEKF's steps (the tests compare the two).
    step_in_one_call = True

    def _step(self, reading, u_prev) -> None:
        """On the kernel, with the gain known: the period's arithmetic in one ``circular_step``
        call, then :meth:`_measure`'s bookkeeping (the fading, the level's walk, the radius);
        else, for a subclass's own terms, Q or measurement, or for u_prev, the gimbal's rate
        or the scan not tuples or lists of floats, BearingEKF's steps (the reference, the
        same bits)."""
        native = self._native
        if (native is None or not self.step_in_one_call or self._gain_unknown
                or not self._one_call_fits):
            super()._step(reading, u_prev)
            return
        noise = self.r + reading.extra_variance
        got = native[10](
            self.n_axes, self._started, self._q_gain, self.level_walk, self._level_walk,
            self.F, self.G, self._q_now, self._i_phi, self.z, self.P, u_prev,
            reading.gimbal_rate_deg, reading.psi_deg, self.rate_limit_deg, reading.v_d, noise,
            self.fading_variance(), reading.dark,
            self.gate if self.gate and self._rejections < MAX_REJECTIONS else 0.0,
            self.response, self.response_slope)
        if got is None:  # not floats: _floats' conversions
            super()._step(reading, u_prev)
            return
        self._log_likelihood, self._likelihood_of = 0.0, None
        status, nis, y0, s00, logdet, predicted, fading, self._g_prev, self._g_next = got
        self._kernel_status(status, nis, y0, s00, logdet, 1)
        if not reading.dark:
            self._learn_fading(fading, predicted)
        self._observe_level(reading.v_d, noise)
        self._adapt()
        self._started = True

    def reset(self) -> None:
        # V_d (V) and its noise variance (V^2) of the last two turns' periods (None: a period
        # without a sample), and the walk they show (relative variance per period).
        self._levels: list[tuple[float, float] | None] = []
        self._level_walk, self._level_samples = 0.0, 0
        super().reset()

    def _reset_measurement(self) -> None:
        if not self._started:
            self.amplitude_deg = self._target_amplitude()

    def _q_gain_now(self) -> float:
        """Bearing_ekf's Q on the gain, at least the walk the samples' level shows."""
        q_gain = super()._q_gain_now()
        if self.level_walk:
            q_gain = max(q_gain, self._level_walk * max(abs(self.z.item(0)), 1e-3) ** 2)
        return q_gain

    def _observe_level(self, v_d: float | None, variance: float) -> None:
        """One period's V_d (None: no sample) and its noise variance into the estimate of the
        level's relative walk per period (module docstring)."""
        n = self.points_per_circle
        levels = self._levels
        levels.append(None if v_d is None else (max(float(v_d), 0.0), float(variance)))
        del levels[: -2 * n]
        if len(levels) < 2 * n or None in levels:
            return
        old, new = levels[:n], levels[n:]  # each summed in order, in C (map, sum)
        m_old = sum(map(_LEVEL, old)) / n
        m_new = sum(map(_LEVEL, new)) / n
        if not (m_old > 0.0 and m_new > 0.0):
            return
        noise = (sum(map(_VARIANCE, old)) / (m_old * m_old)
                 + sum(map(_VARIANCE, new)) / (m_new * m_new)) / (n * n)
        change = math.log(m_new / m_old) / n  # per period
        sample = max(0.0, change * change - noise / (n * n))
        self._level_samples += 1
        self._level_walk += (sample - self._level_walk) / min(self._level_samples, n)

    def _target_amplitude(self) -> float:
        # sqrt of the largest variance: the largest std, without numpy's calls
        i_phi, p = self.i_phi, self.P
        sigma = math.sqrt(max(p.item(i_phi[0], i_phi[0]), p.item(i_phi[1], i_phi[1]))
                          if len(i_phi) == 2 else max(p.item(i, i) for i in i_phi))
        return min(self.a_max_deg, max(self.a_min_deg, self.kappa * sigma))

    def scan_deg(self, k: int) -> tuple[float, float]:
        """(psi_pan, psi_tilt) at tick k on the circle of the current radius."""
        w = 2.0 * math.pi * k / self.points_per_circle
        a = self.amplitude_deg
        if self.n_axes == 1:
            return a * math.cos(w), 0.0
        return a * math.cos(w), a * math.sin(w)

    def compiled_period(self) -> tuple | None:
        """The supervisor's steady period in one call around this tracker's :meth:`step`
        (``kalman_native.steady_period``: ``period.c``), the step itself too: ``period.c``'s
        ``own_step`` does :meth:`step`'s one call and its bookkeeping (:meth:`_step`:
        ``_kernel_status``, ``_learn_fading`` and the fading estimator's ``update``,
        :meth:`_observe_level`, :meth:`_adapt`) and the export x with the supervisor's
        views of it, in each period where the methods it stands in for
        (:data:`_STEP_METHODS`, ``kalman_native.ESTIMATOR_METHODS``) are the classes' own
        (``supervisor.as_defined``, asked in C every period) and :meth:`_step` would take
        its one call; else it calls :meth:`step` (the reference, the same numbers:
        tests/test_paper_period.py)."""
        return kalman_native.steady_period(self, kalman_native.own_step(
            kalman_native.OWN_CIRCULAR, _STEP_METHODS, MAX_REJECTIONS))

    def scan_key(self) -> tuple[float, int]:
        """What :meth:`scan_deg`'s pattern is made from: the circle's radius and points."""
        return self.amplitude_deg, self.points_per_circle

    def _off_axis(self, z: np.ndarray, psi: np.ndarray) -> tuple[float, list[float]]:
        """The off-axis angle (deg) and phi + psi per axis, in floats."""
        if isinstance(z, np.ndarray):
            z = z.tolist()
        ang = [z[i] + psi[a] for a, i in enumerate(self.i_phi)]
        return math.sqrt(sum(a * a for a in ang)), ang

    def terms(self, z, psi) -> tuple[float, list[float]]:
        """h (V) and its Jacobian row in Python floats, from ``z`` (an array or a list of
        floats): x1 g(theta), and (g, x1 g'(theta) (phi + psi) / theta per axis)."""
        if isinstance(z, np.ndarray):
            z = z.tolist()
        if self.n_axes != 2:
            return self._axis_terms(z, psi)
        # Two axes, _axis_terms written out (the same operations: _off_axis's sum starts from
        # 0, which adds nothing to a square).
        pan_i, tilt_i = self.i_phi
        pan, tilt = z[pan_i] + psi[0], z[tilt_i] + psi[1]
        theta = math.sqrt(pan * pan + tilt * tilt)
        g = self.response(theta)
        row = [0.0] * self.n
        row[0] = g
        if theta > 1e-9:
            d = z[0] * self.response_slope(theta) / theta
            row[pan_i], row[tilt_i] = d * pan, d * tilt
        return z[0] * g, row

    def _axis_terms(self, z: list[float], psi) -> tuple[float, list[float]]:
        """:meth:`terms` for any number of axes, a loop over them."""
        theta, ang = self._off_axis(z, psi)
        g = self.response(theta)
        row = [0.0] * self.n
        row[0] = g
        if theta > 1e-9:
            d = z[0] * self.response_slope(theta) / theta
            for a, i in enumerate(self.i_phi):
                row[i] = d * ang[a]
        return z[0] * g, row

    def h(self, z: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return np.array([self.terms(z, psi)[0]])

    def _unit_response(self, reading) -> float:
        return self.response(self._off_axis(self.z, _pair(reading.psi_deg, self.n_axes))[0])

    def jacobian(self, z: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return np.array([self.terms(z, psi)[1]])

    def _measure(self, reading) -> None:
        psi = _floats(reading.psi_deg, self.n_axes)
        if self._native is not None:
            predicted, row = self.terms(self.z, psi)
        else:
            predicted = float(self.h(self.z, psi)[0])
        fading = self.fading_variance() * predicted * predicted  # sigma_I^2 (x1 g)^2
        r = self.r + reading.extra_variance + fading
        # A dark sample says where the transmitter is not: the gain is not corrected by it.
        if self._native is not None:
            self._update_native(row, (float(reading.v_d) - predicted,), (r,), reading.dark)
        else:
            self._update(np.array([reading.v_d]), lambda z: self.h(z, psi),
                         lambda z: self.jacobian(z, psi), np.array([[r]]),
                         hold_gain=reading.dark)
        if not reading.dark:
            self._learn_fading(fading, predicted)
        self._observe_level(reading.v_d, self.r + reading.extra_variance)
        self._adapt()

    def _adapt(self) -> None:
        self.amplitude_deg += self.amplitude_smoothing * (self._target_amplitude()
                                                          - self.amplitude_deg)

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        x = super().coast(u_prev, gimbal_rate_deg)
        self._observe_level(None, 0.0)
        self._adapt()
        return x


#: What ``circular_step`` computes in these methods' place (:attr:`CircularScanEKF._one_call_fits`).
_ONE_CALL_METHODS = {name: getattr(CircularScanEKF, name)
                     for name in ("_q_gain_now", "terms", "_measure")}

#: What ``period.c``'s compiled step does in these methods' place
#: (:meth:`CircularScanEKF.compiled_period`), as defined when the module was imported; with
#: :data:`_ONE_CALL_METHODS`, which :attr:`CircularScanEKF._one_call_fits` asks of.
_STEP_METHODS = {name: getattr(CircularScanEKF, name) for name in (
    "step", "_step", "_kernel_status", "_learn_fading", "fading_variance", "x", "_x_floats",
    "_x_floats_of", "x1_of_gain", "axis_floats", "_observe_level", "_adapt",
    "_target_amplitude", "_one_call_fits", *_ONE_CALL_METHODS)}
