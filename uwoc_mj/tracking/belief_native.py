"""The belief tracker's compiled grid arithmetic (``belief.c``), built with the package.

Why C: a period's update is a dozen numpy calls over the 31 x 31 grid (the response at each
node, the likelihood, the posterior and its total, the gain's update, the moments), each a
few microseconds of call overhead on arrays too small to amortise it; one C pass does all of
it (docs/performance.md). ``belief.c`` is compiled by the package's build (``setup.py``:
``pip install .`` and the wheel it makes, or ``python setup.py build_ext --inplace`` in a
checkout used in place) into the extension module ``uwoc_mj.tracking._belief``
(``belief_module.c``), whose functions take the numpy arrays as buffers (no copies; a
ctypes call spends more converting its two dozen arguments than the arithmetic takes), once
each a period; the light evidence's sums over a turn (``light_evidence.py``) take its Python
lists. The period's scalar state (the prediction's loop, the rate filters' update, the zoom
check and the confidence, the gate's positions, the fading, the export, the process noise's
scale, the light evidence's lists) is written in belief_module.c on the Python objects as
kept, with Python's own float operations (the same bits as ``belief.py``'s Python methods,
tests/test_belief_scalar_native.py). The re-zoom's matrices, the likelihood's widening
table for a new grid cell and the in-view table's cosines are built here too (rarely: each
costs tens of numpy calls, or passes over the 10001-entry response table).
Nothing is compiled at run time.

``belief.py``'s numpy methods stay as the reference the tests hold the kernel to
(``BeliefTracker(kernel="numpy")``); a run uses the kernel and refuses, naming the build
command, when it is not built (:func:`missing`), as the vehicle's hydrodynamics do.
"""

from __future__ import annotations

from uwoc_mj.resources import (
    build_command,  # noqa: F401 - the command its refusals name
    extension_functions,
    extension_missing,
)

#: The extension module built from belief.c.
MODULE = "uwoc_mj.tracking._belief"
#: belief.c's argument layout (uwoc_belief_layout); 13 since the module gained ``exp`` and
#: ``exp_replica`` (a build from before is reported stale, with the rebuild, not met with an
#: AttributeError in the first call of either), 14 since ``moving_scores`` (the moving
#: first-light fit's grid, ``supervisor._moving_scores``), 15 since the update's out holds 9
#: entries (the prior's sums of w e and w e^2, read by no one, no longer made), 16 since
#: ``turn_fit`` and ``take_rate`` (the light evidence's fit and the rate filters' update by
#: the sway's rate, in one call each), the sway fit's ``gather_columns`` and ``row_sums`` and
#: ``coasted`` (``coasted_bearing``) and ``evidence`` (the light evidence's ``evidence_of``).
LAYOUT = 17
#: What the compiled arithmetic is called where a kernel is chosen (``kernel`` of the belief
#: tracker and of the light evidence; the Kalman filters' kernel is called the same).
COMPILED = "c"

_loaded: dict[str, object] = {}


class NativeBuildError(RuntimeError):
    """The belief tracker's compiled arithmetic is not built, or built from another
    belief.c."""


def _module():
    import importlib

    return importlib.import_module(MODULE)


def missing() -> str | None:
    """None if the compiled grid arithmetic loads and fits this belief_native.py; else what
    is wrong and the command that fixes it."""
    return extension_missing(_module, MODULE, LAYOUT,
                             "the belief tracker's compiled grid arithmetic", "tracking/belief.c")


def functions():
    """(update, moments, qpd_terms, in_view, turn_sums, interpolation, kernel,
    view_cosines, ndtr, ndtri, advance, take_moments, finish, gate, fading, export,
    process_scale, window, posterior, diffuse, widen_table, resample, table_interp,
    view_table, moving_scores, turn_fit, take_rate, gather_columns, row_sums, coasted,
    evidence, solve_normal): the
    module's functions (belief_module.c; loaded once)."""
    return extension_functions(_loaded, _module, missing, NativeBuildError,
                               ("update", "moments", "qpd_terms", "in_view", "turn_sums",
                                "interpolation", "kernel", "view_cosines", "ndtr",
                                "ndtri", "advance", "take_moments", "finish", "gate",
                                "fading", "export", "process_scale", "window",
                                "posterior", "diffuse", "widen_table",
                                "resample", "table_interp", "view_table",
                                "moving_scores", "turn_fit", "take_rate",
                               "gather_columns", "row_sums", "coasted", "evidence",
                                "solve_normal"))
