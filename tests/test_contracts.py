"""Every family's interface is written down and checked when a kind registers, and every
registered kind of every registry keeps it.

The contracts are docs/architecture.md's: a ``typing.Protocol`` or an abstract base per
family, named on its registry (``Registry.contract``); registration refuses a class that
lacks a member, naming the kind and the members, and a kind's ``Config`` that does not derive
from the family's config base; registering the same definition again is harmless.

:func:`test_every_registered_kind_runs_round_trips_and_validates` runs over every kind of
every registry the scenario has (found by walking the scenario's fields, as dm_control's
suite tests run over every task): a kind is tested by being registered.
"""

import inspect
import math
import tomllib
from dataclasses import dataclass

import jsonschema
import numpy as np
import pytest
from helpers import scenario

from uwoc_mj import scenario as sc
from uwoc_mj.config import Registry, contract_members, load_plugins, param
from uwoc_mj.motion.drift import DRIFTS
from uwoc_mj.motion.vehicles import VEHICLES
from uwoc_mj.optics.beams import BEAMS, Beam
from uwoc_mj.optics.chains import CHAINS
from uwoc_mj.optics.detectors import DETECTORS
from uwoc_mj.optics.receivers import RECEIVERS
from uwoc_mj.runner import Run
from uwoc_mj.tracking.control import (
    CONTROLLERS,
    Controller,
    ControllerConfig,
    StateFeedback,
)
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerKind
from uwoc_mj.tracking.trackers import TRACKERS as ALL_TRACKERS

REGISTRIES = {"beam": BEAMS, "receiver": RECEIVERS, "chain": CHAINS, "detector": DETECTORS,
              "drift": DRIFTS, "vehicle": VEHICLES, "tracker": ALL_TRACKERS,
              "controller": CONTROLLERS}


