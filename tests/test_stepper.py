"""A whole control period's physics in one call (sim/stepper.c, ``ClosedLoop.step_period``)
against its Python reference (``step_tick`` and ``step_between_ticks`` through the binding):
the same trace and state bit for bit, MuJoCo's errors and warnings as the binding gives them;
and MuJoCo's profiling timer off while a run steps (sim/mujoco_log.py's ``untimed``)."""

import contextlib
import math

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.errors import PhysicsUnstable
from uwoc_mj.runner import Run
from uwoc_mj.sim import loop as loop_module
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.loop import ClosedLoop, FrameLog
from uwoc_mj.sim.mujoco_log import timer_callback

#: module() loads only a build of this tick_module.c (its UWOC_TICK_VERSION, which has
#: step_period and step_across): no test of whether the build has them.
compiled = pytest.mark.skipif(tick_native.module() is None,
                              reason="uwoc_mj.sim._tick is not built (or is stale)")


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _python_only(loop: ClosedLoop) -> None:
    """The loop steps through its Python methods (the compiled period's reference)."""
    loop._period_stepper = lambda: None


def _state(loop: ClosedLoop) -> list:
    d = loop.world.data
    return [loop.trace.filled.copy(), d.qpos.copy(), d.qvel.copy(), d.act.copy(),
            d.ctrl.copy(), np.array([d.time])]


