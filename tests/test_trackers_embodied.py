"""The trackers in the MuJoCo loop: each holds its shipped scenario, and the schema guards them.

Their abstract-model tests are tests/test_trackers.py; docs/trackers.md has the full table.
"""

import json

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.cli import main


def _rms_second_half(result) -> float:
    phi = np.degrees(result.trace["phi_rad"])
    return float(np.sqrt(np.mean(phi[phi.size // 2:] ** 2)))


def test_target_motion_follows_the_sway_the_paper_loop_lags():
    paper = uwoc_mj.simulate("tracking_sway", duration_s=36.0,
                             overrides={"estimator.kind": "paper"})
    open_loop = uwoc_mj.simulate("tracking_sway", duration_s=36.0, controller="none",
                                 overrides={"estimator.kind": "paper"})
    tracker = uwoc_mj.simulate("tracking_sway", duration_s=36.0)
    assert tracker.scenario.estimator.kind == "target_motion"
    assert tracker.scenario.estimator.scan_deg[4] == -20.0  # its own, wider scan
    assert tracker.scenario.controller.r == 10.0  # the trackers' R
    assert paper.scenario.controller.r == 1000.0  # Table 1's
    # Measured over 60 s and 3 seeds: 1.50 against 3.74 (open loop 3.31).
    assert _rms_second_half(tracker) < 0.6 * _rms_second_half(paper)
    assert _rms_second_half(tracker) < _rms_second_half(open_loop)


def test_quadrant_tracker_holds_a_narrow_laser_link_to_a_fraction_of_a_degree():
    result = uwoc_mj.simulate("quadrant", duration_s=24.0)
    tilt = np.degrees(result.trace["tilt_rad"])
    total = np.hypot(np.degrees(result.trace["phi_rad"]), tilt)
    assert np.sqrt(np.mean(total[total.size // 2:] ** 2)) < 0.2
    assert result.metrics["in_view_fraction"] == 1.0
    # The automatic gain starts at its reference and clips the first samples of the bright
    # laser; after a second it never does again, and the data link is up from then on.
    t = result.trace["t_s"]
    assert np.all(result.trace["saturated"][t > 1.0] == 0)
    assert np.all(result.trace["link_up"][t > 1.0] == 1)
    assert np.all(np.isfinite(result.trace["qpd_pan"]))


def test_circular_scan_keeps_the_transmitter_in_a_narrow_field_of_view():
    """laser_narrow_fov with no tuning keys and the servo gimbal: measured 100 % in view over
    60 s (seeds 0-1 alike) and no loss of lock: the gain's walk follows the level the samples
    show, so the beam's fivefold brightening within seconds is taken as brightness, not as
    misalignment or fading (tracking/circular_scan.py). With the walk fixed it measured 88 %,
    losing the transmitter after 40 s. The paper's +-10 deg scan keeps it far less."""
    result = uwoc_mj.simulate("laser_narrow_fov")
    in_view = np.mean(result.trace["pointing_loss_db"] < 59.99)
    assert in_view >= 0.9
    assert result.metrics["lock_losses"] <= 1
    paper = uwoc_mj.simulate("laser_narrow_fov", duration_s=24.0,
                             overrides={"estimator.kind": "paper"})
    assert np.mean(paper.trace["pointing_loss_db"] < 59.99) < 0.5  # the ±10° scan loses it


def test_blocked_link_is_searched_for_and_reacquired():
    # The search and the reacquisition, with the servo's whole velocity units and encoder
    # counts but without its 0.25 deg of backlash: with it the quadrant tracker loses the
    # swaying transmitter in the first seconds, before the blockage (docs/trackers.md, "The
    # gimbal as the servo it models").
    result = uwoc_mj.simulate("reacquire", overrides={"receiver.gimbal.backlash_deg": 0.0})
    tr = result.trace
    t = tr["t_s"]
    blocked = (t >= 10.0) & (t < 13.0)
    assert np.all(tr["los"][blocked] == 0)
    assert np.any(tr["searching"][blocked] == 1)  # after 2 s of darkness
    assert not np.any(tr["searching"][t >= 15.0] == 1)  # the search found it again
    assert np.all(tr["lock_state"][t >= 16.0] == 0)  # and tracks it
    reacquire = result.metrics["time_to_reacquire_s"]
    assert reacquire is not None and reacquire < 2.0
    assert np.degrees(np.max(np.abs(tr["phi_rad"][t >= 16.0]))) < 0.5


def test_quadrant_estimator_needs_a_quadrant_detector(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[estimator]\nkind = "quadrant"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "estimator.kind" in err and "receiver.optics" in err and "Traceback" not in err


@pytest.mark.parametrize("controller", ["lqr", "lqi", "p", "pid", "none"])
def test_every_controller_runs_with_every_tracker(controller):
    for kind in ("target_motion", "circular_scan"):
        r = uwoc_mj.simulate("tracking_sway", duration_s=3.0, controller=controller,
                             overrides={"estimator.kind": kind})
        assert np.all(np.isfinite(r.trace["phi_hat_rad"])), (kind, controller)
        json.dumps(r.metrics)  # serialisable


def test_the_paper_two_axis_tracker_holds_a_transmitter_that_steers_onto_it():
    """two_axis with the transmitter's gimbal starting 8 deg pan, 3 deg tilt off: as it turns
    onto the receiver the receiver's x1 ramps, which the joint filter now estimates as x1's
    change per period (tracking/two_axis_ekf.py). Measured over 20 s: tilt 3.0 deg RMS, pan
    5.4, no loss, the transmitter in view throughout, the transmitter's own aim 8.0 deg; with
    x1 a random walk alone the receiver's estimate diverged (tilt 17.8 deg, pan 14.2, in view
    40 %) and the transmitter's aim ran to 44 deg RMS."""
    result = uwoc_mj.simulate("two_axis", duration_s=20.0, overrides={
        "transmitter.steering": "gimbal", "transmitter.initial_pan_deg": 8.0,
        "transmitter.initial_tilt_deg": 3.0})
    m = result.metrics
    tilt = np.degrees(result.trace["tilt_rad"])
    assert np.sqrt(np.mean(tilt ** 2)) < 5.0
    assert m["rmse_phi_deg"] < 8.0
    assert m["lock_losses"] == 0 and m["in_view_fraction"] == 1.0
    assert m["uplink_rmse_pointing_deg"] < 12.0
