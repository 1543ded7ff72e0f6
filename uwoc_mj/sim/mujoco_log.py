"""MuJoCo's warnings during a run, kept in Python instead of MUJOCO_LOG.TXT.

MuJoCo's default handler prints each warning and appends it to MUJOCO_LOG.TXT in the working
directory, wherever the user runs from. While a run steps, :func:`capturing` installs a
handler of its own (``mujoco.set_mju_user_warning``; with one installed MuJoCo writes no log
file and prints nothing): the warnings that mean a blow-up ("The simulation is unstable.
Time = ...") are kept for the run's error message, which then gives MuJoCo's own words and
time; any other warning is printed on stderr as MuJoCo would have. The handler is
process-wide, like the control callback: installed for the run, the previous one restored
after (a handler the caller had installed still gets every message).

:func:`untimed` takes MuJoCo's profiling timer off while a run steps: the mujoco package
installs a clock as ``mjcb_time`` when it loads (``mujoco.get_mjcb_time()`` still says None),
and MuJoCo reads it some 38 times a physics step for ``MjData.timer`` (``clock_gettime``,
about 2 000 instructions a step through the binding's trampoline; on this project's machine
about a tenth of a bare step's time, docs/performance.md). Nothing in a run reads
``MjData.timer``, and the timer moves no number of the physics. Process-wide like the
warning handler: the previous callback is put back after the block.
"""

from __future__ import annotations

import contextlib
import ctypes
import re
import sys

import mujoco

from uwoc_mj.optics.channel_native import libmujoco

_UNSTABLE = "The simulation is unstable."
_TIME = re.compile(r"\s*Time = ([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\.?\s*$")


class WarningLog:
    """The blow-up warnings MuJoCo gave during a run (the handler calls it)."""

    def __init__(self, previous=None) -> None:
        self.unstable: list[str] = []
        self._previous = previous

    def __call__(self, message: str) -> None:
        if _UNSTABLE in message:
            self.unstable.append(message)
        elif self._previous is None:
            sys.stderr.write(f"MuJoCo warning: {message}\n")
        if self._previous is not None:
            self._previous(message)

    def last(self) -> tuple[str, float | None] | None:
        """The last blow-up warning, as (MuJoCo's sentence, MuJoCo's time in s or None)."""
        if not self.unstable:
            return None
        text = self.unstable[-1]
        found = _TIME.search(text)
        what = text[: found.start()] if found else text
        what = what.replace(_UNSTABLE, "").strip().rstrip(".")
        return what, float(found.group(1)) if found else None


@contextlib.contextmanager
def capturing():
    """Install a :class:`WarningLog` as MuJoCo's warning handler for the block; yield it."""
    previous = mujoco.get_mju_user_warning()
    log = WarningLog(previous)
    mujoco.set_mju_user_warning(log)
    try:
        yield log
    finally:
        mujoco.set_mju_user_warning(previous)


_TIMER: list = []


def timer_callback() -> ctypes.c_void_p | None:
    """libmujoco's ``mjcb_time`` global as a ``ctypes.c_void_p`` living at its address (its
    ``value`` the callback's address, None for none), or None when the library the mujoco
    package loaded is not found (looked up once)."""
    if not _TIMER:
        library = libmujoco()
        try:
            _TIMER.append(None if library is None else
                          ctypes.c_void_p.in_dll(library, "mjcb_time"))
        except ValueError:
            _TIMER.append(None)
    return _TIMER[0]


def untimed():
    """MuJoCo's profiling timer (``mjcb_time``) off for the block, the previous one put back
    after it (module docstring); nothing changes where libmujoco is not found."""
    return timed_by(None)


@contextlib.contextmanager
def timed_by(address: int | None):
    """``mjcb_time`` set to ``address`` (a callback's address; None: off) for the block,
    the previous one put back after it; nothing changes where libmujoco is not found."""
    timer = timer_callback()
    if timer is None:
        yield
        return
    previous = timer.value
    timer.value = address
    try:
        yield
    finally:
        timer.value = previous
