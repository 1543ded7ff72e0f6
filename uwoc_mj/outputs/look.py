"""How a run's beam looks, shared by videos and recordings: its colour by received power, and
which control step a frame shows. Numpy only, so that a recording written by its helper
process (``recording_process.py``) does not import OpenCV and the video stack.
"""

from __future__ import annotations

import numpy as np

# Received-power colormap: the power relative to aligned (0..1) -> RGB (0..1).
_CMAP_AT = (0.0, 0.5, 1.0)
_CMAP_RGB = ((0.05, 0.15, 0.55), (0.0, 0.85, 1.0), (1.0, 0.95, 0.15))
# A frame time within this of a control step's time sees that step (float sums of timesteps).
_TIME_TOLERANCE_S = 1e-9


def relative_power(pointing_loss_db: float) -> float:
    """Received power relative to the boresight exactly on the transmitter: 10^(-loss/10)."""
    return float(relative_power_array(np.array([pointing_loss_db], dtype=float))[0])


def relative_power_array(pointing_loss_db: np.ndarray) -> np.ndarray:
    """:func:`relative_power` of each loss; a non-finite loss is 0."""
    loss = np.asarray(pointing_loss_db, dtype=float)
    finite = np.isfinite(loss)
    return np.where(finite, 10.0 ** (-np.where(finite, loss, 0.0) / 10.0), 0.0)


def power_rgb(fraction: float) -> tuple[float, float, float]:
    """Beam colour (RGB, 0..1) for the received power relative to aligned, clipped to 0..1."""
    return tuple(float(c) for c in power_rgb_array(np.array([fraction], dtype=float))[0])


def power_rgb_array(fractions: np.ndarray) -> np.ndarray:
    """:func:`power_rgb` of each fraction: (n, 3); a non-finite fraction is 0."""
    f = np.asarray(fractions, dtype=float)
    f = np.clip(np.where(np.isfinite(f), f, 0.0), 0.0, 1.0)
    return np.stack([np.interp(f, _CMAP_AT, [c[i] for c in _CMAP_RGB]) for i in range(3)],
                    axis=-1)


def trace_rows(t_s: np.ndarray, times: np.ndarray) -> np.ndarray:
    """For each frame time (s), the index of the control step in force: the last with
    ``t_s`` <= the time; -1 for a frame before the first control step."""
    return np.searchsorted(np.asarray(t_s, dtype=float),
                           np.asarray(times, dtype=float) + _TIME_TOLERANCE_S, side="right") - 1
