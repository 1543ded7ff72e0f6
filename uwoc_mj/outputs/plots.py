"""PNG plots of a finished run, from its trace.csv (``uwoc-mj plot DIR``, ``run --plots``).

- states.png: phi true and estimated with the settle band, x1 true and estimated, V_d with
  line-of-sight outages shaded, the pointing loss; on an approach (the distance changing by
  more than :data:`DISTANCE_PANEL_CHANGE`), the distance d beside the data link's margin,
  received power over its sensitivity (dB); why the link was lost: the scan angle psi,
  the photodiode's off-axis angle against the receiver's half field of view with the in-view
  and data-link-up bands, the supervisor's lock state and the data link's down reason (the
  trace's ``lock_state`` and ``link_state``); the gimbal's commanded and actual rate. The
  title names the estimator's and the controller's kinds; a line under the panels says what
  the link-design check at the run's head found (metrics.json's ``"check"``,
  ``outputs/verdicts.py``: feasible, or its first verdict), when the run was checked;
- phase.png: the phase portrait, phi rate against phi, true and estimated (the paper's Fig. 9);
- geometry.png: the top view (x-y) beside the side view (x-z): the transmitter's path, the
  receiver where it was (its path, when it moves), its pointing at a few instants and its
  field of view as a wedge;
- uplink_states.png: with a transceiver on the transmitter (docs/duplex.md), states.png of
  the other direction: the transmitter's gimbal on the light from the receiver, against its
  own detector's half field of view.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import matplotlib
import matplotlib.patches

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uwoc_mj.errors import STOPS_PENDING, UserInputError, raise_pending_stop  # noqa: E402
from uwoc_mj.outputs import verdicts  # noqa: E402
from uwoc_mj.outputs.metrics import angle_difference_deg  # noqa: E402
from uwoc_mj.outputs.rundir import read_trace_csv  # noqa: E402
from uwoc_mj.scenario import Scenario, load  # noqa: E402
from uwoc_mj.sim.end import EndConfig  # noqa: E402
from uwoc_mj.sim.hardware import build_link, link_of  # noqa: E402
from uwoc_mj.sim.trace import LINK_STATES, LOCK_STATES  # noqa: E402


def _shade_outages(ax, t: np.ndarray, los: np.ndarray) -> None:
    _shade_runs(ax, t, np.asarray(los) < 0.5, "line of sight blocked", "0.85", alpha=1.0)


def _steady_limits(ax, *series: np.ndarray) -> None:
    """An idle panel (its data constant to 1e-9 of its size) keeps a readable scale instead of
    autoscaling to floating-point noise."""
    values = np.concatenate([np.asarray(s, dtype=float).ravel() for s in series])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return
    centre, spread = float(np.mean(values)), float(np.ptp(values))
    if spread <= 1e-9 * max(1.0, abs(centre)):
        pad = max(1e-3 * abs(centre), 1.0 if abs(centre) < 1e-6 else 0.0, 1e-6)
        ax.set_ylim(centre - pad, centre + pad)


def wrapped(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken at spaces into lines no wider than ``width_in`` inches at
    ``fontsize`` points, each line measured in matplotlib's own font (a long scenario name,
    an interrupted run's note: fresh17's titles of 140 characters ran off both sides of
    states.png and over each other on geometry.png). A title that fits stays one line."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath

    measure, font = TextToPath(), FontProperties(size=fontsize)

    def width_in_of(line: str) -> float:
        return measure.get_text_width_height_descent(line, font, ismath=False)[0] / 72.0

    lines: list[str] = []
    for word in text.split(" "):
        if lines and width_in_of(f"{lines[-1]} {word}") <= width_in:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return "\n".join(lines)


def kinds_title(scenario: Scenario) -> str:
    """The estimator's and the controller's kinds as a title says them (a user's object by its
    class's name, as metrics.json's ``estimator`` and ``controller``)."""
    objects = scenario.user_objects
    return (f"estimator {objects.estimator or scenario.estimator.kind}, controller "
            f"{(objects.controller or scenario.controller.kind).upper()}")


def _shade_runs(ax, t: np.ndarray, on: np.ndarray, label: str, color: str,
                ymin: float = 0.0, ymax: float = 1.0, alpha: float = 0.25) -> None:
    """Bands over the steps where ``on`` holds, each to the next step's time (the state in
    force over its control period)."""
    on = np.asarray(on, dtype=float) > 0.5
    if not on.any():
        return
    edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
    dt = t[1] - t[0] if t.size > 1 else 0.0
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t[start], t[stop - 1] + dt, ymin=ymin, ymax=ymax, color=color, alpha=alpha,
                   lw=0, label=label if start == edges[0] else None)


def _codes_panel(ax, t: np.ndarray, codes: np.ndarray, names: dict[int, str], label: str,
                 color: str, ylabel: str) -> None:
    """A step line of a trace's code column, its ticks named by ``names``."""
    ax.step(t, codes, where="post", color=color, lw=1.2, label=label)
    ax.set_yticks(list(names), [names[k] for k in names], fontsize=7)
    ax.set_ylim(min(names) - 0.5, max(names) + 0.5)
    ax.set_ylabel(ylabel)


