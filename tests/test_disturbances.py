"""Each disturbance and link effect against its own model (docs/disturbances.md)."""

import math

import mujoco
import numpy as np
import pytest
from helpers import run, scenario

from uwoc_mj.motion.drift import (
    DriftContext,
    make_drift,
    path_reference,
    wave_number,
    wave_velocity,
)
from uwoc_mj.optics.bubbles import terminal_velocity_m_s
from uwoc_mj.optics.photodetector import snr
from uwoc_mj.optics.turbulence import lognormal_fading
from uwoc_mj.sim.hardware import build_chain, build_link
from uwoc_mj.sim.occluders import Occluders
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}}


def _metrics(world, result):
    return result.metrics()


# --------------------------------------------------------------------------- turbulence


def test_fading_has_unit_mean_the_scintillation_index_and_its_coherence():
    h = lognormal_fading(0.3, 0.5, 0.1, 200_000, np.random.default_rng(0))
    assert np.mean(h) == pytest.approx(1.0, abs=0.01)
    assert np.var(h) == pytest.approx(0.3, rel=0.05)
    log_h = np.log(h)
    assert np.corrcoef(log_h[:-1], log_h[1:])[0, 1] == pytest.approx(math.exp(-0.2), abs=0.01)
    assert np.all(lognormal_fading(0.0, 0.5, 0.1, 10, np.random.default_rng(0)) == 1.0)


def test_still_noiseless_open_loop_link_shows_the_scintillation_index():
    _, result = run(duration_s=300.0, controller={"kind": "none"},
                    channel={"noise_variance": 0.0, "scintillation_index": 0.2,
                             "coherence_time_s": 0.1}, **STILL)
    v = result.trace.column("v_d")
    assert np.var(v) / np.mean(v) ** 2 == pytest.approx(0.2, rel=0.15)


# --------------------------------------------------------------------------- bubbles


def test_bubble_terminal_velocity_limits():
    r = 1e-5  # tiny: Hadamard-Rybczynski, 3/2 of Stokes for an inviscid gas
    stokes = 1025 * 9.81 * (2 * r) ** 2 / (18 * 1.08e-3)
    assert terminal_velocity_m_s(r) == pytest.approx(stokes * 1.5 * (1 + 1.8e-5 / 1.08e-3) /
                                                     (1 + 1.5 * 1.8e-5 / 1.08e-3), rel=0.01)
    # Millimetre bubbles in water rise at 0.2-0.35 m/s (Clift, Grace & Weber 1978, Fig. 7.3).
    for radius in (1e-3, 3e-3):
        assert 0.2 < terminal_velocity_m_s(radius) < 0.35


def test_bubbles_rise_at_their_terminal_velocity_and_drift_with_the_current():
    s = scenario(duration_s=10.0, water={"current_m_s": [0.05, 0.0, 0.0], "surface_z_m": 4.0},
                 bubble_plumes=[{"position_m": [2.5, 0.0, 0.5], "rate_hz": 2.0,
                                 "radius_m": 0.002, "spread_m_s": 0.0}])
    world = World(s)
    occluders = Occluders(s, world.model, np.random.default_rng(0), 10.0)
    plume = occluders.plumes[0]
    t = plume.release_s[0] + 3.0
    occluders.update(t, world.data)
    centres, radii = occluders.spheres
    first = centres[0]
    assert radii[0] == 0.002 and world.model.nmocap == 0  # bubbles are not in the model
    assert first[2] == pytest.approx(0.5 + terminal_velocity_m_s(0.002) * 3.0, rel=1e-9)
    assert first[0] - 2.5 == pytest.approx(0.05 * 3.0, abs=0.02)  # + a release offset


