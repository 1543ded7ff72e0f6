"""One link topology (``scenario.Topology``): resolved from ``link.mode``,
``transmitter.steering``, ``receiver.mount`` and ``link.pointing`` for every combination the
schema allows, each field as documented and as the world builds it; and no mode string is
compared outside the module that defines its choices (read with ``ast``, as
tests/test_architecture.py reads imports)."""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest
from helpers import run, scenario

from uwoc_mj import runner
from uwoc_mj.errors import UserInputError
from uwoc_mj.optics.chains import GAIN_CONTROLS
from uwoc_mj.optics.detectors import DETECTORS
from uwoc_mj.scenario import (
    LINK_MODES,
    MOUNTS,
    POINTING_LIGHTS,
    STEERINGS,
    Topology,
    resolve_topology,
)
from uwoc_mj.sim.world import World
from uwoc_mj.tracking.fading import FADING_MODES, fading_mode

PACKAGE = Path(__file__).resolve().parent.parent / "uwoc_mj"

COMBINATIONS = list(itertools.product(LINK_MODES, STEERINGS, MOUNTS, POINTING_LIGHTS))


def _refused(mode: str, steering: str, pointing: str) -> bool:
    """docs/duplex.md: a steered transmitter on a one-way link has no beam from the receiver
    to point on, so it needs the beacon."""
    return mode == "one_way" and steering == "gimbal" and pointing == "beam"


def _scenario(mode, steering, mount, pointing):
    return scenario(duration_s=0.2, link={"mode": mode, "pointing": pointing},
                    transmitter={"steering": steering}, receiver={"mount": mount})


def test_the_combinations_cover_the_schema():
    assert len(COMBINATIONS) == 16
    assert sum(not _refused(m, s, p) for m, s, _, p in COMBINATIONS) == 14


@pytest.mark.parametrize("mode,steering,mount,pointing", COMBINATIONS)
def test_each_field_means_what_its_settings_say(mode, steering, mount, pointing):
    if _refused(mode, steering, pointing):
        with pytest.raises(UserInputError, match="link.pointing"):
            _scenario(mode, steering, mount, pointing)
        return
    s = _scenario(mode, steering, mount, pointing)
    t = s.topology
    assert t is resolve_topology(mode, steering, mount, pointing)  # resolved once
    duplex, steered = mode == "duplex", steering == "gimbal"
    assert t == Topology(duplex=duplex, tx_steered=steered, rx_floating=mount == "floating",
                         has_transceiver=steered or duplex,
                         uses_beacons=(steered or duplex) and pointing == "beacon")
    # ... and as the world builds it: a detector on the transmitter with a transceiver, a
    # gimbal with a steered beam, a free receiver base when floating.
    world = World(s)
    m = world.model
    assert (m.site("tx_photodiode") is not None if t.has_transceiver
            else "tx_photodiode" not in [m.site(i).name for i in range(m.nsite)])
    assert (world.tx_gimbal is not None) == t.tx_steered
    assert ("rx_free" in [m.joint(i).name for i in range(m.njnt)]) == t.rx_floating


def test_a_setting_outside_its_choices_is_named():
    with pytest.raises(ValueError, match="link.mode"):
        resolve_topology(mode="triplex")
    with pytest.raises(ValueError, match="estimator.fading"):
        fading_mode("guessed")


@pytest.mark.parametrize("mode", FADING_MODES)
def test_the_fading_modes_mean_what_they_say(mode):
    assert fading_mode(mode).told == (mode == "oracle")
    assert fading_mode(mode).estimated == (mode == "estimated")


def test_the_summary_reads_the_recorded_modes():
    """runner.summary reads metrics.json's ``estimator_fading`` and ``transmitter_steering``
    through fading_mode and the topology: ORACLE only for a told filter, a tracker without
    the setting (None, or a name of its own) is not told; the beam steered only by a gimbal."""
    _, r = run(duration_s=0.2)
    values = r.metrics()
    for mode, told in [(m, m == "oracle") for m in FADING_MODES] + [(None, False), ("own", False)]:
        text = runner.summary({**values, "estimator_fading": mode}, Path("out"))
        assert ("ORACLE" in text) == told, mode
    for steering in STEERINGS:
        text = runner.summary({**values, "transmitter_steering": steering}, Path("out"))
        assert ("steered by its gimbal" in text) == (steering == "gimbal")


