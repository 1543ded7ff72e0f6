"""The physical link behind a scenario: beam, receiver optics, detector, and the pointing ADC.

Optical power on the detector (W), for a line of sight of length d at emission angle theta and
off-axis angle psi at the receiver:

    P = I(0) pattern(theta) e^{-c d} / d^2 * A * T_F * g * rho(psi) * clear * h

with I(0), pattern from ``beams.py``, A the collecting area and rho(psi) from ``receivers.py``,
T_F the band-pass filter's transmission, g the concentrator gain of a bare photodiode
(``photodetector.concentrator_gain``; 1 for a lens, which is the concentrator), ``clear`` the
unblocked fraction of the aperture and h the turbulent fading factor.

Two uses:
- the data link (``channel.bit_rate_bps``): SNR, OOK BER and the outage against
  ``channel.target_ber`` from P, with the photodetector model's noise at the bit rate
  (:attr:`Link.data_detector`; ``photodetector.py``);
- the pointing measurement when ``channel.model = "physical"`` (:class:`PointingChain`): the
  photocurrent R P through a transimpedance Z, averaged over the control period (noise
  bandwidth 1 / (2 T) of an integrate-and-dump over T), with the same four noise terms at that
  bandwidth, then an ADC of ``adc_bits`` over +-``adc_full_scale_v``. The LED is taken as
  modulated and demodulated (or the dark level subtracted), so the background's DC level is
  removed and only its shot noise remains.

Background for a lens receiver: ``channel.ambient_w_m2`` is the in-band irradiance from a cone
of half-angle 30 deg (the default bare receiver's field of view, ``photodetector.py``). A
radiance-limited background scales with the field of view as sin^2, so a lens with half field
of view Psi collects ambient * sin^2(Psi) / sin^2(30 deg) per unit area. A bare photodiode with
an ideal concentrator collects ambient * g per unit area, as before.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from uwoc_mj.optics.beams import DEFAULT_DIVERGENCE_DEG, Beam
from uwoc_mj.optics.photodetector import (
    BOLTZMANN_J_K,
    CONCENTRATOR_INDEX,
    ELEMENTARY_CHARGE_C,
    RECEIVER_FOV_HALF_ANGLE_DEG,
    Photodetector,
    concentrator_gain,
)
from uwoc_mj.optics.receivers import ReceiverOptics

if TYPE_CHECKING:
    from uwoc_mj.scenario import Scenario


def receiver_optics(scenario: Scenario) -> ReceiverOptics:
    """The scenario's receiver optics (its ``receiver`` table, kind defaults filled in)."""
    rx = scenario.receiver
    if rx.optics == "bare":
        return ReceiverOptics("bare", rx.aperture_m, fov_deg=rx.fov_deg)
    value = rx.lens()
    return ReceiverOptics(rx.optics, value["aperture_diameter_m"],
                          focal_length_m=value["focal_length_m"],
                          detector_diameter_m=value["detector_diameter_m"],
                          spot_diameter_m=value["spot_diameter_m"])


def beam(scenario: Scenario) -> Beam:
    tx = scenario.transmitter
    return Beam(tx.beam, tx.optical_power_w, tx.half_power_angle_deg,
                tx.divergence_deg if tx.divergence_deg is not None else DEFAULT_DIVERGENCE_DEG)


