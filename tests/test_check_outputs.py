"""The link-design check's verdicts travel with the run (issue 29: the new user's narrow laser
link failed "with nothing saying why"): metrics.json's ``"check"``, the end-of-run summary,
states.png, the Rerun recording's ``events/check`` and a sweep's summary.csv and summary.md
all carry what the check said before the run, each verdict with its reason and the keys to
change; a feasible run says so; the check leaves the run's trace as it was."""

from __future__ import annotations

import csv
import json

import pytest
from test_check import NEW_USER

from uwoc_mj import runner
from uwoc_mj.cli import main
from uwoc_mj.design import check as design
from uwoc_mj.outputs import verdicts
from uwoc_mj.outputs.plots import run_check, states_axes
from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.scenario import load

#: What the check at the head of the new user's run says (tests/test_check.py has the reasons).
NEW_USER_KEYS = ('channel.model = "physical"', "transmitter.gimbal.backlash_deg <= 0.125",
                 "receiver.gimbal.backlash_deg <= 0.125", "receiver.spot_diameter_m >=")


@pytest.fixture(scope="module")
def new_user_run(tmp_path_factory):
    """The new user's link run 2.5 s (the check simulating all of it) with --rerun and
    --plots: (its folder, what the command printed)."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("new_user")
    path = folder / "new_user.toml"
    path.write_text(NEW_USER)
    out = folder / "run"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["run", str(path), "--duration-s", "2.5", "--out", str(out), "--rerun",
                     "--plots"]) == 0
    return out, printed.getvalue()


def test_metrics_json_keeps_each_verdict_with_its_reason_and_the_keys(new_user_run):
    out, printed = new_user_run
    rec = json.loads((out / "metrics.json").read_text())["check"]
    assert rec["feasible"] is False and rec["motion_s"] == pytest.approx(2.5)
    assert all(set(v) == {"level", "reason", "change"} for v in rec["verdicts"])
    assert [v["level"] for v in rec["verdicts"]].count("infeasible") == 4
    changes = " ".join(v["change"] for v in rec["verdicts"])
    for key in NEW_USER_KEYS:
        assert key in changes
    # The same verdicts the run printed at its head, in the same order.
    head = [line[len("check: "):] for line in printed.splitlines()
            if line.startswith("check: ")]
    assert head == verdicts.lines(rec)


def test_the_summary_prints_the_verdicts_again_when_the_run_fell_short(new_user_run):
    out, printed = new_user_run
    rec = json.loads((out / "metrics.json").read_text())["check"]
    tail = printed.split("new_user_laser: estimator circular_scan", 1)[1]
    assert ("CHECK         the run fell short (in view 0.0%, data link up 0.0%, both ways up "
            "0.0%) where the check had said before it ran: INFEASIBLE (4 verdicts), 1 "
            "warning") in tail
    for line in verdicts.lines(rec):
        assert f"    {line}" in tail.splitlines()


def test_the_recording_logs_the_verdicts_as_text(new_user_run):
    rerun = pytest.importorskip("rerun")
    out, _ = new_user_run
    rec = json.loads((out / "metrics.json").read_text())["check"]
    texts, levels, times = [], [], []
    for chunk in rerun.chunk.RrdReader(out / "recording.rrd").store().stream().to_chunks():
        if chunk.entity_path != "/events/check":
            continue
        batch = chunk.to_record_batch()
        texts += [row[0] for row in batch.column("TextLog:text").to_pylist()]
        levels += [row[0] for row in batch.column("TextLog:level").to_pylist()]
        times += batch.column("sim_time").cast("int64").to_pylist()
    assert texts == ["check before the run: INFEASIBLE (4 verdicts), 1 warning",
                     *verdicts.lines(rec)]
    assert levels == ["ERROR"] * 5 + ["WARN"] and times == [0] * 6


def _lines(fig) -> list[str]:
    """The figure's text other than its title."""
    return [t.get_text() for t in fig.texts if t is not fig._suptitle]


def test_states_png_carries_the_check_line(new_user_run):
    out, _ = new_user_run
    rec = run_check(out)
    assert rec == json.loads((out / "metrics.json").read_text())["check"]
    assert (out / "plots" / "states.png").stat().st_size > 0
    scenario, trace = load(out / "scenario.toml"), read_trace_csv(out / "trace.csv")
    drawn = _lines(states_axes(trace, scenario, check=rec))
    assert len(drawn) == 1
    first, second = drawn[0].split("\n")
    assert first.startswith("check before the run: INFEASIBLE (4 verdicts), 1 warning")
    assert second.startswith("INFEASIBLE: the pointing sample aligned at 9.55 m")
    assert len(second) <= verdicts.PLOT_REASON_CHARS
    assert not _lines(states_axes(trace, scenario))  # unchecked: no line


