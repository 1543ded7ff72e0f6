"""The optical hardware of one end's detector, built from its kinds' configs: beam, receiver
optics, the link with its data detector, the signal chain, and the channel on a world.

Optics takes its own configs and numbers (``optics/``); this is where they are handed to it.
The builders take a :class:`LightPath`, resolved once from the scenario's tables: which light
(the partner's beam, or its beacon) reaches which detector through which water. The uplink
mirrors the downlink: the receiver's beam (the scenario's beam) into the transmitter's
transceiver (the receiver's optics and detector). :func:`build_link`, :func:`build_chain` and
:func:`build_channel` are the scenario's downlink, for callers that hold a scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco

from uwoc_mj.optics import background, seawater
from uwoc_mj.optics.beams import LambertianBeam, make_beam
from uwoc_mj.optics.chains import ChainContext, SignalChain, make_chain
from uwoc_mj.optics.channel import Channel, ChannelIds
from uwoc_mj.optics.detectors import make_detector
from uwoc_mj.optics.link import ChannelConfig, Link
from uwoc_mj.optics.receivers import ReceiverOptics, make_receiver
from uwoc_mj.scenario import Scenario, Water

if TYPE_CHECKING:
    from uwoc_mj.sim.world import World


@dataclass(frozen=True)
class LightPath:
    """The light one detector is built to receive: the emitter (``beam``, its
    ``launched_power_w`` out of the transmit optics, ``wavelength_nm``), the detector side
    (``optics``, ``filter``, ``detector``: their kinds' configs, ``depth_m`` below the surface
    for the sunlight), the ``water`` and the shared ``[channel]`` settings (background, data
    rate, signal chain), and the control period ``period_s`` the chain samples at."""

    beam: Any
    launched_power_w: float
    wavelength_nm: float
    optics: Any
    filter: Any
    detector: Any
    depth_m: float
    water: Water
    channel: ChannelConfig
    period_s: float

    @classmethod
    def of(cls, s: Scenario, *, beacon: bool = False) -> LightPath:
        """The scenario's beam (or, with ``beacon``, the beacon in its place: a Lambertian LED
        of ``link.beacon_half_angle_deg`` emitting ``link.beacon_power_w`` at the same
        wavelength, outside the beam's transmit optics; each end's beacon is the same part)
        into the receiver's optics and detector."""
        tx, rx = s.transmitter, s.receiver
        if beacon:
            beam = LambertianBeam.Config(half_power_angle_deg=s.link.beacon_half_angle_deg)
            power_w = s.link.beacon_power_w
        else:
            beam, power_w = tx.beam, tx.launched_power_w
        return cls(beam=beam, launched_power_w=power_w, wavelength_nm=tx.wavelength_nm,
                   optics=rx.optics, filter=rx.filter, detector=rx.detector,
                   depth_m=max(0.0, s.water.surface_z_m - rx.position_m[2]), water=s.water,
                   channel=s.channel, period_s=s.controller.period_s)

    @property
    def attenuation_per_m(self) -> float:
        """The water's c at the light's wavelength (1/m)."""
        return self.water.attenuation_at(self.wavelength_nm)


def link_of(light: LightPath) -> Link:
    """Beam, receiver optics, filter, concentrator and detector of ``light``."""
    c, wavelength = light.channel, light.wavelength_nm
    detector = make_detector(light.detector)
    optics = make_receiver(light.optics, detector.part.active_area_m2)
    water_index = float(seawater.refractive_index(wavelength))
    if c.background_power_w is not None:  # E_bg = P_bg / (A T_F g), the inverse of P_bg
        ambient = c.background_power_w / (optics.aperture_area_m2 * light.filter.transmittance
                                           * optics.concentrator_gain(water_index))
    else:
        ambient = ambient_w_m2(light, optics)
    return Link(make_beam(light.beam, light.launched_power_w), optics, detector,
                wavelength_nm=wavelength, filter=light.filter, water_index=water_index,
                ambient_w_m2=ambient, bit_rate_bps=c.bit_rate_bps,
                target_ber=c.target_ber, max_bit_rate_bps=c.max_bit_rate_bps,
                receiver_bandwidth_hz=c.receiver_bandwidth_hz)


def ambient_w_m2(light: LightPath, optics: ReceiverOptics) -> float:
    """The in-band sunlight the detector's field of view collects per unit aperture (W/m^2):
    ``channel.ambient_w_m2`` scaled from its 30 deg cone to the optics', or clear-noon sun
    at the wavelength through the filter's band at the detector's depth, attenuated by the
    water's K_d (``Water.diffuse_attenuation_at``: the water of the beam's c), times
    ``channel.sunlight`` (``background.py``)."""
    c = light.channel
    if c.ambient_w_m2 is not None:
        return c.ambient_w_m2 * optics.ambient_scale()
    wavelength = light.wavelength_nm
    kd = light.water.diffuse_attenuation_at(wavelength)
    half_fov_deg = min(90.0, math.degrees(optics.half_fov_rad))
    return c.sunlight * background.solar_background_w_m2(
        wavelength, light.depth_m, kd, light.filter.bandwidth_nm, half_fov_deg)


def chain_of(light: LightPath, link: Link) -> SignalChain:
    """The pointing sample's signal chain (``channel.model``) on ``link``'s detector."""
    channels = 4 if link.optics.has_quadrants else 1
    return make_chain(light.channel.model, ChainContext(
        detector=link.data_detector, watts_per_unit=link.watts_per_unit,
        period_s=light.period_s, channels=channels))


def channel_of(model: mujoco.MjModel, data: mujoco.MjData, ids: ChannelIds,
               light: LightPath) -> Channel:
    """A channel on ``model``/``data`` between the optics ``ids`` names, for ``light``."""
    link = link_of(light)
    return Channel(model, data, ids, link, chain_of(light, link),
                   attenuation_per_m=light.attenuation_per_m,
                   aperture_radius_m=light.channel.aperture_radius_m,
                   source_radius_m=link.beam.source_radius_m,
                   source_ring_share=link.beam.source_ring_share)


def build_link(s: Scenario) -> Link:
    """The link of scenario ``s``'s beam into its receiver."""
    return link_of(LightPath.of(s))


def build_chain(s: Scenario, link: Link) -> SignalChain:
    """The signal chain of scenario ``s``'s receiver on ``link``'s detector."""
    return chain_of(LightPath.of(s), link)


def build_channel(world: World, *, beacon: bool | None = None) -> Channel:
    """The receiver's channel on ``world``: the light it points on (the transmitter's beacon
    when the scenario's link uses beacons, else its beam), or with ``beacon`` given, that."""
    s = world.scenario
    if beacon is None:
        beacon = s.topology.uses_beacons
    return channel_of(world.model, world.data, world.ids, LightPath.of(s, beacon=beacon))