def _view_panels(axes, t: np.ndarray, trace: dict, half_fov_deg: float | None,
                 two_axes: bool) -> None:
    """Why the link is lost: the scan angle psi; the photodiode's off-axis angle (scan
    included) against the half field of view, with the in-view and data-link-up bands; the
    supervisor's lock state; the data link's down reason (``link_state``). A column the
    trace lacks (a run folder written before it) draws as nan."""
    trace = {name: trace.get(name, np.full_like(t, np.nan)) for name in (
        "psi_rad", "psi_tilt_rad", "off_axis_rad", "in_view", "link_up", "lock_state",
        "link_state")}
    ax = next(axes)
    ax.plot(t, np.degrees(trace["psi_rad"]), color="tab:green", lw=0.9, label="ψ pan scan")
    if two_axes:
        ax.plot(t, np.degrees(trace["psi_tilt_rad"]), color="tab:olive", lw=0.9, ls="--",
                label="ψ tilt scan")
    ax.set_ylabel("scan angle ψ (deg)")
    _steady_limits(ax, np.degrees(trace["psi_rad"]))
    ax = next(axes)
    off = np.degrees(np.abs(trace["off_axis_rad"]))
    ax.plot(t, off, color="k", lw=0.9, label="off-axis angle (scan included)")
    if half_fov_deg is not None:
        ax.axhline(half_fov_deg, color="tab:red", lw=1.0, ls="--",
                   label=f"half field of view {half_fov_deg:.3g}° (field stop)")
    _shade_runs(ax, t, trace["in_view"], "in view", "tab:green", 0.5, 1.0)
    _shade_runs(ax, t, trace["link_up"], "data link up", "tab:blue", 0.0, 0.5)
    ax.set_ylabel("off axis (deg)")
    finite = off[np.isfinite(off)]
    top = max(float(finite.max()) if finite.size else 0.0, half_fov_deg or 0.0)
    ax.set_ylim(0.0, max(1e-3, 1.15 * top))
    ax = next(axes)
    _codes_panel(ax, t, trace["lock_state"], LOCK_STATES, "lock state", "tab:purple",
                 "supervisor")
    ax = next(axes)
    _codes_panel(ax, t, trace["link_state"], LINK_STATES, "data link", "tab:red",
                 "data link")


#: The panels of states.png, top to bottom (the tilt panel only with two axes, the distance
#: panel only on an approach: :func:`distance_changes`).
STATES_PANELS = ("pan", "tilt", "x1", "v_d", "pointing_loss", "distance", "scan", "off_axis",
                 "lock", "link_state", "gimbal_rate")
