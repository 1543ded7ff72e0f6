"""What a run's outputs say about why the link was lost: the estimator's kind in metrics.json,
the summary and the plot titles; states.png's scan, field-of-view, lock-state and down-reason
panels; the recording's lock and link states and field-of-view cone. Each checked against the
run's own trace."""

import json
from collections import defaultdict
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
import rerun.chunk
from helpers import run

from uwoc_mj import runner
from uwoc_mj.cli import main
from uwoc_mj.outputs.plots import states_axes
from uwoc_mj.outputs.recording import state_changes
from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.scenario import load
from uwoc_mj.sim.trace import LINK_STATES, LOCK_STATES


@pytest.fixture(scope="module")
def lost(tmp_path_factory):
    """reacquire's box blocks the laser from 10 s: tracking, coasting, searching, a new fit,
    and the data link blocked, then its beam not seen."""
    out = tmp_path_factory.mktemp("why") / "run"
    assert main(["run", "reacquire", "--out", str(out), "--duration-s", "14", "--rerun",
                 "--plots"]) == 0
    return out, read_trace_csv(out / "trace.csv"), json.loads((out / "metrics.json").read_text())


def test_metrics_and_summary_name_the_estimator_of_runs_of_one_file():
    """A still run and a paper run of the same file no longer read alike."""
    lines = {}
    for estimator, controller in (("still", "none"), ("paper", "lqr")):
        _, r = run(duration_s=0.5, estimator={"kind": estimator},
                   controller={"kind": controller})
        values = r.metrics()
        assert (values["estimator"], values["controller"]) == (estimator, controller)
        lines[estimator] = runner.summary(values, Path("out")).splitlines()[0]
    assert lines["still"].startswith("default: estimator still, controller none, seed 0")
    assert lines["paper"].startswith("default: estimator paper, controller lqr, seed 0")


def test_lock_metrics_count_the_traces_changes_and_name_its_last_state(lost):
    _, trace, values = lost
    lock = trace["lock_state"]
    assert values["estimator"] == "quadrant"
    assert values["lock_state_changes"] == int(np.count_nonzero(np.diff(lock))) >= 3
    assert values["final_lock_state"] == LOCK_STATES[int(lock[-1])]
    line = next(line for line in runner.summary(values, Path("out")).splitlines()
                if line.startswith("  lock"))
    assert line.endswith(f"; {values['final_lock_state']} at the end")


def _panel(fig, ylabel):
    return next(ax for ax in fig.axes if ax.get_ylabel() == ylabel)


def test_states_png_shows_scan_field_stop_bands_lock_and_down_reason(lost):
    out, trace, values = lost
    scenario = load(out / "scenario.toml")
    half_fov = values["receiver_half_fov_deg"]
    assert (out / "plots" / "states.png").is_file()
    fig = states_axes(trace, scenario, half_fov)
    try:
        assert "estimator quadrant, controller LQR" in fig._suptitle.get_text()
        scan = _panel(fig, "scan angle ψ (deg)")
        np.testing.assert_array_equal(scan.lines[0].get_ydata(), np.degrees(trace["psi_rad"]))
        np.testing.assert_array_equal(scan.lines[1].get_ydata(),
                                      np.degrees(trace["psi_tilt_rad"]))
        off = _panel(fig, "off axis (deg)")
        np.testing.assert_array_equal(off.lines[0].get_ydata(),
                                      np.degrees(np.abs(trace["off_axis_rad"])))
        assert list(off.lines[1].get_ydata()) == [half_fov, half_fov]
        # One band per run of steps in view and per run of steps with the data link up.
        runs = {name: int(np.sum(np.diff(np.r_[0, trace[name] > 0.5]) == 1))
                for name in ("in_view", "link_up")}
        assert runs["in_view"] >= 2 and runs["link_up"] >= 2
        assert len(off.patches) == runs["in_view"] + runs["link_up"]
        for ylabel, column, names in (("supervisor", "lock_state", LOCK_STATES),
                                      ("data link", "link_state", LINK_STATES)):
            ax = _panel(fig, ylabel)
            np.testing.assert_array_equal(ax.lines[0].get_ydata(), trace[column])
            assert [t.get_text() for t in ax.get_yticklabels()] == list(names.values())
        assert set(trace["link_state"]) >= {0, 1, 2}  # up, blocked, beam not seen
    finally:
        plt.close(fig)


def _chunks(path):
    rows, static = defaultdict(list), {}
    for chunk in rerun.chunk.RrdReader(path).store().stream().to_chunks():
        if chunk.is_static:
            static[chunk.entity_path] = chunk.to_record_batch()
        else:
            rows[chunk.entity_path].append(chunk.to_record_batch())
    return rows, static


