"""Vehicles: the hull a robot rides on, how the water moves it and how it holds station.

A family of kinds, :data:`VEHICLES` (``transmitter.vehicle``, and ``receiver.vehicle`` for a
floating receiver); each is a :class:`Vehicle` subclass with its own ``Config``.

- "default": the hulls of ``models/transmitter`` and ``models/receiver`` as they always were
  (MuJoCo's ellipsoid fluid model, the drift's ideal tracking force per axis, the floating
  receiver's soft weld), with the same numbers bit for bit.
- "bluerov2_heavy": the BlueROV2 Heavy of von Benzon et al. (J. Mar. Sci. Eng. 10(12):1898,
  2022, Table A1) in Fossen's model (added mass and its Coriolis terms, linear and quadratic
  damping, gravity and buoyancy, all relative to the moving water), applied on every physics
  step by the compiled callback ``fossen.c`` (``native.py``), with its eight thrusters
  (allocated and saturated per thruster, :class:`Allocation`) and a PID station-keeping loop
  at the control period. docs/vehicles.md.

A kind provides (what the drift kinds and the world ask of it, never its name):

- ``own_hydrodynamics``: whether it replaces MuJoCo's fluid model by ``fossen.c``;
- ``edit_spec(config, spec, hull)``: its MjSpec edits of a hull (:class:`HullSpec`);
- ``after_compile(config, model, hull)``: what MjSpec cannot say (per-dof armature);
- ``pilot(config, model, hull)``: the :class:`Pilot` that turns a drift's wishes (follow this
  reference, hold this attitude) into the hull's wrench.

To add a vehicle: a module with a :class:`Vehicle` subclass and ``@VEHICLES.register``.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from uwoc_mj.config import Registry, param
from uwoc_mj.motion import native

VEHICLES = Registry("vehicle", doc="the hull a robot rides on (docs/vehicles.md)")
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class FossenParameters:
    """A vehicle's rigid body and hydrodynamic derivatives, body frame x forward, y left,
    z up, about the centre of gravity (diagonal matrices, as published)."""

    mass_kg: float
    inertia_kg_m2: Vec3
    added_mass_kg: Vec3  # surge, sway, heave
    added_inertia_kg_m2: Vec3  # roll, pitch, yaw
    linear_damping: tuple[float, ...]  # N s/m (3), N m s/rad (3)
    quadratic_damping: tuple[float, ...]  # N s^2/m^2 (3), N m s^2/rad^2 (3)
    buoyancy_centre_m: Vec3  # from the centre of gravity
    volume_m3: float
    #: The thrusters: (position from the centre of gravity (m), unit direction of the force of
    #: a positive command), body frame.
    thrusters: tuple[tuple[Vec3, Vec3], ...]
    #: Each thruster's largest force either way (N).
    thruster_max_n: float

    @property
    def translational_armature(self) -> float:
        """The isotropic part of the added mass that sits in MuJoCo's mass matrix (free joint:
        world-frame translational dofs); fossen.c applies the rest with the previous step's
        acceleration. The midpoint makes that rest smallest: at most (max - min) / 2 against
        m + a_iso, here 6.16 kg of 26.0 (the lag then decays by 0.24 a step)."""
        a = self.added_mass_kg
        return 0.5 * (min(a) + max(a))

    def user_data(self, slot: int) -> list[float]:
        """body_user for fossen.c (layout in native.py)."""
        values = [native.HULL_TAG, float(slot), self.translational_armature,
                  *self.added_mass_kg, *self.added_inertia_kg_m2, *self.linear_damping,
                  *self.quadratic_damping, *self.buoyancy_centre_m, self.volume_m3]
        assert len(values) == native.HULL_USER
        return values


#: von Benzon, Sørensen, Uth, Jouffroy, Liniger, Pedersen, "An Open-Source Benchmark Simulator:
#: Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12):1898 (2022), Table A1
#: (Fossen's NED body frame: z down, so the centre of buoyancy at z_b = -0.01 m is 1 cm above
#: the centre of gravity; in this frame, z up, it is +0.01). The thrusters: the same paper's
#: thrust configuration of the Heavy (four horizontal at 45 deg, 156 mm ahead or behind the CG,
#: 111 mm to the side and 85 mm below it; four vertical, 120 mm ahead or behind and 218 mm to
#: the side), turned from Fossen's NED body frame into this one (y and z negated); a vertical
#: thruster's height does not enter its moment. models/bluerov2_heavy/README.md.
_H = math.sqrt(0.5)
BLUEROV2_HEAVY_THRUSTERS = (
    ((0.156, -0.111, -0.085), (_H, _H, 0.0)),  # 1 front right
    ((0.156, 0.111, -0.085), (_H, -_H, 0.0)),  # 2 front left
    ((-0.156, -0.111, -0.085), (-_H, _H, 0.0)),  # 3 rear right
    ((-0.156, 0.111, -0.085), (-_H, -_H, 0.0)),  # 4 rear left
    ((0.120, -0.218, 0.0), (0.0, 0.0, 1.0)),  # 5 front right
    ((0.120, 0.218, 0.0), (0.0, 0.0, -1.0)),  # 6 front left
    ((-0.120, -0.218, 0.0), (0.0, 0.0, -1.0)),  # 7 rear right
    ((-0.120, 0.218, 0.0), (0.0, 0.0, 1.0)),  # 8 rear left
)
BLUEROV2_HEAVY = FossenParameters(
    mass_kg=13.5,
    inertia_kg_m2=(0.26, 0.23, 0.37),
    added_mass_kg=(6.36, 7.12, 18.68),
    added_inertia_kg_m2=(0.189, 0.135, 0.222),
    linear_damping=(13.7, 0.0, 33.0, 0.0, 0.8, 0.0),
    quadratic_damping=(141.0, 217.0, 190.0, 1.19, 0.47, 1.5),
    buoyancy_centre_m=(0.0, 0.0, 0.01),
    volume_m3=0.0134,
    thrusters=BLUEROV2_HEAVY_THRUSTERS,
    thruster_max_n=30.6,
)


class Allocation:
    """A body-frame wrench shared among the thrusters, each within its limit.

    T (6 x n) is the thrust configuration matrix (Fossen 2011, sec. 11.2): column i is thruster
    i's unit force d_i and its moment r_i x d_i about the centre of gravity, so a vector of
    thruster forces f gives the wrench T f. A wanted wrench w is allocated by the pseudo-inverse,
    f = T^+ w (the least-squares thrust that gives it exactly, T T^+ = I for a thrust layout of
    full rank); if some |f_i| exceeds the limit f_max, the whole vector is scaled down by
    f_max / max |f_i|, so the wrench keeps its direction and only shrinks (direction-preserving
    saturation; a clipped f_i alone would turn the wrench, a surge demand would turn into a
    yaw). The wrench that acts is T f. The per-axis figures of :attr:`axis_limits` are then
    where each axis alone saturates; a demand along two axes at once gets less than their
    box's corner (BlueROV2 Heavy: 86.5 N in surge or in sway alone, 61.2 N on the diagonal).
    Plain floats: this runs every control period."""

    def __init__(self, parameters: FossenParameters) -> None:
        columns = [list(d) + np.cross(r, d).tolist() for r, d in parameters.thrusters]
        self.matrix = np.array(columns, dtype=float).T
        if np.linalg.matrix_rank(self.matrix) < 6:
            raise ValueError("the thrusters cannot make every body-frame wrench")
        self.inverse = np.linalg.pinv(self.matrix)
        self.max_n = float(parameters.thruster_max_n)
        #: Each axis's largest wrench alone (N, N m): f_max / max_i |T^+_ij|.
        self.axis_limits = tuple(self.max_n / float(np.max(np.abs(self.inverse[:, j])))
                                 for j in range(6))
        self._t = self.matrix.tolist()
        self._inv = self.inverse.tolist()
        self.forces = [0.0] * len(columns)

    def apply(self, wrench) -> list[float]:
        """The wrench that acts (6) when ``wrench`` is asked for; :attr:`forces` holds each
        thruster's force (N)."""
        # Each sum is sum() over the products in order (map: no Python frame per term).
        mul = operator.mul
        forces = [sum(map(mul, row, wrench)) for row in self._inv]
        largest = max(map(abs, forces))
        if largest > self.max_n:
            scale = self.max_n / largest
            forces = [f * scale for f in forces]
        self.forces = forces
        return [sum(map(mul, row, forces)) for row in self._t]

    def apply_python(self, wrench) -> list[float]:
        """The reference of :meth:`apply` (its sums as generators, the same numbers)."""
        forces = [sum(row[j] * wrench[j] for j in range(6)) for row in self._inv]
        largest = max(abs(f) for f in forces)
        if largest > self.max_n:
            scale = self.max_n / largest
            forces = [f * scale for f in forces]
        return [sum(a * f for a, f in zip(row, forces, strict=True)) for row in self._t]


