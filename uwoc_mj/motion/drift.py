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
station-keeping vehicle does; without it the fluid's Munk moment turns a moving hull): on the
default hull with the model's own per-step spring-damper (``motion/hull.py``), on a vehicle
with its pilot.

A family of kinds, :data:`DRIFTS` (``transmitter.drift.kind``); each is a :class:`Drift`
subclass with its own ``Config``, built as ``cls(config, context)`` with a
:class:`DriftContext`. Defaults and why: the sway gains (60 N/m, 60 N s/m) give the 13.4 kg
hull a natural frequency of 2.1 rad/s at a damping ratio of 1.06; ``sigma_n`` = 0.1 N and
``tau_s`` = 10 s carried a free hull 2.3-3.6 m from its start in 80 s (open loop, 3 seeds).
To add a drift: a module with a :class:`Drift` subclass and ``@DRIFTS.register("name")``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

from uwoc_mj.config import Invalid, Registry, param
from uwoc_mj.motion.vehicles import HullViews, IdealPilot

DRIFTS = Registry("drift", doc="what moves the transmitter (docs/disturbances.md)")
Vec3 = tuple[float, float, float]

GRAVITY_M_S2 = 9.81


def sway_reference(drift, start_m, t: float) -> tuple[tuple[float, ...], ...]:
    """Position, velocity and acceleration of the sway path at time t (``start_m`` any
    sequence of three: floats give floats)."""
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
    import scipy.optimize  # here, not at start-up (docs/performance.md)

    return scipy.optimize.brentq(
        lambda k: GRAVITY_M_S2 * k * math.tanh(k * depth_m) - omega * omega,
        1e-9, 10.0 * deep + 10.0)


def wave_velocity(drift, depth_m: float, k: float, position_m: np.ndarray,
                  t: float) -> np.ndarray:
    """Orbital velocity of the water at a point (z above the seabed), world frame."""
    return np.array(wave_velocity_xyz(drift, depth_m, k, position_m, t))


def wave_velocity_xyz(drift, depth_m: float, k: float, position_m,
                      t: float) -> tuple[float, float, float]:
    """:func:`wave_velocity` as three floats (``position_m`` any sequence of three)."""
    omega = 2.0 * math.pi / drift.wave_period_s
    heading = math.radians(drift.direction_deg)
    along = math.cos(heading) * position_m[0] + math.sin(heading) * position_m[1]
    z = position_m[2]  # min(max(z, 0.0), depth_m) as conditionals (the same result)
    z = 0.0 if 0.0 > z else z
    z = depth_m if depth_m < z else z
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
    return (horizontal * math.cos(heading), horizontal * math.sin(heading),
            scale * sinh_kz * math.sin(phase))


_STILL = np.zeros(3)

#: Above this k h, sinh and cosh are computed as exponentials of k (z - h) (sinh(710)
#: overflows a double); below it, as sinh and cosh.
_SINH_SAFE = 700.0


def path_reference(points: np.ndarray, speed: float, loop: bool, t: float) -> tuple:
    """Position and velocity of a point moving at ``speed`` along the polyline ``points``."""
    return PolylinePath(points, loop).at(speed, t)


class PolylinePath:
    """The polyline ``points`` (closed when ``loop``), its segments, lengths and their
    running sums computed once; :meth:`at` walks it (:func:`path_reference`, the same numbers:
    the same numpy operations, done once instead of every control period)."""

    def __init__(self, points: np.ndarray, loop: bool) -> None:
        points = np.asarray(points, dtype=float)
        if loop:
            points = np.vstack([points, points[:1]])
        self.points, self.loop = points, bool(loop)
        self.segments = segments = np.diff(points, axis=0)
        self.lengths = lengths = np.linalg.norm(segments, axis=1)
        self.total = float(lengths.sum())
        self.ends = np.cumsum(lengths)
        self._ends = self.ends.tolist()
        #: Per segment: its start's distance along the path, and its unit direction.
        self._starts = [e - s for e, s in zip(self.ends, lengths, strict=True)]
        self._directions = [seg / n if n > 0 else np.zeros(3)
                            for seg, n in zip(segments, lengths, strict=True)]

    def at(self, speed: float, t: float) -> tuple:
        """Position and velocity at time t of a point moving at ``speed`` (m/s)."""
        total, loop = self.total, self.loop
        if total <= 0.0:
            return self.points[0], np.zeros(3)
        travelled = speed * t
        travelled = travelled % total if loop else min(travelled, total)
        # np.searchsorted(ends, travelled, side="right"), on the floats
        i = min(bisect.bisect_right(self._ends, travelled), len(self._ends) - 1)
        direction = self._directions[i]
        moving = loop or travelled < total
        return (self.points[i] + direction * (travelled - self._starts[i]),
                direction * speed * moving)


