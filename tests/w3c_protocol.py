"""A runner for the W3C SPARQL 1.1 Protocol and Graph Store Protocol test manifests
(``../shared/w3c-sparql-tests/``).

Each test is a sequence of HTTP requests (method, path, headers, body) with what each answer must be:
a status class, and for a query the kind of result (a boolean with its value, a table, or RDF). The
manifest's paths all start with ``/sparql/``; an SSS server takes queries at ``/sparql`` and updates
at ``/update``, as the manifest allows, so a request is sent to ``/update`` when it is an update (an
``application/sparql-update`` body, or an ``update`` parameter in the form or the URL). The Graph
Store Protocol's paths start with ``/gsp``, which is ``/store`` here; its answers may be named
codes (201 Created), a graph isomorphic to the one expected, and a ``Location`` that later requests
of the test use in place of ``$LOCATION$``. Every test starts on an empty store.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import httpx
import rdflib
from rdflib import RDF, RDFS, Namespace
from rdflib.collection import Collection

MF = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/test-manifest#")
HT = Namespace("http://www.w3.org/2011/http#")
CNT = Namespace("http://www.w3.org/2011/content#")
UT = Namespace("http://www.w3.org/2009/sparql/tests/test-update#")
HTS = "http://www.w3.org/2011/http-statusCodes#"
STATUS_NAMES = {"OK": "200", "Created": "201", "NoContent": "204", "NotFound": "404", "BadRequest": "400"}

RESULT_TYPES = {"boolean": ("application/sparql-results+json", "application/sparql-results+xml"),
                "tabular": ("application/sparql-results+json", "application/sparql-results+xml", "text/csv",
                            "text/tab-separated-values"),
                "RDF": ("application/rdf+xml", "text/turtle", "application/n-triples", "application/xhtml+xml")}
_RDFLIB = {"application/rdf+xml": "xml", "text/turtle": "turtle", "application/n-triples": "nt"}


@dataclass
class Step:
    """One request of a test and what its answer must be."""

    method: str
    path: str                       # with its query string, as the manifest writes it
    headers: dict[str, str]
    body: bytes | None
    statuses: set[str]              # "2xx", "3xx", "4xx", ...
    result: str | None = None       # "boolean", "tabular" or "RDF"
    boolean: bool | None = None
    graph: tuple[str, bytes] | None = None   # the graph the answer must hold: (its media type, the document)
    location: str | None = None     # the template variable the answer's Location header fills


@dataclass
class ProtocolTest:
    name: str
    label: str
    steps: list[Step]
    graphs: dict[str, Path] = field(default_factory=dict)   # graph IRI to the N-Triples file loaded first


def _status(node) -> str:
    name = str(node).removeprefix(HTS)
    return STATUS_NAMES.get(name) or name.removeprefix("StatusCode")


def read_manifest(path: Path) -> list[ProtocolTest]:
    """The manifest's tests, in the order of its ``mf:entries``, and then those of the manifests it
    includes (``mf:include``), in their order."""
    # the manifest's own IRI (<>) and its relative IRIs from the resolved path: ../shared may be a symlink
    uri = path.resolve().as_uri()
    g = rdflib.Graph().parse(path, format="turtle", publicID=uri)
    manifest = next(s for s in g.subjects(RDF.type, MF.Manifest) if str(s) == uri)
    tests = []
    if g.value(manifest, MF.include) is not None:
        for included in Collection(g, g.value(manifest, MF.include)):
            tests += read_manifest(Path(str(included).removeprefix("file://")))
    entries = g.value(manifest, MF.entries)
    for node in Collection(g, entries) if entries is not None else []:
        graphs = {str(g.value(d, RDFS.label)): Path(str(g.value(d, UT.graph)).removeprefix("file://"))
                  for d in g.objects(node, UT.graphData)}
        steps = []
        for req in Collection(g, g.value(g.value(node, MF.action), HT.requests)):
            headers = {}
            if g.value(req, HT.headers) is not None:
                for h in Collection(g, g.value(req, HT.headers)):
                    headers[str(g.value(h, HT.fieldName)).lower()] = str(g.value(h, HT.fieldValue))
            body = g.value(req, HT.body)
            data = None
            if body is not None:
                encoding = str(g.value(body, CNT.characterEncoding) or "UTF-8")
                data = str(g.value(body, CNT.chars)).encode(encoding.lower())
            resp = g.value(req, HT.resp)
            statuses = {_status(s) for s in g.objects(resp, MF.expectedStatus)}
            fmt = g.value(resp, MF.expectedFormat)
            boolean = g.value(resp, MF.expectedBoolean)
            expected = None
            if g.value(resp, HT.body) is not None:
                media = next(str(g.value(h, HT.fieldValue)) for h in Collection(g, g.value(resp, HT.headers))
                             if str(g.value(h, HT.fieldName)).lower() == "content-type")
                expected = (media.split(";")[0].strip(), str(g.value(g.value(resp, HT.body), CNT.chars)).encode())
            location = g.value(resp, MF.expectedLocation)
            steps.append(Step(str(g.value(req, HT.methodName)), str(g.value(req, HT.absolutePath)), headers, data,
                              statuses, str(fmt) if fmt is not None else None,
                              boolean.toPython() if boolean is not None else None, expected,
                              str(location) if location is not None else None))
        tests.append(ProtocolTest(str(node).split("#")[-1], str(g.value(node, MF.name)), steps, graphs))
    return tests


def is_update(test: ProtocolTest, step: Step) -> bool:
    """Whether a request of the manifest is an update, which an SSS server takes at ``/update``: one with
    an update body or parameter, or the request of a test of bad updates (a ``text/plain`` body)."""
    if test.name.startswith("bad_update") and len(test.steps) == 1:
        return True
    ctype = step.headers.get("content-type", "").split(";")[0].strip()
    query = step.path.partition("?")[2]
    if ctype == "application/sparql-update" or re.search(r"(^|&)update=", query):
        return True
    return ctype != "application/sparql-query" and step.body is not None and \
        re.match(rb"(.*&)?update=", step.body) is not None


def target(test: ProtocolTest, step: Step) -> str:
    """The request's path on an SSS server."""
    path, _, query = step.path.partition("?")
    endpoint = "/update" if is_update(test, step) else "/sparql"
    assert path == "/sparql/", path
    return endpoint + ("?" + query if query else "")