def test_bubble_ray_test_agrees_with_mujocos_ray_caster():
    """The analytic segment-sphere test against mj_ray on the same spheres as geoms."""
    import mujoco

    from uwoc_mj.optics.bubbles import segment_hits_spheres

    rng = np.random.default_rng(7)
    centres = rng.uniform([-0.5, -0.5, -0.5], [3.5, 0.5, 0.5], (40, 3))
    radii = rng.uniform(0.03, 0.15, 40)
    spheres = "".join(f'<geom type="sphere" pos="{c[0]} {c[1]} {c[2]}" size="{r}"/>'
                      for c, r in zip(centres, radii, strict=True))
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{spheres}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geom = np.zeros(1, dtype=np.int32)
    hits = 0
    for _ in range(400):
        origin = rng.uniform([-1.0, -0.3, -0.3], [0.0, 0.3, 0.3])
        direction = rng.normal(size=3) * [0.2, 1, 1] + [1.0, 0, 0]
        direction /= np.linalg.norm(direction)
        length = rng.uniform(0.5, 4.0)
        distance = mujoco.mj_ray(model, data, origin, direction, None, 1, -1, geom)
        by_mujoco = 0.0 <= distance <= length
        inside = np.linalg.norm(centres - origin, axis=1) < radii
        if inside.any():  # mj_ray does not report spheres that contain the origin
            continue
        assert segment_hits_spheres(origin, direction, length, centres, radii) == by_mujoco
        hits += by_mujoco
    assert 40 < hits < 300  # both outcomes were exercised, many times


def test_bubbles_dim_the_link_and_the_gated_filter_holds_alignment():
    world, result = run(duration_s=30.0, water={"surface_z_m": 4.0},
                        channel={"aperture_radius_m": 0.01},
                        bubble_plumes=[{"position_m": [2.5, 0.0, 0.0], "rate_hz": 20.0,
                                        "radius_m": 0.003, "spread_m_s": 0.01}])
    clear = result.trace.column("clear_fraction")
    assert np.any((clear > 0) & (clear < 1)), "some bubbles cross part of the aperture"
    phi = np.degrees(result.trace.column("phi_rad"))
    # held, well inside the 30 deg half field of view (3.05 deg at most on this seed): the
    # aperture's rays end on the LED's 10 mm emitter, a wider tube of rays mid-path than rays
    # meeting at a point, so more steps are dimmed in part (docs/optics.md, "Blocking: the two
    # apertures")
    assert np.max(np.abs(phi)) < 4.0
    assert np.all(np.isfinite(result.trace.column("phi_hat_rad")))


# --------------------------------------------------------------------------- blockage


def test_a_timed_obstacle_blocks_exactly_while_present_and_the_loop_reacquires():
    world, result = run(duration_s=20.0, receiver={"initial_pan_deg": 5.0},
                        transmitter={"drift": {"kind": "sway", "amplitude_m": [0, 0.3, 0],
                                               "period_s": 15.0}},
                        obstacles=[{"position_m": [2.5, 0.0, 2.0], "half_size_m": [0.2] * 3,
                                    "appear_s": 8.0, "disappear_s": 11.0}], **STILL)
    tr = result.trace
    t, los = np.arange(tr.rows) * 0.1, tr.column("los")  # control step k is at k T
    present = (t >= 8.0 - 1e-9) & (t < 11.0 - 1e-9)
    np.testing.assert_array_equal(los, (~present).astype(float))
    assert np.all(tr.column("ekf_updated")[present] == 0)  # coasting, blind
    for name in ("x1_hat", "phi_hat_rad", "u"):
        assert np.all(np.isfinite(tr.column(name)))
    values = _metrics(world, result)
    assert values["view_loss_count"] == 1
    assert values["longest_view_loss_s"] == pytest.approx(3.0)
    assert values["down_blocked_fraction"] == pytest.approx(30 / tr.rows)
    assert values["time_to_reacquire_s"] is not None and values["time_to_reacquire_s"] < 5.0
    assert np.max(np.abs(np.degrees(tr.column("phi_rad"))[t > 16.0])) < 3.0


