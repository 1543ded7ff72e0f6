"""The data link's average BER over the transmitter's pointing jitter (optics/jitter.py)
against an independent adaptive quadrature (scipy.integrate.quad over the jitter's radius,
and over its angle off axis) where the BER turns from 0 to 1/2 within the jitter's spread: a
0.1 deg laser at 15 m into the 12.7 mm lens with 1000 urad RMS jitter per axis (the
displacement's sigma 15 mm against the beam's 26 mm radius). The 16 x 8 Gauss-Laguerre rule
the module used until fresh18 (25 Dec 2026) was 19-23 % off here (34 % at worst over a grid
of powers), and put the data link up where the average BER missed 1e-3 (1.47 uW: 9.05e-4
against 1.11e-3)."""

import math

import pytest
from scipy import integrate, stats
from scipy.special import erfc

from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.hardware import build_link

Q, K = 1.602176634e-19, 1.380649e-23
R, A = 0.364, 6.35e-3  # S1223-01 at 530 nm (its table, 500-550 nm linear); the lens's radius


def _link(jitter_urad: float):
    return build_link(from_dict(dict(
        water={"attenuation_per_m": 0.151},
        transmitter={"position_m": [15.229, 0.0, 2.0], "beam": "gaussian",
                     "divergence_deg": 0.1, "beam_waist_m": 0.001, "optical_power_w": 3e-6,
                     "pointing_jitter_urad": jitter_urad, "wavelength_nm": 530.0},
        receiver={"optics": "lens"}, channel={"model": "physical", "sunlight": 0.0})))


def _ber(p_w: float) -> float:
    """OOK BER at 100 kb/s at night by hand: shot, dark (0.1 nA) and the 10 kOhm's thermal."""
    b = 1e5
    snr = (R * p_w) ** 2 / (2 * Q * R * p_w * b + 2 * Q * 1e-10 * b + 4 * K * 298.15 * b / 1e4)
    return 0.5 * erfc(math.sqrt(snr) / (2 * math.sqrt(2)))


def _average_ber(p_mean: float, d: float, jitter_rad: float, s: float, w: float) -> float:
    """E[BER] over the beam's centre displaced by N(0, sigma^2 I), sigma = d jitter, the
    aperture s off the beam's axis; the power at each state the mean times f(r) / f_mean,
    f the disc's share (the non-central chi-square CDF, scipy.stats.ncx2)."""
    sig = d * jitter_rad
    w_eff = math.sqrt(w * w + 4 * sig * sig)
    f_mean = stats.ncx2.cdf((2 * A / w_eff) ** 2, 2, (2 * s / w_eff) ** 2)

    def at(r):
        return _ber(p_mean * stats.ncx2.cdf((2 * A / w) ** 2, 2, (2 * r / w) ** 2) / f_mean)

    def ring(rho):
        if s == 0.0:
            mean = at(sig * rho)
        else:
            mean = integrate.quad(lambda al: at(math.sqrt(max(
                s * s + (sig * rho) ** 2 - 2 * s * sig * rho * math.cos(al), 0.0))),
                0.0, math.pi, epsabs=1e-15, epsrel=1e-10, limit=200)[0] / math.pi
        return mean * rho * math.exp(-rho * rho / 2)

    return integrate.quad(ring, 0.0, 12.0, epsabs=1e-15, epsrel=1e-9, limit=300,
                          points=[1, 2, 3, 4])[0]


@pytest.mark.parametrize("p_w, s_m", [(1.468e-6, 0.0), (4.642e-6, 0.0), (3.162e-8, 0.0),
                                      (1.39e-6, 0.01), (3e-7, 0.03)])
def test_the_average_ber_over_the_jitter_matches_adaptive_quadrature(p_w, s_m):
    link = _link(1000.0)
    d = 14.999
    theta = math.asin(s_m / d)
    w = link.beam.core_radius_m(d, math.cos(theta))
    assert w == pytest.approx(math.hypot(1e-3, d * math.cos(theta) * math.tan(math.radians(0.1))),
                              rel=1e-9)
    got = link.judge(p_w, d, theta).ber
    assert got == pytest.approx(_average_ber(p_w, d, 1e-3, d * math.sin(theta), w), rel=2e-3)


def test_the_link_is_down_where_the_average_ber_misses_the_target():
    """At 1.468 uW the average BER is 1.11e-3 (the quadrature above): down."""
    link = _link(1000.0)
    truth = _average_ber(1.468e-6, 14.999, 1e-3, 0.0, link.beam.core_radius_m(14.999, 1.0))
    assert truth > 1e-3
    assert not link.judge(1.468e-6, 14.999, 0.0).meets
