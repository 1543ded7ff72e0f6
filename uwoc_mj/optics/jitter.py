"""The data link over the transmitter's pointing jitter: average BER, the fraction of time
the BER meets its target, and the fastest rate whose average BER does.

Pointing jitter faster than the control period (``transmitter.pointing_jitter_urad``,
sigma_j per axis) moves the beam's centre at the receiver by a 2-D normal displacement
delta ~ N(0, sigma^2 I), sigma = d sigma_j (``gaussian.py``). With the aperture's centre a
distance s off the nominal axis, the instantaneous offset is r = |s e_x - delta| (Rician:
Rayleigh for s = 0) and the collected fraction f(r, a, w), w the beam's radius without the
jitter. Its mean is f(s, a, w_eff) (``gaussian.py``), which the channel reports as the
step's power; here the power at each jitter state is P(r) = P_mean f(r, a, w) / f(s, a,
w_eff), and the link is judged over the distribution of r, as in Farid and Hranilovic,
"Outage capacity optimization for free-space optical links with pointing errors", J.
Lightwave Technol. 25(7), 2007 (their Rayleigh case, s = 0, with boresight s > 0 beside it):

- the average BER, E[BER(SNR(P(r)))], by quadrature: in polar coordinates delta = sigma rho
  (cos alpha, sin alpha), rho with the Rayleigh density rho e^{-rho^2 / 2} by a composite
  Gauss-Legendre rule, ``N_PANELS`` equal panels of ``N_PANEL_NODES`` nodes on [0,
  ``RHO_MAX``] (the density beyond holds e^{-40.5} = 2.6e-18), and alpha by an
  ``N_ANGLE``-point midpoint rule on [0, pi] (the integrand is even and periodic in alpha).
  Where the jitter's spread is comparable to the beam's radius the BER turns from 0 to 1/2
  within it, a steep step in rho that a few global nodes miss: the 16 x 8 Gauss-Laguerre
  rule in rho^2 / 2 used until fresh18 (25 Dec 2026) was up to 34 % off there (a 0.1 deg
  laser at 15 m with 1000 urad of jitter) and put the link up where the average BER missed
  its target; 96 x 8 nodes agree with adaptive quadrature to 6e-3 relative at worst over
  that grid (5e-4 at 1000 urad, 1e-4 with the aperture off the axis;
  tests/test_jitter_quadrature.py, tests/test_jitter.py's dblquad and Monte Carlo);
- the fraction of time the BER meets the target, exactly: the BER meets it while P(r) >=
  P_req (the power at which the SNR is the required one), i.e. while r <= r*, f(r*, a, w) =
  P_req f(s, a, w_eff) / P_mean (f falls with r); the probability that delta lies within r*
  of s e_x is ``fraction_on_disc(s, r*, 2 sigma)`` (the same Marcum Q function);
- the fastest rate whose average BER meets the target: with white noise at rate R each
  node's SNR is SNR(bit rate) * bit rate / R, and the average BER rises with R; Newton's
  method, kept in a bracket, finds the R where it equals the target (below
  ``MIN_RATE_BPS``, none). With the amplifier's e_n C term (a share f of a node's noise at
  the bit rate B, rising as R^3: ``link.py``) the node's SNR at R = B e^{-y} is
  SNR(B) / ((1 - f) e^{-y} + f e^{-3y}), and the same search runs on it.

Cost: the nodes are fixed (built once); a step evaluates f at the 768 nodes (one vectorised
``scipy.special.chndtr``) and a few scalar root searches (a ``Link.judge`` with jitter 191 ->
273 us of process CPU against the 128 nodes before, fresh18).
"""

from __future__ import annotations

import math

import numpy as np

from uwoc_mj.optics._checks import scipy_special
from uwoc_mj.optics.gaussian import fraction_on_disc

#: The composite Gauss-Legendre rule in rho (panels, nodes a panel, its end) and the
#: midpoint nodes in alpha (module docstring).
N_PANELS, N_PANEL_NODES, RHO_MAX, N_ANGLE = 12, 8, 9.0, 8
N_RADIAL = N_PANELS * N_PANEL_NODES