def _path_reference_numpy(points: np.ndarray, speed: float, loop: bool, t: float) -> tuple:
    """The reference of :class:`PolylinePath` (every operation every call)."""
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


@dataclass(frozen=True)
class DriftContext:
    """What a drift is built from besides its config: the model, the hull's ids and start
    pose, the drift's own random stream and the run's length, the water."""

    model: mujoco.MjModel
    tx_body: int
    tx_qpos: int  # free joint: 3 position + 4 quaternion
    tx_dof: int  # free joint: 3 linear (world frame) + 3 angular
    start_qpos: np.ndarray
    rng: np.random.Generator
    n_ticks: int
    period_s: float
    current_m_s: Vec3 = (0.0, 0.0, 0.0)
    depth_m: float = 10.0
    #: The hull's vehicle: what turns this drift's wishes into a wrench (default: the ideal
    #: per-axis tracking force of motion/vehicles.py).
    pilot: Any = None


@dataclass(frozen=True)
class AttitudeHold:
    """Keys of the kinds that hold the hull's start attitude: a spring-damper per body axis
    that the model applies every physics step (``motion/hull.py``), on the default hull."""

    attitude_stiffness_n_m_rad: float = param(5.0, lo=0.0, hi=1e4,
                                              doc="the attitude hold's stiffness, per axis")
    attitude_damping_n_m_s_rad: float = param(2.0, lo=0.0, hi=1e3,
                                              doc="the attitude hold's damping, per axis "
                                              "(applied every physics step, implicitly)")


@dataclass(frozen=True)
class Thrusters:
    """The thrusters' force limit, per axis."""

    max_thrust_n: float = param(40.0, lo=0.0, hi=1e5, lo_open=True,
                                doc="thruster force limit per axis")


@dataclass(frozen=True)
class Tracking(Thrusters):
    """A spring-damper that pulls the hull onto a moving reference (station keeping)."""

    stiffness_n_m: float = param(60.0, lo=0.0, hi=1e5, doc="stiffness of the tracking force")
    damping_n_s_m: float = param(60.0, lo=0.0, hi=1e5, doc="damping of the tracking force")


