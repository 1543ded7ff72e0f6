"""The closed loop's compiled per-tick helpers (``servo_command.c``, ``tick_module.c``), built
with the package into ``uwoc_mj.sim._tick``.

Why C: the servo command stage (``sim/servo_command.py``, ``ServoCommand.plan``) is some 30
float operations an axis spread over five small Python functions, about a fifth of the
Python bytecodes a control period executes (``benchmarks/tick_bytecodes.py``); a trace row's
measurement and pointing columns are 30-odd single-element writes into a numpy row, and a
hull's attitude columns its Euler angles from the quaternion. The C
does the stage's operations in the same order (no fused multiply-adds), so its Goal
Velocities and state are the Python reference's bit for bit (tests/test_tick_native.py),
``put`` writes the same floats and ``attitude`` the same angles (CPython's ``math.atan2``
written out), ``first`` the stage's first Goal Velocities into ``ctrl`` as
``servo_command.send_first`` writes them, and ``sway`` the sway drift's wrench on the default
hull with the operations of ``motion/drift.py``'s ``sway_reference`` and
``motion/vehicles.py``'s ``IdealPilot.track`` (tests/test_tick_native.py), and ``thrust``
a thruster pilot's period (``ThrusterPilot``'s track, hold_attitude and allocation,
tests/test_vehicle_floats.py), ``vehicle`` a thruster vehicle's whole period (the sway or
waves drift's or the station's apply with its pilot and the water it writes,
tests/test_vehicle_floats.py), and ``step_period`` a whole control period's physics with
the tick (``stepper.c``: MuJoCo's own ``mj_step1``, ``mj_step2`` and ``mj_step`` called from
C where the loop's Python called them through the binding, tests/test_stepper.py). The
trace's rows reach those helpers through one cursor on the trace (:class:`Rows`), its buffer
held for the run (tests/test_held_buffers.py). Nothing is compiled at run time.

Without the build the loop uses the Python reference of each (the same numbers, slower), as
the receivers' responses do (``optics/receivers_native.py``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import mujoco

from uwoc_mj.motion import native
from uwoc_mj.motion.drift import Drift, PathDrift, SwayDrift, WavesDrift
from uwoc_mj.motion.vehicles import Station, ThrusterPilot
from uwoc_mj.optics.channel_native import mujoco_address
from uwoc_mj.resources import build_command, optional_extension

#: The extension module built from servo_command.c and tick_module.c.
MODULE = "uwoc_mj.sim._tick"
#: servo_command.c's layout (uwoc_servo_layout) and its count of the stage's numbers.
LAYOUT = 1
N_PARAMS = 8
#: tick_module.c's UWOC_TICK_VERSION: its functions and their arguments (rows, path,
#: step_period, step_across and the rest), checked once when the module loads, so that no
#: function needs its own test of whether the build has it.
VERSION = 5

_loaded: dict[str, object] = {}


def module():
    """The compiled module, or None when it is not built or was built from another
    servo_command.c or tick_module.c (loaded once)."""
    return optional_extension(_loaded, MODULE, {"layout": LAYOUT, "n_params": N_PARAMS,
                                                "version": VERSION})


def missing() -> str | None:
    """None where :func:`module` loads; else why not (not built, or built from another
    servo_command.c or tick_module.c) and the command that builds it."""
    if module() is not None:
        return None
    return _loaded.get("problem") or f"{MODULE} is not built: run {build_command()}"


def hold(array, writable: bool = True):
    """``array`` (a float64, C-contiguous numpy array: MjData's, a stage's block) bound once
    for the compiled helpers (``hold`` in ``tick_module.c``): a capsule that owns the
    array's buffer, which every array argument of this module's helpers takes in the array's
    place, so that a call acquires no buffer (numpy builds the format string at each
    acquisition, about 125 instructions); ``array`` itself when the module is not built (the
    Python references take only arrays). The capsule keeps ``array`` alive while it lives
    (numpy's reference check then refuses a resize; one with ``refcheck=False`` it would not
    stop: ``py_buffer.h``; held arrays are never resized)."""
    found = module()
    return array if found is None else found.hold(array, writable)


def put_python(row, index: tuple[int, ...], values) -> None:
    """``row[index[i]] = values[i]`` for each i: the reference of the compiled ``put``."""
    for i, v in zip(index, values, strict=True):
        row[i] = v


def put_function():
    """The compiled ``put`` when built, else :func:`put_python`."""
    found = module()
    return put_python if found is None else found.put


def take_python(row, index: tuple[int, ...]) -> list[float]:
    """``row``'s values at ``index`` as floats: the reference of the compiled ``take``."""
    return row.take(index).tolist()


