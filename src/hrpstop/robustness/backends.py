"""Where Monte Carlo trials run: this process, a local process pool, or a Dask cluster.

Every backend takes the same picklable work items (a module-level function and
its arguments) and yields their results as they finish, in any order. The trials
are independent and fully seeded, so the backend changes the wall time only,
never a result: the caller sorts by trial index.

* :class:`InlineBackend`: in this process, one after the other (``workers=1``).
* :class:`PoolBackend`: a :class:`concurrent.futures.ProcessPoolExecutor` (the default).
* :class:`DaskBackend`: an existing ``dask.distributed`` scheduler
  (``--scheduler tcp://HOST:PORT``); its workers must import the same hrpstop.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

from hrpstop.errors import ConfigError, HrpstopError

__all__ = [
    "Backend",
    "DaskBackend",
    "InlineBackend",
    "PoolBackend",
    "SchedulerError",
    "open_backend",
]

CONNECT_TIMEOUT = 5.0  # [s] to reach a scheduler and see at least one worker
_ADDRESS = re.compile(r"^(tcp|tls)://[^\s/:]+:\d{1,5}$")


class SchedulerError(HrpstopError):
    """The Dask scheduler is unreachable, has no workers, or dask is not installed."""


class Backend:
    """Runs work items; yields their results as they finish (a context manager)."""

    name = "backend"

    def run(self, fn: Callable[..., Any], args: Iterable[tuple]) -> Iterator[Any]:
        """Yield ``fn(*a)`` for each ``a`` in ``args``, in completion order."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """Facts for the summary (kind, workers)."""
        return {"backend": self.name}

    def close(self) -> None:
        """Stop: cancel what has not started, release the workers."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InlineBackend(Backend):
    """In this process, one item after the other."""

    name = "inline"

    def run(self, fn: Callable[..., Any], args: Iterable[tuple]) -> Iterator[Any]:
        """Yield ``fn(*a)`` in order."""
        for a in args:
            yield fn(*a)

    def describe(self) -> dict[str, Any]:
        """Kind and worker count."""
        return {"backend": self.name, "workers": 1}


class PoolBackend(Backend):
    """A local process pool of ``workers`` processes."""

    name = "process-pool"

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ConfigError(f"workers={workers} must be >= 1")
        self.workers = workers
        self._pool = ProcessPoolExecutor(workers)

    def run(self, fn: Callable[..., Any], args: Iterable[tuple]) -> Iterator[Any]:
        """Submit everything; yield results as they complete."""
        futures: list[Future] = [self._pool.submit(fn, *a) for a in args]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:  # the consumer stopped (done, error, interrupt): drop what has not started
            for fut in futures:
                fut.cancel()

    def describe(self) -> dict[str, Any]:
        """Kind and worker count."""
        return {"backend": self.name, "workers": self.workers}

    def close(self) -> None:
        """Cancel pending items and wait for the running ones."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend(Backend):
    """An existing Dask distributed scheduler.

    Args:
        address: ``tcp://HOST:PORT`` (or ``tls://``) of the scheduler.
        timeout: Seconds to connect and to see at least one worker.

    Raises:
        ConfigError: A malformed address.
        SchedulerError: dask is missing, the scheduler is unreachable within
            ``timeout``, or it has no worker.
    """

    name = "dask"

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT) -> None:
        if not _ADDRESS.match(address):
            raise ConfigError(
                f"scheduler address {address!r} is malformed; expected tcp://HOST:PORT"
            )
        try:
            from distributed import Client
        except ImportError:
            raise SchedulerError(
                "--scheduler needs dask.distributed: pip install 'hrpstop[dask]'"
            ) from None
        self.address = address
        try:
            self._client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except (OSError, TimeoutError) as error:
            raise SchedulerError(
                f"cannot reach the Dask scheduler at {address} within {timeout:g} s: {error}"
            ) from None
        try:
            self._client.wait_for_workers(1, timeout=timeout)
        except (OSError, TimeoutError) as error:
            self._client.close()
            raise SchedulerError(
                f"the Dask scheduler at {address} has no worker after {timeout:g} s: {error}"
            ) from None
        self._futures: list[Any] = []

    def run(self, fn: Callable[..., Any], args: Iterable[tuple]) -> Iterator[Any]:
        """Submit everything (``pure=False``: every item runs); yield results as they finish."""
        from distributed import as_completed as dask_completed

        self._futures = [self._client.submit(fn, *a, pure=False) for a in args]
        try:
            for fut in dask_completed(self._futures, loop=self._client.loop):
                yield fut.result()
                fut.release()
        finally:
            self._client.cancel([f for f in self._futures if not f.done()])

    def describe(self) -> dict[str, Any]:
        """Kind, address and the workers' thread count."""
        info = self._client.scheduler_info()
        workers = info.get("workers", {})
        return {
            "backend": self.name,
            "scheduler": self.address,
            "workers": len(workers),
            "threads": sum(int(w.get("nthreads", 1)) for w in workers.values()),
        }

    def close(self) -> None:
        """Cancel what is left and disconnect (the cluster keeps running)."""
        if self._futures:
            self._client.cancel([f for f in self._futures if not f.done()])
        self._client.close()


def open_backend(workers: int = 2, scheduler: str | None = None) -> Backend:
    """The backend for ``--workers``/``--scheduler`` (connects now, before any trial)."""
    if scheduler is not None:
        return DaskBackend(scheduler, CONNECT_TIMEOUT)
    if workers < 1:
        raise ConfigError(f"workers={workers} must be >= 1")
    return InlineBackend() if workers == 1 else PoolBackend(workers)
