"""Rerun recordings of a run (``uwoc-mj run --rerun`` writes DIR/recording.rrd).

Entity tree (world frame z up, metres):

- ``world/<body>/<geom>``: every geom of the model as a Rerun primitive, logged once as static
  in its body's frame; ``world/<body>`` carries the body's pose over time (video rate),
  obstacles (mocap bodies) included, and the bubbles as points (`world/bubbles`).
- ``world/tx_hull/led_cone``: the LED's emission cone at its half-power angle (static; on
  ``world/tx_tilt_link`` when the beam rides on the transmitter's gimbal).
- ``world/<body>/fov_cone``: the receiver's field of view, a cone at its half field of view
  about the photodiode's axis (static, on the body that carries the photodiode, so it turns
  with the gimbal and the scan: the transmitter is in view only inside it).
- ``world/beam``: LED to photodiode, coloured by received power; when the line of sight is
  blocked, two short red stubs with a gap ("broken").
- ``world/uplink_beam``: with a transceiver on the transmitter (docs/duplex.md), the light
  from the receiver's boresight (its beam or beacon) to the transmitter's detector, drawn
  the same way; ``signals/uplink/...`` that direction's misalignment (the transmitter's gimbal)
  true and estimated, its received power, its data link and the transmitter's own pointing
  error. The transmitter's gimbal is in ``world/<body>`` like every body.
- ``world/tx_path``: the transmitter's whole path (static); ``world/rx_path`` a floating
  receiver's (its gimbal, ``rx_pan_link``'s origin: the trace's ``rx_x_m``, ...), along which
  its hull's pose (``world/rx_base``) carries it.
- ``signals/...``: time series at the control rate: V_d, x1 true/estimated, phi (pan, and
  tilt) true/estimated, phi rate, psi (pan, and tilt), u, the gimbal's commanded and actual
  rate, in view and data link up; ``signals/state/lock_state`` and ``link_state`` (the
  trace's codes: the supervisor's state, the data link's down reason) and
  ``events/lock_state``, ``events/link_state``, a text line at the first step and at each
  change of either, naming the new state ("searching", "held", "blocked", ...). With an uplink, its
  in view, data link up and link state too.
- ``events/check``: what the link-design check at the run's head found (metrics.json's
  ``"check"``, ``outputs/verdicts.py``), text at t = 0: its headline ("feasible", "INFEASIBLE
  (2 verdicts)", ...), then each verdict with its reason and the keys to change, at level
  ERROR (infeasible) or WARN (a warning). A run made without the check has none.

Everything goes on the ``sim_time`` timeline (simulated seconds). Bulk data is sent with
``send_columns``, so writing costs little next to the run. The default blueprint puts the 3D
view beside the grouped time series.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from uwoc_mj.outputs import verdicts
from uwoc_mj.outputs.look import power_rgb_array, relative_power_array, trace_rows
from uwoc_mj.outputs.metrics import angle_difference_deg
from uwoc_mj.outputs.partial import create_partial
from uwoc_mj.sim.trace import LINK_STATES, LOCK_STATES

TIMELINE = "sim_time"
_PRIMITIVES = {
    mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_PLANE,
}


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int, fallback: str) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"{fallback}{index}"


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); Rerun's are (x, y, z, w)."""
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def _geom_color(model: mujoco.MjModel, g: int) -> list[int]:
    rgba = model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0 else model.geom_rgba[g]
    return [int(round(255 * c)) for c in rgba]


