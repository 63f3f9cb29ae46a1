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
GET  /consistency            the `sss consistency` report: RCC8 conflicts, and HermiT's verdict

Every error answers ``{"error": "<message>"}`` (:class:`~sss_kb.api.errors.Problem`).

- :mod:`.app`: :func:`create_app`, which wires the configuration and the routers;
- :mod:`.deps`: the knowledge base and the limits, for ``Depends``;
- :mod:`.errors`: the error format and its handlers;
- :mod:`.bodies`: request bodies read within the limits;
- :mod:`.models`: the JSON answers;
- :mod:`.routers`: one ``APIRouter`` per resource.
"""

from .app import create_app

__all__ = ["create_app"]