@compiled
@pytest.mark.parametrize("sections", [
    {},
    {"link": {"mode": "duplex"}, "transmitter": {"steering": "gimbal"}},  # two ends' seconds
    {"transmitter": {"drift": {"kind": "waves"}}},
    {"receiver": {"gimbal": {"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0}}},
], ids=["default", "duplex", "waves", "continuous servo"])
def test_the_compiled_period_steps_what_its_python_reference_does(sections):
    """3 s, the compiled period and the Python methods: trace, qpos, qvel, act, ctrl and
    time bit for bit (the periods whole, the chunks' checks between them)."""
    runs = []
    for native in (True, False):
        loop = Run(scenario(duration_s=3.0, **sections)).loop
        if not native:
            _python_only(loop)
        loop.run()
        assert (loop._whole is not None) is native
        runs.append(_state(loop))
    for ours, theirs in zip(*runs, strict=True):
        assert ours.shape == theirs.shape and _bits(ours) == _bits(theirs)


@compiled
def test_periods_split_by_frames_step_the_same():
    """Frames at 7 per second split periods at odd steps (those run through the Python
    methods, the whole ones compiled): the same trace and frames as a run without the
    compiled period."""
    runs = []
    for native in (True, False):
        loop = Run(scenario(duration_s=2.0)).loop
        if not native:
            _python_only(loop)
        frames = FrameLog(fps=7.0)
        loop.run(frames=frames)
        runs.append(_state(loop) + [np.array(frames.qpos)])
    for ours, theirs in zip(*runs, strict=True):
        assert _bits(ours) == _bits(theirs)


@compiled
def test_a_replaced_method_turns_the_compiled_period_off():
    """A caller that wraps one of the methods the compiled period stands for gets it called
    (tests/test_servo_command.py records the second Goal Velocities this way)."""
    loop = Run(scenario(duration_s=0.5)).loop
    calls = []
    send = loop._send_second

    def second():
        calls.append(loop.trace.rows)
        send()

    loop._send_second = second
    loop.run()
    assert loop._whole is None and calls == [1, 2, 3, 4, 5]

    class Subclass(ClosedLoop):
        def step_tick(self) -> None:
            super().step_tick()

    run = Run(scenario(duration_s=0.2))
    sub = Subclass(run.world, 0)
    sub.run()
    assert sub._whole is None and sub.trace.rows == 2


@compiled
def test_a_mujoco_error_in_the_compiled_period_raises_as_the_binding_does():
    """An invalid integrator (MuJoCo's mju_error in mj_step2): mujoco.FatalError with
    MuJoCo's message, as the binding raises it, and the process goes on; the next call into
    MuJoCo works."""
    errors = []
    for native in (True, False):
        loop = Run(scenario(duration_s=1.0)).loop
        if not native:
            _python_only(loop)
        loop.world.model.opt.integrator = 77
        with pytest.raises(mujoco.FatalError) as raised:
            loop.run()
        errors.append(str(raised.value))
        assert (loop._whole is not None) is native
        loop.world.model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        mujoco.mj_step(loop.world.model, loop.world.data)  # MuJoCo's handlers as they were
    assert errors[0] == errors[1] and "invalid integrator" in errors[0]


@compiled
def test_a_mujoco_warning_in_the_compiled_period_reaches_the_runs_log():
    """A velocity made nan after tick 4 (MuJoCo's mjWARN_BADQVEL in the next steps): the
    run stops with PhysicsUnstable quoting MuJoCo's words and time, the same with the
    compiled period and without."""
    said = []
    for native in (True, False):
        loop = Run(scenario(duration_s=2.0)).loop
        if not native:
            _python_only(loop)
        d = loop.world.data

        def spoil(_loop, k, d=d):
            if k == 4:
                d.qvel[0] = math.nan

        loop.after_tick.append(spoil)
        with pytest.raises(PhysicsUnstable) as raised:
            loop.run()
        said.append(str(raised.value))
        assert loop.warning_log.unstable, "MuJoCo's warning reached the run's log"
    assert said[0] == said[1] and "MuJoCo" in said[0]


def test_a_run_steps_with_mujocos_timer_off_and_puts_it_back():
    """Inside the run's steps MuJoCo's mjcb_time is none (MjData.timer's durations stay 0), after it
    the mujoco package's clock is back; and the physics is the same bit for bit with the
    timer on."""
    timer = timer_callback()
    if timer is None:
        pytest.skip("libmujoco not found in the mujoco package")
    before = timer.value
    seen = []
    runs = []
    for off in (True, False):
        loop = Run(scenario(duration_s=1.0)).loop
        loop.after_tick.append(lambda _loop, _k: seen.append(timer.value))
        if off:
            loop.run()
            assert loop.world.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration == 0.0
        else:
            with pytest.MonkeyPatch.context() as patch:
                patch.setattr(loop_module, "untimed", contextlib.nullcontext)
                loop.run()
            assert loop.world.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration > 0.0
        runs.append(_state(loop))
        assert timer.value == before
    assert seen[:10] == [None] * 10 and seen[10:] == [before] * 10
    for ours, theirs in zip(*runs, strict=True):
        assert _bits(ours) == _bits(theirs)


def _across_run(sections: dict, native: bool, periods: int) -> list:
    """The Gymnasium task's stepping on a loop: tick 0's step, then ``periods`` times the
    rest of the period and the next tick's step (``ClosedLoop.step_across``)."""
    loop = Run(scenario(duration_s=3.0, **sections)).loop
    if not native:
        _python_only(loop)
    loop.begin()
    assert (loop._across is not None) is native
    loop.step_tick()
    for _ in range(periods):
        loop.step_across()
        assert loop.error is None
    return _state(loop)


@compiled
@pytest.mark.parametrize("sections", [
    {},
    {"link": {"mode": "duplex"}, "transmitter": {"steering": "gimbal"}},  # two ends' seconds
    {"transmitter": {"drift": {"kind": "waves"}}},
], ids=["default", "duplex", "waves"])
def test_the_compiled_step_across_steps_what_its_python_reference_does(sections):
    """The env's step compiled (stepper.c's step_across) and through the Python methods
    (step_between_ticks, step_tick): trace, qpos, qvel, act, ctrl and time bit for bit after
    25 periods; and the rows are those of the loop's own run (its periods whole)."""
    ours, theirs = (_across_run(sections, native, 25) for native in (True, False))
    for a, b in zip(ours, theirs, strict=True):
        assert a.shape == b.shape and _bits(a) == _bits(b)
    loop = Run(scenario(duration_s=3.0, **sections)).loop
    loop.run(max_ticks=26)
    assert _bits(loop.trace.filled) == _bits(ours[0])


@compiled
def test_the_compiled_step_across_keeps_a_ticks_error_and_sends_no_second_after_it():
    """A tick that fails in step_across keeps its error in loop.error (the caller raises
    it), as step_tick does; the next step_across then sends no second Goal Velocities (as
    _send_second does not), compiled and not: the same state. (Tick 25 of ``default``: its
    second Goal Velocity differs from its first, so sending it would show.)"""
    states = []
    for native in (True, False):
        loop = Run(scenario(duration_s=6.0)).loop
        if not native:
            _python_only(loop)
        loop.begin()
        loop.step_tick()
        stage = loop.receiver.servo_command

        def fail(_loop, k, stage=stage):
            if k == 25:
                assert stage.second[0] != stage.first[0]
                raise RuntimeError("tick 25")

        loop.after_tick.append(fail)
        for _ in range(25):
            loop.step_across()
        assert isinstance(loop.error, RuntimeError) and loop.trace.rows == 26
        ctrl = loop.world.data.ctrl.copy()
        loop.after_tick.clear()
        loop.step_across()  # the rest with no second sent, then a tick
        states.append(_state(loop) + [ctrl])
    for a, b in zip(*states, strict=True):
        assert _bits(a) == _bits(b)
