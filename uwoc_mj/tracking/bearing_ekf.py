"""The shared mechanics of the bearing trackers: pointing kinematics with a moving target.

The paper's model (eq. 6) lumps the gimbal's rate and the target's motion into one x3. Here
they are apart, per axis (pan, and tilt when two axes are tracked), in degrees and control
periods:

    phi_k   = phi_{k-1} + g_{k-1} - omega_{k-1}     (g: gimbal rate over [k-1, k], known)
    omega_k = omega_{k-1} + alpha_{k-1}             (omega: change of the line-of-sight bearing
    alpha_k = rho alpha_{k-1}                        over [k, k+1]; alpha: its change, decaying)

g_{k-1} is the encoder's reading (:class:`~uwoc_mj.tracking.readings.Reading`'s
``gimbal_rate_deg``); the target's omega is not measured, so it is a state. ``order = 1``
drops alpha (omega a random walk); ``order = 2`` keeps it (a near-constant bearing
acceleration, so a swaying or turning target is followed without the lag of a random walk).
The first state is the link's gain (x1, or its logarithm: each tracker says which).

The internal state z = [gain, phi_p, omega_p, (alpha_p), phi_t, omega_t, (alpha_t)]. What a
tracker hands the controllers, ``x`` (the paper's layout, so P/PI/PID/LQR work unchanged):

    one axis:  [x1, phi, phidot, omega, (alpha)]
    two axes:  [x1, phi_p, phidot_p, phi_t, phidot_t, omega_p, (alpha_p), omega_t, (alpha_t)]

where phidot_k = g_k - omega_k is the change of phi expected over [k, k+1], with g_k = the
rate eq. 6 gives the gimbal at tick k, clip(g_{k-1} + u_{k-1}, +-rate limit): exactly the
paper's x3_k. :meth:`BearingEKF.controller_indices` says where an axis's [phi, phidot, alpha]
sit in :meth:`BearingEKF.axis_view` (one axis's [x1, phi, phidot, omega, (alpha)], what that
axis's controller reads), for :func:`~uwoc_mj.tracking.control.design_lqr`'s controllers.

Numbers in, numbers out: numpy only, Joseph-form covariance updates, NIS of every update, an
optional chi-square gate that rejects at most ``MAX_REJECTIONS`` updates in a row (as the
paper's filter does).
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence

import numpy as np

from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.kalman import singular
from uwoc_mj.tracking.readings import REFERENCE_X1_V

#: Per coasting period, alpha shrinks by this factor (on top of its model's rho): a long
#: outage must not send the gimbal spinning on an old acceleration estimate.
COAST_ALPHA_DECAY = 0.8

#: As in paper_ekf: a filter that has lost track must take large innovations to recover.
MAX_REJECTIONS = 2
#: The arithmetic the bearing filters predict and update with unless told
#: (:meth:`BearingEKF.use_kernel`): the compiled kernel (``kalman_native.py``).
DEFAULT_KERNEL = kalman_native.COMPILED


def _pair(value, n: int) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if a.size == 1 and n > 1:  # a scalar applies to every axis (e.g. u_prev = 0)
        return np.repeat(a, n)
    if a.size < n:
        raise ValueError(f"expected {n} value(s) (pan, tilt), got {a.size}")
    return a[:n]


def _floats(value, n: int) -> tuple[float, ...]:
    """:func:`_pair` as a tuple of floats, without numpy for a float or a tuple or list of
    floats (this runs every period, for n = 1 or 2 axes; a tuple of n floats is returned as it
    is, the first n of a longer one or of a list as a new tuple)."""
    kind = type(value)
    if kind is tuple or kind is list:
        if len(value) >= n:
            first = value[0]
            if n == 1:
                if type(first) is float:
                    return (first,)
            elif n == 2:
                second = value[1]
                if type(first) is float and type(second) is float:
                    return value if kind is tuple and len(value) == 2 else (first, second)
            return tuple(map(float, value[:n]))
    elif kind is float:
        return (value,) * n
    return tuple(_pair(value, n).tolist())


def encoder_rate_variance(step_deg: float) -> float:
    """Variance (deg^2) of a rate read in whole counts of ``step_deg`` over one period: the
    difference of two roundings, each uniform within half a count (step^2 / 12 each), taken
    as independent. (Summed over periods the errors telescope: the angle read is never off by
    more than half a count; as white noise on the known input this is the filter's share.)"""
    return step_deg * step_deg / 6.0


def axis_model(order: int, alpha_decay: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of one axis in the controllers' coordinates [phi, phidot, (alpha)], input u.

    phidot_{k+1} = g_{k+1} - omega_{k+1} = phidot_k + u_k - alpha_k (eq. 6 with the target's
    acceleration), alpha_{k+1} = rho alpha_k. For order 1 this is the paper's (x2, x3)
    double integrator (control.A_PHI, B_PHI). alpha is not controllable but decays
    (rho < 1), so the Riccati equation has its stabilising solution, and LQR gives the
    feed-forward gain on alpha.
    """
    if order == 1:
        return np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
    if order != 2:
        raise ValueError(f"order must be 1 or 2, got {order}")
    return (np.array([[1.0, 1.0, 0.0], [0.0, 1.0, -1.0], [0.0, 0.0, alpha_decay]]),
            np.array([[0.0], [1.0], [0.0]]))


class BearingEKF:
    """Predict, update and export for the gimbal-and-target kinematics above.

    Subclasses define the gain state's meaning (:meth:`x1_of_gain`), the measurement
    (:meth:`_measure`, which calls :meth:`_update`) and the scan (:meth:`scan_deg`).

    ``x0_gain, p0_gain, q_gain``: the gain state's prior, variance and process variance per
    period (``q_gain_relative``: q_gain is multiplied by the current gain squared, a
    relative random walk of x1). ``x0_gain = None``: the prior comes from the first sample
    with signal, x1_0 = V_d over the response the filter predicts at its prior angles, and a
    p0_gain given for x1 in V^2 is scaled by (x1_0 / :data:`REFERENCE_X1_V`)^2 (a log gain's
    is already relative). ``p0_angle`` and ``q_angle`` are (phi, omega, alpha)
    variances in deg^2, (deg/period)^2, (deg/period^2)^2; q_angle's phi entry covers what the
    encoder misses (actuator jitter). ``encoder_step_deg``: one count of the gimbal's encoder
    (0: exact); the rate it reads over a period is off by the difference of two roundings,
    variance step^2 / 6, added to phi's process noise (:func:`encoder_rate_variance`).
    ``rate_limit_deg``: the gimbal's rate limit in deg per period (eq. 6's saturation, for
    phidot's export).
    """

    #: Whether the compiled kernel is built (the scenario check asks a tracker kind).
    native_missing = staticmethod(kalman_native.missing)

    def __init__(self, *, n_axes: int, order: int, alpha_decay: float, x0_gain: float,
                 p0_gain: float, q_gain: float, p0_angle: Sequence[float],
                 q_angle: Sequence[float], rate_limit_deg: float, q_gain_relative: bool,
                 x0_phi: Sequence[float] = (0.0, 0.0), gate: float = 0.0,
                 encoder_step_deg: float = 0.0) -> None:
        if n_axes not in (1, 2):
            raise ValueError(f"n_axes must be 1 or 2, got {n_axes}")
        if order not in (1, 2):
            raise ValueError(f"order must be 1 or 2, got {order}")
        if not 0.0 < alpha_decay <= 1.0:
            raise ValueError(f"alpha_decay must be in (0, 1], got {alpha_decay}")
        self.n_axes, self.order, self.alpha_decay = n_axes, order, float(alpha_decay)
        self.rate_limit_deg = float(rate_limit_deg)
        self.gate = float(gate)
        per = order + 1
        self.n = 1 + n_axes * per
        self.i_phi = [1 + a * per for a in range(n_axes)]
        self.i_omega = [i + 1 for i in self.i_phi]
        self.i_alpha = [i + 2 for i in self.i_phi] if order == 2 else []
        # Where x's entries come from in z (phidot's slot holds omega until the export
        # subtracts it from g_next), and where each axis's view sits in x: each taken in one
        # call (the export runs every period).
        head = [j for a in range(n_axes) for j in (self.i_phi[a], self.i_omega[a])]
        tail = [j for a in range(n_axes) for j in [self.i_omega[a]] + self.i_alpha[a:a + 1]]
        self._x_from_z = operator.itemgetter(0, *head, *tail)
        start = 1 + 2 * n_axes
        self._axis_of_x = [operator.itemgetter(0, 1 + 2 * a, 2 + 2 * a,
                                               *range(start + a * order, start + (a + 1) * order))
                           for a in range(n_axes)]
        F = np.zeros((self.n, self.n))  # noqa: N806
        F[0, 0] = 1.0
        G = np.zeros((self.n, n_axes))  # noqa: N806 - the known input g (gimbal rate)
        for a, i in enumerate(self.i_phi):
            F[i, i], F[i, i + 1] = 1.0, -1.0
            F[i + 1, i + 1] = 1.0
            if order == 2:
                F[i + 1, i + 2] = 1.0
                F[i + 2, i + 2] = self.alpha_decay
            G[i, a] = 1.0
        self.F, self.G = F, G
        p0_angle = _pair(p0_angle, per)
        q_angle = _pair(q_angle, per)
        if encoder_step_deg:
            q_angle = q_angle.copy()
            q_angle[0] += encoder_rate_variance(encoder_step_deg)
        self._q_angle = np.tile(q_angle, n_axes)
        self._q_gain, self._q_gain_relative = float(q_gain), bool(q_gain_relative)
        self._q_fixed = np.diag(np.concatenate([[0.0], self._q_angle]))
        self._q_now = self._q_fixed.copy()  # the kernel's Q (:meth:`_predict`)
        self._eye = np.eye(self.n)
        self._gain_from_first_light = x0_gain is None
        z0 = np.zeros(self.n)
        z0[0] = self.gain_of_x1(REFERENCE_X1_V) if x0_gain is None else x0_gain
        z0[self.i_phi] = _pair(x0_phi, n_axes)
        self._z0 = z0
        self._p0 = np.diag(np.concatenate([[p0_gain], np.tile(p0_angle, n_axes)]))
        self.use_kernel(DEFAULT_KERNEL)
        self.reset()

    def use_kernel(self, kernel: str) -> None:
        """Predict and update with ``kernel``: "c", the compiled ``kalman.c`` (a run's), or
        "numpy", the reference the tests hold it to (1e-12)."""
        self.kernel = kalman_native.check_kernel(kernel)
        self._native = kalman_native.functions() if kernel == kalman_native.COMPILED else None

    # ---- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the prior, no previous sample, the gimbal at rest."""
        self.z = self._z0.copy()
        self.P = self._p0.copy()
        self._gain_unknown = self._gain_from_first_light
        self._started = False
        self._g_next = (0.0,) * self.n_axes
        self.nis = math.nan
        self.nis_dim = 0
        self.log_likelihood = 0.0  # of the last update (0: none, as for a coasting period)
        self.rejected = False
        self._rejections = 0
        self.last_innovation = (0.0, 0.0)
        if self._fading_est is not None:
            self._fading_est.reset()
        self._reset_measurement()

    def _reset_measurement(self) -> None:
        """Subclasses forget their previous samples here."""

    # ---- turbulence -----------------------------------------------------------------------
    def use_fading(self, mode: str, told: float = 0.0, window_steps: float = 50.0) -> None:
        """How the filter treats turbulent fading of V_d: ``"oracle"`` is told sigma_I^2
        (``told``), ``"estimated"`` estimates it from its own V_d innovations
        (``fading.py``), ``"ignored"`` neither (the default of a tracker built directly)."""
        from uwoc_mj.tracking.fading import FadingVarianceEstimator, fading_mode

        treated = fading_mode(mode)
        self._fading_told = float(told) if treated.told else 0.0
        self._fading_est = FadingVarianceEstimator(window_steps) if treated.estimated else None

    _fading_told = 0.0
    _fading_est = None

    def fading_variance(self) -> float:
        """sigma_I^2 the filter adds for: told, estimated, or 0."""
        if self._fading_est is not None:
            return self._fading_est.value
        return self._fading_told

    def _learn_fading(self, added: float, signal: float) -> None:
        """After an update whose V_d row had ``added`` (V^2) of fading variance in its R, at
        the predicted ``signal`` (V): the estimator takes the row's innovation."""
        if self._fading_est is not None and not self.rejected:
            nu, s = self.last_innovation
            self._fading_est.update(nu, s, added, signal)

    def x1_of_gain(self, gain: float) -> float:
        return gain

    def gain_of_x1(self, x1: float) -> float:
        return x1

    #: Whether the gain state is a logarithm (its variances are then relative already).
    log_gain = False

    def _unit_response(self, reading) -> float:
        """The V_d this filter predicts for x1 = 1 at its current angles and ``reading``'s
        scan (what the first sample is divided by)."""
        return 1.0

    def _init_gain(self, reading) -> None:
        """x1's prior from the first sample with signal (``x0_gain = None``)."""
        x1 = max(float(reading.v_d), 1e-12) / max(self._unit_response(reading), 0.1)
        self.z[0] = self.gain_of_x1(x1)
        if not self.log_gain:
            self.P[0, 0] = self._p0[0, 0] * (x1 / REFERENCE_X1_V) ** 2
        self._gain_unknown = False

    @property
    def log_likelihood(self) -> float:
        """log N(innovation; 0, S) of the last update (0 when there was none, as for a
        coasting period)."""
        if self._likelihood_of is not None:
            nis, S = self._likelihood_of  # noqa: N806 - S, or the kernel's log det S
            if isinstance(S, np.ndarray):
                m, logdet = len(S), np.linalg.slogdet(S)[1]
            else:
                m, logdet = self.nis_dim, S
            self._log_likelihood = -0.5 * (nis + logdet + m * math.log(2.0 * math.pi))
            self._likelihood_of = None
        return self._log_likelihood

    @log_likelihood.setter
    def log_likelihood(self, value: float) -> None:
        self._log_likelihood, self._likelihood_of = float(value), None

    @property
    def x(self) -> np.ndarray:
        """The estimate in the controllers' layout (module docstring); a new array."""
        return np.array(self._x_floats())

    def x1_hat(self) -> float:
        """:attr:`x`'s first entry, x1 (V), without building x."""
        return self.x1_of_gain(self.z.item(0))

    def _x_floats(self) -> list[float]:
        """:attr:`x` as a list of floats (the same numbers)."""
        return self._x_floats_of(self.z)

    def _x_floats_of(self, z: np.ndarray) -> list[float]:
        """:meth:`_x_floats` of the state ``z`` (this filter's layout) instead of its own."""
        out = list(self._x_from_z(z.tolist()))
        out[0] = self.x1_of_gain(out[0])
        g_next = self._g_next
        out[2] = g_next[0] - out[2]  # phidot = g_next - omega per axis
        if self.n_axes == 2:
            out[4] = g_next[1] - out[4]
        return out

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        """One axis's share of :attr:`x` in the one-axis layout [x1, phi, phidot, omega,
        (alpha)]: what that axis's controller reads (for one axis, ``x`` itself)."""
        if self.n_axes == 1:
            return x
        return np.array(self.axis_floats(x, axis))

    def axis_floats(self, x, axis: int = 0) -> Sequence[float]:
        """:meth:`axis_view`'s numbers as floats (a tuple, or for one axis the list of x),
        from ``x`` (an array, or a list of floats such as ``x.tolist()``): what the
        supervisor hands the controllers each period."""
        v = x.tolist() if isinstance(x, np.ndarray) else x
        if self.n_axes == 1:
            return v
        return self._axis_of_x[axis](v)

    def controller_indices(self) -> tuple[int, ...]:
        """Indices in :meth:`axis_view` of [phi, phidot, (alpha)], the LQR's state."""
        return (1, 2) if self.order == 1 else (1, 2, 4)

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) per axis for LQR design, in :meth:`controller_indices` order."""
        return axis_model(self.order, self.alpha_decay)

    def phi_std_deg(self) -> np.ndarray:
        """Standard deviation of each axis's phi estimate (deg)."""
        return np.sqrt(np.diag(self.P)[self.i_phi])

    # ---- prediction --------------------------------------------------------------------
    def _q_gain_now(self) -> float:
        """Q's gain entry for this period: fixed, or scaled with the gain."""
        q_gain = self._q_gain
        if self._q_gain_relative:  # floats: no numpy scalars; max(|z0|, 1e-3) as max has it
            gain = abs(self.z.item(0))
            q_gain *= (1e-3 if 1e-3 > gain else gain) ** 2
        return q_gain

    def _process_noise(self) -> np.ndarray:
        """Q for this period (a new array): the angle entries are fixed, the gain's
        (:meth:`_q_gain_now`) may scale with the gain."""
        q = self._q_fixed.copy()
        q[0, 0] = self._q_gain_now()
        return q

    def _predict(self, gimbal_rate_deg: np.ndarray) -> None:
        """The prediction in numpy (the kernel's is :meth:`_advance`'s)."""
        self.z = self.F @ self.z + self.G @ gimbal_rate_deg
        self.P = self.F @ self.P @ self.F.T + self._process_noise()

    def _advance(self, u_prev, gimbal_rate_deg) -> None:
        n = self.n_axes
        g = _floats(gimbal_rate_deg, n)
        self._advance_floats(_floats(u_prev, n), g)

    def _advance_floats(self, u: tuple[float, ...], g: tuple[float, ...]) -> None:
        """:meth:`_advance` of u_{k-1} and the gimbal's rate as tuples of n floats
        (``_floats``' results)."""
        n = self.n_axes
        if self._started:
            native = self._native
            if native is not None:  # Q in one buffer, its gain entry set per period
                q = self._q_now
                q[0, 0] = self._q_gain_now()
                native[0](self.z, self.P, self.F, self.G, g, q)
            else:
                self._predict(np.array(g))
        lim = self.rate_limit_deg
        self._g_prev = g
        # eq. 6's saturation per axis, in floats (np.clip's result; this runs every period):
        # min(max(v, -lim), lim) as conditionals in the order max and min compare (a nan kept
        # as they keep it: their first argument)
        low = -lim
        v = g[0] + u[0]
        v = low if low > v else v
        first = lim if lim < v else v
        if n == 2:
            v = g[1] + u[1]
            v = low if low > v else v
            self._g_next = (first, lim if lim < v else v)
        else:
            self._g_next = (first,)

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        """No usable measurement at this tick: predict only; return :attr:`x`.

        ``gimbal_rate_deg`` is the encoder's rate over the period that ended (None: the rate
        eq. 6 gave the gimbal, as the tracker expects). The next :meth:`step` starts its
        measurement afresh (no previous sample).
        """
        self._coast(u_prev, gimbal_rate_deg)
        return self.x

    def _coast(self, u_prev, gimbal_rate_deg=None) -> None:
        """:meth:`coast` without the export (the two-model filter exports once)."""
        g = self._g_next if gimbal_rate_deg is None else gimbal_rate_deg
        self._advance(u_prev, g)
        if self.order == 2:  # the target's acceleration is not extrapolated into an outage
            z = self.z  # z[i_alpha] *= COAST_ALPHA_DECAY entry by entry in floats (the same)
            for i in self.i_alpha:
                z[i] = z.item(i) * COAST_ALPHA_DECAY

        self._started = True
        self.nis, self.rejected = math.nan, False
        self.log_likelihood = 0.0
        self._reset_measurement()

    def start_from(self, x1: float, phi_deg, phi_std_deg: float) -> None:
        """Start (after :meth:`reset`) from a first-light fit: x1 (V) known to 10 %, phi per
        axis with std ``phi_std_deg``, the target's bearing rate 0 with its prior variance;
        the next :meth:`step` predicts over the period since the fit's last sample."""
        z, P = self._z0.copy(), self._p0.copy()  # noqa: N806
        z[0] = self.gain_of_x1(max(float(x1), 1e-12))
        P[0, 0] = 0.01 if self.log_gain else (0.1 * x1) ** 2
        for a, i in enumerate(self.i_phi):
            z[i] = float(phi_deg[a])
            P[i, i] = float(phi_std_deg) ** 2
        self.z, self.P = z, P
        self._gain_unknown = False
        self._reset_measurement()
        self._started = True

    def reacquire(self, reading, phi_std_deg: float, omega_std_deg: float = 0.05) -> np.ndarray:
        """The link is back after a search (call after this tick's :meth:`step`): the target
        is within the detector's view, so phi is about -psi on each axis (std
        ``phi_std_deg``, e.g. half the field of view); the bearing rate keeps its estimate
        with std ``omega_std_deg`` (deg/period), alpha restarts at 0 with its prior
        variance, cross-covariances of the angle states are dropped. This tick's sample is not
        used: at phi = -psi the response is flat (no gradient), so the sample could only move
        the gain. Returns x.

        The gain keeps its estimate with at most 5 % relative uncertainty: the link was lost
        by pointing, not by a change of the gain, and the first sample, taken at the edge of
        the field of view where the response is symmetric (no gradient at phi = -psi), must
        not be read as a dimming."""
        psi = _pair(reading.psi_deg, self.n_axes)
        gain_std = 0.05 * (abs(self.z[0]) if self._q_gain_relative else 1.0)
        self.P[0, 1:] = 0.0
        self.P[1:, 0] = 0.0
        self.P[0, 0] = min(self.P[0, 0], gain_std ** 2)
        p0 = np.diag(self._p0)
        for a, i in enumerate(self.i_phi):
            block = [i, i + 1] + ([i + 2] if self.order == 2 else [])
            self.P[block, :] = 0.0
            self.P[:, block] = 0.0
            self.z[i] = -psi[a]
            self.P[i, i] = phi_std_deg ** 2
            self.P[i + 1, i + 1] = omega_std_deg ** 2
            if self.order == 2:
                self.z[i + 2] = 0.0
                self.P[i + 2, i + 2] = p0[i + 2]
        self._reset_measurement()
        self.nis, self.rejected = math.nan, False
        return self.x

    def step(self, reading, u_prev) -> np.ndarray:
        """Take one control period's :class:`~uwoc_mj.tracking.readings.Reading`.

        ``u_prev`` is u_{k-1} (one entry per axis, or a scalar for one axis), the control
        computed at the last tick. Returns :attr:`x`.
        """
        self._step(reading, u_prev)
        return self.x

    def _step(self, reading, u_prev) -> None:
        """:meth:`step` without the export (the two-model filter exports once)."""
        n = self.n_axes
        g = _floats(reading.gimbal_rate_deg, n)
        self._step_floats(reading, _floats(u_prev, n), g)

    def _step_floats(self, reading, u: tuple[float, ...], g: tuple[float, ...],
                     *measured) -> None:
        """:meth:`_step` with u_{k-1} and the gimbal's rate as tuples of n floats
        (``_floats``' results); ``measured`` goes on to :meth:`_measure` (a subclass's
        reading already converted)."""
        self._log_likelihood, self._likelihood_of = 0.0, None  # log_likelihood = 0.0
        self._advance_floats(u, g)
        if self._gain_unknown:
            self._init_gain(reading)
        self._measure(reading, *measured)
        self._started = True

    def _measure(self, reading) -> None:
        raise NotImplementedError

    # ---- update ------------------------------------------------------------------------
    def _update(self, y: np.ndarray, h: Callable[[np.ndarray], np.ndarray],
                jacobian: Callable[[np.ndarray], np.ndarray], R: np.ndarray,  # noqa: N803
                hold_gain: bool = False) -> None:
        """One EKF update (Joseph form); sets ``nis`` and applies the gate. ``hold_gain``: the
        gain state is not corrected (its row of K is zero: a consider update; the Joseph form
        keeps P positive definite for any K)."""
        z, P = self.z, self.P
        H = jacobian(z)  # noqa: N806
        innovation = y - h(z)
        if self._native is not None:
            self._update_native(H, innovation, R, hold_gain)
            return
        S = H @ P @ H.T + R  # noqa: N806
        self.last_innovation = (float(innovation[0]), float(S[0, 0]))
        if singular(S):
            # A noise-free chain without light (R = 0, every row measuring the gain only):
            # the samples carry nothing the prediction lacks. Skipped; the prediction stands.
            self.nis, self.nis_dim, self.rejected = math.nan, len(y), False
            self._likelihood_of = None
            return
        S_inv = np.linalg.inv(S)  # noqa: N806
        nis = float(innovation @ S_inv @ innovation)
        self.nis, self.nis_dim = nis, len(y)
        self._likelihood_of = (nis, S)  # log_likelihood computes it if asked (the IMM does)
        self.rejected = bool(self.gate) and nis > self.gate and self._rejections < MAX_REJECTIONS
        self._rejections = self._rejections + 1 if self.rejected else 0
        if self.rejected:
            return
        K = P @ H.T @ S_inv  # noqa: N806
        if hold_gain:
            K[0, :] = 0.0
        ikh = self._eye - K @ H
        self.z = z + K @ innovation
        P = ikh @ P @ ikh.T + K @ R @ K.T  # noqa: N806
        self.P = 0.5 * (P + P.T)

    def _update_native(self, H, innovation, R, hold_gain: bool) -> None:  # noqa: N803
        """:meth:`_update`'s arithmetic in one call of ``kalman.c`` (z and P in place)."""
        m = len(innovation)
        gate = self.gate if self.gate and self._rejections < MAX_REJECTIONS else 0.0
        status, nis, y0, s00, logdet = self._native[1](
            self.z, self.P, H, innovation, R, 0.0, gate, hold_gain, True)
        self._kernel_status(status, nis, y0, s00, logdet, m)

    def _kernel_status(self, status: int, nis: float, y0: float, s00: float, logdet: float,
                       rows: int) -> None:
        """The bookkeeping of a compiled update's ``status`` (``kalman.c``): the first
        innovation and its variance, the NIS and its degrees of freedom, the gate's verdict
        and the run of rejections. A singular S (a noise-free chain without light, R = 0,
        every row measuring the gain only: the samples carry nothing the prediction lacks)
        leaves the prediction standing."""
        self.last_innovation = (y0, s00)
        self.nis_dim = rows
        if status >= kalman_native.SINGULAR:
            self.nis, self.rejected = math.nan, False
            self._likelihood_of = None
            return
        self.nis = nis
        self._likelihood_of = (nis, logdet)
        self.rejected = status == kalman_native.REJECTED
        self._rejections = self._rejections + 1 if self.rejected else 0