@dataclass(frozen=True)
class HullSpec:
    """Which body of scene.xml a vehicle rides as, and what of it belongs to the old hull."""

    body: str  # the free body (tx_hull, rx_base)
    joint: str  # its free joint
    #: Geoms of the old hull that the vehicle replaces (deleted).
    replaced_geoms: tuple[str, ...]
    #: Geoms, sites and lights that stay but move by this much (the LED to the vehicle's bow).
    moved: tuple[str, ...] = ()
    move_m: Vec3 = (0.0, 0.0, 0.0)
    #: Where the vehicle's centre of gravity sits in the hull's frame as the file has it; the
    #: hull's origin (and its free joint) moves there, everything else stays where it was.
    centre_m: Vec3 = (0.0, 0.0, 0.0)
    #: Index of this hull's block of d.userdata (native.SLOT numbers each).
    slot: int = 0


#: The transmitter and the floating receiver as vehicles: the LED moves to the BlueROV2's bow
#: (its frame ends 0.2285 m ahead of the centre); the receiver's gimbal sits on top of it.
TX_HULL = HullSpec(
    body="tx_hull", joint="tx_free",
    replaced_geoms=("tx_shell", "tx_tail_cap", "tx_band", "tx_fin_top", "tx_fin_bottom",
                    "tx_fin_left", "tx_fin_right"),
    moved=("tx_led_lens", "tx_led_bezel", "tx_led", "tx_led_light"), move_m=(0.07, 0.0, 0.0),
    slot=0)
