"""Controllers with one interface: ``command(x_hat) -> u`` in the paper's units.

x_hat = [x1 (V), x2 = phi (deg), x3 = change of phi per period (deg)]; u is the change of x3
over one period (eq. 6), so u is in degrees per period per period. The reference is phi = 0.

A family of kinds, :data:`CONTROLLERS`, chosen by ``controller.kind``; each kind is a class
with its own ``Config`` (a :class:`ControllerConfig`) and ``from_config(config, plant)``,
which designs it on an :class:`AxisPlant`: the tracker's own model of one axis.

- "lqr": u = -K_LQR [x2, x3] with K_LQR from the discrete Riccati equation (eqs. 22-25), on
  the tracker's model (its target acceleration, if modelled, weighted 0 and fed forward).
- "p": the paper's eq. 21, u = -G1 x2 - G2 x3 (Table 1: G = [0.1, 0.4]).
- "pi", "pid": a PID on the misalignment whose output is the gimbal's rate command r (deg per
  period); the inner rate loop is closed from the estimate, u = r - x3_hat. The paper gives no
  PI/PID structure or gains; the defaults are ours (see paper/report.py's report.md).
- "lqi": LQR with integral action on the pointing error (:func:`design_lqi` on the model
  augmented with s_k = sum of phi), Table 1's weights plus ``q_integral``.
- "none": u = 0 (open loop: the gimbal holds its rate).

Variants are parameters, not subclasses: "lqr", "p" and "none" are all :class:`StateFeedback`.
Defaults: LQR and P are Table 1's. PI/PID are ours, chosen on the noise-free abstract model
from x0 = [5, 2, 3] to show the behaviours of Figs. 6-8 (|x2| < 0.2 for good after k steps):
PI settles in 28 steps and undershoots to -1.47; the derivative term allows a larger kp and
settles in 18 steps, undershooting to -0.21 (Fig. 7); a larger ki undershoots to -0.98 (Fig. 8,
:data:`PID_OVERSHOOT_GAINS`). tests/test_control.py checks these figures. LQI adds a unit
weight on the integral of phi to Table 1's weights (docs/trackers.md measures it). To add a
controller: a module with a kind class (``Config``, ``from_config``) and
``@CONTROLLERS.register("name")``.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from uwoc_mj.config import Invalid, Registry, param
from uwoc_mj.shapes import as_matrix

#: The (x2, x3) subsystem of eq. 8, on which LQR is designed.
A_PHI = np.array([[1.0, 1.0], [0.0, 1.0]])
B_PHI = np.array([[0.0], [1.0]])



class ControllerKind(Protocol):
    """What a controller kind's class is (checked when it registers): its ``Config`` derives
    from :class:`ControllerConfig` (the control period lives there) and ``from_config``
    designs a :class:`Controller` on one axis's plant."""

    #: The kind's keys: a frozen dataclass deriving from :class:`ControllerConfig`.
    Config: ClassVar[type]

    @staticmethod
    def from_config(config: Any, plant: AxisPlant) -> Controller:
        """The controller of one axis, designed on ``plant`` (the tracker's model)."""


CONTROLLERS = Registry("controller", doc="which controller closes the loop",
                       contract=ControllerKind)


def dlqr(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray  # noqa: N803
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete LQR (eqs. 23-24): return K, the Riccati solution X and the closed-loop poles.

    Minimises sum x'Qx + u'Ru for x_{k+1} = A x_k + B u_k with u = -K x (python-control's
    ``dlqr`` convention). The gain is checked to stabilise (every closed-loop pole inside the
    unit circle). Where no solver gives such a gain for Q and R as given, the problem
    is solved scaled (Q and R over their largest diagonal entry: the same K, X scaled back).
    ValueError if no gain stabilises (e.g. a state on the unit circle that Q does not weigh:
    the controller kinds floor their weights first, :func:`floored_weights`).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))  # noqa: N806
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))  # noqa: N806
    B = np.atleast_2d(np.asarray(B, dtype=float))  # noqa: N806
    m = B.shape[1]
    B = as_matrix("B", B, (n, m))  # noqa: N806
    Q = as_matrix("Q", np.atleast_2d(Q), (n, n))  # noqa: N806
    R = as_matrix("R", np.atleast_2d(R), (m, m))  # noqa: N806
    solved = _stabilising(A, B, Q, R)
    if solved is None:
        # The same problem scaled so that its largest weight is 1 (K is unchanged, X scales):
        # scipy's Schur reordering fails for R far from Q (R = 1e8 against Q ~ 1 on
        # OpenBLAS) where the scaled problem solves.
        scale = max(float(np.max(np.abs(np.diag(Q)))), float(np.max(np.abs(np.diag(R)))))
        Qs, Rs = Q / scale, R / scale  # noqa: N806
        solved = _stabilising(A, B, Qs, Rs)
        if solved is None:
            raise ValueError(f"no stabilising LQR gain for Q = diag({np.diag(Q).tolist()}) "
                             f"and R = {R.tolist()}")
        solved = (solved[0], solved[1] * scale, solved[2])
    return solved