class Drift(HullViews):
    """The transmitter's drift for one run: call :meth:`apply` once per control period.

    The family's interface (:data:`DRIFTS` checks it when a kind registers): a kind's class
    has every member below; a subclass inherits them and writes ``_drive`` (this period's
    force, ``wrench[:3]``, and medium velocity)."""

    #: The kind's keys (a frozen dataclass of ``param`` fields).
    Config: ClassVar[type]
    #: The kind's config; this period's hull wrench (world frame, N and N m: ``xfrc_applied``).
    config: Any
    wrench: np.ndarray
    #: Whether :meth:`apply` does anything (the loop skips it otherwise).
    active = True
    #: Whether the hull's start attitude is held (:class:`AttitudeHold`'s keys).
    holds_attitude = False

    def __init__(self, config, context: DriftContext) -> None:
        self.config = config
        self.model = context.model
        self._q, self._v, self._body = context.tx_qpos, context.tx_dof, context.tx_body
        self._pushed = pushed_body(context.model, context.tx_body)
        self.period_s = context.period_s
        self.current = np.asarray(context.current_m_s, dtype=float)
        self._current = tuple(self.current.tolist())
        #: The medium's velocity (MuJoCo's wind), a view into the model.
        self._wind = context.model.opt.wind
        self.depth_m = context.depth_m
        self.mass = float(context.model.body_subtreemass[context.tx_body])
        self.start = np.array(context.start_qpos[self._q: self._q + 3])
        self._start_xyz = tuple(self.start.tolist())  # as floats, for the references
        self.start_quat = np.array(context.start_qpos[self._q + 3: self._q + 7])
        self.wrench = np.zeros(6)
        self.pilot = context.pilot if context.pilot is not None else IdealPilot()
        if self.pilot.needs_ticks:
            self.active = True

    def reset(self) -> None:
        """Back to the start of a run: the medium moving with the current."""
        self.model.opt.wind[:] = self.current

    def begin(self, data: mujoco.MjData) -> None:
        """Before the first step of a run, after :meth:`reset`: the vehicle's start."""
        self._views(data)
        self.pilot.begin(data, self.hull_water(0.0))

    def _views(self, data: mujoco.MjData) -> None:
        """The hull's position, velocity, attitude and wrench slots in ``data``, resolved once
        per MjData (the loop passes the same one every period)."""
        super()._views(data)
        self._xfrc = data.xfrc_applied[self._pushed]

    def apply(self, k: int, t: float, data: mujoco.MjData) -> None:
        """Set this period's hull wrench and medium velocity (tick k, time t)."""
        if data is not self._views_of:
            self._views(data)
        wrench = self.wrench
        wrench[0] = wrench[1] = wrench[2] = 0.0
        self._drive(k, t)
        if self.holds_attitude:
            self.pilot.hold_attitude(self)
        self._xfrc[:] = wrench
        self.pilot.finish(self, k, t, data)

    def _drive(self, k: int, t: float) -> None:
        """This period's force (``wrench[:3]``) and medium velocity."""

    def _track(self, p_ref, v_ref, a_ref) -> None:
        """Follow a reference with the vehicle's thrusters (its pilot decides how)."""
        self.pilot.track(self, p_ref, v_ref, a_ref)

    def hull_water(self, t: float) -> tuple:
        """The water for hulls whose vehicle computes its own hydrodynamics (fossen.c): the
        uniform part's velocity and acceleration at t (world frame), and the waves'
        parameters (amplitude pi H / T, w, k, depth, cos and sin of the heading), or None."""
        return self.current, _STILL, None


DRIFTS.contract = Drift


def pushed_body(model: mujoco.MjModel, body: int) -> int:
    """The body that carries hull ``body``'s wrench (``xfrc_applied``, which MuJoCo applies
    at a body's own centre of mass): the hull itself, or, for a massless hull (a vehicle's,
    motion/vehicles.py: the vehicle's body welded to it keeps the mass), its heaviest welded
    child. A massless body's own centre of mass is not the hull's (the BlueROV2's tx_hull
    had it 5 m away), so a force put there turned the hull."""
    if model.body_mass[body] > 0.0:
        return body
    welded = [b for b in range(model.nbody) if model.body_parentid[b] == body
              and b != body and model.body_weldid[b] == model.body_weldid[body]]
    return max(welded, key=lambda b: float(model.body_mass[b]), default=body)


@DRIFTS.register("none")
class NoDrift(Drift):
    """A free, neutrally buoyant hull: the current (water.current_m_s) carries it."""

    @dataclass(frozen=True)
    class Config:
        pass

    active = False


@DRIFTS.register("current")
class CurrentDrift(Drift):
    """The current varying slowly: U(t) = U0 + A sin(2 pi t / T)."""

    @dataclass(frozen=True)
    class Config:
        variation_m_s: Vec3 = param((0.0, 0.0, 0.0), lo=0.0, hi=5.0,
                                    doc="amplitude of the current's slow variation")
        variation_period_s: float = param(120.0, lo=1.0, hi=1e6, doc="period of the variation")

    def __init__(self, config: Config, context: DriftContext) -> None:
        super().__init__(config, context)
        self._variation = np.asarray(config.variation_m_s, dtype=float)
        self._variation_xyz = tuple(self._variation.tolist())

    def _drive(self, k: int, t: float) -> None:
        omega = 2.0 * math.pi / self.config.variation_period_s
        s = math.sin(omega * t)  # current + variation * s, per component in floats
        (c0, c1, c2), (a0, a1, a2), wind = self._current, self._variation_xyz, self._wind
        wind[0], wind[1], wind[2] = c0 + a0 * s, c1 + a1 * s, c2 + a2 * s

    def hull_water(self, t: float) -> tuple:
        omega = 2.0 * math.pi / self.config.variation_period_s
        return (self.current + self._variation * math.sin(omega * t),
                self._variation * omega * math.cos(omega * t), None)