RX_HULL = HullSpec(
    body="rx_base", joint="rx_free",
    replaced_geoms=("rx_base_hull", "rx_base_stripe"),
    centre_m=(-0.19, 0.0, -0.42), slot=native.SLOT)


class HullViews:
    """A free hull's state as views into one ``MjData``: what a pilot reads of it.

    A subclass sets ``_q`` and ``_v`` (the free joint's ``qpos`` and ``qvel`` addresses) and
    calls :meth:`_views` with the run's ``MjData`` before a pilot reads the properties; they
    are views, so they stay current as the physics steps."""

    _q: int
    _v: int
    _views_of: mujoco.MjData | None = None  # the MjData whose views are current

    def _views(self, data: mujoco.MjData) -> None:
        q, v = self._q, self._v
        self._pos, self._vel = data.qpos[q: q + 3], data.qvel[v: v + 3]
        self._quat, self._omega = data.qpos[q + 3: q + 7], data.qvel[v + 3: v + 6]
        self._views_of = data

    @property
    def position_m(self) -> np.ndarray:
        """The hull origin's position (m, world frame)."""
        return self._pos

    @property
    def velocity_m_s(self) -> np.ndarray:
        """The hull origin's velocity (m/s, world frame)."""
        return self._vel

    @property
    def attitude_quat(self) -> np.ndarray:
        """The hull's attitude, the unit quaternion (w, x, y, z) from its frame to the world's."""
        return self._quat

    @property
    def angular_velocity_rad_s(self) -> np.ndarray:
        """The hull's angular velocity (rad/s, its own frame, as MuJoCo's free joint has it)."""
        return self._omega


class Pilot:
    """Turns a drift's wishes into a hull's wrench, once per control period.

    The drift calls, in this order each period: :meth:`track` (a position reference, if it
    follows one), :meth:`hold_attitude` (if it holds the start attitude), then :meth:`finish`
    (write what was decided into MuJoCo). ``drift`` is the :class:`~uwoc_mj.motion.drift.Drift`
    (or :class:`Station`) whose :class:`HullViews` and ``wrench`` (world frame,
    ``xfrc_applied``) are current."""

    #: Whether the loop must tick this hull even when its drift does nothing.
    needs_ticks = False

    def begin(self, data: mujoco.MjData, water: tuple) -> None:
        """Before the first step of a run: the water at t = 0 (``Drift.hull_water``), no
        thrust."""

    def track(self, drift, p_ref, v_ref, a_ref) -> None:
        """Follow the reference position, velocity and acceleration (world frame)."""

    def hold_attitude(self, drift) -> None:
        """Hold the drift's start attitude."""

    def finish(self, drift, k: int, t: float, data: mujoco.MjData) -> None:
        """Write this period's decisions into MuJoCo (after the drift set ``xfrc_applied``)."""


