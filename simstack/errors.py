"""The errors a user can fix, shared by the library and the command line.

Why here: library modules (planner, guidance, glider simulator, service)
raise errors a pilot must read, and none of them should import the command
line to do so. ``simstack.cli`` prints a :class:`UserError` as one line and
exits 2.
"""

from __future__ import annotations

__all__ = ["UserError", "UserNote"]


class UserError(Exception):
    """Bad input a user can fix: printed as one line, exit code 2."""


class UserNote(UserWarning):
    """Something a user should know that does not stop the command (e.g. land values a file does not
    declare): ``simstack.cli`` prints it as one ``warning:`` line on stderr."""
