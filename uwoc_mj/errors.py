"""Errors a user can cause. The CLI turns these into exit status 2 without a traceback."""


class UserInputError(ValueError):
    """Bad input from a user: a scenario file, a CLI flag or a run directory.

    The message names the file, the key and what was expected.
    """


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (``uwoc-mj`` installs the handler): a run keeps its rows
    with ``"complete": false``, partial files are removed, the exit status is 130."""
