"""The data link over the transmitter's pointing jitter (optics/jitter.py, Link.judge) against
2-D quadrature and Monte Carlo, and embodied: a link that meets its BER at the mean power
but not over the jitter is reported down."""

import math

import numpy as np
import pytest
from helpers import run, scenario
from scipy import integrate, special

from uwoc_mj.optics import jitter
from uwoc_mj.optics.gaussian import fraction_on_disc
from uwoc_mj.optics.photodetector import required_snr
from uwoc_mj.sim.hardware import build_channel
from uwoc_mj.sim.world import World

STILL = {"water": {"current_m_s": [0.0, 0.0, 0.0]}}
#: docs/optics.md's jitter example: d = 50 m, w = 2 cm, a = 1 cm, s = 1.5 cm, 200 urad.
D_M, W_M, A_M, S_M, SIGMA_J = 50.0, 0.02, 0.01, 0.015, 200e-6


def _ber(snr):
    return 0.5 * special.erfc(np.sqrt(np.asarray(snr) / 8.0))


def _by_dblquad(g, s, sigma):
    """E[g(r)] over delta ~ N(0, sigma^2 I), r = |s e_x - delta|, in polar coordinates."""
    def integrand(alpha, rho):
        r = math.sqrt(max(s * s + (sigma * rho) ** 2 - 2 * s * sigma * rho * math.cos(alpha),
                          0.0))
        return g(r) * rho * math.exp(-rho * rho / 2) / math.pi
    value, _ = integrate.dblquad(integrand, 0.0, 12.0, 0.0, math.pi, epsabs=1e-13,
                                 epsrel=1e-10)
    return value


@pytest.mark.parametrize("offset_m", [0.0, S_M, 0.05])
@pytest.mark.parametrize("ber_at_mean", [1e-6, 1e-12])
def test_average_ber_over_the_jitter_matches_2d_quadrature(offset_m, ber_at_mean):
    """A thermal-noise-limited link (SNR ~ P^2) tuned to ber_at_mean at the mean power."""
    sigma = D_M * SIGMA_J
    mean = fraction_on_disc(offset_m, A_M, math.sqrt(W_M ** 2 + 4 * sigma ** 2))
    snr0 = required_snr(ber_at_mean)

    def ber_at(r):
        return float(_ber(snr0 * (fraction_on_disc(r, A_M, W_M) / mean) ** 2))

    f = jitter.fractions(offset_m, A_M, W_M, sigma)
    got = jitter.average(jitter.ber_ook(snr0 * (f / mean) ** 2))
    assert got == pytest.approx(_by_dblquad(ber_at, offset_m, sigma), rel=1e-2)
    assert jitter.average(f) == pytest.approx(mean, rel=1e-4)  # the mean beam


def test_the_docs_example_by_monte_carlo():
    """Tuned to BER 1e-6 at the mean, the link's BER over the jitter is 8.2e-2 and it meets
    1e-3 only 56 % of the time (200 000 draws)."""
    sigma = D_M * SIGMA_J
    mean = fraction_on_disc(S_M, A_M, math.sqrt(W_M ** 2 + 4 * sigma ** 2))
    snr0 = required_snr(1e-6)
    eps = np.random.default_rng(0).normal(0.0, sigma, (200_000, 2))
    r = np.hypot(S_M - eps[:, 0], eps[:, 1])
    f_mc = special.chndtr((2 * A_M / W_M) ** 2, 2.0, (2 * r / W_M) ** 2)
    ber_mc = _ber(snr0 * (f_mc / mean) ** 2)
    f = jitter.fractions(S_M, A_M, W_M, sigma)
    got = jitter.average(jitter.ber_ook(snr0 * (f / mean) ** 2))
    assert got == pytest.approx(np.mean(ber_mc), abs=4 * np.std(ber_mc) / math.sqrt(r.size))
    assert got == pytest.approx(8.2e-2, abs=0.05e-2)
    # The BER meets 1e-3 while the power is at least the 1e-3 SNR's: f >= mean * sqrt(ratio).
    needed = mean * math.sqrt(required_snr(1e-3) / snr0)
    met = jitter.met_fraction(S_M, A_M, W_M, sigma, needed)
    p = np.mean(f_mc >= needed)
    assert met == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / r.size))
    assert met == pytest.approx(0.558, abs=0.002)


