"""The closed loop's compiled per-tick helpers (sim/tick_native.py) against their Python
references: the servo command stage's Goal Velocities and state bit for bit over random
histories, the trace row's writes, and the loop's trace with and without them."""

import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.runner import Run
from uwoc_mj.sim import tick_native
from uwoc_mj.sim.gimbal import Servo
from uwoc_mj.sim.servo_command import AxisModel, ServoCommand

pytestmark = pytest.mark.skipif(tick_native.module() is None,
                                reason="uwoc_mj.sim._tick is not built")

CONTINUOUS = {"velocity_unit_rad_s": 0.0, "encoder_counts_per_rev": 0}


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def _stages(gimbal: dict):
    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    servo = Servo(scenario(receiver={"gimbal": gimbal}).receiver.gimbal, 0.1, 4.8)
    return (ServoCommand([model, model], servo, 4.8, kernel="c"),
            ServoCommand([model, model], servo, 4.8, kernel="python"), servo)


@pytest.mark.parametrize("gimbal", [{}, CONTINUOUS], ids=["whole units", "continuous"])
def test_the_compiled_stage_sends_and_keeps_what_the_reference_does(gimbal):
    """2000 ticks of random rates, encoder readings and joint rates (some huge, so that the
    rate limit clips): the same Goal Velocities and the same state, bit for bit."""
    c, py, servo = _stages(gimbal)
    rng = np.random.default_rng(7)
    count = servo.count_rad or 1e-3
    start = (0.01, -0.02)
    c.begin(start)
    py.begin(start)
    angle = np.array(start)
    for _ in range(2000):
        rate = rng.normal(0.0, 0.3, 2) * (100.0 if rng.random() < 0.05 else 1.0)
        angle = angle + rate * 0.1 + rng.normal(0.0, 2 * count, 2)
        encoder = tuple(servo.encoder_rad(float(a)) for a in angle)
        joint = tuple(float(v) for v in rate + rng.normal(0.0, 0.01, 2))
        ctrl = np.array(rate)  # the loop hands the stage numpy scalars from MjData's ctrl
        got = c.plan((ctrl[0], ctrl[1]), encoder, joint)
        want = py.plan((ctrl[0], ctrl[1]), encoder, joint)
        assert _bits(got) == _bits(want) and _bits(c.second) == _bits(py.second)
        for ours, theirs in zip(c.state(), py.state(), strict=True):
            assert _bits(ours) == _bits(theirs)


