"""Files written under a temporary name beside their final one, renamed when complete.

Ground for every writer of a run folder (``rundir.py``, ``recording.py``); standard library
only, so that the recording's helper process (``recording_process.py``) imports nothing more.
"""

from __future__ import annotations

import os
from pathlib import Path


def create_partial(path: Path) -> Path:
    """Claim ``path``'s ``.partial`` name as a new, empty regular file and return it.

    Anything already there (a stale file, or a symlink planted to redirect the write) is
    removed, not followed; the file is then created exclusively (O_EXCL never follows a
    symlink), so a write never lands anywhere but beside ``path``.
    """
    tmp = path.with_name(path.name + ".partial")
    tmp.unlink(missing_ok=True)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
    return tmp
