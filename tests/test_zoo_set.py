"""The tools' ``--set SECTION.KEY=VALUE`` (benchmarks/zoo.py, zoo_turbulence.py,
gate_table.py, loss_causes.py, trackers.py, unseen_vs_still.py; one parser, zoo.parse_sets, and
one applier, config.set_dotted): a key the tracker's own table replaced can be set after it,
its value read as TOML; a bad item or key stops the tool with exit 2 and a message naming it,
before anything runs."""

import tomllib
from pathlib import Path

import pytest

import uwoc_mj

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def zoo(load_benchmark):
    return load_benchmark("zoo")


def _table() -> dict:
    with open(ROOT / "scenarios" / "turbulence.toml", "rb") as f:
        table = tomllib.load(f)
    table["duration_s"] = 1.0
    return table


def test_values_are_toml_and_keys_dotted_or_top_level(zoo):
    assert zoo.parse_sets(["estimator.hold_still=true", "duration_s = 2.5",
                           'water.preset="coastal"', "receiver.axes=['pan']"]) == {
        "estimator.hold_still": True, "duration_s": 2.5, "water.preset": "coastal",
        "receiver.axes": ["pan"]}
    assert zoo.parse_sets(None) == {} and zoo.parse_sets([]) == {}


@pytest.mark.parametrize("item, said", [
    ("estimator.hold_still", "expected SECTION.KEY=VALUE"),
    ("=true", "expected SECTION.KEY=VALUE"),
    ("estimator..hold_still=true", "expected SECTION.KEY=VALUE"),
    ("estimator.hold_still=yes", "'yes' is not a TOML value"),
])
def test_a_malformed_item_exits_2_naming_it(zoo, capsys, item, said):
    with pytest.raises(SystemExit) as stop:
        zoo.parse_sets([item], "gate_table.py")
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gate_table.py: --set {item}: ") and said in err


@pytest.mark.parametrize("sets, said", [
    ({"estimator.hold_stil": True}, "estimator.hold_stil: unknown key; did you mean "
                                    "'estimator.hold_still'"),
    ({"estimator.hold_still": 3}, "estimator.hold_still: expected true or false, got 3"),
    # config.set_dotted's wording, as every dotted change says it (until tidy16 the zoo's
    # own copy said "current_m_s is not a table")
    ({"water.current_m_s.x": 1}, "--set: water.current_m_s: is not a table, so "
                                 "'water.current_m_s.x' cannot be set"),
])
def test_a_key_the_scenario_lacks_or_a_bad_value_exits_2_naming_it(zoo, capsys, sets, said):
    table = {**_table(), "estimator": {"kind": "belief"}}
    with pytest.raises(SystemExit) as stop:
        zoo.apply_sets(table, sets, "zoo.py")
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("zoo.py: ") and said in err and "Traceback" not in err


def test_the_key_is_set_after_the_trackers_table(zoo):
    table = {**_table(), "estimator": {"kind": "belief"}}
    drawn = {**table, "estimator": {"kind": "belief"}}
    out = zoo.apply_sets(table, {"estimator.hold_still": True, "duration_s": 2.0})
    assert out["estimator"] == {"kind": "belief", "hold_still": True}
    assert out["duration_s"] == 2.0 and table == drawn  # a copy: the case left as drawn
    assert zoo.apply_sets(table, {}) is table


def test_a_kind_set_drops_the_keys_of_the_kind_it_replaces(zoo):
    """As every dotted change does (config.set_dotted): the belief's key goes with it."""
    table = {**_table(), "estimator": {"kind": "belief", "hold_still": True}}
    out = zoo.apply_sets(table, {"estimator.kind": "paper"})
    assert out["estimator"] == {"kind": "paper"}


def _recording(monkeypatch) -> list:
    """uwoc_mj.simulate wrapped: each call's table and overrides kept."""
    calls, simulate = [], uwoc_mj.simulate

    def recorded(table, overrides=None, **kw):
        result = simulate(table, overrides=overrides, **kw)
        calls.append((table, overrides, result.scenario))
        return result

    monkeypatch.setattr(uwoc_mj, "simulate", recorded)
    return calls


