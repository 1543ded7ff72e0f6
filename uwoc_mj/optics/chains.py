"""Signal chains: how the light on the detector becomes the pointing sample V_d, with its noise.

A family of kinds, :data:`CHAINS`, chosen by ``channel.model``; each is built as
``cls(config, context)`` with a :class:`ChainContext` (the link's detector, the watts on the
detector per unit of pattern e^{-cd} / d^2 rho clear h, the control period, the number of
detector elements: 4 for a quadrant detector).

The one noise rule: the pointing sample is an integrate-and-dump over the control period T,
so its noise bandwidth is 1 / (2 T) in every chain (the data detector's is the bit rate,
``link.py``); the noise terms are ``photodetector.noise_terms_a2``'s (shot, background, dark,
thermal; multiplied by M^2 F for an APD).

- ``"paper"`` (default): eq. 4's lumped model, V_d = C_p pattern(theta) e^{-cd} rho / d^2
  plus noise: ``noise_model = "gaussian"`` the paper's constant R_sys, or ``"photodetector"``
  the detector's noise at the power behind a paper V_d, in paper volts (the detector's volts
  scaled by paper volts per watt).
- ``"physical"``: the photocurrent M R P through a transimpedance Z, then an ADC of
  ``adc_bits`` over +-``adc_full_scale_v``. The LED is taken as modulated and demodulated (or
  the dark level subtracted), so the background's DC level is removed and only its shot noise
  remains. A quadrant detector has four such channels sharing the collected background and
  one gain. With ``gain_control = "auto"`` (default) the receiver sets Z itself, as real
  receivers do, and its automatic gain settles in microseconds to milliseconds, within the
  control period: before each sample, Z moves from the last period's value towards the Z
  that puts its largest channel's noise-free level (the period's mean photocurrent) at
  :data:`AGC_TARGET` of full scale, in log Z by the fraction 1 - exp(-T / tau) of the way
  (tau = ``agc_time_constant_s``, 1 ms: settled to the last bit at T = 0.1 s), and holds
  while that level is within :data:`AGC_HOLD_SIGMAS` of the noise (no carrier); Z stays
  within :data:`AGC_RANGE_V_A`. The sample is then taken at that Z. ``"fixed"`` keeps
  ``transimpedance_v_a``. The receiver knows the Z it used, so the sample it reports
  (``read``) is the ADC's reading scaled to the reference transimpedance
  ``transimpedance_v_a``: V_d = ADC x Z_ref / Z, in "volts at Z_ref", whatever the gain did;
  a sample the ADC clipped is flagged (:attr:`saturated`): with a settled gain, only light
  beyond what the lowest Z fits, or noise beyond the headroom.

Every chain gives ``gain_v`` (volts of the aligned signal x1 per unit), ``read`` (one
detector's noisy sample), ``read_quadrants`` (four, their sum and normalised differences),
``noise_variance`` (V^2 of V_d's noise at a noise-free signal, for the filters) and
``noise_floor_v`` (its standard deviation without signal: what "in view" is judged against).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from uwoc_mj.config import Registry, param
from uwoc_mj.optics import channel_native
from uwoc_mj.optics.photodetector import Photodetector

CHAINS = Registry("signal chain", doc="paper: V_d of eq. 4 with C_p and R_sys; physical: "
                  "detector power -> photocurrent -> TIA voltage -> ADC (docs/optics.md)")

NOISE_MODELS = ("gaussian", "photodetector")
GAIN_CONTROLS = ("auto", "fixed")
#: The automatic gain's set point: the largest channel at this fraction of the ADC's range.
AGC_TARGET = 0.4
#: Below this many noise standard deviations the automatic gain holds (no carrier).
AGC_HOLD_SIGMAS = 5.0
#: The transimpedances the automatic gain may choose (V/A): assumed, about what switchable-
#: and log-gain receivers span from a bright laser at 1 m to a faint LED at tens of metres.
AGC_RANGE_V_A = (1e2, 1e10)


@dataclass(frozen=True)
class ChainContext:
    """What a chain is built from besides its config."""

    detector: Photodetector  # the data detector: area, responsivity, gain, noise, background
    watts_per_unit: float  # W on the detector per unit of pattern e^{-cd}/d^2 rho clear h
    period_s: float  # the control period (the pointing sample's integration time)
    channels: int = 1  # detector elements (4 for a quadrant detector)

    @property
    def bandwidth_hz(self) -> float:
        """The pointing sample's noise bandwidth: 1 / (2 T), an integrate-and-dump over T."""
        return 1.0 / (2.0 * self.period_s)


