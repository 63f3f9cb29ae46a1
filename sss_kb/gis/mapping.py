"""OpenStreetMap features as individuals of the HDM classes, by the OSM tags the ontology itself names
(``sss:osmTag`` on classes and individuals, ``sss:osmKey`` on properties), in one graph per map and one
transaction.

A building becomes an individual of the class its ``building=*`` value names (``SchoolBuilding`` for
``building=school``, ``sss:Building`` for a value the ontology does not name), and of the class its
``amenity=*`` or ``healthcare=*`` names; a road is an ``sss:Road``, and with ``bridge=yes`` the bridge
it runs on is an ``sss:Bridge`` of its own (HDM keeps roads and bridges disjoint) on the same line.
A tag whose key a property names becomes that property's value: a literal (``name``,
``building:levels``, ``surface``, ``highway``) or the individual the tag names
(``building:material=brick`` is ``sss:Brick``); ``addr:*`` become one ``sss:address``. Each keeps its
element (``sss:osmId``, ``sss:osmVersion``, ``prov:wasDerivedFrom`` the element's page on
openstreetmap.org) and its geometry as a GeoSPARQL WKT literal in WGS 84.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

from ..mapping import _Writer, literal
from ..vocab import DATA, GEO, INGEST_GRAPH_BASE, SPARQL_PREFIXES, SSS
from .osm import OsmFeature, read_osm

CRS84 = "http://www.opengis.net/def/crs/OGC/1.3/CRS84"
XSD = "http://www.w3.org/2001/XMLSchema#"
BUILDING_CLASS_KEYS = ("building", "amenity", "healthcare")   # the keys whose values type a building
ADDRESS = ("addr:street", "addr:housenumber", "addr:postcode", "addr:city")


@dataclass
class OsmVocabulary:
    """The ontology's OSM tags: ``key=value`` (or ``key=*``) to classes and to individuals, and each key a
    property carries, with its range."""

    classes: dict[str, list[str]] = field(default_factory=dict)
    individuals: dict[str, str] = field(default_factory=dict)
    data_properties: dict[str, tuple[str, str | None]] = field(default_factory=dict)
    object_properties: dict[str, str] = field(default_factory=dict)


def osm_vocabulary(kb) -> OsmVocabulary:
    """The OSM tags the ontology in the knowledge base names.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    OsmVocabulary

    Examples
    --------
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> _ = kb.ensure_ontology()
    >>> v = osm_vocabulary(kb)
    >>> v.classes["building=school"], v.individuals["building:material=brick"]
    (['https://w3id.org/sss/ontology#SchoolBuilding'], 'https://w3id.org/sss/ontology#Brick')
    """
    v = OsmVocabulary()
    for r in kb.query(SPARQL_PREFIXES + """SELECT ?x ?tag ?kind WHERE { ?x sss:osmTag ?tag .
            OPTIONAL { ?x a ?t . FILTER (?t = owl:Class) BIND ("class" AS ?kind) } }"""):
        tag, node = r["tag"].value, r["x"].value
        if r["kind"] is not None:
            v.classes.setdefault(tag, []).append(node)
        else:
            v.individuals[tag] = node
    for r in kb.query(SPARQL_PREFIXES + """SELECT ?p ?key ?type ?range WHERE { ?p sss:osmKey ?key ; a ?type .
            VALUES ?type { owl:DatatypeProperty owl:ObjectProperty } OPTIONAL { ?p rdfs:range ?range } }"""):
        key, prop = r["key"].value, r["p"].value
        if r["type"].value.endswith("ObjectProperty"):
            v.object_properties[key] = prop
        else:
            v.data_properties[key] = (prop, r["range"].value if r["range"] is not None else None)
    return v


@dataclass
class OsmLoad:
    """What a map added: its graph, triples, buildings and roads by class, the values left out, and the
    features the extract cut off at its edge (left out too)."""

    graph: str
    source: str
    triples: int
    buildings: int
    roads: int
    classes: dict[str, int]
    ignored: list[str]
    cut_off: list[str]

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def map_osm(features: list[OsmFeature], vocabulary: OsmVocabulary, graph: str) -> tuple[list[str], dict, list]:
    """N-Triples statements for the features, the individuals per class, and the tag values left out.

    Parameters
    ----------
    features : list of OsmFeature
    vocabulary : OsmVocabulary
    graph : str
        The graph the statements go to.

    Returns
    -------
    lines, classes, ignored
    """
    s = {name: f"<{SSS}{name}>" for name in ("Building", "Road", "osmId", "osmVersion", "address", "name")}
    w = _Writer(graph)
    classes: dict[str, int] = {}
    ignored: list[str] = []
    for f in features:
        node = f"<{DATA}osm/{f.element}>"
        types = []
        if f.kind == "building":
            # always a building: of the class its building=* names, else sss:Building
            types = list(vocabulary.classes.get(f"building={f.tags['building']}", [])) or [str(SSS) + "Building"]
            for key in BUILDING_CLASS_KEYS[1:]:
                if key in f.tags:
                    types = types + vocabulary.classes.get(f"{key}={f.tags[key]}", [])
        else:
            types = list(vocabulary.classes.get("highway=*", [str(SSS) + "Road"]))
        for t in dict.fromkeys(types):
            w.individual(node, f"<{t}>")
            classes[t.rsplit("#", 1)[-1]] = classes.get(t.rsplit("#", 1)[-1], 0) + 1
        w.add(node, s["osmId"], literal(f.element))
        if f.version is not None:
            w.add(node, s["osmVersion"], literal(str(int(f.version)), f"<{XSD}nonNegativeInteger>"))
        w.add(node, "<http://www.w3.org/ns/prov#wasDerivedFrom>", f"<{f.url}>")
        geometry = f"<{DATA}osm/{f.element}/geometry>"
        w.add(node, f"<{GEO}hasGeometry>", geometry)
        w.add(geometry, "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>", f"<{GEO}Geometry>")
        w.add(geometry, f"<{GEO}asWKT>", literal(f"<{CRS84}> {f.wkt}", f"<{GEO}wktLiteral>"))
        if f.kind == "road" and "bridge" in f.tags:
            # the bridge the road runs on is a structure of its own (Road and Bridge are disjoint in HDM),
            # with the same element and line
            for t in vocabulary.classes.get(f"bridge={f.tags['bridge']}", []):
                bridge = f"<{DATA}osm/{f.element}/bridge>"
                w.individual(bridge, f"<{t}>")
                w.add(bridge, "<http://www.w3.org/ns/prov#wasDerivedFrom>", f"<{f.url}>")
                w.add(bridge, f"<{GEO}hasGeometry>", geometry)
                classes[t.rsplit("#", 1)[-1]] = classes.get(t.rsplit("#", 1)[-1], 0) + 1
        if "name" in f.tags:
            w.add(node, "<http://www.w3.org/2000/01/rdf-schema#label>", literal(f.tags["name"]))
        address = " ".join(f.tags[k] for k in ADDRESS[:2] if k in f.tags)
        rest = " ".join(f.tags[k] for k in ADDRESS[2:] if k in f.tags)
        if f.kind == "building" and (address or rest):
            w.add(node, s["address"], literal(", ".join(x for x in (address, rest) if x)))
        for key, value in f.tags.items():
            if key in vocabulary.data_properties and key != "addr:*":
                prop, kind = vocabulary.data_properties[key]
                if kind == f"{XSD}nonNegativeInteger":
                    if not value.strip().isdigit():
                        ignored.append(f"{f.element}: {key}={value} is not a whole number")
                        continue
                    w.add(node, f"<{prop}>", literal(str(int(value)), f"<{kind}>"))
                elif f.kind == "building" or key != "building:levels":
                    w.add(node, f"<{prop}>", literal(value))
            elif key in vocabulary.object_properties:
                target = vocabulary.individuals.get(f"{key}={value}")
                if target is None:
                    ignored.append(f"{f.element}: {key}={value} names nothing in the ontology")
                    continue
                w.add(node, f"<{vocabulary.object_properties[key]}>", f"<{target}>")
    return w.lines, classes, ignored


def load_osm(kb, path, *, bbox=None, graph: str | None = None, replace: bool = False) -> OsmLoad:
    """Read a map (:func:`~sss_kb.gis.osm.read_osm`) and store its buildings and roads in one graph, in
    one transaction: all of it, or nothing.

    Parameters
    ----------
    kb : KnowledgeBase
    path : str or path-like
    bbox : (min lon, min lat, max lon, max lat), optional
    graph : str, optional
        Default: ``…/graph/ingest/osm-HASH`` of the file's content (and bbox), so that the same map
        loaded again names the same graph.
    replace : bool, optional
        Replace the graph when it holds data already.

    Returns
    -------
    OsmLoad

    Examples
    --------
    >>> import json, os, tempfile
    >>> from sss_kb.store import KnowledgeBase
    >>> doc = {"type": "FeatureCollection", "features": [{"type": "Feature", "id": "way/7",
    ...        "properties": {"building": "school", "name": "Koulu", "building:levels": "2"},
    ...        "geometry": {"type": "Polygon", "coordinates": [[[24.9, 60.1], [24.91, 60.1], [24.91, 60.11],
    ...                                                          [24.9, 60.1]]]}}]}
    >>> kb = KnowledgeBase()
    >>> _ = kb.ensure_ontology()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "map.geojson")
    ...     _ = open(path, "w").write(json.dumps(doc))
    ...     report = load_osm(kb, path)
    >>> report.buildings, report.classes
    (1, {'SchoolBuilding': 1})
    """
    from pathlib import Path

    cut_off: list[str] = []
    features = read_osm(path, bbox=bbox, cut_off=cut_off)
    digest = hashlib.sha256(Path(path).read_bytes() + repr(bbox).encode()).hexdigest()[:16]
    graph = graph or f"{INGEST_GRAPH_BASE}osm-{digest}"
    lines, classes, ignored = map_osm(features, osm_vocabulary(kb), graph)
    source = Path(path).resolve().as_uri()
    result = kb.ingest_lines(lines, source=source, graph=graph, replace=replace)
    return OsmLoad(graph=graph, source=source, triples=result.triples,
                   buildings=sum(f.kind == "building" for f in features), roads=sum(f.kind == "road" for f in features),
                   classes=dict(sorted(classes.items())), ignored=ignored, cut_off=cut_off)


__all__ = ["OsmLoad", "OsmVocabulary", "load_osm", "map_osm", "osm_vocabulary"]
