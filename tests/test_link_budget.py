"""The link budget of the simulator's own Link (optics/link.py, sim/hardware.py) against hand
calculations: the default LED link day and night, an APD, a concentrator in water, energy
conservation for every beam in range, average and on-state power, and Kekatos et al.'s
published budget."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from helpers import run, scenario
from scipy import integrate, optimize, special

from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.optics import seawater, spectra
from uwoc_mj.optics.beams import GaussianBeam, LambertianBeam
from uwoc_mj.optics.photodetector import ber_ook
from uwoc_mj.runner import Run, summary
from uwoc_mj.scenario import OOK_ON_OVER_AVERAGE, dumps, from_dict, load
from uwoc_mj.sim.hardware import build_channel, build_link
from uwoc_mj.sim.world import World

Q_C = 1.602176634e-19
K_J_K = 1.380649e-23
STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}}
S1223_AREA_M2 = 3.6e-3 ** 2


def _s1223_at(wavelength_nm):
    table = spectra.S1223_01_RESPONSIVITY
    return float(np.interp(wavelength_nm, table[:, 0], table[:, 1]))


def _hand_snr(power_w, responsivity, background_w, bandwidth_hz, load_ohm=1e4, dark_a=1e-10,
              temperature_k=298.15, gain=1.0, excess=1.0):
    m2f = gain * gain * excess
    var = (2 * Q_C * m2f * (responsivity * (power_w + background_w) + dark_a) * bandwidth_hz
           + 4 * K_J_K * temperature_k * bandwidth_hz / load_ohm)
    return (gain * responsivity * power_w) ** 2 / var


@pytest.mark.parametrize("depth_m", [8.0, 20.0, None])
def test_default_led_link_by_hand(depth_m):
    """The built-in LED (0.2 W, 30 deg half-power: m = 4.82) into the bare S1223-01 (3.6 mm
    square, 0.9 filter, no concentrator) at 5 m in coastal water at 520 nm, at 100 kb/s:
    power, sunlight at the depth (None: night) and SNR from the four noise terms by hand."""
    water = {"surface_z_m": 2.0 + depth_m} if depth_m else {}
    channel = {} if depth_m else {"ambient_w_m2": 0.0}
    s = scenario(water=water, channel=channel)
    link = build_link(s)
    c = seawater.attenuation_per_m("coastal", 520.0)
    m = -math.log(2) / math.log(math.cos(math.radians(30.0)))  # 4.82
    power = 0.2 * (m + 1) / (2 * math.pi) * S1223_AREA_M2 * 0.9 * math.exp(-c * 5.0) / 25.0
    got = link.beam.collected_w(1.0, 5.0, link.collecting_radius_m) * 0.9 * math.exp(-c * 5.0)
    assert got == pytest.approx(power, rel=1e-6)  # the disc's exact share: 1 - O(a^2/d^2)
    assert got < power
    if depth_m:
        kd = seawater.diffuse_attenuation_per_m("coastal", 520.0)  # 0.2047; Jerlov 3: 0.204
        e_sun = (spectra.ASTM_G173_GLOBAL[spectra.ASTM_G173_GLOBAL[:, 0] == 520.0, 1][0]
                 * 40.0 * math.exp(-kd * depth_m) * math.sin(math.radians(30.0)) ** 2)
    else:
        e_sun = 0.0
    assert link.data_detector.ambient_w_m2 == pytest.approx(e_sun, rel=1e-12)
    hand = _hand_snr(power, _s1223_at(520.0), e_sun * S1223_AREA_M2 * 0.9, 1e5)
    assert link.data_snr(power) == pytest.approx(hand, rel=1e-9)
    # docs/photodetector.md's worked budget quotes these three SNRs (at exactly 5 m).
    expected_db = {8.0: 14.58, 20.0: 19.08, None: 19.89}[depth_m]
    assert 10 * math.log10(hand) == pytest.approx(expected_db, abs=0.005)


def test_apd_link_by_hand():
    """detector = "apd": M = 100, F = 100^0.3, R from silicon's curve scaled to the
    S12023-10's 0.50 A/W at 800 nm, dark current 0.2 nA at M = 100, over its 1 mm disc."""
    s = scenario(receiver={"detector": {"kind": "apd", "load_ohm": 1e3}},
                 channel={"ambient_w_m2": 0.0, "bit_rate_bps": 1e7})
    link = build_link(s)
    r = _s1223_at(520.0) * 0.50 / _s1223_at(800.0)  # silicon's curve, scaled at 800 nm
    assert link.data_detector.responsivity_a_w == pytest.approx(r, rel=1e-12)
    assert link.data_detector.active_area_m2 == pytest.approx(math.pi * 0.5e-3 ** 2,
                                                              rel=1e-12)
    p = 1e-8
    hand = _hand_snr(p, r, 0.0, 1e7, load_ohm=1e3, dark_a=0.2e-9 / 100, gain=100.0,
                     excess=100.0 ** 0.3)
    assert link.data_snr(p) == pytest.approx(hand, rel=1e-12)
    pin = build_link(scenario(channel={"ambient_w_m2": 0.0, "bit_rate_bps": 1e7},
                              receiver={"detector": {"kind": "pin", "load_ohm": 1e3}}))
    assert link.data_snr(p) > 30 * pin.data_snr(p)  # thermal-limited: the gain pays