class Rows:
    """The trace's rows as the tick writes them: row k of ``data`` as the compiled helpers
    take it, a row cursor (``rows`` in ``tick_module.c``: ``data``'s buffer held once for the
    run, ``seek(cursor, k)`` moves it onto row k), so that a tick makes no numpy view and its
    helpers acquire no buffer; without the build ``cursor`` is None and the tick writes the
    numpy row (the Python references). ``take(row, index)`` reads a row's values at
    ``index`` (a tuple of ints) as floats, numpy's ``row.take(index).tolist()``. The cursor
    keeps ``data`` alive, and writes where ``data``'s memory was when it was made: a trace
    is never resized in place."""

    def __init__(self, data) -> None:
        found = module()
        self.data = data
        self.cursor = None if found is None else found.rows(data)
        self.seek = None if found is None else found.seek
        self.take = take_python if found is None else found.take

    def at(self, k: int):
        """Row ``k`` (0 <= k < rows) for writing: the cursor moved onto it (a row an earlier
        call gave is then this one too), or the numpy row."""
        if self.cursor is None:
            return self.data[k]
        self.seek(self.cursor, k)
        return self.cursor


def sway_stage(drift, data: mujoco.MjData, body: int) -> Callable[[float], None] | None:
    """The compiled ``sway`` for ``drift``'s period at time t (``stage(t)`` in place of
    ``drift.apply(k, t, data)``: the same wrench into ``data.xfrc_applied[body]``, the
    body that carries the hull's wrench, ``drift.pushed_body``: the hull, or a vehicle's
    welded body), when ``drift`` is a :class:`~uwoc_mj.motion.drift.SwayDrift` on the ideal pilot
    (``SwayDrift.ideal_terms``) and the module is built; the compiled ``waves`` likewise for
    a :class:`~uwoc_mj.motion.drift.WavesDrift` (the medium's velocity too; ``stage(t)`` is
    False when that period is left to ``drift.apply``) and the compiled ``path`` for a
    :class:`~uwoc_mj.motion.drift.PathDrift`; else None. Call after
    ``drift.begin(data)`` (its views of ``data``)."""
    found = module()
    if found is None or type(drift) not in (SwayDrift, WavesDrift, PathDrift):
        return None
    terms = drift.ideal_terms()
    if terms is None:
        return None
    # The arrays' buffers held for the run: the hull's views, the medium's velocity (the
    # model's), the drift's wrench (made once, written in place) and the hull's wrench slot.
    wrench, xfrc = found.hold(drift.wrench, True), found.hold(data.xfrc_applied[body], True)
    position = found.hold(drift.position_m, False)
    if type(drift) is PathDrift:
        terms, polyline = terms
        return functools.partial(found.path, position, found.hold(drift.velocity_m_s, False),
                                 wrench, xfrc, terms, found.hold(polyline, False))
    if type(drift) is WavesDrift:  # False when it leaves a period to drift.apply
        return functools.partial(found.waves, position, found.hold(drift._wind, True), wrench,
                                 xfrc, terms)
    return functools.partial(found.sway, position, found.hold(drift.velocity_m_s, False),
                             wrench, xfrc, terms)