def _radial_rule() -> tuple[np.ndarray, np.ndarray]:
    """rho at the radial nodes and their weights under the Rayleigh density, added up to 1."""
    x, wx = np.polynomial.legendre.leggauss(N_PANEL_NODES)
    half = 0.5 * RHO_MAX / N_PANELS
    centres = (np.arange(N_PANELS) * 2.0 + 1.0) * half
    rho = (centres[:, None] + half * x[None, :]).ravel()
    weight = np.tile(wx * half, N_PANELS) * rho * np.exp(-0.5 * rho * rho)
    return rho, weight / weight.sum()


_RHO, _RHO_WEIGHT = _radial_rule()
_ALPHA = (np.arange(N_ANGLE) + 0.5) * (math.pi / N_ANGLE)
#: rho and cos(alpha) of every node, and its weight (the weights add up to 1).
RHO = np.repeat(_RHO, N_ANGLE)
COS_ALPHA = np.tile(np.cos(_ALPHA), N_RADIAL)
WEIGHT = np.repeat(_RHO_WEIGHT / N_ANGLE, N_ANGLE)
RHO2 = RHO * RHO
#: The slowest rate that counts as one (bit/s): ``channel.bit_rate_bps``'s lower bound.
MIN_RATE_BPS = 1.0


def offsets_m(offset_m: float, sigma_m: float) -> np.ndarray:
    """The instantaneous offsets r (m) of the aperture from the beam's axis at the nodes."""
    r2 = offset_m * offset_m + sigma_m * sigma_m * RHO2 - 2.0 * offset_m * sigma_m * RHO * COS_ALPHA
    return np.sqrt(np.maximum(r2, 0.0))


def fractions(offset_m: float, aperture_radius_m: float, beam_radius_m: float,
              sigma_m: float) -> np.ndarray:
    """f(r, a, w) at the nodes: the collected fraction at each jitter state (``gaussian.py``'s
    ``fraction_on_disc``, vectorised; a fraction below 1e-30 may read 0, which no link
    notices)."""
    u = 2.0 * offsets_m(offset_m, sigma_m) / beam_radius_m
    v = 2.0 * aperture_radius_m / beam_radius_m
    return np.minimum(scipy_special().chndtr(v * v, 2.0, u * u), 1.0)


def average(values: np.ndarray) -> float:
    """The jitter's average of a quantity given at the nodes."""
    return float(np.dot(WEIGHT, values))


def ber_ook(snr: np.ndarray) -> np.ndarray:
    """OOK BER 0.5 erfc(sqrt(SNR / 8)) at the nodes (``photodetector.ber_ook``)."""
    return 0.5 * scipy_special().erfc(np.sqrt(snr * 0.125))


def met_fraction(offset_m: float, aperture_radius_m: float, beam_radius_m: float,
                 sigma_m: float, needed_fraction: float) -> float:
    """The probability that f(r, a, w) >= ``needed_fraction`` over the jitter (module
    docstring): 0 when even the beam's centre on the aperture's falls short."""
    a, w = aperture_radius_m, beam_radius_m
    if needed_fraction <= 0.0:
        return 1.0
    if fraction_on_disc(0.0, a, w) < needed_fraction:
        return 0.0
    # f <= (2 a^2 / w^2) exp(-2 (r - a)^2 / w^2) beyond r = a: a bracket's far end.
    far = a + w * math.sqrt(0.5 * math.log(max(1.0, 2.0 * a * a / (w * w)) / needed_fraction)) \
        + 1e-9 * w
    if fraction_on_disc(far, a, w) >= needed_fraction:
        return 1.0
    from scipy import optimize  # here: slow to import, and only a jittered beam needs it

    r_star = optimize.brentq(lambda r: fraction_on_disc(r, a, w) - needed_fraction, 0.0, far,
                             xtol=1e-12 * w, rtol=1e-10)
    return fraction_on_disc(offset_m, r_star, 2.0 * sigma_m)


