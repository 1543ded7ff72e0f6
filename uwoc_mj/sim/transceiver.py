"""The transmitter's transceiver: its gimbal head in the model, and the ids of both ends' optics.

With ``transmitter.steering = "gimbal"`` the transmitter's hull carries a copy of the
receiver's gimbal head (``models/receiver/receiver.xml``'s ``rx_pan_link`` subtree: the pan
and tilt links with their Dynamixel XM430-W350 joints and velocity actuators, the scan stage
and its detector), attached by MjSpec in front of the LED's old place on the hull, every name
``rx_...`` of the copy renamed ``tx_...``. The beam rides on the head: the site ``tx_led`` moves
to ``tx_boresight``'s place on the tilt link (its z axis the pointing axis, scan excluded), and
the head's detector lens (``tx_led_lens``) is the transceiver's one aperture, which the
downlink's ray from the receiver must reach. The hull's dome keeps its place as ``tx_dome``.

With ``link.mode = "duplex"`` and a fixed beam, the transceiver is fixed to the hull: sites
``tx_photodiode`` and ``tx_boresight`` at the LED, behind the same dome.

The receiver's end of the uplink (its beam, or its beacon) leaves ``rx_boresight``, beside its
detector on the gimbal head and co-aligned with it; the receiver's detector lens is its
aperture. Frames of the transmitter's gimbal: its base is the hull (pan about the hull's z,
tilt about -y, as the receiver's about its base); at zero pan and tilt it points along the
hull's +x, as the fixed LED did.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from uwoc_mj.resources import models_dir
from uwoc_mj.scenario import Scenario

#: The transmitter's pan axis sits this far ahead of where the LED sat on the hull (m, hull
#: frame): the head (x within +-0.035 m of the axis) clears the dome (radius 0.02 m).
HEAD_AHEAD_M = 0.10
#: The receiver's gimbal subtree that the transmitter carries a copy of.
HEAD_BODY = "rx_pan_link"


def edit_spec(spec: mujoco.MjSpec, s: Scenario) -> None:
    """The transmitter's transceiver in ``spec`` (module docstring); nothing without one."""
    if not s.topology.has_transceiver:
        return
    hull = spec.body("tx_hull")
    led = spec.site("tx_led")
    led_pos = np.asarray(led.pos, dtype=float).copy()
    if not s.topology.tx_steered:
        for name in ("tx_photodiode", "tx_boresight"):
            hull.add_site(name=name, pos=led_pos, zaxis=[1.0, 0.0, 0.0], group=4,
                          size=[0.004, 0, 0])
        return
    spec.geom("tx_led_lens").name = "tx_dome"
    receiver = mujoco.MjSpec.from_file(str(models_dir() / "receiver" / "receiver.xml"))
    frame = hull.add_frame(pos=led_pos + [HEAD_AHEAD_M, 0.0, 0.0])
    frame.attach_body(receiver.body(HEAD_BODY), "tx_", "")
    for group in (spec.bodies, spec.joints, spec.geoms, spec.sites, spec.actuators,
                  spec.sensors, spec.cameras):
        for element in group:
            element.name = _renamed(element.name)
    for actuator in spec.actuators:  # their joints go by name
        actuator.target = _renamed(actuator.target)
    for sensor in spec.sensors:
        sensor.objname = _renamed(sensor.objname)
    spec.geom("tx_photodiode_lens").name = "tx_led_lens"
    tilt = spec.body("tx_tilt_link")
    boresight = np.asarray(spec.site("tx_boresight").pos, dtype=float).copy()
    spec.delete(led)
    tilt.add_site(name="tx_led", pos=boresight, zaxis=[1.0, 0.0, 0.0], group=4,
                  size=[0.005, 0, 0], rgba=[1.0, 0.9, 0.2, 1.0])
    light = spec.light("tx_led_light")
    settings = dict(cutoff=light.cutoff, exponent=light.exponent, diffuse=light.diffuse,
                    specular=light.specular, attenuation=light.attenuation,
                    castshadow=light.castshadow, type=light.type)
    spec.delete(light)
    tilt.add_light(name="tx_led_light", pos=boresight + [0.021, 0.0, 0.0], dir=[1.0, 0.0, 0.0],
                   mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED, **settings)
    # A strut from the nose to the pan yoke (decoration: no mass, blocks no light).
    hull.add_geom(name="tx_head_strut", type=mujoco.mjtGeom.mjGEOM_BOX,
                  pos=led_pos + [HEAD_AHEAD_M / 2, 0.0, -0.072],
                  size=[HEAD_AHEAD_M / 2 + 0.02, 0.01, 0.004], contype=0, conaffinity=0,
                  group=2, density=0.0, rgba=[0.55, 0.57, 0.6, 1.0])


