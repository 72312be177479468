# Copyright 2026 swingfree_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Many bags at once: one task per bag, in worker processes here or on a Dask cluster.

Dask (``dask.distributed``, an optional dependency) is the engine.  With ``scheduler`` the
tasks go to the cluster at that address (``dask scheduler`` on one machine, ``dask worker
ADDRESS`` on each machine that sees the bags at the same paths and has this package
installed); with ``jobs`` > 1 and no address, a local cluster of that many single-threaded
worker processes is started for the run and stopped after it; without Dask installed the
standard library's process pool runs them.  Results come back in the order of the items,
whichever finished first, and a task reports its own failure as its result
(:func:`swingfree_ros.bags.compare.compare_outcome`), so one bad bag stops nothing else.
"""
import logging
from concurrent.futures import ProcessPoolExecutor
from functools import partial

from swingfree_ros.foundation.params import Int

JOBS = Int('jobs', 1, '', 'Worker processes that share the bags.', low=1, high=256)
CONNECT_TIMEOUT_S = 10.0


def run_each(function, items, jobs=1, scheduler=None, **kwargs):
    """[function(item, **kwargs) for item in items], shared by ``jobs`` local worker
    processes or by the Dask cluster at ``scheduler``."""
    items = list(items)
    JOBS.check(jobs)
    if scheduler is not None:
        return _on_dask(function, items, kwargs, address=str(scheduler))
    if jobs == 1 or len(items) <= 1:
        return [function(item, **kwargs) for item in items]
    try:
        import distributed  # noqa: F401  (the engine when it is installed)
    except ImportError:
        with ProcessPoolExecutor(min(jobs, len(items))) as pool:
            return list(pool.map(partial(function, **kwargs), items))
    return _on_dask(function, items, kwargs, workers=min(jobs, len(items)))


def local_cluster(workers):
    """A Dask cluster of ``workers`` single-threaded processes on this machine (loopback);
    the caller closes it.

    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_`` set, which turns off
    glibc's adaptive thresholds: the fits' temporary arrays are then mapped and unmapped
    on every call, and a bag takes twice as long (measured: 3.96 s -> 8.78 s for ten
    minutes of recording).  These workers start without it.
    """
    import dask
    from distributed import LocalCluster
    with dask.config.set({'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': None}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=None, silence_logs=logging.ERROR)


def _on_dask(function, items, kwargs, address=None, workers=None):
    try:
        from distributed import Client
    except ImportError:
        raise ValueError('--scheduler needs Dask: pip install "dask[distributed]"') from None
    cluster = local_cluster(workers) if address is None else None
    try:
        try:
            client = Client(cluster if cluster is not None else address,
                            timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as error:
            raise ValueError(f'cannot reach the Dask scheduler at {address}: {error}') \
                from None
        with client:
            return run_on(client, function, items, **kwargs)
    finally:
        if cluster is not None:
            cluster.close()


def run_on(client, function, items, **kwargs):
    """The results of ``function`` on every item as tasks of a Dask ``client``, in order."""
    futures = client.map(function, items, pure=False, **kwargs)
    return client.gather(futures)