class IdealPilot(Pilot):
    """The default hull's station keeping: feed-forward M a_ref plus a spring-damper about the
    reference, limited per world axis. Its attitude hold is no torque of the pilot's: the
    model's own actuators apply the spring-damper every physics step (``motion/hull.py``)."""

    def track(self, drift, p_ref, v_ref, a_ref) -> None:
        # As floats, read once (the same IEEE operations as on numpy's scalars, cheaper):
        # this runs every control period.
        pos, vel = drift.position_m.tolist(), drift.velocity_m_s.tolist()
        mass, config = drift.mass, drift.config
        k, c, limit = config.stiffness_n_m, config.damping_n_s_m, config.max_thrust_n
        p_ref, v_ref = _floats(p_ref), _floats(v_ref)
        wrench = drift.wrench
        low = -limit
        for i in range(3):  # min(limit, max(-limit, f)) as conditionals (the same result)
            f = mass * a_ref[i] + k * (p_ref[i] - pos[i]) + c * (v_ref[i] - vel[i])
            f = f if f > low else low
            wrench[i] = f if f < limit else limit


def _floats(v):
    """A reference vector as Python floats (a tuple of floats, or an array's values)."""
    return v.tolist() if isinstance(v, np.ndarray) else v



class Vehicle:
    """A kind of hull. Subclasses set ``Config`` and override what differs.

    The family's interface (:data:`VEHICLES` checks it when a kind registers): a kind's
    class has every member below (class attributes and class methods: a vehicle is never
    instantiated)."""

    #: The kind's keys (a frozen dataclass of ``param`` fields).
    Config: ClassVar[type]
    #: Whether fossen.c (not MuJoCo's fluid model) moves it through the water.
    own_hydrodynamics = False
    #: Whether, as a floating receiver, it holds station with its own thrusters (else the
    #: world holds it with a soft weld).
    keeps_station = False
    #: Whether a drift's attitude hold (``AttitudeHold``'s keys) is the model's per-step
    #: spring-damper (``motion/hull.py``); else its pilot holds the attitude itself.
    holds_attitude_in_model = True
    #: Whether a drift's tracking force (``Tracking``'s keys: its stiffness, damping and
    #: thrust limit) moves the hull onto the drift's reference (:class:`IdealPilot`); else its
    #: pilot follows the reference with a loop of its own and those keys are not read.
    tracks_with_force = True

    @classmethod
    def buoyancy_n(cls, config, model: mujoco.MjModel, hull: HullSpec) -> float:
        """The hull's buoyancy when submerged (N, up): for the shipped hulls the weight that
        ``gravcomp`` cancels, body by body, in the hull's subtree."""
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hull.body)
        total = 0.0
        for b in range(model.nbody):
            parent = b
            while parent > root:
                parent = int(model.body_parentid[parent])
            if parent == root:
                total += float(model.body_gravcomp[b] * model.body_mass[b])
        return total * -float(model.opt.gravity[2])

    @classmethod
    def edit_spec(cls, config, spec: mujoco.MjSpec, hull: HullSpec) -> None:
        """Edit scene.xml's hull into this vehicle (nothing for the default)."""

    @classmethod
    def after_compile(cls, config, model: mujoco.MjModel, hull: HullSpec) -> None:
        """Model values MjSpec cannot set (nothing for the default)."""

    @classmethod
    def pilot(cls, config, model: mujoco.MjModel, hull: HullSpec) -> Pilot:
        """The pilot that turns a drift's wishes into this hull's wrench."""
        return IdealPilot()

    @classmethod
    def unstable_keys(cls, config, period_s: float) -> list[tuple[str, str]]:
        """Keys of ``config`` whose values make its pilot's loop, sampled at the control
        period ``period_s``, unstable: (key, what is expected). None for the default hull
        (its hold is the model's, every physics step: ``motion/hull.py``)."""
        return []


VEHICLES.contract = Vehicle


@VEHICLES.register("default")
class DefaultVehicle(Vehicle):
    """The shipped hulls as they are: MuJoCo's fluid model, ideal per-axis tracking force."""

    @dataclass(frozen=True)
    class Config:
        pass


