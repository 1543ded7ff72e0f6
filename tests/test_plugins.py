"""A user's kinds from their own package: the ``uwoc_mj.kinds`` entry points.

The toy package of ``plugin_toy.py`` (a beam, a tracker and a controller, as
docs/architecture.md shows it) is pip-installed into a fresh venv beside uwoc-mj; there its
kinds run through ``uwoc-mj run``, a replay of the run folder, ``sweep``, ``sweep --resume``,
``bench``, ``schema`` and ``uwoc_mj.simulate``, and the folders it made are refused here,
where the plugin is not installed, naming the plugin and the kind (exit 2). A broken plugin
is named too.

The venv is made with ``venv --without-pip``, and a ``.pth`` file gives it this interpreter's
site-packages (what ``--system-site-packages`` gives a venv made from a system Python: this
interpreter is usually a venv itself, whose own packages that flag would not reach). The toy
is installed as the wheel its build makes (``plugin_toy.write_wheel``: pip needs no build
backend for a wheel, and neither setuptools' ``bdist_wheel`` nor ``wheel`` is in every venv)
with ``pip install --no-deps --no-index``: offline. uwoc-mj is seen there as it is here:
installed (CI) or through ``PYTHONPATH`` (a checkout), which the commands inherit.
"""

import importlib.util
import json
import os
import re
import site
import subprocess
import sys
import tomllib
from pathlib import Path

import plugin_toy
import pytest
from plugin_toy import MODULE, PYPROJECT, SCENARIO, write_wheel

import uwoc_mj
from uwoc_mj import config
from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError

TIMEOUT_S = 300
DOCS = Path(__file__).resolve().parent.parent / "docs" / "architecture.md"


def _missing_tools() -> str | None:
    for module in ("venv", "pip"):
        if importlib.util.find_spec(module) is None:
            return module
    return None


def _call(python, *args, cwd):
    result = subprocess.run([str(python), *args], cwd=cwd, capture_output=True, text=True,
                            timeout=TIMEOUT_S, env={**os.environ})
    return result


def _uwoc(python, *args, cwd):
    result = _call(python, "-m", "uwoc_mj", *args, cwd=cwd)
    assert result.returncode == 0, (args, result.stdout[-2000:], result.stderr[-2000:])
    return result


@pytest.fixture(scope="module")
def plugin_python(tmp_path_factory):
    """(python of a venv with the toy plugin installed, a folder to work in)."""
    missing = _missing_tools()
    if missing is not None:  # reported as a skip with its reason, never passed silently
        pytest.skip(f"cannot install a plugin into a venv here: no {missing} module")
    root = tmp_path_factory.mktemp("plugin")
    wheel = write_wheel(root)
    env = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True,
                   timeout=TIMEOUT_S)
    python = env / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True, timeout=TIMEOUT_S).stdout.strip()
    # addsitedir, not a bare path: the parent's own .pth files (editable installs) count too.
    (Path(purelib) / "parent_site.pth").write_text("".join(
        f"import site; site.addsitedir({path!r})\n" for path in site.getsitepackages()))
    result = _call(python, "-m", "pip", "install", "--no-deps", "--no-index", "--quiet",
                   "--disable-pip-version-check", str(wheel), cwd=root)
    assert result.returncode == 0, result.stderr[-3000:]
    (root / "toy.toml").write_text(SCENARIO)
    return python, root


