"""The "quadrant" estimator: a Kalman filter on a quadrant detector's normalised differences.

A quadrant detector (QPD) reads, per axis, a normalised difference q = h(e) of the pointing
error e (radians; with the sign of phi on pan and of the tilt misalignment on tilt) and the sum
of its quadrants V_d. The response h and its slope are constructor arguments (the optics room
owns the physics; tracking takes numbers and functions): for a uniform disc spot of radius rho
at focal length f, h(e) = (2/pi)(asin s + s sqrt(1 - s^2)), s = f tan(e) / rho, saturating at
+-1, slope 4 f / (pi rho) per radian at 0. :func:`linear_response` is a linear-and-saturated
stand-in.

State and kinematics: ``bearing_ekf`` (the gimbal's rate known, the target's bearing rate and
its change as states), the gain x1 in volts with a relative random walk. No scan: the QPD sees
the sign and size of the error directly, so ``scan_deg`` is (0, 0).

Measurement y = [V_d, q_pan, (q_tilt)] (``use_sum``: with V_d, which carries x1; without it
x1 stays at its prior), an EKF through h: V_d = x1 * sum_response(phi_p + psi_p, phi_t +
psi_t), q = h((phi + psi) * pi / 180). A saturated axis (|q| >= ``saturation_level``) says
only that the error is beyond the linear range on that side; its row is replaced by the
pseudo-measurement phi + psi = +-e_edge with variance e_edge^2 (e_edge: where |h| reaches the
saturation level), which pulls a far-off estimate the right way without claiming a value.
The first difference back in range after a saturated one, where the predicted angle is still
beyond the linear range, re-centres that axis's angle on it (phi = h^-1(q) - psi, its variance
q's through the slope there, its cross-covariances dropped; the bearing rate keeps its
estimate): there h is flat, and an update linearised there could not move it back.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.shapes import DEG
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.bearing_ekf import MAX_REJECTIONS, BearingEKF, _floats, _pair
from uwoc_mj.tracking.quadrant_recovery import SATURATION_LEVEL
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


def linear_response(slope_per_rad: float,
                    saturation: float = 1.0) -> tuple[Callable, Callable]:
    """(h, h') of a linear QPD clipped at +-saturation: h(e) = clip(slope e)."""
    def h(e: float) -> float:
        return max(-saturation, min(saturation, slope_per_rad * e))

    def slope(e: float) -> float:
        return slope_per_rad if abs(slope_per_rad * e) < saturation else 0.0
    return h, slope


def _cos_sum(a_deg: float, b_deg: float) -> tuple[float, float, float]:
    """The sum's relative response cos(a) cos(b) and its derivatives per degree."""
    ca, sa = math.cos(a_deg * DEG), math.sin(a_deg * DEG)
    cb, sb = math.cos(b_deg * DEG), math.sin(b_deg * DEG)
    return ca * cb, -sa * cb * DEG, -ca * sb * DEG


def radial_sum(response: Callable[[float], float], slope: Callable[[float], float]):
    """The sum's relative response g(sqrt(a^2 + b^2)) from the receiver's own rho(theta) /
    rho(0) (a lens: flat inside its field of view, falling at its edge), and its derivatives
    per degree. Its attribute ``radial`` is (response, slope), for the kernel to evaluate
    the same operations."""

    def sum_response(a_deg: float, b_deg: float) -> tuple[float, float, float]:
        theta = math.hypot(a_deg, b_deg)
        g = response(theta)
        if theta < 1e-9:
            return g, 0.0, 0.0
        d = slope(theta) / theta
        return g, d * a_deg, d * b_deg

    sum_response.radial = (response, slope)
    return sum_response


#: The rows of :meth:`QuadrantKF.h` that read axis 0's and axis 1's normalised difference.
_Q_ROWS = (("q", 0), ("q", 1))

#: The variance of the quadrant response model's own error, added to the noise-derived R of
#: q: the filter reads q through a one-axis cut of the response (the other axis at zero), so
#: with both axes off the error is about 1e-2 (std) near the edge of the linear range.
QPD_MODEL_VARIANCE = 1e-4


@TRACKERS.register("quadrant")
class QuadrantKF(BearingEKF, TrackerKind):
    """EKF on [x1, (phi, omega, alpha) per axis] from a QPD's q and its sum V_d.

    Keyword arguments: ``response(e_rad) -> q`` and ``response_slope(e_rad) -> dq/de`` (per
    radian); ``r_qpd`` (variance of q's noise; None: the sum's noise variance over the sum
    squared, each difference having the same four noises as the sum, plus
    :data:`QPD_MODEL_VARIANCE`); ``r`` (V_d's, V^2); ``use_sum``;
    ``sum_response(a_deg, b_deg) -> (g, dg/da, dg/db)`` (default cos a cos b);
    ``saturation_level``; ``n_axes``; ``order``; ``alpha_decay``; ``x1_0``, ``p0_x1``,
    ``q_x1_relative`` (relative variance per period); ``p0_angle``, ``q_angle``;
    ``rate_limit_deg``; ``gate``; ``encoder_step_deg`` (``bearing_ekf``).

    :meth:`step` takes a Reading (qpd, v_d, psi_deg, gimbal_rate_deg, extra_variance) and
    u_prev; ``reading.qpd`` None means no QPD sample: the sum alone updates x1.

    On the kernel a sample is one ``quadrant_measure`` call (kalman.c: the saturation rule,
    the rows, R, h and its Jacobian, the update), which calls the responses itself; the
    Python floats of :meth:`_measure_python` (terms, then the kernel's update) are the
    reference it is held to bit for bit (tests/test_kalman_native.py).
    """

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        x0: Vec3 = x0_param()
        r_diag: tuple[float, float] = r_diag_param()
        fading: str = fading_param()
        qpd_variance: float | None = param(
            None, lo=1e-12, hi=1.0, unset="from the sum's noise at the measured level",
            doc="variance the filter assumes for qpd_pan, qpd_tilt")

    reads_qpd = True
    #: On the kernel: a sample in one call (``quadrant_measure``), else in the steps of
    #: :meth:`_measure_python` (the tests compare the two).
    measure_in_one_call = True
    #: On the kernel, with the one-call sample: a period in one call (``quadrant_step``),
    #: else BearingEKF's steps (the tests compare the two).
    step_in_one_call = True

    @classmethod
    def first_light_periods(cls, config, n_axes: int) -> int:
        return 2  # the quadrant differences say where; two samples see the gimbal at rest

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> QuadrantKF:
        """Through the quadrant detector's own response; no innovation gate."""
        sum_response = (radial_sum(context.response, context.response_slope)
                        if context.response is not None else _cos_sum)
        tracker = cls(n_axes=context.n_axes, x1_0=first_x1(config), r=first_r(config),
                      rate_limit_deg=context.rate_limit_deg, response=context.qpd_response,
                      response_slope=context.qpd_response_slope, r_qpd=config.qpd_variance,
                      sum_response=sum_response, half_fov_deg=context.half_fov_deg,
                      encoder_step_deg=context.encoder_step_deg)
        tracker.use_fading(config.fading, context.scintillation_index)
        return tracker

    def __init__(self, *, response: Callable[[float], float],
                 response_slope: Callable[[float], float], r_qpd: float | None = 1e-4,
                 r: float = 1e-3, use_sum: bool = True, sum_response=_cos_sum,
                 saturation_level: float = SATURATION_LEVEL, n_axes: int = 2, order: int = 2,
                 alpha_decay: float = 0.98, x1_0: float = 5.0, p0_x1: float = 1.0,
                 q_x1_relative: float = 1e-4,
                 p0_angle: Sequence[float] = (1.0, 0.01, 1e-4),
                 q_angle: Sequence[float] = (1e-6, 1e-6, 1e-5), rate_limit_deg: float = 27.5,
                 gate: float = 0.0, x0_phi: Sequence[float] = (0.0, 0.0),
                 half_fov_deg: float = 2.86, encoder_step_deg: float = 0.0) -> None:
        self.response, self.response_slope = response, response_slope
        self.half_fov_deg = float(half_fov_deg)
        self.r_qpd = None if r_qpd is None else float(r_qpd)
        self.r, self.use_sum = float(r), bool(use_sum)
        self.sum_response = sum_response
        self.saturation_level = float(saturation_level)
        self.edge_deg = self._edge_deg()
        # A saturated axis's pseudo-measurement: beyond the linear range the sign says which
        # side; the error is taken as between the range's edge and four times it (or the
        # field of view's edge, if nearer), the middle of that span with half its width as
        # std: while tracking, a saturated difference is seldom far past the edge.
        far = min(max(self.half_fov_deg, 2.0 * self.edge_deg), 4.0 * self.edge_deg)
        self._edge_y, self._edge_r = 0.5 * (self.edge_deg + far), (0.5 * (far - self.edge_deg)) ** 2
        # What the kernel evaluates: the difference's response and slope, the sum's radial
        # response and slope (None, None: cos a cos b); None: a sum the kernel cannot take.
        parts = (None, None) if sum_response is _cos_sum else getattr(sum_response, "radial",
                                                                      None)
        self._responses = None if parts is None else (response, response_slope, *parts)
        self._saturated = array("d", [0.0] * n_axes)  # per axis, whether the last one was
        super().__init__(n_axes=n_axes, order=order, alpha_decay=alpha_decay, x0_gain=x1_0,
                         p0_gain=p0_x1, q_gain=q_x1_relative, p0_angle=p0_angle,
                         q_angle=q_angle, rate_limit_deg=rate_limit_deg,
                         q_gain_relative=True, x0_phi=x0_phi, gate=gate,
                         encoder_step_deg=encoder_step_deg)
        self._i_phi = tuple(self.i_phi)  # for the kernel's quadrant_measure

    def compiled_period(self) -> tuple | None:
        """The supervisor's steady period in one call around this tracker's :meth:`step`
        (``kalman_native.steady_period``: ``period.c``, the linear range's sample and step in
        C), the step itself too: ``period.c``'s ``quadrant_own_step`` does :meth:`step`'s
        one call and its bookkeeping (:meth:`_step`, :meth:`_after_measure`,
        ``_kernel_status``, ``_learn_fading``, the fading estimator's ``update``) and the
        export x with the supervisor's views of it, in each period where the methods it
        stands in for (:data:`_STEP_METHODS`, ``kalman_native.ESTIMATOR_METHODS``) are the
        classes' own (``supervisor.as_defined``, asked in C every period) and :meth:`_step` would
        take its one call; else it calls :meth:`step` (the reference, the same numbers:
        tests/test_paper_period.py)."""
        return kalman_native.steady_period(self, kalman_native.own_step(
            kalman_native.OWN_QUADRANT, _STEP_METHODS, MAX_REJECTIONS, QPD_MODEL_VARIANCE, DEG))

    def _edge_deg(self) -> float:
        """Where |h| reaches the saturation level (bisection on [0, 45 deg])."""
        lo, hi = 0.0, 45.0 * DEG
        if abs(self.response(hi)) < self.saturation_level:
            return 45.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if abs(self.response(mid)) < self.saturation_level else (lo, mid)
        return hi / DEG

    def _reset_measurement(self) -> None:
        self._saturated = array("d", [0.0] * self.n_axes)

    def _inverse_deg(self, q: float) -> float:
        """The error (deg) where h = q inside the linear range (bisection on +-e_edge)."""
        lo, hi = -self.edge_deg * DEG, self.edge_deg * DEG
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.response(mid) < q else (lo, mid)
        return 0.5 * (lo + hi) / DEG

    def _recentre(self, axis: int, q: float, psi_deg: float, variance_q: float) -> None:
        """Back in range after a saturated difference: the axis's angle from q alone."""
        e_deg = self._inverse_deg(q)
        slope = self.response_slope(e_deg * DEG) * DEG  # per degree
        i = self.i_phi[axis]
        self.z[i] = e_deg - psi_deg
        self.P[i, :] = 0.0
        self.P[:, i] = 0.0
        self.P[i, i] = variance_q / max(slope * slope, 1e-300)

    def scan_deg(self, k: int) -> tuple[float, float]:
        return 0.0, 0.0

    def scan_key(self) -> tuple:
        """No scan: :meth:`scan_deg`'s pattern never changes."""
        return ()

    def _angles(self, z: np.ndarray, psi: np.ndarray) -> list[float]:
        """phi + psi per axis (deg), in floats."""
        if isinstance(z, np.ndarray):
            z = z.tolist()
        return [z[i] + psi[a] for a, i in enumerate(self.i_phi)]

    def h(self, z: np.ndarray, psi: np.ndarray, rows: Sequence[str]) -> np.ndarray:
        """Predicted rows: "sum", or ("q", axis) for a QPD row, or ("edge", axis)."""
        if isinstance(z, np.ndarray):
            z = z.tolist()
        ang = self._angles(z, psi)
        b = ang[1] if self.n_axes == 2 else 0.0
        out = []
        for row in rows:
            if row == "sum":
                out.append(z[0] * self.sum_response(ang[0], b)[0])
            elif row[0] == "q":
                out.append(self.response(ang[row[1]] * DEG))
            else:
                out.append(ang[row[1]])
        return np.array(out)

    def jacobian(self, z: np.ndarray, psi: np.ndarray, rows: Sequence[str]) -> np.ndarray:
        if isinstance(z, np.ndarray):
            z = z.tolist()
        ang = self._angles(z, psi)
        b = ang[1] if self.n_axes == 2 else 0.0
        H = np.zeros((len(rows), self.n))  # noqa: N806
        for j, row in enumerate(rows):
            if row == "sum":
                g, dga, dgb = self.sum_response(ang[0], b)
                H[j, 0] = g
                H[j, self.i_phi[0]] = z[0] * dga
                if self.n_axes == 2:
                    H[j, self.i_phi[1]] = z[0] * dgb
            elif row[0] == "q":
                H[j, self.i_phi[row[1]]] = self.response_slope(ang[row[1]] * DEG) * DEG
            else:
                H[j, self.i_phi[row[1]]] = 1.0
        return H

    def terms(self, z: list[float], psi, rows: Sequence[str]) -> tuple[list, list]:
        """:meth:`h` and :meth:`jacobian` at once in Python floats, the same operations (so
        the same bits): (h's rows, the Jacobian's rows flattened), for the kernel."""
        n, i_phi = self.n, self.i_phi
        two = self.n_axes == 2
        ang = [z[i_phi[0]] + psi[0], z[i_phi[1]] + psi[1]] if two else [z[i_phi[0]] + psi[0]]
        out, flat = [], [0.0] * (len(rows) * n)
        base = 0
        for row in rows:
            if row == "sum":
                g, dga, dgb = self.sum_response(ang[0], ang[1] if two else 0.0)
                x1 = z[0]
                out.append(x1 * g)
                flat[base] = g
                flat[base + i_phi[0]] = x1 * dga
                if two:
                    flat[base + i_phi[1]] = x1 * dgb
            elif row[0] == "q":
                a = row[1]
                e = ang[a] * DEG
                out.append(self.response(e))
                flat[base + i_phi[a]] = self.response_slope(e) * DEG
            else:
                out.append(ang[row[1]])
                flat[base + i_phi[row[1]]] = 1.0
            base += n
        return out, flat

    def _unit_response(self, reading) -> float:
        ang = self._angles(self.z, _pair(reading.psi_deg, self.n_axes))
        return self.sum_response(ang[0], ang[1] if self.n_axes == 2 else 0.0)[0]

    def _qpd_variance(self, q: float, noise: float, s2: float) -> float:
        """R of one normalised difference q = D / S: given, or var(S) (1 + q^2) / S^2 (D and
        S sum the same four independent noises) plus the response model's own error;
        ``noise`` is var(S) (V^2), ``s2`` is S^2 (V^2)."""
        if self.r_qpd is not None:
            return self.r_qpd
        return noise * (1.0 + q * q) / s2 + QPD_MODEL_VARIANCE

    def _step(self, reading, u_prev) -> None:
        """On the kernel, with the gain known: the period in one ``quadrant_step`` call (Q's
        gain entry, the prediction, eq. 6's saturated rate and :meth:`_measure`'s one call),
        BearingEKF._step_floats' operations; else, or for u_prev or the gimbal's rate not a
        tuple or list of floats, those steps one by one (the reference, the same bits)."""
        native = self._native
        if (native is None or not self.step_in_one_call or not self.measure_in_one_call
                or self._responses is None or self._gain_unknown):
            super()._step(reading, u_prev)
            return
        gate = self.gate if self.gate and self._rejections < MAX_REJECTIONS else 0.0
        got = native[8](
            self.n_axes, self._started, self._q_gain, self._q_gain_relative, self.F, self.G,
            self._q_now, u_prev, reading.gimbal_rate_deg, self.rate_limit_deg, self.z,
            self.P, self._saturated, self._i_phi, reading.psi_deg, reading.v_d,
            reading.extra_variance, reading.qpd, self.use_sum, self._responses, self.r,
            self.r_qpd, QPD_MODEL_VARIANCE, self.saturation_level, self.edge_deg, self._edge_y,
            self._edge_r, self.fading_variance(), gate, DEG)
        if got is None:  # not floats: _floats' conversions
            super()._step(reading, u_prev)
            return
        self._log_likelihood, self._likelihood_of = 0.0, None
        self._started = True
        self._g_prev, self._g_next = got[9], got[10]
        self._after_measure(*got[:9])

    def _measure(self, reading) -> None:
        native = self._native
        if native is None or not self.measure_in_one_call or self._responses is None:
            self._measure_python(reading)
            return
        gate = self.gate if self.gate and self._rejections < MAX_REJECTIONS else 0.0
        self._after_measure(*native[6](
            self.z, self.P, self._saturated, self._i_phi, reading.psi_deg, reading.v_d,
            reading.extra_variance, reading.qpd, self.use_sum, self._responses, self.r,
            self.r_qpd, QPD_MODEL_VARIANCE, self.saturation_level, self.edge_deg, self._edge_y,
            self._edge_r, self.fading_variance(), gate, DEG))

    def _after_measure(self, status: int, nis: float, y0: float, s00: float, logdet: float,
                       m: int, predicted: float, fading: float, _recentred: int) -> None:
        """The bookkeeping of ``quadrant_measure``'s result: none with no rows, else the
        update's status, then the fading learnt at the predicted sum."""
        if status == kalman_native.NO_ROWS:
            self.nis, self.rejected = math.nan, False
            return
        self._kernel_status(status, nis, y0, s00, logdet, m)
        if self.use_sum:
            self._learn_fading(fading, predicted)

    def _measure_python(self, reading) -> None:
        """:meth:`_measure` in Python floats (on the kernel: terms, then the kernel's update)
        or numpy (``kernel="numpy"``): the reference of the one call."""
        psi = _floats(reading.psi_deg, self.n_axes)
        v_d, extra = float(reading.v_d), float(reading.extra_variance)
        qpd = reading.qpd
        if qpd is not None:
            for a in range(self.n_axes):
                q = float(qpd[a])
                if not math.isfinite(q):
                    continue
                was, self._saturated[a] = self._saturated[a], abs(q) >= self.saturation_level
                if (was and not self._saturated[a]
                        and abs(self.z[self.i_phi[a]] + psi[a]) >= self.edge_deg):
                    s = max(abs(v_d), 1e-12)
                    self._recentre(a, q, psi[a], self._qpd_variance(q, self.r + extra, s * s))
        z = self.z.tolist()
        rows, y, r = [], [], []
        if self.use_sum:
            rows.append("sum")
            y.append(v_d)
            r.append(0.0)  # set below, with the fading at the predicted sum
        if qpd is not None:
            level = self.saturation_level
            noise = self.r + extra  # _qpd_variance's factors, once
            s = max(abs(v_d), 1e-12)
            s2 = s * s
            for a in range(self.n_axes):
                q = float(qpd[a])
                if abs(q) >= level:  # beyond the linear range: the pseudo-measurement
                    rows.append(("edge", a))
                    y.append(math.copysign(self._edge_y, q))
                    r.append(self._edge_r)
                else:
                    rows.append(_Q_ROWS[a])
                    y.append(q)
                    r.append(self._qpd_variance(q, noise, s2))
        if not rows:
            self.nis, self.rejected = math.nan, False
            return
        # h and its Jacobian in floats for the kernel; the predicted sum is h's first row.
        hx, H = self.terms(z, psi, rows) if self._native is not None else (None, None)  # noqa: N806
        fading = 0.0
        if self.use_sum:
            if hx is not None:
                predicted = hx[0]
            else:
                ang = self._angles(z, psi)
                predicted = z[0] * self.sum_response(ang[0], ang[1] if self.n_axes == 2
                                                     else 0.0)[0]
            fading = self.fading_variance() * predicted * predicted  # sigma_I^2 S^2
            r[0] = self.r + extra + fading
        if hx is not None:  # floats to the kernel, no arrays
            m = len(rows)
            diag = [0.0] * (m * m)
            diag[::m + 1] = r
            self._update_native(H, [v - p for v, p in zip(y, hx, strict=True)], diag, False)
        else:
            self._update(np.array(y), lambda z: self.h(z, psi, rows),
                         lambda z: self.jacobian(z, psi, rows), np.diag(r))
        if self.use_sum:
            self._learn_fading(fading, predicted)


#: What ``period.c``'s compiled step does in these methods' place (:meth:`QuadrantKF.
#: compiled_period`), as defined when the module was imported: one replaced on the class or
#: set on the tracker (a recording, a patch) has the period call :meth:`QuadrantKF.step`.
_STEP_METHODS = {name: getattr(QuadrantKF, name) for name in (
    "step", "_step", "_after_measure", "_kernel_status", "_learn_fading", "fading_variance",
    "x", "_x_floats", "_x_floats_of", "x1_of_gain", "axis_floats")}
