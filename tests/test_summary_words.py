"""The run summary and metrics.json say which light each number counts and how the
transmitter points: the beacon in view, the data beam seen, a gimbal or a hull."""

import math
from pathlib import Path

import pytest

from uwoc_mj import runner
from uwoc_mj.resources import scenarios_dir
from uwoc_mj.runner import Run
from uwoc_mj.scenario import load, with_dotted


def _duplex(steering: str, duration_s: float = 3.0) -> Run:
    s = with_dotted(load(scenarios_dir() / "duplex.toml"),
                    {"transmitter.steering": steering, "duration_s": duration_s}, where="test")
    run = Run(s)
    run.simulate()
    return run


@pytest.fixture(scope="module")
def fixed():
    return _duplex("fixed", 6.0)  # the hull turns the fixed beam off the receiver by 2-3 s


def test_a_fixed_transmitter_in_duplex_is_summarised_as_fixed(fixed):
    values = fixed.metrics()
    assert values["transmitter_steering"] == "fixed"
    text = runner.summary(values, Path("out"))
    assert "steered by its gimbal" not in text and "never locked" not in text
    assert "its beam RMS" in text and "(fixed to its hull)" in text
    assert "uplink aim    the transmitter's detector, fixed to its hull" in text


def test_a_steered_transmitter_is_summarised_as_steered():
    text = runner.summary(_duplex("gimbal", 1.0).metrics(), Path("out"))
    assert "(its own pointing: steered by its gimbal)" in text
    assert "uplink aim    the transmitter's gimbal RMS" in text


def test_the_beacon_in_view_and_the_beam_not_seen_are_named_apart(fixed):
    values = fixed.metrics()
    assert values["pointing_light"] == "beacon"
    assert "down_out_of_view_fraction" not in values
    assert values["down_beam_not_seen_fraction"] > 0.0
    text = runner.summary(values, Path("out"))
    lines = {line[2:16].strip(): line for line in text.splitlines()[1:]}
    assert lines["in view"].startswith("  in view       the transmitter's beacon ")
    assert lines["data link"].startswith("  data link     the transmitter's beam up ")
    assert "beam not seen" in lines["data link"] and "out of view" not in text
    assert lines["uplink view"].startswith("  uplink view   the receiver's beacon ")
    assert lines["uplink data"].startswith("  uplink data   the receiver's beam up ")


def test_without_beacons_the_beam_is_the_pointing_light():
    """One detector: a step not in view is a step down with the beam not seen (or blocked)."""
    s = with_dotted(load(scenarios_dir() / "laser_narrow_fov.toml"), {"duration_s": 5.0},
                    where="test")
    run = Run(s)
    run.simulate()
    values = run.metrics()
    assert values["pointing_light"] == "beam" and values["transmitter_steering"] == "fixed"
    text = runner.summary(values, Path("out"))
    assert "in view       the transmitter's beam " in text
    assert math.isclose(1.0 - values["in_view_fraction"],
                        values["down_beam_not_seen_fraction"] + values["down_blocked_fraction"])


def _drift_none(index: float) -> dict:
    s = with_dotted(load(scenarios_dir() / "drift_none.toml"),
                    {"channel.scintillation_index": index}, where="test")
    run = Run(s)
    run.simulate()
    return run.metrics()


def test_a_tracker_that_lost_the_transmitter_unnoticed_is_warned_about():
    """drift_none in strong turbulence (sigma_I^2 = 0.3, the paper's filter; docs/optics.md:
    it fails from 0.003): the supervisor's strong-fading hold keeps it in view
    (docs/trackers.md) and its summary has no warning. Without the hold that run's supervisor
    tracked (or coasted) nearly all of it, never losing lock, while the truth was far outside
    the bare photodiode's 30 deg half field of view (RMS 66.8 deg, in view 41 %): with those
    metrics the summary says the two disagree, with the numbers of metrics.json."""
    held = _drift_none(0.3)
    assert held["rmse_phi_deg"] < 30.0 and held["in_view_fraction"] > 0.9
    assert "the supervisor reported" not in runner.summary(held, Path("out"))
    values = {**held, "lock_losses": 0, "tracking_fraction": 0.9683333333333334,
              "coasting_fraction": 0.5933333333333334, "rmse_phi_deg": 66.77615180923463,
              "in_view_fraction": 0.4066666666666667}
    assert values["receiver_half_fov_deg"] == pytest.approx(30.0)
    text = runner.summary(values, Path("out"))
    warning = next(line for line in text.splitlines() if "the supervisor reported" in line)
    assert warning.startswith("  WARNING       ")
    assert (f"tracking for {100 * values['tracking_fraction']:.1f}% of the run while the true "
            f"RMS misalignment was {values['rmse_phi_deg']:.1f} deg, beyond the 30 deg half "
            "field of view") in warning
    assert warning.endswith("the estimate diverged unnoticed")
    calm = _drift_none(0.0)
    assert calm["rmse_phi_deg"] < 30.0 and calm["in_view_fraction"] > 0.5
    assert "the supervisor reported" not in runner.summary(calm, Path("out"))


def test_a_run_never_in_view_has_lost_the_view_no_times_and_says_never_in_view():
    """A run never in view was summarised "0.0% of the time, 1 loss of view": it never had the
    view to lose. metrics.json's view_loss_count is 0 and the summary says what happened."""
    s = with_dotted(load(scenarios_dir() / "default.toml"),
                    {"receiver.initial_pan_deg": 60.0, "controller.kind": "none",
                     "estimator.search": False, "duration_s": 2.0}, where="test")
    run = Run(s)
    run.simulate()
    values = run.metrics()  # 60 deg off, held: outside the field of view throughout
    assert values["in_view_fraction"] == 0.0 and values["view_loss_count"] == 0
    assert values["longest_view_loss_s"] == pytest.approx(2.0)  # out of view the whole run
    text = runner.summary(values, Path("out"))
    assert "the transmitter's beam 0.0% of the time, never in view, mean V_d" in text
    assert "loss of view" not in text and "losses of view" not in text


def test_losses_of_view_count_each_stretch_out_of_view_one_from_the_start_included():
    import numpy as np

    from uwoc_mj.outputs.metrics import _view_metrics

    def count(pattern: str) -> tuple[int, float]:
        in_view = np.array([c == "1" for c in pattern])
        t = np.arange(in_view.size) * 0.1
        out = _view_metrics(t, in_view, np.zeros(in_view.size), 3.0, 0.1)
        return out["view_loss_count"], out["longest_view_loss_s"]

    assert count("1111") == (0, 0.0)
    assert count("0011") == (1, pytest.approx(0.2))  # the light found after 0.2 s
    assert count("1001000") == (2, pytest.approx(0.3))
    assert count("0000") == (0, pytest.approx(0.4))  # never had the view: none lost
