"""Queries answered on the server's event loop: those already seen to finish in a moment on the same data.

A command post asks the same few questions over and over. On a query thread, a question that Oxigraph
answers in a third of a millisecond costs the server more in handing Python's GIL between the thread
and the event loop than in the query (``bench/server_load.py`` measures both ways). So the server
remembers, for each request (the query text, its dataset parameters, the base IRI and the Accept
header), how much CPU time its last run took on a query thread, how many rows it answered, and the
knowledge base's ``generation`` (its count of writes) at the time. The same request again, on the same
generation, that took under ``inline_ms`` and answered at most half the row limit, is answered on the
event loop, with its rows written by Oxigraph's own serialiser. A write to the knowledge base sends
each request back to a thread once, to be measured again on the new data; an answer on the event loop
that takes longer than ``inline_ms`` sends that request back too.

A query on the event loop cannot be stopped by the time limit; none runs there that has not finished,
on the same data, well within it. ``sss serve --inline-query-ms 0`` turns this off. It is always off for
a remote store, whose every query waits on the network.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Hashable

# The longest request text (a query, a URL's query string) the server keeps in a cache: a long one is
# rarely sent twice.
REMEMBERED_CHARS = 16 * 1024


class QuickQueries:
    """What the server has measured of the queries it was sent: which of them may run on its event loop.

    Parameters
    ----------
    inline_ms : float, optional
        Most CPU time, in milliseconds, a query may have taken on a thread to run on the event loop;
        0 runs every query on a thread.
    size : int, optional
        Most requests remembered; the least recently measured is forgotten first.

    Examples
    --------
    >>> quick = QuickQueries(inline_ms=2)
    >>> key = ("SELECT * WHERE { ?s ?p ?o } LIMIT 10", "application/sparql-results+json")
    >>> quick.allows(key, generation=7, max_rows=1000)     # never measured
    False
    >>> quick.measured(key, generation=7, cpu_s=0.0004, rows=10)
    >>> quick.allows(key, generation=7, max_rows=1000)
    True
    >>> quick.allows(key, generation=8, max_rows=1000)     # the knowledge base changed since
    False
    >>> quick.measured(key, generation=8, cpu_s=0.0300, rows=10)
    >>> quick.allows(key, generation=8, max_rows=1000)     # too slow for the event loop
    False
    """

    def __init__(self, inline_ms: float = 2.0, size: int = 1024):
        if inline_ms < 0:
            raise ValueError(f"inline_ms is {inline_ms}; give 0 (off) or more")
        self.inline_s = inline_ms / 1000
        self.size = size
        self._seen: OrderedDict[Hashable, tuple[int, float, int]] = OrderedDict()   # (generation, cpu_s, rows)
        self._lock = threading.Lock()

    def allows(self, key: Hashable, generation: int, max_rows: int) -> bool:
        """Whether the request ``key`` may run on the event loop on the knowledge base's ``generation``."""
        seen = self._seen.get(key)
        return (seen is not None and seen[0] == generation and seen[1] <= self.inline_s
                and 2 * seen[2] <= max_rows)

    def measured(self, key: Hashable, generation: int, cpu_s: float, rows: int) -> None:
        """Record a run of ``key`` on a query thread, started on ``generation``."""
        if self.inline_s == 0:
            return
        with self._lock:
            self._seen[key] = (generation, cpu_s, rows)
            self._seen.move_to_end(key)
            while len(self._seen) > self.size:
                self._seen.popitem(last=False)

    def forget(self, key: Hashable) -> None:
        """Send ``key`` back to the query threads (its answer on the event loop took too long)."""
        with self._lock:
            self._seen.pop(key, None)
