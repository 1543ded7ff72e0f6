"""The physical link: beam, receiver optics, filter, concentrator and detector, and the
optical power on the detector.

Optical power on the detector (W), for a line of sight of length d at emission angle theta and
off-axis angle psi at the receiver:

    P = I(0) pattern_a(theta, d) e^{-c d} / d^2 * A * T_F * g * rho(psi) * clear * h

with I(0) and the effective pattern of an aperture of radius a from ``beams.py`` (the exact
disc integral of a Gaussian beam), A the detector's collecting area and rho(psi) from
``receivers.py``, T_F the band-pass filter's transmittance (``[receiver.filter]``), g the gain
of a concentrator in front of a bare photodiode (``[receiver.concentrator]``, in water: 1
without one; its entrance, g A, is the aperture the beam is integrated over), ``clear`` the
unblocked fraction of the aperture and h the turbulent fading factor. The transmitter's
wavelength sets the water's attenuation c (``seawater.py``), the detector's responsivity
(``detectors.py``) and the sunlight (``background.py``).

The data link (``channel.bit_rate_bps``) has the detector's noise at the bit rate
(:attr:`Link.data_detector`; ``photodetector.py``): its SNR, OOK BER and outage against
``channel.target_ber`` come from P (:meth:`Link.judge`). With transmitter pointing jitter
the BER is averaged over the jitter and the fraction of time it meets the target is
reported beside it (``jitter.py``). The step's rate is the fastest OOK rate meeting the target
(white noise scales with the rate: bit rate * SNR / SNR_required without jitter), whatever the
bit rate, up to :attr:`Link.max_bit_rate_bps`: twice the receiver's bandwidth B, or
``channel.max_bit_rate_bps`` (the transmitter's driver, say) where that is less; 2 B is the
Nyquist rate of a channel of bandwidth B (H. Nyquist,
"Certain topics in telegraph transmission theory", Trans. AIEE 47, 1928: at most 2 B
independent pulses a second without intersymbol interference); a bit rate above that cap is
never up, whatever its SNR (the verdict's BER is then the noise's alone, the intersymbol
interference left out). B is
``channel.receiver_bandwidth_hz`` when given, else the detector's RC pole 1 / (2 pi R C),
R the load (``load_ohm``) and C the part's junction capacitance (``detectors.PARTS``). The
pointing sample is the signal chain's (``chains.py``), built on the same detector.

The data receiver's amplifier (``[receiver.detector]`` ``amplifier_swing_v``,
``amplifier_noise_nv_rthz``; docs/photodetector.md): its output, the whole photocurrent
M (R P + R P_bg + I_d) times the load (a DC-coupled transimpedance amplifier: the
background's DC level is on it too; a quadrant receiver's, one quadrant's amplifier at the
aligned spot's largest share, a quarter when centred: an off-centre spot that puts more on
one quadrant saturates it sooner: :meth:`Link.quadrant_saturates` at the step's spot, since
25 Dec 2026), saturates at the swing, so the data link is down
(``link_state`` 4, saturated) at powers from :attr:`Link.saturation_power_w` up, whatever the
SNR. Its voltage noise e_n adds e_n^2 B / R^2 (white) and (2 pi C e_n)^2 B^3 / 3 (the e_n C
term, ``photodetector.amplifier_noise_a2``) at the bit rate B. The latter is not white: the
fastest rate R meeting the target solves S (W R / B + K (R / B)^3) = I^2, W the white noise
and K the e_n C term at the bit rate B, I the signal current, S the SNR needed: with r = R / B,
r^3 + p r - q = 0, p = W / K, q = I^2 / (S K), whose one real root is
r = 2 a sinh(asinh(q / (2 a^3)) / 3), a = sqrt(p / 3) (the trigonometric form of Cardano's
root for p > 0; r -> q / p, the white rate, as K -> 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

from uwoc_mj.config import kind_param, param
from uwoc_mj.optics import jitter
from uwoc_mj.optics.beams import Beam
from uwoc_mj.optics.chains import CHAINS
from uwoc_mj.optics.detectors import Detector, FilterConfig
from uwoc_mj.optics.gaussian import fraction_on_disc
from uwoc_mj.optics.photodetector import Photodetector, required_snr
from uwoc_mj.optics.receivers import ReceiverOptics


class Verdict(NamedTuple):
    """One step's data link at the bit rate (:meth:`Link.judge`)."""

    snr: float  # peak-signal SNR at the mean power (linear)
    ber: float  # OOK BER, averaged over the pointing jitter
    met_fraction: float  # of the time the BER meets the target (0 or 1 without jitter)
    meets: bool  # the (average) BER meets the target
    rate_bps: float  # the fastest rate whose (average) BER meets it, up to the cap


