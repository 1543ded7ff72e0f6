"""Run metrics from a trace (metrics.json). Angles in degrees, times in seconds.

One vocabulary for the link, from the trace's ``in_view``, ``link_up`` and ``link_state``
(``sim/trace.py``): the transmitter is *in view* when the line of sight is clear and the
pointing signal stands above ``metrics.in_view_sigmas`` of the pointing detector's own noise
floor; the pointing signal is the transmitter's beacon when the ends point on beacons
(``pointing_light = "beacon"``: ``link.pointing = "beacon"`` with a transceiver on the
transmitter), else its beam. The *data link is up* when the data detector sees the beam
(above the same multiple of its noise floor), the receiver is not saturated and the BER at
``channel.bit_rate_bps`` meets ``channel.target_ber``; when it is down, the trace says why
(blocked, beam not seen, below SNR, saturated). Without beacons the beam is both lights, and
a step out of view is a step down with the beam not seen; with beacons the beacon can be in
view while the narrow beam is not seen (a transmitter that does not aim its beam).

- rmse_phi_deg: RMS of the true pan misalignment phi over all control steps.
- rmse_phi_rate_deg_s: RMS of phi's rate, (phi_k - phi_{k-1}) / period (null for one row),
  the change taken the short way round (phi is wrapped to +-180 deg: a gimbal that turns past
  the transmitter's back is not a jump of 360 deg).
- settling_time_s: the first time after which |phi| stays within ``metrics.settle_band_deg``
  to the end of the run; null if it never does, or only in the run's last tenth (too short
  to show that it settled), or if the transmitter was never in view (nothing was aligned:
  a gimbal that started on the bearing and was never moved is not a settled loop; until
  fresh16, 25 Dec 2026, 0.0, which a sweep's summary counted as settled).
- time_in_band: fraction of control steps with |phi| within the band.
- link_availability, in_view_fraction: fraction of control steps in view (the same number):
  the pointing light (``pointing_light``: "beacon" or "beam") in the pointing detector's view.
- link_up_fraction: fraction of steps the data link is up; outage_fraction = 1 - it;
  down_blocked_fraction, down_beam_not_seen_fraction (before: down_out_of_view_fraction),
  down_below_snr_fraction, down_saturated_fraction, down_over_bandwidth_fraction: the steps
  down, by reason (they add up to outage_fraction); "beam not seen" is the data beam lost in
  the data detector's noise; "over bandwidth" a bit rate above the receiver's rate cap.
  unseen_ber_met_fraction: the share of the run down as "beam not seen" whose
  BER at the bit rate met the target all the same (the mean over those steps of the trace's
  ``ber_met_fraction``, 0 elsewhere): the light reached the data detector, but the link counts
  up only in view.
- saturated_fraction: steps whose pointing sample clipped.
- data_saturated_fraction: steps down saturated whose pointing sample did not clip: the
  data receiver's amplifier at its output swing (``optics/link.py``); a part of
  down_saturated_fraction.
- mean_v_d: mean measured V_d (V; for the physical chain in volts at its reference
  transimpedance, :func:`adc_metrics`); with the physical chain mean_adc_v, the same at the
  ADC per channel (within its +-adc_full_scale_v), adc_channels, reference_transimpedance_v_a.
- estimation_rmse_phi_deg: RMS of phi_hat - phi, the difference taken the short way round
  (phi_hat is not wrapped: a gimbal searching in circles turns it by whole turns).
  tracking_estimation_rmse_phi_deg: the same over the steps the supervisor reported lock
  (``lock_state`` 0, 1, 4 or 5, as tracking_fraction; null when none, or at an end without a
  tracker): the estimate against the truth while the tracker said it had the transmitter,
  not while it searched after a loss it noticed (the summary's "diverged unnoticed" is
  judged on it; fresh15, 25 Dec 2026).
- control_effort: RMS of u, in the paper's units (deg per period per period).
- view_loss_count: how often the view was lost: runs of consecutive steps out of view, one
  from the start counted (the light not yet found); a run never in view has none (0: it
  never had the view; in_view_fraction 0, and the summary says "never in view").
  longest_view_loss_s: the longest such run (the whole run when never in view; 0 if always).
- controller_idle: true when the tracker kind holds the gimbal still (the still kind) under a
  ``controller.kind`` other than "none": that controller never acts (its command is 0).
- estimator_fading: how the estimator treated turbulence ("estimated" from its own
  innovations, "oracle" when told the channel's scintillation index, which a receiver could not
  know, "ignored"): the ``estimator.fading`` choice, or for a kind without the choice what the
  kind does (``TrackerKind.fixed_fading``: "estimated" for the belief, which learns the
  fading's variance and coherence online; "ignored" for the still gimbal); null only for a
  kind that says neither (a user's).
- time_to_lock_s: when the tracker first tracked (trace ``lock_state`` 0, or 4 or 5, held:
  after the first-light fit, or at once with a given x0; null if never); lock_losses: how often
  tracking gave way to a search or a new fit; divergences: those the supervisor found from the
  estimate itself while the signal was there (it put the transmitter outside the field of
  view, ran faster than the gimbal, or its innovations stayed large); tracking_fraction
  (``lock_state`` 0, 1, 4 or 5, tracking with or without signal or held, as lock_losses
  counts), coasting_fraction (1 alone: tracking without signal, parked or predicting),
  searching_fraction, fitting_fraction and held_fraction (4 or 5: the controllers' move
  refused by the supervisor's gate, the gimbal held, ``tracking/supervisor.py``) of the steps,
  and held_still_fraction (5 alone: held for the tracker's still-gimbal hold, the belief's
  ``estimator.hold_still``; 0 for a tracker without it), held_still_from_s when that hold
  first held the gimbal (null if never); lock_state_changes: how often
  ``lock_state`` changed from one step to the next; final_lock_state: its name at the last
  step ("tracking", "coasting", "searching", "fitting", "held", "held still";
  ``sim/trace.py``'s LOCK_STATES). All these null at an end without a
  tracker (the uplink of a duplex link whose transmitter is fixed).
- time_to_lock_in_view_s: the first step in lock (as time_to_lock_s) with the transmitter in
  view (null if never: a tracker that reported lock on noise, never seeing the light);
  locked_out_of_view_fraction: the steps in lock while it was out of view (null, as the lock
  metrics, without a tracker). The summary's lock line is held to these.
- name, seed, controller and estimator: the scenario's name and seed, the controller's and the
  estimator's kind (a user's object: its class's name, also under controller_object and
  estimator_object).
- time_to_acquire_s: when the transmitter was first in view with abs(phi) within the settle
  band (null if never); time_to_reacquire_s (mean) and max_time_to_reacquire_s: from the end
  of each loss of view to the first step in view and within the band (null if none).
- Link budget, from the noise-free optical power on the detector (trace ``received_power_w``,
  ``optics/link.py``) and the data detector's noise at ``channel.bit_rate_bps``: snr_db
  (median over the steps with line of sight, at the mean power; null without any), ber (mean
  of the trace's ``ber``: the BER averaged over the transmitter's pointing jitter; steps
  without line of sight count as 0.5), ber_met_fraction (the fraction of the run's time the
  BER at the bit rate meets the target: the mean of the trace's ``ber_met_fraction``, 0
  without line of sight), shannon_rate_bps (reference only), received_power_w (mean),
  mean_received_power_dbm (of that mean; null with no power at all): both on-state, the power
  while the transmitter is on, as the trace's; mean_received_average_power_dbm: the OOK
  average over on and off bits that link budgets quote, 3.01 dB below; mean_pointing_loss_db
  (mean of the trace's ``pointing_loss_db``: the receiver's pointing and scan, capped where
  the detector sees nothing), throughput_bps (the mean over the run of the trace's
  ``rate_bps``: at each step the fastest OOK rate whose BER meets the target, whatever the
  bit rate, 0 while the link is blocked, out of view or saturated), bit_rate_bps,
  max_bit_rate_bps (the rate's cap: twice receiver_bandwidth_hz, or the given cap where
  less), receiver_bandwidth_hz, target_ber; los_fraction: steps with a clear line of sight;
  receiver_half_fov_deg: the receiver optics' half field of view (deg).
- With two axes: rmse_tilt_deg, estimation_rmse_tilt_deg, settling_time_tilt_s, and
  rmse_pointing_deg, the RMS of the total misalignment sqrt(phi^2 + tilt^2).
- sim_time_s, wall_time_s, realtime_factor = sim / wall; a run that stopped part way
  (``complete`` false) has its last row's time as sim_time_s (sim/loop.py).
- start_link_length_m, mean_link_length_m: the distance between the optical sites (the
  transmitter's emitter and the receiver's detector, trace ``d_m``) at the first step and
  over the run; transmitter_steering ("gimbal" or "fixed") and pointing_light.
- rmse_tx_pointing_deg: RMS of the transmitter's own pointing error, its beam's axis to the
  line to the receiver's detector (the trace's ``theta_rad``).
- beyond_tilt_stop_fraction, beyond_tilt_stop_from_s: the steps whose line of sight rose
  beyond the receiver's tilt stops, and the first one's time (:func:`tilt_stop_metrics`); the
  summary warns then (:func:`tilt_stop_warning`).
- max_hull_rate_deg_s: the largest roll or pitch rate of a free hull (the transmitter's, a
  floating receiver's) at any control step; above :data:`HULL_SPIN_DEG_S` the run's summary
  warns that a hull spun (:func:`hull_warning`).
- With a transceiver on the transmitter (a steered beam, or ``link.mode = "duplex"``):
  ``uplink_`` + each name above for the other direction (:func:`uplink_metrics`), and in a
  duplex link pair_time_to_acquire_s and both_up_fraction.
- check: not from the trace: what the link-design check said before the run (the command's
  runs: ``uwoc-mj run``, each run of ``sweep`` and ``envelope``), each verdict with its reason
  and the keys to change (``outputs/verdicts.py``; absent from a run made without it).
"""

