"""Receiver optics: what fraction of the light arriving at the aperture reaches the detector.

Chosen by ``receiver.optics``. The light arrives from the LED at an off-axis angle psi to the
detector's optical axis (the photodiode site's z, scan included). Each kind gives a response
rho(psi), the detected power over the power an aperture facing the source would collect:

- ``"bare"`` (the paper's photodiode; default): rho = cos psi inside the field of view
  (psi <= fov/2), else 0 (eq. 4's cos phi: the projected area of the detector).
- ``"lens"``: a lens of focal length f images the source to a spot whose centre lies
  f tan(psi) from the optical axis on the focal plane; the detector is a disc of radius R
  there. The spot is a uniform disc of radius a (the blur circle, ``spot_diameter_m / 2``:
  defocus and aberrations), and rho = cos psi * (area of spot inside detector) / (spot area),
  the exact circle-circle overlap. Half field of view atan(R / f); the response falls from 1
  to 0 as the spot centre crosses [R - a, R + a], over one spot width, not as a step.
- ``"quadrant"``: the same lens and spot on a disc detector split in four by the site's x and
  y axes. Each quadrant's power is the spot's overlap with it. The pointing signals are the
  normalised differences of halves,

      qpd_pan = (P_{y>0} - P_{y<0}) / sum,   qpd_tilt = (P_{x<0} - P_{x>0}) / sum

  in [-1, 1] (signs so that qpd_pan has the sign of the pan misalignment phi and qpd_tilt
  that of tilt; the photodiode site has x down and y to the left at zero tilt, and the lens
  inverts the image). For a spot wholly on the detector the difference across a split line
  at distance s from the spot centre is exact:

      D(s) = (2 / pi) (asin(t) + t sqrt(1 - t^2)),   t = s / a clipped to [-1, 1]

  (the area of a circular segment), linear near 0 with slope 4 / (pi a) per metre of spot
  offset, i.e. 4 f / (pi a) per radian of pointing error, saturating at +-1 beyond
  psi = atan(a / f). For a spot that overlaps the detector's edge the halves are counted on a
  fixed 2048-point sunflower sampling of the spot (error about 1e-3).

The collecting area is pi (D/2)^2 with D = ``aperture_diameter_m`` (for ``bare`` the
photodiode's active area; by default the detector's own, ``receiver.detector``: the Hamamatsu
S1223-01's 3.6 mm square, or the S12023-10's 1 mm disc, as a disc of equal area). The lens
defaults are assumed values (docs/optics.md): a 12.7 mm (half-inch) f/1.6 lens, f = 20 mm,
a 2 mm detector (half field of view atan(1/20) = 2.86 deg), a 0.2 mm blur spot. Sources and
worked numbers: docs/optics.md.

Each kind is a class of :data:`RECEIVERS` with its own ``Config``; to add one, a module with
a :class:`ReceiverOptics` subclass and ``@RECEIVERS.register("name")``.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, ClassVar, NamedTuple

import numpy as np

from uwoc_mj.config import Invalid, Registry, param
from uwoc_mj.optics import receivers_native
from uwoc_mj.optics.detectors import ConcentratorConfig, concentrator_gain
from uwoc_mj.optics.photodetector import RECEIVER_FOV_HALF_ANGLE_DEG

#: S1223-01 photosensitive area (3.6 mm)^2 as the diameter of a disc of the same area (m).
BARE_APERTURE_DIAMETER_M = 2.0 * math.sqrt(3.6e-3 * 3.6e-3 / math.pi)

RECEIVERS = Registry("receiver optics", doc="bare photodiode (the paper's), lens-coupled, or "
                     "quadrant detector (docs/optics.md)")

_SUNFLOWER_N = 2048

#: The index of the medium the detector sits in, where the lens forms its image: air (a
#: photodiode's chip in its can, behind its window, in a dry housing; docs/optics.md, "Optics
#: no lens can be").
DETECTOR_MEDIUM_INDEX = 1.0


def min_f_number(water_index: float, image_index: float = DETECTOR_MEDIUM_INDEX) -> float:
    """The fastest lens, f / D at least n_w / (2 n_i). With f the focal length that maps the
    in-water angle psi to f tan psi on the detector (the front focal length: n_w over the
    lens's power), the image-side numerical aperture is n_w D / (2 f) (Lagrange's
    invariant); Abbe's sine condition makes it n_i sin u' <= n_i, the index of the medium
    the image forms in. The detector in air: n_w / 2 (0.671 at 520 nm), whether the lens is
    in air behind a flat port (its own f-number in air at least 0.5, f = n_w times its focal
    length in air) or wet in front of the detector's can."""
    return water_index / (2.0 * image_index)


