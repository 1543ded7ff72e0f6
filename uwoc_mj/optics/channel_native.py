"""The channel's compiled arithmetic (``channel.c``, ``channel_module.c``), built with the
package into ``uwoc_mj.optics._channel``: the geometry of ``Channel.geometry``
(``channel.py``), the physical chain's four quadrant samples (``chains.py``), the
aperture's seven rays and their test against the bubbles (``Channel._aperture_clear``) and
the measurement after the geometry for the paper's and the physical chain on the paper's LED
or a Gaussian beam (``Channel.measure``, ``Channel._bind_measure``), each the Python
reference's numbers bit for bit (tests/test_channel_native.py, tests/test_bubbles_native.py,
tests/test_channel_measure_native.py). Without the build they are computed in Python.

:func:`sight` binds the geometry and the central ray's cast to one channel's world: MuJoCo's
own ``mj_ray`` called from C through the model's and data's pointers, without the Python
binding's conversion of its eight arguments (about 10 000 instructions a call, against
1 500 in ``mj_ray`` itself). It needs the MuJoCo the module was compiled against (its
headers give ``mj_ray``'s signature) and libmujoco's file in the mujoco package; else the
channel casts through the binding (the same ray, the same numbers).
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable
from pathlib import Path

import mujoco

from uwoc_mj.resources import optional_extension

#: The extension module built from channel.c.
MODULE = "uwoc_mj.optics._channel"
#: channel.c's argument layout (its ``layout``).
#: 4: the physical chain measured (chain17); 5: with the link's 12 constants (phys17); 6: the
#: aperture rays end on the source's aperture (phys18).
LAYOUT = 6
#: libmujoco's file names in the mujoco package (Linux, macOS, Windows).
_LIBRARIES = ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll")

_loaded: dict[str, object] = {}


def module():
    """The compiled module, or None when it is not built or was built from another
    channel.c (loaded once)."""
    return optional_extension(_loaded, MODULE, {"layout": LAYOUT})


def held(*arrays: tuple) -> tuple:
    """Each ``(array, writable)``'s float64, C-contiguous buffer acquired once (the module's
    ``hold``, ``py_buffer.h``): a capsule that the module's array arguments take in the
    array's place, so that a call acquires no buffer; the arrays themselves when the module
    is not built (or was built without ``hold``). A capsule keeps its array alive; a held
    array is never resized."""
    found = module()
    hold = getattr(found, "hold", None)
    if hold is None:
        return tuple(array for array, _ in arrays)
    return tuple(hold(array, writable) for array, writable in arrays)


def mujoco_address(name: str) -> int | None:
    """The address of MuJoCo's C function ``name`` (``mj_ray``, ``mju_quat2Mat``, ...) in the
    libmujoco the mujoco package loaded, or None when the compiled module is missing, was
    compiled against other MuJoCo headers (its ``mujoco_version``: the functions' signatures
    come from them), or the library or the function is not found (looked up once each)."""
    key = f"address:{name}"
    if key not in _loaded:
        found, address = module(), None
        library = libmujoco()
        if (found is not None and library is not None
                and getattr(found, "mujoco_version", None) == mujoco.mj_version()):
            try:
                address = ctypes.cast(getattr(library, name), ctypes.c_void_p).value
            except AttributeError:
                address = None
        _loaded[key] = address
    return _loaded[key]


def libmujoco() -> ctypes.CDLL | None:
    """The libmujoco the mujoco package loaded, opened by ctypes (the same library, not a
    second copy), or None when its file is not found in the package (looked up once)."""
    if "library" not in _loaded:
        library = None
        folder = Path(mujoco.__file__).parent
        paths = sorted(p for pattern in _LIBRARIES for p in folder.glob(pattern))
        if paths:
            try:
                library = ctypes.CDLL(str(paths[0]))
            except OSError:
                library = None
        _loaded["library"] = library
    return _loaded["library"]


def mj_ray_address() -> int | None:
    """:func:`mujoco_address` of ``mj_ray``."""
    return mujoco_address("mj_ray")


def sight(model: mujoco.MjModel, data: mujoco.MjData, ray, groups, ids, casts: bool
          ) -> tuple[Callable[[], tuple | None], Callable[..., int]] | None:
    """``sight()`` -> (distance, cos theta, cos off-axis, pan, tilt, x, y of the line to the
    LED in the photodiode's frame, clear of geoms): ``Channel.geometry``'s arithmetic on
    ``data`` (the unit line to the LED written into ``ray``, float64 (3,)) and, when
    ``casts``, ``mj_ray`` from the photodiode along it over geom ``groups`` (uint8, 6),
    static geoms included, ``ids.rx_scan_body`` excluded: 1.0 when nothing but the LED's lens
    (``ids.tx_led_lens_geom``) is hit short of the LED, else 0.0 (None without ``casts``);
    None for a zero distance. With it ``rays_clear(starts, directions, lengths)`` -> the
    bit mask (bit i: ray i) of seven rays (float64 (7, 3), (7, 3), (7,)) that the same
    ``mj_ray`` finds clear of geoms but the lens short of their length (the aperture's,
    ``Channel._aperture_clear``). None when the compiled ray is not available
    (:func:`mj_ray_address`)."""
    address = mj_ray_address()
    if address is None:
        return None
    found = module()
    handle = found.sight_bind(
        model, data, model._address, data._address, address, data.site_xpos, data.site_xmat,
        data.xmat, ray, ids.tx_led_site, ids.rx_photodiode_site, ids.rx_boresight_site,
        ids.rx_base_body, groups, ids.rx_scan_body, ids.tx_led_lens_geom, int(casts))
    return (functools.partial(found.sight, handle),
            functools.partial(found.rays_clear, handle))