class PointingChain:
    """Detector power -> photocurrent -> voltage, noise at the control sample's bandwidth, ADC.

    ``channels`` detectors share the collected background equally (4 for a quadrant detector),
    each with its own dark current and transimpedance amplifier.
    """

    def __init__(self, detector: Photodetector, transimpedance_v_a: float, period_s: float,
                 adc_bits: int, adc_full_scale_v: float, channels: int = 1) -> None:
        self.volts_per_watt = detector.responsivity_a_w * transimpedance_v_a
        self.bandwidth_hz = 1.0 / (2.0 * period_s)
        q, b = ELEMENTARY_CHARGE_C, self.bandwidth_hz
        r = detector.responsivity_a_w
        background = detector.background_power_w / channels
        #: Current variance (A^2) = constant + slope * P (signal shot noise).
        self._i_var_const = (2.0 * q * r * background * b + 2.0 * q * detector.dark_current_a * b
                             + 4.0 * BOLTZMANN_J_K * detector.temperature_k * b
                             / transimpedance_v_a)
        self._i_var_slope = 2.0 * q * r * b
        self._z2 = transimpedance_v_a * transimpedance_v_a
        self.lsb_v = 2.0 * adc_full_scale_v / 2**adc_bits
        self.full_scale_v = adc_full_scale_v

    def noise_std_v(self, power_w: float) -> float:
        """Standard deviation of one channel's voltage (V) at optical power ``power_w``."""
        return math.sqrt(self.noise_variance_v2(power_w))

    def noise_variance_v2(self, power_w: float) -> float:
        return self._z2 * (self._i_var_const + self._i_var_slope * max(power_w, 0.0))

    def digitise(self, volts: float) -> float:
        """The ADC's reading: rounded to the LSB, clipped to the range."""
        code = round(volts / self.lsb_v) * self.lsb_v
        return min(self.full_scale_v - self.lsb_v, max(-self.full_scale_v, code))

    @property
    def quantisation_variance_v2(self) -> float:
        return self.lsb_v * self.lsb_v / 12.0


class Link:
    """The hardware of one scenario: beam, optics, data detector; the pointing chain if any."""

    def __init__(self, scenario: Scenario) -> None:
        c = scenario.channel
        self.beam = beam(scenario)
        self.optics = receiver_optics(scenario)
        half_fov_deg = min(90.0, math.degrees(self.optics.half_fov_rad))
        if self.optics.kind == "bare":
            gain, ambient = concentrator_gain(CONCENTRATOR_INDEX, half_fov_deg), c.ambient_w_m2
        else:
            gain = 1.0
            ambient = c.ambient_w_m2 * (math.sin(self.optics.half_fov_rad)
                                        / math.sin(math.radians(RECEIVER_FOV_HALF_ANGLE_DEG)))**2
        self.data_detector = Photodetector(
            active_area_m2=self.optics.aperture_area_m2, ambient_w_m2=ambient,
            bandwidth_hz=c.bit_rate_bps, fov_half_angle_deg=half_fov_deg,
            concentrator_gain=gain)
        self.target_ber = c.target_ber
        #: P (W) per unit of pattern(theta) e^{-cd} / d^2 rho(psi) clear h.
        self.watts_per_unit = (self.beam.on_axis_intensity_w_sr * self.optics.aperture_area_m2
                               * self.data_detector.optical_gain)
        #: The paper's lumped C_p (V m^2) over watts_per_unit: paper volts per watt.
        self.paper_volts_per_watt = c.gain_v_m2 / self.watts_per_unit
        self.pointing = None
        if c.model == "physical":
            self.pointing = PointingChain(
                self.data_detector, c.transimpedance_v_a, scenario.controller.period_s,
                c.adc_bits, c.adc_full_scale_v,
                channels=4 if self.optics.kind == "quadrant" else 1)

    def paper_noise_variance_v2(self, signal_v: float) -> float:
        """``noise_model = "photodetector"`` with the paper's model: the data detector's noise
        at the power behind a paper V_d, in paper volts^2 (the detector's TIA volts scaled by
        paper volts per TIA volt)."""
        pd = self.data_detector
        power = max(signal_v, 0.0) / self.paper_volts_per_watt
        q, b, r = ELEMENTARY_CHARGE_C, pd.bandwidth_hz, pd.responsivity_a_w
        var_i = (2.0 * q * r * (power + pd.background_power_w) * b
                 + 2.0 * q * pd.dark_current_a * b
                 + 4.0 * BOLTZMANN_J_K * pd.temperature_k * b / pd.load_ohm)
        scale = self.paper_volts_per_watt / r  # paper volts per ampere
        return var_i * scale * scale
