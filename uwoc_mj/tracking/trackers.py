"""The trackers and their controllers, by name, for the abstract model and the loop's factory.

Importing this module registers every built-in tracker kind in
:data:`~uwoc_mj.tracking.registry.TRACKERS` (``paper_tracker``, ``target_motion``,
``circular_scan``, ``quadrant``, ``belief``, ``still``; docs/trackers.md says what each does).

``make_tracker(kind, n_axes, **options)`` builds one from its constructor's keywords (the
abstract tests tune them directly); the loop builds them from their configs
(``cls.from_config``, ``sim/pointing.py``). ``make_tracker_controllers(tracker, kind, gains)``
gives one controller per axis designed on the tracker's own model
(``control.AxisPlant.of``): LQR and LQI with the tracker's R unless ``gains`` give one.
"""

from __future__ import annotations

from uwoc_mj.tracking import (  # noqa: F401
    belief,
    circular_scan,
    paper_tracker,
    quadrant,
    still,
    target_motion,
)
from uwoc_mj.tracking.control import AxisPlant, make_controller
from uwoc_mj.tracking.registry import TRACKERS


def make_tracker(kind: str, n_axes: int = 1, **options):
    """A tracker of ``kind``; ``options`` go to its constructor."""
    if kind not in TRACKERS:
        raise ValueError(f"tracker kind must be one of {TRACKERS.names()}, got {kind!r}")
    return TRACKERS[kind](n_axes=n_axes, **options)


def make_tracker_controllers(tracker, kind: str = "lqr", gains: dict | None = None) -> list:
    """One controller of ``kind`` per axis of ``tracker``, designed on its own model."""
    plant = AxisPlant.of(tracker)
    return [make_controller(kind, gains, plant) for _ in range(tracker.n_axes)]
