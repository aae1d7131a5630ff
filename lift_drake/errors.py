"""The project's error types.

``UserError`` is the base of every error that a user's input causes (a bad
value, file or setting): the command line prints it as one line and exits
with status 2. Anything else is a bug and keeps its traceback.
"""


class UserError(ValueError):
    """An error caused by the user's input; the message is one line that
    names the offending value and the allowed range."""
