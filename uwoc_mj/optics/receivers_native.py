"""The lens and quadrant receivers' compiled responses (``receivers.c``), built with the package.

Why C: a quadrant tracker asks for its receiver's response 9 times a control period (the sum's
rho(theta) and each axis's qpd_pan, each with a central-difference slope), on optics that never
change, and each Python evaluation is a chain of small functions (2-3 us; 60 us when the spot
overlaps the detector's edge and its sunflower sample is counted with numpy). ``receivers.c``
does the same operations in the same order, so the values are the Python reference's bit for
bit (tests/test_receivers_native.py); it is compiled by the package's build (``setup.py``)
into ``uwoc_mj.optics._receivers`` (``receivers_module.c``). Nothing is compiled at run time.

Without the build the receivers use their Python arithmetic (the same numbers, slower): the
optics serve every part of the package, design checks and the paper's abstract model included.
"""

from __future__ import annotations

from uwoc_mj.resources import optional_extension

#: The extension module built from receivers.c.
MODULE = "uwoc_mj.optics._receivers"
#: receivers.c's argument layout (uwoc_receivers_layout).
LAYOUT = 2

_loaded: dict[str, object] = {}


def module(unit_disc):
    """The compiled module with ``unit_disc`` (the quadrant's (n, 2) sample points) stored,
    or None when it is not built or was built from another receivers.c (loaded once)."""
    first = "module" not in _loaded
    found = optional_extension(_loaded, MODULE, {"layout": LAYOUT})
    if first and found is not None:
        found.sample(unit_disc)
    return found
