"""Worker processes that leave Ctrl-C to the parent and stop when it is pressed."""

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