def test_a_concentrator_in_water_gains_its_etendue_limit():
    """(n / n_w)^2 / sin^2(half angle) at the water's index at 520 nm (Quan & Fry): 5.03 for
    n = 1.5 and 30 deg, against 9 in air (2.56 dB more); its acceptance bounds the field of
    view."""
    bare = build_link(scenario())
    cpc = build_link(scenario(receiver={"concentrator": {"index": 1.5, "half_angle_deg": 20.0}}))
    n_w = float(seawater.refractive_index(520.0))
    g = (1.5 / n_w) ** 2 / math.sin(math.radians(20.0)) ** 2
    assert cpc.data_detector.concentrator_gain == pytest.approx(g, rel=1e-12)
    assert cpc.watts_per_unit / bare.watts_per_unit == pytest.approx(g, rel=1e-12)
    assert cpc.collecting_radius_m == pytest.approx(bare.collecting_radius_m * math.sqrt(g))
    assert math.degrees(cpc.optics.half_fov_rad) == pytest.approx(20.0)
    assert 1.33 < n_w < 1.35
    air = (1.5 / 1.0) ** 2 / 0.25
    assert 10 * math.log10(air / ((1.5 / n_w) ** 2 / 0.25)) == pytest.approx(2.56, abs=0.01)


@pytest.mark.parametrize("divergence_deg", [0.001, 0.01, math.degrees(1e-3), 0.5, 5.0, 45.0])
def test_a_narrow_laser_receives_no_more_than_arrives(divergence_deg):
    """A 0.2 W Gaussian beam (1 mm waist) into the 12.7 mm lens at 5 m, aimed: the power is
    P_t (1 - exp(-2 a^2 / w^2)) e^{-cd} T_F with w^2 = w0^2 + (d tan theta_d)^2, never more
    than P_t e^{-cd} T_F (the point-irradiance model gave 3.5x that at 1 mrad)."""
    world = World(scenario(transmitter={"beam": "gaussian", "divergence_deg": divergence_deg,
                                        "drift": {"kind": "none"}},
                           receiver={"optics": "lens"}, channel={"model": "physical"},
                           estimator={"scan_deg": [0.0]}, **STILL))
    meas = build_channel(world).measure(0.0)
    c = world.scenario.water.attenuation_at(520.0)
    d, a = meas.distance_m, 0.0127 / 2
    arrives = 0.2 * math.exp(-c * d) * 0.9
    assert meas.received_power_w <= arrives
    w2 = 1e-6 + (d * math.tan(math.radians(divergence_deg))) ** 2
    on_axis = arrives * -math.expm1(-2 * a * a / w2)
    # theta is a few microradians (the LED site sits off the hull's axis by millimetres).
    assert meas.received_power_w == pytest.approx(on_axis, rel=1e-3, abs=arrives * 1e-6)


