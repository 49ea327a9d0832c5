"""SIGINT and SIGTERM as Ctrl-C for a live run: both raise KeyboardInterrupt in
the main thread, so the arm's stop path runs (``ArmDriver.move`` sends
``stopL``/``stopJ`` on its way out) whichever way the run is ended.

Why it is needed: a process started in the background by a non-interactive
shell (``nohup mogbench run --live ... &``, a CI job, a service) inherits
SIGINT *ignored*, and Python then leaves it ignored, so an interrupt does
nothing; and SIGTERM (``kill PID``) ends Python without running any
``finally``, leaving the controller to finish the current move on its own.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt(f"{signal.Signals(signum).name} received")


class StopSignals:
    """Install on a live session's start, ``restore()`` on its close. Only the
    main thread can install signal handlers; elsewhere this does nothing (the
    harness runs a live cell in the main thread)."""

    def __init__(self) -> None:
        self._previous: dict[int, object] = {}
        if threading.current_thread() is not threading.main_thread():
            return
        for s in STOP_SIGNALS:
            self._previous[s] = signal.signal(s, _raise_interrupt)

    @property
    def installed(self) -> bool:
        return bool(self._previous)

    def restore(self) -> None:
        """The handlers from before (safe to call twice)."""
        for s, handler in self._previous.items():
            signal.signal(s, handler)  # type: ignore[arg-type]
        self._previous = {}
