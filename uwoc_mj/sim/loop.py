"""The closed loop, where MuJoCo's control callback runs.

Once per control period, in the first physics step of the period, where MuJoCo calls the control
callback (between ``mj_step1``'s position and velocity stages and ``mj_step2``'s actuation and
integration), the loop ticks each robot's end (``sim/end.py``: the receiver's, then the
transmitter's when it carries a transceiver): each measures (its channel), runs its tracker (the
paper's EKF by default) with the scan angle read from its scan stage's encoder, runs its
controllers (or the search), sets its gimbal's velocity command and its scan stage's next angle,
and writes its columns of the trace row. The loop then updates the drift force and the occluders
and writes the row's time and hull poses. :meth:`ClosedLoop.step_tick` steps that one step as
``mj_step1``, the tick, ``mj_step2`` (the same step as ``mj_step`` with the tick as its
callback, without entering Python from MuJoCo) and :meth:`ClosedLoop.step_between_ticks` the
rest of the period (docs/performance.md): :meth:`ClosedLoop.run` steps with both, and so do
callers that step the physics themselves (the Gymnasium env). :meth:`ClosedLoop.tick_callback`
is the tick as a control callback, for a caller that must step with ``mj_step``.

Timing is eq. 6's: u_k, computed at tick k, changes the gimbal's rate from tick k+1 on (a
one-period computational delay), so phi changes over [k, k+1] by x3_k = x3_{k-1} + u_{k-1}.

The gimbal is the servo it models (``sim/gimbal.py``, ``[receiver.gimbal]``): the rate is
sent in whole velocity units (and the filter told the change that was sent), the trackers read
its angles in whole encoder counts, and the actuator gets the output shaft's rate after the
backlash; the true angle stays exact for the channel and the metrics. The servo's own
velocity loop gets the Goal Velocities that make the joint turn at that rate over the period
(``sim/servo_command.py``), the second written half a period after the tick.

Hooks, for callers that drive or watch the loop without reaching into it:

- :attr:`ClosedLoop.action`: a callable ``action(loop) -> u per axis`` that replaces the
  receiver's controllers and search (the Gymnasium environment's agent; the transmitter's
  end takes its own, ``loop.transmitter.action``); with
  :meth:`ClosedLoop.revise_command` a caller replaces the command of the tick just done.
- :attr:`ClosedLoop.before_tick` and :attr:`ClosedLoop.after_tick`: lists of
  ``hook(loop, k)`` called around each tick (after: its trace row is written).
- :attr:`ClosedLoop.timer`: an object with ``start(part)`` and ``stop(part)`` around the
  tick's parts ("channel", "estimator", "controller", "disturbance"), for ``uwoc-mj bench``;
  one whose ``whole`` is true has an end's compiled steering (``End._steer`` in one call,
  where it is bound) run and timed as one part, "steer" (the estimator, the controller and
  the command together), where another gets the Python reference's parts.

``mujoco.set_mjcb_control`` is process-wide: :func:`installed_callback` installs it only
after every model is compiled and always removes it.
"""

from __future__ import annotations

import contextlib
import math
import operator
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from uwoc_mj.errors import STOPS_PENDING, PhysicsUnstable, UserInputError, raise_pending_stop
from uwoc_mj.motion.drift import DriftContext, make_drift, pushed_body
from uwoc_mj.motion.hull import Waterline
from uwoc_mj.motion.vehicles import RX_HULL, TX_HULL, VEHICLES, Station, make_pilot
from uwoc_mj.scenario import Scenario
from uwoc_mj.shapes import DEG
from uwoc_mj.sim.end import End
from uwoc_mj.sim.gimbal import Servo
from uwoc_mj.sim.memory import memory_available
from uwoc_mj.sim.mujoco_log import capturing, untimed
from uwoc_mj.sim.occluders import Occluders
from uwoc_mj.sim.streams import Streams
from uwoc_mj.sim.tick_native import (
    Rows,
    across_stepper,
    hold,
    loop_ticker,
    period_stepper,
    put_function,
    row_checker,
    sway_stage,
    use_compiled_thrust,
    use_compiled_waterline,
    vehicle_stage,
)
from uwoc_mj.sim.trace import (
    COL,
    COLUMN,
    TRACE_COLUMNS,
    Trace,
    attitude_columns,
    attitude_function,
    attitude_python,
)
from uwoc_mj.sim.world import World, waterline

__all__ = ["COLUMN", "ClosedLoop", "FrameLog", "PhysicsUnstable", "TRACE_COLUMNS", "Trace",
           "check_memory", "installed_callback"]