def test_a_non_finite_rate_meets_the_references_error():
    """A blown-up rate reaches the rounding: the reference's own error, its state as after."""
    c, py, _ = _stages({})
    c.begin((0.0, 0.0))
    py.begin((0.0, 0.0))
    for stage in (c, py):
        with pytest.raises(ValueError, match="NaN"):
            stage.plan((math.nan, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert [_bits(x) for x in c.state()] == [_bits(x) for x in py.state()]


@pytest.mark.parametrize("gimbal", [{}, CONTINUOUS], ids=["whole units", "continuous"])
def test_the_compiled_first_send_is_send_firsts_reference(gimbal):
    """send_first through the compiled ``first`` (ctrl read, planned and written in one call)
    against the reference stage's plan and writes, over random ticks, some of them a
    non-finite rate (the reference's own error, the state as after it): the same ctrl, Goal
    Velocities and state, bit for bit."""
    from uwoc_mj.sim.servo_command import send_first

    c, py, servo = _stages(gimbal)
    rng = np.random.default_rng(9)
    count = servo.count_rad or 1e-3
    c.begin((0.01, -0.02))
    py.begin((0.01, -0.02))
    act_rate = ((1, 4), (6, 2))
    angle = np.array((0.01, -0.02))
    errors = 0
    for k in range(2000):
        rate = rng.normal(0.0, 0.3, 2) * (100.0 if rng.random() < 0.05 else 1.0)
        angle = angle + rate * 0.1 + rng.normal(0.0, 2 * count, 2)
        encoder = tuple(servo.encoder_rad(float(a)) for a in angle)
        joint = tuple(float(v) for v in rate + rng.normal(0.0, 0.01, 2))
        ctrl = rng.normal(size=8)
        ctrl[1], ctrl[6] = rate
        if k % 500 == 499:
            ctrl[1] = math.nan
        ctrls = [ctrl, ctrl.copy()]
        outcomes = []
        for stage, ctrl in zip((c, py), ctrls, strict=True):
            try:
                send_first(ctrl, stage, act_rate, encoder, joint)
                outcomes.append(None)
            except ValueError as error:
                outcomes.append(str(error))
        assert outcomes[0] == outcomes[1]
        errors += outcomes[0] is not None
        assert _bits(ctrls[0]) == _bits(ctrls[1])
        assert _bits(c.first) == _bits(py.first) and _bits(c.second) == _bits(py.second)
        for ours, theirs in zip(c.state(), py.state(), strict=True):
            assert _bits(ours) == _bits(theirs)
    assert errors == (0 if gimbal else 4)  # no rounding for a nan to meet: no error


def test_put_writes_what_single_writes_do():
    row_c, row_py = np.full(10, np.nan), np.full(10, np.nan)
    index = (3, 0, 9, 5)
    values = (True, np.float64(0.1), 2, -math.inf)
    tick_native.module().put(row_c, index, values)
    tick_native.put_python(row_py, index, values)
    assert _bits(row_c) == _bits(row_py)
    with pytest.raises(IndexError):
        tick_native.module().put(row_c, (10,), (1.0,))
    with pytest.raises(ValueError):
        tick_native.module().put(row_c, (1, 2), (1.0,))


def test_an_array_not_of_float64_is_refused_not_read_as_doubles():
    """encoder's qpos and attitude's quaternion and rates: an int64 array is the size of a
    float64 one, so only its format tells them apart."""
    native, ints = tick_native.module(), np.zeros(10, dtype=np.int64)
    with pytest.raises(ValueError, match="float64"):
        native.encoder(ints, 1, 2, 0.0)
    with pytest.raises(ValueError, match="float64"):
        native.attitude(np.zeros(20), tuple(range(6)), ints[:4], np.zeros(3))
    with pytest.raises(ValueError, match="float64"):
        native.attitude(np.zeros(20), tuple(range(6)), np.zeros(4), ints[:3])


@pytest.mark.parametrize("sections", [
    {}, {"link": {"mode": "duplex"}, "transmitter": {"steering": "gimbal"}},
    {"receiver": {"gimbal": {**CONTINUOUS, "backlash_deg": 0.0}}},
], ids=["default", "duplex", "ideal gimbal"])
def test_the_loop_traces_the_same_with_and_without_the_compiled_helpers(sections, monkeypatch):
    runs = []
    for built in (True, False):
        tick_native._loaded.clear()
        if not built:
            tick_native._loaded["module"] = None
        runs.append(Run(scenario(duration_s=3.0, **sections)).loop.run().filled.copy())
    tick_native._loaded.clear()
    assert runs[0].shape == runs[1].shape and _bits(runs[0]) == _bits(runs[1])


@pytest.mark.parametrize("loop", [True, False])
def test_the_precomputed_path_walks_as_the_reference_does(loop):
    """drift kind "path": the polyline's segments computed once give, at every time, the
    position and velocity the reference computes from scratch, bit for bit."""
    from uwoc_mj.motion.drift import PolylinePath, _path_reference_numpy

    points = np.array([[0.0, 0.0, 2.0], [5.0, 1.0, 2.0], [7.0, 1.0, 2.0], [7.0, 1.0, 2.0],
                       [7.0, -1.0, 2.5]])
    path = PolylinePath(points, loop)
    for t in np.linspace(0.0, 400.0, 4001):
        got = path.at(0.15, float(t))
        want = _path_reference_numpy(points, 0.15, loop, float(t))
        assert [_bits(g) for g in got] == [_bits(w) for w in want]


@pytest.mark.parametrize("sections", [
    {}, {"link": {"mode": "duplex"}, "transmitter": {"steering": "gimbal"}},
    {"transmitter": {"drift": {"kind": "path", "speed_m_s": 0.5,
                               "waypoints_m": [[5.0, 1.0, 2.0], [7.0, 1.0, 2.0]]}}},
], ids=["default", "duplex", "path"])
def test_the_split_tick_step_is_mujocos_step_with_the_tick_as_its_callback(sections):
    """ClosedLoop.run steps the tick's physics step as mj_step1, the tick, mj_step2
    (ClosedLoop.step_tick, which the Gymnasium env steps too); a caller that installs
    ClosedLoop.tick_callback for an mj_step gets the same trace and state, bit for bit."""
    import mujoco

    from uwoc_mj.sim.loop import installed_callback

    runs = []
    for split in (True, False):
        loop = Run(scenario(duration_s=3.0, **sections)).loop
        m, d = loop.world.model, loop.world.data
        if split:
            loop.run()
        else:
            loop.begin()
            for _ in range(loop.n_ticks):
                with installed_callback(loop.tick_callback):
                    mujoco.mj_step(m, d, 1)
                loop.step_between_ticks(1, loop.world.steps_per_period)
        runs.append((loop.trace.filled.copy(), d.qpos.copy(), d.qvel.copy(), d.act.copy()))
    for ours, theirs in zip(*runs, strict=True):
        assert ours.shape == theirs.shape and _bits(ours) == _bits(theirs)


def test_the_compiled_attitude_is_write_attitudes():
    """Random unit and non-unit quaternions (beyond the asin's domain), exact axes, nan: the
    same roll, pitch, yaw and rates, bit for bit."""
    from uwoc_mj.sim.trace import COLUMN, attitude_columns, write_attitude

    columns = attitude_columns("tx")
    rng = np.random.default_rng(11)
    quats = [rng.normal(size=4) for _ in range(3000)]
    quats += [q / np.linalg.norm(q) for q in quats[:1000]]
    quats += [np.array(q, dtype=float) for q in ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0),
                                                 (0, 0, 0, -1), (0.5, 0.5, 0.5, 0.5),
                                                 (math.nan, 0, 0, 1), (math.inf, 0, 0, 0))]
    row_c, row_py = np.full(len(COLUMN), np.nan), np.full(len(COLUMN), np.nan)
    for q in quats:
        omega = rng.normal(size=3)
        tick_native.module().attitude(row_c, columns, q, omega)
        write_attitude(row_py, columns, q.tolist(), omega.tolist())
        assert _bits(row_c) == _bits(row_py)