@pytest.fixture(scope="module")
def made_with_plugin(plugin_python):
    """Run and sweep folders made in the plugin's venv, and what its commands printed."""
    python, root = plugin_python
    _uwoc(python, "run", "toy.toml", "--out", "run", cwd=root)
    _uwoc(python, "run", "run/scenario.toml", "--out", "replay", cwd=root)
    _uwoc(python, "sweep", "toy.toml", "--seeds", "0", "--controllers", "toy_nudge,lqr",
          "--jobs", "1", "--out", "sweep", cwd=root)
    folders = sorted(p for p in (root / "sweep").rglob("trace.csv"))
    assert len(folders) == 2
    redo = folders[0].parent
    trace = folders[0].read_bytes()
    for f in redo.iterdir():
        f.unlink()
    redo.rmdir()
    resumed = _uwoc(python, "sweep", "--out", "sweep", "--resume", cwd=root)
    schema = _uwoc(python, "schema", cwd=root).stdout
    bench = _uwoc(python, "bench", "toy.toml", "--repeats", "1", "--duration-s", "0.5",
                  "--json", cwd=root).stdout
    simulate = _call(python, "-c", "import uwoc_mj; r = uwoc_mj.simulate('toy.toml', "
                     "seed=3); s = uwoc_mj.load_scenario('run/scenario.toml'); print(r.metrics["
                     "'controller'], r.scenario.transmitter.beam.kind, s.estimator.kind)",
                     cwd=root)
    assert simulate.returncode == 0, simulate.stderr[-2000:]
    return {"root": root, "redone": (redo, trace), "resumed": resumed, "schema": schema,
            "bench": bench, "simulate": simulate.stdout}


def test_a_plugins_kinds_run_through_every_command_where_it_is_installed(made_with_plugin):
    root = made_with_plugin["root"]
    written = (root / "run" / "scenario.toml").read_text()
    for line in ("# plugin uwoc-toy-kinds 0.1.0: transmitter.beam = 'toy_cone'",
                 "# plugin uwoc-toy-kinds 0.1.0: estimator.kind = 'toy_stare'",
                 "# plugin uwoc-toy-kinds 0.1.0: controller.kind = 'toy_nudge'"):
        assert line in written.splitlines()
    table = tomllib.loads(written)
    assert table["transmitter"]["beam"] == "toy_cone" and table["controller"]["kind"] == (
        "toy_nudge")
    # The run folder replays to the same numbers.
    assert (root / "replay" / "trace.csv").read_bytes() == (root / "run" / "trace.csv"
                                                            ).read_bytes()
    metrics = json.loads((root / "run" / "metrics.json").read_text())
    assert metrics["controller"] == "toy_nudge"
    # sweep --resume ran the missing run again, to the same trace.
    redo, trace = made_with_plugin["redone"]
    assert (redo / "trace.csv").read_bytes() == trace
    plan = json.loads((root / "sweep" / "sweep.json").read_text())
    assert {"key": "estimator.kind", "kind": "toy_stare", "distribution": "uwoc-toy-kinds",
            "version": "0.1.0"} in plan["plugins"]
    schema = json.loads(made_with_plugin["schema"])
    assert "toy_cone" in json.dumps(schema["properties"]["transmitter"])
    assert json.loads(made_with_plugin["bench"].strip().splitlines()[-1])
    assert made_with_plugin["simulate"].split() == ["toy_nudge", "toy_cone", "toy_stare"]


def test_where_the_plugin_is_missing_its_folders_are_refused_naming_it(made_with_plugin,
                                                                      tmp_path, capsys):
    root = made_with_plugin["root"]
    assert "uwoc-toy-kinds" not in config.load_plugins()  # not installed in this interpreter
    expected = ("transmitter.beam: 'toy_cone' is a kind of the plugin uwoc-toy-kinds 0.1.0, "
                "not installed here; expected that plugin installed (pip install "
                "uwoc-toy-kinds) to run this again")
    for args in (["run", str(root / "run" / "scenario.toml"), "--out", str(tmp_path / "r")],
                 ["render", str(root / "run"), "--out", str(tmp_path / "v.mp4")]):
        assert main(args) == 2, args
        error = capsys.readouterr().err
        assert expected in error and "Traceback" not in error, error
    assert not (tmp_path / "r").exists() and not (tmp_path / "v.mp4").exists()
    assert main(["sweep", "--out", str(root / "sweep"), "--resume"]) == 2
    error = capsys.readouterr().err
    assert f"{root / 'sweep' / 'sweep.json'}: " in error
    assert "'toy_cone' is a kind of the plugin uwoc-toy-kinds 0.1.0" in error
    with pytest.raises(UserInputError, match="plugin uwoc-toy-kinds"):
        uwoc_mj.load_scenario(root / "run" / "scenario.toml")


