"""Start-up: a run imports only what it uses, and ``import uwoc_mj`` still registers
the Gymnasium environment, whichever of the two is imported first. Each case runs in a fresh
interpreter, since this test process has imported everything already."""

from __future__ import annotations

from helpers import fresh_python

#: What a plain run (no plots, video, recording, sweep, environment) must not import: GL
#: included (the CLI sets MuJoCo's MUJOCO_GL=disable for what draws nothing).
HEAVY = ("gymnasium", "filterpy", "scipy.stats", "scipy.optimize", "matplotlib", "rerun",
         "cv2", "av", "ray", "pyarrow", "OpenGL", "glfw")


def test_a_plain_run_imports_none_of_the_heavy_modules(tmp_path):
    done = fresh_python(
        "import sys\n"
        "from uwoc_mj.cli import main\n"
        "try:\n"
        f"    main(['run', '--duration-s', '0.3', '--out', {str(tmp_path / 'run')!r}])\n"
        "except SystemExit as stop:\n"
        "    assert not stop.code, stop.code\n"
        f"print('LOADED', [m for m in {HEAVY!r} if m in sys.modules])\n")
    assert done.returncode == 0, done.stderr
    assert "LOADED []" in done.stdout, done.stdout
    assert (tmp_path / "run" / "metrics.json").exists()


def test_importing_uwoc_mj_then_gymnasium_registers_the_environment():
    done = fresh_python(
        "import sys\n"
        "import uwoc_mj\n"
        "assert 'gymnasium' not in sys.modules\n"
        "import gymnasium as gym\n"
        "env = gym.make('uwoc_mj/Align-v0', duration_s=0.5)\n"
        "obs, info = env.reset(seed=0)\n"
        "print('OBS', len(obs))\n"
        "print('FINDERS', sum(type(f).__name__ == '_RegisterWhenGymnasiumLoads'"
        " for f in sys.meta_path))\n")
    assert done.returncode == 0, done.stderr
    assert "OBS" in done.stdout and "FINDERS 0" in done.stdout, done.stdout


def test_a_look_up_of_gymnasium_before_its_import_does_not_lose_the_registration():
    done = fresh_python(
        "import importlib.util, sys\n"
        "import uwoc_mj\n"
        "assert importlib.util.find_spec('gymnasium') is not None\n"  # as a library probing
        "assert 'gymnasium' not in sys.modules\n"
        "import gymnasium as gym\n"
        "print('REGISTERED', 'uwoc_mj/Align-v0' in gym.envs.registry)\n")
    assert done.returncode == 0, done.stderr
    assert "REGISTERED True" in done.stdout, done.stdout


def test_importing_gymnasium_then_uwoc_mj_registers_the_environment():
    done = fresh_python(
        "import gymnasium as gym\n"
        "import uwoc_mj\n"
        "print('REGISTERED', 'uwoc_mj/Align-v0' in gym.envs.registry)\n"
        "gym.make('uwoc_mj:uwoc_mj/Align-v0', duration_s=0.5).close()\n")
    assert done.returncode == 0, done.stderr
    assert "REGISTERED True" in done.stdout


def test_importing_the_package_loads_only_what_python_started_with():
    # `python -m uwoc_mj` and the uwoc-mj script import the package before uwoc_mj/__main__.py
    # takes Ctrl-C and SIGTERM: what that import loads is time in which a signal still ends
    # Python with a traceback. The package's __init__ and resources.py load nothing new but
    # __future__ (their annotations' import, a few lines).
    done = fresh_python(
        "import sys\n"
        "before = set(sys.modules)\n"
        "import uwoc_mj\n"
        "print('NEW', sorted(m for m in set(sys.modules) - before\n"
        "                    if not m.startswith('uwoc_mj')))\n")
    assert done.returncode == 0, done.stderr
    assert "NEW ['__future__']" in done.stdout, done.stdout
