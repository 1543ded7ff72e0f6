"""The "paper" tracker: the paper's filters behind the trackers' interface.

:class:`PaperTracker` wraps :class:`~uwoc_mj.tracking.paper_ekf.PaperEKF` (one axis) or
:class:`~uwoc_mj.tracking.two_axis_ekf.TwoAxisEKF` (two) so the abstract model
(``tracking/abstract.py``) and the loop can drive every tracker the same way:
``scan_deg(k)``, ``step(reading, u_prev)``, ``coast(u_prev, gimbal_rate_deg)``,
``axis_view(x, axis)``. The gimbal's encoder rate is not used: the paper's x3 lumps the
gimbal's rate and the target's motion.

Turbulence (``fading``): the filter adds sigma_I^2 x1_hat^2 to R, the variance the fading
adds to V_d, with sigma_I^2 told ("oracle": the channel's scintillation index), estimated from
its own innovations ("estimated", ``tracking/fading.py``), or not at all ("ignored").

Defaults and why (the embodied loop's, not Table 1's: ``scenarios/paper_table1.toml`` has
those): R_EKF unset = the signal chain's own noise variance at the estimated signal, so the
filter is consistent on any link (with the paper's chain, R_sys); Q_EKF =
diag(1e-4, 1e-3, 1e-4) follows a swaying transmitter's x1 (which changes ~4 % over half a
sway) while keeping the phi estimate smooth (with Table 1's 0.0025 on x3 the estimate is
noisier, with 1e-6 on x1 the filter mistakes x1's change for misalignment and loses the
transmitter; docs/scenarios.md); P0 = diag(1, 100, 0.01): x1 known to ~1 V, phi not at all,
the gimbal starts at rest; x0 unset: the receiver believes it is aligned and takes x1 from
its first sample (the x1 entries of P0 and Q_EKF above are for a 5 V link and scale with
x1_0^2: ``readings.REFERENCE_X1_V``). Two axes with a steered partner
(``TrackerContext.partner_steered``): the joint filter also estimates x1's change per period
(``two_axis_ekf.X1_RATE_Q_V2``: the partner turning onto this end ramps x1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import param
from uwoc_mj.tracking import kalman_native
from uwoc_mj.tracking.control import A_PHI, B_PHI, TABLE1_LQR_R
from uwoc_mj.tracking.fading import FadingVarianceEstimator, fading_mode
from uwoc_mj.tracking.paper_ekf import SCAN_SEQUENCE_DEG, EKFSettings, PaperEKF, scan_angle_deg
from uwoc_mj.tracking.registry import (
    TRACKERS,
    TrackerConfig,
    TrackerContext,
    TrackerKind,
    Vec3,
    fading_param,
    q_diag_param,
    r_diag_param,
    x0_param,
)
from uwoc_mj.tracking.supervisor import as_defined
from uwoc_mj.tracking.two_axis_ekf import (
    QUARTER_PERIOD_STEPS,
    X1_RATE_Q_V2,
    TwoAxisEKF,
    TwoAxisEKFSettings,
    two_axis_scan,
)


@TRACKERS.register("paper")
class PaperTracker(TrackerKind):
    """The paper's EKF (or the joint two-axis EKF) with the paper's scan."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        x0: Vec3 = x0_param()
        p0_diag: Vec3 = param((1.0, 100.0, 0.01), lo=0.0, hi=1e9, lo_open=True,
                              doc="P0 diagonal")
        q_diag: Vec3 = q_diag_param()
        r_diag: tuple[float, float] = r_diag_param()
        scan_deg: tuple[float, ...] = param(
            tuple(float(a) for a in SCAN_SEQUENCE_DEG), lo=-20.0, hi=20.0, nonempty=True,
            doc="scan angles psi_k (deg), used cyclically (default: Section 3's 20 angles, "
            "+-10)")
        fading: str = fading_param()
        innovation_gate: float = param(13.8, lo=0.0, hi=1e6,
                                       doc="reject updates whose NIS exceeds this (0: off; "
                                       "13.8 is chi-square 99.9 % for 2 dof)")
        search: bool = param(False, doc="search for the transmitter (a spiral) when the link "
                             "is lost")

    order = 1
    default_lqr_r = TABLE1_LQR_R
    #: docs/optics.md, "Turbulence in the filter": on turbulence.toml it held in every seed
    #: at sigma_I^2 = 0.001 and lost the transmitter in 2 of 5 seeds at 0.003.
    tolerates_scintillation = 0.001
    #: Q_EKF's x1 entry is an absolute random walk scaled by the first sample's x1 squared
    #: (the module docstring): the level of a docking approach outgrows it (docs/design.md,
    #: "The paper's filter on a docking approach").
    learns_level_once = True
    #: The fall of that level it held against on one and on two axes (docs/design.md, "A
    #: falling level, judged": worse than the still gimbal from 18x on one axis, 3.79x on two).
    level_fall_ratio = (15.0, 3.0)
    native_missing = staticmethod(kalman_native.missing)

    def __init__(self, settings: EKFSettings | None = None, n_axes: int = 1,
                 gate: float = 0.0, scan_sequence=SCAN_SEQUENCE_DEG, *,
                 fading: str = "ignored", scintillation_index: float = 0.0,
                 partner_steered: bool = False) -> None:
        settings = DEFAULT_PAPER_SETTINGS if settings is None else settings
        self.n_axes, self.gate = n_axes, float(gate)
        self.scan_sequence = tuple(scan_sequence)
        self._scan_table: tuple = (None, ())  # (the sequence, its pairs): scan_deg
        treated = fading_mode(fading)
        self._fading_variance = scintillation_index if treated.told else 0.0
        self._fading_estimator = FadingVarianceEstimator() if treated.estimated else None
        if n_axes == 1:
            self.ekf = PaperEKF(settings)
        else:
            def both(v):
                return None if v is None else (v[0], v[1], v[2], v[1], v[2])
            self.ekf = TwoAxisEKF(TwoAxisEKFSettings(
                x0=both(settings.x0), p0_diag=both(settings.p0_diag),
                q_diag=both(settings.q_diag), r_diag=settings.r_diag,
                angle_unit=settings.angle_unit,
                x1_rate_q=X1_RATE_Q_V2 if partner_steered else None))

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> PaperTracker:
        return cls(EKFSettings(x0=config.x0, p0_diag=config.p0_diag, q_diag=config.q_diag,
                               r_diag=config.r_diag, angle_unit="deg"),
                   n_axes=context.n_axes, gate=config.innovation_gate,
                   scan_sequence=config.scan_deg, fading=config.fading,
                   scintillation_index=context.scintillation_index,
                   partner_steered=context.partner_steered)

    @classmethod
    def start_scan_deg(cls, config: Config, n_axes: int) -> tuple[float, float | None]:
        """The stage starts at psi_0 (and the tilt scan a quarter period ahead)."""
        scan = config.scan_deg
        return scan[0], (scan[QUARTER_PERIOD_STEPS % len(scan)] if n_axes == 2 else None)

    def start_from(self, x1: float, phi_deg, phi_std_deg: float) -> None:
        """Start (after :meth:`reset`) from a first-light fit: x1 (V) known to 10 %, phi per
        axis with std ``phi_std_deg``, x3 (the change of phi per period) 0 with its prior."""
        phis = [float(p) for p in phi_deg][: self.n_axes]
        self.ekf.start_from(x1, phis, phi_std_deg)

    def reset(self) -> None:
        self.ekf.reset()
        if self._fading_estimator is not None:
            self._fading_estimator.reset()

    @property
    def x(self) -> np.ndarray:
        return self.ekf.x

    def x1_hat(self) -> float:
        """:attr:`x`'s first entry, x1 (V), without copying x."""
        return self.ekf.x1

    @property
    def P(self) -> np.ndarray:  # noqa: N802
        return self.ekf.P

    @property
    def nis(self) -> float:
        return self.ekf.nis

    @property
    def nis_dim(self) -> int:
        return 2

    def phi_std_deg(self) -> np.ndarray:
        """Standard deviation of each axis's phi estimate (deg)."""
        idx = [1] if self.n_axes == 1 else [1, 3]
        return np.sqrt(np.diag(self.ekf.P)[idx])

    def scan_deg(self, k: int) -> tuple[float, float]:
        """(psi_pan, psi_tilt) at tick k: the scan sequence, tilt a quarter period ahead,
        read from a table of one cycle (made again if ``scan_sequence`` is replaced)."""
        sequence, pairs = self._scan_table
        if sequence is not self.scan_sequence:
            sequence = self.scan_sequence
            pairs = tuple(self._scan_pair(sequence, j) for j in range(len(sequence)))
            self._scan_table = sequence, pairs
        return pairs[k % len(pairs)]

    def scan_key(self) -> tuple[float, ...]:
        """What :meth:`scan_deg`'s pattern is made from: the scan sequence (as a tuple)."""
        return tuple(self.scan_sequence)

    def _scan_pair(self, sequence, k: int) -> tuple[float, float]:
        if self.n_axes == 1:
            return scan_angle_deg(sequence, k), 0.0
        return two_axis_scan(sequence, k, QUARTER_PERIOD_STEPS)

    def _axes(self, u_prev, psi_deg):
        """u and psi for the filter: floats with one axis (``u_prev`` a scalar or a sequence),
        the (pan, tilt) pairs with two."""
        if self.n_axes == 1:
            u = u_prev if isinstance(u_prev, (float, int)) else u_prev[0]
            return float(u), float(psi_deg[0])
        if type(u_prev) in (list, tuple) and len(u_prev) >= 2:  # floats, without numpy
            return (float(u_prev[0]), float(u_prev[1])), list(psi_deg[:2])
        return np.asarray(u_prev, dtype=float)[:2], list(psi_deg[:2])

    def step(self, reading, u_prev) -> np.ndarray:
        ekf = self.ekf
        if self.n_axes == 1 and type(u_prev) in (list, tuple) and len(u_prev) == 1:
            u, psi = float(u_prev[0]), float(reading.psi_deg[0])  # _axes, written out
        else:
            u, psi = self._axes(u_prev, reading.psi_deg)
        extra = reading.extra_variance
        estimator = self._fading_estimator
        if self._fading_variance or estimator is not None:  # sigma_I^2 x1^2, added to R
            x1 = ekf.x1
            value = estimator.value if estimator is not None else self._fading_variance
            extra = value * x1 * x1 + extra
        x = ekf.step(reading.v_d, u, psi, extra, self.gate)
        if estimator is not None and not ekf.skipped:
            innovation, variance = ekf.last_innovation
            estimator.update(innovation, variance, extra, x.item(0))  # x1, a float
        return x

    def compiled_period(self) -> tuple | None:
        """(``period.c``'s ``paper_period``, this tracker, its filter, the filter's state
        holder, its fading estimator or None) for the supervisor's steady period in one call
        (``Supervisor.compiled_period``), where that call does what :meth:`step` does: the
        paper's filter on one axis or the joint filter on two, compiled, none of these methods
        replaced (on the object or its class); else None."""
        ekf, estimator = self.ekf, self._fading_estimator
        function = kalman_native.paper_period()
        if self.n_axes == 1:
            filter_ok = (type(ekf) is PaperEKF and ekf._paper_step is not None
                         and as_defined(ekf, _FILTER_METHODS))
        else:
            filter_ok = (self.n_axes == 2 and type(ekf) is TwoAxisEKF
                         and ekf._two_axis_step is not None
                         and as_defined(ekf, _TWO_AXIS_FILTER_METHODS))
        if (function is None or not filter_ok or not as_defined(self, _OWN_METHODS)
                or estimator is not None and (
                    type(estimator) is not FadingVarianceEstimator
                    or not as_defined(estimator, _ESTIMATOR_METHODS))):
            return None
        return function, self, ekf, ekf._kf, estimator

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        return self.ekf.coast(self._axes(u_prev, (0.0, 0.0))[0])

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        return x if axis == 0 else x[[0, 3, 4]]

    def axis_floats(self, x, axis: int = 0):
        """:meth:`axis_view`'s numbers as floats, from ``x`` (an array, or a list of floats
        such as ``x.tolist()``): what the supervisor hands the controllers each period."""
        v = x.tolist() if isinstance(x, np.ndarray) else x
        return v if axis == 0 else (v[0], v[3], v[4])

    def controller_indices(self) -> tuple[int, ...]:
        return (1, 2)

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The paper's (x2, x3) subsystem of eq. 8, on which Table 1's LQR is designed."""
        return A_PHI.copy(), B_PHI.copy()


#: What the compiled period does in PaperTracker's, the filter's and the fading estimator's
#: place, as defined (:func:`as_defined`).
_OWN_METHODS = {name: getattr(PaperTracker, name) for name in (
    "step", "_axes", "axis_floats", "axis_view", "scan_deg", "scan_key")}
_FILTER_METHODS = {name: getattr(PaperEKF, name) for name in (
    "step", "_step_paper", "x1", "last_innovation")}
_TWO_AXIS_FILTER_METHODS = {name: getattr(TwoAxisEKF, name) for name in (
    "step", "_step_two_axis", "_updated", "x1", "last_innovation")}
_ESTIMATOR_METHODS = kalman_native.ESTIMATOR_METHODS


#: The defaults of :class:`PaperTracker.Config` as the filter's settings, for a tracker built
#: without a loop to tell it the chain's noise (the abstract model): R_EKF = the abstract
#: link's noise variance, 1e-3 V^2 (``abstract.AbstractLink.r_v``).
_DEFAULTS = PaperTracker.Config()
DEFAULT_PAPER_SETTINGS = EKFSettings(x0=_DEFAULTS.x0, p0_diag=_DEFAULTS.p0_diag,
                                     q_diag=_DEFAULTS.q_diag, r_diag=(1e-3, 1e-3))
