"""Deferring SIGINT and SIGTERM past what must not be cut in half (standard library only)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["signals_deferred"]


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then deliver those that came.

    The handlers are swapped for ones that only take note: masking the signals
    (``pthread_sigmask``) does not suffice, because the kernel hands a signal to any
    thread that does not mask it (a BLAS or pool thread), and Python then runs its
    handler in the main thread all the same. Outside the main thread, where no Python
    signal handler runs, this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def note(signum, frame):
        pending.append(signum)

    old_int = signal.signal(signal.SIGINT, note)
    try:
        old_term = signal.signal(signal.SIGTERM, note)
        try:
            yield
        finally:
            signal.signal(signal.SIGTERM, _restorable(old_term))
    finally:
        signal.signal(signal.SIGINT, _restorable(old_int))
    # a stop (SIGTERM) outranks an interrupt: deliver the one that says most
    for s in (signal.SIGTERM, signal.SIGINT):
        if s in pending:
            signal.raise_signal(s)
            break


def _restorable(handler):
    """A handler ``signal.signal`` returned, as one it accepts back (None: set from C)."""
    return signal.SIG_DFL if handler is None else handler
