"""Answers kept for the same request on the same data: a command post's repeated questions answered at once.

Tablets at a command post poll the same few questions every few seconds, and between two scans the
answers do not change. The server keeps the bytes of each successful answer under its request (the
query text, its dataset parameters, the base IRI and the Accept header) and the knowledge base's
``generation`` (its count of writes, :meth:`sss_kb.store.KnowledgeBase.writing`) at the time the query
started. The same request on the same generation gets those bytes again without running the query;
any write makes every kept answer old. A request that comes while the same one is running on the
same generation waits for that run's answer rather than running the query again: after each write,
the clients' requests in flight would otherwise all run it at once. On a knowledge base on disk the
server is the only process that can write (the store's lock), so the generation is exact. A remote
store may be written by other processes, so nothing is kept for it.

A query whose answer may differ between two runs on the same data is never kept: one calling NOW,
RAND, UUID, STRUUID or BNODE. Kept answers are bounded in bytes, the least recently used going first.
``sss serve --answer-cache-mb 0`` turns both off: every request then runs its query.
"""

from __future__ import annotations

import asyncio
import re
import threading
from collections import OrderedDict
from collections.abc import Hashable

# SPARQL 1.1's functions whose value is not fixed by the data (section 17.4: NOW, RAND, UUID, STRUUID,
# BNODE); a match inside a string or an IRI only keeps a query from being kept, which is safe
_VOLATILE = re.compile(r"\b(?:NOW|RAND|UUID|STRUUID|BNODE)\s*\(", re.IGNORECASE)


def repeatable(query: str) -> bool:
    """Whether ``query`` answers the same on the same data: no NOW, RAND, UUID, STRUUID or BNODE call.

    Examples
    --------
    >>> repeatable("SELECT ?b WHERE { ?b a <https://w3id.org/sss/ontology#Building> } LIMIT 10")
    True
    >>> repeatable("SELECT (now() AS ?t) WHERE {}")
    False
    >>> repeatable("SELECT ?b WHERE { ?b ?p ?o } ORDER BY RAND ()")
    False
    """
    return _VOLATILE.search(query) is None


class KeptAnswers:
    """The last answers the server gave, by request and generation, within a budget of bytes.

    Parameters
    ----------
    max_bytes : int, optional
        Most bytes of answers kept in all; 0 keeps none.
    max_answer_bytes : int, optional
        Largest single answer kept: a large answer is rarely asked again at once and would push out many.

    Examples
    --------
    >>> kept = KeptAnswers(max_bytes=1000)
    >>> key = ("SELECT ?b WHERE { ?b ?p ?o } LIMIT 1", "application/sparql-results+json")
    >>> kept.put(key, generation=3, body=b'{"results": 1}', media_type="application/sparql-results+json")
    >>> kept.get(key, generation=3)
    (b'{"results": 1}', 'application/sparql-results+json')
    >>> kept.get(key, generation=4) is None      # the knowledge base was written since
    True
    >>> len(kept), kept.bytes                     # and the old answer is gone
    (0, 0)
    """

    def __init__(self, max_bytes: int = 64 * 1024 * 1024, max_answer_bytes: int = 1024 * 1024):
        if max_bytes < 0 or max_answer_bytes < 0:
            raise ValueError("the answer budget cannot be negative")
        self.max_bytes = max_bytes
        self.max_answer_bytes = min(max_answer_bytes, max_bytes)
        self.bytes = 0
        self._kept: OrderedDict[Hashable, tuple[int, bytes, str]] = OrderedDict()   # (generation, body, media)
        self._lock = threading.Lock()
        self._running: dict[tuple[Hashable, int], asyncio.Future] = {}   # used on the event loop only

    def __len__(self) -> int:
        return len(self._kept)

    def get(self, key: Hashable, generation: int) -> tuple[bytes, str] | None:
        """The body and media type kept for ``key`` on ``generation``, or None."""
        seen = self._kept.get(key)
        if seen is None:
            return None
        with self._lock:
            if seen[0] != generation:
                if self._kept.get(key) is seen:
                    del self._kept[key]
                    self.bytes -= len(seen[1])
                return None
            if key in self._kept:
                self._kept.move_to_end(key)
        return seen[1], seen[2]

    def put(self, key: Hashable, generation: int, body: bytes, media_type: str) -> None:
        """Keep ``body`` as the answer to ``key`` on ``generation`` (the one read before the query ran)."""
        if self.max_bytes == 0 or len(body) > self.max_answer_bytes:
            return
        with self._lock:
            old = self._kept.pop(key, None)
            if old is not None:
                self.bytes -= len(old[1])
            self._kept[key] = (generation, body, media_type)
            self.bytes += len(body)
            while self.bytes > self.max_bytes:
                _, (_, dropped, _) = self._kept.popitem(last=False)
                self.bytes -= len(dropped)

    def running(self, key: Hashable, generation: int) -> asyncio.Future | None:
        """The answer, to come, of ``key`` already running on ``generation``: ``(body, media type)``, or None
        when that run gives nothing to keep (a refusal, an error)."""
        return self._running.get((key, generation))

    def start(self, key: Hashable, generation: int) -> asyncio.Future:
        """Say that ``key`` runs on ``generation``; :meth:`finish` must follow."""
        future = asyncio.get_running_loop().create_future()
        self._running[(key, generation)] = future
        return future

    def finish(self, key: Hashable, generation: int, future: asyncio.Future,
               answer: tuple[bytes, str] | None) -> None:
        """The run :meth:`start` announced has ended with ``answer`` (None: nothing to share)."""
        if self._running.get((key, generation)) is future:
            del self._running[(key, generation)]
        if not future.done():
            future.set_result(answer)