def _renamed(name: str) -> str:
    """The copy's ``tx_rx_...`` names as ``tx_...``."""
    return "tx_" + name[len("tx_rx_"):] if name.startswith("tx_rx_") else name


@dataclass(frozen=True)
class EndIds:
    """One end's optics as the channel reads them (``optics.channel.ChannelIds``): the light
    comes from ``tx_led_site`` (its aperture ``tx_led_lens_geom``) to the detector
    ``rx_photodiode_site`` on ``rx_scan_body``, pointed by ``rx_boresight_site`` on a gimbal
    whose base is ``rx_base_body``. For the uplink the roles are the mirror of their names."""

    tx_led_site: int
    tx_led_lens_geom: int
    rx_photodiode_site: int
    rx_boresight_site: int
    rx_base_body: int
    rx_scan_body: int


@dataclass(frozen=True)
class GimbalIds:
    """One robot's gimbal: its joints' addresses and its actuators."""

    pan_qpos: int
    pan_dof: int
    tilt_qpos: int
    tilt_dof: int
    scan_pan_qpos: int
    scan_tilt_qpos: int
    act_pan: int
    act_tilt: int
    act_scan_pan: int
    act_scan_tilt: int
    #: Pan's and tilt's velocity loop: (velocity actuator, intvelocity actuator, joint).
    velocity_loop: tuple[tuple[int, int, int], tuple[int, int, int]]


def _id(m: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(m, kind, name)
    if index < 0:
        raise ValueError(f"model has no {kind.name[6:].lower()} named {name!r}")
    return index


def uplink_ids(m: mujoco.MjModel) -> EndIds:
    """From the receiver's boresight (its beam or beacon) to the transmitter's detector."""
    site, body, geom = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM
    detector = _id(m, site, "tx_photodiode")
    return EndIds(tx_led_site=_id(m, site, "rx_boresight"),
                  tx_led_lens_geom=_id(m, geom, "rx_photodiode_lens"),
                  rx_photodiode_site=detector, rx_boresight_site=_id(m, site, "tx_boresight"),
                  rx_base_body=_id(m, body, "tx_hull"),
                  rx_scan_body=int(m.site_bodyid[detector]))


def gimbal_ids(m: mujoco.MjModel, robot: str = "tx") -> GimbalIds | None:
    """The gimbal of ``robot`` ("rx" or "tx"), or None for a transceiver fixed to the hull."""
    joint, act = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR
    if mujoco.mj_name2id(m, joint, f"{robot}_pan") < 0:
        return None
    j = {name: _id(m, joint, f"{robot}_{name}") for name in ("pan", "tilt", "scan_pan",
                                                             "scan_tilt")}
    return GimbalIds(
        pan_qpos=int(m.jnt_qposadr[j["pan"]]), pan_dof=int(m.jnt_dofadr[j["pan"]]),
        tilt_qpos=int(m.jnt_qposadr[j["tilt"]]), tilt_dof=int(m.jnt_dofadr[j["tilt"]]),
        scan_pan_qpos=int(m.jnt_qposadr[j["scan_pan"]]),
        scan_tilt_qpos=int(m.jnt_qposadr[j["scan_tilt"]]),
        act_pan=_id(m, act, f"{robot}_pan_vel"), act_tilt=_id(m, act, f"{robot}_tilt_vel"),
        act_scan_pan=_id(m, act, f"{robot}_scan_pan_pos"),
        act_scan_tilt=_id(m, act, f"{robot}_scan_tilt_pos"),
        velocity_loop=tuple((_id(m, act, f"{robot}_{axis}_vel"),
                             _id(m, act, f"{robot}_{axis}_int"), j[axis])
                            for axis in ("pan", "tilt")))
