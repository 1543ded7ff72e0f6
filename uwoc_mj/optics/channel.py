"""The optical channel: the only code that turns MuJoCo state into a measurement.

Each control period, from the sites ``tx_led`` (z = emission axis), ``rx_photodiode`` (z =
optical axis, scan included) and ``rx_boresight`` (the gimbal's pointing axis, scan excluded):

- d: distance from the photodiode to the LED (m);
- theta: emission angle, between the LED's axis and the line from the LED to the photodiode;
- phi (pan, tilt): signed misalignment of the pointing axis, in the gimbal base's frame:
  azimuth (elevation) of the pointing axis minus that of the line to the LED; positive pan
  turns the pointing axis counter-clockwise about the base's z;
- the photodiode's own off-axis angle (with the scan), which sets the received power.

Eq. 4 with a generalised Lambertian LED, I(theta) = cos^m(theta), m = -ln 2 / ln cos(Phi_1/2):

    x1  = C_p I(theta) e^{-c d} / d^2          (eq. 5, ground truth, V)
    V_d = x1 cos(off-axis) + v,  v ~ N(0, R_sys)

inside the field of view (off-axis <= fov/2) and with a clear line of sight, else V_d = v.
With ``channel.noise_model = "photodetector"`` v has the detector's signal-dependent variance
(shot, background, dark, thermal; photodetector.LinkBudget) instead of the constant R_sys.
Line of sight: ``mj_ray`` from the photodiode towards the LED over every geom group but 2
(decorative), static geoms included, excluding the photodiode's own body; the link is clear
when the first geom hit is the LED's lens (or nothing short of the LED). With
``channel.aperture_radius_m`` > 0, six more rays leave points of the aperture (a ring at 3/4
of its radius) for the LED, and the signal is scaled by the fraction of the seven that are
clear: a bubble smaller than the aperture dims the link instead of cutting it. Turbulence
multiplies the signal by a fading factor h (turbulence.py).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple, Protocol

import mujoco
import numpy as np

from uwoc_mj.optics.photodetector import LinkBudget, lambertian_order

if TYPE_CHECKING:
    from uwoc_mj.scenario import Scenario

#: mj_ray's geom groups: all but group 2 (decorative geoms do not block light).
BLOCKING_GROUPS = np.array([1, 1, 0, 1, 1, 1], dtype=np.uint8)


class Measurement(NamedTuple):
    """One control period's channel read-out (SI units); a NamedTuple, cheap to make."""

    v_d: float  # measured voltage, noise included (V)
    signal_v: float  # the same without noise (V)
    x1: float  # true lumped gain C_p I(theta) e^{-cd}/d^2 (V)
    distance_m: float
    theta_rad: float
    phi_pan_rad: float
    phi_tilt_rad: float
    off_axis_rad: float  # photodiode axis to LED, scan included
    los: bool  # the LED is in sight of (some of) the aperture
    clear_fraction: float  # of the aperture's rays (1 or 0 with a single ray)


class ChannelIds(Protocol):
    """The model ids the channel reads (``sim.world.Ids`` has them, resolved once by name)."""

    tx_led_site: int
    tx_led_lens_geom: int
    rx_photodiode_site: int
    rx_boresight_site: int
    rx_base_body: int
    rx_scan_body: int