@pytest.mark.parametrize("backlash_deg", [0.25, 0.0])
def test_the_compiled_send_is_gimbal_sends(backlash_deg):
    """Random rates through the backlash's play operator: the same ctrl and gaps, bit for
    bit, one axis and two."""
    from uwoc_mj.sim.gimbal import send

    config = scenario(receiver={"gimbal": {"backlash_deg": backlash_deg}}).receiver.gimbal
    ours, theirs = Servo(config, 0.1, 4.8), Servo(config, 0.1, 4.8)
    act_rate, act_scan = ((0, 1), (2, 3)), (4, 5)
    ctrl_c, ctrl_py = np.zeros(6), np.zeros(6)
    rng = np.random.default_rng(5)
    for i in range(3000):
        rate = rng.normal(0.0, 0.05, 2) * (0.0 if i % 9 == 0 else 1.0)
        scan = tuple(rng.normal(0.0, 3.0, 2).tolist())
        two = bool(i % 2)
        tick_native.module().send(ctrl_c, ours.gap_rad, ours.half_gap_rad, ours.period_s,
                                  ours.backlash, (0, 1, 2, 3, 4, 5), rate[0], rate[1],
                                  scan[0], scan[1] if two else 0.0, two)
        send(ctrl_py, theirs, act_rate, (rate[0], rate[1]), act_scan, scan, two)
        assert _bits(ctrl_c) == _bits(ctrl_py) and _bits(ours.gap_rad) == _bits(theirs.gap_rad)


