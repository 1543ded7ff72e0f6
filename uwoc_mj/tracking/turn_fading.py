"""The fading over a turn of the scan, estimated from a tracker's own samples: the belief
tracker's estimate (``belief.py``, "The fading, estimated from the receiver's own samples"),
for any tracker.

With r_k = log V_k - log g_k, g_k the receiver's response at the tracker's estimate of the
pointing error and the scan's angle (the belief takes its posterior's mean of log g), D_m is
the running mean square (weight 1 / ``window`` a period) of r's differences over m periods, a
whole turn of the scan (where the scan's own modulation cancels), each squared difference
clipped at ``clip`` times its window's median over the median of a chi-square of one degree
(a burst the estimate did not explain is not read as fading; log-normal fading passes the
clip but once in 370). D_m is about twice var(log h) for fading that decorrelates within a
turn: what ``light_evidence.py`` weighs a turn's gradient against. The arithmetic is the
belief's own, compiled (``belief_module.c``'s ``fading``, the lag a parameter): the same
definition, not a copy. Its prior's weight in the running mean is kept as the belief keeps
it: D_m counts as measured once that weight has fallen to a turn's differences,
(1 - 1 / window)^m, and then the samples' own mean, (D_m - w0 D_0) / (1 - w0), counts from
the first turn that shows a fading stronger than the prior (:meth:`TurnFading.turn_fading`,
the belief's). :meth:`TurnFading.samples_fading` is the samples' own white part (the
belief's split of D_m and D_2m into a walk and a white part, the priors taken out): the
fading a turn's trend cannot take out, and never the prior's where the samples show none.

Numbers in, numbers out: log V (dimensionless), control periods.
"""

from __future__ import annotations

import math

from uwoc_mj.tracking import belief_native

#: The belief's running mean's window (periods), the gain's walk per period (variance of log
#: V) and the white part's prior (belief.py's FADING_WINDOW, GAIN_WALK, WHITE_PRIOR), and the
#: clip over the window's median (FADING_CLIP / CHI2_1_MEDIAN): its defaults here.
WINDOW_PERIODS = 50.0
GAIN_WALK = 3e-3
WHITE_PRIOR = 0.01
CLIP_OVER_MEDIAN = 9.0 / 0.45493642311957283


class TurnFading:
    """D_m over a lag of ``lag_periods`` (a turn of the scan) from residuals of log V (module
    docstring)."""

    def __init__(self, lag_periods: int, window_periods: float = WINDOW_PERIODS,
                 gain_walk: float = GAIN_WALK, white_prior: float = WHITE_PRIOR) -> None:
        if int(lag_periods) < 1 or not window_periods >= 1.0:
            raise ValueError(f"TurnFading: a lag and a window of at least one period, got "
                             f"{lag_periods!r} and {window_periods!r}")
        self.lag = int(lag_periods)
        self._alpha = 1.0 / float(window_periods)
        self._constants = (self.lag, self._alpha, float(gain_walk), int(window_periods),
                           CLIP_OVER_MEDIAN)
        self._measured_weight = (1.0 - self._alpha) ** self.lag
        self._kernel = belief_native.functions()[14]
        self._d1_prior = self.lag * float(gain_walk) + 2.0 * float(white_prior)
        self._dm_prior = 2 * self.lag * float(gain_walk) + 2.0 * float(white_prior)
        self.reset()

    def reset(self) -> None:
        """Forget every sample: D_m back to its prior."""
        self._residuals: list[float] = []
        self._squares: tuple[list[float], ...] = ([], [], [], [])
        self._d1, self._dm = self._d1_prior, self._dm_prior
        self._prior_weight = self._dm_prior_weight = 1.0

    def update(self, residual: float) -> None:
        """One period's residual r_k of log V (a non-finite one is skipped)."""
        if not math.isfinite(residual):
            return
        self._d1, self._dm = self._kernel(self._residuals, self._squares, float(residual),
                                          self._constants, self._d1, self._dm)[:2]
        if len(self._residuals) >= self.lag + 1:  # D_m moved: its prior's weight
            self._prior_weight *= 1.0 - self._alpha
        if len(self._residuals) == 2 * self.lag + 1:  # and D_2m
            self._dm_prior_weight *= 1.0 - self._alpha

    def turn_fading(self) -> tuple[float, bool]:
        """(D_m, whether a turn of differences has measured it): belief.py's
        ``_turn_fading``."""
        d1, w0 = self._d1, self._prior_weight
        if w0 > self._measured_weight:
            return d1, False
        return max(d1, (d1 - w0 * self._d1_prior) / (1.0 - w0)), True

    def samples_fading(self) -> tuple[float, bool]:
        """(2 w, whether a turn of differences has measured D_m, with at least one of D_2m
        (its prior taken out, one is the samples' own)): the fading's
        white part twice, from the samples' own D_m and D_2m (each running mean with its
        prior's weight w0 taken out, (D - w0 D_0) / (1 - w0)) as the belief splits them (q =
        (D_2m - D_m) / m, w = (D_m - m q) / 2, neither below zero): the fading's mean
        square change over a turn less its walk, which a turn's trend takes out (a gain
        that changes smoothly, a beam on a turning hull, is no fading); never the prior's
        fading where the samples show none."""
        w1, w2 = self._prior_weight, self._dm_prior_weight
        if w1 >= 1.0 or w2 >= 1.0:
            return 0.0, False
        d1 = (self._d1 - w1 * self._d1_prior) / (1.0 - w1)
        dm = (self._dm - w2 * self._dm_prior) / (1.0 - w2)
        q = max((dm - d1) / self.lag, 0.0)
        white = max(0.5 * (d1 - self.lag * q), 0.0)
        return 2.0 * white, w1 <= self._measured_weight