#: The Airy disc's first dark ring, diameter 2.44 lambda N for a lens of working f-number N.
AIRY_DIAMETER_PER_LAMBDA_N = 2.44


def diffraction_spot_m(focal_length_m: float, aperture_diameter_m: float,
                       wavelength_nm: float, water_index: float) -> float:
    """The smallest blur spot a lens can make (m): the Airy disc's first dark ring, of
    diameter 1.22 lambda_0 / NA_i with the image-side NA n_w D / (2 f), i.e.
    2.44 lambda_0 f / (n_w D), whatever the medium behind the lens (its index cancels)."""
    return (AIRY_DIAMETER_PER_LAMBDA_N * wavelength_nm * 1e-9 * focal_length_m
            / (water_index * aperture_diameter_m))


def _sunflower(n: int) -> np.ndarray:
    """n points spread uniformly over the unit disc (Vogel's spiral), shape (n, 2)."""
    k = np.arange(n) + 0.5
    r = np.sqrt(k / n)
    angle = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(angle), r * np.sin(angle)], axis=1)


_UNIT_DISC = _sunflower(_SUNFLOWER_N)


def disc_overlap_fraction(offset_m: float, spot_radius_m: float, detector_radius_m: float) -> float:
    """Fraction of a uniform disc spot (radius a, centre ``offset_m`` from the detector centre)
    that falls on a disc detector of radius R: the circle-circle intersection area / (pi a^2)."""
    s, a, r = abs(offset_m), spot_radius_m, detector_radius_m
    if s >= a + r:
        return 0.0
    if s <= abs(r - a):
        return 1.0 if a <= r else (r * r) / (a * a)
    alpha = math.acos(max(-1.0, min(1.0, (s * s + a * a - r * r) / (2.0 * s * a))))
    beta = math.acos(max(-1.0, min(1.0, (s * s + r * r - a * a) / (2.0 * s * r))))
    kite = 0.5 * math.sqrt(max(0.0, (-s + a + r) * (s + a - r) * (s - a + r) * (s + a + r)))
    return (a * a * alpha + r * r * beta - kite) / (math.pi * a * a)


def half_difference(offset_m: float, spot_radius_m: float) -> float:
    """D(s): (area of the spot beyond a line at ``offset_m`` from its centre, on the side the
    centre is) minus (the rest), over the spot area; the quadrant split of a whole spot."""
    t = max(-1.0, min(1.0, offset_m / spot_radius_m))
    return (2.0 / math.pi) * (math.asin(t) + t * math.sqrt(1.0 - t * t))


