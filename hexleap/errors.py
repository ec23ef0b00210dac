"""The package's user-facing error: raised for bad input, caught by the CLI as a one-line error."""


class HexleapError(ValueError):
    """Bad input or an impossible request; the message says which value and why."""


class Interrupted(KeyboardInterrupt):
    """A Ctrl-C a command has stopped cleanly after; the message says what is kept and how to
    go on (the CLI prints it as one line, exit status 130)."""
