"""Worker processes for the work a servo loop must never wait for (no rclpy import).

Planning a move takes from a fraction of a millisecond (a shaper) to more than a
second (the LP of ``fastest``), a stop a few milliseconds, an identification fit
tens of milliseconds.  A thread would not keep that off the servo loop: the
planner's Python code holds the GIL in bursts of up to the interpreter's switch
interval (5 ms), and the loop would wait for it.  So the work runs in separate
processes, and the loop only polls ``Future.done()`` and unpickles the (small) result.
The workers fork from a fork server that has imported ``preload`` once (a clean
process: the node's own threads are never forked), so starting them is cheap; the
functions they run must therefore live in importable modules, not in ``__main__``.

The workers run at normal scheduling priority (niceness +10) even when the node
runs under SCHED_FIFO, so a long plan can never take a CPU from a servo loop, and
they die with the node (PR_SET_PDEATHSIG), also when the node is killed.  They are
started from a thread that has dropped to normal scheduling first: a spawned process
inherits its creator's policy, and its interpreter start (numpy, scipy) must not run
at real-time priority either.
"""
import concurrent.futures
import ctypes
import multiprocessing
import os
import signal
import threading

#: worker processes: one may be busy with a long plan while another plans a stop.
DEFAULT_WORKERS = 2
_PR_SET_PDEATHSIG = 1
_WORKER_NICENESS = 10


def _normal_priority():
    """The calling thread (Linux: a thread's own policy) to SCHED_OTHER."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):
        pass        # not Linux, or already normal


def _init_worker():
    """In each worker: die with the parent, never run at real-time priority."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass        # not Linux: the pool's own shutdown still ends the workers
    _normal_priority()
    os.nice(_WORKER_NICENESS)
    # Ctrl-C in a terminal reaches the whole process group: the parent decides.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _ready():
    return os.getpid()


class WorkerPool:
    """A small pool of spawned worker processes; ``submit`` returns a concurrent Future.

    ``warm_up`` starts every worker and imports ``modules`` there, so the first real
    job does not pay for the interpreter start (about a second with numpy and scipy).
    """

    def __init__(self, workers=DEFAULT_WORKERS, preload=()):
        if not isinstance(workers, int) or not 1 <= workers <= 8:
            raise ValueError(f'workers must be an integer in 1..8, got {workers!r}')
        self.workers = workers
        context = multiprocessing.get_context('forkserver')
        context.set_forkserver_preload(list(preload))
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_init_worker)

    def submit(self, function, *args, **kwargs) -> concurrent.futures.Future:
        """Run ``function(*args, **kwargs)`` in a worker (picklable function and arguments)."""
        return self._pool.submit(function, *args, **kwargs)

    def warm_up(self):
        """Start all workers now; returns the futures of their first (empty) job.

        Call it before the first submit: the fork server, the workers and the pool's
        manager thread are created by a helper thread at normal scheduling priority.
        """
        futures = []

        def start():
            _normal_priority()
            futures.extend(self._pool.submit(_ready) for _ in range(self.workers))
        thread = threading.Thread(target=start, name='worker-pool-start')
        thread.start()
        thread.join()
        return futures

    def close(self):
        """Cancel what has not started and stop the workers (a running job is abandoned)."""
        self._pool.shutdown(wait=False, cancel_futures=True)


class InlineRunner:
    """The same interface, but every job runs at once in the caller (tests, offline use)."""

    workers = 1

    @staticmethod
    def submit(function, *args, **kwargs) -> concurrent.futures.Future:
        future = concurrent.futures.Future()
        try:
            future.set_result(function(*args, **kwargs))
        except Exception as error:      # the caller sees it through future.exception()
            future.set_exception(error)
        return future

    def warm_up(self):
        return []

    def close(self):
        pass