def quadrant_reading(a: float, r: float, vz: float, cx: float, cy: float, offset: float
                     ) -> tuple[float, float, float]:
    """(rho, qpd_pan, qpd_tilt) of a spot of radius ``a`` centred (cx, cy) on the focal
    plane, ``offset`` (m) from the centre of a quadrant detector of radius ``r``, for light
    whose direction has z component ``vz``: the half differences exact for a whole spot, else
    counted on the sunflower sample; (rho, nan, nan) when no light is on the detector. The
    Python reference of ``receivers.c``'s ``quadrant``."""
    rho = vz * disc_overlap_fraction(offset, a, r)
    if rho <= 0.0:
        return rho, math.nan, math.nan
    if offset + a <= r:  # whole spot on the detector: exact half differences
        return rho, half_difference(cy, a), -half_difference(cx, a)
    pts = _UNIT_DISC * a + (cx, cy)
    on = (pts[:, 0] ** 2 + pts[:, 1] ** 2) <= r * r
    n_on = int(on.sum())
    if n_on == 0:
        # A sliver of the spot, under one sample point's share of it (1 / _SUNFLOWER_N), on
        # the detector: it lies at the detector's edge nearest the spot's centre, r (cx, cy) /
        # offset, and the differences are that point's signs (the limit of the exact ones as
        # the sliver shrinks), not 0, which read as a centred spot: a quadrant receiver 1.4
        # half fields of view off a bright transmitter read (0, 0) there every period and its
        # tracker held the gimbal still, sure it was aligned (zoo case 78 with the servo
        # uncompensated; docs/history/zoo.md, "The quadrant's sliver").
        return (rho, float((cy > 0.0) - (cy < 0.0)), -float((cx > 0.0) - (cx < 0.0)))
    return (rho, float(np.sign(pts[on, 1]).sum()) / n_on,
            -float(np.sign(pts[on, 0]).sum()) / n_on)


#: receivers.c compiled (receivers_native.py), or None: the Python above, the same numbers.
_NATIVE = receivers_native.module(_UNIT_DISC)
_overlap = disc_overlap_fraction if _NATIVE is None else _NATIVE.overlap
_quadrant_reading = quadrant_reading if _NATIVE is None else _NATIVE.quadrant


class Response(NamedTuple):
    """One reading of the receiver optics: rho and, for a quadrant detector, its signals. A
    NamedTuple: made once a control period or more (a quadrant tracker's response asks too),
    and cheaper to make than a frozen dataclass (docs/performance.md)."""

    fraction: float  # rho(psi): detected over facing-aperture power
    qpd_pan: float  # normalised differences (nan unless quadrant)
    qpd_tilt: float
    quadrants: tuple[float, float, float, float]  # (y+x-, y+x+, y-x+, y-x-) shares of fraction


class ReceiverOptics(abc.ABC):
    """Response of one receiver (a kind of :data:`RECEIVERS`), from the line of sight in the
    detector's frame: ``respond(vx, vy, vz)`` with (vx, vy, vz) the unit vector to the LED in
    the photodiode site's frame (z the optical axis). Built as ``cls(config)``.

    The family's interface (:data:`RECEIVERS` checks it when a kind registers): a kind's class
    has every member below; a subclass writes ``respond`` and sets ``half_fov_rad``."""

    #: The kind's keys (a frozen dataclass with at least ``aperture_diameter_m``, m).
    Config: ClassVar[type]
    #: Whether the detector is split in quadrants (qpd_pan, qpd_tilt are measured).
    has_quadrants = False
    #: The kind's config; the collecting area (m^2); the half field of view (rad).
    config: Any
    aperture_area_m2: float
    half_fov_rad: float

    def __init__(self, config) -> None:
        self.config = config
        self.aperture_area_m2 = math.pi * (config.aperture_diameter_m / 2.0) ** 2

    def aligned_fraction(self) -> float:
        """rho(0): 1, or (R/a)^2 for a lens whose blur spot is larger than its detector."""
        return self.respond(0.0, 0.0, 1.0).fraction

    @abc.abstractmethod
    def respond(self, vx: float, vy: float, vz: float) -> Response:
        """rho and the quadrant signals for the unit vector (vx, vy, vz) to the source in
        the photodiode site's frame (z the optical axis)."""

    def compiled_cuts(self, aligned: float, step_deg: float
                      ) -> tuple[Callable | None, ...] | None:
        """The pan cut's responses compiled, or None (then ``sim/pointing.py`` evaluates
        :meth:`respond`): (rho(theta) / ``aligned``, its central difference over +-``step_deg``
        per degree, qpd_pan(e), its central difference over +-``step_deg`` per radian), theta
        in degrees and e in radians, the same values as ``respond(0, sin theta, cos theta)``
        and ``respond(0, -sin e, cos e)``; None for a member the kind does not measure."""
        return None

    def concentrator_gain(self, water_index: float) -> float:
        """Gain of a concentrator in front of the detector, in water of this absolute index
        unless its config names its own (1: none; a lens receiver's lens is its
        concentrator)."""
        return 1.0

    def ambient_scale(self) -> float:
        """What of ``channel.ambient_w_m2`` (given for a 30 deg half field of view) this
        receiver's field of view collects: a radiance-limited background scales as
        sin^2(half field of view)."""
        return (math.sin(min(self.half_fov_rad, math.pi / 2))
                / math.sin(math.radians(RECEIVER_FOV_HALF_ANGLE_DEG))) ** 2


