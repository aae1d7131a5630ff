"""The project's error types.

``UserError`` is the base of every error that a user's input causes (a bad
value, file or setting): the command line prints it as one line and exits
with status 2. ``RunError`` is a run that failed as a run (exit status 3).
Anything else is a bug and keeps its traceback.
"""


class UserError(ValueError):
    """An error caused by the user's input; the message is one line that
    names the offending value and the allowed range."""


def check_choice(field: str, value, choices) -> None:
    """Raises a one-line UserError unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise UserError(f"{field} = {value!r} is invalid: must be one of "
                        f"{', '.join(choices)}")


class RunError(Exception):
    """A run that could not finish as a normal run: it diverged, left the
    lift's reachable range, opened its loop closures beyond the tolerance,
    hit its wall-clock budget, or the solver failed. The message is one line
    naming the time, the quantity and the likely cause; ``partial`` holds
    the time histories recorded up to there (or None). The command line
    prints it and exits with status 3."""

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial


class OutOfTime(RunError):
    """A run stopped by its wall-clock budget (``--max-wall``): not a
    failure of the run's physics, and not a verdict on it (a tuner reports
    its check as not done, never as failing the specification)."""


class Tipped(RunError):
    """A run on wheels that tipped over: the machine's centre of gravity
    passed over a tipping line (``lift_drake.chassis``). Its status is
    ``tipped``; the command line exits with 3, as for any failed run."""

    status = "tipped"


STOP_SIGNALS = ("SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2",
                "SIGALRM", "SIGVTALRM", "SIGPROF", "SIGXCPU", "SIGXFSZ")
"""The signals whose default action ends a process and that a command
catches to stop cleanly (``Stopped``; SIGINT is Python's
KeyboardInterrupt, handled the same way; SIGKILL cannot be caught)."""


class Stopped(BaseException):
    """The process was told to stop by a signal (SIGTERM, SIGHUP, SIGQUIT;
    SIGINT stays Python's KeyboardInterrupt). A BaseException, like
    KeyboardInterrupt, so that no ``except Exception`` (nor a handler of
    Drake's failures, which come as RuntimeError or SystemExit) takes it
    for a failure: it unwinds every command, which removes its temporary
    files and workers, and the command line exits with 128 + ``signum``."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum
