"""Where batch runs execute: a local process pool, or a Dask distributed cluster."""

from cable_sim.batch.worker import execute_run


class PoolBackend:
    """Local processes (``ProcessPoolExecutor``, spawned: no state inherited by fork)."""

    def __init__(self, workers):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        self.workers = workers
        self._pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, task, key):
        """Start ``execute_run(task)``; returns a future."""
        return self._pool.submit(execute_run, task)

    def as_completed(self, futures):
        """The futures as they finish."""
        from concurrent.futures import as_completed
        return as_completed(futures)

    def close(self, cancel=False):
        """Shut the pool down (``cancel``: drop runs not started)."""
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)


class DaskBackend:
    """A Dask distributed cluster: ``tcp://host:port``, or ``local`` for a LocalCluster.

    The cluster's workers must import cable_sim and see the scene's files (URDF, CSV
    trajectories) under the same absolute paths; bag trajectories are read here and sent.
    """

    def __init__(self, address, workers):
        from dask.distributed import Client, LocalCluster
        self._cluster = None
        if address == "local":
            self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                         processes=True, dashboard_address=None)
            self.client = Client(self._cluster)
        else:
            self.client = Client(address)
        self.workers = len(self.client.scheduler_info().get("workers", {})) or workers

    def submit(self, task, key):
        """Submit ``execute_run(task)`` under a key unique to the run; returns a future."""
        return self.client.submit(execute_run, task, key=f"cable-sim-run-{key}", pure=False)

    def as_completed(self, futures):
        """The futures as they finish."""
        from dask.distributed import as_completed
        return as_completed(futures)

    def close(self, cancel=False):
        """Close the client (and the LocalCluster it started)."""
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