def test_a_moving_obstacle_crosses_the_beam_for_width_over_speed():
    _, result = run(duration_s=12.0, controller={"kind": "none"},
                    obstacles=[{"position_m": [2.5, -2.0, 2.0], "half_size_m": [0.1, 0.2, 0.3],
                                "velocity_m_s": [0.0, 0.5, 0.0]}], **STILL)
    blocked_s = np.sum(result.trace.column("los") == 0) * 0.1
    # 0.4 m wide at 0.5 m/s, plus the beam's tilt across the 0.2 m thickness: ~0.8 s.
    assert blocked_s == pytest.approx(0.8, abs=0.25)


# --------------------------------------------------------------------------- drift kinds


def _disturbance(**drift):
    s = scenario(duration_s=2000.0, transmitter={"drift": drift})
    world = World(s)
    ids = world.ids
    return world, make_drift(s.transmitter.drift, DriftContext(
        model=world.model, tx_body=ids.tx_body, tx_qpos=ids.tx_qpos, tx_dof=ids.tx_dof,
        start_qpos=world.start_qpos, rng=np.random.default_rng(1), n_ticks=20_000,
        period_s=s.controller.period_s, current_m_s=s.water.current_m_s,
        depth_m=s.water.surface_z_m))


def test_random_walk_force_is_ornstein_uhlenbeck_and_horizontal():
    _, dist = _disturbance(kind="random_walk", sigma_n=0.5, tau_s=10.0)
    f = dist._ou
    assert np.std(f[:, 0]) == pytest.approx(0.5, rel=0.1)
    assert np.corrcoef(f[:-1, 1], f[1:, 1])[0, 1] == pytest.approx(math.exp(-0.01), abs=0.003)
    assert np.all(f[:, 2] == 0.0)


def test_a_random_walk_pushes_with_its_walk_clipped_to_the_thrust_limit():
    """Each period's force is the walk's value clipped to +-max_thrust_n, min and max on
    numpy's values bit for bit (a walk that often passes the limit, a nan and both signs of
    zero among its values); the vertical force stays zero."""
    world, dist = _disturbance(kind="random_walk", sigma_n=2.0, tau_s=1.0, max_thrust_n=1.5)
    dist._ou[5] = [math.nan, -0.0, 0.0]
    dist._ou[6] = [1.5, -1.5, 0.0]
    limit = 1.5
    dist.begin(world.data)
    clipped = 0
    for k in range(2000):
        dist.apply(k, k * dist.period_s, world.data)
        want = [min(limit, max(-limit, dist._ou[k, i])) for i in range(3)]
        assert np.array(want).view(np.int64).tolist() == dist.wrench[:3].view(np.int64).tolist()
        assert dist.wrench[2] == 0.0
        clipped += int(np.any(np.abs(dist._ou[k, :2]) > limit))
    assert clipped > 200


def test_a_random_walk_is_the_same_walk_however_long_the_run():
    """The start's force was drawn after every period's shocks, so a run of another length
    walked another path from its first period: a 10 s run and a 20 s one of the same seed
    parted at row 1, and a check that simulated the first seconds judged another walk."""
    def first_positions(duration_s: float) -> np.ndarray:
        _, result = run(duration_s=duration_s, controller={"kind": "none"},
                        transmitter={"drift": {"kind": "random_walk", "sigma_n": 0.5}})
        return result.trace.column("tx_y_m")[:100]

    assert np.array_equal(first_positions(10.0), first_positions(20.0))


def test_wave_dispersion_and_orbital_velocity_by_hand():
    h, T, H = 8.0, 10.0, 0.6
    k = wave_number(T, h)
    omega = 2 * math.pi / T
    assert 9.81 * k * math.tanh(k * h) == pytest.approx(omega**2, rel=1e-10)
    s = scenario(transmitter={"drift": {"kind": "waves", "height_m": H, "wave_period_s": T,
                                        "direction_deg": 90.0}})
    drift = s.transmitter.drift
    at_bed = wave_velocity(drift, h, k, np.array([0.0, 0.0, 0.0]), 0.0)
    assert at_bed[2] == pytest.approx(0.0, abs=1e-12)  # no flow through the seabed
    assert at_bed[1] == pytest.approx(math.pi * H / T / math.sinh(k * h), rel=1e-10)
    at_top = wave_velocity(drift, h, k, np.array([0.0, 0.0, h]), 3 * T / 4)
    assert at_top[2] == pytest.approx(math.pi * H / T, rel=1e-9)  # surface: H/2 * omega


