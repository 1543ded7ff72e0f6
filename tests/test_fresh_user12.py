"""A twelfth new user's round (an optical-communication engineer's own links): what it found
wrong.

A 10 Mb/s laser link into the default S1223-01 (its 20 pF into 10 kOhm: an RC pole at
796 kHz, a Nyquist rate of 1.59 Mb/s) with ``channel.max_bit_rate_bps = 2e7``, the user's
driver, as the key's own words invite ("the fastest OOK rate the link can run, e.g. the
transmitter's driver"): the given cap replaced the receiver's, so the run said the data link
was up 100 % at 10 Mb/s with 20 Mb/s of throughput through a receiver a twelfth as fast, and
the check said feasible. The cap is now the lesser of the two, and the check warns when the
given one is above the receiver's.

A fixed beam yawed away at the start (``transmitter.aim_offset_deg``), too dim to be seen, was
told only to raise its power or come closer; the check now names the aim too. And ``run --out``
into a folder holding a video.mp4, recording.rrd or plots/ that no run's metrics.json came
with replaced them; it is refused now, as a folder holding a run's files was."""

from __future__ import annotations

import math

import numpy as np

import uwoc_mj
from uwoc_mj.scenario import from_dict
from uwoc_mj.sim.hardware import build_link

#: The S1223-01's RC pole at the default 10 kOhm load: 1 / (2 pi 10 kOhm 20 pF).
NYQUIST_BPS = 2.0 / (2.0 * math.pi * 1e4 * 20e-12)

DRIVER = {"name": "fast_driver", "duration_s": 1.0,
          "transmitter": {"position_m": [3.0, 0.0, 2.0], "beam": "gaussian",
                          "divergence_deg": 5.0, "optical_power_w": 1.0},
          "receiver": {"optics": "lens", "spot_diameter_m": 0.0012},
          "channel": {"model": "physical", "sunlight": 0.0, "bit_rate_bps": 1e7,
                      "max_bit_rate_bps": 2e7},
          "estimator": {"kind": "circular_scan"}}


def _with_channel(**channel):
    return {**DRIVER, "channel": {**DRIVER["channel"], **channel}}


def test_a_drivers_cap_above_the_receivers_nyquist_rate_leaves_the_receivers():
    assert 2e7 > 10 * NYQUIST_BPS  # the user's driver is over ten times the receiver
    link = build_link(from_dict(DRIVER, "test"))
    assert link.max_bit_rate_bps == NYQUIST_BPS
    assert not link.rate_fits
    # a slower driver is the cap, as before
    slow = build_link(from_dict(_with_channel(bit_rate_bps=1e5, max_bit_rate_bps=3e5),
                                where="test"))
    assert slow.max_bit_rate_bps == 3e5 and slow.rate_fits
    # a receiver given the bandwidth for it carries the driver's rate
    fast = build_link(from_dict(_with_channel(receiver_bandwidth_hz=2e7), "test"))
    assert fast.max_bit_rate_bps == 2e7 and fast.rate_fits


def test_the_run_is_down_over_bandwidth_and_its_rate_stops_at_the_receivers():
    run = uwoc_mj.simulate(_with_channel(), overrides={"controller.kind": "none"})
    m = run.metrics
    # its SNR at 10 Mb/s is ample: bandwidth, not noise, is why it is down
    assert m["snr_db"] > 60.0
    assert m["link_up_fraction"] == 0.0 and m["down_over_bandwidth_fraction"] == 1.0
    assert m["max_bit_rate_bps"] == NYQUIST_BPS
    assert np.all(run.trace["rate_bps"] == NYQUIST_BPS)


