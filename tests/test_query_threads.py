"""The server's query threads: a few threads, a stuck query given up and replaced, errors handed back."""

import asyncio
import threading

import pytest

from sss_kb.api.query_threads import QueryThreads


def test_a_stuck_query_is_given_up_and_the_pool_keeps_its_size():
    release = threading.Event()
    pool = QueryThreads(threads=1, max_stopped=2)

    async def scenario():
        with pytest.raises(TimeoutError):
            await pool.run(release.wait, timeout=0.1)
        # the only thread is still in the stuck query; its replacement answers at once
        return await asyncio.gather(*[pool.run(lambda i=i: i * i, timeout=2) for i in range(5)])

    try:
        assert asyncio.run(scenario()) == [0, 1, 4, 9, 16]
        assert sum(t.name == pool.name for t in threading.enumerate()) == 2
    finally:
        release.set()
        pool.close()


def test_past_the_stopped_limit_queries_wait_and_still_time_out():
    release = threading.Event()
    pool = QueryThreads(threads=1, max_stopped=1)

    async def scenario():
        for _ in range(2):   # the first is replaced; the second, past the limit, keeps its thread
            with pytest.raises(TimeoutError):
                await pool.run(release.wait, timeout=0.1)
        with pytest.raises(TimeoutError):   # no free thread: it waits, and its time still runs out
            await pool.run(lambda: "never run", timeout=0.2)
        release.set()
        return await pool.run(lambda: "after", timeout=5)

    try:
        assert asyncio.run(scenario()) == "after"
    finally:
        release.set()
        pool.close()


def test_an_error_reaches_the_request_and_the_thread_goes_on():
    pool = QueryThreads(threads=1)

    def broken():
        raise ValueError("bad SPARQL at line 1")

    async def scenario():
        with pytest.raises(ValueError, match="line 1"):
            await pool.run(broken, timeout=2)
        return await pool.run(lambda: "next", timeout=2)

    try:
        assert asyncio.run(scenario()) == "next"
    finally:
        pool.close()


def test_a_pool_needs_a_thread():
    with pytest.raises(ValueError, match="at least one"):
        QueryThreads(threads=0)