def _stabilising(A, B, Q, R):  # noqa: N803
    """(K, X, poles) when a Riccati solver succeeds with a finite gain whose closed loop
    A - B K has every pole inside the unit circle; else None. The doubling iteration
    (:func:`solve_dare`, numpy: a run needs no scipy) first, scipy's Schur solver where it
    does not converge."""
    solved = _gain(A, B, Q, R, solve_dare)
    if solved is None:
        import scipy.linalg  # only for the problems the doubling does not solve

        solved = _gain(A, B, Q, R, scipy.linalg.solve_discrete_are)
    return solved


def _gain(A, B, Q, R, solver):  # noqa: N803
    try:
        with warnings.catch_warnings():  # scipy warns on its way to failing
            warnings.simplefilter("ignore", RuntimeWarning)
            X = solver(A, B, Q, R)  # noqa: N806
            K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A)  # noqa: N806
            poles = np.linalg.eigvals(A - B @ K)
    except (ValueError, ArithmeticError):  # numpy's LinAlgError is a ValueError
        return None
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(X)) and np.all(np.isfinite(poles))
            and float(np.max(np.abs(poles))) < 1.0):
        return None
    return K, X, poles


#: The doubling iteration's stop: successive X within this relative change (1-norm).
DARE_TOLERANCE = 1e-14
DARE_MAX_DOUBLINGS = 100


def solve_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray,  # noqa: N803
               R: np.ndarray) -> np.ndarray:  # noqa: N803
    """The stabilising solution X of the discrete algebraic Riccati equation
    X = A'XA - A'XB (B'XB + R)^-1 B'XA + Q, by the structured doubling algorithm (Chu, Fan,
    Lin and Wang, "Structure-preserving algorithms for periodic discrete-time algebraic
    Riccati equations", Int. J. Control 77 (2004) 767-788): with G = B R^-1 B' and
    W = I + G_k H_k,

        A_{k+1} = A_k W^-1 A_k,  G_{k+1} = G_k + A_k W^-1 G_k A_k',
        H_{k+1} = H_k + A_k' H_k W^-1 A_k,   from (A, G, Q);

    H_k converges quadratically to X (each step doubles the horizon of the Riccati
    recursion). In numpy, so that designing a gain needs no scipy (start-up:
    docs/performance.md). Raises ArithmeticError when it does not converge."""
    n = A.shape[0]
    eye = np.eye(n)
    a, g, h = A, B @ np.linalg.solve(R, B.T), Q
    for _ in range(DARE_MAX_DOUBLINGS):
        w = eye + g @ h
        w_a, w_g = np.linalg.solve(w, a), np.linalg.solve(w, g)
        g_next = g + a @ w_g @ a.T
        h_next = h + a.T @ h @ w_a
        a = a @ w_a
        if not np.all(np.isfinite(h_next)):
            break
        change = np.linalg.norm(h_next - h, 1)
        g, h = g_next, h_next
        if change <= DARE_TOLERANCE * np.linalg.norm(h, 1):
            return 0.5 * (h + h.T)
    raise ArithmeticError("the Riccati doubling iteration did not converge")


class Controller(Protocol):
    """What the loop needs of a controller. One whose ``command`` takes any sequence of
    floats (a list or tuple as well as an array) says so with a class attribute
    ``reads_floats = True``; the supervisor then hands it each axis's view as floats, else as
    an array. One that does not turn the gimbal towards its estimate (open loop) says so with
    ``steers = False``: the supervisor then adds no step of its own beyond a quadrant
    detector's linear range (``tracking/quadrant_recovery.py``)."""

    def command(self, x_hat: np.ndarray) -> float:
        """u_k from the estimate x_hat_k."""

    def reset(self) -> None:
        """Forget any internal state (integrators)."""