@DRIFTS.register("sway")
class SwayDrift(Drift):
    """The hull tracks p0 + A sin(2 pi t / T) with its thrusters (station keeping)."""

    @dataclass(frozen=True)
    class Config(Tracking, AttitudeHold):
        amplitude_m: Vec3 = param((0.0, 0.5, 0.0), lo=0.0, hi=50.0,
                                  doc="sway amplitude per axis")
        period_s: float = param(20.0, lo=0.1, hi=1e5, doc="sway period")

    holds_attitude = True

    def _drive(self, k: int, t: float) -> None:
        self._track(*sway_reference(self.config, self._start_xyz, t))

    def ideal_terms(self) -> tuple[float, ...] | None:
        """What :meth:`apply` computes with when the pilot is :class:`IdealPilot` (it then
        only tracks :func:`sway_reference`): (start x, y, z (m), amplitude x, y, z (m),
        period (s), mass (kg), stiffness (N/m), damping (N s/m), thrust limit (N)), all
        floats, for a compiled copy of the same operations (``sim/tick_native.py``); None
        for another pilot, or a key that is not a float (the Python arithmetic then)."""
        c = self.config
        terms = (*self._start_xyz, *c.amplitude_m, c.period_s, self.mass, c.stiffness_n_m,
                 c.damping_n_s_m, c.max_thrust_n)
        if type(self.pilot) is not IdealPilot or any(type(v) is not float for v in terms):
            return None
        return terms


@DRIFTS.register("random_walk")
class RandomWalkDrift(Drift):
    """A horizontal Ornstein-Uhlenbeck force (exact at the control period)."""

    @dataclass(frozen=True)
    class Config(Thrusters, AttitudeHold):
        sigma_n: float = param(0.1, lo=0.0, hi=1e4,
                               doc="stationary std of the Ornstein-Uhlenbeck force")
        tau_s: float = param(10.0, lo=0.01, hi=1e6, doc="its correlation time")

    holds_attitude = True

    def __init__(self, config: Config, context: DriftContext) -> None:
        super().__init__(config, context)
        n_ticks, rng = context.n_ticks, context.rng
        # Exact discretisation of dF = -F/tau dt + sigma sqrt(2/tau) dW at the period.
        # The start first, then one shock a period: a run's path does not depend on its length.
        a = math.exp(-self.period_s / config.tau_s)
        force = np.zeros((n_ticks, 3))  # horizontal: a neutral hull has no vertical restoring
        force[0, :2] = rng.standard_normal(2) * config.sigma_n
        shocks = rng.standard_normal((n_ticks, 2)) * config.sigma_n * math.sqrt(1 - a * a)
        for i in range(1, n_ticks):
            force[i, :2] = a * force[i - 1, :2] + shocks[i]
        self._ou = force

    def _drive(self, k: int, t: float) -> None:
        limit, wrench = self.config.max_thrust_n, self.wrench
        low = -limit
        f0, f1, f2 = self._ou[k].tolist()  # floats: one numpy call, not three indexings
        # min(limit, max(-limit, f)) per axis as conditionals (the same result)
        f0 = f0 if f0 > low else low
        f1 = f1 if f1 > low else low
        f2 = f2 if f2 > low else low
        wrench[0] = f0 if f0 < limit else limit
        wrench[1] = f1 if f1 < limit else limit
        wrench[2] = f2 if f2 < limit else limit


