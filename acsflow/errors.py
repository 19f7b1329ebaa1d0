"""The command line's user-facing error: :class:`CLIError` is printed as one line on stderr
and ends the command with exit code :data:`EXIT_USAGE` (acsflow/cli.py ``main``).

Its own module so that every command module (fdi_commands/, results_cli.py,
linearize_cli.py) raises it without importing the command line that imports them.
"""

EXIT_USAGE = 2
"""The exit code of bad input (a one-line error, never a traceback)."""


class CLIError(Exception):
    """A user-facing error: printed as one line, exit code 2."""
