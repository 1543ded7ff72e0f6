"""The "target_motion" estimator: the paper's sensor and scan, with the target's motion and a
fading-proof gain.

Measurement: the paper's (one photodiode, the paper's 20-angle scan, V_d = x1 cos(phi + psi),
eq. 7; with two axes cos(a) cos(b) as in ``two_axis_ekf``) and its two-sample vector y_k from
V_d,k and V_d,k-1 (eqs. 13-15), written in the logarithm:

    y_k = [ln V_d,k,  ln V_d,k - ln V_d,k-1]
    h   = [l_k + ln cos(phi_k + psi_k),  ln cos(phi_k + psi_k) - ln cos(phi_{k-1} + psi_{k-1})]

with l = ln x1 and phi_{k-1} written in x_k through the kinematics (as eq. 15 does):
phi_{k-1} = phi_k - g_{k-1} + omega_{k-1}, omega_{k-1} = omega_k - alpha_k / rho.

Kinematics (``bearing_ekf``): the gimbal's own rate g is a known input from its encoder and the
line of sight's bearing rate omega (and its change alpha) are states, so the filter follows a
moving transmitter and the controller feeds its motion forward instead of lagging it.

Why the log gain (fading): turbulence and partial blockage multiply the signal, so they add to
ln V_d, and the log-normal fading of ``optics/turbulence`` is a Gaussian process in l. In ln
V_d a change of the gain moves every sample by the same amount, while a change of phi moves ln
V_d by only tan(phi + psi) * pi/180 per degree (0.003 per degree at the scan's 10 degrees). The
angle information of the paper's scan is weak (about 0.08 per deg^2 per sample at R = 0.001
V^2), so the gain must be steady for the filter to see phi at all: a random walk of l fast
enough to absorb fading (q_gain = 2e-3, 4.5 % per period) lets the gain explain the scan's 1.5
% modulation too, and phi is lost in the sway (docs/trackers.md has the measurements behind
this paragraph). So l's random walk is slow (``q_gain`` = 1e-7) and a *jump* is detected
instead: when the level row's normalised innovation squared exceeds ``jump_gate`` (chi-square,
1 dof; 16 by default, a false alarm every ~16000 periods), the gain's variance is raised by the
squared innovation (the dimming is absorbed by l, not by phi: an angle would need tens of
degrees to move ln V_d that much) and the ratio row is dropped for that update (the jump fell
between its two samples). In the paper's V_d form the same dimming is shared between x1 and phi
by their variances and read as a swing of phi. Continuous turbulence is not solved: add
:func:`fading_q_log` to ``q_gain`` and phi coasts on the motion model, but the scan's 1.5 %
modulation is buried by scintillation (an AR(1) fading state does not help). The ratio row
carries the angle information free of the gain; its noise adds the change of l between the two
samples (q_gain) to both samples' noise. The noise of ln V_d is R / V_d^2 (first order), from
the predicted V_d.

Units: x1 in V (exported as exp(l)), angles in degrees, rates per control period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.shapes import DEG
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.bearing_ekf import MAX_REJECTIONS, BearingEKF, _floats, _pair
from uwoc_mj.tracking.fading import fading_mode
from uwoc_mj.tracking.paper_ekf import SCAN_SEQUENCE_DEG, scan_angle_deg
from uwoc_mj.tracking.readings import REFERENCE_X1_V
from uwoc_mj.tracking.registry import (
    TRACKERS,
    TrackerConfig,
    TrackerContext,
    TrackerKind,
    Vec3,
    fading_param,
    first_r,
    first_x1,
    q_diag_param,
    r_diag_param,
    x0_param,
)
from uwoc_mj.tracking.two_axis_ekf import QUARTER_PERIOD_STEPS

#: Below this V_d (volts) the logarithm is meaningless: the step only predicts.
V_FLOOR = 1e-3


def fading_q_log(scintillation_index: float, coherence_time_s: float, period_s: float) -> float:
    """Per-period variance of ln(fading) for log-normal fading (optics/turbulence's model):
    (1 - rho^2) ln(1 + sigma_I^2), rho = exp(-T / tau_c). Add it to ``q_gain``."""
    if scintillation_index <= 0.0:
        return 0.0
    rho = math.exp(-period_s / coherence_time_s)
    return (1.0 - rho * rho) * math.log1p(scintillation_index)


def _log_cos(a_deg: float) -> tuple[float, float]:
    """ln cos(a) and its derivative in a (per degree)."""
    a_rad = a_deg * DEG
    c = math.cos(a_rad)
    if c < 1e-6:  # max(c, 1e-6), without the call (NaN stays NaN)
        c = 1e-6
    return math.log(c), -math.tan(a_rad) * DEG


def _quadratic(h: list[float], p: list[list[float]]) -> float:
    """h' P h in floats (h a row, P square; zero entries of h skipped), each row's sum in
    order."""
    nonzero = [a for a, ha in enumerate(h) if ha]
    total = 0.0
    for a in nonzero:
        row = p[a]
        inner = 0.0
        for b in nonzero:
            inner += row[b] * h[b]
        total += h[a] * inner
    return total


class TargetMotionEKF(BearingEKF):
    """EKF on [l = ln x1, (phi, omega, alpha) per axis] with the two-sample log measurement.

    Arguments (all keyword): ``n_axes`` 1 (pan) or 2 (pan, tilt); ``order`` 1 or 2 (alpha);
    ``alpha_decay`` rho; ``x1_0`` (V) and ``p0_log`` (variance of ln x1); ``q_gain`` (variance
    of ln x1's change per period; add :func:`fading_q_log` for turbulence); ``p0_angle``,
    ``q_angle`` (phi, omega, alpha); ``r`` (R of V_d, V^2); ``rate_limit_deg`` (deg/period);
    ``scan_sequence`` (degrees, the paper's by default) and ``tilt_phase_steps``; ``gate``
    (chi-square gate on the whole update, 0: off); ``jump_gate`` (gain-jump detection, 0:
    off). ``jumped`` says whether this update detected a jump of the gain;
    ``encoder_step_deg`` (``bearing_ekf``).

    :meth:`step` takes a Reading (v_d, psi_deg, gimbal_rate_deg, extra_variance) and u_prev;
    :meth:`coast` predicts only. :meth:`scan_deg` is the scan stage's target at tick k.
    """

    def __init__(self, *, n_axes: int = 1, order: int = 2, alpha_decay: float = 0.98,
                 x1_0: float = 5.0, p0_log: float = 0.25, q_gain: float = 1e-7,
                 p0_angle: Sequence[float] = (100.0, 0.01, 1e-4),
                 q_angle: Sequence[float] = (1e-8, 1e-8, 1e-5), r: float = 1e-3,
                 rate_limit_deg: float = 27.5,
                 scan_sequence: Sequence[float] = SCAN_SEQUENCE_DEG,
                 tilt_phase_steps: int = QUARTER_PERIOD_STEPS, gate: float = 0.0,
                 jump_gate: float = 16.0, two_sample: bool = True,
                 x0_phi: Sequence[float] = (0.0, 0.0), encoder_step_deg: float = 0.0) -> None:
        if x1_0 is not None and x1_0 <= 0:
            raise ValueError(f"x1_0 must be positive (V), got {x1_0}")
        self.r = float(r)
        self.jump_gate = float(jump_gate)
        self.two_sample = bool(two_sample)
        self.scan_sequence = tuple(float(s) for s in scan_sequence)
        self.tilt_phase_steps = int(tilt_phase_steps)
        super().__init__(n_axes=n_axes, order=order, alpha_decay=alpha_decay,
                         x0_gain=None if x1_0 is None else math.log(x1_0), p0_gain=p0_log,
                         q_gain=q_gain,
                         p0_angle=p0_angle, q_angle=q_angle, rate_limit_deg=rate_limit_deg,
                         q_gain_relative=False, x0_phi=x0_phi, gate=gate,
                         encoder_step_deg=encoder_step_deg)
        self._i_phi = tuple(self.i_phi)  # for the kernel's target_measure

    log_gain = True
    #: On the kernel: the terms, the gain-jump test and the update of a sample in one call
    #: (``target_measure``), else in the three steps below it (the tests compare the two).
    measure_in_one_call = True

    def x1_of_gain(self, gain: float) -> float:
        return math.exp(gain)

    def gain_of_x1(self, x1: float) -> float:
        return math.log(x1)

    def _unit_response(self, reading) -> float:
        psi = _pair(reading.psi_deg, self.n_axes)
        z = self.z.copy()
        z[0] = 0.0
        return math.exp(self.h(z, psi, None, self._g_prev)[0])

    # The scan's sequence and the tilt's phase: replacing either makes :meth:`scan_deg`'s
    # table of one cycle again (the tracker's scan runs every period).
    @property
    def scan_sequence(self) -> Sequence[float]:
        return self._scan_sequence

    @scan_sequence.setter
    def scan_sequence(self, value: Sequence[float]) -> None:
        self._scan_sequence, self._scan_pairs = value, None

    @property
    def tilt_phase_steps(self) -> int:
        return self._tilt_phase_steps

    @tilt_phase_steps.setter
    def tilt_phase_steps(self, value: int) -> None:
        self._tilt_phase_steps, self._scan_pairs = value, None

    def scan_deg(self, k: int) -> tuple[float, float]:
        """(psi_pan, psi_tilt) at tick k: the paper's sequence; tilt a quarter period ahead
        (:meth:`scan_pair`'s, read from a table of one cycle: the sequence repeats, and so
        does the tilt's shifted copy of it)."""
        pairs = self._scan_pairs
        if pairs is None:
            pairs = self._scan_pairs = tuple(
                self.scan_pair(j) for j in range(len(self._scan_sequence)))
        return pairs[k % len(pairs)]

    def scan_pair(self, k: int) -> tuple[float, float]:
        """:meth:`scan_deg` at tick k computed, not read from the table (its reference)."""
        pan = scan_angle_deg(self._scan_sequence, k)
        if self.n_axes == 1:
            return pan, 0.0
        return pan, scan_angle_deg(self._scan_sequence, k + self._tilt_phase_steps)

    def scan_key(self) -> tuple:
        """What :meth:`scan_deg`'s pattern is made from: the sequence and the tilt's phase."""
        return tuple(self._scan_sequence), self._tilt_phase_steps

    def _reset_measurement(self) -> None:
        self.jumped = False
        self._prev = None  # (ln V_d, psi, r_log) of the previous sample

    # ---- measurement model (public for the tests' finite differences) ----------------------
    def _prev_angles(self, z: np.ndarray, psi_prev: np.ndarray, g_prev: np.ndarray):
        """phi_{k-1} + psi_{k-1} per axis and its derivative in (phi, omega, alpha)."""
        if isinstance(z, np.ndarray):
            z = z.tolist()  # floats: indexing an array gives slower numpy scalars
        out = []
        for a in range(self.n_axes):
            i = self.i_phi[a]
            omega_prev = z[i + 1] - (z[i + 2] / self.alpha_decay if self.order == 2 else 0.0)
            out.append(z[i] - g_prev[a] + omega_prev + psi_prev[a])
        return out

    def h(self, z: np.ndarray, psi: np.ndarray, psi_prev: np.ndarray | None,
          g_prev: np.ndarray) -> np.ndarray:
        """The predicted y_k (one row without a previous sample)."""
        if isinstance(z, np.ndarray):
            z = z.tolist()
        now = sum(_log_cos(z[self.i_phi[a]] + psi[a])[0] for a in range(self.n_axes))
        rows = [z[0] + now]
        if psi_prev is not None:
            prev = sum(_log_cos(b)[0] for b in self._prev_angles(z, psi_prev, g_prev))
            rows.append(now - prev)
        return np.array(rows)

    def jacobian(self, z: np.ndarray, psi: np.ndarray, psi_prev: np.ndarray | None,
                 g_prev: np.ndarray) -> np.ndarray:
        if isinstance(z, np.ndarray):
            z = z.tolist()
        first = [0.0] * self.n
        first[0] = 1.0
        for a in range(self.n_axes):
            first[self.i_phi[a]] = _log_cos(z[self.i_phi[a]] + psi[a])[1]
        if psi_prev is None:
            return np.array([first])
        second = list(first)
        second[0] = 0.0
        for a, b in enumerate(self._prev_angles(z, psi_prev, g_prev)):
            d = _log_cos(b)[1]
            i = self.i_phi[a]
            second[i] -= d
            second[i + 1] -= d
            if self.order == 2:
                second[i + 2] += d / self.alpha_decay
        return np.array([first, second])

    def terms(self, z: list[float], psi, psi_prev, g_prev) -> tuple[list, list]:
        """:meth:`h` and :meth:`jacobian` at once in Python floats, the same operations (so
        the same bits): (h's rows, the Jacobian's rows flattened), for the kernel."""
        now, first = self._now_terms(z, psi)
        if psi_prev is None:
            return [z[0] + now], first
        return self._with_previous(z, now, first, psi_prev, g_prev)

    def _now_terms(self, z: list[float], psi) -> tuple[float, list]:
        """The sum of ln cos over the axes at this sample, and h's first Jacobian row."""
        i_phi = self.i_phi
        first = [0.0] * self.n
        first[0] = 1.0
        now = 0
        for a in range(self.n_axes):
            value, slope = _log_cos(z[i_phi[a]] + psi[a])
            now = now + value
            first[i_phi[a]] = slope
        return now, first

    def _with_previous(self, z: list[float], now: float, first: list, psi_prev,
                       g_prev) -> tuple[list, list]:
        """:meth:`terms` with the previous sample, from :meth:`_now_terms`' results."""
        i_phi = self.i_phi
        second = list(first)
        second[0] = 0.0
        prev = 0
        for a, b in enumerate(self._prev_angles(z, psi_prev, g_prev)):
            value, d = _log_cos(b)
            prev = prev + value
            i = i_phi[a]
            second[i] -= d
            second[i + 1] -= d
            if self.order == 2:
                second[i + 2] += d / self.alpha_decay
        return [z[0] + now, now - prev], first + second

    def _measure_native(self, psi, y_now: float, fading: float, extra: float) -> None:
        """:meth:`_measure`'s kernel path after the sample's log and the fading: the terms,
        the gain-jump test, R and the update in one call (``kalman.c``'s
        ``uwoc_kalman_target_measure``)."""
        prev = self._prev
        gate = self.gate if self.gate and self._rejections < MAX_REJECTIONS else 0.0
        status, level, r_now, jumped, nis, y0, s00, logdet, rows = self._native[4](
            self.z, self.P, self.order, self.alpha_decay, self._i_phi, psi, y_now,
            self.r + extra, fading, V_FLOOR, self.jump_gate if self._started else 0.0, prev,
            self._g_prev, self._q_gain_now() if prev is not None else 0.0, gate, DEG)
        self.jumped = bool(jumped)
        self._kernel_status(status, nis, y0, s00, logdet, rows)
        self._learn_fading(fading, 1.0)
        self._prev = (y_now, psi, r_now) if self.two_sample else None

    def _after_one_call(self, got: tuple, at: int, g: tuple[float, ...],
                        u: tuple[float, ...], psi: tuple[float, ...], y_now: float,
                        fading: float) -> None:
        """This model's share of the IMM's ``target_step`` result (``got[at:at + 9]``: the
        status, level, r_now, jumped, NIS, y_0, S_00, log|det S| and rows): the bookkeeping
        :meth:`_step_floats`, :meth:`_advance_floats` and :meth:`_measure_native` do around
        their kernels' calls, in their order."""
        self._log_likelihood, self._likelihood_of = 0.0, None
        lim = self.rate_limit_deg
        self._g_prev = g
        if self.n_axes == 2:
            self._g_next = (min(max(g[0] + u[0], -lim), lim), min(max(g[1] + u[1], -lim), lim))
        else:
            self._g_next = (min(max(g[0] + u[0], -lim), lim),)
        self.jumped = bool(got[at + 3])
        self._kernel_status(got[at], got[at + 4], got[at + 5], got[at + 6], got[at + 7],
                            got[at + 8])
        self._learn_fading(fading, 1.0)
        self._prev = (y_now, psi, got[at + 2]) if self.two_sample else None
        self._started = True

    def _measure(self, reading, psi: tuple[float, ...] | None = None) -> None:
        """The update of ``reading``; ``psi``: its scan angles as ``_floats`` gives them (None:
        converted here)."""
        if psi is None:
            psi = _floats(reading.psi_deg, self.n_axes)
        if reading.v_d < V_FLOOR:
            self.nis, self.rejected = math.nan, False
            self._prev = None
            return
        y_now = math.log(reading.v_d)
        # Turbulence adds about ln(1 + sigma_I^2) to the variance of ln V_d (log-normal h);
        # estimated, it is the innovations' excess in log units (signal 1).
        fading = (self._fading_est.value if self._fading_est is not None
                  else math.log1p(self._fading_told))
        native = self._native is not None
        if native and self.measure_in_one_call:  # target_measure: the same bits as below
            self._measure_native(psi, y_now, fading, reading.extra_variance)
            return
        g_prev = self._g_prev
        if native:  # h's first row and its Jacobian in floats (terms: the same bits)
            z = self.z.tolist()
            now, first = self._now_terms(z, psi)
            level = z[0] + now
        else:
            level = float(self.h(self.z, psi, None, g_prev)[0])
        v_hat = math.exp(level)
        r_now = (self.r + reading.extra_variance) / max(v_hat, V_FLOOR) ** 2 + fading
        self.jumped = False
        if self.jump_gate and self._started:
            h_row = first if native else self.jacobian(self.z, psi, None, g_prev)[0].tolist()
            nu = y_now - level
            s_level = _quadratic(h_row, self.P.tolist()) + r_now
            if nu * nu / s_level > self.jump_gate:
                self.P[0, 0] += nu * nu
                self.jumped = True
                self._prev = None
        if native:  # floats to the kernel, no arrays (z is unchanged since _now_terms)
            if self._prev is None:
                self._update_native(first, (y_now - level,), (r_now,), False)
            else:
                y_prev, psi_prev, r_prev = self._prev
                hx, H = self._with_previous(z, now, first, psi_prev, g_prev)  # noqa: N806
                q_l = self._q_gain_now()  # Q's gain entry, without building Q
                self._update_native(H, (y_now - hx[0], (y_now - y_prev) - hx[1]),
                                    (r_now, r_now, r_now, r_now + r_prev + q_l), False)
            self._learn_fading(fading, 1.0)
            self._prev = (y_now, psi, r_now) if self.two_sample else None
            return
        if self._prev is None:
            y = np.array([y_now])
            R = np.array([[r_now]])  # noqa: N806
            psi_prev = None
        else:
            y_prev, psi_prev, r_prev = self._prev
            y = np.array([y_now, y_now - y_prev])
            q_l = self._q_gain_now()
            R = np.array([[r_now, r_now], [r_now, r_now + r_prev + q_l]])  # noqa: N806
        self._update(y, lambda z: self.h(z, psi, psi_prev, g_prev),
                     lambda z: self.jacobian(z, psi, psi_prev, g_prev), R)
        self._learn_fading(fading, 1.0)
        self._prev = (y_now, psi, r_now) if self.two_sample else None


@TRACKERS.register("target_motion")
class TargetMotionIMM(TrackerKind):
    """Two :class:`TargetMotionEKF` models mixed by an interacting multiple model (IMM).

    Why: one model cannot serve both kinds of target. A steady model (the bearing rate a slow
    random walk, ``q_omega`` = 1e-5, no acceleration) averages the scan's weak information
    over many periods and wins on a static, crossing or random-walk target; a manoeuvring
    model (acceleration alpha with ``q_alpha`` = 1e-5) follows a sway without lag but is noisier
    on a steady target. Measured on the abstract loop (``tracking/abstract.py``, R = 0.001
    V^2, 0.1 s, LQR Q = (30, 1, 0), R = 10, RMS phi over the second half of 60 s, 6 seeds):
    the steady model alone 0.75 deg on a 0.1 m/s crossing at 5 m but 3.66 on the 0.4 m / 12 s
    sway; the manoeuvring one 1.64 and 1.81; the IMM (``p_stay`` = 0.999) 0.85 and 1.82, and
    0.95 on a random-walk bearing (the paper's EKF + LQR: 0.93, 3.69, 1.02). The IMM runs both
    on every reading, weighs them by their likelihoods (Markov switching, ``p_stay`` per
    period) and exports the mixture, in the layout of ``bearing_ekf`` with order 2
    (x = [x1, phi, phidot, omega, alpha] per axis).

    Keyword arguments go to both models (``n_axes``, ``r``, ``scan_sequence``, ...);
    ``steady`` and ``manoeuvre`` override per model. ``mu`` holds the model probabilities.
    """

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        x0: Vec3 = x0_param()
        q_diag: Vec3 = q_diag_param()
        r_diag: tuple[float, float] = r_diag_param()
        #: The paper's triangle at the scan stage's full +-20 deg: the cos response's slope
        #: grows with the scan angle (docs/trackers.md measures what the wider scan gains).
        scan_deg: tuple[float, ...] = param(
            tuple(2.0 * a for a in SCAN_SEQUENCE_DEG), lo=-20.0, hi=20.0, nonempty=True,
            doc="scan angles psi_k (deg), used cyclically (default: Section 3's triangle at "
            "+-20)")
        fading: str = fading_param()

    reacquires_on_first_light = True
    #: x1's log gain walks by q_diag[0] / x1_0^2 a period from the first light's x1: a docking
    #: approach's level outgrows it (docs/design.md, "The paper's filter on a docking
    #: approach": RMS 6.8-14.4 deg at a level 4.8-100x, the still gimbal 3.01).
    learns_level_once = True

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> TargetMotionIMM:
        """The gain's random walk in log units: the paper filter's Q on x1, relative, plus
        the turbulent fading's per-period log-variance when the receiver is told sigma_I^2
        (``fading = "oracle"``): without it the tracker takes the fading for jumps of the gain
        (docs/trackers.md). No innovation gate: a target that speeds up must not be gated
        out."""
        x1_0 = first_x1(config)
        q_gain = config.q_diag[0] / (REFERENCE_X1_V if x1_0 is None else x1_0) ** 2
        treated = fading_mode(config.fading)
        if treated.told:
            q_gain += fading_q_log(context.scintillation_index, context.coherence_time_s,
                                   context.period_s)
        tracker = cls(n_axes=context.n_axes, x1_0=x1_0, r=first_r(config),
                      rate_limit_deg=context.rate_limit_deg, scan_sequence=config.scan_deg,
                      q_gain=q_gain, encoder_step_deg=context.encoder_step_deg)
        if treated.estimated:  # the log-fading's variance from the innovations
            for model in tracker.models:
                model.use_fading("estimated")
        return tracker

    @classmethod
    def start_scan_deg(cls, config: Config, n_axes: int) -> tuple[float, float | None]:
        scan = config.scan_deg
        return scan[0], (scan[QUARTER_PERIOD_STEPS % len(scan)] if n_axes == 2 else None)

    native_missing = staticmethod(kalman_native.missing)

    def __init__(self, *, p_stay: float = 0.999, steady: dict | None = None,
                 manoeuvre: dict | None = None, **common) -> None:
        if not 0.0 < p_stay < 1.0:
            raise ValueError(f"p_stay must be in (0, 1), got {p_stay}")
        s = {"order": 2, "alpha_decay": 0.5, "q_angle": (1e-8, 1e-5, 1e-12),
             "p0_angle": (100.0, 0.01, 1e-6)} | common | (steady or {})
        m = {"order": 2, "alpha_decay": 0.98, "q_angle": (1e-8, 1e-8, 1e-5)} | common | (
            manoeuvre or {})
        self.models = [TargetMotionEKF(**s), TargetMotionEKF(**m)]
        self.p_stay = float(p_stay)
        self.transition = np.array([[p_stay, 1 - p_stay], [1 - p_stay, p_stay]])
        self.mu0 = np.array([0.5, 0.5])
        self._native = self.models[0]._native  # the models' kernel (bearing_ekf's default)
        self._held = None  # the one call's buffers (:meth:`_held_buffers`)
        self.reset()

    #: On the kernel: a period in one call (``target_step``: the mixing, both models'
    #: prediction and one-call measurement, the probabilities and the combination), else in
    #: the steps of :meth:`step` (the tests compare the two).
    step_in_one_call = True

    def use_kernel(self, kernel: str) -> None:
        """Predict, update, mix and combine with ``kernel``: "c" (``kalman.c``, a run's) or
        "numpy" (the reference; ``bearing_ekf.BearingEKF.use_kernel``)."""
        for f in self.models:
            f.use_kernel(kernel)
        self._native = self.models[0]._native

    # The tracker interface, delegated to the manoeuvring model for layout and LQR design.
    @property
    def n_axes(self) -> int:
        return self.models[0].n_axes

    @property
    def order(self) -> int:
        return 2

    def axis_model(self):
        return self.models[1].axis_model()

    def controller_indices(self):
        return self.models[1].controller_indices()

    def axis_view(self, x, axis: int = 0):
        return self.models[1].axis_view(x, axis)

    def axis_floats(self, x, axis: int = 0) -> list[float]:
        return self.models[1].axis_floats(x, axis)

    def scan_deg(self, k: int):
        return self.models[0].scan_deg(k)

    def compiled_period(self) -> tuple | None:
        """The supervisor's steady period in one call around this tracker's :meth:`step`
        (``kalman_native.steady_period``: ``period.c``), the step itself too: ``period.c``'s
        ``target_own_step`` does :meth:`_step_one_call` (the kernel's call, each model's
        ``_after_one_call``, the probabilities) and the export x with the supervisor's views
        of it, in each period where the methods it stands in for (:data:`_STEP_METHODS`,
        the models' :data:`_MODEL_METHODS`, ``kalman_native.ESTIMATOR_METHODS``) are the
        classes' own (``supervisor.as_defined``, asked in C every period) and
        :meth:`_step_one_call` would take the period; else it calls :meth:`step` (the
        reference, the same numbers: tests/test_paper_period.py)."""
        return kalman_native.steady_period(self, kalman_native.own_step(
            kalman_native.OWN_TARGET, _STEP_METHODS, MAX_REJECTIONS, _MODEL_METHODS, V_FLOOR))

    def scan_key(self) -> tuple:
        return self.models[0].scan_key()

    def reset(self) -> None:
        for f in self.models:
            f.reset()
        self.mu = self.mu0.copy()
        self._combine()
        self.nis, self.nis_dim = math.nan, 0

    def _mix(self) -> None:
        if self._native is not None:
            self._mix_native()
            return
        c = self.transition.T @ self.mu  # predicted model probabilities
        w = (self.transition * self.mu[:, None]) / c[None, :]  # w[i, j] = P(i | j)
        zs = [f.z.copy() for f in self.models]
        ps = [f.P.copy() for f in self.models]
        for j, f in enumerate(self.models):
            z = sum(w[i, j] * zs[i] for i in range(2))
            P = sum(w[i, j] * (ps[i] + np.outer(zs[i] - z, zs[i] - z))  # noqa: N806
                    for i in range(2))
            f.z, f.P = z, P
        self._c = c

    def _mix_native(self) -> None:
        """:meth:`_mix` with the probabilities in floats and the moments in ``kalman.c``
        (each model's z and P in place)."""
        (t00, t01), (t10, t11) = self.transition.tolist()
        m0, m1 = self.mu.tolist()
        c0, c1 = t00 * m0 + t10 * m1, t01 * m0 + t11 * m1
        w = np.array([[t00 * m0 / c0, t01 * m0 / c1], [t10 * m1 / c0, t11 * m1 / c1]])
        a, b = self.models
        zs, ps = [a.z, b.z], [a.P, b.P]
        self._native[2](w, zs, ps, zs, ps)
        self._c = (c0, c1)  # floats (the numpy path's: an array)

    def _combine(self) -> None:
        if self._native is not None:
            a, b = self.models
            n = a.n
            self.z, self.P = np.empty(n), np.empty((n, n))
            self._native[2](self.mu, [a.z, b.z], [a.P, b.P], [self.z], [self.P])
            return
        zs = [f.z for f in self.models]
        self.z = sum(m * z for m, z in zip(self.mu, zs, strict=True))
        self.P = sum(m * (f.P + np.outer(f.z - self.z, f.z - self.z))
                     for m, f in zip(self.mu, self.models, strict=True))

    @property
    def x(self) -> np.ndarray:
        """The mixture's estimate in the manoeuvring model's layout (a new array)."""
        return np.array(self.models[1]._x_floats_of(self.z))

    def x1_hat(self) -> float:
        """:attr:`x`'s first entry, x1 (V), without building x."""
        return self.models[1].x1_of_gain(self.z.item(0))

    def phi_std_deg(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P)[self.models[0].i_phi])

    def step(self, reading, u_prev) -> np.ndarray:
        if self.step_in_one_call and self._native is not None:
            x = self._step_one_call(reading, u_prev)
            if x is not None:
                return x
        self._mix()
        n = self.models[0].n_axes  # the reading's floats once for both models
        g = _floats(reading.gimbal_rate_deg, n)
        u, psi = _floats(u_prev, n), _floats(reading.psi_deg, n)
        for f in self.models:
            f._step_floats(reading, u, g, psi)
        if self._native is not None:  # two models: floats
            a, b = self.models
            l0, l1 = a.log_likelihood, b.log_likelihood
            top = max(l0, l1)
            c0, c1 = self._c
            p0, p1 = c0 * math.exp(l0 - top), c1 * math.exp(l1 - top)
            total = p0 + p1
            self.mu = np.array([p0 / total, p1 / total])
            best = 0 if p0 >= p1 else 1
        else:
            ll = np.array([f.log_likelihood for f in self.models])
            post = self._c * np.exp(ll - ll.max())
            self.mu = post / post.sum()
            best = int(np.argmax(self.mu))
        self.nis, self.nis_dim = self.models[best].nis, self.models[best].nis_dim
        self._combine()
        return self.x

    def _step_one_call(self, reading, u_prev) -> np.ndarray | None:
        """:meth:`step` on the kernel in one ``target_step`` call (kalman.c: the same
        operations in the same order as the steps, so the same bits), then each model's
        bookkeeping as ``_step_floats``, ``_measure_native`` and ``_kernel_status`` keep it;
        None (nothing done) where the steps take the period: a model's gain not yet known,
        a sample below :data:`V_FLOOR`, a model measuring in steps, the gimbal's rate or the
        scan not floats. The mixture's z and P are written in place."""
        a, b = self.models
        v_d = reading.v_d
        if (a._gain_unknown or b._gain_unknown or v_d < V_FLOOR
                or not (a.measure_in_one_call and b.measure_in_one_call)):
            return None
        n = a.n_axes
        g = _floats(reading.gimbal_rate_deg, n)
        u, psi = _floats(u_prev, n), _floats(reading.psi_deg, n)
        y_now = math.log(v_d)
        fading_a = (a._fading_est.value if a._fading_est is not None
                    else math.log1p(a._fading_told))
        fading_b = (b._fading_est.value if b._fading_est is not None
                    else math.log1p(b._fading_told))
        m0, m1 = self.mu.tolist()
        got = self._native[9](
            self._held_buffers(), a._started, b._started, fading_a, fading_b,
            a.gate if a.gate and a._rejections < MAX_REJECTIONS else 0.0,
            b.gate if b.gate and b._rejections < MAX_REJECTIONS else 0.0, a._prev, b._prev,
            m0, m1, g, psi, y_now, reading.extra_variance)
        if got is None:
            return None
        a._after_one_call(got, 3, g, u, psi, y_now, fading_a)
        b._after_one_call(got, 12, g, u, psi, y_now, fading_b)
        best = a if got[0] == 0 else b
        self.mu = np.array(got[1:3])
        self.nis, self.nis_dim = best.nis, best.nis_dim
        return self.x

    def __getstate__(self) -> dict:
        """A copy's state without the held buffers (capsules do not pickle; made again)."""
        return self.__dict__ | {"_held": None}

    def _held_buffers(self) -> tuple:
        """``target_step``'s buffers (kalman_module.c's TARGET_HELD), held
        (``kalman_native.hold``) and made again when an array was rebound (reset,
        start_from, the steps' combination). Each model's constants are read when they are
        made: set at construction."""
        a, b = self.models
        held = self._held
        if (held is None or held[0] is not a.z or held[1] is not a.P or held[2] is not b.z
                or held[3] is not b.P or held[4] is not self.z or held[5] is not self.P):
            hold = kalman_native.hold
            buffers = []
            for f in self.models:
                i_phi = list(f.i_phi) + [0] * (2 - f.n_axes)
                constants = np.array([f.order, f.alpha_decay, *i_phi, f.r, f.jump_gate,
                                      f._q_gain], dtype=float)
                buffers += [hold(f.z), hold(f.P), hold(f.F, False), hold(f.G, False),
                            hold(f._q_now), hold(constants, False)]
            (t00, t01), (t10, t11) = self.transition.tolist()
            imm = np.array([t00, t01, t10, t11, V_FLOOR, DEG, math.log(2.0 * math.pi),
                            a.n_axes])
            buffers += [hold(self.z), hold(self.P), hold(imm, False)]
            held = self._held = (a.z, a.P, b.z, b.P, self.z, self.P, tuple(buffers))
        return held[6]

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        self._mix()
        u_prev = _floats(u_prev, self.models[0].n_axes)  # once for both models
        for f in self.models:
            f._coast(u_prev, gimbal_rate_deg)
        self.mu = np.array(self._c, dtype=float)
        self.nis, self.nis_dim = math.nan, 0
        self._combine()
        return self.x

    def start_from(self, x1: float, phi_deg, phi_std_deg: float) -> None:
        for f in self.models:
            f.start_from(x1, phi_deg, phi_std_deg)
        self.mu = self.mu0.copy()
        self._combine()

    def reacquire(self, reading, phi_std_deg: float, omega_std_deg: float = 0.05):
        for f in self.models:
            f.reacquire(reading, phi_std_deg, omega_std_deg)
        self._combine()
        return self.x


#: What ``period.c``'s compiled step does in these methods' place
#: (:meth:`TargetMotionIMM.compiled_period`), as defined when the module was imported: the
#: IMM's, and each model's.
_STEP_METHODS = {name: getattr(TargetMotionIMM, name) for name in (
    "step", "_step_one_call", "_held_buffers", "x", "axis_floats", "n_axes")}
_MODEL_METHODS = {name: getattr(TargetMotionEKF, name) for name in (
    "_after_one_call", "_kernel_status", "_learn_fading", "_x_floats_of", "axis_floats")}
