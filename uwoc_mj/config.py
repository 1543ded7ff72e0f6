"""Configuration: typed fields with ranges, registries of kinds, TOML in and out.

The ground the scenario schema is made of; it knows no physics.

- :func:`param` declares a field of a frozen config dataclass with its default, range (``lo``,
  ``hi``, ``lo_open``), choices, unit-carrying name and one-line doc. :func:`build` makes the
  dataclass from a TOML table, checking every value (unknown keys with the nearest valid name,
  wrong types, out of range, not finite), and raises :class:`~uwoc_mj.errors.UserInputError`
  naming the source and the dotted key.
- A :class:`Registry` holds one family of alternatives (beams, receivers, trackers, ...): each
  kind is a class registered under its name, with its own ``Config`` dataclass. A field made
  with :func:`kind_param` holds the config of one kind of a family. A file writes a kind one
  way: the key that names it, and the kind's keys beside it, either in the parent's table
  (``[receiver] optics = "lens"``, ``focal_length_m = 0.03``) or in a table of the field's
  own (``[transmitter.drift] kind = "sway"``, ``period_s = 15.0``). A key of another kind is
  an error naming the kind it belongs to; a table named after a kind (the spelling files
  once used) is an error saying where its keys go.
- :func:`layout` is the one description of the configuration tree: each field of a config
  class as a file writes it. Reading (:func:`build`), writing (:func:`to_table`, TOML that
  :func:`build` reads to the same object), dotted changes (:func:`set_dotted`), the
  documented key table (:func:`leaves`, :func:`reference_rows`) and the JSON Schema
  (:func:`json_schema`) all follow it.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import math
import re
import tomllib
import types
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uwoc_mj.errors import UserInputError

# --------------------------------------------------------------------------- fields


def param(default, *, lo=None, hi=None, lo_open: bool = False, choices=None, doc: str = "",
          nonempty: bool = False, unset: str = "", hint=None):
    """A config field: its default, range (``lo``/``hi`` inclusive unless ``lo_open``),
    choices and doc. A ``None`` default means "filled in when the scenario is resolved";
    ``unset`` says with what (for the docs). ``hint``: for a string outside ``choices``, a
    function of the value written giving what the error adds ("" for nothing), as
    ``water.preset``'s for a Jerlov type."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "doc": doc,
            "nonempty": nonempty, "unset": unset, "hint": hint}
    if isinstance(default, (dict, list)) or dataclasses.is_dataclass(default):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


class Invalid(ValueError):
    """Raised by a config's ``validate()``: ``key`` (one of its fields) holds a value that
    cannot work; ``expected`` says what was expected and what it got."""

    def __init__(self, key: str, expected: str) -> None:
        super().__init__(f"{key}: {expected}")
        self.key, self.expected = key, expected


# --------------------------------------------------------------------------- registries