def check(step: Step, response: httpx.Response) -> list[str]:
    """What is wrong with the answer to one request (empty when it is right)."""
    problems = []
    if not {str(response.status_code), f"{response.status_code // 100}xx"} & step.statuses:
        problems.append(f"status {response.status_code}, expected {' or '.join(sorted(step.statuses))}: "
                        f"{response.text[:300]}")
        return problems
    if step.location and not response.headers.get("location"):
        problems.append("no Location header")
    if step.graph is not None:
        problems += _same_graph(step.graph, response)
    if step.result is None:
        return problems
    media = response.headers.get("content-type", "").split(";")[0].strip()
    if media not in RESULT_TYPES[step.result]:
        return [f"content type {media!r}, expected one of {', '.join(RESULT_TYPES[step.result])}"]
    if step.result == "boolean":
        value = _boolean(media, response.content)
        if value is None:
            problems.append(f"no boolean in the answer: {response.text[:200]}")
        elif step.boolean is not None and value != step.boolean:
            problems.append(f"boolean {value}, expected {step.boolean}")
    elif step.result == "RDF" and media in _RDFLIB:
        try:
            rdflib.Graph().parse(data=response.content, format=_RDFLIB[media])
        except Exception as exc:   # rdflib raises several kinds for a bad document
            problems.append(f"the {media} answer does not parse: {exc}")
    elif step.result == "tabular":
        problems += _tabular(media, response.content)
    return problems


def _same_graph(expected: tuple[str, bytes], response: httpx.Response) -> list[str]:
    from rdflib.compare import isomorphic

    media = response.headers.get("content-type", "").split(";")[0].strip()
    if media not in _RDFLIB:
        return [f"the graph came as {media!r}, which the runner cannot read"]
    want = rdflib.Graph().parse(data=expected[1], format=_RDFLIB[expected[0]])
    got = rdflib.Graph().parse(data=response.content, format=_RDFLIB[media])
    if not isomorphic(want, got):
        return [f"the graph differs from the one expected: got {got.serialize(format='nt')[:400]}"]
    return []


def _boolean(media: str, content: bytes) -> bool | None:
    if media.endswith("+json"):
        value = json.loads(content).get("boolean")
        return value if isinstance(value, bool) else None
    root = ElementTree.fromstring(content)
    node = root.find("{http://www.w3.org/2005/sparql-results#}boolean")
    return None if node is None else node.text.strip() == "true"


def _tabular(media: str, content: bytes) -> list[str]:
    if media.endswith("+json"):
        doc = json.loads(content)
        ok = "vars" in doc.get("head", {}) and "bindings" in doc.get("results", {})
    elif media.endswith("+xml"):
        ok = ElementTree.fromstring(content).find("{http://www.w3.org/2005/sparql-results#}results") is not None
    else:
        ok = bool(content.strip())
    return [] if ok else [f"not a {media} table of results: {content[:200]!r}"]


def run_test(base: str, test: ProtocolTest, *, headers: dict[str, str] | None = None) -> list[str]:
    """Send a test's requests to the server at ``base``, after emptying its store and loading the test's
    graphs; the problems found (empty when it passes). ``headers`` are added to every request (a token)."""
    extra = headers or {}
    load = "DROP ALL"
    for graph, path in test.graphs.items():
        load += f" ;\nINSERT DATA {{ GRAPH <{graph}> {{\n{path.read_text()}\n}} }}"
    r = httpx.post(base + "/update", content=load.encode(), timeout=30,
                   headers={"content-type": "application/sparql-update", **extra})
    if r.status_code != 204:
        return [f"could not load the test's graphs: {r.status_code} {r.text[:200]}"]
    problems, variables = [], {}
    for k, step in enumerate(test.steps, 1):
        path, body = step.path, step.body
        for name, value in variables.items():
            path = path.replace(name, value)
            body = body.replace(name.encode(), value.encode()) if body else body
        url = base + ("/store" + path.removeprefix("/gsp") if path.startswith("/gsp") else target(test, step))
        response = httpx.request(step.method, url, content=body, headers={**step.headers, **extra}, timeout=30)
        problems += [f"request {k}: {p}" for p in check(step, response)]
        if step.location and response.headers.get("location"):
            variables[step.location] = response.headers["location"]
    return problems
