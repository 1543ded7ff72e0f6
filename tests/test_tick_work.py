"""The control period does no avoidable work: what it reads once serves everything that
needs it, with the numbers unchanged (sim/end.py, optics/channel.py, sim/loop.py)."""

import math

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.errors import PhysicsUnstable
from uwoc_mj.runner import Run
from uwoc_mj.sim.loop import _TIME_POSITION

BEACONS = {"transmitter": {"steering": "gimbal", "drift": {"kind": "none"}},
           "link": {"mode": "duplex", "pointing": "beacon"}}


def _same(a, b) -> bool:
    """Two measurements equal field by field, nan equal to nan."""
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(a, b, strict=True))


def test_a_beacon_end_casts_one_ray_a_tick_for_its_pointing_and_data_detectors(monkeypatch):
    """With beacons each end's data detector sits behind its pointing detector's optics: the
    same line of sight, read once a tick for both (one mj_ray an end without an aperture,
    through the binding or from C in the channel's compiled sight)."""
    loop = Run(scenario(duration_s=0.5, **BEACONS)).loop
    assert all(end.data_channel is not None for end in loop.ends)
    calls = []
    ray = mujoco.mj_ray
    monkeypatch.setattr(mujoco, "mj_ray", lambda *a: calls.append(1) or ray(*a))
    for channel in loop._channels:  # each call of a sight casts the central ray once
        if channel._sight is not None:
            channel._sight = lambda sight=channel._sight: calls.append(1) or sight()
    trace = loop.run(max_ticks=4)
    assert trace.rows == 4 and len(calls) == 4 * len(loop.ends)


def test_the_data_detector_on_the_shared_geometry_reads_what_it_reads_alone():
    loop = Run(scenario(duration_s=0.5, channel={"aperture_radius_m": 0.01}, **BEACONS)).loop
    loop.begin()
    for end in loop.ends:
        pointing, data = end.channel, end.data_channel
        assert pointing.sees_as(data) and data.sees_as(pointing)
        shared = data.measure(0.0, 1.0, None, pointing.geometry())
        data.chain.reset()
        alone = data.measure(0.0, 1.0)
        assert _same(shared, alone) and shared.los
    rx, tx = loop.receiver.channel, loop.transmitter.channel
    assert not rx.sees_as(tx)  # the other end's detector: other sites


def test_a_huge_command_still_stops_the_run_and_drops_its_row():
    """The row's check reads its columns once, as floats; a command past 1e15 is still caught
    by name and its row dropped."""
    loop = Run(scenario(duration_s=0.5)).loop
    loop.action = lambda _loop: [1e20]
    with pytest.raises(PhysicsUnstable, match="non-finite or huge u: "):
        loop.run()
    assert loop.trace.rows == 0 and np.all(np.isnan(loop.trace.data[0]))


def test_whole_velocity_units_pass_the_servos_rounding_unchanged():
    """The command stage sends its first Goal Velocity as the inverse's whole units rounded
    down or up, clipped at the limit, without rounding them again: what the servo's rounding
    (``ServoCommand._goal``) makes of a whole number of units, at every period shipped."""
    from uwoc_mj.scenario import Gimbal
    from uwoc_mj.sim.gimbal import Servo
    from uwoc_mj.sim.servo_command import AxisModel, ServoCommand

    for period_s, steps in ((0.1, 50), (0.05, 25), (0.02, 10), (0.2, 100)):
        servo = Servo(Gimbal(), period_s, 4.8)
        stage = ServoCommand([AxisModel.of(0.0457, 0.863, 0.1509, 5.66, period_s / steps,
                                           steps)] * 2, servo, 4.8)
        most, unit = servo.max_units, servo.unit_rad_s
        for n in range(-most - 30, most + 31):
            assert stage._goal(n * unit) == float(min(max(n, -most), most)) * unit


