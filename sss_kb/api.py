"""HTTP API: the SPARQL 1.1 Protocol (query and update) plus REST calls for other USAR tools.

Endpoints
---------
GET  /health                 status, ontology version, size
GET|POST /sparql             SPARQL 1.1 query (``query=`` or an application/sparql-query body)
POST /update                 SPARQL 1.1 Update (``update=`` or an application/sparql-update body)
GET  /graphs                 the ingests, with source, time and robot
POST /graphs                 load an RDF document as one ingest (``?graph=&format=&robot=&scanner=&replace=``)
GET  /export                 the knowledge base as RDF (``?format=ttl|owl|jsonld|nt|nq|trig&graph=``)
GET  /ontology               the merged ontology release (RDF/XML), e.g. for Protégé's "open from URL"
POST /ontology/check         the `sss ontology check` report on the ontology and the stored data
"""

from __future__ import annotations

import os
import tempfile
import uuid
from pathlib import Path

import pyoxigraph as ox
from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import JSONResponse, PlainTextResponse, Response
from starlette.concurrency import run_in_threadpool

from . import __version__, formats
from .results import serialize_result
from .store import KnowledgeBase, KnowledgeBaseError, LoadError, QueryError

# The media types answered, accepted and exported, from the format registry.
RESULT_TYPES = [m for f in formats.results_formats() for m in f.media_types]
GRAPH_TYPES = [m for f in formats.rdf_formats(exportable=True, quads=False) for m in f.media_types]
UPLOAD_TYPES = [m for f in formats.rdf_formats(quads=False) for m in f.media_types]
EXPORT_FORMATS = [f.name for f in formats.rdf_formats(exportable=True)]


