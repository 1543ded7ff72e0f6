"""Beams, receiver optics, the physical signal chain and link quality, each against its own
hand formula or an independent computation (scipy quadrature, Monte Carlo, photodetector.py)."""

import math

import numpy as np
import pytest
from helpers import run, scenario
from scipy import integrate, special

from uwoc_mj.optics import gaussian
from uwoc_mj.optics import photodetector as ph
from uwoc_mj.optics.beams import GaussianBeam, LambertianBeam
from uwoc_mj.optics.chains import ChainContext, PhysicalChain
from uwoc_mj.optics.channel import POINTING_LOSS_CAP_DB
from uwoc_mj.optics.receivers import RECEIVERS, disc_overlap_fraction, half_difference
from uwoc_mj.outputs.metrics import link_quality
from uwoc_mj.sim.hardware import build_chain, build_channel, build_link
from uwoc_mj.sim.loop import ClosedLoop
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}, "transmitter": {"drift": {"kind": "none"}}}
NO_SCAN = {"scan_deg": [0.0]}


def _lens(kind="lens", **over):
    return RECEIVERS[kind](RECEIVERS.config(kind)(**over))


# --------------------------------------------------------------------------- beams


@pytest.mark.parametrize("half_power_deg", [10.0, 30.0, 60.0])
def test_lambertian_intensity_integrates_to_the_emitted_power(half_power_deg):
    beam = LambertianBeam(LambertianBeam.Config(half_power_angle_deg=half_power_deg), 0.2)
    total, _ = integrate.quad(lambda th: beam.on_axis_intensity_w_sr
                              * beam.pattern(math.cos(th)) * 2 * math.pi * math.sin(th),
                              0.0, math.pi / 2)
    assert total == pytest.approx(0.2, rel=1e-9)
    assert beam.pattern(math.cos(math.radians(half_power_deg))) == pytest.approx(0.5)


@pytest.mark.parametrize(("divergence_deg", "rel"), [(0.5, 1e-4), (5.0, 1e-2)])
def test_gaussian_beam_carries_its_power_and_falls_to_e_minus_2_at_its_divergence(
        divergence_deg, rel):
    beam = GaussianBeam(GaussianBeam.Config(divergence_deg=divergence_deg), 0.1)
    total, _ = integrate.quad(lambda th: beam.on_axis_intensity_w_sr
                              * beam.pattern(math.cos(th)) * 2 * math.pi * math.sin(th),
                              0.0, math.radians(8 * divergence_deg), points=[0.0])
    assert total == pytest.approx(0.1, rel=rel)  # paraxial: exact as the divergence -> 0
    on_axis = beam.irradiance_w_m2(5.0, 1.0)
    w = 5.0 * math.tan(math.radians(divergence_deg))
    assert on_axis == pytest.approx(2 * 0.1 / (math.pi * w * w), rel=1e-12)
    edge = beam.irradiance_w_m2(5.0, math.cos(math.radians(divergence_deg)))
    assert edge / on_axis == pytest.approx(math.exp(-2.0), rel=1e-9)
    assert beam.pattern(0.0) == 0.0 and beam.pattern(-0.5) == 0.0


# --------------------------------------------------------------------------- receiver optics


@pytest.mark.parametrize(("offset", "a", "r"), [(0.0, 0.1, 1.0), (0.95, 0.1, 1.0),
                                                 (1.0, 0.1, 1.0), (1.05, 0.1, 1.0),
                                                 (0.3, 0.8, 0.5), (0.5, 0.5, 0.5)])
def test_disc_overlap_matches_monte_carlo(offset, a, r):
    rng = np.random.default_rng(1)
    n = 400_000
    radius, angle = a * np.sqrt(rng.random(n)), 2 * math.pi * rng.random(n)
    x, y = offset + radius * np.cos(angle), radius * np.sin(angle)
    expected = np.mean(x * x + y * y <= r * r)
    assert disc_overlap_fraction(offset, a, r) == pytest.approx(expected, abs=3e-3)


@pytest.mark.parametrize("s", [-0.12, -0.05, 0.0, 0.02, 0.07, 0.1, 0.3])
def test_half_difference_is_the_circular_segment_area(s):
    a = 0.1  # spot radius; a split line at distance s from the spot's centre

    def chord(u):  # chord length of the spot at abscissa u (centre at s)
        return 2 * math.sqrt(max(0.0, a * a - (u - s) ** 2))

    positive, _ = integrate.quad(chord, max(0.0, s - a), max(0.0, s + a))
    total = math.pi * a * a
    assert half_difference(s, a) == pytest.approx((2 * positive - total) / total, abs=1e-9)


