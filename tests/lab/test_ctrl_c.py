"""A Ctrl-C during a batch stops it once, even when Python would drop it: a signal handler
that runs inside a garbage-collection callback (Dask installs one) raises there, and Python
prints that KeyboardInterrupt and carries on; the batch must still stop."""

from __future__ import annotations

import gc
import signal
import sys
import time

import pytest

from hexleap.cluster import _ctrl_c_stops_once


def _collect_until_interrupted(seconds: float = 2.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        gc.collect()
        time.sleep(0.01)


def test_a_ctrl_c_that_lands_in_a_gc_callback_still_stops_the_batch(capfd):
    def press_inside_the_callback(phase, info):
        if phase == "start":
            gc.callbacks.remove(press_inside_the_callback)
            signal.raise_signal(signal.SIGINT)  # the handler runs here, inside the callback

    with _ctrl_c_stops_once():
        gc.callbacks.append(press_inside_the_callback)
        try:
            with pytest.raises(KeyboardInterrupt):
                _collect_until_interrupted()
        finally:
            if press_inside_the_callback in gc.callbacks:
                gc.callbacks.remove(press_inside_the_callback)
    assert "Exception ignored" not in capfd.readouterr().err


def test_a_second_ctrl_c_while_stopping_is_ignored():
    with _ctrl_c_stops_once():
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.1)
        signal.raise_signal(signal.SIGINT)  # the clean-up goes on
        time.sleep(0.1)


def test_other_unraisable_errors_still_reach_the_previous_hook(monkeypatch):
    seen = []

    def hook(unraisable):
        seen.append(unraisable.exc_value)

    monkeypatch.setattr(sys, "unraisablehook", hook)

    class Noisy:
        def __del__(self):
            raise ValueError("from a finaliser")

    with _ctrl_c_stops_once():
        Noisy()
        gc.collect()
    assert [str(e) for e in seen] == ["from a finaliser"]
    assert sys.unraisablehook is hook  # put back on leaving