# ---------------------------------------------------------------- no mode string compared

#: Each mode vocabulary and the module that defines its choices: the only module that may
#: compare one of its names.
VOCABULARIES = {
    "uwoc_mj.scenario": (*LINK_MODES, *STEERINGS, *MOUNTS, *POINTING_LIGHTS),
    "uwoc_mj.tracking.fading": FADING_MODES,
    "uwoc_mj.optics.detectors": tuple(DETECTORS),
}
#: Other settings' choices that share a name with those ("fixed" is a gain control too): the
#: module defining them may compare that name for its own setting.
SHARED = {"uwoc_mj.optics.chains": GAIN_CONTROLS}
OWNERS: dict[str, set[str]] = {}
for _module, _names in VOCABULARIES.items():
    for _name in _names:
        OWNERS.setdefault(_name, set()).add(_module)
for _module, _names in SHARED.items():
    for _name in set(_names) & set(OWNERS):
        OWNERS[_name].add(_module)


def _strings(node: ast.AST) -> list[str]:
    """The string constants a comparison operand is or holds (a tuple, list or set of them)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return [s for element in node.elts for s in _strings(element)]
    return []


def compared_mode_strings(text: str) -> list[tuple[int, str]]:
    """(line, name) of each mode name compared (==, !=, in, not in, or a ``match`` case)."""
    found = []
    for node in ast.walk(ast.parse(text)):
        operands = []
        if isinstance(node, ast.Compare) and any(
                isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) for op in node.ops):
            operands = [node.left, *node.comparators]
        elif isinstance(node, ast.MatchValue):
            operands = [node.value]
        found += [(node.lineno, s) for o in operands for s in _strings(o) if s in OWNERS]
    return found


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_the_scanner_sees_each_form():
    text = ('a == "duplex"\nb != "gimbal"\nc in ("pin", "apd")\nd not in {"oracle"}\n'
            'match e:\n    case "floating":\n        pass\nf == "lqr"\ng = "beacon"\n')
    assert compared_mode_strings(text) == [
        (1, "duplex"), (2, "gimbal"), (3, "pin"), (3, "apd"), (4, "oracle"), (6, "floating")]


def test_no_mode_string_is_compared_outside_the_module_that_defines_its_choices():
    strays = [f"{_module(path)}:{line}: {name!r} (decided in {sorted(OWNERS[name])})"
              for path in sorted(PACKAGE.rglob("*.py"))
              for line, name in compared_mode_strings(path.read_text())
              if _module(path) not in OWNERS[name]]
    assert not strays, "ask scenario.Topology or tracking.fading.fading_mode:\n" + "\n".join(
        strays)


@pytest.mark.parametrize("key, value", [("initial_pan_deg", 8.0), ("initial_tilt_deg", -3.0)])
def test_a_fixed_beam_refuses_the_transmitter_gimbals_start_angles(key, value):
    """A fixed beam has no gimbal to start turned away: the angle set away from 0 is
    refused, naming it and the setting that uses it (before, initial_pan_deg = 8 left the
    beam on the receiver, 0 deg off, without a word). Its servo settings may stay unused."""
    table = {key: value}
    with pytest.raises(UserInputError, match=rf'transmitter\.{key}: expected only with '
                       r'transmitter\.steering = "gimbal" or link\.mode = "duplex"'):
        scenario(transmitter=table)
    for used in ({"transmitter": {"steering": "gimbal"} | table},
                 {"transmitter": table, "link": {"mode": "duplex"}}):
        scenario(**used)  # where the gimbal exists the key is its own
    assert scenario(transmitter={"initial_pan_deg": 0.0}).transmitter.initial_pan_deg == 0.0
    assert scenario(transmitter={"gimbal": {"backlash_deg": 0.0}}).transmitter.gimbal
