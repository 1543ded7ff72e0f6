"""The JSON Schema of scenario files (``uwoc-mj schema``) against the loader.

The schema is generated from the same fields and registries as the loader and the key
table; these tests check it with an independent validator (jsonschema): every shipped
scenario and every resolved one validates, unknown keys, wrong types and out-of-range values
do not, and on random edits the schema and the loader agree wherever a schema can judge.
The validator reads JSON Schema's "integer" as the standard says (2.0 is one), and so does the
loader (``seed = 2.0`` is seed 2).
"""

import itertools
import json
import math
import tomllib
from unittest import mock

import jsonschema
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_fuzz import scenarios as random_scenarios

from uwoc_mj import config
from uwoc_mj import scenario as sc
from uwoc_mj.cli import main
from uwoc_mj.config import leaves
from uwoc_mj.errors import UserInputError
from uwoc_mj.resources import scenarios_dir, shipped_scenarios
from uwoc_mj.sweep import MAX_RUNS, load_sweep_file, parse_seeds

Validator = jsonschema.Draft202012Validator
SCHEMA = sc.json_schema()
VALIDATOR = Validator(SCHEMA)


def _schema_accepts(table: dict) -> bool:
    return VALIDATOR.is_valid(table)


def _loader_accepts(table: dict) -> bool:
    try:
        sc.from_dict(table, "<edit>")
    except UserInputError:
        return False
    return True


