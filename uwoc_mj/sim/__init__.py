"""Sim: the MuJoCo world built from a scenario (MjSpec), the closed loop in the control callback,
each robot's end of the link (its channels, servo and pointing), its trace, the hardware and
pointing built from each end's configuration, occluders. Imports the scenario, optics,
tracking, motion and ground; never outputs, paper or the orchestration.

Public names are imported on first use (PEP 562).
"""

from uwoc_mj.resources import lazy_exports

_EXPORTS = {"World": "world", "ClosedLoop": "loop", "End": "end", "Trace": "trace",
            "FrameLog": "loop", "TRACE_COLUMNS": "trace", "COLUMNS": "trace"}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