def test_a_render_of_a_plugins_run_works_where_it_is_installed(made_with_plugin,
                                                               plugin_python, backend):
    python, root = plugin_python
    _uwoc(python, "render", "run", "--out", "run/video.mp4", "--to-s", "0.5", cwd=root)
    assert (root / "run" / "video.mp4").stat().st_size > 0


class _Dist:
    name, version = "uwoc-broken", "9.9"


class _Point:
    """An entry point of group uwoc_mj.kinds whose module does what ``load`` does."""

    dist, name, module = _Dist(), "broken", "uwoc_broken"

    def __init__(self, load):
        self.load, self.value = load, "uwoc_broken"


def _import_error():
    raise ModuleNotFoundError("No module named 'uwoc_broken'")


def _bad_tracker():
    from dataclasses import dataclass

    from uwoc_mj.tracking.registry import TRACKERS, TrackerConfig, TrackerKind

    class Lazy(TrackerKind):
        """A tracker without methods."""

        @dataclass(frozen=True)
        class Config(TrackerConfig):
            pass

    TRACKERS.register("lazy")(Lazy)


@pytest.mark.parametrize(("load", "why"), [
    (_import_error, "ModuleNotFoundError: No module named 'uwoc_broken'"),
    (_bad_tracker, "TypeError: estimator kind 'lazy': Lazy lacks from_config, reset, "
                   "scan_deg, step, coast"),
])
def test_a_broken_plugin_is_named_and_exits_2(load, why, monkeypatch, tmp_path, capsys):
    import importlib.metadata

    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda group: [_Point(load)] if group == config.PLUGIN_GROUP else [])
    monkeypatch.setattr(config, "_loaded", None)
    assert main(["run", "--duration-s", "0.2", "--out", str(tmp_path / "r")]) == 2
    error = capsys.readouterr().err
    assert ("uwoc-mj: error: plugin uwoc-broken 9.9: its entry point broken = 'uwoc_broken' "
            "(group uwoc_mj.kinds) failed to load its kinds: ") in error
    assert why in error and "Traceback" not in error
    assert not (tmp_path / "r").exists()
    assert main(["schema"]) == 2
    assert "plugin uwoc-broken 9.9" in capsys.readouterr().err


def test_ray_workers_load_the_plugin_before_they_read_a_run(made_with_plugin, plugin_python):
    pytest.importorskip("ray")
    python, root = plugin_python
    _uwoc(python, "sweep", "toy.toml", "--seeds", "0", "--controllers", "toy_nudge",
          "--engine", "ray", "--jobs", "1", "--out", "ray", cwd=root)
    run = root / "ray" / "toy_nudge-seed0"
    assert "# plugin uwoc-toy-kinds 0.1.0: controller.kind = 'toy_nudge'" in (
        run / "scenario.toml").read_text()
    assert (run / "trace.csv").read_bytes() == (
        root / "sweep" / "toy_nudge-seed0" / "trace.csv").read_bytes()  # the local run's


def test_the_docs_plugin_package_is_whole():
    """plugin_toy.py reads the package from docs/architecture.md (written there once): the
    pyproject's entry point names the module the docs show, which compiles, and the scenario
    names the module's three kinds."""
    assert DOCS == plugin_toy.DOCS
    project = tomllib.loads(PYPROJECT)["project"]
    assert project["entry-points"]["uwoc_mj.kinds"] == {"toy": "uwoc_toy_kinds"}
    compile(MODULE, "uwoc_toy_kinds/__init__.py", "exec")
    names = re.findall(r'@\w+\.register\("(\w+)"\)', MODULE)
    assert names == ["toy_cone", "toy_stare", "toy_nudge"]
    assert all(f'"{name}"' in SCENARIO for name in names)