def geom_archetype(model: mujoco.MjModel, g: int):
    """The Rerun primitive of geom ``g`` in its body's frame (None for meshes, hfields)."""
    kind = mujoco.mjtGeom(model.geom_type[g])
    if kind not in _PRIMITIVES:
        return None
    size, pos, quat = model.geom_size[g], model.geom_pos[g], _xyzw(model.geom_quat[g])
    color = [_geom_color(model, g)]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=color,
                          fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:  # an infinite plane shown as 16 m x 10 m of sand
        half = [size[0] or 8.0, size[1] or 5.0, 0.001]
        return rr.Boxes3D(half_sizes=[half], centers=[pos + [2.5, 0, 0]], quaternions=[quat],
                          colors=[[150, 135, 100, 255]], fill_mode="solid")
    if kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        half = [size[0]] * 3 if kind == mujoco.mjtGeom.mjGEOM_SPHERE else size
        return rr.Ellipsoids3D(half_sizes=[half], centers=[pos], quaternions=[quat],
                               colors=color, fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos],
                              quaternions=[quat], colors=color, fill_mode="solid")
    # Capsule: Rerun's starts at its translation and runs along +z for its length.
    axis = np.zeros(3)
    mujoco.mju_rotVecQuat(axis, np.array([0.0, 0.0, 1.0]), model.geom_quat[g])
    start = pos - axis * size[1]
    return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start],
                         quaternions=[quat], colors=color, fill_mode="solid")


#: The field-of-view cone's colour (RGBA 0..255) and length (m); a half field of view at or
#: beyond 90 deg is drawn at :data:`_FOV_DRAWN_MAX_RAD`.
_FOV_RGBA = (120, 255, 160, 140)
_FOV_LENGTH_M = 0.6
_FOV_DRAWN_MAX_RAD = math.radians(85.0)


def _led_cone(model: mujoco.MjModel, site: int, half_angle_rad: float,
              length_m: float = 1.5, n: int = 24,
              color: tuple[int, int, int, int] = (255, 230, 120, 160)) -> rr.LineStrips3D:
    """Lines from a site (the LED, the photodiode) along a cone of ``half_angle_rad`` about
    its z axis, and the cone's rim, in the body frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.site_quat[site])
    rot = rot.reshape(3, 3)
    origin = model.site_pos[site]
    phis = np.linspace(0.0, 2 * math.pi, n + 1)
    local = np.stack([np.sin(half_angle_rad) * np.cos(phis), np.sin(half_angle_rad) *
                      np.sin(phis), np.full_like(phis, np.cos(half_angle_rad))], axis=1)
    rim = origin + length_m * local @ rot.T
    spokes = [[origin, rim[i]] for i in range(0, n, n // 8)]
    return rr.LineStrips3D([rim, *spokes], colors=[list(color)], radii=[0.003])


def blueprint(two_axes: bool, look_at_m=(2.5, 0.0, 2.0), uplink: bool = False) -> rrb.Blueprint:
    """3D view on the left, looking at ``look_at_m`` from the side and above (the midpoint of
    the link); grouped time series on the right (the uplink's too, with ``uplink``)."""
    series = [
        rrb.TimeSeriesView(origin="signals/phi", name="φ pan (deg)"),
        rrb.TimeSeriesView(origin="signals/v_d", name="V_d (V)"),
        rrb.TimeSeriesView(origin="signals/x1", name="x1 (V)"),
        rrb.TimeSeriesView(origin="signals/link", name="pointing loss (dB), received power (dBm)"),
        rrb.TimeSeriesView(origin="signals/gimbal_rate", name="gimbal rate (deg/s)"),
        rrb.TimeSeriesView(origin="signals/control", name="u, ψ, φ̇, link"),
        rrb.TimeSeriesView(origin="signals/state", name="lock state, link state (codes)"),
        rrb.TextLogView(origin="events", name="the check; lock and link changes"),
    ]
    if two_axes:
        series.insert(1, rrb.TimeSeriesView(origin="signals/tilt", name="φ tilt (deg)"))
    if uplink:
        series.insert(1, rrb.TimeSeriesView(origin="signals/uplink",
                                            name="uplink: transmitter's aim (deg), link"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin="world", name="scene", background=[8, 40, 60],
                eye_controls=rrb.EyeControls3D(
                    position=np.asarray(look_at_m) + np.array([-1.5, -5.0, 2.0]),
                    look_target=look_at_m, eye_up=[0.0, 0.0, 1.0])),
            rrb.Vertical(*series), column_shares=[3, 2]),
        collapse_panels=True,
    )


def _series(rec: rr.RecordingStream, path: str, t: np.ndarray, values: np.ndarray,
            name: str, color: list[int]) -> None:
    rec.log(path, rr.SeriesLines(names=[name], colors=[color]), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                     columns=rr.Scalars.columns(scalars=values))