@pytest.mark.parametrize(("rec", "expected"), [
    (verdicts.record(True, [], 1.0), verdicts.FEASIBLE),
    (verdicts.record(True, [{"level": "warning", "reason": "r", "change": "c"}], 1.0),
     verdicts.WARNING),
    (verdicts.skipped("TypeError: x"), verdicts.WARNING),
    (verdicts.record(False, [{"level": "infeasible", "reason": "r", "change": "c"}], 1.0),
     verdicts.INFEASIBLE),
])
def test_the_plots_colour_and_the_recordings_level_are_the_one_severity(rec, expected,
                                                                        new_user_run):
    """states.png's line's colour and events/check's headline level are both read off
    verdicts.severity: red and ERROR when the link cannot work, orange and WARN with a
    warning or a skipped check, green and INFO else."""
    from uwoc_mj.outputs.recording import check_entries

    assert verdicts.severity(rec) == expected
    colour, level = {verdicts.INFEASIBLE: ("tab:red", "ERROR"),
                     verdicts.WARNING: ("tab:orange", "WARN"),
                     verdicts.FEASIBLE: ("tab:green", "INFO")}[expected]
    assert check_entries(rec)[0][1] == level
    out, _ = new_user_run
    fig = states_axes(read_trace_csv(out / "trace.csv"), load(out / "scenario.toml"), check=rec)
    (drawn,) = [t for t in fig.texts if t is not fig._suptitle]
    assert drawn.get_color() == colour


def test_plot_reads_metrics_json_once(new_user_run, monkeypatch):
    """``uwoc-mj plot DIR`` takes the check's line and the titles' note from one read of
    metrics.json (it read the file for each)."""
    from pathlib import Path

    from uwoc_mj.outputs import plots

    out, _ = new_user_run
    reads = []
    real = Path.read_text
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: (
        reads.append(self.name), real(self, *a, **k))[1])
    drawn, draw = [], plots.states_figure
    monkeypatch.setattr(plots, "states_figure", lambda *args, **kwargs: (
        drawn.append(args[-1]), draw(*args, **kwargs)))  # the check: the last positional
    plots.plot_run(out)
    assert reads.count("metrics.json") == 1
    rec = json.loads(real(out / "metrics.json"))["check"]
    assert len(drawn) == 2 and all(check == rec for check in drawn)  # states and uplink


def test_a_feasible_run_says_so_everywhere(tmp_path, capsys):
    out = tmp_path / "k"
    assert main(["run", "default", "--duration-s", "0.5", "--out", str(out),
                 "--plots"]) == 0
    printed = capsys.readouterr().out
    rec = json.loads((out / "metrics.json").read_text())["check"]
    # 5 control periods, under MOTION_MIN_PERIODS: no motion simulated.
    assert rec == {"feasible": True, "verdicts": [], "motion_s": None}
    assert not [line for line in printed.splitlines() if line.startswith("check: ")]
    assert "  check         feasible: no verdict against the link before the run" in printed
    fig = states_axes(read_trace_csv(out / "trace.csv"), load(out / "scenario.toml"), check=rec)
    assert _lines(fig) == ["check before the run: feasible"]


def test_the_check_leaves_the_runs_trace_as_it_was(tmp_path):
    """The check runs on the run's own compiled world: the run after it is the run without
    it, bit for bit (the metrics gain "check" alone)."""
    from uwoc_mj.sim.world import World

    path = tmp_path / "n.toml"
    path.write_text(NEW_USER)
    s = load(path).with_({"duration_s": 2.5})
    world = World(s)
    record = design.run_record(s, world)
    checked, _ = runner.run_scenario(s, tmp_path / "checked", world=world, check=record)
    plain, _ = runner.run_scenario(s, tmp_path / "plain")
    assert ((tmp_path / "checked" / "trace.csv").read_bytes()
            == (tmp_path / "plain" / "trace.csv").read_bytes())
    assert set(checked) - set(plain) == {"check"}
    assert all(checked[k] == plain[k] for k in plain if k != "wall_time_s"
               and k != "realtime_factor")


