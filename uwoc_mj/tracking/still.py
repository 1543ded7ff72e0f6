"""The "still" tracker: the gimbal left still, the baseline every tracker is judged against.

It estimates nothing and turns nothing. No scan (the scan stage stays at rest, ``scan_deg``
is (0, 0) at every tick), no search (``estimator.search`` is false and may not be set true),
no first-light fit (no ``start_from``), and an estimate that always says "aligned": x =
[x1, phi = 0, phidot = 0] per axis, in the paper's layout (with two axes [x1, phi_pan,
phidot_pan, phi_tilt, phidot_tilt], as the paper's tracker lays it out). Every shipped
controller's command on it is zero (LQR and P: u = -K [0, 0]; LQI and PID integrate phi = 0),
and the supervisor adds no step of its own (``holds_still``: no quadrant linear-range step,
``tracking/quadrant_recovery.py``), so the gimbal stays where it started whatever
``controller.kind`` says; ``uwoc-mj run --still`` and benchmarks/zoo.py's still runs pair it
with ``controller.kind = "none"`` (``scenario.STILL_GIMBAL``).

x1 (V) is the last sample with signal (0 before the first): what a receiver that takes itself
for aligned would call its aligned signal. The trace's ``phi_hat_rad`` is therefore 0 and the
metric ``estimation_rmse_phi_deg`` is the RMS of phi itself; ``nis`` is nan (no update).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uwoc_mj.config import Invalid, param
from uwoc_mj.tracking.control import A_PHI, B_PHI
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerContext, TrackerKind


@TRACKERS.register("still")
class StillGimbal(TrackerKind):
    """The gimbal left still: no estimate, no scan, no search (docs/trackers.md)."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        search: bool = param(False, choices=(False,),
                              doc="false: a still gimbal never searches")

        def validate(self) -> None:
            if self.search:
                raise Invalid("search", "expected false (a still gimbal never searches), "
                              "got true")

    #: It never turns the gimbal: the supervisor adds no step of its own either.
    holds_still = True
    #: It treats no turbulence (metrics ``estimator_fading``): it estimates nothing.
    fixed_fading = "ignored"

    def __init__(self, n_axes: int = 1) -> None:
        self.n_axes = int(n_axes)
        self.reset()

    @classmethod
    def from_config(cls, config: Config, context: TrackerContext) -> StillGimbal:
        return cls(n_axes=context.n_axes)

    def reset(self) -> None:
        self._x1 = 0.0
        self.nis = math.nan

    @property
    def x(self) -> np.ndarray:
        """[x1, 0, 0] (one axis) or [x1, 0, 0, 0, 0] (two): aligned, at rest."""
        x = np.zeros(1 + 2 * self.n_axes)
        x[0] = self._x1
        return x

    def x1_hat(self) -> float:
        """:attr:`x`'s first entry (V): the last sample with signal."""
        return self._x1

    def scan_deg(self, k: int) -> tuple[float, float]:
        """The scan stage at rest at every tick."""
        return 0.0, 0.0

    def step(self, reading, u_prev) -> np.ndarray:
        """Takes the sample's V_d as x1; the angles stay 0."""
        self._x1 = float(reading.v_d)
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None) -> np.ndarray:
        return self.x

    def axis_view(self, x: np.ndarray, axis: int = 0) -> np.ndarray:
        return x if axis == 0 else x[[0, 3, 4]]

    def controller_indices(self) -> tuple[int, ...]:
        return (1, 2)

    def axis_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The gimbal's own (phi, phidot) model, eq. 8's, on which a controller is designed
        (its command on this estimate is zero whatever its gains)."""
        return A_PHI.copy(), B_PHI.copy()
