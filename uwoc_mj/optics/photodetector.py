"""A physical photodetector and LED link budget: C_p of eq. 4 and R_sys from real parts.

Pure numpy/scipy; no MuJoCo. ``channel.py`` turns geometry into V_d with a lumped gain C_p (V m^2)
and Gaussian noise of variance R_sys; this module builds both from an LED, a photodiode with a
transimpedance amplifier (TIA), an optical filter, a concentrator and the sunlight at depth, so
that the two can be compared (`equivalent_gain_v_m2`, `voltage_noise_variance_v2`). Derivations,
every default with its source and worked numbers: ``docs/photodetector.md``.

Link (generalised Lambertian LED, line of sight; Kahn & Barry, "Wireless infrared
communications", Proc. IEEE 85(2), 1997, eq. 10; Zeng et al., "A survey of underwater optical
wireless communications", IEEE Commun. Surveys Tuts. 19(1), 2017, Sec. III; Beer-Lambert
attenuation as in ``water.py``):

    P_r = P_t (m+1)/(2 pi) cos^m(theta) A T_F g cos(phi) e^{-c d} / d^2
    m = -ln 2 / ln cos(Phi_1/2)

for cos(theta) > 0 and phi inside the concentrator's field of view (else 0). theta: emission
angle at the LED; phi: incidence angle at the photodiode; T_F, g: filter transmission and
concentrator gain (Kahn & Barry eq. 8: g = n^2 / sin^2(Psi_c) inside the FOV Psi_c, 0 outside).

Noise (photocurrent domain, one-sided noise bandwidth B; Gagliardi & Karp, "Optical
Communications", 2nd ed., Wiley 1995, ch. 6; Kaushal & Kaddoum, "Underwater optical wireless
communication", IEEE Access 4, 2016, Sec. V; for an avalanche photodiode of gain M and excess
noise factor F: G. Keiser, "Optical Fiber Communications", 4th ed., McGraw-Hill 2011, ch. 6,
and S. D. Personick, Proc. IEEE 65(12), 1977; M = F = 1 for a PIN photodiode):

    signal shot      2 q M^2 F R P_r B
    background shot  2 q M^2 F R P_bg B,   P_bg = E_bg A T_F g
    dark shot        2 q M^2 F I_d B       (I_d the primary, multiplied dark current)
    thermal          4 k T B / R_L
    signal current   M R P_r

This is the one detector-noise formula of the package (:func:`noise_terms_a2`): the data
detector here, the paper chain's detector noise and the physical pointing chain
(``chains.py``) all use it.

These terms are white, so each variance is proportional to B. The amplifier's voltage noise
e_n (V/sqrt(Hz)) is not (:func:`amplifier_noise_a2`): referred to the TIA's input it is a
current of density e_n |1/R_L + j 2 pi f C_t|, C_t the photodiode's capacitance, so over
0 ... B it adds

    e_n^2 B / R_L^2                        (white, beside the thermal term)
    (2 pi C_t e_n)^2 B^3 / 3               (rising as B^3: the e_n C noise)

(P. C. D. Hobbs, "Building Electro-Optical Systems", 2nd ed., Wiley 2009, ch. 18, the
e_n C noise of a transimpedance amplifier; J. G. Graeme, "Photodiode Amplifiers: Op Amp
Solutions", McGraw-Hill 1996, ch. 3, the noise gain 1 + j 2 pi f R_L C_t; neither book read
here: the formula is derived in the docs and checked by quadrature in the tests).
:class:`Photodetector` adds them where it names an e_n (``amplifier_noise_v_rthz``, 0 by
default here; the scenario's detector names one). The amplifier's input current noise i_n
adds i_n^2 B (white; ``amplifier_current_noise_a_rthz``, :meth:`Photodetector.
amplifier_current_a2`), and its input capacitance sits beside C_t (the scenario's detector
adds it to ``capacitance_f``: the e_n C term and the RC pole see the sum); both 0 by default,
no op-amp named (since 25 Dec 2026). Not modelled: relative intensity noise, multipath
dispersion (ISI), turbulence, the LED's modulation bandwidth.

SNR and BER (on-off keying, NRZ, threshold halfway between the levels): ``received_power_w`` is
the power while the LED is on (P_t is the on-state optical power), so the two current levels are
0 and M R P_r and

    SNR = (M R P_r)^2 / sigma^2          (peak-signal electrical SNR, linear)
    BER = Q(M R P_r / (2 sigma)) = Q(sqrt(SNR) / 2) = 0.5 erfc(sqrt(SNR / 8))

with sigma^2 the total variance at the on level (its signal shot noise included) used for both
levels: slightly pessimistic for the off level (Gagliardi & Karp ch. 7, binary decision between
two Gaussian levels). BER = 1e-3 needs SNR = (2 Q^-1(1e-3))^2 = 38.2 (15.8 dB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from uwoc_mj.optics._checks import (
    check_non_negative,
    check_positive,
    scalar_or_array,
    scipy_special,
)
from uwoc_mj.optics.background import DEFAULT_AMBIENT_W_M2
from uwoc_mj.optics.beams import LambertianBeam, lambertian_order

_STANDARD_NORMAL = NormalDist()

#: Elementary charge (C), SI 2019 exact.
ELEMENTARY_CHARGE_C = 1.602176634e-19
#: Boltzmann constant (J/K), SI 2019 exact.
BOLTZMANN_J_K = 1.380649e-23

#: Planck constant (J s), SI 2019 exact.
PLANCK_J_S = 6.62607015e-34
#: Speed of light in vacuum (m/s), SI exact.
LIGHT_SPEED_M_S = 299792458.0
#: Receiver field-of-view half-angle (deg) that ``channel.ambient_w_m2`` is given for: the
#: default bare receiver's fov_deg = 60, halved.
RECEIVER_FOV_HALF_ANGLE_DEG = 30.0


@dataclass(frozen=True)
class Transmitter:
    """An LED (SI units). Defaults: a bare Cree XLamp XP-E2 green at 350 mA (docs for sources).

    - power_w = 0.20 W: assumed. The XP-E2 data sheet bins green parts by luminous flux (lm), not
      radiant flux; about 100 lm at 350 mA divided by the about 520 lm/W luminous efficacy of
      a 525 nm LED spectrum gives about 0.19 W. Replace with a measured value.
    - half_power_angle_deg = 67.5: viewing angle (FWHM) 135 deg of the XP-E2 colour parts
      (ReefBuilders, "Cree XP-E2 color announced", 2013, summarising Cree's data sheet); no
      secondary optic. The scenarios' 30 deg implies a collimating optic.
    - wavelength_nm = 525: nominal, inside the green dominant-wavelength range; matches the
      520-530 nm at which ``water.py``'s attenuation coefficients hold.
    """

    power_w: float = 0.20
    half_power_angle_deg: float = 67.5
    wavelength_nm: float = 525.0

    def __post_init__(self) -> None:
        check_positive("power_w", self.power_w)
        check_positive("wavelength_nm", self.wavelength_nm)
        lambertian_order(self.half_power_angle_deg)  # validates the angle

    @property
    def lambertian_order(self) -> float:
        """Generalised Lambertian order m of the emission pattern."""
        return lambertian_order(self.half_power_angle_deg)

    @property
    def beam(self) -> LambertianBeam:
        """This LED's beam (``beams.py``: the one Lambertian intensity formula)."""
        return LambertianBeam(LambertianBeam.Config(self.half_power_angle_deg), self.power_w)


@dataclass(frozen=True)
class Photodetector:
    """Si PIN photodiode + TIA + filter + concentrator (SI units). Sources: docs/photodetector.md.

    Defaults: Hamamatsu S1223-01 (data sheet KPIN1050E02, Feb. 2013) behind a TIA.

    - responsivity_a_w = 0.36 at 525 nm: interpolated between readings of the data sheet's
      typical spectral-response curve (0.34 A/W at 500 nm, 0.38 A/W at 550 nm); the table gives
      0.60 A/W only at the 960 nm peak (and 660-830 nm points).
    - active_area_m2 = (3.6 mm)^2 = 1.296e-5: the S1223-01's photosensitive area.
    - dark_current_a = 1e-10: about 0.1 nA at 25 C, from a digitised typical dark-current vs
      temperature curve (0.08 nA at 20 C, 0.4 nA at 40 C); its shot noise is negligible here.
    - bandwidth_hz = 1e6: assumed design value, well under the S1223-01's 20 MHz cut-off (at
      50 ohm); it keeps the op-amp e_n*C noise (rising as B^3) below 10 % of the thermal term.
    - load_ohm = transimpedance_v_a = 1e4: assumed TIA feedback resistor (its Johnson noise is
      the thermal term) and gain; 1e4 keeps the default daylight background photocurrent
      (about 0.22 mA) at about 2.2 V, inside a +-5 V output. Post-amplifier gain 1.
    - temperature_k = 298.15: the data sheet's 25 C reference.
    - ambient_w_m2: in-band, in-FOV sunlight at 5 m in coastal water (`solar_background_w_m2`
      defaults, an upper bound); 0 for a night link.
    - filter_transmission = 0.9: assumed 40 nm band-pass interference filter centred on the LED,
      applied to signal and background alike (LED spectrum assumed inside the passband).
    - concentrator_gain = 1: no concentrator (``detectors.concentrator_gain`` gives an ideal
      one's, in water).
    - apd_gain = excess_noise_factor = 1: a PIN photodiode (an APD: M and F, ``detectors.py``).
    """

    responsivity_a_w: float = 0.36
    active_area_m2: float = 3.6e-3 * 3.6e-3
    bandwidth_hz: float = 1.0e6
    load_ohm: float = 1.0e4
    transimpedance_v_a: float = 1.0e4
    temperature_k: float = 298.15
    dark_current_a: float = 1.0e-10
    ambient_w_m2: float = DEFAULT_AMBIENT_W_M2
    filter_transmission: float = 0.9
    concentrator_gain: float = 1.0
    fov_half_angle_deg: float = RECEIVER_FOV_HALF_ANGLE_DEG
    apd_gain: float = 1.0
    excess_noise_factor: float = 1.0
    #: The amplifier's input voltage noise e_n (V/sqrt(Hz); 0: left out) and the capacitance
    #: C_t it works across (F): :func:`amplifier_noise_a2`.
    amplifier_noise_v_rthz: float = 0.0
    capacitance_f: float = 0.0
    #: The amplifier's input current noise i_n (A/sqrt(Hz); 0: left out): i_n^2 B, white.
    amplifier_current_noise_a_rthz: float = 0.0
    #: How many amplifiers' outputs are summed into the data signal: 1, or 4 for a quadrant
    #: receiver, whose data signal is its four quadrants' sum, each quadrant through its own
    #: load and amplifier. Each adds its own thermal and amplifier noise to the sum (the
    #: photocurrent's shot noise is the whole detector's, once): :func:`noise_variances_a2`
    #: counts those terms this many times, each at the load and capacitance given (fresh18,
    #: 25 Dec 2026; before, a quadrant receiver's data link counted one amplifier's).
    amplifiers: int = 1

    def __post_init__(self) -> None:
        for name in ("responsivity_a_w", "active_area_m2", "bandwidth_hz", "load_ohm",
                     "transimpedance_v_a", "temperature_k", "concentrator_gain"):
            check_positive(name, getattr(self, name))
        if not (self.apd_gain >= 1.0 and self.excess_noise_factor >= 1.0):
            raise ValueError(f"apd_gain and excess_noise_factor must be >= 1, got "
                             f"{self.apd_gain!r}, {self.excess_noise_factor!r}")
        check_non_negative("dark_current_a", self.dark_current_a)
        check_non_negative("ambient_w_m2", self.ambient_w_m2)
        check_non_negative("amplifier_noise_v_rthz", self.amplifier_noise_v_rthz)
        check_non_negative("capacitance_f", self.capacitance_f)
        check_non_negative("amplifier_current_noise_a_rthz",
                           self.amplifier_current_noise_a_rthz)
        if not (isinstance(self.amplifiers, int) and self.amplifiers >= 1):
            raise ValueError(f"amplifiers must be an int >= 1, got {self.amplifiers!r}")
        if not 0.0 < self.filter_transmission <= 1.0:
            raise ValueError(
                f"filter_transmission must be in (0, 1], got {self.filter_transmission!r}")
        if not 0.0 < self.fov_half_angle_deg <= 90.0:
            raise ValueError(
                f"fov_half_angle_deg must be in (0, 90], got {self.fov_half_angle_deg!r}")

    @property
    def optical_gain(self) -> float:
        """T_F * g: what the filter and concentrator do to any power arriving inside the FOV."""
        return self.filter_transmission * self.concentrator_gain

    @property
    def background_power_w(self) -> float:
        """P_bg = E_bg A T_F g: ambient optical power on the photodiode (W)."""
        return self.ambient_w_m2 * self.active_area_m2 * self.optical_gain

    def noise_terms_a2(self, power_w: Any, bandwidth_hz: Any = None, load_ohm: Any = None,
                       background_w: Any = None) -> tuple[Any, Any, Any, Any]:
        """:func:`noise_terms_a2` of this detector at optical power ``power_w`` (its own
        bandwidth, load and background unless given)."""
        return noise_terms_a2(
            self.responsivity_a_w, power_w,
            self.background_power_w if background_w is None else background_w,
            self.dark_current_a, self.temperature_k,
            self.load_ohm if load_ohm is None else load_ohm,
            self.bandwidth_hz if bandwidth_hz is None else bandwidth_hz,
            self.apd_gain, self.excess_noise_factor)

    @property
    def amps_per_watt(self) -> float:
        """M R: the signal current per watt on the detector (A/W)."""
        return self.apd_gain * self.responsivity_a_w

    def amplifier_terms_a2(self, bandwidth_hz: Any = None) -> tuple[Any, Any]:
        """:func:`amplifier_noise_a2` of this detector's amplifier (its own bandwidth unless
        given)."""
        return amplifier_noise_a2(self.amplifier_noise_v_rthz, self.capacitance_f,
                                  self.load_ohm,
                                  self.bandwidth_hz if bandwidth_hz is None else bandwidth_hz)


    def amplifier_current_a2(self, bandwidth_hz: Any = None) -> Any:
        """The amplifier's input current noise over 0 ... B (A^2): i_n^2 B, white (its own
        bandwidth unless given)."""
        i_n = self.amplifier_current_noise_a_rthz
        return i_n * i_n * (self.bandwidth_hz if bandwidth_hz is None else bandwidth_hz)


def received_power_w(tx: Transmitter, pd: Photodetector, distance_m: Any, cos_theta: Any,
                     cos_phi: Any, attenuation_per_m: float) -> Any:
    """Optical power on the photodiode (W), LED on; the line-of-sight equation of the module doc.

    Vectorised over numpy arrays. Zero where cos_theta <= 0 (behind the LED), cos_phi <= 0
    or phi beyond ``pd.fov_half_angle_deg``.
    """
    d = np.asarray(distance_m, dtype=float)
    if np.any(d <= 0.0):
        raise ValueError("distance_m must be > 0")
    check_non_negative("attenuation_per_m", attenuation_per_m)
    ct = np.asarray(cos_theta, dtype=float)
    cp = np.asarray(cos_phi, dtype=float)
    beam = tx.beam
    cos_fov = math.cos(math.radians(pd.fov_half_angle_deg))
    inside = (ct > 0.0) & (cp > 0.0) & (cp >= cos_fov)
    power = (beam.on_axis_intensity_w_sr * np.clip(ct, 0.0, None) ** beam.order
             * pd.active_area_m2 * pd.optical_gain * cp * np.exp(-attenuation_per_m * d) / d**2)
    return scalar_or_array(np.where(inside, power, 0.0))


def noise_terms_a2(responsivity_a_w: Any, power_w: Any, background_w: Any,
                   dark_current_a: Any, temperature_k: Any, load_ohm: Any, bandwidth_hz: Any,
                   gain: float = 1.0, excess_noise: float = 1.0) -> tuple[Any, Any, Any, Any]:
    """The photocurrent's noise variances (A^2) over a one-sided bandwidth B: (signal shot
    2 q M^2 F R P B, background shot 2 q M^2 F R P_bg B, dark shot 2 q M^2 F I_d B, thermal
    4 k T B / R_L), for a PIN photodiode (gain M = F = 1) or an APD. Floats or numpy arrays
    alike; the module docstring has the sources."""
    q, b, r = ELEMENTARY_CHARGE_C, bandwidth_hz, responsivity_a_w
    m2f = gain * gain * excess_noise
    return (2.0 * q * m2f * r * power_w * b, 2.0 * q * m2f * r * background_w * b,
            2.0 * q * m2f * dark_current_a * b,
            4.0 * BOLTZMANN_J_K * temperature_k * b / load_ohm)


def amplifier_noise_a2(voltage_noise_v_rthz: Any, capacitance_f: Any, load_ohm: Any,
                       bandwidth_hz: Any) -> tuple[Any, Any]:
    """The amplifier's voltage noise e_n referred to the TIA's input current over 0 ... B
    (A^2; module docstring): (e_n^2 B / R_L^2, white, and (2 pi C_t e_n)^2 B^3 / 3, the e_n C
    term). The integral of e_n^2 (1 / R_L^2 + (2 pi f C_t)^2) df from 0 to B."""
    en2, b = voltage_noise_v_rthz * voltage_noise_v_rthz, bandwidth_hz
    w = 2.0 * math.pi * capacitance_f
    return en2 * b / (load_ohm * load_ohm), w * w * en2 * b * b * b / 3.0


def noise_variances_a2(pd: Photodetector, received_power_w: Any) -> dict[str, Any]:
    """Photocurrent noise variances (A^2) over ``pd.bandwidth_hz`` at the on level.

    Keys: signal_shot (2 q R P_r B), background_shot (2 q R P_bg B), dark_shot (2 q I_d B),
    thermal (4 k T B / R_L), amplifier_white (e_n^2 B / R_L^2), amplifier_en_c
    ((2 pi C_t e_n)^2 B^3 / 3; both 0 without an e_n; C_t with the amplifier's input
    capacitance), amplifier_i_n (i_n^2 B; 0 without an i_n), total (their sum). The thermal
    and the three amplifier terms are counted ``pd.amplifiers`` times (a quadrant
    receiver's four amplifiers summed into its data signal).
    """
    p = np.asarray(received_power_w, dtype=float)
    if np.any(p < 0.0):
        raise ValueError("received_power_w must be >= 0")
    values = pd.noise_terms_a2(p) + pd.amplifier_terms_a2()
    values = values + (pd.amplifier_current_a2() + 0.0 * p,)
    if pd.amplifiers != 1:  # each summed amplifier's own thermal and amplifier noise
        n = pd.amplifiers
        values = values[:3] + tuple(n * v for v in values[3:])
    terms = dict(zip(("signal_shot", "background_shot", "dark_shot", "thermal",
                      "amplifier_white", "amplifier_en_c", "amplifier_i_n"), values,
                     strict=True))
    terms["total"] = sum(terms.values())
    return {name: scalar_or_array(value) for name, value in terms.items()}


def voltage_v(pd: Photodetector, received_power_w: Any) -> Any:
    """V_d = M R P_r * transimpedance (V): the signal part of what ``channel.py`` calls V_d.

    The TIA's DC offset from the background photocurrent is excluded (taken as removed by AC
    coupling or offset subtraction); only its noise is kept.
    """
    return scalar_or_array(pd.amps_per_watt * np.asarray(received_power_w, dtype=float)
                           * pd.transimpedance_v_a)


def voltage_noise_variance_v2(pd: Photodetector, received_power_w: Any) -> Any:
    """Variance of V_d (V^2): total current variance * transimpedance^2, comparable to R_sys."""
    variance_a2 = noise_variances_a2(pd, received_power_w)["total"]
    return scalar_or_array(variance_a2 * pd.transimpedance_v_a**2)


def snr(pd: Photodetector, received_power_w: Any) -> Any:
    """Peak-signal electrical SNR (M R P_r)^2 / sigma^2, linear, at ``pd.bandwidth_hz``."""
    current = pd.amps_per_watt * np.asarray(received_power_w, dtype=float)
    return scalar_or_array(current**2 / noise_variances_a2(pd, received_power_w)["total"])


def snr_db(pd: Photodetector, received_power_w: Any) -> Any:
    """``snr`` in dB (10 log10); -inf for zero received power."""
    with np.errstate(divide="ignore"):
        return scalar_or_array(10.0 * np.log10(snr(pd, received_power_w)))


def ber_ook(snr_linear: Any) -> Any:
    """OOK bit error ratio Q(sqrt(SNR)/2) = 0.5 erfc(sqrt(SNR/8)).

    SNR is the peak-signal electrical SNR of ``snr``: (on-level current)^2 / noise variance,
    the off level at 0, threshold halfway. BER = 0.5 at SNR = 0. Vectorised.
    """
    s = np.asarray(snr_linear, dtype=float)
    if np.any(s < 0.0) or np.any(np.isnan(s)):
        raise ValueError("snr_linear must be >= 0")
    return scalar_or_array(0.5 * scipy_special().erfc(np.sqrt(s / 8.0)))


def required_snr(target_ber: float) -> float:
    """Peak-signal SNR at which ``ber_ook`` equals target_ber: (2 Q^-1(BER))^2."""
    if not 0.0 < target_ber < 0.5:
        raise ValueError(f"target_ber must be in (0, 0.5), got {target_ber!r}")
    # Q^-1(p) = -Phi^-1(p): the standard library's (Wichura's AS241, within 7e-16 of
    # scipy.special.ndtri over 1e-15 ... 0.49), so that building a link needs no scipy.
    return (2.0 * -_STANDARD_NORMAL.inv_cdf(target_ber)) ** 2


def achievable_rate_bps(pd: Photodetector, snr_linear: Any) -> Any:
    """Shannon's B log2(1 + SNR) (bit/s), a reference upper bound only.

    It is the capacity of a real AWGN channel under an average electrical-power constraint; an
    intensity-modulated LED link (non-negative, peak-limited input) has a lower capacity.
    """
    s = np.asarray(snr_linear, dtype=float)
    if np.any(s < 0.0):
        raise ValueError("snr_linear must be >= 0")
    return scalar_or_array(pd.bandwidth_hz * np.log2(1.0 + s))


def ook_rate_bps(bandwidth_hz: float, target_ber: float, snr_linear: Any) -> Any:
    """Largest NRZ-OOK bit rate R_b <= bandwidth_hz whose BER is <= target_ber (bit/s).

    Model: bit rate = post-detection noise bandwidth (R_b = B for NRZ). snr_linear is measured
    at bandwidth_hz; narrowing the receiver filter to R_b scales every (white) noise variance by
    R_b / bandwidth_hz and keeps the signal, so SNR(R_b) = snr * bandwidth_hz / R_b and

        R_b = min(bandwidth_hz, bandwidth_hz * snr / required_snr(target_ber)).

    Assumes the LED and photodiode are fast enough at every R_b <= bandwidth_hz, and every
    noise term white: with an amplifier's e_n C term (``amplifier_noise_a2``, not white) the
    simulator's rate is ``link.Link.achievable_rate_bps``'s cubic root instead.
    """
    check_positive("bandwidth_hz", bandwidth_hz)
    s = np.asarray(snr_linear, dtype=float)
    if np.any(s < 0.0):
        raise ValueError("snr_linear must be >= 0")
    return scalar_or_array(np.minimum(bandwidth_hz, bandwidth_hz * s / required_snr(target_ber)))


def equivalent_gain_v_m2(tx: Transmitter, pd: Photodetector) -> float:
    """C_p of eq. 4 for this hardware (V m^2): V_d = C_p cos^m(theta) e^{-cd} cos(phi) / d^2.

    C_p = M R * transimpedance * P_t (m+1)/(2 pi) * A * T_F * g (inside the FOV). Compare
    with the scenarios' ``channel.gain_v_m2``.
    """
    return (pd.amps_per_watt * pd.transimpedance_v_a * tx.beam.on_axis_intensity_w_sr
            * pd.active_area_m2 * pd.optical_gain)


def distance_for_ber_m(tx: Transmitter, pd: Photodetector, attenuation_per_m: float,
                       target_ber: float = 1e-3, bracket_m: tuple[float, float] = (1e-2, 1e3)
                       ) -> float:
    """On-axis distance (m) at which ``ber_ook`` reaches target_ber, by ``scipy.optimize.brentq``.

    Solves snr(d) = required_snr(target_ber) (the SNR falls monotonically with d on axis).
    Raises ValueError when the target is not crossed inside bracket_m.
    """
    goal = required_snr(target_ber)

    def excess(d: float) -> float:
        return snr(pd, received_power_w(tx, pd, d, 1.0, 1.0, attenuation_per_m)) - goal

    lo, hi = bracket_m
    if not excess(lo) > 0.0 > excess(hi):
        raise ValueError(f"BER {target_ber} is not crossed between {lo} m and {hi} m")
    from scipy import optimize

    return float(optimize.brentq(excess, lo, hi, xtol=1e-9, rtol=1e-12))
