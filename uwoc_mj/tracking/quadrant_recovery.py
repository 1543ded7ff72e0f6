"""Beyond a quadrant detector's linear range: a bounded step towards the light.

A quadrant detector's normalised difference q is linear in the pointing error e only within
its linear range (|q| < ``level``: |e| < e_edge, a few tenths of a degree behind a lens);
beyond it q saturates at +-1 while the sum still sees the spot, out to the field of view's
edge. A saturated q still says on which side the light is (sign q = sign e), not how far, so
a tracker that reads the linear law there either holds on a flat response or follows an
estimate the samples no longer support. Servo practice (the coarse, or "bang", mode of a
dual-mode tracking loop) moves towards the sign at a bounded rate and hands back to the linear
law as soon as q is in range again. Here, per saturated axis, the rate over the period after
the coming one (eq. 6; degrees per control period) is

    g = -sign(q) * min(step, max(half_fov / 2, e_edge))
    step = e_edge (1 + GROWTH max(0, n - DELAY)) + min(away, e_edge)

on an axis where the rate in force over the coming period does not already close on the
light by e_edge, whatever the controllers asked on it (where the rate in force does close,
the controllers' command, which knows of it and may brake, stands). n is the further lit
samples in a row saturated on the same side, away = max(0, -sign(q) * omega_last),
omega_last the tracker's estimate of the line of sight's bearing rate at the last sample in
range on that axis (0 without one), when it runs away from the gimbal: the step is always
towards the light, never away from it.
Without ``away``, the first step, e_edge, and the one in force before it move the error by
at most the linear range's full width: a static spot just past the edge lands in the range,
not across it; a target moving off faster than that is caught up with as the step grows
(after DELAY samples, so that a step carried past the edge does not cross the range), and
two steps of at most half a field of view keep a spot that was on the detector on it. A
tracker's rate estimate from beyond the range can be far off, so it adds at most one
e_edge. When the sum is gone as well, the light left the field of view on the side the last
saturated q said: :meth:`LinearRange.exit_offset_deg` puts it there for the supervisor's
search, which starts at once.

Numbers in, numbers out: angles in degrees, rates in degrees per control period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from uwoc_mj.tracking import kalman_native

#: |q| at and above which a quadrant difference is taken as saturated: the one level of the
#: quadrant tracker, the supervisor's linear range (its edge e_edge is where the response's
#: |q| first reaches it) and the design check's linear-range figure. On a tanh-shaped
#: response (q = tanh u) the slope there, 1 - q^2, is 4 % of its slope on axis.
SATURATION_LEVEL = 0.98
#: Per further sample saturated on the same side (after :data:`DELAY` of them), the step grows
#: by this many e_edge: a target moving away faster than the step is caught up with.
GROWTH = 0.5
#: The further samples saturated on the same side before the step grows: a static spot
#: that left the range is back within a few steps of e_edge, and a larger step carried past
#: the range's edge (eq. 6 sends it a period late) would cross the range.
DELAY = 4


class LinearRange:
    """Per axis, whether the last sample's quadrant difference was saturated, and the
    bounded step towards its sign (the module's law).

    ``edge_deg``: where |q| reaches ``level`` (the linear range's half width, deg);
    ``half_fov_deg``: the field of view's half width (deg).

    :meth:`observe` is one call of the Kalman kernels' ``range_observe`` (kalman_module.c)
    where they are built; :meth:`_observe_python` is the reference it is held to bit for bit
    (tests/test_quadrant_recovery.py)."""

    #: On the kernel: :meth:`observe` in one call, else :meth:`_observe_python`.
    observe_in_one_call = True

    def __init__(self, n_axes: int, edge_deg: float, half_fov_deg: float,
                 level: float = SATURATION_LEVEL) -> None:
        if not edge_deg > 0.0:
            raise ValueError(f"edge_deg must be > 0, got {edge_deg}")
        self.n_axes, self.edge_deg = int(n_axes), float(edge_deg)
        self.half_fov_deg, self.level = float(half_fov_deg), float(level)
        if kalman_native.missing() is None:
            self._native_observe = kalman_native.functions()[7]
        else:  # not built: any tracker on a quadrant receiver still runs, in Python
            self.observe_in_one_call = False
        self.reset()

    def reset(self) -> None:
        #: Per axis: +1 or -1, the sign of the last lit sample's saturated difference, else 0.
        self.signs = [0] * self.n_axes
        self._omega = [0.0] * self.n_axes
        self._held = [0] * self.n_axes  # lit samples in a row saturated on the same side

    @property
    def saturated(self) -> bool:
        """Whether the last lit sample had a saturated difference on some axis."""
        return any(self.signs)

    def observe(self, qpd: Sequence[float] | None, views) -> bool:
        """A lit sample's differences (None: no quadrant sample, nothing learnt) and the
        tracker's view per axis after it ([x1, phi, phidot, omega, ...]: omega is kept from
        each axis's samples in range); returns :attr:`saturated`."""
        if self.observe_in_one_call:
            return self._native_observe(qpd, views, self.level, self.signs, self._held,
                                        self._omega)
        return self._observe_python(qpd, views)

    def _observe_python(self, qpd: Sequence[float] | None, views) -> bool:
        """:meth:`observe` in Python floats: the kernel's reference."""
        if qpd is None:
            return any(self.signs)
        level, signs = self.level, self.signs
        for a in range(self.n_axes):
            q = float(qpd[a])
            if not math.isfinite(q):
                continue
            if abs(q) >= level:
                s = 1 if q > 0.0 else -1
                self._held[a] = self._held[a] + 1 if s == signs[a] else 0
                signs[a] = s
            else:
                signs[a], self._held[a] = 0, 0
                view = views[a] if views is not None else ()
                self._omega[a] = float(view[3]) if len(view) > 3 else 0.0
        return any(signs)

    def command(self, u: Sequence[float], rate_now_deg: Sequence[float]) -> list[float]:
        """Eq. 6's u per axis from the controllers' ``u``: on each saturated axis the rate
        after the coming period g of the module's law (u = g - rate now), on the others ``u``
        as given."""
        out = [float(v) for v in u]
        edge = self.edge_deg
        cap = max(0.5 * self.half_fov_deg, edge)
        for a, s in enumerate(self.signs):
            rate_now = float(rate_now_deg[a])
            if s and -s * rate_now < edge:  # the rate in force does not close on the light
                away = min(max(0.0, -s * self._omega[a]), edge)  # the target, moving off
                step = edge * (1.0 + GROWTH * max(0, self._held[a] - DELAY)) + away
                out[a] = -s * min(step, cap) - rate_now
        return out

    def exit_offset_deg(self, axis: int) -> float | None:
        """Where the light left on ``axis`` after the last lit sample was saturated there: the
        pointing error at the field of view's edge on that side (deg, the sign of q), else
        None (the tracker's estimate stands)."""
        s = self.signs[axis]
        return s * self.half_fov_deg if s else None