@pytest.mark.parametrize("gimbal", [{}, CONTINUOUS], ids=["whole units", "continuous"])
def test_the_compiled_eq6_and_encoder_are_the_ends_own(gimbal):
    """Eq. 6's rates (random rates and commands, some past the rate limit) and the encoder's
    readings: the same numbers, bit for bit, and the same rates kept; u left as it was where
    eq. 6 leaves it (the same object)."""
    from uwoc_mj.sim.end import eq6_rates

    config = scenario(receiver={"gimbal": gimbal}).receiver.gimbal
    servo = Servo(config, 0.1, 4.8)
    native = tick_native.module()
    rng = np.random.default_rng(13)
    ours, theirs = [0.0, 0.0], [0.0, 0.0]
    qpos = np.zeros(4)
    for i in range(3000):
        u = (rng.normal(0.0, 3.0, 1 + i % 2) * (30.0 if i % 17 == 0 else 1.0)).tolist()
        got = native.eq6(ours, u, servo.quantised, servo.unit_deg, servo.max_units,
                         servo.unit_rad_s, 27.5, 0.17)
        want = eq6_rates(servo, theirs, u, 27.5, 0.17)
        assert [_bits(x) for x in got] == [_bits(x) for x in want] and ours == theirs
        assert all(g is v for g, v, w in zip(got[1], u, want[1], strict=True) if w is v)
        qpos[1], qpos[3] = rng.normal(0.0, 2.0, 2)
        assert _bits(native.encoder(qpos, 1, 3, servo.count_rad)) == _bits(
            [servo.encoder_rad(qpos[1]) if servo.count_rad else qpos[1],
             servo.encoder_rad(qpos[3]) if servo.count_rad else qpos[3]])
    assert native.eq6([0.0, 0.0], [np.float64(1.0)], True, 1.0, 5, 1.0, 9.0, 1.0) is None


def test_asking_for_the_compiled_stage_unbuilt_names_the_package_s_build_command(monkeypatch):
    from uwoc_mj.resources import build_command

    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    servo = Servo(scenario().receiver.gimbal, 0.1, 4.8)
    monkeypatch.setattr(tick_native, "_loaded", {"module": None})
    with pytest.raises(RuntimeError, match="is not built") as refused:
        ServoCommand([model, model], servo, 4.8, kernel="c")
    assert build_command() in str(refused.value)


def test_asking_for_the_compiled_stage_of_a_stale_build_says_it_is_stale(monkeypatch):
    """A _tick built from an older tick_module.c (its version not tick_native.VERSION) is not
    loaded: asked for by name (kernel "c"), the stage says what differs and how to rebuild,
    not that nothing is built; tick_native.missing() the same."""
    import importlib
    import types

    from uwoc_mj.resources import build_command

    model = AxisModel.of(0.0457, 0.863, 0.1509, 5.660, 0.002, 50)
    servo = Servo(scenario().receiver.gimbal, 0.1, 4.8)
    stale = types.SimpleNamespace(layout=tick_native.LAYOUT, n_params=tick_native.N_PARAMS,
                                  version=tick_native.VERSION - 1)
    monkeypatch.setattr(tick_native, "_loaded", {})
    monkeypatch.setattr(importlib, "import_module", lambda name, *args: stale)
    with pytest.warns(RuntimeWarning, match="rebuild it"):
        assert tick_native.module() is None
    assert tick_native.missing() == tick_native._loaded["problem"]
    with pytest.raises(RuntimeError, match="built from other C files") as refused:
        ServoCommand([model, model], servo, 4.8, kernel="c")
    assert f"version {tick_native.VERSION - 1}, expected {tick_native.VERSION}" in str(
        refused.value) and build_command() in str(refused.value)
    assert "not built" not in str(refused.value)


def test_the_compiled_sway_pushes_the_body_the_drift_pushes(monkeypatch):
    """A vehicle's hull is massless (its welded body keeps the mass: drift.pushed_body,
    fresh13), and the drift's apply pushes that body; the compiled sway stage, with the ideal
    pilot (a vehicle kind that keeps the base's pilot, here the BlueROV2's hull given one),
    pushes it too: the run's trace the same bit for bit with the stage or without (it pushed
    the massless hull before, 1.8 rad apart in theta within 3 s)."""
    from uwoc_mj import scenario as sc
    from uwoc_mj.motion.vehicles import IdealPilot
    from uwoc_mj.resources import scenarios_dir
    from uwoc_mj.sim import loop as loop_module

    s = sc.with_overrides(sc.load(scenarios_dir() / "bluerov2_sway.toml"), duration_s=3.0)

    def run() -> Run:
        r = Run(s)
        r.loop.disturbance.pilot = IdealPilot()
        r.simulate()
        return r

    staged = run()
    assert staged.loop._sway is not None
    assert staged.loop.world.model.body_mass[staged.loop.world.ids.tx_body] == 0.0
    monkeypatch.setattr(loop_module, "sway_stage", lambda *args: None)
    applied = run()
    assert applied.loop._sway is None
    assert staged.trace.filled.tobytes() == applied.trace.filled.tobytes()