@pytest.mark.parametrize("half_power_deg", [2.0, 30.0, 80.0])
def test_lambertian_disc_collects_its_exact_share_and_never_more_than_emitted(half_power_deg):
    """The power on a disc of radius a at distance d on axis is the intensity integrated over
    the solid angle it subtends (quadrature), for small and huge discs alike; never above
    P_t."""
    beam = LambertianBeam(LambertianBeam.Config(half_power_angle_deg=half_power_deg), 0.2)
    for d, a in ((5.0, 0.002), (1.0, 0.5), (0.1, 10.0), (0.01, 1e3)):
        alpha = math.atan2(a, d)
        exact, _ = integrate.quad(
            lambda th: beam.on_axis_intensity_w_sr * beam.pattern(math.cos(th)) * 2 * math.pi
            * math.sin(th), 0.0, alpha, epsabs=0.0, epsrel=1e-12, limit=200,
            points=[min(alpha, math.radians(half_power_deg))])
        got = beam.collected_w(1.0, d, a)
        assert got == pytest.approx(exact, rel=1e-9)
        assert got <= 0.2


def test_gaussian_collected_power_never_exceeds_the_emitted_over_the_range():
    for div in (0.001, 0.01, 0.1, 1.0, 10.0, 45.0):
        beam = GaussianBeam(GaussianBeam.Config(divergence_deg=div, beam_waist_m=1e-4), 1.0)
        for d in (0.01, 1.0, 10.0, 100.0):
            for a in (1e-3, 0.05, 1.0):
                for theta in (0.0, 1e-5, 1e-3, 0.1, 0.5):
                    got = beam.collected_w(math.cos(theta), d, a)
                    assert 0.0 <= got <= 1.0 + 1e-15  # to rounding


# --------------------------------------------------------------------------- a published budget
#
# Kekatos et al.'s LED link budget, as scenarios/kekatos_budget.toml enters it (the water's c
# changed per case with the explicit key): 532 nm, 0.1 W average OOK through 0.9 transmit
# optics, Lambertian half-power angle 15 deg, a 1 cm^2 Si PIN (R = 0.343 A/W, 290 K, 100 ohm,
# 1.226 nA dark), a 30 deg concentrator of index 2.0263 in water of 1.333, 0.9 receive optics,
# 0.93 mW of background on the detector, OOK at 10 Mb/s and BER 1e-6.
#
# P_min by hand, noise at a bandwidth equal to the bit rate, B = 10 MHz:
#   thermal        4 k T B / R_L = 4 * 1.380649e-23 * 290 * 1e7 / 100      = 1.6016e-15 A^2
#   background     2 q R P_bg B  = 2 * 1.602177e-19 * 0.343 * 0.93e-3 * 1e7 = 1.0222e-15 A^2
#   dark           2 q I_d B     = 2 * 1.602177e-19 * 1.226e-9 * 1e7       = 3.93e-21 A^2
#   sigma = sqrt(2.6237e-15) = 51.22 nA;  Q = Q^-1(1e-6) = 4.7534.
# OOK's levels are 0 and R P_on = 2 R P_avg, the threshold halfway: BER = Q(R P_on / (2 sigma))
# = Q(R P_avg / sigma), so P_avg = Q sigma / R = 4.7534 * 51.22e-9 / 0.343 = 0.7099 uW
# = -31.49 dBm, the published value. (The signal's own shot noise at the on level,
# 2 q R P_on B = 1.56e-18 A^2, moves it by 0.001 dB; the simulator includes it.) With the
# noise bandwidth half the bit rate sigma falls by sqrt(2) and P_min would be -32.99 dBm: the
# budget's convention is B = bit rate, as the simulator's data link (Link.data_detector).

KEKATOS = Path(__file__).resolve().parent.parent / "scenarios" / "kekatos_budget.toml"
#: (c in 1/m, the published aligned range in m at BER 1e-6).
KEKATOS_RANGES = {"clear": (0.151, 9.30), "coastal": (0.398, 5.86), "turbid": (2.17, 2.03)}


