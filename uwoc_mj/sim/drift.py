"""Disturbances of the transmitter: forces on its hull and the water's own motion.

Nothing here moves a body directly. Each kind acts once per control period (zero-order hold,
so the per-step path of the control callback stays empty) through ``xfrc_applied`` (a
world-frame wrench on the hull) and/or MuJoCo's medium velocity ``option wind``, which the
fluid model turns into drag. Equations and sources: docs/disturbances.md.

- "none": a free, neutrally buoyant hull; the current (``water.current_m_s``) carries it.
- "current": the same, with the current varying slowly: U(t) = U0 + A sin(2 pi t / T).
- "sway": the hull tracks p0 + A sin(2 pi t / T): feed-forward M a_ref plus a spring-damper
  about the moving reference (station keeping), thrust limited per axis.
- "random_walk": a horizontal Ornstein-Uhlenbeck force (stationary std ``sigma_n`` per axis,
  correlation time ``tau_s``), discretised exactly at the control period; horizontal because a
  neutrally buoyant hull has nothing to bring it back from a vertical walk into the seabed.
- "waves": linear (Airy) waves of height H and period T on water of depth h (surface at
  ``water.surface_z_m``): the medium velocity at the hull is the orbital velocity
  u = (pi H / T) cosh(k z) / sinh(k h) cos(k s - w t), w_z = (pi H / T) sinh(k z) / sinh(k h)
  sin(k s - w t), with z the height above the seabed, s the distance along the wave direction
  and w^2 = g k tanh(k h).
- "path": the hull's own thrusters steer it along the waypoints at ``speed_m_s`` (a point
  moving along the polyline, tracked like sway's reference).

All kinds but "none" and "current" also hold the hull's start attitude (a real
station-keeping vehicle does; without it the fluid's Munk moment turns a moving hull).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from uwoc_mj.scenario import Drift, Scenario
from uwoc_mj.sim.world import Ids

GRAVITY_M_S2 = 9.81


def sway_reference(drift: Drift, start_m: np.ndarray, t: float) -> tuple[tuple[float, ...], ...]:
    """Position, velocity and acceleration of the sway path at time t."""
    omega = 2.0 * math.pi / drift.period_s
    s, c = math.sin(omega * t), math.cos(omega * t)
    a = drift.amplitude_m
    p0 = start_m  # written out, not as generators: this runs every control period
    return ((p0[0] + a[0] * s, p0[1] + a[1] * s, p0[2] + a[2] * s),
            (a[0] * omega * c, a[1] * omega * c, a[2] * omega * c),
            (-a[0] * omega * omega * s, -a[1] * omega * omega * s, -a[2] * omega * omega * s))


def wave_number(period_s: float, depth_m: float) -> float:
    """k from the linear dispersion relation w^2 = g k tanh(k h)."""
    omega = 2.0 * math.pi / period_s
    deep = omega * omega / GRAVITY_M_S2
    import scipy.optimize  # here: importing it costs 0.2 s of every run's start-up

    return scipy.optimize.brentq(
        lambda k: GRAVITY_M_S2 * k * math.tanh(k * depth_m) - omega * omega,
        1e-9, 10.0 * deep + 10.0)


def wave_velocity(drift: Drift, depth_m: float, k: float, position_m: np.ndarray,
                  t: float) -> np.ndarray:
    """Orbital velocity of the water at a point (z above the seabed), world frame."""
    omega = 2.0 * math.pi / drift.wave_period_s
    heading = math.radians(drift.direction_deg)
    along = math.cos(heading) * position_m[0] + math.sin(heading) * position_m[1]
    z = min(max(position_m[2], 0.0), depth_m)
    phase = k * along - omega * t
    amplitude = math.pi * drift.height_m / drift.wave_period_s
    if k * depth_m < _SINH_SAFE:
        scale = amplitude / math.sinh(k * depth_m)
        cosh_kz, sinh_kz = math.cosh(k * z), math.sinh(k * z)
    else:  # deep water: cosh(kz)/sinh(kh) without overflowing, ~ exp(k (z - h))
        scale = amplitude * 2.0 / (1.0 - math.exp(-2.0 * k * depth_m))
        below = k * (z - depth_m)
        cosh_kz = 0.5 * (math.exp(below) + math.exp(below - 2.0 * k * z))
        sinh_kz = 0.5 * (math.exp(below) - math.exp(below - 2.0 * k * z))
    horizontal = scale * cosh_kz * math.cos(phase)
    return np.array([horizontal * math.cos(heading), horizontal * math.sin(heading),
                     scale * sinh_kz * math.sin(phase)])


#: Above this k h, sinh and cosh are computed as exponentials of k (z - h) (sinh(710)
#: overflows a double); below it, exactly as before.
_SINH_SAFE = 700.0


def path_reference(points: np.ndarray, speed: float, loop: bool, t: float) -> tuple:
    """Position and velocity of a point moving at ``speed`` along the polyline ``points``."""
    if loop:
        points = np.vstack([points, points[:1]])
    segments = np.diff(points, axis=0)
    lengths = np.linalg.norm(segments, axis=1)
    total = float(lengths.sum())
    if total <= 0.0:
        return points[0], np.zeros(3)
    travelled = speed * t
    travelled = travelled % total if loop else min(travelled, total)
    ends = np.cumsum(lengths)
    i = min(int(np.searchsorted(ends, travelled, side="right")), len(lengths) - 1)
    start = ends[i] - lengths[i]
    direction = segments[i] / lengths[i] if lengths[i] > 0 else np.zeros(3)
    moving = loop or travelled < total
    return points[i] + direction * (travelled - start), direction * speed * moving


class Disturbance:
    """The transmitter's drift for one run: call :meth:`apply` once per control period."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, ids: Ids,
                 start_qpos: np.ndarray, rng: np.random.Generator, n_ticks: int) -> None:
        self.drift = drift = scenario.transmitter.drift
        self.kind = drift.kind
        self.model, self.ids = model, ids
        self.period_s = scenario.controller.period_s
        self.current = np.asarray(scenario.water.current_m_s, dtype=float)
        self.depth_m = scenario.water.surface_z_m
        self.mass = float(model.body_subtreemass[ids.tx_body])
        self.start = np.array(start_qpos[ids.tx_qpos: ids.tx_qpos + 3])
        self.start_quat = np.array(start_qpos[ids.tx_qpos + 3: ids.tx_qpos + 7])
        self.holds_attitude = self.kind not in ("none", "current")
        self._variation = np.asarray(drift.variation_m_s, dtype=float)
        self.wrench = np.zeros(6)
        self._error, self._rot = np.zeros(3), np.zeros(9)
        self._rot33 = self._rot.reshape(3, 3)  # a view: mju_quat2Mat fills _rot
        self._views_of = None  # the MjData whose views below are current
        self._k = wave_number(drift.wave_period_s, self.depth_m) if self.kind == "waves" else 0
        self._points = None
        if self.kind == "path":
            self._points = np.vstack([self.start, np.asarray(drift.waypoints_m, dtype=float)])
        self._ou = None
        if self.kind == "random_walk":
            # Exact discretisation of dF = -F/tau dt + sigma sqrt(2/tau) dW at the period.
            a = math.exp(-self.period_s / drift.tau_s)
            shocks = rng.standard_normal((n_ticks, 2)) * drift.sigma_n * math.sqrt(1 - a * a)
            force = np.zeros((n_ticks, 3))  # horizontal: a neutral hull has no vertical restoring
            force[0, :2] = rng.standard_normal(2) * drift.sigma_n
            for k in range(1, n_ticks):
                force[k, :2] = a * force[k - 1, :2] + shocks[k]
            self._ou = force

    @property
    def active(self) -> bool:
        return self.kind != "none"

    def reset(self) -> None:
        self.model.opt.wind[:] = self.current

    def _views(self, data: mujoco.MjData) -> None:
        """The hull's position, velocity, attitude and wrench slots in ``data``, resolved once
        per MjData (the loop passes the same one every period)."""
        q, v = self.ids.tx_qpos, self.ids.tx_dof
        self._pos, self._vel = data.qpos[q: q + 3], data.qvel[v: v + 3]
        self._quat, self._omega = data.qpos[q + 3: q + 7], data.qvel[v + 3: v + 6]
        self._xfrc = data.xfrc_applied[self.ids.tx_body]
        self._views_of = data

    def apply(self, k: int, t: float, data: mujoco.MjData) -> None:
        """Set this period's hull wrench and medium velocity (tick k, time t)."""
        if data is not self._views_of:
            self._views(data)
        drift = self.drift
        wrench = self.wrench
        wrench[0] = wrench[1] = wrench[2] = 0.0
        if self.kind == "current":
            omega = 2.0 * math.pi / drift.variation_period_s
            self.model.opt.wind[:] = self.current + self._variation * math.sin(omega * t)
        elif self.kind == "waves":
            self.model.opt.wind[:] = self.current + wave_velocity(drift, self.depth_m, self._k,
                                                                  self._pos, t)
        elif self.kind in ("sway", "path"):
            if self.kind == "sway":
                p_ref, v_ref, a_ref = sway_reference(drift, self.start, t)
            else:
                p_ref, v_ref = path_reference(self._points, drift.speed_m_s, drift.loop, t)
                a_ref = (0.0, 0.0, 0.0)
            # Scalar arithmetic: this runs every control period.
            pos, vel, mass = self._pos, self._vel, self.mass
            k, c, limit = drift.stiffness_n_m, drift.damping_n_s_m, drift.max_thrust_n
            for i in range(3):
                f = mass * a_ref[i] + k * (p_ref[i] - pos[i]) + c * (v_ref[i] - vel[i])
                wrench[i] = min(limit, max(-limit, f))
        elif self.kind == "random_walk":
            limit = drift.max_thrust_n
            for i in range(3):
                wrench[i] = min(limit, max(-limit, self._ou[k, i]))
        if self.holds_attitude:
            quat = self._quat
            mujoco.mju_subQuat(self._error, self.start_quat, quat)  # body frame
            mujoco.mju_quat2Mat(self._rot, quat)
            wrench[3:] = self._rot33 @ (drift.attitude_stiffness_n_m_rad * self._error
                                        - drift.attitude_damping_n_m_s_rad * self._omega)
        self._xfrc[:] = wrench
