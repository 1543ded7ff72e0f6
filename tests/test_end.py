"""One End per robot (sim/end.py): the receiver's and the transmitter's end are the same class,
each built from its own configuration; a one-way link is the receiver's end alone; the
builders take the configuration they need (sim/hardware.py, sim/pointing.py)."""

import math

import numpy as np
import pytest
from helpers import scenario

from uwoc_mj.optics.beams import LambertianBeam
from uwoc_mj.runner import Run
from uwoc_mj.sim.end import End, EndConfig
from uwoc_mj.sim.hardware import LightPath, build_link, channel_of, link_of
from uwoc_mj.sim.pointing import PointingConfig, build_pointing
from uwoc_mj.sim.trace import COLUMN
from uwoc_mj.sim.world import World

STEERED = {"transmitter": {"steering": "gimbal", "drift": {"kind": "none"},
                           "gimbal": {"encoder_counts_per_rev": 1024}},
           "receiver": {"gimbal": {"encoder_counts_per_rev": 8192}},
           "link": {"mode": "duplex"}}


def test_each_end_is_one_class_built_from_its_own_gimbal_and_streams():
    """The transmitter's tracker reads its own encoder (1024 counts: 360/1024 deg a count),
    the receiver's its own (8192): no mirrored scenario hands one end the other's servo."""
    loop = Run(scenario(duration_s=0.5, **STEERED)).loop
    rx, tx = loop.receiver, loop.transmitter
    assert type(rx) is End and type(tx) is End and loop.ends == [rx, tx]
    assert rx.pointing.context.encoder_step_deg == pytest.approx(360 / 8192, rel=1e-12)
    assert tx.pointing.context.encoder_step_deg == pytest.approx(360 / 1024, rel=1e-12)
    assert rx.servo.count_rad == pytest.approx(2 * math.pi / 8192, rel=1e-12)
    assert tx.servo.count_rad == pytest.approx(2 * math.pi / 1024, rel=1e-12)
    assert (rx.config.streams, tx.config.streams) == ("", "uplink.")
    assert rx.config.judges_link and tx.config.judges_link  # duplex: both judge their data
    assert not np.array_equal(rx.unit_noise, tx.unit_noise)  # streams of their own


@pytest.mark.parametrize("link", [{"mode": "one_way"}, {"mode": "duplex"}])
def test_each_end_is_told_whether_its_partner_points_with_a_gimbal(link):
    """The receiver's tracker learns that the transmitter steers (its aligned level x1 then
    moves as the transmitter turns: tracking/two_axis_ekf.py); a steered transmitter's
    tracker always faces the receiver's gimbal; a fixed transmitter leaves the receiver's
    tracker as it was."""
    fixed = scenario(duration_s=0.5, link=link)
    assert not EndConfig.receiver(fixed).pointing.partner_steered
    assert EndConfig.transmitter(fixed).pointing is None
    steered = fixed.with_(transmitter__steering="gimbal")
    assert EndConfig.receiver(steered).pointing.partner_steered
    assert EndConfig.transmitter(steered).pointing.partner_steered
    loop = Run(steered.with_(receiver__axes=["pan", "tilt"])).loop
    assert loop.receiver.pointing.context.partner_steered
    assert loop.receiver.pointing.tracker.x.shape == (6,)  # the joint filter with x1's rate


def test_a_one_way_link_is_the_receivers_end_facing_a_fixed_transmitter():
    loop = Run(scenario(duration_s=0.5)).loop
    assert loop.transmitter is None and loop.ends == [loop.receiver]
    assert loop.receiver.data_channel is None  # no beacons without a transceiver


def test_a_fixed_transceiver_measures_the_uplink_and_steers_nothing():
    """Duplex with the beam fixed to the hull: the transmitter's end has no gimbal, writes its
    measurement and the uplink's state, and no estimate."""
    r = Run(scenario(duration_s=0.3, link={"mode": "duplex"}))
    tx = r.loop.transmitter
    assert tx.gimbal is None and tx.pointing is None and tx.config.pointing is None
    trace = r.simulate()
    assert np.all(np.isfinite(trace.column("uplink_v_d")))
    assert np.all(np.isfinite(trace.column("uplink_link_state")))
    assert np.all(np.isnan(trace.column("uplink_x1_hat")))
    assert np.all(np.isnan(trace.data[: trace.rows, COLUMN["tx_pan_rad"]]))


def test_the_beacon_is_a_lambertian_led_of_the_link_keys_outside_the_transmit_optics():
    s = scenario(transmitter={"steering": "gimbal", "optics_transmittance": 0.5},
                 link={"beacon_half_angle_deg": 15.0, "beacon_power_w": 0.25})
    light = LightPath.of(s, beacon=True)
    assert light.beam == LambertianBeam.Config(half_power_angle_deg=15.0)
    assert light.launched_power_w == 0.25  # no transmit optics' loss
    assert LightPath.of(s).launched_power_w == pytest.approx(
        s.transmitter.optical_power_w * 0.5, rel=1e-15)
    config = EndConfig.receiver(s)
    assert config.light == light and config.data_light == LightPath.of(s)


def test_the_builders_take_the_configuration_they_need_not_the_scenario():
    """A channel and a pointing built from a LightPath and a PointingConfig alone are the
    ones the run builds from the scenario."""
    s = scenario(duration_s=0.5, receiver={"axes": ["pan", "tilt"]})
    world = World(s)
    light = LightPath.of(s)
    assert link_of(light).watts_per_unit == build_link(s).watts_per_unit
    channel = channel_of(world.model, world.data, world.ids, light)
    p = PointingConfig(scenario="hand-made", estimator=s.estimator, controller=s.controller,
                       axes=("pan", "tilt"), gimbal=s.receiver.gimbal,
                       scintillation_index=0.0, coherence_time_s=0.5)
    pointing = build_pointing(p, channel, 2.0)
    assert pointing.context.n_axes == 2 and len(pointing.controllers) == 2
    assert pointing.context.rate_limit_deg == 2.0
    loop = Run(s).loop
    assert (pointing.context.half_fov_deg
            == loop.receiver.pointing.context.half_fov_deg)
