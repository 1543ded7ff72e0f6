"""The MuJoCo world of a scenario: models/scene.xml edited by MjSpec, names resolved once.

World frame: z up, the seabed at z = 0. The transmitter's hull starts at
``transmitter.position_m`` with its LED aimed at the receiver's photodiode (yawed by
``aim_offset_deg``); the receiver's gimbal starts pointed at the LED, then turned by
``initial_pan_deg``. With ``link.length_m`` the hull is moved along the line from
``receiver.position_m`` through ``transmitter.position_m`` until the LED and the photodiode
(the optical sites, whose distance the trace's ``d_m`` is) are that far apart in the start
pose; :attr:`World.scenario` is then the scenario with that position.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from dataclasses import dataclass

import mujoco
import numpy as np

from uwoc_mj.errors import UserInputError
from uwoc_mj.motion import hull as hull_physics
from uwoc_mj.motion.drift import DRIFTS
from uwoc_mj.motion.vehicles import RX_HULL, TX_HULL, VEHICLES
from uwoc_mj.resources import scene_path
from uwoc_mj.scenario import Receiver, Scenario, Transmitter, dumps, tilt_beyond_stop
from uwoc_mj.sim import transceiver
from uwoc_mj.sim.gimbal import set_velocity_loop, start_velocity_loop
from uwoc_mj.sim.occluders import PARKED_Z_M, fixed, obstacle_position
from uwoc_mj.tracking.control import CONTROLLERS
from uwoc_mj.tracking.trackers import TRACKERS


@dataclass(frozen=True)
class Ids:
    """Ids and addresses of everything the code touches, resolved from names at load."""

    tx_body: int
    tx_qpos: int  # free joint: 3 position + 4 quaternion
    tx_dof: int  # free joint: 3 linear (world frame) + 3 angular
    tx_led_site: int
    tx_led_lens_geom: int
    rx_base_body: int
    rx_scan_body: int
    rx_photodiode_site: int
    rx_boresight_site: int
    rx_pan_joint: int
    pan_qpos: int
    pan_dof: int
    tilt_qpos: int
    tilt_dof: int
    scan_pan_qpos: int
    scan_tilt_qpos: int
    act_pan: int
    act_tilt: int
    act_scan_pan: int
    act_scan_tilt: int
    #: Pan's and tilt's velocity loop: (velocity actuator, intvelocity actuator, joint).
    velocity_loop: tuple[tuple[int, int, int], tuple[int, int, int]]
    obstacle_geoms: tuple[int, ...]
    rx_qpos: int  # floating receiver's free joint, or -1 when fixed
    rx_dof: int
    #: The receiver's gimbal (its pan link, whose origin receiver.position_m places; a
    #: vehicle's hull moves rx_base's origin to its own centre, not the gimbal).
    rx_gimbal_body: int

    @classmethod
    def resolve(cls, m: mujoco.MjModel, n_obstacles: int) -> Ids:
        def obj(kind: mujoco.mjtObj, name: str) -> int:
            index = mujoco.mj_name2id(m, kind, name)
            if index < 0:
                raise ValueError(f"model has no {kind.name[6:].lower()} named {name!r}")
            return index

        body, site, joint, act, geom = (mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE,
                                        mujoco.mjtObj.mjOBJ_JOINT,
                                        mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_GEOM)
        j = {name: obj(joint, name) for name in
             ("tx_free", "rx_pan", "rx_tilt", "rx_scan_pan", "rx_scan_tilt")}
        rx_free = mujoco.mj_name2id(m, joint, "rx_free")
        return cls(
            tx_body=obj(body, "tx_hull"),
            tx_qpos=int(m.jnt_qposadr[j["tx_free"]]),
            tx_dof=int(m.jnt_dofadr[j["tx_free"]]),
            tx_led_site=obj(site, "tx_led"),
            tx_led_lens_geom=obj(geom, "tx_led_lens"),
            rx_base_body=obj(body, "rx_base"),
            rx_scan_body=obj(body, "rx_scan"),
            rx_photodiode_site=obj(site, "rx_photodiode"),
            rx_boresight_site=obj(site, "rx_boresight"),
            rx_pan_joint=j["rx_pan"],
            pan_qpos=int(m.jnt_qposadr[j["rx_pan"]]),
            pan_dof=int(m.jnt_dofadr[j["rx_pan"]]),
            tilt_qpos=int(m.jnt_qposadr[j["rx_tilt"]]),
            tilt_dof=int(m.jnt_dofadr[j["rx_tilt"]]),
            scan_pan_qpos=int(m.jnt_qposadr[j["rx_scan_pan"]]),
            scan_tilt_qpos=int(m.jnt_qposadr[j["rx_scan_tilt"]]),
            act_pan=obj(act, "rx_pan_vel"),
            act_tilt=obj(act, "rx_tilt_vel"),
            act_scan_pan=obj(act, "rx_scan_pan_pos"),
            act_scan_tilt=obj(act, "rx_scan_tilt_pos"),
            velocity_loop=((obj(act, "rx_pan_vel"), obj(act, "rx_pan_int"), j["rx_pan"]),
                           (obj(act, "rx_tilt_vel"), obj(act, "rx_tilt_int"), j["rx_tilt"])),
            obstacle_geoms=tuple(obj(geom, f"obstacle_{i}") for i in range(n_obstacles)),
            rx_qpos=int(m.jnt_qposadr[rx_free]) if rx_free >= 0 else -1,
            rx_dof=int(m.jnt_dofadr[rx_free]) if rx_free >= 0 else -1,
            rx_gimbal_body=obj(body, "rx_pan_link"),
        )


#: MuJoCo's arena when the model does not size it (what scene.xml compiles to).
DEFAULT_ARENA_BYTES = 14 * 2**20


def build_spec(scenario: Scenario) -> mujoco.MjSpec:
    """scene.xml with the scenario's water, timestep, start positions and obstacles."""
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    spec.option.timestep = scenario.physics.timestep_s
    spec.option.wind = np.asarray(scenario.water.current_m_s, dtype=float)
    spec.body("tx_hull").pos = np.asarray(scenario.transmitter.position_m, dtype=float)
    spec.body("rx_base").pos = np.asarray(scenario.receiver.position_m, dtype=float)
    # Obstacles are mocap bodies, placed by occluders.py when they move, appear or go. One
    # that does not collide only blocks light: no contacts and no mass, so MuJoCo's collision
    # and fluid passes skip it while mj_ray still sees its geom. Bubbles only block light and
    # live outside the model (optics/bubbles.py).
    for i, obstacle in enumerate(scenario.obstacles):
        box = {"name": f"obstacle_{i}", "type": mujoco.mjtGeom.mjGEOM_BOX,
               "size": list(obstacle.half_size_m), "rgba": [0.45, 0.4, 0.35, 1.0]}
        if fixed(obstacle):  # where it stands, for good
            geom = spec.worldbody.add_geom(pos=list(obstacle.position_m), **box)
        else:
            geom = spec.worldbody.add_body(name=f"obstacle_{i}", mocap=True,
                                           pos=[0.0, 0.0, PARKED_Z_M]).add_geom(**box)
        if not obstacle.collides:
            geom.contype = geom.conaffinity = 0
            geom.density = 0.0
    if scenario.obstacles:
        # MuJoCo's collision broadphase takes about 2 bytes per pair of bodies from its arena
        # (16.3 MB used with 2000 obstacles, where the default 14 MiB runs out): size it.
        n = len(spec.geoms)
        spec.memory = DEFAULT_ARENA_BYTES + 4 * n * n
    if scenario.topology.rx_floating:
        # A free, neutrally buoyant hull; its station-keeping thrusters are a soft weld to the
        # start pose (a PD hold that MuJoCo's solver applies every step, implicitly), unless
        # its vehicle keeps station with thrusters of its own (motion/vehicles.py).
        base = spec.body("rx_base")
        base.add_freejoint(name="rx_free")
        if not VEHICLES.of(scenario.receiver.vehicle).keeps_station:
            base.gravcomp = 1.0
            spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                              name1="rx_base", name="rx_station_keeping",
                              solref=[scenario.receiver.station_time_constant_s, 1.0])
    for config, hull in vehicle_hulls(scenario):
        VEHICLES.of(config).edit_spec(config, spec, hull)
        hull_physics.add_surface(spec, hull.body)  # sized from the start pose: _start_pose
    if holds_attitude_in_model(scenario):
        drift = scenario.transmitter.drift
        hull_physics.add_attitude_hold(spec, TX_HULL.body, drift.attitude_stiffness_n_m_rad,
                                       drift.attitude_damping_n_m_s_rad)
    transceiver.edit_spec(spec, scenario)  # on the vehicle's bow, where the LED went
    return spec