def test_recording_logs_lock_and_link_states_their_changes_and_the_field_of_view(lost):
    out, trace, values = lost
    rows, static = _chunks(out / "recording.rrd")
    # The cone's spokes leave the photodiode at the half field of view to its axis.
    strips = static["/world/rx_scan/fov_cone"].column("LineStrips3D:strips").to_pylist()[0]
    rim, spokes = np.array(strips[0]), np.array(strips[1:])
    origin = spokes[0][0]
    axis = (rim[:-1] - origin).mean(axis=0)
    axis /= np.linalg.norm(axis)
    rays = spokes[:, 1] - origin
    angles = np.degrees(np.arccos(rays @ axis / np.linalg.norm(rays, axis=1)))
    np.testing.assert_allclose(angles, values["receiver_half_fov_deg"], rtol=1e-6)
    steps = values["control_steps"]
    for column, names in (("lock_state", LOCK_STATES), ("link_state", LINK_STATES)):
        series = np.concatenate([b.column("Scalars:scalars").flatten().to_numpy()
                                 for b in rows[f"/signals/state/{column}"]])
        np.testing.assert_array_equal(series, trace[column])
        texts = [t for b in rows[f"/events/{column}"]
                 for t in b.column("TextLog:text").flatten().to_pylist()]
        changes = state_changes(trace[column])
        assert len(texts) == 1 + int(np.count_nonzero(np.diff(trace[column])))
        assert texts == [f"{column}: {names[int(c)]}" for c in trace[column][changes]]
    assert values["lock_state_changes"] + 1 == len(state_changes(trace["lock_state"]))
    psi_tilt = np.concatenate([b.column("Scalars:scalars").flatten().to_numpy()
                               for b in rows["/signals/control/psi_tilt"]])
    np.testing.assert_allclose(psi_tilt, np.degrees(trace["psi_tilt_rad"]), rtol=1e-12)
    assert len(psi_tilt) == steps


def test_state_changes_marks_the_first_step_and_each_change():
    np.testing.assert_array_equal(state_changes(np.array([3, 3, 0, 0, 1, 2, 2, 0.0])),
                                  [0, 2, 4, 5, 7])
    assert state_changes(np.array([])).size == 0


def test_video_overlay_says_psi_the_off_axis_angle_against_the_field_stop_and_the_lock(
        backend, lost):
    """The text box names the scan angle, the off-axis angle (red beyond the half field of
    view) and the lock state of the step in force; the field of view's ring is drawn."""
    from uwoc_mj.outputs import video
    from uwoc_mj.sim.world import World

    out, trace, values = lost
    half_fov = values["receiver_half_fov_deg"]
    world = World(load(out / "scenario.toml"))
    searching = int(np.flatnonzero(trace["lock_state"] == 2)[0])
    with video.FrameRenderer(world.model, trace, width=320, height=240,
                             half_fov_deg=half_fov) as renderer:
        renderer.frame(world.start_qpos, float(trace["t_s"][searching]), searching)
        with_ring = renderer._renderer.scene.ngeom
        lines = dict(renderer._text_lines(float(trace["t_s"][searching]), searching))
        renderer.half_fov_deg = None
        renderer.frame(world.start_qpos, float(trace["t_s"][searching]), searching)
        assert with_ring - renderer._renderer.scene.ngeom == video._FOV_RING_SEGMENTS
    off = np.degrees(abs(trace["off_axis_rad"][searching]))
    psi = np.degrees(trace["psi_rad"][searching]), np.degrees(trace["psi_tilt_rad"][searching])
    assert f"psi = {psi[0]:+.1f}, {psi[1]:+.1f} deg" in lines
    assert "LOCK searching" in lines
    colour = lines[f"off axis {off:.1f} deg (half FOV {half_fov:.1f})"]
    assert colour == ((60, 60, 235) if off > half_fov else (80, 220, 80))


def test_duplex_recording_logs_the_uplinks_in_view_and_states(tmp_path):
    out = tmp_path / "duplex"
    assert main(["run", "duplex", "--out", str(out), "--duration-s", "2", "--rerun"]) == 0
    trace = read_trace_csv(out / "trace.csv")
    rows, _ = _chunks(out / "recording.rrd")

    def series(entity):
        return np.concatenate([b.column("Scalars:scalars").flatten().to_numpy()
                               for b in rows[entity]])

    np.testing.assert_array_equal(series("/signals/uplink/in_view"), trace["uplink_in_view"])
    for column in ("lock_state", "link_state"):
        np.testing.assert_array_equal(series(f"/signals/state/uplink/{column}"),
                                      trace[f"uplink_{column}"])
        texts = [t for b in rows[f"/events/uplink/{column}"]
                 for t in b.column("TextLog:text").flatten().to_pylist()]
        assert len(texts) == len(state_changes(trace[f"uplink_{column}"]))
        assert all(t.startswith(f"uplink_{column}: ") for t in texts)