class SignalChain(abc.ABC):
    """Base of the chains (see the module docstring), and the family's interface
    (:data:`CHAINS` checks it when a kind registers): a kind's class has every member below;
    a subclass writes the abstract ones (and ``_quadrant`` for a quadrant detector's
    channels)."""

    #: The kind's keys (a frozen dataclass of ``param`` fields).
    Config: ClassVar[type]
    #: The kind's config, what it was built from, and its detector elements.
    config: Any
    context: ChainContext
    channels: int
    #: Whether V_d's noise depends on the signal (the filters are then told its variance).
    signal_dependent_noise = True
    #: Whether the last sample clipped, and the transimpedance it was taken with (V/A; nan
    #: for a chain without one).
    saturated = False
    gain_v_a = math.nan
    #: Whether the chain's gain is per unit of the beam's point pattern (eq. 4's lumped C_p)
    #: rather than per unit of the power a finite aperture collects.
    point_receiver = False

    def __init__(self, config, context: ChainContext) -> None:
        self.config, self.context = config, context
        self.channels = context.channels

    def reset(self) -> None:  # noqa: B027 (a default: nothing to forget)
        """Back to the start of a run (a chain with an automatic gain forgets it)."""

    @property
    @abc.abstractmethod
    def gain_v(self) -> float:
        """Volts of x1 (the aligned, unfaded signal) per unit of pattern e^{-cd} / d^2."""

    @abc.abstractmethod
    def read(self, signal_v: float, power_w: float, unit_noise: float) -> float:
        """One detector's sample: the noise-free ``signal_v`` (from ``power_w`` on it) plus
        noise scaled from the standard normal ``unit_noise``."""

    def _quadrant(self, signal_v: float, unit_noise: float) -> float:
        raise NotImplementedError

    def read_quadrants(self, x1: float, shares, gain: float, noise) -> tuple[float, float, float]:
        """Four noisy quadrant samples -> (their sum, qpd_pan, qpd_tilt); ``shares`` the
        quadrants' shares of rho, ``gain`` the clear fraction times the fading."""
        volts = [0.0, 0.0, 0.0, 0.0]
        for i in range(4):
            volts[i] = self._quadrant(x1 * shares[i] * gain, noise[i])
        self._after_quadrants(volts)
        return sum_and_differences(volts)

    def _after_quadrants(self, volts: list[float]) -> None:  # noqa: B027 (a default)
        """A chain with state hears the four samples it just read."""

    @abc.abstractmethod
    def noise_variance(self, signal_v: float) -> float:
        """Variance of V_d's noise (V^2) at this noise-free signal level."""

    def noise_floor_v(self) -> float:
        """V_d's noise standard deviation without signal (V)."""
        return math.sqrt(self.noise_variance(0.0))


CHAINS.contract = SignalChain


