"""Fixtures shared by the test directories."""

from __future__ import annotations

import signal

import pytest


@pytest.fixture
def as_a_terminal_starts_it():
    """``preexec_fn`` for a command a test sends Ctrl-C: a shell starts a foreground command
    with SIGINT at its default and unblocked, whatever this test process's state (an ignored
    SIGINT and a blocked signal mask survive ``exec``, so a command started from a pytest
    process that has run batches in-process could inherit them and never see the Ctrl-C)."""
    def reset() -> None:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    return reset
