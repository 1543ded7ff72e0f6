"""The scenario's pointing: which tracker, which controllers, which search, built for one world.

``estimator.kind`` picks the tracker (``tracking/trackers.py``); the receiver optics give the
responses the narrow-field trackers need (the tracking room takes numbers and functions, so
the optics' physics is handed over here, where both rooms may be used):

- "paper" (default): the paper's EKF, or the joint two-axis EKF, unchanged, with the
  scenario's scan sequence; its controllers are built exactly as before (Table 1's LQR gain
  from ``control.lqr_gain``), so the default run is the landed one, bit for bit.
- "target_motion": the paper's sensor and scan, with the line-of-sight bearing's rate (and its
  change) as states, the gimbal's rate from its encoder as a known input, a log gain with
  gain-jump detection (fading and dimming are not read as misalignment).
- "circular_scan": an adaptive circular scan whose radius follows the filter's uncertainty,
  through the receiver's own response rho(psi) (cos for the bare photodiode, the lens's
  field-of-view edge for a lens); the radius is bounded by half the half field of view.
- "quadrant": a Kalman filter on the quadrant detector's qpd_pan/qpd_tilt through the lens's
  response (exact for a whole spot), no scan; needs ``receiver.optics = "quadrant"``.

LQR (and LQI) is designed on each tracker's own model from the scenario's ``[controller.lqr]``
(``[controller.lqi]``) weights; P, PI and PID read each tracker's phi and phi rate as they read
the paper's x2 and x3. With ``estimator.search`` the loop searches for the transmitter after
``estimator.search_after_s`` without signal (``tracking/acquisition.py``'s spiral, or a
widening sweep on one axis) and hands back to the tracker on the first sample with signal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uwoc_mj.optics.channel import Channel
from uwoc_mj.scenario import Scenario
from uwoc_mj.tracking.acquisition import SpiralSearch
from uwoc_mj.tracking.control import make_controller
from uwoc_mj.tracking.paper_ekf import EKFSettings
from uwoc_mj.tracking.target_motion import fading_q_log
from uwoc_mj.tracking.trackers import make_tracker, make_tracker_controllers

#: Relative variance per control period of the gain's random walk in the circular-scan
#: filter. A Gaussian beam on a swaying transmitter changes the received gain by up to 30 % a
#: second; the circle's modulation is strong enough to tell that from misalignment. Measured on
#: laser_narrow_fov (seeds 0-1, in view): 1e-5 (the abstract model's constant gain) 2 %,
#: 1e-3 27 %, 3e-3 100 %.
CIRCULAR_SCAN_GAIN_WALK = 3e-3
#: Fraction of the LQR's feed-forward of the target's bearing acceleration that the circular
#: scan's controllers apply. Its acceleration estimate comes from a detector that the circle
#: moves every period, and is noisy. Measured on laser_narrow_fov (seeds 0-1, two axes,
#: in view): the full feed-forward 72 %, none 46 %, half 100 %.
CIRCULAR_SCAN_FEEDFORWARD = 0.5
#: Step of the central differences that give the optics' response slopes.
_SLOPE_STEP_DEG = 1e-4


@dataclass
class Pointing:
    """What the loop drives the gimbal with."""

    kind: str
    tracker: object
    controllers: list
    search: SpiralSearch | None
    search_after_periods: int
    reacquire_std_deg: float  # phi's uncertainty when the link comes back after a search
    #: Whether the tracker restarts from "the target is on the detector's axis" when the link
    #: comes back after a search. Not for the quadrant detector: its own reading says where.
    reacquire_on_first_light: bool = False


def _circular_response(channel: Channel):
    """rho(theta) / rho(0) of the receiver optics and its slope per degree."""
    optics, aligned = channel.optics, channel.rho_aligned

    def response(theta_deg: float) -> float:
        t = math.radians(theta_deg)
        return optics.respond(0.0, math.sin(t), math.cos(t)).fraction / aligned

    def slope(theta_deg: float) -> float:
        h = _SLOPE_STEP_DEG
        return (response(theta_deg + h) - response(theta_deg - h)) / (2 * h)

    return response, slope


def _quadrant_response(channel: Channel):
    """qpd_pan as a function of the pan pointing error e (rad; the sign of phi), and its slope
    per radian. A positive error puts the LED clockwise of the axis: towards the site's -y."""
    optics = channel.optics

    def response(e_rad: float) -> float:
        return optics.respond(0.0, -math.sin(e_rad), math.cos(e_rad)).qpd_pan

    def slope(e_rad: float) -> float:
        h = math.radians(_SLOPE_STEP_DEG)
        return (response(e_rad + h) - response(e_rad - h)) / (2 * h)

    return response, slope


