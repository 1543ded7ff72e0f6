"""The hulls' per-period arithmetic in floats: the thruster allocation's sums through
``map`` are its generator reference's bit for bit (signed zeros included), within and beyond
the thrusters' limits; the waterline's hull heights read through views resolved once."""

import numpy as np

from uwoc_mj.motion.vehicles import BLUEROV2_HEAVY, Allocation


def _bits(values) -> list[int]:
    return np.asarray(values, dtype=float).view(np.int64).ravel().tolist()


def test_the_allocation_is_its_reference_bit_for_bit():
    allocation = Allocation(BLUEROV2_HEAVY)
    rng = np.random.default_rng(4)
    wrenches = [[0.0] * 6, [-0.0] * 6, [0.0, -0.0, 0.0, -0.0, 0.0, -0.0]]
    wrenches += (rng.normal(size=(3000, 6)) * 10.0 ** rng.uniform(-3, 3, (3000, 1))).tolist()
    saturated = 0
    for w in wrenches:
        want = allocation.apply_python(w)
        got = allocation.apply(w)
        assert _bits(got) == _bits(want)
        saturated += max(map(abs, allocation.forces)) >= allocation.max_n * (1 - 1e-12)
    assert 100 < saturated < len(wrenches) - 100


class _Counting:
    """An MjData that counts how often ``subtree_com`` is looked up on it."""

    def __init__(self, data) -> None:
        self._data, self.lookups = data, 0

    @property
    def subtree_com(self):
        self.lookups += 1
        return self._data.subtree_com


def test_the_waterline_reads_each_hull_through_a_view_resolved_once():
    from helpers import scenario

    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.5)).loop
    loop.begin()
    data = _Counting(loop.world.data)
    for k in range(5):
        loop.waterline.tick(data, 0.1 * k)
    assert data.lookups == len(loop.waterline._hulls) >= 1


def _reference_track(pilot, drift, p_ref, v_ref, a_ref) -> None:
    """ThrusterPilot.track through _pid, one call per axis (the reference of its written-out
    loop)."""
    import mujoco

    mujoco.mju_quat2Mat(pilot._rot, drift.attitude_quat)
    r, pos, vel = pilot._rot.tolist(), drift.position_m.tolist(), drift.velocity_m_s.tolist()
    e = (p_ref[0] - pos[0], p_ref[1] - pos[1], p_ref[2] - pos[2])
    de = (v_ref[0] - vel[0], v_ref[1] - vel[1], v_ref[2] - vel[2])
    for i in range(3):
        v_i = r[i] * v_ref[0] + r[3 + i] * v_ref[1] + r[6 + i] * v_ref[2]
        pilot.body_wrench[i] = (
            pilot._pid(i, r[i] * e[0] + r[3 + i] * e[1] + r[6 + i] * e[2],
                       r[i] * de[0] + r[3 + i] * de[1] + r[6 + i] * de[2],
                       r[i] * a_ref[0] + r[3 + i] * a_ref[1] + r[6 + i] * a_ref[2])
            + (pilot.linear_damping[i] + pilot.quadratic_damping[i] * abs(v_i)) * v_i)


def _reference_hold(pilot, drift) -> None:
    """ThrusterPilot.hold_attitude through _pid (the reference of its written-out loop)."""
    import mujoco

    mujoco.mju_subQuat(pilot._error, drift.start_quat, drift.attitude_quat)
    error, omega = pilot._error.tolist(), drift.angular_velocity_rad_s.tolist()
    for i in range(3):
        pilot.body_wrench[3 + i] = pilot._pid(3 + i, error[i], -omega[i], 0.0)


