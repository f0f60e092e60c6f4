"""`CliError`: a user mistake on the command line, printed by `rdbot` as one line (exit status 2)."""


class CliError(Exception):
    """A user mistake: printed as one line, exit status 2, never a traceback."""
