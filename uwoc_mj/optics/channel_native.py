"""The channel's compiled arithmetic (``channel.c``, ``channel_module.c``), built with the
package into ``uwoc_mj.optics._channel``: the geometry of ``Channel.geometry``
(``channel.py``), the physical chain's four quadrant samples (``chains.py``) and the
aperture's seven rays and their test against the bubbles (``Channel._aperture_clear``), each
the Python reference's numbers bit for bit (tests/test_channel_native.py,
tests/test_bubbles_native.py). Without the build they are computed in Python.
"""

from __future__ import annotations

from uwoc_mj.resources import optional_extension

#: The extension module built from channel.c.
MODULE = "uwoc_mj.optics._channel"
#: channel.c's argument layout (its ``layout``).
LAYOUT = 2

_loaded: dict[str, object] = {}


def module():
    """The compiled module, or None when it is not built or was built from another
    channel.c (loaded once)."""
    return optional_extension(_loaded, MODULE, {"layout": LAYOUT})
