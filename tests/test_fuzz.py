"""Property-based fuzzing of the scenario schema.

Random values for random keys (every documented range's edges among them, several keys at
once, some of them wrong on purpose), each scenario run for a short time through the CLI.
Every run either finishes with a complete, finite, time-increasing trace whose resolved
scenario loads again (exit 0); or stops because the physics or the loop blew up, saying so,
with the rows before it kept (exit 1, ``"complete": false``); or is refused naming the file
and a key (exit 2, nothing written). Never a traceback, never exit 0 with a broken run.

Bounded for CI: ``HYPOTHESIS_PROFILE`` (tests/conftest.py) picks the number of examples;
they are derandomised (the same every run) unless ``HYPOTHESIS_PROFILE=fresh`` or ``long``.
"""

import contextlib
import dataclasses
import io
import json
import math
import re
import tempfile
import typing
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from uwoc_mj.cli import main
from uwoc_mj.config import leaves, optional_table
from uwoc_mj.config import toml_string as _toml_string
from uwoc_mj.outputs.metrics import LOCK_METRIC_KEYS
from uwoc_mj.outputs.rundir import read_trace_csv
from uwoc_mj.scenario import Scenario, dumps, load

#: Metrics that are null by design (never settled, never reacquired, no signal at all).
MAY_BE_NULL = {"settling_time_s", "settling_time_tilt_s", "time_to_acquire_s", "time_to_lock_s",
               "held_still_from_s",  # the still-gimbal hold never held (estimator.hold_still)
               "beyond_tilt_stop_from_s",  # the line of sight never beyond the tilt stop
               "time_to_lock_in_view_s",  # never in lock with the transmitter in view
               "tracking_estimation_rmse_phi_deg",  # never in lock (a 0.5 s run fitting)
               "time_to_reacquire_s",
               "max_time_to_reacquire_s", "snr_db",
               "mean_received_power_dbm",  # null when no light reached the detector at all
               "mean_received_average_power_dbm"}  # its OOK average: null with it
#: The uplink's estimation and control, null in a duplex link whose transmitter is fixed.
NULL_WITHOUT_TX_GIMBAL = ({"uplink_estimation_rmse_phi_deg", "uplink_estimation_rmse_x1_v",
                           "uplink_control_effort", "uplink_time_to_lock_in_view_s",
                           "uplink_locked_out_of_view_fraction"}  # no tracker: null
                          | {f"uplink_{key}" for key in LOCK_METRIC_KEYS})
#: The same for the other direction (a transceiver on the transmitter), and the pair's.
MAY_BE_NULL |= {f"uplink_{key}" for key in MAY_BE_NULL} | {"pair_time_to_acquire_s"}
FINITE_COLUMNS = ("t_s", "d_m", "phi_rad", "v_d", "x1", "x1_hat", "phi_hat_rad", "u")
#: Kept short so a run costs tens of milliseconds; duration_s itself is fuzzed below.
DURATION_S = 0.5


def _leaves():
    """(dotted key, type, metadata) of every key of the schema, every kind's included
    (``config.leaves``); array-of-table elements as 'obstacles.KEY' and 'bubble_plumes.KEY'."""
    out = []
    for leaf in leaves(Scenario):
        if optional_table(leaf.type) is not None:  # its keys are leaves of their own
            continue
        key = leaf.key.replace("[[obstacles]].", "obstacles.").replace(
            "[[bubble_plumes]].", "bubble_plumes.")
        meta = dict(leaf.meta)
        if leaf.choices:
            meta["choices"] = leaf.choices
        out.append((key, leaf.type, meta))
    return out


#: Not fuzzed: duration_s has its own short values below.
NOT_FUZZED = {"duration_s"}
LEAVES = [leaf for leaf in _leaves() if leaf[0] not in NOT_FUZZED]
#: An optional table (``receiver.concentrator``...) is named whole where it is refused as a
#: table (e.g. a concentrator without the bare optics it goes with).
OPTIONAL_TABLES = {leaf.key for leaf in leaves(Scenario) if optional_table(leaf.type) is not None}
KNOWN = ({key for key, _, _ in _leaves()} | OPTIONAL_TABLES
         | {"obstacles", "bubble_plumes", "duration_s"})


