"""The Dask engine: the only module of fincli that imports dask.

A `LocalCluster` of `workers` process workers with one thread each, listening on 127.0.0.1
only and without the dashboard, or, with `scheduler`, the client of an existing cluster
(`dask scheduler` and `dask worker` processes, dask-jobqueue on a batch system). Work goes in
with `submit(..., pure=False, retries=...)` and comes back with `as_completed`; the engine never
sees what a task computes. A task whose worker dies is given to another worker by the
scheduler (and counts against `retries` only if it raises).
"""

from __future__ import annotations

import logging
import os

RETRIES = 2


class EngineError(RuntimeError):
    """The cluster cannot be started or reached."""


class Engine:
    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        self.workers = workers or os.cpu_count() or 1
        self.scheduler = scheduler
        self.cluster = self.client = None

    def __enter__(self):
        from dask.distributed import Client, LocalCluster

        try:
            if self.scheduler:
                self.client = Client(self.scheduler, timeout="10s")
            else:
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                            host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as e:
            self.__exit__(None, None, None)
            where = self.scheduler or "a local cluster"
            raise EngineError(f"cannot reach {where}: {e}") from None
        return self

    @property
    def n_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    @property
    def address(self) -> str:
        return self.client.scheduler.address

    def submit(self, fn, task):
        return self.client.submit(fn, task, pure=False, retries=RETRIES)

    def as_completed(self, futures=()):
        from dask.distributed import as_completed

        return as_completed(futures)

    def __exit__(self, exc_type, exc, tb):
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:  # noqa: BLE001 -- closing a cluster that is going away
                    pass
        self.client = self.cluster = None
        return False
