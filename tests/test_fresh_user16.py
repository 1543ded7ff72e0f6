"""fresh16 (25 Dec 2026): an AUV survey and docking engineer's first day, from README.md and
docs/ alone (/work/notes/fresh16/: 14 scenario files and 21 of misuse). Each test fails
before its fix:

- a run whose receiver never saw the transmitter (a sweep's turbid-harbour points at 8 and
  15 m) had ``settling_time_s`` 0.0 in metrics.json, though its printed summary said "never
  settled: the transmitter was never in view", and the sweep's summary.md counted it among
  its "settled runs" (1/1);
- a BlueROV2 written to hover (``transmitter.drift.kind = "none"``: its thrusters off,
  docs/vehicles.md) in a 0.15 m/s current was carried 5.3 m sideways and 2.0 m up in 37 s;
  the check said only that the fixed beam turned and to steer or widen it: it now names the
  motion and the drift that holds station;
- the run's summary printed the mean BER over the run (a step without light counts 0.5) as
  "OOK BER" beside the median SNR ("median SNR 81.8 dB, OOK BER 0.0025"): it says "mean";
- states.png's V_d label on the physical chain ran over its neighbours' labels;
- a run interrupted with --plots --rerun did not say that those were not made;
- a laser dock's margin panel showed 60-80 dB where the link was down, saturated: the data
  amplifier's saturation level is drawn beside the margin.
"""

import csv

import pytest

import uwoc_mj
from uwoc_mj import runner

NEVER_SEEN = {"duration_s": 2.0, "water": {"preset": "turbid_harbor"},
              "link": {"length_m": 8.0}, "channel": {"noise_model": "photodetector",
                                                      "sunlight": 0.0},
              "transmitter": {"optical_power_w": 0.5}}


def test_a_run_that_never_saw_the_transmitter_has_not_settled(tmp_path):
    r = uwoc_mj.simulate(NEVER_SEEN)
    assert r.metrics["in_view_fraction"] == 0.0
    assert abs(r.metrics["rmse_phi_deg"]) < 3.0  # the gimbal on the bearing, never moved
    assert r.metrics["settling_time_s"] is None
    # a run that saw it keeps its number
    seen = uwoc_mj.simulate(NEVER_SEEN | {"link": {"length_m": 3.0},
                                          "water": {"preset": "clear_ocean"}})
    assert seen.metrics["in_view_fraction"] > 0.9
    assert seen.metrics["settling_time_s"] == 0.0


def test_a_sweeps_summary_counts_the_unseen_point_as_not_settled(tmp_path):
    from uwoc_mj.cli import main

    path = tmp_path / "s.toml"
    path.write_text('name = "unseen"\nduration_s = 1.0\n[water]\npreset = "turbid_harbor"\n'
                    '[transmitter]\noptical_power_w = 0.5\n'
                    '[channel]\nnoise_model = "photodetector"\nsunlight = 0.0\n')
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--grid", "link.length_m=[3.0, 8.0]", "--seeds", "0",
                 "--controllers", "lqr", "--no-check", "--out", str(out)]) == 0
    rows = {r["link.length_m"]: r for r in csv.DictReader(open(out / "summary.csv"))}
    assert float(rows["8"]["in_view_fraction"]) == 0.0
    assert rows["8"]["settling_time_s"] == ""
    table = (out / "summary.md").read_text()
    [line] = [x for x in table.splitlines() if x.startswith("| 8 |")]
    assert line.endswith("| 0/1 |")


def _adrift(verdicts):
    return [v for v in verdicts if "adrift" in v]


def test_a_bluerov2_left_adrift_is_named_with_the_drift_that_holds_station():
    hover = {"duration_s": 10.0, "water": {"preset": "clear_ocean",
                                           "current_m_s": [0.0, 0.15, 0.0]},
             "transmitter": {"position_m": [10.0, 0.0, 2.0], "vehicle": "bluerov2_heavy"}}
    [line] = _adrift(uwoc_mj.check(hover).verdict_lines())
    assert line.startswith('WARNING: transmitter.drift.kind = "none" leaves transmitter.vehicle'
                           ' = "bluerov2_heavy" adrift, its thrusters off (docs/vehicles.md): '
                           "the motion carried it ")
    assert 'write [transmitter.drift] kind = "sway" with amplitude_m = [0.0, 0.0, 0.0]' in line
    # carried with the current (0.15 m/s) and its 2.3 N of buoyancy (about 5 cm/s up):
    # by hand over the 10 s about 1.5 m sideways and 0.5 m up, less while it gathers speed
    carried = float(line.split("carried it ")[1].split(" m")[0])
    rise = float(line.split("m from its start (")[1].split(" m in z")[0])
    assert 0.5 < carried < 1.6 and 0.1 < rise < 0.6
    # held on station as the warning says: not adrift; nor the default hull (free by design)
    held = hover | {"transmitter": hover["transmitter"] | {
        "drift": {"kind": "sway", "amplitude_m": [0.0, 0.0, 0.0]}}}
    assert not _adrift(uwoc_mj.check(held).verdict_lines())
    free = hover | {"transmitter": {"position_m": [10.0, 0.0, 2.0]}}
    assert not _adrift(uwoc_mj.check(free).verdict_lines())
    for name in ("bluerov2_sway", "bluerov2_waves", "drift_none", "drift_current"):
        assert not _adrift(uwoc_mj.check(name).verdict_lines())