RECEIVERS.contract = ReceiverOptics


@RECEIVERS.register("bare")
class BarePhotodiode(ReceiverOptics):
    """The paper's photodiode: rho = cos(psi) inside the field of view, else 0 (eq. 4); an
    optional ideal concentrator in front of it."""

    @dataclass(frozen=True)
    class Config:
        aperture_diameter_m: float | None = param(
            None, lo=1e-4, hi=1.0, unset="the detector's active area",
            doc="collecting aperture (bare: the photodiode's active area as a disc)")
        fov_deg: float = param(60.0, lo=0.1, hi=180.0, doc="full field of view of the "
                               "photodiode")
        concentrator: ConcentratorConfig | None = param(
            None, unset="none", doc="an ideal concentrator in front of the photodiode")

    def __init__(self, config: Config) -> None:
        super().__init__(config)
        half = math.radians(config.fov_deg) / 2.0
        if config.concentrator is not None:  # its acceptance bounds the field of view
            half = min(half, math.radians(config.concentrator.half_angle_deg))
        self.half_fov_rad = half
        self.cos_half_fov = math.cos(self.half_fov_rad)

    def respond(self, vx: float, vy: float, vz: float) -> Response:
        nan = math.nan
        rho = vz if vz >= self.cos_half_fov else 0.0
        return Response(rho, nan, nan, (nan,) * 4)

    def concentrator_gain(self, water_index: float) -> float:
        c = self.config.concentrator
        if c is None:
            return 1.0
        outer = water_index if c.water_index is None else c.water_index
        return concentrator_gain(c.index, c.half_angle_deg, outer_index=outer)


@RECEIVERS.register("lens")
class LensReceiver(ReceiverOptics):
    """A lens of focal length f imaging the source to a blur spot on a disc detector."""

    @dataclass(frozen=True)
    class Config:
        aperture_diameter_m: float = param(
            0.0127, lo=1e-4, hi=1.0, doc="collecting aperture (assumed: a 12.7 mm f/1.6 lens)")
        focal_length_m: float = param(0.02, lo=1e-3, hi=1.0, doc="focal length of the lens")
        detector_diameter_m: float = param(0.002, lo=1e-5, hi=0.1,
                                           doc="detector disc at the focus")
        spot_diameter_m: float = param(0.0002, lo=1e-6, hi=0.05,
                                       doc="blur spot (defocus) on the detector")

        def validate(self) -> None:
            if self.detector_diameter_m > self.aperture_diameter_m:
                raise Invalid("detector_diameter_m", "expected at most the aperture "
                              f"(aperture_diameter_m = {self.aperture_diameter_m} m), got "
                              f"{self.detector_diameter_m} m")

    def __init__(self, config: Config) -> None:
        super().__init__(config)
        self.focal_m = float(config.focal_length_m)
        self.detector_radius_m = float(config.detector_diameter_m) / 2.0
        self.spot_radius_m = float(config.spot_diameter_m) / 2.0
        self.half_fov_rad = math.atan(self.detector_radius_m / self.focal_m)
        self.cos_half_fov = math.cos(self.half_fov_rad)

    def _spot(self, vx: float, vy: float, vz: float) -> tuple[float, float, float, float]:
        """(rho, spot centre x, y on the focal plane, its offset); the lens inverts."""
        cx, cy = -self.focal_m * vx / vz, -self.focal_m * vy / vz
        offset = math.hypot(cx, cy)
        return vz * _overlap(offset, self.spot_radius_m, self.detector_radius_m), cx, cy, offset

    def compiled_cuts(self, aligned: float, step_deg: float
                      ) -> tuple[Callable | None, ...] | None:
        if _NATIVE is None:
            return None
        lens = (self.focal_m, self.spot_radius_m, self.detector_radius_m)
        return (partial(_NATIVE.lens_cut, *lens, aligned),
                partial(_NATIVE.lens_cut_slope, *lens, aligned, step_deg), None, None)

    def respond(self, vx: float, vy: float, vz: float) -> Response:
        nan = math.nan
        if vz <= 0.0:
            return Response(0.0, nan, nan, (0.0,) * 4)
        rho = self._spot(vx, vy, vz)[0]
        return Response(rho, nan, nan, (nan,) * 4)


