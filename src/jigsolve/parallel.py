"""Worker processes that leave Ctrl-C to the parent and stop when it is pressed; a dask.distributed client."""

from __future__ import annotations

import contextlib
import signal
from concurrent.futures import ProcessPoolExecutor
from typing import Iterator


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