def test_waves_move_the_transmitter_at_the_wave_period():
    _, result = run(duration_s=60.0, controller={"kind": "none"},
                    water={"surface_z_m": 6.0},
                    transmitter={"drift": {"kind": "waves", "height_m": 0.8,
                                           "wave_period_s": 8.0}})
    tr = result.trace
    y, t = tr.column("tx_y_m"), tr.column("t_s")
    y = y - np.polyval(np.polyfit(t, y, 1), t)  # waves also push a little net drift
    up = t[1:][(np.diff(np.sign(y)) > 0)]
    assert np.median(np.diff(up)) == pytest.approx(8.0, abs=0.5)
    assert np.ptp(y) > 0.1


def test_path_reference_walks_the_polyline():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    p, v = path_reference(points, 0.5, False, 3.0)  # 1.5 m along: half-way up the 2nd leg
    np.testing.assert_allclose(p, [1, 0.5, 0])
    np.testing.assert_allclose(v, [0, 0.5, 0])
    p, v = path_reference(points, 0.5, False, 100.0)  # stops at the end
    np.testing.assert_allclose(p, [1, 1, 0])
    np.testing.assert_allclose(v, 0)
    p, _ = path_reference(points, 0.5, True, (2 + math.sqrt(2)) / 0.5 + 1.0)  # once round + 0.5 m
    np.testing.assert_allclose(p, [0.5, 0, 0], atol=1e-12)


def test_the_transmitter_drives_itself_through_every_waypoint():
    waypoints = [[5.0, 1.0, 2.0], [6.0, 1.0, 2.0], [6.0, -1.0, 2.0]]
    _, result = run(duration_s=40.0, controller={"kind": "none"},
                    transmitter={"drift": {"kind": "path", "waypoints_m": waypoints,
                                           "speed_m_s": 0.2, "loop": False}}, **STILL)
    tr = result.trace
    path = np.stack([tr.column("tx_x_m"), tr.column("tx_y_m"), tr.column("tx_z_m")], axis=1)
    for waypoint in waypoints:
        assert np.min(np.linalg.norm(path - waypoint, axis=1)) < 0.15


def test_current_variation_sets_the_medium_velocity():
    world, result = run(duration_s=10.0, controller={"kind": "none"},
                        water={"current_m_s": [0.0, 0.02, 0.0]},
                        transmitter={"drift": {"kind": "current",
                                               "variation_m_s": [0.0, 0.04, 0.0],
                                               "variation_period_s": 40.0}})
    t_last = result.trace.column("t_s")[-1]
    expected = 0.02 + 0.04 * math.sin(2 * math.pi * t_last / 40.0)
    assert world.model.opt.wind[1] == pytest.approx(expected)


# --------------------------------------------------------------------------- two axes


def test_two_axis_loop_brings_pan_and_tilt_in():
    world, result = run(duration_s=30.0, receiver={"axes": ["pan", "tilt"],
                                                   "initial_pan_deg": 8.0,
                                                   "initial_tilt_deg": -6.0}, **STILL)
    tr = result.trace
    pan, tilt = np.degrees(tr.column("phi_rad")), np.degrees(tr.column("tilt_rad"))
    assert abs(pan[0] - 8.0) < 0.5 and abs(tilt[0] + 6.0) < 0.5
    assert np.sqrt(np.mean(pan[-100:] ** 2)) < 2.0
    assert np.sqrt(np.mean(tilt[-100:] ** 2)) < 2.0
    values = _metrics(world, result)
    assert values["rmse_tilt_deg"] < values["rmse_phi_deg"] + 5
    assert np.all(np.isfinite(tr.column("tilt_hat_rad")))


