"""The paper's extended Kalman filter (Section 3.1, eqs. 11-20), computed as filterpy computes it.

Units are the paper's: x1 in volts (the lumped gain C_p I_theta e^{-cd}/d^2, eq. 5), x2 = phi in
degrees, x3 = the change of phi per control period in degrees, u in degrees per period per
period, the scan angle psi in degrees. The measurement function takes cosines of degrees, so the
Jacobian carries the chain-rule factor pi/180 that eq. 17 (written as if in radians) leaves out.

The filter knows nothing of MuJoCo: the paper's abstract model (``paper/plant.py``) and the embodied
loop (``sim/loop.py``) feed it the same way, one call of :meth:`PaperEKF.step` per control period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.shapes import DEG, as_matrix
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.kalman import make_filter
from uwoc_mj.tracking.readings import REFERENCE_X1_V, SCAN_SEQUENCE_DEG

__all__ = ["A_PAPER", "ANGLE_SCALE", "B_PAPER", "EKFSettings", "MAX_REJECTIONS",
           "PaperEKF", "SCAN_SEQUENCE_DEG", "TwoSampleEKF", "measurement",
           "measurement_jacobian", "measurement_terms", "scan_angle_deg"]


#: Eq. 8: the discrete model x_k = A x_{k-1} + B u_{k-1}.
A_PAPER = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
B_PAPER = np.array([[0.0], [0.0], [1.0]])


def scan_angle_deg(sequence: Sequence[float], k: int) -> float:
    """psi_k: the k-th scan angle, the sequence repeated (Section 3, 'chosen sequentially')."""
    return float(sequence[k % len(sequence)])


#: Radians per unit of the filter's angles. "deg" is the paper's stated unit and the
#: embodiment's; "rad" reads the same numbers as radians (paper/report.py shows that this literal
#: reading is the one that reproduces Table 2).
ANGLE_SCALE = {"deg": DEG, "rad": 1.0}


def measurement(
    x: np.ndarray, u_prev: float, psi: float, psi_prev: float, scale: float = DEG
) -> np.ndarray:
    """h of eq. 15: the predicted two-sample measurement [V_d,k, V_d,k-1] from x_k.

    Angles are in units of ``scale`` radians (degrees by default).
    """
    x1, x2, x3 = x
    return np.array(
        [
            x1 * math.cos((x2 + psi) * scale),
            x1 * math.cos((x2 - x3 + u_prev + psi_prev) * scale),
        ]
    )


def measurement_jacobian(
    x: np.ndarray, u_prev: float, psi: float, psi_prev: float, scale: float = DEG
) -> np.ndarray:
    """C_k of eqs. 16-17. With angles in degrees the chain rule puts pi/180 on the angle terms."""
    x1, x2, x3 = x
    a_now = (x2 + psi) * scale
    a_prev = (x2 - x3 + u_prev + psi_prev) * scale
    s_prev = x1 * math.sin(a_prev) * scale
    return np.array(
        [
            [math.cos(a_now), -x1 * math.sin(a_now) * scale, 0.0],
            [math.cos(a_prev), -s_prev, s_prev],
        ]
    )


def measurement_terms(x: list[float], u_prev: float, psi: float, psi_prev: float,
                      scale: float, both: bool) -> tuple[tuple, tuple]:
    """:func:`measurement` and :func:`measurement_jacobian` in Python floats, the same
    operations in the same order (so the same bits): (h's rows, the Jacobian's rows
    flattened), both rows if ``both`` else the first. ``x`` is [x1, x2, x3]."""
    x1, x2, x3 = x
    a_now = (x2 + psi) * scale
    c_now = math.cos(a_now)
    d_now = -x1 * math.sin(a_now) * scale
    if not both:
        return (x1 * c_now,), (c_now, d_now, 0.0)
    a_prev = (x2 - x3 + u_prev + psi_prev) * scale
    c_prev = math.cos(a_prev)
    s_prev = x1 * math.sin(a_prev) * scale
    return (x1 * c_now, x1 * c_prev), (c_now, d_now, 0.0, c_prev, -s_prev, s_prev)


@dataclass(frozen=True)
class EKFSettings:
    """The EKF's tuning (Table 1 names): initial estimate, P0, Q_EKF and R_EKF, all diagonal."""

    x0: tuple[float, float, float] | None  # None: x1 from the first sample, angles 0
    p0_diag: tuple[float, float, float]
    q_diag: tuple[float, float, float]
    r_diag: tuple[float, float] | None  # None: only what the caller adds (the chain's noise)
    angle_unit: str = "deg"


