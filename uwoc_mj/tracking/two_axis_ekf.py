"""Two-axis (pan + tilt) pointing: one joint EKF built on the paper's (Section 3.1).

The photodiode rides a pan/tilt gimbal and a scan stage turns it by psi_pan, psi_tilt on top of
the gimbal's pointing. With pan misalignment a = phi_p + psi_p and tilt misalignment
b = phi_t + psi_t (small elevations), cos(off-axis angle) ~ cos a cos b, exact when either is 0:

    V_d,k = x1 cos(phi_p + psi_p,k) cos(phi_t + psi_t,k) + v_k.

State x = [x1 (V), phi_p, phidot_p, phi_t, phidot_t], angles in degrees (``angle_unit``), rates
in degrees per control period; u = [u_pan, u_tilt] in degrees per period per period. x1 is a
random walk and each axis is eq. 6's double integrator with its own u. The measurement is the
paper's two-sample y_k = [V_d,k, V_d,k-1] (eqs. 13-15), its second row written in x_k through
x_{k-1} = phi - phidot + u_{k-1} per axis, as eq. 15 does for one axis. The Jacobian is analytic
(2 x 5) and carries pi/180 on the angle columns. With phi_t = phidot_t = 0 and tilt not scanned
the filter is :class:`~uwoc_mj.tracking.paper_ekf.PaperEKF` exactly (the tests check this).

Why one joint filter, not a paper filter per axis: both axes share one scalar V_d. A one-axis
filter for pan sees x1 cos(phi_t + psi_t,k) as its "x1", which the tilt scan swings by 0.08 V
(phi_t = 0) to 0.19 V (phi_t = -6 deg) over each 20-step scan period, up to 0.045 V in one step,
against a random walk of 0.001 V per step (Q = 1e-6) or 0.01 V (Q = 1e-4). The paper's model of
x1 cannot follow a periodic change that fast. Measured on the abstract loop (LQR on both axes,
steady x1, rate noise 1e-4, R = 1e-3, start (8, -6) deg, quarter-shifted scan, steps 200-299, 20
seeds): two paper filters give x1 errors of 0.025 V RMS against the joint filter's 0.005 V, a
mean NIS of 2.93 against 1.92 (2 is consistent), and a worst-axis |phi| RMS of 1.48 deg (worst
run 1.98) against 1.25 deg (worst 1.64). The quarter shift limits the angle penalty: over a
period the triangle wave psi_pan is uncorrelated with psi_tilt and with psi_tilt^2. The cost
falls mostly on x1 and on the filter's consistency. Perfect state knowledge gives 0.03 deg, so
the estimator's error, not LQR, sets these numbers.

Scan pattern (:func:`two_axis_scan`): pan uses the paper's 20 angles, tilt the same sequence 5
steps (a quarter period) ahead. |psi_pan| + |psi_tilt| = 10 deg at every step, so the scan
traces a diamond. Local observability of x_0 over one scan period
(:func:`scan_observability_matrix`, x1 = 5 V, filter units): quarter-shifted, rank 5, smallest
singular value 0.0102 (V per deg), condition number 433 at alignment (438 at (0.5, -0.3) deg). In
phase, the pan and tilt columns coincide wherever phi_p = phi_t, giving rank 3 at alignment
(only phi_p + phi_t and its rate can be seen) and a condition number of 2.1e5 at (0.5, -0.3)
deg. A half-period shift (psi_t = -psi_p) is just as degenerate, since it is symmetric in
(phi_p, -phi_t). In the closed loop above, an in-phase scan loses the link: phi runs off by
hundreds of degrees (20-seed mean of the worst-axis RMS: 492 deg).

A steered partner (:data:`X1_RATE_Q_V2`): x1 is the aligned level, C_p I_theta(theta) e^{-cd} / d^2,
and I_theta is the partner's beam (or beacon) at the angle theta its pointing makes with the
line to this end. A partner that points with a gimbal of its own changes theta by degrees
within a few periods whenever it turns onto this end (at first light, after a loss), and x1
then ramps: the transmitter's gimbal starting 8 deg pan, 3 deg tilt off raises the receiver's
x1 from 5.9 to 6.5 V in 0.1-0.14 V steps per period, where x1's random walk (Q = 1e-4 V^2)
allows 0.01 V. Both samples of y_k share x1_k, so the random walk reads the ramp's 0.1 V
between them as misalignment, the innovation gate rejects twice and the third, forced update
moves the angles by 9 deg in one step (the two ends then feed each other's divergence). With
a steered partner the state gets a sixth entry, x1's change per period r:

    x1_k = x1_{k-1} + r_{k-1},   r_k = r_{k-1} + w_r,   Var w_r = :data:`X1_RATE_Q_V2`,

and the second row of h takes x1_{k-1} = x1_k - r_k (eq. 15's treatment of the angle, applied
to x1, neglecting r's own step as eq. 15 neglects x3's). A ramp is then a constant of the
model, not noise: the partner slewing at a steady rate changes theta at a steady rate, and over
the few periods of a turn x1 moves nearly linearly. Why a rate rather than more noise on x1:
the rate lets x1 follow a ramp while each period's x1 stays within the random walk's 0.01 V of
the extrapolated one, whereas a random walk loose enough to follow 0.1 V per period (Q_x1 =
1e-2) leaves x1 free to absorb the scan's own 0.09 V modulation, so the angles are barely
observable (measured on that steered case, 60 s:
tilt 20.9 deg RMS, pan 14.9, against 3.3 and 5.1 deg with the rate; docs/trackers.md). With a
fixed partner the layout stays the paper's five states: nothing turns the partner's beam but
its hull, which the random walk already covers."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.shapes import as_matrix
from uwoc_mj.tracking.paper_ekf import (
    A_PAPER,
    ANGLE_SCALE,
    SCAN_SEQUENCE_DEG,
    TwoSampleEKF,
    scan_angle_deg,
)

#: Quarter of the paper's 20-step scan period: the default pan-to-tilt phase shift.
QUARTER_PERIOD_STEPS = len(SCAN_SEQUENCE_DEG) // 4

#: Eq. 8 per axis: x = [x1, phi_p, phidot_p, phi_t, phidot_t], u = [u_pan, u_tilt].
A_TWO_AXIS = np.zeros((5, 5))
A_TWO_AXIS[0, 0] = 1.0
A_TWO_AXIS[1:3, 1:3] = A_PAPER[1:, 1:]
A_TWO_AXIS[3:5, 3:5] = A_PAPER[1:, 1:]
B_TWO_AXIS = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])

#: With x1's change per period r appended (a steered partner): x1 += r, r a random walk.
A_X1_RATE = np.zeros((6, 6))
A_X1_RATE[:5, :5] = A_TWO_AXIS
A_X1_RATE[0, 5] = A_X1_RATE[5, 5] = 1.0
B_X1_RATE = np.vstack([B_TWO_AXIS, np.zeros((1, 2))])

#: Process variance of x1's change per period r when the partner is steered, (V/period)^2 per
#: period for a 5 V link (scaled with x1_0^2 as Q_EKF's x1 entry is:
#: ``readings.REFERENCE_X1_V``); also r's prior variance. From the trace of a transmitter's
#: gimbal turning onto the receiver (``tests/test_estimation_two_axis.py``): x1 goes from a
#: standstill to 0.1-0.14 V per period at 5.9 V within two periods, i.e. r changes by about
#: 0.1 x 5 / 5.9 = 0.085 V per period in a 5 V link's terms over two periods, a variance of
#: 0.085^2 / 2 = 3.6e-3 per period. Hand check of that ramp: the beacon (Lambertian,
#: 20 deg half-power angle) has order m = -ln 2 / ln cos 20 deg = 11.2, and
#: d ln I / d theta = -m tan theta; at theta = 4 deg, turning 2 deg per period (the trace's
#: slew), that is 11.2 tan(4 deg) 2 pi / 180 = 2.7 % of x1 per period, 0.16 V at 5.9 V. The
#: closed loop changes little between 3e-4 and 3e-3 (docs/trackers.md).
X1_RATE_Q_V2 = 3e-3


def two_axis_scan(
    sequence: Sequence[float], k: int, phase_steps: int = QUARTER_PERIOD_STEPS
) -> tuple[float, float]:
    """(psi_pan, psi_tilt) at step k, degrees: tilt runs ``phase_steps`` ahead of pan.

    Pan is the paper's sequence used cyclically (Section 3); tilt is the same sequence read
    ``phase_steps`` later. With the paper's triangle wave (period 20) and the default shift of
    5 steps, a quarter period, the pair traces a diamond around the gimbal's pointing: when one
    axis crosses zero the other is at its +-10 degree extreme, so at every step at least one
    axis is well off zero and the signs of both misalignments show in V_d.

    Why not in phase (``phase_steps=0``): then psi_pan = psi_tilt and V_d = x1 cos(phi_p + psi)
    cos(phi_t + psi) is symmetric in (phi_p, phi_t). At any state with phi_p = phi_t (the aligned
    state among them) the pan and tilt columns of every Jacobian are equal, so nothing in the
    data separates pan from tilt; see :func:`scan_observability_matrix` for the numbers.
    """
    return scan_angle_deg(sequence, k), scan_angle_deg(sequence, k + phase_steps)


def _angles(x: np.ndarray, u_prev: np.ndarray, psi: np.ndarray, psi_prev: np.ndarray,
            scale: float) -> tuple[float, float, float, float]:
    """Pan and tilt misalignments now and one period ago (eq. 15 per axis), in radians."""
    pp, rp, pt, rt = x[1:5]
    return (
        (pp + psi[0]) * scale,
        (pt + psi[1]) * scale,
        (pp - rp + u_prev[0] + psi_prev[0]) * scale,
        (pt - rt + u_prev[1] + psi_prev[1]) * scale,
    )


def two_axis_measurement(
    x: np.ndarray, u_prev: np.ndarray, psi: np.ndarray, psi_prev: np.ndarray,
    scale: float = ANGLE_SCALE["deg"],
) -> np.ndarray:
    """h: the predicted [V_d,k, V_d,k-1] from x_k, eq. 15 with cos(a) replaced by cos(a) cos(b).

    ``u_prev``, ``psi``, ``psi_prev`` are [pan, tilt] pairs; angles in units of ``scale``
    radians. The second row rewrites x_{k-1} per axis as phi - phidot + u_{k-1} (eq. 11
    inverted, as eq. 15 does), and with a sixth entry r (x1's change per period) x1_{k-1} as
    x1 - r.
    """
    a_now, b_now, a_prev, b_prev = _angles(x, u_prev, psi, psi_prev, scale)
    x1 = x[0]
    x1_prev = x1 - x[5] if len(x) == 6 else x1
    return np.array([
        x1 * math.cos(a_now) * math.cos(b_now),
        x1_prev * math.cos(a_prev) * math.cos(b_prev),
    ])


def two_axis_measurement_jacobian(
    x: np.ndarray, u_prev: np.ndarray, psi: np.ndarray, psi_prev: np.ndarray,
    scale: float = ANGLE_SCALE["deg"],
) -> np.ndarray:
    """The 2 x 5 Jacobian of :func:`two_axis_measurement` (eqs. 16-17 per axis, with pi/180);
    2 x 6 with x1's change per period r as a sixth state (its column: 0, -cos a' cos b')."""
    a_now, b_now, a_prev, b_prev = _angles(x, u_prev, psi, psi_prev, scale)
    x1 = x[0]
    rate = len(x) == 6
    x1_prev = x1 - x[5] if rate else x1
    ca, sa, cb, sb = math.cos(a_now), math.sin(a_now), math.cos(b_now), math.sin(b_now)
    cap, sap, cbp, sbp = math.cos(a_prev), math.sin(a_prev), math.cos(b_prev), math.sin(b_prev)
    d_pan_prev = -x1_prev * sap * cbp * scale
    d_tilt_prev = -x1_prev * cap * sbp * scale
    rows = [
        [ca * cb, -x1 * sa * cb * scale, 0.0, -x1 * ca * sb * scale, 0.0],
        [cap * cbp, d_pan_prev, -d_pan_prev, d_tilt_prev, -d_tilt_prev],
    ]
    if rate:
        rows[0].append(0.0)
        rows[1].append(-cap * cbp)
    return np.array(rows)


def _two_axis_parts(x1, x1_prev, pp, rp, pt, rt, u_prev, psi, psi_prev, scale: float,
                    both: bool) -> tuple:
    """The entries :func:`two_axis_terms` and :func:`two_axis_rate_terms` share, in
    :func:`two_axis_measurement`'s operations and order: (h_now, cos a cos b, dh/dphi_p,
    dh/dphi_t) and, if ``both``, (h_prev, cos a' cos b', dh'/dphi_p, dh'/dphi_t) with the
    previous sample's gain ``x1_prev``."""
    a_now, b_now = (pp + psi[0]) * scale, (pt + psi[1]) * scale
    ca, sa, cb, sb = math.cos(a_now), math.sin(a_now), math.cos(b_now), math.sin(b_now)
    now = (x1 * ca * cb, ca * cb, -x1 * sa * cb * scale, -x1 * ca * sb * scale)
    if not both:
        return now
    a_prev = (pp - rp + u_prev[0] + psi_prev[0]) * scale
    b_prev = (pt - rt + u_prev[1] + psi_prev[1]) * scale
    cap, sap = math.cos(a_prev), math.sin(a_prev)
    cbp, sbp = math.cos(b_prev), math.sin(b_prev)
    return now + (x1_prev * cap * cbp, cap * cbp, -x1_prev * sap * cbp * scale,
                  -x1_prev * cap * sbp * scale)


def two_axis_terms(x: list[float], u_prev, psi, psi_prev, scale: float,
                   both: bool) -> tuple[tuple, tuple]:
    """:func:`two_axis_measurement` and its Jacobian in Python floats, the same operations
    in the same order (so the same bits): (h's rows, the Jacobian's rows flattened), both rows
    if ``both`` else the first (``paper_ekf.TwoSampleEKF``'s ``terms``). ``u_prev``, ``psi``,
    ``psi_prev`` are (pan, tilt) pairs."""
    x1, pp, rp, pt, rt = x
    parts = _two_axis_parts(x1, x1, pp, rp, pt, rt, u_prev, psi, psi_prev, scale, both)
    first = (parts[1], parts[2], 0.0, parts[3], 0.0)
    if not both:
        return (parts[0],), first
    h_prev, c_prev, d_pan_prev, d_tilt_prev = parts[4:]
    return (parts[0], h_prev), first + (c_prev, d_pan_prev, -d_pan_prev, d_tilt_prev,
                                        -d_tilt_prev)


def two_axis_rate_terms(x: list[float], u_prev, psi, psi_prev, scale: float,
                        both: bool) -> tuple[tuple, tuple]:
    """:func:`two_axis_terms` for the six-state layout [x1, phi_p, phidot_p, phi_t, phidot_t,
    r] (a steered partner): the second row's x1 is x1 - r, and r's column is (0, -cos a'
    cos b'). The same operations as :func:`two_axis_measurement` with six states."""
    x1, pp, rp, pt, rt, r = x
    parts = _two_axis_parts(x1, x1 - r, pp, rp, pt, rt, u_prev, psi, psi_prev, scale, both)
    first = (parts[1], parts[2], 0.0, parts[3], 0.0, 0.0)
    if not both:
        return (parts[0],), first
    h_prev, c_prev, d_pan_prev, d_tilt_prev = parts[4:]
    return (parts[0], h_prev), first + (c_prev, d_pan_prev, -d_pan_prev, d_tilt_prev,
                                        -d_tilt_prev, -c_prev)


def _first_row_jacobian(x: np.ndarray, psi: np.ndarray, scale: float) -> np.ndarray:
    return two_axis_measurement_jacobian(x, np.zeros(2), psi, np.zeros(2), scale)[:1]


def scan_observability_matrix(
    x0: Sequence[float],
    sequence: Sequence[float] = SCAN_SEQUENCE_DEG,
    phase_steps: int = QUARTER_PERIOD_STEPS,
    n_steps: int | None = None,
    scale: float = ANGLE_SCALE["deg"],
) -> np.ndarray:
    """Local observability of x_0 from V_d,0..V_d,n-1 with u = 0: rows dV_d,k/dx_0.

    Row k is H_k(x_k) A^k, H_k the one-sample Jacobian at x_k = A^k x_0 with the scan of step
    k (n defaults to one scan period). The rank and singular values of this (n x 5) matrix
    say which combinations of x_0 the scan makes visible; units are the filter's.
    """
    x = as_matrix("x0", x0, (5,)).copy()
    n = len(sequence) if n_steps is None else n_steps
    rows = np.empty((n, 5))
    transition = np.eye(5)
    for k in range(n):
        psi = np.array(two_axis_scan(sequence, k, phase_steps))
        rows[k] = _first_row_jacobian(x, psi, scale)[0] @ transition
        x = A_TWO_AXIS @ x
        transition = A_TWO_AXIS @ transition
    return rows


@dataclass(frozen=True)
class TwoAxisEKFSettings:
    """The joint filter's tuning, all diagonal; state order [x1, phi_p, phidot_p, phi_t, phidot_t].

    Units: x1 in V, angles in ``angle_unit``, rates in ``angle_unit`` per period; r_diag in V^2
    for [V_d,k, V_d,k-1].
    """

    x0: tuple[float, float, float, float, float]
    p0_diag: tuple[float, float, float, float, float]
    q_diag: tuple[float, float, float, float, float]
    r_diag: tuple[float, float]
    angle_unit: str = "deg"
    #: None: x1 a random walk (the paper's five states). A variance (V/period)^2 per period
    #: for a 5 V link: x1's change per period r is a sixth state, a random walk of this
    #: variance, with this prior variance and 0 as its prior (a steered partner:
    #: :data:`X1_RATE_Q_V2`); scaled with x1_0^2 as the x1 entries are.
    x1_rate_q: float | None = None


class TwoAxisEKF(TwoSampleEKF):
    """One EKF over [x1, phi_p, phidot_p, phi_t, phidot_t] with the two-sample measurement.

    Prediction is eqs. 11-12 with :data:`A_TWO_AXIS`, :data:`B_TWO_AXIS`; the update is eqs.
    18-20 with :func:`two_axis_measurement` and its Jacobian. Only configuration: the
    mechanics (first step with one sample, coasting, Joseph-form P) are
    :class:`~uwoc_mj.tracking.paper_ekf.TwoSampleEKF`'s. ``u_prev`` and ``psi_deg`` are (pan, tilt).
    With ``settings.x1_rate_q`` the state is [x1, phi_p, phidot_p, phi_t, phidot_t, r]
    (:data:`A_X1_RATE`, :func:`two_axis_rate_terms`); the first five entries keep their
    places, so the controllers and the trace read it as they read the five.
    """

    def __init__(self, settings: TwoAxisEKFSettings, engine: str | None = None) -> None:
        self.settings = settings
        q_rate = settings.x1_rate_q
        F, B, terms = A_TWO_AXIS, B_TWO_AXIS, _terms  # noqa: N806
        x0, p0, q = settings.x0, settings.p0_diag, settings.q_diag
        gain_indices = (0,)
        if q_rate is not None:
            F, B, terms = A_X1_RATE, B_X1_RATE, _rate_terms  # noqa: N806
            x0 = None if x0 is None else tuple(as_matrix("estimator.x0", x0, (5,))) + (0.0,)
            p0 = tuple(as_matrix("estimator.p0_diag", p0, (5,))) + (q_rate,)
            q = tuple(as_matrix("estimator.q_diag", q, (5,))) + (q_rate,)
            gain_indices = (0, 5)
        super().__init__(F=F, B=B, x0=x0, p0_diag=p0, q_diag=q,
                         r_diag=settings.r_diag, h=_measurement, jacobian=_jacobian,
                         angle_unit=settings.angle_unit, engine=engine, terms=terms,
                         gain_indices=gain_indices)
        if self._native is not None:  # the period in one call (the same operations)
            self._two_axis_step = self._native[5]


def _as_pair(name: str, value) -> np.ndarray:
    return as_matrix(name, value, (2,))


def _measurement(x, u_prev, psi, psi_prev, scale):
    return two_axis_measurement(x, _as_pair("u_prev", u_prev), _as_pair("psi_deg", psi),
                                _as_pair("psi_deg", psi_prev), scale)


def _jacobian(x, u_prev, psi, psi_prev, scale):
    return two_axis_measurement_jacobian(x, _as_pair("u_prev", u_prev),
                                         _as_pair("psi_deg", psi),
                                         _as_pair("psi_deg", psi_prev), scale)


def _check_pairs(u_prev, psi, psi_prev, both: bool) -> None:
    """The numpy functions' error for a wrong shape, before the float terms unpack pairs."""
    if len(psi) != 2 or (both and (len(u_prev) != 2 or len(psi_prev) != 2)):
        _as_pair("psi_deg", psi)
        _as_pair("u_prev", u_prev)


def _terms(x, u_prev, psi, psi_prev, scale, both):
    _check_pairs(u_prev, psi, psi_prev, both)
    return two_axis_terms(x, u_prev, psi, psi_prev, scale, both)


def _rate_terms(x, u_prev, psi, psi_prev, scale, both):
    _check_pairs(u_prev, psi, psi_prev, both)
    return two_axis_rate_terms(x, u_prev, psi, psi_prev, scale, both)