#: The distance's change over the run, (max - min) / max, beyond which states.png has the
#: distance panel.
DISTANCE_PANEL_CHANGE = 0.05


def distance_changes(trace: dict) -> bool:
    """Whether the run's distance ``d_m`` changes by more than :data:`DISTANCE_PANEL_CHANGE`
    of its largest value (an approach, a retreat): then d and the margin are worth a panel."""
    d = np.asarray(trace.get("d_m", []), dtype=float)
    d = d[np.isfinite(d)]
    return d.size > 1 and float(d.max()) > 0.0 and float(np.ptp(d)) > (
        DISTANCE_PANEL_CHANGE * float(d.max()))


def margin_db(received_power_w: np.ndarray, sensitivity_w: float) -> np.ndarray:
    """The data link's margin (dB) at each step: 10 log10(P / P_s), P the on-state power on
    the detector (``received_power_w``), P_s the on-state power at which the data SNR meets
    the target BER (``optics.link.Link.sensitivity_w``); -inf at no power."""
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(np.asarray(received_power_w, dtype=float) / sensitivity_w)


#: The data amplifier's saturation is drawn on the margin axis when the light comes this close
#: to it (dB), the margin's highest then not the link's best (fresh16).
SATURATION_SHOWN_WITHIN_DB = 10.0


def _distance_panel(ax, t: np.ndarray, trace: dict, sensitivity_w: float | None,
                    saturation_w: float | None = None) -> None:
    """The distance d (m, left axis) and, given the link's sensitivity (W), the margin to the
    target BER (dB, right axis, its 0 dB line: below it the data cannot get through); given
    the power at which the data receiver's amplifier saturates (W, ``Link.saturation_power_w``)
    and light within :data:`SATURATION_SHOWN_WITHIN_DB` of it, that level too (above it the
    link is down, saturated: fresh16's laser dock showed its margin at 60-80 dB exactly where
    the link was down)."""
    ax.plot(t, trace["d_m"], color="k", lw=1.2, label="distance d")
    ax.set_ylabel("distance d (m)")
    if sensitivity_w is None or "received_power_w" not in trace:
        return
    twin = ax.twinx()
    margin = margin_db(trace["received_power_w"], sensitivity_w)
    twin.plot(t, margin, color="tab:blue", lw=0.9,
              label=f"margin: received power over sensitivity {sensitivity_w:.3g} W")
    twin.axhline(0.0, color="tab:blue", lw=0.8, ls="--", label="target BER met above")
    twin.set_ylabel("margin (dB)", color="tab:blue")
    finite = margin[np.isfinite(margin)]
    top = max(float(finite.max()), 3.0) if finite.size else 3.0
    if (saturation_w is not None and math.isfinite(saturation_w) and finite.size
            and float(finite.max()) >= margin_db(saturation_w, sensitivity_w)
            - SATURATION_SHOWN_WITHIN_DB):
        rail_db = float(margin_db(saturation_w, sensitivity_w))
        twin.axhline(rail_db, color="tab:red", lw=0.8, ls=":",
                     label="data amplifier saturates above (link down)")
        top = max(top, rail_db + 3.0)
    if finite.size:
        twin.set_ylim(min(float(finite.min()), -3.0) - 3.0, top + 3.0)
    twin.legend(fontsize=7, loc="upper center")


def v_d_label(scenario: Scenario) -> str:
    """The V_d panel's axis: volts, and with an amplifier whose gain is set (the physical
    chain) the reference transimpedance they are scaled to, which the trace's V_d is in (the
    ADC's own reading, within its rails, is the summary's: fresh15's s14 plotted 320 V beside
    a +-10 V ADC under a bare "V_d (V)"); on two lines, as a panel's height holds it (on one,
    it ran into the x1 and pointing-loss panels' labels, fresh16)."""
    reference = getattr(scenario.channel.model, "transimpedance_v_a", None)
    return "V_d (V)" if reference is None else f"V_d (V at the\nreference {reference:g} V/A)"


