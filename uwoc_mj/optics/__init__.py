"""Optics: light from the LED to the detector (channel ray cast and geometry, water, turbulence,
bubbles, photodetector and link budget). Imports only ground modules, numpy, scipy, mujoco.

Public names are imported on first use (PEP 562), so ``import uwoc_mj.optics.water`` stays
light and the scenario schema can read the catalogues here without loading the channel.
"""

from uwoc_mj.resources import lazy_exports

_EXPORTS = {"Channel": "channel", "Measurement": "channel", "Link": "link", "Beam": "beams",
            "ReceiverOptics": "receivers",
            "PRESETS": "water", "lognormal_fading": "turbulence"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