def _kekatos(attenuation_per_m, **keys):
    return load(KEKATOS).with_({"water.attenuation_per_m": attenuation_per_m, **keys})


def _aligned_power_w(link, attenuation_per_m, distance_m):
    """The on-state power on the detector on axis at ``distance_m``, from the Link's own
    optics (the channel's formula with theta = psi = 0)."""
    return (link.watts_per_unit * math.exp(-attenuation_per_m * distance_m) / distance_m ** 2
            * link.beam.effective_pattern(1.0, distance_m, link.collecting_radius_m))


def _ber_range_m(s):
    link = build_link(s)
    c = s.water.attenuation_per_m
    return optimize.brentq(
        lambda d: math.log(link.data_snr(_aligned_power_w(link, c, d)) / link.required_snr),
        0.1, 100.0, xtol=1e-12), link


def test_kekatos_minimum_power_by_hand_takes_the_bit_rate_as_bandwidth():
    """P_min = Q sigma / R (the comment above): -31.49 dBm with B = bit rate."""
    q = special.erfcinv(2e-6) * math.sqrt(2.0)
    assert q == pytest.approx(4.753, abs=5e-4)

    def p_min_dbm(bandwidth_hz):
        var = (4 * K_J_K * 290.0 * bandwidth_hz / 100.0
               + 2 * Q_C * (0.343 * 0.93e-3 + 1.226e-9) * bandwidth_hz)
        return 10 * math.log10(q * math.sqrt(var) / 0.343 / 1e-3)

    assert p_min_dbm(1e7) == pytest.approx(-31.49, abs=0.005)
    assert p_min_dbm(0.5e7) == pytest.approx(-32.99, abs=0.005)  # not the budget's convention


@pytest.mark.parametrize("water", list(KEKATOS_RANGES))
def test_kekatos_published_ranges_within_two_percent(water):
    """The simulator's own Link, entered as published: the range at which the BER at 10 Mb/s
    reaches 1e-6 (brentq over distance on Link.data_snr) is the published 9.30, 5.86 and
    2.03 m within 2 %, and the average power there is the published P_min, -31.49 dBm."""
    c, published_m = KEKATOS_RANGES[water]
    distance_m, link = _ber_range_m(_kekatos(c))
    assert distance_m == pytest.approx(published_m, rel=0.02)
    on_state = _aligned_power_w(link, c, distance_m)
    assert ber_ook(link.data_snr(on_state)) == pytest.approx(1e-6, rel=1e-6)
    average_dbm = 10 * math.log10(on_state / OOK_ON_OVER_AVERAGE / 1e-3)
    assert average_dbm == pytest.approx(-31.49, abs=0.005)
    pd = link.data_detector
    assert pd.background_power_w == pytest.approx(0.93e-3, rel=1e-12)
    assert pd.concentrator_gain == pytest.approx(9.24, abs=0.005)
    assert pd.bandwidth_hz == 1e7 and pd.load_ohm == 100.0 and pd.temperature_k == 290.0
    # The hand budget: P_avg eta_T (m + 1) / (2 pi d^2) A g eta_R e^{-cd}, m = 19.99.
    m = -math.log(2) / math.log(math.cos(math.radians(15.0)))
    hand = (0.1 * 0.9 * (m + 1) / (2 * math.pi * distance_m ** 2) * 1e-4 * pd.concentrator_gain
            * 0.9 * math.exp(-c * distance_m))
    # The simulator integrates over the concentrator's entrance (radius 17.1 mm): the exact
    # share falls below the point value by about (m + 3) a^2 / (4 d^2), 4e-4 at 2 m.
    assert on_state / OOK_ON_OVER_AVERAGE == pytest.approx(hand, rel=1e-3)
    assert on_state / OOK_ON_OVER_AVERAGE < hand