def states_figure(trace: dict, scenario: Scenario, path: Path,
                  half_fov_deg: float | None = None, sensitivity_w: float | None = None,
                  check: dict | None = None, saturation_w: float | None = None) -> None:
    fig = states_axes(trace, scenario, half_fov_deg, sensitivity_w, check, saturation_w)
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: states.png's check line's colour for each ``verdicts.severity``.
CHECK_COLOURS = {verdicts.INFEASIBLE: "tab:red", verdicts.WARNING: "tab:orange",
                 verdicts.FEASIBLE: "tab:green"}


def states_axes(trace: dict, scenario: Scenario, half_fov_deg: float | None = None,
                sensitivity_w: float | None = None, check: dict | None = None,
                saturation_w: float | None = None):
    """The figure of states.png: one panel per :data:`STATES_PANELS` entry; ``half_fov_deg``
    draws the field stop on the off-axis panel, ``sensitivity_w`` (W) the margin on the
    distance panel and ``saturation_w`` (W) the data amplifier's saturation beside it,
    ``check`` (metrics.json's record) its line under the panels (None: not drawn)."""
    t = trace["t_s"]
    two_axes = "tilt" in scenario.receiver.axes and "tilt_hat_rad" in trace
    approach = distance_changes(trace)
    rows = len(STATES_PANELS) - (0 if two_axes else 1) - (0 if approach else 1)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 1.9 * rows), sharex=True)
    band = scenario.metrics.settle_band_deg
    panel = iter(axes)
    ax = next(panel)
    phi, phi_hat = np.degrees(trace["phi_rad"]), np.degrees(trace["phi_hat_rad"])
    ax.plot(t, phi, color="tab:blue", lw=1.3, label="φ true")
    ax.plot(t, phi_hat, color="tab:orange", lw=1.0, ls="--", label="φ̂ (estimate)")
    ax.axhspan(-band, band, color="tab:green", alpha=0.08, label=f"±{band:g}° settle band")
    ax.set_ylabel("pan misalignment φ (deg)")
    _steady_limits(ax, phi, phi_hat)
    if two_axes:
        ax = next(panel)
        tilt, tilt_hat = np.degrees(trace["tilt_rad"]), np.degrees(trace["tilt_hat_rad"])
        ax.plot(t, tilt, color="tab:blue", lw=1.3, label="tilt true")
        ax.plot(t, tilt_hat, color="tab:orange", lw=1.0, ls="--", label="tilt (estimate)")
        ax.axhspan(-band, band, color="tab:green", alpha=0.08)
        ax.set_ylabel("tilt misalignment (deg)")
        _steady_limits(ax, tilt, tilt_hat)
    ax = next(panel)
    ax.plot(t, trace["x1"], color="tab:blue", lw=1.3, label="$x_1$ true")
    ax.plot(t, trace["x1_hat"], color="tab:orange", lw=1.0, ls="--", label="$\\hat{x}_1$")
    ax.set_ylabel(r"$x_1 = C_p\,I(\theta)\,e^{-cd}/d^2$ (V)")
    _steady_limits(ax, trace["x1"], trace["x1_hat"])
    ax = next(panel)
    ax.plot(t, trace["v_d"], color="tab:purple", lw=0.8, label="V_d measured")
    _shade_outages(ax, t, trace["los"])
    ax.set_ylabel(v_d_label(scenario))
    _steady_limits(ax, trace["v_d"])
    ax = next(panel)
    loss = trace.get("pointing_loss_db", np.full_like(t, np.nan))  # runs before the column
    ax.plot(t, loss, color="tab:red", lw=0.9,
            label="pointing loss (scan included)")
    _shade_outages(ax, t, trace["los"])
    ax.set_ylabel("pointing loss (dB)")
    ax.set_ylim(bottom=0.0, top=max(0.01, float(np.nanmax(loss)) * 1.1)
                if np.any(np.isfinite(loss)) else None)
    if approach:
        _distance_panel(next(panel), t, trace, sensitivity_w, saturation_w)
    _view_panels(panel, t, trace, half_fov_deg, two_axes)
    ax = next(panel)
    ax.plot(t, np.degrees(trace["gimbal_rate_cmd_rad_s"]), color="tab:red", lw=1.0,
            label="commanded")
    ax.plot(t, np.degrees(trace["gimbal_rate_rad_s"]), color="k", lw=0.7, alpha=0.7,
            label="actual")
    ax.set_ylabel("gimbal pan rate (deg/s)")
    _steady_limits(ax, np.degrees(trace["gimbal_rate_cmd_rad_s"]),
                   np.degrees(trace["gimbal_rate_rad_s"]))
    ax.set_xlabel("simulated time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    title = wrapped(f"{scenario.name}: {kinds_title(scenario)}, seed {scenario.seed}, "
                    f"{scenario.transmitter.drift.kind} drift, c = "
                    f"{scenario.water.attenuation_at(scenario.transmitter.wavelength_nm):.3g}"
                    " /m", 0.96 * fig.get_figwidth(), 10)
    fig.suptitle(title, fontsize=10)
    bottom = 0.0
    if check is not None:  # one line under the panels, coloured by what the check said
        colour = CHECK_COLOURS[verdicts.severity(check)]
        line = verdicts.plot_line(check).replace("$", r"\$")  # no mathtext
        fig.text(0.01, 0.1 / fig.get_figheight(), line, fontsize=6.5, color=colour,
                 ha="left", va="bottom")
        bottom = (0.2 + 0.13 * line.count("\n")) / fig.get_figheight()
    room = 0.3 + 0.17 * title.count("\n")  # the title's lines (inches)
    fig.tight_layout(rect=(0.0, bottom, 1.0, 1.0 - room / fig.get_figheight()))
    return fig