@pytest.mark.parametrize("drift", [{}, {"amplitude_m": [3.0, 20.0, 0.5], "period_s": 0.7,
                                        "max_thrust_n": 5.0}], ids=["default", "clipped"])
def test_the_compiled_sway_is_the_drifts_apply(drift):
    """The sway drift on the default hull (the ideal pilot) at random hull positions,
    velocities and times, some far off the reference so that the thrust limit clips: the
    same wrench and the same xfrc_applied as SwayDrift.apply, bit for bit."""
    loop = Run(scenario(transmitter={"drift": {"kind": "sway", **drift}})).loop
    loop.begin()
    d, body = loop.world.data, loop.world.ids.tx_body
    stage = tick_native.sway_stage(loop.disturbance, d, body)
    assert stage is not None
    _stage_is_apply(loop.disturbance, stage, d, body, np.random.default_rng(5), 1e4)


def _stage_is_apply(drift, stage, d, body, rng, t_max) -> None:
    """``stage(t)`` writes the wrench and xfrc_applied that ``drift.apply`` writes, bit for
    bit, over 3000 periods at random hull positions and velocities (some far off the
    reference, so that the thrust limit clips), on the 0.1 s grid and at random times up to
    ``t_max``."""
    pos, vel = drift.position_m, drift.velocity_m_s
    start = pos.copy()
    for k in range(3000):
        pos[:] = start + rng.normal(scale=10.0 ** rng.uniform(-6, 1), size=3)
        vel[:] = rng.normal(scale=10.0 ** rng.uniform(-6, 1), size=3)
        t = k * 0.1 if k % 2 else rng.uniform(0.0, t_max)
        drift.apply(k, t, d)
        want = (drift.wrench.copy(), d.xfrc_applied[body].copy())
        d.xfrc_applied[body] = np.nan
        drift.wrench[:3] = np.nan  # apply writes these three (and copies all six)
        stage(t)
        assert _bits(drift.wrench) == _bits(want[0])
        assert _bits(d.xfrc_applied[body]) == _bits(want[1])


@pytest.mark.parametrize("sections", [
    {"transmitter": {"drift": {"kind": "waves"}}},
    {"transmitter": {"drift": {"kind": "waves", "height_m": 3.0, "wave_period_s": 0.5,
                               "direction_deg": 30.0}},
     "water": {"surface_z_m": 60.0}},
], ids=["default", "deep water"])
def test_the_compiled_waves_are_the_drifts_apply(sections):
    """The waves drift on the default hull (the ideal pilot) at random hull positions (below
    the seabed and above the surface too, where the depth is clamped) and times: the same
    medium velocity, wrench and xfrc_applied as WavesDrift.apply, bit for bit, in shallow
    water and where k h passes the exponentials' threshold."""
    from uwoc_mj.motion.drift import _SINH_SAFE

    loop = Run(scenario(**sections)).loop
    loop.begin()
    d, body, drift = loop.world.data, loop.world.ids.tx_body, loop.disturbance
    stage = tick_native.sway_stage(drift, d, body)
    assert stage is not None and loop._sway is not None
    assert (drift._k * drift.depth_m >= _SINH_SAFE) == ("surface_z_m" in str(sections))
    pos, wind = drift.position_m, loop.world.model.opt.wind
    rng = np.random.default_rng(6)
    start = pos.copy()
    for k in range(3000):
        pos[:] = start + rng.normal(scale=10.0 ** rng.uniform(-6, 1.5), size=3)
        t = k * 0.1 if k % 2 else rng.uniform(0.0, 1e4)
        drift.apply(k, t, d)
        want = (wind.copy(), drift.wrench.copy(), d.xfrc_applied[body].copy())
        d.xfrc_applied[body] = np.nan
        wind[:] = np.nan
        drift.wrench[:3] = np.nan
        assert stage(t) is True
        got = (wind, drift.wrench, d.xfrc_applied[body])
        assert [_bits(g) for g in got] == [_bits(w) for w in want]
    pos[0] = np.nan  # a velocity that is not finite: left to apply, nothing written
    wind[:] = 1.5
    assert stage(1.0) is False and wind.tolist() == [1.5, 1.5, 1.5]


