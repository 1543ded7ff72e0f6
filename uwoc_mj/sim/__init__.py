"""Sim: the MuJoCo world built from a scenario (MjSpec), the closed loop in the control callback,
drift and occluders. Imports optics, tracking and ground; never outputs, paper or the CLI.

Public names are imported on first use (PEP 562).
"""

from uwoc_mj.resources import lazy_exports

_EXPORTS = {"World": "world", "ClosedLoop": "loop", "Trace": "loop", "FrameLog": "loop",
            "TRACE_COLUMNS": "loop", "simulate": "loop"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