def test_the_summary_says_the_ber_it_prints_is_the_runs_mean():
    r = uwoc_mj.simulate("default", duration_s=1.0)
    text = runner.summary(r.metrics, __import__("pathlib").Path("x"))
    assert f"mean OOK BER {r.metrics['ber']:.2g} (meets" in text


def test_the_states_figures_axis_labels_do_not_run_into_each_other():
    """fresh16's s01 (a docking approach on the physical chain): the V_d panel's label, "V_d (V
    at the reference 1e+08 V/A)" on one line, ran over the x1 and pointing-loss panels'."""
    import itertools

    import matplotlib.pyplot as plt

    from uwoc_mj.outputs.plots import states_axes

    for name in ("quadrant", "laser_narrow_fov", "default"):
        r = uwoc_mj.simulate(name, duration_s=0.5)
        fig = states_axes({key: r.trace[key] for key in r.trace}, r.scenario)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        boxes = [(ax.get_ylabel(), ax.yaxis.label.get_window_extent(renderer))
                 for ax in fig.axes if ax.get_ylabel()]
        assert len(boxes) >= 8
        assert [(a, b) for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2)
                if box_a.overlaps(box_b)] == []
        plt.close(fig)


def test_an_interrupted_run_names_the_outputs_it_did_not_make(tmp_path, monkeypatch, capsys):
    """fresh16: Ctrl-C half way through a run with --plots --rerun kept the rows and said so,
    but not that the plots and recording asked for were not made."""
    from test_interrupted_run import STOP_TICK, _interrupting_runs

    from uwoc_mj.cli import main

    _interrupting_runs(monkeypatch, STOP_TICK)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "3", "--plots", "--rerun"]) == 130
    err = capsys.readouterr().err
    assert err.rstrip().endswith(f"{STOP_TICK} control steps done (\"complete\": false in "
                                 "metrics.json); not made: recording, plots (`uwoc-mj plot "
                                 "DIR` draws the plots from the rows kept)")
    assert not (out / "plots").exists() and not (out / "recording.rrd").exists()
    # without outputs asked for, the message is as before
    monkeypatch.undo()
    _interrupting_runs(monkeypatch, STOP_TICK)
    assert main(["run", "--out", str(tmp_path / "bare"), "--duration-s", "3"]) == 130
    assert capsys.readouterr().err.rstrip().endswith("(\"complete\": false in metrics.json)")


def test_the_distance_panel_draws_where_the_data_amplifier_saturates():
    """fresh16's s14 (a laser dock into an APD, down "saturated" 37 % of the run): the margin
    panel showed 60-80 dB, its highest where the link was down, and no word of the rail. By
    hand the S12023-10 at M = 100 (0.337 A/W at 520 nm, docs/photodetector.md) into 10 kOhm
    reaches the 13.5 V swing at 13.5 / (100 x 0.337 x 1e4) = 4.006e-5 W."""
    import math

    import matplotlib.pyplot as plt

    from uwoc_mj.outputs.plots import states_axes
    from uwoc_mj.sim.hardware import build_link

    dock = {"duration_s": 3.0, "water": {"preset": "clear_ocean"}, "channel": {
        "model": "physical", "sunlight": 0.0},
        "transmitter": {"position_m": [6.0, 0.0, 2.0], "beam": "gaussian", "divergence_deg": 2.0,
                        "drift": {"kind": "path", "waypoints_m": [[2.0, 0.0, 2.0]],
                                  "speed_m_s": 1.0, "loop": False}},
        "receiver": {"optics": "lens", "detector_diameter_m": 0.001, "detector": {"kind": "apd"}},
        "estimator": {"kind": "still"}, "controller": {"kind": "none"}}  # on the axis it moves on
    r = uwoc_mj.simulate(dock)
    assert r.metrics["down_saturated_fraction"] > 0.5
    link = build_link(r.scenario)
    assert link.saturation_power_w == pytest.approx(4.006e-5, rel=2e-3)
    trace = {key: r.trace[key] for key in r.trace}
    fig = states_axes(trace, r.scenario, None, link.sensitivity_w(), None,
                      link.saturation_power_w)
    lines = [line for ax in fig.axes for line in ax.get_lines()
             if line.get_label().startswith("data amplifier saturates above")]
    assert len(lines) == 1
    assert lines[0].get_ydata()[0] == pytest.approx(
        10 * math.log10(link.saturation_power_w / link.sensitivity_w()), rel=1e-12)
    plt.close(fig)
    # a link far from its rail (the default LED) draws none
    r = uwoc_mj.simulate("drift_path", duration_s=3.0)
    link = build_link(r.scenario)
    fig = states_axes({key: r.trace[key] for key in r.trace}, r.scenario, None,
                      link.sensitivity_w(), None, link.saturation_power_w)
    assert not [line for ax in fig.axes for line in ax.get_lines()
                if line.get_label().startswith("data amplifier")]
    plt.close(fig)
