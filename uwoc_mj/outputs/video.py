"""Offscreen videos of a run (``uwoc-mj run --video`` writes DIR/video.mp4).

One video frame per recorded state (``uwoc_mj.sim.loop.FrameLog``: times in simulated seconds,
qpos rows of the model): the state is set into a private ``MjData``, drawn from one of the
model's cameras, and the optical link is added on top. The ``overview`` camera is framed for
the run (:func:`overview_camera`): from the side of the link and above, as scene.xml's camera
of that name looks at the default 5 m link, as far back as it takes to see both robots (their
whole paths in the trace: the transmitter's, and a floating receiver's) at any distance; the
haze moves back and the beam thickens with that distance (:func:`overview_fog_shift_m`), so
that a long link is not lost in the fog. Each robot is drawn where its state puts it (a
floating receiver's hull moves with its free joint).

- the beam, LED site ``tx_led`` to photodiode site ``rx_photodiode`` (world frame, metres),
  coloured by the received voltage of the control step in force (the last trace row with
  ``t_s`` <= the frame's time), V_d / max(V_d of the run) through dark blue -> cyan -> yellow;
  when that step's line of sight was blocked (``los`` = 0) there is no beam, only a short red
  stub at the LED;
- the gimbal's pointing axis (site ``rx_boresight``, scan excluded), a thin white line as long
  as the link, so that a misalignment shows as the angle between it and the beam;
- the receiver's field of view, given its half angle: a green ring about the photodiode's own
  axis (scan included) at :data:`_FOV_RING_DISTANCE_M`, of radius that distance x tan(half
  field of view): the transmitter is in view only while the beam passes inside it;
- a text box, top left unless the robots' images are there (then the first clear corner of
  top right, bottom left, bottom right; :func:`_draw_text_box`), its text scaled to the
  frame's height and its lines in columns to keep it within a third of the frame's height;
  where no corner is clear of the receiver and the transmitter (their drawn geoms' bounding
  spheres projected through the scene's camera: :func:`pixel_region`), its last lines are
  left out until one is: simulated time, pan misalignment phi (deg), V_d (V, with an SI prefix
  below 0.1 V: :func:`look.si_text`), pointing loss (dB), the scan angle psi (deg), the
  photodiode's off-axis angle against the half field of view (red beyond it), the
  supervisor's lock state, IN VIEW / NO SIGNAL / BLOCKED, DATA UP (its rate, kb/s below
  1 Mb/s) / DATA DOWN (why).

Rendering is offscreen only. MuJoCo picks its GL backend from ``MUJOCO_GL`` when ``mujoco`` is
first imported: ``gl.select_gl_backend_env`` (imports nothing from mujoco; call it first)
chooses EGL on a headless machine, or OSMesa if libEGL cannot be loaded at all;
``gl.ensure_gl_backend`` checks that a context can be made, falls back to another backend in
the same process where that can work, and otherwise names the ``MUJOCO_GL`` to start again
with. Videos are H.264 in MP4 (PyAV's libx264, yuv420p), written under a temporary name and
renamed when complete.

Speed: most of a frame is Mesa rasterising the model's 4x multisampled offscreen buffer
(``vis.quality.offsamples``; 0 renders faster, with jagged edges); H.264 encoding (x264
``veryfast``, one thread) runs beside the renderer. docs/performance.md has the measured
frame rates and the pipeline against the bare renderer.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from uwoc_mj.errors import STOPS_PENDING, UserInputError, raise_pending_stop
from uwoc_mj.outputs.gl import ensure_gl_backend
from uwoc_mj.outputs.look import power_rgb, relative_power, si_text, trace_rows
from uwoc_mj.sim.trace import LINK_STATES, LOCK_STATES

if TYPE_CHECKING:  # mujoco is imported lazily: select_gl_backend_env must run before it
    import mujoco

#: Trace columns the video reads.
TRACE_KEYS = ("t_s", "v_d", "phi_rad", "los", "pointing_loss_db", "in_view", "link_state",
              "rate_bps")
LED_SITE = "tx_led"
PHOTODIODE_SITE = "rx_photodiode"
BORESIGHT_SITE = "rx_boresight"
#: With a transceiver on the transmitter (docs/duplex.md): the uplink's columns, its
#: detector and the transmitter's pointing axis.
#: Trace columns the text box shows when the trace has them (scan, field of view, lock).
OPTIONAL_KEYS = ("psi_rad", "psi_tilt_rad", "off_axis_rad", "lock_state")
UPLINK_KEYS = ("uplink_los", "uplink_pointing_loss_db", "uplink_phi_rad", "uplink_link_state",
               "uplink_rate_bps", "tx_pointing_error_rad")
TX_PHOTODIODE_SITE = "tx_photodiode"
TX_BORESIGHT_SITE = "tx_boresight"
_UPLINK_CORE_RADIUS_M = 0.007

# Beam look, world metres: a bright core inside a faint glow; a red stub when blocked.
_CORE_RADIUS_M = 0.015
_GLOW_RADIUS_M = 0.06
_CORE_ALPHA, _GLOW_ALPHA = 0.95, 0.35
_STUB_LENGTH_M = 0.3
_STUB_RGBA = (0.95, 0.1, 0.1, 0.9)
_BUBBLE_RGBA = (0.85, 0.95, 1.0, 0.5)
#: The overview's view (scene.xml's camera "overview": from (2.5, -6, 5) onto the default
#: link's middle, (2.5, 0, 2)): looking down by this angle, never closer than this.
_OVERVIEW_ELEVATION_DEG = -math.degrees(math.atan2(3.0, 6.0))
_OVERVIEW_MIN_DISTANCE_M = math.hypot(3.0, 6.0)
#: Room kept around each robot's position in the overview (its hull, its gimbal and more), m.
_ROBOT_ROOM_M = 0.8
OVERVIEW_CAMERA = "overview"
_BORESIGHT_RADIUS_M = 0.004
_BORESIGHT_RGBA = (1.0, 1.0, 1.0, 0.55)
#: The field-of-view ring: its distance along the photodiode's axis (m), segments, their
#: radius (m) and colour; a half field of view beyond :data:`_FOV_RING_MAX_DEG` is drawn there.
_FOV_RING_DISTANCE_M = 0.4
_FOV_RING_SEGMENTS = 24
_FOV_RING_RADIUS_M = 0.008
_FOV_RING_RGBA = (0.45, 1.0, 0.6, 0.7)
_FOV_RING_MAX_DEG = 80.0
# --------------------------------------------------------------------------- frames

def overlay_of(scenario) -> dict:
    """What a scenario gives the text box and the ring (:class:`FrameRenderer`): the
    receiver's half field of view and, on a chain whose gain is set, the transimpedance its
    V_d is scaled to (``uwoc-mj run --video`` and ``Result.video`` alike)."""
    from uwoc_mj.sim.hardware import build_link

    return {"half_fov_deg": math.degrees(build_link(scenario).optics.half_fov_rad),
            "v_d_reference_v_a": getattr(scenario.channel.model, "transimpedance_v_a", None)}


class FrameRenderer:
    """Draws frames of one model from one camera, with the beam and the text box.

    ``trace`` maps at least ``TRACE_KEYS`` (t_s in s, v_d in V, phi_rad, los 1/0,
    pointing_loss_db) to arrays of
    one row per control step, ``t_s`` non-decreasing. Use as a context manager, or call
    :meth:`close`. The caller's ``model`` is not changed: its offscreen buffer size is enlarged
    only while the GL context is made, then restored.
    """

    def __init__(self, model: mujoco.MjModel, trace: Mapping[str, np.ndarray], *,
                 camera: str = "overview", width: int = 1280, height: int = 720,
                 shadows: bool = False, half_fov_deg: float | None = None,
                 first_qpos: np.ndarray | None = None,
                 first_mocap_pos: np.ndarray | None = None,
                 v_d_reference_v_a: float | None = None) -> None:
        """``first_qpos`` (and ``first_mocap_pos``): the first frame's state, when the caller
        knows it: the overview is framed on it here and the GL context made once, with the
        fog that framing needs (without it the overview is framed at the first frame, and a
        long link's context made again there)."""
        import mujoco

        #: The receiver's half field of view (deg): drawn as a ring, and the text box's
        #: off-axis angle is red beyond it (None: neither).
        self.half_fov_deg = half_fov_deg
        #: The transimpedance the trace's V_d is scaled to, on a chain whose gain is set
        #: (the physical chain): the text box says so, as states.png's axis does (fresh17:
        #: "V_d = 39.80 V" on a video of a +-10 V ADC). None: the paper's volts.
        self.v_d_reference_v_a = v_d_reference_v_a
        self.camera_id = camera_id(model, camera)
        self.camera = camera
        self.width, self.height = _check_size(width, height)
        self.trace = _check_trace(trace)
        self.backend = ensure_gl_backend()
        self._mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self._led = _site_id(model, LED_SITE)
        self._photodiode = _site_id(model, PHOTODIODE_SITE)
        self._boresight = _site_id(model, BORESIGHT_SITE)
        #: The uplink, drawn when the trace has it: (its detector, the transmitter's axis).
        self._uplink = None
        if "uplink_los" in self.trace:
            self._uplink = (_site_id(model, TX_PHOTODIODE_SITE),
                            _site_id(model, TX_BORESIGHT_SITE))
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        #: The overview, framed at the first frame (None: the model's camera as it is).
        self._overview = mujoco.MjvCamera() if camera == OVERVIEW_CAMERA else None
        self._framed = False
        #: How much thicker the beam and the pointing axis are drawn: the overview's distance
        #: over _OVERVIEW_MIN_DISTANCE_M (1 for the model's own cameras), so that they cover
        #: as many pixels on a long link as on the default one.
        self._scale = 1.0
        #: The robots' paths in the trace (the transmitter's; the receiver's, which moves
        #: when it floats), for the overview's framing: (n, 3) each, empty without them.
        self._paths = [_trace_path(trace, hull) for hull in ("tx", "rx")]
        self._bodies = (_body_id(model, "rx_base"), _body_id(model, "tx_hull"))
        #: The receiver's and the transmitter's drawn geoms (the text box keeps clear).
        self._subject_geoms = [subtree_geoms(model, b) for b in self._bodies]
        self.subjects: tuple[Rect, ...] = ()
        self.text_box: Rect | None = None
        self._shadows = bool(shadows)
        self._renderer = None
        if self._overview is not None and first_qpos is not None:
            self._place(first_qpos, first_mocap_pos)
            self.view(self.data)  # frames it and makes the renderer, its fog moved back
        if self._renderer is None:
            self._renderer = self._new_renderer(0.0)

    def _new_renderer(self, fog_shift_m: float) -> mujoco.Renderer:
        """A renderer with shadows as asked and scene.xml's underwater haze, moved back by
        ``fog_shift_m`` (MuJoCo fixes the fog when it makes the GL context)."""
        mj = self._mj
        renderer = _make_renderer(self.model, self.width, self.height, fog_shift_m)
        flags = renderer.scene.flags
        flags[mj.mjtRndFlag.mjRND_SHADOW] = self._shadows
        flags[mj.mjtRndFlag.mjRND_FOG] = True
        return renderer

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Free the GL context (safe to call twice)."""
        self._renderer.close()

    def frame(self, qpos: np.ndarray, time_s: float, row: int | None = None,
              mocap_pos: np.ndarray | None = None,
              spheres: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """The BGR image (height, width, 3) of state ``qpos`` at simulated time ``time_s``
        (OpenCV's order; :meth:`frame_rgb` gives RGB, which videos are encoded from).

        ``row`` is the trace row in force (default: found from ``time_s``); -1 for none.
        ``mocap_pos`` (nmocap, 3) places the moving obstacles; ``spheres`` (centres (n, 3),
        radii (n,)) are the bubbles, drawn as scene geoms (they are not in the model).
        """
        return cv2.cvtColor(self.frame_rgb(qpos, time_s, row, mocap_pos, spheres),
                            cv2.COLOR_RGB2BGR)

    def frame_rgb(self, qpos: np.ndarray, time_s: float, row: int | None = None,
                  mocap_pos: np.ndarray | None = None,
                  spheres: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """:meth:`frame` in RGB order, as the renderer reads it (no colour conversion). The
        array is this renderer's buffer: the next frame overwrites it."""
        d = self.data
        if row is None:
            row = int(trace_rows(self.trace["t_s"], np.array([time_s]))[0])
        self._place(qpos, mocap_pos)
        camera = self.view(d)  # first: framing a long link makes a new renderer
        self._renderer.update_scene(d, camera=camera)
        if spheres is not None:
            self._add_spheres(*spheres)
        self._add_boresight(self._boresight, self._led)
        if self._uplink is not None:
            self._add_boresight(self._uplink[1], self._boresight)
        self._add_beam(row)
        if self.half_fov_deg is not None:
            self._add_fov_ring()
        self._renderer.render(out=self._rgb)
        #: The robots' images in this frame, and the text box drawn clear of them.
        self.subjects = self._subjects()
        self.text_box = _draw_text_box(self._rgb, self._text_lines(time_s, row), rgb=True,
                                       avoid=self.subjects)
        return self._rgb

    def _subjects(self) -> tuple[Rect, ...]:
        """The pixel rectangles of the receiver's and the transmitter's images (the scene
        just drawn: its camera), for the text box to keep clear of."""
        scene = self._renderer.scene
        camera = self._mj.mjv_averageCamera(scene.camera[0], scene.camera[1])
        rects = (pixel_region(self.model, self.data, camera, geoms, self.width, self.height)
                 for geoms in self._subject_geoms)
        return tuple(r for r in rects if r is not None)

    def _place(self, qpos: np.ndarray, mocap_pos: np.ndarray | None) -> None:
        """The frame's state into this renderer's MjData, forward kinematics done."""
        d = self.data
        d.qpos[:] = qpos
        if mocap_pos is not None:
            d.mocap_pos[:] = mocap_pos
        self._mj.mj_forward(self.model, d)

    def view(self, d) -> int | mujoco.MjvCamera:
        """The camera a frame of state ``d`` is drawn from: the model's, or the overview
        framed at the first frame on the receiver, the transmitter and their paths."""
        if self._overview is None:
            return self.camera_id
        if not self._framed:
            rx, tx = (d.xpos[b].copy() for b in self._bodies)
            paths = [p[np.all(np.isfinite(p), axis=1)] for p in self._paths]
            lookat, distance, azimuth, elevation = overview_camera(
                rx, tx, np.vstack([tx[None, :], *paths]), self.model.vis.global_.fovy,
                self.width / self.height)
            cam = self._overview
            cam.type = self._mj.mjtCamera.mjCAMERA_FREE
            cam.lookat[:], cam.distance = lookat, distance
            cam.azimuth, cam.elevation = azimuth, elevation
            self._scale = distance / _OVERVIEW_MIN_DISTANCE_M
            shift = overview_fog_shift_m(distance)
            if self._renderer is None or shift > 0.0:  # (None: made here, framed first)
                if self._renderer is not None:
                    self._renderer.close()
                self._renderer = self._new_renderer(shift)
            self._framed = True
        return self._overview

    def _add_boresight(self, site: int, far_site: int) -> None:
        """A gimbal's pointing axis (scan excluded) as a thin white line as long as the link:
        beside the beam it shows the misalignment."""
        start = self.data.site_xpos[site].copy()
        axis = self.data.site_xmat[site].reshape(3, 3)[:, 2]
        length = float(np.linalg.norm(self.data.site_xpos[far_site] - start))
        self._add_capsule(start, start + axis * length, _BORESIGHT_RADIUS_M * self._scale,
                          _BORESIGHT_RGBA)

    def _add_fov_ring(self) -> None:
        """The field of view as a ring of capsules about the photodiode's z axis (scan
        included), as many segments as the scene has room for."""
        centre_axis = self.data.site_xmat[self._photodiode].reshape(3, 3)
        origin = self.data.site_xpos[self._photodiode]
        radius = _FOV_RING_DISTANCE_M * math.tan(math.radians(min(self.half_fov_deg,
                                                                  _FOV_RING_MAX_DEG)))
        angles = np.linspace(0.0, 2.0 * math.pi, _FOV_RING_SEGMENTS + 1)
        local = np.stack([radius * np.cos(angles), radius * np.sin(angles),
                          np.full_like(angles, _FOV_RING_DISTANCE_M)], axis=1)
        points = origin + local @ centre_axis.T
        scene = self._renderer.scene
        for a, b in zip(points[:-1], points[1:], strict=True):
            if scene.ngeom >= scene.maxgeom:
                break
            self._add_capsule(a, b, _FOV_RING_RADIUS_M, _FOV_RING_RGBA)

    def _add_beam(self, row: int) -> None:
        if row < 0:
            return
        led = self.data.site_xpos[self._led].copy()
        photodiode = self.data.site_xpos[self._photodiode].copy()
        scale = self._scale
        if self.trace["los"][row] > 0.5:
            rgb = power_rgb(relative_power(self.trace["pointing_loss_db"][row]))
            self._add_capsule(led, photodiode, _GLOW_RADIUS_M * scale, (*rgb, _GLOW_ALPHA))
            self._add_capsule(led, photodiode, _CORE_RADIUS_M * scale, (*rgb, _CORE_ALPHA))
        else:
            span = photodiode - led
            length = float(np.linalg.norm(span))
            if length > 0:
                end = led + span * min(1.0, _STUB_LENGTH_M * scale / length)
                self._add_capsule(led, end, _CORE_RADIUS_M * scale, _STUB_RGBA)
        if self._uplink is not None and self.trace["uplink_los"][row] > 0.5:
            # The uplink shares the downlink's line: a thin core inside it, by its own power.
            start = self.data.site_xpos[self._boresight].copy()
            end = self.data.site_xpos[self._uplink[0]].copy()
            rgb = power_rgb(relative_power(self.trace["uplink_pointing_loss_db"][row]))
            self._add_capsule(start, end, _UPLINK_CORE_RADIUS_M * scale, (*rgb, 1.0))

    def _add_spheres(self, centres: np.ndarray, radii: np.ndarray) -> None:
        """Bubbles as translucent spheres, as many as the scene has room for."""
        mj, scene = self._mj, self._renderer.scene
        rgba = np.asarray(_BUBBLE_RGBA, dtype=np.float32)
        for centre, radius in zip(centres, radii, strict=True):
            if scene.ngeom >= scene.maxgeom - 2:  # keep room for the beam
                break
            geom = scene.geoms[scene.ngeom]
            mj.mjv_initGeom(geom, mj.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0.0, 0.0]),
                            np.asarray(centre, dtype=float), np.eye(3).ravel(), rgba)
            geom.transparent = True
            geom.category = mj.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1

    def _add_capsule(self, start: np.ndarray, end: np.ndarray, radius_m: float,
                     rgba: tuple[float, float, float, float]) -> None:
        """Append a glowing capsule to the scene (after update_scene, before render)."""
        mj, scene = self._mj, self._renderer.scene
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"the scene is full ({scene.maxgeom} geoms): cannot draw the beam")
        geom = scene.geoms[scene.ngeom]
        mj.mjv_initGeom(geom, mj.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                        np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        mj.mjv_connector(geom, mj.mjtGeom.mjGEOM_CAPSULE, radius_m, start, end)
        geom.emission = 1.0  # self-lit: the same colour in light and shade
        geom.specular = 0.0
        geom.castshadow = False
        geom.transparent = rgba[3] < 1.0
        geom.category = mj.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1

    def _text_lines(self, time_s: float, row: int) -> list[tuple[str, tuple[int, int, int]]]:
        white = (235, 235, 235)
        lines = [(f"t = {time_s:.1f} s", white)]
        if row < 0:
            return [*lines, ("phi = n/a", white), ("V_d = n/a", white),
                    ("pointing loss n/a", white), ("view n/a", white), ("data n/a", white)]
        phi_deg = math.degrees(float(self.trace["phi_rad"][row]))
        green, red = (80, 220, 80), (60, 60, 235)
        if self.trace["los"][row] < 0.5:
            view = ("BLOCKED", red)
        elif self.trace["in_view"][row] > 0.5:
            view = ("IN VIEW", green)
        else:
            view = ("NO SIGNAL", red)
        state = int(self.trace["link_state"][row])
        data = (f"DATA UP {si_text(self.trace['rate_bps'][row], 'b/s', 6, 1)}", green) \
            if state == 0 else (f"DATA DOWN ({LINK_STATES.get(state, '?')})", red)
        return [
            *lines,
            (f"phi = {phi_deg:+.2f} deg", white),
            (f"V_d = {si_text(self.trace['v_d'][row], 'V')}"
             + ("" if self.v_d_reference_v_a is None else
                f" at {self.v_d_reference_v_a:g} V/A"), white),
            (f"pointing loss {float(self.trace['pointing_loss_db'][row]):.1f} dB", white),
            *self._scan_lines(row), view, data, *self._uplink_lines(row),
        ]

    def _scan_lines(self, row: int) -> list[tuple[str, tuple[int, int, int]]]:
        """The scan angle psi, the off-axis angle against the half field of view and the
        lock state, each when the trace has its column."""
        white, green, red = (235, 235, 235), (80, 220, 80), (60, 60, 235)
        tr, lines = self.trace, []
        if "psi_rad" in tr:
            psi = f"psi = {math.degrees(float(tr['psi_rad'][row])):+.1f}"
            tilt = float(tr["psi_tilt_rad"][row]) if "psi_tilt_rad" in tr else math.nan
            lines.append((psi + (f", {math.degrees(tilt):+.1f}" if math.isfinite(tilt)
                                 else "") + " deg", white))
        if "off_axis_rad" in tr:
            off = math.degrees(abs(float(tr["off_axis_rad"][row])))
            if self.half_fov_deg is None:
                lines.append((f"off axis {off:.1f} deg", white))
            else:
                lines.append((f"off axis {off:.1f} deg (half FOV {self.half_fov_deg:.1f})",
                              green if off <= self.half_fov_deg else red))
        if "lock_state" in tr and math.isfinite(state := float(tr["lock_state"][row])):
            lines.append((f"LOCK {LOCK_STATES.get(int(state), '?')}", white))
        return lines

    def _uplink_lines(self, row: int) -> list[tuple[str, tuple[int, int, int]]]:
        """The transmitter's end: its beam's error, its gimbal's, the uplink's data."""
        if self._uplink is None:
            return []
        white, green, red = (235, 235, 235), (80, 220, 80), (60, 60, 235)
        tr = self.trace
        lines = [(f"TX beam off {math.degrees(float(tr['tx_pointing_error_rad'][row])):.2f} "
                  "deg", white),
                 (f"TX phi = {math.degrees(float(tr['uplink_phi_rad'][row])):+.2f} deg", white)]
        state = tr["uplink_link_state"][row]
        if np.isfinite(state):  # a duplex link
            state = int(state)
            lines.append((f"UPLINK UP {si_text(tr['uplink_rate_bps'][row], 'b/s', 6, 1)}",
                          green) if state == 0 else
                         (f"UPLINK DOWN ({LINK_STATES.get(state, '?')})", red))
        return lines


def _trace_path(trace: Mapping[str, np.ndarray], hull: str) -> np.ndarray:
    """``hull``'s ("tx", "rx") positions in the trace (``tx_x_m``, ...), (n, 3); empty when
    the trace lacks them (a trace written before the receiver's columns)."""
    path = [trace.get(f"{hull}_{a}_m") for a in "xyz"]
    if any(c is None for c in path):
        return np.empty((0, 3))
    return np.column_stack([np.asarray(c, dtype=float).ravel() for c in path])


#: The text box's height is kept within this fraction of the frame's where its lines fit in
#: columns (more columns rather than a box that reaches the robots: fresh19's duplex video at
#: 640x360 had a box 61 % of the frame high, over the receiver).
_BOX_MAX_HEIGHT_FRACTION = 0.34
#: The text's smallest scale (OpenCV's Hershey simplex; about 7 px capitals).
_MIN_TEXT_SCALE = 0.3
#: Where the box may go, in the order tried: (from the right, from the bottom).
_CORNERS = ((False, False), (True, False), (False, True), (True, True))

Rect = tuple[int, int, int, int]  # x0, y0, x1, y1 (pixels, x1 and y1 excluded)


def _overlaps(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _box_layout(lines: list[tuple[str, tuple[int, int, int]]], width: int, height: int
                ) -> tuple[float, int, int, int, list[list[tuple[str, tuple[int, int, int]]]],
                           list[int], int, int]:
    """The text box sized to the frame: (scale, thickness, line height, pad, columns of
    lines, the columns' widths, box width, box height). The text scales with the frame's
    height; the lines fill as few columns as keep the box within
    :data:`_BOX_MAX_HEIGHT_FRACTION` of the frame's height and its width within the frame."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = max(_MIN_TEXT_SCALE, 0.75 * height / 720)
    thickness = max(1, round(2 * height / 720))
    sizes = [cv2.getTextSize(text, font, scale, thickness)[0] for text, _ in lines]
    line_h = int(max(h for _, h in sizes) * 1.7)
    pad = max(4, int(0.5 * line_h))
    best = None
    for n_columns in range(1, len(lines) + 1):
        rows = math.ceil(len(lines) / n_columns)
        columns = [list(range(i * rows, min(len(lines), (i + 1) * rows)))
                   for i in range(n_columns)]
        columns = [c for c in columns if c]
        widths = [max(sizes[i][0] for i in c) for c in columns]
        box_w = pad * (len(columns) + 1) + sum(widths)
        box_h = 2 * pad + line_h * rows
        if box_w > width and best is not None:
            break  # wider than the frame: the last that fitted
        best = ([[lines[i] for i in c] for c in columns], widths, box_w, box_h)
        if box_h <= _BOX_MAX_HEIGHT_FRACTION * height:
            break
    columns, widths, box_w, box_h = best
    return scale, thickness, line_h, pad, columns, widths, min(width, box_w), min(height, box_h)


def _draw_text_box(image: np.ndarray, lines: list[tuple[str, tuple[int, int, int]]],
                   rgb: bool = False, avoid: tuple[Rect, ...] = ()) -> Rect | None:
    """Text lines (BGR colours) on a translucent dark box sized to the frame
    (:func:`_box_layout`), in the first corner of :data:`_CORNERS` (top left first) where it
    covers none of the pixel rectangles ``avoid`` (the robots' images); where no corner is
    clear, the last lines are left out until one is (the subject stays in sight; at the
    least, no box). ``rgb``: the image is in RGB order (the colours are swapped to match).
    Returns the box drawn (None: none)."""
    if rgb:
        lines = [(text, color[::-1]) for text, color in lines]
    height, width = image.shape[:2]
    for n in range(len(lines), 0, -1):
        scale, thickness, line_h, pad, columns, widths, box_w, box_h = _box_layout(
            lines[:n], width, height)
        for right, bottom in _CORNERS:
            x0 = width - box_w if right else 0
            y0 = height - box_h if bottom else 0
            rect = (x0, y0, x0 + box_w, y0 + box_h)
            if not any(_overlaps(rect, other) for other in avoid):
                break
        else:
            continue
        box = image[rect[1]:rect[3], rect[0]:rect[2]]
        box[:] = (box * 0.4).astype(np.uint8)
        x = x0 + pad
        for column, column_w in zip(columns, widths, strict=True):
            for i, (text, color) in enumerate(column):
                cv2.putText(image, text, (x, y0 + pad + int(line_h * (i + 0.75))),
                            cv2.FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv2.LINE_AA)
            x += column_w + pad
        return rect
    return None


def pixel_region(model: mujoco.MjModel, data: mujoco.MjData, camera: mujoco.MjvGLCamera,
                  geoms: np.ndarray, width: int, height: int) -> Rect | None:
    """The pixel rectangle that holds the images of ``geoms`` (ids; each its bounding sphere,
    ``geom_rbound`` about ``geom_xpos``) seen by MuJoCo's GL camera ``camera`` (the scene's
    two eyes averaged, ``mjv_averageCamera``) in a ``width`` x ``height`` frame, clipped to it
    (None: none in front of the camera). Its frustum is MuJoCo's: ``frustum_width`` the half
    width at the near plane, or (0) the half height times the aspect."""
    pos, forward, up = (np.array(v, dtype=float) for v in (camera.pos, camera.forward,
                                                           camera.up))
    right = np.cross(forward, up)
    near, bottom, top = camera.frustum_near, camera.frustum_bottom, camera.frustum_top
    half_w = camera.frustum_width or 0.5 * (top - bottom) * width / height
    left = camera.frustum_center - half_w
    offset = data.geom_xpos[geoms] - pos
    depth = offset @ forward
    radius = model.geom_rbound[geoms]
    ahead = depth > radius + 1e-6  # wholly in front: a sphere reaching behind is left out
    if not ahead.any():
        return None
    depth, offset, radius = depth[ahead], offset[ahead], radius[ahead]
    x = (offset @ right) * near / depth
    y = (offset @ up) * near / depth
    # A sphere's image off the axis is an ellipse stretched along the radial direction by
    # about 1 / cos^2 of its angle off the axis: 1 + tan^2.
    r = radius * near / depth
    grow = 1.0 + (x * x + y * y) / (near * near)
    cols = ((x - left) / (2 * half_w)) * width
    rows = ((top - y) / (top - bottom)) * height
    r_px = r * grow * height / (top - bottom)
    x0, x1 = np.min(cols - r_px), np.max(cols + r_px)
    y0, y1 = np.min(rows - r_px), np.max(rows + r_px)
    if x1 < 0 or y1 < 0 or x0 >= width or y0 >= height:
        return None
    return (max(0, int(math.floor(x0))), max(0, int(math.floor(y0))),
            min(width, int(math.ceil(x1)) + 1), min(height, int(math.ceil(y1)) + 1))


def subtree_geoms(model: mujoco.MjModel, body: int) -> np.ndarray:
    """The geoms drawn (groups 0-2, MuJoCo's visible by default; not transparent; a bounding
    sphere) of ``body`` and the bodies below it."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[body] = True
    for b in range(body + 1, model.nbody):  # a body's parent comes before it
        inside[b] = inside[model.body_parentid[b]]
    return np.flatnonzero(inside[model.geom_bodyid] & (model.geom_group < 3)
                          & (model.geom_rgba[:, 3] > 0) & (model.geom_rbound > 0))


def _make_renderer(model: mujoco.MjModel, width: int, height: int,
                   fog_shift_m: float = 0.0) -> mujoco.Renderer:
    """A renderer of ``width`` x ``height`` px, the model's offscreen buffer enlarged if need
    be and its fog moved back by ``fog_shift_m`` (m) for the context's creation only (MuJoCo
    sizes its framebuffer and sets the fog then)."""
    import mujoco

    global_, fog = model.vis.global_, model.vis.map
    saved = (global_.offwidth, global_.offheight, fog.fogstart, fog.fogend)
    global_.offwidth, global_.offheight = max(saved[0], width), max(saved[1], height)
    # fogstart / fogend are in units of the model's extent.
    fog.fogstart += fog_shift_m / model.stat.extent
    fog.fogend += fog_shift_m / model.stat.extent
    try:
        return mujoco.Renderer(model, height=height, width=width)
    finally:
        global_.offwidth, global_.offheight, fog.fogstart, fog.fogend = saved


def overview_camera(receiver: np.ndarray, transmitter: np.ndarray, others: np.ndarray,
                    fovy_deg: float, aspect: float) -> tuple[np.ndarray, float, float, float]:
    """A free camera that sees the receiver, the transmitter and the points ``others`` (n, 3;
    the transmitter's path), each with _ROBOT_ROOM_M around it, in a frame of vertical field
    of view ``fovy_deg`` and width / height ``aspect``: (lookat, distance (m), azimuth,
    elevation (deg), MuJoCo's free-camera angles). It looks across the link, horizontally at
    right angles to the receiver-to-transmitter line (the receiver on the left) and down by
    _OVERVIEW_ELEVATION_DEG, at the middle of the points' bounding box, from the distance at
    which the farthest point still fits (a point q off the middle at depth z along the view
    needs distance >= (|q . right| + room) / tan(hfov / 2) - (z - room), and the same with up
    and vfov: the room also on the side facing the camera), and never closer than
    _OVERVIEW_MIN_DISTANCE_M."""
    points = np.vstack([receiver, transmitter, np.reshape(others, (-1, 3))])
    line = np.asarray(transmitter, dtype=float) - np.asarray(receiver, dtype=float)
    azimuth = math.degrees(math.atan2(line[0], -line[1])) if math.hypot(line[0], line[1]) \
        > 1e-9 else 90.0  # the side direction z x line
    el, az = math.radians(_OVERVIEW_ELEVATION_DEG), math.radians(azimuth)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(forward, up)
    lookat = (points.min(axis=0) + points.max(axis=0)) / 2.0
    tan_v = math.tan(math.radians(fovy_deg) / 2.0)
    tan_h = tan_v * aspect
    q = points - lookat
    depth = q @ forward
    need = np.maximum((np.abs(q @ right) + _ROBOT_ROOM_M) / tan_h,
                      (np.abs(q @ up) + _ROBOT_ROOM_M) / tan_v) - depth + _ROBOT_ROOM_M
    distance = max(_OVERVIEW_MIN_DISTANCE_M, float(np.max(need)))
    return lookat, distance, azimuth, _OVERVIEW_ELEVATION_DEG


def overview_fog_shift_m(distance_m: float) -> float:
    """How far (m) the haze (scene.xml's, from 3 m to 12 m off the camera, for its camera 6.7
    m from the default link) moves back for an overview at ``distance_m``: as far as the camera
    is beyond _OVERVIEW_MIN_DISTANCE_M, so that the robots are seen through as much haze at any
    distance and a long link is not lost in the fog (0 for the default link)."""
    return max(0.0, distance_m - _OVERVIEW_MIN_DISTANCE_M)


def _body_id(model: mujoco.MjModel, name: str) -> int:
    import mujoco

    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if index < 0:
        raise ValueError(f"the model has no body {name!r}")
    return index


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """The id of the named camera; :class:`UserInputError` naming it and the model's cameras."""
    import mujoco

    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if index < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) or f"#{i}"
                 for i in range(model.ncam)]
        raise UserInputError(f"camera {camera!r}: the model has no such camera; expected one "
                             f"of {', '.join(names) or '(none)'}")
    return index


