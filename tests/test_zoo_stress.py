"""benchmarks/zoo.py's ``--stress NAME``: links the zoo does not draw, each a change to every
case's table (docs/history/zoo.md, "The trackers on links the zoo does not draw"). The names parse
(repeatable, comma-separated, each once); an unknown one stops the tool with exit 2 naming it
and the names there are; each stress sets its keys on every optics the zoo draws, and a
scenario reads them."""

import pytest

from uwoc_mj.scenario import from_dict


@pytest.fixture(scope="module")
def zoo(load_benchmark):
    return load_benchmark("zoo")


@pytest.fixture(scope="module")
def cases(zoo):
    """The first case of each optics in the 2026 draw's tuning half (even numbers)."""
    first = {}
    for case in zoo.draw_zoo(8, zoo.ZOO_SEED):
        info = case["info"]
        if info["half"] == "tune":
            first.setdefault(info["family"], case)
    assert set(first) == set(zoo.FAMILIES)
    return first


def test_names_are_repeatable_and_comma_separated_each_once(zoo):
    assert zoo.parse_stresses(["slow", "focused, slow", "narrow"]) == ["slow", "focused",
                                                                       "narrow"]
    assert zoo.parse_stresses(None) == [] and zoo.parse_stresses([]) == []


@pytest.mark.parametrize("item", ["slower", "slow,", ""])
def test_an_unknown_name_exits_2_naming_it_and_the_names(zoo, capsys, item):
    with pytest.raises(SystemExit) as stop:
        zoo.parse_stresses([item], "zoo.py")
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("zoo.py: --stress ") and "expected one of" in err
    assert all(name in err for name in zoo.STRESSES) and "Traceback" not in err


@pytest.mark.parametrize("name", ["fast", "slow", "long", "scintillation", "waves",
                                  "backlash", "uncompensated", "turbid", "far", "narrow",
                                  "focused"])
def test_each_stress_is_read_by_the_scenario_on_every_optics(zoo, cases, name):
    assert name in zoo.STRESSES
    for case in cases.values():
        sets = zoo.stress_sets(case["table"], [name])
        # apply_sets reads the table as a scenario: a key it does not have stops it (exit 2)
        table = zoo.apply_sets({**case["table"], "estimator": {"kind": "belief"}}, sets)
        from_dict(table, "stressed")
        for key, value in sets.items():
            node = table
            for part in key.split("."):
                node = node[part]
            assert node == value, (name, key)
    assert sum(bool(zoo.stress_sets(c["table"], [name])) for c in cases.values()) >= 1


def test_the_optics_stresses_change_what_they_say_and_nothing_else(zoo, cases):
    bare, lens = cases["bare"]["table"], cases["lens_defocused"]["table"]
    quadrant = cases["quadrant"]["table"]
    assert zoo.stress_sets(bare, ["focused"]) == {}
    assert zoo.stress_sets(quadrant, ["focused"]) == {}
    spot = zoo.stress_sets(lens, ["focused"])["receiver.spot_diameter_m"]
    assert spot == pytest.approx(0.15 * lens["receiver"]["detector_diameter_m"])
    assert spot < 0.3 * lens["receiver"]["detector_diameter_m"]  # the zoo's focused range
    assert zoo.stress_sets(bare, ["narrow"]) == {"receiver.fov_deg": 30.0}
    for table in (lens, quadrant):
        narrowed = zoo.stress_sets(table, ["narrow"])
        assert narrowed == {"receiver.focal_length_m": 2 * table["receiver"]["focal_length_m"]}
        wide = zoo.half_fov_deg(table["receiver"])
        half = zoo.half_fov_deg({**table["receiver"],
                                 "focal_length_m": narrowed["receiver.focal_length_m"]})
        assert 0.45 * wide < half < 0.55 * wide  # atan: about half, small angles
    x, y, z = lens["transmitter"]["position_m"]
    assert zoo.stress_sets(lens, ["far"]) == {"transmitter.position_m": [1.5 * x, y, z]}
    # later names last; --set after them all (main merges the two so)
    assert zoo.stress_sets(lens, ["slow", "fast"]) == {"controller.period_s": 0.05}


def test_the_diagnostics_take_the_stresses_as_the_zoo_does(zoo, load_benchmark, monkeypatch,
                                                           capsys):
    """``development_cases`` (loss_causes.py, first_light_fits.py, dark_bound.py) changes its
    cases by the stresses named, as zoo.py's --stress does, and marks them; none named, the
    cases as drawn; an unknown name stops loss_causes.py before any run, exit 2."""
    drawn = zoo.development_cases(2027, "all", [8, 9, 10, 11])
    stressed = zoo.development_cases(2027, "all", [8, 9, 10, 11], ["focused", "slow"])
    assert [c["info"]["index"] for c in stressed] == [8, 9, 10, 11]
    for plain, case in zip(drawn, stressed, strict=True):
        assert "stress" not in plain["info"] and case["info"]["stress"] == "focused,slow"
        assert case["table"] == zoo.apply_sets(
            plain["table"], zoo.stress_sets(plain["table"], ["focused", "slow"]))
        assert case["table"]["controller"]["period_s"] == 0.2
    assert any(c["table"] != p["table"] for c, p in zip(stressed, drawn, strict=True)
               if c["table"]["receiver"]["optics"] == "lens")
    tool = load_benchmark("loss_causes")
    monkeypatch.setattr("sys.argv", ["loss_causes.py", "--zoo-seed", "2027", "--half", "all",
                                     "--only", "8", "--stress", "focussed"])
    with pytest.raises(SystemExit) as stop:
        tool.main()
    assert stop.value.code == 2
    assert capsys.readouterr().err.startswith("loss_causes.py: --stress 'focussed'")