def test_the_thruster_pilots_written_out_pid_is_its_reference_bit_for_bit():
    """ThrusterPilot.track and hold_attitude with the PID written out (no _pid frame per axis)
    against the same through _pid: the wrench and the integrals bit for bit at random poses,
    rates and references (numpy and float references, integrals within and at their
    clamps)."""
    from types import SimpleNamespace

    from helpers import scenario

    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.5, transmitter={"vehicle": "bluerov2_heavy"})
               ).loop
    pilot = loop.disturbance.pilot
    assert type(pilot).__name__ == "ThrusterPilot"
    pilot.period_s = 0.1
    rng = np.random.default_rng(8)

    def calls(*_args):
        raise AssertionError("the period calls _pid")

    clamped = 0
    for n in range(3000):
        quat = rng.normal(size=4)
        drift = SimpleNamespace(
            attitude_quat=quat / np.linalg.norm(quat),
            start_quat=np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.1, 4),
            position_m=rng.normal(0.0, 2.0, 3), velocity_m_s=rng.normal(0.0, 0.5, 3),
            angular_velocity_rad_s=rng.normal(0.0, 0.5, 3))
        scale = 10.0 ** rng.uniform(-3, 3)
        p_ref = rng.normal(0.0, scale, 3)
        refs = (p_ref if n % 2 else tuple(p_ref.tolist()), tuple(rng.normal(0.0, 1.0, 3)),
                (0.0, 0.0, 0.0) if n % 3 == 0 else tuple(rng.normal(0.0, 1.0, 3)))
        start = [float(v) for v in rng.normal(0.0, 1.0, 6) * np.array(pilot.integral_bound)]
        pilot.integral = list(start)
        _reference_track(pilot, drift, *refs)
        _reference_hold(pilot, drift)
        want = (list(pilot.body_wrench), list(pilot.integral))
        pilot.integral = list(start)
        pilot.body_wrench = [0.0] * 6
        pilot._pid = calls
        pilot.track(drift, *refs)
        pilot.hold_attitude(drift)
        del pilot._pid
        assert _bits(pilot.body_wrench) == _bits(want[0])
        assert _bits(pilot.integral) == _bits(want[1])
        clamped += sum(abs(v) == b for v, b in zip(pilot.integral, pilot.integral_bound,
                                                   strict=True))
    assert clamped > 100


def test_the_compiled_thruster_period_is_the_pilots_own_bit_for_bit():
    """ThrusterPilot's period in one call (sim/_tick's thrust, with MuJoCo's mju_quat2Mat and
    mju_subQuat called from C) against its track, hold_attitude and finish in Python: the
    thrust wrench written for fossen.c, the thrusters' forces, the integrals, the rotation and
    the attitude error bit for bit at random hull states and references, tracking or not,
    holding or not, within and beyond the thrusters' limits."""
    import copy

    import pytest
    from helpers import scenario

    from uwoc_mj.motion import native
    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.5, transmitter={"vehicle": "bluerov2_heavy"})).loop
    loop.begin()
    drift, d = loop.disturbance, loop.world.data
    fast = drift.pilot
    if fast.compiled is None:
        pytest.skip("sim/_tick or MuJoCo's functions from C are not available")
    slow = copy.copy(fast)
    slow.compiled, slow.integral = None, list(fast.integral)
    slow._rot, slow._error = fast._rot.copy(), fast._error.copy()
    slot = slice(fast.base + native.SLOT_THRUST, fast.base + native.SLOT_THRUST + 6)
    rng = np.random.default_rng(12)
    saturated = 0
    for n in range(3000):
        quat = rng.normal(size=4)
        drift._quat[:] = quat / np.linalg.norm(quat)
        drift._pos[:] = rng.normal(0.0, 2.0, 3)
        drift._vel[:] = rng.normal(0.0, 0.5, 3)
        drift._omega[:] = rng.normal(0.0, 0.5, 3)
        scale = 10.0 ** rng.uniform(-3, 2)
        refs = (tuple(rng.normal(0.0, scale, 3)), tuple(rng.normal(0.0, scale, 3)),
                tuple(rng.normal(0.0, 1.0, 3)))
        tracking, holding = n % 4 != 1, n % 4 != 2
        start = [float(v) for v in rng.normal(0.0, 1.0, 6) * np.array(fast.integral_bound)]
        got = []
        for pilot in (slow, fast):
            pilot.integral = list(start)
            if tracking:
                pilot.track(drift, *refs)
            if holding:
                pilot.hold_attitude(drift)
            pilot.finish(drift, n, 0.1 * n, d)
            got.append((_bits(d.userdata[slot]), _bits(pilot.allocation.forces),
                        _bits(pilot.integral), _bits(pilot._rot), _bits(pilot._error)))
        assert got[1] == got[0]
        saturated += max(map(abs, fast.allocation.forces)) >= fast.allocation.max_n * (1 - 1e-12)
    assert 100 < saturated < 2900


