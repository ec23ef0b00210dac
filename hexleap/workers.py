"""Pool worker processes leave Ctrl-C to the command that started them.

A terminal sends Ctrl-C (SIGINT) to the whole process group: without this, every pool worker
prints its own KeyboardInterrupt traceback while the command stops. Pass
:func:`ignore_ctrl_c` as the pool's ``initializer`` (or call it from one): the command
alone is interrupted, and closing its pool ends the workers.
"""

from __future__ import annotations

import signal


def ignore_ctrl_c() -> None:
    """In a pool worker: ignore SIGINT (the parent handles it and ends the pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