@DRIFTS.register("waves")
class WavesDrift(Drift):
    """Linear (Airy) waves: the water's orbital velocity at the hull drags it."""

    @dataclass(frozen=True)
    class Config(AttitudeHold):
        height_m: float = param(0.5, lo=0.0, hi=30.0, doc="crest-to-trough height")
        wave_period_s: float = param(8.0, lo=0.5, hi=60.0, doc="period")
        direction_deg: float = param(90.0, lo=-360.0, hi=360.0,
                                     doc="heading the waves travel to (0 = +x)")

    holds_attitude = True

    def __init__(self, config: Config, context: DriftContext) -> None:
        super().__init__(config, context)
        self._k = wave_number(config.wave_period_s, self.depth_m)

    def _drive(self, k: int, t: float) -> None:
        u0, u1, u2 = wave_velocity_xyz(self.config, self.depth_m, self._k, self._pos.tolist(),
                                       t)
        (c0, c1, c2), wind = self._current, self._wind
        wind[0], wind[1], wind[2] = c0 + u0, c1 + u1, c2 + u2

    def ideal_terms(self) -> tuple[float, ...] | None:
        """What :meth:`apply` computes with when the pilot is :class:`IdealPilot` (the
        medium's velocity only, no force): (height (m), period (s), heading (deg), k (1/m),
        depth (m), current x, y, z (m/s)), all floats, for a compiled copy of the same
        operations (``sim/tick_native.py``); None for another pilot, or a key that is not a
        float (the Python arithmetic then)."""
        c = self.config
        terms = (c.height_m, c.wave_period_s, c.direction_deg, self._k, self.depth_m,
                 *self._current)
        if type(self.pilot) is not IdealPilot or any(type(v) is not float for v in terms):
            return None
        return terms

    def hull_water(self, t: float) -> tuple:
        c = self.config
        heading = math.radians(c.direction_deg)
        waves = (math.pi * c.height_m / c.wave_period_s, 2.0 * math.pi / c.wave_period_s,
                 self._k, self.depth_m, math.cos(heading), math.sin(heading))
        return self.current, _STILL, waves


@DRIFTS.register("path")
class PathDrift(Drift):
    """The hull's thrusters steer it along waypoints at a cruise speed."""

    @dataclass(frozen=True)
    class Config(Tracking, AttitudeHold):
        waypoints_m: tuple[Vec3, ...] = param((), lo=-1e4, hi=1e4, nonempty=True,
                                              doc="points visited after the start position")
        speed_m_s: float = param(0.2, lo=0.0, hi=10.0, lo_open=True, doc="cruise speed")
        loop: bool = param(True, doc="return to the start and go round again")

        def validate(self) -> None:
            if not self.waypoints_m:
                raise Invalid("waypoints_m", 'expected at least one waypoint for drift kind '
                              '"path"')

    holds_attitude = True
    #: A path to run when none is given (the defaults have none): a 2 m square.
    example = {"waypoints_m": [[5.0, 1.0, 2.0], [7.0, 1.0, 2.0], [7.0, -1.0, 2.0]]}

    def __init__(self, config: Config, context: DriftContext) -> None:
        super().__init__(config, context)
        self._points = np.vstack([self.start, np.asarray(config.waypoints_m, dtype=float)])
        self._path = PolylinePath(self._points, config.loop)

    def _drive(self, k: int, t: float) -> None:
        p_ref, v_ref = self._path.at(self.config.speed_m_s, t)
        self._track(p_ref, v_ref, (0.0, 0.0, 0.0))

    def ideal_terms(self) -> tuple[tuple[float, ...], np.ndarray] | None:
        """What :meth:`apply` computes with when the pilot is :class:`IdealPilot` (it then
        only tracks :meth:`PolylinePath.at`): the terms (speed (m/s), loop (1.0 or 0.0),
        the path's length (m), mass (kg), stiffness (N/m), damping (N s/m), thrust limit
        (N)), all floats, and the polyline (n, 8): per segment its start point (m), unit
        direction, and the distances along the path where it starts and ends (m), for a
        compiled copy of the same operations (``sim/tick_native.py``); None for another
        pilot, a path of no length, or a key that is not a float (the Python arithmetic
        then)."""
        c, path = self.config, self._path
        terms = (c.speed_m_s, float(path.loop), path.total, self.mass, c.stiffness_n_m,
                 c.damping_n_s_m, c.max_thrust_n)
        if (type(self.pilot) is not IdealPilot or any(type(v) is not float for v in terms)
                or not path.total > 0.0):
            return None
        n = len(path._ends)
        polyline = np.empty((n, 8))
        polyline[:, :3] = path.points[:n]
        polyline[:, 3:6] = path._directions
        polyline[:, 6] = path._starts
        polyline[:, 7] = path._ends
        return terms, polyline


def make_drift(config: Any, context: DriftContext) -> Drift:
    """The drift of kind ``config`` (a registered kind's Config)."""
    return DRIFTS.of(config)(config, context)