def test_the_compiled_thruster_period_holds_its_arrays_and_follows_a_rebound_one():
    """The compiled period's arrays go as buffers held once (capsules), and a rotation array
    put in the pilot's place afterwards is the one the next period writes (the held ones are
    made again), the same rotation the Python period computes."""
    import mujoco
    import pytest
    from helpers import scenario

    from uwoc_mj.runner import Run

    loop = Run(scenario(duration_s=0.5, transmitter={"vehicle": "bluerov2_heavy",
                                                     "drift": {"kind": "sway"}})).loop
    loop.begin()
    drift, d = loop.disturbance, loop.world.data
    pilot = drift.pilot
    if pilot.compiled is None:
        pytest.skip("sim/_tick or MuJoCo's functions from C are not available")
    drift.apply(0, 0.0, d)
    assert all(type(a).__name__ == "PyCapsule" for a in pilot._held_arrays)
    quat = np.array([0.9, 0.1, -0.3, 0.2])
    drift._quat[:] = quat / np.linalg.norm(quat)
    old, pilot._rot = pilot._rot, np.zeros(9)
    old[:] = 7.0
    drift.apply(1, 0.1, d)
    want = np.zeros(9)
    mujoco.mju_quat2Mat(want, drift.attitude_quat)
    assert _bits(pilot._rot) == _bits(want)
    assert old.tolist() == [7.0] * 9


def _vehicle_loop(drift_kind: str):
    """A begun loop of a BlueROV2 transmitter on drift ``drift_kind`` and, with the waves, a
    floating BlueROV2 receiver that keeps station (bluerov2_waves' layout)."""
    from helpers import scenario

    from uwoc_mj.runner import Run

    receiver = ({"mount": "floating", "vehicle": "bluerov2_heavy"} if drift_kind == "waves"
                else {})
    loop = Run(scenario(duration_s=3.0, water={"current_m_s": [0.05, 0.1, 0.0]},
                        transmitter={"vehicle": "bluerov2_heavy",
                                     "drift": {"kind": drift_kind}},
                        receiver=receiver)).loop
    loop.begin()
    return loop


def _vehicle_state(loop) -> list:
    d = loop.world.data
    pilots = [loop.disturbance.pilot] + ([] if loop.station is None else [loop.station.pilot])
    return [_bits(d.userdata), _bits(d.xfrc_applied), _bits(loop.world.model.opt.wind),
            _bits(loop.disturbance.wrench)] + [
        (_bits(p.integral), _bits(p.allocation.forces), _bits(p._rot), _bits(p._error))
        for p in pilots]


