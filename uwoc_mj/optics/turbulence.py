"""Optical turbulence: log-normal fading of unit mean with a coherence time.

The received signal is multiplied by h_k = exp(X_k), X ~ N(-sigma_X^2 / 2, sigma_X^2) with
sigma_X^2 = ln(1 + sigma_I^2), so E[h] = 1 and var(h) = sigma_I^2, the scintillation index
(weak turbulence; e.g. Zeng et al., IEEE Commun. Surveys Tuts. 19(1), 2017, Sec. IV). X is a
first-order autoregressive process sampled at the control period T with correlation
rho = exp(-T / tau_c), tau_c the coherence time (an Ornstein-Uhlenbeck process, sampled
exactly).
"""

from __future__ import annotations

import math

import numpy as np


def lognormal_fading(scintillation_index: float, coherence_time_s: float, period_s: float,
                     n: int, rng: np.random.Generator) -> np.ndarray:
    """n fading factors h_k, one per control period (all ones when sigma_I^2 = 0).

    Draws n standard normals from ``rng`` either way, so switching turbulence on does not
    shift the random numbers that later consumers draw.
    """
    eps = rng.standard_normal(n)
    if scintillation_index == 0.0:
        return np.ones(n)
    var_x = math.log1p(scintillation_index)
    sigma_x, mean_x = math.sqrt(var_x), -var_x / 2.0
    rho = math.exp(-period_s / coherence_time_s)
    innovation = math.sqrt(1.0 - rho * rho) * sigma_x
    x = np.empty(n)
    x[0] = mean_x + sigma_x * eps[0]
    for k in range(1, n):
        x[k] = mean_x + rho * (x[k - 1] - mean_x) + innovation * eps[k]
    return np.exp(x)