#: A NamedTuple from the tuple of its fields in order (no Python frame for its __new__).
_new = tuple.__new__

#: The verdict without light.
DARK = Verdict(0.0, 0.5, 0.0, False, 0.0)


def bandwidth_of(detector: Detector, given_hz: float | None) -> float:
    """The receiver's bandwidth (Hz): ``given_hz``, else 1 / (2 pi R C) (module docstring)."""
    if given_hz is not None:
        return float(given_hz)
    return 1.0 / (2.0 * math.pi * detector.config.load_ohm * detector.input_capacitance_f)


class Link:
    """The hardware of one link: beam, optics, filter, concentrator and the data detector.

    ``ambient_w_m2`` is the in-band sunlight the receiver's field of view collects per unit
    aperture (``background.py``); ``water_index`` the water's refractive index at the
    wavelength (a concentrator's gain in water)."""

    def __init__(self, beam: Beam, optics: ReceiverOptics, detector: Detector, *,
                 wavelength_nm: float, filter: FilterConfig, water_index: float,  # noqa: A002
                 ambient_w_m2: float, bit_rate_bps: float, target_ber: float,
                 max_bit_rate_bps: float | None = None,
                 receiver_bandwidth_hz: float | None = None) -> None:
        self.beam, self.optics, self.detector = beam, optics, detector
        self.wavelength_nm = wavelength_nm
        gain = optics.concentrator_gain(water_index)
        half_fov_deg = min(90.0, math.degrees(optics.half_fov_rad))
        load = detector.config.load_ohm
        self.data_detector = Photodetector(
            responsivity_a_w=detector.responsivity_a_w(wavelength_nm),
            active_area_m2=optics.aperture_area_m2, bandwidth_hz=bit_rate_bps,
            load_ohm=load, transimpedance_v_a=load,
            temperature_k=detector.config.temperature_k,
            dark_current_a=detector.primary_dark_current_a, ambient_w_m2=ambient_w_m2,
            filter_transmission=filter.transmittance, concentrator_gain=gain,
            fov_half_angle_deg=half_fov_deg, apd_gain=detector.gain,
            excess_noise_factor=detector.excess_noise_factor,
            amplifier_noise_v_rthz=detector.amplifier_noise_v_rthz,
            capacitance_f=detector.input_capacitance_f,
            amplifier_current_noise_a_rthz=detector.amplifier_current_noise_a_rthz,
            amplifiers=4 if optics.has_quadrants else 1)
        self.target_ber = target_ber
        #: The receiver's bandwidth (Hz) and the fastest rate the link runs (module docstring).
        self.receiver_bandwidth_hz = bandwidth_of(detector, receiver_bandwidth_hz)
        #: A given cap (the transmitter's driver, say) does not make the receiver faster:
        #: the lesser of it and the receiver's Nyquist rate.
        self.max_bit_rate_bps = min(2.0 * self.receiver_bandwidth_hz,
                                    float("inf") if max_bit_rate_bps is None
                                    else float(max_bit_rate_bps))
        #: Radius of the entrance the beam is integrated over: the aperture, or a
        #: concentrator's entrance (g times the detector's area).
        self.collecting_radius_m = math.sqrt(optics.aperture_area_m2 * gain / math.pi)
        #: P (W) per unit of pattern_a(theta) e^{-cd} / d^2 rho(psi) clear h.
        self.watts_per_unit = (beam.on_axis_intensity_w_sr * optics.aperture_area_m2
                               * self.data_detector.optical_gain)
        pd = self.data_detector
        self._amps_per_watt = pd.amps_per_watt
        self._var0 = sum(pd.noise_terms_a2(0.0))  # A^2 at the bit rate without signal
        amplifier_white, en_c = pd.amplifier_terms_a2()
        if amplifier_white or en_c:  # e_n's terms (module docstring); none: _var0 as it was
            self._var0 = self._var0 + amplifier_white + en_c
        current_noise = pd.amplifier_current_a2()
        if current_noise:  # i_n's white term; none: _var0 as it was
            self._var0 = self._var0 + current_noise
        if pd.amplifiers != 1:  # a quadrant receiver: each summed amplifier's own noise
            extra = pd.amplifiers - 1
            self._var0 = self._var0 + extra * (pd.noise_terms_a2(0.0)[3] + amplifier_white
                                               + en_c + current_noise)
            en_c = pd.amplifiers * en_c
        #: The e_n C term at the bit rate (A^2; 0 without an e_n): the noise not white.
        self._en_c_a2 = en_c
        self._var_per_watt = pd.noise_terms_a2(1.0)[0]  # the signal's shot noise per watt
        #: The amplifier's output swing (V) and the on-state power on the detector (W) from
        #: which its output M (R P + R P_bg + I_d) R_L reaches it (module docstring; 0 when
        #: the background alone does, inf without a rail).
        #: A quadrant receiver's data signal is its four quadrants' sum, each through its
        #: own amplifier: the rail is one quadrant's, at the aligned spot's largest share
        #: (a quarter when centred) and a quarter of the background and dark current each.
        self.amplifier_swing_v = detector.amplifier_swing_v
        share, spread = 1.0, 1.0
        if optics.has_quadrants:
            shares = optics.respond(0.0, 0.0, 1.0).quadrants
            share, spread = max(shares) / sum(shares), 1.0 / len(shares)
        #: The largest amplifier's share of the signal and of the background and dark
        #: current (1 and 1 but for a quadrant receiver).
        self.rail_share, self.rail_spread = share, spread
        rail_a = self.amplifier_swing_v / load
        standing_a = spread * (pd.amps_per_watt * pd.background_power_w
                               + detector.gain * pd.dark_current_a)
        self.saturation_power_w = (math.inf if math.isinf(rail_a) else
                                   max(0.0, (rail_a - standing_a) / (pd.amps_per_watt * share)))
        self.bit_rate_bps = bit_rate_bps
        #: Whether the bit rate is one the receiver's bandwidth carries (module docstring).
        self.rate_fits = bit_rate_bps <= self.max_bit_rate_bps
        self.required_snr = required_snr(target_ber)
        #: Per-axis RMS pointing jitter of the beam (rad; 0: none, the mean is the power).
        self.jitter_rad = float(getattr(beam, "pointing_jitter_rad", 0.0))

    def data_snr(self, power_w: float) -> float:
        """The data link's peak-signal SNR at the bit rate (linear) with ``power_w`` on the
        detector: the one noise formula's, ``photodetector.snr``."""
        current = self._amps_per_watt * power_w
        return current * current / (self._var0 + self._var_per_watt * power_w)

    def sensitivity_w(self) -> float:
        """The on-state power (W) on the detector at which :meth:`data_snr` meets the SNR the
        target BER needs: (R P)^2 = S (var0 + v P) solved for P > 0, R the amps per watt, S
        the required SNR, var0 the noise without signal and v the signal's shot noise per
        watt (A^2 at the bit rate), P = (S v + sqrt(S^2 v^2 + 4 R^2 S var0)) / (2 R^2)."""
        r2, s = self._amps_per_watt ** 2, self.required_snr
        v = self._var_per_watt
        return (s * v + math.sqrt(s * s * v * v + 4.0 * r2 * s * self._var0)) / (2.0 * r2)

    def aligned_margin_db(self, distance_m: float, attenuation_per_m: float) -> float:
        """The optical margin (dB) to the target BER with both ends aligned at ``distance_m``
        in water of attenuation ``attenuation_per_m`` (1/m), unfaded and unblocked: 10 log10
        of the power on the detector, :attr:`watts_per_unit` pattern_a(0) e^{-cd} / d^2
        rho(0), over :meth:`sensitivity_w` (the design check's "margin to the target BER",
        ``design/check.py``), summed in dB so that it stays finite where e^{-cd} underflows."""
        d = distance_m
        unit = (self.watts_per_unit * self.beam.effective_pattern(1.0, d, self.collecting_radius_m)
                * self.optics.aligned_fraction() / (d * d * self.sensitivity_w()))
        if unit <= 0.0:
            return -math.inf
        return 10.0 * (math.log10(unit) - attenuation_per_m * d / math.log(10.0))

    def saturates(self, power_w: float) -> bool:
        """Whether ``power_w`` on the detector puts the data receiver's amplifier at its rail
        (:attr:`saturation_power_w`, module docstring)."""
        return power_w >= self.saturation_power_w

    def quadrant_saturates(self, power_w: float, quadrants) -> bool:
        """Whether ``power_w`` on a quadrant receiver's detector, split over its quadrants as
        the spot's shares ``quadrants`` (``receivers.Response.quadrants``, the step's), puts
        the largest quadrant's amplifier at its rail: R s P + (R P_bg + I_d) / 4 at the rail,
        s = max / sum of the shares, i.e. P s at least :attr:`saturation_power_w` times the
        aligned spot's :attr:`rail_share` (a quarter). An off-centre spot reaches it sooner:
        a spot wholly on one half (s = 1/2) at half the aligned rail's power, one wholly on
        one quadrant at a quarter. False for a detector without quadrants or no light on it
        (:meth:`saturates` judges those)."""
        total = quadrants[0] + quadrants[1] + quadrants[2] + quadrants[3]
        if not total > 0.0:
            return False
        share = max(quadrants[0], quadrants[1], quadrants[2], quadrants[3]) / total
        return power_w * share >= self.saturation_power_w * self.rail_share

    def achievable_rate_bps(self, snr: float) -> float:
        """The highest OOK rate meeting the target BER at ``snr`` (measured at the bit rate),
        capped at ``max_bit_rate_bps``: white noise scales with the rate, so R = bit rate *
        SNR / SNR_required (``photodetector.ook_rate_bps`` without its own cap); with an e_n C
        term the cubic's root (module docstring), the power recovered from the SNR: (M R P)^2
        = SNR (var0 + v P)."""
        if self._en_c_a2 == 0.0:
            return min(self.max_bit_rate_bps, self.bit_rate_bps * snr / self.required_snr)
        r2, v = self._amps_per_watt ** 2, self._var_per_watt
        power = (snr * v + math.sqrt(snr * snr * v * v + 4.0 * r2 * snr * self._var0)) / (2.0 * r2)
        current = self._amps_per_watt * power
        return min(self.max_bit_rate_bps, self._en_c_rate(
            current * current, self._var0 + self._var_per_watt * power))

    def _en_c_rate(self, current2: float, noise: float) -> float:
        """The fastest rate (b/s, uncapped) meeting the target with signal current^2
        ``current2`` and noise ``noise`` (A^2, the e_n C term included) at the bit rate: the
        cubic's root (module docstring)."""
        k = self._en_c_a2
        a = math.sqrt((noise - k) / k / 3.0)
        q = current2 / (self.required_snr * k)
        return self.bit_rate_bps * (2.0 * a * math.sinh(math.asinh(q / (2.0 * a * a * a)) / 3.0))

    def judge(self, power_w: float, distance_m: float, theta_rad: float) -> Verdict:
        """The data link with mean power ``power_w`` on the detector, the receiver at
        ``distance_m`` and emission angle ``theta_rad`` (module docstring; ``jitter.py``)."""
        # data_snr and achievable_rate_bps written out (the same operations): every period.
        current = self._amps_per_watt * power_w
        noise = self._var0 + self._var_per_watt * power_w
        snr = current * current / noise
        if self.jitter_rad == 0.0:
            required = self.required_snr
            meets = snr >= required and self.rate_fits
            rate, cap = self.bit_rate_bps * snr / required, self.max_bit_rate_bps
            if self._en_c_a2 != 0.0:  # not white: the cubic's root (module docstring)
                rate = self._en_c_rate(current * current, noise)
            return _new(Verdict, (snr, 0.5 * math.erfc(math.sqrt(snr * 0.125)), float(meets),
                                  meets, rate if rate < cap else cap))  # min(cap, rate)
        return self._judge_jitter(power_w, snr, distance_m, math.cos(theta_rad))

    def _judge_jitter(self, power_w: float, snr: float, distance_m: float,
                      cos_theta: float) -> Verdict:
        if power_w <= 0.0 or cos_theta <= 0.0:
            return Verdict(snr, 0.5, 0.0, False, 0.0)
        beam, a = self.beam, self.collecting_radius_m
        s = distance_m * math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
        w = beam.core_radius_m(distance_m, cos_theta)
        sigma = distance_m * self.jitter_rad
        mean = fraction_on_disc(s, a, beam.beam_radius_m(distance_m, cos_theta))
        if mean <= 0.0:
            return Verdict(snr, 0.5, 0.0, False, 0.0)
        power = (power_w / mean) * jitter.fractions(s, a, w, sigma)
        current = self._amps_per_watt * power
        snrs = current * current / (self._var0 + self._var_per_watt * power)
        ber = jitter.average(jitter.ber_ook(snrs))
        # The power at which the SNR is the required one: R^2 P^2 = q (var0 + k P).
        q, k, r2 = self.required_snr, self._var_per_watt, self._amps_per_watt ** 2
        needed_w = (q * k + math.sqrt(q * q * k * k + 4.0 * r2 * q * self._var0)) / (2.0 * r2)
        met = jitter.met_fraction(s, a, w, sigma, needed_w * mean / power_w)
        # The e_n C term's share of each node's noise at the bit rate (None: all white).
        share = (None if self._en_c_a2 == 0.0 else
                 self._en_c_a2 / (self._var0 + self._var_per_watt * power))
        rate = jitter.fastest_rate_bps(snrs, self.bit_rate_bps, self.target_ber,
                                       self.max_bit_rate_bps, share)
        if not self.rate_fits:
            return Verdict(snr, ber, 0.0, False, rate)
        return Verdict(snr, ber, met, ber <= self.target_ber, rate)


