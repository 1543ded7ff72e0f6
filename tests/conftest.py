import importlib
import importlib.util
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test imports mujoco


@pytest.fixture(scope="session")
def backend():
    """The offscreen GL backend in use; skips the test where there is none."""
    from uwoc_mj.outputs.gl import RenderingUnavailable, ensure_gl_backend

    try:
        return ensure_gl_backend()
    except RenderingUnavailable as error:
        pytest.skip(f"no offscreen OpenGL here: {error}")


@pytest.fixture
def native():
    """The belief's extension module (belief.c, ``belief_native.MODULE``); the vector
    kernels' state (``vector``) restored afterwards (tests/test_belief_vector.py,
    tests/test_moving_fit_native.py)."""
    from uwoc_mj.tracking import belief_native

    module = importlib.import_module(belief_native.MODULE)
    before = module.vector(-1)
    yield module
    module.vector(int(before))


@pytest.fixture(scope="session")
def load_benchmark():
    """A loader of benchmarks/NAME.py as a module (the benchmarks are scripts, not a
    package): ``load_benchmark("zoo_turbulence")``."""
    def load(name: str):
        spec = importlib.util.spec_from_file_location(
            name, Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load


def _hypothesis_profiles() -> None:
    """Bounded fuzzing, derandomised unless asked: 'default' and 'ci' (the same 100 examples
    every run: the suite is deterministic), 'fresh' (HYPOTHESIS_PROFILE=fresh: a new sample of
    100 each run, for looking), 'long' (HYPOTHESIS_PROFILE=long: 2000, a deeper search).
    A fresh sample found the concentrator refused as a table (tests/test_fuzz.py's example)."""
    try:
        from hypothesis import settings
    except ImportError:
        return
    settings.register_profile("default", max_examples=100, derandomize=True)
    settings.register_profile("ci", max_examples=100, derandomize=True, print_blob=True)
    settings.register_profile("fresh", max_examples=100)
    settings.register_profile("long", max_examples=2000)
    default = "ci" if os.environ.get("CI", "").lower() == "true" else "default"
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", default))


_hypothesis_profiles()