class Still(TrackerKind):
    """A toy tracker with every member of the contract."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        pass

    def __init__(self, n_axes=1):
        self.n_axes = n_axes
        self.reset()

    @classmethod
    def from_config(cls, config, context):
        return cls(context.n_axes)

    def reset(self):
        self.x, self.nis = np.zeros(3), math.nan

    def scan_deg(self, k):
        return 0.0, 0.0

    def step(self, reading, u_prev):
        return self.x

    def coast(self, u_prev, gimbal_rate_deg=None):
        return self.x

    def axis_view(self, x, axis=0):
        return x

    def controller_indices(self):
        return (1, 2)

    def axis_model(self):
        return np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])


@pytest.fixture
def registered():
    """Kinds a test registers, removed again afterwards: [(registry, name), ...]."""
    names = []
    yield names
    for registry, name in names:
        if name in registry:
            registry.unregister(name)


@pytest.mark.parametrize("family", sorted(REGISTRIES))
def test_every_family_writes_its_interface_down(family):
    registry = REGISTRIES[family]
    assert registry.contract is not None, family
    on_class, _ = contract_members(registry.contract)
    assert "Config" in on_class
    for name in registry.names():  # and every shipped kind keeps it
        assert registry.problems(name, registry[name]) == [], (family, name)


def _documented_attributes(contract: type) -> set[str]:
    """Names of the contract's attributes that a ``#:`` comment above them documents (one
    comment may document a block of lines up to the next blank line)."""
    found, documented = set(), False
    for line in inspect.getsource(contract).splitlines():
        text = line.strip()
        if text.startswith("#:"):
            documented = True
        elif not text or text.startswith(("def ", "@", "class ")):
            documented = False
        elif documented:
            found.add(text.split(":")[0].split("=")[0].strip())
    return found


@pytest.mark.parametrize("family", sorted(REGISTRIES))
def test_every_member_of_every_contract_is_documented(family):
    contract = REGISTRIES[family].contract
    on_class, on_object = contract_members(contract)
    optional = set(getattr(contract, "__optional__", ()))
    attributes = _documented_attributes(contract)
    for name in (*on_class, *on_object, *optional):
        value = next((base.__dict__[name] for base in contract.__mro__
                      if name in base.__dict__), None)
        function = getattr(value, "__func__", None) or getattr(value, "fget", None) or value
        if callable(function) and not isinstance(function, type):
            assert (function.__doc__ or "").strip(), f"{contract.__name__}.{name}"
        else:
            assert name in attributes or any(
                name in _documented_attributes(base) for base in contract.__mro__[1:]
                if base.__module__.startswith("uwoc_mj")), f"{contract.__name__}.{name}"


def test_a_tracker_without_coast_is_refused_when_it_registers(registered):
    class NoCoast(TrackerKind):
        """A tracker that forgot to coast."""

        @dataclass(frozen=True)
        class Config(TrackerConfig):
            pass

        from_config = Still.from_config
        reset, scan_deg, step = Still.reset, Still.scan_deg, Still.step
        axis_view, axis_model = Still.axis_view, Still.axis_model
        controller_indices = Still.controller_indices

    with pytest.raises(TypeError, match=r"^estimator kind 'no_coast': NoCoast lacks coast "
                                        r"\(the interface is uwoc_mj.tracking.registry."
                                        r"TrackerContract\)$"):
        TRACKERS.register("no_coast")(NoCoast)
    assert "no_coast" not in TRACKERS

    class Blind:
        """A tracker written without TrackerKind, and without coast."""

        @dataclass(frozen=True)
        class Config(TrackerConfig):
            pass

        from_config = Still.from_config
        reset, scan_deg, step = Still.reset, Still.scan_deg, Still.step
        axis_view, axis_model = Still.axis_view, Still.axis_model
        controller_indices = Still.controller_indices

    with pytest.raises(TypeError) as error:
        TRACKERS.register("blind")(Blind)
    message = str(error.value)
    assert message.startswith("estimator kind 'blind': Blind lacks ")
    for member in ("coast", "reads_qpd", "default_lqr_r", "first_light_periods"):
        assert member in message
    assert "from_config" not in message and "TrackerContract" in message
    assert "blind" not in TRACKERS


def test_a_controller_whose_config_is_not_a_controller_config_is_refused(registered):
    class Loose:
        """A controller whose Config forgot the control period."""

        @dataclass(frozen=True)
        class Config:
            gain: float = param(0.1, lo=0.0, hi=1.0, doc="gain")

        @staticmethod
        def from_config(config, plant):
            return StateFeedback((config.gain, 0.0))

    with pytest.raises(TypeError, match=r"controller kind 'loose': Loose.Config must derive "
                                        r"from uwoc_mj.tracking.control.ControllerConfig"):
        CONTROLLERS.register("loose")(Loose)
    assert "loose" not in CONTROLLERS

    class Tight(Loose):
        """The same with its period."""

        @dataclass(frozen=True)
        class Config(ControllerConfig):
            gain: float = param(0.1, lo=0.0, hi=1.0, doc="gain")

    CONTROLLERS.register("tight")(Tight)
    registered.append((CONTROLLERS, "tight"))
    assert CONTROLLERS["tight"] is Tight


def test_a_beam_that_leaves_its_pattern_abstract_is_refused(registered):
    class Dim(Beam):
        """A beam without a pattern."""

        @dataclass(frozen=True)
        class Config:
            pass

        on_axis_intensity_w_sr = 1.0
        drawn_half_angle_rad = 0.1

    with pytest.raises(TypeError, match=r"beam kind 'dim': Dim leaves pattern abstract "
                                        r"\(the interface is uwoc_mj.optics.beams.Beam\)"):
        BEAMS.register("dim")(Dim)
    assert "dim" not in BEAMS


SOURCE = '''
from dataclasses import dataclass
from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig
from test_contracts import Still


@TRACKERS.register("cell")
class Cell(Still):
    """A tracker defined in a notebook cell."""

    @dataclass(frozen=True)
    class Config(TrackerConfig):
        pass
'''


def test_registering_the_same_definition_again_is_harmless(registered):
    namespace_1, namespace_2 = {"__name__": "notebook"}, {"__name__": "notebook"}
    exec(compile(SOURCE, "<cell>", "exec"), namespace_1)  # the cell, run
    registered.append((TRACKERS, "cell"))
    exec(compile(SOURCE, "<cell>", "exec"), namespace_2)  # and run again
    first, second = namespace_1["Cell"], namespace_2["Cell"]
    assert first is not second and TRACKERS["cell"] is second  # the new definition wins
    assert second.kind == "cell" and second.Config.kind == "cell"
    TRACKERS.register("cell")(second)  # the same object again: nothing happens

    class Cell(Still):  # another class of that name, defined elsewhere: refused
        """Not the cell's."""

        @dataclass(frozen=True)
        class Config(TrackerConfig):
            pass

    with pytest.raises(ValueError, match=r"estimator kind 'cell' is registered already "
                                         r"\(notebook.Cell\)"):
        TRACKERS.register("cell")(Cell)


# --------------------------------------------------------------------------- every kind


load_plugins()  # installed plugins' kinds are tested like the package's
KIND_KEYS = sc.kind_keys()
CASES = [(key, name) for key, registry in KIND_KEYS for name in registry.names()]
#: A short run: ten control periods of the default 0.1 s.
DURATION_S = 1.0
VALIDATOR = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine(
        "integer", lambda checker, v: isinstance(v, int) and not isinstance(v, bool)))(
    sc.json_schema())