def holds_attitude_in_model(scenario: Scenario) -> bool:
    """Does the model's own spring-damper hold the transmitter's attitude (motion/hull.py)?"""
    return (DRIFTS.of(scenario.transmitter.drift).holds_attitude
            and VEHICLES.of(scenario.transmitter.vehicle).holds_attitude_in_model)


def check_attitude_hold(scenario: Scenario, model: mujoco.MjModel) -> None:
    """Refuse a hold that the physics step cannot integrate stably (motion/hull.py)."""
    if not holds_attitude_in_model(scenario):
        return
    stiffness = scenario.transmitter.drift.attitude_stiffness_n_m_rad
    inertia = hull_physics.smallest_inertia_kg_m2(model, TX_HULL.body)
    margin = hull_physics.hold_margin(stiffness, model.opt.timestep, inertia)
    if margin >= 1.0:
        raise UserInputError(
            f"scenario {scenario.name!r}: transmitter.drift.attitude_stiffness_n_m_rad: "
            f"{stiffness:g} N m/rad on a hull of smallest inertia {inertia:.4g} kg m^2 at "
            f"physics.timestep_s = {model.opt.timestep:g} s is unstable: expected "
            f"stiffness x timestep^2 < 4 x inertia, i.e. a stiffness below "
            f"{4.0 * inertia / model.opt.timestep ** 2:.4g} N m/rad or a shorter timestep")


