"""Progress of a long single command, on stderr (never stdout: ``--json`` output stays clean).

:func:`bar` is a tqdm bar that shows at once when stderr is a terminal and, off a terminal (a
log file, a pipe), only once the work has run :data:`SHOW_AFTER_S`; it redraws at most every
:data:`REFRESH_S` on a terminal and :data:`LOG_REFRESH_S` off one, and leaves no line behind
on a terminal. Off a terminal each redraw is a line of its own (:class:`_LogLines`): a log that
holds both streams reads as lines, the command's messages between the bar's.

:func:`simulated` counts simulated seconds: inside it, every
:meth:`~hexleap.sim.simulation.RobotSim.advance` of this process adds its steps' time to the
bar (:func:`add_simulated`), in chunks of :data:`CHUNK_S`, so the simulation loop pays one
comparison per control tick and the bar at most a few redraws a second. A forked child
process (a pool worker) never draws the parent's bar.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from typing import Iterator

SHOW_AFTER_S = 3.0
"""Off a terminal, a bar appears only after this long [s]."""
REFRESH_S = 0.25
"""Fastest redraw on a terminal [s]."""
LOG_REFRESH_S = 10.0
"""Fastest redraw off a terminal [s] (each redraw is text in the log)."""
CHUNK_S = 0.1
"""Simulated time the simulation loop gathers before it hands it to the bar [s]."""


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class _LogLines:
    """A bar's stream off a terminal: tqdm redraws in place with carriage returns and clears
    with blanks, which a log file keeps as one ever longer line and text run into it; here
    each redraw becomes a line and a clearing nothing."""

    def __init__(self, stream) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        line = text.replace("\r", "").rstrip()
        if line:
            self.stream.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def bar_stream():
    """Where a bar draws: stderr, off a terminal through :class:`_LogLines`."""
    return sys.stderr if _is_terminal(sys.stderr) else _LogLines(sys.stderr)


def bar(total: float | None = None, unit: str = "it", desc: str = "",
        bar_format: str | None = None):
    """A tqdm bar on stderr (see the module docstring); ``total`` None: a counter."""
    from tqdm import tqdm

    tty = _is_terminal(sys.stderr)
    return tqdm(total=total, unit=unit, desc=desc, file=bar_stream(), dynamic_ncols=True,
                leave=False if tty else True, delay=0.0 if tty else SHOW_AFTER_S,
                mininterval=REFRESH_S if tty else LOG_REFRESH_S, bar_format=bar_format)


class _SimulatedMeter:
    def __init__(self, tqdm_bar) -> None:
        self.bar = tqdm_bar
        self.pending = 0.0

    def add(self, seconds: float) -> None:
        self.pending += seconds
        if self.pending >= CHUNK_S:
            bar = self.bar  # never past its total (round-off, a run longer than planned)
            self.bar.update(min(self.pending, max(bar.total - bar.n, 0.0)))
            self.pending = 0.0


meter: _SimulatedMeter | None = None
"""The bar simulated time goes to (None: none; :func:`add_simulated` does nothing)."""


def add_simulated(seconds: float) -> None:
    """``seconds`` of simulated time passed in this process (cheap without a bar)."""
    if meter is not None:
        meter.add(seconds)


@contextmanager
def simulated(total_s: float, desc: str) -> Iterator[object]:
    """A bar of ``total_s`` simulated seconds that this process' simulation fills in."""
    global meter
    b = bar(total=float(total_s), unit="s", desc=desc,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated "
                       "[{elapsed}<{remaining}]")
    outer, meter = meter, _SimulatedMeter(b)
    try:
        yield b
    finally:
        meter = outer
        b.close()


def _forget_in_child() -> None:
    global meter
    meter = None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_in_child)