@contextlib.contextmanager
def installed_callback(callback: Callable) -> Iterator[None]:
    """Install ``callback`` as MuJoCo's control callback; remove it whatever happens."""
    mujoco.set_mjcb_control(callback)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(None)


#: MuJoCo's warnings that mean it has reset the state (bad qpos, qvel or qacc) or zeroed a
#: non-finite control: the physics (or the controller) has blown up.
_UNSTABLE_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL")
#: Trace columns that must stay finite in every row of a healthy run.
_HUGE = 1e15
#: How far the scan stage reaches (its joint range, models/receiver/receiver.xml) and a margin
#: for the transmitter's own motion: the most the off-axis angle can change in a period on
#: top of twice the gimbal's rate limit.
_SCAN_REACH_RAD = 2 * 0.35
_JUMP_MARGIN_RAD = math.radians(10.0)
#: The row's time, transmitter and receiver position columns, as the tick writes them.
_TIME_POSITION = (COL.t_s, COL.tx_x_m, COL.tx_y_m, COL.tx_z_m, COL.rx_x_m, COL.rx_y_m,
                  COL.rx_z_m)
_EMISSION = (COL.tx_pointing_error_rad,)
_FINITE_COLUMNS = ("t_s", "d_m", "phi_rad", "v_d", "x1", "x1_hat", "phi_hat_rad", "u",
                   "gimbal_rate_cmd_rad_s", "gimbal_rate_rad_s", "tx_x_m", "tx_y_m", "tx_z_m")


def control_steps(s) -> int:
    """The control periods a run of scenario ``s`` has: its trace's rows when it completes."""
    return int(math.floor(s.duration_s / s.controller.period_s + 1e-9))