def write_recording(path: Path, model: mujoco.MjModel, scenario: SimpleNamespace,
                    frame_times: np.ndarray, frame_qpos: np.ndarray,
                    trace: dict[str, np.ndarray], frame_mocap: np.ndarray | None = None,
                    frame_spheres: list[tuple[np.ndarray, np.ndarray]] | None = None,
                    check: dict | None = None) -> dict:
    """Write ``path`` (.rrd) from a run's frames and trace; return its size and counts.

    ``scenario``: the keys of the run's scenario a recording reads, as plain values
    (``recording_process.scenario_view``: what the helper process is sent);
    ``frame_spheres``: the bubbles of each frame (centres (n, 3), radii (n,)), if any;
    ``check``: the link-design check's record (``events/check``), if the run was checked.
    """
    path = Path(path)
    tmp = create_partial(path)  # never through a planted symlink
    done = False
    try:
        rec = rr.RecordingStream("uwoc-mj",
                                 recording_id=f"{scenario.name}-seed{scenario.seed}")
        rec.save(str(tmp))
        rec.set_log_time_enabled(False)  # no wall-clock timeline: same run, same recording
        rec.set_log_tick_enabled(False)
        try:
            two_axes = "tilt" in scenario.receiver.axes
            look_at = (np.asarray(scenario.receiver.position_m)
                       + np.asarray(scenario.transmitter.position_m)) / 2
            uplink = has_uplink(trace)
            rec.send_blueprint(blueprint(two_axes, tuple(look_at), uplink))
            _log_static_scene(rec, model, scenario)
            _log_poses(rec, model, frame_times, frame_qpos, trace, frame_mocap)
            if frame_spheres is not None and any(r.size for _, r in frame_spheres):
                _log_bubbles(rec, frame_times, frame_spheres)
            _log_signals(rec, trace, scenario, two_axes)
            if uplink:
                _log_uplink_signals(rec, trace)
            if check is not None:
                _log_check(rec, check)
        finally:
            rec.flush()
            rec.disconnect()
        os.replace(tmp, path)
        done = True
    finally:
        if not done:  # Ctrl-C, SIGTERM or an error: no recording.rrd.partial left behind
            tmp.unlink(missing_ok=True)
    return {"path": str(path), "bytes": path.stat().st_size, "frames": int(frame_times.size),
            "control_steps": int(trace["t_s"].size)}


def _log_static_scene(rec: rr.RecordingStream, model: mujoco.MjModel,
                      scenario: SimpleNamespace) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for g in range(model.ngeom):
        archetype = geom_archetype(model, g)
        if archetype is None:
            continue
        body = _name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g], "body")
        geom = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")
        rec.log(f"world/{body}/{geom}", archetype, static=True)
    led = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tx_led")
    half_angle = scenario.transmitter.cone_half_angle_rad  # its beam kind's (beams.py)
    body = _name(model, mujoco.mjtObj.mjOBJ_BODY, model.site_bodyid[led], "body")
    rec.log(f"world/{body}/led_cone", _led_cone(model, led, half_angle), static=True)
    pd = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "rx_photodiode")
    half_fov = min(scenario.receiver.half_fov_rad, _FOV_DRAWN_MAX_RAD)
    body = _name(model, mujoco.mjtObj.mjOBJ_BODY, model.site_bodyid[pd], "body")
    rec.log(f"world/{body}/fov_cone", _led_cone(model, pd, half_fov, _FOV_LENGTH_M,
                                                color=_FOV_RGBA), static=True)


