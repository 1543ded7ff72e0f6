"""Things that come and go across the beam: timed and moving obstacles, rising bubbles.

Both move once per control period (zero-order hold). An obstacle is a box geom, so the beam's
``mj_ray`` sees it like any other geom: one that is always there and never moves
(:func:`fixed`) is built into the world body where it stands; the others are mocap bodies,
placed each period while they move and when they appear or go (parked obstacles wait far
below the seabed). Unless ``collides``, an obstacle only blocks light: no contacts and no
mass, so MuJoCo's collision and fluid passes skip it (``sim/world.py``). Bubbles only block
light, so they are not in the MuJoCo model at all: their centres and radii
(:attr:`Occluders.spheres`) are what the channel tests its rays against (``optics/bubbles.py``),
and what videos and recordings draw. They rise at their terminal
velocity, drift with the current and spread sideways.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from uwoc_mj.optics.bubbles import terminal_velocity_m_s
from uwoc_mj.scenario import Obstacle, Scenario
from uwoc_mj.sim import tick_native

PARKED_Z_M = -100.0


def obstacle_present(appear_s: float, gone_s: float, t):
    """Whether an obstacle that appears at ``appear_s`` and goes at ``gone_s`` (s; inf:
    never) is there at ``t`` (s: a float, or an array of times)."""
    return (t >= appear_s) & (t < gone_s)


def obstacle_centre(position, velocity, appear_s: float, t):
    """An obstacle's centre (m) at ``t`` (s) while present, ``position + velocity (t -
    appear_s)`` per component: the one arithmetic of :func:`obstacle_position`,
    :func:`obstacle_track` and the occluders' placing (numpy arrays that broadcast, or
    floats: the same numbers per component)."""
    return position + velocity * (t - appear_s)


def gone_s(obstacle: Obstacle) -> float:
    """When the obstacle goes (s; inf: never)."""
    return math.inf if obstacle.disappear_s is None else float(obstacle.disappear_s)


def obstacle_position(obstacle: Obstacle, t: float) -> np.ndarray | None:
    """Where the obstacle is at time t, or None when it is absent."""
    if not obstacle_present(obstacle.appear_s, gone_s(obstacle), t):
        return None
    return obstacle_centre(np.asarray(obstacle.position_m), np.asarray(obstacle.velocity_m_s),
                           obstacle.appear_s, t)


def obstacle_track(obstacle: Obstacle, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`obstacle_position` at each of ``times`` (s): whether it is present then, and
    where its centre is ((n, 3), m; the same arithmetic per time)."""
    present = obstacle_present(obstacle.appear_s, gone_s(obstacle), times)
    centres = obstacle_centre(np.asarray(obstacle.position_m)[None, :],
                              np.asarray(obstacle.velocity_m_s)[None, :], obstacle.appear_s,
                              times[:, None])
    return present, centres


def fixed(obstacle: Obstacle) -> bool:
    """Always present, never moving: part of the world body, never placed again."""
    return (obstacle.appear_s == 0.0 and obstacle.disappear_s is None
            and not any(obstacle.velocity_m_s))


@dataclass
class _Plume:
    radius_m: float
    release_s: np.ndarray  # release time of every bubble of the run (sorted)
    offset_m: np.ndarray  # (n, 2) release offset in x, y
    lateral_m_s: np.ndarray  # (n, 2) each bubble's sideways velocity
    rise_m_s: float
    origin: np.ndarray
    top_z_m: float
    #: Room for every bubble's centre (n, 3), written by the compiled ``bubbles``.
    scratch: np.ndarray | None = None
    #: Every bubble's radius (n,), read-only: the live ones' are its head.
    radii: np.ndarray | None = None
    #: The compiled ``bubbles``' six array arguments (scratch, release_s, offset_m,
    #: lateral_m_s, origin, the current), their buffers held for the run
    #: (``tick_native.hold``), or None without the build.
    held: tuple | None = None