def test_the_check_warns_of_the_cap_and_refuses_the_rate():
    checked = uwoc_mj.check(DRIVER, motion=False)
    assert not checked.feasible
    warned = [v for v in checked.verdicts if v.level == "warning"
              and "channel.max_bit_rate_bps = 2e+07 b/s is above twice the receiver's" in v.reason]
    assert len(warned) == 1 and "channel.receiver_bandwidth_hz" in warned[0].change
    refused = [v for v in checked.verdicts if v.level == "infeasible"
               and "beyond the fastest rate the link can run, 1.592e+06 b/s" in v.reason]
    assert len(refused) == 1
    # the load that carries the rate is advised, not the driver's cap (which does not bind)
    assert "receiver.detector.load_ohm" in refused[0].change
    assert "raise channel.max_bit_rate_bps" not in refused[0].change
    # a cap within the receiver's rate says nothing
    quiet = uwoc_mj.check(_with_channel(bit_rate_bps=1e5, max_bit_rate_bps=1e6), motion=False)
    assert not any("max_bit_rate_bps" in v.reason for v in quiet.verdicts)


#: A fixed 1 deg laser yawed 3 deg away from the receiver at the start (its light on the
#: detector 4.5e-5 V against the in-view level 8.2e-4 V).
YAWED = {"name": "yawed", "duration_s": 1.0,
         "transmitter": {"beam": "gaussian", "divergence_deg": 1.0, "aim_offset_deg": 3.0},
         "receiver": {"optics": "lens", "spot_diameter_m": 0.0012},
         "channel": {"model": "physical"}, "estimator": {"kind": "belief"}}


def _never_seen(checked):
    return [v for v in checked.verdicts if "below the in-view level" in v.reason]


def test_a_beam_yawed_off_the_receiver_is_told_to_aim_not_only_to_raise_its_power():
    """It said "raise transmitter.optical_power_w, or bring the ends closer" alone."""
    (verdict,) = _never_seen(uwoc_mj.check(YAWED, motion=False))
    assert "raise transmitter.optical_power_w" in verdict.change
    assert "transmitter.aim_offset_deg = 3" in verdict.change
    # aimed at the receiver, too dim for another reason (1 nW at 5 m): no word of the aim
    dim = {**YAWED, "transmitter": {**YAWED["transmitter"], "aim_offset_deg": 0.0,
                                    "optical_power_w": 1e-9}}
    (verdict,) = _never_seen(uwoc_mj.check(dim, motion=False))
    assert "aim_offset_deg" not in verdict.change


def test_a_run_never_writes_over_a_video_recording_or_plots_already_in_its_folder(tmp_path,
                                                                                   capsys):
    """``--out`` refused only a folder holding metrics.json, trace.csv or scenario.toml; a
    folder holding a video.mp4 (the user's own, or an earlier run's whose files were moved)
    had it replaced by the new run's, and a plots/ folder had its figures replaced."""
    from uwoc_mj.cli import main

    for name in ("video.mp4", "recording.rrd", "plots"):
        out = tmp_path / name.replace(".", "_")
        out.mkdir()
        mine = out / name
        if name == "plots":
            mine.mkdir()
            (mine / "states.png").write_bytes(b"mine")
        else:
            mine.write_bytes(b"mine")
        code = main(["run", "still_water", "--duration-s", "0.5", "--plots", "--video",
                     "--size", "64x48", "--rerun", "--out", str(out)])
        assert code == 2
        err = capsys.readouterr().err
        assert f"{out}: --out: expected a new or empty folder, or one without a run's " \
               f"outputs; it already holds {name}, which a run writes" in err
        assert "Traceback" not in err
        # nothing written beside it, and the user's file as it was
        assert sorted(p.name for p in out.iterdir()) == [name]
        assert (mine / "states.png" if name == "plots" else mine).read_bytes() == b"mine"
    # a folder of the user's other files still takes a run
    other = tmp_path / "notes"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert main(["run", "still_water", "--duration-s", "0.5", "--out", str(other)]) == 0
    assert {"metrics.json", "trace.csv", "scenario.toml", "notes.txt"} <= {
        p.name for p in other.iterdir()}