def test_kekatos_average_power_entered_as_on_state_falls_short():
    """The same budget with the 0.1 W average entered as the on-state power (3.01 dB too
    little light) reaches 19.1, 15.5 and 10.0 % less far (docs/photodetector.md): the error
    average_power_w removes. Each shortfall is where the range equation, with the water's
    loss e^{-cd} and the 1/d^2 spread, gives up 3.01 dB."""
    shortfall = {"clear": -0.191, "coastal": -0.155, "turbid": -0.100}
    for water, (c, published_m) in KEKATOS_RANGES.items():
        s = _kekatos(c, **{"transmitter.average_power_w": None,
                           "transmitter.optical_power_w": 0.1})
        short_m, _ = _ber_range_m(s)
        assert short_m / published_m - 1.0 == pytest.approx(shortfall[water], abs=0.001)
        full_m, _ = _ber_range_m(_kekatos(c))
        # 3.01 dB = 10 log10(e^{c (d - d')} (d / d')^2), from the two ranges alone:
        hand_db = 10 * math.log10(math.exp(c * (full_m - short_m)) * (full_m / short_m) ** 2)
        assert hand_db == pytest.approx(10 * math.log10(2.0), abs=0.01)


def test_average_power_is_half_the_on_state_and_the_transmit_optics_scale_it():
    on = build_link(scenario(transmitter={"optical_power_w": 0.2}))
    average = build_link(scenario(transmitter={"average_power_w": 0.1}))
    assert average.watts_per_unit == on.watts_per_unit
    default = scenario()
    assert default.transmitter.optical_power_w == 0.2  # the key's meaning is unchanged
    assert default.transmitter.optics_transmittance == 1.0
    assert build_link(default).watts_per_unit == on.watts_per_unit
    lossy = build_link(scenario(transmitter={"average_power_w": 0.1,
                                             "optics_transmittance": 0.9}))
    assert lossy.watts_per_unit == pytest.approx(0.9 * on.watts_per_unit, rel=1e-15)
    s = scenario(transmitter={"average_power_w": 0.05, "optics_transmittance": 0.5})
    assert s.transmitter.optical_power_w == 0.1 and s.transmitter.launched_power_w == 0.05
    again = from_dict(tomllib.loads(dumps(s)), "<dumped>")  # reads back to the same scenario
    assert again.transmitter == s.transmitter
    assert "optical_power_w" not in dumps(s)
    assert s.with_({"transmitter.average_power_w": 0.2}).transmitter.optical_power_w == 0.4


@pytest.mark.parametrize(("section", "keys"), [
    ("transmitter", {"optical_power_w": 0.2, "average_power_w": 0.1}),
    ("channel", {"ambient_w_m2": 1.0, "background_power_w": 1e-3}),
])
def test_two_ways_of_giving_one_power_are_refused(tmp_path, capsys, section, keys):
    first, second = keys
    path = tmp_path / "both.toml"
    path.write_text(f"[{section}]\n" + "".join(f"{k} = {v}\n" for k, v in keys.items()))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and f"{section}.{first}" in err and f"{section}.{second}" in err
    assert "not both" in err and "Traceback" not in err
    with pytest.raises(UserInputError, match="not both"):
        load(KEKATOS).with_({f"{section}.{first}": keys[first]})


def test_background_power_is_the_power_on_the_detector():
    """channel.background_power_w is P_bg on the detector whatever the optics in front."""
    for receiver in ({}, {"concentrator": {"index": 1.5}}, {"filter": {"transmittance": 0.5}}):
        link = build_link(scenario(receiver=receiver, channel={"background_power_w": 2e-5}))
        assert link.data_detector.background_power_w == pytest.approx(2e-5, rel=1e-12)


