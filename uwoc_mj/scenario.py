"""Scenarios: frozen dataclasses made once from TOML, composed from the kinds' own configs.

A scenario file names only what it changes. Keys carry their units (``duration_s``,
``position_m``); angles in the file are degrees, everything inside the package is SI except
the estimator and controller, which keep the paper's units (degrees, one step per control
period). :func:`load` validates everything before anything runs: unknown keys (with the
nearest valid name), wrong types, out-of-range and non-finite values, and keys of a kind the
scenario does not use raise :class:`~uwoc_mj.errors.UserInputError` naming the file and the
dotted key; so do the keys and spellings files no longer take, each naming what to write
instead (:data:`REPLACED_KEYS`). :func:`dumps` writes the resolved scenario, every default
filled in, as TOML that :func:`load` reads back to the same object.

The families of alternatives are registries of kinds, each kind with its own config
(``uwoc_mj/config.py``): the transmitter's beam (``optics/beams.py``) and drift
(``motion/drift.py``), the receiver optics (``optics/receivers.py``), the signal chain
(``channel.model``, ``optics/chains.py``), the tracker (``estimator.kind``,
``tracking/registry.py``) and the controller (``tracking/control.py``). The schema, the key
table of docs/scenarios.md (:func:`key_reference_markdown`) and the choices the command line
offers all come from them, so a kind registered anywhere is a scenario away.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

from uwoc_mj import config
from uwoc_mj.config import Invalid, build, dumps_toml, kind_param, param, set_dotted, to_table
from uwoc_mj.errors import UserInputError
from uwoc_mj.motion.drift import DRIFTS
from uwoc_mj.motion.vehicles import VEHICLES
from uwoc_mj.optics import seawater
from uwoc_mj.optics.beams import BEAMS
from uwoc_mj.optics.bubbles import MAX_BUBBLES_PER_PLUME, pool_size
from uwoc_mj.optics.detectors import DETECTORS, FilterConfig, responsivity_from_qe
from uwoc_mj.optics.link import ChannelConfig
from uwoc_mj.optics.photodetector import Transmitter as LED
from uwoc_mj.optics.receivers import RECEIVERS, diffraction_spot_m, min_f_number
from uwoc_mj.optics.water import PRESETS
from uwoc_mj.tracking.control import CONTROLLERS
from uwoc_mj.tracking.trackers import TRACKERS

AXES = ("pan", "tilt")
MOUNTS = ("fixed", "floating")
STEERINGS = ("fixed", "gimbal")
LINK_MODES = ("one_way", "duplex")
POINTING_LIGHTS = ("beacon", "beam")
OBSTACLE_SHAPES = ("box",)
Vec3 = tuple[float, float, float]
#: On-state over average optical power of OOK with equiprobable bits and the source off for a
#: 0 (infinite extinction ratio): the 3.01 dB between ``transmitter.optical_power_w`` and the
#: average power that link budgets quote.
OOK_ON_OVER_AVERAGE = 2.0


@dataclass(frozen=True)
class Physics:
    timestep_s: float = param(0.002, lo=1e-5, hi=0.005, lo_open=True,
                              doc="MuJoCo timestep; the control period must be a multiple "
                              "(measured stable to 0.0083 s on default, still_water and "
                              "drift_none; at 0.01 s the gimbal's servo goes unstable)")


@dataclass(frozen=True)
class Water:
    preset: str = param("coastal", choices=tuple(PRESETS), hint=seawater.jerlov_hint,
                        doc="water type, a measured water (not a Jerlov type: a type written "
                            "here is refused, naming the nearest); the nearest Jerlov types "
                            "oceanic I, oceanic IB, coastal 3C, coastal 9C in order "
                            "(docs/optics.md; uwoc_mj/optics/water.py, seawater.py)")
    attenuation_per_m: float | None = param(None, lo=0.0, hi=20.0,
                                            unset="the preset's at the wavelength",
                                            doc="beam attenuation c; default: the preset's "
                                            "spectrum at transmitter.wavelength_nm (the "
                                            "sunlight follows a given c)")
    diffuse_attenuation_per_m: float | None = param(
        None, lo=0.0, hi=20.0, unset="the water's at the wavelength",
        doc="the sunlight's K_d at transmitter.wavelength_nm; default: from the water's a and "
        "b_b (the preset's, scaled to attenuation_per_m when given; optics/seawater.py)")
    current_m_s: Vec3 = param((0.0, 0.0, 0.0), lo=-5.0, hi=5.0,
                              doc="velocity of the water (MuJoCo's option wind)")
    surface_z_m: float = param(10.0, lo=0.5, hi=1e4,
                               doc="height of the water surface above the seabed (z = 0)")

    def attenuation_at(self, wavelength_nm: float) -> float:
        """The attenuation c used (1/m): the explicit value, else the preset's spectrum at the
        wavelength (its published c at 530 nm, ``seawater.py``)."""
        if self.attenuation_per_m is not None:
            return self.attenuation_per_m
        return float(seawater.attenuation_per_m(self.preset, wavelength_nm))

    def diffuse_attenuation_at(self, wavelength_nm: float) -> float:
        """The sunlight's K_d used (1/m): the explicit value, else that of the water whose c is
        ``attenuation_per_m``, the preset's own when unset
        (``seawater.diffuse_attenuation_per_m``)."""
        if self.diffuse_attenuation_per_m is not None:
            return self.diffuse_attenuation_per_m
        return seawater.diffuse_attenuation_per_m(self.preset, wavelength_nm,
                                                  self.attenuation_per_m)


#: The finest velocity unit accepted (rad/s): finer is continuous in all but name, and the
#: number of units within the rate limit must stay a modest integer.
MIN_VELOCITY_UNIT_RAD_S = 1e-6


@dataclass(frozen=True)
class Gimbal:
    """``[receiver.gimbal]``: the pan and tilt servos as the ROBOTIS Dynamixel XM430-W350 they
    model (ROBOTIS e-Manual, XM430-W350: Goal Velocity unit 0.229 rpm, resolution 4096
    pulse/rev, backlash 15 arcmin = 0.25 deg); each 0 turns its effect off (``sim/gimbal.py``).
    The velocity loop's gains are the control table's, in its units (e-Manual, "Velocity PI
    Gain(76, 78)"), turned into SI by ``sim/gimbal.py``."""

    velocity_unit_rad_s: float = param(
        0.229 * 2.0 * math.pi / 60.0, lo=0.0, hi=1.0,
        doc="rate commands are sent in whole multiples of this (XM430-W350: 0.229 rpm); 0: "
        "continuous, else at least 1e-6")
    encoder_counts_per_rev: int = param(
        4096, lo=0, hi=2**30,
        doc="the trackers read the gimbal's angles in whole counts of its encoder, on the "
        "output shaft (XM430-W350: 4096, 0.088 deg); 0: exact")
    backlash_deg: float = param(
        0.25, lo=0.0, hi=5.0,
        doc="dead band between motor and output shaft: after a reversal the output stays "
        "still for this much motor travel (XM430-W350: 0.25); 0: none")
    compensation: str = param(
        "auto", choices=("auto", "on", "off"),
        doc="the command path takes up the backlash on reversals and spreads the velocity "
        "unit over periods by error feedback (sim/gimbal.py); auto: on for a tracker kind "
        "that asks for it (belief), off otherwise")
    velocity_p_gain: int = param(
        100, lo=0, hi=16383,
        doc="Velocity P Gain(78) of the servo's velocity PI loop, control-table units (K_vP = "
        "value / 128 PWM units per 0.229 rpm of error; XM430-W350 default 100, 0.151 N m s/rad)")
    velocity_i_gain: int = param(
        1920, lo=0, hi=16383,
        doc="Velocity I Gain(76), control-table units (K_vI = value / 65536 per firmware step; "
        "XM430-W350 default 1920, 5.66 N m/rad at velocity_loop_hz = 1000)")
    velocity_loop_hz: float = param(
        1000.0, lo=10.0, hi=1e4,
        doc="the firmware's velocity-loop rate, which the I gain's per-step sum needs to be in "
        "SI: not published by ROBOTIS, 1 kHz assumed (models/receiver/README.md)")

    def validate(self) -> None:
        if self.velocity_p_gain == 0 and self.velocity_i_gain == 0:
            raise Invalid("velocity_i_gain", "expected velocity_p_gain or velocity_i_gain above "
                          "0 (with both 0 the servo never drives its motor), got both 0")
        if 0.0 < self.velocity_unit_rad_s < MIN_VELOCITY_UNIT_RAD_S:
            raise Invalid("velocity_unit_rad_s", f"expected 0 (continuous commands) or at "
                          f"least {MIN_VELOCITY_UNIT_RAD_S:g} rad/s, got "
                          f"{self.velocity_unit_rad_s!r}")

    def compensates(self, tracker_asks: bool) -> bool:
        """Whether the command path compensates the servo: ``compensation`` "on" or "off", or
        for "auto" whether the tracker kind asks for it (``tracker_asks``)."""
        return tracker_asks if self.compensation == "auto" else self.compensation == "on"


#: The smallest on-state optical power (W) a transmitter may have and its beam may carry out
#: of the transmit optics: below it the link's logarithms and SNRs underflow (docs/optics.md).
MIN_OPTICAL_POWER_W = 1e-9


@dataclass(frozen=True)
class Transmitter:
    position_m: Vec3 = param((5.0, 0.0, 2.0), lo=-1e4, hi=1e4,
                             doc="start position of the hull (its LED sits nearer the "
                             "receiver: link.length_m places it by the optical sites' distance)")
    beam: Any = kind_param(BEAMS, "lambertian")
    optical_power_w: float = param(LED().power_w, lo=MIN_OPTICAL_POWER_W, hi=1e3,
                                   doc="on-state optical power: emitted while the source is "
                                   "on, before the transmit optics (W); give it or "
                                   "average_power_w")
    average_power_w: float | None = param(
        None, lo=5e-10, hi=500.0, unset="half of optical_power_w",
        doc="average optical power over OOK's equiprobable on and off bits, as link budgets "
        "quote it, before the transmit optics (W): sets optical_power_w to twice it; give it "
        "or optical_power_w")
    optics_transmittance: float = param(1.0, lo=0.0, hi=1.0, lo_open=True,
                                        doc="efficiency of the transmit optics (lens, window): "
                                        "the beam carries the power times it")
    wavelength_nm: float = param(520.0,
                                 lo=seawater.PRESET_RANGE_NM[0],
                                 hi=seawater.PRESET_RANGE_NM[1],
                                 doc="the source's wavelength: the water's attenuation, the "
                                 "detector's responsivity, the sunlight")
    aim_offset_deg: float = param(0.0, lo=-90.0, hi=90.0,
                                  doc="yaw of the LED axis away from the receiver at the start")
    drift: Any = kind_param(DRIFTS, "none", table=True)
    vehicle: Any = kind_param(VEHICLES, "default",
                              doc="the hull: the shipped one, or a vehicle (docs/vehicles.md)")
    steering: str = param("fixed", choices=STEERINGS,
                          doc="the beam fixed to the hull, or riding on a pan/tilt gimbal "
                          "of the receiver's make that points it from what its own detector "
                          "sees (docs/duplex.md)")
    gimbal: Gimbal = param(Gimbal(), doc="steering = \"gimbal\": the transmitter's servos")
    initial_pan_deg: float = param(0.0, lo=-170.0, hi=170.0,
                                   doc="steering = \"gimbal\": pan of its gimbal away from "
                                   "the receiver at the start")
    initial_tilt_deg: float = param(0.0, lo=-60.0, hi=60.0,
                                    doc="steering = \"gimbal\": tilt of its gimbal away from "
                                    "the receiver at the start")

    def __post_init__(self) -> None:
        if self.average_power_w is not None:  # OOK: on half the time, off the other half
            object.__setattr__(self, "optical_power_w", OOK_ON_OVER_AVERAGE * self.average_power_w)

    @property
    def launched_power_w(self) -> float:
        """The on-state power the beam carries out of the transmit optics (W):
        ``optical_power_w * optics_transmittance``."""
        return self.optical_power_w * self.optics_transmittance


@dataclass(frozen=True)
class Receiver:
    position_m: Vec3 = param((0.0, 0.0, 2.0), lo=-1e4, hi=1e4, doc="gimbal base position")
    initial_pan_deg: float = param(0.0, lo=-170.0, hi=170.0,
                                   doc="pan of the gimbal away from the TX at the start")
    optics: Any = kind_param(RECEIVERS, "bare")
    detector: Any = kind_param(DETECTORS, "pin", table=True)
    filter: FilterConfig = param(FilterConfig())
    axes: tuple[str, ...] = param(("pan",), choices=AXES, nonempty=True,
                                  doc="controlled axes: [\"pan\"] or [\"pan\", \"tilt\"]")
    initial_tilt_deg: float = param(0.0, lo=-60.0, hi=60.0,
                                    doc="tilt of the gimbal away from the TX at the start")
    mount: str = param("fixed", choices=MOUNTS, doc="fixed to the world, or a floating hull")
    station_time_constant_s: float = param(
        0.5, lo=0.01, hi=100.0,
        doc="floating: station keeping as a soft weld to the start pose, its time constant")
    vehicle: Any = kind_param(VEHICLES, "default",
                              doc="floating: the hull (docs/vehicles.md); a vehicle that "
                              "keeps station itself replaces the weld")
    gimbal: Gimbal = param(Gimbal())


@dataclass(frozen=True)
class Metrics:
    settle_band_deg: float = param(3.0, lo=0.0, hi=90.0, lo_open=True,
                                   doc="settled once abs(phi) stays within this band; 3 deg is "
                                   "about 3x the still-water noise floor of the phi estimate")
    in_view_sigmas: float = param(5.0, lo=0.1, hi=1e4,
                                  doc="in view: a clear line of sight and the pointing signal "
                                  "above this many noise standard deviations of the "
                                  "detector's own noise floor")


@dataclass(frozen=True)
class LinkConfig:
    """``[link]``: one way (transmitter to receiver), or duplex (a transceiver on each robot),
    and what a steered end points on (docs/duplex.md)."""

    mode: str = param("one_way", choices=LINK_MODES,
                      doc="one_way: data from the transmitter to the receiver; duplex: each "
                      "robot carries a transceiver (beam and detector co-aligned), the uplink "
                      "mirrors the scenario's beam and receiver")
    pointing: str = param("beacon", choices=POINTING_LIGHTS,
                          doc="with a steered transmitter or duplex: each end points on a wide "
                          "LED beacon beside its partner's detector (data on the beams), or on "
                          "the partner's beam itself (duplex only)")
    beacon_half_angle_deg: float = param(20.0, lo=1.0, hi=80.0,
                                         doc="pointing = \"beacon\": the beacons' "
                                         "half-power angle (Lambertian)")
    beacon_power_w: float = param(0.5, lo=1e-6, hi=100.0,
                                  doc="pointing = \"beacon\": each beacon's optical power")
    length_m: float | None = param(None, lo=0.5, hi=1e4,
                                   unset="where transmitter.position_m puts it",
                                   doc="the link's length: the distance between the optical "
                                   "sites (the transmitter's LED, the receiver's detector; "
                                   "trace d_m) at the start. The transmitter is placed on the "
                                   "line from receiver.position_m through "
                                   "transmitter.position_m, which then gives only the "
                                   "direction")


@dataclass(frozen=True)
class Obstacle:
    shape: str = param("box", choices=OBSTACLE_SHAPES, doc="an obstacle that blocks light")
    position_m: Vec3 = param((2.5, 0.0, 2.0), lo=-1e4, hi=1e4, doc="centre when it appears")
    half_size_m: Vec3 = param((0.1, 0.1, 0.1), lo=0.0, hi=1e3, lo_open=True,
                              doc="half extents along x, y, z")
    appear_s: float = param(0.0, lo=0.0, hi=1e6, doc="present from this time")
    disappear_s: float | None = param(None, lo=0.0, hi=1e6, unset="never",
                                      doc="gone from this time")
    velocity_m_s: Vec3 = param((0.0, 0.0, 0.0), lo=-100.0, hi=100.0,
                               doc="moves at this velocity while present")
    collides: bool = param(False, doc="a solid box with mass that the robots collide with; "
                           "otherwise it only blocks light (out of MuJoCo's collision and "
                           "fluid passes)")

    def validate(self) -> None:
        if self.disappear_s is not None and self.disappear_s <= self.appear_s:
            raise Invalid("disappear_s", f"expected a time after appear_s = {self.appear_s}, "
                          f"got {self.disappear_s}")


@dataclass(frozen=True)
class BubblePlume:
    position_m: Vec3 = param((2.5, 0.0, 0.0), lo=-1e4, hi=1e4, doc="release point")
    rate_hz: float = param(5.0, lo=0.0, hi=200.0, lo_open=True, doc="mean bubble release rate")
    radius_m: float = param(0.003, lo=1e-5, hi=0.05, doc="bubble radius")
    spread_m_s: float = param(0.02, lo=0.0, hi=1.0, doc="std of each bubble's lateral velocity")


@dataclass(frozen=True)
class UserObjects:
    """``[user_objects]``: written by the library (``uwoc_mj.simulate(controller_object=...,
    estimator_object=...)``) for a run whose controller or estimator was a user's own
    object, named by its class. Such a run cannot be replayed without that object: a scenario
    naming one is refused by ``uwoc-mj run`` and ``render`` (:func:`check_replayable`)."""

    controller: str | None = param(None, unset="none: controller.kind's",
                                   doc="the class of the user's controller object that closed "
                                   "the loop instead of controller.kind's")
    estimator: str | None = param(None, unset="none: estimator.kind's",
                                  doc="the class of the user's estimator object that replaced "
                                  "estimator.kind's")


@dataclass(frozen=True)
class Topology:
    """The link's shape, resolved once from ``link.mode``, ``transmitter.steering``,
    ``receiver.mount`` and ``link.pointing`` (:func:`resolve_topology`): the one place those
    strings are read, so every other module asks these names instead (docs/duplex.md)."""

    #: ``link.mode = "duplex"``: each robot carries a transceiver; data flows both ways.
    duplex: bool
    #: ``transmitter.steering = "gimbal"``: the beam rides on a pan/tilt gimbal of its own.
    tx_steered: bool
    #: ``receiver.mount = "floating"``: the receiver's gimbal sits on a free hull.
    rx_floating: bool
    #: A detector on the transmitter (a steered beam or a duplex link): its end measures too.
    has_transceiver: bool
    #: The ends point on each other's wide beacons (``link.pointing = "beacon"``), data on the
    #: beams; only with a transceiver. Otherwise the receiver points on the beam itself.
    uses_beacons: bool


@cache
def resolve_topology(mode: str = "one_way", steering: str = "fixed", mount: str = "fixed",
                     pointing: str = "beacon") -> Topology:
    """The :class:`Topology` of these four settings (each one of :data:`LINK_MODES`,
    :data:`STEERINGS`, :data:`MOUNTS`, :data:`POINTING_LIGHTS`; the defaults are the fields'
    own); ``ValueError`` names a setting outside its choices."""
    for key, value, choices in (("link.mode", mode, LINK_MODES),
                                ("transmitter.steering", steering, STEERINGS),
                                ("receiver.mount", mount, MOUNTS),
                                ("link.pointing", pointing, POINTING_LIGHTS)):
        if value not in choices:
            raise ValueError(f"{key}: expected one of {choices}, got {value!r}")
    duplex, tx_steered = mode == "duplex", steering == "gimbal"
    has_transceiver = tx_steered or duplex
    return Topology(duplex=duplex, tx_steered=tx_steered, rx_floating=mount == "floating",
                    has_transceiver=has_transceiver,
                    uses_beacons=has_transceiver and pointing == "beacon")


@dataclass(frozen=True)
class Scenario:
    name: str = param("default", doc="names the run folder and the plots")
    duration_s: float = param(60.0, lo=0.0, hi=1e6, lo_open=True,
                              doc="simulated time; at least one control period "
                              "(controller.period_s)")
    seed: int = param(0, lo=0, hi=2**32 - 1, doc="the one seed of all randomness")
    physics: Physics = param(Physics())
    water: Water = param(Water())
    transmitter: Transmitter = param(Transmitter())
    receiver: Receiver = param(Receiver())
    channel: ChannelConfig = param(ChannelConfig())
    estimator: Any = kind_param(TRACKERS, "paper", table=True)
    controller: Any = kind_param(CONTROLLERS, "lqr", table=True)
    metrics: Metrics = param(Metrics())
    link: LinkConfig = param(LinkConfig())
    obstacles: tuple[Obstacle, ...] = param(())
    bubble_plumes: tuple[BubblePlume, ...] = param(())
    user_objects: UserObjects = param(UserObjects())

    @property
    def topology(self) -> Topology:
        """The link's shape (:class:`Topology`) from its four mode settings."""
        return resolve_topology(self.link.mode, self.transmitter.steering, self.receiver.mount,
                                self.link.pointing)

    def with_(self, values: dict | None = None, /, **keys) -> Scenario:
        """A copy with dotted keys changed and validated: ``s.with_({"water.preset": "coastal"})``
        or ``s.with_(water__preset="coastal", seed=3)`` (``__`` stands for a dot)."""
        table = dict(values or {})
        table.update({key.replace("__", "."): value for key, value in keys.items()})
        return with_dotted(self, table, where="Scenario.with_()")

    def resolved(self) -> Scenario:
        """The same scenario with what is used written out: the attenuation, and the LQR's R
        where the tracker decides it."""
        water = dataclasses.replace(
            self.water, attenuation_per_m=self.water.attenuation_at(self.transmitter.wavelength_nm))
        controller = self.controller
        if getattr(controller, "r", 0.0) is None:
            controller = dataclasses.replace(
                controller, r=TRACKERS.of(self.estimator).default_lqr_r)
        return dataclasses.replace(self, water=water, controller=controller)


# --------------------------------------------------------------------------- loading


#: Keys that scenario files no longer take: each old dotted key, and what to write instead (a
#: file that still uses one is refused with it).
REPLACED_KEYS = {
    "channel.led_power_w": "transmitter.optical_power_w (the same value and unit)",
    "metrics.link_threshold_v": "metrics.in_view_sigmas (in view is judged against the "
                                "detector's own noise, in standard deviations, not in volts)",
}


def _refuse_replaced(table: dict, where: str) -> None:
    for old, instead in REPLACED_KEYS.items():
        *path, key = old.split(".")
        node = table
        for part in path:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and key in node:
            raise UserInputError(f"{where}: {old}: scenario files no longer take this key; "
                                 f"write {instead}")


#: Pairs of keys that say the same thing two ways: a file gives one of them, not both.
#: (table, key, what it is, the other key, what that is).
EXCLUSIVE_KEYS = (
    ("transmitter", "optical_power_w", "the on-state power", "average_power_w",
     "the average over OOK's bits, half the on-state"),
    ("channel", "ambient_w_m2", "the ambient irradiance", "background_power_w",
     "the background power on the detector"),
)


def _refuse_transmitter_receiver_keys(table: dict, where: str) -> None:
    """A receiver's key written under [transmitter] (its optics, detector, filter, or a
    receiver table of its own): the transmitter's detector, on a steered transmitter or a
    duplex link's uplink, mirrors [receiver]'s, so say so instead of "unknown key"."""
    node = table.get("transmitter")
    if not isinstance(node, dict):
        return
    own = {f.name for f in dataclasses.fields(Transmitter)}
    receiver_keys = {"receiver", "optics", "detector", "filter"} | {
        f.name for kind in RECEIVERS.names() for f in dataclasses.fields(RECEIVERS.config(kind))}
    for key in node:
        if key not in own and key in receiver_keys:
            raise UserInputError(
                f"{where}: transmitter.{key}: unknown key: the transmitter's detector (a steered "
                "transmitter's or a duplex link's uplink) is [receiver]'s, mirrored "
                "(docs/duplex.md): set it in [receiver]; the ends cannot differ in optics, "
                "detector or filter")


def _check_exclusive(table: dict, where: str) -> None:
    for section, first, first_is, second, second_is in EXCLUSIVE_KEYS:
        node = table.get(section)
        if isinstance(node, dict) and first in node and second in node:
            raise UserInputError(
                f"{where}: {section}.{second}: give {section}.{first} ({first_is}) or "
                f"{section}.{second} ({second_is}), not both")


def _written(table: dict) -> dict:
    """A scenario's table as a file gives it: a derived key (``optical_power_w`` from
    ``average_power_w``) left out, so the table reads back to the same scenario."""
    tx = table.get("transmitter")
    if isinstance(tx, dict) and "average_power_w" in tx:
        table["transmitter"] = {k: v for k, v in tx.items() if k != "optical_power_w"}
    return table


def from_dict(table: dict, where: str = "<scenario>") -> Scenario:
    """Build and check a scenario from a parsed TOML table; ``where`` names its source.
    Installed plugins' kinds are loaded first (``config.load_plugins``)."""
    config.load_plugins()
    _refuse_replaced(table, where)
    _refuse_transmitter_receiver_keys(table, where)
    _check_exclusive(table, where)
    try:
        scenario = build(Scenario, table, "", where)
    except config.UnknownKeyError as error:
        raise error.placed(_written_keys()) from None
    _check_consistency(scenario, where)
    return scenario


def _written_keys() -> list[config.Leaf]:
    """Every key a scenario file may hold (the kinds registered now included), where an
    unknown key's name is looked for elsewhere (``[user_objects]`` is the library's to
    write, not a place to suggest)."""
    return [leaf for leaf in config.leaves(Scenario) if not leaf.key.startswith("user_objects.")]


def _check_in_water(s: Scenario, where: str) -> None:
    """The robots start, and a path's waypoints lie, in the water: above the seabed (z = 0)
    and below the surface (``water.surface_z_m``); bubble plumes release, and still obstacles
    reach, into it."""
    surface = s.water.surface_z_m
    points = [("transmitter.position_m", s.transmitter.position_m),
              ("receiver.position_m", s.receiver.position_m)]
    points += [(f"transmitter.drift.waypoints_m[{i}]", p)
               for i, p in enumerate(getattr(s.transmitter.drift, "waypoints_m", ()))]
    for key, point in points:
        if not 0.0 < point[2] < surface:
            raise UserInputError(
                f"{where}: {key}: expected a point in the water, above the seabed (z = 0) and "
                f"below the surface (water.surface_z_m = {surface:g} m), got z = {point[2]:g} m")
    # A plume releases its bubbles from the seabed up (at or above z = 0), and they rise to
    # the surface: one released at or above it releases none.
    for i, plume in enumerate(s.bubble_plumes):
        z = plume.position_m[2]
        if not 0.0 <= z < surface:
            raise UserInputError(
                f"{where}: bubble_plumes[{i}].position_m: expected a release point in the water, "
                f"from the seabed (z = 0) to below the surface (water.surface_z_m = "
                f"{surface:g} m), got z = {z:g} m: its bubbles would never be in the water")
    # A still box wholly above the surface or below the seabed blocks no light in the water.
    for i, box in enumerate(s.obstacles):
        z, half = box.position_m[2], box.half_size_m[2]
        if not any(box.velocity_m_s) and (z - half >= surface or z + half <= 0.0):
            raise UserInputError(
                f"{where}: obstacles[{i}].position_m: expected a box reaching into the water "
                f"(z from 0 to water.surface_z_m = {surface:g} m), got one from z = "
                f"{z - half:g} m to {z + half:g} m: it would block nothing")


#: The receiver's tilt joint's stops (deg): rx_tilt's range="-1.5 1.5" (rad) in
#: models/receiver/receiver.xml (tests/test_tilt_stop.py holds the two equal).
TILT_STOPS_DEG = (math.degrees(-1.5), math.degrees(1.5))


def elevation_deg(receiver_m, transmitter_m) -> float:
    """The elevation of the transmitter seen from the receiver's position (deg)."""
    dx, dy, dz = (t - r for t, r in zip(transmitter_m, receiver_m, strict=True))
    return math.degrees(math.atan2(dz, math.hypot(dx, dy)))


def tilt_beyond_stop(elevation_deg: float, initial_tilt_deg: float,
                     stops_deg: tuple[float, float] = TILT_STOPS_DEG) -> str | None:
    """Why a start that puts the receiver's tilt joint (the line of sight's elevation plus
    ``receiver.initial_tilt_deg``) beyond its stops is refused, or None within them: the
    joint would start against the stop, off the LED, and near the vertical the pan
    misalignment (the azimuth of a line of sight above the pan axis) has no meaning: a
    transmitter straight above a seabed receiver ran with phi 174 deg RMS while in view
    100 % of the time (fresh19, 25 Dec 2026)."""
    tilt = elevation_deg + initial_tilt_deg
    low, high = stops_deg
    if low <= tilt <= high:
        return None
    turned = (f" and receiver.initial_tilt_deg = {initial_tilt_deg:g} on top (tilt "
              f"{tilt:.1f} deg)" if initial_tilt_deg else "")
    return (f"transmitter.position_m: the line of sight from the receiver's gimbal to the "
            f"transmitter starts {elevation_deg:.1f} deg above the gimbal's horizontal"
            f"{turned}, beyond its tilt joint's stops at {low:.1f} to {high:.1f} deg (rx_tilt, "
            "models/receiver/receiver.xml): the gimbal would start against its stop, off the "
            "LED, and its pan misalignment has no meaning at the vertical; expected the "
            "transmitter within that elevation of receiver.position_m (lower it, or move it "
            "aside), or a smaller receiver.initial_tilt_deg")


#: The step (s) at which :func:`tilt_stop_crossing` samples a path.
PATH_SAMPLE_S = 0.1


def tilt_stop_crossing(s: Scenario) -> str | None:
    """The run's pre-flight warning when a transmitter path (``transmitter.drift.kind =
    "path"``) carries the line of sight from the receiver's position past the receiver's tilt
    stops after a start within them (a start beyond them is refused: :func:`tilt_beyond_stop`),
    else None: the time, the elevation and the stop. The path is the planned one
    (motion/drift.py PolylinePath, the reference the hull's thrusters track), sampled every
    :data:`PATH_SAMPLE_S` s over ``duration_s``, from a receiver held at receiver.position_m
    (a drifting receiver's own motion is not included). A survey pass overhead (fresh19's
    edge/e18) ran 60 s with RMS phi 131.6 deg and nothing said."""
    drift = s.transmitter.drift
    if getattr(drift, "kind", None) != "path":
        return None
    from uwoc_mj.motion.drift import PolylinePath

    path = PolylinePath([s.transmitter.position_m, *drift.waypoints_m], drift.loop)
    low, high = TILT_STOPS_DEG
    steps = int(math.floor(s.duration_s / PATH_SAMPLE_S + 1e-9))
    for k in range(steps + 1):
        t = k * PATH_SAMPLE_S
        elevation = elevation_deg(s.receiver.position_m, path.at(drift.speed_m_s, t)[0])
        if not low <= elevation <= high:  # the joint follows the line of sight's elevation
            return (f"transmitter.drift.waypoints_m: the path carries the line of sight from "
                    f"receiver.position_m to {elevation:.1f} deg above the horizontal at t = "
                    f"{t:.1f} s, beyond the receiver's tilt joint's stops at {low:.1f} to "
                    f"{high:.1f} deg (rx_tilt, models/receiver/receiver.xml): the gimbal cannot "
                    "point there, and once the transmitter has passed over the gimbal its "
                    "bearing is on the far side of the pan axis, half a pan turn away (phi "
                    "near 180 deg until the pan turns; metrics.json's "
                    "beyond_tilt_stop_fraction); keep the path further aside "
                    "of the receiver, or lower it")
    return None


class TiltStopWarning(UserWarning):
    """A transmitter path carries the line of sight past the receiver's tilt stops mid-run
    (:func:`tilt_stop_crossing`): the Python API's form of the commands' warning."""


def warn_tilt_stop_crossing(s: Scenario, where: str, stream=None) -> str | None:
    """The one place ``uwoc-mj run``, ``sweep`` and ``envelope`` (through the sweep) and
    ``uwoc_mj.simulate`` say :func:`tilt_stop_crossing`'s warning, before the run: on
    ``stream`` (the commands' stderr) as ``warning: WHERE: ...``, without one as a
    :class:`TiltStopWarning`. Returns the warning's text, or None where the path stays within
    the stops."""
    crossing = tilt_stop_crossing(s)
    if crossing is None:
        return None
    text = f"{where}: {crossing}"
    if stream is None:
        import warnings

        warnings.warn(text, TiltStopWarning, stacklevel=3)
    else:
        print(f"warning: {text}", file=stream)
    return text


def _check_path_clear_of_receiver(s: Scenario, where: str) -> None:
    """A path's legs (the start, its waypoints, and back to the start when it loops) keep the
    0.5 m from the receiver that the start must: one that runs into the receiver drove the
    transmitter's hull into it and stopped the run as "the physics is unstable (a smaller
    physics.timestep_s helps)" (fresh19, 25 Dec 2026)."""
    points = [tuple(p) for p in getattr(s.transmitter.drift, "waypoints_m", ())]
    if not points:
        return
    rx = s.receiver.position_m
    legs = [s.transmitter.position_m, *points]
    if getattr(s.transmitter.drift, "loop", False):
        legs.append(s.transmitter.position_m)
    for i, (a, b) in enumerate(itertools.pairwise(legs)):
        span = [q - p for p, q in zip(a, b, strict=True)]
        length2 = sum(v * v for v in span)
        along = (0.0 if length2 == 0.0 else min(1.0, max(0.0, sum(
            (r - p) * v for r, p, v in zip(rx, a, span, strict=True)) / length2)))
        nearest = math.dist([p + along * v for p, v in zip(a, span, strict=True)], rx)
        if nearest < 0.5:
            to = (f"transmitter.drift.waypoints_m[{i}]" if i < len(points)
                  else "the start (transmitter.drift.loop = true)")
            frm = ("transmitter.position_m" if i == 0
                   else f"transmitter.drift.waypoints_m[{i - 1}]")
            raise UserInputError(
                f"{where}: transmitter.drift.waypoints_m: the path from {frm} to {to} passes "
                f"{nearest:.3f} m from receiver.position_m: expected at least 0.5 m, as the "
                "start keeps (the hull would run into the receiver); end a docking approach "
                "short of the receiver")


def _check_consistency(s: Scenario, where: str) -> None:
    """What one table cannot check alone: keys that must agree across tables."""
    period = s.controller.period_s
    steps = period / s.physics.timestep_s
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise UserInputError(
            f"{where}: controller.period_s: expected an integer multiple of physics.timestep_s "
            f"= {s.physics.timestep_s}, got {period}")
    _check_in_water(s, where)
    separation = math.dist(s.transmitter.position_m, s.receiver.position_m)
    if separation < 0.5:
        raise UserInputError(
            f"{where}: transmitter.position_m: expected at least 0.5 m from "
            f"receiver.position_m, got {separation:.3f} m")
    _check_path_clear_of_receiver(s, where)
    elevation = elevation_deg(s.receiver.position_m, s.transmitter.position_m)
    if (why := tilt_beyond_stop(elevation, s.receiver.initial_tilt_deg)) is not None:
        raise UserInputError(f"{where}: {why}")
    floor_w = MIN_OPTICAL_POWER_W
    if not s.transmitter.launched_power_w >= floor_w:
        raise UserInputError(
            f"{where}: transmitter.optics_transmittance: expected the power it passes "
            f"(optical_power_w x optics_transmittance) at least {floor_w:g} W, the smallest "
            f"optical power, got {s.transmitter.optical_power_w:g} W x "
            f"{s.transmitter.optics_transmittance:g} = {s.transmitter.launched_power_w:g} W")
    if tuple(s.receiver.axes) not in (AXES[:1], AXES):  # the order names each axis's columns
        raise UserInputError(
            f"{where}: receiver.axes: expected [\"pan\"] or [\"pan\", \"tilt\"], got "
            f"{list(s.receiver.axes)}")
    for i, plume in enumerate(s.bubble_plumes):
        n = pool_size(plume, s.water.surface_z_m)
        if n > MAX_BUBBLES_PER_PLUME:
            raise UserInputError(
                f"{where}: bubble_plumes[{i}].rate_hz: expected at most "
                f"{MAX_BUBBLES_PER_PLUME} bubbles alive at once, this plume needs {n} "
                "(lower rate_hz, raise radius_m, or lower water.surface_z_m)")
    if not s.topology.rx_floating and s.receiver.vehicle != VEHICLES.config("default")():
        raise UserInputError(
            f"{where}: receiver.vehicle: a vehicle needs receiver.mount = \"floating\", got "
            f"receiver.vehicle = {s.receiver.vehicle.kind!r} with mount = {s.receiver.mount!r}")
    _check_transmitter_gimbal_used(s, where)
    _check_optics_physical(s, where)
    for key, vehicle in (("transmitter.vehicle", s.transmitter.vehicle),
                         ("receiver.vehicle", s.receiver.vehicle)):
        for field_name, expected in VEHICLES.of(vehicle).unstable_keys(vehicle, period):
            raise UserInputError(f"{where}: {key.split('.')[0]}.{field_name}: expected "
                                 f"{expected}")
        if VEHICLES.of(vehicle).own_hydrodynamics:
            from uwoc_mj.motion import native

            missing = native.missing()
            if missing is not None:
                raise UserInputError(f"{where}: {key}: {vehicle.kind!r} cannot run on this "
                                     f"machine: {missing}")
    tracker, optics = TRACKERS.of(s.estimator), RECEIVERS.of(s.receiver.optics)
    native_missing = getattr(tracker, "native_missing", None)
    if native_missing is not None and (problem := native_missing()) is not None:
        raise UserInputError(f"{where}: estimator.kind: {s.estimator.kind!r} cannot run on "
                             f"this machine: {problem}")
    if tracker.reads_qpd and not optics.has_quadrants:
        with_quadrants = [k for k in RECEIVERS if RECEIVERS[k].has_quadrants]
        raise UserInputError(
            f"{where}: estimator.kind: {tracker.kind!r} reads a quadrant detector: expected "
            f"receiver.optics = {' or '.join(map(repr, with_quadrants))}, got "
            f"receiver.optics = {optics.kind!r}")
    if s.topology.tx_steered and not s.topology.duplex and s.link.pointing == "beam":
        raise UserInputError(
            f"{where}: link.pointing: a steered transmitter on a one-way link has no beam from "
            "the receiver to point on: expected \"beacon\" (or link.mode = \"duplex\"), got "
            "\"beam\"")
    if s.duration_s < period:
        raise UserInputError(
            f"{where}: duration_s: expected at least one control period "
            f"({period} s), got {s.duration_s}")
    _check_name(s.name, where)
    if len(s.obstacles) > MAX_OCCLUDERS:  # bubbles are not in the MuJoCo model
        raise UserInputError(
            f"{where}: obstacles: expected at most {MAX_OCCLUDERS} obstacles (MuJoCo's "
            f"collision arena), got {len(s.obstacles)}")
    # A controller designed with the tracker's own R must be designable too.
    config.check(s.resolved().controller, "controller", where)


def _check_optics_physical(s: Scenario, where: str) -> None:
    """The receiver's optics as physics allows them at the light's wavelength (what its own
    table cannot check, its ``validate`` having no wavelength): a lens's blur spot no smaller
    than its diffraction limit, a lens no faster than the water's index allows with the
    detector in air, a concentrator that concentrates (docs/optics.md, "Optics no lens can
    be") and a detector's responsivity within the quantum limit (docs/photodetector.md)."""
    optics, wavelength = s.receiver.optics, s.transmitter.wavelength_nm
    water_index = float(seawater.refractive_index(wavelength))
    focal = getattr(optics, "focal_length_m", None)
    if focal is not None:
        fastest, d = min_f_number(water_index), optics.aperture_diameter_m
        if focal < fastest * d:
            raise UserInputError(
                f"{where}: receiver.focal_length_m: expected an f-number (focal_length_m / "
                f"aperture_diameter_m) of at least n_w / 2 = {fastest:.4g}, the fastest a lens "
                f"can be in water with the detector in air (Abbe's sine condition: its "
                f"image-side numerical aperture n_w D / (2 f) is at most 1; water index "
                f"{water_index:.4f} at transmitter.wavelength_nm = {wavelength:g} nm): with "
                f"aperture_diameter_m = {d:g} m, f >= {fastest * d:.4g} m; got {focal:g} m "
                f"(f/{focal / d:.3g})")
    spot = getattr(optics, "spot_diameter_m", None)
    if spot is not None:
        airy = diffraction_spot_m(optics.focal_length_m, optics.aperture_diameter_m,
                                  wavelength, water_index)
        if spot < airy:
            raise UserInputError(
                f"{where}: receiver.spot_diameter_m: expected at least the lens's diffraction "
                f"limit, the Airy disc 2.44 lambda f / (n_w D) = {airy:.3g} m (lambda = "
                f"transmitter.wavelength_nm = {wavelength:g} nm, f = {optics.focal_length_m:g} "
                f"m, D = {optics.aperture_diameter_m:g} m, water index {water_index:.4f}), got "
                f"{spot:g} m")
    given = getattr(s.receiver.detector, "responsivity_a_w", None)
    if given is not None:
        # A photon gives at most one electron before any gain: R = eta q lambda / (h c) with
        # the quantum efficiency eta at most 1 (fresh18, 25 Dec 2026: 2 A/W at 520 nm ran).
        limit = float(responsivity_from_qe(1.0, wavelength))
        if given > limit:
            raise UserInputError(
                f"{where}: receiver.detector.responsivity_a_w: expected at most the quantum "
                f"limit q lambda / (h c) = {limit:.4g} A/W at transmitter.wavelength_nm = "
                f"{wavelength:g} nm (a quantum efficiency of 1: R = eta q lambda / (h c); "
                f"the responsivity at unit gain, an APD's gain is apd_gain), got {given:g} "
                f"A/W (eta = {given / limit:.3g})")
    c = getattr(optics, "concentrator", None)
    if c is not None:
        outer = water_index if c.water_index is None else c.water_index
        sine = math.sin(math.radians(c.half_angle_deg))
        if c.index < outer * sine:
            raise UserInputError(
                f"{where}: receiver.concentrator.half_angle_deg: expected an acceptance whose "
                f"sine is at most index / water index = {c.index:g} / {outer:.4f} (an ideal "
                f"concentrator's gain (n_c / n_w)^2 / sin^2 of it is at least 1; beyond it "
                f"the entrance would be smaller than the detector), got {c.half_angle_deg:g} "
                f"deg (gain {(c.index / outer / sine) ** 2:.3g})")


def _check_transmitter_gimbal_used(s: Scenario, where: str) -> None:
    """The transmitter gimbal's start angles away from 0 only where it has a gimbal
    (steering = "gimbal" or a duplex transceiver): a fixed beam would ignore them, and stay
    on the receiver. (Its servo settings may stay, unused: a study of steering compares the
    same file fixed and steered.)"""
    if s.topology.has_transceiver:
        return
    unused = Transmitter()
    for name in ("initial_pan_deg", "initial_tilt_deg"):
        if getattr(s.transmitter, name) != getattr(unused, name):
            turn = (" (transmitter.aim_offset_deg turns a fixed beam)"
                    if name == "initial_pan_deg" else "")
            raise UserInputError(
                f"{where}: transmitter.{name}: expected only with transmitter.steering = "
                f"\"gimbal\" or link.mode = \"duplex\" (the transmitter's own gimbal), got "
                f"it with steering = {s.transmitter.steering!r} and mode = {s.link.mode!r}: "
                f"set transmitter.steering = \"gimbal\", or remove the key{turn}")


#: Most obstacles plus pooled bubbles: past about 2500 MuJoCo's collision pass runs out of
#: its arena (mj_stackAlloc) at the default memory size.
MAX_OCCLUDERS = 2000

#: Longest scenario name: it becomes part of a folder name (<name>-sweep-<stamp>-<n>).
MAX_NAME_CHARS = 100
#: ... and its bytes in UTF-8 (file systems limit a component to 255 bytes).
MAX_NAME_BYTES = 200
_NAME_FORBIDDEN = set('/\\:*?"<>|')


def _check_name(name: str, where: str) -> None:
    """``name`` names a folder under runs/: one safe path component, no way out of it."""
    expected = (f"{where}: name: expected a single file-name component (1-{MAX_NAME_CHARS} "
                f"characters and at most {MAX_NAME_BYTES} bytes in UTF-8, no / \\ : * ? \" "
                "< > |, control characters or leading dot)")
    bad = (not name or name != name.strip() or name.startswith(".")
           or len(name) > MAX_NAME_CHARS
           or len(name.encode("utf-8", "surrogatepass")) > MAX_NAME_BYTES
           or any(ch in _NAME_FORBIDDEN or ord(ch) < 0x20 or 0x7F <= ord(ch) < 0xA0
                  or 0xD800 <= ord(ch) <= 0xDFFF for ch in name))
    if bad:
        raise UserInputError(f"{expected}, got {name[:60]!r}{'...' if len(name) > 60 else ''}")


def check_replayable(s: Scenario, where: str, *, controller: bool = False,
                     estimator: bool = False) -> None:
    """Refuse (UserInputError) a scenario recorded from a run with a user's controller or
    estimator object unless that object is given again (``controller``, ``estimator``):
    without it the run is not the one recorded."""
    for key, given, kind in (("controller", controller, s.controller.kind),
                             ("estimator", estimator, s.estimator.kind)):
        name = getattr(s.user_objects, key)
        if name is not None and not given:
            raise UserInputError(
                f"{where}: user_objects.{key}: this run was made with a user's {key} object "
                f"({name}), so it cannot be replayed without that object: pass one to "
                f"uwoc_mj.simulate(scenario, {key}_object=...), or remove user_objects.{key} "
                f"to run {key}.kind = {kind!r} instead")


def load(path: str | Path, *, study: bool = False) -> Scenario:
    """Read and validate a scenario file; one written from a run with a plugin's kinds
    (:func:`dumps`) is refused, naming the plugin and the kind, where that plugin is not
    installed. ``study``: a study file's ``[sweep]`` table beside the scenario is left to
    ``uwoc-mj sweep`` (``sweep.load_sweep_file`` checks it), not refused as an unknown key."""
    table = read_table(path)
    if study:
        table.pop("sweep", None)
    require_plugins(recorded_plugins(Path(path).read_text(encoding="utf-8")), str(path))
    return from_dict(table, str(path))


# --------------------------------------------------------------------------- plugins


def kind_keys(cls: type | None = None, prefix: str = "") -> list[tuple[str, config.Registry]]:
    """(the dotted key that names the kind, its registry) of every kind field of the
    scenario's tables: ``("transmitter.beam", BEAMS)``, ``("estimator.kind", TRACKERS)``."""
    found = []
    for e in config.layout(Scenario if cls is None else cls):
        if e.form == "kind":
            found.append((prefix + (e.name if e.inline else f"{e.name}.{e.kind_key}"),
                          e.registry))
        elif e.form == "table":
            found.extend(kind_keys(e.typ, f"{prefix}{e.name}."))
    return found


def kind_at(s: Scenario, key: str) -> Any:
    """The config of the kind that dotted ``key`` (one of :func:`kind_keys`) names."""
    node = s
    for part in key.split("."):
        if part == config.KIND_KEY:
            break
        node = getattr(node, part)
    return node


def plugin_kinds(s: Scenario) -> list[PluginKind]:
    """The kinds ``s`` uses that an installed plugin provides."""
    found = []
    for key, registry in kind_keys():
        name = type(kind_at(s, key)).kind
        plugin = registry.plugin(name)
        if plugin is not None:
            found.append(PluginKind(key, name, *plugin))
    return found


class PluginKind(NamedTuple):
    """A kind a scenario uses and the plugin that provides it (written in the resolved
    scenario's header: :data:`PLUGIN_LINE`)."""

    key: str
    kind: str
    distribution: str
    version: str

    def line(self) -> str:
        return f"# plugin {self.distribution} {self.version}: {self.key} = {self.kind!r}"


#: A resolved scenario's header line for a plugin's kind (TOML comments: the file stays a
#: scenario any uwoc-mj reads).
PLUGIN_LINE = re.compile(r"^# plugin (\S+) (\S*): ([\w.]+) = '([^']*)'$")


def recorded_plugins(text: str) -> list[PluginKind]:
    """The plugins' kinds a resolved scenario's header records (:func:`dumps`)."""
    found = []
    for line in text.splitlines():
        if line and not line.startswith("#"):
            break  # the header ends at the first key
        match = PLUGIN_LINE.match(line)
        if match:
            found.append(PluginKind(match[3], match[4], match[1], match[2]))
    return found


def require_plugins(kinds, where: str) -> None:
    """Refuse (UserInputError) a run recorded with a plugin's kind that no installed plugin
    provides here, naming the plugin and the kind."""
    if not kinds:
        return
    installed = config.load_plugins()
    registries = dict(kind_keys())
    for k in kinds:
        registry = registries.get(k.key)
        if registry is not None and k.kind in registry:
            continue
        here = installed.get(k.distribution)
        why = (f"installed here as version {here.version}, which does not provide it"
               if here is not None else "not installed here")
        raise UserInputError(
            f"{where}: {k.key}: {k.kind!r} is a kind of the plugin {k.distribution} "
            f"{k.version}, {why}; expected that plugin installed (pip install "
            f"{k.distribution}) to run this again")


def read_table(path: str | Path) -> dict:
    """A scenario file's TOML table, read safely (size, encoding, nesting checked), not yet
    validated as a scenario (a sweep file has its own ``[sweep]`` table beside it)."""
    return config.read_toml(path, "scenario")


#: The gimbals left still, the baseline a tracker is judged against: no control, and the
#: still kind (``tracking/still.py``: no estimate, no scan, no search; ``search`` is a key all
#: trackers share, kept through a change of kind, so it is set off here too).
#: ``controller.kind = "none"`` alone keeps the scenario's tracker: its scan stage still
#: sweeps the detector and its search still turns the gimbal. ``uwoc-mj run --still`` and
#: benchmarks/zoo.py's still runs set these keys.
STILL_GIMBAL = {"controller.kind": "none", "estimator.kind": "still", "estimator.search": False}


def with_dotted(s: Scenario, values: dict, where: str = "overrides") -> Scenario:
    """``s`` with dotted keys set (``{"water.preset": "clear_ocean", "seed": 3}``), validated
    like file values: an unknown key or a bad value raises UserInputError naming it. Setting
    a kind (``receiver.optics``, ``controller.kind``) drops the old kind's settings; the new
    kind takes its defaults, or the values set beside it."""
    table = set_dotted(Scenario, _written(to_table(s, sparse=True)), values, where)
    return from_dict(table, where)


def with_overrides(s: Scenario, *, seed: int | None = None, controller: str | None = None,
                   duration_s: float | None = None, where: str = "command line",
                   estimator: str | None = None, dotted=None) -> Scenario:
    """Apply CLI overrides, validated like file values; ``dotted``: more dotted keys, set
    after them in the same change (``uwoc_mj.simulate``'s ``overrides``)."""
    values: dict[str, Any] = {}
    if seed is not None:
        values["seed"] = seed
    if controller is not None:
        values["controller.kind"] = controller
    if estimator is not None:
        values["estimator.kind"] = estimator
    if duration_s is not None:
        values["duration_s"] = duration_s
    values.update(dotted or {})
    return with_dotted(s, values, where) if values else s


# --------------------------------------------------------------------------- writing


def to_dict(s: Scenario) -> dict:
    """The scenario as plain TOML-ready data (tuples as lists, None left out)."""
    return _written(to_table(s))


def dumps(s: Scenario) -> str:
    """The resolved scenario as TOML, every default filled in; its header names the plugin
    behind each kind from one (:func:`plugin_kinds`), which :func:`load` asks for."""
    plugins = [k.line() for k in plugin_kinds(s)]
    if plugins:
        plugins.insert(0, "# Kinds from plugins, needed to run it again:")
    return dumps_toml(_written(to_table(s.resolved())), (
        "# Resolved by uwoc-mj: every key, defaults filled in. Run it again with",
        "#   uwoc-mj run scenario.toml", *plugins))


# --------------------------------------------------------------------------- reference


def key_reference_markdown() -> str:
    """The key table of docs/scenarios.md (a test keeps the docs in step with the code)."""
    config.load_plugins()
    header = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    return "\n".join(header + config.reference_rows(Scenario)) + "\n"


#: Where the JSON Schema of scenario files says it comes from (``uwoc-mj schema``).
SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def json_schema(*, sweep: bool = False) -> dict:
    """The JSON Schema (draft 2020-12) of scenario files, from the same fields and
    registries as the key table (:func:`key_reference_markdown`); ``uwoc-mj schema`` prints
    it. ``sweep`` adds the ``[sweep]`` table that ``uwoc-mj sweep`` reads beside the
    scenario. Cross-table checks (:func:`_check_consistency`: the control period a multiple
    of the timestep, the robots 0.5 m apart, ...) are the loader's alone. Installed
    plugins' kinds are among the choices."""
    config.load_plugins()
    schema = config.json_schema(Scenario)
    for old, instead in REPLACED_KEYS.items():  # refused: additionalProperties is false
        section, _, key = old.rpartition(".")
        schema["properties"][section]["properties"][key] = {
            "not": {}, "deprecated": True, "description": f"no longer taken: write {instead}"}
    for section, first, first_is, second, second_is in EXCLUSIVE_KEYS:
        schema["properties"][section]["allOf"].append(
            {"not": {"required": [first, second]},
             "description": f"{first} ({first_is}) or {second} ({second_is}), not both"})
    _state_single_key_checks(schema)
    if sweep:
        schema["properties"]["sweep"] = _sweep_schema()
    return {"$schema": SCHEMA_DIALECT,
            "title": "uwoc-mj scenario" + (" with a [sweep] table" if sweep else ""),
            "description": "A uwoc-mj scenario file (TOML): it names only what it changes "
            "from the defaults; keys carry their units. docs/scenarios.md has the key table.",
            **schema}


#: A name as :func:`_check_name` takes it: no leading dot or whitespace, no trailing
#: whitespace, no control characters (checked first: Python's ``$`` also matches before a
#: final newline), none of / \\ : * ? " < > |.
_NAME_PATTERN = (r'^(?![.\s])(?![\s\S]*\s$)(?![\s\S]*[\u0000-\u001f])'
                 r'[^/\\:*?"<>|\u0000-\u001f\u007f-\u009f]+$')


def _state_single_key_checks(schema: dict) -> None:
    """The loader's checks of one key beyond its type and range (:func:`_check_consistency`),
    stated in the schema: the name's rules, the axes, the obstacle limit. A name's limit of
    MAX_NAME_BYTES bytes of UTF-8 has no JSON Schema keyword: the schema takes the names
    that are surely within it (at most a quarter of MAX_NAME_BYTES characters, or up to
    MAX_NAME_CHARS characters of at most two bytes each, U+0000-U+07FF)."""
    properties = schema["properties"]
    name = properties["name"]
    name.update({"minLength": 1, "maxLength": MAX_NAME_CHARS, "pattern": _NAME_PATTERN,
                 "anyOf": [{"maxLength": MAX_NAME_BYTES // 4},
                           {"pattern": "^[\\u0000-\\u07ff]*$"}]})
    assert MAX_NAME_CHARS * 2 <= MAX_NAME_BYTES
    name["description"] += (f" (one file-name component: 1-{MAX_NAME_CHARS} characters, at "
                            f"most {MAX_NAME_BYTES} bytes of UTF-8, no leading dot, no "
                            "whitespace at either end, no control characters or "
                            "/ \\ : * ? \" < > |)")
    axes = properties["receiver"]["properties"]["axes"]
    axes.update({"maxItems": len(AXES), "uniqueItems": True, "contains": {"const": "pan"},
                 "enum": [list(AXES[:1]), list(AXES)]})
    properties["obstacles"]["maxItems"] = MAX_OCCLUDERS


#: One seed as ``uwoc-mj sweep`` reads it: 0 to 2**32 - 1 (4294967295), leading zeros allowed.
_SEED_PATTERN = ("0*(?:[0-9]{1,9}|[1-3][0-9]{9}|4[01][0-9]{8}|42[0-8][0-9]{7}|429[0-3][0-9]{6}"
                 "|4294[0-8][0-9]{5}|42949[0-5][0-9]{4}|429496[0-6][0-9]{3}|4294967[01][0-9]{2}"
                 "|42949672[0-8][0-9]|429496729[0-5])")
#: Seeds: comma-separated seeds or ranges "first-last" (blanks around each), at least one.
_SEED_PART = f"[ \\t]*(?:{_SEED_PATTERN}(?:[ \\t]*-[ \\t]*{_SEED_PATTERN})?[ \\t]*)?"
_SEEDS_PATTERN = f"^(?=[^0-9]*[0-9]){_SEED_PART}(?:,{_SEED_PART})*$"


def _sweep_schema() -> dict:
    return {"type": "object", "additionalProperties": False,
            "description": "read by uwoc-mj sweep (uwoc-mj run refuses it)",
            "properties": {
                "grid": {"type": "object", "description": "dotted scenario key -> its values",
                         "additionalProperties": {"type": "array", "minItems": 1},
                         "propertyNames": {"not": {"enum": ["seed", "controller.kind"]}}},
                "seeds": {"description": "\"0-4\", \"0,3,7\" or an array of seeds, each 0 "
                          "to 4294967295 (a range's first seed at most its last, and at "
                          "most 10000 seeds in all: the sweep checks these)",
                          "anyOf": [{"type": "string", "pattern": _SEEDS_PATTERN},
                                    {"type": "array", "minItems": 1,
                                     "items": {"type": "integer", "minimum": 0,
                                               "maximum": 2**32 - 1}}],
                          "default": "0-4"},
                "controllers": {"type": "array", "minItems": 1,
                                "items": {"enum": list(CONTROLLERS.names())},
                                "default": ["lqr", "p"]}}}


def update_docs(path: Path) -> None:
    """Rewrite the key table that ends ``path`` (everything after its '## Keys' heading)."""
    text = path.read_text()
    head = text[: text.index("## Keys") + len("## Keys")]
    path.write_text(f"{head}\n\n{key_reference_markdown()}")


if __name__ == "__main__":  # python -m uwoc_mj.scenario [docs/scenarios.md]
    import sys

    if len(sys.argv) > 1:
        update_docs(Path(sys.argv[1]))
    else:
        print(key_reference_markdown(), end="")
