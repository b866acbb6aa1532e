"""
Where a sweep's jobs run: here, in local processes, or on a Dask cluster.

A sweep (``ddt montecarlo``, ``ddt tune``, ``ddt benchmark``) is a list of independent
jobs, each a batch for the batch core or one scenario's runs. :meth:`Pool.run` maps a job
function over them and returns the results in order, wherever they ran:

- ``Pool()``: one after the other in this process;
- ``Pool(jobs=N)``: N local worker processes (``concurrent.futures``);
- ``Pool(workers=N)``: a local ``dask.distributed`` cluster of N single-threaded worker
  processes, started for the sweep and closed after it;
- ``Pool(scheduler='tcp://host:8786')``: the workers of a running Dask scheduler, on this
  machine or others (``dask scheduler`` on one, ``dask worker tcp://host:8786`` on each).

Every run is computed from its own scenario and seed alone, so the same sweep gives the
same numbers to the bit wherever its jobs ran and however they were split. Dask is an
optional dependency (``pip install .[dask]``); without it only the first two exist.
"""

from concurrent.futures import as_completed as futures_completed, ProcessPoolExecutor
from typing import Any, Callable, List, Optional, Sequence


class PoolError(RuntimeError):
    """A pool that cannot start: Dask missing, a scheduler that does not answer."""


DASK_MISSING = ('--workers and --scheduler need dask.distributed, which is not installed: '
                'pip install "dask[distributed]" (or the package extra [dask])')
CONNECT_TIMEOUT = 10.0    # [s] for a scheduler to answer
# no dashboard, and the scheduler's HTTP routes on a free port, not on 8787 (where a second
# cluster on the machine would warn)
NO_DASHBOARD = {'dashboard_address': None,
                'scheduler_kwargs': {'dashboard': False, 'dashboard_address': ':0'}}


class Pool:
    """Map job functions over jobs here, in local processes or on Dask (see the module doc)."""

    def __init__(self, *, jobs: int = 1, workers: Optional[int] = None,
                 scheduler: Optional[str] = None):
        """
        Choose where the jobs run; at most one of ``jobs`` > 1, ``workers``, ``scheduler``.

        :raises ValueError: when more than one is given
        """
        chosen = [jobs > 1, workers is not None, scheduler is not None]
        if sum(chosen) > 1:
            msg = 'give one of --jobs, --workers and --scheduler'
            raise ValueError(msg)
        if workers is not None and workers < 1:
            msg = f'--workers must be at least 1, got {workers}'
            raise ValueError(msg)
        self.jobs, self.workers, self.scheduler = jobs, workers, scheduler
        self._client = self._cluster = self._executor = None

    @property
    def width(self) -> int:
        """Return how many jobs run at once (1 here; the workers' count on Dask)."""
        if self._client is not None:
            return max(1, sum(self._client.nthreads().values()))
        return self.workers or self.jobs

    @property
    def elsewhere(self) -> bool:
        """Return whether the jobs leave this process (local processes or Dask)."""
        return self.jobs > 1 or self.workers is not None or self.scheduler is not None

    @property
    def where(self) -> str:
        """Return where the jobs run, for a report."""
        if self.scheduler is not None:
            return f'dask scheduler {self.scheduler}'
        if self.workers is not None:
            return f'local dask cluster of {self.workers} workers'
        return f'{self.jobs} local processes' if self.jobs > 1 else 'this process'

    def __enter__(self) -> 'Pool':
        """Start the processes or connect to the cluster."""
        if self.workers is not None or self.scheduler is not None:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                raise PoolError(DASK_MISSING) from None
            try:
                if self.workers is not None:
                    self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                                 processes=True, **NO_DASHBOARD)
                    self._client = Client(self._cluster)
                else:
                    self._client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
                    # a scheduler without workers would hold the jobs for ever
                    self._client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
            except (OSError, RuntimeError) as error:    # unreachable; workers that die
                self.close()
                msg = f'cannot start {self.where}: {error}'
                raise PoolError(msg) from None
        elif self.jobs > 1:
            self._executor = ProcessPoolExecutor(max_workers=self.jobs)
        return self

    def __exit__(self, *exc) -> None:
        """Stop what :meth:`__enter__` started."""
        self.close()

    def close(self) -> None:
        """Stop the processes, or disconnect (and stop a local cluster)."""
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        if self._executor is not None:
            self._executor.shutdown()
        self._client = self._cluster = self._executor = None

    def run(self, function: Callable[[Any], Any], jobs: Sequence[Any],
            progress: Optional[Callable[[float], None]] = None) -> List[Any]:
        """
        Return ``[function(job) for job in jobs]``, computed where the pool runs.

        ``function`` must be a module-level function, and jobs and results picklable.

        :param progress: called with the share of the jobs done as each one finishes
        """
        jobs = list(jobs)
        report = progress or (lambda done: None)
        if self._client is not None:
            from distributed import as_completed
            futures = self._client.map(function, jobs, pure=False)
            for done, _ in enumerate(as_completed(futures), start=1):
                report(done / len(jobs))
            return self._client.gather(futures)
        if self._executor is not None:
            futures = [self._executor.submit(function, job) for job in jobs]
            for done, _ in enumerate(futures_completed(futures), start=1):
                report(done / len(jobs))
            return [future.result() for future in futures]
        out = []
        for done, job in enumerate(jobs, start=1):
            out.append(function(job))
            report(done / len(jobs))
        return out


def chunks(items: Sequence[Any], parts: int) -> List[Sequence[Any]]:
    """Split ``items`` into ``parts`` consecutive pieces of nearly equal size (none empty)."""
    parts = max(1, min(parts, len(items)))
    size, extra = divmod(len(items), parts)
    out, start = [], 0
    for k in range(parts):
        end = start + size + (1 if k < extra else 0)
        out.append(items[start:end])
        start = end
    return out