def test_lens_field_of_view_edge_falls_over_one_spot_width():
    optics = _lens()
    f, r, a = 0.02, 0.001, 0.0001
    assert optics.half_fov_rad == pytest.approx(math.atan(r / f))
    assert math.degrees(optics.half_fov_rad) == pytest.approx(2.862, abs=1e-3)

    def fraction(psi):
        return optics.respond(0.0, math.sin(psi), math.cos(psi)).fraction

    inside, outside = math.atan((r - a) / f) - 1e-6, math.atan((r + a) / f) + 1e-6
    assert fraction(inside) == pytest.approx(math.cos(inside), rel=1e-12)
    assert fraction(outside) == 0.0
    ramp = [fraction(p) for p in np.linspace(inside, outside, 20)]
    assert all(b < c for b, c in zip(ramp[1:], ramp[:-1], strict=True))  # gradual, monotone
    edge = math.atan(r / f)
    assert fraction(edge) == pytest.approx(math.cos(edge) * disc_overlap_fraction(r, a, r))
    assert 0.4 < fraction(edge) < 0.5  # the spot's inner half, less the detector's curvature


def test_quadrant_signal_is_linear_near_alignment_and_saturates_past_the_spot():
    optics = _lens("quadrant")
    slope = optics.qpd_slope_per_rad  # 4 f / (pi a)
    assert slope == pytest.approx(4 * 0.02 / (math.pi * 0.0001))
    for psi in (1e-5, -3e-5, 1e-4):
        # The LED at +psi towards the site's +y (left): the pointing is clockwise of it.
        resp = optics.respond(0.0, math.sin(psi), math.cos(psi))
        assert resp.qpd_pan == pytest.approx(-slope * psi, rel=2e-3)
        assert resp.qpd_tilt == pytest.approx(0.0, abs=1e-12)
        assert sum(resp.quadrants) == pytest.approx(resp.fraction, rel=1e-12)
    beyond = 1.5 * math.atan(0.0001 / 0.02)
    assert optics.respond(0.0, math.sin(beyond), math.cos(beyond)).qpd_pan == -1.0
    # Tilt: the LED above the axis (site x points down) -> tilt misalignment negative.
    up = optics.respond(-math.sin(2e-5), 0.0, math.cos(2e-5))
    assert up.qpd_tilt == pytest.approx(-slope * 2e-5, rel=2e-3) and up.qpd_pan == 0.0


def test_quadrant_sign_follows_the_embodied_pan_and_tilt_misalignment():
    for pan, tilt in ((0.05, 0.0), (-0.05, 0.0), (0.0, 0.04), (0.0, -0.04)):
        world = World(scenario(receiver={"optics": "quadrant", "axes": ["pan", "tilt"],
                                         "initial_pan_deg": pan, "initial_tilt_deg": tilt},
                               estimator=NO_SCAN, **STILL))
        meas = build_channel(world).measure(0.0, 1.0, np.zeros(4))
        for signal, phi in ((meas.qpd_pan, meas.phi_pan_rad), (meas.qpd_tilt,
                                                                meas.phi_tilt_rad)):
            if abs(phi) > 1e-4:
                assert np.sign(signal) == np.sign(phi) and abs(signal) > 0.1, (pan, tilt)


# --------------------------------------------------------------------------- embodied channel


def test_gaussian_beam_into_a_lens_gives_the_hand_power_on_axis():
    world = World(scenario(transmitter={"beam": "gaussian", "divergence_deg": 2.0,
                                        "optical_power_w": 0.05, "drift": {"kind": "none"}},
                           receiver={"optics": "lens"}, estimator=NO_SCAN,
                           water=STILL["water"]))
    meas = build_channel(world).measure(0.0)
    d, theta = meas.distance_m, meas.theta_rad
    # The beam's power on the lens's disc (waist 1 mm, gaussian.py's exact fraction), less
    # the water and the filter, times the lens's rho = cos(off axis) inside its view.
    fraction = gaussian.disc_fraction(d * math.sin(theta), 0.0127 / 2,
                                      gaussian.beam_radius_m(d * math.cos(theta), 1e-3, 2.0))
    c = world.scenario.water.attenuation_at(world.scenario.transmitter.wavelength_nm)
    expected = 0.05 * fraction * math.exp(-c * d) * 0.9 * math.cos(meas.off_axis_rad)
    assert meas.received_power_w == pytest.approx(expected, rel=1e-6)
    # The point irradiance times the area is within 0.2 % here (w = 17 cm >> the lens).
    w = d * math.tan(math.radians(2.0))
    point = 2 * 0.05 / (math.pi * w * w) * math.pi * (0.0127 / 2) ** 2
    assert 0.05 * fraction == pytest.approx(point, rel=2e-3)
    assert meas.pointing_loss_db == pytest.approx(-10 * math.log10(math.cos(meas.off_axis_rad)),
                                                  abs=1e-9)