@dataclass
class StateFeedback:
    """u = -gain . x_hat[indices]: the paper's P controller (eq. 21) and LQR (eq. 25) on
    (x2, x3), and LQR on any tracker's layout (e.g. [phi, phidot, alpha] of a tracker with
    the target's motion, ``tracking/bearing_ekf``; alpha's gain is the feed-forward of the
    target's acceleration)."""

    gain: tuple[float, ...]
    indices: tuple[int, ...] = (1, 2)
    #: Whether it turns the gimbal towards the estimate (False: the open loop of "none").
    steers: bool = True

    #: :meth:`command` takes a list of floats as well as an array (the supervisor's choice).
    reads_floats = True

    def __post_init__(self) -> None:
        if len(self.gain) != len(self.indices):
            raise ValueError(f"expected one gain per index {self.indices}, got {self.gain}")

    def command(self, x_hat: np.ndarray) -> float:
        """-(gain[0] x[i0] + gain[1] x[i1] + ...), summed left to right."""
        gain, indices = self.gain, self.indices
        if type(x_hat) is np.ndarray and x_hat.ndim == 1:
            x_hat = x_hat.tolist()  # floats: the same products, without numpy's scalars
        n = len(gain)
        if n == 2:
            return -(gain[0] * x_hat[indices[0]] + gain[1] * x_hat[indices[1]])
        if n == 3:
            return -(gain[0] * x_hat[indices[0]] + gain[1] * x_hat[indices[1]]
                     + gain[2] * x_hat[indices[2]])
        total = gain[0] * x_hat[indices[0]]
        for g, i in zip(gain[1:], indices[1:], strict=True):
            total = total + g * x_hat[i]
        return -total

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

    #: :meth:`command` takes a list of floats as well as an array (the supervisor's choice).
    reads_floats = True

    def command(self, x_hat: np.ndarray) -> float:
        self._integral += x_hat[1]
        rate_command = -(self.kp * x_hat[1] + self.ki * self._integral + self.kd * x_hat[2])
        return rate_command - x_hat[2]

    def reset(self) -> None:
        self._integral = 0.0


#: The LQR and LQI kinds raise each weight they are given (q_diag's entries, q_integral, r)
#: to this fraction of the largest of them (:func:`floored_weights`): a pointing error or an
#: integral weighted 0 (or 5e-324) leaves a pole of the double integrator on the unit circle
#: and the Riccati equation without a stabilising solution. At the floor the slowest pole is
#: about 1 - WEIGHT_FLOOR^(1/4) = 1 - 1e-3 per period; weights as Table 1's (30, 1 and 1000)
#: are far above it and design exactly the gains they always did.
WEIGHT_FLOOR = 1e-12

#: R of LQR and LQI on a tracker that does not choose its own (``TrackerKind.default_lqr_r``).
DEFAULT_LQR_R = 10.0
#: Table 1's R, the paper's tracker's (Q = diag(30, 1) with it gives K = [0.1287, 0.5764]).
TABLE1_LQR_R = 1000.0


def floored_weights(q_diag, r: float, q_integral: float | None = None
                    ) -> tuple[tuple[float, ...], float, float | None]:
    """(q_diag, r, q_integral) as given when each is at least :data:`WEIGHT_FLOOR` of the
    largest; else all divided by the largest (which changes no gain) and raised to the floor."""
    given = [float(q) for q in q_diag] + [float(r)]
    if q_integral is not None:
        given.append(float(q_integral))
    largest = max(given)
    if min(given) < WEIGHT_FLOOR * largest or not WEIGHT_FLOOR * largest > 0.0:
        given = [max(v / largest, WEIGHT_FLOOR) for v in given]
    n = len(q_diag)
    return tuple(given[:n]), given[n], None if q_integral is None else given[n + 1]


def lqr_gain(q_diag: tuple[float, float], r: float) -> tuple[float, float]:
    """K_LQR on the paper's (x2, x3) subsystem for Q = diag(q_diag), R = r (as given)."""
    return _dlqr_gain(_key(A_PHI), _key(B_PHI), tuple(float(q) for q in q_diag), float(r))


def _key(a: np.ndarray) -> tuple:
    return tuple(map(tuple, np.atleast_2d(a).tolist()))


@functools.lru_cache(maxsize=64)
def _dlqr_gain(a: tuple, b: tuple, q_diag: tuple[float, ...], r: float) -> tuple[float, ...]:
    """The LQR gain row, remembered per problem: a run asks for the same one when its
    scenario is checked, overridden and built."""
    K, _, _ = dlqr(np.array(a), np.array(b), np.diag(q_diag), np.array([[r]]))  # noqa: N806
    return tuple(float(k) for k in K[0])


