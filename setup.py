"""The package's compiled parts: the vehicles' hydrodynamics, uwoc_mj.motion._fossen, the
belief tracker's grid arithmetic, uwoc_mj.tracking._belief, the Kalman filters' predict
and update, uwoc_mj.tracking._kalman, the lens and quadrant receivers' responses,
uwoc_mj.optics._receivers, the channel's geometry and ray casts, uwoc_mj.optics._channel,
the closed loop's per-tick helpers (the servo command stage, the trace row's writes, the
drifts' and the thruster pilot's periods, a whole period's physics), uwoc_mj.sim._tick, and
the Gymnasium task's step read out of its trace row and its action taken, uwoc_mj.api._env.
None links against libmujoco: _channel and _tick call MuJoCo's own functions (mj_ray,
mju_quat2Mat, mju_subQuat, mj_step1, mj_step2, mj_step) through the addresses
uwoc_mj/optics/channel_native.py finds in the libmujoco the mujoco package loaded, with the
record of the MuJoCo headers they were compiled against checked first.

Everything else is in pyproject.toml. ``pip install .`` (and the wheel it builds) compiles it;
a checkout used in place (PYTHONPATH) builds it with ``python setup.py build_ext --inplace``.
Needs a C compiler and the Python headers; MuJoCo's headers come from the mujoco wheel (a
build requirement), and _fossen is valid only with the MuJoCo it was compiled against
(uwoc_mj/motion/native.py checks).
"""

import importlib.util
import os

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


def mujoco_include() -> str:
    """The headers the mujoco wheel ships (mujoco/include), found without importing it."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("building uwoc_mj.motion._fossen needs the mujoco package installed "
                         "(its headers): pip install 'mujoco>=4.0,<5'")
    include = os.path.join(list(spec.submodule_search_locations)[0], "include")
    if not os.path.isfile(os.path.join(include, "mujoco", "mujoco.h")):
        raise SystemExit(f"building uwoc_mj.motion._fossen: no MuJoCo headers in {include}")
    return include


class BuildExt(build_ext):
    """Finds MuJoCo's headers when the build runs (not when setup.py is read)."""

    def build_extensions(self):
        include = mujoco_include()
        for ext in self.extensions:
            ext.include_dirs.append(include)
        super().build_extensions()


#: No contraction into fused multiply-adds: each plain-C part is held to its Python or numpy
#: reference, which rounds each step, bit for bit.
EXACT_FLAGS = ["-O2", "-ffp-contract=off"] if os.name != "nt" else []
LIBM = ["m"] if os.name != "nt" else []


def plain_c(module: str, sources: list[str], depends: tuple[str, ...] = ()) -> Extension:
    """The extension ``module`` of plain C (no MuJoCo) from ``sources``, rebuilt when one of
    the shared headers ``depends`` (paths under uwoc_mj/) changes."""
    return Extension(module, sources=[f"uwoc_mj/{c}" for c in sources],
                     depends=[f"uwoc_mj/{h}" for h in depends],
                     extra_compile_args=EXACT_FLAGS, libraries=LIBM)


setup(
    ext_modules=[
        Extension(
            "uwoc_mj.motion._fossen",
            sources=["uwoc_mj/motion/fossen.c", "uwoc_mj/motion/fossen_module.c"],
            extra_compile_args=["-O2"] if os.name != "nt" else [],
            libraries=LIBM,
        ),
        plain_c("uwoc_mj.tracking._belief", ["tracking/belief.c", "tracking/belief_module.c"],
                ("py_math.h", "tracking/belief.h")),
        plain_c("uwoc_mj.tracking._kalman", ["tracking/kalman.c", "tracking/kalman_module.c",
                                                    "tracking/period.c"],
                ("py_buffer.h", "py_math.h", "tracking/lock_states.h",
                 "tracking/kalman.h")),
        plain_c("uwoc_mj.optics._receivers",
                ["optics/receivers.c", "optics/receivers_module.c"],
                ("py_buffer.h", "py_math.h")),
        plain_c("uwoc_mj.optics._channel", ["optics/channel.c", "optics/channel_module.c"],
                ("py_buffer.h", "py_math.h")),
        plain_c("uwoc_mj.sim._tick", ["sim/servo_command.c", "sim/tick_module.c",
                                               "sim/stepper.c"],
                ("py_buffer.h", "py_math.h")),
        plain_c("uwoc_mj.api._env", ["api/env_module.c"], ("py_buffer.h",)),
    ],
    cmdclass={"build_ext": BuildExt},
)
