"""An eleventh new user's round (this evening's features tried on links of their own): what
it found wrong.

Kekatos et al.'s budget (``scenarios/kekatos_budget.toml``) at 5 Gb/s instead of 10 Mb/s:
the check said two things. The bit rate's verdict: beyond the fastest rate the link can run
(1.592e+08 b/s, twice the PIN's 79.6 MHz RC bandwidth), the data link never up whatever its
SNR. The budget's verdict, first in every output (the summary, metrics.json, states.png's
line, Rerun): "raise transmitter.optical_power_w from 0.2 W to >= 2.9 W ... that closes it at
0 dB", a power computed at the impossible rate, which a user follows to a run still down
100 % ("over bandwidth"). And ``render --to-s`` past the run's end printed its note indented
under an unindented line."""

from __future__ import annotations

import uwoc_mj
from uwoc_mj.cli import main

FAST = {"name": "kekatos_5gbps", "duration_s": 1.0,
        "water": {"attenuation_per_m": 0.398},
        "transmitter": {"position_m": [5.5, 0.0, 2.0], "wavelength_nm": 532.0,
                        "average_power_w": 0.1, "optics_transmittance": 0.9,
                        "half_power_angle_deg": 15.0},
        "receiver": {"aperture_diameter_m": 0.011283792, "initial_pan_deg": 5.0,
                     "concentrator": {"index": 2.0263, "half_angle_deg": 30.0,
                                      "water_index": 1.333},
                     "filter": {"transmittance": 0.9},
                     "detector": {"kind": "pin", "responsivity_a_w": 0.343,
                                  "temperature_k": 290.0, "load_ohm": 100.0,
                                  "dark_current_a": 1.226e-9}},
        "channel": {"background_power_w": 0.00093, "bit_rate_bps": 5e9, "target_ber": 1e-6}}


def _budget(checked):
    return next(v for v in checked.verdicts if "the budget closes" in v.reason)


def test_a_budget_short_at_a_bit_rate_the_receiver_cannot_run_names_the_rate_first():
    checked = uwoc_mj.check(FAST, motion=False)
    assert any("beyond the fastest rate the link can run, 1.592e+08 b/s" in v.reason
               for v in checked.verdicts)
    change = _budget(checked).change
    assert change.startswith("first bring channel.bit_rate_bps within the 1.592e+08 b/s the "
                             "link can run"), change
    assert " W to >= " not in change  # no power computed at the impossible rate
    # the file gave average_power_w: that is the key named (fresh11)
    assert "then raise transmitter.average_power_w (or optical_power_w)" in change
    # the power that would close the budget at that rate, 2.9 W on-state (1.45 W average),
    # leaves the run down every step: over the bandwidth, whatever the SNR
    named = {**FAST, "transmitter": {**FAST["transmitter"], "average_power_w": 1.45}}
    metrics = uwoc_mj.simulate(named).metrics
    assert metrics["link_up_fraction"] == 0.0
    assert metrics["down_over_bandwidth_fraction"] == 1.0


def test_within_the_rate_the_budget_still_names_the_power_that_closes_it():
    """At 159 Mb/s (the cap) the budget is short too; there power does close it. The file
    gave average_power_w (0.1 W): the advice names that key, with the average that closes
    the budget (P 10^(S/10), S dB short, rounded up) and the on-state power beside it;
    applied, the margin is 0 to the rounding (the third digit's share of the power)."""
    import math
    import re

    at_cap = {**FAST, "channel": {**FAST["channel"], "bit_rate_bps": 1.59e8}}
    checked = uwoc_mj.check(at_cap, motion=False)
    assert not any("beyond the fastest rate" in v.reason for v in checked.verdicts)
    change = _budget(checked).change
    found = re.match(r"raise transmitter\.average_power_w from 0\.1 W to >= ([0-9.]+) W "
                     r"\(optical_power_w >= ([0-9.]+) W; that closes it", change)
    assert found, change
    needed_w, on_w = float(found[1]), float(found[2])
    by_hand_w = 0.1 * 10.0 ** (-checked.aligned.margin_db / 10.0)
    digit = 10.0 ** (math.floor(math.log10(by_hand_w)) - 2)  # rounded up to 3 digits
    assert by_hand_w <= needed_w < by_hand_w + digit and on_w == 2 * needed_w
    applied = uwoc_mj.check({**at_cap, "transmitter": {**FAST["transmitter"],
                                                        "average_power_w": needed_w}},
                            motion=False)
    assert 0.0 <= applied.aligned.margin_db < 10.0 * math.log10(1.0 + digit / by_hand_w)
    assert math.isclose(applied.aligned.margin_db - checked.aligned.margin_db,
                        10.0 * math.log10(needed_w / 0.1), abs_tol=1e-9)
    # the same file with the on-state power named: that key, as before
    on_state = {**at_cap, "transmitter": {**{k: v for k, v in FAST["transmitter"].items()
                                             if k != "average_power_w"},
                                          "optical_power_w": 0.2}}
    change = _budget(uwoc_mj.check(on_state, motion=False)).change
    assert change.startswith("raise transmitter.optical_power_w from 0.2 W to >= "), change
    assert "(average_power_w >= " in change


