"""Errors meant for people: one line naming the file, the place and what was expected."""


class UserError(Exception):
    """A mistake in the user's input (file, parameter, option).

    The CLI prints ``str(err)`` as one line and exits with ``exit_code``; no traceback.
    Build messages as ``f"{path}: {where}: {what was wrong}; expected {what}"``.
    """

    exit_code = 2

    def __init__(self, message: str, exit_code: int = 2):
        super().__init__(message)
        self.exit_code = exit_code


class EngineFault(UserError):
    """A run stopped by a guard (NaN, negative density, runaway particle)."""

    def __init__(self, message: str):
        super().__init__(message, exit_code=3)
