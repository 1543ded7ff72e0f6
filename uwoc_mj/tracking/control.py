"""Controllers with one interface: ``command(x_hat) -> u`` in the paper's units.

x_hat = [x1 (V), x2 = phi (deg), x3 = change of phi per period (deg)]; u is the change of x3
over one period (eq. 6), so u is in degrees per period per period. The reference is phi = 0.

- "lqr": u = -K_LQR [x2, x3] with K_LQR from the discrete Riccati equation (eqs. 22-25).
- "p": the paper's eq. 21, u = -G1 x2 - G2 x3 (Table 1: G = [0.1, 0.4]).
- "pi", "pid": a PID on the misalignment whose output is the gimbal's rate command r (deg per
  period); the inner rate loop is closed from the estimate, u = r - x3_hat. The paper gives no
  PI/PID structure or gains; DEFAULT_GAINS below are ours (see paper/report.py's report.md).
- "lqi": LQR with integral action on the pointing error (:func:`design_lqi` on the model
  augmented with s_k = sum of phi), Table 1's weights plus ``q_integral``.
- "none": u = 0 (open loop: the gimbal holds its rate).

Variants are parameters, not subclasses: "lqr" and "p" are both :class:`StateFeedback`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.linalg

from uwoc_mj.shapes import as_matrix

#: The (x2, x3) subsystem of eq. 8, on which LQR is designed.
A_PHI = np.array([[1.0, 1.0], [0.0, 1.0]])
B_PHI = np.array([[0.0], [1.0]])

CONTROLLER_KINDS = ("lqr", "p", "pi", "pid", "lqi", "none")


def dlqr(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray  # noqa: N803
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete LQR (eqs. 23-24): return K, the Riccati solution X and the closed-loop poles.

    Minimises sum x'Qx + u'Ru for x_{k+1} = A x_k + B u_k with u = -K x (python-control's
    ``dlqr`` convention).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))  # noqa: N806
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))  # noqa: N806
    B = np.atleast_2d(np.asarray(B, dtype=float))  # noqa: N806
    m = B.shape[1]
    B = as_matrix("B", B, (n, m))  # noqa: N806
    Q = as_matrix("Q", np.atleast_2d(Q), (n, n))  # noqa: N806
    R = as_matrix("R", np.atleast_2d(R), (m, m))  # noqa: N806
    X = scipy.linalg.solve_discrete_are(A, B, Q, R)  # noqa: N806
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A)  # noqa: N806
    poles = np.linalg.eigvals(A - B @ K)
    return K, X, poles


class Controller(Protocol):
    """What the loop needs of a controller."""

    def command(self, x_hat: np.ndarray) -> float:
        """u_k from the estimate x_hat_k."""

    def reset(self) -> None:
        """Forget any internal state (integrators)."""


@dataclass
class StateFeedback:
    """u = -gain . [x2, x3]: the paper's P controller (eq. 21) and LQR (eq. 25)."""

    gain: tuple[float, float]

    def command(self, x_hat: np.ndarray) -> float:
        return -(self.gain[0] * x_hat[1] + self.gain[1] * x_hat[2])

    def reset(self) -> None:
        pass


@dataclass
class PID:
    """PID on phi producing a rate command r; u = r - x3_hat closes the rate loop.

    r_k = -(kp x2_hat + ki sum_{j<=k} x2_hat_j + kd x3_hat), per control period. The derivative
    of phi is the estimated rate x3_hat (no differencing of noisy estimates). ``kd = 0`` is PI.
    """

    kp: float
    ki: float
    kd: float = 0.0
    _integral: float = field(default=0.0, repr=False)

    def command(self, x_hat: np.ndarray) -> float:
        self._integral += x_hat[1]
        rate_command = -(self.kp * x_hat[1] + self.ki * self._integral + self.kd * x_hat[2])
        return rate_command - x_hat[2]

    def reset(self) -> None:
        self._integral = 0.0


def lqr_gain(q_diag: tuple[float, float], r: float) -> tuple[float, float]:
    """K_LQR for Q = diag(q_diag), R = r on the (x2, x3) subsystem.

    Remembered per (q_diag, r): a run asks for the same gain when its scenario is checked,
    overridden and built (each Riccati solution costs about 3 ms of start-up)."""
    return _lqr_gain(tuple(float(q) for q in q_diag), float(r))


@functools.lru_cache(maxsize=64)
def _lqr_gain(q_diag: tuple[float, ...], r: float) -> tuple[float, float]:
    K, _, _ = dlqr(A_PHI, B_PHI, np.diag(q_diag), np.array([[r]]))  # noqa: N806
    return float(K[0, 0]), float(K[0, 1])


def make_controller(kind: str, gains: dict) -> Controller:
    """Build a controller of ``kind`` from its gains table (the scenario's [controller.KIND])."""
    if kind == "lqr":
        return StateFeedback(lqr_gain(tuple(gains["q_diag"]), float(gains["r"])))
    if kind == "p":
        return StateFeedback(tuple(gains["gain"]))
    if kind in ("pi", "pid"):
        return PID(float(gains["kp"]), float(gains["ki"]), float(gains.get("kd", 0.0)))
    if kind == "lqi":
        return design_lqi(A_PHI, B_PHI, tuple(gains["q_diag"]), float(gains["q_integral"]),
                          float(gains["r"]), (1, 2))
    if kind == "none":
        return StateFeedback((0.0, 0.0))
    raise ValueError(f"controller kind must be one of {CONTROLLER_KINDS}, got {kind!r}")


