"""The optical channel: the only code that turns MuJoCo state into a measurement.

Each control period, from the sites ``tx_led`` (z = emission axis), ``rx_photodiode`` (z =
optical axis, scan included) and ``rx_boresight`` (the gimbal's pointing axis, scan excluded):

- d: distance from the photodiode to the LED (m);
- theta: emission angle, between the LED's axis and the line from the LED to the photodiode;
- phi (pan, tilt): signed misalignment of the pointing axis, in the gimbal base's frame:
  azimuth (elevation) of the pointing axis minus that of the line to the LED; positive pan
  turns the pointing axis counter-clockwise about the base's z;
- the photodiode's own off-axis angle psi (with the scan), and the line to the LED in the
  photodiode's frame, which set the receiver optics' response rho (``receivers.py``).

The signal is eq. 4 with the beam's angular pattern (``beams.py``; the paper's LED:
cos^m(theta), m = -ln 2 / ln cos(Phi_1/2)) and the signal chain's gain (``chains.py``):

    x1  = gain pattern(theta) e^{-c d} / d^2          (eq. 5, ground truth, V)
    V_d = x1 rho(psi) clear h + v

With the paper's chain (``channel.model = "paper"``, default) the gain is C_p and v ~ N(0,
R_sys); with the paper's bare photodiode rho = cos(psi) inside the field of view, else 0:
exactly eq. 4. The physical chain measures the optical power P on the detector
(``link.py``) through a photocurrent, a transimpedance amplifier and an ADC; x1 is then the
aligned detector voltage. A quadrant detector gives four such voltages (each with its own
noise): V_d is their sum, and qpd_pan, qpd_tilt their normalised differences. Every model
also reports the noise-free optical power P (W) and the pointing loss 10 log10(rho(0) /
rho(psi)) in dB (the scan counts as loss), capped at :data:`POINTING_LOSS_CAP_DB`.

Line of sight: ``mj_ray`` from the photodiode towards the LED over every geom group but 2
(decorative), static geoms included, excluding the photodiode's own body; the link is clear
when the first geom hit is the LED's lens (or nothing short of the LED) and no bubble
(analytic ray-sphere tests, ``bubbles.py``: bubbles are not in the MuJoCo model). With
``channel.aperture_radius_m`` > 0, six more rays leave points of the aperture (a ring at 3/4
of its radius) for the source (those clear of geoms are tested against the bubbles
together), and the signal is scaled by the fraction ``clear`` of the seven that are clear: a
bubble smaller than the aperture dims the link instead of cutting it. The source has an
aperture too (``Beam.source_radius_m``: the LED's emitting optic, the laser's waist): ring ray
i ends at the LED plus k times ring point i's offset from the aperture's centre, k = source
radius / aperture radius, so the rays run side by side from one aperture to the other and a
bubble next to the source blocks its share of them, not all six. The seven weigh the same; a
Gaussian waist's ring lies where its profile puts the seven equal points
(``Beam.source_ring_share``, 0.66 w0; a uniform emitter's at 3/4 of its radius).
Turbulence multiplies the signal by a fading factor h (turbulence.py), limited so that the
aperture never collects more than the whole beam after the water: with f the fraction of the
beam's power the aperture collects unfaded, h is applied as min(h, 1 / f) (fading redistributes
the beam's power across its cross-section; it does not make light). The cap binds only for a
beam that the aperture nearly swallows (f h > 1), never for an LED's f ~ 1e-6; where it binds,
the mean of the applied factor is below 1 (the light the draw would have added is not there).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from uwoc_mj.optics import beams, channel_native
from uwoc_mj.optics.beams import GaussianBeam, LambertianBeam
from uwoc_mj.optics.bubbles import segment_hits_spheres, segments_hit_spheres
from uwoc_mj.optics.chains import (
    AGC_HOLD_SIGMAS,
    AGC_RANGE_V_A,
    AGC_TARGET,
    PaperChain,
    PhysicalChain,
    SignalChain,
)
from uwoc_mj.optics.link import Link
from uwoc_mj.optics.receivers import Response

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
    received_power_w: float  # noise-free optical power on the detector (W)
    pointing_loss_db: float  # 10 log10(rho(0) / rho(psi)), capped
    qpd_pan: float  # quadrant detector's normalised differences (nan unless quadrant)
    qpd_tilt: float
    saturated: bool  # the pointing chain clipped this sample
    gain_v_a: float  # the pointing chain's transimpedance for it (nan: none)
    fading: float = 1.0  # the turbulent fading factor applied, min(h, 1 / f)


class Geometry(NamedTuple):
    """What :meth:`Channel.geometry` reads of the geometry, before the light and the chain."""

    distance_m: float
    cos_theta: float  # of the emission angle
    cos_off: float  # of the photodiode's off-axis angle, scan included
    phi_pan_rad: float
    phi_tilt_rad: float
    response: Response  # the receiver optics' (receivers.py)
    clear_fraction: float


def native_geometry():
    """channel.c's ``geometry`` (``channel_native.py``), or None when it is not built: the
    channel then computes it in Python, the same numbers."""
    found = channel_native.module()
    return None if found is None else found.geometry


#: A NamedTuple from the tuple of its fields in order, without NamedTuple's Python __new__.
_new = tuple.__new__

#: Each aperture ray's bit in the mask of those clear of geoms (channel.c).
_RAY_BITS = tuple(1 << i for i in range(7))

#: Pointing loss reported when the detector sees none of the light (the LED outside its field
#: of view); beyond this the link is out whatever the power budget.
POINTING_LOSS_CAP_DB = 60.0
_CAP_RATIO = 10.0 ** (-POINTING_LOSS_CAP_DB / 10.0)


#: What the compiled measurement (channel.c's ``uwoc_channel_measure``) does in these methods'
#: place, as their classes define them when the module was imported: the beams' patterns
#: (the paper's LED's, the Gaussian beam's with its radius and ``gaussian.fraction_on_disc``)
#: and the chains' reads (the paper's; the physical chain's with its automatic gain, its
#: sample and its ADC); a replaced one, on the class or the object, keeps the Python's
#: measurement (:func:`_own_methods`).
_BEAM_METHODS = {
    LambertianBeam: {name: getattr(LambertianBeam, name)
                     for name in ("pattern", "effective_pattern")},
    GaussianBeam: {name: getattr(GaussianBeam, name)
                   for name in ("pattern", "effective_pattern", "beam_radius_m")},
}
_CHAIN_METHODS = {
    PaperChain: {name: getattr(PaperChain, name) for name in ("read", "noise_variance")},
    PhysicalChain: {name: getattr(PhysicalChain, name) for name in (
        "read", "read_quadrants", "_read_quadrants_python", "_settle", "_set_gain", "_sample",
        "digitise", "noise_std_v", "channel_noise_variance_v2", "_clipped")},
}
#: The Gaussian beam's disc fraction as ``beams.py`` calls it (replaced there: the Python's).
_FRACTION_ON_DISC = beams.fraction_on_disc


def _chndtr():
    """scipy.special's ``chndtr`` for doubles as ``cython_special`` exports it (the function
    its ufunc calls, bit for bit), for the compiled Gaussian beam; None without it."""
    found = channel_native.module()
    try:
        from scipy.special import cython_special
    except ImportError:
        return None
    capsule = getattr(cython_special, "__pyx_capi__", {}).get("__pyx_fuse_0chndtr")
    usable = getattr(found, "chndtr_usable", None)
    return capsule if capsule is not None and usable is not None and usable(capsule) else None


def _own_methods(obj, methods: dict) -> bool:
    """Whether ``obj``'s ``methods`` (names to functions) are its class's and those
    functions still (``tracking/supervisor.py``'s ``as_defined``, which optics may not
    import)."""
    own, cls = vars(obj), type(obj)
    return all(getattr(cls, name, None) is f and name not in own for name, f in methods.items())


class ChannelIds(Protocol):
    """The model ids the channel reads (``sim.world.Ids`` has them, resolved once by name)."""

    tx_led_site: int
    tx_led_lens_geom: int
    rx_photodiode_site: int
    rx_boresight_site: int
    rx_base_body: int
    rx_scan_body: int


class Channel:
    """Eq. 4 on the live geometry of one world: ``link`` (beam, optics, data detector) read
    through ``chain``, in water of attenuation ``attenuation_per_m``; ``aperture_radius_m``
    > 0 casts seven rays over the aperture."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, ids: ChannelIds,
                 link: Link, chain: SignalChain, *, attenuation_per_m: float,
                 aperture_radius_m: float = 0.0, source_radius_m: float = 0.0,
                 source_ring_share: float = beams.UNIFORM_RING_SHARE) -> None:
        self.model, self.data, self.ids = model, data, ids
        self.attenuation = attenuation_per_m
        self.link, self.chain = link, chain
        self.beam, self.optics = link.beam, link.optics
        self.rho_aligned = self.optics.aligned_fraction()
        self.quadrant = self.optics.has_quadrants
        #: Volts of x1 per unit of pattern e^{-cd} / d^2.
        self.gain = chain.gain_v
        #: The radius the beam is integrated over (the aperture, or a concentrator's entrance).
        self._collect_radius = link.collecting_radius_m
        #: The beam's fraction f on that entrance per unit of effective pattern / d^2:
        #: I(0) pi a^2 / P_t (the fading cap, module docstring).
        self._fraction_per_unit = (self.beam.on_axis_intensity_w_sr * math.pi
                                   * self._collect_radius ** 2 / self.beam.power_w)
        self._point = chain.point_receiver
        self._watts_per_unit = link.watts_per_unit
        # Views into MjData rows: stable for the data's lifetime, so resolved once.
        self._led_pos = data.site_xpos[ids.tx_led_site]
        self._led_mat = data.site_xmat[ids.tx_led_site]
        self._pd_pos = data.site_xpos[ids.rx_photodiode_site]
        self._pd_mat = data.site_xmat[ids.rx_photodiode_site]
        self._bs_mat = data.site_xmat[ids.rx_boresight_site]
        self._base_mat = data.xmat[ids.rx_base_body]
        self._ray_dir = np.zeros(3)
        #: The compiled geometry and its arguments (channel.c: the same numbers, bit for bit).
        self._native_geometry = native_geometry()
        self._native_args = (data.site_xpos, data.site_xmat, data.xmat, self._ray_dir,
                             ids.tx_led_site, ids.rx_photodiode_site, ids.rx_boresight_site,
                             ids.rx_base_body)
        self._ray_geom = np.zeros(1, dtype=np.int32)
        radius = aperture_radius_m
        angles = np.arange(6) * (math.pi / 3)
        #: Aperture ray origins in the photodiode's (x, y) plane (m), centre excluded.
        share = beams.UNIFORM_RING_SHARE
        self._ring = (share * radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
                      if radius > 0 else np.zeros((0, 2)))
        self._ring_radius_m = share * radius
        #: The ring's points' offsets scaled to the source's aperture, where the ring's rays
        #: end: ray i from ring point p_i to the LED plus k (p_i - the aperture's centre),
        #: k = the source's ring / the aperture's (0: all end at the LED's point): the source
        #: radius / the aperture radius for a uniform emitter (the factor exactly 1), a
        #: Gaussian waist's ring at its own share of w0 (``Beam.source_ring_share``).
        self._source_scale = ((source_ring_share / share) * source_radius_m / radius
                              if radius > 0 else 0.0)
        #: How far from the central line an aperture ray may pass: the ring's radius at the
        #: aperture, k times it at the source, straight between (the bubbles' cull).
        self._reach_radius_m = max(1.0, self._source_scale) * self._ring_radius_m
        #: The aperture rays' starts, unit directions (7, 3) and lengths (7,) (m), centre first.
        self._rays = (np.zeros((7, 3)), np.zeros((7, 3)), np.zeros(7))
        #: Each ray's start and direction rows (views, for mj_ray).
        self._ray_rows = [(self._rays[0][i], self._rays[1][i]) for i in range(7)]
        #: The compiled aperture rays and bubble test (channel.c), or None.
        self._native = channel_native.module()
        #: Their array arguments that stay the same (site_xpos, site_xmat, the line to the
        #: LED, the ring, the rays' starts, directions and lengths), buffers held for the
        #: channel's life (``channel_native.held``: the arrays themselves without the build).
        self._aperture_args = channel_native.held(
            (data.site_xpos, False), (data.site_xmat, False), (self._ray_dir, False),
            (self._ring, False), *((a, True) for a in self._rays))
        #: Bubbles the rays are tested against (centres (n, 3), radii (n,)); set by the loop.
        self.spheres: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 3)), np.zeros(0))
        #: The geometry and the central ray's cast in one call, and the aperture's rays'
        #: casts in another (channel_native.sight: MuJoCo's mj_ray from C), or None.
        self._sight = self._rays_clear = None
        sight = channel_native.sight(model, data, self._ray_dir, BLOCKING_GROUPS, ids,
                                     casts=radius <= 0)
        if sight is not None:
            self._sight, self._rays_clear = sight
        #: :meth:`measure`'s arithmetic after the geometry in one call (channel.c) for the
        #: paper's or the physical chain on the paper's LED or a Gaussian beam as their
        #: classes define them, or None.
        self._measure_native = self._bind_measure()

    def _bind_measure(self):
        """``measure(distance, cos theta, cos off-axis, pan, tilt, fraction, clear, fading,
        unit noise[, the quadrants' shares, their unit noises])`` -> the :class:`Measurement`
        :meth:`measure` computes from them (None where Python would raise, or would take the
        Gaussian beam's far tail), bound to this channel's constants, read once: the beam's
        (the paper's LED's order, or the Gaussian beam's divergence, waist and jitter), this
        channel's path and gains, the chain's noise (the paper's R_sys or detector terms; the
        physical chain's gain control, noise terms and ADC: its gain's state it reads and
        writes on the chain itself, as the Python does); or None where it does not stand in:
        not built, a beam or chain of another kind (a subclass too), a method of theirs
        replaced, a quadrant detector behind the paper's chain, a Gaussian beam without
        scipy's compiled ``chndtr``."""
        found = channel_native.module()
        beam, chain = self.beam, self.chain
        beam_methods = _BEAM_METHODS.get(type(beam))
        chain_methods = _CHAIN_METHODS.get(type(chain))
        physical = type(chain) is PhysicalChain
        if (getattr(found, "chndtr_usable", None) is None or beam_methods is None
                or chain_methods is None or (self.quadrant and not physical)
                or not _own_methods(beam, beam_methods)
                or not _own_methods(chain, chain_methods)):
            return None
        gaussian = type(beam) is GaussianBeam
        chndtr = None
        if gaussian:
            chndtr = _chndtr()
            if chndtr is None or beams.fraction_on_disc is not _FRACTION_ON_DISC:
                return None
        paper = chain if not physical else None
        lo, hi = AGC_RANGE_V_A
        constants = (
            beam.order if not gaussian else 0.0, self.attenuation, self.gain,
            self._collect_radius, self._fraction_per_unit, self._watts_per_unit,
            self.rho_aligned,
            *((paper.noise_std_v, float(paper.detector_noise), paper.volts_per_watt,
               paper._shot_a2_per_w_hz, paper._bandwidth_hz, paper._background_a2,
               paper._dark_a2, paper._thermal_a2, paper._volts_per_amp) if paper is not None
              else (0.0,) * 9),
            float(self._point), _CAP_RATIO, POINTING_LOSS_CAP_DB, float(chain.saturated),
            chain.gain_v_a,
            # the beam: 0 the paper's LED, 1 Gaussian (tan, tan^2 of the divergence, w0^2,
            # the jitter's 4 sigma^2)
            float(gaussian),
            *((beam._tan_div, beam._tan2_div, beam._w0_2, beam._jitter2) if gaussian
              else (0.0,) * 4),
            # the chain: 0 the paper's, 1 physical on one detector, 2 on a quadrant detector
            0.0 if not physical else 2.0 if self.quadrant else 1.0,
            *((float(chain.auto), chain._amps_per_watt, chain.full_scale_v, chain._settled,
               AGC_TARGET, lo, hi, chain.lsb_v, chain._i_var_shot, chain._thermal_z1,
               chain._i_var_slope, chain._quantisation_v2, float(chain.channels), chain.z_ref,
               AGC_HOLD_SIGMAS, chain.volts_per_watt) if physical else (0.0,) * 16))
        return functools.partial(found.measure, found.measure_bind(
            Measurement, constants, chain if physical else None, chndtr))

    def _clear(self, start: np.ndarray, direction: np.ndarray, distance_m: float) -> bool:
        """True when nothing but the LED's lens is hit from ``start`` along ``direction``:
        no geom (``mj_ray``) and no bubble (``bubbles.segment_hits_spheres``)."""
        if not self._geoms_clear(start, direction, distance_m):
            return False
        centres, radii = self.spheres
        return not (radii.size and segment_hits_spheres(start, direction, distance_m, centres,
                                                        radii))

    def line_of_sight(self, distance_m: float) -> bool:
        """The central ray, photodiode to LED (``_ray_dir`` set by :meth:`measure`)."""
        return self._clear(self._pd_pos, self._ray_dir, distance_m)

    def _geoms_clear(self, start: np.ndarray, direction: np.ndarray, distance_m: float) -> bool:
        """No geom but the LED's lens (``mj_ray``) from ``start`` along ``direction``."""
        hit = mujoco.mj_ray(self.model, self.data, start, direction, BLOCKING_GROUPS, 1,
                            self.ids.rx_scan_body, self._ray_geom)
        return hit < 0 or self._ray_geom[0] == self.ids.tx_led_lens_geom or hit >= distance_m

    def _aperture_clear(self, distance_m: float) -> float:
        """Fraction of the seven aperture rays (the central one, ``_ray_dir``, and the ring)
        that reach the LED: each cast with ``mj_ray``, then those clear of geoms tested
        against the bubbles near the beam (channel.c; :meth:`_aperture_clear_python` is its
        reference, the same fraction)."""
        native = self._native
        if native is None:
            return self._aperture_clear_python(distance_m)
        # MjData's site_xpos, site_xmat, the line to the LED, the ring and the seven rays
        site_xpos, site_xmat, ray, ring, starts, directions, lengths = self._aperture_args
        ids = self.ids
        reach = native.aperture_rays(site_xpos, site_xmat, ids.rx_photodiode_site,
                                     ids.tx_led_site, ray, distance_m, ring, starts,
                                     directions, lengths, self._source_scale)
        if self._rays_clear is not None:  # the seven casts from C (channel_native.sight)
            clear = self._rays_clear(starts, directions, lengths)
        else:
            model, d, geom = self.model, self.data, self._ray_geom
            lens, body, ray = ids.tx_led_lens_geom, ids.rx_scan_body, mujoco.mj_ray
            clear = 0
            for bit, (start, direction), length in zip(_RAY_BITS, self._ray_rows, reach,
                                                       strict=True):
                hit = ray(model, d, start, direction, BLOCKING_GROUPS, 1, body, geom)
                if hit < 0 or geom[0] == lens or hit >= length:
                    clear |= bit
        centres, radii = self.spheres
        return native.aperture_unblocked(starts, directions, lengths, clear, centres, radii,
                                         site_xpos, ids.rx_photodiode_site, ray, distance_m,
                                         self._reach_radius_m) / 7.0

    def _aperture_clear_python(self, distance_m: float) -> float:
        """The reference of :meth:`_aperture_clear`: the rays in numpy, every ray cast with
        ``mj_ray``, those clear of geoms tested against every bubble near the beam together
        (``bubbles.segments_hit_spheres``)."""
        pm, rays = self._pd_mat, self._rays
        # Points on the aperture: along the x and y axes of the photodiode site.
        starts, directions, lengths = rays
        starts[0] = self._pd_pos
        directions[0] = self._ray_dir
        lengths[0] = distance_m
        ring = self._ring
        starts[1:] = (self._pd_pos + ring[:, 0:1] * pm[0::3][None, :]
                      + ring[:, 1:2] * pm[1::3][None, :])
        k = self._source_scale
        # each ring ray ends on the source's aperture: the LED plus k times its offset
        to_led = ((self._led_pos + k * (starts[1:] - self._pd_pos)) - starts[1:] if k > 0.0
                  else self._led_pos - starts[1:])
        lengths[1:] = np.sqrt(np.einsum("ij,ij->i", to_led, to_led))
        directions[1:] = to_led / lengths[1:, None]
        clear = [self._geoms_clear(starts[i], directions[i], float(lengths[i]))
                 for i in range(7)]
        centres, radii = self._near_beam(distance_m)
        if radii.size and any(clear):
            lit = np.flatnonzero(clear)
            blocked = segments_hit_spheres(starts[lit], directions[lit], lengths[lit],
                                           centres, radii)
            return (len(lit) - int(np.count_nonzero(blocked))) / 7.0
        return sum(clear) / 7.0

    def _near_beam(self, distance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """The bubbles that may meet an aperture ray: every point of a ray lies within the
        larger of the ring's radius and the source's ring's of the central ray (they start
        the one apart and end the other apart, at the source's aperture), so a sphere
        farther than its radius plus that from the central line, or beyond its ends, meets
        none."""
        centres, radii = self.spheres
        if radii.size == 0:
            return centres, radii
        reach = float(radii.max()) + self._reach_radius_m + 1e-9
        w = centres - self._pd_pos
        t = w @ self._ray_dir
        near = (np.einsum("ij,ij->i", w, w) - t * t <= reach * reach) & (np.abs(
            t - 0.5 * distance_m) <= 0.5 * distance_m + reach)
        return centres[near], radii[near]

    def sees_as(self, other: Channel) -> bool:
        """Whether ``other`` meets the geometry as this channel does (the same sites and
        aperture rays, receiver optics of the same kind and config), so that one
        :meth:`geometry` serves both: a data detector behind the pointing detector's optics."""
        return (other.ids is self.ids and other.model is self.model
                and other.data is self.data and type(other.optics) is type(self.optics)
                and other.optics.config == self.optics.config
                and other._ring_radius_m == self._ring_radius_m
                and other._source_scale == self._source_scale)

    def noise_variance(self, signal_v: float) -> float:
        """Variance of V_d's noise (V^2) at this noise-free signal level."""
        return self.chain.noise_variance(signal_v)

    def geometry(self) -> Geometry:
        """The geometry now as this channel's detector meets it (module docstring): the
        distance, the emission and off-axis angles, the misalignment, the optics' response to
        the line to the LED and the aperture's clear fraction (``mj_ray`` and the bubbles)."""
        sight = self._sight
        if sight is not None:  # the arithmetic and the central ray's cast, compiled
            got = sight()
            if got is not None:
                return self._seen(*got)
        got = (self._native_geometry(*self._native_args)
               if self._native_geometry is not None else None)
        if got is None:  # not built, or a zero distance: the reference
            return self._geometry_python()
        return self._seen(*got)

    def _seen(self, dist: float, cos_theta: float, cos_off: float, pan: float, tilt: float,
              px: float, py: float, geoms_clear: float | None = None) -> Geometry:
        """The geometry's arithmetic (channel.c's or the reference's) with what the receiver
        sees of it: the optics' response to the line to the LED (``px``, ``py``: its x and y
        in the photodiode's frame) and the aperture's clear fraction. ``geoms_clear``: the
        central ray's cast already done (1.0: no geom but the LED's lens short of the LED,
        0.0: blocked; ``_sight``), else None: cast it here."""
        resp = self.optics.respond(px, py, cos_off)
        if self._ring.size:
            clear = self._aperture_clear(dist)
        else:  # float(self.line_of_sight(dist)), its _clear and _geoms_clear written out
            if geoms_clear is None:
                ids, geom = self.ids, self._ray_geom
                hit = mujoco.mj_ray(self.model, self.data, self._pd_pos, self._ray_dir,
                                    BLOCKING_GROUPS, 1, ids.rx_scan_body, geom)
                geoms_clear = (1.0 if hit < 0 or geom[0] == ids.tx_led_lens_geom
                               or hit >= dist else 0.0)
            clear = 0.0
            if geoms_clear:
                centres, radii = self.spheres
                clear = 0.0 if radii.size and segment_hits_spheres(
                    self._pd_pos, self._ray_dir, dist, centres, radii) else 1.0
        return _new(Geometry, (dist, cos_theta, cos_off, pan, tilt, resp, clear))

    def _geometry_python(self) -> Geometry:
        """The reference of :meth:`geometry` (channel.c computes its arithmetic)."""
        # The sites' and the base's rows as floats, read once (float arithmetic is the same
        # IEEE operations as on numpy's scalars, several times cheaper).
        lp, pp, lm, pm, bm, rm = (self._led_pos.tolist(), self._pd_pos.tolist(),
                                  self._led_mat.tolist(), self._pd_mat.tolist(),
                                  self._bs_mat.tolist(), self._base_mat.tolist())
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
        # The line to the LED in the photodiode's frame (x, y: first two xmat columns).
        return self._seen(dist, cos_theta, cos_off, pan, tilt,
                          ex * pm[0] + ey * pm[3] + ez * pm[6],
                          ex * pm[1] + ey * pm[4] + ez * pm[7])

    def measure(self, unit_noise: float, fading: float = 1.0,
                quadrant_noise: np.ndarray | None = None,
                geometry: Geometry | None = None) -> Measurement:
        """Read the geometry now. V_d is the signal times ``fading`` plus noise: ``unit_noise``
        (a standard normal draw) scaled to the noise model's standard deviation, or with a
        quadrant detector four draws ``quadrant_noise``, one per quadrant. ``geometry``: this
        tick's :meth:`geometry` of a channel that :meth:`sees_as` this one (its detector behind
        the same optics, another light), read once for both."""
        dist, cos_theta, cos_off, pan, tilt, resp, clear = (
            self.geometry() if geometry is None else geometry)
        compiled = self._measure_native  # what follows in one call (_bind_measure)
        if compiled is not None:
            got = compiled(dist, cos_theta, cos_off, pan, tilt, resp.fraction, clear, fading,
                           unit_noise, resp.quadrants, quadrant_noise)
            if got is not None:
                return got
        # Beam and path (no receiver yet): x1 is the aligned, unfaded signal. The power on the
        # detector is always what the aperture collects (never more than arrives); the paper's
        # lumped gain is per unit of the point pattern (eq. 4).
        beam = self.beam
        collected = beam.effective_pattern(cos_theta, dist, self._collect_radius)
        pattern = beam.pattern(cos_theta) if self._point else collected
        path = math.exp(-self.attenuation * dist)
        d2 = dist * dist
        unit = collected * path / d2
        x1 = self.gain * pattern * path / d2
        if fading > 1.0:  # never more than the whole beam on the aperture
            most = d2 / (collected * self._fraction_per_unit) if collected > 0.0 else math.inf
            if fading > most:
                fading = most
        fraction = resp.fraction
        signal = x1 * fraction * clear * fading
        power = self._watts_per_unit * unit * fraction * clear * fading
        ratio = fraction / self.rho_aligned
        loss = -10.0 * math.log10(ratio) if ratio > _CAP_RATIO else POINTING_LOSS_CAP_DB
        chain = self.chain
        if self.quadrant:
            v_d, qpd_pan, qpd_tilt = chain.read_quadrants(x1, resp.quadrants, clear * fading,
                                                          quadrant_noise)
        else:
            v_d = chain.read(signal, power, unit_noise)
            qpd_pan = qpd_tilt = math.nan
        # max(-1.0, min(1.0, c)) as conditionals (the same result for every float, nan and
        # signed zeros included; a builtin min or max call costs more than the arithmetic).
        ct = cos_theta if cos_theta < 1.0 else 1.0
        co = cos_off if cos_off < 1.0 else 1.0
        # The Measurement's fields in order (tuple.__new__: no Python frame for NamedTuple's
        # __new__); the chain's gain is the one this sample was taken with (set by the read).
        return _new(Measurement, (
            v_d, signal, x1, dist, math.acos(ct if ct > -1.0 else -1.0), pan, tilt,
            math.acos(co if co > -1.0 else -1.0), clear > 0.0, clear, power, loss,
            qpd_pan, qpd_tilt, chain.saturated, chain.gain_v_a, fading))