def loop_ticker():
    """The compiled ``loop_tick`` (``ClosedLoop._tick`` whole, tests/test_tick_whole.py),
    or None when the module is not built or was built against other MuJoCo headers than
    the loaded library's (it reads MjData's time, warnings and positions itself)."""
    found = module()
    if found is None or found.mujoco_version != mujoco.mj_version():
        return None
    return found.loop_tick


def row_checker():
    """The compiled ``row_checked`` (``ClosedLoop._check_row``'s test of a row that passes
    it, tests/test_tick_native.py), or None when the module is not built."""
    found = module()
    return None if found is None else found.row_checked


def use_compiled_waterline(waterline) -> None:
    """Give a :class:`~uwoc_mj.motion.hull.Waterline` its compiled steady period (its
    ``steady``: the module's ``waterline``, every hull's fraction as it holds it and none
    leaving the water, in one call) when the module is built, else None (its tick as
    written)."""
    found = module()
    waterline.steady = None if found is None else found.waterline
    waterline.hold = None if found is None else found.hold
    waterline._rows_of = None  # its rows and steady's arguments bound at its next tick


def use_compiled_thrust(pilot) -> None:
    """Give a :class:`~uwoc_mj.motion.vehicles.ThrusterPilot` its compiled period (its
    ``compiled``: the module's ``thrust`` on ``pilot.block()``, track, hold_attitude and
    finish's allocation in one call, the same numbers) when the module is built and MuJoCo's
    ``mju_quat2Mat`` and ``mju_subQuat`` can be called from C (``optics/channel_native.py``),
    else None (its methods compute the period); any other pilot is left as it is. Call after
    ``make_pilot`` (its period)."""
    if type(pilot) is not ThrusterPilot:
        return
    found = module()
    quat2mat, subquat = mujoco_address("mju_quat2Mat"), mujoco_address("mju_subQuat")
    pilot.compiled = (None if found is None or quat2mat is None or subquat is None else
                      functools.partial(found.thrust, pilot.block(), quat2mat, subquat))
    pilot.hold = None if pilot.compiled is None else found.hold


#: motion/native.py's slot layout as tick_module.c's ``vehicle`` writes it: (SLOT_T0,
#: SLOT_WATER_V, SLOT_WATER_A, SLOT_THRUST, SLOT_WAVES, SLOT).
_VEHICLE_SLOT = (0, 1, 4, 7, 13, 19)


def _floats_only(values: tuple) -> bool:
    return all(type(v) is float for v in values)


def vehicle_stage(hull, data: mujoco.MjData) -> Callable[[float], bool] | None:
    """The compiled ``vehicle`` for a thruster vehicle's period at time t (``stage(t)`` in
    place of ``hull.apply(k, t, data)``, the same numbers into the same places: the pilot's
    thrust and water in ``data.userdata``, its integrals and forces, and a drift's wrench,
    ``xfrc_applied`` and the medium's velocity; False when that period is left to
    ``hull.apply``), when ``hull`` is a :class:`~uwoc_mj.motion.drift.SwayDrift` or
    :class:`~uwoc_mj.motion.drift.WavesDrift`, or a :class:`~uwoc_mj.motion.vehicles.Station`
    whose water is such a drift's or another whose water holds for the run (not the
    current drift's), and its pilot a :class:`~uwoc_mj.motion.vehicles.ThrusterPilot` given
    its compiled period (:func:`use_compiled_thrust`), its keys floats; else None (the
    Python computes it). What holds for the run is read here: the drift's keys, the start,
    the water (``hull_water``, the same at every t for these kinds), the pilot's arrays and
    its list of integrals (kept in place by its ``reset``). Call after
    :func:`use_compiled_thrust` and ``hull.begin(data)``."""
    found = module()
    pilot = getattr(hull, "pilot", None)
    if (found is None or type(pilot) is not ThrusterPilot or pilot.compiled is None
            or (native.SLOT_T0, native.SLOT_WATER_V, native.SLOT_WATER_A, native.SLOT_THRUST,
                native.SLOT_WAVES, native.SLOT) != _VEHICLE_SLOT):
        return None
    if type(hull) is Station:
        water_of = getattr(hull.hull_water, "__func__", None)
        if water_of not in (Drift.hull_water, WavesDrift.hull_water):
            return None
        mode, terms, holding = 0, tuple(hull.start.tolist()), True
        drift_arrays: tuple = (None, None, None)
    elif type(hull) in (SwayDrift, WavesDrift) and hull.pilot is pilot:
        c = hull.config
        if type(hull) is SwayDrift:
            mode, terms = 1, (*hull._start_xyz, *c.amplitude_m, c.period_s)
        else:
            mode, terms = 2, (c.height_m, c.wave_period_s, c.direction_deg, hull._k,
                              hull.depth_m, *hull._current)
        holding = bool(hull.holds_attitude)
        drift_arrays = (found.hold(hull.wrench, True), found.hold(hull._xfrc, True),
                        found.hold(hull._wind, True))
    else:
        return None
    v, a, waves = hull.hull_water(0.0)
    water = (*v.tolist(), *a.tolist(), *(() if waves is None else waves))
    if not (_floats_only(terms) and _floats_only(water)):
        return None
    block, quat2mat, subquat = pilot.compiled.args
    return functools.partial(found.vehicle, found.hold(block, False), quat2mat, subquat,
                             pilot.integral, *pilot._held(hull, data), pilot.base,
                             pilot.allocation, *drift_arrays, mode, terms, water, holding)


