"""The library: simulate in memory, results equal to the CLI's, and docs/api.md's examples."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

import uwoc_mj
from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError

DOCS = Path(__file__).resolve().parent.parent / "docs" / "api.md"
TIMING = {"wall_time_s", "realtime_factor"}


def test_docs_api_examples_run():
    """Every python block of docs/api.md, in order, in one namespace."""
    namespace: dict = {}
    blocks = re.findall(r"```python\n(.*?)```", DOCS.read_text(), flags=re.S)
    assert len(blocks) >= 3
    for block in blocks:
        exec(compile(block, str(DOCS), "exec"), namespace)  # noqa: S102 - our own docs


def test_simulate_matches_the_cli_run_folder(tmp_path):
    out = tmp_path / "cli"
    assert main(["run", "two_axis", "--out", str(out), "--seed", "4", "--duration-s", "6"]) == 0
    result = uwoc_mj.simulate("two_axis", seed=4, duration_s=6.0)
    stored = json.loads((out / "metrics.json").read_text())
    mine = json.loads(json.dumps({k: v for k, v in result.metrics.items()}, default=float))
    # The command's run keeps the link-design check it made at its head; the library's
    # simulate makes none, and the library's check gives the same record (docs/api.md).
    assert set(stored) - set(mine) == {"check"} and set(mine) <= set(stored)
    checked = uwoc_mj.check(result.scenario, motion_s=20.0)
    assert stored["check"] == json.loads(json.dumps(checked.run_record()))
    for key, value in stored.items():
        if key not in TIMING and key != "check":
            assert mine[key] == value or (value is None and mine[key] != mine[key]), key
    saved = result.save(tmp_path / "lib")
    assert (saved / "trace.csv").read_bytes() == (out / "trace.csv").read_bytes()
    assert (saved / "scenario.toml").read_bytes() == (out / "scenario.toml").read_bytes()


def test_sources_overrides_and_errors():
    from_dict = uwoc_mj.simulate({"duration_s": 1.0, "water": {"preset": "pure_sea"}})
    assert from_dict.scenario.water.preset == "pure_sea" and from_dict.trace.rows == 10
    path = uwoc_mj.load_scenario("default").with_(duration_s=1.5)
    assert uwoc_mj.simulate(path).trace.rows == 15
    assert set(uwoc_mj.scenarios()) >= {"default", "two_axis", "laser_narrow_fov"}
    assert all(uwoc_mj.scenarios().values()), "every shipped scenario has a description"
    with pytest.raises(UserInputError, match="did you mean 'water.preset'"):
        uwoc_mj.simulate(overrides={"water.presett": "coastal"})
    with pytest.raises(UserInputError, match="controller.kind"):
        uwoc_mj.simulate(controller="mpc")
    with pytest.raises(UserInputError, match="no shipped scenario"):
        uwoc_mj.load_scenario("no_such_scenario")
    with pytest.raises(UserInputError, match="command"):
        uwoc_mj.simulate(duration_s=1.0, controller_object=object())


class _Returns:
    def __init__(self, value):
        self.value = value

    def command(self, x_hat):
        return self.value

    def reset(self):
        pass


@pytest.mark.parametrize("value", ["fast", np.array([0.1, 0.2]), float("nan"), None, [0.1]*3])
def test_a_controller_object_that_returns_no_number_is_named(value):
    with pytest.raises(UserInputError, match="controller_object _Returns: its command"):
        uwoc_mj.simulate(duration_s=3.0, controller_object=_Returns(value))


def test_one_number_of_any_numeric_type_is_a_command():
    runs = [uwoc_mj.simulate(duration_s=3.0, controller_object=_Returns(v))
            for v in (0.01, np.float32(0.01), np.array([0.01]), np.array(0.01, dtype=np.float64))]
    for r in runs[1:]:
        np.testing.assert_allclose(r.trace["u"], runs[0].trace["u"], rtol=1e-6)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"overrides": "seed=1"}, "overrides: expected a mapping"),
    ({"overrides": [("seed", 1)]}, "overrides: expected a mapping"),
    ({"overrides": {3: 1}}, "expected a dotted key"),
    ({"seed": "1"}, "seed"), ({"duration_s": -1.0}, "duration_s")])
def test_bad_library_arguments_are_named(kwargs, match):
    with pytest.raises(UserInputError, match=match):
        uwoc_mj.simulate(**{"duration_s": 0.5, **kwargs})
    with pytest.raises(UserInputError, match="scenario"):
        uwoc_mj.simulate(5)


def test_none_in_overrides_means_the_keys_default():
    s = uwoc_mj.load_scenario("default").with_(duration_s=0.5)
    explicit = uwoc_mj.simulate(s, overrides={"water.attenuation_per_m": 0.3})
    reset = uwoc_mj.simulate(explicit.scenario, overrides={"water.attenuation_per_m": None,
                                                           "seed": None})
    plain = uwoc_mj.simulate(s)
    assert reset.scenario.water.attenuation_per_m == plain.scenario.water.attenuation_per_m
    np.testing.assert_array_equal(reset.trace["v_d"], plain.trace["v_d"])


def test_trace_columns_are_read_only_arrays_and_name_their_keys():
    result = uwoc_mj.simulate(duration_s=1.0)
    assert result.trace["t_s"].shape == (10,)
    with pytest.raises(ValueError):
        result.trace["t_s"][0] = 1.0
    with pytest.raises(KeyError, match="not a trace column"):
        result.trace["phi"]
    assert np.all(np.diff(result.trace["t_s"]) > 0)


def test_cli_lists_runs_by_name_and_exports_a_world_that_loads_alone(tmp_path, capsys,
                                                                      monkeypatch):
    import mujoco

    monkeypatch.chdir(tmp_path)  # names work from any folder
    assert main(["scenarios"]) == 0
    listed = capsys.readouterr().out
    assert "two_axis" in listed and "laser_narrow_fov" in listed
    assert main(["run", "still_water", "--duration-s", "0.5", "--out", "r"]) == 0
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["name"] == "still_water"
    assert main(["run", "nonesuch"]) == 2
    assert "no shipped scenario" in capsys.readouterr().err
    assert main(["export", "blockage", "--out", "world.xml"]) == 0
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "world.xml"))
    assert model.nmocap == 2  # the scenario's two obstacles are in the exported world
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "scenario")
    assert key >= 0 and model.opt.timestep == 0.002
    assert main(["export", "blockage", "--out", "world.xml"]) == 2  # never overwritten
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and uwoc_mj.__version__ in capsys.readouterr().out


def test_the_exported_worlds_comment_gives_the_start_pose_of_its_keyframe(tmp_path):
    import math
    import xml.etree.ElementTree as ET

    import mujoco

    moved = tmp_path / "moved.toml"
    moved.write_text('name = "moved"\n[transmitter]\nposition_m = [3.0, 1.0, 2.5]\n'
                     '[receiver]\ninitial_pan_deg = 7.0\n')
    out = tmp_path / "moved.xml"
    assert main(["export", str(moved), "--out", str(out)]) == 0
    text = out.read_text()
    comment = text[text.index("<!--") + 4: text.index("-->")]
    words = " ".join(comment.split())
    assert 'Scenario "moved"' in words and 'Its start state is keyframe "scenario"' in words
    assert "start from keyframe" not in words and "x = 5 m" not in words
    assert "'home' is the model file's own pose, not this scenario's" in words
    ET.fromstring(text)  # still well-formed XML
    model = mujoco.MjModel.from_xml_path(str(out))
    qpos = model.key_qpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "scenario")]
    tx = re.search(r"tx_free: position \(([^)]*)\) m", comment).group(1)
    assert [float(v) for v in tx.split(",")] == pytest.approx(qpos[:3], abs=1e-3)
    assert qpos[:3] == pytest.approx([3.0, 1.0, 2.5])
    pan = float(re.search(r"rx_pan: (\S+) deg", comment).group(1))
    adr = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "rx_pan")]
    assert pan == pytest.approx(math.degrees(qpos[adr]), rel=1e-3)  # 4 digits printed
    assert pan == pytest.approx(math.degrees(math.atan2(1.0, 3.0)) + 7.0, rel=1e-3)


def test_a_users_estimator_plugs_in_behind_the_trackers_interface():
    """A wrapper around the built-in target_motion tracker: same trace as the built-in run."""
    from uwoc_mj.api.library import load_scenario
    from uwoc_mj.sim.loop import ClosedLoop
    from uwoc_mj.sim.world import World

    s = load_scenario("tracking_sway").with_(duration_s=6.0)
    builtin = ClosedLoop(World(s), np.random.default_rng(0)).receiver.tracker
    calls = []

    class Mine:
        def __getattr__(self, name):  # x, nis, axis_view, scan_deg, reset, coast
            return getattr(builtin, name)

        def step(self, reading, u_applied):
            calls.append(reading.v_d)
            return builtin.step(reading, u_applied)

    mine = uwoc_mj.simulate(s, estimator_object=Mine())
    reference = uwoc_mj.simulate(s)
    # It steps on every sample the supervisor tracks on (not while the first-light fit holds;
    # the tick that ends the fit hands over, and tracking steps from the next).
    assert len(calls) == np.sum(reference.trace["lock_state"] == 0) - 1 > 0
    assert np.array_equal(mine.trace["phi_rad"], reference.trace["phi_rad"])
    assert mine.metrics["estimator_object"].endswith(".Mine")  # recorded by its class
    assert mine.scenario.user_objects.estimator == mine.metrics["estimator_object"]
    with pytest.raises(UserInputError, match="step"):
        uwoc_mj.simulate(s, estimator_object=object())


class NamedLQR(_Returns):
    """A constant command under a class name of its own."""


def test_a_run_with_a_controller_object_is_recorded_as_such_and_not_replayed_without_it(
        tmp_path, capsys):
    result = uwoc_mj.simulate("still_water", duration_s=1.0, controller_object=NamedLQR(0.01))
    name = f"{__name__}.NamedLQR"
    assert result.metrics["controller"] == name and result.metrics["controller_object"] == name
    assert result.scenario.user_objects.controller == name
    folder = result.save(tmp_path / "mine")
    assert json.loads((folder / "metrics.json").read_text())["controller"] == name
    assert f'[user_objects]\ncontroller = "{name}"' in (folder / "scenario.toml").read_text()
    for argv in (["run", str(folder / "scenario.toml"), "--out", str(tmp_path / "again")],
                 ["render", str(folder)],
                 ["sweep", str(folder / "scenario.toml"), "--out", str(tmp_path / "sweep")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert f"{folder / 'scenario.toml'}: user_objects.controller" in err, err
        assert f"({name})" in err and "cannot be replayed without that object" in err
        assert "Traceback" not in err
    assert not (tmp_path / "again").exists() and not (tmp_path / "sweep").exists()
    assert not (folder / "video.mp4").exists()
    with pytest.raises(UserInputError, match="cannot be replayed"):
        uwoc_mj.simulate(folder / "scenario.toml")
    again = uwoc_mj.simulate(folder / "scenario.toml", controller_object=NamedLQR(0.01))
    np.testing.assert_array_equal(again.trace["phi_rad"], result.trace["phi_rad"])
    plain = uwoc_mj.simulate("still_water", duration_s=1.0)  # nothing recorded without one
    assert plain.metrics["controller"] == "lqr" and "controller_object" not in plain.metrics
    assert "user_objects" not in uwoc_mj.scenario.dumps(plain.scenario)


def test_an_estimator_object_is_recorded_by_its_class():
    from uwoc_mj.scenario import check_replayable

    s = uwoc_mj.load_scenario("still_water").with_({"user_objects.estimator": "mine.Tracker"})
    with pytest.raises(UserInputError, match=r"user_objects.estimator: .*\(mine.Tracker\)"):
        check_replayable(s, "x.toml")
    check_replayable(s, "x.toml", estimator=True)


def test_to_pandas_names_the_extra_that_brings_pandas():
    trace = uwoc_mj.simulate("still_water", duration_s=0.5).trace
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r"uwoc-mj\[pandas\]"):
            trace.to_pandas()
        return
    frame = trace.to_pandas()
    assert list(frame.columns) == list(trace) and len(frame) == trace.rows