class ClosedLoop:
    """The scenario's ends (:attr:`receiver`, :attr:`transmitter`), disturbances and occluders
    around one world."""

    def __init__(self, world: World, streams: Streams | np.random.Generator | int,
                 trace_ticks: int | None = None) -> None:
        """The loop around ``world``; ``streams`` the run's named random streams
        (``sim/streams.py``), or the seed to spawn them from (an int, or a generator's).
        ``trace_ticks`` sizes the trace for that many control periods instead of the whole
        run's (a replay that stops early, ``uwoc-mj render --to-s``); the randomness is
        still drawn for the whole run, so those rows are the full run's, bit for bit."""
        s = world.scenario
        self.streams = streams = Streams.of(streams)
        m, ids = world.model, world.ids
        self.world = world
        self.period_s = s.controller.period_s
        self.n_ticks = control_steps(s)
        # Each robot's end (sim/end.py): the receiver's, and the transmitter's when it carries
        # a transceiver, each with its channels, servo, tracker and streams of its own.
        self.receiver = End.receiver(world, streams, self.n_ticks)
        self.transmitter = (End.transmitter(world, streams, self.n_ticks)
                            if s.topology.has_transceiver else None)
        self.ends = [e for e in (self.receiver, self.transmitter) if e is not None]
        self.two_axes = self.receiver.two_axes
        self.rate_limit_deg_per_period = self.receiver.rate_limit_deg_per_period
        #: The most the receiver's gimbal turns in a period, with the margin (_check_row).
        self._jump_limit_rad = 2.0 * self.rate_limit_deg_per_period * DEG + _JUMP_MARGIN_RAD
        self.disturbance = make_drift(s.transmitter.drift, DriftContext(
            model=m, tx_body=ids.tx_body, tx_qpos=ids.tx_qpos, tx_dof=ids.tx_dof,
            start_qpos=world.start_qpos, rng=streams("drift"), n_ticks=self.n_ticks,
            period_s=self.period_s,
            current_m_s=s.water.current_m_s, depth_m=s.water.surface_z_m,
            pilot=make_pilot(s.transmitter.vehicle, m, TX_HULL, self.period_s)))
        # A floating receiver whose vehicle keeps station itself (motion/vehicles.py).
        self.station = None
        if ids.rx_qpos >= 0 and VEHICLES.of(s.receiver.vehicle).keeps_station:
            self.station = Station(make_pilot(s.receiver.vehicle, m, RX_HULL, self.period_s),
                                   ids.rx_qpos, ids.rx_dof, world.start_qpos,
                                   self.disturbance.hull_water)
        self.occluders = Occluders(s, m, streams("bubbles"), self.n_ticks * self.period_s)
        self.waterline = waterline(world)  # the hulls at the surface (motion/hull.py)
        self._channels = [c for e in self.ends for c in (e.channel, e.data_channel)
                          if c is not None]
        # Views into MjData and ids, resolved once: the callback's hot path uses these.
        d = world.data
        self._data = d
        self._tx_pos = d.xpos[ids.tx_body]
        self._rx_pos = d.xpos[ids.rx_gimbal_body]
        # Each free hull's attitude (quaternion, body-frame rates) and its trace columns.
        self._hulls = [(d.qpos[q + 3: q + 7], d.qvel[v + 3: v + 6], attitude_columns(name))
                       for name, q, v in (("tx", ids.tx_qpos, ids.tx_dof),
                                          ("rx", ids.rx_qpos, ids.rx_dof)) if q >= 0]
        self._attitude = attitude_function()  # trace.write_attitude (sim/tick_native.py)
        if self._attitude is not attitude_python:  # the views' buffers held for the run
            self._hulls = [(hold(quat, False), hold(omega, False),
                            columns) for quat, omega, columns in self._hulls]
        self._put = put_function()  # the row's writes (sim/tick_native.py)
        self._sway = None  # the drift's compiled stage, resolved by begin()
        self._station = None  # the station's compiled stage, resolved by begin()
        self._whole = None  # the compiled period (step_period), resolved by begin()
        self._across = None  # the compiled step_across, resolved by begin()
        self.trace = Trace.empty(self.n_ticks if trace_ticks is None
                                 else max(0, min(self.n_ticks, int(trace_ticks))))
        self.error: BaseException | None = None
        #: Hooks (module docstring).
        self._action: Callable[[ClosedLoop], Sequence[float]] | None = None
        self.before_tick: list[Callable[[ClosedLoop, int], None]] = []
        self.after_tick: list[Callable[[ClosedLoop, int], None]] = []
        self.timer = None
        self.warning_log = None  # MuJoCo's warnings while run() steps (sim/mujoco_log.py)
        #: The whole of :meth:`_tick` in one call (tick_module.c's loop_tick) and its run's
        #: arguments, bound by begin() (:meth:`_bind_tick`), or None: its Python reference.
        self._native_tick = loop_ticker()
        self._tick_bound = None

    # ---- what a caller may change ------------------------------------------------------
    @property
    def action(self) -> Callable[[ClosedLoop], Sequence[float]] | None:
        """``action(loop) -> u per axis`` in place of the receiver's controllers and search."""
        return self._action

    @action.setter
    def action(self, action: Callable[[ClosedLoop], Sequence[float]] | None) -> None:
        self._action = action
        self.receiver.action = None if action is None else (lambda _end: action(self))

    def use_estimator(self, tracker) -> None:
        """Drive the receiver's gimbal with ``tracker`` (the trackers' interface) instead of
        the scenario's estimator; the scenario's controllers read its ``axis_view``."""
        self.receiver.use_tracker(tracker)

    def use_controller(self, controller) -> None:
        """Close the receiver's loop with ``controller`` (``command(x_hat)``, ``reset()``) on
        every axis; a command that is not one finite number stops the run with a
        UserInputError."""
        checked = _CheckedController(controller, self)
        self.receiver.use_controllers([checked] * self.receiver.n_axes)

    @property
    def servo(self) -> Servo:
        """The receiver's servos."""
        return self.receiver.servo

    def encoder_rad(self) -> tuple[float, float]:
        """The receiver's gimbal angles (pan, tilt) as its encoders read them (rad)."""
        return self.receiver.encoder_rad()

    @property
    def gimbal_rate_deg(self) -> tuple[float, ...]:
        """The receiver's rate command in force over the current period, per axis (deg per
        period)."""
        return self.receiver.rate_deg

    def revise_command(self, u: Sequence[float]) -> None:
        """Replace the command of the tick just done (and its trace row's u), before the next
        tick applies it."""
        u = list(map(float, u))  # no comprehension frame
        n = self.receiver.n_axes
        if len(u) != n:
            raise ValueError(f"expected {n} commands, got {len(u)}")
        self.receiver.revise(u)
        k = self.trace.rows - 1
        if k >= 0:
            row = self.trace.data[k]
            row[COL.u] = u[0]
            if self.two_axes:
                row[COL.u_tilt] = u[1]

    # ---- the tick ----------------------------------------------------------------------
    def tick_callback(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """The tick as MuJoCo's control callback, for a caller that steps the tick's physics
        step with ``mj_step`` (installed for that step only): the same step as
        :meth:`step_tick`."""
        self._tick()

    def _tick(self) -> None:
        bound = self._tick_bound  # what follows in one call (tick_module.c's loop_tick)
        if bound is not None and self._native_tick(self, bound):
            return
        if self.error is not None or self.trace.rows >= len(self.trace.data):
            return
        try:
            k = self.trace.rows
            for hook in self.before_tick:
                hook(self, k)
            self._check_row(self._control_period(self._check_stable()))
            for hook in self.after_tick:
                hook(self, k)
        except BaseException as error:  # noqa: BLE001 - re-raised by run() outside MuJoCo
            self.error = error

    def _check_stable(self) -> float:
        """Has MuJoCo reset the state since the run started, or time gone backwards? Returns
        MuJoCo's time (s; one read of a bound property, for the row too)."""
        counts = self._warning_counts.tolist()  # MuJoCo's counters, read once
        if any(self._unstable_counts(counts)):
            name = next(name for name, i in self._warnings if counts[i])
            said = self.warning_log.last() if self.warning_log is not None else None
            raise PhysicsUnstable(
                self.last_good_time_s(), f"MuJoCo {name}: {_WARNING_TEXT[name]}"
                + (f"; MuJoCo: {said[0]}" if said else ""),
                mujoco_time_s=said[1] if said else None)
        time_s = self._data.time
        if not math.isfinite(time_s) or time_s < self._last_row[0]:
            raise PhysicsUnstable(self.last_good_time_s(),
                                  f"simulated time went from {self.last_good_time_s():.3f} s "
                                  f"to {time_s:.3f} s")
        return time_s

    def _check_row(self, row) -> None:
        """After a tick: its row (``row``, as :meth:`_control_period` wrote it) must have
        its state, estimate and command finite and not huge (an estimate running away to
        1e300 overflows every metric); if not, drop the row."""
        k = self.trace.rows - 1
        checked = self._row_checked  # a row that passes, in one call (tick_native)
        if checked is not None and (last := checked(
                row, self._check_index, _HUGE, self._last_row, self._turn_limit_rad, k)):
            self._last_row = last
            return
        values = self._rows.take(row, self._check_index)  # one read, as floats
        off_axis = values.pop()  # the rest: the columns that must be finite
        # Each |v| is at most their sum (a float sum of non-negatives only grows), so a sum
        # below the bound clears them all; nan or inf makes the sum fail it.
        bad = ([] if sum(map(abs, values)) < _HUGE else
               [TRACE_COLUMNS[i] for i, v in zip(self._finite_index, values, strict=True)
                if not abs(v) < _HUGE])
        if bad:
            self.trace.data[k] = math.nan
            self.trace.rows = k
            raise PhysicsUnstable(self.last_good_time_s(),
                                  f"non-finite or huge {', '.join(bad)}: the estimate or the "
                                  "command ran away", loop=True)
        if k:  # faster than the actuator can turn it: the integration has gone unstable
            limit = self._jump_limit_rad
            turned = abs(off_axis - self._last_row[1])
            if turned > limit + _SCAN_REACH_RAD:
                self.trace.data[k] = math.nan
                self.trace.rows = k
                raise PhysicsUnstable(
                    self.last_good_time_s(),
                    f"the receiver turned {math.degrees(turned):.0f} deg in one control period, "
                    f"more than its gimbal and scan stage can ({math.degrees(limit):.0f} deg): "
                    "the physics is unstable (a smaller physics.timestep_s helps)")
        self._last_row = (values[0], off_axis)

    def last_good_time_s(self) -> float:
        """Simulated time of the last trace row (0 before the first)."""
        k = self.trace.rows
        return float(self.trace.data[k - 1, COL.t_s]) if k else 0.0

    def failed_at_s(self) -> float:
        """Simulated time of the control period a stopped run did not finish (the row after
        the last kept): the tick it failed in."""
        return self.trace.rows * self.period_s

    @property
    def sim_time_s(self) -> float:
        """Simulated time reached: MuJoCo's clock, or, for a run that stopped part way (a
        blow-up, Ctrl-C, any error: :attr:`error`), the time of its last trace row, so that
        what it reports describes exactly the rows it kept."""
        if isinstance(self.error, PhysicsUnstable):
            return self.error.time_s
        if self.error is not None:
            return self.last_good_time_s()
        return float(self.world.data.time)

    def _control_period(self, time_s: float):
        # Views into MjData (resolved once in __init__); this is the hot path of the callback.
        # time_s: MuJoCo's time (the tick does not move it). Returns the row it wrote (the
        # trace's row cursor on it where compiled, sim/tick_native.py's Rows).
        k = self.trace.rows
        rows = self._rows
        if rows.data is not self.trace.data:  # a trace put in place since begin()
            self._rows = rows = Rows(self.trace.data)
        row = rows.cursor
        if row is None:
            row = self.trace.data[k]
        else:
            rows.seek(row, k)
        timer = self.timer
        self.waterline.tick(self._data, k * self.period_s)
        meas = self.receiver.tick(k, row, timer)
        if self.transmitter is not None:  # on the same geometry, before the occluders move
            self.transmitter.tick(k, row)
            self._put(row, _EMISSION, (meas.theta_rad,))  # the downlink's emission angle
        if self.disturbance.active or self.station is not None:
            if timer is not None:
                timer.start("disturbance")
            # The drift's apply, compiled (sim/tick_native.py; False: left to the drift), or
            # the drift's own; k * period: exact, unlike d.time.
            if (self._sway is None or self._sway(k * self.period_s) is False) and \
                    self.disturbance.active:
                self.disturbance.apply(k, k * self.period_s, self._data)
            if self.station is not None and (self._station is None or
                                             self._station(k * self.period_s) is False):
                self.station.apply(k, k * self.period_s, self._data)
            if timer is not None:
                timer.stop("disturbance")
        if self.occluders.active:
            self.occluders.update((k + 1) * self.period_s, self._data)  # for the next ray cast
            if self.occluders.plumes:  # the bubbles moved (without, spheres stay begin()'s)
                for channel in self._channels:
                    channel.spheres = self.occluders.spheres
        self._put(row, _TIME_POSITION, (time_s, *self._tx_pos.tolist(),
                                        *self._rx_pos.tolist()))
        attitude = self._attitude
        for quat, omega, columns in self._hulls:
            attitude(row, columns, quat, omega)
        self.trace.rows = k + 1
        return row

    def begin(self) -> None:
        """Back to the start: world, tracker, controllers, disturbances, scan, trace. :meth:`run`
        calls it; a caller that steps the physics itself (the Gymnasium env) calls it first."""
        m, d = self.world.model, self.world.data
        self.world.reset()
        self.waterline.reset()
        self.disturbance.reset()
        self.disturbance.begin(d)
        # The wrench where the drift's apply puts it: the hull, or a vehicle's welded body
        # that carries its mass (drift.pushed_body; fresh13 moved apply's, not this).
        self._sway = sway_stage(self.disturbance, d, pushed_body(m, self.world.ids.tx_body))
        for pilot in (getattr(self.disturbance, "pilot", None),
                      None if self.station is None else self.station.pilot):
            use_compiled_thrust(pilot)  # a thruster pilot's period in one call
        if self._sway is None:  # a thruster vehicle's whole period in one call
            self._sway = vehicle_stage(self.disturbance, d)
        self._station = None
        if self.station is not None:
            self.station.begin(d)
            self._station = vehicle_stage(self.station, d)
        if self.occluders.active:
            self.occluders.place(0.0, d)
            for channel in self._channels:
                channel.spheres = self.occluders.spheres
        for end in self.ends:
            end.begin()
        mujoco.mj_forward(m, d)
        self.trace.rows, self.error = 0, None
        self._warning_counts = d.warning.number  # a view: MuJoCo's counts as they change
        self._warnings = [(name, int(getattr(mujoco.mjtWarning, name)))
                          for name in _UNSTABLE_WARNINGS]
        #: The unstable warnings' counts out of all of MuJoCo's, as a tuple.
        self._unstable_counts = operator.itemgetter(*(i for _, i in self._warnings))
        self._finite_index = np.array([COLUMN[name] for name in _FINITE_COLUMNS])
        #: The checked columns and the off-axis angle (_check_row), read in one take.
        self._check_index = (*map(int, self._finite_index), COL.off_axis_rad)
        self._rows = Rows(self.trace.data)  # the rows as the tick writes them
        #: step_period in one call (sim/tick_native.py), or None: its Python reference.
        self._whole = self._period_stepper()
        #: step_across in one call (the same world's compiled stepping), or None.
        self._across = across_stepper(self._whole)
        #: The last accepted row's time and off-axis angle (before the first: none).
        self._last_row = (-math.inf, math.nan)
        #: _check_row's test of a row that passes it, compiled (None: not built), and the
        #: turn it allows a period.
        self._row_checked = row_checker()
        self._turn_limit_rad = self._jump_limit_rad + _SCAN_REACH_RAD
        use_compiled_waterline(self.waterline)  # its steady period in one call
        self._tick_bound = self._bind_tick()

    def _bind_tick(self) -> tuple | None:
        """What the compiled :meth:`_tick` (``loop_tick``) takes that holds for the run, in
        its order (``L_*`` in tick_module.c), or None where it does not stand in: not built
        (or built against other MuJoCo headers: it reads MjData itself), a method it stands
        for replaced (on the loop, in a subclass or on the class since it was defined:
        :data:`_TICK_METHODS`), the waterline's tick replaced, the row's writes (``_put``)
        replaced, or the row's checks or attitudes in Python."""
        if self._native_tick is None or self._row_checked is None:
            return None
        own = vars(self)
        for name, method in _TICK_METHODS.items():
            if name in own or getattr(type(self), name) is not method:
                return None
        w = self.waterline
        if ("tick" in vars(w) or type(w).tick is not _WATERLINE_TICK
                or self._attitude is attitude_python or self._put is not put_function()):
            return None
        m, d, ids = self.world.model, self._data, self.world.ids
        return (d._address, d, m.nbody, ids.tx_body, ids.rx_gimbal_body, self.period_s,
                tuple(i for _, i in self._warnings), w, w.tick, self.receiver,
                self.transmitter, _EMISSION, self.disturbance, self._sway, self.station,
                self._station, self.occluders, self._channels, _TIME_POSITION,
                tuple(self._hulls), self._row_checked, self._check_index, _HUGE,
                self._turn_limit_rad)

    def run(self, progress: Callable[[ClosedLoop], None] | None = None,
            chunk_s: float = 1.0, frames: FrameLog | None = None,
            max_ticks: int | None = None) -> Trace:
        """Step the physics through every control period, in chunks of ``chunk_s``.

        ``progress`` is called after each chunk; ``frames`` (if given) records the state at
        its frame rate. An exception (or Ctrl-C) stops the run at once, kept in :attr:`error`;
        the trace keeps the rows done so far and the exception propagates. A physics blow-up raises
        :class:`PhysicsUnstable`. ``max_ticks`` stops after that many control periods (the
        same rows, bit for bit, as the start of a full run: the randomness is drawn for all).
        """
        m, d = self.world.model, self.world.data
        self.begin()
        ticks = len(self.trace.data) if max_ticks is None else min(len(self.trace.data),
                                                                    max_ticks)
        total = ticks * self.world.steps_per_period
        chunk = max(1, int(round(chunk_s / m.opt.timestep)))
        stops = set(range(chunk, total, chunk)) | {total}
        frame_steps = set()
        if frames is not None:
            frame_steps = {int(s) for s in frames.frame_steps(m.opt.timestep, total)}
            stops |= frame_steps
            if 0 in frame_steps:
                frames.record(d, self.occluders.spheres)
        # No MUJOCO_LOG.TXT, MuJoCo's words kept; MuJoCo's profiling timer off (nothing reads
        # MjData.timer; a tenth of a bare step's time here: sim/mujoco_log.py).
        with capturing() as self.warning_log, untimed():
            try:
                self._step(progress, frames, total, chunk, stops, frame_steps)
            except BaseException as error:  # Ctrl-C between ticks, say: the run stopped
                if self.error is None:
                    self.error = error
                raise
        return self.trace

    def _step(self, progress, frames, total, chunk, stops, frame_steps) -> None:
        d = self.world.data
        # The physics step that carries a control tick (the first of each period) is step_tick:
        # mj_step split where MuJoCo calls the control callback: mj_step1 (position and
        # velocity stages), the tick, mj_step2 (actuation, acceleration, integration). The
        # same step as mj_step with the tick installed as the callback (tested bit for bit),
        # without the callback's cost of entering Python from C, and the other steps pay
        # nothing for it (docs/performance.md).
        period = self.world.steps_per_period
        step_tick, step_period = self.step_tick, self.step_period
        done = 0
        for stop in sorted(s for s in stops if 0 < s <= total):
            while done < stop:
                if done % period == 0:
                    if done + period <= stop:  # the whole period
                        if step_period():
                            done += period
                            continue
                        done += 1  # the tick failed: no further step
                        break
                    step_tick()
                    done += 1
                    if self.error is not None:  # the tick failed: no further step
                        break
                else:
                    phase = done % period
                    step_to = min(stop, done - phase + period)
                    self.step_between_ticks(phase, phase + step_to - done)
                    done = step_to
            if self.error is None:  # a blow-up after the last tick of the chunk
                try:
                    self._check_stable()
                except PhysicsUnstable as error:
                    self.error = error
            if self.error is not None:
                raise self.error
            if STOPS_PENDING:  # a stop whose raise Python swallowed (errors.py)
                raise_pending_stop()
            if stop in frame_steps:
                frames.record(d, self.occluders.spheres)
            if progress is not None and (stop % chunk == 0 or stop == total):
                progress(self)

    def step_period(self) -> bool:
        """A whole control period: :meth:`step_tick`, then, unless the tick failed (False:
        its error in :attr:`error`, no further step), :meth:`step_between_ticks` for the
        rest of the period. Compiled where it can be (``sim/tick_native.py``'s
        ``period_stepper``: MuJoCo's own functions called from C, the same steps bit for bit,
        tests/test_stepper.py); these methods are its reference, and it is not used when
        one of them is replaced (:meth:`_period_stepper`)."""
        whole = self._whole
        if whole is not None:
            return whole(self._tick, self)
        self.step_tick()
        if self.error is not None:
            return False
        self.step_between_ticks(1, self.world.steps_per_period)
        return True

    def step_across(self) -> None:
        """The rest of a control period after its tick (:meth:`step_between_ticks` from 1),
        then the physics step that carries the next tick (:meth:`step_tick`): the Gymnasium
        task's step, between whose calls the agent acts (``api/env.py``). An error in the
        tick is kept in :attr:`error` for the caller to raise, as :meth:`step_tick` keeps
        it. Compiled where :meth:`step_period` is (``tick_native.across_stepper``, the same
        steps bit for bit, tests/test_stepper.py); these methods are its reference."""
        across = self._across
        if across is not None:
            across(self._tick, self)
            return
        self.step_between_ticks(1, self.world.steps_per_period)
        self.step_tick()

    #: The methods the compiled period stands for (:meth:`step_period`).
    _PERIOD_METHODS = ("step_tick", "step_between_ticks", "_send_second")

    def _period_stepper(self):
        """The compiled period for this world (``tick_native.period_stepper``), or None
        where it is not built or a method it stands for is replaced (on the loop or in a
        subclass: a caller that wraps ``_send_second``, say, gets it called)."""
        for name in self._PERIOD_METHODS:
            if name in vars(self) or getattr(type(self), name) is not getattr(ClosedLoop, name):
                return None
        seconds = [goal for goal in (end.second_goal for end in self.ends) if goal is not None]
        return period_stepper(self.world.model, self.world.data, self.world.steps_per_period,
                              self.receiver.servo_command.switch_step, seconds)

    def step_tick(self) -> None:
        """The physics step that carries the next tick: ``mj_step1`` (position and velocity
        stages), the tick, ``mj_step2`` (actuation, acceleration, integration), where
        ``mj_step`` would call the control callback; an error in the tick is kept in
        :attr:`error` for the caller to raise, as a callback's would be."""
        m, d = self.world.model, self.world.data
        mujoco.mj_step1(m, d)
        self._tick()
        mujoco.mj_step2(m, d)

    def step_between_ticks(self, start: int, stop: int) -> None:
        """Physics steps ``start`` to ``stop`` (exclusive; 0 < start) of a control period,
        with no callback: the servos get their second Goal Velocities at the command stage's
        step (``sim/servo_command.py``)."""
        m, d = self.world.model, self.world.data
        switch = self.receiver.servo_command.switch_step
        if start <= switch < stop:
            if switch > start:
                mujoco.mj_step(m, d, switch - start)
            self._send_second()
            start = switch
        if stop > start:
            mujoco.mj_step(m, d, stop - start)

    def _send_second(self) -> None:
        if self.trace.rows == 0 or self.error is not None:
            return
        for end in self.ends:
            end.send_second()


#: The methods the compiled tick stands for, as the class defined them (ClosedLoop._bind_tick).
_TICK_METHODS = {name: getattr(ClosedLoop, name)
                 for name in ("_check_stable", "_control_period", "_check_row")}
#: The waterline's tick as its class defined it.
_WATERLINE_TICK = Waterline.tick


class _CheckedController:
    """A user's controller object, its every command checked to be one finite number."""

    def __init__(self, controller, loop: ClosedLoop) -> None:
        self.controller, self.loop = controller, loop

    def reset(self) -> None:
        self.controller.reset()

    def command(self, x_hat) -> float:
        u = self.controller.command(x_hat)
        got = f"{u!r}"
        try:  # one number of any type, or a sequence or array holding exactly one
            values = np.asarray(u, dtype=float)
            value = float(values.reshape(())) if values.size == 1 else None
            if value is None:
                got += f" ({values.size} numbers)"
        except (TypeError, ValueError):
            value = None
            got += f" (a {type(u).__name__})"
        if value is None or not math.isfinite(value):
            raise UserInputError(
                f"controller_object {type(self.controller).__name__}: its command(x_hat) "
                f"returned {got} at t = {self.loop.trace.rows * self.loop.period_s:.3f} s: "
                "expected one finite number (u, deg per period per period; a list or array "
                "of one number is taken as it)")
        return value


_WARNING_TEXT = {
    "mjWARN_BADQPOS": "non-finite or huge position, state reset",
    "mjWARN_BADQVEL": "non-finite or huge velocity, state reset",
    "mjWARN_BADQACC": "non-finite or huge acceleration, state reset",
    "mjWARN_BADCTRL": "non-finite control command",
}


@dataclass
class FrameLog:
    """The model's qpos sampled at ``fps`` during a run, for videos and recordings.

    Sampling splits ``mj_step`` calls at frame times; MuJoCo steps the same either way, so a
    run with frames has the same trace, bit for bit, as one without. Frames are taken from
    ``from_s`` to ``to_s`` (s, both included; the frame times stay those of a log from t = 0).
    """

    fps: float
    from_s: float = 0.0
    to_s: float = math.inf
    times: list[float] = field(default_factory=list)
    qpos: list[np.ndarray] = field(default_factory=list)
    mocap_pos: list[np.ndarray] = field(default_factory=list)  # obstacles
    #: Bubbles (centres (n, 3), radii (n,)) as the channel saw them, one pair per frame.
    spheres: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)

    def frame_steps(self, timestep_s: float, total_steps: int) -> np.ndarray:
        """Step counts (after that many steps) at which frames are taken: those of a log from
        t = 0 on a grid of 1/fps, from ``from_s`` to ``to_s``."""
        n = int(math.floor(total_steps * timestep_s * self.fps + 1e-9)) + 1
        steps = np.unique(np.rint(np.arange(n) / (self.fps * timestep_s)).astype(int))
        if self.from_s <= 0 and self.to_s == math.inf:
            return steps
        times = steps * timestep_s
        return steps[(times >= self.from_s - 1e-9) & (times <= self.to_s + 1e-9)]

    def record(self, data: mujoco.MjData,
               spheres: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        self.times.append(float(data.time))
        self.qpos.append(data.qpos.copy())
        self.mocap_pos.append(data.mocap_pos.copy())
        self.spheres.append(spheres if spheres is not None else (np.zeros((0, 3)), np.zeros(0)))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (n,), qpos (n, nq))."""
        return np.asarray(self.times), np.asarray(self.qpos)

    def mocap_array(self) -> np.ndarray:
        """mocap body positions (n, nmocap, 3): where the obstacles were."""
        return np.asarray(self.mocap_pos)


def memory_needed_bytes(s: Scenario, frame_rate: float | None = None, nq: int = 24,
                        window_s: tuple[float, float] | None = None) -> int:
    """About how much memory a run of ``s`` holds at once: the trace and the randomness drawn
    up front (one row per control period), the frames if sampled, and metrics' copies.

    ``window_s`` (from, to; s) is a replay's (``uwoc-mj render --from-s --to-s``): the trace
    up to ``to`` and the frames inside the window, the randomness still the whole run's."""
    ticks = int(math.floor(s.duration_s / s.controller.period_s + 1e-9))
    start_s, end_s = 0.0, s.duration_s
    if window_s is not None:
        start_s, end_s = max(0.0, window_s[0]), min(s.duration_s, window_s[1])
    traced = min(ticks, int(math.floor(end_s / s.controller.period_s + 1e-9)) + 1)
    # trace and its copies (two per column), and noise/fading/forces drawn for every period
    need = traced * len(TRACE_COLUMNS) * 2 * 8 + ticks * 10 * 8
    if frame_rate:
        frames = max(0, int(math.floor(end_s * frame_rate + 1e-9))
                     - int(math.ceil(start_s * frame_rate - 1e-9)) + 1)
        mocap = len(s.obstacles) + 2 * len(s.bubble_plumes) * 500  # bubbles: an upper bound
        need += frames * ((nq + 3 * mocap + 1) * 8 * 2 + 250)  # lists of arrays, then stacked
    return need


def check_memory(s: Scenario, where: str, frame_rate: float | None = None,
                 window_s: tuple[float, float] | None = None) -> None:
    """Refuse, up front and with the numbers, a run that would need more memory than this
    process may take: the machine's free memory, or less where its cgroup or its ulimits
    say so (sim/memory.py). ``window_s`` counts a replay's window (memory_needed_bytes)."""
    need = memory_needed_bytes(s, frame_rate, window_s=window_s)
    have, what = memory_available()
    if have is not None and need > have:
        ticks = int(math.floor(s.duration_s / s.controller.period_s + 1e-9))
        raise UserInputError(
            f"{where}: duration_s: this run needs about {need / 2**30:.1f} GiB of memory "
            f"({ticks} control steps{' and its frames' if frame_rate else ''}), {what} "
            f"{have / 2**30:.1f} GiB available; expected a shorter duration_s or a "
            "longer controller.period_s")