def phase_figure(trace: dict, scenario: Scenario, path: Path) -> None:
    period = scenario.controller.period_s
    phi = np.degrees(trace["phi_rad"])
    rate = np.r_[np.nan, angle_difference_deg(phi[1:], phi[:-1]) / period]
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(phi, rate, color="tab:blue", lw=1.0, label="true")
    ax.plot(np.degrees(trace["phi_hat_rad"]), np.degrees(trace["phi_rate_hat_rad_s"]),
            color="tab:orange", lw=0.8, ls="--", label="estimated")
    ax.plot(phi[0], 0.0, "o", color="tab:blue", ms=5, label="start")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("φ (deg)")
    ax.set_ylabel("dφ/dt (deg/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(wrapped(f"{scenario.name}: phase portrait, {kinds_title(scenario)}",
                         0.85 * fig.get_figwidth(), 10), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def geometry_figure(trace: dict, scenario: Scenario, path: Path,
                    half_fov_deg: float | None = None) -> None:
    fig = geometry_axes(trace, scenario, half_fov_deg)
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: The views of geometry.png, left to right: (title, the world axes it shows).
GEOMETRY_VIEWS = (("top view (x-y)", (0, 1)), ("side view (x-z)", (0, 2)))
#: How many instants geometry.png draws the gimbal's pointing at.
POINTING_INSTANTS = 12


def receiver_path(trace: dict, scenario: Scenario) -> np.ndarray:
    """Where the receiver (its gimbal base) was at each step, (rows, 3) in the world frame
    (m): the trace's ``rx_x_m``, ``rx_y_m``, ``rx_z_m``, or ``receiver.position_m`` at every
    step for a trace written before those columns."""
    rows = len(trace["t_s"])
    if all(f"rx_{a}_m" in trace for a in "xyz"):
        path = np.stack([np.asarray(trace[f"rx_{a}_m"], dtype=float) for a in "xyz"], 1)
        if np.isfinite(path).all():
            return path
    return np.tile(np.asarray(scenario.receiver.position_m, dtype=float), (rows, 1))