def design_lqr(A: np.ndarray, B: np.ndarray, q_diag, r: float,  # noqa: N803
               indices: tuple[int, ...] | None = None) -> StateFeedback:
    """LQR for x_{k+1} = A x_k + B u_k, Q = diag(q_diag) (zeros allowed for states that are
    not penalised, e.g. a decaying disturbance), R = r; the controller reads x_hat[indices]
    (default 1..n, the paper's layout). :func:`dlqr` gives the gain."""
    A = np.atleast_2d(np.asarray(A, dtype=float))  # noqa: N806
    n = A.shape[0]
    q = tuple(float(v) for v in as_matrix("q_diag", q_diag, (n,)))
    idx = tuple(range(1, n + 1)) if indices is None else tuple(indices)
    return StateFeedback(_dlqr_gain(_key(A), _key(np.asarray(B, dtype=float)), q, float(r)),
                         idx)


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

    #: :meth:`command` takes a list of floats as well as an array (the supervisor's choice).
    reads_floats = True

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


# --------------------------------------------------------------------------- the kinds


@dataclass(frozen=True)
class AxisPlant:
    """One axis as its controller is designed on: x_{k+1} = A x_k + B u_k in the state the
    controller reads at ``indices`` of the tracker's axis view; ``lqr_r`` is R when a kind's
    ``r`` is not given (the tracker's own, ``TrackerKind.default_lqr_r``); ``alpha_feedforward``
    scales the gain on a third state (the target's bearing acceleration), 1 being the design's
    full feed-forward."""

    A: np.ndarray
    B: np.ndarray
    indices: tuple[int, ...] = (1, 2)
    lqr_r: float = DEFAULT_LQR_R
    alpha_feedforward: float = 1.0

    @classmethod
    def of(cls, tracker) -> AxisPlant:
        """The plant of one axis of ``tracker`` (the trackers' interface)."""
        A, B = tracker.axis_model()  # noqa: N806
        return cls(A, B, tuple(tracker.controller_indices()),
                   float(getattr(tracker, "default_lqr_r", DEFAULT_LQR_R)),
                   float(getattr(tracker, "alpha_feedforward", 1.0)))

    @property
    def n(self) -> int:
        return int(np.atleast_2d(self.A).shape[0])


#: The paper's (x2, x3) subsystem with Table 1's R.
PAPER_PLANT = AxisPlant(A_PHI, B_PHI, lqr_r=TABLE1_LQR_R)


@dataclass(frozen=True)
class ControllerConfig:
    """The key every controller has."""

    period_s: float = param(0.1, lo=0.01, hi=10.0,
                            doc="control period (one paper step); at least 10 ms, the scan "
                            "stage's settling time (models/receiver/receiver.xml)")


CONTROLLERS.config_base = ControllerConfig


def _q_param():
    return param((30.0, 1.0), lo=0.0, hi=1e9, doc="Q_LQR diagonal on (x2, x3), eq. 22")


def _r_param():
    return param(None, lo=0.0, lo_open=True, hi=1e8, doc="R_LQR, eq. 22 (a weight below "
                 f"{WEIGHT_FLOOR:g} of the largest counts as that: docs/trackers.md)",
                 unset=f"the tracker's: {TABLE1_LQR_R:g} for paper (Table 1), "
                 f"{DEFAULT_LQR_R:g} for the others")


def _feed_forward(gain: tuple[float, ...], plant: AxisPlant) -> tuple[float, ...]:
    if plant.n > 2 and plant.alpha_feedforward != 1.0:
        return (*gain[:2], gain[2] * plant.alpha_feedforward, *gain[3:])
    return gain


def _padded(q_diag, plant: AxisPlant) -> tuple[float, ...]:
    return tuple(q_diag) + (0.0,) * (plant.n - 2)


def _design(kind: str, config, plant: AxisPlant):
    """The kind's controller on ``plant`` from its floored weights; a weight combination
    with no stabilising gain is refused naming its keys (:class:`Invalid`)."""
    given_r = plant.lqr_r if config.r is None else config.r
    q_integral = getattr(config, "q_integral", None)
    q, r, q_integral = floored_weights(config.q_diag, given_r, q_integral)
    try:
        if q_integral is None:
            return design_lqr(plant.A, plant.B, _padded(q, plant), r, plant.indices)
        return design_lqi(plant.A, plant.B, _padded(q, plant), q_integral, r, plant.indices)
    except ValueError:  # no stabilising gain (numpy's LinAlgError is a ValueError too)
        keys = "q_diag, r" + (" and q_integral" if q_integral is not None else "")
        given = f"q_diag = {list(config.q_diag)}, r = {given_r}" + (
            f", q_integral = {config.q_integral}" if q_integral is not None else "")
        raise Invalid("r", f"the {kind.upper()} Riccati equation has no stabilising solution "
                      f"for {given} on this tracker's model; expected other weights "
                      f"({keys})") from None