def test_a_check_that_fails_is_recorded_as_skipped_and_the_run_goes_on(tmp_path, capsys,
                                                                     monkeypatch):
    def broken(*args, **kwargs):
        raise TypeError("a user's kind without a response")

    monkeypatch.setattr(design, "check", broken)
    out = tmp_path / "s"
    assert main(["run", "kekatos_budget", "--duration-s", "0.3", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    rec = json.loads((out / "metrics.json").read_text())["check"]
    assert rec["feasible"] is None and rec["verdicts"] == []
    assert rec["skipped"] == "TypeError: a user's kind without a response"
    assert "check: skipped (TypeError: a user's kind without a response)" in printed
    assert "  check         skipped (TypeError: a user's kind without a response)" in printed


def test_a_sweep_keeps_each_runs_verdicts_in_its_summary(tmp_path, capsys):
    path = tmp_path / "n.toml"
    path.write_text(NEW_USER)
    out = tmp_path / "sweep"
    flags = ["sweep", str(path), "--grid", "receiver.gimbal.backlash_deg=[0.0,0.25]",
             "--seeds", "0", "--controllers", "lqr", "--duration-s", "0.5", "--jobs", "2",
             "--out", str(out)]
    assert main(flags) == 0
    with (out / "summary.csv").open(newline="") as handle:
        rows = {r["receiver.gimbal.backlash_deg"]: r for r in csv.DictReader(handle)}
    for value, row in rows.items():
        rec = json.loads((out / f"receiver.gimbal.backlash_deg={value}" / "lqr-seed0"
                          / "metrics.json").read_text())["check"]
        assert row["check"] == verdicts.headline(rec)
        assert row["check_verdicts"] == " | ".join(verdicts.lines(rec))
        assert rec["feasible"] is False  # the paper chain's beacon stays unseen either way
        assert row["check_feasible"] == "false"
    assert "receiver.gimbal.backlash_deg <= 0.125" in rows["0.25"]["check_verdicts"]
    assert "receiver.gimbal.backlash_deg <= 0.125" not in rows["0"]["check_verdicts"]
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(out / "summary.parquet").to_pydict()
    assert sorted(zip(table["check"], table["check_verdicts"], strict=True)) == sorted(
        (r["check"], r["check_verdicts"]) for r in rows.values())
    assert table["check_feasible"] == [False, False]
    md = (out / "summary.md").read_text()
    assert "The link-design check at each run's head" in md
    for value, row in rows.items():
        assert f"- receiver.gimbal.backlash_deg={value}/lqr-seed0: {row['check']}" in md
    # The receiver's backlash verdict in the 0.25 deg run's list alone (the transmitter's
    # gimbal keeps its 0.25 deg in both).
    assert md.count("(receiver's gimbal aims it)") == 1
    assert md.count("(transmitter's gimbal aims it)") == 2
    capsys.readouterr()
    # Resumed, the finished runs are kept: the stored check is not in the trace.
    assert main([*flags, "--resume"]) == 0
    assert "resuming: 2 of 2 runs finished already, 0 to run" in capsys.readouterr().err


@pytest.mark.parametrize(("values", "expected"), [
    ({"in_view_fraction": 0.95, "link_up_fraction": 0.97},
     "  check         feasible: no verdict against the link before the run"),
    ({"in_view_fraction": 0.5, "link_up_fraction": 0.97},
     "  check         feasible before the run: it found no reason for the shortfall (in view "
     "50.0%)"),
])
def test_a_feasible_check_says_what_it_said_whether_the_run_held_or_not(values, expected):
    values = values | {"check": verdicts.record(True, [], 20.0)}
    assert verdicts.summary_lines(values) == [expected]
    assert verdicts.summary_lines({"in_view_fraction": 0.5}) == []  # not checked: nothing


def test_a_run_that_held_despite_a_warning_names_it_in_one_line():
    warned = verdicts.record(True, [{"level": "warning", "reason": "r", "change": "set k"}],
                             20.0)
    values = {"in_view_fraction": 1.0, "link_up_fraction": 1.0, "both_up_fraction": 0.95,
              "check": warned}
    assert verdicts.summary_lines(values) == [
        "  check         feasible, 1 warning before the run (printed at its head; "
        "metrics.json \"check\")"]


def test_a_sweep_without_the_check_runs_the_same_runs(tmp_path):
    flags = ["sweep", "kekatos_budget", "--seeds", "0", "--controllers", "lqr",
             "--duration-s", "2.5", "--jobs", "1"]
    assert main([*flags, "--out", str(tmp_path / "checked")]) == 0
    assert main([*flags, "--no-check", "--out", str(tmp_path / "plain")]) == 0
    run = "lqr-seed0"
    checked = json.loads((tmp_path / "checked" / run / "metrics.json").read_text())
    plain = json.loads((tmp_path / "plain" / run / "metrics.json").read_text())
    assert checked["check"]["feasible"] is True and "check" not in plain
    assert checked["check"]["motion_s"] == pytest.approx(2.5)
    assert ((tmp_path / "checked" / run / "trace.csv").read_bytes()
            == (tmp_path / "plain" / run / "trace.csv").read_bytes())
    for name, cell in (("checked", "feasible, 1 warning"), ("plain", "not checked")):
        with (tmp_path / name / "summary.csv").open(newline="") as handle:
            (row,) = csv.DictReader(handle)
        # The published budget closes with the amplifier taken as noise-free: one warning.
        assert row["check"] == cell and (row["check_verdicts"] == "" if name == "plain" else
                                         "noise-free" in row["check_verdicts"])
        assert row["check_feasible"] == ("true" if name == "checked" else "")
    assert "The link-design check" not in (tmp_path / "plain" / "summary.md").read_text()
