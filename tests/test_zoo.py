"""benchmarks/zoo.py's light availability: whether a perfectly pointed receiver would have the
transmitter's beam above the in-view level (docs/zoo.md, "Light available")."""

import importlib.util
from pathlib import Path

import pytest

import uwoc_mj
from uwoc_mj.scenario import STILL_GIMBAL, from_dict

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def zoo():
    spec = importlib.util.spec_from_file_location("zoo_bench", ROOT / "benchmarks" / "zoo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _case(aim_offset_deg: float) -> dict:
    """A still transmitter 5 m away with a 2 deg laser, its beam turned ``aim_offset_deg`` away
    from the receiver (the yaw of its LED's axis), and a lens receiver on its boresight (29 mm
    at f = 20 mm, f/0.69: a lens can be no faster than f/0.671 at 520 nm, docs/optics.md)."""
    table = {
        "name": f"hand_{aim_offset_deg:g}", "seed": 3, "duration_s": 1.0,
        "water": {"preset": "clear_ocean"},
        "transmitter": {"position_m": [5.0, 0.0, 2.0], "wavelength_nm": 520.0,
                        "beam": "gaussian", "divergence_deg": 2.0, "beam_waist_m": 1e-3,
                        "optical_power_w": 0.1, "aim_offset_deg": aim_offset_deg},
        "receiver": {"optics": "lens", "focal_length_m": 0.02, "detector_diameter_m": 0.002,
                     "spot_diameter_m": 0.0004, "aperture_diameter_m": 0.029,
                     "axes": ["pan"], "initial_pan_deg": 0.0},
        "channel": {"model": "physical"},
        "estimator": {"kind": "circular_scan"},
        "controller": {"kind": "lqr"},
    }
    info = {"index": 1, "family": "lens_focused", "half": "report", "distance_m": 5.0,
            "two_axes": False, "motion": "still", "inside": True, "start_deg": 0.0,
            "half_fov_deg": 2.86, "turbulence": False, "duration_s": 1.0}
    return {"table": table, "info": info}


def test_a_beam_turned_away_is_light_not_available_an_aligned_one_is(zoo):
    aligned = zoo.run_case(_case(0.0))
    away = zoo.run_case(_case(30.0))
    assert "error" not in aligned and "error" not in away
    assert aligned["light_available"] == 1.0
    assert aligned["in_view"] == 1.0 and aligned["in_view_lit"] == 1.0
    # 30 deg off a 2 deg beam: nothing reaches the receiver, yet the gimbal points at the
    # hull, so the pointing loss alone counts the case in view all run.
    assert away["light_available"] == 0.0 and away["in_view_lit"] is None
    assert away["in_view"] == 1.0
    # Were the dark case out of view, its miss would be the link's, not the tracker's.
    lines = "\n".join(zoo.light_lines([aligned, {**away, "index": 3, "in_view": 0.2}]))
    assert "| lens_focused | 2 | 1 | 1 | – | 1 | – | – | 3 |" in lines


def test_each_miss_is_listed_with_its_light_and_the_checks_verdict(zoo):
    """``--check``: a tracked run's row has the link-design check's verdict, and the report
    lists each miss with its light available and that verdict (a run without: not checked)."""
    def defocused(offset_deg):  # a spot the circular scan reads a direction from
        case = _case(offset_deg)
        case["table"]["receiver"]["spot_diameter_m"] = 0.0012
        return case

    aligned = zoo.run_case(defocused(0.0), checked=True)
    away = zoo.run_case(defocused(30.0), checked=True)
    assert aligned["check_feasible"] is True and aligned["check_refusals"] == []
    # 30 deg off a 2 deg beam the aligned pointing sample never reaches the in-view level.
    assert away["check_feasible"] is False and away["check_refusals"]
    assert "check_feasible" not in zoo.run_case(defocused(30.0), open_loop=True, checked=True)
    missed = {**away, "index": 3, "in_view": 0.2}
    unchecked = {k: v for k, v in {**aligned, "index": 5, "in_view": 0.5}.items()
                 if not k.startswith("check_")}
    lines = zoo.miss_lines([aligned, missed, unchecked])
    rows = [line for line in lines if line.startswith("| 3 ") or line.startswith("| 5 ")]
    # The light available first: 5 (light 1.0, the tracker's) before 3 (0.0, the link's).
    assert rows[0].startswith("| 5 | lens_focused | still | no | 1.00 | 0.500 | 1.00 | "
                              "the tracker's | not checked |")
    assert rows[1].startswith("| 3 | lens_focused | still | no | 0.00 | 0.200 | – | "
                              "the link's | refused: INFEASIBLE: the pointing sample aligned")
    assert len(rows) == 2  # the aligned run is held: not a miss
    assert zoo.miss_lines([aligned]) == []


def test_the_aligned_light_is_the_checks_aligned_sample_and_in_view_level(zoo):
    """aligned_light at the run's first period against ``uwoc-mj check``'s own figures at the
    start geometry (its channel measured once with the detector aligned)."""
    table = _case(0.0)["table"]
    pointing = uwoc_mj.check(from_dict(table, "hand"), motion=False).pointing
    run = uwoc_mj.simulate(table)
    signal_v, level_v = zoo.aligned_light(run.trace, run.scenario)
    assert signal_v[0] == pytest.approx(pointing["pointing sample aligned at the start (V)"],
                                        rel=1e-6)
    assert level_v[0] == pytest.approx(pointing["in-view level (5 noise floors, V)"], rel=1e-6)


def test_results_saved_before_light_availability_say_not_recorded(zoo):
    old = {"index": 1, "family": "bare", "open_loop": False, "in_view": 0.5, "inside": True,
           "turbulence": False, "two_axes": False, "distance_m": 3.0, "motion": "still",
           "start_deg": 1.0, "half_fov_deg": 30.0, "rms_deg": 1.0, "acquire_s": 0.0,
           "held": False, "throughput_mbps": 1.0}
    text = zoo.summarise([old], "report")
    assert "Light available: not recorded" in text
    assert "| 0.50 | 1.00 | not recorded | not recorded |" in text


def test_the_still_gimbal_moves_nothing_neither_scan_nor_search(zoo):
    """The baseline a tracker must not fall below: with the belief's first-light circle and
    search in the case, the still run's scan stage and gimbal never move, and a start
    outside the field of view stays out of view (``controller.kind = "none"`` alone swept
    the detector and searched)."""
    inside = _case(0.0)
    inside["table"].update(estimator={"kind": "belief"}, duration_s=2.0)
    inside["table"]["receiver"]["initial_pan_deg"] = 1.0
    trace = uwoc_mj.simulate(inside["table"], overrides=STILL_GIMBAL).trace
    assert float(abs(trace["psi_rad"]).max()) < 1e-12
    assert float(abs(trace["gimbal_rate_cmd_rad_s"]).max()) == 0.0
    outside = _case(0.0)
    outside["table"].update(estimator={"kind": "belief"}, duration_s=6.0)
    outside["table"]["receiver"]["initial_pan_deg"] = 8.0
    tracked, still = zoo.run_case(outside), zoo.run_case(outside, open_loop=True)
    assert tracked["in_view"] > 0.0 and still["in_view"] == 0.0
    # Each run labelled with the kind it ran: the case's tracker, and the still kind.
    assert tracked["tracker"] == "belief" and not tracked["open_loop"]
    assert still["tracker"] == STILL_GIMBAL["estimator.kind"] == "still" and still["open_loop"]


def _row(index: int, open_loop: bool, in_view: float, tracker: str) -> dict:
    return {"index": index, "family": "lens_focused", "open_loop": open_loop,
            "in_view": in_view, "inside": True, "turbulence": True, "two_axes": False,
            "distance_m": 5.0, "motion": "sway", "start_deg": 0.1, "half_fov_deg": 2.86,
            "rms_deg": 0.1, "acquire_s": 0.0, "held": in_view >= 0.9, "throughput_mbps": 1.0,
            "light_available": 1.0, "in_view_lit": in_view, "tracker": tracker}


def test_saved_still_runs_labelled_either_way_summarise_alike(zoo):
    """A still run saved with the case's tracker as its label (older results) or with the
    still kind's: the same pairs, the same table (the tracked run's tracker named, the still
    gimbal counted beside it)."""
    rows = [_row(2, False, 0.8, "circular_scan"), _row(4, False, 1.0, "circular_scan")]
    old = rows + [_row(2, True, 0.95, "circular_scan"), _row(4, True, 1.0, "circular_scan")]
    new = rows + [_row(2, True, 0.95, "still"), _row(4, True, 1.0, "still")]
    text = zoo.summarise(new, "tune")
    assert zoo.summarise(old, "tune") == text
    assert "| lens_focused | circular_scan | 2 | 1 (50 %) |" in text
    assert "| lens_focused | 2 | 2 | 1 | 2 of 2 | 1 | 2 of 2 | 2 | – |" in text
    assert "in view less than the still gimbal in 1: NOT met (cases 2)" in text


def test_failed_runs_are_named_with_their_error_and_cases(zoo):
    """fresh20: a tracker whose runs raised in most cases read "met over the light-available
    cases" on the few it finished, the failures only a count in the first table; the summary
    now names each error and its cases."""
    rows = [_row(2, False, 1.0, "mine"), _row(2, True, 1.0, "still")]
    failed = {key: rows[0][key] for key in ("index", "family", "inside", "turbulence",
                                            "two_axes", "distance_m", "motion")}
    errors = [{**failed, "index": i, "open_loop": False, "tracker": "mine",
               "error": "AttributeError: 'Mine' object has no attribute 'start_from'"}
              for i in (4, 6)]
    text = zoo.summarise(rows + errors, "tune")
    assert "| lens_focused | mine | 3 | 1 (33 %) |" in text
    assert ("- 2 of 4 runs failed, left out of every table below (NOT met where the targets "
            "count them):\n  - AttributeError: 'Mine' object has no attribute 'start_from': "
            "cases 4, 6") in text
    assert "runs failed" not in zoo.summarise(rows, "tune")