@dataclass(frozen=True)
class StationKeepingConfig:
    """The PID loop of a vehicle with thrusters: a triple pole at the bandwidth, per axis."""

    position_bandwidth_rad_s: float = param(
        1.0, lo=0.01, hi=3.0, lo_open=True,
        doc="station keeping and path following: the position loop's triple pole (a PID "
        "per body axis at the control period)")
    attitude_bandwidth_rad_s: float = param(
        2.0, lo=0.01, hi=5.0, lo_open=True,
        doc="the attitude hold's triple pole (PID)")


@VEHICLES.register("bluerov2_heavy")
class BlueROV2Heavy(Vehicle):
    """BlueROV2 Heavy (von Benzon et al. 2022): Fossen's model per step, eight thrusters."""

    @dataclass(frozen=True)
    class Config(StationKeepingConfig):
        pass

    own_hydrodynamics = True
    keeps_station = True
    holds_attitude_in_model = False
    tracks_with_force = False
    parameters = BLUEROV2_HEAVY
    model_file = "bluerov2_heavy/bluerov2_heavy.xml"

    @classmethod
    def edit_spec(cls, config, spec: mujoco.MjSpec, hull: HullSpec) -> None:
        from uwoc_mj.resources import models_dir

        body = spec.body(hull.body)
        for name in hull.replaced_geoms:
            spec.delete(spec.geom(name))
        _move_origin(body, np.asarray(hull.centre_m, dtype=float))
        shift = np.asarray(hull.move_m, dtype=float)
        for name in hull.moved:
            element = (spec.geom(name) or spec.site(name) or spec.light(name))
            element.pos = np.asarray(element.pos) + shift
        # The hull body itself keeps no mass (the vehicle's body, welded at its origin, has it)
        # and no fluid interaction: MuJoCo's fluid model skips massless bodies.
        for geom in body.geoms:
            geom.mass, geom.density = 0.0, 0.0
            geom.fluid_ellipsoid = 0.0
        body.gravcomp = 0.0
        vehicle = mujoco.MjSpec.from_file(str(models_dir() / cls.model_file))
        frame = body.add_frame()
        frame.attach_body(vehicle.body("bluerov2_heavy"), f"{hull.body}_", "")
        spec.nuser_body = max(spec.nuser_body, native.HULL_USER)
        spec.nuserdata = max(spec.nuserdata, hull.slot + native.SLOT)
        body.userdata = cls.parameters.user_data(hull.slot)

    @classmethod
    def after_compile(cls, config, model: mujoco.MjModel, hull: HullSpec) -> None:
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, hull.joint)
        dof = int(model.jnt_dofadr[joint])
        p = cls.parameters
        model.dof_armature[dof: dof + 3] = p.translational_armature
        model.dof_armature[dof + 3: dof + 6] = p.added_inertia_kg_m2

    @classmethod
    def pilot(cls, config, model: mujoco.MjModel, hull: HullSpec) -> Pilot:
        return ThrusterPilot(config, cls.parameters, model, hull)

    @classmethod
    def unstable_keys(cls, config, period_s: float) -> list[tuple[str, str]]:
        limit = sampled_pid_limit() / period_s
        return [(key, f"below {limit:.4g} rad/s at controller.period_s = {period_s:g} s (the "
                 f"PID, sampled at the control period, is stable for bandwidth x period < "
                 f"{sampled_pid_limit():.4f}), got {getattr(config, key):g}; or a shorter "
                 "controller.period_s")
                for key in ("position_bandwidth_rad_s", "attitude_bandwidth_rad_s")
                if sampled_pid_radius(getattr(config, key) * period_s) >= 1.0]

    @classmethod
    def buoyancy_n(cls, config, model: mujoco.MjModel, hull: HullSpec) -> float:
        """fossen.c's rho V g, and whatever the hull carries that ``gravcomp`` floats."""
        return (super().buoyancy_n(config, model, hull) + float(model.opt.density)
                * cls.parameters.volume_m3 * -float(model.opt.gravity[2]))


def _move_origin(body, centre: np.ndarray) -> None:
    """Move ``body``'s origin to ``centre`` (in its frame) without moving anything in it."""
    if not centre.any():
        return
    body.pos = np.asarray(body.pos) + centre
    for group in (body.geoms, body.sites, body.bodies, body.cameras, body.lights,
                  body.frames):
        for element in group:
            element.pos = np.asarray(element.pos) - centre