def build_pointing(s: Scenario, channel: Channel, rate_limit_deg: float) -> Pointing:
    """The tracker, one controller per axis and the search of scenario ``s``."""
    e, c = s.estimator, s.controller
    n_axes = len(s.receiver.axes)
    kind = e.kind
    half_fov_deg = math.degrees(channel.optics.half_fov_rad)
    common = {"n_axes": n_axes}
    if kind == "paper":
        tracker = make_tracker("paper", settings=EKFSettings(
            x0=e.x0, p0_diag=e.p0_diag, q_diag=e.q_diag, r_diag=e.r_diag, angle_unit="deg"),
            scan_sequence=e.scan, gate=e.innovation_gate, **common)
    else:  # no innovation gate: a target that speeds up must not be gated out
        common |= {"x1_0": e.x0[0], "r": e.r_diag[0], "rate_limit_deg": rate_limit_deg}
        if kind == "target_motion":
            # The gain's random walk in log units: the paper filter's Q on x1, relative, plus
            # the turbulent fading's per-period log-variance when the receiver is told sigma_I^2
            # (estimator.fading = "oracle"): measured on turbulence.toml, without it the
            # tracker takes the fading for jumps of the gain and loses the transmitter
            # (88 deg RMS), with it 4.9 deg (the paper's filter 6.5).
            q_gain = e.q_diag[0] / (e.x0[0] * e.x0[0])
            if e.fading == "oracle":
                q_gain += fading_q_log(s.channel.scintillation_index,
                                       s.channel.coherence_time_s, c.period_s)
            tracker = make_tracker(kind, scan_sequence=e.scan, q_gain=q_gain, **common)
        elif kind == "circular_scan":
            response, slope = _circular_response(channel)
            tracker = make_tracker(kind, response=response, response_slope=slope,
                                   a_max_deg=min(10.0, 0.5 * half_fov_deg),
                                   q_x1_relative=CIRCULAR_SCAN_GAIN_WALK, **common)
        else:
            response, slope = _quadrant_response(channel)
            tracker = make_tracker(kind, response=response, response_slope=slope,
                                   r_qpd=e.qpd_variance, **common)
    if kind == "paper":  # as landed: the default is the paper's loop, bit for bit
        controllers = [make_controller(c.kind, c.gains()) for _ in range(n_axes)]
    else:
        controllers = make_tracker_controllers(
            tracker, c.kind, c.gains(kind),
            alpha_feedforward=CIRCULAR_SCAN_FEEDFORWARD if kind == "circular_scan" else 1.0)
    search = None
    if e.search_enabled:
        search = SpiralSearch(n_axes=n_axes, pitch_deg=min(2.0, half_fov_deg),
                              rate_limit_deg=rate_limit_deg)
    return Pointing(kind=kind, tracker=tracker, controllers=controllers, search=search,
                    search_after_periods=max(1, round(e.search_after_s / c.period_s)),
                    reacquire_std_deg=0.5 * half_fov_deg,
                    reacquire_on_first_light=kind in ("target_motion", "circular_scan"))
