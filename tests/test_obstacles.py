"""Obstacles only block light unless they collide, and are placed only when they change."""

import mujoco
import numpy as np
from helpers import scenario

from uwoc_mj.optics.channel import BLOCKING_GROUPS
from uwoc_mj.runner import Run
from uwoc_mj.sim.occluders import PARKED_Z_M, Occluders
from uwoc_mj.sim.world import World

ON_BEAM = {"position_m": [2.5, 0.0, 2.0], "half_size_m": [0.2, 0.3, 0.3]}


def _geom(world, i):
    return world.ids.obstacle_geoms[i]


def test_an_obstacle_blocks_light_only_no_contacts_no_mass_unless_it_collides():
    s = scenario(obstacles=[dict(ON_BEAM, appear_s=1.0),
                            dict(ON_BEAM, appear_s=1.0, collides=True)])
    world = World(s)
    m = world.model
    light, solid = _geom(world, 0), _geom(world, 1)
    assert m.geom_contype[light] == 0 and m.geom_conaffinity[light] == 0
    assert m.body_mass[m.geom_bodyid[light]] == 0.0
    assert m.geom_contype[solid] == 1 and m.geom_conaffinity[solid] == 1
    assert m.body_mass[m.geom_bodyid[solid]] > 0.0  # 0.4 x 0.6 x 0.6 m at 1000 kg/m^3
    assert np.isclose(m.body_mass[m.geom_bodyid[solid]], 0.4 * 0.6 * 0.6 * 1000.0)


def test_an_obstacle_always_there_is_part_of_the_world_body_where_it_stands():
    world = World(scenario(obstacles=[ON_BEAM]))
    m, d = world.model, world.data
    geom = _geom(world, 0)
    assert m.geom_bodyid[geom] == 0 and m.nmocap == 0
    np.testing.assert_allclose(d.geom_xpos[geom], ON_BEAM["position_m"])


def test_the_ray_cast_sees_a_light_only_obstacle_as_mj_ray_does():
    run = Run(scenario(duration_s=0.5, obstacles=[ON_BEAM, dict(ON_BEAM, appear_s=0.2,
                                                                 position_m=[1.5, 0, 2])]))
    loop, world = run.loop, run.world
    loop.begin()
    m, d, ids = world.model, world.data, world.ids
    start = d.site_xpos[ids.rx_photodiode_site].copy()
    to_led = d.site_xpos[ids.tx_led_site] - start
    distance = float(np.linalg.norm(to_led))
    geom = np.zeros(1, dtype=np.int32)
    hit = mujoco.mj_ray(m, d, start, to_led / distance, BLOCKING_GROUPS, 1, ids.rx_scan_body,
                        geom)
    # The fixed one at x = 2.5 m blocks: its near face is 2.5 - 0.2 m from the photodiode.
    assert geom[0] == _geom(world, 0)
    assert abs(hit - (2.3 - start[0])) < 0.02
    meas = loop.receiver.channel.measure(0.0)
    assert not meas.los and meas.signal_v == 0.0
    trace = loop.run()
    assert not np.any(trace.column("los"))


def test_a_timed_obstacle_is_placed_when_it_appears_and_goes_not_every_period():
    s = scenario(obstacles=[dict(ON_BEAM, appear_s=1.0, disappear_s=2.0),
                            dict(ON_BEAM, velocity_m_s=[0.0, 0.1, 0.0])])
    world = World(s)
    d = world.data
    occluders = Occluders(s, world.model, np.random.default_rng(0), 3.0)
    occluders.place(0.0, d)
    timed = world.model.body_mocapid[world.model.geom_bodyid[_geom(world, 0)]]
    moving = world.model.body_mocapid[world.model.geom_bodyid[_geom(world, 1)]]
    assert d.mocap_pos[timed][2] == PARKED_Z_M
    sentinel = np.array([7.0, 7.0, 7.0])
    d.mocap_pos[timed] = d.mocap_pos[moving] = sentinel
    occluders.update(0.5, d)  # still absent: not written again; the moving one is
    np.testing.assert_array_equal(d.mocap_pos[timed], sentinel)
    np.testing.assert_allclose(d.mocap_pos[moving], [2.5, 0.05, 2.0])
    occluders.update(1.0, d)  # appears
    np.testing.assert_allclose(d.mocap_pos[timed], ON_BEAM["position_m"])
    d.mocap_pos[timed] = sentinel
    occluders.update(1.5, d)  # still there: not written again
    np.testing.assert_array_equal(d.mocap_pos[timed], sentinel)
    occluders.update(2.0, d)  # gone
    assert d.mocap_pos[timed][2] == PARKED_Z_M
    occluders.place(1.2, d)  # a new run's start writes every one
    np.testing.assert_allclose(d.mocap_pos[timed], ON_BEAM["position_m"])


