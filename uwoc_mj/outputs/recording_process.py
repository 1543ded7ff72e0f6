"""A run's Rerun recording, written by a helper process that imports Rerun during the run.

``import rerun`` costs a large share of a default run's time (docs/performance.md has it);
imported on a thread it slows the simulation (the control ticks wait for the GIL), but a
process imports it on the other core while this one simulates. :class:`RecordingProcess` starts
the helper (``python -m uwoc_mj.outputs.recording_process``) when a run begins (the CLI starts
it before it loads the simulator); the helper imports ``recording.py`` (Rerun, MuJoCo; not
scipy or the simulator) at once and waits. Two messages follow on its stdin, each a length and
a pickle: the compiled model and the scenario's few recorded keys as soon as the world is built
(:meth:`RecordingProcess.send_model`), then the run's frames and trace
(:meth:`RecordingProcess.write`). The helper calls the same
:func:`~uwoc_mj.outputs.recording.write_recording` as the library, prints the stats as JSON and
exits at once. The recording is the one an in-process write makes (``tests/test_recording.py``
compares them chunk by chunk).

Interruption: the helper ignores Ctrl-C (the terminal sends it to both processes) and treats
SIGTERM as an interruption, so its write removes the ``.partial`` file; the parent, on Ctrl-C
or an error, terminates it and removes the partial too. A helper whose parent dies reads end
of input and exits.
"""

from __future__ import annotations

import json
import os
import pickle
import re
import signal
import struct
import subprocess
import sys
import threading
import types
from pathlib import Path

#: How long the parent waits for a terminated helper before killing it (s).
_TERMINATE_WAIT_S = 5.0


class RecordingProcess:
    """The helper process, started now. :meth:`send_model` as soon as the world is built (the
    helper unpickles it during the run), then :meth:`write` once; or :meth:`close` to stop
    it."""

    def __init__(self) -> None:
        self._proc = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self._model_sent = False

    def send_model(self, model, scenario) -> None:
        """The model and the scenario (as :func:`scenario_view`: unpickling the schema would
        import what the helper need not, scipy and the trackers)."""
        self._send(_frame((model, scenario_view(scenario))))
        self._model_sent = True

    def _send(self, data: bytes) -> None:
        try:
            self._proc.stdin.write(data)
            self._proc.stdin.flush()
        except BrokenPipeError:  # the helper died: write() reports its error
            pass

    def write(self, path: Path, model, scenario, *args) -> dict:
        """Write ``path`` (.rrd) as ``write_recording(path, model, scenario, *args)`` does;
        return its stats. Raises :class:`~uwoc_mj.errors.OutputFailed` naming the file and
        why if the helper failed (the disk full, or its last error line)."""
        if not self._model_sent:
            self.send_model(model, scenario)
        job = _frame((str(path), args))
        try:
            out, err = self._proc.communicate(job)
        except BaseException:  # Ctrl-C, SIGTERM: stop the helper, leave no partial file
            self.close()
            Path(f"{path}.partial").unlink(missing_ok=True)
            raise
        if self._proc.returncode != 0:
            from uwoc_mj.errors import OutputFailed, why_write_failed

            # Why, before the partial file goes (its space freed would hide a full disk).
            why = why_write_failed(_helper_error(out, err, self._proc.returncode),
                                   Path(path).parent)
            Path(f"{path}.partial").unlink(missing_ok=True)
            failure = OutputFailed(f"cannot write {path}: {why}")
            failure.reason = why
            raise failure
        return json.loads(out.decode().strip().splitlines()[-1])

    def close(self) -> None:
        """Stop the helper if it is still running (safe to call twice). A Ctrl-C meanwhile
        is raised once the helper is gone, so that no helper outlives its run."""
        proc = self._proc
        if proc.poll() is not None:
            return
        interrupted = None
        proc.terminate()
        while True:
            try:
                proc.wait(_TERMINATE_WAIT_S)
                break
            except subprocess.TimeoutExpired:
                proc.kill()
            except KeyboardInterrupt as error:
                interrupted = error
        for stream in (proc.stdin, proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        if interrupted is not None:
            raise interrupted


def _helper_error(out: bytes, err: bytes, status: int) -> BaseException:
    """The helper's failure: the OSError it reported on stdout, or its last error line."""
    try:
        reported = json.loads(out.decode().strip().splitlines()[-1])["oserror"]
        return OSError(reported["errno"], reported["strerror"])
    except (IndexError, KeyError, TypeError, ValueError):
        pass
    lines = _ANSI.sub("", err.decode(errors="replace")).strip().splitlines()
    return RuntimeError(f"the recording's helper process failed (exit status {status}): "
                        f"{lines[-1].strip() if lines else 'no message'}")


_ANSI = re.compile(r"\x1b\[[0-9;]*m")  # Rerun's log lines are coloured


def scenario_view(s) -> types.SimpleNamespace:
    """The scenario keys a recording reads (``recording.write_recording``), as plain values:
    its name and seed, the receiver's axes, position and half field of view, both positions,
    the half-angle of the cone its beam kind draws, the control period."""
    from uwoc_mj.optics.beams import make_beam
    from uwoc_mj.sim.hardware import build_link

    ns = types.SimpleNamespace
    tx = s.transmitter
    cone = make_beam(tx.beam, tx.optical_power_w).drawn_half_angle_rad
    return ns(name=s.name, seed=s.seed,
              receiver=ns(axes=tuple(s.receiver.axes), position_m=tuple(s.receiver.position_m),
                          half_fov_rad=float(build_link(s).optics.half_fov_rad)),
              transmitter=ns(position_m=tuple(tx.position_m), cone_half_angle_rad=cone),
              controller=ns(period_s=s.controller.period_s))


def _frame(value) -> bytes:
    """One message to the helper: its length (8 bytes, little-endian), then the pickle."""
    data = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    return struct.pack("<Q", len(data)) + data


def _read_message(stream) -> bytes | None:
    """The next message's pickle, or None at the end of input (the parent closed it, or
    died)."""
    header = stream.read(8)
    if len(header) < 8:
        return None
    (size,) = struct.unpack("<Q", header)
    data = stream.read(size)
    return data if len(data) == size else None


def _serve() -> int:
    """The helper: import Rerun now, then write the one recording it is sent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; SIGTERM interrupts

    def interrupted(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupted)
    stdin = sys.stdin.buffer
    # The model arrives while Rerun is still being imported: read it meanwhile, so that the
    # parent's write into the pipe never waits for the import.
    first: list[bytes | None] = []
    reader = threading.Thread(target=lambda: first.append(_read_message(stdin)), daemon=True)
    reader.start()
    from uwoc_mj.outputs.recording import write_recording  # Rerun and MuJoCo, while it runs

    reader.join()
    head = first[0] if first else None  # empty if the read itself failed
    job = _read_message(stdin) if head is not None else None
    if job is None:  # the run ended without a recording (an error, Ctrl-C, or no parent)
        return 0
    model, scenario = pickle.loads(head)  # from the parent, through its own pipe
    path, args = pickle.loads(job)
    try:
        stats = write_recording(Path(path), model, scenario, *args)
    except OSError as error:  # the disk full, say: the parent names the errno
        sys.stdout.write(json.dumps({"oserror": {"errno": error.errno,
                                                 "strerror": error.strerror}}) + "\n")
        sys.stdout.flush()
        return 1
    sys.stdout.write(json.dumps(stats) + "\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    status = _serve()
    # The recording is complete and renamed (write_recording flushed and disconnected its
    # stream): skip the interpreter's teardown, which with Rerun loaded is slow.
    sys.stderr.flush()
    os._exit(status)
