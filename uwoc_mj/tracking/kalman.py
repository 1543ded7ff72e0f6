"""The extended Kalman filter's predict and update, computed exactly as filterpy computes them.

:class:`ExtendedKalman` is filterpy's ``ExtendedKalmanFilter`` reduced to what the two-sample
filters (``paper_ekf.py``) use: ``predict(u)`` and ``update(z, HJacobian, Hx, R, args,
hx_args)`` with the same arithmetic in the same order (``numpy.dot``, ``scipy.linalg.inv`` of
S, the Joseph form of P), so it gives the same numbers bit for bit; ``tests/test_kalman.py``
checks that against filterpy itself, and ``engine="filterpy"`` runs filterpy's own filter in
its place. What it leaves out costs without use here: importing filterpy's Kalman package pulls
in scipy.stats (a large part of a run's start-up), and each of its updates deep-copies z and
copies x and P twice for histories nobody reads (docs/performance.md has both costs).
"""

from __future__ import annotations

import math

import numpy as np
from numpy import dot

from uwoc_mj.tracking.kalman_native import KERNELS

#: The engines :class:`~uwoc_mj.tracking.paper_ekf.TwoSampleEKF` can run on: the compiled
#: kernel (``kalman_native.py``), this module's numpy and filterpy's own filter.
ENGINES = (*KERNELS, "filterpy")


class ExtendedKalman:
    """x, P, F, B, Q, R and, after an update, y, S, SI and K, as filterpy names them."""

    __slots__ = ("x", "P", "F", "B", "Q", "R", "y", "S", "SI", "K", "_I", "_inv")

    def __init__(self, dim_x: int, dim_z: int, dim_u: int = 0) -> None:
        self.x = np.zeros((dim_x, 1))
        self.P = np.eye(dim_x)
        self.F = np.eye(dim_x)
        self.B = np.zeros((dim_x, dim_u)) if dim_u else 0.0
        self.Q = np.eye(dim_x)
        self.R = np.eye(dim_z)
        self.y = np.zeros((dim_z, 1))
        self.S = np.zeros((dim_z, dim_z))
        self.SI = np.zeros((dim_z, dim_z))
        self.K = np.zeros((dim_x, dim_z))
        self._I = np.eye(dim_x)
        self._inv = None  # scipy's inverse, imported at the first update that needs it

    def predict(self, u=0) -> None:
        """x = F x + B u, P = F P F' + Q."""
        self.x = dot(self.F, self.x) + dot(self.B, u)
        self.P = dot(self.F, self.P).dot(self.F.T) + self.Q

    def update(self, z, HJacobian, Hx, R=None, args=(), hx_args=()) -> None:  # noqa: N803
        """The update with H = HJacobian(x, *args) and the prediction Hx(x, *hx_args).

        A non-finite S raises ValueError, as filterpy's (scipy's checked inverse) does: the
        loop reports it as a run that blew up instead of carrying NaN on. An S singular to
        working precision (:func:`singular`) raises ``numpy.linalg.LinAlgError`` before x and
        P change, as scipy's inverse does for an exactly singular one.
        """
        if R is None:
            R = self.R  # noqa: N806
        H = HJacobian(self.x, *args)  # noqa: N806
        PHT = dot(self.P, H.T)  # noqa: N806
        self.S = dot(H, PHT) + R
        if not math.isfinite(self.S.sum()):
            raise ValueError("the innovation covariance S is not finite")
        if singular(self.S):
            raise np.linalg.LinAlgError("the innovation covariance S is singular")
        if self._inv is None:
            from scipy.linalg import inv  # not at import: loading a scenario imports this

            self._inv = inv
        self.SI = self._inv(self.S, check_finite=False)
        self.K = PHT.dot(self.SI)
        hx = Hx(self.x, *hx_args)
        self.y = np.subtract(z, hx)
        self.x = self.x + dot(self.K, self.y)
        I_KH = self._I - dot(self.K, H)  # noqa: N806
        self.P = dot(I_KH, self.P).dot(I_KH.T) + dot(self.K, R).dot(self.K.T)


def singular(S: np.ndarray) -> bool:  # noqa: N803 - the filter's name
    """Whether the innovation covariance S (square) is singular to working precision: its
    reciprocal condition number in the 1-norm, the one LAPACK's ``gecon`` estimates and scipy
    warns on, below machine epsilon. For a 2 x 2 matrix, rcond = |det S| / ||S||_1^2 exactly
    (the adjugate has the same 1-norm as S), in floats since this runs every control period;
    a 1 x 1 S is singular only at 0; larger ones ask numpy.
    """
    n = S.shape[0]
    if n == 1:
        return not S[0, 0] != 0.0
    if n != 2:
        return not np.linalg.cond(S, 1) * _EPS < 1.0
    a, b, c, d = float(S[0, 0]), float(S[0, 1]), float(S[1, 0]), float(S[1, 1])
    norm = max(abs(a) + abs(c), abs(b) + abs(d))
    return not abs(a * d - b * c) >= _EPS * norm * norm


_EPS = float(np.finfo(float).eps)


def make_filter(engine: str, dim_x: int, dim_z: int, dim_u: int):
    """An :class:`ExtendedKalman` ("numpy") or filterpy's own ``ExtendedKalmanFilter``."""
    if engine == "numpy":
        return ExtendedKalman(dim_x, dim_z, dim_u)
    if engine == "filterpy":
        from filterpy.kalman import ExtendedKalmanFilter  # scipy.stats with it: slow

        return ExtendedKalmanFilter(dim_x=dim_x, dim_z=dim_z, dim_u=dim_u)
    raise ValueError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
