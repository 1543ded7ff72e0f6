"""The paper's filters behind the trackers' interface, unchanged: the baseline of issue 10.

:class:`PaperTracker` wraps :class:`~uwoc_mj.tracking.paper_ekf.PaperEKF` (one axis) or
:class:`~uwoc_mj.tracking.two_axis_ekf.TwoAxisEKF` (two) so the abstract model
(``tracking/abstract.py``) and the loop can drive every tracker the same way:
``scan_deg(k)``, ``step(reading, u_prev)``, ``coast(u_prev, gimbal_rate_deg)``,
``axis_view(x, axis)``. The gimbal's encoder rate is not used: the paper's x3 lumps the
gimbal's rate and the target's motion.
"""

from __future__ import annotations

import numpy as np

from uwoc_mj.tracking.control import A_PHI, B_PHI
from uwoc_mj.tracking.paper_ekf import SCAN_SEQUENCE_DEG, EKFSettings, PaperEKF, scan_angle_deg
from uwoc_mj.tracking.two_axis_ekf import (
    QUARTER_PERIOD_STEPS,
    TwoAxisEKF,
    TwoAxisEKFSettings,
    two_axis_scan,
)

#: The scenario's defaults (scenario.py [estimator]): x0, P0, Q_EKF, R_EKF.
DEFAULT_PAPER_SETTINGS = EKFSettings(x0=(5.0, 0.0, 0.0), p0_diag=(1.0, 100.0, 0.01),
                                     q_diag=(1e-4, 1e-3, 1e-4), r_diag=(1e-3, 1e-3))


class PaperTracker:
    """The paper's EKF (or the joint two-axis EKF) with the paper's scan."""

    order = 1

    def __init__(self, settings: EKFSettings = DEFAULT_PAPER_SETTINGS, n_axes: int = 1,
                 gate: float = 0.0, scan_sequence=SCAN_SEQUENCE_DEG) -> None:
        self.n_axes, self.gate = n_axes, float(gate)
        self.scan_sequence = tuple(scan_sequence)
        if n_axes == 1:
            self.ekf = PaperEKF(settings)
        else:
            def both(v):
                return (v[0], v[1], v[2], v[1], v[2])
            self.ekf = TwoAxisEKF(TwoAxisEKFSettings(
                x0=both(settings.x0), p0_diag=both(settings.p0_diag),
                q_diag=both(settings.q_diag), r_diag=settings.r_diag,
                angle_unit=settings.angle_unit))

    def reset(self) -> None:
        self.ekf.reset()

    @property
    def x(self) -> np.ndarray:
        return self.ekf.x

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
        if self.n_axes == 1:
            return scan_angle_deg(self.scan_sequence, k), 0.0
        return two_axis_scan(self.scan_sequence, k, QUARTER_PERIOD_STEPS)

    def _axes(self, u_prev, psi_deg):
        """u and psi for the filter: floats with one axis (``u_prev`` a scalar or a sequence),
        the (pan, tilt) pairs with two."""
        if self.n_axes == 1:
            u = u_prev if isinstance(u_prev, (float, int)) else u_prev[0]
            return float(u), float(psi_deg[0])
        return np.asarray(u_prev, dtype=float)[:2], list(psi_deg[:2])

    def step(self, reading, u_prev) -> np.ndarray:
        u, psi = self._axes(u_prev, reading.psi_deg)
        return self.ekf.step(reading.v_d, u, psi, reading.extra_variance, self.gate)

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        return self.ekf.coast(self._axes(u_prev, (0.0, 0.0))[0])

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        return x if axis == 0 else x[[0, 3, 4]]

    def controller_indices(self) -> tuple[int, ...]:
        return (1, 2)

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The paper's (x2, x3) subsystem of eq. 8, on which Table 1's LQR is designed."""
        return A_PHI.copy(), B_PHI.copy()