def test_the_printed_schema_is_a_valid_draft_2020_12_schema(capsys):
    assert main(["schema"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(json.dumps(SCHEMA))
    assert printed["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(printed)


@pytest.mark.parametrize("name", list(shipped_scenarios()))
def test_every_shipped_scenario_validates_as_written_and_resolved(name):
    path = scenarios_dir() / f"{name}.toml"
    written = tomllib.loads(path.read_text())
    assert list(VALIDATOR.iter_errors(written)) == []
    resolved = tomllib.loads(sc.dumps(sc.load(path)))  # a run folder's scenario.toml
    assert list(VALIDATOR.iter_errors(resolved)) == []


BAD = [
    {"nmae": "x"},                                            # unknown key
    {"water": {"preset": "coastal", "colour": "blue"}},       # unknown key in a table
    {"receiver": {"focal_length_m": 0.03}},                   # a key of another kind
    {"controller": {"kind": "lqr", "gain": [0.1, 0.2]}},      # ... beside the controller
    {"controller": {"lqr": {"gain": [0.1, 0.2]}}},            # not the LQR's, in its table
    {"seed": 1.5}, {"seed": "3"}, {"seed": True},  # wrong types
    {"duration_s": "60"}, {"receiver": {"axes": "pan"}},
    {"water": {"current_m_s": [0.0, 0.1]}},                   # an array of the wrong length
    {"receiver": {"axes": []}},                               # must not be empty
    {"seed": -1}, {"physics": {"timestep_s": 1e-5}},          # out of range, open bound
    {"physics": {"timestep_s": 0.0051}}, {"duration_s": math.inf},
    {"water": {"current_m_s": [0.0, 9.0, 0.0]}},              # one element out of range
    {"water": {"preset": "muddy"}}, {"transmitter": {"drift": "swy"}},  # not a choice
    {"estimator": {"kind": "nope"}},
    {"channel": {"led_power_w": 1.0}},                        # replaced keys
    {"metrics": {"link_threshold_v": 0.5}},                   # ... even at their old default
    {"receiver": {"lens": {"focal_length_m": 0.03}}},          # a table named after a kind
    {"receiver": {"optics": "lens", "fov_deg": 60.0}},        # another kind's key at its default
    {"controller": {"kind": "p", "lqr": {"r": 500.0}}},        # settings for a kind not in use
    {"transmitter": {"drift": "sway"}},                        # the kind's name alone
    {"obstacles": [{"half_size_m": [0.0, 0.1, 0.1]}]},        # an array of tables' element
    {"name": ""}, {"name": ".hidden"}, {"name": "a/b"}, {"name": " padded"},  # name rules
    {"name": "tab\tname"}, {"name": "line\n"}, {"name": "x" * 101}, {"name": "😀" * 51},
    {"receiver": {"axes": ["tilt"]}}, {"receiver": {"axes": ["pan", "pan"]}},  # axes
    {"receiver": {"axes": ["pan", "tilt", "tilt"]}}, {"receiver": {"axes": ["tilt", "pan"]}},
    {"transmitter": {"drift": "path"}},                       # waypoints needed
    {"transmitter": {"drift": {"kind": "path"}}},
    {"transmitter": {"drift": {"kind": "path", "waypoints_m": []}}},
    {"transmitter": {"drift": {"kind": "path", "path": {"speed_m_s": 0.1}}}},
    {"transmitter": {"drift": {"kind": "path", "path": {"waypoints_m": [[5.0, 0.0, 2.0]]}}}},
    {"obstacles": [{}] * (sc.MAX_OCCLUDERS + 1)},             # the obstacle limit
    {"estimator": {"kind": "still", "search": True}},         # a still gimbal never searches
]
GOOD = [
    {"receiver": {"optics": "lens", "focal_length_m": 0.03}},  # the kind's key beside it
    {"controller": {"kind": "p", "gain": [0.2, 0.5]}},         # ... in the kind's own table
    {"transmitter": {"drift": {"kind": "sway"}}},
    {"seed": 2**32 - 1, "duration_s": 1e6},                    # the ranges' edges
    {"seed": 2.0}, {"channel": {"model": "physical", "adc_bits": 12.0}},  # integers as 2.0
    {"name": "星" * 50}, {"name": "é" * 100}, {"name": "a b"},
    {"receiver": {"axes": ["pan", "tilt"]}},
    {"transmitter": {"drift": {"kind": "path", "waypoints_m": [[5.0, 0.0, 2.0]]}}},
    {"obstacles": [{}] * sc.MAX_OCCLUDERS},
    {"estimator": {"kind": "still", "search": False}}, {"estimator": {"search": True}},
]


@pytest.mark.parametrize("table", BAD)
def test_bad_tables_are_refused_by_the_schema_and_the_loader(table):
    assert not _schema_accepts(table)
    assert not _loader_accepts(table)


@pytest.mark.parametrize("table", GOOD)
def test_good_tables_are_accepted_by_both(table):
    assert _schema_accepts(table)
    assert _loader_accepts(table)


@pytest.mark.parametrize("name", list(shipped_scenarios()))
def test_draft_7_validators_read_the_schema_the_same_way(name):
    """Editors' validators may know only draft 7 (Taplo): the schema uses no keyword that
    draft 7 reads otherwise, so a draft 7 validator gives the same verdicts."""
    draft7 = jsonschema.Draft7Validator({k: v for k, v in SCHEMA.items() if k != "$schema"})
    path = scenarios_dir() / f"{name}.toml"
    assert draft7.is_valid(tomllib.loads(path.read_text()))
    for table in BAD:
        assert not draft7.is_valid(table), table
    for table in GOOD:
        assert draft7.is_valid(table), table
    assert "prefixItems" not in json.dumps(SCHEMA) and "$defs" not in json.dumps(SCHEMA)


def test_every_documented_key_is_in_the_schema_with_its_doc():
    """The key table (docs/scenarios.md) and the schema come from the same definitions."""
    for leaf in leaves(sc.Scenario):
        node = SCHEMA
        for part in leaf.key.split("."):
            if part.startswith("[["):
                node = node["properties"][part.strip("[]")]["items"]
                continue
            node = node["properties"][part]
        doc = leaf.meta.get("doc", "")
        assert doc in node.get("description", ""), leaf.key
        if leaf.choices:
            assert node["enum"] == list(leaf.choices), leaf.key


def _has_nan(value) -> bool:
    if isinstance(value, float):
        return math.isnan(value)
    if isinstance(value, dict):
        return any(_has_nan(v) for v in value.values())
    if isinstance(value, list):
        return any(_has_nan(v) for v in value)
    return False


def _per_key_accepts(table: dict) -> bool:
    """The loader without the checks that relate two values (a config's ``validate()``, the
    scenario's checks across tables): only each key's name, type, range and choices."""
    with mock.patch.object(config, "check"):
        try:
            sc._refuse_replaced(table, "<edit>")
            scenario = config.build(sc.Scenario, table, "", "<edit>")
            sc._check_name(scenario.name, "<edit>")  # one key's rule, checked with the scenario
        except UserInputError:
            return False
    axes = table.get("receiver", {}).get("axes") if isinstance(table.get("receiver"), dict) \
        else None
    if isinstance(axes, list) and axes not in (["pan"], ["pan", "tilt"]):
        return False  # one key's rule, checked with the scenario and stated in the schema
    for section, first, _, second, _ in sc.EXCLUSIVE_KEYS:  # "not both", as the schema says
        given = table.get(section, {})
        if isinstance(given, dict) and first in given and second in given:
            return False
    return True


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_scenarios())
def test_the_schema_and_the_loader_agree_on_random_edits(table):
    """Random values for random keys (tests/test_fuzz.py's edits, wrong ones among them):
    what the loader accepts the schema accepts, and the schema judges each key's name,
    type, range and choices exactly as the loader does. The loader refuses more only for
    what a schema cannot express: NaN, and checks relating two values."""
    schema_ok, loader_ok = _schema_accepts(table), _loader_accepts(table)
    per_key_ok = _per_key_accepts(table)
    event(f"schema {'accepts' if schema_ok else 'refuses'}, loader "
          f"{'accepts' if loader_ok else 'refuses'}")
    if loader_ok:
        assert schema_ok, list(VALIDATOR.iter_errors(table))
    if _has_nan(table):
        assert per_key_ok is False
    else:
        assert schema_ok == per_key_ok, (table, list(VALIDATOR.iter_errors(table)))


_NAME_CHARS = st.sampled_from(list("ab.-_ /\\:*?\"<>|\t\n\x7f\x85\xa0é星😀") + ["\u3000"])
_SINGLE_KEY_EDITS = st.one_of(
    st.builds(lambda n: {"name": n}, st.text(_NAME_CHARS, max_size=110)),
    st.builds(lambda n, c: {"name": c * n}, st.integers(40, 110), st.sampled_from("aé星😀")),
    st.builds(lambda a: {"receiver": {"axes": a}},
              st.lists(st.sampled_from(["pan", "tilt"]), max_size=3)),
    st.builds(lambda w, sub: {"transmitter": {"drift": (
        {"kind": "path", "path": {"waypoints_m": w}} if sub else {"kind": "path",
                                                                 "waypoints_m": w})}},
        st.lists(st.tuples(*[st.floats(-2.0, 2.0)] * 3).map(list), max_size=2), st.booleans()),
    st.just({"transmitter": {"drift": "path"}}),
    st.builds(lambda n: {"obstacles": [{}] * n},
              st.sampled_from([0, 1, sc.MAX_OCCLUDERS, sc.MAX_OCCLUDERS + 1])),
    st.builds(lambda v: {"seed": v}, st.one_of(st.floats(-3.0, 2.0**33), st.integers(-3, 2**33))),
    st.builds(lambda v: {"channel": {"model": "physical", "adc_bits": v}},
              st.one_of(st.floats(0.0, 40.0), st.integers(0, 40))),
    st.builds(lambda v: {"receiver": {"gimbal": {"encoder_counts_per_rev": v}}},
              st.one_of(st.floats(0.0, 5e6), st.integers(-2, 5e6))),
)


def _bytes_beyond_what_the_schema_can_count(table: dict) -> bool:
    """A name the loader takes that the schema cannot prove within MAX_NAME_BYTES bytes."""
    name = table.get("name")
    return isinstance(name, str) and len(name) > sc.MAX_NAME_BYTES // 4 and any(
        ord(ch) > 0x7FF for ch in name)


def _outside_the_water(table: dict) -> bool:
    """A waypoint the loader refuses as out of the water (z <= 0 or at or above
    ``water.surface_z_m``): one coordinate of each point against another key, which JSON
    Schema cannot say without draft 2020-12's prefixItems (the schema reads alike in draft 7)."""
    drift = table.get("transmitter", {}).get("drift")
    if not isinstance(drift, dict):
        return False
    points = drift.get("waypoints_m", drift.get("path", {}).get("waypoints_m", []))
    return any(not 0.0 < p[2] < 10.0 for p in points)  # 10 m: the default surface


def _path_near_the_receiver(table: dict) -> bool:
    """A path the loader refuses for a leg within 0.5 m of the receiver (at its default
    (0, 0, 2)): from the transmitter's default start (5, 0, 2) through the waypoints and,
    looping by default, back; a distance between two keys' points, which no schema states."""
    drift = table.get("transmitter", {}).get("drift")
    if not isinstance(drift, dict):
        return False
    points = drift.get("waypoints_m", drift.get("path", {}).get("waypoints_m", []))
    legs = [(5.0, 0.0, 2.0), *map(tuple, points), (5.0, 0.0, 2.0)]
    rx = np.array([0.0, 0.0, 2.0])
    for a, b in itertools.pairwise(legs):
        a, b = np.array(a), np.array(b)
        t = np.clip((rx - a) @ (b - a) / max((b - a) @ (b - a), 1e-300), 0.0, 1.0)
        if np.linalg.norm(a + t * (b - a) - rx) < 0.5:
            return True
    return False


@settings(deadline=None, max_examples=400, suppress_health_check=[HealthCheck.too_slow])
@given(_SINGLE_KEY_EDITS)
def test_the_schema_states_the_loaders_checks_of_single_keys(table):
    """Names, integers written as 2.0, axes, waypoints, the obstacle limit: what the schema
    accepts the loader accepts (but for waypoints out of the water, checked against
    water.surface_z_m by the loader only, and paths within 0.5 m of the receiver), and the
    other way round (but for long names of
    characters beyond U+07FF, whose UTF-8 bytes no JSON Schema keyword counts)."""
    schema_ok, loader_ok = _schema_accepts(table), _loader_accepts(table)
    event(f"schema {'accepts' if schema_ok else 'refuses'}")
    if schema_ok and not _outside_the_water(table) and not _path_near_the_receiver(table):
        assert loader_ok, table
    if loader_ok and not _bytes_beyond_what_the_schema_can_count(table):
        assert schema_ok, list(VALIDATOR.iter_errors(table))


SWEEP_SEEDS = Validator(sc.json_schema(sweep=True)["properties"]["sweep"]["properties"][
    "seeds"])
_SEED_TEXT = st.one_of(
    st.text(st.sampled_from(list("0123456789,- \t")), max_size=14),
    st.lists(st.one_of(st.integers(0, 2**32 + 2).map(str),
                       st.builds(lambda a, b: f"{a}-{b}", st.integers(0, 2**32 + 2),
                                 st.integers(0, 2**32 + 2))), max_size=3).map(",".join))


def _ranges_ascend_and_fit(text: str) -> bool:
    """What the schema leaves to the sweep: a range's order and the count of seeds."""
    seeds = 0
    for part in text.split(","):
        if "-" in part:
            first, last = (int(v) for v in part.split("-", 1))
            if first > last:
                return False
            seeds += last - first + 1
        elif part.strip():
            seeds += 1
    return seeds <= MAX_RUNS


@settings(deadline=None, max_examples=400)
@given(_SEED_TEXT)
def test_the_sweep_seeds_pattern_takes_what_the_sweep_reads(text):
    try:
        parse_seeds(text)
        parsed = True
    except ValueError:
        parsed = False
    if SWEEP_SEEDS.is_valid(text) and _ranges_ascend_and_fit(text):
        assert parsed, text
    if parsed:
        assert SWEEP_SEEDS.is_valid(text), text


@pytest.mark.parametrize("text", ["-", "0-4294967296", "4294967296", "1-", "", ",", "a"])
def test_seed_texts_the_sweep_refuses_are_refused_by_the_schema(text):
    assert not SWEEP_SEEDS.is_valid(text)


@settings(deadline=None, max_examples=200)
@given(st.lists(st.one_of(st.integers(-2, 2**32 + 1), st.floats(-2.0, 2.0**32 + 1.0)),
                min_size=0, max_size=4))
def test_a_seeds_array_the_schema_takes_the_sweep_takes(tmp_path_factory, seeds):
    path = tmp_path_factory.mktemp("seeds") / "s.toml"
    path.write_text(f"[sweep]\nseeds = [{', '.join(repr(v) for v in seeds)}]\n")
    schema_ok = SWEEP_SEEDS.is_valid(seeds)
    try:
        load_sweep_file(path)
        loaded = True
    except UserInputError:
        loaded = False
    assert schema_ok == loaded, seeds