@pytest.mark.parametrize("drift", [
    {},
    {"waypoints_m": [[5.0, 1.0, 2.0], [5.0, 1.0, 2.0], [9.0, -3.0, 2.5]], "speed_m_s": 3.0,
     "max_thrust_n": 5.0},
    {"waypoints_m": [[6.0, 1.0, 2.0], [6.0, -1.0, 3.0]], "loop": False, "speed_m_s": 0.7},
], ids=["default", "a zero-length leg, clipped", "open"])
def test_the_compiled_path_is_the_drifts_apply(drift):
    """The path drift on the default hull (the ideal pilot) at random hull positions,
    velocities and times (past the end of an open path, on every leg of a closed one, some far
    off so that the thrust limit clips; a leg of no length among them): the same wrench and
    the same xfrc_applied as PathDrift.apply, bit for bit."""
    from uwoc_mj.motion.drift import PathDrift

    loop = Run(scenario(transmitter={"drift": {"kind": "path", **PathDrift.example,
                                               **drift}})).loop
    loop.begin()
    d, body, drift_ = loop.world.data, loop.world.ids.tx_body, loop.disturbance
    stage = tick_native.sway_stage(drift_, d, body)
    assert stage is not None and loop._sway is not None
    round_s = drift_._path.total / drift_.config.speed_m_s  # once round the path
    _stage_is_apply(drift_, stage, d, body, np.random.default_rng(7), 3.0 * round_s)