@CHAINS.register("paper")
class PaperChain(SignalChain):
    """Eq. 4's lumped gain C_p and Gaussian noise R_sys (or the detector's noise)."""

    point_receiver = True

    @dataclass(frozen=True)
    class Config:
        noise_variance: float = param(0.001, lo=0.0, hi=100.0, doc="R_sys (V^2), Table 1")
        gain_v_m2: float = param(914.5, lo=1e-3, hi=1e9,
                                 doc="C_p of eq. 4 (V m^2): 5 V on axis at 5 m in coastal water "
                                 "at 530 nm (4.76 V at the default 520 nm)")
        noise_model: str = param("gaussian", choices=NOISE_MODELS,
                                 doc="gaussian: R_sys as in the paper; photodetector: shot, "
                                 "thermal, dark and ambient noise of the detector at the "
                                 "control period's bandwidth (docs/photodetector.md)")

    def __init__(self, config: Config, context: ChainContext) -> None:
        super().__init__(config, context)
        self.noise_std_v = math.sqrt(config.noise_variance)
        self.detector_noise = config.noise_model == "photodetector"
        self.signal_dependent_noise = self.detector_noise
        #: Paper volts per watt on the detector.
        self.volts_per_watt = config.gain_v_m2 / context.watts_per_unit
        # The detector's noise terms that do not depend on the power, and the signal shot
        # noise's factor per watt at a bandwidth of 1 Hz (times the power, then times the
        # bandwidth: noise_terms_a2's own operations in its order), read once: the trackers
        # ask for the variance several times a period.
        pd = context.detector
        bandwidth = context.bandwidth_hz
        _, self._background_a2, self._dark_a2, self._thermal_a2 = pd.noise_terms_a2(
            0.0, bandwidth_hz=bandwidth)
        self._shot_a2_per_w_hz = pd.noise_terms_a2(1.0, bandwidth_hz=1.0)[0]
        self._bandwidth_hz = bandwidth
        self._volts_per_amp = self.volts_per_watt / pd.amps_per_watt  # paper volts per A
        self._constant_variance = self.noise_std_v * self.noise_std_v
        self._floor_v = math.sqrt(self.noise_variance(0.0))

    @property
    def gain_v(self) -> float:
        return self.config.gain_v_m2

    def read(self, signal_v: float, power_w: float, unit_noise: float) -> float:
        std = (self.noise_std_v if not self.detector_noise
               else math.sqrt(self.noise_variance(signal_v)))
        return signal_v + std * unit_noise

    def _quadrant(self, signal_v: float, unit_noise: float) -> float:
        std = (0.5 * self.noise_std_v if not self.detector_noise
               else math.sqrt(self.noise_variance(signal_v * 4.0) / 4.0))
        return signal_v + std * unit_noise

    def noise_variance(self, signal_v: float) -> float:
        if not self.detector_noise:
            return self._constant_variance
        power = (0.0 if 0.0 > signal_v else signal_v) / self.volts_per_watt  # max(signal_v, 0)
        # The four terms of pd.noise_terms_a2(power, bandwidth) summed in their order.
        var_i = (self._shot_a2_per_w_hz * power * self._bandwidth_hz + self._background_a2
                 + self._dark_a2 + self._thermal_a2)
        scale = self._volts_per_amp
        return var_i * scale * scale

    def noise_floor_v(self) -> float:
        """V_d's noise standard deviation without signal (V): a constant of the chain."""
        return self._floor_v


