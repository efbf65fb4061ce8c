"""Where the cases of a sweep run: one interface, three engines (issue 12).

An executor takes a function and a list of work items (chunks of cases) and yields
``(index, result)`` pairs as the items finish, in any order (``map_unordered``); the
local two also take single tasks (``submit``, a ``concurrent.futures.Future``), which is
how the report runs its long analyses.  The function and the items are plain picklable
objects, so the same call runs

- here, one item after the other (:class:`SerialExecutor`),
- on local processes, all cores by default (:class:`ProcessExecutor`), or
- on a Dask distributed cluster (:class:`DaskExecutor`, given a scheduler address).

Results do not depend on the engine: every case is a pure function of its inputs.
"""

from __future__ import annotations

import os
import sys

__all__ = ["SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor", "parse_scheduler_address"]


class _Closing:
    """``with executor:`` closes it at the end (cancelling what has not started when
    the block ends by an error or an interruption)."""

    def __enter__(self):
        return self

    def __exit__(self, typ, *exc) -> bool:
        self.close(cancel=typ is not None)
        return False


class SerialExecutor(_Closing):
    """Every item here, in order (for tests, debugging, tiny sweeps and machines with
    one core)."""

    name = "serial"
    workers = 1

    def map_unordered(self, fn, items):
        for i, item in enumerate(items):
            yield i, fn(item)

    def submit(self, fn, *args):
        """Run ``fn(*args)`` now; its result (or its exception) in a finished Future."""
        from concurrent.futures import Future

        fut = Future()
        try:
            fut.set_result(fn(*args))
        except Exception as e:  # noqa: BLE001 - handed to whoever waits, as a pool would
            fut.set_exception(e)
        return fut

    def close(self, cancel: bool = True) -> None:
        pass