#: Each controller's default gains: the one place they live (scenario defaults read these).
#: LQR and P are Table 1's. PI/PID are ours, chosen on the noise-free abstract model from
#: x0 = [5, 2, 3] to show the behaviours of Figs. 6-8 (|x2| < 0.2 for good after k steps):
#: PI settles in 28 steps and undershoots to -1.47; the derivative term allows a larger kp and
#: settles in 18 steps, undershooting to -0.21 (Fig. 7); a larger ki undershoots to -0.98
#: (Fig. 8, PID_OVERSHOOT_GAINS). tests/test_control.py checks these figures. LQI adds a unit
#: weight on the integral of phi to Table 1's weights (docs/trackers.md measures it).
DEFAULT_GAINS: dict[str, dict] = {
    "lqr": {"q_diag": (30.0, 1.0), "r": 1000.0},
    "p": {"gain": (0.1, 0.4)},
    "pi": {"kp": 0.2, "ki": 0.02},
    "pid": {"kp": 0.5, "ki": 0.01, "kd": 0.6},
    "lqi": {"q_diag": (30.0, 1.0), "q_integral": 1.0, "r": 1000.0},
    "none": {},
}

#: R of LQR and LQI designed for the trackers (``estimator.kind`` other than "paper"):
#: Table 1's Q with a faster R. Measured on the abstract sway (tests/test_trackers.py) and the
#: embodied one (docs/trackers.md): target_motion follows with less lag (1.74 deg RMS against
#: 1.97 with R = 1000), and the quadrant tracker loses a swaying transmitter with R = 1000.
TRACKER_R = 10.0

#: Fig. 8's variant: the same PID with a larger integral gain, which overshoots.
PID_OVERSHOOT_GAINS = {"kp": 0.5, "ki": 0.06, "kd": 0.6}


# ---- Issue 10: LQR on a tracker's own model, LQI ----------------------------------------------


@dataclass
class LinearFeedback:
    """u = -gain . x_hat[indices]: LQR on any state layout (e.g. [phi, phidot, alpha] of a
    tracker with the target's motion, ``tracking/bearing_ekf``; alpha's gain is the
    feed-forward of the target's acceleration)."""

    gain: tuple[float, ...]
    indices: tuple[int, ...] = (1, 2)

    def command(self, x_hat: np.ndarray) -> float:
        return -float(sum(g * x_hat[i] for g, i in zip(self.gain, self.indices, strict=True)))

    def reset(self) -> None:
        pass


def design_lqr(A: np.ndarray, B: np.ndarray, q_diag, r: float,  # noqa: N803
               indices: tuple[int, ...] | None = None) -> LinearFeedback:
    """LQR for x_{k+1} = A x_k + B u_k, Q = diag(q_diag) (zeros allowed for states that are
    not penalised, e.g. a decaying disturbance), R = r; the controller reads x_hat[indices]
    (default 1..n, the paper's layout). :func:`dlqr` gives the gain."""
    A = np.atleast_2d(np.asarray(A, dtype=float))  # noqa: N806
    n = A.shape[0]
    K, _, _ = dlqr(A, B, np.diag(as_matrix("q_diag", q_diag, (n,))), np.array([[r]]))  # noqa: N806
    idx = tuple(range(1, n + 1)) if indices is None else tuple(indices)
    return LinearFeedback(tuple(float(k) for k in K[0]), idx)


def lqi_model(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) augmented with s_{k+1} = s_k + phi_k (phi the first state): LQR with integral
    action on the pointing error. The integral is the last state."""
    A = np.atleast_2d(np.asarray(A, dtype=float))  # noqa: N806
    B = np.atleast_2d(np.asarray(B, dtype=float))  # noqa: N806
    n = A.shape[0]
    Aa = np.zeros((n + 1, n + 1))  # noqa: N806
    Aa[:n, :n] = A
    Aa[n, 0] = Aa[n, n] = 1.0
    return Aa, np.vstack([B, np.zeros((1, B.shape[1]))])


@dataclass
class LQI:
    """LQR with integral action: u = -K [x_hat[indices], s], s_k = sum_{j<=k} phi_hat_j.

    ``gain`` has one entry per index plus the integral's last; ``indices[0]`` is phi.
    Designed by :func:`design_lqi` on :func:`lqi_model`. ``integral_limit`` (deg periods)
    bounds s (anti-windup: a lost link must not wind it up)."""

    gain: tuple[float, ...]
    indices: tuple[int, ...] = (1, 2)
    integral_limit: float = 200.0
    _integral: float = field(default=0.0, repr=False)

    def command(self, x_hat: np.ndarray) -> float:
        lim = self.integral_limit
        self._integral = min(lim, max(-lim, self._integral + x_hat[self.indices[0]]))
        state = [x_hat[i] for i in self.indices] + [self._integral]
        return -float(sum(g * v for g, v in zip(self.gain, state, strict=True)))

    def reset(self) -> None:
        self._integral = 0.0


def design_lqi(A: np.ndarray, B: np.ndarray, q_diag, q_integral: float, r: float,  # noqa: N803
               indices: tuple[int, ...] | None = None) -> LQI:
    """LQI: LQR on :func:`lqi_model`(A, B) with Q = diag(q_diag + (q_integral,)), R = r."""
    Aa, Ba = lqi_model(A, B)  # noqa: N806
    n = Aa.shape[0] - 1
    q = tuple(as_matrix("q_diag", q_diag, (n,))) + (float(q_integral),)
    K, _, _ = dlqr(Aa, Ba, np.diag(q), np.array([[r]]))  # noqa: N806
    idx = tuple(range(1, n + 1)) if indices is None else tuple(indices)
    return LQI(tuple(float(k) for k in K[0]), idx)