def _pointing_end(rx, tx, phi_rad, tilt_rad):
    """The pointing line's far end by rotations (scipy): the unit x axis turned about z by
    the hull's bearing plus phi, then pitched up about its new y by its elevation plus tilt,
    as long as the distance to the hull."""
    from scipy.spatial.transform import Rotation

    delta = tx - rx
    bearing = np.arctan2(delta[1], delta[0])
    elevation = np.arctan2(delta[2], np.hypot(delta[0], delta[1]))
    turn = Rotation.from_euler("ZY", [bearing + phi_rad, -(elevation + tilt_rad)])
    return rx + np.linalg.norm(delta) * turn.apply([1.0, 0.0, 0.0])


def test_geometry_png_shows_top_and_side_views_with_pointing_and_field_of_view(lost):
    """Both views draw the transmitter's path (x-y and x-z), its start and end, the receiver,
    the gimbal's pointing at a dozen instants and the field of view's wedge at the step of the
    largest off-axis angle, each against the run's own trace."""
    from matplotlib.patches import Wedge

    from uwoc_mj.outputs.plots import POINTING_INSTANTS, geometry_axes

    out, trace, values = lost
    scenario = load(out / "scenario.toml")
    half_fov = values["receiver_half_fov_deg"]
    assert (out / "plots" / "geometry.png").is_file()
    fig = geometry_axes(trace, scenario, half_fov)
    try:
        rx = np.asarray(scenario.receiver.position_m, dtype=float)
        tx = np.stack([trace["tx_x_m"], trace["tx_y_m"], trace["tx_z_m"]], axis=1)
        n = len(trace["t_s"]) // POINTING_INSTANTS
        steps = np.arange(0, len(trace["t_s"]), n)
        ends = np.array([_pointing_end(rx, tx[k], trace["phi_rad"][k], trace["tilt_rad"][k])
                         for k in steps])
        worst = int(np.argmax(np.abs(trace["off_axis_rad"])))
        worst_end = _pointing_end(rx, tx[worst], trace["phi_rad"][worst],
                                  trace["tilt_rad"][worst])
        assert abs(np.degrees(trace["tilt_rad"][worst])) > 0.1  # the side view's wedge tilts
        for ax, title, (h, v) in zip(fig.axes[:2], ("top view (x-y)", "side view (x-z)"),
                                     ((0, 1), (0, 2)), strict=True):
            assert ax.get_title().endswith(title)
            assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "xyz"[v] + " (m)")
            path = next(c for c in ax.collections if c.get_label() == "transmitter path")
            np.testing.assert_array_equal(path.get_offsets(), tx[:, [h, v]])
            marks = {line.get_label().split()[0]: line.get_xydata()[0] for line in ax.lines
                     if line.get_label().startswith(("start ", "end ", "receiver"))}
            np.testing.assert_array_equal(marks["start"], tx[0, [h, v]])
            np.testing.assert_array_equal(marks["end"], tx[-1, [h, v]])
            np.testing.assert_array_equal(marks["receiver"], rx[[h, v]])
            beams = [line.get_xydata() for line in ax.lines
                     if line.get_color() == "tab:orange"]
            assert len(beams) == len(steps) >= POINTING_INSTANTS
            np.testing.assert_array_equal([b[0] for b in beams],
                                          np.tile(rx[[h, v]], (len(beams), 1)))
            np.testing.assert_allclose([b[1] for b in beams], ends[:, [h, v]], atol=1e-12)
            (wedge,) = [p for p in ax.patches if isinstance(p, Wedge)]
            centre = np.degrees(np.arctan2(*(worst_end - rx)[[v, h]]))
            np.testing.assert_allclose([wedge.theta1, wedge.theta2],
                                       [centre - half_fov, centre + half_fov], atol=1e-9)
            np.testing.assert_allclose(wedge.r, np.linalg.norm(tx[worst] - rx), rtol=1e-12)
            assert wedge.center == tuple(rx[[h, v]])
            assert f"t = {trace['t_s'][worst]:g} s" in wedge.get_label()
    finally:
        plt.close(fig)


def test_uplink_states_png_draws_the_transmitters_field_stop(tmp_path, monkeypatch):
    """The duplex uplink's off-axis panel has the field-stop line of the transmitter's own
    detector: the quadrant lens's atan(r_detector / f)."""
    from uwoc_mj.outputs import plots

    out = tmp_path / "duplex"
    assert main(["run", "duplex", "--out", str(out), "--duration-s", "1"]) == 0
    figures, states_axes_of = [], plots.states_axes
    monkeypatch.setattr(plots, "states_axes",
                        lambda *args: figures.append(states_axes_of(*args)) or figures[-1])
    plots.plot_run(out)
    optics = load(out / "scenario.toml").receiver.optics
    half_fov = np.degrees(np.arctan(optics.detector_diameter_m / 2 / optics.focal_length_m))
    (uplink,) = [f for f in figures if "uplink" in f._suptitle.get_text()]
    line = _panel(uplink, "off axis (deg)").lines[1]
    np.testing.assert_allclose(line.get_ydata(), [half_fov, half_fov], rtol=1e-12)
    assert "field stop" in line.get_label()