def test_each_tools_belief_run_takes_the_key_and_the_still_run_drops_it(load_benchmark,
                                                                        monkeypatch):
    sets = {"estimator.hold_still": True}
    calls = _recording(monkeypatch)
    load_benchmark("gate_table").gate_rows(_table(), sets)
    rows, trace, scenario = load_benchmark("loss_causes").recorded_run(_table(), sets)
    assert scenario.estimator.hold_still is True and len(rows) == len(trace["t_s"]) == 10
    case = {"table": _table(), "info": {"index": 0}}
    pair = load_benchmark("zoo_turbulence").run_pair(case, "belief", sets)
    assert 0.0 <= pair["in_view"] <= 1.0
    tracked = [(t, s) for t, o, s in calls if o is None]
    assert len(tracked) == 3
    assert all(t["estimator"] == {"kind": "belief", "hold_still": True}
               and s.estimator.hold_still is True for t, s in tracked)
    # The still run: STILL_GIMBAL's kind over it, which drops the belief's key.
    [(overrides, still)] = [(o, s) for _, o, s in calls if o is not None]
    assert overrides["estimator.kind"] == "still" and not hasattr(still.estimator, "hold_still")
    assert case["table"] == _table()  # the case left as drawn
    # Without --set the runs are as before: the kind alone.
    calls.clear()
    load_benchmark("gate_table").gate_rows(_table())
    assert calls[0][0]["estimator"] == {"kind": "belief"}


@pytest.mark.parametrize("tool, argv", [
    ("zoo", ["--zoo-seed", "2027", "--half", "all", "--only", "8", "--tracker", "belief"]),
    ("zoo_turbulence", ["--zoo-seed", "2027", "--half", "all", "--only", "8"]),
    ("gate_table", ["--zoo-seed", "2027", "--half", "all", "--case", "8"]),
    ("loss_causes", ["--zoo-seed", "2027", "--half", "all", "--only", "8"]),
])
def test_every_tool_stops_on_a_bad_key_before_it_runs(load_benchmark, monkeypatch, capsys,
                                                      tool, argv):
    module = load_benchmark(tool)
    calls = _recording(monkeypatch)
    monkeypatch.setattr("sys.argv", [f"{tool}.py", *argv, "--set", "estimator.hold_stil=true"])
    with pytest.raises(SystemExit) as stop:
        module.main()
    assert stop.value.code == 2 and calls == []
    err = capsys.readouterr().err
    assert f"{tool}.py: " in err and "estimator.hold_stil: unknown key" in err


@pytest.mark.parametrize("tool, argv", [
    ("trackers", ["drift_none", "--seeds", "1", "--jobs", "1"]),
    ("unseen_vs_still", [str(ROOT / "scenarios" / "turbulence.toml")]),
])
@pytest.mark.parametrize("item, said", [
    ("receiver.gimbal.backlash_dg=0", "receiver.gimbal.backlash_dg: unknown key; did you mean "
                                      "'receiver.gimbal.backlash_deg'"),
    ("receiver.gimbal.backlash_deg", "--set receiver.gimbal.backlash_deg: expected "
                                     "SECTION.KEY=VALUE"),
    ("receiver.gimbal.backlash_deg=x", "the value 'x' is not a TOML value"),
])
def test_the_other_tools_parse_set_alike_and_stop_before_they_run(load_benchmark, monkeypatch,
                                                                  capsys, tool, argv, item,
                                                                  said):
    """trackers.py and unseen_vs_still.py hand their keys to uwoc_mj.simulate as overrides:
    the same parser, and a bad key stops them before any run (until tidy16 trackers.py
    reported it as every run's failure and unseen_vs_still.py ended with a traceback)."""
    module = load_benchmark(tool)
    calls = _recording(monkeypatch)
    monkeypatch.setattr("sys.argv", [f"{tool}.py", *argv, "--set", item])
    with pytest.raises(SystemExit) as stop:
        module.main()
    assert stop.value.code == 2 and calls == []
    err = capsys.readouterr().err
    assert err.startswith(f"{tool}.py: ") and said in err and "Traceback" not in err
