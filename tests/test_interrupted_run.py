"""A run stopped part way (Ctrl-C, SIGTERM, an error in a tick or between ticks) describes
exactly the rows it kept: metrics.json's ``sim_time_s`` is its last row's time (as a blown-up
run's is), the command's message says the same time, and the loop stops stepping at once."""

import json

import numpy as np
import pytest

from uwoc_mj import runner
from uwoc_mj.cli import main
from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.scenario import Scenario
from uwoc_mj.sim import loop as loop_module
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.world import World

#: The tick whose start hooks raise: past the loop's first 1 s chunk, before its second ends.
STOP_TICK = 12


def _interrupt_at(k_stop):
    def hook(loop, k):
        if k == k_stop:
            raise KeyboardInterrupt

    return hook


def _interrupting_runs(monkeypatch, k_stop):
    """The run that run_scenario makes (not the link check's, whose scenario is the still
    gimbal's) gets a start-of-tick hook that raises Ctrl-C at ``k_stop``."""
    real_run = runner._run

    def run(scenario, *args, **kwargs):
        real_init = runner.Run.__init__

        def init(self, *args, **kwargs):
            real_init(self, *args, **kwargs)
            self.loop.before_tick.append(_interrupt_at(k_stop))

        monkeypatch.setattr(runner.Run, "__init__", init)
        return real_run(scenario, *args, **kwargs)

    monkeypatch.setattr(runner, "_run", run)


def test_ctrl_c_in_a_tick_stops_the_physics_within_that_period():
    s = Scenario(duration_s=3.0)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    loop.before_tick.append(_interrupt_at(STOP_TICK))
    with pytest.raises(KeyboardInterrupt):
        loop.run()
    period_s = s.controller.period_s
    last_t = loop.trace.column("t_s")[-1]
    assert loop.trace.rows == STOP_TICK and last_t == pytest.approx((STOP_TICK - 1) * period_s)
    # the tick that raised was at STOP_TICK * period; the loop stepped no further period
    assert loop.world.data.time < STOP_TICK * period_s + period_s - 1e-9
    assert loop.sim_time_s == last_t


def test_an_interrupted_runs_metrics_and_message_describe_its_last_row(tmp_path, monkeypatch,
                                                                        capsys):
    _interrupting_runs(monkeypatch, STOP_TICK)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "3"]) == 130
    err = capsys.readouterr().err
    values = json.loads((out / "metrics.json").read_text())
    t = read_trace_csv(out / "trace.csv")["t_s"]
    assert values["complete"] is False and values["control_steps"] == t.size == STOP_TICK
    assert values["sim_time_s"] == pytest.approx(t[-1], abs=1e-12)
    assert values["realtime_factor"] == pytest.approx(values["sim_time_s"]
                                                      / values["wall_time_s"])
    assert f"interrupted at t = {t[-1]:.1f} s" in err and f"{t.size} control steps" in err


def test_ctrl_c_between_ticks_reports_the_last_rows_time(monkeypatch):
    # Ctrl-C acts when mj_step returns to Python: between ticks, mid-period, MuJoCo's clock
    # is past the last row's time by part of a period. (The loop's Python methods, which
    # call mj_step through the binding: the compiled period calls MuJoCo from C, below.)
    s = Scenario(duration_s=3.0)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    loop._period_stepper = lambda: None
    real_step = loop_module.mujoco.mj_step
    stop_s = (STOP_TICK + 0.5) * s.controller.period_s

    def mj_step(m, d, n=1):
        real_step(m, d, n)
        if d.time >= stop_s:
            raise KeyboardInterrupt

    monkeypatch.setattr(loop_module.mujoco, "mj_step", mj_step)
    with pytest.raises(KeyboardInterrupt):
        loop.run()
    assert loop.world.data.time > loop.trace.column("t_s")[-1] + 1e-9
    assert loop.trace.rows == STOP_TICK + 1
    assert loop.sim_time_s == loop.trace.column("t_s")[-1]


def test_ctrl_c_after_a_compiled_period_reports_the_last_rows_time():
    # With the period compiled (sim/stepper.c) Python runs between its physics only in the
    # tick (the test above, a tick's hook); a signal that lands in the physics acts there or
    # when the period returns to the loop's Python: MuJoCo's clock is then a whole period
    # past the last row's time.
    s = Scenario(duration_s=3.0)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    stop_s = (STOP_TICK + 0.5) * s.controller.period_s
    real = loop._period_stepper

    def stepper():
        whole = real()
        if whole is None:
            pytest.skip("uwoc_mj.sim._tick is not built")

        def interrupted(tick, lp):
            done = whole(tick, lp)
            if lp.world.data.time >= stop_s:
                raise KeyboardInterrupt
            return done

        return interrupted

    loop._period_stepper = stepper
    with pytest.raises(KeyboardInterrupt):
        loop.run()
    last_t = loop.trace.column("t_s")[-1]
    assert loop.trace.rows == STOP_TICK + 1
    assert loop.world.data.time == pytest.approx(last_t + s.controller.period_s)
    assert loop.sim_time_s == last_t


def test_a_whole_run_still_reports_mujocos_clock():
    s = Scenario(duration_s=0.5)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    loop.run()
    assert loop.sim_time_s == loop.world.data.time == pytest.approx(0.5)
