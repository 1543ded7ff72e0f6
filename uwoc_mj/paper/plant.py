"""The paper's abstract plant (eqs. 6-8, 10) closed with an estimator and a controller.

No physics: x_k = A x_{k-1} + B u_{k-1} + w_{k-1}, w ~ N(0, Q_sys), and the photodiode, turned
by the scan angle psi_k, reads V_d,k = x1,k cos(x2,k + psi_k) + v_k, v ~ N(0, R_sys) (eqs. 7,
14; degrees). The EKF forms y_k = [V_d,k, V_d,k-1] itself (eq. 13).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uwoc_mj.shapes import as_matrix
from uwoc_mj.tracking.control import Controller
from uwoc_mj.tracking.paper_ekf import A_PAPER, B_PAPER, PaperEKF, scan_angle_deg


@dataclass(frozen=True)
class PaperRun:
    """One closed-loop run of the abstract model; row k is control step k."""

    x: np.ndarray  # (n, 3) true state
    x_hat: np.ndarray  # (n, 3) posterior estimate
    u: np.ndarray  # (n,) control computed at step k (applied to x_{k+1})
    v_d: np.ndarray  # (n,) measured V_d,k
    psi_deg: np.ndarray  # (n,)
    nis: np.ndarray  # (n,) normalised innovation squared of each update


def simulate(
    ekf: PaperEKF,
    controller: Controller,
    x0: Sequence[float],
    n_steps: int,
    q_sys_diag: Sequence[float],
    r_sys: float,
    scan_deg: Sequence[float],
    rng: np.random.Generator,
) -> PaperRun:
    """Run eqs. 6-7 for ``n_steps`` control periods with the estimator in the loop.

    The noise is drawn from ``rng`` in a fixed order (all process noise, then all
    measurement noise), so two controllers run with the same seed see the same noise.
    The plant reads its angles in the same unit as the filter (``ekf.scale``).
    """
    x = as_matrix("x0", x0, (3,)).copy()
    q_std = np.sqrt(as_matrix("q_sys_diag", q_sys_diag, (3,)))
    w = rng.standard_normal((n_steps, 3)) * q_std
    v = rng.standard_normal(n_steps) * math.sqrt(r_sys)
    ekf.reset()
    controller.reset()
    xs, xhats = np.empty((n_steps, 3)), np.empty((n_steps, 3))
    us, vds, psis, nis = (np.empty(n_steps) for _ in range(4))
    u_prev = 0.0
    b = B_PAPER[:, 0]
    for k in range(n_steps):
        psi = scan_angle_deg(scan_deg, k)
        v_d = x[0] * math.cos((x[1] + psi) * ekf.scale) + v[k]
        x_hat = ekf.step(v_d, u_prev, psi)
        u = controller.command(x_hat)
        xs[k], xhats[k], us[k], vds[k], psis[k], nis[k] = x, x_hat, u, v_d, psi, ekf.nis
        x = A_PAPER @ x + b * u + w[k]
        u_prev = u
    return PaperRun(x=xs, x_hat=xhats, u=us, v_d=vds, psi_deg=psis, nis=nis)