def _check_design(kind: str, config) -> None:
    """Does the kind design a stabilising gain on the paper's (x2, x3) with r as given?"""
    if config.r is not None:
        _design(kind, config, PAPER_PLANT)


@CONTROLLERS.register("lqr")
class LQR:
    """Discrete LQR (eqs. 22-25) on the tracker's own model: Table 1's weights."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        q_diag: tuple[float, float] = _q_param()
        r: float | None = _r_param()

        def validate(self) -> None:
            _check_design("lqr", self)

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> StateFeedback:
        c = _design("lqr", config, plant)
        return StateFeedback(_feed_forward(c.gain, plant), c.indices)


@CONTROLLERS.register("p")
class Proportional:
    """The paper's P controller, eq. 21: u = -G1 x2 - G2 x3 (Table 1)."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        gain: tuple[float, float] = param((0.1, 0.4), lo=0.0, hi=1e3,
                                          doc="G of eq. 21 on (x2, x3)")

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> StateFeedback:
        return StateFeedback(tuple(config.gain))


@CONTROLLERS.register("pi")
class PIControl:
    """PI on phi giving the rate command; u = r - x3_hat (our gains, paper/report.py)."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        kp: float = param(0.2, lo=0.0, hi=1e3, doc="proportional gain on phi (per period)")
        ki: float = param(0.02, lo=0.0, hi=1e3, doc="integral gain on phi (per period)")

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> PID:
        return PID(float(config.kp), float(config.ki), 0.0)


@CONTROLLERS.register("pid")
class PIDControl:
    """PID on phi giving the rate command, the derivative from the estimated rate."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        kp: float = param(0.5, lo=0.0, hi=1e3, doc="proportional gain on phi (per period)")
        ki: float = param(0.01, lo=0.0, hi=1e3, doc="integral gain on phi (per period)")
        kd: float = param(0.6, lo=0.0, hi=1e3, doc="gain on the estimated rate")

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> PID:
        return PID(float(config.kp), float(config.ki), float(config.kd))


@CONTROLLERS.register("lqi")
class LQIControl:
    """LQR with integral action on the pointing error: Table 1's weights and one on the sum."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        q_diag: tuple[float, float] = _q_param()
        q_integral: float = param(1.0, lo=0.0, hi=1e9, doc="weight on the integral of phi")
        r: float | None = _r_param()

        def validate(self) -> None:
            _check_design("lqi", self)

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> LQI:
        c = _design("lqi", config, plant)
        c.gain = _feed_forward(c.gain, plant)
        return c


@CONTROLLERS.register("none")
class OpenLoop:
    """u = 0: the gimbal holds its rate (open loop)."""

    @dataclass(frozen=True)
    class Config(ControllerConfig):
        pass

    @staticmethod
    def from_config(config: Config, plant: AxisPlant) -> StateFeedback:
        return StateFeedback((0.0, 0.0), steers=False)


def make_controller(kind: str, gains: dict | None = None,
                    plant: AxisPlant = PAPER_PLANT) -> Controller:
    """A controller of ``kind`` with ``gains`` (its Config's keys; the rest default),
    designed on ``plant`` (default: the paper's (x2, x3) with Table 1's R)."""
    try:
        cls = CONTROLLERS[kind]
    except KeyError:
        raise ValueError(f"controller kind must be one of {CONTROLLERS.names()}, got "
                         f"{kind!r}") from None
    return cls.from_config(cls.Config(**(gains or {})), plant)


def make_controllers(config, plant: AxisPlant, n_axes: int) -> list[Controller]:
    """One controller per axis from a controller kind's ``config``."""
    cls = CONTROLLERS.of(config)
    return [cls.from_config(config, plant) for _ in range(n_axes)]


def default_gains(kind: str) -> dict:
    """A kind's gains as its Config gives them (R: Table 1's where the tracker decides)."""
    config = CONTROLLERS.config(kind)()
    out = {f: getattr(config, f) for f in config.__dataclass_fields__ if f != "period_s"}
    if "r" in out and out["r"] is None:
        out["r"] = PAPER_PLANT.lqr_r
    return out


#: Fig. 8's variant: the PID with a larger integral gain, which overshoots.
PID_OVERSHOOT_GAINS = {"kp": 0.5, "ki": 0.06, "kd": 0.6}

#: Each kind's default gains (R: Table 1's): the paper's experiments and tests read these.
DEFAULT_GAINS: dict[str, dict] = {kind: default_gains(kind) for kind in CONTROLLERS}
