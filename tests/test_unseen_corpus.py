"""benchmarks/unseen.py and its corpus (benchmarks/unseen/): the links new users wrote, each
file loading as a scenario with its origin in its header, and the replay's rows and counts
read from the runs they name."""

import re
import tomllib
from pathlib import Path

import pytest

import uwoc_mj
from uwoc_mj import scenario as sc

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "unseen"


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("unseen")


def test_every_corpus_file_loads_and_names_its_origin():
    files = sorted(CORPUS.glob("*.toml"))
    assert len(files) >= 60
    for path in files:
        head = path.read_text().splitlines()[0]
        assert re.match(r"# Origin: fresh\d+\b", head), path.name
        assert "sweep" not in tomllib.loads(path.read_text()), path.name
        sc.load(path)  # raises on a file that does not load


def test_describe_classes_optics_motion_and_refusals(tool, tmp_path):
    rows = {p.stem: tool.describe(p) for p in tool.scenario_files([str(CORPUS)])}
    duplex = rows["fresh12_s06_duplex_led_random_walk"]
    assert (duplex["optics"], duplex["motion"], duplex["duplex"], duplex["tracker"]) == (
        "bare", "random_walk", True, "belief")
    assert rows["fresh12_s01_pure_sea_laser_60m_quadrant"]["optics"] == "quadrant"
    # fresh12's d5: the lens's default spot (0.2 mm) on its default detector: focused.
    assert rows["fresh12_d5_focused_still"]["optics"] == "lens_focused"
    bad = tmp_path / "typo.toml"
    bad.write_text("[transmiter]\noptical_power_w = 1.0\n")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\n"link.length_m" = [3.0, 4.0]\n')
    assert tool.describe(bad)["status"] == "refused"
    assert "transmiter" in tool.describe(bad)["reason"]
    assert tool.describe(sweep)["status"] == "sweep"


def test_a_run_row_is_the_runs_own_numbers(tool):
    path = str(CORPUS / "fresh12_s06_duplex_led_random_walk.toml")
    row = tool.run_one(path, "still", 2.0)
    trace = uwoc_mj.simulate(path, overrides={**sc.STILL_GIMBAL, "duration_s": 2.0}).trace
    seen = trace["pointing_loss_db"] < 10.0
    assert row["in_view"] == float(seen.mean())
    assert row["up"] == float((trace["link_up"] > 0).mean())
    assert row["uplink_up"] == float((trace["uplink_link_up"] > 0).mean())
    assert 0.0 <= row["light_available"] <= 1.0


def test_the_counts_name_the_cases_below_the_still_gimbal(tool):
    def case(name, optics, own, still, turbulence=False, light=1.0):
        def run(view):
            return {"in_view": view, "up": view, "light_available": light, "inside": True,
                    "acquire_s": 0.0, "held": view >= 0.9}
        return {"status": "ok", "name": name, "optics": optics, "motion": "none",
                "turbulence": turbulence, "duplex": False, "axes": 1, "tracker": "p",
                "own": run(own), "belief": run(own), "still": run(still)}

    rows = [case("a", "bare", 0.95, 1.0, turbulence=True), case("b", "bare", 1.0, 0.5),
            case("c", "quadrant", 0.5, 0.4, light=0.5)]
    text = "\n".join(tool.count_lines(rows))
    assert "- own, under turbulence (1 cases): in view less than the still gimbal in 1: a" in text
    assert "- own, every case (3 cases): in view less than the still gimbal in 1: a" in text
    # bare: 2 of 2 lit cases in view >= 90 %; the quadrant case's miss is the link's (no light)
    assert "| bare | own | 2 | 2 | 2 | 2 | 1 | 95 % (met) | – | – |" in text
    assert "| quadrant | own | 1 | 0 | 0 | 0 | 0 | 95 % (–) | – | c |" in text