def test_render_prints_its_note_in_the_column_of_its_video_line(tmp_path, capsys):
    run_dir = tmp_path / "r"
    assert main(["run", "still_water", "--duration-s", "1", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    assert main(["render", str(run_dir), "--to-s", "3", "--size", "32x18", "--fps", "10",
                 "--out", str(tmp_path / "a.mp4")]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert [line.split()[0] for line in lines] == ["video", "note"]
    assert lines[0].index(str(tmp_path)) == lines[1].index("--to-s") == len("video") + 9



def _titles(monkeypatch) -> list[str]:
    """The scenario names the run's three figures are drawn under (their titles' heads)."""
    from uwoc_mj.outputs import plots

    titles: list[str] = []
    for name in ("states_figure", "phase_figure", "geometry_figure"):
        real = getattr(plots, name)

        def draw(trace, scenario, *args, _real=real, **kwargs):
            titles.append(scenario.name)
            return _real(trace, scenario, *args, **kwargs)

        monkeypatch.setattr(plots, name, draw)
    return titles


def test_the_plots_of_an_interrupted_run_say_where_it_stopped(tmp_path, monkeypatch, capsys):
    """Ctrl-C at 1234.8 s of a 5000 s run, then ``uwoc-mj plot DIR``: states.png, phase.png
    and geometry.png drew 0-1234.8 s under the title of the whole run, nothing saying it
    stopped (metrics.json's "complete": false and the command's line said so). Stopped here
    at tick 12 of a 3 s run (1.1 s, as tests/test_interrupted_run.py stops it)."""
    from test_interrupted_run import STOP_TICK, _interrupting_runs

    _interrupting_runs(monkeypatch, STOP_TICK)
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--duration-s", "3"]) == 130
    titles = _titles(monkeypatch)
    assert main(["plot", str(out)]) == 0
    assert titles == ["default (incomplete: its trace ends at 1.1 s of 3 s)"] * 3
    assert (out / "plots" / "states.png").stat().st_size > 0
    monkeypatch.undo()
    titles = _titles(monkeypatch)  # a complete run's titles: its name alone
    assert main(["run", "--out", str(tmp_path / "done"), "--duration-s", "1", "--plots"]) == 0
    assert titles == ["default"] * 3
    capsys.readouterr()


def test_the_summary_says_why_a_bit_rate_over_bandwidth_never_meets_a_ber_it_would(tmp_path):
    """The duplex pair at 10 Gb/s (its photodiodes carry 1.59 Mb/s) said "OOK BER 0 (meets
    0.001 0.0% of the time)": a BER that meets the target, said never to meet it, with no
    reason on that line. Here Kekatos's link at 5 Gb/s (BER 0.37 at its SNR) and 10 Mb/s."""
    from uwoc_mj.runner import summary

    over = uwoc_mj.simulate(FAST).metrics
    assert over["down_over_bandwidth_fraction"] == 1.0 and over["ber_met_fraction"] == 0.0
    line = next(x for x in summary(over, tmp_path).splitlines() if "link budget" in x)
    assert "(meets 1e-06 0.0% of the time, never over bandwidth: 100.0% of the run)" in line
    within = uwoc_mj.simulate({**FAST, "channel": {**FAST["channel"], "bit_rate_bps": 1e7}})
    line = next(x for x in summary(within.metrics, tmp_path).splitlines() if "link budget" in x)
    assert "of the time)" in line and "over bandwidth" not in line