def _ber_and_slope(snr_at_bit_rate: np.ndarray, log_scale: float) -> tuple[float, float]:
    """The average BER with every node's SNR times e^y, and its derivative in y:
    d/dy 0.5 erfc(x) = -x e^{-x^2} / (2 sqrt(pi)) with x = sqrt(e^y SNR / 8)."""
    x = np.sqrt(snr_at_bit_rate * (0.125 * math.exp(log_scale)))
    ber = 0.5 * float(np.dot(WEIGHT, scipy_special().erfc(x)))
    slope = -float(np.dot(WEIGHT, x * np.exp(-x * x))) / (2.0 * math.sqrt(math.pi))
    return ber, slope


def _ber_and_slope_en_c(snr_at_bit_rate: np.ndarray, share: np.ndarray, log_scale: float
                        ) -> tuple[float, float]:
    """:func:`_ber_and_slope` with the e_n C term's share f of each node's noise at the bit
    rate: SNR(y) = SNR e^y / ((1 - f) + f e^{-2y}), d ln SNR / dy = ((1 - f) + 3 f e^{-2y}) /
    ((1 - f) + f e^{-2y}) (module docstring)."""
    e2 = math.exp(-2.0 * log_scale)
    spread = (1.0 - share) + share * e2
    x = np.sqrt(snr_at_bit_rate * (0.125 * math.exp(log_scale)) / spread)
    ber = 0.5 * float(np.dot(WEIGHT, scipy_special().erfc(x)))
    growth = ((1.0 - share) + 3.0 * share * e2) / spread
    slope = -float(np.dot(WEIGHT, x * np.exp(-x * x) * growth)) / (2.0 * math.sqrt(math.pi))
    return ber, slope


def fastest_rate_bps(snr_at_bit_rate: np.ndarray, bit_rate_bps: float, target_ber: float,
                     cap_bps: float, en_c_share: np.ndarray | None = None) -> float:
    """The fastest OOK rate, up to ``cap_bps``, whose BER averaged over the nodes meets
    ``target_ber``, given each node's SNR at ``bit_rate_bps`` (module docstring); 0 when no
    rate of at least :data:`MIN_RATE_BPS` does (the jitter leaves the aperture dark too
    often). The rate is bit rate / e^y; y is found by Newton's method on ln(BER / target)
    inside the bracket [the cap, MIN_RATE_BPS], halved whenever a step would leave it (to
    1e-9 in y). ``en_c_share``: the e_n C term's share of each node's noise at the bit rate
    (None: all white)."""
    if en_c_share is None:
        def ber_and_slope(snr, y):
            return _ber_and_slope(snr, y)
    else:
        def ber_and_slope(snr, y):
            return _ber_and_slope_en_c(snr, en_c_share, y)
    y = math.log(bit_rate_bps / cap_bps)
    ber, slope = ber_and_slope(snr_at_bit_rate, y)
    if ber <= target_ber:
        return cap_bps
    if average(0.5 * (snr_at_bit_rate <= 0.0)) >= target_ber:  # dark too often at any rate
        return 0.0
    none_below = math.log(bit_rate_bps / MIN_RATE_BPS)
    if ber_and_slope(snr_at_bit_rate, none_below)[0] > target_ber:
        return 0.0
    log_target = math.log(target_ber)
    lo, hi = y, none_below
    for _ in range(200):
        newton = y - (math.log(ber) - log_target) * ber / slope if ber > 0.0 > slope else None
        if newton is not None and abs(newton - y) < 1e-9 or hi - lo < 1e-9:
            break
        y = newton if newton is not None and lo < newton < hi else 0.5 * (lo + hi)
        ber, slope = ber_and_slope(snr_at_bit_rate, y)
        if ber > target_ber:
            lo = y
        else:
            hi = y
    return bit_rate_bps * math.exp(-y)