#: MuJoCo's functions a period's stepping calls from C (stepper.c): the physics, and the
#: thread-local log handler the binding itself installs around each call into MuJoCo.
_STEPPER_FUNCTIONS = ("mj_step1", "mj_step2", "mj_step", "_mjPRIVATE_setTlsLogHandler",
                      "_mjPRIVATE_getGlobalLogHandler")


def period_stepper(model: mujoco.MjModel, data: mujoco.MjData, steps: int, switch_step: int,
                   seconds: Sequence[tuple[object, tuple[int, int, int, int]]]
                   ) -> Callable[[Callable[[], None], object], bool] | None:
    """``step(tick, loop)``: ``ClosedLoop.step_period`` in one call (``stepper.c``: mj_step1,
    ``tick()``, mj_step2, then unless ``loop.error`` is set the period's other ``steps - 1``
    physics steps with each end's second Goal Velocities after ``switch_step`` of them;
    False when the tick failed), on ``model`` and ``data``; ``seconds``: per end with a
    gimbal, its command stage and the actuators (pan, pan_i, tilt, tilt_i) its second Goal
    Velocities go to. None when the module is not built, was compiled against other MuJoCo
    headers, or MuJoCo's functions are not found (``optics/channel_native.py``): the loop
    then steps through the binding (the same physics)."""
    found = module()
    if found is None or found.mujoco_version != mujoco.mj_version():
        return None
    addresses = [mujoco_address(name) for name in _STEPPER_FUNCTIONS]
    if None in addresses:
        return None
    handle = found.stepper_bind(model, data, model._address, data._address, *addresses,
                                mujoco.FatalError, int(steps), int(switch_step),
                                tuple((stage, tuple(ids)) for stage, ids in seconds))
    return functools.partial(found.step_period, handle)


def across_stepper(whole) -> Callable[[Callable[[], None], object], None] | None:
    """``step(tick, loop)``: ``ClosedLoop.step_across`` in one call (``stepper.c``'s
    ``step_across``: the period's physics steps after its tick, the second Goal Velocities
    as ``step_between_ticks`` sends them, then mj_step1, ``tick()``, mj_step2), on the world
    ``whole`` (a :func:`period_stepper`) was bound to; None when ``whole`` is not one (None,
    or a caller's stand-in)."""
    found = module()
    if (not isinstance(whole, functools.partial) or found is None
            or whole.func is not found.step_period):
        return None
    return functools.partial(found.step_across, *whole.args)
