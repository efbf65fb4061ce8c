"""Where a web tuner's work runs: a server session's own loop (:class:`_ServerLoop`) and
the worker processes every session's maps are computed in (:func:`map_workers`).  The
notebook's loop is in :mod:`.notebook`."""

from __future__ import annotations

import atexit
import os

from workbench.presentation import tuner_core as core

__all__ = ["map_workers"]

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
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        n = max(1, min(2, os.cpu_count() or 1))
        # forkserver: the server has threads (a fork of a threaded process can deadlock)
        _MAPS = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("forkserver"),
                                    initializer=core.ignore_interrupts)
        for _ in range(n):
            _MAPS.submit(core.warm)
        atexit.register(_stop_map_workers)  # before the interpreter tears its modules down
    return _MAPS


def _stop_map_workers() -> None:
    global _MAPS
    if _MAPS is not None:
        _MAPS.shutdown(wait=True, cancel_futures=True)
        _MAPS = None