def waterline(world: World):
    """The free hulls' :class:`~uwoc_mj.motion.hull.Waterline` in ``world``."""
    hulls = []
    for config, hull in vehicle_hulls(world.scenario):
        who = "transmitter's hull" if hull is TX_HULL else "floating receiver's hull"
        up, down = world.hull_extents[hull.body]
        hulls.append((hull.body, who, up, down, not VEHICLES.of(config).own_hydrodynamics))
    return hull_physics.Waterline(world.model, world.geom_fluid, world.scenario.water.surface_z_m,
                                  hulls)


def vehicle_hulls(scenario: Scenario) -> list:
    """(vehicle config, hull) of each free hull: the transmitter, and a floating receiver."""
    hulls = [(scenario.transmitter.vehicle, TX_HULL)]
    if scenario.topology.rx_floating:
        hulls.append((scenario.receiver.vehicle, RX_HULL))
    return hulls


def _quat_yaw_pitch(yaw: float, pitch_up: float) -> np.ndarray:
    """Rotation taking +x to the direction of (yaw about z, then elevation pitch_up)."""
    qz = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    qy = np.array([math.cos(-pitch_up / 2), 0.0, math.sin(-pitch_up / 2), 0.0])
    out = np.empty(4)
    mujoco.mju_mulQuat(out, qz, qy)
    return out


def _azimuth_elevation(v: np.ndarray) -> tuple[float, float]:
    return math.atan2(v[1], v[0]), math.atan2(v[2], math.hypot(v[0], v[1]))


def _refuse_tilt_beyond_stop(tilt: float, elevation: float, limits: np.ndarray,
                             initial_tilt_deg: float) -> None:
    """The loader's refusal of a start beyond the tilt joint's stops
    (``scenario.tilt_beyond_stop``, from the positions), here from the sites themselves and
    the compiled joint's range (rad), which decide where the gimbal starts."""
    low, high = (float(v) for v in limits)
    if not low <= tilt <= high:
        raise UserInputError(tilt_beyond_stop(math.degrees(elevation), initial_tilt_deg,
                                              (math.degrees(low), math.degrees(high))))


