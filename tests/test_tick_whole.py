"""The loop's tick whole in one call (tick_module.c's ``loop_tick``: ``ClosedLoop._tick``
with ``_check_stable``, ``_control_period`` and ``_check_row``) and each end's tick in one
call (``end_tick``: ``End.tick``'s channel, in-view test and row before ``steer_whole``),
against their Python references: the same trace, the same MuJoCo state and the same
trackers, command stages and chains bit for bit on the shipped scenarios' paths (a sway, a
waves and a path drift, two axes, a quadrant detector, a duplex link's two ends, a beacon's
data detector, bubbles, timed obstacles, a thruster vehicle and a floating receiver, the
belief's still hold, a physical chain), the hooks and a failing tick as the reference has
them, and off where it must be (a timer, an action, a replaced method)."""

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj import scenario as sc
from uwoc_mj.errors import PhysicsUnstable
from uwoc_mj.optics.channel import Measurement
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.runner import Run
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.end import End
from uwoc_mj.sim.loop import ClosedLoop

compiled = pytest.mark.skipif(tick_native.loop_ticker() is None,
                              reason="uwoc_mj.sim._tick is not built (or is stale)")


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _python(loop, ends: bool = True) -> None:
    """The loop's tick (and, with ``ends``, each end's) as its Python reference from the
    next begin()."""
    loop._native_tick = None
    if ends:
        for end in loop.ends:
            end._native_tick = None


def _state(loop) -> list[np.ndarray]:
    d = loop.world.data
    state = [loop.trace.filled.copy(), d.qpos.copy(), d.qvel.copy(), d.ctrl.copy(),
             d.xfrc_applied.copy()]
    for end in loop.ends:
        chain = end.channel.chain
        state.append(np.array([getattr(chain, name, 0.0) for name in (
            "gain_v_a", "saturated")], dtype=float))
        if end.gimbal is None:
            continue
        stage = end.servo_command
        state += [np.array(end._u_prev, dtype=float), np.array(end._rate_deg),
                  np.array(end._encoder_deg), np.array(stage.first + stage.second),
                  np.array(stage._block, dtype=float), np.array(end.tracker.x, dtype=float)]
    return state


def _run(s, how: str, rail_w: float | None = None):
    """A run of ``s``: "compiled" (both calls), "loop" (the loop's call, the ends' Python),
    "ends" (the loop's Python calling each end's compiled tick), "python" (neither);
    ``rail_w``: the receiver's quadrant rail judged from that power on."""
    loop = Run(s).loop
    if rail_w is not None:
        loop.receiver._quadrant_rail_w = rail_w
    if how in ("python", "loop"):
        _python(loop, ends=True)
        if how == "loop":
            loop._native_tick = tick_native.loop_ticker()
    elif how == "ends":
        _python(loop, ends=False)
    loop.run()
    assert (loop._tick_bound is not None) is (how in ("compiled", "loop"))
    return loop, _state(loop)


def _same(s, hows=("compiled", "python"), rail_w: float | None = None):
    (first, ours), *others = [_run(s, how, rail_w) for how in hows]
    for _, theirs in others:
        for a, b in zip(ours, theirs, strict=True):
            assert a.shape == b.shape and _bits(a) == _bits(b)
    return first


def test_end_tick_reads_measurements_fields_where_they_are():
    """end_tick and loop_tick read signal_v, theta_rad, los, received_power_w and
    saturated at Measurement's indices 1, 4, 8, 10 and 14 of its 17 (M_* in
    tick_module.c)."""
    fields = Measurement._fields
    assert len(fields) == 17
    assert [fields.index(name) for name in ("signal_v", "theta_rad", "los",
                                            "received_power_w", "saturated")] == [
        1, 4, 8, 10, 14]


@compiled
@pytest.mark.parametrize("name", [
    "default", "two_axis", "drift_waves", "drift_sway", "drift_path", "photodetector",
    "quadrant", "duplex", "belief_lens", "reacquire", "bubbles", "blockage", "blocked",
    "bluerov2_sway", "floating_receiver", "tracking_sway", "narrow_link",
    "laser_narrow_fov", "turbulence"])
