"""``GET /`` serves the command post's page (``sss_kb/api/static``: the page's own script and style, and
Leaflet vendored from npm, so that it works with no network); ``GET /queries`` gives the command post's
preset questions."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse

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