def _site_id(model: mujoco.MjModel, name: str) -> int:
    import mujoco

    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if index < 0:
        raise ValueError(f"the model has no site named {name!r}: cannot draw the beam")
    return index


def _check_size(width: int, height: int) -> tuple[int, int]:
    if not (isinstance(width, int) and isinstance(height, int)
            and 16 <= width <= 7680 and 16 <= height <= 4320):
        raise UserInputError(f"video size: expected integers from 16x16 to 7680x4320, got "
                             f"{width!r}x{height!r}")
    if width % 2 or height % 2:
        raise UserInputError(f"video size: expected even width and height (H.264's yuv420p "
                             f"needs even sizes), got {width}x{height}")
    return width, height


def _check_trace(trace: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    missing = [key for key in TRACE_KEYS if key not in trace]
    if missing:
        raise ValueError(f"trace: missing columns {', '.join(missing)} (needs "
                         f"{', '.join(TRACE_KEYS)})")
    keys = TRACE_KEYS
    if "uplink_d_m" in trace and np.isfinite(np.asarray(trace["uplink_d_m"], dtype=float)).any():
        keys = TRACE_KEYS + UPLINK_KEYS
    keys = keys + tuple(key for key in OPTIONAL_KEYS if key in trace)
    columns = {key: np.asarray(trace[key], dtype=float).ravel() for key in keys}
    lengths = {key: c.size for key, c in columns.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"trace: columns of different lengths {lengths}")
    if np.any(np.diff(columns["t_s"]) < 0):
        raise ValueError("trace: t_s must be non-decreasing")
    return columns


# --------------------------------------------------------------------------- video

#: x264's constant rate factor: its own default, visually good for these scenes.
DEFAULT_CRF = 23
#: x264 speed preset: "veryfast" keeps encoding well below the software renderer's frame time.
X264_PRESET = "veryfast"
#: x264 threads: one. The software renderer (Mesa's llvmpipe) already works on every core, and
#: x264's own threads compete with it; one thread keeps well ahead of the renderer
#: (docs/performance.md has both measurements).
X264_THREADS = 1


class H264Writer:
    """RGB frames to an H.264 (yuv420p) MP4 with PyAV, which browsers, slides and GitHub play.

    PyAV's wheels include FFmpeg with libx264. ``fps`` may be fractional. Frames are encoded on
    a background thread (PyAV releases the GIL while x264 works), so encoding overlaps with
    rendering the next frame; :meth:`close` waits for it and re-raises its error.
    """

    def __init__(self, path: Path, width: int, height: int, fps: float, crf: int) -> None:
        import queue
        import threading

        import av

        if not (isinstance(crf, int) and 0 <= crf <= 51):
            raise UserInputError(f"video --crf: expected an integer from 0 to 51, got {crf!r}")
        self._container = av.open(str(path), mode="w", format="mp4")
        try:
            rate = Fraction(fps).limit_denominator(1001000)
            stream = self._container.add_stream("libx264", rate=rate)
            stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
            stream.options = {"crf": str(crf), "preset": X264_PRESET,
                              "threads": str(X264_THREADS)}
        except BaseException:
            self._container.close()
            raise
        self._stream, self._av = stream, av
        self._closed = False
        self._error: BaseException | None = None
        self._queue: queue.Queue = queue.Queue(maxsize=4)
        self._thread = threading.Thread(target=self._encode_all, daemon=True)
        self._thread.start()

    def _encode_all(self) -> None:
        while True:
            rgb = self._queue.get()
            if rgb is None:
                return
            if self._error is not None:
                continue
            try:
                frame = self._av.VideoFrame.from_ndarray(rgb, format="rgb24")
                for packet in self._stream.encode(frame):
                    self._container.mux(packet)
            except BaseException as error:  # noqa: BLE001 - re-raised by write/close
                self._error = error

    def write(self, rgb: np.ndarray) -> None:
        """Queue one RGB frame (height, width, 3) uint8; the writer keeps it until encoded."""
        if self._error is not None:
            raise self._error
        self._queue.put(rgb)

    def close(self) -> None:
        """Finish encoding, flush the encoder and the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(None)
        self._thread.join()
        try:
            if self._error is None:
                for packet in self._stream.encode():
                    self._container.mux(packet)
        finally:
            self._container.close()
        if self._error is not None:
            raise self._error


def render_video(model: mujoco.MjModel, times: np.ndarray, qpos: np.ndarray,
                 trace: Mapping[str, np.ndarray], out_path: str | os.PathLike, *,
                 camera: str = "overview", width: int = 1280, height: int = 720,
                 fps: float = 30.0, shadows: bool = False,
                 progress: Callable[[int, int], None] | None = None,
                 mocap_pos: np.ndarray | None = None, crf: int = DEFAULT_CRF,
                 spheres: list[tuple[np.ndarray, np.ndarray]] | None = None,
                 half_fov_deg: float | None = None,
                 v_d_reference_v_a: float | None = None) -> dict:
    """Write an H.264 MP4 video of the states ``qpos`` (n, nq) at simulated ``times`` (n,), s.

    ``mocap_pos`` (n, nmocap, 3), if given, places the mocap bodies (obstacles); ``spheres``,
    one (centres, radii) pair per frame, draws the bubbles.

    One video frame per state, played at ``fps`` frames per second (the video runs in
    simulated time when ``fps`` is the rate the frames were sampled at). ``trace``: control
    step columns, see :class:`FrameRenderer`. ``progress(i, n)`` is called after frame ``i``
    (0-based) of ``n`` is written. The file appears at ``out_path`` (replacing any file there)
    only when complete: it is written as ``<stem>.partial<suffix>`` beside it and renamed;
    on any error, Ctrl-C included, the partial file is removed. The caller's model is left
    unchanged.

    ``half_fov_deg``, the receiver's half field of view, draws its ring and colours the text
    box's off-axis angle (:class:`FrameRenderer`).

    ``crf`` is x264's constant rate factor (0 lossless ... 51; 23 its default, lower is better).

    Returns: frames, width, height, fps, seconds_of_video, wall_time_s, frames_per_s (render
    and encode throughput), camera, backend.
    """
    started = time.perf_counter()
    times = np.asarray(times, dtype=float).ravel()
    qpos = np.asarray(qpos, dtype=float)
    if times.size == 0 or qpos.shape != (times.size, model.nq):
        raise ValueError(f"times (n,) and qpos (n, nq={model.nq}) with n >= 1 expected, got "
                         f"{times.shape} and {qpos.shape}")
    if not (math.isfinite(fps) and fps > 0):
        raise UserInputError(f"video fps: expected a positive number, got {fps!r}")
    out = Path(out_path)
    if not out.parent.is_dir():
        raise FileNotFoundError(f"{out}: the folder {out.parent} does not exist")
    partial = out.with_name(f"{out.stem}.partial{out.suffix}")
    # Checks camera, size and trace, and makes the GL context, before any file exists.
    renderer = FrameRenderer(model, trace, camera=camera, width=width, height=height,
                             shadows=shadows, half_fov_deg=half_fov_deg, first_qpos=qpos[0],
                             v_d_reference_v_a=v_d_reference_v_a,
                             first_mocap_pos=None if mocap_pos is None else mocap_pos[0])
    writer = None
    done = False
    try:
        partial.unlink(missing_ok=True)  # a stale file or a planted symlink: never written
        os.close(os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
        writer = H264Writer(partial, width, height, fps, crf)
        rows = trace_rows(renderer.trace["t_s"], times)
        n = times.size
        for i in range(n):  # the renderer's buffer is reused: the writer gets a copy
            if STOPS_PENDING:  # a stop whose raise Python swallowed (errors.py)
                raise_pending_stop()
            writer.write(renderer.frame_rgb(qpos[i], float(times[i]), int(rows[i]),
                                            None if mocap_pos is None else mocap_pos[i],
                                            None if spheres is None else spheres[i]).copy())
            if progress is not None:
                progress(i, n)
        writer.close()
        os.replace(partial, out)
        done = True
    finally:
        try:
            renderer.close()
            if writer is not None:
                writer.close()  # on a full disk this fails too: the partial still goes
        finally:
            if not done:
                partial.unlink(missing_ok=True)
    wall = time.perf_counter() - started
    return {
        "frames": int(times.size), "width": width, "height": height, "fps": float(fps),
        "seconds_of_video": times.size / float(fps), "wall_time_s": wall,
        "frames_per_s": times.size / wall if wall > 0 else float("inf"),
        "camera": camera, "backend": renderer.backend,
    }