def test_bare_photodiode_loses_next_to_nothing_at_five_degrees():
    """The paper's receiver: a 5 deg pointing error costs 10 log10(1 / cos 5 deg) = 0.017 dB."""
    world = World(scenario(receiver={"initial_pan_deg": 5.0}, estimator=NO_SCAN, **STILL))
    meas = build_channel(world).measure(0.0)
    assert meas.pointing_loss_db == pytest.approx(-10 * math.log10(math.cos(meas.off_axis_rad)))
    assert 0.015 < meas.pointing_loss_db < 0.02
    narrow = World(scenario(receiver={"initial_pan_deg": 5.0, "optics": "lens"},
                            estimator=NO_SCAN, **STILL))
    lost = build_channel(narrow).measure(0.0)
    assert lost.pointing_loss_db == POINTING_LOSS_CAP_DB and lost.received_power_w == 0.0


def test_paper_model_power_matches_the_lumped_gain_by_hardware():
    """In the paper's model the trace's power is the hardware's, for the same geometry: the
    point receiver's within the disc's exact share, 1 - (m + 3) a^2 / (4 d^2) (1.3e-6 here)."""
    world, result = run(duration_s=2.0, **STILL)
    link = build_link(world.scenario)
    tr = result.trace
    point = tr.column("signal_v") / build_chain(world.scenario, link).volts_per_watt
    share = tr.column("received_power_w") / point
    assert np.all(share < 1.0) and np.all(share > 1.0 - 2e-6)
    tx, pd = ph.Transmitter(power_w=0.2, half_power_angle_deg=30.0), link.data_detector
    hand = ph.received_power_w(tx, pd, tr.column("d_m"), np.cos(tr.column("theta_rad")),
                               np.cos(tr.column("off_axis_rad")),
                               world.scenario.water.attenuation_at(520.0))
    np.testing.assert_allclose(point, hand, rtol=1e-9)


def test_the_paper_model_never_reports_more_power_than_arrives():
    """A 1 mrad laser with the paper's lumped chain: V_d follows eq. 4's point pattern, the
    power behind the data link is what the aperture collects (the point model gave 3.5 x)."""
    world, result = run(duration_s=0.5, transmitter={"beam": "gaussian",
                                                     "divergence_deg": math.degrees(1e-3),
                                                     "drift": {"kind": "none"}},
                        receiver={"optics": "lens"}, estimator=NO_SCAN,
                        water=STILL["water"])
    tr = result.trace
    c = world.scenario.water.attenuation_at(520.0)
    arrives = 0.2 * np.exp(-c * tr.column("d_m")) * 0.9
    assert np.all(tr.column("received_power_w") <= arrives)
    assert np.all(tr.column("received_power_w") > 0.9 * arrives)


# --------------------------------------------------------------------------- signal chain


def test_pointing_chain_noise_is_the_photodetector_model_at_the_control_bandwidth():
    detector = ph.Photodetector(ambient_w_m2=3.0)
    chain = PhysicalChain(PhysicalChain.Config(transimpedance_v_a=1e7, adc_bits=16,
                                               adc_full_scale_v=10.0),
                          ChainContext(detector, watts_per_unit=1.0, period_s=0.1))
    same = ph.Photodetector(ambient_w_m2=3.0, bandwidth_hz=5.0, load_ohm=1e7,
                            transimpedance_v_a=1e7)
    for power in (0.0, 1e-9, 3e-7):
        assert chain.channel_noise_variance_v2(power) == pytest.approx(
            ph.voltage_noise_variance_v2(same, power), rel=1e-12)
    assert chain.lsb_v == pytest.approx(20.0 / 65536)
    assert chain.digitise(1.0) == pytest.approx(round(1.0 / chain.lsb_v) * chain.lsb_v)
    assert abs(chain.digitise(0.123456) - 0.123456) <= chain.lsb_v / 2
    assert chain.digitise(50.0) == pytest.approx(10.0 - chain.lsb_v)
    assert chain.digitise(-50.0) == -10.0