def _log_poses(rec: rr.RecordingStream, model: mujoco.MjModel, times: np.ndarray,
               qpos: np.ndarray, trace: dict[str, np.ndarray],
               mocap: np.ndarray | None) -> None:
    data = mujoco.MjData(model)
    n = times.size
    xpos = np.empty((n, model.nbody, 3))
    xquat = np.empty((n, model.nbody, 4))
    led = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tx_led")
    pd = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "rx_photodiode")
    ends = np.empty((n, 2, 3))
    uplink = has_uplink(trace)
    up_from = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "rx_boresight")
    up_to = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tx_photodiode")
    up_ends = np.empty((n, 2, 3))
    for i in range(n):
        data.qpos[:] = qpos[i]
        if mocap is not None and model.nmocap:
            data.mocap_pos[:] = mocap[i]
        mujoco.mj_kinematics(model, data)
        xpos[i], xquat[i] = data.xpos, data.xquat
        ends[i] = data.site_xpos[led], data.site_xpos[pd]
        if uplink:
            up_ends[i] = data.site_xpos[up_from], data.site_xpos[up_to]
    index = [rr.TimeColumn(TIMELINE, duration=times)]
    for b in range(1, model.nbody):
        name = _name(model, mujoco.mjtObj.mjOBJ_BODY, b, "body")
        if model.body_weldid[b] == 0 and model.body_mocapid[b] < 0:  # fixed: one static pose
            rec.log(f"world/{name}", rr.Transform3D(translation=xpos[0, b],
                                                    quaternion=_xyzw(xquat[0, b])), static=True)
        else:
            rec.send_columns(f"world/{name}", indexes=index, columns=rr.Transform3D.columns(
                translation=xpos[:, b], quaternion=_xyzw(xquat[:, b])))
    tx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "tx_hull")
    rec.log("world/tx_path", rr.LineStrips3D([xpos[:, tx]], colors=[[255, 170, 60, 200]],
                                             radii=[0.004]), static=True)
    base, gimbal = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
                    for name in ("rx_base", "rx_pan_link"))
    if base >= 0 and gimbal >= 0 and model.body_weldid[base] != 0:  # a floating receiver
        rec.log("world/rx_path", rr.LineStrips3D([xpos[:, gimbal]],
                                                 colors=[[120, 200, 255, 200]], radii=[0.004]),
                static=True)
    rows = np.maximum(trace_rows(trace["t_s"], times), 0)  # the row in force, as in videos
    strips, colors, counts = beam_strips(ends, trace["los"][rows] > 0.5,
                                         trace["pointing_loss_db"][rows])
    rec.send_columns("world/beam", indexes=index, columns=rr.LineStrips3D.columns(
        strips=strips, colors=colors, radii=np.full(len(strips), 0.01)).partition(counts))
    if uplink:  # thinner, inside the downlink's: the two beams share one line
        strips, colors, counts = beam_strips(up_ends, trace["uplink_los"][rows] > 0.5,
                                             trace["uplink_pointing_loss_db"][rows])
        rec.send_columns("world/uplink_beam", indexes=index, columns=rr.LineStrips3D.columns(
            strips=strips, colors=colors, radii=np.full(len(strips), 0.004)).partition(counts))


def has_uplink(trace: dict[str, np.ndarray]) -> bool:
    """Does the trace hold the transmitter's end (a transceiver on it)?"""
    d = trace.get("uplink_d_m")
    return d is not None and bool(np.isfinite(d).any())


#: A blocked beam: two red stubs (RGBA 0..255) with a gap between 35 % and 65 % of the way.
_BLOCKED_RGBA = (230, 40, 40, 230)
_BLOCKED_GAP = (0.35, 0.65)


