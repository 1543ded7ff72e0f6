"""Errors a user can cause. The CLI turns these into exit status 2 without a traceback."""


class UserInputError(ValueError):
    """Bad input from a user: a scenario file, a CLI flag or a run directory.

    The message names the file, the key and what was expected.
    """


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (``uwoc-mj`` installs the handler): a run keeps its rows
    with ``"complete": false``, partial files are removed, the exit status is 130."""


class PhysicsUnstable(RuntimeError):
    """The simulation blew up: MuJoCo reset its state, time went backwards, or the state or
    the estimate stopped being finite. The trace keeps the rows before it (exit status 1)."""

    def __init__(self, time_s: float, what: str, loop: bool = False) -> None:
        self.time_s = time_s
        if loop:
            super().__init__(
                f"the closed loop became unstable at t = {time_s:.3f} s ({what}); the rows "
                "before it are kept. Try smaller controller gains ([controller.KIND]) or a "
                "better-matched estimator ([estimator])")
        else:
            super().__init__(
                f"the physics became unstable at t = {time_s:.3f} s ({what}); the rows before "
                "it are kept. Try a smaller physics.timestep_s, or smaller gains (drift "
                "stiffness/damping, controller gains)")