def test_physical_measurement_noise_has_the_chains_variance():
    world, result = run(duration_s=30.0, controller={"kind": "none"},
                        channel={"model": "physical", "adc_bits": 16,
                                 "gain_control": "fixed"},
                        estimator=NO_SCAN, **STILL)
    tr = result.trace
    chain = build_chain(world.scenario, build_link(world.scenario))
    power = float(np.mean(tr.column("received_power_w")))
    expected = chain.channel_noise_variance_v2(power) + chain.quantisation_variance_v2
    noise = tr.column("v_d") - tr.column("signal_v")
    assert np.var(noise) == pytest.approx(expected, rel=0.25)
    assert np.allclose(tr.column("signal_v"), tr.column("received_power_w")
                       * chain.volts_per_watt, rtol=1e-12)
    # x1 is the aligned detector voltage: about 0.5 V at the default geometry (docs/optics.md).
    assert 0.2 < float(np.mean(tr.column("x1"))) < 2.0


# --------------------------------------------------------------------------- link quality


def test_outage_fraction_and_throughput_follow_the_ber_at_the_target():
    night = {"channel": {"ambient_w_m2": 0.0}}
    world, result = run(duration_s=3.0, **STILL, **night)
    values = result.metrics()
    assert values["outage_fraction"] == 0.0 and values["link_up_fraction"] == 1.0
    # The rate meeting BER 1e-3: white noise, so SNR(R) = SNR(R_b) R_b / R, and the rate is
    # R_b SNR(R_b) / 38.2 (15.8 dB), by hand from the trace's power.
    pd = build_link(world.scenario).data_detector
    power = result.trace.column("received_power_w")
    hand = 1e5 * ph.snr(pd, power) / (2 * special.erfcinv(2e-3) * math.sqrt(2)) ** 2
    assert values["throughput_bps"] == pytest.approx(float(np.mean(np.minimum(hand, 1e7))),
                                                     rel=1e-12)
    assert values["throughput_bps"] > 1e5  # a margin at night
    blocked_world, blocked = run(duration_s=3.0, **STILL, **night, obstacles=[
        {"position_m": [2.5, 0.0, 2.0], "half_size_m": [0.2] * 3}])
    values = blocked.metrics()
    assert values["outage_fraction"] == 1.0 and values["throughput_bps"] == 0.0
    assert values["down_blocked_fraction"] == 1.0
    assert values["mean_received_power_dbm"] is None
    # 8 m down in daylight the bare photodiode's SNR at 1 Mb/s (about 6 dB) misses BER 1e-3
    # at every step, though the transmitter is in view; the rate it could run is lower.
    world, result = run(duration_s=3.0, channel={"bit_rate_bps": 1e6}, **STILL)
    values = result.metrics()
    assert values["down_below_snr_fraction"] == 1.0 and values["in_view_fraction"] == 1.0
    assert link_quality(result.trace, world.scenario)["ber"] > 1e-3
    assert 0.0 < float(np.mean(result.trace.column("rate_bps"))) < 1e6


def test_the_filter_is_told_the_rate_command_actually_applied_under_saturation():
    world = World(scenario(duration_s=3.0, controller={"kind": "p", "gain": [3.0, 0.0]},
                           receiver={"initial_pan_deg": 20.0}, **STILL))
    loop = ClosedLoop(world, np.random.default_rng(0))
    told = []
    tracker = loop.receiver.tracker  # the paper's filter behind the trackers' interface
    step, coast = tracker.step, tracker.coast
    tracker.step = lambda reading, u: (told.append(list(u)), step(reading, u))[1]
    tracker.coast = lambda u, g=None: (told.append(list(u)), coast(u, g))[1]
    trace = loop.run()
    rate = np.degrees(trace.column("gimbal_rate_cmd_rad_s")) * world.scenario.controller.period_s
    limit = loop.rate_limit_deg_per_period
    assert np.max(np.abs(rate)) == pytest.approx(limit)  # it did saturate
    applied = np.diff(np.r_[0.0, rate])
    assert np.allclose([u[0] for u in told], applied, atol=1e-9)
    asked = np.r_[0.0, trace.column("u")[:-1]]
    assert np.any(np.abs(asked - applied) > 1.0)  # and the command asked for was more