class Occluders:
    """Moves the scenario's obstacles and bubbles; all randomness drawn at construction."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, rng: np.random.Generator,
                 duration_s: float) -> None:
        self.current = np.asarray(scenario.water.current_m_s, dtype=float)
        #: The mocap obstacles and their mocap ids: those that move are placed every period,
        #: the others (:attr:`_timed`) when they appear or go.
        placed = [(obstacle, int(model.body_mocapid[mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_BODY, f"obstacle_{i}")]))
            for i, obstacle in enumerate(scenario.obstacles) if not fixed(obstacle)]
        #: Per mocap obstacle: its mocap id, whether it moves, its position and velocity
        #: (m, m/s; float arrays), when it appears and goes (s; inf: never).
        self._placed = [(mocap, any(o.velocity_m_s), np.array(o.position_m, dtype=float),
                         np.array(o.velocity_m_s, dtype=float), float(o.appear_s), gone_s(o))
                        for o, mocap in placed]
        self._shown = [False] * len(placed)  # each obstacle present where it was last placed
        #: With none moving: when any mocap obstacle appears or goes (s, sorted), and the
        #: times around the last placing between which none does (:meth:`update` then has
        #: nothing to write).
        self._events = (sorted({v for p in self._placed for v in p[4:6] if math.isfinite(v)})
                        if not any(p[1] for p in self._placed) else None)
        self._still = (math.inf, -math.inf)  # none yet: every update places
        #: Between these times (s) :meth:`update` has nothing to do: :attr:`_still` without
        #: bubbles (they rise every period), else none.
        self._quiet_from, self._quiet_until = math.inf, -math.inf
        self._rows_of: mujoco.MjData | None = None
        self._rows: list[np.ndarray] = []  # each obstacle's mocap_pos row, resolved once
        self.plumes = []
        for plume in scenario.bubble_plumes:
            expected = plume.rate_hz * duration_s
            gaps = rng.exponential(1.0 / plume.rate_hz, int(expected + 6 * math.sqrt(expected)
                                                                + 20))
            release = np.cumsum(gaps)
            release = release[release < duration_s]
            n = release.size
            self.plumes.append(_Plume(
                radius_m=plume.radius_m, release_s=release,
                offset_m=rng.normal(0.0, 2.0 * plume.radius_m, (n, 2)),
                lateral_m_s=rng.normal(0.0, plume.spread_m_s, (n, 2)),
                rise_m_s=terminal_velocity_m_s(plume.radius_m),
                origin=np.asarray(plume.position_m, dtype=float),
                top_z_m=scenario.water.surface_z_m, scratch=np.zeros((n, 3)),
                radii=_read_only(np.full(n, plume.radius_m))))
        #: The compiled ``bubbles`` (sim/tick_native.py), or None: the same centres.
        self._native = getattr(tick_native.module(), "bubbles", None)
        if self._native is not None:
            for plume in self.plumes:
                plume.held = (tick_native.hold(plume.scratch), *(
                    tick_native.hold(a, False) for a in (plume.release_s, plume.offset_m,
                                                         plume.lateral_m_s, plume.origin,
                                                         self.current)))
        self.active = bool(placed or self.plumes)
        #: The live bubbles after the last :meth:`update`: centres (n, 3) m, radii (n,) m.
        self.spheres: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 3)), np.zeros(0))

    def place(self, t: float, data: mujoco.MjData) -> None:
        """Place every mocap obstacle and bubble for time t (at the start of a run)."""
        self._put_obstacles(t, data, True)
        self._put_bubbles(t)

    def update(self, t: float, data: mujoco.MjData) -> None:
        """Move the moving obstacles while they are present, show or park those that appear
        or go (after :meth:`place`) and set the bubbles (:attr:`spheres`) for time t."""
        if self._quiet_from <= t < self._quiet_until:  # timed obstacles between events
            return
        if self._placed:
            still_from, still_until = self._still
            if not still_from <= t < still_until:  # an obstacle may appear, go or move
                self._put_obstacles(t, data, False)
        if self.plumes:
            self._put_bubbles(t)

    def _put_obstacles(self, t: float, data: mujoco.MjData, every: bool) -> None:
        """Each mocap obstacle's position at t (:func:`obstacle_centre`, as
        :func:`obstacle_position` has it) into ``data.mocap_pos``, or the parked position
        while it is absent: written when it moves and is present, when it appears or goes,
        and for ``every`` one (a run's start)."""
        if data is not self._rows_of:
            mocap_pos = data.mocap_pos
            self._rows = [mocap_pos[placed[0]] for placed in self._placed]
            self._rows_of = data
        shown = self._shown
        for i, (_, moves, position, velocity, appear, gone) in enumerate(self._placed):
            present = obstacle_present(appear, gone, t)
            if present != shown[i] or (present and moves) or every:
                shown[i] = present
                row = self._rows[i]
                if present:
                    row[:] = obstacle_centre(position, velocity, appear, t)
                else:
                    row[0], row[1], row[2] = 0.0, 0.0, PARKED_Z_M
        events = self._events
        if events is not None and t == t:  # none moves: until the next appearance or going
            i = bisect.bisect_right(events, t)  # events[:i] <= t < events[i:]
            self._still = (events[i - 1] if i else -math.inf,
                           events[i] if i < len(events) else math.inf)
            if not self.plumes:
                self._quiet_from, self._quiet_until = self._still

    def _put_bubbles(self, t: float) -> None:
        """The live bubbles at t into :attr:`spheres`."""
        if len(self.plumes) == 1:
            self.spheres = self._bubbles(self.plumes[0], t)
        elif self.plumes:
            parts = [self._bubbles(plume, t) for plume in self.plumes]
            self.spheres = (np.concatenate([c for c, _ in parts]),
                            np.concatenate([r for _, r in parts]))

    def _bubbles(self, plume: _Plume, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The plume's live bubbles at time t: centres (n, 3) (a new array) and radii (n,)
        (a read-only view)."""
        native = self._native
        if native is None:
            return self._bubbles_python(plume, t)
        n = native(*plume.held, plume.rise_m_s, plume.top_z_m, t)
        return plume.scratch[:n].copy(), plume.radii[:n]

    def _bubbles_python(self, plume: _Plume, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The reference of :meth:`_bubbles` (the compiled ``bubbles``: the same numbers)."""
        released = int(np.searchsorted(plume.release_s, t, side="right"))
        age = t - plume.release_s[:released]
        z = plume.origin[2] + plume.rise_m_s * age
        # Released in time order, so the heights fall along the list (each operation keeps
        # the order): those that reached the surface are its head, the live ones its tail.
        first = int(np.count_nonzero(z >= plume.top_z_m))
        age, n = age[first:], released - first
        centres = np.empty((n, 3))
        centres[:, :2] = (plume.origin[:2] + plume.offset_m[first:released]
                          + (plume.lateral_m_s[first:released] + self.current[:2])
                          * age[:, None])
        centres[:, 2] = z[first:] + self.current[2] * age
        return centres, np.full(n, plume.radius_m)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