def test_the_walk_finds_every_registry_of_the_package():
    found = {id(registry) for _, registry in KIND_KEYS}
    assert {id(r) for r in REGISTRIES.values()} <= found
    assert {id(r) for r in Registry.instances} == found  # no registry outside the scenario


#: What a kind in a slot needs of the rest of the scenario: a receiver rides a vehicle only
#: when it floats.
SLOT_NEEDS = {"receiver.vehicle": {"receiver.mount": "floating"}}


def _needs(key: str, cls: type) -> dict:
    """What else a kind needs of the scenario, asked of the kind (never its name): its
    ``example`` keys if its defaults cannot run alone; a tracker that reads a quadrant
    detector's differences, receiver optics that have them."""
    table = key.rpartition(".")[0]  # where the kind's keys sit (its table, or beside its name)
    needs = {f"{table}.{k}": v for k, v in getattr(cls, "example", {}).items()}
    if getattr(cls, "reads_qpd", False):
        needs["receiver.optics"] = next(n for n in RECEIVERS.names()
                                        if RECEIVERS[n].has_quadrants)
    if cls is not dict(KIND_KEYS)[key][_default_kind(key)]:
        needs.update(SLOT_NEEDS.get(key, {}))
    return needs


def _default_kind(key: str) -> str:
    return type(sc.kind_at(sc.Scenario(), key)).kind


def _built(root, cls: type, depth: int = 4) -> list:
    """Objects of exactly ``cls`` reachable from ``root`` through the package's objects."""
    found, seen, layer = [], set(), [root]
    for _ in range(depth):
        nxt = []
        for obj in layer:
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            if type(obj) is cls:
                found.append(obj)
            if isinstance(obj, (list, tuple)):
                nxt.extend(obj)
            elif type(obj).__module__.startswith("uwoc_mj") and hasattr(obj, "__dict__"):
                nxt.extend(vars(obj).values())
        layer = nxt
    return found


@pytest.mark.parametrize(("key", "name"), CASES, ids=[f"{k}={n}" for k, n in CASES])
def test_every_registered_kind_runs_round_trips_and_validates(key, name):
    registry = dict(KIND_KEYS)[key]
    cls = registry[name]
    s = scenario(duration_s=DURATION_S).with_({key: name, **_needs(key, cls)})
    assert type(sc.kind_at(s, key)) is cls.Config  # built from its default config
    # Its configuration round-trips through TOML and validates against the JSON Schema.
    text = sc.dumps(s)
    table = tomllib.loads(text)
    assert sc.from_dict(table, "<again>") == s.resolved()
    assert list(VALIDATOR.iter_errors(table)) == []
    assert list(VALIDATOR.iter_errors(sc.to_dict(s))) == []
    # It runs a short scenario, every period's row finite where the loop writes it.
    run = Run(s)
    trace = run.simulate()
    assert len(trace.column("t_s")) == round(DURATION_S / s.controller.period_s)
    for column in ("d_m", "v_d", "x1_hat", "u"):
        assert np.all(np.isfinite(trace.column(column))), column
    assert run.metrics()["sim_time_s"] == pytest.approx(DURATION_S)
    # The objects it built have the contract's instance members.
    if contract_members(registry.contract)[1]:
        objects = _built(run.loop, cls)
        assert objects, f"no {cls.__name__} in the run"
        for obj in objects:
            assert registry.missing_on(obj) == [], (key, name)
    if registry is CONTROLLERS:
        for controller in run.loop.receiver.pointing.controllers:
            assert all(hasattr(controller, m) for m in contract_members(Controller)[0])



def test_every_hook_the_supervisor_asks_of_its_tracker_is_named_by_the_contract():
    """Each ``getattr(tracker, "name", ...)`` in tracking/supervisor.py and the registry's
    held-still predicate it calls (the hooks a kind may offer) is a member of
    TrackerContract, required or optional, so a user's kind can learn of it from the
    contract."""
    import ast

    from uwoc_mj.tracking import registry, supervisor

    sources = (supervisor, registry.control_holds_still, registry.gimbals_held)
    asked = {node.args[1].value for source in sources
             for node in ast.walk(ast.parse(inspect.getsource(source)))
             if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "getattr"
             and ast.unparse(node.args[0]) in ("tracker", "self.tracker")
             and isinstance(node.args[1], ast.Constant)}
    contract = registry.TrackerContract
    on_class, on_object = contract_members(contract)
    named = {*on_class, *on_object, *contract.__optional__}
    assert {"first_light_scan_deg", "holds_still", "scan_key"} <= asked
    assert asked - named == set()