class Channel:
    """Eq. 4 on the live geometry of one world."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
                 ids: ChannelIds) -> None:
        self.model, self.data, self.ids = model, data, ids
        self.gain = scenario.channel.gain_v_m2
        self.attenuation = scenario.water.c_per_m
        self.order = lambertian_order(scenario.transmitter.half_power_angle_deg)
        self.cos_half_fov = math.cos(math.radians(scenario.receiver.fov_deg) / 2)
        # Noise: the paper's constant R_sys, or the detector's signal-dependent noise.
        self.noise_std_v = math.sqrt(scenario.channel.noise_variance)
        self.link = (LinkBudget(scenario) if scenario.channel.noise_model == "photodetector"
                     else None)
        # Views into MjData rows: stable for the data's lifetime, so resolved once.
        self._led_pos = data.site_xpos[ids.tx_led_site]
        self._led_mat = data.site_xmat[ids.tx_led_site]
        self._pd_pos = data.site_xpos[ids.rx_photodiode_site]
        self._pd_mat = data.site_xmat[ids.rx_photodiode_site]
        self._bs_mat = data.site_xmat[ids.rx_boresight_site]
        self._base_mat = data.xmat[ids.rx_base_body]
        self._ray_dir = np.zeros(3)
        self._ray_geom = np.zeros(1, dtype=np.int32)
        radius = scenario.channel.aperture_radius_m
        angles = np.arange(6) * (math.pi / 3)
        #: Aperture ray origins in the photodiode's (x, y) plane (m), centre excluded.
        self._ring = (0.75 * radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
                      if radius > 0 else np.zeros((0, 2)))
        self._ray_start = np.zeros(3)

    def _clear(self, start: np.ndarray, direction: np.ndarray, distance_m: float) -> bool:
        """True when nothing but the LED's lens is hit from ``start`` along ``direction``."""
        hit = mujoco.mj_ray(self.model, self.data, start, direction, BLOCKING_GROUPS, 1,
                            self.ids.rx_scan_body, self._ray_geom)
        return hit < 0 or self._ray_geom[0] == self.ids.tx_led_lens_geom or hit >= distance_m

    def line_of_sight(self, distance_m: float) -> bool:
        """The central ray, photodiode to LED (``_ray_dir`` set by :meth:`measure`)."""
        return self._clear(self._pd_pos, self._ray_dir, distance_m)

    def _aperture_clear(self, central: bool) -> float:
        """Fraction of the seven aperture rays that reach the LED."""
        pm, start, direction = self._pd_mat, self._ray_start, self._ray_dir
        clear = int(central)
        for dx, dy in self._ring:
            for i in range(3):  # point on the aperture: x and y axes of the photodiode site
                start[i] = self._pd_pos[i] + dx * pm[3 * i] + dy * pm[3 * i + 1]
            to_led = self._led_pos - start
            dist = math.sqrt(to_led @ to_led)
            direction[:] = to_led / dist
            clear += self._clear(start, direction, dist)
        return clear / 7.0

    def noise_variance(self, signal_v: float) -> float:
        """Variance of V_d's noise (V^2) at this signal level."""
        if self.link is None:
            return self.noise_std_v * self.noise_std_v
        return self.link.noise_variance_v2(signal_v)

    def measure(self, unit_noise: float, fading: float = 1.0) -> Measurement:
        """Read the geometry now; V_d is the signal times ``fading`` plus noise, ``unit_noise``
        (a standard normal draw) scaled to the noise model's standard deviation."""
        lp, pp, lm, pm, bm, rm = (self._led_pos, self._pd_pos, self._led_mat, self._pd_mat,
                                  self._bs_mat, self._base_mat)
        vx, vy, vz = lp[0] - pp[0], lp[1] - pp[1], lp[2] - pp[2]
        dist = math.sqrt(vx * vx + vy * vy + vz * vz)
        ex, ey, ez = vx / dist, vy / dist, vz / dist
        ray = self._ray_dir
        ray[0], ray[1], ray[2] = ex, ey, ez
        # z axes are the third columns of the row-major xmat.
        cos_theta = -(ex * lm[2] + ey * lm[5] + ez * lm[8])
        cos_off = ex * pm[2] + ey * pm[5] + ez * pm[8]
        # Line of sight and pointing axis in the gimbal base's frame (R^T v).
        lx = rm[0] * ex + rm[3] * ey + rm[6] * ez
        ly = rm[1] * ex + rm[4] * ey + rm[7] * ez
        lz = rm[2] * ex + rm[5] * ey + rm[8] * ez
        bx = rm[0] * bm[2] + rm[3] * bm[5] + rm[6] * bm[8]
        by = rm[1] * bm[2] + rm[4] * bm[5] + rm[7] * bm[8]
        bz = rm[2] * bm[2] + rm[5] * bm[5] + rm[8] * bm[8]
        pan = math.atan2(by, bx) - math.atan2(ly, lx)
        pan = (pan + math.pi) % (2.0 * math.pi) - math.pi
        tilt = math.atan2(bz, math.hypot(bx, by)) - math.atan2(lz, math.hypot(lx, ly))
        if cos_theta > 0.0:
            x1 = (self.gain * cos_theta**self.order * math.exp(-self.attenuation * dist)
                  / (dist * dist))
        else:
            x1 = 0.0
        central = self.line_of_sight(dist)
        clear = self._aperture_clear(central) if self._ring.size else float(central)
        los = clear > 0.0  # some of the aperture sees the LED
        signal = x1 * cos_off * clear * fading if cos_off >= self.cos_half_fov else 0.0
        std = self.noise_std_v if self.link is None else math.sqrt(self.noise_variance(signal))
        return Measurement(
            v_d=signal + std * unit_noise, signal_v=signal, x1=x1, distance_m=dist,
            theta_rad=math.acos(max(-1.0, min(1.0, cos_theta))),
            phi_pan_rad=pan, phi_tilt_rad=tilt,
            off_axis_rad=math.acos(max(-1.0, min(1.0, cos_off))), los=los,
            clear_fraction=clear,
        )