@RECEIVERS.register("quadrant")
class QuadrantDetector(LensReceiver):
    """The same lens on a disc detector split in four: normalised differences of halves."""

    has_quadrants = True

    @dataclass(frozen=True)
    class Config(LensReceiver.Config):
        def validate(self) -> None:
            super().validate()
            if self.spot_diameter_m >= self.detector_diameter_m:
                raise Invalid("spot_diameter_m", "expected a spot smaller than the quadrant "
                              f"detector (detector_diameter_m = {self.detector_diameter_m} m), "
                              f"got {self.spot_diameter_m} m")

    @property
    def qpd_slope_per_rad(self) -> float:
        """d qpd / d psi at alignment for a quadrant detector: 4 f / (pi a)."""
        return 4.0 * self.focal_m / (math.pi * self.spot_radius_m)

    def compiled_cuts(self, aligned: float, step_deg: float
                      ) -> tuple[Callable | None, ...] | None:
        cuts = super().compiled_cuts(aligned, step_deg)
        if cuts is None:
            return None
        lens = (self.focal_m, self.spot_radius_m, self.detector_radius_m)
        return (*cuts[:2], partial(_NATIVE.qpd_cut, *lens),
                partial(_NATIVE.qpd_cut_slope, *lens, math.radians(step_deg)))

    def respond(self, vx: float, vy: float, vz: float) -> Response:
        if _NATIVE is not None:  # receivers.c: _respond_python's operations, the same bits
            return Response(*_NATIVE.quadrant_respond(
                self.focal_m, self.spot_radius_m, self.detector_radius_m, vx, vy, vz))
        return self._respond_python(vx, vy, vz)

    def _respond_python(self, vx: float, vy: float, vz: float) -> Response:
        """:meth:`respond` in Python floats (the halves' split by ``_quadrant_reading``):
        the reference of the compiled one (tests/test_receivers_native.py)."""
        nan = math.nan
        if vz <= 0.0:
            return Response(0.0, nan, nan, (0.0,) * 4)
        cx, cy = -self.focal_m * vx / vz, -self.focal_m * vy / vz
        rho, d_pan, d_tilt = _quadrant_reading(self.spot_radius_m, self.detector_radius_m, vz,
                                               cx, cy, math.hypot(cx, cy))
        if rho <= 0.0:
            return Response(0.0, nan, nan, (0.0,) * 4)
        # Quadrant shares: the halves are exact; the split within a half is the product rule.
        yp, xm = (1.0 + d_pan) / 2.0, (1.0 + d_tilt) / 2.0
        ym, xp = 1.0 - yp, 1.0 - xm
        return Response(rho, d_pan, d_tilt,  # a tuple written out: this runs 6-9 times a tick
                        (rho * (yp * xm), rho * (yp * xp), rho * (ym * xp), rho * (ym * xm)))


def make_receiver(config, detector_area_m2: float = BARE_APERTURE_DIAMETER_M**2 * math.pi / 4
                  ) -> ReceiverOptics:
    """The receiver optics of kind ``config`` (a registered kind's Config); an aperture left
    unset is the detector's active area ``detector_area_m2`` as a disc."""
    if getattr(config, "aperture_diameter_m", 0.0) is None:
        config = dataclasses.replace(
            config, aperture_diameter_m=2.0 * math.sqrt(detector_area_m2 / math.pi))
    return RECEIVERS.of(config)(config)
