"""The package's user-facing error: raised for bad input, caught by the CLI as a one-line error."""


class HexleapError(ValueError):
    """Bad input or an impossible request; the message says which value and why."""