def _number(typ, meta):
    lo, hi, is_int = meta.get("lo"), meta.get("hi"), typ is int
    edges = [v for v in (lo, hi) if v is not None]
    if lo is not None and meta.get("lo_open"):
        edges.append(lo + max(abs(lo) * 1e-9, 5e-324))
    if lo is not None and hi is not None:
        edges += [(lo + hi) / 2, lo + (hi - lo) * 1e-6]
    if is_int:
        edges = [int(v) for v in edges]
        inside = st.integers(int(lo if lo is not None else -2**31),
                             int(hi if hi is not None else 2**31))
    else:
        inside = st.floats(lo if lo is not None else -1e6, hi if hi is not None else 1e6,
                           allow_nan=False, allow_infinity=False)
    outside = st.sampled_from([math.nan, math.inf, -math.inf, "1.0", True]
                              + ([lo - 1] if lo is not None else [])
                              + ([hi * 2 + 1] if hi is not None else []))
    at_edges = st.sampled_from(edges) if edges else inside
    return st.one_of(*[at_edges] * 3, *[inside] * 3, outside)  # mostly in range


def _value(typ, meta):
    origin = typing.get_origin(typ)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        inner = [t for t in typing.get_args(typ) if t is not type(None)][0]
        return _value(inner, meta)
    if origin is tuple:
        args = typing.get_args(typ)
        if len(args) == 2 and args[1] is Ellipsis:
            element = _value(args[0], meta)
            return st.lists(element, min_size=0, max_size=4)
        element = _value(args[0], meta)
        return st.one_of(st.lists(element, min_size=len(args), max_size=len(args)),
                         st.lists(element, min_size=0, max_size=4))
    if typ is bool:
        return st.one_of(st.booleans(), st.just("yes"))
    if typ is str:
        choices = list(meta.get("choices") or ())
        if choices:
            return st.one_of(*[st.sampled_from(choices)] * 4, st.just("bogus"))
        safe = st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")),
                       min_size=1, max_size=12).filter(lambda t: t.strip() == t
                                                       and not t.startswith("."))
        return st.one_of(safe, safe, st.text(max_size=12), st.sampled_from(
            ["../x", "/abs", "a/b", "😀", "x" * 300, "ok_name", "$x^^2$"]))
    if typ in (int, float):
        return _number(typ, meta)
    if dataclasses.is_dataclass(typ):  # an optional sub-table (receiver.concentrator): present
        return st.just({})
    raise TypeError(typ)


@st.composite
def scenarios(draw):
    """A scenario table: 1-4 fuzzed keys on top of a short run."""
    table: dict = {"duration_s": draw(st.one_of(
        *[st.just(DURATION_S)] * 4, st.sampled_from([0.1, 0.2, 1.0]),
        st.sampled_from([0.05, 0.0, -1.0, math.nan])))}
    for key, typ, meta in draw(st.lists(st.sampled_from(LEAVES), min_size=1, max_size=4,
                                        unique_by=lambda leaf: leaf[0])):
        parts = key.split(".")
        node = table
        if parts[0] in ("obstacles", "bubble_plumes"):
            node = table.setdefault(parts[0], [{}])[0]
            parts = parts[1:]
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = draw(_value(typ, meta))
    timestep = table.get("physics", {}).get("timestep_s")
    if isinstance(timestep, float) and 0 < timestep < 1e-3 and table["duration_s"] > 0.1:
        table["duration_s"] = 0.1  # the range's small edge: one period is 10^4 steps already
    if table.get("transmitter", {}).get("drift", {}).get("kind") == "path":
        table["transmitter"]["drift"].setdefault("waypoints_m", [[5.0, 1.0, 2.0]])
    return table


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(value)


def _dump(table, prefix=""):
    lines = [f"{k} = {_toml(v)}" for k, v in table.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                 and isinstance(v[0], dict))]
    for k, v in table.items():
        if isinstance(v, dict):
            lines += [f"[{prefix}{k}]", *_dump(v, f"{prefix}{k}.")]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines += [f"[[{prefix}{k}]]", *_dump(item, f"{prefix}{k}.")]
    return lines


