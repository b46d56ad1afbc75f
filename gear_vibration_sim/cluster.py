"""The ``dask.distributed`` side of a dataset (``datasets.execute``): the command's own local
cluster, and how a task on a worker ends when the command is stopped.

Imported only by :func:`gear_vibration_sim.datasets.execute` and, on the workers, by
``datasets.run_task``: importing it imports ``distributed``.

A terminal's Ctrl-C sends SIGINT to the whole foreground process group, the worker processes
of a ``LocalCluster`` included; they would each print a ``KeyboardInterrupt`` traceback while
the command itself stops them. So the workers of the command's own cluster ignore SIGINT
(:class:`IgnoreInterrupt`) and the command alone stops them: it closes the cluster, and each
running task ends at its next published tick (:func:`ended_when_worker_closes`) instead of the
worker being killed when its close times out (``distributed.nanny``: after 0.8 of its 5 s,
with a warning).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
from collections.abc import Callable, Iterator

from distributed import Client, LocalCluster, WorkerPlugin, get_worker
from distributed.core import Status

CLOSING = (Status.closing, Status.closing_gracefully, Status.closed)
"""A worker's states once it closes."""

SHUTDOWN_LOGGERS = ("distributed.worker.state_machine", "distributed.nanny")
"""The loggers that report, at WARNING, each task cancelled and each worker stopped while the
cluster closes: what the command's own stop does on purpose, said in its one line."""


class WorkerClosing(Exception):
    """The dask worker running a task is closing (the command was stopped): the task ends."""


class IgnoreInterrupt(WorkerPlugin):
    """On each worker of the command's own cluster: SIGINT ignored (module docstring)."""

    def setup(self, worker: object) -> None:
        """Ignore SIGINT and the shutdown loggers' warnings (it runs in the worker's event
        loop, the worker process's main thread, where a signal's handler can be set).
        """
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        _set_levels(dict.fromkeys(SHUTDOWN_LOGGERS, logging.ERROR))


def ended_when_worker_closes() -> Callable[[float, float], None] | None:
    """A ``ros.offline.record_run`` progress callback that raises :class:`WorkerClosing` once
    the dask worker running this task closes (None outside a worker).
    """
    try:
        worker = get_worker()
    except ValueError:      # not running on a dask worker
        return None

    def check(_sim_s: float, _duration_s: float) -> None:
        if worker.status in CLOSING:
            raise WorkerClosing(f"the worker {worker.address} is closing")
    return check


@contextlib.contextmanager
def connect(scheduler: str | None, workers: int | None) -> Iterator[Client]:
    """A client of the scheduler at ``scheduler``, or of a ``LocalCluster`` of ``workers``
    single-thread processes (default: one per core) made for the call, whose workers ignore
    SIGINT (:class:`IgnoreInterrupt`) and whose stop is not logged as a warning; the cluster
    is closed on exit.
    """
    own = scheduler is None
    levels = {name: logging.getLogger(name).level for name in SHUTDOWN_LOGGERS}
    with contextlib.ExitStack() as stack:
        stack.callback(_set_levels, levels)             # last: once the cluster is closed
        if own:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                dashboard_address=":0"))
            scheduler = cluster.scheduler_address
        client = stack.enter_context(Client(scheduler))
        if own:
            client.register_plugin(IgnoreInterrupt(), name="gear-vibration-sim-ignore-sigint")
            # first: the cluster's close, here, is the command's stop
            stack.callback(_set_levels, dict.fromkeys(SHUTDOWN_LOGGERS, logging.ERROR))
        yield client


def _set_levels(levels: dict[str, int]) -> None:
    """Set the level of each logger named in ``levels``."""
    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)