def pointing_lines(trace: dict, rx_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gimbal's pointing axis (scan excluded) at :data:`POINTING_INSTANTS` steps: the
    steps' indices and each line's far end (world frame, m), the receiver at the near end
    (``rx_m``: its position at every step, (rows, 3), or one position for all). Its azimuth
    is the transmitter hull's bearing from the receiver plus ``phi_rad``, its elevation the
    hull's elevation plus ``tilt_rad`` (the misalignments of the trace, taken in a gimbal
    base level and aligned with the world, as a fixed receiver's; a floating receiver's
    roll and pitch, ``rx_roll_rad`` and ``rx_pitch_rad``, are not applied); it is as long as
    the distance to the hull."""
    rows = len(trace["t_s"])
    n = max(1, rows // POINTING_INSTANTS)
    steps = np.arange(0, rows, n)
    rx = np.broadcast_to(np.asarray(rx_m, dtype=float), (rows, 3))[steps]
    delta = np.stack([trace[f"tx_{a}_m"][steps] - rx[:, i] for i, a in enumerate("xyz")], 1)
    reach = np.linalg.norm(delta, axis=1)
    azimuth = np.arctan2(delta[:, 1], delta[:, 0]) + trace["phi_rad"][steps]
    elevation = (np.arctan2(delta[:, 2], np.hypot(delta[:, 0], delta[:, 1]))
                 + np.nan_to_num(trace["tilt_rad"][steps]))
    ends = rx + reach[:, None] * np.stack([np.cos(elevation) * np.cos(azimuth),
                                           np.cos(elevation) * np.sin(azimuth),
                                           np.sin(elevation)], 1)
    return steps, ends


def geometry_axes(trace: dict, scenario: Scenario, half_fov_deg: float | None = None):
    """geometry.png: :data:`GEOMETRY_VIEWS`, the top view beside the side view (a bob or a
    tilt shows only in the side view). Each shows the transmitter hull's path coloured by
    time, its start and end marked on top of it (a path that comes back over itself would
    hide where it began), the receiver where it was (:func:`receiver_path`: a receiver that
    moves, a floating one, as its path with a marker at each pointing instant; a fixed one as
    one marker), the gimbal's pointing (:func:`pointing_lines`, each line from where the
    receiver was then) and, with ``half_fov_deg``, the receiver's field of view as a wedge
    of +-half_fov_deg in the view's plane about the pointing axis's projection there (the
    cone's outline when the axis lies in that plane), at the step of the largest off-axis
    angle."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    rx = receiver_path(trace, scenario)
    steps, ends = pointing_lines(trace, rx)
    moves = bool(np.ptp(rx, axis=0).max() > 0.0) if len(rx) else False
    off = np.abs(trace["off_axis_rad"])
    worst = int(np.nanargmax(off)) if np.isfinite(off).any() else None
    for ax, (title, (h, v)) in zip(axes, GEOMETRY_VIEWS, strict=True):
        x, y = trace[f"tx_{'xyz'[h]}_m"], trace[f"tx_{'xyz'[v]}_m"]
        points = ax.scatter(x, y, c=trace["t_s"], s=4, cmap="viridis", label="transmitter path")
        ax.plot(x[0], y[0], "o", ms=8, mfc="white", mec="k", mew=1.5, zorder=5,
                label=f"start (t = {trace['t_s'][0]:g} s)")
        ax.plot(x[-1], y[-1], "X", ms=8, color="tab:red", mec="k", zorder=5,
                label=f"end (t = {trace['t_s'][-1]:g} s)")
        if moves:
            ax.plot(rx[:, h], rx[:, v], color="k", lw=0.8, label="receiver path")
            ax.plot(rx[steps, h], rx[steps, v], "s", color="k", ms=4, zorder=4,
                    label="receiver at the pointing instants")
        else:
            ax.plot(rx[0, h], rx[0, v], "s", color="k", ms=8, label="receiver")
        for k, (step, end) in enumerate(zip(steps, ends, strict=True)):
            ax.plot([rx[step, h], end[h]], [rx[step, v], end[v]], color="tab:orange", lw=0.6,
                    alpha=0.7, label="gimbal pointing" if k == 0 else None)
        if half_fov_deg is not None and worst is not None:
            _fov_wedge(ax, trace, rx, worst, (h, v), half_fov_deg)
        for obstacle in scenario.obstacles:
            c, half = obstacle.position_m, obstacle.half_size_m
            ax.add_patch(plt.Rectangle((c[h] - half[h], c[v] - half[v]), 2 * half[h],
                                       2 * half[v], color="0.5", label="obstacle"))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[h]} (m)")
        ax.set_ylabel(f"{'xyz'[v]} (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        ax.set_title(wrapped(f"{scenario.name}: {title}", 0.4 * fig.get_figwidth(), 10),
                     fontsize=10)
    fig.colorbar(points, ax=list(axes), label="simulated time (s)")
    return fig