def create_app(data_dir: str | os.PathLike | None = None, *, max_body_bytes: int = 64 * 1024 * 1024,
               max_query_chars: int = 1_000_000) -> FastAPI:
    """The FastAPI app over a knowledge base in ``data_dir`` (in memory when None)."""
    kb = KnowledgeBase(data_dir)
    kb.ensure_ontology()
    app = FastAPI(title="SSS knowledge base", version=__version__,
                  description="SPARQL 1.1 Protocol and REST access to the Semantic Support System for USAR.")
    app.state.kb = kb

    async def body_of(request: Request) -> bytes:
        declared = request.headers.get("content-length")
        if declared and int(declared) > max_body_bytes:
            raise HTTPException(413, f"request body of {declared} bytes exceeds the limit of {max_body_bytes} bytes")
        chunks, size = [], 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > max_body_bytes:
                raise HTTPException(413, f"request body exceeds the limit of {max_body_bytes} bytes")
            chunks.append(chunk)
        return b"".join(chunks)

    async def sparql_text(request: Request, field: str, media: str) -> str:
        if request.method == "GET":
            text = request.query_params.get(field)
        else:
            ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
            raw = await body_of(request)
            if ctype == media:
                text = raw.decode("utf-8", errors="strict")
            elif ctype == "application/x-www-form-urlencoded":
                from urllib.parse import parse_qs

                text = (parse_qs(raw.decode("utf-8")).get(field) or [None])[0]
            else:
                raise HTTPException(415, f"send the {field} as {media} or application/x-www-form-urlencoded, "
                                    f"not {ctype or 'no content type'}")
        if not text:
            raise HTTPException(400, f"missing '{field}' parameter")
        if len(text) > max_query_chars:
            raise HTTPException(413, f"{field} of {len(text)} characters exceeds the limit of {max_query_chars}")
        return text

    @app.exception_handler(KnowledgeBaseError)
    async def _kb_error(request: Request, exc: KnowledgeBaseError):
        return JSONResponse({"error": str(exc)}, status_code=400)

    @app.get("/health")
    def health():
        return {"status": "ok", "version": __version__, "ontology": kb.ontology_version(), "quads": len(kb)}

    def answer(query: str, accept: str) -> Response:
        # pyoxigraph's results must be consumed in the thread that made them
        result = kb.query(query)
        if isinstance(result, ox.QueryTriples):
            fmt = formats.rdf_format_for_media_type(formats.negotiate(accept, GRAPH_TYPES, "text/turtle"))
            return Response(ox.serialize(list(result), format=fmt.oxigraph) or b"", media_type=fmt.media_type)
        res = formats.results_format_for_media_type(
            formats.negotiate(accept, RESULT_TYPES, "application/sparql-results+json"))
        return Response(serialize_result(result, res.name), media_type=res.media_type)

    @app.api_route("/sparql", methods=["GET", "POST"])
    async def sparql(request: Request):
        query = await sparql_text(request, "query", "application/sparql-query")
        try:
            return await run_in_threadpool(answer, query, request.headers.get("accept", ""))
        except QueryError as exc:
            return PlainTextResponse(str(exc), status_code=400)

    @app.post("/update")
    async def update(request: Request):
        text = await sparql_text(request, "update", "application/sparql-update")
        try:
            await run_in_threadpool(kb.update, text)
        except QueryError as exc:
            return PlainTextResponse(str(exc), status_code=400)
        return Response(status_code=204)

    @app.get("/graphs")
    def graphs():
        return {"graphs": kb.graphs(), "ingests": kb.ingests()}

    @app.post("/graphs", status_code=201)
    async def ingest(request: Request, graph: str | None = None, format: str | None = None,
                     robot: str | None = None, scanner: str | None = None, replace: bool = False,
                     source: str | None = None):
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        found = formats.rdf_format_for_media_type(ctype) if ctype in UPLOAD_TYPES else None
        fmt = format or (found.name if found else None)
        if fmt is None or not formats.is_rdf_name(fmt):
            raise HTTPException(415, f"name the RDF format with ?format= or a Content-Type of "
                                f"{', '.join(UPLOAD_TYPES)} (got {ctype or 'none'})")
        data = await body_of(request)
        if not data.strip():
            raise HTTPException(400, "empty request body: nothing to load")
        with tempfile.TemporaryDirectory(prefix="sss-ingest-") as tmp:
            path = Path(tmp) / f"upload.{fmt}"
            path.write_bytes(data)
            try:
                result = await run_in_threadpool(
                    lambda: kb.load_file(path, graph=graph, fmt=fmt, robot=robot, scanner=scanner, replace=replace,
                                         source=source or f"urn:sss:upload:{uuid.uuid4().hex}"))
            except LoadError as exc:
                raise LoadError(str(exc).replace(str(path), "request body")) from None
        return {"graph": result.graph, "triples": result.triples}

    @app.get("/export")
    def export(format: str = "ttl", graph: str | None = None, ontology: bool = True):
        if format not in EXPORT_FORMATS:
            raise HTTPException(400, f"unknown export format {format!r}; use one of {', '.join(EXPORT_FORMATS)}")
        return Response(kb.export(format, graph=graph, include_ontology=ontology),
                        media_type=formats.rdf_format(format).media_type)

    @app.get("/ontology")
    def ontology_release():
        from .ontology import merged_graph

        return Response(merged_graph().serialize(format="xml", encoding="utf-8"), media_type="application/rdf+xml")

    @app.post("/ontology/check")
    def ontology_check(profile: bool = False):
        from .ontology import check_ontology

        report = check_ontology(kb.data_graph(), profile=profile)
        return {"ok": report.ok, "consistent": report.consistent, "in_owl2_dl": report.in_owl2_dl,
                "findings": [{"check": f.check, "message": f.message, "subjects": f.subjects} for f in report.findings],
                "individuals": report.named_individuals()}

    @app.get("/consistency")
    def consistency(hermit: bool = True, implied_dc: bool = False, max_conflicts: int = 10):
        from .consistency import check_consistency

        if not 0 < max_conflicts <= 1000:
            raise HTTPException(400, f"max_conflicts must be between 1 and 1000, got {max_conflicts}")
        try:
            report = check_consistency(kb, hermit=hermit, implied_dc=implied_dc, max_conflicts=max_conflicts)
        except ValueError as exc:   # implied DC over too many boxed individuals
            raise HTTPException(413, str(exc)) from None
        return report.to_dict()

    return app
