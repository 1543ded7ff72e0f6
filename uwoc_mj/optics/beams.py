"""Transmitter beams: how much light leaves the source towards the receiver (far field, SI).

Two patterns, chosen by ``transmitter.beam``:

- ``"lambertian"`` (the paper's LED; default). Radiant intensity, W/sr,

      I(theta) = P_t (m + 1) / (2 pi) cos^m(theta),   m = -ln 2 / ln cos(Phi_1/2)

  (generalised Lambertian source; Kahn and Barry, "Wireless infrared communications",
  Proc. IEEE 85(2), 1997, eq. 10), so the irradiance at distance d on axis is I(0) / d^2.
- ``"gaussian"`` (a laser diode or collimated LED, far field). With theta_d the 1/e^2
  intensity half-angle (``divergence_deg``) the beam radius is w(d) = d tan(theta_d), and at a
  distance r from the beam axis

      E(r, d) = 2 P_t / (pi w^2) exp(-2 r^2 / w^2),   r = d tan(theta)

  for an emission angle theta (Saleh and Teich, "Fundamentals of Photonics", 2nd ed., Wiley
  2007, Sec. 3.1, the Gaussian beam far field). Aimed one divergence angle off, r = w and the
  irradiance is e^-2 of the on-axis value. Integrated over the plane it gives P_t.

Both fall off as 1/d^2 in the far field, so both are written E = I(theta) / d^2 with an
angular pattern I(theta) = I(0) * pattern(theta) (W/sr). The paper's lumped model (eq. 4)
uses only ``pattern`` (1 on axis) and its own gain C_p; the physical model uses ``I(0)`` too.
Beer-Lambert attenuation e^{-cd} is applied by the channel, not here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

BEAM_KINDS = ("lambertian", "gaussian")
#: Default 1/e^2 divergence half-angle of the Gaussian beam (deg): an assumed collimated laser
#: diode with a diffuser, wide enough that a transmitter swaying +-0.4 m at 5 m keeps the
#: receiver inside its beam. Real bare laser diodes are narrower (0.01-0.1 deg collimated).
DEFAULT_DIVERGENCE_DEG = 5.0


def lambertian_order(half_power_angle_deg: float) -> float:
    """m such that cos^m(Phi_1/2) = 1/2: the LED pattern of eq. 4 and of the link budget."""
    if not 0.0 < half_power_angle_deg < 90.0:
        raise ValueError(f"half_power_angle_deg must be in (0, 90), got {half_power_angle_deg!r}")
    return -math.log(2.0) / math.log(math.cos(math.radians(half_power_angle_deg)))


@dataclass(frozen=True)
class Beam:
    """One transmitter's far-field pattern. ``kind`` is one of :data:`BEAM_KINDS`.

    ``half_power_angle_deg`` sets the Lambertian order; ``divergence_deg`` the Gaussian's 1/e^2
    half-angle. ``power_w`` is the emitted optical power (W).
    """

    kind: str
    power_w: float
    half_power_angle_deg: float = 30.0
    divergence_deg: float = DEFAULT_DIVERGENCE_DEG

    def __post_init__(self) -> None:
        if self.kind not in BEAM_KINDS:
            raise ValueError(f"beam kind must be one of {BEAM_KINDS}, got {self.kind!r}")
        if not (math.isfinite(self.power_w) and self.power_w > 0.0):
            raise ValueError(f"power_w must be finite and > 0, got {self.power_w!r}")
        if self.kind == "gaussian" and not 0.0 < self.divergence_deg < 90.0:
            raise ValueError(f"divergence_deg must be in (0, 90), got {self.divergence_deg!r}")
        object.__setattr__(self, "order", lambertian_order(self.half_power_angle_deg))
        object.__setattr__(self, "_tan2_div", math.tan(math.radians(self.divergence_deg)) ** 2)

    @property
    def on_axis_intensity_w_sr(self) -> float:
        """I(0) (W/sr): the on-axis irradiance at 1 m without attenuation."""
        if self.kind == "lambertian":
            return self.power_w * (self.order + 1.0) / (2.0 * math.pi)
        return 2.0 * self.power_w / (math.pi * self._tan2_div)

    def pattern(self, cos_theta: float) -> float:
        """I(theta) / I(0) at emission angle theta (0 behind the source)."""
        if cos_theta <= 0.0:
            return 0.0
        if self.kind == "lambertian":
            return cos_theta**self.order
        tan2 = (1.0 - cos_theta * cos_theta) / (cos_theta * cos_theta)
        return math.exp(-2.0 * tan2 / self._tan2_div)

    def irradiance_w_m2(self, distance_m: float, cos_theta: float) -> float:
        """E at the receiver (W/m^2, normal to the line of sight), without attenuation."""
        return self.on_axis_intensity_w_sr * self.pattern(cos_theta) / (distance_m * distance_m)

    @property
    def drawn_half_angle_rad(self) -> float:
        """The half-angle recordings draw the beam's cone with: Phi_1/2 or theta_d."""
        deg = self.half_power_angle_deg if self.kind == "lambertian" else self.divergence_deg
        return math.radians(deg)
