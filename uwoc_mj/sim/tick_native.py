"""The closed loop's compiled per-tick helpers (``servo_command.c``, ``tick_module.c``), built
with the package into ``uwoc_mj.sim._tick``.

Why C: the servo command stage (``sim/servo_command.py``, ``ServoCommand.plan``) is some 30
float operations an axis spread over five small Python functions, about a fifth of the
Python bytecodes a control period executes (``benchmarks/tick_bytecodes.py``); a trace row's
measurement and pointing columns are 30-odd single-element writes into a numpy row, and a
hull's attitude columns its Euler angles from the quaternion. The C
does the stage's operations in the same order (no fused multiply-adds), so its Goal
Velocities and state are the Python reference's bit for bit (tests/test_tick_native.py),
``put`` writes the same floats and ``attitude`` the same angles (CPython's ``math.atan2``
written out). Nothing is compiled at run time.

Without the build the loop uses the Python reference of each (the same numbers, slower), as
the receivers' responses do (``optics/receivers_native.py``).
"""

from __future__ import annotations

from uwoc_mj.resources import optional_extension

#: The extension module built from servo_command.c and tick_module.c.
MODULE = "uwoc_mj.sim._tick"
#: servo_command.c's layout (uwoc_servo_layout) and its count of the stage's numbers.
LAYOUT = 1
N_PARAMS = 8

_loaded: dict[str, object] = {}


def module():
    """The compiled module, or None when it is not built or was built from another
    servo_command.c (loaded once)."""
    return optional_extension(_loaded, MODULE, {"layout": LAYOUT, "n_params": N_PARAMS})


def put_python(row, index: tuple[int, ...], values) -> None:
    """``row[index[i]] = values[i]`` for each i: the reference of the compiled ``put``."""
    for i, v in zip(index, values, strict=True):
        row[i] = v


def put_function():
    """The compiled ``put`` when built, else :func:`put_python`."""
    found = module()
    return put_python if found is None else found.put