def _dump_scenario(table) -> str:
    return "\n".join(_dump(table)) + "\n"


def _check_run(out: Path, path: Path, rc: int, err: str) -> None:
    assert "Traceback" not in err, err
    if rc == 2:
        match = re.search(rf"uwoc-mj: error: {re.escape(str(path))}[^:]*: ([^:]+): ", err)
        assert match, f"exit 2 without naming the file and a key: {err!r}"
        key = re.sub(r"\[\d+\]", "", match.group(1))
        assert key in KNOWN or "unknown key" in err, f"exit 2 naming {key!r}: {err!r}"
        assert not (out / "metrics.json").exists() and not (out / "trace.csv").exists()
        return
    assert rc in (0, 1), (rc, err)
    values = json.loads((out / "metrics.json").read_text())
    trace = read_trace_csv(out / "trace.csv")
    t = trace["t_s"]
    assert np.all(np.diff(t) > 0), "time went backwards"
    for name in FINITE_COLUMNS:
        assert np.all(np.isfinite(trace[name])), name
    assert values["control_steps"] == t.size
    resolved = load(out / "scenario.toml")  # every resolved scenario loads again
    assert dumps(resolved) == (out / "scenario.toml").read_text()
    nulls = {k for k, v in values.items() if v is None} - MAY_BE_NULL
    if values.get("transmitter_steering") == "fixed":  # no uplink estimator, no uplink gimbal
        nulls -= NULL_WITHOUT_TX_GIMBAL
    if t.size < 2:  # one control step has no rate (at either end)
        nulls -= {"rmse_phi_rate_deg_s", "uplink_rmse_phi_rate_deg_s"}
    if rc == 0:
        steps = int(math.floor(resolved.duration_s / resolved.controller.period_s + 1e-9))
        assert values["complete"] is True and t.size == steps
        assert not nulls, f"null metrics in a complete run: {nulls}"
        assert values["sim_time_s"] >= t[-1]
    else:
        stopped = ("became unstable", "left the water", "went through the seabed")
        assert any(why in err for why in stopped) and values["complete"] is False, err


@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
          deadline=None)
@given(table=scenarios())
@example(table={"duration_s": 0.5, "transmitter": {"drift": {
    "kind": "sway", "attitude_damping_n_m_s_rad": 1000.0}}})
@example(table={"duration_s": 0.5, "physics": {"timestep_s": 0.01}})
@example(table={"duration_s": 0.5, "water": {"surface_z_m": 100.0},
                "transmitter": {"drift": {"kind": "waves", "wave_period_s": 0.5}}})
@example(table={"duration_s": 0.5, "controller": {"kind": "p", "gain": [1e3, 1e3]}})
@example(table={"duration_s": 0.5, "name": "😀"})
@example(table={"duration_s": 0.5, "receiver": {  # refused naming the table, not a leaf
    "optics": "lens", "concentrator": {"index": 1.0}}})
@example(table={"duration_s": 0.5, "link": {"mode": "duplex"}})  # a fixed transmitter's uplink
@example(table={"duration_s": 0.5, "estimator": {"kind": "belief"}})  # no fading key
@example(table={"duration_s": 0.5, "estimator": {"kind": "still"}})  # nor here
@example(table={"duration_s": 0.1, "transmitter": {"steering": "gimbal"}})  # one row, both ends
@example(table={"duration_s": 0.5, "receiver": {"gimbal": {  # the servo's coarsest edges
    "velocity_unit_rad_s": 1.0, "encoder_counts_per_rev": 1, "backlash_deg": 5.0}}})
@example(table={"duration_s": 0.5, "receiver": {"axes": ["pan", "tilt"], "gimbal": {
    "velocity_unit_rad_s": 1e-6, "encoder_counts_per_rev": 2**30}}})
def test_every_fuzzed_scenario_runs_cleanly_or_is_refused_naming_its_key(table):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.toml"
        path.write_text(_dump_scenario(table), encoding="utf-8")
        out = Path(tmp) / "run"
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = main(["run", str(path), "--out", str(out)])
        event(f"exit {rc}")  # pytest --hypothesis-show-statistics shows the mix
        _check_run(out, path, rc, err.getvalue())