@CHAINS.register("physical")
class PhysicalChain(SignalChain):
    """Photocurrent, transimpedance amplifier (automatic or fixed gain) and ADC."""

    @dataclass(frozen=True)
    class Config:
        gain_control: str = param("auto", choices=GAIN_CONTROLS,
                                  doc="auto: the receiver sets its transimpedance from its "
                                  "own samples; fixed: transimpedance_v_a")
        transimpedance_v_a: float = param(
            1e8, lo=1.0, hi=1e12, doc="the fixed gain, and the reference the reported V_d "
            "is scaled to (V/A; assumed: the default LED link's 4 nA at 5 m reads 0.4 V)")
        adc_bits: int = param(16, lo=4, hi=32, doc="resolution of the pointing ADC")
        adc_full_scale_v: float = param(10.0, lo=1e-3, hi=1e3,
                                        doc="the ADC reads -full scale ... +full scale")
        agc_time_constant_s: float = param(
            1e-3, lo=1e-6, hi=1e3, doc="auto: the automatic gain's settling time constant "
            "(receivers' AGC loops settle in microseconds to milliseconds; assumed)")

        @property
        def fixed_gain(self) -> bool:
            """The transimpedance is ``transimpedance_v_a`` throughout (no automatic gain)."""
            return self.gain_control == "fixed"

    def __init__(self, config: Config, context: ChainContext) -> None:
        super().__init__(config, context)
        detector = context.detector
        self.z_ref = float(config.transimpedance_v_a)
        self.auto = not config.fixed_gain
        #: Reported volts per watt on the detector (at the reference transimpedance).
        self.volts_per_watt = detector.amps_per_watt * self.z_ref
        self.bandwidth_hz = context.bandwidth_hz
        # Current variance (A^2) = constant + slope * P (signal shot noise) + the feedback
        # resistor's thermal noise 4 k T B / Z, from the one noise formula; the background is
        # shared by the channels.
        _, background, dark, thermal_z1 = detector.noise_terms_a2(
            0.0, bandwidth_hz=self.bandwidth_hz, load_ohm=1.0,
            background_w=detector.background_power_w / self.channels)
        self._i_var_shot = background + dark
        self._thermal_z1 = thermal_z1  # 4 k T B at Z = 1 ohm
        self._i_var_slope = detector.noise_terms_a2(1.0, bandwidth_hz=self.bandwidth_hz,
                                                    background_w=0.0)[0]
        self.lsb_v = 2.0 * config.adc_full_scale_v / 2**config.adc_bits
        self.full_scale_v = config.adc_full_scale_v
        #: The fraction of the way (in log Z) the gain settles within one control period.
        self._settled = -math.expm1(-context.period_s / config.agc_time_constant_s)
        # Read once for the hot path below (the same values as through their owners).
        self._amps_per_watt = detector.amps_per_watt
        self._quantisation_v2 = self.lsb_v * self.lsb_v / 12.0
        self._native_quadrants = _native_quadrants()  # looked up once a chain
        self.reset()

    def reset(self) -> None:
        self._set_gain(self.z_ref)
        self.saturated = False

    def _set_gain(self, z: float) -> None:
        self.gain_v_a = z
        self._scale = scale = self.z_ref / z  # reported volts per ADC volt
        self._z2 = z2 = z * z
        self._i_var_const = const = self._i_var_shot + self._thermal_z1 / z
        # What depends on the gain alone, read once a change of gain (every tick asks): the
        # AGC's hold level (_settle) and the noise floor, sqrt(noise_variance(0.0)), by their
        # operations written out (at no power each max is 0.0, each share 0.0).
        at_zero = z2 * (const + self._i_var_slope * 0.0) + self._quantisation_v2
        self._hold_level_v = AGC_HOLD_SIGMAS * math.sqrt(at_zero)
        self._floor_v = math.sqrt(self.channels * at_zero * scale * scale)

    @property
    def gain_v(self) -> float:
        return self.volts_per_watt * self.context.watts_per_unit

    def channel_noise_variance_v2(self, power_w: float) -> float:
        """One channel's voltage noise (V^2) at the amplifier's output, now."""
        return self._z2 * (self._i_var_const + self._i_var_slope * max(power_w, 0.0))

    def noise_std_v(self, power_w: float) -> float:
        return math.sqrt(self.channel_noise_variance_v2(power_w))

    def digitise(self, volts: float) -> float:
        """The ADC's reading: rounded to the LSB, clipped to the range."""
        code = round(volts / self.lsb_v) * self.lsb_v
        return min(self.full_scale_v - self.lsb_v, max(-self.full_scale_v, code))

    @property
    def quantisation_variance_v2(self) -> float:
        return self._quantisation_v2

    def _sample(self, power_w: float, unit_noise: float) -> float:
        """One channel's ADC reading (V) of ``power_w`` at the gain in use."""
        volts = power_w * self.context.detector.amps_per_watt * self.gain_v_a
        return self.digitise(volts + self.noise_std_v(power_w) * unit_noise)

    def _clipped(self, adc_v: float) -> bool:
        return adc_v >= self.full_scale_v - self.lsb_v or adc_v <= -self.full_scale_v

    def read(self, signal_v: float, power_w: float, unit_noise: float) -> float:
        self._settle(power_w)
        adc = self._sample(power_w, unit_noise)
        self.saturated = self._clipped(adc)
        return adc * self._scale

    def read_quadrants(self, x1: float, shares, gain: float, noise) -> tuple[float, float, float]:
        vpw = self.volts_per_watt
        largest = max(shares[0], shares[1], shares[2], shares[3])
        self._settle(x1 * largest * gain / vpw)
        native = self._native_quadrants
        if native is not None:  # channel.c: the same operations as below, bit for bit
            got = native(x1, shares[0], shares[1], shares[2], shares[3], gain, noise[0],
                         noise[1], noise[2], noise[3], vpw, self._amps_per_watt,
                         self.gain_v_a, self._z2, self._i_var_const, self._i_var_slope,
                         self.lsb_v, self.full_scale_v, self._scale)
            if got is not None:  # else a non-finite sample: the reference raises
                total, pan, tilt, self.saturated = got
                return total, pan, tilt
        return self._read_quadrants_python(x1, shares, gain, noise)

    def _read_quadrants_python(self, x1: float, shares, gain: float, noise
                               ) -> tuple[float, float, float]:
        """SignalChain.read_quadrants with _quadrant, _sample, digitise and _after_quadrants
        written out (the same operations in the same order), after the gain has settled."""
        vpw = self.volts_per_watt
        amps, z, z2 = self._amps_per_watt, self.gain_v_a, self._z2
        const, slope = self._i_var_const, self._i_var_slope
        lsb, full = self.lsb_v, self.full_scale_v
        top = full - lsb
        volts = [0.0, 0.0, 0.0, 0.0]
        saturated = False
        for i in range(4):
            power_w = x1 * shares[i] * gain / vpw
            v = power_w * amps * z + math.sqrt(z2 * (const + slope * max(power_w, 0.0))) \
                * noise[i]
            code = min(top, max(-full, round(v / lsb) * lsb))
            saturated = saturated or code >= top or code <= -full
            volts[i] = code
        self.saturated = saturated
        scale = self._scale
        for i in range(4):
            volts[i] *= scale
        return sum_and_differences(volts)

    def _quadrant(self, signal_v: float, unit_noise: float) -> float:
        return self._sample(signal_v / self.volts_per_watt, unit_noise)

    def _after_quadrants(self, volts: list[float]) -> None:
        self.saturated = any(self._clipped(v) for v in volts)
        scale = self._scale
        for i in range(4):
            volts[i] *= scale

    def _settle(self, power_w: float) -> None:
        """The automatic gain over the control period, before its sample: ``power_w`` is the
        largest channel's noise-free power (W), the light the gain loop sees."""
        if not self.auto:
            return
        level_v = power_w * self._amps_per_watt * self.gain_v_a
        # Nothing but noise (below AGC_HOLD_SIGMAS of it, the ADC's own included): hold the
        # gain, as a receiver's AGC does without a carrier, rather than wind it up.
        if not level_v >= self._hold_level_v:
            return
        lo, hi = AGC_RANGE_V_A
        z = self.gain_v_a * (AGC_TARGET * self.full_scale_v / level_v) ** self._settled
        self._set_gain(min(hi, max(lo, z)))

    def noise_variance(self, signal_v: float) -> float:
        """In reported volts (at the reference transimpedance), at the gain in use."""
        power = (0.0 if 0.0 > signal_v else signal_v) / self.volts_per_watt  # max(signal_v, 0)
        n = self.channels
        # channel_noise_variance_v2(power / n) written out: trackers ask many times a period.
        # Its max(share, 0.0) is share itself (power is already no less than 0.0, or nan).
        share = power / n
        channel = self._z2 * (self._i_var_const + self._i_var_slope * share)
        adc = n * (channel + self._quantisation_v2)
        return adc * self._scale * self._scale

    def noise_floor_v(self) -> float:
        """V_d's noise standard deviation without signal (V), at the gain in use."""
        return self._floor_v


def _native_quadrants():
    """channel.c's ``quadrants`` (``channel_native.py``), or None when it is not built."""
    found = channel_native.module()
    return None if found is None else found.quadrants


def sum_and_differences(volts) -> tuple[float, float, float]:
    """The four quadrants' sum (V) and normalised pan and tilt differences (within +-1; nan
    without signal), the quadrants in the receiver optics' order (``receivers.py``)."""
    total = volts[0] + volts[1] + volts[2] + volts[3]
    if total <= 0.0:
        return total, math.nan, math.nan
    pan = (volts[0] + volts[1] - volts[2] - volts[3]) / total
    tilt = (volts[0] + volts[3] - volts[1] - volts[2]) / total
    return total, max(-1.0, min(1.0, pan)), max(-1.0, min(1.0, tilt))


def make_chain(config, context: ChainContext) -> SignalChain:
    """The signal chain of kind ``config`` (a registered kind's Config)."""
    return CHAINS.of(config)(config, context)