def test_the_compiled_path_refuses_a_bad_polyline_and_holds_no_buffer():
    """The compiled path's seventh argument: not float64, or not (n, 8) rows, refused with
    its message and no export kept; its other six read as the other drift stages read
    theirs."""
    path = tick_native.module().path
    arrays = [np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(6)]
    terms = (0.2, 1.0, 4.0, 13.0, 60.0, 60.0, 40.0)
    with pytest.raises(TypeError, match="_tick.path: expected 7 arguments, got 6"):
        path(*arrays, terms, 0.5)
    for bad, text in ((np.zeros((2, 8), dtype=np.int64), "expected float64 arrays"),
                      (np.zeros((2, 7)), r"expected a polyline of \(n, 8\), n >= 1"),
                      (np.zeros((0, 8)), r"expected a polyline of \(n, 8\), n >= 1")):
        with pytest.raises(ValueError, match=text):
            path(*arrays, terms, bad, 0.5)
        bad.resize(bad.size + 1, refcheck=False)  # BufferError if still exported
    line = np.zeros((1, 8))
    line[0, 3], line[0, 7] = 1.0, 4.0  # one leg of 4 m along x
    with pytest.raises(TypeError, match="terms must be a tuple of 7 floats"):
        path(*arrays, terms[:-1], line, 0.5)
    path(*arrays, terms, line, 0.5)  # 0.1 m along: 60 N/m * 0.1 m + 60 N s/m * 0.2 m/s
    assert arrays[3].tolist() == [60.0 * 0.1 + 60.0 * 0.2, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert arrays[3][0] == pytest.approx(18.0)
    for a in (*arrays, line):
        a.resize(a.size + 1, refcheck=False)


@pytest.mark.parametrize(("name", "n_terms", "writable_from", "sizes"), [
    ("sway", 11, 2, "pos and vel of 3, wrench and xfrc of 6"),
    ("waves", 8, 1, "pos and wind of 3, wrench and xfrc of 6")])
def test_the_drift_stages_refuse_bad_arguments_and_hold_no_buffer(name, n_terms,
                                                                   writable_from, sizes):
    """The compiled sway and waves read their six arguments alike: each wrong one refused
    with its message, and a refused call keeps no export of any array (each can still be
    resized); the good call writes the arrays it may write."""
    stage = getattr(tick_native.module(), name)
    terms = tuple(float(i + 1) for i in range(n_terms))

    def arrays():
        return [np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(6)]

    def refused(args, error, text):
        with pytest.raises(error, match=text):
            stage(*args)
        for a in args[:4]:
            if isinstance(a, np.ndarray) and a.base is None:
                a.resize(a.size + 1, refcheck=False)  # BufferError if still exported

    refused([*arrays(), terms], TypeError, f"_tick.{name}: expected 6 arguments, got 5")
    refused([*arrays(), terms[:-1], 0.5], TypeError,
            rf"_tick.{name}: terms must be a tuple of {n_terms} floats")
    refused([*arrays(), list(terms), 0.5], TypeError, "must be a tuple")
    for bad in range(4):
        short = arrays()
        short[bad] = short[bad][:2].copy()
        refused([*short, terms, 0.5], ValueError, rf"_tick.{name}: expected {sizes}$")
        ints = arrays()
        ints[bad] = np.zeros(6, dtype=np.int64)
        refused([*ints, terms, 0.5], ValueError, rf"_tick.{name}: expected float64 arrays")
        frozen = arrays()
        frozen[bad].flags.writeable = False
        if bad >= writable_from:
            refused([*frozen, terms, 0.5], (ValueError, BufferError), "read-only")
        else:
            stage(*frozen, terms, 0.5)  # read only: accepted
    good = arrays()
    stage(*good, terms, 0.5)
    assert np.any(good[2][:3] != 0.0) or name == "waves"
    for a in good:
        a.resize(a.size + 1, refcheck=False)


def test_the_sway_stage_is_only_for_the_ideal_pilot_and_float_keys():
    """Another pilot (a thruster-allocated hull), another drift or an int among the terms: no
    compiled stage, the drift's own apply."""
    loop = Run(scenario(transmitter={"drift": {"kind": "sway"}})).loop
    loop.begin()
    d, body = loop.world.data, loop.world.ids.tx_body
    drift = loop.disturbance
    assert tick_native.sway_stage(drift, d, body) is not None
    drift.mass = int(drift.mass) + 1
    assert tick_native.sway_stage(drift, d, body) is None
    bluerov = Run(scenario(transmitter={"drift": {"kind": "sway"},
                                        "vehicle": "bluerov2_heavy"})).loop
    bluerov.begin()
    assert tick_native.sway_stage(bluerov.disturbance, bluerov.world.data, body) is None
    # the thruster vehicle's period: its own compiled stage (vehicle_stage,
    # tests/test_vehicle_floats.py), not the ideal pilot's sway
    assert bluerov._sway is None or bluerov._sway.func is tick_native.module().vehicle
    still = Run(scenario(transmitter={"drift": {"kind": "none"}})).loop
    still.begin()
    assert tick_native.sway_stage(still.disturbance, still.world.data, body) is None


@pytest.mark.parametrize("sections", [
    {}, {"receiver": {"axes": ["pan", "tilt"]}},
    {"link": {"mode": "duplex"}, "transmitter": {"steering": "gimbal"}},
], ids=["one axis", "two axes", "duplex transmitter"])
def test_the_compiled_steer_is_send_first_and_the_pointing_row(sections):
    """End._steer after its supervisor in one call (_tick.steer) against its Python steps
    (send, the joints' rates, send_first, trace.pointing_values and the row's put): the same
    ctrl, backlash gaps, command stage state and Goal Velocities and the same row, bit for
    bit, at random rates, scan angles, encoder readings, joint rates and estimates (as
    numpy arrays, strided ones, lists), and None with nothing but send's writes when the
    stage leaves a tick to its Python reference."""
    from uwoc_mj.sim.servo_command import send_first
    from uwoc_mj.sim.trace import pointing_values

    loop = Run(scenario(duration_s=0.5, **sections)).loop
    loop.begin()
    end = loop.transmitter if "duplex" in str(sections) else loop.receiver
    assert end._steer_out is not None  # the end steers through the one call
    native, stage = tick_native.module(), end.servo_command
    ctrl, qvel, qpos = end._ctrl, end._qvel, end._qpos
    gaps = end.servo.gap_rad
    two = end.two_axes
    rng = np.random.default_rng(21)
    row = np.zeros(len(loop.trace.data[0]))
    fallbacks = 0

    def state():
        return (_bits(ctrl), _bits(gaps), _bits(stage._block), _bits(row),
                _bits(stage.first), _bits(stage.second))

    for n in range(1500):
        qvel[:] = rng.normal(0.0, 1.0, len(qvel))
        qpos[:] = rng.normal(0.0, 1.0, len(qpos))
        rate = rng.normal(0.0, 10.0 ** rng.uniform(-3, 1), 2).tolist()
        if n % 97 == 5:
            rate[n % 2] = math.nan  # the stage's rounding meets it: the reference plans
        scan = rng.normal(0.0, 2.0, 2).tolist()
        encoder = tuple(rng.normal(0.0, 0.5, 2).tolist())
        x_hat = rng.normal(0.0, 3.0, 12)
        x_hat = (x_hat[:6], x_hat[::2], x_hat[:6].tolist())[n % 3]
        u, psi = rng.normal(0.0, 1.0, 2).tolist(), rng.normal(0.0, 5.0, 2).tolist()
        nis, updated, searching, status = float(rng.exponential()), n % 2 == 0, n % 5 == 0, n % 4
        angles = (None if end._angle_columns is None
                  else (qpos.item(end._gimbal_qpos[0]), qpos.item(end._gimbal_qpos[1])))
        before = (ctrl.copy(), list(gaps), stage._block.copy(), row.copy(), stage.first,
                  stage.second)
        got = native.steer(*end._send_args, rate[0], rate[1], scan[0], scan[1], two,
                           stage._block, *encoder, qvel, *end._rate_dof, row,
                           end._pointing_index, x_hat, u, psi, nis, updated, searching, status,
                           end._to_rad_s, angles)
        if got is not None:
            stage.first, stage.second = [got[0], got[2]], [got[1], got[3]]
        fused = state()
        ctrl[:], gaps[:], stage._block[:], row[:] = before[:4]
        stage.first, stage.second = before[4], before[5]
        native.send(*end._send_args, rate[0], rate[1], scan[0], scan[1], two)
        if got is None:  # send's writes only
            fallbacks += 1
            assert fused == state()
            gaps[:] = [0.0, 0.0]  # the backlash's play, not left at nan
            continue
        rates = (qvel.item(end._rate_dof[0]), qvel.item(end._rate_dof[1]))
        send_first(ctrl, stage, end._act_rate, encoder, rates)
        values = pointing_values(x_hat, u, psi, rate, rates, nis, updated, searching, two,
                                 end._to_rad_s) + (status,) + (angles or ())
        end._put(row, end._pointing_index, values)
        assert fused == state()
    assert 5 < fallbacks < 100


def test_a_tick_module_of_another_version_is_not_loaded(monkeypatch):
    """_tick's version (tick_module.c's UWOC_TICK_VERSION) is tick_native.VERSION, checked
    once when the module loads: a build from an older tick_module.c (another version, or none)
    is not used at all, so that no function needs its own test of whether the build has it."""
    import importlib
    import types

    found = tick_native.module()
    assert found.version == tick_native.VERSION
    assert all(callable(getattr(found, name)) for name in ("rows", "path", "step_period",
                                                           "step_across", "steer_whole"))
    fields = {"layout": tick_native.LAYOUT, "n_params": tick_native.N_PARAMS}
    for version in ({}, {"version": tick_native.VERSION - 1}):
        stale = types.SimpleNamespace(**fields, **version)
        monkeypatch.setattr(tick_native, "_loaded", {})
        monkeypatch.setattr(importlib, "import_module", lambda name, *args, s=stale: s)
        with pytest.warns(RuntimeWarning, match=f"version .*, expected {tick_native.VERSION}"):
            assert tick_native.module() is None
        assert "rebuild it" in tick_native.missing()
    current = types.SimpleNamespace(**fields, version=tick_native.VERSION)
    monkeypatch.setattr(tick_native, "_loaded", {})
    monkeypatch.setattr(importlib, "import_module", lambda name, *args: current)
    assert tick_native.module() is current