def contract_members(contract: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(class members, instance members) that ``contract`` names, required ones only.

    A contract is a class (a ``typing.Protocol``) whose body names every member of a family's
    interface and documents it: methods, properties, class methods and ``ClassVar``
    annotations are members of the kind's class, checked when a kind registers; plain
    annotations (``x: np.ndarray``) are attributes of a built object, checked on one
    (:meth:`Registry.missing_on`). Names in the contract's ``__optional__`` are documented but
    not required; names starting with ``_`` are not members.
    """
    optional = set(getattr(contract, "__optional__", ()))
    on_class: dict[str, None] = {}
    on_object: dict[str, None] = {}
    for base in reversed(contract.__mro__):
        if base in (object, typing.Protocol, typing.Generic):
            continue
        hints = base.__dict__.get("__annotations__", {})
        for name, hint in hints.items():
            if name.startswith("_") or name in optional:
                continue
            text = hint if isinstance(hint, str) else repr(hint)
            classvar = text.startswith(("ClassVar", "typing.ClassVar"))
            (on_class if classvar else on_object)[name] = None
        for name in base.__dict__:
            if not name.startswith("_") and name not in hints and name not in optional:
                on_class[name] = None
    return tuple(on_class), tuple(on_object)


def _same_definition(a: type, b: type) -> bool:
    """Whether two classes are one definition run twice (a notebook cell run again)."""
    return (a.__module__, a.__qualname__) == (b.__module__, b.__qualname__)


class Registry:
    """One family of kinds: a name looks up a class; the class carries its ``Config``.

    ``@REGISTRY.register("name")`` above a class registers it. The class must have a
    ``Config`` attribute, a frozen dataclass of :func:`param` fields (its own class, not one
    shared with another kind: ``class Config(Other.Config): ...`` subclasses are fine), and a
    docstring whose first line says what the kind is. Registration sets ``cls.kind`` and
    ``cls.Config.kind`` to the name. How a kind is built from its config is the family's own
    business (each family's module documents it).

    The family's written interface is ``contract`` (:func:`contract_members`): registration
    refuses a class that lacks one of its class members, or leaves one of them abstract,
    naming the kind and every missing member; ``config_base``, if set, is the class every
    kind's ``Config`` derives from (the keys the family's users read of every kind).
    Registering the same definition again (same module and qualified name, even a new class
    object: a notebook cell run again) replaces the old one; another class under a taken name
    is refused. A kind whose defaults cannot run alone (a path drift needs its waypoints) says
    what can in ``example``, a dict of its own keys (``tests/test_contracts.py`` runs every
    registered kind with them).
    """

    #: Every registry made, in the order made (the contract test runs over them all).
    instances: typing.ClassVar[list[Registry]] = []

    def __init__(self, family: str, doc: str = "", *, contract: type | None = None,
                 config_base: type | None = None) -> None:
        self.family, self.doc = family, doc
        self.contract, self.config_base = contract, config_base
        self._kinds: dict[str, type] = {}
        self._plugins: dict[str, Plugin] = {}
        Registry.instances.append(self)

    def problems(self, name: str, cls: type) -> list[str]:
        """What ``cls`` lacks to be kind ``name`` of this family (empty: nothing)."""
        found = []
        config = getattr(cls, "Config", None)
        if config is None or not dataclasses.is_dataclass(config):
            found.append(f"{cls.__name__} needs a Config dataclass")
        elif self.config_base is not None and not issubclass(config, self.config_base):
            base = self.config_base
            found.append(f"{cls.__name__}.Config must derive from {base.__module__}."
                         f"{base.__qualname__} (the keys every {self.family} has)")
        if self.contract is not None:
            on_class, _ = contract_members(self.contract)
            missing = [m for m in on_class if m != "Config" and not hasattr(cls, m)]
            abstract = sorted(set(getattr(cls, "__abstractmethods__", ())) & set(on_class))
            where = f"{self.contract.__module__}.{self.contract.__qualname__}"
            if missing:
                found.append(f"{cls.__name__} lacks {', '.join(missing)} (the interface is "
                             f"{where})")
            if abstract:
                found.append(f"{cls.__name__} leaves {', '.join(abstract)} abstract (the "
                             f"interface is {where})")
        return found

    def missing_on(self, obj: Any) -> list[str]:
        """The contract's instance members that a built object of a kind lacks."""
        if self.contract is None:
            return []
        return [m for m in contract_members(self.contract)[1] if not hasattr(obj, m)]

    def register(self, name: str) -> Callable[[type], type]:
        def add(cls: type) -> type:
            old = self._kinds.get(name)
            if old is not None and old is not cls and not _same_definition(old, cls):
                raise ValueError(f"{self.family} kind {name!r} is registered already "
                                 f"({old.__module__}.{old.__qualname__})")
            found = self.problems(name, cls)
            if found:
                raise TypeError(f"{self.family} kind {name!r}: " + "; ".join(found))
            config = cls.Config
            owner = config.__dict__.get("kind")
            if owner is not None and owner != name:
                raise TypeError(f"{self.family} kind {name!r}: {cls.__name__}.Config is "
                                f"already kind {owner!r}'s; give it a Config of its own")
            cls.kind = name
            config.kind = name
            self._kinds[name] = cls
            if _loading:
                self._plugins[name] = _loading[-1]
            return cls
        return add

    def plugin(self, name: str) -> Plugin | None:
        """The installed plugin that registered kind ``name`` (None: the package or a module
        the user imported): the one whose entry point was loading then, or whose entry
        point's module (or a module under it) defines the class (imported before)."""
        found = self._plugins.get(name)
        if found is None and name in self._kinds:
            module = self._kinds[name].__module__
            for prefix, plugin in _plugin_modules.items():
                if module == prefix or module.startswith(prefix + "."):
                    return plugin
        return found

    def unregister(self, name: str) -> None:
        """Remove a kind (for tests that register toys)."""
        cls = self._kinds.pop(name)
        self._plugins.pop(name, None)
        for owner in (cls, cls.Config):
            if owner.__dict__.get("kind") == name:
                del owner.kind

    def __getitem__(self, name: str) -> type:
        try:
            return self._kinds[name]
        except KeyError:
            raise KeyError(f"{self.family} kind {name!r} is not registered (kinds: "
                           f"{', '.join(self._kinds)})") from None

    def __contains__(self, name: object) -> bool:
        return name in self._kinds

    def __iter__(self) -> Iterator[str]:
        return iter(self._kinds)

    def names(self) -> tuple[str, ...]:
        return tuple(self._kinds)

    def config(self, name: str) -> type:
        """The ``Config`` class of kind ``name``."""
        return self[name].Config

    def of(self, config: Any) -> type:
        """The kind class that ``config`` (an instance of one of the kinds' Configs) is for."""
        return self[type(config).kind]

    def summary(self, name: str) -> str:
        """The first line of kind ``name``'s docstring."""
        doc = (self[name].__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""


# --------------------------------------------------------------------------- plugins

#: The entry-point group of a package's kinds: each entry point names a module whose import
#: registers them (``[project.entry-points."uwoc_mj.kinds"]`` in its pyproject.toml).
PLUGIN_GROUP = "uwoc_mj.kinds"


class Plugin(typing.NamedTuple):
    """An installed distribution that provides kinds: its name and version."""

    distribution: str
    version: str


_loading: list[Plugin] = []  # the plugin whose entry point is being imported
_loaded: dict[str, Plugin] | None = None
_plugin_modules: dict[str, Plugin] = {}  # entry point module -> its plugin


def load_plugins() -> dict[str, Plugin]:
    """Import every installed plugin's kinds, once; {distribution: Plugin}.

    Every place that reads a scenario calls it (the library, each command, sweep workers),
    so a kind from a user's package is a name away wherever uwoc-mj runs. A plugin that
    fails to import or to register its kinds raises :class:`UserInputError` naming it (and is
    tried again on the next call)."""
    global _loaded
    if _loaded is not None:
        return _loaded
    from importlib.metadata import entry_points

    found: dict[str, Plugin] = {}
    for point in sorted(entry_points(group=PLUGIN_GROUP), key=lambda p: (p.value, p.name)):
        dist = point.dist
        plugin = Plugin(dist.name if dist else point.value, dist.version if dist else "")
        _loading.append(plugin)
        try:
            point.load()
        except Exception as error:  # any failure of a user's package is named, not raised
            raise UserInputError(
                f"plugin {plugin.distribution} {plugin.version}: its entry point "
                f"{point.name} = {point.value!r} (group {PLUGIN_GROUP}) failed to load its "
                f"kinds: {type(error).__name__}: {error}") from error
        finally:
            _loading.pop()
        found[plugin.distribution] = plugin
        _plugin_modules[point.module] = plugin
    _loaded = found
    return found


def kind_param(registry: Registry, default: str, *, table: bool = False, doc: str = ""):
    """A field holding the config of one kind of ``registry`` (``default`` when not given).

    ``table=False``: the field's name is the key that names the kind in the parent's table,
    and the kind's keys sit beside it (``[receiver] optics = "lens"``, ``focal_length_m =
    ...``). ``table=True``: the field is a table of its own whose ``kind`` key names the kind,
    its keys beside it (``[transmitter.drift] kind = "sway"``, ``period_s = ...``).
    """
    meta = {"registry": registry, "default_kind": default, "table": table, "doc": doc}
    return field(default_factory=lambda: registry.config(default)(), metadata=meta)


def is_kind_field(f: dataclasses.Field) -> bool:
    return "registry" in f.metadata


#: The key that names the kind in a kind's own table.
KIND_KEY = "kind"


# --------------------------------------------------------------------------- the tree


@dataclass(frozen=True)
class Entry:
    """One field of a config class as a file writes it, in one of four forms:

    - ``"value"``: a key holding a value (a number, a string, an array; or an optional table,
      ``Config | None``, that :func:`convert` builds);
    - ``"table"``: a sub-table read as the dataclass ``typ``;
    - ``"tables"``: an array of tables, each read as the dataclass ``element``;
    - ``"kind"``: the config of one kind of ``registry``, named by ``kind_key``: in the
      parent's table with the kind's keys beside it (``inline``), or in a table of its own.
    """

    name: str
    form: str
    typ: Any
    meta: dict
    default: Any
    element: Any = None

    @property
    def registry(self) -> Registry:
        return self.meta["registry"]

    @property
    def inline(self) -> bool:
        return not self.meta["table"]

    @property
    def kind_key(self) -> str:
        return self.name if self.inline else KIND_KEY

    @property
    def default_kind(self) -> str:
        return self.meta["default_kind"]

    def table_of(self, prefix: str) -> str:
        """The dotted table that holds a kind's keys, for a parent table at ``prefix``."""
        return prefix if self.inline else _dotted(prefix, self.name)


@functools.cache
def layout(cls) -> tuple[Entry, ...]:
    """The fields of config class ``cls`` as a file writes them, in declaration order."""
    hints = _hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        typ = hints[f.name]
        element = None
        if is_kind_field(f):
            form = "kind"
        elif _is_table_array(typ):
            form, element = "tables", typing.get_args(typ)[0]
        elif dataclasses.is_dataclass(typ):
            form = "table"
        else:
            form = "value"
        out.append(Entry(f.name, form, typ, dict(f.metadata), _default(f), element))
    return tuple(out)


@functools.cache
def _hints(cls) -> dict:
    """The class's resolved type hints (read only: shared by every call), resolved once."""
    return typing.get_type_hints(cls)


def _is_table_array(typ) -> bool:
    if typing.get_origin(typ) is not tuple:
        return False
    args = typing.get_args(typ)
    return len(args) == 2 and args[1] is Ellipsis and dataclasses.is_dataclass(args[0])


def _default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def family(registry: Registry) -> dict[str, dict[str, Entry]]:
    """Every key of every kind of a family, in the kinds' order: key -> {kind: its entry}."""
    keys: dict[str, dict[str, Entry]] = {}
    for name in registry:
        for e in layout(registry.config(name)):
            keys.setdefault(e.name, {})[name] = e
    return keys


def _dotted(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


# --------------------------------------------------------------------------- reading


def type_name(typ) -> str:
    origin = typing.get_origin(typ)
    if origin is tuple:
        args = typing.get_args(typ)
        if len(args) == 2 and args[1] is Ellipsis:
            return "an array of tables" if dataclasses.is_dataclass(args[0]) else "an array"
        return f"an array of {len(args)} numbers"
    if dataclasses.is_dataclass(typ):
        return "a table"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(
        typ, str(typ))


#: A key's unit from its name's last words: (the unit as written, its size in SI units).
_KEY_UNITS = (("_rad_s", "rad/s", 1.0), ("_n_s_m", "N s/m", 1.0), ("_n_m", "N/m", 1.0),
              ("_per_m", "/m", 1.0), ("_v_a", "V/A", 1.0), ("_a_w", "A/W", 1.0),
              ("_w_m2", "W/m^2", 1.0), ("_v_m2", "V m^2", 1.0), ("_m_s", "m/s", 1.0),
              ("_n_m_rad", "N m/rad", 1.0), ("_n_m_s_rad", "N m s/rad", 1.0),
              ("_urad", "urad", 1e-6), ("_nm", "nm", 1e-9), ("_pf", "pF", 1e-12),
              ("_bps", "b/s", 1.0), ("_hz", "Hz", 1.0), ("_ohm", "Ohm", 1.0),
              ("_deg", "deg", 1.0), ("_w", "W", 1.0), ("_m", "m", 1.0), ("_s", "s", 1.0),
              ("_v", "V", 1.0), ("_a", "A", 1.0), ("_k", "K", 1.0), ("_n", "N", 1.0))
#: The one-letter unit suffixes that are also the names' symbols (n a count or a noise, k an
#: index or a gain, a a coefficient, v a velocity): a key ending in one is hinted with the
#: unit only where :data:`_LETTER_UNIT_KEYS` names it, so a user's kind's ``window_n`` or
#: ``gain_k`` is not told its unit is newtons or kelvin.
_LETTER_UNITS = ("_n", "_k", "_a", "_v")
#: The keys whose last one-letter word is their unit (the schema's, each checked against its
#: doc: ``tests/test_config_unit_hint.py``): ``sigma_n`` is the random walk's force, in N.
_LETTER_UNIT_KEYS = frozenset({
    "max_thrust_n", "sigma_n", "temperature_k", "dark_current_a", "adc_full_scale_v",
    "amplifier_swing_v", "min_signal_v"})
#: The base units a value written with its unit may carry, by the key unit they measure
#: (a compound unit only as written whole).
_BASES = {"m/s": ("m/s",), "nm": ("m",), "pF": ("F",), "b/s": ("b/s", "bps", "bit/s"),
          "Hz": ("Hz",), "Ohm": ("Ohm", "ohm", "Ω"), "deg": ("deg", "°"), "W": ("W",),
          "m": ("m",), "s": ("s",), "V": ("V",), "A": ("A",), "K": ("K",), "N": ("N",),
          "urad": ("rad",), "rad/s": ("rad/s",), "N s/m": ("Ns/m",), "N/m": ("N/m",),
          "/m": ("/m", "1/m"), "V/A": ("V/A",), "A/W": ("A/W",), "W/m^2": ("W/m^2", "W/m2"),
          "V m^2": ("Vm^2", "Vm2"), "N m/rad": ("Nm/rad",), "N m s/rad": ("Nms/rad",)}
_PREFIXES = {"p": 1e-12, "n": 1e-9, "u": 1e-6, "µ": 1e-6, "μ": 1e-6, "m": 1e-3, "c": 1e-2,
             "k": 1e3, "M": 1e6, "G": 1e9, "": 1.0}


def _key_unit(name: str):
    """The unit a key's name ends in, (suffix, label, size in SI), or None: the longest
    suffix of :data:`_KEY_UNITS`; a one-letter one of :data:`_LETTER_UNITS` only for the keys
    :data:`_LETTER_UNIT_KEYS` names."""
    unit = max(((suffix, label, size) for suffix, label, size in _KEY_UNITS
                if name.endswith(suffix)), key=lambda u: len(u[0]), default=None)
    if unit is not None and unit[0] in _LETTER_UNITS and name not in _LETTER_UNIT_KEYS:
        return None
    return unit


def _unit_hint(value, key: str) -> str:
    """What to write for a number given as a string with (or without) its unit: the key's
    name carries the unit (``optical_power_w = "200 mW"``: "write 0.2")."""
    if not isinstance(value, str):
        return ""
    match = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*", value)
    if match is None:
        return ""
    number, written = float(match.group(1)), match.group(2)
    name = key.split("[")[0]
    unit = _key_unit(name.rsplit(".", 1)[-1])
    if not written:
        return f" (write the number without quotes: {match.group(1)})"
    if unit is None:
        return ""
    _, label, size = unit
    for base in _BASES[label]:
        if written.endswith(base) and written[:-len(base)] in _PREFIXES:
            scaled = number * _PREFIXES[written[:-len(base)]] / size
            return (f" (the unit is in the key's name, {label}: write {scaled:.6g} for "
                    f"{value.strip()})")
    return f" (the unit is in the key's name, {label}: write the number alone)"


def _number(value, key: str, where: str, meta: dict, want_int: bool = False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UserInputError(f"{where}: {key}: expected a number, got {_written(value)}"
                             f"{_unit_hint(value, key)}")
    if want_int and isinstance(value, float) and value.is_integer():
        value = int(value)  # 2.0 is the integer 2, as JSON Schema's "integer" reads it
    if want_int and not isinstance(value, int):
        raise UserInputError(f"{where}: {key}: expected an integer, got {value!r}")
    if not math.isfinite(value):
        raise UserInputError(f"{where}: {key}: expected a finite number, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value <= lo if meta.get("lo_open") else value < lo):
        sign = ">" if meta.get("lo_open") else ">="
        raise UserInputError(f"{where}: {key}: expected a value {sign} {lo}, got {value!r}")
    if hi is not None and value > hi:
        raise UserInputError(f"{where}: {key}: expected a value <= {hi}, got {value!r}")
    # -0.0 passes a check of >= 0 but carries its sign into numpy (a normal's scale, a
    # sqrt's sign): every number is read with the zero's sign dropped (-0.0 + 0.0 == +0.0)
    return value if want_int else float(value) + 0.0


def convert(value, typ, key: str, where: str, meta: dict):
    """One TOML value as field type ``typ``, checked against the field's metadata."""
    if typing.get_origin(typ) in (typing.Union, types.UnionType):
        inner = [t for t in typing.get_args(typ) if t is not type(None)][0]
        return convert(value, inner, key, where, meta)
    origin = typing.get_origin(typ)
    if origin is tuple:
        args = typing.get_args(typ)
        variable = len(args) == 2 and args[1] is Ellipsis
        if not isinstance(value, list):
            raise UserInputError(
                f"{where}: {key}: expected {type_name(typ)}, got {_written(value)}")
        if variable and not value and meta.get("nonempty"):
            raise UserInputError(f"{where}: {key}: expected a non-empty array, got []")
        if not variable and len(value) != len(args):
            raise UserInputError(
                f"{where}: {key}: expected {type_name(typ)}, got {len(value)}: {value!r}")
        types_ = [args[0]] * len(value) if variable else list(args)
        return tuple(convert(v, t, f"{key}[{i}]", where, meta)
                     for i, (v, t) in enumerate(zip(value, types_, strict=True)))
    if typ is bool:
        if not isinstance(value, bool):
            raise UserInputError(f"{where}: {key}: expected true or false, got {value!r}")
        return value
    if dataclasses.is_dataclass(typ):
        return build(typ, value, key, where)
    if typ is float or typ is int:
        return _number(value, key, where, meta, want_int=typ is int)
    if typ is str:
        choices = meta.get("choices")
        if not isinstance(value, str):
            expected = f"one of {', '.join(map(repr, choices))}" if choices else "a string"
            raise UserInputError(f"{where}: {key}: expected {expected}, got {_written(value)}")
        if choices and value not in choices:
            hint = meta.get("hint")
            hint_text = (hint and hint(value)) or _did_you_mean(value, choices, quote=True)
            raise UserInputError(f"{where}: {key}: expected one of "
                                 f"{', '.join(map(repr, choices))}, got {value!r}{hint_text}")
        return value
    raise TypeError(f"unsupported config field type {typ!r} for {key}")


def _did_you_mean(word: str, options, quote: bool = False, prefix: str = "",
                  owners: dict[str, str] | None = None) -> str:
    """The nearest of ``options`` to ``word``, as a hint: among those difflib finds close,
    the fewest edits away (a misspelt key is a letter or two off, ``divergance_deg``), then
    the most similar. ``owners`` names the kind a key belongs to, when not the one in use."""
    word = str(word)
    lowered = {o.lower(): o for o in reversed(list(options))}  # case aside: 'LQG' is near 'lqr'
    near = [lowered[o] for o in difflib.get_close_matches(word.lower(), list(lowered), n=8,
                                                          cutoff=0.6 if quote else 0.5)]
    if not near:
        return ""
    best = min(near, key=lambda o: (edit_distance(word.lower(), o.lower()),
                                    -difflib.SequenceMatcher(None, word, o).ratio()))
    if quote:
        return f" (did you mean {best!r}?)"
    whose = f", a key of {owners[best]}" if owners and best in owners else ""
    return f"; did you mean {prefix + best!r}{whose}?"


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance: the fewest insertions, deletions and substitutions from a to b."""
    previous = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        current = [i]
        for j, cb in enumerate(b, 1):
            current.append(min(previous[j] + 1, current[j - 1] + 1,
                               previous[j - 1] + (ca != cb)))
        previous = current
    return previous[-1]


def build(cls, table, prefix: str = "", where: str = "<config>"):
    """Make dataclass ``cls`` from a TOML table, every value checked (see the module doc).

    ``prefix`` is the table's dotted key (errors name ``prefix.key``), ``where`` its source.
    An unknown key raises :class:`UnknownKeyError`, which the caller that knows the whole
    schema can place (:meth:`UnknownKeyError.placed`)."""
    if not isinstance(table, dict):
        raise UserInputError(f"{where}: {prefix}: expected a table, got {table!r}")
    entries = layout(cls)
    kwargs: dict[str, Any] = {}
    taken: set[str] = set()
    for e in entries:
        if e.form != "kind":
            continue
        if e.inline:
            kwargs[e.name], keys = _build_kind(e, table, prefix, where, entries)
            taken |= keys
        elif e.name in table:
            taken.add(e.name)
            own = _dotted(prefix, e.name)
            kwargs[e.name], _ = _build_kind(e, _kind_table(table[e.name], own, where), own,
                                            where, ())
    values = {e.name: e for e in entries if e.form != "kind"}
    for key, value in table.items():
        if key in taken:
            continue
        if key not in values:
            raise _unknown_key(entries, table, prefix, key, where)
        e = values[key]
        kwargs[key] = convert(value, e.typ, _dotted(prefix, key), where, e.meta)
    obj = cls(**kwargs)
    check(obj, prefix, where)
    return obj


def _kind_table(value, dotted: str, where: str) -> dict:
    if isinstance(value, str):  # the kind's name alone, as files once wrote it
        raise UserInputError(f"{where}: {dotted}: expected a table, got the kind's name "
                             f"alone: write [{dotted}] with {KIND_KEY} = {_written(value)}")
    if not isinstance(value, dict):
        raise UserInputError(f"{where}: {dotted}: expected a table, got {value!r}")
    return value


def _build_kind(e: Entry, node: dict, prefix: str, where: str,
                parent: tuple[Entry, ...]) -> tuple[Any, set[str]]:
    """One kind's config from ``node``, the table at ``prefix`` (the parent's for an inline
    kind, whose other keys are the parent's ``parent`` entries): ``node[e.kind_key]`` names
    the kind (absent: the field's default), its keys sit beside it. Returns the config and
    the keys of ``node`` it read."""
    registry = e.registry
    kind_key = _dotted(prefix, e.kind_key)
    kind = _kind_name(registry, node.get(e.kind_key, e.default_kind), kind_key, where)
    config_cls = registry.config(kind)
    own = {x.name for x in layout(config_cls)}
    keys = family(registry)
    parents = {x.name for x in parent}
    mine: dict[str, Any] = {}
    for key, value in node.items():
        if key == e.kind_key or key in parents:
            continue
        dotted = _dotted(prefix, key)
        if key in own:
            mine[key] = value
        elif key in registry and isinstance(value, dict):
            raise UserInputError(_kind_subtable(e, prefix, key, kind, value, where))
        elif key in keys:  # another kind's: its type and range first, the most specific
            owner = next(iter(keys[key].values()))
            convert(value, owner.typ, dotted, where, owner.meta)
            raise UserInputError(
                f"{where}: {dotted}: expected only with {kind_key} = {_quoted(keys[key])}, "
                f"got it with {kind_key} = \"{kind}\" (set {kind_key}, or remove the key)")
        elif not e.inline:  # an inline kind leaves the table's other keys to the parent
            hint = _did_you_mean(key, [*keys, e.kind_key], prefix=prefix + ".",
                                 owners=_owner_texts(keys, kind, kind_key))
            raise UnknownKeyError(where, dotted, hint, near=bool(hint),
                                  table_valued=isinstance(value, dict))
    read = set(mine) | ({e.kind_key} & set(node))
    return build(config_cls, mine, prefix, where), read


def _kind_subtable(e: Entry, prefix: str, key: str, kind: str, value: dict, where: str) -> str:
    """The error for a table named after a kind: its keys belong beside the kind's key."""
    dotted, kind_key = _dotted(prefix, key), _dotted(prefix, e.kind_key)
    table = f"[{prefix}]" if prefix else "the file's top level"
    if key == kind:
        keys = ", ".join(f"{k} = {_written(v)}" for k, v in value.items())
        return (f"{where}: {dotted}: a kind's keys sit beside the key that names it, not in a "
                f"table named after the kind: write them in {table}, beside {e.kind_key} = "
                f"\"{kind}\"" + (f" ({keys})" if keys else ""))
    return (f"{where}: {dotted}: a scenario holds settings only for the kinds it uses, and "
            f"{kind_key} = \"{kind}\": remove [{dotted}], or set {kind_key} = \"{key}\" and "
            f"write its keys in {table}")


def _unknown_key(entries: tuple[Entry, ...], table: dict, prefix: str, key: str,
                 where: str) -> UserInputError:
    """An unknown key's error, suggesting the nearest key of the table or of any kind of its
    inline families (and whose key it is, when not the kind in use's); for an unknown table
    whose keys belong to another table of the parent, that table instead of a near name."""
    known: list[str] = []
    owners: dict[str, str] = {}
    for e in entries:
        known.append(e.name)
        if e.form == "kind" and e.inline:
            keys = family(e.registry)
            known += keys
            owners.update(_owner_texts(keys, table.get(e.name, e.default_kind),
                                       _dotted(prefix, e.name)))
    hint = _did_you_mean(key, known, prefix=prefix + "." if prefix else "", owners=owners)
    near = bool(hint)
    if isinstance(table[key], dict) and table[key]:
        homes = _home_tables(entries, table[key], prefix)
        if homes and not any(repr(home) in hint for home in homes):
            sub = table[key]
            hint = (f"; its keys ({', '.join(sub)}) are keys of "
                    + " or ".join(f"[{home}]" for home in homes)
                    + (f": write them there ({', '.join(_dotted(homes[0], k) for k in sub)})"
                       if len(homes) == 1 else ""))
            near = False
    return UnknownKeyError(where, _dotted(prefix, key), hint, near=near,
                           placed=bool(hint) and not near,
                           table_valued=isinstance(table[key], dict))


class UnknownKeyError(UserInputError):
    """A key its table does not have. ``hint`` is what the table itself suggests (a near name
    when ``near``); :meth:`placed` adds where else the schema has a key of that name."""

    #: At most this many other places are named for a key's name; a table's keys are listed
    #: when it has at most :data:`LISTED_KEYS` of them.
    PLACES = 3
    LISTED_KEYS = 15

    def __init__(self, where: str, dotted: str = "", hint: str = "", near: bool = False,
                 placed: bool = False, table_valued: bool = False):
        super().__init__(f"{where}: {dotted}: unknown key{hint}" if dotted else where)
        self.where, self.dotted, self.hint = where, dotted, hint
        self.near, self.done, self.table_valued = near, placed or not dotted, table_valued

    def placed(self, every: list[Leaf]) -> UserInputError:
        """The error with the other tables that hold a key of this name (``backlash_deg`` in
        [receiver]: receiver.gimbal.backlash_deg), before a near name of the table, which the
        exact name elsewhere outweighs; with none and no near name, the table's keys (its
        values and sub-tables). ``every`` is the schema's keys (:func:`leaves`), less any a
        user never writes."""
        if self.done:
            return UserInputError(str(self))
        table, _, key = self.dotted.rpartition(".")
        homes = [] if self.table_valued else [
            leaf for leaf in every
            if _leaf_name(leaf.key) == key and _leaf_table(leaf.key) != table]
        if homes:
            homes.sort(key=lambda leaf: -len(_shared_prefix(_leaf_table(leaf.key), table)))
            places = " and of ".join(_place(leaf) for leaf in homes[:self.PLACES])
            return UserInputError(f"{self.where}: {self.dotted}: unknown key; {key!r} is a key "
                                  f"of {places}: write it there")
        if self.near:
            return UserInputError(str(self))
        own: list[str] = []
        for leaf in every:
            parent = _leaf_table(leaf.key)
            if parent == table:
                own.append(_leaf_name(leaf.key))
            elif parent and _leaf_table(parent) == table:
                child = parent if parent.startswith("[[") else f"[{parent}]"
                if child not in own:
                    own.append(child)
        what = f"[{table}]" if table else "the file's top level"
        listed = (f"the keys of {what}: {', '.join(own)}" if 0 < len(own) <= self.LISTED_KEYS
                  else f"every key of {what} is in docs/scenarios.md and `uwoc-mj schema`")
        return UserInputError(f"{self.where}: {self.dotted}: unknown key ({listed})")


def _leaf_table(dotted: str) -> str:
    return dotted.rpartition(".")[0]


def _leaf_name(dotted: str) -> str:
    return dotted.rpartition(".")[2]


def _shared_prefix(a: str, b: str) -> list[str]:
    shared = []
    for x, y in zip(a.split("."), b.split("."), strict=False):
        if x != y:
            break
        shared.append(x)
    return shared


def _place(leaf: Leaf) -> str:
    """Where a documented key sits: '[transmitter] (transmitter.divergence_deg, with
    transmitter.beam = "gaussian")'."""
    table = _leaf_table(leaf.key)
    where = f"[{table}]" if table and not table.startswith("[[") else (table or
                                                                        "the file's top level")
    kinds = f", with {leaf.kind_key} = {_quoted(leaf.kinds)}" if leaf.kinds else ""
    return f"{where} ({leaf.key}{kinds})"


def _home_tables(entries: tuple[Entry, ...], sub: dict, prefix: str) -> list[str]:
    """The parent's tables that hold every key of the unknown table ``sub`` (a
    ``[supervisor]`` holding ``search_after_s``: ``estimator``), by their dotted keys; a
    kind's table only if ``sub``'s kind, when given, is one of its kinds."""
    homes = []
    for e in entries:
        if e.form == "table":
            keys = {x.name for x in layout(e.typ)}
            for x in layout(e.typ):
                if x.form == "kind" and x.inline:
                    keys |= set(family(x.registry))
        elif e.form == "kind" and not e.inline:
            kind = sub.get(KIND_KEY)
            if KIND_KEY in sub and not (isinstance(kind, str) and kind in e.registry):
                continue
            keys = {*family(e.registry), KIND_KEY}
        else:
            continue
        if set(sub) <= keys:
            homes.append(_dotted(prefix, e.name))
    return homes


def _owner_texts(keys: dict[str, dict], kind, kind_key: str) -> dict[str, str]:
    """For each key the kind in use lacks: 'kind_key = "a" or "b"' (its owners)."""
    return {key: f"{kind_key} = {_quoted(kinds)}" for key, kinds in keys.items()
            if kind not in kinds}


def _quoted(names) -> str:
    return " or ".join(f'"{n}"' for n in names)


def _kind_name(registry: Registry, value, key: str, where: str) -> str:
    choices = ", ".join(map(repr, registry.names()))
    if not isinstance(value, str):
        raise UserInputError(f"{where}: {key}: expected one of {choices}, got {_written(value)}")
    if value not in registry:
        hint = (_did_you_mean(value, registry.names(), quote=True)
                + _other_family(registry, value))
        raise UserInputError(f"{where}: {key}: expected one of {choices}, got {value!r}"
                             f"{hint or _OWN_KIND_HINT}")
    return value


#: A kind's name that is no registered kind, nor near one: how a kind of one's own gets
#: there (fresh15: 'my_dither' was refused with the list alone, and the command line has no
#: flag that imports a module).
_OWN_KIND_HINT = ("; a kind of your own is known once its module is imported: in Python, "
                  "import it before loading the scenario; for uwoc-mj and its sweeps, from a "
                  "package with an entry point in the group uwoc_mj.kinds (docs/architecture.md,"
                  " \"Kinds from a package of your own\")")


def _other_family(registry: Registry, name: str) -> str:
    """A hint for a kind's name given to the wrong family ('lqr' as the estimator)."""
    others = list(dict.fromkeys(r.family for r in Registry.instances
                                if r is not registry and r.family != registry.family
                                and name in r))
    if not others:
        return ""
    return f" ({name!r} is a kind of {' and of '.join(others)}, not of {registry.family})"


def check(obj, prefix: str, where: str) -> None:
    """Run a config's ``validate()``, its :class:`Invalid` as a UserInputError naming the
    dotted key."""
    validate = getattr(obj, "validate", None)
    if validate is None:
        return
    try:
        validate()
    except Invalid as error:
        raise UserInputError(f"{where}: {_dotted(prefix, error.key)}: {error.expected}") from None


def _written(value) -> str:
    try:
        return toml_value(value)
    except (TypeError, ValueError):
        return repr(value)


# --------------------------------------------------------------------------- writing


def to_table(obj, *, sparse: bool = False) -> dict:
    """``obj`` as TOML-ready data (tuples as lists, None left out) that :func:`build` reads
    back to an equal object. ``sparse`` leaves out values equal to their defaults (so a
    changed kind takes its own defaults)."""
    out: dict[str, Any] = {}
    for e in layout(type(obj)):
        value = getattr(obj, e.name)
        if e.form == "kind":
            keys = to_table(value, sparse=sparse)
            if e.inline:
                out[e.name] = type(value).kind
                out.update(keys)
            else:
                out[e.name] = {KIND_KEY: type(value).kind, **keys}
            continue
        if value is None or (sparse and value == e.default):
            continue
        written = plain(value)
        if written != {}:  # a table whose every key is unset reads back the same absent
            out[e.name] = written
    return out


def plain(value):
    """Tuples (nested) as lists, dataclasses as tables, numpy values as Python ones."""
    if dataclasses.is_dataclass(value):
        return to_table(value)
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):
        return plain(value.tolist())
    return value


_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n",
                 "\f": "\\f", "\r": "\\r"}


def toml_string(text: str) -> str:
    """A TOML basic string: UTF-8 as is (any plane), control characters escaped."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        elif 0xD800 <= ord(ch) <= 0xDFFF:  # a lone surrogate has no TOML (or UTF-8) form
            raise ValueError(f"cannot write the lone surrogate U+{ord(ch):04X} as TOML")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def _is_table_list(value) -> bool:
    return isinstance(value, list) and bool(value) and isinstance(value[0], dict)


def _dump_table(table: dict, prefix: str, lines: list[str]) -> None:
    scalars = {k: v for k, v in table.items()
               if not isinstance(v, dict) and not _is_table_list(v)}
    if prefix and scalars:
        lines.append(f"\n[{prefix}]")
    lines.extend(f"{k} = {toml_value(v)}" for k, v in scalars.items())
    for key, value in table.items():
        dotted = _dotted(prefix, key)
        if isinstance(value, dict):
            _dump_table(value, dotted, lines)
        elif _is_table_list(value):
            for item in value:
                lines.append(f"\n[[{dotted}]]")
                lines.extend(f"{k} = {toml_value(v)}" for k, v in item.items()
                             if not isinstance(v, dict))
                for k, v in item.items():
                    if isinstance(v, dict):
                        _dump_table(v, f"{dotted}.{k}", lines)


def dumps_toml(table: dict, header: tuple[str, ...] = ()) -> str:
    """A TOML document of ``table`` (tables after their parent's scalars)."""
    lines = list(header)
    _dump_table(table, "", lines)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- dotted keys


def set_dotted(cls, table: dict, values: dict, where: str) -> dict:
    """A copy of ``table`` (for dataclass ``cls``) with dotted keys set
    (``{"water.preset": "clear_ocean", "seed": 3}``). Setting a key that names a kind drops
    the keys of the kind it replaces that the new kind does not have. A value of None unsets
    the key (its default, as if the file did not name it)."""
    out = _deep_copy(table)
    for dotted, value in values.items():
        if not isinstance(dotted, str) or not dotted:
            raise UserInputError(f"{where}: {dotted!r}: expected a dotted key such as "
                                 "'water.preset'")
        parts = dotted.split(".")
        node, owner = out, cls
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise UserInputError(f"{where}: {'.'.join(parts[:depth + 1])}: is not a "
                                     f"table, so {dotted!r} cannot be set")
            node, owner = child, _child(owner, part)
        key = parts[-1]
        if value is None:
            node.pop(key, None)
            continue
        kind = _kind_entry(owner, key)
        if kind is not None:
            _drop_replaced_kind(kind, node, value)
        node[key] = plain(value)
    return out


def _deep_copy(table):
    if isinstance(table, dict):
        return {k: _deep_copy(v) for k, v in table.items()}
    if isinstance(table, list):
        return [_deep_copy(v) for v in table]
    return table


def _child(owner, part: str):
    """What the table ``part`` of a table read as ``owner`` is read as: a config class, a
    kind's own table (its :class:`Entry`), or None (not known)."""
    if not (isinstance(owner, type) and dataclasses.is_dataclass(owner)):
        return None
    for e in layout(owner):
        if e.name == part:
            if e.form == "table":
                return e.typ
            if e.form == "kind" and not e.inline:
                return e
    return None


def _kind_entry(owner, key: str) -> Entry | None:
    """The kind entry whose kind ``key`` names, in a table read as ``owner``."""
    if isinstance(owner, Entry):
        return owner if key == KIND_KEY else None
    if not (isinstance(owner, type) and dataclasses.is_dataclass(owner)):
        return None
    return next((e for e in layout(owner) if e.name == key and e.form == "kind" and e.inline),
                None)


def _drop_replaced_kind(e: Entry, node: dict, new_kind) -> None:
    old_kind = node.get(e.kind_key, e.default_kind)
    registry = e.registry
    if old_kind == new_kind or old_kind not in registry or new_kind not in registry:
        return
    new = {x.name for x in layout(registry.config(new_kind))}
    for x in layout(registry.config(old_kind)):
        if x.name not in new:
            node.pop(x.name, None)


# --------------------------------------------------------------------------- files


#: A config file is small; anything larger is not one (and is not read to the end).
MAX_FILE_BYTES = 1024 * 1024


def read_toml(path: str | Path, what: str = "scenario") -> dict:
    """A TOML file's table, read safely (size, encoding, nesting checked); not validated."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)  # /dev/zero, a huge file: bounded
    except FileNotFoundError:
        raise UserInputError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise UserInputError(f"{path}: is a folder, expected a {what} .toml file") from None
    except OSError as error:
        raise UserInputError(f"{path}: cannot read the {what} file ({error.strerror})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise UserInputError(f"{path}: expected a {what} file of at most "
                             f"{MAX_FILE_BYTES // 1024} KiB, it is larger")
    if raw.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte-order mark, as some editors write
        raw = raw[3:]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw[: error.start].count(b"\n") + 1
        raise UserInputError(f"{path}: expected UTF-8 text (TOML), found the byte "
                             f"0x{raw[error.start]:02x} on line {line}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise UserInputError(f"{path}: not valid TOML: {error}{_toml_line(text, str(error))}") \
            from None
    except RecursionError:
        raise UserInputError(f"{path}: not valid TOML for a {what}: arrays or tables "
                             "nested too deeply") from None


def _toml_line(text: str, message: str) -> str:
    """The line tomllib's ``message`` points at ("(at line N, column M)"), quoted, so that
    the key in error is named; a key or table given twice says so (tomllib's "Cannot
    overwrite a value" names neither)."""
    found = re.search(r"\(at line (\d+), column \d+\)", message)
    lines = text.splitlines()
    if found is None or not 0 < int(found[1]) <= len(lines):
        return ""
    line = lines[int(found[1]) - 1].strip()
    shown = line if len(line) <= 80 else line[:77] + "..."
    twice = ("; a key given twice in its table" if message.startswith("Cannot overwrite")
             else "")
    return f": {shown!r}{twice}" if shown else ""


# --------------------------------------------------------------------------- reference


@dataclass(frozen=True)
class Leaf:
    """One documented key: its dotted name, type, metadata, and the kinds it belongs to
    (``kinds`` empty: every kind, or not a kind's key). ``default`` per kind."""

    key: str
    type: Any
    meta: dict
    defaults: tuple[tuple[tuple[str, ...], Any], ...]  # ((kinds...), default), ...
    kinds: tuple[str, ...] = ()
    kind_key: str = ""  # the key naming the kind these belong to ("receiver.optics")
    choices: tuple[str, ...] = ()  # for a kind key: the registered kinds


def leaves(cls, prefix: str = "") -> list[Leaf]:
    """Every key of a config class, kinds' keys included, in declaration order: the
    documented key table and the fuzz tests read these."""
    out: list[Leaf] = []
    for e in layout(cls):
        dotted = f"{prefix}{e.name}"
        if e.form == "kind":
            out += _kind_leaves(e, prefix)
        elif e.form == "tables":
            out += leaves(e.element, f"[[{dotted}]].")
        elif e.form == "table":
            out += leaves(e.typ, f"{dotted}.")
        else:
            out.append(Leaf(dotted, e.typ, e.meta, (((), e.default),)))
    return out


def _kind_leaves(e: Entry, prefix: str) -> list[Leaf]:
    registry = e.registry
    base = prefix if e.inline else f"{prefix}{e.name}."
    kind_key = f"{base}{e.kind_key}"
    default = e.default_kind
    choices = (default, *(n for n in registry.names() if n != default))  # the default first
    out = [Leaf(kind_key, str, {"doc": e.meta["doc"] or registry.doc, "choices": choices},
                (((), default),), choices=choices)]
    for key, entries in family(registry).items():
        kinds = tuple(entries)
        groups: dict[tuple[str, str], tuple[list[str], Any]] = {}
        unsets = {name: x.meta.get("unset", "") for name, x in entries.items()
                  if x.default is None}  # what each kind takes when unset, for the docs
        for name, x in entries.items():
            groups.setdefault((repr(x.default), unsets.get(name, "")),
                              ([], x.default))[0].append(name)
        defaults = tuple((tuple(names), value) for names, value in groups.values())
        owners = () if len(kinds) == len(registry.names()) else kinds
        first = next(iter(entries.values()))
        # one meta when every kind (or none) is unset alike; else each unset kind's own words
        meta = (first.meta if len(set(unsets.values())) <= 1 and len(unsets) in (0, len(entries))
                else {**first.meta, "unset_of_kind": unsets})
        out.append(Leaf(f"{base}{key}", first.typ, meta, defaults, owners, kind_key))
        table = optional_table(first.typ)
        if table is not None:  # an optional sub-table (absent: none): its keys too
            out += [dataclasses.replace(leaf, kinds=owners, kind_key=kind_key)
                    for leaf in leaves(table, f"{base}{key}.")]
    return out


def optional_table(typ):
    """The dataclass of a ``Dataclass | None`` field (an optional sub-table), else None."""
    args = [a for a in typing.get_args(typ) if a is not type(None)]
    if type(None) in typing.get_args(typ) and len(args) == 1 and dataclasses.is_dataclass(
            args[0]):
        return args[0]
    return None


def range_text(meta: dict) -> str:
    if meta.get("choices"):
        return ", ".join(f"`{c}`" for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is None and hi is None:
        return ""
    left = "(" if meta.get("lo_open") else "["
    return f"{left}{_number_text(lo)}, {_number_text(hi)}]"


def _number_text(value) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return f"{value:g}"


def _shown(value, meta: dict, kinds: tuple[str, ...] = ()) -> str:
    if value is None:
        of_kind = meta.get("unset_of_kind", {})
        return (of_kind.get(kinds[0]) if kinds else None) or meta.get("unset") or "unset"
    text = toml_value(plain(value))
    return text if len(text) <= 40 else text[:37] + "..."


def reference_rows(cls) -> list[str]:
    """Markdown table rows, one per key: name, default, allowed values, meaning."""
    rows = []
    for leaf in leaves(cls):
        if len(leaf.defaults) == 1:
            default = _shown(leaf.defaults[0][1], leaf.meta)
        else:
            default = "; ".join(f"{', '.join(kinds)}: {_shown(value, leaf.meta, kinds)}"
                                for kinds, value in leaf.defaults)
        doc = leaf.meta.get("doc", "")
        if leaf.kinds:
            doc = f"{', '.join(leaf.kinds)}: {doc}"
        rows.append(f"| `{leaf.key}` | `{default}` | {range_text(leaf.meta)} | {doc} |")
    return rows


# --------------------------------------------------------------------------- JSON Schema


#: JSON Schema's names for the field types (TOML's integer and float are distinct types;
#: a float field also takes an integer, as :func:`convert` does).
_JSON_TYPES = {float: "number", int: "integer", str: "string", bool: "boolean"}


def json_schema(cls, prefix: str = "") -> dict:
    """The JSON Schema (draft 2020-12) of a table that :func:`build` reads as ``cls``, from
    the same fields, ranges, choices, docs and registries as :func:`reference_rows`.

    Every table is closed (``additionalProperties: false``). A kind's keys are allowed beside
    the key that names it only for the kinds that have them (``if``/``then`` per kind; absent,
    the kind is the field's default). What a schema cannot say, :func:`build` still checks:
    NaN (JSON has none) and a config's ``validate()``."""
    entries = layout(cls)
    properties = {e.name: _field_schema(e, _dotted(prefix, e.name))  # they win a clash
                  for e in entries if e.form != "kind"}
    conditions: list[dict] = []
    for e in entries:
        if e.form != "kind":
            continue
        keys, conds = _kind_schema(e, e.table_of(prefix))
        if not e.inline:
            properties[e.name] = {"description": e.meta["doc"] or e.registry.doc,
                                  **_closed(keys, conds)}
            continue
        clash = set(keys) & set(properties)
        if clash:
            raise TypeError(f"{cls.__name__}: the {e.registry.family} keys {sorted(clash)} "
                            "clash with its other keys")
        properties.update(keys)
        conditions += conds
    return _closed(properties, conditions)


def _closed(properties: dict, conditions: list) -> dict:
    schema: dict[str, Any] = {"type": "object", "properties": properties,
                              "additionalProperties": False}
    if conditions:
        schema["allOf"] = conditions
    return schema


def _field_schema(e: Entry, dotted: str) -> dict:
    schema = _value_schema(e.typ, e.meta, dotted)
    doc = e.meta.get("doc", "")
    if e.default is None and e.meta.get("unset"):
        doc = f"{doc} (unset: {e.meta['unset']})" if doc else f"unset: {e.meta['unset']}"
    if doc:
        schema["description"] = doc
    if e.default is not None and e.default is not dataclasses.MISSING and not (
            dataclasses.is_dataclass(e.default)):
        schema["default"] = plain(e.default)
    return schema


def _value_schema(typ, meta: dict, dotted: str) -> dict:
    """The schema of one value of field type ``typ`` (as :func:`convert` reads it)."""
    if typing.get_origin(typ) in (typing.Union, types.UnionType):  # X | None: absent is None
        inner = [t for t in typing.get_args(typ) if t is not type(None)][0]
        return _value_schema(inner, meta, dotted)
    if typing.get_origin(typ) is tuple:
        args = typing.get_args(typ)
        if len(args) == 2 and args[1] is Ellipsis:
            schema = {"type": "array", "items": _value_schema(args[0], meta, dotted)}
            if meta.get("nonempty"):
                schema["minItems"] = 1
            return schema
        schema = {"type": "array", "minItems": len(args), "maxItems": len(args)}
        if len(set(args)) == 1:  # [x, y, z]: one item schema, which every draft reads
            return schema | {"items": _value_schema(args[0], meta, dotted)}
        return schema | {"prefixItems": [_value_schema(t, meta, dotted) for t in args],
                         "items": False}
    if dataclasses.is_dataclass(typ):
        return json_schema(typ, dotted)
    if typ not in _JSON_TYPES:
        raise TypeError(f"unsupported config field type {typ!r} for {dotted}")
    schema: dict[str, Any] = {"type": _JSON_TYPES[typ]}
    if typ in (float, int):
        lo, hi = meta.get("lo"), meta.get("hi")
        if lo is not None:
            schema["exclusiveMinimum" if meta.get("lo_open") else "minimum"] = lo
        if hi is not None:
            schema["maximum"] = hi
    if meta.get("choices"):  # a string's, or a flag one kind fixes (the still kind's search)
        schema["enum"] = list(meta["choices"])
    return schema


def _kind_schema(e: Entry, prefix: str) -> tuple[dict, list]:
    """The keys of a kind field's table at ``prefix`` (the key naming the kind, every kind's
    keys) and the conditions that allow each kind only its own keys."""
    registry = e.registry
    names = [e.default_kind, *(n for n in registry.names() if n != e.default_kind)]
    keys: dict[str, Any] = {e.kind_key: {"type": "string", "enum": names,
                                         "default": e.default_kind,
                                         "description": e.meta["doc"] or registry.doc}}
    schemas = {key: {name: _field_schema(x, _dotted(prefix, key)) for name, x in kinds.items()}
               for key, kinds in family(registry).items()}  # key -> {kind: its schema}
    differ = set()
    for key, kinds in schemas.items():
        first = next(iter(kinds.values()))
        if len({json.dumps(v, sort_keys=True) for v in kinds.values()}) == 1:
            keys[key] = dict(first)
        else:  # kinds differ on it (default, range): each kind's own in its condition
            differ.add(key)
            keys[key] = {"description": first.get("description", "")}
        if len(kinds) < len(names):  # as the key table says it: "lens, quadrant: ..."
            keys[key]["description"] = f"{', '.join(kinds)}: {first.get('description', '')}"
    conditions = []
    for name in names:
        when: dict[str, Any] = {"properties": {e.kind_key: {"const": name}}}
        if name != e.default_kind:
            when["required"] = [e.kind_key]
        then = {key: kinds[name] if name in kinds else False for key, kinds in schemas.items()
                if key in differ or name not in kinds}
        must: dict[str, Any] = {"properties": then}
        needed = _needed_fields(registry.config(name))
        if needed:
            must["required"] = needed
        conditions.append({"if": when, "then": must})
    return keys, conditions


def _needed_fields(cls) -> list[str]:
    """The fields of ``cls`` a table must give: a non-empty array whose default is empty."""
    return [e.name for e in layout(cls) if e.meta.get("nonempty") and e.default == ()]
