"""The gimbal as the servo it models (``[receiver.gimbal]``, ``uwoc_mj/sim/gimbal.py``).

Against the ROBOTIS Dynamixel XM430-W350's data sheet (e-Manual): commands in whole units of
0.229 rpm (halves rounded away from zero), an encoder of 4096 counts a turn on the output
shaft, 0.25 deg of backlash; the filters told the rate that was sent; each key at 0 gives back
the ideal gimbal, bit for bit, as the code before the servo ran it.
"""

import math

import mujoco
import numpy as np
import pytest
from helpers import scenario
from test_fuzz import LEAVES

import uwoc_mj
from uwoc_mj.errors import UserInputError
from uwoc_mj.resources import models_dir
from uwoc_mj.runner import Run
from uwoc_mj.scenario import Gimbal
from uwoc_mj.shapes import DEG
from uwoc_mj.sim import gimbal
from uwoc_mj.sim.gimbal import Servo
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.world import World

RPM = 2.0 * math.pi / 60.0
STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}
IDEAL = {"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0, "backlash_deg": 0.0}
KEYS = tuple(f"receiver.gimbal.{key}" for key in IDEAL)


def _servo(**keys) -> Servo:
    return Servo(Gimbal(**keys), period_s=0.1, rate_limit_rad_s=4.8)


def _recording_filter(loop: ClosedLoop) -> list[list[float]]:
    """The u the loop's tracker is told at each tick (step or coast), in order."""
    told = []
    tracker = loop.receiver.tracker
    step, coast = tracker.step, tracker.coast
    tracker.step = lambda reading, u: (told.append(list(u)), step(reading, u))[1]
    tracker.coast = lambda u, g=None: (told.append(list(u)), coast(u, g))[1]
    return told


# --------------------------------------------------------------------------- the data sheet


def test_the_defaults_are_the_xm430_w350_data_sheets():
    g = Gimbal()
    assert g.velocity_unit_rad_s == pytest.approx(0.229 * RPM, rel=1e-15)  # Goal Velocity(104)
    assert g.encoder_counts_per_rev == 4096  # resolution 4096 pulse/rev
    assert g.backlash_deg == 0.25  # 15 arcmin
    servo = _servo()
    assert math.degrees(servo.count_rad) == 360.0 / 4096 == 0.087890625  # "0.088 deg"
    # 4.8 rad/s (46 rpm no-load, models/receiver/README.md) holds 200 whole units.
    assert servo.max_units == 200 and servo.rate_limit_rad_s == pytest.approx(4.796, abs=1e-3)
    assert Servo(Gimbal(), 0.1, 4.8).unit_deg == pytest.approx(0.229 * 6.0 * 0.1, rel=1e-12)


@pytest.mark.parametrize(("wanted_units", "sent"), [
    (1.5, 2), (-1.5, -2), (2.5, 3), (0.5, 1), (-0.5, -1), (1.4999999, 1), (0.49, 0),
    (-0.49, 0), (0.0, 0), (3.0, 3), (199.7, 200), (200.6, 200), (1e9, 200), (-1e300, -200),
    (math.inf, 200)])
def test_a_command_is_sent_in_whole_units_halves_away_from_zero(wanted_units, sent):
    servo = _servo()
    n = servo.units(wanted_units * servo.unit_deg)
    assert n == sent and n * servo.unit_rad_s == sent * servo.unit_rad_s


def test_a_non_finite_command_or_angle_stays_non_finite_for_the_loops_checks():
    servo = _servo()
    assert math.isnan(servo.units(math.nan))
    assert math.isnan(servo.encoder_rad(math.nan)) and servo.encoder_rad(math.inf) == math.inf
    assert math.isnan(servo.reported_rate(math.nan))


def test_the_encoder_reads_whole_counts_of_360_over_4096_deg():
    servo = _servo()
    step = 2.0 * math.pi / 4096
    for counts, read in [(10.3, 10), (10.5, 11), (10.7, 11), (-10.3, -10), (-10.7, -11),
                         (0.49, 0), (4096.2, 4096)]:
        assert servo.encoder_rad(counts * step) == read * step
    angles = np.linspace(-3.0, 3.0, 1001)
    errors = np.array([servo.encoder_rad(a) for a in angles]) - angles
    assert np.max(np.abs(errors)) <= step / 2 + 1e-15


def test_backlash_a_reversal_leaves_the_output_still_for_b_of_motor_travel():
    """By hand: b = 0.25 deg, T = 0.1 s, the motor at +-1 deg/s (0.1 deg a period)."""
    servo = _servo(backlash_deg=0.25)
    motor_deg_s = [1, 1, 1, -1, -1, -1, -1, 1]
    # Gap from 0: +0.1 (output still), +0.125 (clipped: output 0.075), engaged (0.1); the
    # reversal: 0.025 and -0.075 (still), -0.125 (clipped: -0.05), engaged; reversal again.
    output_deg = [0.0, 0.075, 0.1, 0.0, 0.0, -0.05, -0.1, 0.0]
    got = [servo.output_rate(0, w * DEG) / DEG * 0.1 for w in motor_deg_s]
    assert got == pytest.approx(output_deg, abs=1e-12)
    # After the reversal the motor turned 0.1 + 0.1 + 0.05 = 0.25 deg = b before the output.
    still = sum(-w * 0.1 for w in motor_deg_s[3:5]) + (0.1 - 0.05)
    assert still == pytest.approx(0.25)
    assert servo.gap_rad[1] == 0.0  # the tilt axis has its own gap
    engaged = servo.output_rate(0, 1.0 * DEG)  # the gap at +b/2 again: the motor's rate
    servo.output_rate(0, 1.0 * DEG)
    assert servo.output_rate(0, 1.0 * DEG) == 1.0 * DEG and engaged != 1.0 * DEG
    servo.reset()
    assert servo.gap_rad == [0.0, 0.0]


# --------------------------------------------------------------------------- in the loop


def _loop(gimbal: dict, u_sequence, reference=None, angles=None, **sections
          ) -> tuple[ClosedLoop, list, list]:
    """A still-water loop whose commands are ``u_sequence`` (deg / period^2, then 0), with the
    u its filter was told and the actuator's ctrl at each tick (and, into ``reference``, the
    pan loop's reference angle at each tick, rad; into ``angles``, the pan joint's)."""
    s = scenario(duration_s=1.2, receiver={"gimbal": gimbal}, **STILL, **sections)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    told = _recording_filter(loop)
    ctrl = []
    act, integral, _ = loop.world.ids.velocity_loop[0]
    m, d = loop.world.model, loop.world.data
    loop.action = lambda lp: [u_sequence[lp.trace.rows] if lp.trace.rows < len(u_sequence)
                              else 0.0]

    def record(lp, k):
        ctrl.append(float(d.ctrl[act]))
        assert d.ctrl[integral] == d.ctrl[act]  # both actuators of the loop get the rate
        if reference is not None:
            reference.append(float(d.act[m.actuator_actadr[integral]]))
        if angles is not None:
            angles.append(float(d.qpos[loop.world.ids.pan_qpos]))

    loop.after_tick.append(record)
    loop.run()
    return loop, told, ctrl


def test_the_loop_sends_whole_units_and_tells_the_filter_the_change_it_sent():
    unit = Gimbal().velocity_unit_rad_s
    servo = _servo()
    asked = [1.5, 0.3, -0.6, 0.2, 1000.0, -2.4, -0.5]  # in units of rate change per period
    loop, told, _ = _loop({"backlash_deg": 0.0}, [a * servo.unit_deg for a in asked])
    # Rates sent (units), one period late (eq. 6): 0; round(1.5) = 2; round(2.3) = 2;
    # round(1.4) = 1; round(1.2) = 1; 1001 clipped to 200; round(197.6) = 198; round(197.5)
    # = 198 (half away from zero), then held.
    sent = [0, 2, 2, 1, 1, 200, 198, 198, 198]
    cmd = loop.trace.column("gimbal_rate_cmd_rad_s")
    assert list(cmd[: len(sent)]) == [n * unit for n in sent]  # exactly what was sent
    applied = np.diff(np.r_[0, sent]) * servo.unit_deg
    assert np.allclose([u[0] for u in told[: len(sent)]], applied, rtol=0, atol=1e-12)
    asked_applied = np.r_[0.0, asked, 0.0] * servo.unit_deg
    assert np.any(np.abs(asked_applied - applied) > 100 * servo.unit_deg)  # saturated
    assert loop.rate_limit_deg_per_period == pytest.approx(200 * servo.unit_deg)


def test_the_filter_is_told_the_quantised_rate_under_the_built_in_controller():
    s = scenario(duration_s=5.0, receiver={"initial_pan_deg": 5.0}, **STILL)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    told = _recording_filter(loop)
    trace = loop.run()
    unit = s.receiver.gimbal.velocity_unit_rad_s
    units = trace.column("gimbal_rate_cmd_rad_s") / unit
    assert np.array_equal(units, np.round(units)) and np.any(units != 0)  # whole units
    rate_deg = units * _servo().unit_deg
    assert np.allclose([u[0] for u in told], np.diff(np.r_[0.0, rate_deg]), atol=1e-12)
    # ... and not what the controller asked for, which is seldom a whole unit.
    asked = np.r_[0.0, trace.column("u")[:-1]]
    assert np.max(np.abs(asked - np.diff(np.r_[0.0, rate_deg]))) > 0.1 * _servo().unit_deg


def test_the_trackers_read_the_encoder_in_counts_and_the_truth_stays_exact():
    s = scenario(duration_s=5.0, receiver={"initial_pan_deg": 3.0},
                 estimator={"kind": "target_motion"}, **STILL)
    loop = ClosedLoop(World(s), np.random.default_rng(0))
    rates = []
    tracker = loop.receiver.tracker
    step = tracker.step
    tracker.step = lambda reading, u: (rates.append(reading.gimbal_rate_deg[0]),
                                       step(reading, u))[1]
    pan, count_deg = [], 360.0 / 4096
    loop.after_tick.append(lambda lp, k: pan.append(
        (lp.encoder_rad()[0], float(lp.world.data.qpos[lp.world.ids.pan_qpos]))))
    trace = loop.run()
    counts = np.array(rates) / count_deg
    assert len(rates) >= 10 and np.allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.any(np.round(counts) != 0)  # the gimbal moved, in whole counts
    read, true = np.array(pan).T
    assert np.allclose(read / (2 * math.pi / 4096), np.round(read / (2 * math.pi / 4096)),
                       rtol=0, atol=1e-9)
    assert np.max(np.abs(read - true)) <= math.pi / 4096 + 1e-15 and np.any(read != true)
    # The truth (phi, the metrics' input) is not quantised.
    phi_counts = trace.column("phi_rad") / (2 * math.pi / 4096)
    assert not np.allclose(phi_counts, np.round(phi_counts), atol=1e-3)


def test_the_environment_observes_the_servo_as_it_reports_itself():
    env = uwoc_mj.AlignEnv("default", duration_s=2.0)
    names = env.observation_names
    env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step([0.3 / env.rate_limit])  # 0.3 rad/s, as a fraction of the limit
    d, ids = env.world.data, env.world.ids
    count, unit = 2 * math.pi / 4096, env.scenario.receiver.gimbal.velocity_unit_rad_s
    angle, rate = obs[names.index("gimbal_pan_rad")], obs[names.index("gimbal_pan_rate_rad_s")]
    assert angle == math.floor(d.qpos[ids.pan_qpos] / count + 0.5) * count != d.qpos[ids.pan_qpos]
    assert rate == math.floor(d.qvel[ids.pan_dof] / unit + 0.5) * unit
    assert obs[names.index("rate_cmd_pan_rad_s")] == round(0.3 / unit) * unit  # as sent
    env.close()


def test_backlash_in_the_loop_the_output_shaft_waits_for_the_slack():
    """The motor at +1 deg/s for three periods, then -1 deg/s: the output shaft (the joint)
    turns by the hand-computed angles each period, and stays still while the motor takes up
    the slack after the reversal (the command stage, sim/servo_command.py, makes the servo's
    loop turn the joint as the output's rate says)."""
    period = 0.1
    u = [0.1, 0.0, 0.0, -0.2]  # deg per period per period: the rate 0, +0.1, ... -0.1
    angles = []
    loop, _, _ = _loop({"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0}, u,
                       controller={"kind": "none"}, angles=angles)
    motor = loop.trace.column("gimbal_rate_cmd_rad_s")[:8] / DEG * period
    assert motor == pytest.approx([0.0, 0.1, 0.1, 0.1, -0.1, -0.1, -0.1, -0.1], abs=1e-12)
    output = np.degrees(np.diff(angles[:9]))
    assert output == pytest.approx([0.0, 0.0, 0.075, 0.1, 0.0, 0.0, -0.05, -0.1], abs=1e-4)


# --------------------------------------------------------------------------- off is ideal

def _ideal(name: str):
    return uwoc_mj.load_scenario(name).with_({k: 0 for k in KEYS})


def _servo_never_consulted(monkeypatch):
    """Every servo effect raises if called: with each key at 0 none may be."""
    from uwoc_mj.sim import gimbal

    def refuse(*args, **kwargs):
        raise AssertionError("the servo was consulted with every key at 0")

    for name in ("units", "output_rate", "encoder_rad"):
        monkeypatch.setattr(gimbal.Servo, name, refuse)


@pytest.mark.parametrize("name", ["default", "quadrant"])
def test_every_key_at_zero_gives_the_ideal_gimbal(name, monkeypatch):
    """With every [receiver.gimbal] key at 0 the loop never rounds a command, never reads an
    encoder count and never takes up slack: the commands are the controllers' own and the
    trackers read the joint's exact angle."""
    _servo_never_consulted(monkeypatch)
    run = Run(_ideal(name))
    run.simulate()
    tr = run.trace
    assert tr.rows == run.loop.n_ticks
    enc = run.loop.encoder_rad()
    d, ids = run.world.data, run.world.ids
    assert enc == (d.qpos[ids.pan_qpos], d.qpos[ids.tilt_qpos])


def test_the_environment_at_zero_observes_the_ideal_gimbal(monkeypatch):
    _servo_never_consulted(monkeypatch)
    env = uwoc_mj.AlignEnv(_ideal("quadrant"), duration_s=3.0)
    names = env.observation_names
    env.reset(seed=7)
    for i in range(20):
        obs, *_ = env.step([0.05 * math.sin(i), -0.03 * math.cos(i)])
    d, ids = env.world.data, env.world.ids
    assert obs[names.index("gimbal_pan_rad")] == d.qpos[ids.pan_qpos]
    assert obs[names.index("gimbal_pan_rate_rad_s")] == d.qvel[ids.pan_dof]
    env.close()


@pytest.mark.parametrize("key", sorted(IDEAL))
def test_each_key_at_zero_removes_its_own_effect_and_only_it(key):
    """Every key but one at its data-sheet default: the one at 0 is ideal, the others act."""
    servo = _servo(**{key: 0 if key == "encoder_counts_per_rev" else 0.0})
    assert servo.quantised == (key != "velocity_unit_rad_s")
    assert (servo.count_rad > 0) == (key != "encoder_counts_per_rev")
    assert servo.backlash == (key != "backlash_deg")
    if key == "encoder_counts_per_rev":
        assert servo.encoder_rad(0.123456789) == 0.123456789
    if key == "velocity_unit_rad_s":
        assert servo.reported_rate(0.0123456789) == 0.0123456789


def test_the_same_seed_gives_the_same_servo_run_bit_for_bit():
    a = uwoc_mj.simulate("tracking_sway", seed=3, duration_s=10.0)
    b = uwoc_mj.simulate("tracking_sway", seed=3, duration_s=10.0)
    for name in a.trace:
        assert np.array_equal(a.trace[name], b.trace[name], equal_nan=True), name
    ideal = uwoc_mj.simulate("tracking_sway", seed=3, duration_s=10.0,
                             overrides={k: 0 for k in KEYS})
    assert not np.array_equal(a.trace["gimbal_rate_cmd_rad_s"],
                              ideal.trace["gimbal_rate_cmd_rad_s"])


# --------------------------------------------------------------------------- the keys


def test_the_keys_are_fuzzed_and_checked():
    fuzzed = {key for key, _, _ in LEAVES}
    assert set(KEYS) <= fuzzed
    for key, bad in [("velocity_unit_rad_s", -0.1), ("velocity_unit_rad_s", 2.0),
                     ("encoder_counts_per_rev", -1), ("encoder_counts_per_rev", 4096.5),
                     ("backlash_deg", -0.25), ("backlash_deg", 10.0),
                     ("velocity_unit_rad_s", 5e-324), ("velocity_unit_rad_s", 1e-7)]:
        with pytest.raises(UserInputError, match=f"receiver.gimbal.{key}"):
            scenario(receiver={"gimbal": {key: bad}})


# --------------------------------------------------------------------------- the velocity loop


def test_the_velocity_loop_gains_are_the_e_manuals_defaults_in_si():
    """By hand: K_vP = 100 / 128 and K_vI = 1920 / 65536 PWM units per 0.229 rpm (per firmware
    step for the I gain), PWM 885 = 100 % duty = the 4.1 N m stall torque, 1 kHz assumed:
    k_P = 0.7813 x 4.1 / (885 x 0.023981) = 0.1509 N m s/rad, 1/132 of the kv = 20 that stood
    in for it; k_I = 0.029297 x 1000 x 0.19319 = 5.660 N m/rad."""
    g = Gimbal()
    assert (g.velocity_p_gain, g.velocity_i_gain, g.velocity_loop_hz) == (100, 1920, 1000.0)
    kp, ki = gimbal.velocity_loop_gains(g, 4.1)
    per_unit = 4.1 / 885 / (0.229 * RPM)
    assert per_unit == pytest.approx(0.193187, rel=1e-5)
    assert kp == pytest.approx(0.15093, rel=1e-4) and ki == pytest.approx(5.6598, rel=1e-4)
    assert 20.0 / kp == pytest.approx(132.5, abs=0.1)
    doubled = gimbal.velocity_loop_gains(Gimbal(velocity_loop_hz=2000.0), 4.1)
    assert doubled == pytest.approx((kp, 2 * ki), rel=1e-15)  # the rate scales only k_I


def test_the_mjcf_holds_the_defaults_and_the_keys_reach_the_model():
    """receiver.xml's numbers are the defaults' conversion (to its 4 digits); a scenario's own
    gains, at either end, are what the model runs."""
    world = World(scenario(**STILL))
    m = world.model
    kp, ki = gimbal.velocity_loop_gains(Gimbal(), 4.1)
    for vel, integral, joint in world.ids.velocity_loop:
        assert m.jnt_actfrcrange[joint, 1] == 4.1
        assert m.actuator_gainprm[vel, 0] == pytest.approx(kp, rel=1e-15)
        assert m.actuator_gainprm[integral, 0] == pytest.approx(ki, rel=1e-15)
    raw = mujoco.MjModel.from_xml_path(str(models_dir() / "scene.xml"))
    assert raw.actuator(world.ids.act_pan).gainprm[0] == pytest.approx(kp, rel=1e-3)
    assert raw.actuator(world.ids.velocity_loop[0][1]).gainprm[0] == pytest.approx(ki, rel=1e-3)
    own = {"velocity_p_gain": 300, "velocity_i_gain": 960, "velocity_loop_hz": 4000.0}
    s = uwoc_mj.load_scenario("duplex").with_(
        {f"transmitter.gimbal.{k}": v for k, v in own.items()})
    world = World(s)
    m = world.model
    rx = gimbal.velocity_loop_gains(s.receiver.gimbal, 4.1)
    tx = gimbal.velocity_loop_gains(s.transmitter.gimbal, 4.1)
    assert tx == pytest.approx((3 * kp, 2 * ki), rel=1e-12)
    for ids, (p, i) in ((world.ids.velocity_loop, rx), (world.tx_gimbal.velocity_loop, tx)):
        for vel, integral, _ in ids:
            assert m.actuator_gainprm[vel, 0] == p and m.actuator_biasprm[vel, 2] == -p
            assert m.actuator_gainprm[integral, 0] == i and m.actuator_biasprm[integral, 1] == -i


def test_a_gimbal_started_off_target_holds_still_under_a_zero_command():
    """The loop's integral starts at the joint's angle: with no rate asked for, a gimbal started
    5 deg off stays where it is (an integral started at 0 would pull it back 5 deg)."""
    s = scenario(duration_s=2.0, receiver={"initial_pan_deg": 5.0, "initial_tilt_deg": 3.0},
                 controller={"kind": "none"}, **STILL)
    world = World(s)
    m, d = world.model, world.data
    start = d.qpos[[world.ids.pan_qpos, world.ids.tilt_qpos]].copy()
    for _, integral, joint in world.ids.velocity_loop:
        assert d.act[m.actuator_actadr[integral]] == d.qpos[m.jnt_qposadr[joint]]
    mujoco.mj_step(m, d, 500)
    moved = d.qpos[[world.ids.pan_qpos, world.ids.tilt_qpos]] - start
    assert np.max(np.abs(moved)) < 1e-3 * DEG


def test_both_velocity_gains_at_zero_are_refused():
    with pytest.raises(UserInputError, match="receiver.gimbal.velocity_i_gain: expected "
                                             "velocity_p_gain or velocity_i_gain above 0"):
        scenario(receiver={"gimbal": {"velocity_p_gain": 0, "velocity_i_gain": 0}})
    for key, bad in [("velocity_p_gain", 16384), ("velocity_i_gain", -1),
                     ("velocity_loop_hz", 0.0), ("velocity_loop_hz", 2e4)]:
        with pytest.raises(UserInputError, match=f"receiver.gimbal.{key}"):
            scenario(receiver={"gimbal": {key: bad}})


def test_a_velocity_unit_written_as_the_data_sheets_rpm_figure_is_warned_about():
    """The XM430-W350's Goal Velocity unit is 0.229 rpm = 0.229 * 2 pi / 60 = 0.02398 rad/s;
    the data sheet's 0.229 written as rad/s was taken without a word, a unit of 13.1 deg/s.
    The check warns above 0.05 rad/s (at the output), naming the rpm conversion; the default
    unit, 0.05 itself and a gimbal held still (no command sent) are silent."""
    from uwoc_mj.design.check import check
    from uwoc_mj.scenario import STILL_GIMBAL, Scenario

    def lines(unit, **more):
        s = Scenario().with_({"receiver.gimbal.velocity_unit_rad_s": unit, **more})
        return [v for v in check(s, motion=False).verdict_lines() if "velocity_unit" in v]

    (line,) = lines(0.229)
    assert line.startswith("WARNING: receiver.gimbal.velocity_unit_rad_s = 0.229 rad/s (at the "
                           f"output) is {math.degrees(0.229):.3g} deg/s a unit, "
                           f"{0.229 / 4.8:.3g} of the gimbal's 4.8 rad/s rate limit")
    assert f"0.229 rpm = {0.229 * 2 * math.pi / 60:.4f} rad/s" in line
    assert "0.229 rpm = 0.0240 rad/s" in line
    assert len(lines(0.051)) == 1
    assert lines(Gimbal().velocity_unit_rad_s) == [] and lines(0.05) == []
    assert lines(0.229, **STILL_GIMBAL) == []
