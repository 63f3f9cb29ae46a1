"""``GET /`` serves the command post's page (``sss_kb/api/static``: the page's own script and style, and
Leaflet vendored from npm, so that it works with no network); ``GET /queries`` gives the command post's
preset questions; ``GET /events`` tells the page when the knowledge base changes (Server-Sent Events)."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

from fastapi import APIRouter, Depends, Request
from fastapi.responses import FileResponse, StreamingResponse

from ...store import KnowledgeBase
from ..deps import get_kb

STATIC = Path(__file__).resolve().parent.parent / "static"

router = APIRouter(tags=["page"])
data_router = APIRouter(tags=["page"])


@router.get("/", include_in_schema=False)
def page() -> FileResponse:
    """The command post's page: the site on a map, an object's facts, the SPARQL console."""
    return FileResponse(STATIC / "index.html", media_type="text/html")


@data_router.get("/queries")
def queries() -> list[dict]:
    """The command post's preset questions: each ``title`` and its SPARQL ``query`` (the SSS prefixes
    declared), the questions `sss demo` answers."""
    from ...demo import QUESTIONS as EXAMPLE
    from ...site_demo import QUESTIONS as SITE
    from ...vocab import SPARQL_PREFIXES

    seen, out = set(), []
    for title, sparql in [*SITE, *EXAMPLE]:
        if title not in seen:
            seen.add(title)
            out.append({"title": title, "query": SPARQL_PREFIXES + sparql.strip() + "\n"})
    return out


POLL_S = 0.25       # how often the stream looks at the knowledge base's write count
HEARTBEAT_S = 15.0  # a comment line this often keeps proxies from closing a quiet stream


@data_router.get("/events", response_class=StreamingResponse, responses={
    200: {"description": "text/event-stream: a `change` event with the write count after every write",
          "content": {"text/event-stream": {}}}})
async def events(request: Request, kb: KnowledgeBase = Depends(get_kb)) -> StreamingResponse:
    """Server-Sent Events: ``change`` with ``{"generation": N}`` whenever a write through this server (an
    ingest, an update, the rules, a statement from the page) has changed the knowledge base, and one at
    the start. Writes by other processes to a shared remote store are not seen."""
    async def stream():
        seen, quiet = None, 0.0
        while not await request.is_disconnected():
            if kb.generation != seen:
                seen = kb.generation
                yield f"event: change\ndata: {json.dumps({'generation': seen})}\n\n"
                quiet = 0.0
            elif quiet >= HEARTBEAT_S:
                yield ": still here\n\n"
                quiet = 0.0
            await asyncio.sleep(POLL_S)
            quiet += POLL_S

    return StreamingResponse(stream(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})
