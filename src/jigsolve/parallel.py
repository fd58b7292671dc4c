"""Worker processes that leave Ctrl-C to the parent and stop when it is pressed; a dask.distributed client."""

from __future__ import annotations

import contextlib
import multiprocessing
import queue as queue_module
import signal
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterator


def ignore_interrupts() -> None:
    """Initializer of worker processes: Ctrl-C is the parent's to handle (one line, exit 130), not each worker's."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def process_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """A process pool whose queued work is cancelled, not finished, when the parent is interrupted or fails."""
    pool = ProcessPoolExecutor(max_workers=workers, initializer=ignore_interrupts)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


class Forked:
    """Jobs each run in a forked child process, started at once and collected later with their progress.

    A child inherits the parent's memory, so its arguments are not pickled (the pair costs of a whole puzzle);
    only its progress and its result come back.  Use as a context manager: children still running when the
    block ends (an error, Ctrl-C) are stopped.  Where processes cannot be forked, the jobs run in
    :meth:`results`, one after another.

    Parameters
    ----------
    jobs : list of (callable, tuple)
        Each job as ``fn(*args, progress=report)``; ``report(done, total)`` is its progress.
    """

    def __init__(self, jobs: list[tuple[Callable, tuple]]):
        self.jobs = jobs
        self.forked = "fork" in multiprocessing.get_all_start_methods()
        self.processes: list = []
        if self.forked:
            ctx = multiprocessing.get_context("fork")
            self.queue = ctx.Queue()
            self.processes = [ctx.Process(target=_forked_job, args=(self.queue, k, fn, args), daemon=True)
                              for k, (fn, args) in enumerate(jobs)]
            for p in self.processes:
                p.start()

    def __enter__(self) -> Forked:
        return self

    def __exit__(self, *exc) -> None:
        for p in self.processes:
            if p.is_alive():
                p.terminate()
            p.join()

    def results(self, progress: Callable[[int, int], Any] | None = None) -> list:
        """Every job's result, in order, once all are done; ``progress(done, total)`` summed over the jobs.

        Raises
        ------
        RuntimeError
            A job failed (its error named) or its process ended without a result.
        """
        if not self.forked:
            return [fn(*args, progress=progress) for fn, args in self.jobs]
        out: dict = {}
        state = {k: (0, 0) for k in range(len(self.jobs))}
        while len(out) < len(self.jobs):
            try:
                kind, k, *rest = self.queue.get(timeout=0.5)
            except queue_module.Empty:
                for j, p in enumerate(self.processes):
                    if j not in out and not p.is_alive() and self.queue.empty():
                        raise RuntimeError(f"a worker process ended without its result (exit code "
                                           f"{p.exitcode})") from None
                continue
            if kind == "error":
                raise RuntimeError(f"a worker process failed: {rest[0]}")
            if kind == "result":
                out[k] = rest[0]
            elif progress is not None:
                state[k] = tuple(rest)
                progress(sum(d for d, _ in state.values()), sum(n for _, n in state.values()))
        return [out[k] for k in range(len(self.jobs))]


def _forked_job(queue, k: int, fn: Callable, args: tuple) -> None:
    """A :class:`Forked` child: Ctrl-C left to the parent, progress sent at each whole percent, then the result."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    last = [-1]

    def report(done: int, total: int) -> None:
        step = 100 * done // max(total, 1)
        if step != last[0]:
            last[0] = step
            queue.put(("progress", k, done, total))

    try:
        queue.put(("result", k, fn(*args, progress=report)))
    except BaseException as e:   # the parent raises it: a child's traceback would go nowhere
        queue.put(("error", k, f"{type(e).__name__}: {e}"))


def _connect(address: str, timeout_s: float = 10.0):
    """A client of the dask.distributed scheduler at ``address``; ValueError naming it when none answers."""
    from distributed import Client

    try:
        return Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise ValueError(f"no dask scheduler answered at {address!r} within {timeout_s:g} s "
                         f"({type(e).__name__})") from None


@contextlib.contextmanager
def dask_client(address, what: str):
    """A dask.distributed client: ``address`` itself when it is one, else one connected to it and closed after.

    Parameters
    ----------
    address : str or distributed.Client
        "tcp://host:8786", or a client the caller keeps.
    what : str
        What needs it, for the message when the dask extra is missing.

    Raises
    ------
    jigsolve.extras.MissingExtra
        dask.distributed is not installed.
    ValueError
        No scheduler answered at ``address`` within 10 s.
    """
    from .extras import require

    Client = require("distributed", "dask", what).Client
    client = address if isinstance(address, Client) else _connect(address)
    try:
        yield client
    finally:
        if client is not address:
            client.close()
