"""Transmitter beams: how much light leaves the source towards the receiver (far field, SI).

A family of kinds, :data:`BEAMS`, chosen by ``transmitter.beam``; each kind is a class with
its own ``Config``, built as ``cls(config, power_w)`` (``power_w`` = ``transmitter.
optical_power_w``, the emitted optical power):

- ``"lambertian"`` (the paper's LED; default). Radiant intensity, W/sr,

      I(theta) = P_t (m + 1) / (2 pi) cos^m(theta),   m = -ln 2 / ln cos(Phi_1/2)

  (generalised Lambertian source; Kahn and Barry, "Wireless infrared communications",
  Proc. IEEE 85(2), 1997, eq. 10), so the irradiance at distance d on axis is I(0) / d^2.
- ``"gaussian"`` (a laser diode or collimated LED). With theta_d the 1/e^2 intensity
  half-angle (``divergence_deg``) and w0 the 1/e^2 radius at the exit (``beam_waist_m``) the
  beam radius is w(z) = sqrt(w0^2 + (z tan theta_d)^2), and at a distance r from the beam axis

      E(r, z) = 2 P_t / (pi w^2) exp(-2 r^2 / w^2)

  (Saleh and Teich, "Fundamentals of Photonics", 2nd ed., Wiley 2007, Sec. 3.1). An aperture
  of radius a at distance d and emission angle theta collects P_t f(s, a, w) with
  s = d sin(theta), z = d cos(theta) and f the disc integral of ``gaussian.py`` (exact: one
  minus the Marcum Q function), so it never collects more than the beam carries, however
  narrow the beam. Transmitter pointing jitter faster than the control period
  (``pointing_jitter_urad``, RMS per axis) widens the mean beam: w^2 + 4 d^2 sigma_j^2.

Both are written as E = I(theta) / d^2 for a point receiver, with an angular pattern I(theta)
= I(0) * pattern(theta) (W/sr), and give the channel an *effective* pattern for an aperture of
radius a (:meth:`Beam.effective_pattern`): the power that aperture collects, over I(0) pi a^2
/ d^2. For the Lambertian source that is the pattern times the on-axis disc's exact share,
(1 - cos^{m+1} alpha) / ((m + 1) tan^2(alpha) / 2) with tan(alpha) = a / d (the power inside a
cone of half-angle alpha is P_t (1 - cos^{m+1} alpha)): 1 to within (m + 3) a^2 / (4 d^2), and
never more than the source emits. The paper's lumped model (eq. 4) uses only the pattern (1 on
axis) and its own gain C_p; the physical model uses ``I(0)`` too. Beer-Lambert attenuation
e^{-cd} is applied by the channel, not here.

To add a beam: a module with a :class:`Beam` subclass, its ``Config`` and
``@BEAMS.register("name")`` (docs/architecture.md).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from uwoc_mj.config import Registry, param
from uwoc_mj.optics.gaussian import fraction_on_disc

BEAMS = Registry("beam", doc="the transmitter's beam pattern (docs/optics.md)")

#: The channel's aperture rays (optics/channel.py): the centre and six on a ring at this share
#: of the radius, at the receiver's aperture and a uniform emitter's.
UNIFORM_RING_SHARE = 0.75
#: The same ring at a Gaussian waist, as a share of w0 (the 1/e^2 radius): the seven equal
#: rays' blocked share nearest the Gaussian's (intensity exp(-2 r^2 / w0^2)) under a knife
#: edge at x (0.5 erfc(sqrt(2) x / w0)) and under a disc, RMS over positions and
#: orientations (a least-squares fit, docs/optics.md "Blocking: the two apertures": 0.652
#: for the edge, 0.667 for discs; at 0.66 0.040 and 0.046 RMS, at the uniform disc's 0.75
#: 0.044 and 0.050: seven rays resolve no finer).
GAUSSIAN_RING_SHARE = 0.66


def lambertian_order(half_power_angle_deg: float) -> float:
    """m such that cos^m(Phi_1/2) = 1/2: the LED pattern of eq. 4 and of the link budget."""
    if not 0.0 < half_power_angle_deg < 90.0:
        raise ValueError(f"half_power_angle_deg must be in (0, 90), got {half_power_angle_deg!r}")
    return -math.log(2.0) / math.log(math.cos(math.radians(half_power_angle_deg)))


class Beam(abc.ABC):
    """One transmitter's far-field pattern of ``power_w`` watts (a kind of :data:`BEAMS`).

    The family's interface (:data:`BEAMS` checks it when a kind registers): a kind's class
    has every member below; a subclass writes the abstract ones and inherits the rest."""

    #: The kind's keys (a frozen dataclass of ``param`` fields).
    Config: ClassVar[type]
    #: The kind's config, and the emitted optical power (W).
    config: Any
    power_w: float
    #: RMS pointing jitter per axis (rad) faster than the control period (0: none).
    pointing_jitter_rad = 0.0
    #: The radius of the source's emitting aperture (m; 0: a point), over which the
    #: channel's aperture rays end (optics/channel.py): the LED's emitting area, the laser's
    #: waist.
    source_radius_m = 0.0
    #: The radius of the ring the channel's six ring rays end on at the source, as a share of
    #: :attr:`source_radius_m` (the seven rays weigh the same): 3/4 for a uniform emitter,
    #: as the receiver's ring on its aperture (:data:`UNIFORM_RING_SHARE`).
    source_ring_share = UNIFORM_RING_SHARE

    def __init__(self, config, power_w: float) -> None:
        if not (math.isfinite(power_w) and power_w > 0.0):
            raise ValueError(f"power_w must be finite and > 0, got {power_w!r}")
        self.config, self.power_w = config, float(power_w)

    @property
    @abc.abstractmethod
    def on_axis_intensity_w_sr(self) -> float:
        """I(0) (W/sr): the on-axis irradiance at 1 m without attenuation."""

    @abc.abstractmethod
    def pattern(self, cos_theta: float) -> float:
        """I(theta) / I(0) at emission angle theta (0 behind the source)."""

    def irradiance_w_m2(self, distance_m: float, cos_theta: float) -> float:
        """E at a point receiver (W/m^2, normal to the line of sight), without attenuation."""
        return self.on_axis_intensity_w_sr * self.pattern(cos_theta) / (distance_m * distance_m)

    def effective_pattern(self, cos_theta: float, distance_m: float,
                          aperture_radius_m: float) -> float:
        """The power an aperture of radius a facing the source collects at distance d and
        emission angle theta, over I(0) pi a^2 / d^2 (module docstring): ``pattern`` for a
        small aperture, never more than the source emits for any. This default is the point
        receiver's ``pattern``, capped at the emitted power; a kind with an exact disc
        integral overrides it."""
        a2 = aperture_radius_m * aperture_radius_m
        cap = self.power_w * distance_m * distance_m / (
            self.on_axis_intensity_w_sr * math.pi * a2) if a2 > 0.0 else math.inf
        return min(self.pattern(cos_theta), cap)

    def collected_w(self, cos_theta: float, distance_m: float, aperture_radius_m: float
                    ) -> float:
        """The power (W) that aperture collects, without attenuation in the water."""
        a = aperture_radius_m
        return (self.on_axis_intensity_w_sr * math.pi * a * a / (distance_m * distance_m)
                * self.effective_pattern(cos_theta, distance_m, a))

    @property
    @abc.abstractmethod
    def drawn_half_angle_rad(self) -> float:
        """The half-angle of the cone recordings draw for the beam."""


BEAMS.contract = Beam


@BEAMS.register("lambertian")
class LambertianBeam(Beam):
    """The paper's LED: a generalised Lambertian pattern cos^m, m from the half-power angle."""

    @dataclass(frozen=True)
    class Config:
        half_power_angle_deg: float = param(
            30.0, lo=0.5, hi=89.0, doc="half-power angle; the Lambertian order follows")
        emitter_diameter_m: float = param(
            0.01, lo=0.0, hi=0.04, doc="the emitting aperture the light leaves (assumed: a "
            "10 mm collimating optic on the LED; at most the transmitter model's 40 mm lens); "
            "a bubble or obstacle near the source blocks its share of it (with "
            "channel.aperture_radius_m > 0; 0: a point source)")

    def __init__(self, config: Config, power_w: float) -> None:
        super().__init__(config, power_w)
        self.order = lambertian_order(config.half_power_angle_deg)
        self.source_radius_m = 0.5 * config.emitter_diameter_m

    @property
    def on_axis_intensity_w_sr(self) -> float:
        return self.power_w * (self.order + 1.0) / (2.0 * math.pi)

    def pattern(self, cos_theta: float) -> float:
        if cos_theta <= 0.0:
            return 0.0
        return cos_theta**self.order

    def effective_pattern(self, cos_theta: float, distance_m: float,
                          aperture_radius_m: float) -> float:
        t2 = (aperture_radius_m / distance_m) ** 2
        k = 0.5 * (self.order + 1.0)
        share = -math.expm1(-k * math.log1p(t2)) / (k * t2)  # (1 - cos^{m+1}) / ((m+1) t^2/2)
        return self.pattern(cos_theta) * share

    @property
    def drawn_half_angle_rad(self) -> float:
        return math.radians(self.config.half_power_angle_deg)


