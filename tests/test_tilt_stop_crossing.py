"""A transmitter path that carries the line of sight past the receiver's tilt stop after a
start within it (fresh19's edge/e18, a survey pass overhead: RMS phi 131.6 deg and nothing
said): warned before the run, naming the key, the time and the stop; the run's metrics and
summary say how long the line of sight was beyond the stop."""

from __future__ import annotations

import csv
import json
import math

import numpy as np

from uwoc_mj.cli import main
from uwoc_mj.scenario import TILT_STOPS_DEG, from_dict, tilt_stop_crossing

#: A pass 0.5 m aside of the receiver's vertical, 10 m above it (the receiver at the default
#: z = 2 m), at 0.4 m/s along x.
PASS = {"name": "survey_pass", "duration_s": 10.0, "water": {"surface_z_m": 30.0},
        "transmitter": {"position_m": [-3.0, 0.5, 12.0],
                        "drift": {"kind": "path", "waypoints_m": [[10.0, 0.5, 12.0]],
                                  "speed_m_s": 0.4, "loop": False}},
        "receiver": {"axes": ["pan", "tilt"]}, "channel": {"sunlight": 0.0}}


def _half_chord_m(aside=0.5, height=10.0) -> float:
    """|x| within which the elevation atan(height / hypot(x, aside)) is past the stop."""
    reach = height / math.tan(math.radians(TILT_STOPS_DEG[1]))  # horizontal distance
    return math.sqrt(reach ** 2 - aside ** 2)


def _crossing_by_hand(x0=-3.0, speed=0.4) -> float:
    """The first time the pass's line of sight is past the stop."""
    return (-_half_chord_m() - x0) / speed


def _with(transmitter: dict) -> dict:
    return {**PASS, "transmitter": {**PASS["transmitter"], **transmitter}}


def _pass_toml(tmp_path):
    t = PASS["transmitter"]
    path = tmp_path / "pass.toml"
    path.write_text(
        'name = "survey_pass"\nduration_s = 10.0\n[water]\nsurface_z_m = 30.0\n'
        f'[transmitter]\nposition_m = {t["position_m"]}\n[transmitter.drift]\nkind = "path"\n'
        'waypoints_m = [[10.0, 0.5, 12.0]]\nspeed_m_s = 0.4\nloop = false\n'
        '[receiver]\naxes = ["pan", "tilt"]\n[channel]\nsunlight = 0.0\n')
    return path


def test_a_pass_overhead_is_warned_with_the_key_the_time_and_the_stop():
    why = tilt_stop_crossing(from_dict(PASS))
    t_hand = _crossing_by_hand()  # 6.24 s
    first = math.ceil(t_hand / 0.1 - 1e-9) * 0.1  # the first 0.1 s sample past it
    assert why is not None
    assert why.startswith("transmitter.drift.waypoints_m: ")
    assert f"at t = {first:.1f} s" in why
    assert "stops at -85.9 to 85.9 deg" in why


def test_a_pass_further_aside_or_a_drift_without_a_path_is_not_warned():
    assert tilt_stop_crossing(from_dict(_with({"position_m": [-3.0, 2.0, 12.0],
                                               "drift": {**PASS["transmitter"]["drift"],
                                                         "waypoints_m": [[10.0, 2.0, 12.0]]}
                                               }))) is None  # 78.7 deg at most
    assert tilt_stop_crossing(from_dict(_with({"drift": {"kind": "none"}}))) is None
    short = {**PASS, "duration_s": 5.0}  # the run ends before the pass gets there
    assert tilt_stop_crossing(from_dict(short)) is None


