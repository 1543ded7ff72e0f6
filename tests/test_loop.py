"""The closed loop in MuJoCo's control callback."""

import math

import mujoco
import numpy as np
import pytest
from helpers import run, scenario

from uwoc_mj.outputs import metrics
from uwoc_mj.runner import Run
from uwoc_mj.sim.loop import TRACE_COLUMNS, ClosedLoop
from uwoc_mj.sim.world import World, steps_per_period

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}


def test_control_period_must_be_a_multiple_of_the_timestep():
    assert steps_per_period(0.1, 0.002) == 50
    with pytest.raises(ValueError, match=r"0\.003 s .* timestep 0\.002 s"):
        steps_per_period(0.003, 0.002)


def test_callback_is_removed_after_a_failing_run(monkeypatch):
    """A controller that raises mid-run: the error reaches the caller and no MuJoCo control
    callback is left behind (the supervisor binds its controllers' ``command`` when it is
    built, so the failure goes in the controller's class before the loop is built)."""
    world = World(scenario(duration_s=2.0))
    kind = type(ClosedLoop(world, np.random.default_rng(0)).receiver.controllers[0])

    def broken(self, *args, **keys):
        raise RuntimeError("controller failed")

    monkeypatch.setattr(kind, "command", broken)
    loop = ClosedLoop(world, np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="controller failed"):
        loop.run()
    assert mujoco.get_mjcb_control() is None
    # A model compiles again afterwards (MuJoCo refuses while a Python callback is set).
    World(scenario(duration_s=1.0))


def test_closed_loop_converges_from_a_10_degree_pan_error_in_still_water():
    s = scenario(duration_s=30.0, receiver={"initial_pan_deg": 10.0}, **STILL)
    world = World(s)
    result = Run(s, world=world)
    result.simulate()
    values = result.metrics()
    phi = np.degrees(result.trace.column("phi_rad"))
    assert abs(phi[0] - 10.0) < 0.5
    assert values["settling_time_s"] is not None and values["settling_time_s"] < 20.0
    assert np.sqrt(np.mean(phi[-100:] ** 2)) < 1.5
    assert values["link_availability"] == 1.0


def test_open_loop_keeps_the_initial_error():
    _, result = run(duration_s=10.0, receiver={"initial_pan_deg": 10.0},
                    controller={"kind": "none"}, **STILL)
    phi = np.degrees(result.trace.column("phi_rad"))
    assert np.all(np.abs(phi - 10.0) < 0.2)


IDEAL_GIMBAL = {"gimbal": {"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0,
                           "backlash_deg": 0.0}}


def test_gimbal_follows_the_velocity_command_one_period_late():
    _, result = run(duration_s=10.0, receiver={"initial_pan_deg": 10.0, **IDEAL_GIMBAL},
                    **STILL)
    tr = result.trace
    u = tr.column("u")
    cmd = tr.column("gimbal_rate_cmd_rad_s")
    # omega_k = omega_{k-1} + u_{k-1} (deg/period) -> rad/s
    np.testing.assert_allclose(np.diff(cmd)[1:], np.radians(u[1:-1]) / 0.1, atol=1e-12)
    # The velocity actuator reaches the command within the period.
    np.testing.assert_allclose(tr.column("gimbal_rate_rad_s")[2:], cmd[1:-1], atol=2e-3)


def test_the_servo_sends_eq_6s_rate_to_the_nearest_velocity_unit_one_period_late():
    _, result = run(duration_s=10.0, receiver={"initial_pan_deg": 10.0}, **STILL)
    tr = result.trace
    unit = result.scenario.receiver.gimbal.velocity_unit_rad_s
    u, cmd = tr.column("u"), tr.column("gimbal_rate_cmd_rad_s")
    wanted = cmd[:-1] + np.radians(u[:-1]) / 0.1  # omega_{k-1} + u_{k-1}, before rounding
    assert np.all(np.abs(cmd[1:] - wanted) <= unit / 2 * (1 + 1e-9))
    assert np.array_equal(cmd / unit, np.round(cmd / unit))


