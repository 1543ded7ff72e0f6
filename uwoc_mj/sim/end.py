"""One robot's end of the link: what its detector sees, and its gimbal's own loop.

Each end (the receiver; the transmitter when it carries a transceiver, ``sim/transceiver.py``)
is one :class:`End`, built from that end's own configuration (:class:`EndConfig`, resolved once
from the scenario): its channel (``optics/channel.py``) on its own optics' ids, with the
light it points on; with a beacon (``link.pointing = "beacon"``) a second channel, the data
detector co-aligned behind the same optics, on the partner's narrow beam (the beacon in its own
band, split off by a dichroic filter; the same water and attenuation). An end with a gimbal
also owns its servo (``sim/gimbal.py``) and the Goal Velocities that drive it
(``sim/servo_command.py``), and the scenario's tracker kind, controllers and search under a
supervisor (``tracking/supervisor.py``, built by ``sim/pointing.py``) on its own servos. It
reads only its own detector and its own encoders: nothing of where its partner truly is. A
one-way link is the receiver's end facing a fixed transmitter; a duplex link with a fixed
transceiver has a transmitter's end that measures and steers nothing.

The closed loop (``sim/loop.py``) ticks each end once a control period, inside MuJoCo's control
callback: the receiver's first, then the transmitter's, on the same geometry. A tick measures,
steps or coasts the tracker, commands the gimbal (eq. 6's rate, sent through the servo) and
writes the end's columns of the trace row: the receiver's own names, the transmitter's their
``uplink_`` twins (``uplink_v_d``, ``uplink_link_state``, ...: ``sim/trace.py``).

Each end's randomness comes from named streams of its own (``sim/streams.py``): the pointing
sample's noise, the fading, a quadrant detector's four draws; the receiver's are
``channel.noise``, ``channel.fading``, ``channel.quadrant_noise``, the transmitter's the same
under ``uplink.``, so a scenario without a transmitter's end draws what it would with one.

Units: the tracker and controllers work in degrees and control periods; the gimbal gets rad/s:
omega = x3 (deg/period) * (pi/180) / period_s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace

import mujoco
import numpy as np

from uwoc_mj.optics import channel_native
from uwoc_mj.optics.chains import PaperChain, PhysicalChain
from uwoc_mj.optics.channel import Channel, ChannelIds, Geometry, Measurement
from uwoc_mj.optics.link import DARK, Link, Verdict
from uwoc_mj.optics.receivers import BarePhotodiode, Response
from uwoc_mj.optics.turbulence import lognormal_fading
from uwoc_mj.scenario import Scenario
from uwoc_mj.shapes import DEG
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.gimbal import Servo, compensates, send
from uwoc_mj.sim.hardware import LightPath, channel_of, link_of
from uwoc_mj.sim.pointing import PointingConfig, build_pointing, start_distance_m
from uwoc_mj.sim.servo_command import ServoCommand, send_first, send_second
from uwoc_mj.sim.streams import Streams
from uwoc_mj.sim.tick_native import put_function
from uwoc_mj.sim.trace import COL, COLUMN, measurement_index, pointing_index, pointing_values
from uwoc_mj.sim.transceiver import GimbalIds, gimbal_ids, uplink_ids
from uwoc_mj.tracking.readings import Reading
from uwoc_mj.tracking.supervisor import HELD, HELD_STILL, as_defined

__all__ = ["End", "EndConfig", "eq6_rates", "in_view_of", "link_state"]


@dataclass(frozen=True)
class EndConfig:
    """One end's configuration: ``role`` ("receiver", "transmitter"); ``streams``, the prefix
    of its random streams' names; ``light``, what its pointing detector receives, and
    ``data_light`` its data detector's when that is other light (``sim/hardware.py``);
    ``margin_light``, the data beam's (``LightPath.of(s)``, whether or not this end has a
    data detector: a simplex transmitter's aims the downlink), whose aligned margin its
    tracker is told (``TrackerContext.link_margin_db``, the design check's budget, not the
    beacon's it points on); ``judges_link``: it writes the data link's columns;
    ``pointing``: its tracker and controllers on its servos (None: a fixed end);
    ``compensates``: its command path compensates the servo (``sim/gimbal.py``);
    ``in_view_sigmas``: how far above its noise floor the emitter is in view; the control
    ``period_s`` and the channel's turbulence."""

    role: str
    streams: str
    light: LightPath
    data_light: LightPath | None
    margin_light: LightPath
    judges_link: bool
    pointing: PointingConfig | None
    compensates: bool
    in_view_sigmas: float
    period_s: float
    scintillation_index: float
    coherence_time_s: float

    @classmethod
    def receiver(cls, s: Scenario) -> EndConfig:
        """The receiver's end of scenario ``s``: ``[receiver]`` with its gimbal, pointing on
        the transmitter's beacon or beam."""
        beacon = s.topology.uses_beacons
        return cls._of(s, "receiver", "", light=LightPath.of(s, beacon=beacon),
                       data_light=LightPath.of(s) if beacon else None, judges_link=True,
                       gimbal=s.receiver.gimbal, partner_steered=s.topology.tx_steered)

    @classmethod
    def transmitter(cls, s: Scenario) -> EndConfig:
        """The transmitter's end of scenario ``s``: its transceiver sees the receiver's beacon
        or beam through a copy of the receiver's optics; ``[transmitter.gimbal]`` steers it
        with ``transmitter.steering = "gimbal"``; it judges the uplink in a duplex link."""
        t = s.topology
        beacon = t.uses_beacons
        return cls._of(s, "transmitter", "uplink.", light=LightPath.of(s, beacon=beacon),
                       data_light=LightPath.of(s) if beacon and t.duplex else None,
                       judges_link=t.duplex,
                       gimbal=s.transmitter.gimbal if t.tx_steered else None,
                       partner_steered=True)

    @classmethod
    def _of(cls, s: Scenario, role: str, streams: str, *, light, data_light, judges_link,
            gimbal, partner_steered: bool) -> EndConfig:
        pointing = None if gimbal is None else PointingConfig.of(s, gimbal, partner_steered)
        return cls(role=role, streams=streams, light=light, data_light=data_light,
                   margin_light=LightPath.of(s), judges_link=judges_link, pointing=pointing,
                   compensates=gimbal is not None and compensates(gimbal, s.estimator),
                   in_view_sigmas=s.metrics.in_view_sigmas, period_s=s.controller.period_s,
                   scintillation_index=s.channel.scintillation_index,
                   coherence_time_s=s.channel.coherence_time_s)


def eq6_rates(servo: Servo, rate_deg: list[float], u_prev: Sequence[float], limit_deg: float,
              to_rad_s: float) -> tuple[list[float], list[float]]:
    """Eq. 6's rate over the coming period per axis: the last one plus u_{k-1}, saturated like
    the motor and, for a servo that takes whole velocity units, rounded to one. Updates
    ``rate_deg`` (deg per period) in place; returns the rate commands (rad/s, two axes) and
    the u that was applied (the change of the rate sent)."""
    rate_cmd = [0.0, 0.0]
    applied = list(u_prev)
    for a in range(len(applied)):
        wanted = rate_deg[a] + u_prev[a]
        if servo.compensating:  # take-up and error feedback: the filter told the rate asked
            limit = servo.max_units * servo.unit_deg if servo.quantised else limit_deg
            if abs(wanted) > limit:
                wanted = math.copysign(limit, wanted)
            applied[a] = wanted - rate_deg[a]
            rate_deg[a] = wanted
            rate_cmd[a] = servo.compensated(a, wanted)[0]
            continue
        if servo.quantised:
            n = servo.units(wanted)
            sent = n * servo.unit_deg
            applied[a] = sent - rate_deg[a]
            rate_deg[a] = sent
            rate_cmd[a] = n * servo.unit_rad_s
            continue
        if abs(wanted) > limit_deg:
            clipped = math.copysign(limit_deg, wanted)
            applied[a] = clipped - rate_deg[a]
            wanted = clipped
        rate_deg[a] = wanted
        rate_cmd[a] = wanted * to_rad_s
    return rate_cmd, applied


def link_state(link, meas: Measurement, in_view: bool) -> tuple[int, Verdict]:
    """(trace ``link_state`` code, the data link's verdict, ``optics.link.Link.judge``): up
    when in view, not clipped (neither the pointing sample by its ADC nor the data receiver's
    amplifier at its rail, ``Link.saturation_power_w``) and the OOK BER at the bit rate
    (averaged over any pointing jitter) meets the target; else why not
    (``trace.LINK_STATES``). The verdict's rate is 0 when the link is down for any reason but
    the BER at the bit rate: the step carries the fastest rate meeting the target whatever
    the bit rate."""
    if not meas.los:
        return 1, DARK
    verdict = link.judge(meas.received_power_w, meas.distance_m, meas.theta_rad)
    if not in_view:
        state = 2
    elif meas.saturated or meas.received_power_w >= link.saturation_power_w:
        state = 4
    elif not link.rate_fits:  # down whatever the SNR: not "below SNR" (trace.LINK_STATES)
        state = 5
    elif not verdict.meets:
        state = 3
    else:
        state = 0
    if state in (2, 4):
        verdict = verdict._replace(rate_bps=0.0)
    return state, verdict


def link_index(c) -> tuple[int, ...]:
    """The data link's columns (``c``: :data:`COL` or the uplink twins'), in
    :func:`link_values`' order."""
    return c.link_up, c.link_state, c.rate_bps, c.ber, c.ber_met_fraction


def link_values(state: int, verdict: Verdict) -> tuple[float, ...]:
    """The data link's columns of one row, in :func:`link_index`'s order."""
    return (float(state == 0), float(state), verdict.rate_bps, verdict.ber,
            verdict.met_fraction)


#: The channel's methods the compiled tick (``End._bind_tick``) does or calls in their
#: place, as the class defines them.
_CHANNEL_METHODS = {name: getattr(Channel, name)
                    for name in ("geometry", "_seen", "measure", "_aperture_clear")}

#: What :func:`link_columns_of`'s compiled call does in its place, as the class defines it.
_JUDGE_METHODS = {"judge": Link.judge}
#: The paper chain's noise as its class defines it: a floor that is a constant of the chain
#: (and with R_sys a constant variance), read once a run (:meth:`End.begin`).
_PAPER_NOISE_METHODS = {name: getattr(PaperChain, name)
                        for name in ("noise_variance", "noise_floor_v")}


#: The physical chain's noise as its class defines it (:func:`noise_variances_of`).
_PHYSICAL_NOISE_METHODS = {"noise_variance": PhysicalChain.noise_variance}
#: The paper chain's noise variance as its class defines it (:func:`noise_variances_of`).
_PAPER_VARIANCE_METHODS = {"noise_variance": PaperChain.noise_variance}
#: The chains whose noise variance has a compiled pair: the class, its methods as defined,
#: and the name of ``_channel``'s call.
_NOISE_PAIRS = ((PhysicalChain, _PHYSICAL_NOISE_METHODS, "noise_variances"),
                (PaperChain, _PAPER_VARIANCE_METHODS, "paper_noise_variances"))


def noise_variances_of(chain) -> Callable[[object, float, float], tuple | None] | None:
    """``pair(chain, a, b)`` -> ``(chain.noise_variance(a), chain.noise_variance(b))`` in one
    call (``optics/channel.c``'s ``uwoc_chain_noise_variance`` for the physical chain,
    ``uwoc_paper_noise_variance`` for the paper chain with the detector's noise: the method's
    operations, the same numbers; None where the method would raise or, for the paper chain,
    would not take the detector's path: then ask it), for a chain of those classes as its
    class defines it; None where it does not stand in: not built, a chain of another class
    (a subclass too), or with its ``noise_variance`` replaced (:func:`as_defined`)."""
    module = channel_native.module()
    for cls, methods, name in _NOISE_PAIRS:
        if type(chain) is cls:
            found = getattr(module, name, None)
            return found if found is not None and as_defined(chain, methods) else None
    return None


def link_columns_of(link: Link) -> Callable[[float, bool, bool, bool], tuple | None] | None:
    """``columns(power_w, los, in_view, saturated)`` -> ``link_values(*link_state(link, meas,
    in_view))`` for a measurement with that power on the detector, line of sight and clip
    (None where Python would raise: then ask them), in one call (``optics/channel.c``'s
    ``uwoc_link_columns``: ``Link.judge``'s operations without pointing jitter, the same
    numbers); None where it does not stand in: not built, a link with pointing jitter, of
    another class, or with its ``judge`` replaced (:func:`as_defined`)."""
    found = channel_native.module()
    if (getattr(found, "link_columns", None) is None or type(link) is not Link
            or link.jitter_rad != 0.0 or not as_defined(link, _JUDGE_METHODS)):
        return None
    constants = (link._amps_per_watt, link._var0, link._var_per_watt, link.required_snr,
                 link.bit_rate_bps, link.max_bit_rate_bps, float(link.rate_fits),
                 DARK.ber, DARK.met_fraction, DARK.rate_bps, link._en_c_a2,
                 link.saturation_power_w)
    return functools.partial(found.link_columns, found.measure_bind(None, constants))


def in_view_of(channel: Channel, meas: Measurement, sigmas: float) -> bool:
    """The detector sees the emitter above its own noise floor (the end can tell this)."""
    return meas.los and meas.signal_v >= sigmas * channel.chain.noise_floor_v()


_new = tuple.__new__

#: Indices of the uplink twins: ``UPLINK.v_d`` is ``uplink_v_d``'s.
UPLINK = SimpleNamespace(**{name.removeprefix("uplink_"): i for name, i in COLUMN.items()
                            if name.startswith("uplink_")})


class End:
    """One robot's end (module docstring) in a world: built by :meth:`receiver` and
    :meth:`transmitter` from the scenario's :class:`EndConfig` for it."""

    def __init__(self, config: EndConfig, model: mujoco.MjModel, data: mujoco.MjData,
                 optics: ChannelIds, gimbal: GimbalIds | None, start_qpos: np.ndarray,
                 steps_per_period: int, streams: Streams, n_ticks: int, columns,
                 angle_columns: tuple[int, int] | None = None,
                 scratch: mujoco.MjData | None = None) -> None:
        """``optics``: the ids its channels read; ``gimbal``: its gimbal's (None: fixed);
        ``columns``: its trace columns by name (:data:`~uwoc_mj.sim.trace.COL` or
        :data:`UPLINK`); ``angle_columns``: where its gimbal's joint angles (pan, tilt) go;
        ``scratch``: an MjData of ``model`` for the servo command stage to compute in
        (``World.scratch_data``)."""
        self.config = config
        self.period_s = period_s = config.period_s
        self.in_view_sigmas = config.in_view_sigmas
        self.columns, self._angle_columns = columns, angle_columns
        #: The row's writes: each a tuple of columns and one ``put`` (sim/tick_native.py).
        self._put = put_function()
        self._measurement_index = measurement_index(columns, Measurement._fields)
        self._link_index = link_index(columns)
        #: The measurement's and in view's columns, and then the link's, in write order.
        self._view_index = self._measurement_index + (columns.in_view,)
        self._row_index = self._view_index + self._link_index
        self.channel = channel_of(model, data, optics, config.light)
        #: The in-view level and the sample's noise variance where they are constants of the
        #: run (the paper chain's, :meth:`begin`), else None: asked of the chain each tick.
        self._view_v = self._variance = self._noise_variances = None
        #: The data detector when pointing and data use different light.
        self.data_channel = (channel_of(model, data, optics, config.data_light)
                             if config.data_light is not None else None)
        self.link = (self.data_channel or self.channel).link
        #: The data link's columns of a row in one call (:func:`link_columns_of`), or None.
        self._link_columns = link_columns_of(self.link)
        #: The data detector meets the geometry as the pointing one does: read once for both.
        self._same_view = (self.data_channel is not None
                           and self.data_channel.sees_as(self.channel))
        #: A quadrant data receiver with a rail: each step whose power could put its largest
        #: quadrant's amplifier at the rail (at least the power that does with the whole spot
        #: on one quadrant, P_sat times the centred share) is judged at the step's spot
        #: (``Link.quadrant_saturates``; below that power it is never at the rail).
        self._quadrant_rail = ((self.data_channel or self.channel).quadrant
                               and math.isfinite(self.link.saturation_power_w))
        self._quadrant_rail_w = self.link.saturation_power_w * self.link.rail_share
        self._data, self._qpos, self._qvel, self._ctrl = data, data.qpos, data.qvel, data.ctrl
        # Its own randomness: the pointing sample's noise, the fading, a quadrant detector's
        # four draws.
        name = config.streams
        self.unit_noise = streams(f"{name}channel.noise").standard_normal(n_ticks)
        self.fading = lognormal_fading(config.scintillation_index, config.coherence_time_s,
                                       period_s, n_ticks, streams(f"{name}channel.fading"))
        self.quadrant_noise = (
            streams(f"{name}channel.quadrant_noise").standard_normal((n_ticks, 4))
            if self.channel.quadrant else None)
        self._zero_quadrants = np.zeros(4)
        #: A callable ``action(end) -> u per axis`` that replaces this end's controllers.
        self.action: Callable[[End], Sequence[float]] | None = None
        #: :meth:`tick` in one call and its run's arguments (:meth:`_bind_tick`), or None.
        self._native_tick = self._tick_bound = None
        p = config.pointing
        self.gimbal = gimbal if p is not None else None
        self.pointing = None
        if self.gimbal is None:
            return
        g = self.gimbal
        rate_limit = float(model.actuator_ctrlrange[g.act_pan, 1])
        # The servos between the loop and the actuators: whole velocity units, the encoder's
        # counts, backlash (sim/gimbal.py); with whole units the limit is the most that can
        # be sent.
        self.servo = Servo(p.gimbal, period_s, rate_limit, config.compensates)
        # The Goal Velocities that make the servo's own loop move as eq. 6 says over each
        # period, sent at the tick and half a period later (sim/servo_command.py).
        self.servo_command = ServoCommand.for_gimbal(
            model, start_qpos, g.velocity_loop, self.servo, steps_per_period, rate_limit,
            scratch)
        if self.servo.quantised:
            rate_limit = self.servo.rate_limit_rad_s
        self.rate_limit_deg_per_period = rate_limit * period_s / DEG
        # The tracker (estimator and its scan), one controller per axis, the search (pointing.py)
        self.pointing = build_pointing(p, self.channel, self.rate_limit_deg_per_period,
                                       start_distance_m(self.channel, start_qpos, scratch),
                                       None if config.margin_light == config.light
                                       else link_of(config.margin_light))  # None: the channel's
        self.tracker = self.pointing.tracker
        self._watch_hold()
        self.two_axes = "tilt" in p.axes
        self._trace_x = trace_layout(self.tracker, self.two_axes)
        self.min_signal_v = p.estimator.min_signal_v  # None: its noise floor's in-view level
        # The filters are told the detector's variance at the estimated signal when the chain's
        # noise depends on it, or when the estimator's R is unset (then that is all its R;
        # each tracker adds what it models itself, e.g. the fading).
        self.detector_noise = (self.channel.chain.signal_dependent_noise
                               or getattr(p.estimator, "r_diag", ()) is None)
        self._to_rad_s = DEG / period_s
        self._quadrant = self.channel.quadrant
        self._act_rate = tuple(axis[:2] for axis in g.velocity_loop)  # both loop actuators
        self._rate_dof = (g.pan_dof, g.tilt_dof)
        self._act_scan = (g.act_scan_pan, g.act_scan_tilt)
        self._scan_qpos = (g.scan_pan_qpos, g.scan_tilt_qpos)
        self._gimbal_qpos = (g.pan_qpos, g.tilt_qpos)
        self.n_axes = len(self.pointing.controllers)
        native = tick_native.module()
        self._send = None if native is None else native.send
        self._encoder = None if native is None else native.encoder
        self._eq6 = (None if native is None else getattr(native, "eq6_compensated", None)
                     if self.servo.compensating else native.eq6)
        self._send_ids = (*self._act_rate[0], *self._act_rate[1], *self._act_scan)
        #: The tick after the supervisor in one call (send, the command stage's first Goal
        #: Velocities, the row's pointing columns: sim/tick_native.py) where the stage is
        #: compiled, else None.
        self._native_steer = (None if native is None or self.servo_command._native is None
                              else native.steer)
        self._steer_out = None  # bound to the run's buffers in begin()
        #: The whole of _steer in one call where eq6, the encoder and the steer are compiled
        #: (tick_module.c's steer_whole), else None; its run's arguments (_bind_whole).
        self._native_whole = (None if native is None or self._native_steer is None
                              or self._eq6 is None else native.steer_whole)
        self._whole_bound = None
        #: The whole of :meth:`tick` in one call where steer_whole is bound and the end has
        #: one detector (tick_module.c's end_tick), else None; its run's arguments
        #: (:meth:`_bind_tick`).
        self._native_tick = None if native is None else getattr(native, "end_tick", None)
        self._pointing_index = (pointing_index(columns, self.two_axes) + (columns.lock_state,)
                                + (angle_columns or ()))

    @classmethod
    def receiver(cls, world, streams: Streams, n_ticks: int) -> End:
        """The receiver's end of ``world``'s scenario."""
        m = world.model
        return cls(EndConfig.receiver(world.scenario), m, world.data, world.ids,
                   gimbal_ids(m, "rx"), world.start_qpos, world.steps_per_period, streams,
                   n_ticks, COL, scratch=world.scratch_data())

    @classmethod
    def transmitter(cls, world, streams: Streams, n_ticks: int) -> End:
        """The transmitter's end of ``world``'s scenario (a transceiver on its hull)."""
        m = world.model
        return cls(EndConfig.transmitter(world.scenario), m, world.data, uplink_ids(m),
                   world.tx_gimbal, world.start_qpos, world.steps_per_period, streams,
                   n_ticks, UPLINK, (COLUMN["tx_pan_rad"], COLUMN["tx_tilt_joint_rad"]),
                   scratch=world.scratch_data())

    @property
    def controllers(self) -> list:
        """One controller per axis (the supervisor's)."""
        return self.pointing.controllers

    # ---- what a caller may change ------------------------------------------------------
    def use_tracker(self, tracker) -> None:
        """Drive the gimbal with ``tracker`` (the trackers' interface); the controllers read
        its ``axis_view``."""
        self.pointing.rebuild(tracker=tracker)
        self.tracker = tracker
        self._whole_bound = self._tick_bound = None  # bound again by begin()
        self._watch_hold()
        self._trace_x = trace_layout(tracker, self.two_axes)

    def _watch_hold(self) -> None:
        """The trace's ``lock_state`` :data:`~uwoc_mj.tracking.supervisor.HELD_STILL` for a
        period held (``HELD``) while the tracker holds the gimbal as a still gimbal (its
        ``held_still``), for a tracker that may (``may_hold_still``: the belief's
        ``estimator.hold_still``): each period's steer followed by that write. Any other
        tracker keeps the class's steer: no work for it each period."""
        if getattr(self.tracker, "may_hold_still", False):
            self._steer = self._steer_marking_hold
        else:
            self.__dict__.pop("_steer", None)

    def _steer_marking_hold(self, k: int, row, meas: Measurement, view_v: float, timer
                            ) -> None:
        """:meth:`_steer`, then ``lock_state`` HELD_STILL where the period was held for the
        tracker's still-gimbal hold (:meth:`_watch_hold`)."""
        End._steer(self, k, row, meas, view_v, timer)
        if self.tracker.held_still and self.pointing.supervisor.state == HELD:
            self._put(row, (self.columns.lock_state,), (float(HELD_STILL),))

    def use_controllers(self, controllers: list) -> None:
        """Close this end's loop with ``controllers``, one per axis."""
        self.pointing.rebuild(controllers=controllers)
        self._whole_bound = self._tick_bound = None  # bound again by begin()

    @property
    def rate_deg(self) -> tuple[float, ...]:
        """The rate command in force over the current period, per axis (deg per period)."""
        return tuple(self._rate_deg[: self.n_axes])

    def revise(self, u: Sequence[float]) -> None:
        """Replace the command u of the tick just done (one per axis), before the next tick
        applies it."""
        self._u_prev = list(u)

    # ---- start ----------------------------------------------------------------------
    def begin(self) -> None:
        """Back to the start (after the world's reset; the caller runs ``mj_forward``)."""
        chain = self.channel.chain
        chain.reset()
        if self.data_channel is not None:
            self.data_channel.chain.reset()
        # The paper chain's floor, and with R_sys its variance, hold for the run: read once
        # (the physical chain's move with its gain; a user's kind or a replaced method is
        # asked each tick).
        constant = type(chain) is PaperChain and as_defined(chain, _PAPER_NOISE_METHODS)
        self._view_v = self.in_view_sigmas * chain.noise_floor_v() if constant else None
        self._variance = (chain.noise_variance(0.0)
                          if constant and not chain.signal_dependent_noise else None)
        if self.gimbal is None:
            return
        # Both of a tick's variances from the chain (at x1_hat and at v_d) in one call, where
        # the tick asks for both and the chain's own method (physical or paper) would give them.
        self._noise_variances = (noise_variances_of(chain) if self.detector_noise
                                 and self._variance is None else None)
        self.tracker.reset()
        for controller in self.pointing.controllers:
            controller.reset()
        scan = self.tracker.scan_deg(0)
        self._ctrl[self._act_scan[0]] = math.radians(scan[0])
        self._ctrl[self._act_scan[1]] = math.radians(scan[1]) if self.two_axes else 0.0
        self._u_prev = [0.0] * self.n_axes
        self._rate_deg = [0.0, 0.0]
        servo = self.servo
        servo.reset()
        # The compiled eq6's and send's arguments that hold for the run (after the servo's
        # reset: its gap list is the run's), read once.
        self._eq6_args = (servo.quantised, servo.unit_deg, servo.max_units, servo.unit_rad_s,
                          self.rate_limit_deg_per_period, self._to_rad_s)
        if servo.compensating:  # and its model of the gap and residuals (lists it updates)
            self._eq6_args = (servo.model_gap_rad, servo.residual_deg,
                              *self._eq6_args[:-1], servo.half_gap_rad, servo.period_s)
        # MjData's arrays and the stage's block as the compiled calls take them, each buffer
        # acquired once for the run (tick_native.hold).
        hold = tick_native.hold
        self._send_args = (hold(self._ctrl), servo.gap_rad, servo.half_gap_rad,
                           servo.period_s, servo.backlash, self._send_ids)
        self._qpos_held, self._qvel_held = hold(self._qpos, False), hold(self._qvel, False)
        self._block_held = (None if self._native_steer is None else
                            hold(self.servo_command._block))
        # The compiled steer with send's arguments that hold for the run bound first (a call
        # without a star: no argument tuple built), or None.
        self._steer_out = (None if self._native_steer is None else
                           functools.partial(self._native_steer, *self._send_args))
        pan, tilt = self.encoder_rad()
        self._encoder_deg = (pan / DEG, tilt / DEG)
        self.servo_command.begin((pan, tilt))
        self.pointing.supervisor.begin()
        self._whole_bound = self._bind_whole()
        self._tick_bound = self._bind_tick()

    def _bind_whole(self) -> tuple | None:
        """What the compiled ``_steer`` (``steer_whole``) takes that holds for the run, in its
        order (``B_*`` in tick_module.c), or None where it is not built or a method it stands
        for is replaced (on the end or in a subclass: those run as written)."""
        if self._native_whole is None or self._steer_out is None or self._eq6 is None:
            return None  # eq6 in Python (``_eq6`` None after construction) runs as written
        for name in ("_steer_tail", "encoder_rad"):
            if name in vars(self) or getattr(type(self), name) is not getattr(End, name):
                return None
        if type(self)._steer is not End._steer:
            return None
        servo, chain, tracker = self.servo, self.channel.chain, self.tracker
        scan_pan, scan_tilt = self._scan_qpos
        pan_q, tilt_q = self._gimbal_qpos
        pan_dof, tilt_dof = self._rate_dof
        return (self._qpos_held, scan_pan, scan_tilt, self.two_axes, self._eq6,
                self._eq6_args, eq6_rates, servo, self.rate_limit_deg_per_period,
                self._to_rad_s, self._rate_deg, self.min_signal_v, bool(self.detector_noise),
                getattr(tracker, "x1_hat", None), tracker, self._noise_variances, chain,
                chain.noise_variance, self._variance, bool(self._quadrant), self._encoder,
                pan_q, tilt_q, servo.count_rad, Reading, self.pointing.supervisor,
                self._trace_x, self._send_args, self._block_held, self._qvel_held, pan_dof,
                tilt_dof, self._pointing_index, self._angle_columns is not None,
                self.servo_command, self._steer_tail, DEG)

    def _bind_tick(self) -> tuple | None:
        """What the compiled :meth:`tick` (``end_tick``) takes that holds for the run, in its
        order (``E_*`` in tick_module.c), or None where it does not stand in: not built,
        ``_steer`` not compiled whole (:meth:`_bind_whole`) or marking the still-gimbal hold,
        a data detector beside the pointing one, a replaced ``tick`` (on the end, in a
        subclass or on the class), ``_put`` or ``_native_whole``, or a channel that is not a
        :class:`~uwoc_mj.optics.channel.Channel` with its methods as the class defines them,
        or draws whose buffers cannot be held."""
        native = tick_native.module()
        if (self._native_tick is None or self._whole_bound is None or "_steer" in vars(self)
                or "tick" in vars(self) or type(self).tick is not _END_TICK
                or self.data_channel is not None or self._put is not native.put
                or self._native_whole is not native.steer_whole):
            return None
        channel = self.channel
        if type(channel) is not Channel or not as_defined(channel, _CHANNEL_METHODS):
            return None
        optics = channel.optics
        bare = (type(optics) is BarePhotodiode
                and as_defined(optics, {"respond": BarePhotodiode.respond}))
        hold = tick_native.hold
        try:
            draws = (hold(self.unit_noise, False), hold(self.fading, False),
                     None if self.quadrant_noise is None else hold(self.quadrant_noise, False))
        except (ValueError, BufferError):
            return None
        chain = channel.chain
        return (channel._sight, channel._seen, channel.geometry, channel._ring.size == 0,
                channel, optics.cos_half_fov if bare else None, optics.respond, Response,
                channel._measure_native, channel.measure, Geometry, *draws, self._view_v,
                self.in_view_sigmas, chain.noise_floor_v, bool(self.config.judges_link),
                self._link_columns, self.link, link_state, link_values, self._row_index,
                self._view_index, self._whole_bound,
                self._quadrant_rail_w if self._quadrant_rail else None, self._quadrant_railed)

    def encoder_rad(self) -> tuple[float, float]:
        """The gimbal's angles (pan, tilt) as its encoders read them (rad): in whole counts
        of the servo's encoder, or exact without one (its ``gimbal``)."""
        qpos, (pan, tilt), servo = self._qpos, self._gimbal_qpos, self.servo
        if self._encoder is not None:  # compiled (sim/tick_native.py): the same numbers
            return self._encoder(qpos, pan, tilt, servo.count_rad)
        if servo.count_rad:
            return servo.encoder_rad(qpos.item(pan)), servo.encoder_rad(qpos.item(tilt))
        return qpos.item(pan), qpos.item(tilt)

    def send_second(self) -> None:
        """Half a period after the tick: its servos' second Goal Velocities."""
        if self.gimbal is not None:
            send_second(self._ctrl, self.servo_command, self._act_rate)

    @property
    def second_goal(self) -> tuple[ServoCommand, tuple[int, int, int, int]] | None:
        """What :meth:`send_second` writes from: the command stage and the actuators (pan,
        pan_i, tilt, tilt_i) its second Goal Velocities go to; None without a gimbal."""
        if self.gimbal is None:
            return None
        (pan, pan_i), (tilt, tilt_i) = self._act_rate
        return self.servo_command, (pan, pan_i, tilt, tilt_i)

    # ---- the tick ---------------------------------------------------------------------
    def tick(self, k: int, row, timer=None) -> Measurement:
        """Control period k: measure, track, command the gimbal, fill the row's columns of
        this end (``row``: the trace's row k, a numpy row or the row cursor the compiled
        helpers write, ``sim/tick_native.py``'s Rows); returns the pointing detector's
        measurement. ``timer`` (``uwoc-mj bench``) times the parts "channel", "estimator"
        and "controller"."""
        bound = self._tick_bound  # what follows in one call (tick_module.c's end_tick)
        if bound is not None and timer is None and self.action is None:
            return self._native_tick(self, bound, k, row)
        if timer is not None:
            timer.start("channel")
        quadrant = None if self.quadrant_noise is None else self.quadrant_noise[k].tolist()
        geometry = self.channel.geometry()
        fading = self.fading.item(k)
        meas = self.channel.measure(self.unit_noise.item(k), fading, quadrant, geometry)
        if timer is not None:
            timer.stop("channel")
        # In view: the detector sees the emitter above its own noise floor (the end can tell
        # this itself; in_view_of).
        view_v = self._view_v  # a constant of the run (begin), or asked of the chain
        if view_v is None:
            view_v = self.in_view_sigmas * self.channel.chain.noise_floor_v()
        in_view = meas.los and meas.signal_v >= view_v
        if self.data_channel is None:  # the measurement, in view and the link: one put
            values = meas + (float(in_view),)
            if self.config.judges_link:  # the link's columns compiled where they may be
                judged = meas
                if self._quadrant_rail and meas.received_power_w >= self._quadrant_rail_w:
                    judged = self._quadrant_railed(meas, geometry)
                columns = self._link_columns
                got = None if columns is None else columns(
                    judged.received_power_w, judged.los, in_view, judged.saturated)
                self._put(row, self._row_index, values + (
                    got if got is not None else link_values(*link_state(self.link, judged,
                                                                        in_view))))
            else:
                self._put(row, self._view_index, values)
        else:  # the beam, beside the beacon it points on
            c = self.columns
            self._put(row, self._view_index, meas + (float(in_view),))
            data = self.data_channel.measure(0.0, fading, None if quadrant is None
                                             else self._zero_quadrants,
                                             geometry if self._same_view else None)
            data_in_view = in_view_of(self.data_channel, data, self.in_view_sigmas)
            self._put(row, (c.received_power_w, c.pointing_loss_db),
                      (data.received_power_w, data.pointing_loss_db))
            if self.config.judges_link:  # on the data detector's sample
                if self._quadrant_rail and data.received_power_w >= self._quadrant_rail_w:
                    data = self._quadrant_railed(data, geometry if self._same_view
                                                 else self.data_channel.geometry())
                columns = self._link_columns
                got = None if columns is None else columns(
                    data.received_power_w, data.los, data_in_view, data.saturated)
                self._put(row, self._link_index, got if got is not None else
                          link_values(*link_state(self.link, data, data_in_view)))
        if self.gimbal is not None:
            self._steer(k, row, meas, view_v, timer)
        return meas

    def _quadrant_railed(self, meas: Measurement, geometry) -> Measurement:
        """``meas`` as the data link judges it: marked saturated (``link_state`` 4, the trace's
        ``saturated`` column left the pointing sample's) when the step's spot puts the
        largest quadrant's amplifier at its rail (``Link.quadrant_saturates``)."""
        if meas.saturated or not meas.los or not self.link.quadrant_saturates(
                meas.received_power_w, geometry.response.quadrants):
            return meas
        return meas._replace(saturated=True)

    def _steer(self, k: int, row, meas: Measurement, view_v: float, timer
               ) -> None:
        whole = self._whole_bound
        if whole is not None and self.action is None:
            # What follows, in one call (tick_module.c's steer_whole, the same steps in the
            # same order: tests/test_steer_whole.py), with what holds for the run bound in
            # begin() (_bind_whole); under a timer that asks for it (``whole``: uwoc-mj
            # bench's), timed as one part, "steer", as it runs.
            if timer is None:
                self._native_whole(self, whole, k, row, meas, view_v)
                return
            if getattr(timer, "whole", False):
                timer.start("steer")
                self._native_whole(self, whole, k, row, meas, view_v)
                timer.stop("steer")
                return
        qpos, two = self._qpos, self.two_axes
        scan_pan, scan_tilt = self._scan_qpos
        psi_deg = [qpos.item(scan_pan) / DEG]
        if two:
            psi_deg.append(qpos.item(scan_tilt) / DEG)
        # Eq. 6: the rate over [k, k+1] is the last one plus u_{k-1}, saturated like the motor
        # and, for a servo that takes whole velocity units, rounded to one; the filter is told
        # the u that was applied (the change of the rate sent).
        eq6, to_rad_s = self._eq6, self._to_rad_s
        got = None if eq6 is None else eq6(self._rate_deg, self._u_prev, *self._eq6_args)
        rate_cmd, applied = got if got is not None else eq6_rates(
            self.servo, self._rate_deg, self._u_prev, self.rate_limit_deg_per_period, to_rad_s)
        # The tracker takes samples above the in-view level (or estimator.min_signal_v), and
        # none that clipped.
        v_d, saturated, min_signal_v = meas.v_d, meas.saturated, self.min_signal_v
        updated = v_d >= (view_v if min_signal_v is None else min_signal_v) and not saturated
        if timer is not None:
            timer.start("estimator")
        # The supervisor (tracking/supervisor.py) steps or coasts the tracker, and says what
        # drives the gimbal: the controllers on the estimate, the search, or a hold.
        extra, variance = 0.0, self._variance  # R_sys read once (begin), or None
        if self.detector_noise:  # max(x1_hat, 0.0) and max(v_d, 0.0) as conditionals
            tracker = self.tracker  # x[0], without building x where the tracker can say it
            x1_of = getattr(tracker, "x1_hat", None)
            x1_hat = x1_of() if x1_of is not None else tracker.x[0]
            pair = self._noise_variances  # the two calls, in one (noise_variances_of)
            if pair is not None and (got := pair(self.channel.chain, x1_hat, v_d)) is not None:
                extra, variance = got
            else:
                extra = self.channel.chain.noise_variance(0.0 if 0.0 > x1_hat else x1_hat)
        # What the tracker is told (a Reading): the sample, the scan, the gimbal's rate over
        # the period that just ended from its encoders (deg/period; this tick's angles kept
        # for the next and for the servo).
        qpd = None
        if self._quadrant and math.isfinite(meas.qpd_pan):
            qpd = (meas.qpd_pan, meas.qpd_tilt)
        encoder, (pan_q, tilt_q) = self._encoder, self._gimbal_qpos
        self._encoder_now_rad = pan, tilt = (  # encoder_rad, compiled, without its frame
            self.encoder_rad() if encoder is None else
            encoder(self._qpos_held, pan_q, tilt_q, self.servo.count_rad))
        pan_deg, tilt_deg = pan / DEG, tilt / DEG
        last_pan, last_tilt = self._encoder_deg
        self._encoder_deg = now = (pan_deg, tilt_deg)
        # Reading's fields in order (tuple.__new__: no Python frame for NamedTuple's __new__).
        reading = _new(Reading, (v_d, (psi_deg[0], psi_deg[1] if two else 0.0),
                                 (pan_deg - last_pan, tilt_deg - last_tilt), qpd, extra, False))
        supervisor = self.pointing.supervisor
        if variance is None:  # the chain's at v_d
            variance = self.channel.chain.noise_variance(0.0 if 0.0 > v_d else v_d)
        # The tracker's steady period and the controllers' command in one call where it is
        # compiled (Supervisor.compiled_period; None from it: not this period's path).
        compiled, action = supervisor.compiled_period, self.action
        if compiled is not None and action is None and (got := compiled(
                supervisor, reading, updated, applied, now, variance, saturated,
                self._rate_deg, k + 1, supervisor.period_plan)) is not None:
            decided, u, scan = got
            searching = False  # in TRACK or, after a divergence, FIT
            x_hat = decided.x_hat
        else:
            decided = supervisor.tick(reading, updated, applied, reading.gimbal_rate_deg, now,
                                      variance, saturated)
            u = scan = None
            searching = supervisor.searching
            # the trace's x (a user's kind: its x in the trace's layout; the controllers
            # still read the kind's own x through its axis_view, supervisor.command)
            x_hat = (decided.x_hat if self._trace_x is None
                     else self._trace_x(decided.x_hat))
        if timer is not None:
            timer.stop("estimator")
            timer.start("controller")
        if action is not None:
            u = list(map(float, action(self)))  # no comprehension frame
        elif u is None:
            u = supervisor.command(decided, self._rate_deg)
        if timer is not None:
            timer.stop("controller")
        if scan is None:
            scan = supervisor.scan_deg(k + 1)
        angles = (None if self._angle_columns is None else
                  (qpos.item(pan_q), qpos.item(tilt_q)))
        self._u_prev = u
        steer_out = self._steer_out
        if steer_out is not None:  # what follows, in one call (sim/tick_native.py)
            pan_dof, tilt_dof = self._rate_dof
            got = steer_out(  # its first six arguments bound in begin()
                rate_cmd[0], rate_cmd[1], scan[0], scan[1] if two else 0.0, two,
                self._block_held, pan, tilt, self._qvel_held, pan_dof, tilt_dof, row,
                self._pointing_index, x_hat, u, psi_deg, self.tracker.nis, updated, searching,
                supervisor.state, to_rad_s, angles)
            if got is not None:
                first_pan, second_pan, first_tilt, second_tilt = got
                stage = self.servo_command
                stage.first, stage.second = [first_pan, first_tilt], [second_pan, second_tilt]
                return
            # sent; the command stage's Python reference plans this tick
        elif self._send is not None:  # gimbal.send, compiled (sim/tick_native.py)
            self._send(*self._send_args, rate_cmd[0], rate_cmd[1], scan[0],
                       scan[1] if two else 0.0, two)
        else:
            send(self._ctrl, self.servo, self._act_rate, rate_cmd, self._act_scan, scan, two)
        self._steer_tail(row, rate_cmd, x_hat, u, psi_deg, updated, searching, angles)

    def _steer_tail(self, row, rate_cmd, x_hat, u, psi_deg, updated: bool, searching: bool,
                    angles) -> None:
        """The tick after the gimbal's send: the command stage's first Goal Velocities on the
        joints' rates, then the row's pointing columns (and the gimbal's angles, ``angles``)."""
        dof, qvel = self._rate_dof, self._qvel
        rates = (qvel.item(dof[0]), qvel.item(dof[1]))
        send_first(self._ctrl, self.servo_command, self._act_rate, self._encoder_now_rad, rates)
        values = pointing_values(x_hat, u, psi_deg, rate_cmd, rates, self.tracker.nis,
                                 updated, searching, self.two_axes, self._to_rad_s) + (
            self.pointing.supervisor.state,)
        if angles is not None:
            values += angles
        self._put(row, self._pointing_index, values)


#: End.tick as the class defined it (End._bind_tick).
_END_TICK = End.tick

#: How many numbers the trace reads of a tracker's x on two axes: [x1, pan's phi and its
#: change per period, tilt's and its change] (the shipped kinds' layout, sim/trace.py's
#: pointing_values and the compiled steer).
TWO_AXIS_TRACE_STATES = 5


def trace_layout(tracker, two_axes: bool):
    """On two axes, for a tracker whose x is shorter than the trace's layout
    (:data:`TWO_AXIS_TRACE_STATES`; docs/architecture.md's toy tracker keeps one axis's three
    numbers), the function that gives its x in that layout: its ``axis_view`` of each axis
    ([x1, phi, phidot, ...], the contract's), pan's three numbers then tilt's angle and rate.
    None where its x already has it (every shipped kind) or on one axis."""
    x = getattr(tracker, "x", None)
    if not two_axes or (x is not None and len(x) >= TWO_AXIS_TRACE_STATES):
        return None
    view = tracker.axis_view

    def laid_out(x):
        if len(x) >= TWO_AXIS_TRACE_STATES:
            return x
        pan, tilt = view(x, 0), view(x, 1)
        return np.array([pan[0], pan[1], pan[2], tilt[1], tilt[2]], dtype=float)

    return laid_out