def test_concentrator_index_is_absolute_and_divided_by_the_waters():
    """A published index with its stated water index gives the published gain: 2.0263 in
    water of 1.333 at 30 deg is (2.0263 / 1.333)^2 / sin^2(30 deg) = 9.243 (9.24 published),
    not 2.0263^2 / 0.25 = 16.42; without the stated water index, sea water's at 532 nm
    (Quan & Fry, 1.3415) gives 9.126."""
    def gain(**concentrator):
        return build_link(scenario(
            transmitter={"wavelength_nm": 532.0},
            receiver={"concentrator": {"index": 2.0263, "half_angle_deg": 30.0,
                                       **concentrator}})).data_detector.concentrator_gain

    assert gain(water_index=1.333) == pytest.approx((2.0263 / 1.333) ** 2 / 0.25, rel=1e-12)
    assert round(gain(water_index=1.333), 2) == 9.24
    n_w = float(seawater.refractive_index(532.0))
    assert gain() == pytest.approx((2.0263 / n_w) ** 2 / 0.25, rel=1e-12)
    assert round(gain(), 3) == 9.126


def test_kekatos_run_reports_on_state_and_average_power():
    """A short run of scenarios/kekatos_budget.toml: metrics.json's power in both readings,
    3.01 dB apart, and the summary says which is which."""
    r = Run(load(KEKATOS).with_({"duration_s": 1.0}))
    r.simulate()
    values = r.metrics()
    on, average = values["mean_received_power_dbm"], values["mean_received_average_power_dbm"]
    assert on - average == pytest.approx(10 * math.log10(2.0), rel=1e-12)
    trace_power = float(np.mean(r.trace.column("received_power_w")))
    assert on == pytest.approx(10 * math.log10(trace_power / 1e-3), rel=1e-12)
    assert average > -31.49 + 1.5  # 5.27 m, inside the 5.86 m coastal range
    assert values["link_up_fraction"] == 1.0
    text = summary(values, "/tmp/x")
    assert f"{on:.1f} dBm on-state ({average:.1f} dBm OOK average)" in text


@pytest.mark.parametrize("index", [0.0, 1e-6, 10.0])
def test_fading_never_puts_more_than_the_whole_beam_on_the_aperture(index):
    """A 1 W laser 0.77 m from a 20 cm lens (the aperture swallows the beam, f ~ 1) under
    scintillation at the ends of its range: every step's power is at most P_t e^{-cd} T_F
    (the multiplied fading gave 1.96 W here, 5.77 W over longer runs), and the fading the
    trace reports is what the power shows: the power over it is the same at every step)."""
    _, result = run(duration_s=20.0, transmitter={
        "beam": "gaussian", "divergence_deg": 0.01, "optical_power_w": 1.0,
        "position_m": [1.0, 0.0, 2.0], "drift": {"kind": "none"}},
        receiver={"optics": "lens", "aperture_diameter_m": 0.2, "focal_length_m": 0.5,
                  "detector_diameter_m": 0.01},
        channel={"model": "physical", "scintillation_index": index},
        controller={"kind": "none"}, estimator={"scan_deg": [0.0]}, **STILL)
    t = result.trace
    c = result.world.scenario.water.attenuation_at(520.0)
    arrives = 1.0 * np.exp(-c * t.column("d_m")) * 0.9
    power, fading = t.column("received_power_w"), t.column("fading")
    assert np.all(power <= arrives * (1.0 + 1e-12))
    unfaded = power / fading
    assert unfaded[0] > 0.9 * arrives[0]  # aligned: the aperture holds the beam
    assert unfaded == pytest.approx(np.full_like(unfaded, unfaded[0]), rel=1e-9)
    if index == 10.0:
        assert np.max(fading) == pytest.approx(arrives[0] / unfaded[0], rel=1e-9)
        assert np.mean(fading < 1.0) > 0.5  # fades still happen
    else:
        assert np.all(np.abs(fading - 1.0) < 0.02)