def test_a_box_between_the_robots_blocks_the_link():
    s = scenario(duration_s=5.0, obstacles=[{"position_m": [2.5, 0.0, 2.0],
                                              "half_size_m": [0.2, 0.4, 0.4]}])
    world = World(s)
    result = Run(s, world=world)
    result.simulate()
    values = result.metrics()
    assert np.all(result.trace.column("los") == 0)
    assert values["link_availability"] == 0.0
    assert abs(values["mean_v_d"]) < 0.01  # noise only
    for name in ("x1_hat", "phi_hat_rad", "u", "gimbal_rate_cmd_rad_s", "v_d"):
        assert np.all(np.isfinite(result.trace.column(name))), name
    assert np.all(result.trace.column("ekf_updated") == 0)  # no signal: the EKF coasts


def test_same_seed_gives_an_identical_trace_and_another_seed_does_not():
    kwargs = dict(duration_s=5.0, receiver={"initial_pan_deg": 5.0})
    a = run(seed=3, **kwargs)[1].trace.filled
    b = run(seed=3, **kwargs)[1].trace.filled
    c = run(seed=4, **kwargs)[1].trace.filled
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a[:, TRACE_COLUMNS.index("v_d")], c[:, TRACE_COLUMNS.index("v_d")])


def test_measurement_noise_has_the_scenarios_variance():
    _, result = run(duration_s=60.0, controller={"kind": "none"},
                    channel={"noise_variance": 0.004}, **STILL)
    tr = result.trace
    clean = tr.column("x1") * np.cos(tr.column("off_axis_rad"))
    noise = tr.column("v_d") - clean
    assert np.var(noise) == pytest.approx(0.004, rel=0.15)


def test_sway_moves_the_transmitter_by_force_with_its_amplitude_and_period():
    _, result = run(duration_s=40.0, controller={"kind": "none"},
                    transmitter={"drift": {"kind": "sway", "amplitude_m": [0.0, 0.5, 0.0],
                                           "period_s": 10.0}})
    tr = result.trace
    y, t = tr.column("tx_y_m"), tr.column("t_s")
    late = t > 10.0
    assert np.max(y[late]) == pytest.approx(0.5, abs=0.08)
    assert np.min(y[late]) == pytest.approx(-0.5, abs=0.08)
    crossings = t[late][1:][np.diff(np.sign(y[late])) > 0]
    assert np.mean(np.diff(crossings)) == pytest.approx(10.0, abs=0.3)
    assert np.ptp(tr.column("tx_x_m")) < 0.05


def test_a_free_transmitter_drifts_with_the_current():
    _, result = run(duration_s=60.0, controller={"kind": "none"},
                    water={"current_m_s": [0.0, 0.1, 0.0]},
                    transmitter={"drift": {"kind": "none"}})
    tr = result.trace
    y, t = tr.column("tx_y_m"), tr.column("t_s")
    speed = np.diff(y[-20:]) / np.diff(t[-20:])
    assert 0.09 < np.mean(speed) <= 0.1  # carried towards the water's speed, never past it
    # Carried mostly along the current (the hull's lift and Munk moment add a little).
    assert abs(tr.column("tx_x_m")[-1] - 5.0) < 0.05 * abs(y[-1])


def test_tracking_beats_open_loop_on_the_default_sway():
    common = dict(duration_s=40.0, transmitter={"drift": {"kind": "sway"}})
    closed = run(**common)[1].trace
    open_ = run(controller={"kind": "none"}, **common)[1].trace

    def rms(tr):
        return math.degrees(float(np.sqrt(np.mean(tr.column("phi_rad")[100:] ** 2))))

    assert rms(closed) < 0.8 * rms(open_)


def test_settling_time_by_hand():
    t = np.arange(20) * 0.5
    error = np.r_[np.full(5, 10.0), np.full(15, 1.0)]
    assert metrics.settling_time(t, error, 3.0) == 2.5
    error[-1] = 5.0  # leaves the band at the end: not settled
    assert metrics.settling_time(t, error, 3.0) is None
    assert metrics.settling_time(t, np.zeros(20), 3.0) == 0.0
