"""The ``dask.distributed`` side of a dataset (``datasets.execute``): the command's own local
cluster, and how a task on a worker ends when the command is stopped.

Imported only by :func:`gear_vibration_sim.datasets.execute` and, on the workers, by
``datasets.run_task``: importing it imports ``distributed``.

A terminal's Ctrl-C sends SIGINT to the whole foreground process group, the worker processes
of a ``LocalCluster`` included; they would each print a ``KeyboardInterrupt`` traceback while
the command itself stops them. So the workers of the command's own cluster ignore SIGINT
(:class:`QuietStop`) and the command alone stops them: it closes the cluster, and each
running task ends at its next published tick (:func:`ended_when_worker_closes`) instead of the
worker being killed when its close times out (``distributed.nanny``: after 0.8 of its 5 s,
with a warning). What the close logs (each cancelled task, a stopped worker, a worker's
heartbeat to a scheduler already gone: warnings and tracebacks the stop makes on purpose) is
dropped, in the command's process once its cluster closes and in each worker once it closes;
the command says it stopped in one line.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
from collections.abc import Callable, Iterator
from typing import Any

from distributed import Client, LocalCluster, WorkerPlugin, get_worker
from distributed.core import Status

CLOSING = (Status.closing, Status.closing_gracefully, Status.closed)
"""A worker's states once it closes."""

class WorkerClosing(Exception):
    """The dask worker running a task is closing (the command was stopped): the task ends."""


class _Closing(logging.Filter):
    """Drops the records of ``distributed`` once the cluster closes (``closing()`` true): the
    cancelled tasks, the stopped workers, a heartbeat to a scheduler already gone, which the
    command's own stop makes on purpose and says in its one line.
    """

    def __init__(self, closing: Callable[[], bool]) -> None:
        super().__init__()
        self.closing = closing

    def filter(self, record: logging.LogRecord) -> bool:
        return not self.closing()


def _quiet_handlers(quiet: _Closing, add: bool = True) -> None:
    """Add (remove) ``quiet`` to (from) the handlers of the ``distributed`` logger, which its
    children's records reach.
    """
    for handler in logging.getLogger("distributed").handlers:
        (handler.addFilter if add else handler.removeFilter)(quiet)


class QuietStop(WorkerPlugin):
    """On each worker of the command's own cluster: SIGINT ignored and the worker's logs of
    its own close dropped (module docstring).
    """

    def setup(self, worker: Any) -> None:
        """Ignore SIGINT and drop ``distributed``'s records once the worker closes (it runs in
        the worker's event loop, the worker process's main thread, where a signal's handler
        can be set).
        """
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        _quiet_handlers(_Closing(lambda: worker.status in CLOSING))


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
    SIGINT and whose close, in every process, is not logged (:class:`QuietStop`); the cluster
    is closed on exit.
    """
    own = scheduler is None
    stopping = [False]
    quiet = _Closing(lambda: stopping[0])
    with contextlib.ExitStack() as stack:
        if own:
            _quiet_handlers(quiet)
            stack.callback(_quiet_handlers, quiet, False)       # last: the cluster is closed
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                dashboard_address=":0"))
            scheduler = cluster.scheduler_address
        client = stack.enter_context(Client(scheduler))
        if own:
            client.register_plugin(QuietStop(), name="gear-vibration-sim-quiet-stop")
            stack.callback(stopping.__setitem__, 0, True)      # first: the close begins
        yield client
