"""Where a sweep's runs go: a dask.distributed cluster, either one at a scheduler's address or a
LocalCluster of single-threaded worker processes (one per core) started and stopped here."""

import importlib.util
import logging
import os
import warnings
from contextlib import contextmanager

CONNECT_TIMEOUT = "20s"


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Client of the cluster at `scheduler`, or of a LocalCluster of `workers` processes of one
    thread each (None: os.cpu_count()), closed (and the LocalCluster stopped) on leaving.
    Yields (client, a line that says where the runs go and where the dashboard is)."""
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as err:
            raise OSError(f"--scheduler {scheduler}: cannot connect ({err})") from None
        try:
            count = len(client.scheduler_info()["workers"])
            yield client, f"on the cluster at {scheduler} ({count} workers){_dashboard(client)}"
        finally:
            client.close()
        return
    workers = workers or os.cpu_count() or 1
    with warnings.catch_warnings():  # "Port 8787 is already in use": another dashboard's; it takes another port
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client, f"on a LocalCluster of {workers} worker processes{_dashboard(client)}"
        finally:
            client.close()
    finally:
        cluster.close()


def _dashboard(client) -> str:
    """Where the Dask dashboard is (it needs bokeh)."""
    if importlib.util.find_spec("bokeh") is None:
        return "; dashboard: pip install bokeh to have one"
    return f"; dashboard: {client.dashboard_link}"