def test_one_axis_runs_leave_tilt_alone():
    _, result = run(duration_s=3.0, receiver={"initial_pan_deg": 5.0}, **STILL)
    assert np.all(np.isnan(result.trace.column("tilt_hat_rad")))
    assert np.all(np.abs(result.trace.column("tilt_rad")) < 1e-3)


# --------------------------------------------------------------------------- floating receiver


def test_a_floating_receiver_feels_the_gimbal_and_holds_station():
    world, result = run(duration_s=20.0, receiver={"mount": "floating", "initial_pan_deg": 10.0},
                        **STILL)
    ids, d = world.ids, world.data
    assert ids.rx_qpos >= 0
    yaw_rate = d.qvel[ids.rx_dof + 5]
    assert np.linalg.norm(d.qpos[ids.rx_qpos: ids.rx_qpos + 3] - [0.0, 0.0, 2.0]) < 0.05
    phi = np.degrees(result.trace.column("phi_rad"))
    assert np.sqrt(np.mean(phi[-50:] ** 2)) < 2.0
    assert math.isfinite(yaw_rate)


def test_a_floating_base_turns_under_the_gimbals_reaction_torque():
    s = scenario(duration_s=1.0, receiver={"mount": "floating"}, **STILL)
    world = World(s)
    m, d, ids = world.model, world.data, world.ids
    d.ctrl[list(ids.velocity_loop[0][:2])] = 2.0  # spin the gimbal up: the base turns back
    for _ in range(100):
        mujoco.mj_step(m, d)
    assert d.qvel[ids.pan_dof] > 1.0
    assert d.qvel[ids.rx_dof + 5] < -1e-3


# --------------------------------------------------------------------------- detector


def test_detector_noise_has_the_models_variance_and_the_snr_follows():
    world, result = run(duration_s=60.0, controller={"kind": "none"},
                        channel={"noise_model": "photodetector", "ambient_w_m2": 0.0},
                        **STILL)
    tr = result.trace
    noise = tr.column("v_d") - tr.column("signal_v")
    link = build_link(world.scenario)
    chain = build_chain(world.scenario, link)
    signal = float(np.mean(tr.column("signal_v")))
    assert np.var(noise) == pytest.approx(chain.noise_variance(signal), rel=0.15)
    values = _metrics(world, result)
    # The power behind the median V_d, through the paper's lumped gain by hand.
    power = np.median(tr.column("signal_v")) / chain.volts_per_watt
    by_hand = 10 * math.log10(snr(link.data_detector, power))
    assert values["snr_db"] == pytest.approx(by_hand, abs=0.01)
    assert values["ber"] < 1e-3 and values["link_up_fraction"] == 1.0


def test_a_blocked_link_has_ber_one_half_and_no_data_rate():
    world, result = run(duration_s=3.0, obstacles=[{"position_m": [2.5, 0.0, 2.0],
                                                     "half_size_m": [0.2] * 3}])
    values = _metrics(world, result)
    assert values["ber"] == pytest.approx(0.5)
    assert values["link_up_fraction"] == 0.0 and values["throughput_bps"] == 0.0
    assert values["down_blocked_fraction"] == 1.0


def test_the_most_obstacles_a_scenario_may_hold_fit_in_mujocos_arena():
    """MAX_OCCLUDERS obstacles: the default 14 MiB arena overflows in the collision
    broadphase (mj_stackAlloc); the world sizes it from the scenario instead."""
    from uwoc_mj.scenario import MAX_OCCLUDERS

    rng = np.random.default_rng(0)
    boxes = [{"position_m": [float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)),
                             float(rng.uniform(0, 5))], "half_size_m": [0.1, 0.1, 0.1]}
             for _ in range(MAX_OCCLUDERS)]
    world = World(scenario(duration_s=0.1, obstacles=boxes))
    assert world.model.narena > 14 * 2**20
    mujoco.mj_step(world.model, world.data, 5)
    assert world.data.maxuse_arena <= world.model.narena
    assert World(scenario(duration_s=0.1)).model.narena == 14 * 2**20  # unchanged without