@dataclass(frozen=True)
class ChannelConfig:
    """The ``[channel]`` table: the signal chain (``model``, ``chains.py``), turbulence, the
    aperture's rays (``channel.py``), the sunlight and the data link's settings."""

    model: Any = kind_param(CHAINS, "paper")
    scintillation_index: float = param(0.0, lo=0.0, hi=10.0,
                                       doc="turbulence: sigma_I^2 of log-normal fading (0: none)")
    coherence_time_s: float = param(0.5, lo=1e-4, hi=1e4,
                                    doc="turbulence: correlation time of the fading")
    ambient_w_m2: float | None = param(
        None, lo=0.0, hi=1e4, unset="the sun at the receiver's depth",
        doc="in-band ambient irradiance from a 30 deg half-angle cone (0: night); default: "
        "clear-noon sunlight at the wavelength, through the filter's band, down to the "
        "receiver's depth (docs/photodetector.md)")
    background_power_w: float | None = param(
        None, lo=0.0, hi=1.0, unset="from ambient_w_m2 or the sun",
        doc="background optical power on the detector, after the filter and any "
        "concentrator, as link budgets quote it (W): replaces ambient_w_m2 and sunlight")
    sunlight: float = param(1.0, lo=0.0, hi=1.0,
                            doc="fraction of clear-noon sunlight (0: night), when "
                            "ambient_w_m2 is not given")
    bit_rate_bps: float = param(1e5, lo=1.0, hi=1e10,
                                doc="OOK bit rate of the data link: its BER and outage (the "
                                "default LED into a bare photodiode at 5 m meets the target "
                                "BER at 100 kb/s at night or from about 10 m down in "
                                "daylight, docs/photodetector.md)")
    max_bit_rate_bps: float | None = param(
        None, lo=1.0, hi=1e11, unset="twice the receiver's bandwidth",
        doc="the fastest OOK rate the link can run (e.g. the transmitter's driver): caps the "
        "achievable rate, with the Nyquist rate 2 B of the receiver's bandwidth B, the lesser "
        "of the two (a faster driver does not make the receiver faster); default: 2 B "
        "(docs/photodetector.md)")
    receiver_bandwidth_hz: float | None = param(
        None, lo=1.0, hi=1e12, unset="1 / (2 pi R C) of the load and the detector",
        doc="the data receiver's bandwidth; default: the detector's RC pole, its load_ohm "
        "and the part's junction capacitance (S1223-01: 20 pF, 796 kHz at 10 kOhm)")
    target_ber: float = param(1e-3, lo=1e-15, hi=0.4, doc="BER the data link must meet")
    aperture_radius_m: float = param(0.0, lo=0.0, hi=0.5,
                                     doc="0: one ray; else 7 rays over the aperture, the clear "
                                     "fraction scales the signal (partial blockage by bubbles)")
