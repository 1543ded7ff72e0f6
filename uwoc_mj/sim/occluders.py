"""Things that come and go across the beam: timed and moving obstacles, rising bubbles.

Each is a mocap body with a geom, moved once per control period (zero-order hold), so the
beam's ``mj_ray`` sees it like any other geom. Parked bodies wait far below the seabed.

Bubbles rise at their terminal velocity (``optics/bubbles.py``), drift with the current and
spread sideways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from uwoc_mj.optics.bubbles import pool_size, terminal_velocity_m_s
from uwoc_mj.scenario import Obstacle, Scenario

PARKED_Z_M = -100.0


def obstacle_position(obstacle: Obstacle, t: float) -> np.ndarray | None:
    """Where the obstacle is at time t, or None when it is absent."""
    if t < obstacle.appear_s or (obstacle.disappear_s is not None and t >= obstacle.disappear_s):
        return None
    return (np.asarray(obstacle.position_m)
            + np.asarray(obstacle.velocity_m_s) * (t - obstacle.appear_s))


@dataclass
class _Plume:
    mocap: np.ndarray  # mocap ids of the pool
    release_s: np.ndarray  # release time of every bubble of the run (sorted)
    offset_m: np.ndarray  # (n, 2) release offset in x, y
    lateral_m_s: np.ndarray  # (n, 2) each bubble's sideways velocity
    rise_m_s: float
    origin: np.ndarray
    top_z_m: float


class Occluders:
    """Moves the scenario's obstacles and bubbles; all randomness drawn at construction."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, rng: np.random.Generator,
                 duration_s: float) -> None:
        self.obstacles = scenario.obstacles
        self.current = np.asarray(scenario.water.current_m_s, dtype=float)
        self.obstacle_mocap = np.array(
            [model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY,
                                                  f"obstacle_{i}")]
             for i in range(len(self.obstacles))], dtype=int)
        self.plumes = []
        for i, plume in enumerate(scenario.bubble_plumes):
            n_pool = pool_size(plume, scenario.water.surface_z_m)
            mocap = np.array([model.body_mocapid[mujoco.mj_name2id(
                model, mujoco.mjtObj.mjOBJ_BODY, f"bubble_{i}_{j}")] for j in range(n_pool)])
            expected = plume.rate_hz * duration_s
            gaps = rng.exponential(1.0 / plume.rate_hz, int(expected + 6 * math.sqrt(expected)
                                                                + 20))
            release = np.cumsum(gaps)
            release = release[release < duration_s]
            n = release.size
            self.plumes.append(_Plume(
                mocap=mocap, release_s=release,
                offset_m=rng.normal(0.0, 2.0 * plume.radius_m, (n, 2)),
                lateral_m_s=rng.normal(0.0, plume.spread_m_s, (n, 2)),
                rise_m_s=terminal_velocity_m_s(plume.radius_m),
                origin=np.asarray(plume.position_m, dtype=float),
                top_z_m=scenario.water.surface_z_m))
        self.active = bool(len(self.obstacles) or self.plumes)

    def update(self, t: float, data: mujoco.MjData) -> None:
        """Place every obstacle and bubble for time t."""
        for obstacle, mocap in zip(self.obstacles, self.obstacle_mocap, strict=True):
            position = obstacle_position(obstacle, t)
            data.mocap_pos[mocap] = position if position is not None else (0, 0, PARKED_Z_M)
        for plume in self.plumes:
            self._place_bubbles(plume, t, data)

    def _place_bubbles(self, plume: _Plume, t: float, data: mujoco.MjData) -> None:
        released = int(np.searchsorted(plume.release_s, t, side="right"))
        age = t - plume.release_s[:released]
        z = plume.origin[2] + plume.rise_m_s * age
        alive = np.flatnonzero(z < plume.top_z_m)
        if alive.size > plume.mocap.size:
            alive = alive[-plume.mocap.size:]  # never happens with pool_size's margin
        xy = (plume.origin[:2] + plume.offset_m[alive]
              + (plume.lateral_m_s[alive] + self.current[:2]) * age[alive, None])
        slots = plume.mocap[: alive.size]
        data.mocap_pos[slots, :2] = xy
        data.mocap_pos[slots, 2] = z[alive] + self.current[2] * age[alive]
        data.mocap_pos[plume.mocap[alive.size:]] = (0.0, 0.0, PARKED_Z_M)
