"""The transmitter's transceiver (``transmitter.steering``, ``[link]``; sim/transceiver.py,
sim/end.py): its gimbal's geometry against hand numbers, the beam riding on it, the
servo model it shares with the receiver, and what it points on."""

import json
import math

import mujoco
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.errors import UserInputError
from uwoc_mj.runner import Run
from uwoc_mj.shapes import DEG
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.trace import BASE_COLUMNS
from uwoc_mj.sim.transceiver import HEAD_AHEAD_M
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}
#: Where the LED sat on the hull (models/transmitter/transmitter.xml) and the boresight's
#: offset from the pan axis (models/receiver/receiver.xml).
LED_ON_HULL_M = 0.18
BORESIGHT_M = 0.05
TX_X_M = 6.0
RX_PD_X_M = 0.05


def _steered(**extra):
    tx = {"position_m": [TX_X_M, 0.0, 2.0], "steering": "gimbal", "drift": {"kind": "none"},
          "beam": "gaussian", "divergence_deg": 0.5, "optical_power_w": 0.1}
    tx.update(extra.pop("transmitter", {}))
    return scenario(duration_s=1.0, water={"current_m_s": [0.0, 0.0, 0.0]}, transmitter=tx,
                    **extra)


def _loop(s):
    world = World(s)
    return world, ClosedLoop(world, np.random.default_rng(0))


def _set(world, pan_deg=0.0, tilt_deg=0.0, hull_yaw_deg=0.0):
    """The transmitter's gimbal at pan/tilt, its hull turned by hull_yaw_deg more."""
    m, d, g = world.model, world.data, world.tx_gimbal
    world.reset()
    yaw = math.pi + hull_yaw_deg * DEG
    d.qpos[world.ids.tx_qpos + 3: world.ids.tx_qpos + 7] = [math.cos(yaw / 2), 0, 0,
                                                           math.sin(yaw / 2)]
    d.qpos[g.pan_qpos], d.qpos[g.tilt_qpos] = pan_deg * DEG, tilt_deg * DEG
    mujoco.mj_forward(m, d)


def _hand(pan_deg, tilt_deg, hull_yaw_deg=0.0):
    """By hand: the beam's axis and the LED's place (world) for a hull at x = 6 m facing the
    receiver, yawed by hull_yaw_deg more, its gimbal at pan, tilt."""
    yaw = math.pi + hull_yaw_deg * DEG
    pivot_on_hull = LED_ON_HULL_M + HEAD_AHEAD_M
    pivot = np.array([TX_X_M + pivot_on_hull * math.cos(yaw), pivot_on_hull * math.sin(yaw), 2])
    az = yaw + pan_deg * DEG
    t = tilt_deg * DEG
    axis = np.array([math.cos(t) * math.cos(az), math.cos(t) * math.sin(az), math.sin(t)])
    return axis, pivot + BORESIGHT_M * axis


