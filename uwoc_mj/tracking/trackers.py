"""One entry point for issue 10's trackers and their controllers, for the loop's factory.

``make_tracker(kind, n_axes, **options)`` builds:

- "paper": the paper's EKF (or the joint two-axis EKF) with its scan, :class:`PaperTracker`;
- "target_motion": :class:`~uwoc_mj.tracking.target_motion.TargetMotionIMM`, the paper's
  sensor and scan with the target's motion, a log gain and gain-jump detection;
- "circular_scan": :class:`~uwoc_mj.tracking.circular_scan.CircularScanEKF` (give it the
  detector's ``response`` and ``response_slope`` for a narrow field of view);
- "quadrant": :class:`~uwoc_mj.tracking.quadrant.QuadrantKF` (``response`` and
  ``response_slope`` of the QPD are required).

Every tracker has ``n_axes``, ``scan_deg(k) -> (pan, tilt)``, ``step(reading, u_prev) -> x``,
``coast(u_prev, gimbal_rate_deg=None) -> x``, ``axis_view(x, axis)`` (what axis ``axis``'s
controller reads: [x1, phi, phidot, ...]), ``controller_indices()``, ``axis_model()`` (A, B
for LQR), ``nis`` and ``x``; the bearing-rate trackers also ``reacquire(reading, phi_std)``
and ``phi_std_deg()``.

``make_tracker_controllers(tracker, kind, gains)`` gives one controller per axis: "lqr" and
"lqi" designed on the tracker's own model (:func:`~uwoc_mj.tracking.control.design_lqr`;
``q_diag`` for (phi, phidot), the target's acceleration, if modelled, gets weight 0 and is
fed forward), or any of control.make_controller's kinds ("p", "pi", "pid", "none"), which read
the axis view's [1] and [2] as they read the paper's x2 and x3.
"""

from __future__ import annotations

from uwoc_mj.tracking.circular_scan import CircularScanEKF
from uwoc_mj.tracking.control import (
    DEFAULT_GAINS,
    TRACKER_R,
    design_lqi,
    design_lqr,
    make_controller,
)
from uwoc_mj.tracking.paper_tracker import PaperTracker
from uwoc_mj.tracking.quadrant import QuadrantKF
from uwoc_mj.tracking.readings import TRACKER_KINDS
from uwoc_mj.tracking.target_motion import TargetMotionIMM

#: LQR weights for the trackers with the target's motion (measured on the abstract sway,
#: tests/test_trackers.py): Table 1's Q with a faster R (10 instead of 1000); R = 1000 gives
#: target_motion 1.97 deg RMS on the sway instead of 1.74.
TRACKER_LQR_GAINS = DEFAULT_GAINS["lqr"] | {"r": TRACKER_R}
TRACKER_LQI_GAINS = DEFAULT_GAINS["lqi"] | {"r": TRACKER_R}


def make_tracker(kind: str, n_axes: int = 1, **options):
    """A tracker of ``kind`` (see the module docstring); ``options`` go to its constructor."""
    if kind == "paper":
        return PaperTracker(n_axes=n_axes, **options)
    if kind == "target_motion":
        return TargetMotionIMM(n_axes=n_axes, **options)
    if kind == "circular_scan":
        return CircularScanEKF(n_axes=n_axes, **options)
    if kind == "quadrant":
        return QuadrantKF(n_axes=n_axes, **options)
    raise ValueError(f"tracker kind must be one of {TRACKER_KINDS}, got {kind!r}")


def make_tracker_controllers(tracker, kind: str = "lqr", gains: dict | None = None,
                             alpha_feedforward: float = 1.0) -> list:
    """One controller per axis of ``tracker``; LQR/LQI on the tracker's own (A, B).

    ``alpha_feedforward`` scales the LQR/LQI gain on the target's bearing acceleration alpha
    (the third state, when the tracker has one): 1 is the design's full feed-forward; a tracker
    whose alpha estimate is noisy may need less (sim/pointing.py says which, and why)."""
    if kind in ("lqr", "lqi"):
        g = dict(TRACKER_LQR_GAINS if kind == "lqr" else TRACKER_LQI_GAINS) | (gains or {})
        A, B = tracker.axis_model()  # noqa: N806
        q = tuple(g["q_diag"]) + (0.0,) * (A.shape[0] - 2)
        idx = tracker.controller_indices()
        if kind == "lqr":
            controllers = [design_lqr(A, B, q, float(g["r"]), idx)
                           for _ in range(tracker.n_axes)]
        else:
            controllers = [design_lqi(A, B, q, float(g["q_integral"]), float(g["r"]), idx)
                           for _ in range(tracker.n_axes)]
        if A.shape[0] > 2 and alpha_feedforward != 1.0:
            for c in controllers:
                c.gain = (*c.gain[:2], c.gain[2] * alpha_feedforward, *c.gain[3:])
        return controllers
    return [make_controller(kind, gains or {}) for _ in range(tracker.n_axes)]
