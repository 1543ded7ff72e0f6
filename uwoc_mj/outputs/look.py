"""How a run's beam looks, shared by videos and recordings: its colour by received power,
which control step a frame shows, and how a measured value reads. Numpy only, so that a
recording written by its helper process (``recording_process.py``) does not import OpenCV and
the video stack.
"""

from __future__ import annotations

import math

import numpy as np

# Received-power colormap: the power relative to aligned (0..1) -> RGB (0..1).
_CMAP_AT = (0.0, 0.5, 1.0)
_CMAP_RGB = ((0.05, 0.15, 0.55), (0.0, 0.85, 1.0), (1.0, 0.95, 0.15))
# SI prefixes by power of ten, for :func:`si_text`.
_SI_PREFIXES = {-12: "p", -9: "n", -6: "u", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}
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


def si_text(value: float, unit: str, base_exp: int = 0, decimals: int = 2) -> str:
    """``value`` (in ``unit``: V, b/s) as text that reads what happened.

    As ``value / 10**base_exp`` with ``decimals`` places and that power's prefix when this
    keeps two significant digits or the value is 0 (``si_text(5.03, "V")`` is "5.03 V",
    ``si_text(1.6e6, "b/s", 6, 1)`` "1.6 Mb/s"); else rounded to two significant digits,
    with the SI prefix that puts it in 1..1000 ("2.0 mV" for 0.002 V, "10 kb/s" for 1e4 b/s)
    instead of a row of zeros (beyond the prefixes p..G: "1.0e-15 V"). A non-finite value
    reads "n/a".
    """
    value = float(value)
    if not math.isfinite(value):
        return "n/a"
    if value == 0.0 or abs(value) >= 10.0 ** (base_exp + 1 - decimals):
        return f"{value / 10.0 ** base_exp:.{decimals}f} {_SI_PREFIXES[base_exp]}{unit}"
    rounded = float(f"{value:.2g}")
    exp = 3 * math.floor(math.log10(abs(rounded)) / 3)
    if exp not in _SI_PREFIXES:
        return f"{rounded:.1e} {unit}"
    mantissa = rounded / 10.0 ** exp
    return f"{mantissa:.{1 if abs(mantissa) < 10.0 else 0}f} {_SI_PREFIXES[exp]}{unit}"
