"""Where a web tuner's work runs: a server session's own loop (:class:`_ServerLoop`) and
the worker processes every session's maps are computed in (:func:`map_workers`).  The
notebook's loop is in :mod:`.notebook`."""

from __future__ import annotations

import atexit
import os

from workbench.presentation import tuner_core as core

__all__ = ["map_workers", "stop_on_sigterm"]

class _ServerLoop:
    """A server session's scheduling: its document's callbacks (thread-safe)."""

    def __init__(self, doc):
        self.doc = doc

    def soon(self, fn) -> None:
        try:
            self.doc.add_next_tick_callback(fn)
        except Exception:  # noqa: BLE001 - the session has gone (a closed tab): nobody to show it to
            pass

    def every(self, ms: int, fn):
        return self.doc.add_periodic_callback(fn, ms)

    def cancel(self, handle) -> None:
        self.doc.remove_periodic_callback(handle)


_MAPS = None  # the worker processes every session's maps are computed in (made at first use)


def map_workers():
    """The worker processes the sessions' maps are computed in: one per core, two at
    most (a map is one core's work), shared by every session of this process, started
    at once (each imports the package once, about a second, before the first move).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    global _MAPS
    if _MAPS is None:
        n = max(1, min(2, os.cpu_count() or 1))
        _MAPS = core.worker_pool(n)
        for _ in range(n):
            _MAPS.submit(core.warm)
        atexit.register(_stop_map_workers)  # before the interpreter tears its modules down
    return _MAPS


def _stop_map_workers() -> None:
    global _MAPS
    if _MAPS is not None:
        _MAPS.shutdown(wait=True, cancel_futures=True)
        _MAPS = None


def stop_on_sigterm():
    """A SIGTERM (``kill``, a service manager's stop) ends the server as ctrl+c does: by
    an exception out of the loop, so that the map workers are stopped on the way out
    (the default action would leave them running, holding the terminal's output).

    Returns
    -------
    callable
        What puts the old handler back (nothing to do off the main thread, where no
        handler can be set).
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def stop(_signum, _frame):
        raise SystemExit(128 + signal.SIGTERM)

    old = signal.signal(signal.SIGTERM, stop)
    return lambda: signal.signal(signal.SIGTERM, old)
