"""A sixth new user's bad inputs, each refused with the file, the dotted key and what was
expected (exit 2, no traceback, no folder) where the loader had taken it or said less; and
the check of a gimbal left still (``uwoc-mj run --still``), judged on what its motion leaves
in view rather than on a tracker that does not act."""

from __future__ import annotations

import pytest

from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import from_dict


def test_axes_in_the_other_order_are_refused_naming_the_key(tmp_path, capsys):
    """``axes = ["tilt", "pan"]`` ran as a two-axis gimbal whose Gymnasium observation named
    the pan angles tilt and the tilt angles pan (the names follow the list, the values the
    gimbal's pan-then-tilt order); the message already said ["pan"] or ["pan", "tilt"]."""
    with pytest.raises(UserInputError, match=r'receiver\.axes: expected \["pan"\] or '
                                             r'\["pan", "tilt"\], got \[.tilt., .pan.\]'):
        from_dict({"receiver": {"axes": ["tilt", "pan"]}}, "test")
    path = tmp_path / "axes.toml"
    path.write_text('[receiver]\naxes = ["tilt", "pan"]\n')
    out = tmp_path / "r"
    assert main(["run", str(path), "--out", str(out), "--duration-s", "0.5"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: receiver.axes: expected" in err and "Traceback" not in err
    assert not out.exists()
    assert from_dict({"receiver": {"axes": ["pan", "tilt"]}}, "test").receiver.axes == (
        "pan", "tilt")


def test_the_schema_refuses_axes_in_the_other_order_as_the_loader_does():
    jsonschema = pytest.importorskip("jsonschema")
    from uwoc_mj.scenario import json_schema

    validator = jsonschema.Draft202012Validator(json_schema())
    assert not validator.is_valid({"receiver": {"axes": ["tilt", "pan"]}})
    assert validator.is_valid({"receiver": {"axes": ["pan", "tilt"]}})
    assert validator.is_valid({"receiver": {"axes": ["pan"]}})


def test_a_sweep_grid_value_that_is_not_an_array_names_its_key(tmp_path, capsys):
    """``[sweep.grid]`` with ``duration_s = 5.0`` said only "sweep.grid: expected a table of
    non-empty arrays": the message names the grid key and the value given."""
    path = tmp_path / "study.toml"
    path.write_text('duration_s = 1.0\n[sweep.grid]\n"water.preset" = ["coastal"]\n'
                    "duration_s = 5.0\n")
    out = tmp_path / "sw"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: sweep.grid.duration_s: expected a non-empty array" in err
    assert "got 5.0" in err and "Traceback" not in err
    assert not out.exists()
    path.write_text('[sweep.grid]\n"water.preset" = []\n')
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert f"{path}: sweep.grid.water.preset: expected a non-empty array" in (
        capsys.readouterr().err)


def test_a_misspelt_shipped_name_gets_the_nearest_name(capsys):
    """``uwoc-mj check defualt`` listed the 26 shipped names without saying which was meant,
    unlike a misspelt key; a path that does not exist gets no guess."""
    assert main(["check", "defualt"]) == 2
    err = capsys.readouterr().err
    assert "defualt: no such scenario file" in err and "(did you mean 'default'?)" in err
    assert main(["run", "two_axes.toml", "--duration-s", "0.5"]) == 2
    assert "(did you mean 'two_axis'?)" in capsys.readouterr().err
    assert main(["check", "/nonexistent/defualt.toml"]) == 2
    err = capsys.readouterr().err
    assert "did you mean" not in err and "Traceback" not in err


#: Duplex, 25 m of clear ocean, 0.5 deg blue lasers steered by both gimbals (the XM430's
#: 0.25 deg backlash, half the beam), APDs behind lenses, the belief tracker.
DUPLEX_APD = {
    "name": "duplex_apd", "duration_s": 20.0,
    "water": {"preset": "clear_ocean", "current_m_s": [0.0, 0.03, 0.0]},
    "transmitter": {"position_m": [25.0, 0.0, 3.0], "beam": "gaussian", "divergence_deg": 0.5,
                    "optical_power_w": 0.1, "wavelength_nm": 450.0, "steering": "gimbal",
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.3, 0.0],
                              "period_s": 30.0}},
    "receiver": {"position_m": [0.0, 0.0, 3.0], "optics": "lens", "axes": ["pan", "tilt"],
                 "detector_diameter_m": 0.001, "spot_diameter_m": 0.0008,
                 "detector": {"kind": "apd"}},
    "channel": {"model": "physical"},
    "estimator": {"kind": "belief"},
    "link": {"mode": "duplex", "pointing": "beam"},
}


def test_a_still_gimbal_gets_no_backlash_verdict_it_cannot_meet():
    """The backlash verdict ("expect the beam off the receiver on every reversal") headed
    every ``uwoc-mj run --still`` of a narrow steered beam, whose gimbals never turn, and said
    INFEASIBLE over a run up all the time. A tracker that steers without take-up keeps it."""
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL

    s = from_dict(DUPLEX_APD, "test")

    def backlash(scenario):
        return [line for line in uwoc_mj.check(scenario, motion=False).verdict_lines()
                if "backlash" in line]

    assert backlash(s) == []  # the belief takes the backlash up on reversals
    still = s.with_(STILL_GIMBAL)
    assert backlash(still) == []
    assert uwoc_mj.simulate(still).metrics["link_up_fraction"] == 1.0
    steered = backlash(s.with_({"estimator.kind": "paper"}))
    assert len(steered) == 2 and all(line.startswith("INFEASIBLE: backlash 0.25 deg")
                                     for line in steered)
    searching = s.with_({"controller.kind": "none", "estimator.kind": "paper",
                         "estimator.search": True})
    assert len(backlash(searching)) == 2  # the search turns the gimbals


