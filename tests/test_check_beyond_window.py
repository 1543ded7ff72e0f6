"""The head of a run judges its first ``MOTION_SIMULATION_S`` of motion; where the run goes
on, the motion its hulls made beyond that window is read from the run's own trace
(``outputs/metrics.py``'s ``motion_beyond_window``, metrics.json's ``check.beyond``) and the
summary warns where it differs from the window's (check24: a link whose first 20 s pass and
a later stretch would not ran with no word)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from uwoc_mj.cli import main
from uwoc_mj.design.check import MOTION_SIMULATION_S, _rate_p95, check
from uwoc_mj.outputs import verdicts
from uwoc_mj.outputs.metrics import _los_rate_deg_s
from uwoc_mj.resources import find_scenario
from uwoc_mj.runner import Run
from uwoc_mj.scenario import STILL_GIMBAL, from_dict, load

#: A transmitter receding from 2.5 m along a path at 0.1 m/s for 60 s (the default LED into
#: the bare photodiode, at night): within its budget's range over the first 20 s, 4.3-8.3 m
#: after them.
RECEDE = ('name = "recede"\nduration_s = 60.0\n[transmitter]\nposition_m = [2.5, 0.0, 2.0]\n'
          '[transmitter.drift]\nkind = "path"\nwaypoints_m = [[25.0, 0.0, 2.0]]\n'
          'speed_m_s = 0.1\nloop = false\n[channel]\nsunlight = 0.0\n')
BUDGET = "the motion carries the link where its budget does not close"


@pytest.fixture(scope="module")
def receded(tmp_path_factory):
    root = tmp_path_factory.mktemp("recede")
    path = root / "recede.toml"
    path.write_text(RECEDE)
    return path, root / "run"


def test_a_link_the_head_window_passes_and_the_rest_would_not_is_warned_after_the_run(
        receded, capsys):
    path, out = receded
    assert main(["run", str(path), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    rec = json.loads((out / "metrics.json").read_text())["check"]
    # The premise: the head's 20 s say nothing of the budget, the whole motion does.
    assert rec["motion_s"] == MOTION_SIMULATION_S
    assert not any(BUDGET in v["reason"] for v in rec["verdicts"])
    assert any(BUDGET in line for line in check(load(path)).verdict_lines())
    beyond = rec["beyond"]
    assert beyond["differs"] and beyond["farther"] and not beyond["faster"]
    with (out / "trace.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    t = np.array([float(r["t_s"]) for r in rows])
    d = np.array([float(r["d_m"]) for r in rows])
    inside = t <= MOTION_SIMULATION_S + 1e-9
    assert beyond["distance_window_m"] == pytest.approx([d[inside].min(), d[inside].max()])
    assert beyond["distance_beyond_m"][1] == pytest.approx(d.max())
    assert beyond["run_s"] == pytest.approx(60.0)
    (line,) = [x for x in said.splitlines() if "judged its first 20 s of motion only" in x]
    assert line.strip().startswith("WARNING")
    assert "`uwoc-mj check --motion-s 60` judges the whole run" in line
    assert f"{d.max():.2f} m" in line


def test_a_motion_like_its_window_is_not_warned():
    s = load(find_scenario("tracking_sway")).with_({"duration_s": 40.0})
    run = Run(s)
    run.check = {"feasible": True, "verdicts": [], "motion_s": MOTION_SIMULATION_S}
    run.simulate()
    values = run.metrics()
    beyond = values["check"]["beyond"]
    assert beyond is not None and not beyond["differs"], beyond
    assert verdicts.beyond_line(values["check"]) is None
    # a run its window covers keeps the record as it was
    short = Run(s.with_({"duration_s": 10.0}))
    short.check = {"feasible": True, "verdicts": [], "motion_s": 10.0}
    short.simulate()
    assert "beyond" not in short.metrics()["check"]


@pytest.mark.parametrize("name", ["tracking_sway", "bluerov2_waves", "two_axis"])
def test_the_bearing_rate_read_from_the_hulls_is_the_checks_motion_rate(name):
    """Independent of the check's code: the line from the receiver's gimbal to the
    transmitter's hull, turned into the receiver's frame, against the check's 95th percentile
    of the still gimbal's phi and tilt (measured 0.94-0.95 of it on these: the hull's centre,
    not its LED, and the arc, not pan and tilt apart)."""
    s = load(find_scenario(name)).with_({"duration_s": 20.0})
    trace = Run(s.with_(STILL_GIMBAL)).simulate()
    period = s.controller.period_s
    theirs = _rate_p95(trace, "phi_rad", "tilt_rad", period)
    ours = _los_rate_deg_s(trace, slice(0, trace.rows), period)
    assert ours == pytest.approx(theirs, rel=0.1)


def test_the_record_of_a_dict_scenario_passes_through_unchanged_without_a_check():
    run = Run(from_dict({"name": "x", "duration_s": 1.0}))
    run.simulate()
    assert "check" not in run.metrics()