def sampled_pid_radius(bandwidth_period: float) -> float:
    """The spectral radius of one axis of :class:`ThrusterPilot`'s loop: the PID of poles
    (s + w)^3 on the axis's inertia alone (the vehicle's damping left out: it only helps),
    its command held over the period T, the integral summed before use; ``bandwidth_period``
    is w T. State (error, rate, integral) per period, in units of T."""
    w = bandwidth_period
    kp, kd, ki = 3.0 * w * w, 3.0 * w, w ** 3
    # x' = x + v + u/2, v' = v + u, with u = -kp x - kd v + ki (s - x), s' = s - x.
    gain = np.array([-kp - ki, -kd, ki])
    step = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 1.0]])
    step[:2] += np.outer([0.5, 1.0], gain)
    return float(np.max(np.abs(np.linalg.eigvals(step))))


def sampled_pid_limit() -> float:
    """The largest w T at which :func:`sampled_pid_radius` is below 1 (bisection: 2/3)."""
    lo, hi = 0.0, 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sampled_pid_radius(mid) < 1.0 else (lo, mid)
    return lo


class ThrusterPilot(Pilot):
    """Station keeping with thrusters: a PID per body axis with its three poles at the
    bandwidth (s + w)^3 on the axis's rigid-body-plus-added inertia, the reference's
    acceleration and the vehicle's own damping at the reference velocity (over ground: the
    current is the integral's to find) fed forward and the known net buoyancy trimmed out,
    shared among the eight thrusters and saturated per thruster (:class:`Allocation`; each
    axis's integral clamped so that it alone never asks for more than that axis can have),
    and written to the hull's slot for fossen.c, which turns it with the hull every step.
    Scalar arithmetic: this runs every control period."""

    needs_ticks = True

    def __init__(self, config, parameters: FossenParameters, model: mujoco.MjModel,
                 hull: HullSpec) -> None:
        p = parameters
        self.allocation = Allocation(p)
        #: Each body axis's largest wrench alone (the allocation's), bounding its integral.
        self.limits = self.allocation.axis_limits
        # Inertia per axis the loop is designed for: rigid body plus added.
        self.inertia = tuple([p.mass_kg + a for a in p.added_mass_kg]
                             + [i + a for i, a in zip(p.inertia_kg_m2, p.added_inertia_kg_m2,
                                                      strict=True)])
        w, wa = config.position_bandwidth_rad_s, config.attitude_bandwidth_rad_s
        self.gains = tuple((3 * b * b, 3 * b, b ** 3) for b in (w, w, w, wa, wa, wa))
        #: Bound of each axis's integral: ki I_int <= the axis's limit.
        self.integral_bound = tuple(limit / (inertia * ki) for limit, inertia, (_, _, ki)
                                    in zip(self.limits, self.inertia, self.gains, strict=True))
        gravity = -float(model.opt.gravity[2])
        #: World-frame net buoyancy (N) the pilot trims out: rho V g - m g.
        self.net_buoyancy = (float(model.opt.density) * p.volume_m3 - p.mass_kg) * gravity
        #: The vehicle's own damping, fed forward at the reference velocity (body frame).
        self.linear_damping = tuple(p.linear_damping[:3])
        self.quadratic_damping = tuple(p.quadratic_damping[:3])
        self.base = hull.slot
        self.integral = [0.0] * 6
        self.body_wrench = [0.0] * 6
        self._rot = np.zeros(9)
        self._error = np.zeros(3)
        self._tracking = self._holding = False
        self.period_s = 0.0
        self._userdata_of: mujoco.MjData | None = None
        self._userdata_view = np.zeros(0)
        #: The period in one call, ``compiled(integral, rot, error, quat, start_quat, pos,
        #: vel, omega, userdata, offset, p_ref, v_ref, a_ref, holding) -> forces``: the loop
        #: sets it when it is built (``sim/tick_native.py``, ``thrust_stage``; the same
        #: numbers); None: the methods below compute it.
        self.compiled = None
        #: ``hold(array, writable)`` of the compiled module (``sim/tick_native.py`` sets it
        #: with ``compiled``): the call's arrays then go as buffers held once (:meth:`_held`).
        self.hold = None
        self._held_for: tuple = ()
        self._held_arrays: tuple = ()
        self._refs = (None, None, None)

    def block(self) -> np.ndarray:
        """The period's constants for the compiled call (float64): the period, the net
        buoyancy, the thrusters' limit and count, each axis's (kp, kd, ki), integral bound,
        inertia, the linear and quadratic damping (3 each), then T^+ (n x 6) and T (6 x n)
        row by row."""
        a = self.allocation
        return np.array([self.period_s, self.net_buoyancy, a.max_n, len(a.forces),
                         *[g for gains in self.gains for g in gains], *self.integral_bound,
                         *self.inertia, *self.linear_damping, *self.quadratic_damping,
                         *a.inverse.ravel().tolist(), *a.matrix.ravel().tolist()], dtype=float)

    def reset(self) -> None:
        self.integral[:] = [0.0] * 6  # in place: the compiled whole period holds this list
        self.body_wrench = [0.0] * 6
        self._tracking = self._holding = False

    def begin(self, data: mujoco.MjData, water: tuple) -> None:
        self.reset()
        data.userdata[self.base: self.base + native.SLOT] = 0.0
        self.write_water(data, 0.0, water)

    def _userdata(self, data: mujoco.MjData) -> np.ndarray:
        """``data.userdata``, a view resolved once per MjData (a binding lookup each time)."""
        if data is not self._userdata_of:
            self._userdata_view, self._userdata_of = data.userdata, data
        return self._userdata_view

    def write_water(self, data: mujoco.MjData, t: float, water: tuple) -> None:
        slot, b = self._userdata(data), self.base
        v, a, waves = water
        slot[b + native.SLOT_T0] = t
        slot[b + native.SLOT_WATER_V: b + native.SLOT_WATER_V + 3] = v
        slot[b + native.SLOT_WATER_A: b + native.SLOT_WATER_A + 3] = a
        if waves is not None:
            slot[b + native.SLOT_WAVES: b + native.SLOT_WAVES + 6] = waves

    def _pid(self, i: int, error: float, rate_error: float, feed_forward: float) -> float:
        """Body axis i's PID force (N) or torque (N m): the integral stepped and clamped,
        then the inertia times the feed-forward plus the three terms. :meth:`track` and
        :meth:`hold_attitude` do these operations written out (no frame per axis)."""
        kp, kd, ki = self.gains[i]
        bound = self.integral_bound[i]
        integral = self.integral[i] + error * self.period_s
        # min(bound, max(-bound, integral)) as conditionals (the same result)
        integral = integral if integral > -bound else -bound
        integral = integral if integral < bound else bound
        self.integral[i] = integral
        return self.inertia[i] * (feed_forward + kp * error + kd * rate_error + ki * integral)

    def track(self, drift, p_ref, v_ref, a_ref) -> None:
        if self.compiled is not None:  # finish computes it
            self._refs = (p_ref, v_ref, a_ref)
            self._tracking = True
            return
        mujoco.mju_quat2Mat(self._rot, drift.attitude_quat)
        # As floats (the same IEEE operations as on numpy's scalars, several times cheaper).
        r, pos, vel = self._rot.tolist(), drift.position_m.tolist(), drift.velocity_m_s.tolist()
        e = (p_ref[0] - pos[0], p_ref[1] - pos[1], p_ref[2] - pos[2])
        de = (v_ref[0] - vel[0], v_ref[1] - vel[1], v_ref[2] - vel[2])
        wrench, integrals, period = self.body_wrench, self.integral, self.period_s
        gains, bounds, inertia = self.gains, self.integral_bound, self.inertia
        linear, quadratic = self.linear_damping, self.quadratic_damping
        for i in range(3):  # body axis i: column i of R (R^T x); _pid written out
            r0, r1, r2 = r[i], r[3 + i], r[6 + i]
            v_i = r0 * v_ref[0] + r1 * v_ref[1] + r2 * v_ref[2]
            error = r0 * e[0] + r1 * e[1] + r2 * e[2]
            kp, kd, ki = gains[i]
            bound = bounds[i]
            integral = integrals[i] + error * period
            integral = integral if integral > -bound else -bound
            integral = integral if integral < bound else bound
            integrals[i] = integral
            wrench[i] = (inertia[i] * (r0 * a_ref[0] + r1 * a_ref[1] + r2 * a_ref[2]
                                       + kp * error + kd * (r0 * de[0] + r1 * de[1] + r2 * de[2])
                                       + ki * integral)
                         + (linear[i] + quadratic[i] * abs(v_i)) * v_i)
        self._tracking = True

    def hold_attitude(self, drift) -> None:
        if self.compiled is not None:  # finish computes it
            self._holding = True
            return
        mujoco.mju_subQuat(self._error, drift.start_quat, drift.attitude_quat)  # body frame
        error, omega = self._error.tolist(), drift.angular_velocity_rad_s.tolist()
        wrench, integrals, period = self.body_wrench, self.integral, self.period_s
        gains, bounds, inertia = self.gains, self.integral_bound, self.inertia
        for i in range(3):  # _pid(3 + i, error[i], -omega[i], 0.0) written out
            kp, kd, ki = gains[3 + i]
            bound = bounds[3 + i]
            e_i = error[i]
            integral = integrals[3 + i] + e_i * period
            integral = integral if integral > -bound else -bound
            integral = integral if integral < bound else bound
            integrals[3 + i] = integral
            wrench[3 + i] = inertia[3 + i] * (0.0 + kp * e_i + kd * -omega[i] + ki * integral)
        self._holding = True

    def finish(self, drift, k: int, t: float, data: mujoco.MjData) -> None:
        if self.compiled is not None:  # track, hold_attitude and this in one call
            self.allocation.forces = self.compiled(
                self.integral, *self._held(drift, data), self.base + native.SLOT_THRUST,
                *(self._refs if self._tracking else (None, None, None)), self._holding)
            self.write_water(data, t, drift.hull_water(t))
            self._tracking = self._holding = False
            return
        wrench = self.body_wrench
        if self._tracking or self._holding:  # a free vehicle (thrusters off) trims nothing
            if not self._tracking:
                mujoco.mju_quat2Mat(self._rot, drift.attitude_quat)
            r = self._rot
            for i in range(3):  # R^T (0, 0, B - W), trimmed out
                wrench[i] -= r[6 + i] * self.net_buoyancy
        slot, base = self._userdata(data), self.base + native.SLOT_THRUST
        slot[base: base + 6] = self.allocation.apply(wrench)
        for i in range(6):
            wrench[i] = 0.0
        self.write_water(data, t, drift.hull_water(t))
        self._tracking = self._holding = False

    def _held(self, drift, data: mujoco.MjData) -> tuple:
        """The compiled period's arrays (the rotation and attitude error it writes, the hull's
        attitude, start attitude, position, velocity and angular velocity, ``userdata``): held
        once per drift, MjData and pair of the pilot's own arrays (:attr:`hold`), or the
        arrays themselves without it."""
        held = self._held_for
        if (held and held[0] is drift and held[1] is data and held[2] is self._rot
                and held[3] is self._error):
            return self._held_arrays
        arrays = ((self._rot, True), (self._error, True), (drift.attitude_quat, False),
                  (drift.start_quat, False), (drift.position_m, False),
                  (drift.velocity_m_s, False), (drift.angular_velocity_rad_s, False),
                  (self._userdata(data), True))
        hold = self.hold
        self._held_arrays = tuple(a if hold is None else hold(a, w) for a, w in arrays)
        self._held_for = (drift, data, self._rot, self._error)
        return self._held_arrays


