"""``python -m uwoc_mj`` and the ``uwoc-mj`` script (pyproject.toml): the command.

Ctrl-C and SIGTERM are taken from this module's first statement on, before the command's
modules load (argparse, cli.py and what it imports: most of the start-up): one then ends the
command at once, with status 130 and the line it prints later ("uwoc-mj: interrupted"), since
nothing has been done yet. :func:`uwoc_mj.cli.console_main` hands Ctrl-C back to Python
(a KeyboardInterrupt) as it begins and :func:`uwoc_mj.cli.main` takes SIGTERM, so from then on
a signal keeps what was done. A signal ignored by the parent stays ignored. Before this module
runs, while Python starts and imports the package itself, a signal ends Python as it ends any
program.
"""

import os
import signal

_LINES = {signal.SIGINT: b"uwoc-mj: interrupted\n",
          signal.SIGTERM: b"uwoc-mj: terminated (SIGTERM)\n"}


def _stopped_while_loading(signum, frame) -> None:
    try:
        os.write(2, _LINES[signum])
    finally:
        os._exit(130)


def console_main() -> None:
    """The command (:func:`uwoc_mj.cli.console_main`), its signals taken while it loads."""
    # Only where Python's own handling is in place: SIGINT's KeyboardInterrupt, SIGTERM's
    # default; not a disposition the parent chose (SIG_IGN under nohup, say).
    for signum, python_own in ((signal.SIGINT, signal.default_int_handler),
                               (signal.SIGTERM, signal.SIG_DFL)):
        if signal.getsignal(signum) is python_own:
            signal.signal(signum, _stopped_while_loading)
    from uwoc_mj.cli import console_main as command

    command(loading_handler=_stopped_while_loading)


if __name__ == "__main__":
    console_main()