def test_the_beam_rides_on_the_gimbal_head_ahead_of_the_hull():
    world, _ = _loop(_steered())
    d, m = world.data, world.model
    led = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tx_led")
    assert m.body(m.site_bodyid[led]).name == "tx_tilt_link"
    # 6 - (0.18 + 0.10 + 0.05) = 5.67 m, on the line to the receiver's photodiode.
    np.testing.assert_allclose(d.site_xpos[led], [5.67, 0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(d.site_xmat[led].reshape(3, 3)[:, 2], [-1, 0, 0], atol=1e-12)


@pytest.mark.parametrize(("pan", "tilt"), [(10.0, 0.0), (-4.0, 3.0), (0.0, -7.5)])
def test_the_emission_angle_and_the_uplinks_misalignment_match_hand_numbers(pan, tilt):
    world, loop = _loop(_steered())
    _set(world, pan, tilt)
    axis, led = _hand(pan, tilt)
    to_rx = np.array([RX_PD_X_M, 0.0, 2.0]) - led
    distance = np.linalg.norm(to_rx)
    theta = math.acos(axis @ to_rx / distance)
    down = loop.receiver.channel.measure(0.0)
    assert down.distance_m == pytest.approx(distance, abs=1e-9)
    assert down.theta_rad == pytest.approx(theta, abs=1e-9)
    # The uplink, in the hull's frame (x towards the receiver at rest, z up): the pointing
    # axis's azimuth (elevation) minus the line's to the receiver's boresight.
    up = loop.transmitter.channel.measure(0.0)
    line = np.array([-to_rx[0], -to_rx[1], to_rx[2]])  # in the hull's frame (yawed by pi)
    az_line = math.atan2(line[1], line[0])
    el_line = math.atan2(line[2], math.hypot(line[0], line[1]))
    assert up.phi_pan_rad == pytest.approx(pan * DEG - az_line, abs=1e-9)
    assert up.phi_tilt_rad == pytest.approx(tilt * DEG - el_line, abs=1e-9)
    assert up.distance_m == pytest.approx(distance, abs=1e-9)


def test_panning_against_the_hulls_turn_keeps_the_beam_on_the_receiver():
    """The hull turned 5 deg: a fixed beam is off by about 5 deg; the gimbal panned back by
    5 deg leaves only the parallax of the pan axis's 0.28 m lever (hand numbers)."""
    world, loop = _loop(_steered())
    _set(world, pan_deg=-5.0, hull_yaw_deg=5.0)
    axis, led = _hand(-5.0, 0.0, hull_yaw_deg=5.0)
    np.testing.assert_allclose(axis, [-1.0, 0.0, 0.0], atol=1e-12)
    to_rx = np.array([RX_PD_X_M, 0.0, 2.0]) - led
    parallax = math.atan2(abs(to_rx[1]), -to_rx[0])
    assert parallax == pytest.approx(math.atan(0.28 * math.sin(5 * DEG) / 5.62), rel=1e-3)
    assert loop.receiver.channel.measure(0.0).theta_rad == pytest.approx(parallax, abs=1e-9)
    _set(world, pan_deg=0.0, hull_yaw_deg=5.0)
    assert loop.receiver.channel.measure(0.0).theta_rad > 4.9 * DEG


def test_the_transmitters_servos_are_the_receivers_model():
    world, _ = _loop(_steered())
    m = world.model
    for rx, tx in (("rx_pan", "tx_pan"), ("rx_tilt", "tx_tilt")):
        a, b = m.actuator(f"{rx}_vel"), m.actuator(f"{tx}_vel")
        for field in ("gainprm", "biasprm", "ctrlrange", "forcerange"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        ja, jb = m.joint(rx), m.joint(tx)
        np.testing.assert_array_equal(ja.armature, jb.armature)
        np.testing.assert_array_equal(ja.damping, jb.damping)
        np.testing.assert_array_equal(ja.range, jb.range)


def test_a_hull_fixed_transceiver_turns_with_the_hull():
    s = scenario(duration_s=1.0, link={"mode": "duplex"}, **STILL)
    world, loop = _loop(s)
    assert world.tx_gimbal is None
    m, d = world.model, world.data
    d.qpos[world.ids.tx_qpos + 3: world.ids.tx_qpos + 7] = [math.cos((math.pi + 0.1) / 2), 0,
                                                           0, math.sin((math.pi + 0.1) / 2)]
    mujoco.mj_forward(m, d)
    # The LED 0.18 m ahead of the hull's centre (5, 0, 2), turned 0.1 rad: theta by hand.
    led = np.array([5.0 - 0.18 * math.cos(0.1), -0.18 * math.sin(0.1), 2.0])
    to_rx = np.array([RX_PD_X_M, 0.0, 2.0]) - led
    axis = np.array([-math.cos(0.1), -math.sin(0.1), 0.0])
    theta = math.acos(axis @ to_rx / np.linalg.norm(to_rx))
    assert loop.receiver.channel.measure(0.0).theta_rad == pytest.approx(theta, abs=1e-9)
    # Its detector shares the LED's axis: the uplink's off-axis angle is the same theta
    # (the receiver's boresight is its photodiode's place).
    assert loop.transmitter.channel.measure(0.0).off_axis_rad == pytest.approx(theta, abs=1e-9)


def test_a_fixed_one_way_run_writes_no_transceiver_columns():
    r = Run(scenario(duration_s=0.5, **STILL))
    r.simulate()
    assert r.trace.written_columns() == tuple(c.name for c in BASE_COLUMNS)
    assert r.loop.transmitter is None


def test_the_transmitter_points_only_on_the_beacon_it_sees():
    """A beacon too faint for its detector: the transmitter's gimbal never tracks; a bright
    one: it tracks from the first fit on."""
    faint = Run(_steered(link={"beacon_power_w": 1e-6}, receiver={
        "optics": "quadrant", "axes": ["pan", "tilt"]}, estimator={"kind": "quadrant"},
        channel={"model": "physical"}))
    faint.simulate()
    assert not np.any(faint.trace.column("uplink_lock_state") == 0)
    assert not np.any(faint.trace.column("uplink_in_view") > 0)
    bright = Run(_steered(receiver={"optics": "quadrant", "axes": ["pan", "tilt"]},
                          estimator={"kind": "quadrant"}, channel={"model": "physical"}))
    bright.simulate()
    assert np.mean(bright.trace.column("uplink_lock_state") == 0) > 0.8


def test_bad_link_keys_name_the_key_and_the_expectation():
    with pytest.raises(UserInputError, match=r"transmitter\.steering: expected one of"):
        scenario(transmitter={"steering": "gimble"})
    with pytest.raises(UserInputError, match=r"link\.mode: expected one of"):
        scenario(link={"mode": "both"})
    with pytest.raises(UserInputError, match=r"link\.pointing: .*expected \"beacon\""):
        scenario(transmitter={"steering": "gimbal"}, link={"pointing": "beam"})
    with pytest.raises(UserInputError, match=r"link\.beacon_half_angle_deg"):
        scenario(link={"beacon_half_angle_deg": 0.0})


# --------------------------------------------------------------------------- duplex


def _duplex(rx_pan=0.0, tx_pan=0.0, rx_tilt=0.0, tx_tilt=0.0, duration_s=10.0, **extra):
    """Two 0.5 deg lasers 6 m apart on ideal-backlash gimbals with quadrant detectors."""
    table = {
        "duration_s": duration_s, "water": {"current_m_s": [0.0, 0.0, 0.0]},
        "transmitter": {"position_m": [TX_X_M, 0.0, 2.0], "steering": "gimbal",
                        "drift": {"kind": "none"}, "beam": "gaussian", "divergence_deg": 0.5,
                        "optical_power_w": 0.1, "initial_pan_deg": tx_pan,
                        "initial_tilt_deg": tx_tilt, "gimbal": {"backlash_deg": 0.0}},
        "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"], "initial_pan_deg": rx_pan,
                     "initial_tilt_deg": rx_tilt, "gimbal": {"backlash_deg": 0.0}},
        "channel": {"model": "physical"}, "estimator": {"kind": "quadrant"},
        "link": {"mode": "duplex"}}
    for key, value in extra.items():
        table.setdefault(key, {}).update(value)
    run = Run(scenario(**table))
    run.simulate()
    return run


@pytest.mark.parametrize("pointing", ["beacon", "beam"])
def test_the_uplink_is_the_downlinks_mirror_with_the_roles_swapped(pointing):
    """Start errors 1.0 and 0.5 deg, then swapped: the downlink of one run is the uplink of the
    other (the transmitter's hull is free, so not to the last bit: the servo's reaction torque
    turns it, and the servo's whole velocity units round differently; its noise is its own).
    The power agrees within 0.1 dB (0.07 dB measured with the XM430's PI loop)."""
    a = _duplex(rx_pan=1.0, tx_pan=0.5, link={"pointing": pointing}).metrics()
    b = _duplex(rx_pan=0.5, tx_pan=1.0, link={"pointing": pointing}).metrics()
    for down, up in ((a, b), (b, a)):
        assert up["uplink_rmse_phi_deg"] == pytest.approx(down["rmse_phi_deg"], rel=0.02)
        assert up["uplink_max_abs_phi_deg"] == pytest.approx(down["max_abs_phi_deg"], rel=0.01)
        assert up["uplink_mean_received_power_dbm"] == pytest.approx(
            down["mean_received_power_dbm"], abs=0.1)
        assert up["uplink_time_to_lock_s"] == pytest.approx(down["time_to_lock_s"])
        assert up["uplink_outage_fraction"] == pytest.approx(down["outage_fraction"], abs=0.011)
    # And the two directions of one run differ: the start errors were not the same.
    assert a["rmse_phi_deg"] != pytest.approx(a["uplink_rmse_phi_deg"], rel=0.05)


def test_two_narrow_ends_acquire_each_other_from_errors_larger_than_both_beams():
    """Each end starts 6-8 deg off (the beams are 0.5 deg, the detectors' fields of view 2.9):
    each searches for the other's beacon, and both data links come up and stay up."""
    run = _duplex(rx_pan=8.0, rx_tilt=-3.0, tx_pan=-6.0, tx_tilt=2.0, duration_s=20.0)
    m = run.metrics()
    t = run.trace.column("t_s")
    assert run.trace.column("off_axis_rad")[0] > 8.0 * DEG
    assert run.trace.column("uplink_off_axis_rad")[0] > 6.0 * DEG
    assert run.trace.column("link_state")[0] != 0 and m["searching_fraction"] > 0
    assert m["pair_time_to_acquire_s"] is not None and m["pair_time_to_acquire_s"] < 10.0
    both = (run.trace.column("link_state") == 0) & (run.trace.column("uplink_link_state") == 0)
    assert np.mean(both[t >= 10.0]) == 1.0


def test_a_steered_transmitter_keeps_the_downlink_that_a_fixed_one_loses_on_a_current():
    """A crossing current turns the free hull: the fixed beam leaves the receiver, the steered
    one follows the beacon (0.5 deg beams at 6 m, a zero-backlash drive)."""
    water = {"current_m_s": [0.0, 0.05, 0.0]}
    drift = {"kind": "current", "variation_m_s": [0.0, 0.05, 0.0], "variation_period_s": 30.0}
    steered = _duplex(duration_s=20.0, water=water, transmitter={"drift": drift}).metrics()
    fixed = _duplex(duration_s=20.0, water=water,
                    transmitter={"drift": drift, "steering": "fixed"}).metrics()
    assert fixed["outage_fraction"] >= 0.3
    assert steered["outage_fraction"] <= 0.05
    assert steered["uplink_outage_fraction"] <= 0.05
    assert steered["rmse_tx_pointing_deg"] < fixed["rmse_tx_pointing_deg"] / 5


def test_the_transmitters_pointing_error_column_is_the_downlinks_emission_angle():
    run = _duplex(rx_pan=1.0, tx_pan=0.5, duration_s=1.0)
    np.testing.assert_array_equal(run.trace.column("tx_pointing_error_rad"),
                                  run.trace.column("theta_rad"))
    assert np.all(np.isfinite(run.trace.column("tx_pan_rad")))


# --------------------------------------------------------------------------- outputs


def test_a_duplex_run_records_both_beams_both_gimbals_and_both_directions(tmp_path):
    from test_recording import _rows

    from uwoc_mj.cli import main

    path = tmp_path / "d.toml"
    path.write_text('duration_s = 1.0\n[transmitter]\nsteering = "gimbal"\nbeam = "gaussian"\n'
                    'divergence_deg = 0.5\n[link]\nmode = "duplex"\n')
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--rerun", "--plots"]) == 0
    _, counts, static = _rows(out / "recording.rrd")
    frames = 30 + 1
    for entity in ("world/beam", "world/uplink_beam", "world/tx_pan_link",
                   "world/tx_tilt_link", "world/tx_scan", "world/rx_tilt_link"):
        assert counts[f"/{entity}"] == frames, entity
    for series in ("phi_true", "phi_estimated", "tx_pointing_error", "data_link_up",
                   "received_power_dbm"):
        assert counts[f"/signals/uplink/{series}"] == 10, series
    assert "/world/tx_tilt_link/led_cone" in static
    assert (out / "plots" / "uplink_states.png").stat().st_size > 10_000
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    assert "uplink_link_state" in header and "tx_pan_rad" in header
    values = json.loads((out / "metrics.json").read_text())
    assert {"uplink_outage_fraction", "uplink_throughput_bps", "uplink_mean_received_power_dbm",
            "uplink_mean_pointing_loss_db", "pair_time_to_acquire_s"} <= set(values)
    # render re-runs it and finds the same trace, transceiver columns and all.
    assert main(["render", str(out), "--out", str(tmp_path / "v.mp4"), "--to-s", "0.1"]) == 0


def test_the_video_draws_the_uplink_and_says_both_directions(tmp_path):
    from uwoc_mj.outputs.gl import ensure_gl_backend
    from uwoc_mj.outputs.video import FrameRenderer

    try:
        ensure_gl_backend()
    except Exception as error:  # noqa: BLE001 - no GL here: nothing to render with
        pytest.skip(f"no GL backend: {error}")
    run = _duplex(duration_s=0.5)
    columns = run.trace.columns()
    with FrameRenderer(run.world.model, columns, width=320, height=240) as renderer:
        renderer.frame(run.world.start_qpos, 0.3)
        text = [line for line, _ in renderer._text_lines(0.3, 3)]
    assert any(line.startswith("UPLINK UP") for line in text), text
    assert any(line.startswith("TX beam off 0.0") for line in text), text


def test_pointing_rides_on_the_beacon_and_data_on_the_beam():
    """A beam too faint to carry data (1 nW): both ends still track each other's beacons,
    and both data links stay down, their beams lost in the data detectors' noise (beam not seen,
    not blocked); the beam's own power is what they report."""
    run = _duplex(duration_s=3.0, transmitter={"optical_power_w": 1e-9})
    m = run.metrics()
    assert m["in_view_fraction"] == 1.0 and m["uplink_in_view_fraction"] == 1.0
    assert m["rmse_pointing_deg"] < 0.2 and m["uplink_rmse_pointing_deg"] < 0.2
    assert m["link_up_fraction"] == 0.0 and m["uplink_link_up_fraction"] == 0.0
    assert m["down_beam_not_seen_fraction"] == 1.0
    assert m["uplink_down_beam_not_seen_fraction"] == 1.0
    assert m["mean_received_power_dbm"] < -60.0


def test_the_transmitters_end_takes_an_action_hook_in_place_of_its_controllers():
    """transmitter.action: a caller's command for the transmitter's gimbal (the receiver's end
    keeps its own). Zero: its gimbal never turns, whatever it sees."""
    s = _duplex(duration_s=0.1).scenario.with_(duration_s=2.0, transmitter__initial_pan_deg=1.0)
    run = Run(s)
    run.loop.transmitter.action = lambda end: [0.0] * end.n_axes
    run.simulate()
    pan = run.trace.column("tx_pan_rad")
    assert np.all(np.abs(pan - pan[0]) < 0.05 * DEG)
    assert np.abs(np.degrees(run.trace.column("uplink_phi_rad"))[-1]) > 0.5


def _beam_pointed_pair(estimator: str):
    """Two 0.5 deg blue lasers 25 m apart in clear ocean, lens-coupled APDs at both ends,
    each end pointing on the partner's beam (no beacons), the transmitter swaying 0.3 m
    across the line over 30 s: the partner's beam angle to each end swings its level
    20-50 fold (docs/duplex.md, "Beam pointing with the belief at both ends")."""
    return Run(scenario(
        duration_s=20.0, water={"preset": "clear_ocean", "current_m_s": [0.0, 0.03, 0.0]},
        transmitter={"position_m": [25.0, 0.0, 3.0], "beam": "gaussian",
                     "divergence_deg": 0.5, "optical_power_w": 0.1, "wavelength_nm": 450.0,
                     "steering": "gimbal",
                     "drift": {"kind": "sway", "amplitude_m": [0.0, 0.3, 0.0],
                               "period_s": 30.0}},
        receiver={"position_m": [0.0, 0.0, 3.0], "optics": "lens",
                  "detector_diameter_m": 0.001, "spot_diameter_m": 0.0008,
                  "axes": ["pan", "tilt"], "detector": {"kind": "apd"}},
        channel={"model": "physical"}, estimator={"kind": estimator},
        link={"mode": "duplex", "pointing": "beam"}))


def test_beliefs_at_both_ends_of_a_beam_pointed_pair_keep_both_links_as_still_gimbals_do():
    """Where each end's samples are dominated by the partner's aim (a narrow beam swept
    across it by the sway), each belief holds as a still gimbal does: both links stay up
    and neither end's aim is worse than a still one's. Letting the moves through there (a
    fading bound that leaves the level's trend out) loses both links most of the time: the
    two ends' moves swing each other's light."""
    runs = {kind: _beam_pointed_pair(kind) for kind in ("belief", "still")}
    for r in runs.values():
        r.simulate()
    belief, still = (runs[k].metrics() for k in ("belief", "still"))
    assert belief["outage_fraction"] == 0.0
    assert belief["uplink_outage_fraction"] == 0.0
    assert belief["rmse_phi_deg"] <= 1.01 * still["rmse_phi_deg"]
    assert belief["uplink_rmse_phi_deg"] <= 1.01 * still["uplink_rmse_phi_deg"]
    assert still["rmse_phi_deg"] > 0.4  # the sway moves the line of sight (0.69 deg peak)
