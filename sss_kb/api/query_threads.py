"""The threads the server runs SPARQL queries on: a few, not one per request.

Oxigraph lets go of Python's GIL while it evaluates, so as many threads as cores keep the cores busy;
more add no speed, only the cost of handing the GIL between them as each thread turns rows into Python
objects (anyio's default pool, which FastAPI uses, has forty). A query past the server's time limit is
answered 503 at once, but its thread cannot be interrupted while Oxigraph looks for a row; that thread
is given up and a new one takes its place, so the pool keeps its size. Given-up threads end with their
query; at most ``max_stopped`` of them run at a time, and past that a query waits for a thread (still
within its own time limit).
"""

from __future__ import annotations

import asyncio
import queue
import threading
from collections.abc import Callable
from typing import Any


class QueryThreads:
    """A small pool of threads for queries, whose timed-out work is abandoned rather than waited for.

    Parameters
    ----------
    threads : int, optional
        Threads that run queries; about the number of cores.
    max_stopped : int, optional
        Most threads still busy with a query that was answered 503.

    Examples
    --------
    >>> import asyncio, time
    >>> pool = QueryThreads(threads=1)
    >>> asyncio.run(pool.run(lambda: 6 * 7, timeout=5))
    42
    >>> asyncio.run(pool.run(lambda: time.sleep(0.5), timeout=0.05))
    Traceback (most recent call last):
    ...
    TimeoutError
    >>> asyncio.run(pool.run(lambda: "the pool kept its size", timeout=5))
    'the pool kept its size'
    >>> pool.close()
    """

    def __init__(self, threads: int = 2, max_stopped: int = 8):
        if threads < 1:
            raise ValueError("a query pool needs at least one thread")
        self.threads = threads
        self.max_stopped = max_stopped
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._stopped = 0    # threads given up, still busy with their query
        self._closed = False
        self.name = f"sss-query-{id(self):x}"   # its threads' name
        for _ in range(threads):
            self._start_thread()

    def _start_thread(self) -> None:
        threading.Thread(target=self._work, name=self.name, daemon=True).start()

    def _work(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            fn, future, loop, state = job
            with self._lock:
                if state["abandoned"]:   # its time ran out while it waited
                    continue
                state["thread"] = threading.current_thread()
            try:
                result, error = fn(), None
            except BaseException as exc:  # handed to the request, which raises it
                result, error = None, exc
            with self._lock:
                state["done"] = True
                abandoned = state["abandoned"]
                if abandoned:
                    self._stopped -= 1
            if not abandoned:   # else the request has been answered 503, and its loop may be gone
                try:
                    loop.call_soon_threadsafe(_settle, future, result, error)
                except RuntimeError:   # the loop closed as the query ended
                    pass
            if state["replaced"]:   # a new thread took this one's place while it was given up
                return

    async def run(self, fn: Callable[[], Any], timeout: float) -> Any:
        """``fn()`` on a query thread; TimeoutError after ``timeout`` seconds, the thread replaced if it is
        still busy with it."""
        if self._closed:
            raise RuntimeError("the query pool is closed")
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        state = {"abandoned": False, "done": False, "thread": None, "replaced": False}
        self._jobs.put((fn, future, loop, state))
        try:
            return await asyncio.wait_for(asyncio.shield(future), timeout)
        except (TimeoutError, asyncio.CancelledError):
            with self._lock:
                state["abandoned"] = True
                running = state["thread"] is not None and not state["done"]
                if running:
                    self._stopped += 1
                    state["replaced"] = self._stopped <= self.max_stopped
            if state["replaced"]:
                self._start_thread()
            raise

    def close(self) -> None:
        """Let the threads end once the queries they hold are done."""
        self._closed = True
        for _ in range(self.threads + self._stopped):
            self._jobs.put(None)


def _settle(future: asyncio.Future, result: Any, error: BaseException | None) -> None:
    if future.done():
        return
    if error is not None:
        future.set_exception(error)
    else:
        future.set_result(result)