def _fov_wedge(ax, trace: dict, rx: np.ndarray, step: int, view: tuple[int, int],
               half_fov_deg: float) -> None:
    """The field of view at ``step`` in the view of world axes ``view``: a wedge from where
    the receiver was then (``rx``: :func:`receiver_path`), +-half_fov_deg (at most 90) about
    the pointing axis's direction in the view."""
    at = rx[step]
    _, (end,) = pointing_lines({name: trace[name][step:step + 1] for name in (
        "t_s", "tx_x_m", "tx_y_m", "tx_z_m", "phi_rad", "tilt_rad")}, at)
    h, v = view
    centre_deg = math.degrees(math.atan2(end[v] - at[v], end[h] - at[h]))
    half = min(half_fov_deg, 90.0)
    ax.add_patch(matplotlib.patches.Wedge(
        (at[h], at[v]), float(np.linalg.norm(end - at)), centre_deg - half, centre_deg + half,
        color="tab:red", alpha=0.12, lw=0,
        label=f"field of view ±{half_fov_deg:.3g}° at t = {trace['t_s'][step]:g} s "
              "(largest off-axis angle)"))


def uplink_states_figure(trace: dict, scenario: Scenario, path: Path,
                         half_fov_deg: float | None = None,
                         sensitivity_w: float | None = None,
                         check: dict | None = None) -> None:
    """states.png of the uplink: each column's ``uplink_`` twin under its own name;
    ``half_fov_deg`` and ``sensitivity_w``, the transmitter's detector's
    (:func:`uplink_half_fov_deg`, the sensitivity of ``link_of`` its light)."""
    up = {name[len("uplink_"):]: values for name, values in trace.items()
          if name.startswith("uplink_")}
    states_figure({**trace, **up}, dataclasses.replace(
        scenario, name=f"{scenario.name} uplink (the transmitter's gimbal)"), path,
        half_fov_deg, sensitivity_w, check)


def uplink_half_fov_deg(scenario: Scenario) -> float:
    """The half field of view (deg) of the transmitter end's pointing detector: the optics
    its end's light goes through (``sim/end.py``'s ``EndConfig.transmitter``)."""
    light = EndConfig.transmitter(scenario).light
    return math.degrees(link_of(light).optics.half_fov_rad)


def _run_metrics(run_dir: Path) -> dict:
    """``run_dir``'s metrics.json ({}: none, or one that cannot be read)."""
    try:
        values = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    return values if isinstance(values, dict) else {}


def run_check(run_dir: Path) -> dict | None:
    """The check's record in ``run_dir``'s metrics.json (None: no metrics.json, one that
    cannot be read, or a run made without the check)."""
    return check_of(_run_metrics(run_dir))


