"""Acquisition: search for the transmitter when the link is lost, in gimbal rate commands.

When the loop has had no signal for some periods (``run_abstract``'s ``loss_periods``; the
MuJoCo loop decides the same way from V_d < min_signal_v), it calls :meth:`SpiralSearch.start`
with the tracker's last estimate, then drives the gimbal with :meth:`SpiralSearch.u_command`
(or :meth:`SpiralSearch.rate_command`) every period until a period with signal, when the
tracker and its controller take over again (reset the controller's integrators).

The path, as an offset of the pointing from where it was at the start (degrees per axis):
first a straight slew to where the estimate puts the target (-phi_hat per axis, at
``slew_deg`` per period), then an Archimedean spiral around that point, r = b theta with
b = pitch / (2 pi), run at ``speed_deg`` per period along the path (theta = sqrt(2 s / b) for
arc length s), out to ``first_radius_deg``, then again from the centre out to twice that, then
``first_radius_deg`` again, four times, and so on up to ``max_radius_deg`` (then again and
again at that): a moving target that slipped between two turns is met again near where it
was lost. With one axis (pan only) the path is a zig-zag sweep whose turning points are +p,
-2p, +3p, ... (p = ``pitch_deg``): its amplitude widens by the pitch at every turn. The
pitch should be below the detector's field of view (its full width) so the pattern cannot
step over the target. ``follow_rate``: the last
estimate of the target's bearing rate (axis view entry 3, omega, when the tracker has one)
is added to the rate commands, fading by ``follow_decay`` per period (a drifting or swaying
target keeps its bearing rate for seconds, not for ever), so the pattern moves with the target.

Rate commands are clipped to the gimbal's rate limit (deg per period); the defaults stay far
below it (4.8 rad/s = 27.5 deg per period at 0.1 s). ``top_speed_deg`` is the fastest path
speed the pattern's coverage and the gimbal allow (``sim/pointing.py``: a half field of view
per period, at most the rate limit); a search started with ``speed_deg`` (``start_at``) runs
at that speed instead of ``speed_deg``'s default. :meth:`u_command` turns the pattern's
period j into eq. 6's u at the search's tick j: the rate over [k+1, k+2] given the rate over
[k, k+1] already in force, so the pattern's first period is the first one the gimbal runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


class SpiralSearch:
    """An Archimedean spiral (two axes) or a widening sweep (one axis) of rate commands."""

    def __init__(self, *, n_axes: int = 2, pitch_deg: float = 2.0, speed_deg: float = 0.5,
                 slew_deg: float = 2.0, max_radius_deg: float = 20.0,
                 rate_limit_deg: float = 27.5, follow_rate: bool = True,
                 follow_decay: float = 0.97, max_tilt_deg: float = math.inf,
                 first_radius_deg: float | None = None,
                 top_speed_deg: float | None = None) -> None:
        if pitch_deg <= 0 or speed_deg <= 0 or slew_deg <= 0 or max_radius_deg <= 0:
            raise ValueError("pitch_deg, speed_deg, slew_deg and max_radius_deg must be > 0")
        self.n_axes = n_axes
        self.b = pitch_deg / (2.0 * math.pi)
        self.pitch = float(pitch_deg)
        self.speed, self.slew = float(speed_deg), float(slew_deg)
        self.top_speed = self.speed if top_speed_deg is None else float(top_speed_deg)
        if self.top_speed < self.speed:
            raise ValueError(f"top_speed_deg ({self.top_speed}) must be at least speed_deg "
                             f"({self.speed})")
        self.max_radius, self.rate_limit = float(max_radius_deg), float(rate_limit_deg)
        self.follow_rate, self.follow_decay = follow_rate, float(follow_decay)
        self.max_tilt = float(max_tilt_deg)
        self.first_radius = float(max_radius_deg if first_radius_deg is None
                                  else min(first_radius_deg, max_radius_deg))
        self.start([np.zeros(3)] * n_axes)

    def start(self, axis_views: Sequence[np.ndarray]) -> None:
        """Begin a search from the tracker's last estimate: one axis view per axis
        ([x1, phi, phidot, (omega, ...)], ``tracker.axis_view(x, axis)``)."""
        views = [np.asarray(v, dtype=float) for v in axis_views][: self.n_axes]
        self.start_at([-v[1] for v in views],
                      [v[3] if self.follow_rate and len(v) > 3 else 0.0 for v in views])

    def start_at(self, centre_deg: Sequence[float], drift_deg: Sequence[float],
                 revisit: bool = True, speed_deg: float | None = None) -> None:
        """Begin a search around ``centre_deg`` (an offset from the pointing now, per axis),
        the pattern moving at ``drift_deg`` per period (fading by ``follow_decay``);
        ``revisit``: return to the near field between ever wider cycles (after a loss, where
        the target most likely still is), else one spiral out to the reach (no prior);
        ``speed_deg``: this search's path speed (deg per period; None: the constructor's
        ``speed_deg``), at most ``top_speed_deg``."""
        if speed_deg is not None and not 0.0 < speed_deg <= self.top_speed:
            raise ValueError(f"speed_deg must be in (0, {self.top_speed}], got {speed_deg}")
        self.path_speed = self.speed if speed_deg is None else float(speed_deg)
        self.centre = np.asarray(centre_deg, dtype=float)[: self.n_axes]
        self.drift = (np.asarray(drift_deg, dtype=float)[: self.n_axes] if self.follow_rate
                      else np.zeros(self.n_axes))
        self._floats_of: tuple = (None, None, None)  # :meth:`_centre_drift`'s
        dist = float(np.linalg.norm(self.centre))
        self.slew_periods = int(math.ceil(dist / self.slew)) if dist > 0 else 0
        # Spirals out to first_radius, then from the centre again out to twice that, then the
        # first again, then four times, ... up to max_radius (then max_radius again and
        # again): the near field, where a moving target most likely is, is searched every
        # other cycle while the reach grows. A spiral out to r takes arc length
        # b theta^2 / 2 at theta = r / b.
        radii, r = [self.first_radius], 2.0 * self.first_radius
        while revisit and r < self.max_radius:
            radii += [r, self.first_radius]
            r *= 2.0
        radii.append(self.max_radius)
        if not revisit:
            radii = [self.max_radius]
        self._radii = radii
        self.cycle_periods = [max(1, int(self._arc_to(r) / self.path_speed)) for r in radii]
        self.spiral_periods = self.cycle_periods[-1]

    def offset_deg(self, j: int) -> np.ndarray:
        """The planned pointing offset j periods after the start (no drift)."""
        floats = self._centre_drift()
        if floats is None:
            return self._offset_numpy(j)
        return np.array(self._offset_floats(j, floats[0]))

    def _centre_drift(self) -> tuple[list[float], list[float]] | None:
        """:attr:`centre` and :attr:`drift` as lists of floats (kept while they are the
        arrays :meth:`start_at` made), or None where either is not one float per axis (the
        numpy reference then broadcasts as it does)."""
        kept = self._floats_of
        if kept[0] is not self.centre or kept[1] is not self.drift:
            centre, drift = self.centre, self.drift
            n = (self.n_axes,)
            floats = ((centre.tolist(), drift.tolist()) if type(centre) is np.ndarray
                      and type(drift) is np.ndarray and centre.shape == n == drift.shape
                      and centre.dtype == drift.dtype == np.float64 else None)
            kept = self._floats_of = (centre, drift, floats)
        return kept[2]

    def _offset_floats(self, j: int, centre: list[float]) -> list[float]:
        """:meth:`_offset_numpy` per axis in floats (the same operations in the same order,
        so the same numbers), about ``centre`` (:meth:`_centre_drift`'s)."""
        if j <= self.slew_periods:
            f = j / self.slew_periods if self.slew_periods else 1.0
            return [c * f for c in centre]
        s = self._path_at(j)
        if self.n_axes == 1:
            return [centre[0] + self._sweep(s)]
        theta = math.sqrt(2.0 * s / self.b)
        r = self.b * theta
        # max(-top, min(top, r sin(theta))) as conditionals in the order min and max compare
        top = self.max_tilt
        tilt = r * math.sin(theta)
        tilt = tilt if tilt < top else top
        tilt = tilt if tilt > -top else -top
        return [centre[0] + r * math.cos(theta), centre[1] + tilt]

    def _path_at(self, j: int) -> float:
        """How far along the cycles' path (deg) the pattern is j periods after the start,
        past the slew."""
        i = j - self.slew_periods
        for n in self.cycle_periods[:-1]:
            if i < n:
                break
            i -= n
        else:
            i %= self.spiral_periods
        return i * self.path_speed

    def _offset_numpy(self, j: int) -> np.ndarray:
        """:meth:`offset_deg` in numpy: the reference of :meth:`_offset_floats` (the tests
        hold the two to each other bit for bit)."""
        if j <= self.slew_periods:
            return self.centre * (j / self.slew_periods if self.slew_periods else 1.0)
        s = self._path_at(j)
        if self.n_axes == 1:
            return self.centre + np.array([self._sweep(s)])
        theta = math.sqrt(2.0 * s / self.b)
        r = self.b * theta
        tilt = max(-self.max_tilt, min(self.max_tilt, r * math.sin(theta)))
        return self.centre + np.array([r * math.cos(theta), tilt])

    def _arc_to(self, radius: float) -> float:
        """Path length that takes the pattern out to ``radius``: the spiral's b theta^2 / 2
        at theta = r / b; the sweep's legs p, 2p, 3p, ... (arc K^2 p to amplitude K p)."""
        if self.n_axes == 1:
            k = math.ceil(radius / self.pitch)
            return k * k * self.pitch
        return (radius / self.b) ** 2 * self.b / 2.0

    def _sweep(self, s: float) -> float:
        """One axis: a zig-zag whose turning points are +p, -2p, +3p, ... (p the pitch),
        ``s`` along the path from the centre."""
        pos, k = 0.0, 1
        while True:
            target = (1.0 if k % 2 else -1.0) * k * self.pitch
            leg = abs(target - pos)
            if s <= leg:
                return pos + math.copysign(s, target - pos)
            s -= leg
            pos, k = target, k + 1

    def rate_command(self, j: int) -> np.ndarray:
        """The gimbal's rate over period j of the search (deg per period, per axis)."""
        floats = self._centre_drift()
        if floats is None:
            return self._rate_numpy(j)
        return np.array(self._rate_floats(j, *floats))

    def _rate_floats(self, j: int, centre: list[float], drift: list[float]) -> list[float]:
        """:meth:`_rate_numpy` per axis in floats: the step, then np.clip's comparisons
        (a nan kept)."""
        lim = self.rate_limit
        low = -lim
        fade = self.follow_decay ** j
        out = []
        for after, now, d in zip(self._offset_floats(j + 1, centre),
                                 self._offset_floats(j, centre), drift, strict=True):
            v = after - now + d * fade
            v = v if v != v or v > low else low  # numpy's clip: max, then min, nan kept
            out.append(v if v != v or v < lim else lim)
        return out

    def _rate_numpy(self, j: int) -> np.ndarray:
        """:meth:`rate_command` in numpy: the reference of :meth:`_rate_floats`."""
        step = (self._offset_numpy(j + 1) - self._offset_numpy(j)
                + self.drift * self.follow_decay ** j)
        return np.clip(step, -self.rate_limit, self.rate_limit)

    def u_command(self, j: int, rate_now_deg) -> np.ndarray:
        """Eq. 6's u at search tick j: the rate after the coming period (over which
        ``rate_now_deg`` is already in force) becomes ``rate_command(j)``, so the first tick
        sends the pattern's first period and the path runs from where the coming period
        leaves the gimbal."""
        floats = self._centre_drift()
        n = self.n_axes
        kind = type(rate_now_deg)
        if floats is None or not (kind is list or kind is tuple) or len(rate_now_deg) < n:
            return self._u_numpy(j, rate_now_deg)
        return np.array([r - float(now) for r, now in zip(
            self._rate_floats(j, *floats), rate_now_deg[:n], strict=True)])

    def _u_numpy(self, j: int, rate_now_deg) -> np.ndarray:
        """:meth:`u_command` in numpy: the reference of its floats."""
        return self._rate_numpy(j) - np.asarray(rate_now_deg, dtype=float)[: self.n_axes]

    def periods_to_cover(self, radius_deg: float) -> int:
        """Periods from the start until the pattern has reached ``radius_deg`` from its
        centre (the slew, then the first cycle out to it; a radius beyond the first cycle's
        takes the cycles before it too)."""
        total = self.slew_periods
        for n, r in zip(self.cycle_periods, self._radii, strict=True):
            if radius_deg <= r:
                return total + min(n, max(1, int(math.ceil(self._arc_to(radius_deg)
                                                            / self.path_speed))))
            total += n
        return total

    def covered_radius_deg(self, j: int) -> float:
        """How far from the centre the spiral has reached after j periods."""
        return float(np.linalg.norm(self.offset_deg(j) - self.centre))