def test_the_run_warns_before_it_runs_and_its_metrics_say_the_time_beyond_the_stop(
        tmp_path, capsys):
    path = _pass_toml(tmp_path)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out)]) == 0
    said = capsys.readouterr()
    assert f"warning: {path} (with command-line flags): transmitter.drift.waypoints_m:" in said.err
    values = json.loads((out / "metrics.json").read_text())
    with (out / "trace.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    column = {k: np.array([float(r[k]) for r in rows]) for k in
              ("t_s", "rx_x_m", "rx_y_m", "rx_z_m", "tx_x_m", "tx_y_m", "tx_z_m")}
    elevation = np.degrees(np.arctan2(column["tx_z_m"] - column["rx_z_m"], np.hypot(
        column["tx_x_m"] - column["rx_x_m"], column["tx_y_m"] - column["rx_y_m"])))
    beyond = np.abs(elevation) > TILT_STOPS_DEG[1]
    assert beyond.any() and not beyond.all()
    assert values["beyond_tilt_stop_fraction"] == beyond.mean()
    assert values["beyond_tilt_stop_from_s"] == column["t_s"][np.flatnonzero(beyond)[0]]
    # the straight line's time beyond the stop, 2 x 0.504 m at 0.4 m/s (the hull lags its
    # reference a little): within two control periods of the hand count
    hand_s = 2 * _half_chord_m() / 0.4  # 2.52 s
    assert abs(beyond.sum() * 0.1 - hand_s) <= 0.2 + 1e-9
    assert "beyond the receiver's tilt stop (85.9 deg of elevation) from t = " in said.out


def test_a_run_that_stays_within_the_stops_says_zero_and_no_time(tmp_path):
    from uwoc_mj.runner import Run

    run = Run(from_dict({**PASS, "duration_s": 2.0}))
    run.simulate()
    values = run.metrics()
    assert values["beyond_tilt_stop_fraction"] == 0.0
    assert values["beyond_tilt_stop_from_s"] is None


def test_a_sweep_warns_of_the_points_whose_path_crosses_the_stop_before_it_runs(
        tmp_path, capsys):
    """check24: `run` alone warned. A sweep over the pass's speed: at 0.4 m/s it crosses the
    stop at 6.3 s, at 0.1 m/s the 10 s run ends first (x = -2 m): the one point is named."""
    path = _pass_toml(tmp_path)
    assert main(["sweep", str(path), "--grid", "transmitter.drift.speed_m_s=[0.1,0.4]",
                 "--seeds", "0", "--controllers", "none", "--jobs", "1", "--no-check",
                 "--out", str(tmp_path / "sweep")]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "tilt joint's stops" in line]
    assert len(lines) == 1, err
    assert lines[0].startswith("warning: ") and "transmitter.drift.speed_m_s=0.4" in lines[0]
    assert not any("more of the" in line for line in err.splitlines())
    assert err.index(lines[0]) < err.index("[sweep] 1/2")  # before the runs
    assert "transmitter.drift.waypoints_m: the path carries the line of sight" in lines[0]


def test_an_envelope_warns_through_its_sweep_and_counts_the_points(tmp_path, capsys):
    path = _pass_toml(tmp_path)
    assert main(["envelope", str(path), "--x", "transmitter.drift.speed_m_s=0.1:0.4",
                 "--y", "channel.sunlight=0:0.2", "--points", "2", "--refine", "0",
                 "--seeds", "0", "--controllers", "none", "--jobs", "1", "--no-check",
                 "--out", str(tmp_path / "env")]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("warning: ")
             and ("tilt joint's stops" in line or "crosses the tilt stops" in line)]
    # two of the four corners at 0.4 m/s: the first in full, the other counted
    assert len(lines) == 2, err
    assert "transmitter.drift.speed_m_s=0.4" in lines[0] and "(envelope level 0)" in lines[0]
    assert "at 1 more of the 4 points too: transmitter.drift.speed_m_s=0.4" in lines[1]


def test_the_python_api_warns_with_a_tilt_stop_warning(recwarn):
    import warnings

    import uwoc_mj
    from uwoc_mj.scenario import TiltStopWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        uwoc_mj.simulate(from_dict({**PASS, "duration_s": 7.0}))
        uwoc_mj.simulate(from_dict({**PASS, "duration_s": 5.0}))  # ends before the pass
    said = [w for w in caught if issubclass(w.category, TiltStopWarning)]
    assert len(said) == 1
    assert str(said[0].message).startswith("simulate(): transmitter.drift.waypoints_m: ")
    assert said[0].filename == __file__  # attributed to the caller's line