def _die_with_parent(parent: int | None = None) -> None:  # pragma: no cover - runs in the workers
    """Linux: a worker is killed when the sweep's process dies (even by SIGKILL), so a
    killed sweep leaves no orphan computing cases nobody will store.  The signal is
    asked for once the worker runs; a parent (pid ``parent``) killed between the fork
    and that moment would be missed, so the worker then checks that its parent is still
    the one that started it, and ends at once if not (it has been re-parented)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
        if parent is not None and os.getppid() != parent:
            os._exit(1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")


class ProcessExecutor(_Closing):
    """Local worker processes (``concurrent.futures``).

    Parameters
    ----------
    workers : int, optional
        How many (default: the CPUs this process may use).
    """

    name = "processes"

    def __init__(self, workers: int | None = None):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        self.workers = int(workers or n)
        self._ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context("spawn")
        self._pool_class = ProcessPoolExecutor
        self._pool = None  # made at the first map, with no more workers than work items

    def _started(self, n_items: int):
        if self._pool is None:
            self._pool = self._pool_class(max_workers=max(1, min(self.workers, n_items)), mp_context=self._ctx,
                                          initializer=_die_with_parent, initargs=(os.getpid(),))
        return self._pool

    def map_unordered(self, fn, items):
        from concurrent.futures import as_completed

        items = list(items)
        pool = self._started(len(items))
        futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
        try:
            for f in as_completed(futures):
                yield futures[f], f.result()
        finally:
            for f in futures:
                f.cancel()

    def submit(self, fn, *args):
        """Start ``fn(*args)`` on a worker; a Future of its result."""
        return self._started(self.workers).submit(fn, *args)

    def close(self, cancel: bool = True) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)


def parse_scheduler_address(address: str) -> tuple[str, str, int]:
    """``(protocol, host, port)`` of a Dask scheduler address ``tcp://HOST:PORT`` (or
    ``tls://``; an IPv6 host in brackets), or :class:`InputError` naming what is wrong.

    Parameters
    ----------
    address : str
        The ``--scheduler`` value.

    Returns
    -------
    tuple of (str, str, int)
        Protocol, host name or address, and TCP port (1-65535).
    """
    from workbench.errors import InputError

    def bad(why):
        return InputError(f"{why}; expected tcp://HOST:PORT (or tls://HOST:PORT), e.g. tcp://127.0.0.1:8786",
                          source="--scheduler", value=address)

    proto, sep, rest = address.partition("://")
    if not sep:
        raise bad("no protocol")
    if proto not in ("tcp", "tls"):
        raise bad(f"protocol {proto!r} is not supported")
    if rest.startswith("["):
        host, close, tail = rest[1:].partition("]")
        if not close or not host:
            raise bad("an IPv6 host must be written in brackets, [::1]")
        if not tail.startswith(":"):
            raise bad("no port")
        port_text = tail[1:]
    else:
        host, colon, port_text = rest.rpartition(":")
        if not colon:
            raise bad("no port")
        if not host or any(c in host for c in "/[]@ "):
            raise bad("no valid host")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise bad("the port must be a whole number from 1 to 65535")
    return proto, host, int(port_text)


class DaskExecutor(_Closing):
    """A Dask distributed cluster at ``address`` (``tcp://host:port``).

    Its workers need this same workbench installed.  The address is checked before
    anything connects, the TCP port is probed with a timeout, and anything that then
    fails in Dask's handshake (a port that is not a Dask scheduler) is one
    :class:`InputError`, not Dask's traceback.

    Parameters
    ----------
    address : str
        The scheduler's address.
    timeout : float, optional
        Seconds to wait for the connection (default ``connect_timeout``).
    """

    name = "dask"
    connect_timeout = 10.0  # s to wait for the scheduler

    def __init__(self, address: str, *, timeout: float | None = None):
        import socket

        from workbench.errors import InputError

        _, host, port = parse_scheduler_address(address)
        try:
            from distributed import Client
        except ImportError:
            raise InputError("needs Dask's distributed scheduler: pip install 'dask[distributed]'",
                             source="--scheduler", value=address) from None
        timeout = timeout or self.connect_timeout
        try:
            socket.create_connection((host, port), timeout=min(timeout, 5.0)).close()
        except OSError as exc:
            raise InputError(f"cannot reach the Dask scheduler ({getattr(exc, 'strerror', None) or exc})",
                             source="--scheduler", value=address) from None
        import logging

        quiet = [logging.getLogger(n) for n in ("distributed", "distributed.comm", "distributed.client")]
        levels = [lg.level for lg in quiet]
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        try:
            self._client = Client(address, timeout=timeout, set_as_default=False)
            info = self._client.scheduler_info()
        except Exception as exc:  # noqa: BLE001 - any failure of the handshake is the address's
            first = str(exc).splitlines()[0][:120] if str(exc) else "no valid answer"
            raise InputError(f"is not a Dask scheduler, or did not answer in {timeout:g} s "
                             f"({type(exc).__name__}: {first})", source="--scheduler", value=address) from None
        finally:
            for lg, lv in zip(quiet, levels, strict=True):
                lg.setLevel(lv)
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def map_unordered(self, fn, items):
        from distributed import as_completed

        items = list(items)
        futures = self._client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            # results travel with the completion notices (no round trip per result)
            for f, result in as_completed(futures, loop=self._client.loop, with_results=True):
                yield index[f.key], result
        finally:
            left = [f for f in futures if not f.done()]
            if left:
                self._client.cancel(left)

    def close(self, cancel: bool = True) -> None:
        self._client.close()


def make_executor(*, workers: int | None = None, scheduler: str | None = None):
    """The executor for the CLI's options.

    Parameters
    ----------
    workers : int, optional
        Local processes (1: serial, in this process).
    scheduler : str, optional
        A Dask scheduler address instead.

    Returns
    -------
    SerialExecutor, ProcessExecutor or DaskExecutor
        Dask with a scheduler address, serial for ``workers == 1``, else local processes.
    """
    if scheduler:
        return DaskExecutor(scheduler)
    if workers == 1:
        return SerialExecutor()
    return ProcessExecutor(workers)