def test_throughput_is_the_adaptive_rate_whatever_the_nominal_bit_rate():
    """The default link at the built-in 8 m depth, still: the fastest OOK rate meeting the
    BER (about 0.1 Mb/s) is the same at 50, 100 and 200 kb/s nominal, and so is the
    throughput; the nominal rate decides only the link's up/down (up at 50 kb/s, down at
    200)."""
    out = {}
    for bit_rate in (5e4, 1e5, 2e5):
        _, result = run(duration_s=3.0, controller={"kind": "none"},
                        transmitter={"drift": {"kind": "none"}},
                        channel={"bit_rate_bps": bit_rate}, **STILL)
        out[bit_rate] = result.metrics()
        t = result.trace
        state, rate = t.column("link_state"), t.column("rate_bps")
        assert np.all(rate[np.isin(state, (1, 2, 4))] == 0.0)
        assert np.all(rate[np.isin(state, (0, 3))] > 0.0)
    throughput = out[1e5]["throughput_bps"]
    assert 5e4 < throughput < 2e5
    for m in out.values():
        assert m["throughput_bps"] == pytest.approx(throughput, rel=1e-9)
    assert out[5e4]["link_up_fraction"] == 1.0
    assert out[2e5]["link_up_fraction"] == 0.0


def test_the_rate_cap_is_twice_the_receivers_rc_bandwidth():
    """B = 1 / (2 pi R C) of the load and the S1223-01's 20 pF, the cap 2 B (Nyquist); an
    explicit bandwidth or cap is used as given."""
    by_hand = 1.0 / (2.0 * math.pi * 1e4 * 20e-12)  # 795.77 kHz
    link = build_link(scenario())
    assert link.receiver_bandwidth_hz == pytest.approx(795774.7, rel=1e-7)
    assert link.receiver_bandwidth_hz == pytest.approx(by_hand, rel=1e-12)
    assert link.max_bit_rate_bps == pytest.approx(2.0 * by_hand, rel=1e-12)
    load = build_link(scenario(receiver={"detector": {"kind": "pin", "load_ohm": 100.0}}))
    assert load.max_bit_rate_bps == pytest.approx(2.0 / (2.0 * math.pi * 100.0 * 20e-12))
    given = build_link(scenario(channel={"receiver_bandwidth_hz": 5e6}))
    assert given.max_bit_rate_bps == 1e7
    capped = build_link(scenario(channel={"max_bit_rate_bps": 3e5}))
    assert capped.max_bit_rate_bps == 3e5
    assert capped.achievable_rate_bps(1e9) == 3e5


@pytest.mark.parametrize("jitter_urad", [0.0, 50.0])
def test_a_bit_rate_above_the_receivers_nyquist_rate_is_never_up(jitter_urad):
    """100 Mb/s into the default photodiode (B = 796 kHz, cap 2 B = 1.59 Mb/s) at a power
    whose noise alone would allow it: down (the intersymbol interference the noise's BER
    leaves out), met 0 % of the time; the same power at 1 Mb/s, under the cap, is up. The
    step's rate stays the fastest the noise and the cap allow."""
    beam = {"beam": "gaussian", "divergence_deg": 1.0, "pointing_jitter_urad": jitter_urad}
    fast = build_link(scenario(transmitter=beam, channel={"bit_rate_bps": 1e8}))
    slow = build_link(scenario(transmitter=beam, channel={"bit_rate_bps": 1e6}))
    assert fast.max_bit_rate_bps == pytest.approx(1.0 / (math.pi * 1e4 * 20e-12), rel=1e-12)
    power = 1e-6
    while fast.data_snr(power) < 4.0 * fast.required_snr:
        power *= 2.0
    v, ok = fast.judge(power, 2.0, 0.0), slow.judge(power, 2.0, 0.0)
    assert not v.meets and v.met_fraction == 0.0
    assert v.rate_bps == pytest.approx(fast.max_bit_rate_bps, rel=1e-9)
    assert ok.meets and ok.met_fraction == pytest.approx(1.0, abs=1e-6)


def test_the_summary_says_a_bit_rate_is_above_what_the_receiver_carries(tmp_path, capsys):
    """A run at 100 Mb/s into the 796 kHz photodiode: the summary names the bit rate, the
    1.59 Mb/s the receiver's bandwidth carries and the keys to change."""
    path = tmp_path / "fast.toml"
    path.write_text('name = "fast"\nduration_s = 0.5\n[channel]\nbit_rate_bps = 1e8\n')
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    assert "above the 1.59 Mb/s" in out and "channel.bit_rate_bps" in out