class World:
    """A compiled model and its data for one scenario, with the start state."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.spec = build_spec(scenario)
        self.model = self.spec.compile()
        hydrodynamics = False
        for config, hull in vehicle_hulls(scenario):
            kind = VEHICLES.of(config)
            kind.after_compile(config, self.model, hull)
            hydrodynamics |= kind.own_hydrodynamics
        if hydrodynamics:  # compiled Fossen forces on every step (motion/native.py)
            from uwoc_mj.motion import native

            native.install()
        check_attitude_hold(scenario, self.model)
        #: The fluid parameters and the medium's velocity as compiled (the waterline scales
        #: the first and the drift sets the second during a run; :meth:`reset` restores both).
        self.geom_fluid = self.model.geom_fluid.copy()
        self.wind = self.model.opt.wind.copy()
        self.data = mujoco.MjData(self.model)
        self._scratch: mujoco.MjData | None = None
        self.ids = Ids.resolve(self.model, len(scenario.obstacles))
        #: The transmitter's gimbal (sim/transceiver.py), None when its beam is fixed.
        self.tx_gimbal = (transceiver.gimbal_ids(self.model)
                          if scenario.topology.has_transceiver else None)
        # The servos' velocity loops from their [*.gimbal] gains (sim/gimbal.py).
        set_velocity_loop(self.model, scenario.receiver.gimbal, self.ids.velocity_loop)
        if self.tx_gimbal is not None:
            set_velocity_loop(self.model, scenario.transmitter.gimbal,
                              self.tx_gimbal.velocity_loop)
        self.steps_per_period = steps_per_period(scenario.controller.period_s,
                                                 self.model.opt.timestep)
        self._asked_key = world_key(scenario) if scenario.link.length_m is not None else None
        if scenario.link.length_m is not None:
            self.scenario = self._placed_by_length(scenario)
        self.start_qpos = self._start_pose()
        self.reset()

    def scratch_data(self) -> mujoco.MjData:
        """An MjData of this model beside the run's, for computations at a pose (the servo
        command stage's inertias at the start pose, ``sim/servo_command.py``), made once: making
        an MjData costs about 0.7 ms (its arena), more than all a reset does with it."""
        if self._scratch is None:
            self._scratch = mujoco.MjData(self.model)
        return self._scratch

    def site_distance_m(self) -> float:
        """Distance between the optical sites (the LED and the photodiode) now (m)."""
        d, ids = self.data, self.ids
        return float(np.linalg.norm(d.site_xpos[ids.tx_led_site]
                                    - d.site_xpos[ids.rx_photodiode_site]))

    def _placed_by_length(self, scenario: Scenario) -> Scenario:
        """``scenario`` with the transmitter on the line from ``receiver.position_m`` through
        ``transmitter.position_m`` at the distance that puts the optical sites
        ``link.length_m`` apart in the start pose (the position kept, bit for bit, when it
        already does: a run folder's scenario.toml). The distance grows with the hull's by
        nearly one metre a metre, so a few fixed-point steps reach 1e-9 m."""
        length = scenario.link.length_m
        receiver = np.asarray(scenario.receiver.position_m, dtype=float)
        offset = np.asarray(scenario.transmitter.position_m, dtype=float) - receiver
        along = float(np.linalg.norm(offset))
        direction = offset / along
        placed = scenario
        for _ in range(60):
            self.scenario = placed
            self.start_qpos = self._start_pose()
            self.reset()
            error = length - self.site_distance_m()
            if abs(error) <= 1e-9:
                return placed
            along += error
            if along <= 0.0:
                break
            position = tuple(float(v) for v in receiver + along * direction)
            placed = dataclasses.replace(scenario, transmitter=dataclasses.replace(
                scenario.transmitter, position_m=position))
        raise UserInputError(
            f"link.length_m: cannot place the transmitter's LED {length:g} m from the "
            "receiver's photodiode along the line through transmitter.position_m (the "
            "robots' bodies are larger than that): expected a longer link")

    def _start_pose(self) -> np.ndarray:
        m, d, ids = self.model, self.data, self.ids
        mujoco.mj_resetData(m, d)
        # The hull where the scenario puts it (its compiled qpos0, or a placement: place()).
        d.qpos[ids.tx_qpos: ids.tx_qpos + 3] = self.scenario.transmitter.position_m
        mujoco.mj_forward(m, d)
        tx_pos = d.xpos[ids.tx_body].copy()
        yaw, pitch = _azimuth_elevation(d.site_xpos[ids.rx_photodiode_site] - tx_pos)
        yaw += math.radians(self.scenario.transmitter.aim_offset_deg)
        d.qpos[ids.tx_qpos + 3: ids.tx_qpos + 7] = _quat_yaw_pitch(yaw, pitch)
        mujoco.mj_forward(m, d)
        # Point the gimbal at the LED from the pan axis, in the gimbal base's frame.
        base_rot = d.xmat[ids.rx_base_body].reshape(3, 3)
        to_led = base_rot.T @ (d.site_xpos[ids.tx_led_site] - d.xanchor[ids.rx_pan_joint])
        azimuth, elevation = _azimuth_elevation(to_led)
        d.qpos[ids.pan_qpos] = azimuth + math.radians(self.scenario.receiver.initial_pan_deg)
        tilt = elevation + math.radians(self.scenario.receiver.initial_tilt_deg)
        tilt_joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "rx_tilt")
        _refuse_tilt_beyond_stop(tilt, elevation, m.jnt_range[tilt_joint],
                                 self.scenario.receiver.initial_tilt_deg)
        d.qpos[ids.tilt_qpos] = tilt
        g = self.tx_gimbal
        if g is not None:  # the transmitter's gimbal starts turned away as asked
            d.qpos[g.pan_qpos] = math.radians(self.scenario.transmitter.initial_pan_deg)
            d.qpos[g.tilt_qpos] = math.radians(self.scenario.transmitter.initial_tilt_deg)
        estimator = self.scenario.estimator
        start = TRACKERS.of(estimator).start_scan_deg(estimator,
                                                      len(self.scenario.receiver.axes))
        if start is not None:  # the scan stage starts where the tracker's scan does
            pan, tilt = start
            scans = [(ids.scan_pan_qpos, ids.scan_tilt_qpos)]
            if self.tx_gimbal is not None:  # the transmitter's tracker is the same kind
                scans.append((self.tx_gimbal.scan_pan_qpos, self.tx_gimbal.scan_tilt_qpos))
            for pan_qpos, tilt_qpos in scans:
                d.qpos[pan_qpos] = math.radians(pan)
                if tilt is not None:
                    d.qpos[tilt_qpos] = math.radians(tilt)
        self._hull_physics()
        return d.qpos.copy()

    def _hull_physics(self) -> None:
        """The attitude hold's reference and the surface, from the start pose in ``data``."""
        m, d, s = self.model, self.data, self.scenario
        mujoco.mj_forward(m, d)
        q = self.ids.tx_qpos
        hull_physics.set_attitude_reference(m, TX_HULL.body, d.qpos[q + 3: q + 7].copy())
        #: Each free hull's reach above and below its centre of mass at the start (m).
        self.hull_extents = {}
        for config, hull in vehicle_hulls(s):
            self.hull_extents[hull.body] = hull_physics.set_surface(
                m, d, hull.body, s.water.surface_z_m,
                VEHICLES.of(config).buoyancy_n(config, m, hull))
            hull_physics.copy_to_spec(m, self.spec, hull.body)  # for export_xml

    def rebind(self, scenario: Scenario) -> World:
        """This world for ``scenario``, which must make the same world (``world_key``): a
        run that differs only in seed, name, length or controller reuses the compiled model."""
        if scenario is self.scenario:  # the one it was built or placed for
            return self
        if self._asked_key is not None and world_key(scenario) == self._asked_key:
            # the scenario this world was placed for by link.length_m: its placement
            scenario = dataclasses.replace(scenario, transmitter=dataclasses.replace(
                scenario.transmitter, position_m=self.scenario.transmitter.position_m))
        if world_key(scenario) != world_key(self.scenario):
            raise ValueError("the scenario makes another world (world_key differs): build a "
                             "new World for it")
        self.scenario = scenario
        return self

    def place(self, scenario: Scenario) -> World:
        """This world, started as ``scenario`` starts it, with the compiled model kept:
        ``scenario`` may differ from this world's only in where the transmitter starts and
        how far off the gimbal starts (``transmitter.position_m``, ``receiver.initial_pan_deg``,
        ``receiver.initial_tilt_deg``). The Gymnasium environment's randomised starts."""
        if not same_but_placement(scenario, self.scenario) and \
                placement_key(scenario) != placement_key(self.scenario):
            raise ValueError("the scenario differs in more than the start placement: build a "
                             "new World for it")
        self.scenario = scenario
        self.start_qpos = self._start_pose()
        self.reset()
        return self

    def reset(self) -> None:
        """Back to the start state: poses, zero velocities, scan at psi_0, no forces, the
        water as compiled (a run's last current would enter the start's accelerations, which
        the compiled hydrodynamics carry into the first step)."""
        m, d = self.model, self.data
        m.geom_fluid[:] = self.geom_fluid
        m.opt.wind[:] = self.wind
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.start_qpos
        d.ctrl[self.ids.act_scan_pan] = d.qpos[self.ids.scan_pan_qpos]
        d.ctrl[self.ids.act_scan_tilt] = d.qpos[self.ids.scan_tilt_qpos]
        start_velocity_loop(m, d, self.ids.velocity_loop)
        g = self.tx_gimbal
        if g is not None:
            d.ctrl[g.act_scan_pan] = d.qpos[g.scan_pan_qpos]
            d.ctrl[g.act_scan_tilt] = d.qpos[g.scan_tilt_qpos]
            start_velocity_loop(m, d, g.velocity_loop)
        for i, obstacle in enumerate(self.scenario.obstacles):  # as at t = 0
            if fixed(obstacle):
                continue
            position = obstacle_position(obstacle, 0.0)
            mocap = m.body_mocapid[m.geom_bodyid[self.ids.obstacle_geoms[i]]]
            d.mocap_pos[mocap] = position if position is not None else (0, 0, PARKED_Z_M)
        mujoco.mj_forward(m, d)


def world_key(scenario: Scenario) -> str:
    """What a :class:`World` is made of: scenarios with the same key make the same world
    (model, ids, start pose, steps per period). Seed, name, duration and the controller's kind
    and gains do not enter it."""
    neutral = dataclasses.replace(
        scenario, name="world", seed=0, duration_s=scenario.controller.period_s,
        controller=CONTROLLERS.config("none")(period_s=scenario.controller.period_s))
    return dumps(neutral)


def placement_key(scenario: Scenario) -> str:
    """:func:`world_key` without the start placement (:meth:`World.place`)."""
    return world_key(_unplaced(scenario))


#: The start placement :meth:`World.place` may change (its docstring's keys), by the part of
#: the scenario that holds it, each field with its value in :func:`_unplaced`.
PLACEMENT = {"transmitter": {"position_m": (0.0, 0.0, 0.0)},
             "receiver": {"initial_pan_deg": 0.0, "initial_tilt_deg": 0.0}}


def same_but_placement(a: Scenario, b: Scenario) -> bool:
    """``_unplaced(a) == _unplaced(b)`` (the dataclasses' ``==``, field by field, on the
    fields they compare), without building either: every compared field but the start
    placement's (:data:`PLACEMENT`), of the scenario and the parts that hold it."""
    if a is b:
        return True
    pairs = ((a, b), *((getattr(a, part), getattr(b, part)) for part in PLACEMENT))
    if any(type(mine) is not type(theirs) for mine, theirs in pairs):
        return False
    for mine, theirs in pairs:
        names = _COMPARED.get(type(mine))
        if names is None:  # a subclass: as its own == says
            return _unplaced(a) == _unplaced(b)
        if tuple(map(mine.__getattribute__, names)) != tuple(
                map(theirs.__getattribute__, names)):
            return False
    return True


def _compared_but(cls: type, placement: tuple[str, ...]) -> tuple[str, ...]:
    """The fields ``cls``'s ``==`` compares, but ``placement``'s (or Scenario's parts that
    hold them)."""
    return tuple(f.name for f in dataclasses.fields(cls) if f.compare and f.name not in placement)


#: Per class, the fields :func:`same_but_placement` compares (the placement's apart).
_COMPARED = {Scenario: _compared_but(Scenario, tuple(PLACEMENT)),
             **{cls: _compared_but(cls, tuple(PLACEMENT[part]))
                for part, cls in (("transmitter", Transmitter), ("receiver", Receiver))}}


def _unplaced(scenario: Scenario) -> Scenario:
    """``scenario`` with the start placement that :meth:`World.place` may change
    (:data:`PLACEMENT`) set to 0: two equal ones (``==``, field by field) have the same
    :func:`placement_key`, found without writing either as TOML."""
    return dataclasses.replace(scenario, **{
        part: dataclasses.replace(getattr(scenario, part), **fields)
        for part, fields in PLACEMENT.items()})


def export_xml(world: World) -> str:
    """The compiled world of a scenario as MJCF that loads on its own (``python -m
    mujoco.viewer --mjcf FILE``), with the scenario's start state as keyframe "scenario"."""
    spec = world.spec.copy()
    n_keys = len(spec.keys)
    key = spec.add_key(name="scenario", qpos=world.start_qpos.tolist(),
                       ctrl=world.data.ctrl.tolist(), mpos=world.data.mocap_pos.ravel().tolist())
    if world.scenario.topology.rx_floating:  # the home key does not fit a free base
        for old in list(spec.keys)[:n_keys]:
            spec.delete(old)
    del key
    model = spec.compile()
    spec.comment = _export_comment(world.scenario.name, model)
    return spec.to_xml()


def _export_comment(name: str, model: mujoco.MjModel) -> str:
    """The exported file's opening comment: where its start state is, and that state's pose
    of every joint, read back from the compiled keyframe itself."""
    qpos = model.key_qpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "scenario")]
    free, hinge, slide = (int(t) for t in (mujoco.mjtJoint.mjJNT_FREE,
                                           mujoco.mjtJoint.mjJNT_HINGE,
                                           mujoco.mjtJoint.mjJNT_SLIDE))
    poses = []
    for j in range(model.njnt):
        kind, adr, joint = int(model.jnt_type[j]), int(model.jnt_qposadr[j]), model.joint(j).name
        if kind == free:
            x, y, z, *quat = qpos[adr: adr + 7]
            poses.append(f"{joint}: position ({x:.4g}, {y:.4g}, {z:.4g}) m, quaternion "
                         f"({', '.join(f'{round(float(q), 9) + 0.0:.4g}' for q in quat)})")
        elif kind == hinge:
            poses.append(f"{joint}: {math.degrees(qpos[adr]):.4g} deg")
        elif kind == slide:
            poses.append(f"{joint}: {qpos[adr]:.4g} m")
    others = [model.key(k).name for k in range(model.nkey) if model.key(k).name != "scenario"]
    also = (f"; {', '.join(repr(k) for k in others)} is the model file's own pose, not this "
            "scenario's" if others else "")
    intro = (f'Scenario "{name}", exported by uwoc-mj export: the compiled world. Its start '
             'state is keyframe "scenario" (python -m mujoco.viewer, then load key '
             f'"scenario"){also}.')
    lines = [*textwrap.wrap(intro, 92), "",
             'The start pose, keyframe "scenario" (world frame, z up, seabed at z = 0):',
             *(f"  {pose}" for pose in poses)]
    return "\n    " + "\n    ".join(lines).replace("--", "- -") + "\n  "


def steps_per_period(period_s: float, timestep_s: float) -> int:
    """Physics steps per control period; the period must be an integer multiple."""
    ratio = period_s / timestep_s
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-9 * ratio:
        raise ValueError(
            f"control period {period_s} s is not an integer multiple of the physics "
            f"timestep {timestep_s} s (ratio {ratio:.6g})")
    return steps
