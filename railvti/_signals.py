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

    sigs = (signal.SIGINT, signal.SIGTERM)
    old = {s: signal.signal(s, note) for s in sigs}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in dict.fromkeys(pending):
            signal.raise_signal(s)
