"""Ctrl-C, SIGTERM and SIGHUP end a run the same way: as an exception the loop catches.

Inside :func:`as_exceptions` the three signals raise :class:`Stopped` (a
KeyboardInterrupt raised there by other code becomes Stopped too); inside :func:`deferred`,
where a run writes what it flew, a signal is remembered and raised once the block is
done, so that a second Ctrl-C cannot tear the files.  Only the main thread may set
signal handlers; elsewhere (a Dask worker's thread) both are no-ops.

:func:`received` counts the signals either has taken in this process, so that code that
runs a task which may end early on a signal (a sweep's point) can tell a task stopped
from a task that failed or finished.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

SIGNALS = {signal.SIGTERM: "SIGTERM"}
if hasattr(signal, "SIGHUP"):
    SIGNALS[signal.SIGHUP] = "SIGHUP"


class Stopped(BaseException):
    """A run ended by a signal; ``reason`` says which.

    A BaseException, as KeyboardInterrupt is: a signal may arrive while a sink or a sweep's
    point runs, and their ``except Exception`` (a failing sink is dropped, a failing point
    recorded) must not take it for a failure of theirs and carry on.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def _reason(signum: int) -> str:
    return "interrupted" if signum == signal.SIGINT else f"terminated by {SIGNALS[signum]}"


_received: list[str] = []  # the reason of every signal taken here, in order


def received() -> int:
    """How many signals :func:`as_exceptions` and :func:`deferred` have taken in this process."""
    return len(_received)


def last_reason() -> str | None:
    """The words of the last signal taken ("interrupted", "terminated by SIGTERM"), if any."""
    return _received[-1] if _received else None


def _take(signum: int) -> str:
    reason = _reason(signum)
    _received.append(reason)
    return reason


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def as_exceptions():
    """SIGINT, SIGTERM and SIGHUP raise Stopped in the block."""
    if not _main_thread():
        yield
        return

    def stop(signum, frame):
        raise Stopped(_take(signum))

    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, *SIGNALS)}
    try:
        yield
    except KeyboardInterrupt:  # raised by code that installed Python's own SIGINT handler
        raise Stopped(_take(signal.SIGINT)) from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def deferred():
    """Signals wait until the block is done; the first one is then raised as Stopped."""
    if not _main_thread():
        yield
        return
    caught: list[str] = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(_take(signum)))
                for s in (signal.SIGINT, *SIGNALS)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        raise Stopped(caught[0])


def interrupt_in(exc: BaseException | None) -> bool:
    """Ctrl-C while a compiled kernel hands its results back to Python reaches the loop as a
    SystemError caused by the KeyboardInterrupt or Stopped (numba wraps it)."""
    while exc is not None:
        if isinstance(exc, (KeyboardInterrupt, Stopped)):
            return True
        exc = exc.__cause__ or exc.__context__
    return False
