"""The light's own evidence for a move: what the last turn of the scan measured, with nothing
of a posterior in it.

A tracker that keeps a posterior (``belief.py``) may be confidently wrong: slow fading read as
pointing, or a sway that outran a focused lens, and the controllers carry the gimbal off with
it while a still gimbal would have kept the light. The supervisor (``supervisor.py``) checks
each move of the controllers against the samples themselves:

- **The gradient.** Over the last turn of the scan (``turn_periods`` samples, a dark one at
  the dark level), the least-squares fit l_j = c + t (j - mean j) + h . e_j of log V, e_j
  sample j's scan angle over the turn's largest (the circle's cos w, sin w): h, the first
  harmonic, points where the samples measured more light; the trend t takes out what changed
  over the turn itself (the transmitter's or the gimbal's motion, a drifting gain).
- **Its significance.** h = P l, P the fit's rows for h, and P takes out the mean, so
  whatever the pattern of the turn's spread, |h|^2 <= s^2 N V_w, s the largest singular
  value of P and V_w the spread of log V within the turn (its mean square about the turn's
  mean; s^2 N = 2 without the trend, Bessel's inequality for a whole turn's orthogonal
  cosine and sine; 5.72 with it on the two-axis circle of 8 points, 2.21 on one axis).
  Fading alone makes V_w about half the fading's mean square change of log V over a turn,
  ``noise(turn)`` (the tracker's own estimate, ``level_variance``): h counts when |h|^2
  exceeds s^2 N noise(turn) / 2, more than fading of that spread can put there in any
  pattern.
- **The rule** (:meth:`LightEvidence.evidence`, applied by the supervisor): a move against a
  significant gradient is never made; a move with no significant gradient is made only when
  the posterior says the view needs it (its expected in-view fraction gains a margin over a
  hold); otherwise the gimbal holds, as a still gimbal does. A move the view needs that the
  samples contradict also tells the tracker its posterior is wrong (``widen``).

What this guarantees: while the samples show no light anywhere but where the gimbal points,
and the posterior does not say the view is at stake, the gimbal is commanded exactly as a
still one (held), so the fading's slow part can no longer walk it off; and no move ever goes
against light the receiver measured. Numbers in, numbers out: degrees, control periods, log V.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

#: Pseudo-inverses of the gradient's design kept per sequence of scan directions (a circle of
#: fixed phase steps gives a few), at most this many.
_MAX_DESIGNS = 64


class LightEvidence:
    """The last turn's samples and the gradient they measure (module docstring), for
    ``n_axes`` axes and a scan of ``turn_periods`` samples a turn."""

    def __init__(self, n_axes: int, turn_periods: int) -> None:
        self.n_axes = int(n_axes)
        self.turn = max(1, int(turn_periods))
        self._logs: list[float] = []
        self._dirs: list[tuple[float, ...]] = []
        self._designs: dict = {}

    def clear(self) -> None:
        """Forget the turn under way (the scan at rest: a search)."""
        self._logs, self._dirs = [], []

    def sample(self, log_v: float, psi_deg: Sequence[float]) -> None:
        """One sample: its log V (a dark one at the dark level) and the scan stage's angles
        (deg per axis); a sample on the gimbal's axis (no scan) starts the turn afresh."""
        if not math.isfinite(log_v):
            self.clear()
            return
        self._logs.append(float(log_v))
        self._dirs.append(tuple(float(psi_deg[a]) for a in range(self.n_axes)))
        if len(self._logs) > self.turn:
            del self._logs[0], self._dirs[0]

    def gradient(self) -> list[float] | None:
        """h, the last turn's first harmonic of log V along the scan's direction (per axis,
        log V per unit direction), the trend over the turn taken out; None before a whole
        turn, or where the turn's directions do not determine it."""
        design = self._design()
        if design is None:
            return None
        return (design[0] @ np.asarray(self._logs)).tolist()

    def _design(self):
        """(P, s^2 N) for the turn's scan angles (module docstring), kept per sequence of
        directions; None before a whole turn or where the scan does not determine h."""
        if len(self._logs) < self.turn:
            return None
        psi = np.asarray(self._dirs)
        reach = float(np.max(np.abs(psi)))
        if reach <= 0.0:
            return None
        key = tuple(np.round(psi.ravel() / reach, 9).tolist())
        design = self._designs.get(key)
        if design is None:
            n = self.turn
            j = np.arange(n, dtype=float)
            x = np.column_stack([np.ones(n), j - j.mean(), psi / reach])
            if np.linalg.matrix_rank(x) < x.shape[1]:
                return None
            p = np.linalg.pinv(x)[2:]
            spread = float(np.linalg.svd(p, compute_uv=False)[0]) ** 2 * n
            if len(self._designs) >= _MAX_DESIGNS:
                self._designs.clear()
            design = self._designs[key] = (p, spread)
        return design

    def evidence(self, step_deg: Sequence[float], noise: Callable[[int], float]
                 ) -> int | None:
        """What the last turn says of a step of the gimbal ``step_deg`` (per axis): +1 it
        measured more light that way, -1 the other way or across, 0 neither beyond what the
        fading alone can do (|h|^2 <= s^2 N ``noise(turn)`` / 2); None when there is nothing
        to test (no whole turn of scan: a quadrant detector without one)."""
        design = self._design()
        if design is None:
            return None
        h = (design[0] @ np.asarray(self._logs)).tolist()
        if sum(v * v for v in h) <= 0.5 * design[1] * float(noise(self.turn)):
            return 0
        along = sum(h[a] * float(step_deg[a]) for a in range(self.n_axes))
        # Along the light by more than rounding; across it or against it gains none.
        scale = math.sqrt(sum(v * v for v in h) * sum(float(x) ** 2 for x in step_deg))
        return 1 if along > 1e-9 * scale else -1