#: A 2 W, 10 deg green LED swaying 0.2 m sideways and 0.1 m up and down at 3.8 m in the
#: turbid harbour, into the quadrant receiver (focused lens) with the quadrant tracker.
HARBOUR_QUADRANT = {
    "name": "harbour_quadrant", "duration_s": 40.0,
    "water": {"preset": "turbid_harbor"},
    "transmitter": {"position_m": [4.0, 0.0, 2.0], "optical_power_w": 2.0,
                    "half_power_angle_deg": 10.0,
                    "drift": {"kind": "sway", "amplitude_m": [0.0, 0.2, 0.1],
                              "period_s": 20.0}},
    "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"], "initial_pan_deg": 0.5},
    "channel": {"model": "physical"},
    "estimator": {"kind": "quadrant"},
}


def test_a_still_gimbal_is_judged_on_what_its_motion_leaves_in_view():
    """``--still`` holds the gimbal, and the check judged the still scenario's paper tracker
    ("INFEASIBLE: focused spot ... the scan sees no direction") though nothing tracks: now
    it says how long the held axis leaves the light out of view, and the still run agrees."""
    import uwoc_mj
    from uwoc_mj.scenario import STILL_GIMBAL

    s = from_dict(HARBOUR_QUADRANT, "test")
    assert uwoc_mj.check(s).feasible  # the quadrant tracker's own link
    still = s.with_(STILL_GIMBAL)
    result = uwoc_mj.check(still)
    lines = result.verdict_lines()
    assert not any("focused spot" in line or "backlash" in line for line in lines), lines
    (held,) = [line for line in lines if "held still" in line]
    assert held.startswith("WARNING: the gimbals are held still (no control, no search)")
    share = result.pointing["held gimbal: time beyond where the light is in view"]
    assert share == "21%"
    run = uwoc_mj.simulate(still)
    assert 1.0 - run.metrics["in_view_fraction"] == pytest.approx(0.21, abs=1e-9)


def test_check_still_checks_what_run_still_runs(tmp_path, capsys):
    """``run --still`` had no ``check`` to go with it: ``check --still`` checks the same
    scenario, and refuses a tracker beside it as run does."""
    from uwoc_mj.scenario import dumps

    path = tmp_path / "harbour.toml"
    path.write_text(dumps(from_dict(HARBOUR_QUADRANT, "test")))
    assert main(["check", str(path), "--still"]) == 0
    out = capsys.readouterr().out
    assert "WARNING: the gimbals are held still (no control, no search)" in out
    assert main(["check", str(path), "--still", "--estimator", "belief"]) == 2
    err = capsys.readouterr().err
    assert "--still" in err and "--estimator belief" in err and "Traceback" not in err


def test_a_box_parked_in_the_beam_late_is_named_alone_with_its_own_share():
    """A box crossing the link at 10 s and another parked in it from 30 s: the warning said
    "obstacles[0], obstacles[1] stand in the line of sight from 30 s to the end of the run
    (30% of it)", though the first had long gone and 30 s to the end is a quarter."""
    import uwoc_mj

    s = from_dict({
        "name": "boxes", "duration_s": 40.0, "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [8.0, 0.0, 2.0], "beam": "gaussian",
                        "divergence_deg": 2.0, "optical_power_w": 0.1},
        "receiver": {"optics": "quadrant", "axes": ["pan", "tilt"]},
        "channel": {"model": "physical"}, "estimator": {"kind": "quadrant"},
        "obstacles": [{"position_m": [4.0, -3.0, 2.0], "half_size_m": [0.3, 0.3, 0.9],
                       "velocity_m_s": [0.0, 0.3, 0.0]},
                      {"position_m": [3.0, 0.0, 2.0], "half_size_m": [0.2, 0.2, 0.2],
                       "appear_s": 30.0}]}, "test")
    (line,) = [v for v in uwoc_mj.check(s, motion=False).verdict_lines() if "obstacles" in v]
    assert line.startswith("WARNING: obstacles[1] stands in the line of sight (at the start "
                           "geometry) from 30 s to the end of the run (25% of it; blocked 30% "
                           "of the run in all)")
    run = uwoc_mj.simulate(s)
    assert run.metrics["down_blocked_fraction"] == pytest.approx(0.30, abs=0.006)


def test_the_key_table_gives_each_detector_kind_its_own_unset_responsivity():
    """The key table said the APD's responsivity defaults to "the S1223-01's curve" (the PIN's
    text, the first kind's), while the APD takes that curve scaled to its 0.50 A/W at 800 nm
    (0.947 of it): each kind's own text, as the table does for values that differ."""
    from uwoc_mj.optics.detectors import DETECTORS
    from uwoc_mj.scenario import key_reference_markdown

    (row,) = [r for r in key_reference_markdown().splitlines()
              if r.startswith("| `receiver.detector.responsivity_a_w` |")]
    assert ("`pin: the S1223-01's curve; apd: silicon's curve scaled to the S12023-10's "
            "0.50 A/W at 800 nm (assumed)`") in row
    pin, apd = (DETECTORS[k](DETECTORS[k].Config()) for k in ("pin", "apd"))
    assert apd.responsivity_a_w(520.0) / pin.responsivity_a_w(520.0) == pytest.approx(
        0.50 / 0.528, rel=1e-3)
