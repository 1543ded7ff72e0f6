"""The shipped Kalman filters' compiled predict and update (``kalman.c``), built with the package.

Why C: a period of the paper's filter was about 28 small numpy calls (``numpy.dot`` on 3 x 3
matrices, scipy's inverse of a 2 x 2 S), each 1-12 us of call overhead for a few dozen
multiply-adds; the same arithmetic in one C call takes under a microsecond
(docs/performance.md). ``kalman.c`` is compiled by the package's build (``setup.py``: ``pip
install .`` and the wheel it makes, or ``python setup.py build_ext --inplace`` in a checkout
used in place) into the extension module ``uwoc_mj.tracking._kalman``
(``kalman_module.c``), which changes x and P in place and takes the rest as buffers or
floats. Nothing is compiled at run time.

The numpy arithmetic stays as the reference the tests hold the kernel to, to 1e-12
(``engine="numpy"`` of the paper's filters, which is filterpy's bit for bit, and
``kernel="numpy"`` of the bearing filters); a run uses the kernel and refuses, naming the
build command, when it is not built (:func:`missing`), as the belief tracker does. A tracker
kind a user writes in Python needs none of this.
"""

from __future__ import annotations

import numpy as np

from uwoc_mj.resources import (
    build_command,  # noqa: F401 - the command its refusals name
    extension_functions,
    extension_missing,
)
from uwoc_mj.tracking.fading import FadingVarianceEstimator

#: The extension module built from kalman.c.
MODULE = "uwoc_mj.tracking._kalman"
#: kalman.c's argument layout (uwoc_kalman_layout).
LAYOUT = 13
#: What the compiled kernel is called where an engine or kernel is chosen.
COMPILED = "c"
#: What the shipped filters' engines are called: the kernel, and numpy's reference.
KERNELS = (COMPILED, "numpy")
#: The status codes of ``update`` (kalman.c's uwoc_kalman_update).
UPDATED, REJECTED, SINGULAR, NOT_FINITE = 0, 1, 2, 3
#: ``quadrant_measure``'s own: no row to update with.
NO_ROWS = 4

_loaded: dict[str, object] = {}


class NativeBuildError(RuntimeError):
    """The Kalman filters' compiled arithmetic is not built, or built from another kalman.c."""


def _module():
    import importlib

    return importlib.import_module(MODULE)


def missing() -> str | None:
    """None if the compiled predict and update load and fit this kalman_native.py; else what
    is wrong and the command that fixes it."""
    return extension_missing(_module, MODULE, LAYOUT, "the Kalman filters' compiled arithmetic",
                             "tracking/kalman.c")


def functions():
    """(predict, update, mix, paper_step, target_measure, two_axis_step,
    quadrant_measure, range_observe, quadrant_step, target_step, circular_step): the module's
    functions (kalman_module.c; loaded once)."""
    return extension_functions(_loaded, _module, missing, NativeBuildError,
                               ("predict", "update", "mix", "paper_step", "target_measure",
                                "two_axis_step", "quadrant_measure", "range_observe",
                                "quadrant_step", "target_step", "circular_step"))


def paper_period():
    """``period.c``'s ``paper_period`` (the paper tracker's tracking period whole, the
    supervisor's steady path included: ``supervisor.py``; around another kind's own step,
    :func:`steady_period`), or None where the module is not built (the Python methods then,
    the same numbers)."""
    return None if missing() is not None else _module().paper_period


def steady_period(tracker, own_step: tuple | None = None):
    """(``paper_period``, ``tracker``, None, None, None, ``own_step``): the supervisor's
    steady period in one call around a tracker's own ``step`` (called from it as
    ``Supervisor.tick`` calls it, then ``Supervisor._views``), for a kind without a
    posterior's own tests of a move (``TrackerKind.compiled_period``;
    ``Supervisor._compiled_plan`` decides where it applies); ``own_step``: the constants of
    ``period.c``'s compiled stand-in for that step and those views (the quadrant tracker's,
    ``QuadrantKF.compiled_period``), else None. None where :func:`paper_period` is."""
    function = paper_period()
    return None if function is None else (function, tracker, None, None, None, own_step)


#: The kinds of bearing tracker whose own step ``period.c`` compiles (:func:`own_step`).
OWN_QUADRANT, OWN_CIRCULAR, OWN_TARGET = 1, 2, 3


#: The fading estimator's methods a compiled step does the work of (:func:`own_step`).
ESTIMATOR_METHODS = {"update": FadingVarianceEstimator.update,
                     "value": FadingVarianceEstimator.value}


def own_step(kind: int, methods: dict, max_rejections: int,
             model_variance: float | None = None, deg: float | None = None) -> tuple:
    """The constants of ``period.c``'s compiled step of a bearing tracker of ``kind``
    (:data:`OWN_QUADRANT`, :data:`OWN_CIRCULAR`, :data:`OWN_TARGET`), for
    :func:`steady_period`: the kind, the tracker's ``methods`` it stands in for, the fading
    estimator's type and its methods (:data:`ESTIMATOR_METHODS`), numpy.array, the bearing
    filters' MAX_REJECTIONS, the update's status codes, and the quadrant's model variance
    and DEG (the target-motion IMM's: its models' methods and V_FLOOR)."""
    return (kind, methods, FadingVarianceEstimator, ESTIMATOR_METHODS, np.array,
            max_rejections, NO_ROWS, SINGULAR, REJECTED, model_variance, deg)


def compiled_own_step():
    """``period.c``'s ``own_step(plan, reading, applied_u)``: a compiled period's plan's own
    step of its tracker for ``Supervisor.tick`` (``(x, views)``, or None where the methods
    take the period), or None where the module is not built."""
    return None if missing() is not None else _module().own_step


def compiled_as_defined():
    """``period.c``'s ``as_defined`` (``supervisor.as_defined``'s test in one call, held to
    it by tests/test_paper_period.py), or None where the module is not built."""
    return None if missing() is not None else _module().as_defined


def lock_states() -> tuple[int, int] | None:
    """(TRACK, HELD) as ``period.c`` has them (``lock_states.h``), or None where the module
    is not built."""
    if missing() is not None:
        return None
    found = _module()
    return found.TRACK_STATE, found.HELD_STATE


def hold(array, writable: bool = True):
    """``array`` (a C-contiguous float64 numpy array) bound once for the kernels: a capsule
    owning its buffer (``hold`` in ``kalman_module.c``, ``py_buffer.h``'s ``uwoc_hold``) that
    every buffer argument takes in the array's place, so that a call acquires no buffer
    (numpy builds the array's format string at each acquisition); held for reading unless
    ``writable`` (a kernel that writes it refuses it). ``array`` itself when the module is
    built without it. The capsule keeps ``array`` alive while it lives (a resize with
    ``refcheck=False`` it would not stop: ``py_buffer.h``; held arrays are never resized)."""
    found = getattr(_module(), "hold", None)
    return array if found is None else found(array, writable)


def check_kernel(kernel: str) -> str:
    """``kernel`` if it is one of :data:`KERNELS`, else a ValueError naming them."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {list(KERNELS)}, got {kernel!r}")
    return kernel