def test_an_obstacles_track_is_its_position_at_each_time():
    """``obstacle_track`` (the design check's placement over a run) is ``obstacle_position``
    at every time, bit for bit, absent before appear_s and from disappear_s."""
    from uwoc_mj.scenario import Obstacle
    from uwoc_mj.sim.occluders import obstacle_position, obstacle_track

    o = Obstacle(position_m=(2.0, -0.3, 1.5), half_size_m=(0.1, 0.1, 0.1),
                 velocity_m_s=(0.03, 0.11, -0.02), appear_s=0.7, disappear_s=4.1)
    times = np.linspace(0.0, 6.0, 601)
    present, centres = obstacle_track(o, times)
    for t, here, centre in zip(times, present, centres, strict=True):
        expected = obstacle_position(o, float(t))
        assert here == (expected is not None)
        if expected is not None:
            assert np.array_equal(centre, expected)
    assert present.any() and not present.all()


def test_a_moving_obstacle_is_where_obstacle_position_puts_it_and_parked_once_when_absent():
    """A moving obstacle that appears and goes, placed by the occluders at every control
    period: its mocap position is ``obstacle_position``'s (numpy) at each time, bit for bit,
    while present; parked when absent, and while it stays absent not written again."""
    from uwoc_mj.scenario import Obstacle
    from uwoc_mj.sim.occluders import obstacle_position

    moving = dict(ON_BEAM, position_m=[2.0, -0.3, 1.5], velocity_m_s=[0.03, 0.11, -0.02],
                  appear_s=0.7, disappear_s=2.1)
    s = scenario(obstacles=[moving])
    world = World(s)
    d = world.data
    occluders = Occluders(s, world.model, np.random.default_rng(0), 3.0)
    mocap = world.model.body_mocapid[world.model.geom_bodyid[_geom(world, 0)]]
    occluders.place(0.0, d)
    assert d.mocap_pos[mocap].tolist() == [0.0, 0.0, PARKED_Z_M]
    sentinel = [7.0, 7.0, 7.0]
    d.mocap_pos[mocap] = sentinel
    occluders.update(0.6, d)  # still absent: not written again
    assert d.mocap_pos[mocap].tolist() == sentinel
    o = Obstacle(**{k: tuple(v) if isinstance(v, list) else v for k, v in moving.items()})
    for t in np.arange(0.7, 2.1, 0.1).tolist() + [2.0999999999999996]:
        occluders.update(t, d)
        expected = obstacle_position(o, t)
        assert expected is not None
        assert d.mocap_pos[mocap].view(np.int64).tolist() == expected.view(np.int64).tolist()
    occluders.update(2.1, d)  # gone: parked, then left alone
    assert d.mocap_pos[mocap].tolist() == [0.0, 0.0, PARKED_Z_M]
    d.mocap_pos[mocap] = sentinel
    occluders.update(2.2, d)
    assert d.mocap_pos[mocap].tolist() == sentinel


def test_timed_obstacles_that_never_move_are_placed_as_at_every_period_in_any_order_of_times():
    """With no obstacle moving, the occluders skip an update between two appearances or
    goings (the interval around the last placing): at times forwards, backwards, on the
    events and between them, each mocap position is what an occluders that places at every
    period (the interval forgotten) writes, bit for bit."""
    s = scenario(obstacles=[dict(ON_BEAM, appear_s=1.0, disappear_s=2.0),
                            dict(ON_BEAM, position_m=[2.0, 0.5, 1.0], appear_s=1.5),
                            dict(ON_BEAM, position_m=[3.0, -0.5, 1.0], appear_s=0.5,
                                 disappear_s=2.5)])
    worlds = [World(s), World(s)]
    skipping, placing = (Occluders(s, w.model, np.random.default_rng(0), 3.0) for w in worlds)
    assert skipping._events == [0.5, 1.0, 1.5, 2.0, 2.5]
    for occluders, world in ((skipping, worlds[0]), (placing, worlds[1])):
        occluders.place(0.0, world.data)
    rng = np.random.default_rng(3)
    times = [0.1, 0.5, 0.7, 1.0, 0.99, 1.0, 1.49, 1.5, 1.7, 2.0, 2.4, 2.5, 2.9, 1.2, 0.2, 1.8]
    times += rng.uniform(0.0, 3.0, 100).round(1).tolist()  # jumping about
    times += (0.02 * np.arange(150)).tolist()  # as a run's periods come
    skipped = 0
    for t in times:
        still_from, still_until = skipping._still
        skipped += still_from <= t < still_until
        skipping.update(t, worlds[0].data)
        placing._still = (np.inf, -np.inf)  # forgotten: places at every update
        placing.update(t, worlds[1].data)
        assert (worlds[0].data.mocap_pos.view(np.int64).tolist()
                == worlds[1].data.mocap_pos.view(np.int64).tolist()), t
    assert 100 < skipped < len(times) - 20