from __future__ import annotations

import math

import numpy as np

from uwoc_mj.optics.photodetector import achievable_rate_bps, snr
from uwoc_mj.optics.receivers import RECEIVERS
from uwoc_mj.scenario import OOK_ON_OVER_AVERAGE, Scenario
from uwoc_mj.sim.hardware import build_link
from uwoc_mj.sim.trace import DOWN_METRICS, LOCK_STATES, Trace
from uwoc_mj.tracking.registry import TRACKERS, fading_treatment
from uwoc_mj.tracking.supervisor import COAST, FIT, HELD, HELD_STILL, SEARCH, TRACK


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else math.nan


def settling_time(t: np.ndarray, error: np.ndarray, band: float) -> float | None:
    """First time after which |error| <= band for good; None if never, or only in the last
    tenth of the samples."""
    outside = np.nonzero(np.abs(error) > band)[0]
    if outside.size == 0:
        return float(t[0]) if t.size else None
    first_inside = outside[-1] + 1
    if first_inside >= 0.9 * t.size:
        return None
    return float(t[first_inside])


def outages(t: np.ndarray, up: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of consecutive steps with ``up`` false."""
    down = np.r_[0, (~up).astype(np.int8), 0]
    edges = np.flatnonzero(np.diff(down))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def reacquisition_times(t: np.ndarray, up: np.ndarray, phi_deg: np.ndarray,
                        band: float) -> list[float]:
    """Per outage that ends before the run does: time from its end until the link is up and
    abs(phi) is within ``band`` (outages never reacquired are left out)."""
    good = up & (np.abs(phi_deg) <= band)
    times = []
    for _, stop in outages(t, up):
        if stop >= t.size:
            continue
        after = np.flatnonzero(good[stop:])
        if after.size:
            times.append(float(t[stop + after[0]] - t[stop]))
    return times


def angle_difference_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b in degrees, taken the short way round: within [-180, 180), and exactly a - b
    (to the bit) wherever that is already within +-180."""
    diff = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    far = np.abs(diff) > 180.0
    if far.any():
        diff = np.where(far, np.mod(diff + 180.0, 360.0) - 180.0, diff)
    return diff


def compute(trace: Trace, scenario: Scenario, wall_time_s: float, sim_time_s: float,
            complete: bool = True, *, uplink: bool = True) -> dict:
    """metrics.json's content (the README's contract, and a few more); ``uplink`` adds the
    other direction's (:func:`uplink_metrics`)."""
    t = trace.column("t_s")
    phi = np.degrees(trace.column("phi_rad"))
    phi_hat = np.degrees(trace.column("phi_hat_rad"))
    v_d = trace.column("v_d")
    in_view = trace.column("in_view") > 0.5
    period = scenario.controller.period_s
    band = scenario.metrics.settle_band_deg
    half = phi[phi.size // 2:]
    return {
        "name": scenario.name,
        "controller": scenario.user_objects.controller or scenario.controller.kind,
        "estimator": scenario.user_objects.estimator or scenario.estimator.kind,
        "controller_idle": controller_idle(scenario),
        **{f"{key}_object": name for key in ("controller", "estimator")
           if (name := getattr(scenario.user_objects, key)) is not None},
        "seed": scenario.seed,
        "complete": complete,
        "control_steps": int(trace.rows),
        "rmse_phi_deg": _rms(phi),
        "rmse_phi_second_half_deg": _rms(half),
        "max_abs_phi_deg": float(np.max(np.abs(phi))) if phi.size else math.nan,
        "rmse_phi_rate_deg_s": _rms(angle_difference_deg(phi[1:], phi[:-1]) / period)
        if phi.size > 1 else None,
        # a run that never saw the transmitter aligned nothing: not settled (the printed
        # summary said so; metrics.json said 0.0 and a sweep counted it settled, fresh16)
        "settling_time_s": settling_time(t, phi, scenario.metrics.settle_band_deg)
        if in_view.any() else None,
        "settle_band_deg": scenario.metrics.settle_band_deg,
        "time_in_band": float(np.mean(np.abs(phi) <= scenario.metrics.settle_band_deg))
        if phi.size else math.nan,
        "link_availability": _fraction(in_view),
        "in_view_fraction": _fraction(in_view),
        **_data_link_metrics(trace),
        "mean_v_d": float(np.mean(v_d)) if v_d.size else math.nan,
        **(adc_metrics(trace, scenario) if uplink else {}),
        **(tilt_stop_metrics(trace) if uplink else {}),
        "estimation_rmse_phi_deg": _rms(angle_difference_deg(phi_hat, phi)),
        "tracking_estimation_rmse_phi_deg": _tracked_rms(
            angle_difference_deg(phi_hat, phi), trace.column("lock_state")),
        "estimation_rmse_x1_v": _rms(trace.column("x1_hat") - trace.column("x1")),
        "control_effort": _rms(trace.column("u")),
        **_view_metrics(t, in_view, phi, band, period),
        **_lock_metrics(t, trace.column("lock_state")),
        **_lock_view_metrics(t, trace.column("lock_state"), in_view),
        "estimator_fading": fading_treatment(scenario.estimator),
        **_tilt_metrics(trace, t, phi, scenario),
        **link_quality(trace, scenario),
        "sim_time_s": sim_time_s,
        "wall_time_s": wall_time_s,
        "realtime_factor": sim_time_s / wall_time_s if wall_time_s > 0 else math.nan,
        "rmse_tx_pointing_deg": _rms(np.degrees(trace.column("theta_rad"))),
        **_link_length(trace.column("d_m")),
        "transmitter_steering": scenario.transmitter.steering,
        "pointing_light": "beacon" if scenario.topology.uses_beacons else "beam",
        "max_hull_rate_deg_s": max_hull_rate_deg_s(trace),
        **(uplink_metrics(trace, scenario) if uplink else {}),
    }


def controller_idle(scenario: Scenario) -> bool:
    """Whether ``controller.kind`` names a controller that never acts: the tracker kind
    holds the gimbal still (``holds_still``, the still kind: its estimate always says aligned,
    so every shipped controller's command is 0) while the file asks for a controller other than
    "none". The summary then says the controller is idle, not that an LQR ran."""
    if scenario.user_objects.estimator is not None or scenario.user_objects.controller:
        return False
    return (scenario.controller.kind != "none"
            and bool(getattr(TRACKERS.of(scenario.estimator), "holds_still", False)))


#: Keys of a run, not of a direction: the uplink has none of its own.
_RUN_KEYS = frozenset({"name", "controller", "controller_idle", "estimator", "seed", "complete",
                       "control_steps",
                       "settle_band_deg", "estimator_fading", "sim_time_s", "wall_time_s",
                       "realtime_factor", "bit_rate_bps", "max_bit_rate_bps",
                       "receiver_bandwidth_hz", "target_ber",
                       "rmse_tx_pointing_deg", "start_link_length_m", "mean_link_length_m",
                       "transmitter_steering", "pointing_light", "max_hull_rate_deg_s",
                       "receiver_half_fov_deg"})
#: The data link's keys: an uplink carries data only in a duplex link (one way, the light
#: from the receiver is a beacon).
_DATA_KEYS = frozenset({"link_up_fraction", "outage_fraction", *DOWN_METRICS.values(),
                        "data_saturated_fraction",
                        "los_fraction", "snr_db", "ber", "ber_met_fraction", "shannon_rate_bps",
                        "received_power_w", "mean_received_power_dbm",
                        "mean_received_average_power_dbm", "mean_pointing_loss_db",
                        "throughput_bps"})


#: A hull turning faster than this about its roll or pitch axis (deg/s) is not held: a
#: station-keeping hull's attitude moves a few deg/s; 60 deg/s is 6 deg in a 0.1 s period.
HULL_SPIN_DEG_S = 60.0


def max_hull_rate_deg_s(trace: Trace) -> float | None:
    """The largest |roll rate| or |pitch rate| of any free hull over the trace (deg/s)."""
    rates = [trace.column(f"{hull}_{axis}_rate_rad_s") for hull in ("tx", "rx")
             for axis in ("roll", "pitch")]
    rates = [r[np.isfinite(r)] for r in rates]
    rates = [r for r in rates if r.size]
    return float(np.degrees(max(np.max(np.abs(r)) for r in rates))) if rates else None


def tilt_stop_metrics(trace: Trace) -> dict:
    """beyond_tilt_stop_fraction: the control steps whose line of sight, from the receiver's
    gimbal (trace rx_*_m) to the transmitter's hull (tx_*_m), rose beyond the receiver's tilt
    joint's stops (scenario.TILT_STOPS_DEG, the elevation above the world's horizontal: a
    floating receiver's hull attitude is not included), where the gimbal cannot point;
    beyond_tilt_stop_from_s, the first such step's time (null if none).
    :func:`tilt_stop_warning` says it in the summary."""
    from uwoc_mj.scenario import TILT_STOPS_DEG

    t = trace.column("t_s")
    rx = [trace.column(f"rx_{a}_m") for a in "xyz"]
    tx = [trace.column(f"tx_{a}_m") for a in "xyz"]
    elevation = np.degrees(np.arctan2(tx[2] - rx[2], np.hypot(tx[0] - rx[0], tx[1] - rx[1])))
    beyond = (elevation < TILT_STOPS_DEG[0]) | (elevation > TILT_STOPS_DEG[1])
    first = np.flatnonzero(beyond)
    return {"beyond_tilt_stop_fraction": float(beyond.mean()) if beyond.size else 0.0,
            "beyond_tilt_stop_from_s": float(t[first[0]]) if first.size else None}


#: The motion beyond the check's window "differs" (:func:`motion_beyond_window`) where the
#: line of sight's 95th-percentile rate beyond it exceeds the window's by this factor and by
#: :data:`BEYOND_RATE_FLOOR_DEG_S`, or the optical sites' distance leaves the window's range
#: by this factor (judgement: a quarter more than the verdicts saw; the rate verdicts' own
#: thresholds are fractions of the field of view the record does not keep).
BEYOND_FACTOR = 1.25
BEYOND_RATE_FLOOR_DEG_S = 0.1


def _los_rate_deg_s(trace: Trace, rows: slice, period_s: float) -> float | None:
    """The 95th percentile over ``rows`` of the rate (deg/s) at which the line from the
    receiver's gimbal (rx_*_m) to the transmitter's hull (tx_*_m) turns in the receiver's
    hull frame (a fixed receiver's: the world's; a floating one's Euler angles z-y-x): the
    bearing rate the check's motion-only simulation measures with the gimbal held, read from
    the run's own hulls, whatever its gimbal did."""
    d = np.column_stack([trace.column(f"tx_{a}_m") - trace.column(f"rx_{a}_m")
                         for a in "xyz"])[rows]
    attitude = [np.nan_to_num(trace.column(f"rx_{n}_rad"))[rows]
                for n in ("roll", "pitch", "yaw")]
    if len(d) < 3:
        return None
    cr, sr = np.cos(attitude[0]), np.sin(attitude[0])
    cp, sp = np.cos(attitude[1]), np.sin(attitude[1])
    cy, sy = np.cos(attitude[2]), np.sin(attitude[2])
    x, y, z = d.T
    # R^T d with R = Rz(yaw) Ry(pitch) Rx(roll): yaw undone, then pitch, then roll.
    x, y = cy * x + sy * y, -sy * x + cy * y
    x, z = cp * x - sp * z, sp * x + cp * z
    y, z = cr * y + sr * z, -sr * y + cr * z
    u = np.column_stack([x, y, z]) / np.linalg.norm(d, axis=1)[:, None]
    turn = np.arccos(np.clip(np.sum(u[1:] * u[:-1], axis=1), -1.0, 1.0))
    return float(np.degrees(np.percentile(turn, 95)) / period_s)


def motion_beyond_window(trace: Trace, window_s, period_s: float) -> dict | None:
    """Where the check at a run's head simulated only its first ``window_s`` of motion
    (``MOTION_SIMULATION_S``) and the run went on: the motion as the run's hulls moved,
    within that window and beyond it, for the verdicts' record (``check.beyond``:
    ``outputs/verdicts.py``, the summary says it where it ``differs``): the line of sight's
    95th-percentile bearing rate (:func:`_los_rate_deg_s`) and the optical sites' distance
    range (trace ``d_m``), each over the window and over the rest. None where the window
    covered the run."""
    if not isinstance(window_s, (int, float)) or trace.rows == 0:
        return None
    t = trace.column("t_s")
    inside = int(np.searchsorted(t, window_s + 1e-9, side="right"))
    if inside >= trace.rows - 2 or inside < 3:
        return None
    d = trace.column("d_m")
    before, after = slice(0, inside), slice(inside - 1, trace.rows)
    rates = [_los_rate_deg_s(trace, part, period_s) for part in (before, after)]
    spans = [(float(np.nanmin(d[part])), float(np.nanmax(d[part]))) for part in (before, after)]
    faster = (rates[0] is not None and rates[1] is not None
              and rates[1] > BEYOND_FACTOR * rates[0]
              and rates[1] > rates[0] + BEYOND_RATE_FLOOR_DEG_S)
    farther = (spans[1][1] > BEYOND_FACTOR * spans[0][1]
               or spans[1][0] < spans[0][0] / BEYOND_FACTOR)
    return {"window_s": float(window_s), "run_s": round(float(t[-1]) + period_s, 9),
            "rate_window_deg_s": rates[0], "rate_beyond_deg_s": rates[1],
            "distance_window_m": list(spans[0]), "distance_beyond_m": list(spans[1]),
            "faster": bool(faster), "farther": bool(farther),
            "differs": bool(faster or farther)}


def tilt_stop_warning(values: dict) -> str | None:
    """What the summary says when the line of sight went beyond the tilt stops, else None."""
    fraction = values.get("beyond_tilt_stop_fraction")
    if not fraction:
        return None
    from uwoc_mj.scenario import TILT_STOPS_DEG

    return (f"the line of sight rose beyond the receiver's tilt stop ({TILT_STOPS_DEG[1]:.1f} "
            f"deg of elevation) from t = {values['beyond_tilt_stop_from_s']:.1f} s, "
            f"{fraction:.1%} of the run, where the gimbal cannot point; a transmitter that "
            "passed over the gimbal went on half a pan turn from where it came: phi near "
            "180 deg after it, until the pan turns, is that geometry (beyond_tilt_stop_fraction)")


def hull_warning(values: dict) -> str | None:
    """What the summary says when a hull spun (``max_hull_rate_deg_s``), else None."""
    rate = values.get("max_hull_rate_deg_s")
    if rate is None or rate <= HULL_SPIN_DEG_S:
        return None
    return (f"a hull turned at up to {rate:.0f} deg/s about its roll or pitch axis (more than "
            f"{HULL_SPIN_DEG_S:.0f}): its attitude was not held, and every angle of the link "
            "moved with it (trace: tx_roll_rate_rad_s, tx_pitch_rate_rad_s; docs/vehicles.md)")


def uplink_metrics(trace: Trace, scenario: Scenario) -> dict:
    """The other direction's metrics, ``uplink_`` + the same name (from the trace's uplink
    twins: the light from the receiver into the transmitter's detector, the transmitter's
    gimbal's pointing), when the transmitter has a transceiver; its data link's only in a
    duplex link. With both: ``pair_time_to_acquire_s``, the first step with both data links up
    (null if never), and ``both_up_fraction``."""
    if not trace.has_transceiver:
        return {}
    duplex = scenario.topology.duplex
    values = compute(trace.uplink(), scenario, 0.0, 0.0, uplink=False)
    out = {f"uplink_{key}": value for key, value in values.items()
           if key not in _RUN_KEYS and (duplex or key not in _DATA_KEYS)}
    if duplex:
        both = (trace.column("link_state") == 0) & (trace.column("uplink_link_state") == 0)
        t = trace.column("t_s")
        first = np.flatnonzero(both)
        out["pair_time_to_acquire_s"] = float(t[first[0]]) if first.size else None
        out["both_up_fraction"] = _fraction(both)
    return out


def _link_length(d_m: np.ndarray) -> dict:
    """The distance between the optical sites at the first step and on average (m)."""
    if d_m.size == 0:
        return {"start_link_length_m": None, "mean_link_length_m": None}
    return {"start_link_length_m": float(d_m[0]), "mean_link_length_m": float(np.mean(d_m))}


def adc_metrics(trace: Trace, scenario: Scenario) -> dict:
    """The receiver's pointing chain as its ADC read it, for a chain with an amplifier
    (``channel.model = "physical"``; none for the paper's): ``mean_adc_v``, the mean over the
    run of one channel's ADC reading, V_d x Z / Z_ref divided by the channels V_d sums (4 for a
    quadrant detector), so within +-``adc_full_scale_v`` whatever the gain did; with
    ``adc_full_scale_v``, ``adc_channels`` and ``reference_transimpedance_v_a`` (Z_ref)."""
    chain = scenario.channel.model
    z_ref = getattr(chain, "transimpedance_v_a", None)
    if z_ref is None:
        return {}
    channels = 4 if RECEIVERS.of(scenario.receiver.optics).has_quadrants else 1
    adc = trace.column("v_d") * trace.column("gain_v_a") / (z_ref * channels)
    return {"mean_adc_v": float(np.mean(adc)) if adc.size else math.nan,
            "adc_full_scale_v": float(chain.adc_full_scale_v), "adc_channels": channels,
            "reference_transimpedance_v_a": float(z_ref)}


def _fraction(mask: np.ndarray) -> float:
    return float(np.mean(mask)) if mask.size else math.nan


def _data_link_metrics(trace: Trace) -> dict:
    """The data link's state, step by step, as fractions (module docstring)."""
    state = trace.column("link_state")
    out = {"link_up_fraction": _fraction(state == 0),
           "outage_fraction": _fraction(state != 0)}
    for code, key in DOWN_METRICS.items():
        out[key] = _fraction(state == code)
    # Down as "beam not seen" (out of the detector's view) while the BER at the bit rate met
    # the target: the link counts up only in view (sim/end.py's link_state).
    unseen = state == 2
    out["unseen_ber_met_fraction"] = (
        float(np.mean(np.where(unseen, trace.column("ber_met_fraction"), 0.0)))
        if state.size else math.nan)
    clipped = trace.column("saturated") > 0.5
    out["saturated_fraction"] = _fraction(clipped)
    # Down saturated with the pointing sample unclipped: the data receiver's amplifier at its
    # rail (optics/link.py, Link.saturation_power_w; a part of down_saturated_fraction).
    out["data_saturated_fraction"] = _fraction((state == 4) & ~clipped)
    return out


def link_quality(trace: Trace, scenario: Scenario) -> dict:
    """The data link's budget from the trace's optical power (see the module docstring)."""
    link = build_link(scenario)
    detector = link.data_detector
    c = scenario.channel
    power = np.maximum(trace.column("received_power_w"), 0.0)
    if power.size == 0:
        return {}
    los = trace.column("los") > 0.5
    ratio = np.atleast_1d(snr(detector, power))
    ber = np.where(los, trace.column("ber"), 0.5)
    mean_power = float(np.mean(power))
    median = float(np.median(ratio[los])) if np.any(los) else 0.0
    return {
        "receiver_half_fov_deg": math.degrees(link.optics.half_fov_rad),
        "los_fraction": _fraction(los),
        "snr_db": 10.0 * math.log10(median) if median > 0.0 else None,
        "ber": float(np.mean(ber)),
        "ber_met_fraction": float(np.mean(np.where(los, trace.column("ber_met_fraction"), 0.0))),
        "shannon_rate_bps": float(np.mean(achievable_rate_bps(detector, ratio) * los)),
        "bit_rate_bps": c.bit_rate_bps,
        "max_bit_rate_bps": link.max_bit_rate_bps,
        "receiver_bandwidth_hz": link.receiver_bandwidth_hz,
        "target_ber": c.target_ber,
        "received_power_w": mean_power,
        "mean_received_power_dbm": _dbm(mean_power),
        "mean_received_average_power_dbm": _dbm(mean_power / OOK_ON_OVER_AVERAGE),
        "mean_pointing_loss_db": float(np.mean(trace.column("pointing_loss_db"))),
        "throughput_bps": float(np.mean(trace.column("rate_bps"))),
    }


def _dbm(power_w: float) -> float | None:
    return 10.0 * math.log10(power_w / 1e-3) if power_w > 0 else None


def _view_metrics(t, in_view, phi, band, period) -> dict:
    spans = outages(t, in_view)
    lengths = [(stop - start) * period for start, stop in spans]
    reacquire = reacquisition_times(t, in_view, phi, band)
    locked = np.flatnonzero(in_view & (np.abs(phi) <= band))
    return {
        "view_loss_count": len(spans) if np.any(in_view) else 0,  # never had it: none lost
        "longest_view_loss_s": max(lengths) if lengths else 0.0,
        "time_to_acquire_s": float(t[locked[0]]) if locked.size else None,
        "time_to_reacquire_s": float(np.mean(reacquire)) if reacquire else None,
        "max_time_to_reacquire_s": max(reacquire) if reacquire else None,
    }


#: :func:`_lock_metrics`'s keys, in its order.
LOCK_METRIC_KEYS = ("time_to_lock_s", "lock_losses", "divergences", "tracking_fraction",
                    "coasting_fraction", "searching_fraction", "fitting_fraction",
                    "held_fraction", "held_still_fraction", "held_still_from_s",
                    "lock_state_changes",
                    "final_lock_state")


def _lock_metrics(t: np.ndarray, state: np.ndarray) -> dict:
    """Lock and loss from the trace's ``lock_state`` (tracking/supervisor.py's codes); all
    null for an end without a tracker (a fixed transmitter's uplink: the column all nan)."""
    if not np.any(np.isfinite(state)):
        return dict.fromkeys(LOCK_METRIC_KEYS)
    # HELD: in lock, the gimbal held by the gate (tracking, or coasting, the supervisor's
    # state it was held in); HELD_STILL the same, for the tracker's still-gimbal hold.
    still = state == HELD_STILL
    held = (state == HELD) | still
    locked = (state == TRACK) | held
    tracking = locked | (state == COAST)
    prev = np.r_[False, tracking[:-1]]
    lost = prev & ~tracking
    diverged = np.r_[False, locked[:-1] & (state[1:] == FIT)]
    first = np.flatnonzero(locked)
    return {"time_to_lock_s": float(t[first[0]]) if first.size else None,
            "lock_losses": int(np.sum(lost)), "divergences": int(np.sum(diverged)),
            "tracking_fraction": _fraction(tracking),
            "coasting_fraction": _fraction(state == COAST),
            "searching_fraction": _fraction(state == SEARCH),
            "fitting_fraction": _fraction(state == FIT),
            "held_fraction": _fraction(held),
            "held_still_fraction": _fraction(still),
            "held_still_from_s": float(t[still][0]) if still.any() else None,
            "lock_state_changes": int(np.count_nonzero(np.diff(state))),
            "final_lock_state": (LOCK_STATES.get(int(state[-1]))
                                 if state.size and np.isfinite(state[-1]) else None)}


def _tracked_rms(error: np.ndarray, state: np.ndarray) -> float | None:
    """RMS of ``error`` over the steps in lock as tracking_fraction counts them (``lock_state``
    0, 1, 4 or 5: tracking, coasting, held, held still); None if there are none."""
    locked = (state == TRACK) | (state == COAST) | (state == HELD) | (state == HELD_STILL)
    return _rms(error[locked]) if np.any(locked) else None


def _lock_view_metrics(t: np.ndarray, state: np.ndarray, in_view: np.ndarray) -> dict:
    """The lock against the in-view record: ``time_to_lock_in_view_s``, the first step in
    lock (``lock_state`` 0, 4 or 5, as ``time_to_lock_s``) with the transmitter in view (null
    if never), and ``locked_out_of_view_fraction``, the steps in lock while it was not: a
    tracker's own word against the truth (a lock on noise, or held while the light was
    gone). Both null at an end without a tracker."""
    if not np.any(np.isfinite(state)):
        return {"time_to_lock_in_view_s": None, "locked_out_of_view_fraction": None}
    locked = (state == TRACK) | (state == HELD) | (state == HELD_STILL)
    first = np.flatnonzero(locked & in_view)
    return {"time_to_lock_in_view_s": float(t[first[0]]) if first.size else None,
            "locked_out_of_view_fraction": _fraction(locked & ~in_view)}


def _tilt_metrics(trace: Trace, t: np.ndarray, phi: np.ndarray, scenario: Scenario) -> dict:
    if "tilt" not in scenario.receiver.axes:
        return {}
    tilt = np.degrees(trace.column("tilt_rad"))
    tilt_hat = np.degrees(trace.column("tilt_hat_rad"))
    return {
        "rmse_tilt_deg": _rms(tilt),
        "estimation_rmse_tilt_deg": _rms(tilt_hat - tilt),
        "settling_time_tilt_s": settling_time(t, tilt, scenario.metrics.settle_band_deg),
        "rmse_pointing_deg": _rms(np.hypot(phi, tilt)),
    }