def check_of(values: dict) -> dict | None:
    """The check's record in a run's metrics (:func:`_run_metrics`; None: a run made without
    the check, or a record that is not one)."""
    rec = values.get(verdicts.KEY)
    return rec if isinstance(rec, dict) and isinstance(rec.get("verdicts", []), list) else None


def incomplete_note(values: dict, trace: dict, scenario: Scenario) -> str:
    """What the titles add for a run whose metrics (``values``, :func:`_run_metrics`) call it
    incomplete (interrupted, or stopped by an unstable loop): where its trace ends, of the
    run asked for ("": complete, or no metrics.json to say)."""
    if values.get("complete") is not False:
        return ""
    return (f" (incomplete: its trace ends at {float(trace['t_s'][-1]):.1f} s of "
            f"{scenario.duration_s:g} s)")


def plot_run(run_dir: Path) -> list[Path]:
    """Write run_dir/plots/{states,phase,geometry}.png (and uplink_states.png with a
    transceiver on the transmitter); return their paths."""
    trace_path, scenario_path = run_dir / "trace.csv", run_dir / "scenario.toml"
    for needed in (trace_path, scenario_path):
        if not needed.is_file():
            raise UserInputError(f"{run_dir}: expected a run folder with {needed.name}")
    trace = read_trace_csv(trace_path)
    if trace["t_s"].size < 2:
        raise UserInputError(f"{trace_path}: expected at least two control steps to plot")
    scenario = load(scenario_path)
    values = _run_metrics(run_dir)  # read once: the titles' note and the check's line
    # Titles show the name as typed: a "$" would start matplotlib's mathtext.
    scenario = dataclasses.replace(scenario, name=scenario.name.replace("$", r"\$")
                                   + incomplete_note(values, trace, scenario))
    out = run_dir / "plots"
    out.mkdir(exist_ok=True)
    paths = [out / "states.png", out / "phase.png", out / "geometry.png"]
    link = build_link(scenario)
    half_fov_deg = math.degrees(link.optics.half_fov_rad)
    check = check_of(values)

    def states(trace: dict, scenario: Scenario, path: Path) -> None:
        states_figure(trace, scenario, path, half_fov_deg, link.sensitivity_w(), check,
                      saturation_w=link.saturation_power_w)

    def geometry(trace: dict, scenario: Scenario, path: Path) -> None:
        geometry_figure(trace, scenario, path, half_fov_deg)

    draws = [states, phase_figure, geometry]
    if "uplink_d_m" in trace and np.isfinite(trace["uplink_d_m"]).any():
        uplink_fov_deg = uplink_half_fov_deg(scenario)
        uplink_sensitivity_w = link_of(EndConfig.transmitter(scenario).light).sensitivity_w()

        def uplink(trace: dict, scenario: Scenario, path: Path) -> None:
            uplink_states_figure(trace, scenario, path, uplink_fov_deg, uplink_sensitivity_w,
                                 check)

        paths.append(out / "uplink_states.png")
        draws.append(uplink)
    # Every figure is drawn under its .partial name first and renamed once all are drawn: a
    # stop or an error half-way leaves no half-drawn PNG and no set of plots that looks whole
    # (a folder plotted before keeps its earlier plots). Between figures a stop whose raise
    # Python swallowed (errors.py) acts.
    partials = [path.with_name(f"{path.stem}.partial{path.suffix}") for path in paths]
    try:
        for draw, partial in zip(draws, partials, strict=True):
            if STOPS_PENDING:
                raise_pending_stop()
            try:
                draw(trace, scenario, partial)
            finally:
                plt.close("all")
        for partial, path in zip(partials, paths, strict=True):
            os.replace(partial, path)
    finally:
        for partial in partials:
            partial.unlink(missing_ok=True)
    return paths