#: The engine the two-sample filters run on unless told (``kalman.ENGINES``): the compiled
#: kernel.
DEFAULT_ENGINE = kalman_native.COMPILED

#: Innovation gating rejects at most this many updates in a row (see TwoSampleEKF.step).
MAX_REJECTIONS = 2


class TwoSampleEKF:
    """The EKF of Section 3.1 for any state layout: prediction (eqs. 11-12), the two-sample
    measurement y_k = [V_d,k, V_d,k-1] (eqs. 13-15) and the update (eqs. 18-20), in
    filterpy's arithmetic.

    ``h(x, u_prev, psi, psi_prev, scale)`` returns both rows and ``jacobian`` their
    derivatives; the first row must depend on x and psi only. One :meth:`step` per control
    period. The first call (and the first after a gap, see :meth:`coast`) updates with the one
    sample it has; every later call predicts with u_{k-1} and updates with both. filterpy
    updates P in Joseph form, which equals eq. 20's (I - K C) P for the optimal gain and stays
    symmetric in floating point. ``u_prev`` and ``psi`` are scalars or sequences, one entry
    per axis (a sequence of one for the paper's filter works too). ``engine`` is "c" (the
    compiled predict and update, ``kalman_native.py``: a run's), "numpy"
    (``kalman.ExtendedKalman``) or "filterpy" (filterpy's ``ExtendedKalmanFilter``); the last
    two give the same numbers bit for bit, the kernel the same to the last bits (the tests
    hold it to 1e-12); None is :data:`DEFAULT_ENGINE`. ``terms(x, u_prev, psi, psi_prev,
    scale, both)``, if given, is h and its Jacobian in Python floats for the kernel: (h's
    rows, the Jacobian's rows flattened), both rows if ``both`` else the first; x is a list
    of floats. Without it the kernel calls ``h`` and ``jacobian``. ``gain_indices``: the
    states in volts (x1, and x1's rate where the layout has one) whose P0 and Q_EKF entries,
    given for a 5 V link, scale with (x1_0 / REFERENCE_X1_V)^2 once x1_0 is known.
    """

    def __init__(self, *, F: np.ndarray, B: np.ndarray, x0, p0_diag, q_diag, r_diag,  # noqa: N803
                 h, jacobian, angle_unit: str, engine: str | None = None,
                 terms=None, gain_indices: tuple[int, ...] = (0,)) -> None:
        if angle_unit not in ANGLE_SCALE:
            raise ValueError(
                f"angle_unit must be one of {sorted(ANGLE_SCALE)}, got {angle_unit!r}")
        n, m = B.shape
        self.scale = ANGLE_SCALE[angle_unit]
        self._h, self._jacobian = h, jacobian
        self._gain_indices = tuple(gain_indices)
        self._x1_from_first_sample = x0 is None
        if x0 is None:
            x0 = (REFERENCE_X1_V,) + (0.0,) * (n - 1)
        self._x0 = as_matrix("estimator.x0", x0, (n,)).copy()
        self._p0 = np.diag(as_matrix("estimator.p0_diag", p0_diag, (n,)))
        engine = DEFAULT_ENGINE if engine is None else engine
        self.engine = engine
        # The compiled kernel keeps x and P in an ExtendedKalman's arrays, changed in place.
        compiled = engine == kalman_native.COMPILED
        kf = make_filter("numpy" if compiled else engine, n, 2, m)
        self._native = kalman_native.functions() if compiled else None
        self._terms = terms
        # The paper's own three states on one axis: a whole period in one call of the kernel
        # (``paper_step``: the prediction, measurement_terms and the update, the same
        # operations as _step_native's three steps).
        self._paper_step = (self._native[3] if compiled and terms is measurement_terms
                            and (n, m) == (3, 1) else None)
        #: The joint two-axis filter's period in one call (``two_axis_ekf.py`` sets it).
        self._two_axis_step = None
        kf.F, kf.B = F.copy(), B.copy()
        self._q0 = np.diag(as_matrix("estimator.q_diag", q_diag, (n,)))
        kf.Q = self._q0.copy()
        # Unset: 0 here, and the loop adds the signal chain's own noise to every update.
        kf.R = np.zeros((2, 2)) if r_diag is None else np.diag(
            as_matrix("estimator.r_diag", r_diag, (2,)))
        self._kf = kf
        #: x, P and Q and the kernel's six arrays' buffers held for its calls (_hold), made
        #: again when one of the three is rebound (reset, start_from).
        self._held: tuple = (None,) * 4
        self._one_axis = m == 1
        self._zero_u = 0.0 if m == 1 else np.zeros(m)
        self.reset()

    def reset(self) -> None:
        """Back to x0 and P0 with no previous sample."""
        self._kf.x = self._x0.copy()
        self._kf.P = self._p0.copy()
        self._kf.Q = self._q0.copy()
        self._x1_unknown = self._x1_from_first_sample
        self._prev_vd: float | None = None
        self._prev_psi = None
        self._started = False  # x is still the prior x0 (no predict before the first update)
        self.nis = math.nan
        self.rejected = False
        #: Whether the last update was skipped (a singular innovation covariance, see step).
        self.skipped = False
        self._rejections = 0
        #: How many samples the last update took (1 after a start or a gap, else 2).
        self.update_rows = 0
        self._innovation = (0.0, 0.0)

    @property
    def x(self) -> np.ndarray:
        """The current estimate (a copy), in the filter's units."""
        return self._kf.x.copy()

    @property
    def x1(self) -> float:
        """The estimate's first entry, x1 (V), without copying x (``item``: a float, with
        no numpy scalar made on the way)."""
        return self._kf.x.item(0)

    @property
    def P(self) -> np.ndarray:  # noqa: N802 - the paper's name
        return self._kf.P.copy()

    @property
    def last_innovation(self) -> tuple[float, float]:
        """(innovation, its predicted variance S) of V_d,k at the last update (V, V^2)."""
        if self._native is not None:
            return self._innovation
        return float(self._kf.y[0]), float(self._kf.S[0, 0])

    def start_from(self, x1: float, phi_deg, phi_std_deg: float) -> None:
        """x = [x1, phi per axis, 0 ...] (the layout's angle entries after x1 alternate
        angle, rate per axis), P0 with x1 to 10 % and phi to ``phi_std_deg``; no sample yet."""
        kf = self._kf
        x = self._x0.copy()
        P = self._p0.copy()  # noqa: N806
        x[0] = x1
        factor = (x1 / REFERENCE_X1_V) ** 2
        kf.Q = self._q0.copy()
        for i in self._gain_indices:
            P[i, i] = self._p0[i, i] * factor
            kf.Q[i, i] = self._q0[i, i] * factor
        P[0, 0] = (0.1 * x1) ** 2
        unit = DEG / self.scale  # degrees in the filter's angle unit
        for a, phi in enumerate(phi_deg):
            i = 1 + 2 * a
            x[i], x[i + 1] = phi * unit, 0.0
            P[i, i] = (phi_std_deg * unit) ** 2
        kf.x, kf.P = x, P
        self._x1_unknown = False
        self._prev_vd, self._prev_psi = None, None
        self._started = True

    def _init_x1(self, v_d: float, psi) -> None:
        """x0 unset: x1's prior is the first sample over the response the filter predicts at
        its prior angles; the x1 entries of P0 and Q_EKF, given in V^2, scale as
        (x1_0 / REFERENCE_X1_V)^2 (``bearing_ekf``)."""
        kf = self._kf
        unit = kf.x.copy()
        unit[0] = 1.0
        response = float(self._h(unit, self._zero_u, psi, psi, self.scale)[0])
        x1 = max(float(v_d), 1e-12) / max(response, 0.1)
        factor = (x1 / REFERENCE_X1_V) ** 2
        kf.x[0] = x1
        for i in self._gain_indices:
            kf.P[i, i] = self._p0[i, i] * factor
            kf.Q[i, i] = self._q0[i, i] * factor
        self._x1_unknown = False

    def coast(self, u_prev) -> np.ndarray:
        """No usable measurement this period (the link is down): predict only (eqs. 11-12).

        The next :meth:`step` starts again from a single sample, since the previous one was
        not a measurement of the LED.
        """
        if self._started:
            if self._native is not None:
                kf = self._kf
                u = (u_prev if isinstance(u_prev, float) and self._one_axis
                     else self._axis_arguments(u_prev, 0.0)[1])
                held = self._held  # the buffers held, as _step_paper's
                if held[0] is not kf.x or held[1] is not kf.P or held[2] is not kf.Q:
                    held = self._held = self._hold()
                x, P, F, B, Q, _ = held[3]  # noqa: N806
                self._native[0](x, P, F, B, u, Q)
            else:
                self._kf.predict(u=self._axis_arguments(u_prev, 0.0)[0])
        self._prev_vd = None
        self.nis = math.nan
        return self._kf.x.copy()

    def _axis_arguments(self, u_prev, psi):
        """(u as the prediction takes it, an array; u and psi as h takes them: scalars with one
        axis, arrays with more). Floats pass straight through: this runs every period."""
        if self._one_axis:
            u = u_prev if isinstance(u_prev, float) else _first(u_prev)
            return np.array((u,)), u, psi if isinstance(psi, float) else _first(psi)
        u = np.atleast_1d(np.asarray(u_prev, dtype=float))
        return u, u, np.atleast_1d(np.asarray(psi, dtype=float))

    def step(self, v_d: float, u_prev, psi, extra_variance: float = 0.0,
             gate: float = 0.0) -> np.ndarray:
        """Take V_d,k measured with scan angle(s) psi_k; return the posterior x_k (a copy).

        ``u_prev`` is u_{k-1}, the control applied over the period that just ended.
        ``extra_variance`` (V^2) adds to R_EKF for this update (e.g. turbulent fading).
        ``gate`` > 0 rejects an update whose normalised innovation squared exceeds it (the
        prediction stands; ``rejected`` says so), a chi-square test against outliers. At most
        :data:`MAX_REJECTIONS` updates in a row are rejected: a filter that has lost track sees
        large innovations every step and must take them to find the transmitter again.
        """
        if self._paper_step is not None:
            return self._step_paper(v_d, u_prev, psi, extra_variance, gate)
        if self._two_axis_step is not None:
            return self._step_two_axis(v_d, u_prev, psi, extra_variance, gate)
        if self._native is not None:
            return self._step_native(v_d, u_prev, psi, extra_variance, gate)
        kf = self._kf
        u, u_arg, psi = self._axis_arguments(u_prev, psi)
        if self._x1_unknown:
            self._init_x1(v_d, psi)
        if self._started:
            kf.predict(u=u)
        if gate:
            x_prior, p_prior = kf.x.copy(), kf.P.copy()
        r = kf.R + extra_variance * np.eye(2) if extra_variance else kf.R
        self.skipped = False
        try:
            if self._prev_vd is None:
                self.update_rows = 1
                first = (self._zero_u, psi, psi, self.scale)
                kf.update(np.array([v_d]), lambda x, *a: self._jacobian(x, *a)[:1],
                          lambda x, *a: self._h(x, *a)[:1], R=r[:1, :1], args=first,
                          hx_args=first)
            else:
                self.update_rows = 2
                args = (u_arg, psi, self._prev_psi, self.scale)
                kf.update(np.array([v_d, self._prev_vd]), self._jacobian, self._h, R=r,
                          args=args, hx_args=args)
        except np.linalg.LinAlgError:
            # S = H P H' + R is singular: with R = 0 (a noise-free chain) the samples predict
            # themselves exactly in some direction (no light: x1 ~ 0 and both rows measure
            # x1 only). Such an update carries no information the prediction lacks; it is
            # skipped and the prediction stands (both engines raise before touching x, P).
            self.skipped = True
        if self.skipped:
            self.nis, self.rejected, self._rejections = math.nan, False, 0
        else:
            innovation = kf.y  # filterpy keeps S^-1 as SI: no second solve on the hot path
            self.nis = float(innovation @ kf.SI @ innovation)
            self.rejected = (bool(gate) and self.nis > gate
                             and self._rejections < MAX_REJECTIONS)
            self._rejections = self._rejections + 1 if self.rejected else 0
            if self.rejected:
                kf.x, kf.P = x_prior, p_prior
        self._prev_vd = float(v_d)
        self._prev_psi = psi
        self._started = True
        return kf.x.copy()

    def _step_native(self, v_d: float, u_prev, psi, extra_variance: float,
                     gate: float) -> np.ndarray:
        """:meth:`step` on the compiled predict and update (``kalman.c``): h and its
        Jacobian in floats (``terms``), one call each for the prediction and the update."""
        kf = self._kf
        predict, update = self._native[:2]
        if self._one_axis:  # floats pass straight through
            u = u_prev if isinstance(u_prev, float) else _first(u_prev)
            psi = psi if isinstance(psi, float) else _first(psi)
        else:
            _, u, psi = self._axis_arguments(u_prev, psi)
        v_d = float(v_d)
        if self._x1_unknown:
            self._init_x1(v_d, psi)
        x, P = kf.x, kf.P  # noqa: N806
        if self._started:
            predict(x, P, kf.F, kf.B, u, kf.Q)
        prev = self._prev_vd
        both = prev is not None
        terms = self._terms
        if terms is not None:
            if both:
                hx, H = terms(x.tolist(), u, psi, self._prev_psi, self.scale, True)  # noqa: N806
            else:
                hx, H = terms(x.tolist(), self._zero_u, psi, psi, self.scale, False)  # noqa: N806
        else:
            args = ((u, psi, self._prev_psi, self.scale) if both
                    else (self._zero_u, psi, psi, self.scale))
            hx, H = self._h(x, *args), self._jacobian(x, *args)  # noqa: N806
            if not both:
                hx, H = hx[:1], H[:1]  # noqa: N806
        innovation = (v_d - hx[0], prev - hx[1]) if both else (v_d - hx[0],)
        may_reject = gate if gate and self._rejections < MAX_REJECTIONS else 0.0
        status, nis, y0, s00, _ = update(x, P, H, innovation, kf.R, float(extra_variance),
                                         may_reject, False, False)
        return self._updated(status, nis, y0, s00, both, v_d, psi)

    def _updated(self, status: int, nis: float, y0: float, s00: float, both: bool,
                 v_d: float, psi) -> np.ndarray:
        """The kernel's update (its status, NIS, innovation and S_00) into the filter's
        bookkeeping, this sample kept as the next period's previous one; returns x (a copy).
        A non-finite S is a ValueError."""
        self.update_rows = 2 if both else 1
        if status == kalman_native.NOT_FINITE:
            raise ValueError("the innovation covariance S is not finite")
        self.skipped = status == kalman_native.SINGULAR
        if self.skipped:
            self._innovation = (self._innovation[0], s00)
            self.nis, self.rejected, self._rejections = math.nan, False, 0
        else:
            self._innovation = (y0, s00)
            self.nis = nis
            self.rejected = status == kalman_native.REJECTED
            self._rejections = self._rejections + 1 if self.rejected else 0
        self._prev_vd = v_d
        self._prev_psi = psi
        self._started = True
        return self._kf.x.copy()

    def _step_paper(self, v_d: float, u_prev, psi, extra_variance: float,
                    gate: float) -> np.ndarray:
        """:meth:`_step_native` for the paper's three states on one axis, in one call of the
        kernel (``paper_step``: its prediction, ``measurement_terms`` and update)."""
        kf = self._kf
        u = u_prev if isinstance(u_prev, float) else _first(u_prev)
        psi = psi if isinstance(psi, float) else _first(psi)
        v_d = float(v_d)
        if self._x1_unknown:
            self._init_x1(v_d, psi)
        prev = self._prev_vd
        both = prev is not None
        may_reject = gate if gate and self._rejections < MAX_REJECTIONS else 0.0
        held = self._held
        if held[0] is not kf.x or held[1] is not kf.P or held[2] is not kf.Q:
            held = self._held = self._hold()
        x, P, F, B, Q, R = held[3]  # noqa: N806 - the buffers, held
        status, nis, y0, s00 = self._paper_step(
            x, P, F, B, Q, R, u, psi, self._prev_psi if both else psi, v_d,
            prev if both else 0.0, both, self._started, self.scale, float(extra_variance),
            may_reject)
        if status != kalman_native.UPDATED:
            return self._updated(status, nis, y0, s00, both, v_d, psi)
        # _updated's bookkeeping of an update taken, written out (no frame)
        self.update_rows = 2 if both else 1
        self.skipped = self.rejected = False
        self._innovation = (y0, s00)
        self.nis = nis
        self._rejections = 0
        self._prev_vd = v_d
        self._prev_psi = psi
        self._started = True
        return kf.x.copy()

    def _hold(self) -> tuple:
        """(x, P, Q, the buffers of x, P, F, B, Q and R held for the kernel: x and P
        writable). F, B and R are the filter's model, set once at construction; x, P and Q
        are rebound (reset, start_from, a caller's), so the period checks those three."""
        kf, hold = self._kf, kalman_native.hold
        arrays = (kf.x, kf.P, kf.F, kf.B, kf.Q, kf.R)
        return (kf.x, kf.P, kf.Q, tuple(hold(a, i < 2) for i, a in enumerate(arrays)))

    def _step_two_axis(self, v_d: float, u_prev, psi, extra_variance: float,
                       gate: float) -> np.ndarray:
        """:meth:`_step_native` for the joint two-axis filter, in one call of the kernel
        (``two_axis_step``: its prediction, the two-axis terms and update); a pair of the
        wrong length takes :meth:`_step_native`, which names it."""
        prev = self._prev_vd
        both = prev is not None
        u, psi_now = _two_floats(u_prev), _two_floats(psi)
        psi_prev = (_two_floats(self._prev_psi) if both else psi_now)
        if u is None or psi_now is None or psi_prev is None:
            return self._step_native(v_d, u_prev, psi, extra_variance, gate)
        (u_pan, u_tilt), (psi_pan, psi_tilt), (prev_pan, prev_tilt) = u, psi_now, psi_prev
        psi = psi_now
        kf = self._kf
        v_d = float(v_d)
        if self._x1_unknown:
            self._init_x1(v_d, psi)
        may_reject = gate if gate and self._rejections < MAX_REJECTIONS else 0.0
        held = self._held  # the buffers held, as _step_paper's
        if held[0] is not kf.x or held[1] is not kf.P or held[2] is not kf.Q:
            held = self._held = self._hold()
        x, P, F, B, Q, R = held[3]  # noqa: N806
        status, nis, y0, s00 = self._two_axis_step(
            x, P, F, B, Q, R, u_pan, u_tilt, psi_pan, psi_tilt, prev_pan,
            prev_tilt, v_d, prev if both else 0.0, both, self._started, self.scale,
            float(extra_variance), may_reject)
        return self._updated(status, nis, y0, s00, both, v_d, psi)


def _two_floats(value) -> tuple[float, float] | None:
    """A pair (a list, a tuple or a flat array of two numbers) as two floats, the values
    ``np.asarray(value, dtype=float)`` holds; None for anything else."""
    kind = type(value)
    if (kind is tuple or kind is list or kind is np.ndarray and value.ndim == 1) and \
            len(value) == 2:
        return float(value[0]), float(value[1])
    return None


def _first(value) -> float:
    """A scalar, or the one entry of a sequence of one, as a float."""
    return float(np.asarray(value, dtype=float).reshape(-1)[0])


class PaperEKF(TwoSampleEKF):
    """The paper's three-state filter: x = [x1 (V), x2 = phi, x3 = phi per period] (eqs. 5-17).

    Only configuration: the mechanics are :class:`TwoSampleEKF`'s.
    """

    def __init__(self, settings: EKFSettings, engine: str | None = None) -> None:
        self.settings = settings
        super().__init__(F=A_PAPER, B=B_PAPER, x0=settings.x0, p0_diag=settings.p0_diag,
                         q_diag=settings.q_diag, r_diag=settings.r_diag, h=measurement,
                         jacobian=measurement_jacobian, angle_unit=settings.angle_unit,
                         engine=engine, terms=measurement_terms)
