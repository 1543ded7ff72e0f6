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
still one (held), so the fading's slow part cannot walk it off; and no move ever goes
against light the receiver measured. What it does not: a move the view needs is still made
on the posterior's word where the samples say nothing, and a move towards the light may
overshoot it. Numbers in, numbers out: degrees, control periods, log V.

The turn's sums and the fit on them are taken by the belief tracker's compiled arithmetic
(``belief.c``'s ``uwoc_belief_turn_sums``, on the lists as kept here, and
``belief_module.c``'s ``turn_fit``) with ``kernel="c"``, in Python with
``kernel="python"``: the same operations in the same order, the same bits
(tests/test_light_evidence.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from uwoc_mj.tracking import belief_native

#: What the turn's sums are called where they are chosen: compiled (``belief_native.py``'s
#: name, a tracker's ``kernel`` too) and the Python reference.
COMPILED, REFERENCE = belief_native.COMPILED, "python"


class LightEvidence:
    """The last turn's samples and the gradient they measure (module docstring), for
    ``n_axes`` axes and a scan of ``turn_periods`` samples a turn; ``kernel`` "c" (the
    turn's sums compiled, ``belief_native.py``) or "python" (the reference)."""

    def __init__(self, n_axes: int, turn_periods: int, kernel: str = COMPILED) -> None:
        if kernel not in (COMPILED, REFERENCE):
            raise ValueError(f"kernel must be 'c' or 'python', got {kernel!r}")
        self.n_axes = int(n_axes)
        self.turn = max(1, int(turn_periods))
        functions = belief_native.functions() if kernel == COMPILED else None
        self._native = functions[4] if functions else None
        self._window = functions[17] if functions else None
        self._fit = functions[25] if functions else None
        self._evidence = functions[30] if functions else None
        self.clear()
        self._j = [k - 0.5 * (self.turn - 1) for k in range(self.turn)]  # j - mean j
        self._jj = sum(v * v for v in self._j)

    #: log V per sample (None before the first :meth:`clear`).
    _logs: list[float] | None = None

    def clear(self) -> None:
        """Forget the turn under way (the scan at rest: a search). A turn without a sample
        stays as it is (a tracker that does not scan, a quadrant detector's, has its turn
        cleared every period)."""
        if self._logs is not None and not self._logs:  # no log, so no angle either
            return
        # log V per sample, and the scan angles per axis (a list per axis, sample order).
        self._logs = []
        self._psi: list[list[float]] = [[] for _ in range(self.n_axes)]

    def sample(self, log_v: float, psi_deg: Sequence[float]) -> None:
        """One sample: its log V (a dark one at the dark level) and the scan stage's angles
        (deg per axis)."""
        if not math.isfinite(log_v):
            self.clear()
            return
        if self._window is not None:  # the lists below, compiled
            self._window(self._logs, self._psi, log_v, psi_deg, self.turn)
            return
        logs = self._logs
        logs.append(float(log_v))
        for a, angles in enumerate(self._psi):
            angles.append(float(psi_deg[a]))
        if len(logs) > self.turn:
            del logs[0]
            for angles in self._psi:
                del angles[0]

    def _turn_sums(self) -> tuple[float, ...]:
        """The sums :meth:`fit` takes over the turn, in sample order: of p, q, j p, j q, p^2,
        q^2, p q, p l, q l, l, j l (p, q the scan angles, q's 0 with one axis; j the index
        less its mean; l log V), and the largest |p|, |q|: ``belief.c``'s, or this
        reference."""
        if self._native is not None:
            return self._native(self._j, self._logs, *self._psi)
        if self.n_axes == 1:
            sp = tp = spp = spl = sl = tl = 0.0
            reach = 0.0
            for jk, lk, pk in zip(self._j, self._logs, self._psi[0], strict=True):
                sp += pk
                tp += jk * pk
                spp += pk * pk
                spl += pk * lk
                sl += lk
                tl += jk * lk
                reach = max(reach, abs(pk))
            return sp, 0.0, tp, 0.0, spp, 0.0, 0.0, spl, 0.0, sl, tl, reach
        sp = sq = tp = tq = spp = sqq = spq = spl = sql = sl = tl = 0.0
        reach = 0.0
        for jk, lk, pk, qk in zip(self._j, self._logs, *self._psi, strict=True):
            sp += pk
            sq += qk
            tp += jk * pk
            tq += jk * qk
            spp += pk * pk
            sqq += qk * qk
            spq += pk * qk
            spl += pk * lk
            sql += qk * lk
            sl += lk
            tl += jk * lk
            reach = max(reach, abs(pk), abs(qk))
        return sp, sq, tp, tq, spp, sqq, spq, spl, sql, sl, tl, reach

    def fit(self) -> tuple[list[float], float] | None:
        """(h, s^2 N): the last turn's first harmonic of log V along the scan's direction
        (per axis, per unit of the turn's largest scan angle, the trend over the turn taken
        out) and the bound's factor (module docstring); None before a whole turn, or where
        the scan does not determine h. By Frisch-Waugh: the scan angles less their mean and
        trend, X, give h = (X^T X)^-1 X^T l, and P P^T = (X^T X)^-1, so s^2 is one over
        the least eigenvalue of X^T X. None too for a turn of one sample. Compiled (the
        sums and the arithmetic below in one call, ``belief_module.c``'s ``turn_fit``: the
        same operations in the same order, the same bits) with ``kernel="c"``."""
        if self._fit is not None:
            return self._fit(self._j, self._logs, self._jj, *self._psi)
        n = self.turn
        # A turn of one sample has no trend to take out (jj = 0) and no gradient to show: a
        # tracker whose kind leaves ``first_light_periods`` at 1 (a user's kind that scans).
        if len(self._logs) < n or self._jj <= 0.0:
            return None
        # One pass for the sums; the scan angles' mean and trend are taken out from them
        # (X^T X = S_pp - s_p s_p^T / n - t_p t_p^T / jj, X^T l likewise).
        jj = self._jj
        sp, sq, tp, tq, spp, sqq, spq, spl, sql, sl, tl, reach = self._turn_sums()
        if self.n_axes == 1:
            a11 = spp - sp * sp / n - tp * tp / jj
            if reach <= 0.0 or a11 <= 1e-12 * reach * reach:
                return None
            b1 = spl - sp * sl / n - tp * tl / jj
            return [b1 / a11 * reach], n / a11 * reach * reach
        a11 = spp - sp * sp / n - tp * tp / jj
        a22 = sqq - sq * sq / n - tq * tq / jj
        a12 = spq - sp * sq / n - tp * tq / jj
        det = a11 * a22 - a12 * a12
        least = 0.5 * (a11 + a22) - math.hypot(0.5 * (a11 - a22), a12)
        if reach <= 0.0 or det <= 1e-12 * (a11 + a22) ** 2 or least <= 1e-12 * reach * reach:
            return None
        b1 = spl - sp * sl / n - tp * tl / jj
        b2 = sql - sq * sl / n - tq * tl / jj
        h = [(a22 * b1 - a12 * b2) / det * reach, (a11 * b2 - a12 * b1) / det * reach]
        return h, n / least * reach * reach

    def gradient(self) -> list[float] | None:
        """h of :meth:`fit`: it points where the last turn measured more light."""
        fitted = self.fit()
        return None if fitted is None else fitted[0]

    @staticmethod
    def bound(spread: float, noise: float) -> float:
        """The |h|^2 beyond which a turn's h counts, s^2 N ``noise`` / 2: ``spread`` the
        s^2 N of :meth:`fit`, ``noise`` the fading's mean square change of log V over the
        turn (module docstring)."""
        return 0.5 * spread * noise

    def evidence(self, step_deg: Sequence[float], noise: Callable[[int], float]
                 ) -> int | None:
        """What the last turn says of a step of the gimbal ``step_deg`` (per axis): +1 it
        measured more light that way, -1 the other way or across, 0 neither beyond what the
        fading alone can do (|h|^2 <= :meth:`bound` of ``noise(turn)``); None when there is
        nothing to test (no whole turn of scan: a quadrant detector without one)."""
        fitted = self.fit()
        return None if fitted is None else self.evidence_of(fitted, step_deg, noise)

    def evidence_of(self, fitted: tuple[list[float], float], step_deg: Sequence[float],
                    noise: Callable[[int], float]) -> int:
        """:meth:`evidence` from the turn's :meth:`fit`, ``fitted`` (not None); compiled with
        ``kernel="c"`` (``belief_module.c``'s ``evidence``: the same operations, the same
        answer, ``noise`` asked as here)."""
        h, spread = fitted
        if self._evidence is not None:
            return self._evidence(h, spread, step_deg, noise, self.turn)
        # The sums over the axes written out, in axis order (as sum() adds them).
        if self.n_axes == 1:
            length2 = h[0] * h[0]
        else:
            length2 = h[0] * h[0] + h[1] * h[1]
        if length2 <= self.bound(spread, float(noise(self.turn))):
            return 0
        step = [float(x) for x in step_deg]
        if self.n_axes == 1:
            along = h[0] * step[0]
        else:
            along = h[0] * step[0] + h[1] * step[1]
        # Along the light by more than rounding; across it or against it gains none.
        scale = math.sqrt(length2 * sum(x ** 2 for x in step))
        return 1 if along > 1e-9 * scale else -1