def make_pilot(config, model: mujoco.MjModel, hull: HullSpec, period_s: float) -> Pilot:
    """The pilot of a hull of kind ``config`` (a registered vehicle's Config)."""
    pilot = VEHICLES.of(config).pilot(config, model, hull)
    pilot.period_s = period_s
    return pilot


class Station(HullViews):
    """A hull that holds its start pose with its own thrusters (the floating receiver on a
    vehicle that keeps station): each period its pilot tracks the start position at rest and
    holds the start attitude, in the water that ``hull_water`` describes (the drift's)."""

    def __init__(self, pilot: Pilot, qpos: int, dof: int, start_qpos: np.ndarray,
                 hull_water) -> None:
        self.pilot, self._q, self._v = pilot, qpos, dof
        self.start = np.array(start_qpos[qpos: qpos + 3])
        self.start_quat = np.array(start_qpos[qpos + 3: qpos + 7])
        self.hull_water = hull_water
        self._zero = (0.0, 0.0, 0.0)

    def begin(self, data: mujoco.MjData) -> None:
        self._views(data)
        self.pilot.begin(data, self.hull_water(0.0))

    def apply(self, k: int, t: float, data: mujoco.MjData) -> None:
        if data is not self._views_of:
            self._views(data)
        self.pilot.track(self, self.start, self._zero, self._zero)
        self.pilot.hold_attitude(self)
        self.pilot.finish(self, k, t, data)