def beam_strips(ends: np.ndarray, los: np.ndarray, pointing_loss_db: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The beam of each frame as line strips: (strips (m, 2, 3), colours (m, 4) uint8, strips
    per frame (n,)). ``ends`` (n, 2, 3) are the LED and photodiode; a frame with line of
    sight is one strip coloured by received power as in videos, a blocked one two red stubs."""
    counts = np.where(los, 1, 2)
    first = np.cumsum(counts) - counts  # index of each frame's first strip
    a, b = ends[:, 0], ends[:, 1]
    strips = np.empty((int(counts.sum()), 2, 3))
    colors = np.empty((len(strips), 4), dtype=np.uint8)
    seen, dark = np.flatnonzero(los), np.flatnonzero(~los)
    strips[first[seen]] = ends[seen]
    fraction = relative_power_array(np.asarray(pointing_loss_db, dtype=float)[seen])
    colors[first[seen], :3] = np.round(255 * power_rgb_array(fraction))
    colors[first[seen], 3] = 230
    direction = b[dark] - a[dark]
    strips[first[dark], 0] = a[dark]
    strips[first[dark], 1] = a[dark] + _BLOCKED_GAP[0] * direction
    strips[first[dark] + 1, 0] = a[dark] + _BLOCKED_GAP[1] * direction
    strips[first[dark] + 1, 1] = b[dark]
    colors[first[dark]] = colors[first[dark] + 1] = _BLOCKED_RGBA
    return strips, colors, counts


def _log_bubbles(rec: rr.RecordingStream, times: np.ndarray,
                 spheres: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Bubbles (not in the model) as points with their radii, one set per frame."""
    counts = [r.size for _, r in spheres]
    rec.send_columns("world/bubbles", indexes=[rr.TimeColumn(TIMELINE, duration=times)],
                     columns=rr.Points3D.columns(
                         positions=np.concatenate([c for c, _ in spheres]),
                         radii=np.concatenate([r for _, r in spheres])).partition(counts))
    rec.log("world/bubbles", rr.Points3D.from_fields(colors=[[215, 240, 255, 140]]),
            static=True)


def _log_signals(rec: rr.RecordingStream, trace: dict[str, np.ndarray],
                 scenario: SimpleNamespace, two_axes: bool) -> None:
    t = trace["t_s"]
    period = scenario.controller.period_s
    phi = np.degrees(trace["phi_rad"])
    rate = np.r_[np.nan, angle_difference_deg(phi[1:], phi[:-1]) / period]
    blue, orange, green, red, grey = ([31, 119, 180, 255], [255, 127, 14, 255],
                                      [44, 160, 44, 255], [214, 39, 40, 255],
                                      [90, 90, 90, 255])
    _series(rec, "signals/v_d/measured", t, trace["v_d"], "V_d measured", [148, 103, 189, 255])
    _series(rec, "signals/x1/true", t, trace["x1"], "x1 true", blue)
    _series(rec, "signals/x1/estimated", t, trace["x1_hat"], "x1 estimated", orange)
    _series(rec, "signals/phi/true", t, phi, "φ true", blue)
    _series(rec, "signals/phi/estimated", t, np.degrees(trace["phi_hat_rad"]), "φ estimated",
            orange)
    if two_axes:
        _series(rec, "signals/tilt/true", t, np.degrees(trace["tilt_rad"]), "tilt true", blue)
        _series(rec, "signals/tilt/estimated", t, np.degrees(trace["tilt_hat_rad"]),
                "tilt estimated", orange)
    _series(rec, "signals/control/phi_rate_true", t, rate, "φ̇ true (deg/s)", blue)
    _series(rec, "signals/control/phi_rate_estimated", t,
            np.degrees(trace["phi_rate_hat_rad_s"]), "φ̇ estimated (deg/s)", orange)
    _series(rec, "signals/control/psi", t, np.degrees(trace["psi_rad"]), "ψ scan (deg)", green)
    if two_axes:
        _series(rec, "signals/control/psi_tilt", t, np.degrees(trace["psi_tilt_rad"]),
                "ψ tilt scan (deg)", [188, 189, 34, 255])
    _series(rec, "signals/control/u", t, trace["u"], "u (deg/period²)", red)
    _series(rec, "signals/control/in_view", t, trace["in_view"], "in view (1)", grey)
    _series(rec, "signals/control/data_link_up", t, trace["link_up"], "data link up (1)", green)
    _series(rec, "signals/link/pointing_loss_db", t, trace["pointing_loss_db"],
            "pointing loss (dB)", red)
    _series(rec, "signals/link/received_power_dbm", t,
            10.0 * np.log10(np.maximum(trace["received_power_w"], 1e-30) / 1e-3),
            "received power (dBm)", blue)
    _series(rec, "signals/gimbal_rate/commanded", t,
            np.degrees(trace["gimbal_rate_cmd_rad_s"]), "commanded", red)
    _series(rec, "signals/gimbal_rate/actual", t, np.degrees(trace["gimbal_rate_rad_s"]),
            "actual", grey)
    _log_states(rec, t, trace, "")


def _log_states(rec: rr.RecordingStream, t: np.ndarray, trace: dict[str, np.ndarray],
                prefix: str) -> None:
    """The supervisor's lock state and the data link's down reason (``prefix`` + the trace's
    ``lock_state``, ``link_state``) as series of their codes and as text events where they
    change (a column all nan, an uplink's data link in a one-way link, is left out)."""
    for column, names, color in (("lock_state", LOCK_STATES, [148, 103, 189, 255]),
                                 ("link_state", LINK_STATES, [214, 39, 40, 255])):
        codes = trace[f"{prefix}{column}"]
        if not np.isfinite(codes).any():
            continue
        entity = f"{prefix.rstrip('_') + '/' if prefix else ''}{column}"
        _series(rec, f"signals/state/{entity}", t, codes, f"{prefix}{column} (code)", color)
        changes = state_changes(codes)
        rec.send_columns(f"events/{entity}", indexes=[rr.TimeColumn(TIMELINE,
                                                                    duration=t[changes])],
                         columns=rr.TextLog.columns(
                             text=[f"{prefix}{column}: {names.get(int(c), '?')}"
                                   if np.isfinite(c) else f"{prefix}{column}: none"
                                   for c in codes[changes]],
                             color=[color] * changes.size))


#: The Rerun text level of each verdict's level, and of the headline's
#: (``verdicts.severity``).
CHECK_LEVELS = {verdicts.INFEASIBLE: "ERROR", verdicts.WARNING: "WARN",
                verdicts.FEASIBLE: "INFO"}


def check_entries(check: dict) -> list[tuple[str, str]]:
    """(text, Rerun level) of ``events/check``: the headline, then each verdict's line."""
    head = f"check before the run: {verdicts.headline(check)}"
    return [(head, CHECK_LEVELS[verdicts.severity(check)])] + [
        (line, CHECK_LEVELS.get(v.get("level"), "INFO"))
        for v, line in zip(check.get("verdicts", ()), verdicts.lines(check), strict=True)]


def _log_check(rec: rr.RecordingStream, check: dict) -> None:
    entries = check_entries(check)
    rec.send_columns("events/check", indexes=[rr.TimeColumn(
        TIMELINE, duration=np.zeros(len(entries)))], columns=rr.TextLog.columns(
            text=[text for text, _ in entries], level=[level for _, level in entries]))


def state_changes(codes: np.ndarray) -> np.ndarray:
    """The steps where a code column takes a new value: the first step, then each change."""
    codes = np.asarray(codes, dtype=float)
    if codes.size == 0:
        return np.zeros(0, dtype=int)
    return np.r_[0, np.flatnonzero(codes[1:] != codes[:-1]) + 1]


def _log_uplink_signals(rec: rr.RecordingStream, trace: dict[str, np.ndarray]) -> None:
    """The other direction: the transmitter's gimbal's misalignment, its link, its aim."""
    t = trace["t_s"]
    blue, orange, green, red = ([31, 119, 180, 255], [255, 127, 14, 255], [44, 160, 44, 255],
                                [214, 39, 40, 255])
    _series(rec, "signals/uplink/phi_true", t, np.degrees(trace["uplink_phi_rad"]),
            "uplink φ true (deg)", blue)
    _series(rec, "signals/uplink/phi_estimated", t, np.degrees(trace["uplink_phi_hat_rad"]),
            "uplink φ estimated (deg)", orange)
    _series(rec, "signals/uplink/tx_pointing_error", t,
            np.degrees(trace["tx_pointing_error_rad"]), "transmitter's beam off (deg)", red)
    _series(rec, "signals/uplink/in_view", t, trace["uplink_in_view"], "uplink in view (1)",
            [90, 90, 90, 255])
    _series(rec, "signals/uplink/data_link_up", t, trace["uplink_link_up"],
            "uplink data up (1)", green)
    _series(rec, "signals/uplink/received_power_dbm", t,
            10.0 * np.log10(np.maximum(trace["uplink_received_power_w"], 1e-30) / 1e-3),
            "uplink received power (dBm)", [148, 103, 189, 255])
    _log_states(rec, t, trace, "uplink_")