@BEAMS.register("gaussian")
class GaussianBeam(Beam):
    """A laser diode or collimated LED: a Gaussian beam of waist w0 and 1/e^2 half-angle."""

    @dataclass(frozen=True)
    class Config:
        divergence_deg: float = param(
            5.0, lo=0.001, hi=45.0, doc="1/e^2 intensity half-angle (an assumed collimated "
            "laser diode with a diffuser, wide enough for a +-0.4 m sway at 5 m)")
        beam_waist_m: float = param(
            1e-3, lo=0.0, hi=0.1, doc="1/e^2 beam radius at the exit (assumed: a collimated "
            "laser diode's 2 mm beam)")
        pointing_jitter_urad: float = param(
            0.0, lo=0.0, hi=1e5, doc="RMS pointing jitter per axis, faster than the control "
            "period (it widens the mean beam; the data link is judged over it)")

    def __init__(self, config: Config, power_w: float) -> None:
        super().__init__(config, power_w)
        self._tan_div = math.tan(math.radians(config.divergence_deg))
        self._tan2_div = self._tan_div * self._tan_div
        self._w0_2 = config.beam_waist_m * config.beam_waist_m
        self.pointing_jitter_rad = config.pointing_jitter_urad * 1e-6
        self._jitter2 = 4.0 * self.pointing_jitter_rad ** 2
        self.source_radius_m = float(config.beam_waist_m)  # the 1/e^2 radius at the exit
        self.source_ring_share = GAUSSIAN_RING_SHARE  # its ring where the profile puts it

    @property
    def on_axis_intensity_w_sr(self) -> float:
        return 2.0 * self.power_w / (math.pi * self._tan2_div)

    def pattern(self, cos_theta: float) -> float:
        if cos_theta <= 0.0:
            return 0.0
        tan2 = (1.0 - cos_theta * cos_theta) / (cos_theta * cos_theta)
        return math.exp(-2.0 * tan2 / self._tan2_div)

    def beam_radius_m(self, distance_m: float, cos_theta: float = 1.0) -> float:
        """w at the receiver: the waist and the divergence at z = d cos(theta), and the
        jitter's widening at distance d."""
        spread = distance_m * cos_theta * self._tan_div
        return math.sqrt(self._w0_2 + spread * spread + self._jitter2 * distance_m * distance_m)

    def core_radius_m(self, distance_m: float, cos_theta: float = 1.0) -> float:
        """w at the receiver without the jitter's widening: the instantaneous beam's."""
        spread = distance_m * cos_theta * self._tan_div
        return math.sqrt(self._w0_2 + spread * spread)

    def effective_pattern(self, cos_theta: float, distance_m: float,
                          aperture_radius_m: float) -> float:
        if cos_theta <= 0.0:
            return 0.0
        a, d = aperture_radius_m, distance_m
        s = d * math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
        f = fraction_on_disc(s, a, self.beam_radius_m(d, cos_theta))
        return f * d * d * self._tan2_div / (2.0 * a * a)  # P_t f / (I(0) pi a^2 / d^2)

    @property
    def drawn_half_angle_rad(self) -> float:
        return math.radians(self.config.divergence_deg)


def make_beam(config, power_w: float) -> Beam:
    """The beam of kind ``config`` (a registered kind's Config) emitting ``power_w``."""
    return BEAMS.of(config)(config, power_w)
