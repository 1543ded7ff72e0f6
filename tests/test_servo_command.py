"""The servo-aware command stage (sim/servo_command.py): its model against MuJoCo stepping the
gimbal, its inverse, the whole units it sends and the readings it uses."""

import math

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.sim.gimbal import Servo
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.servo_command import AxisModel, ServoCommand
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}


def _world(**sections):
    world = World(scenario(**{**STILL, **sections}))
    world.reset()
    mujoco.mj_forward(world.model, world.data)
    return world


def _step_axis(world, axis, goals):
    """MuJoCo itself: the joint's (displacement, rate, lag) after one control period with the
    two Goal Velocities written to both loop actuators at the tick and half-way."""
    m, d = world.model, world.data
    vel, integral, joint = world.ids.velocity_loop[axis]
    qadr, dof, act = m.jnt_qposadr[joint], m.jnt_dofadr[joint], m.actuator_actadr[integral]
    q0 = d.qpos[qadr]
    n = world.steps_per_period
    d.ctrl[vel] = d.ctrl[integral] = goals[0]
    mujoco.mj_step(m, d, n // 2)
    d.ctrl[vel] = d.ctrl[integral] = goals[1]
    mujoco.mj_step(m, d, n - n // 2)
    return d.qpos[qadr] - q0, d.qvel[dof], d.act[act] - d.qpos[qadr]


def _set_state(world, axis, rate_rad_s, lag_rad):
    m, d = world.model, world.data
    _, integral, joint = world.ids.velocity_loop[axis]
    d.qvel[m.jnt_dofadr[joint]] = rate_rad_s
    d.act[m.actuator_actadr[integral]] = d.qpos[m.jnt_qposadr[joint]] + lag_rad


def _axis_model(world, axis):
    return AxisModel.from_model(world.model, world.start_qpos, world.ids.velocity_loop[axis],
                                world.steps_per_period)


@pytest.mark.parametrize("axis", [0, 1])
def test_the_models_period_is_mujocos_stepping_of_the_servo(axis):
    """Displacement, rate and lag after a period from random states and Goal Velocities, as
    MuJoCo steps the joint with its two loop actuators (an independent forward simulation)."""
    world = _world()
    model = _axis_model(world, axis)
    rng = np.random.default_rng(7)
    for _ in range(8):
        v0, e0 = rng.uniform(-1.0, 1.0), rng.uniform(-0.05, 0.05)
        goals = rng.uniform(-2.0, 2.0, 2)
        _set_state(world, axis, v0, e0)
        got = np.array(_step_axis(world, axis, goals))
        want = np.array(model.predict(v0, e0, goals))
        assert np.all(np.abs(want - got) <= 1e-3 * np.abs(got) + (1e-5, 1e-4, 1e-5))


def test_the_inverse_moves_the_joint_as_eq_6_says_from_a_moving_start():
    """Two Goal Velocities a period bring the joint, moving at 0.5 rad/s with its lag, to
    0.2 rad/s: it turns by 0.2 rad/s x T and has that rate at the next tick (in MuJoCo); the
    servo given the rate itself is far from both."""
    world = _world()
    model = _axis_model(world, 0)
    t = model.period_s
    v0, e0, r = 0.5, 0.863 * 0.5 / model.ki_n_m, 0.2  # steady at 0.5 rad/s: k_I e = b v
    w, f = model.inverse()
    goals = w @ np.array([r * t, r]) - f @ np.array([v0, e0])
    _set_state(world, 0, v0, e0)
    dq, v, _ = _step_axis(world, 0, goals)
    assert dq == pytest.approx(r * t, rel=1e-3) and v == pytest.approx(r, abs=1e-3)
    _set_state(world, 0, v0, e0)
    dq_raw, v_raw, _ = _step_axis(world, 0, (r, r))
    assert abs(dq_raw - r * t) > 0.5 * (v0 - r) * t * 0.5 and abs(v_raw - r) > 0.05


def test_the_lag_left_free_dies_out_and_a_single_write_could_not_meet_both_targets():
    """The inverse's map of the lag from one period to the next has |eigenvalue| < 0.1 (the
    module docstring's 0.04); one Goal Velocity a period meeting the displacement alone has
    the sampled servo's zero at -1.19 (unstable)."""
    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    w, f = model.inverse()
    closed = model.phi[1:, 1:] - model.gamma[1:] @ f  # [v, e] -> next, r = 0
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 0.1
    single = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    one = single.gamma.sum(axis=1)  # both halves the same Goal Velocity
    dead = single.phi[1:, 1:] - np.outer(one[1:], single.phi[0, 1:]) / one[0]
    assert np.max(np.abs(np.linalg.eigvals(dead))) == pytest.approx(1.19, abs=0.01)


def _run_recording(duration_s=6.0, **sections):
    """A run of the shipped loop; per tick the joints' true angles and rates, and every Goal
    Velocity written to the loop's actuators (at the tick and half-way)."""
    world = World(scenario(duration_s=duration_s, **sections))
    loop = ClosedLoop(world, np.random.default_rng(0))
    d, ids = world.data, world.ids
    joints, goals = [], []

    def after(lp, k):
        joints.append((d.qpos[ids.pan_qpos], d.qpos[ids.tilt_qpos]))
        goals.append([d.ctrl[a] for axis in ids.velocity_loop for a in axis[:2]])

    send = loop._send_second

    def second():
        send()
        goals.append([d.ctrl[a] for axis in ids.velocity_loop for a in axis[:2]])

    loop._send_second = second
    loop.after_tick.append(after)
    trace = loop.run()
    return loop, trace, np.array(joints), np.array(goals)


def test_the_joint_turns_by_the_rate_eq_6_sent_each_period_on_the_xm430_as_it_comes():
    """Default servo (whole velocity units, encoder counts; backlash off so that the rate
    the loop sends is the output shaft's): each period the joint turns by the rate sent x T to
    a hundredth of a degree, with no bias (a start between encoder counts once biased the
    firmware's lag by 0.006 deg a period), and has that rate at the next tick."""
    loop, trace, joints, _ = _run_recording(
        receiver={"initial_pan_deg": 10.0, "gimbal": {"backlash_deg": 0.0}}, **STILL)
    cmd = trace.column("gimbal_rate_cmd_rad_s")
    err_deg = np.degrees(np.diff(joints[:, 0]) - cmd[:-1] * loop.period_s)
    assert np.any(np.abs(cmd) > 0.1)  # it did turn
    assert np.sqrt(np.mean(err_deg ** 2)) < 0.01 and abs(np.mean(err_deg)) < 0.002
    rate = trace.column("gimbal_rate_rad_s")
    assert np.sqrt(np.mean((rate[1:] - cmd[:-1]) ** 2)) < 0.005


def test_every_goal_velocity_sent_is_whole_units_within_the_limit():
    loop, _, _, goals = _run_recording(
        duration_s=4.0, receiver={"initial_pan_deg": 10.0, "initial_tilt_deg": -5.0,
                                  "axes": ["pan", "tilt"]}, **STILL)
    unit = loop.servo.unit_rad_s
    units = goals / unit
    np.testing.assert_allclose(units, np.round(units), atol=1e-9)
    assert np.max(np.abs(units)) <= loop.servo.max_units
    assert np.all(goals[:, 0] == goals[:, 1]) and np.all(goals[:, 2] == goals[:, 3])
    assert len(np.unique(np.round(units[:, 0]))) > 3  # more than one value was sent


def test_the_stage_reads_only_the_servos_readings():
    """Two stages with the same history given joint rates within the same reported unit and
    the same encoder reading send the same Goal Velocities; and the loop hands the stage its
    encoder's angles, in whole counts."""
    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    servo = Servo(scenario().receiver.gimbal, 0.1, 4.8)
    a, b = (ServoCommand([model, model], servo, 4.8) for _ in range(2))
    unit, count = servo.unit_rad_s, servo.count_rad
    a.begin((100 * count, 0.0))
    b.begin((100 * count, 0.0))
    for k, rate in enumerate((0.1, 0.3, 0.25)):
        enc = (100 * count + k * 3 * count, 0.0)
        true_a = (7 * unit + 0.3 * unit, 0.0)
        true_b = (7 * unit - 0.4 * unit, 0.1 * unit)
        assert a.plan((rate, 0.0), enc, true_a) == b.plan((rate, 0.0), enc, true_b)
        assert a.second == b.second
    seen = []
    world = World(scenario(duration_s=1.0, receiver={"initial_pan_deg": 3.0}, **STILL))
    loop = ClosedLoop(world, np.random.default_rng(0))
    plan = loop.receiver.servo_command.plan
    loop.receiver.servo_command.plan = lambda r, enc, v: (seen.append(enc), plan(r, enc, v))[1]
    loop.run()
    angles = np.array(seen) / count
    np.testing.assert_allclose(angles, np.round(angles), atol=1e-9)


def test_a_period_of_one_step_sends_the_rate_itself():
    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 1)
    servo = Servo(scenario().receiver.gimbal, 0.002, 4.8)
    stage = ServoCommand([model, model], servo, 4.8)
    stage.begin((0.0, 0.0))
    goal = stage.plan((0.3, -0.1), (0.0, 0.0), (0.0, 0.0))
    assert goal == [servo.units(math.degrees(r * 0.002)) * servo.unit_rad_s
                    for r in (0.3, -0.1)]


def test_a_scratch_mjdata_gives_a_new_ones_model_bit_for_bit():
    """The stage's inertias computed in one MjData reused pose after pose (each run's start,
    ``World.scratch_data``) are those of a new MjData at each pose, bit for bit, and every
    coefficient after them."""
    world = _world()
    scratch = world.scratch_data()
    assert world.scratch_data() is scratch  # made once
    rng = np.random.default_rng(3)
    for _ in range(4):
        qpos = world.start_qpos.copy()
        qpos[world.ids.tilt_qpos] += rng.uniform(-0.3, 0.3)
        qpos[world.ids.pan_qpos] += rng.uniform(-0.3, 0.3)
        scratch.qvel[:] = rng.normal(size=scratch.qvel.shape)  # state a reset must clear
        for axis in world.ids.velocity_loop:
            fresh = AxisModel.from_model(world.model, qpos, axis, world.steps_per_period)
            reused = AxisModel.from_model(world.model, qpos, axis, world.steps_per_period,
                                          scratch)
            assert fresh.inertia_kg_m2.hex() == reused.inertia_kg_m2.hex()
            assert fresh.phi.tobytes() == reused.phi.tobytes()
            assert fresh.gamma.tobytes() == reused.gamma.tobytes()


def test_the_stacked_period_map_is_phi_and_gamma_stepped_apart_bit_for_bit():
    """``AxisModel.of`` steps [Phi | Gamma] as one (3, 5) product; the reference steps Phi and
    Gamma as two products: the same numbers bit for bit, over the servo's range of inertias,
    gains, timesteps and periods (odd ones included)."""
    from uwoc_mj.sim.servo_command import _step_map

    rng = np.random.default_rng(11)
    cases = [(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)] + [
        (rng.uniform(1e-3, 1.0), rng.uniform(0.05, 3.0), rng.uniform(0.01, 1.0),
         rng.uniform(0.1, 20.0), float(rng.choice([0.001, 0.002, 0.005])),
         int(rng.integers(1, 120))) for _ in range(200)]
    for args in cases:
        step, step_c = _step_map(*args[:5])
        phi, gamma = np.eye(3), np.zeros((3, 2))
        for i in range(args[5]):
            phi, gamma = step @ phi, step @ gamma
            gamma[:, 0 if i < args[5] // 2 else 1] += step_c
        model = AxisModel.of(*args)
        assert model.phi.tobytes() == phi.tobytes(), args
        assert model.gamma.tobytes() == gamma.tobytes(), args
        assert model.phi.flags.c_contiguous and model.gamma.flags.c_contiguous


def test_a_run_start_makes_no_mjdata(monkeypatch):
    """A new loop on a world (a Gymnasium reset's) builds its servo command stage in the
    world's scratch MjData: making an MjData costs more than the rest of the stage."""
    world = World(scenario(duration_s=1.0, **STILL))
    ClosedLoop(world, np.random.default_rng(0))  # the scratch is made once, here
    made = []
    new = mujoco.MjData
    monkeypatch.setattr(mujoco, "MjData", lambda model: (made.append(model), new(model))[1])
    for seed in range(3):
        ClosedLoop(world, np.random.default_rng(seed)).run()
    assert made == []


def test_an_axis_made_again_for_the_same_numbers_is_copied_not_stepped(monkeypatch):
    """A reset that leaves a joint's inertia as it was (the tilt axis's at every start) gets
    the axis made before for the same numbers, bit for bit, without stepping the period
    again; its arrays are its own; numbers that differ in any bit (-0.0 against 0.0 too)
    are stepped."""
    from uwoc_mj.sim import servo_command

    stepped = []
    step_map = servo_command._step_map
    monkeypatch.setattr(servo_command, "_step_map",
                        lambda *args: stepped.append(args) or step_map(*args))
    monkeypatch.setattr(servo_command, "_MADE", {})
    args = (0.045203166666666655, 0.863, 0.1509, 5.660, 0.002, 50)
    first = AxisModel.of(*args)
    again = AxisModel.of(*args)
    assert len(stepped) == 1
    assert again.phi.tobytes() == first.phi.tobytes()
    assert again.gamma.tobytes() == first.gamma.tobytes()
    assert again.phi is not first.phi and not np.shares_memory(again.gamma, first.gamma)
    scalars = ('inertia_kg_m2', 'damping_n_m_s', 'kp_n_m_s', 'ki_n_m', 'timestep_s', 'steps',
               'switch_step')
    assert [getattr(again, k) for k in scalars] == [getattr(first, k) for k in scalars]
    AxisModel.of(*args[:1], 0.863, 0.1509, 5.660, 0.002, 49)
    AxisModel.of(np.nextafter(args[0], 1.0), *args[1:])
    assert len(stepped) == 3
    zero = AxisModel.of(0.0457, 0.0, 0.1509, 5.660, 0.002, 50)
    negative = AxisModel.of(0.0457, -0.0, 0.1509, 5.660, 0.002, 50)
    assert len(stepped) == 5 and math.copysign(1.0, negative.damping_n_m_s) == -1.0
    assert zero.phi.tobytes() == servo_command.AxisModel._stepped(
        0.0457, 0.0, 0.1509, 5.660, 0.002, 50).phi.tobytes()


def test_the_axes_read_from_one_forward_pass_are_each_axis_read_alone():
    """``from_models`` (a gimbal's axes from one forward pass at the start pose) gives each
    axis as ``from_model`` does it alone in a new MjData, bit for bit, at several poses."""
    world = _world()
    scratch = world.scratch_data()
    rng = np.random.default_rng(5)
    for _ in range(3):
        qpos = world.start_qpos.copy()
        qpos[world.ids.tilt_qpos] += rng.uniform(-0.4, 0.4)
        both = AxisModel.from_models(world.model, qpos, world.ids.velocity_loop,
                                     world.steps_per_period, scratch)
        for axis, got in zip(world.ids.velocity_loop, both, strict=True):
            alone = AxisModel.from_model(world.model, qpos, axis, world.steps_per_period)
            assert got.inertia_kg_m2.hex() == alone.inertia_kg_m2.hex()
            assert got.phi.tobytes() == alone.phi.tobytes()
            assert got.gamma.tobytes() == alone.gamma.tobytes()