def test_a_thruster_vehicles_whole_period_compiled_is_its_python_bit_for_bit():
    """sim/_tick's vehicle (sim/tick_native.py's vehicle_stage): the sway and the waves
    drift's period on a BlueROV2 and a floating BlueROV2's station, each in one call, against
    the drift's and the station's apply in Python (the pilot's own compiled thrust), at random
    hull states and times, within and beyond the thrusters' limits: the userdata the
    vehicle model reads (thrust, water, waves), xfrc_applied, the medium's velocity, the
    drift's wrench, the integrals, the forces, the rotation and the attitude error bit for
    bit; and the closed loop with the stages against the loop without them over 3 s."""
    import pytest

    from uwoc_mj.sim import tick_native

    for kind in ("sway", "waves"):
        loop = _vehicle_loop(kind)
        if loop._sway is None:
            pytest.skip("sim/_tick or MuJoCo's functions from C are not available")
        hulls = [(loop.disturbance, loop._sway)]
        if loop.station is not None:
            assert loop._station is not None
            hulls.append((loop.station, loop._station))
        d = loop.world.data
        rng = np.random.default_rng(21)
        saturated = 0
        for n in range(1500):
            scale = 10.0 ** rng.uniform(-3, 0.5)  # from at rest on the reference to far off
            for hull, _ in hulls:
                quat = hull.start_quat + rng.normal(0.0, 0.1 * scale, 4)
                hull._quat[:] = quat / np.linalg.norm(quat)
                hull._pos[:] = hull.start + rng.normal(0.0, 1.0, 3) * scale
                hull._vel[:] = rng.normal(0.0, 0.5, 3) * scale
                hull._omega[:] = rng.normal(0.0, 0.5, 3) * scale
            start = [[float(v) for v in rng.normal(0.0, 0.3, 6) * hull.pilot.integral_bound]
                     for hull, _ in hulls]
            t = float(rng.uniform(0.0, 100.0))
            got: list = []
            for compiled in (False, True):
                d.userdata[:] = 0.0
                d.xfrc_applied[:] = 0.0
                loop.world.model.opt.wind[:] = 0.0
                for (hull, stage), integral in zip(hulls, start, strict=True):
                    hull.pilot.integral[:] = integral  # in place: the stage holds the list
                    if compiled:
                        assert stage(t) is True
                    else:
                        hull.apply(n, t, d)
                got.append(_vehicle_state(loop))
            assert got[1] == got[0]
            saturated += max(map(abs, loop.disturbance.pilot.allocation.forces)) >= \
                loop.disturbance.pilot.allocation.max_n * (1 - 1e-12)
        assert 50 < saturated < 1450

        runs = []
        for stages in (True, False):
            loop = _vehicle_loop(kind)
            if not stages:
                original = tick_native.vehicle_stage
                import uwoc_mj.sim.loop as loop_module
                loop_module.vehicle_stage = lambda hull, data: None
                try:
                    loop.run()
                finally:
                    loop_module.vehicle_stage = original
                assert loop._sway is None and loop._station is None
            else:
                loop.run()
                assert loop._sway is not None
            d = loop.world.data
            runs.append((_bits(loop.trace.data[:loop.trace.rows]), _bits(d.qpos),
                         _bits(d.qvel), _vehicle_state(loop)))
        assert runs[0] == runs[1]


def test_a_vehicle_stage_is_bound_only_where_its_water_and_kind_hold_for_the_run():
    """vehicle_stage leaves to the Python a drift kind it does not compile (the current's
    water moves with t, a subclass may drive otherwise), a pilot without its compiled
    period, and the station on such a drift's water."""
    import pytest

    from uwoc_mj.motion.drift import SwayDrift
    from uwoc_mj.sim.tick_native import vehicle_stage

    loop = _vehicle_loop("sway")
    if loop._sway is None:
        pytest.skip("sim/_tick or MuJoCo's functions from C are not available")
    d = loop.world.data
    drift = loop.disturbance
    assert vehicle_stage(drift, d) is not None

    class Mine(SwayDrift):
        pass

    drift.__class__ = Mine
    assert vehicle_stage(drift, d) is None
    drift.__class__ = SwayDrift
    compiled, drift.pilot.compiled = drift.pilot.compiled, None
    assert vehicle_stage(drift, d) is None
    drift.pilot.compiled = compiled
    current = _vehicle_loop("current")
    assert current._sway is None
    from helpers import scenario

    from uwoc_mj.runner import Run

    floating = Run(scenario(duration_s=1.0, transmitter={"drift": {"kind": "current"}},
                            receiver={"mount": "floating", "vehicle": "bluerov2_heavy"})).loop
    floating.begin()
    assert floating.station is not None and floating._station is None