def test_a_shipped_scenario_ticks_as_its_python_reference(name):
    """3 s of a shipped scenario (first light, search or tracking): the compiled ticks and
    the Python reference bit for bit."""
    base = sc.load(scenarios_dir() / f"{name}.toml")
    loop = _same(sc.with_overrides(base, duration_s=3.0, where=name))
    assert loop.trace.rows == loop.n_ticks


@compiled
@pytest.mark.parametrize("sections", [
    {"receiver": {"initial_pan_deg": 40.0, "fov_deg": 60.0}},
    {"receiver": {"initial_pan_deg": 12.0, "fov_deg": 20.0, "axes": ["pan", "tilt"]}},
], ids=["outside the field of view", "two axes at its edge"])
def test_a_bare_photodiode_out_of_view_ticks_as_the_python_reference(sections):
    """The LED outside the bare photodiode's field of view at the start (its rho 0, the
    search, in view 0), then found: bit for bit, 4 s."""
    loop = _same(scenario(duration_s=4.0, **sections))
    view = loop.trace.columns()["in_view"]
    assert 0.0 in view


@compiled
@pytest.mark.parametrize("name", ["default", "duplex", "quadrant"])
def test_either_call_alone_ticks_as_the_python_reference(name):
    """The loop's call around the ends' Python ticks, and the ends' calls inside the loop's
    Python tick: each the reference bit for bit."""
    base = sc.load(scenarios_dir() / f"{name}.toml")
    _same(sc.with_overrides(base, duration_s=2.0, where=name), ("loop", "ends", "python"))


@compiled
@pytest.mark.parametrize("name", ["quadrant", "reacquire"])
def test_the_quadrant_rail_is_judged_as_the_reference_judges_it(name):
    """A quadrant data receiver with a rail, its every step judged at its spot
    (``End._quadrant_railed`` from a power of 0 W on): bit for bit, 2 s."""
    base = sc.load(scenarios_dir() / f"{name}.toml")
    loop = _same(sc.with_overrides(base, duration_s=2.0, where=name), rail_w=0.0)
    assert loop.receiver._quadrant_rail and loop.receiver._tick_bound is not None


@compiled
def test_which_ends_bind_their_tick():
    """The receiver on one detector binds its tick; an end with a data detector beside its
    pointing one (a beacon), or a fixed end, keeps the Python's."""
    loop = Run(scenario(duration_s=0.2)).loop
    loop.begin()
    assert loop.receiver._tick_bound is not None and loop._tick_bound is not None
    beacon = sc.load(scenarios_dir() / "duplex.toml")
    loop = Run(sc.with_overrides(beacon, duration_s=0.2, where="duplex")).loop
    loop.begin()
    for end in loop.ends:
        assert (end._tick_bound is None) is (end.data_channel is not None
                                              or end.gimbal is None)


@compiled
def test_hooks_run_as_the_reference_runs_them():
    """before_tick and after_tick hooks are called with (loop, k), the row written between
    them, in both."""
    def seen_by(how):
        loop = Run(scenario(duration_s=0.5)).loop
        if how == "python":
            _python(loop)
        calls = []
        loop.before_tick.append(lambda lp, k: calls.append(("before", k, lp.trace.rows)))
        loop.after_tick.append(lambda lp, k: calls.append(
            ("after", k, lp.trace.rows, lp.trace.data[k].tolist())))
        loop.run()
        return calls

    ours, theirs = seen_by("compiled"), seen_by("python")
    assert len(ours) == len(theirs) == 2 * 5 and _bits([c[1:3] for c in ours]) == _bits(
        [c[1:3] for c in theirs])
    assert [c[0] for c in ours] == [c[0] for c in theirs]
    assert _bits([c[3] for c in ours if c[0] == "after"]) == _bits(
        [c[3] for c in theirs if c[0] == "after"])