# --------------------------------------------------------------------------- bad input

#: The optics' bad inputs; tests/test_cli.py runs them with the other bad scenario files.
BAD_OPTICS = [
    ('[channel]\nled_power_w = 0.2\n', "channel.led_power_w", "transmitter.optical_power_w"),
    ('[receiver]\nfocal_length_m = 0.02\n', "receiver.focal_length_m", 'optics = "bare"'),
    ('[receiver]\noptics = "quadrant"\nspot_diameter_m = 0.003\n', "receiver.spot_diameter_m",
     "smaller than the quadrant"),
    ('[receiver]\noptics = "lens"\ndetector_diameter_m = 0.05\n',
     "receiver.detector_diameter_m", "at most the aperture"),
    ('[receiver]\noptics = "lens"\nfocal_length_m = 0.00254\n', "receiver.focal_length_m",
     "f-number"),
    ('[receiver]\noptics = "quadrant"\nspot_diameter_m = 1e-6\n', "receiver.spot_diameter_m",
     "diffraction limit"),
    ('[receiver.concentrator]\nindex = 1.0\nhalf_angle_deg = 60.0\n',
     "receiver.concentrator.half_angle_deg", "index / water index"),
    ('[transmitter]\ndivergence_deg = 1.0\n', "transmitter.divergence_deg", "gaussian"),
    ('[transmitter]\noptical_power_w = 1e-300\n', "transmitter.optical_power_w", ">= 1e-09"),
    ('[transmitter]\nbeam = "laser"\n', "transmitter.beam", "expected one of"),
    ('[channel]\nmodel = "real"\n', "channel.model", "expected one of"),
]


def test_resolved_scenario_fills_in_the_kinds_defaults_and_loads_again(tmp_path):
    from uwoc_mj.scenario import dumps, load

    s = scenario(transmitter={"beam": "gaussian"}, receiver={"optics": "quadrant"})
    path = tmp_path / "s.toml"
    path.write_text(dumps(s))
    back = load(path)
    optics, beam = back.receiver.optics, back.transmitter.beam
    assert optics.focal_length_m == 0.02 and beam.divergence_deg == 5.0
    assert optics.aperture_diameter_m == 0.0127 and optics.kind == "quadrant"
    assert back.resolved() == s.resolved()
    bare = scenario().receiver.optics
    assert bare.kind == "bare" and not hasattr(bare, "focal_length_m")
    assert "focal_length_m" not in dumps(scenario())  # a kind's keys only with that kind


# --------------------------------------------------------------------------- fading estimate


def test_fading_variance_estimate_converges_to_the_scintillation_index():
    from uwoc_mj.tracking.fading import FadingVarianceEstimator

    rng = np.random.default_rng(3)
    x1, base_variance, sigma_i2 = 5.0, 0.002, 0.004
    estimator = FadingVarianceEstimator(window_steps=200)
    values = []
    for _ in range(6000):
        told = estimator.value * x1 * x1  # what the filter was given this step
        nu = rng.normal(0.0, math.sqrt(base_variance + sigma_i2 * x1 * x1))
        estimator.update(nu, base_variance + told, told, x1)
        values.append(estimator.value)
    assert np.mean(values[2000:]) == pytest.approx(sigma_i2, rel=0.1)
    calm = FadingVarianceEstimator(window_steps=200)
    for _ in range(4000):
        calm.update(rng.normal(0.0, math.sqrt(base_variance)), base_variance, 0.0, x1)
    assert calm.value < 0.1 * sigma_i2  # no turbulence: close to nothing


def test_estimated_fading_is_the_default_and_the_oracle_stays_available():
    world, estimated = run(duration_s=6.0, channel={"scintillation_index": 0.003})
    _, told = run(duration_s=6.0, channel={"scintillation_index": 0.003},
                  estimator={"fading": "oracle"})
    assert world.scenario.estimator.fading == "estimated"
    assert not np.array_equal(told.trace.column("x1_hat"), estimated.trace.column("x1_hat"))
    assert np.all(np.isfinite(estimated.trace.column("phi_hat_rad")))