def test_the_live_bubbles_are_those_below_the_surface_every_period():
    """The occluders take the live bubbles as the tail of each plume's list (released in time
    order, they reach the surface in that order): the same bubbles, the same centres, as
    selecting each one below the surface, over a run long enough for many to reach it; two
    plumes put together as one list."""
    from uwoc_mj.sim.occluders import Occluders
    from uwoc_mj.sim.world import World

    s = scenario(duration_s=40.0, water={"current_m_s": [0.05, 0.02, 0.01], "surface_z_m": 3.0},
                 bubble_plumes=[{"position_m": [2.5, 0.0, 0.5], "rate_hz": 8.0},
                                {"position_m": [2.0, 0.2, 0.0], "rate_hz": 5.0,
                                 "radius_m": 0.002}])
    world = World(s)
    occluders = Occluders(s, world.model, np.random.default_rng(3), 40.0)
    current, dead = np.asarray(s.water.current_m_s), 0
    for t in np.arange(0.0, 40.0, 0.1):
        occluders.update(t, world.data)
        centres, radii = [], []
        for p in occluders.plumes:
            age = t - p.release_s[p.release_s <= t]
            z = p.origin[2] + p.rise_m_s * age
            alive = np.flatnonzero(z < p.top_z_m)
            dead += age.size - alive.size
            c = np.empty((alive.size, 3))
            c[:, :2] = (p.origin[:2] + p.offset_m[alive]
                        + (p.lateral_m_s[alive] + current[:2]) * age[alive, None])
            c[:, 2] = z[alive] + current[2] * age[alive]
            centres.append(c)
            radii.append(np.full(alive.size, p.radius_m))
        np.testing.assert_array_equal(occluders.spheres[0], np.concatenate(centres))
        np.testing.assert_array_equal(occluders.spheres[1], np.concatenate(radii))
    assert dead > 1000  # many had reached the surface


def test_a_tick_writes_its_row_in_three_puts_and_the_attitudes():
    """The receiver's measurement, in-view flag and link columns go into the row in one
    ``put``, its tracker's and gimbal's in another (or in the compiled steer's call), the time
    and the two ends' positions in a third (the loop's); nothing else writes the row but
    the hulls' attitudes."""
    loop = Run(scenario(duration_s=0.5)).loop
    puts = []

    def counting(put):
        return lambda row, index, values: puts.append(len(index)) or put(row, index, values)

    loop.receiver._put = counting(loop.receiver._put)
    loop._put = counting(loop._put)
    steer = loop.receiver._native_steer  # the compiled steer puts the pointing columns itself
    if steer is not None:  # (bound to send's first six arguments by begin())
        loop.receiver._native_steer = lambda *a: puts.append(len(a[18])) or steer(*a)
    whole = loop.receiver._native_whole  # and so does the whole steer (steer_whole), once
    if whole is not None:  # (its bound tuple's pointing index, B_INDEX)
        loop.receiver._native_whole = lambda end, bound, *a: puts.append(
            len(end._pointing_index)) or whole(end, bound, *a)
    trace = loop.run(max_ticks=3)
    assert trace.rows == 3 and len(puts) == 9
    assert puts[:3] == [len(loop.receiver._row_index), len(loop.receiver._pointing_index),
                        len(_TIME_POSITION)]
    assert len(_TIME_POSITION) == 7  # the time, the transmitter's and the receiver's positions


def test_the_row_checks_catch_a_jump_and_time_going_back_from_the_last_row():
    """The tick compares each row with the last one it kept (held as floats): a receiver that
    turns farther in a period than its gimbal and scan stage can, or a clock that goes back,
    stops the run with PhysicsUnstable and keeps the rows before."""
    loop = Run(scenario(duration_s=1.0)).loop
    rx = loop.world.ids

    def jump(loop, k):
        if k == 4:  # the photodiode turned half a turn about its x axis since the last row
            pd = loop.world.data.site_xmat[rx.rx_photodiode_site].reshape(3, 3)
            pd[:, 1:] *= -1.0

    loop.before_tick.append(jump)
    with pytest.raises(PhysicsUnstable, match="turned"):
        loop.run()
    assert loop.trace.rows == 4
    loop = Run(scenario(duration_s=1.0)).loop
    loop.before_tick.append(lambda loop, k: k == 3 and setattr(loop.world.data, "time", 0.01))
    with pytest.raises(PhysicsUnstable, match="simulated time went from"):
        loop.run()
    assert loop.trace.rows == 3