@compiled
def test_a_failing_tick_is_kept_as_the_reference_keeps_it():
    """A hook that raises, and MuJoCo's unstable warning set before a tick: the exception
    kept in loop.error (raised by run()), the rows before it kept, in both."""
    for how in ("compiled", "python"):
        loop = Run(scenario(duration_s=1.0)).loop
        if how == "python":
            _python(loop)

        def hook(lp, k):
            if k == 4:
                raise KeyError("hook")
        loop.after_tick.append(hook)
        with pytest.raises(KeyError, match="hook"):
            loop.run()
        assert isinstance(loop.error, KeyError) and loop.trace.rows == 5
    said = []
    for how in ("compiled", "python"):
        loop = Run(scenario(duration_s=1.0)).loop
        if how == "python":
            _python(loop)
        warning = int(mujoco.mjtWarning.mjWARN_BADQACC)

        def unstable(lp, k, warning=warning):
            if k == 3:
                lp.world.data.warning[warning].number = 1
        loop.before_tick.append(unstable)
        with pytest.raises(PhysicsUnstable) as raised:
            loop.run()
        said.append((str(raised.value), loop.trace.rows))
    assert said[0] == said[1] and said[0][1] == 3


@compiled
def test_a_timer_an_action_or_a_replaced_method_runs_the_python_tick():
    """Under a timer the loop's call declines (the reference times its parts); with an
    action the end's call is not taken (its tick's reference runs the action); a subclass's
    _control_period, or an end's tick replaced, is what runs."""
    loop = Run(scenario(duration_s=0.3)).loop
    loop.begin()

    class Timer:
        def __init__(self):
            self.parts = []

        def start(self, part):
            self.parts.append(part)

        def stop(self, part):
            pass

    loop.timer = timer = Timer()
    assert loop._native_tick(loop, loop._tick_bound) is False
    loop.run()
    assert "channel" in timer.parts
    loop = Run(scenario(duration_s=0.3)).loop
    seen = []
    loop.action = lambda lp: (seen.append(1), [0.0])[1]
    loop.run()
    assert len(seen) == loop.n_ticks and loop._tick_bound is not None
    calls = []

    class Counted(ClosedLoop):
        def _control_period(self, time_s):
            calls.append(time_s)
            return ClosedLoop._control_period(self, time_s)

    loop = Run(scenario(duration_s=0.3)).loop
    loop.__class__ = Counted
    loop.run()
    assert loop._tick_bound is None and len(calls) == loop.n_ticks

    class Ticked(End):
        def tick(self, k, row, timer=None):
            calls.append(k)
            return End.tick(self, k, row, timer)

    calls.clear()
    loop = Run(scenario(duration_s=0.3)).loop
    loop.receiver.__class__ = Ticked
    loop.run()
    assert loop.receiver._tick_bound is None and len(calls) == loop.n_ticks


@compiled
def test_a_method_patched_on_the_class_or_the_rows_writes_replaced_run_the_python(
        monkeypatch):
    """ClosedLoop._check_row replaced on the class itself (as a test's or a user's wrapper
    does), or a loop's or an end's ``_put`` replaced: the calls decline and what was put in
    place is called every tick."""
    calls = []
    real = ClosedLoop._check_row

    def checked(self, row):
        calls.append(1)
        return real(self, row)

    monkeypatch.setattr(ClosedLoop, "_check_row", checked)
    loop = Run(scenario(duration_s=0.3)).loop
    loop.run()
    assert loop._tick_bound is None and len(calls) == loop.n_ticks
    monkeypatch.undo()
    for owner in ("loop", "end"):
        loop = Run(scenario(duration_s=0.3)).loop
        target = loop if owner == "loop" else loop.receiver
        put, puts = target._put, []
        target._put = lambda row, index, values, put=put, puts=puts: (
            puts.append(1), put(row, index, values))
        loop.run()
        assert (loop._tick_bound is None) is (owner == "loop")
        assert (loop.receiver._tick_bound is None) is (owner == "end")
        assert len(puts) >= loop.n_ticks
