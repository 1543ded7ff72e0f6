import os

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