def test_the_fastest_rate_meets_the_target_on_average():
    """Half the docs example's jitter (100 urad), 1e-6 at the mean at 1 Mb/s: the rate
    whose BER over the jitter is 1e-3, checked by 2-D quadrature at that rate."""
    sigma = D_M * SIGMA_J / 2
    mean = fraction_on_disc(S_M, A_M, math.sqrt(W_M ** 2 + 4 * sigma ** 2))
    f = jitter.fractions(S_M, A_M, W_M, sigma)
    snr = required_snr(1e-6) * (f / mean) ** 2  # at 1 Mb/s
    rate = jitter.fastest_rate_bps(snr, 1e6, 1e-3, 1e9)
    assert 1e3 < rate < 1e6  # the jitter costs rate

    def ber_at(r):
        return float(_ber(required_snr(1e-6) * (fraction_on_disc(r, A_M, W_M) / mean) ** 2
                          * 1e6 / rate))
    assert _by_dblquad(ber_at, S_M, sigma) == pytest.approx(1e-3, rel=2e-2)
    assert jitter.fastest_rate_bps(snr, 1e6, 1e-3, 1e3) == 1e3  # the cap
    assert jitter.fastest_rate_bps(snr * 0.0, 1e6, 1e-3, 1e9) == 0.0  # dark: none


def _jittered(bit_rate_bps=1e5, jitter_urad=1000.0):
    """A 10 uW, 0.1 deg laser on the lens 4.77 m away, still and aimed, with jitter, behind a
    receiver of 1 GHz (its rate cap above the bit rates used here)."""
    return dict(transmitter={"beam": "gaussian", "divergence_deg": 0.1, "optical_power_w": 1e-5,
                             "pointing_jitter_urad": jitter_urad, "drift": {"kind": "none"}},
                receiver={"optics": "lens"}, controller={"kind": "none"},
                channel={"model": "physical", "bit_rate_bps": bit_rate_bps,
                         "receiver_bandwidth_hz": 1e9},
                estimator={"scan_deg": [0.0]}, duration_s=3.0, **STILL)


def test_a_link_that_meets_its_ber_only_at_the_mean_power_is_down():
    """The bit rate is set where the mean power gives BER 1e-6 (target 1e-3): at the mean the
    link is up; over the jitter its BER is 2.7e-2 (a Monte Carlo over the same geometry) and
    it is down at every step, with the fraction of time it meets the target beside it."""
    world = World(scenario(**_jittered()))
    meas = build_channel(world).measure(0.0)
    link = build_channel(world).link
    bit_rate = 1e5 * link.data_snr(meas.received_power_w) / required_snr(1e-6)
    world, result = run(**_jittered(bit_rate))
    t, m = result.trace, result.metrics()
    link = build_channel(world).link
    d, p = t.column("d_m")[-1], t.column("received_power_w")[-1]
    assert link.data_snr(p) >= link.required_snr  # up, judged at the mean
    sigma = d * 1000e-6
    w = math.sqrt(1e-6 + (d * math.tan(math.radians(0.1))) ** 2)
    a = 0.0127 / 2
    mean = fraction_on_disc(0.0, a, math.sqrt(w * w + 4 * sigma * sigma))
    eps = np.random.default_rng(1).normal(0.0, sigma, (100_000, 2))
    f = special.chndtr((2 * a / w) ** 2, 2.0, (2 * np.hypot(eps[:, 0], eps[:, 1]) / w) ** 2)
    snr = np.array([link.data_snr(x) for x in p * f / mean])
    ber_mc = _ber(snr)
    assert t.column("ber")[-1] == pytest.approx(np.mean(ber_mc), rel=0.03)
    assert t.column("ber_met_fraction")[-1] == pytest.approx(
        np.mean(snr >= link.required_snr), abs=0.01)
    assert m["link_up_fraction"] == 0.0
    assert m["ber"] > 1e-2
    assert 0.6 < m["ber_met_fraction"] < 0.9
    # It still carries the rate whose average BER meets the target: slower than at the mean.
    assert 0.0 < m["throughput_bps"] < link.bit_rate_bps


def test_without_jitter_the_verdict_is_the_mean_powers():
    world = World(scenario(**_jittered(jitter_urad=0.0)))
    channel = build_channel(world)
    meas = channel.measure(0.0)
    v = channel.link.judge(meas.received_power_w, meas.distance_m, meas.theta_rad)
    assert v.ber == pytest.approx(float(_ber(v.snr)), rel=1e-12)
    assert v.met_fraction == 1.0 and v.meets
    assert v.rate_bps == channel.link.achievable_rate_bps(v.snr)
