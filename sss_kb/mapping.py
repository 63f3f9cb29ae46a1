"""A semantic model as RDF: its objects, space cells and scan become OWL individuals of the SSS ontology.

What one scan adds, all in the scan's own named graph:

- the scan, an ``sss:Scan`` (a ``sosa:Observation``) with its time, made by a
  ``sss:LaserScanner`` (a ``sosa:Sensor``) that a robot (a ``sosa:Platform``)
  carries, and the scanner's pose (with several stations, one
  ``sss:stationPose`` each);
- each object as the scan saw it, an ``sss:ObjectObservation`` whose
  ``sosa:hasFeatureOfInterest`` is the object, with its point count, centroid,
  axis-aligned box (whose z bounds are its height range), and a GeoSPARQL
  footprint: ``geo:hasGeometry`` a ``geo:Geometry`` whose ``geo:asWKT`` is the
  oriented box's outline, the CRS IRI inside the literal (GeoSPARQL 1.1);
  the object ``sss:extractedFrom`` the scan;
- each space cell, an ``sss:SpaceCell`` with its status and box;
- the terrain grid, an ``sss:TerrainGrid`` with its cell size, box and cells as
  one CoverageJSON literal (``sss:terrainCoverage``), its referencing system
  the scan's CRS IRI;
- the RCC8 relations between the observations, cells and robots
  (:func:`~sss_kb.spatial_relations.region_relations`), both ways, DC implied.

The object itself, an individual of its area class (``sss:Ground``,
``sss:Building``, ``sss:Vegetation``, ``sss:OtherObject``), lives in the site
graph, one individual across scans (:mod:`sss_kb.site`); :func:`map_site` writes
it with the geometry of its latest observation, a building's estimated damage
level, and its RCC8 relations to the other objects.

IRIs are deterministic: they derive from :func:`scan_digest`, a hash of what the
extraction found, so the same scan ingested twice names the same individuals in
the same graph. An observation is ``data:scan/DIGEST/object-ID``, a cell
``data:scan/DIGEST/cell-I-J-K``, an object first seen in that scan
``data:CLASS/DIGEST-ID``.

Examples
--------
>>> from extractors.model import SemanticModel, SemanticObject
>>> obj = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[10, 8, 6], points=5000,
...                      centroid=[5, 4, 3])
>>> mapped = map_model(SemanticModel(source="scan.las", objects=[obj]), time="2026-01-01T10:00:00Z")
>>> mapped.counts["objects"]["building"], len(mapped.quads) > 20, mapped.identities[0].split("/")[-2]
(1, True, 'building')
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field

import pyoxigraph as ox

from .qstrr.relations import CONVERSE_NAMES
from .site import LEVEL_OF_STATE, SiteObject, object_identity
from .spatial_relations import EPS, Region, Robot, model_regions, region_relations
from .vocab import CLASS_OF_KIND, DATA, GEO, INGEST_GRAPH_BASE, SITE_GRAPH, SOSA, SSS

# Terms are N-Triples text: the mapping writes hundreds of thousands of triples, and text costs a
# fraction of a pyoxigraph Quad per triple; the store parses it in one transaction.
XSD = "http://www.w3.org/2001/XMLSchema#"
RDF_TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"
RDFS_LABEL = "<http://www.w3.org/2000/01/rdf-schema#label>"
NAMED_INDIVIDUAL = "<http://www.w3.org/2002/07/owl#NamedIndividual>"
DCTERMS_SOURCE = "<http://purl.org/dc/terms/source>"   # the cloud's path, as the extraction saw it
DCTERMS_DESCRIPTION = "<http://purl.org/dc/terms/description>"


class _Terms:
    """A namespace's terms as N-Triples IRIs, each made once: the mapping asks for them per triple."""

    def __init__(self, namespace: str):
        self._namespace = namespace
        self._nodes: dict[str, str] = {}

    def __getitem__(self, name: str) -> str:
        node = self._nodes.get(name)
        if node is None:
            node = self._nodes[name] = f"<{self._namespace}{name}>"
        return node

    __getattr__ = __getitem__


S, G = _Terms(str(SSS)), _Terms(str(GEO))
HAS_FEATURE_OF_INTEREST = f"<{SOSA}hasFeatureOfInterest>"
_DOUBLE, _COUNT, _DATE_TIME = (f"<{XSD}{n}>" for n in ("double", "nonNegativeInteger", "dateTime"))
_SSS_CLASS = f"<{SSS}"
# A scan in a local metric frame (no CRS in the file) still needs a CRS IRI: without one
# GeoSPARQL reads the coordinates as CRS84 longitudes and latitudes.
LOCAL_CRS = "https://w3id.org/sss/crs/local"
OGC_CRS = "http://www.opengis.net/def/crs/"
WKT_CRS = "https://w3id.org/sss/crs/wkt/"

CLASS_OF_AREA = {"ground": "Ground", "building": "Building", "vegetation": "Vegetation", "other": "OtherObject"}
AREA_INDIVIDUAL = {"ground": "GroundArea", "building": "BuildingArea", "vegetation": "VegetationArea",
                   "other": "OtherArea"}
STATUS_INDIVIDUAL = {"free": "Free", "dangerous": "Dangerous", "attention_needed": "AttentionNeeded",
                     "unknown": "Unknown"}


@dataclass
class MappedScan:
    """The triples of one scan and what they hold.

    Attributes
    ----------
    scan : str
        The scan's IRI.
    graph : str
        The named graph the triples go to (one per scan).
    lines : list of str
        The triples as N-Triples statements, one per line, without the final " .".
    classes : dict
        Each individual (IRI) the scan's graph types with an SSS class, to that class's local name.
    counts : dict
        Objects per area class, cells per space status, and ``relations`` (stored RCC8 facts, each way
        counted once).
    identities : dict
        Object id to the IRI of the object it observes.
    """

    scan: str
    graph: str
    lines: list[str] = field(default_factory=list)
    classes: dict[str, str] = field(default_factory=dict)
    counts: dict = field(default_factory=dict)
    identities: dict[int, str] = field(default_factory=dict)

    @property
    def quads(self) -> list[ox.Quad]:
        """The triples as pyoxigraph quads in :attr:`graph` (parsed from :attr:`lines`, for inspection)."""
        return as_quads(self.lines, self.graph)


def as_quads(lines: list[str], graph: str) -> list[ox.Quad]:
    """N-Triples statements without their final " ." (:class:`MappedScan`) as quads in ``graph``."""
    text = "".join(f"{line} .\n" for line in lines).encode("utf-8")
    g = ox.NamedNode(graph)
    return [ox.Quad(t.subject, t.predicate, t.object, g) for t in ox.parse(text, format=ox.RdfFormat.N_TRIPLES)]


_PLAIN = re.compile(r'[^"\\\x00-\x1f]*')


def literal(text: str, datatype: str | None = None) -> str:
    """A literal in N-Triples (JSON's string escapes are N-Triples' own), typed when ``datatype`` is given.

    >>> print(literal('scan "a".las'), literal("1.5", _DOUBLE))
    "scan \\"a\\".las" "1.5"^^<http://www.w3.org/2001/XMLSchema#double>
    """
    if _PLAIN.fullmatch(text):   # most literals (numbers, WKT, times) need no escape
        quoted = f'"{text}"'
    else:
        quoted = json.dumps(text, ensure_ascii=False)
    return quoted if datatype is None else f"{quoted}^^{datatype}"


def iri(text: str) -> str:
    """An IRI in N-Triples, checked: a robot's or scanner's IRI comes from the user.

    >>> iri("ugv 1")
    Traceback (most recent call last):
    ...
    ValueError: 'ugv 1' is not an absolute IRI: Invalid IRI code point ' '
    """
    try:
        return str(ox.NamedNode(text))
    except ValueError as exc:
        raise ValueError(f"{text!r} is not an absolute IRI: {exc}") from None


def scan_digest(model) -> str:
    """A short hash of what the extraction found, from which the scan's IRIs derive.

    Parameters
    ----------
    model : SemanticModel

    Returns
    -------
    digest : str
        16 hex digits, the same for the same objects, cells, scanner origins, CRS and pipeline.

    Examples
    --------
    >>> from extractors.model import SemanticModel
    >>> scan_digest(SemanticModel(source="a.las")) == scan_digest(SemanticModel(source="b.las"))
    True
    """
    # the fields of model.to_dict() that say what was extracted, without asdict's deep copies
    found = {"objects": [_fields(o) for o in model.objects], "space_cells": [_fields(c) for c in model.space_cells],
             "scanner_origins": model.scanner_origins, "crs_wkt": model.crs_wkt, "pipeline": model.pipeline}
    text = json.dumps(found, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _fields(item) -> dict:
    return {f.name: getattr(item, f.name) for f in dataclasses.fields(item)}


def crs_iri(crs_wkt: str | None) -> str:
    """The IRI of a cloud's coordinate reference system, for GeoSPARQL WKT literals.

    An EPSG or OGC CRS gets its OGC IRI. A CRS that pyproj cannot identify with
    an authority gets an IRI under ``https://w3id.org/sss/crs/wkt/`` from a hash
    of its WKT (the scan's graph records the WKT there); no CRS at all is
    :data:`LOCAL_CRS`, the scan's own metric frame.

    Parameters
    ----------
    crs_wkt : str or None
        The coordinate reference system as WKT 1 or WKT 2.

    Returns
    -------
    iri : str

    Examples
    --------
    >>> crs_iri('PROJCS["RGF93 / Lambert-93",GEOGCS["RGF93",DATUM["Reseau_Geodesique_Francais_1993",'
    ...         'SPHEROID["GRS 1980",6378137,298.257222101]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],'
    ...         'PROJECTION["Lambert_Conformal_Conic_2SP"],PARAMETER["standard_parallel_1",49],'
    ...         'PARAMETER["standard_parallel_2",44],PARAMETER["latitude_of_origin",46.5],'
    ...         'PARAMETER["central_meridian",3],PARAMETER["false_easting",700000],'
    ...         'PARAMETER["false_northing",6600000],UNIT["metre",1],AUTHORITY["EPSG","2154"]]')
    'http://www.opengis.net/def/crs/EPSG/0/2154'
    >>> crs_iri(None)
    'https://w3id.org/sss/crs/local'
    """
    if not crs_wkt:
        return LOCAL_CRS
    import pyproj

    try:
        authority = pyproj.CRS.from_wkt(crs_wkt).to_authority(min_confidence=70)
    except pyproj.exceptions.CRSError as exc:
        raise ValueError(f"the cloud's CRS is not readable WKT: {exc}") from None
    if authority and authority[0] in ("EPSG", "OGC"):
        return f"{OGC_CRS}{authority[0]}/0/{authority[1]}"
    return WKT_CRS + hashlib.sha256(crs_wkt.encode("utf-8")).hexdigest()[:16]


def footprint_wkt(obj, crs: str = LOCAL_CRS) -> str:
    """The object's footprint as a GeoSPARQL WKT literal's text: its oriented box seen from above.

    Parameters
    ----------
    obj : SemanticObject
        With ``obb_centre``, ``obb_half`` and ``obb_yaw_deg``; without them, its axis-aligned box.
    crs : str, optional
        The CRS IRI written at the start of the literal.

    Returns
    -------
    wkt : str
        ``<CRS> POLYGON((x y, ...))``, counter-clockwise and closed.

    Examples
    --------
    >>> from extractors.model import SemanticObject
    >>> car = SemanticObject(id=3, area_class="other", bbox_min=[0, 0, 0], bbox_max=[4, 2, 1.5], points=900,
    ...                      centroid=[2, 1, 0.7])
    >>> footprint_wkt(car)
    '<https://w3id.org/sss/crs/local> POLYGON((0 0, 4 0, 4 2, 0 2, 0 0))'
    """
    if obj.obb_centre is not None and obj.obb_half is not None and obj.obb_yaw_deg is not None:
        cx, cy = obj.obb_centre[0], obj.obb_centre[1]
        hx, hy = obj.obb_half[0], obj.obb_half[1]
        c, s = math.cos(math.radians(obj.obb_yaw_deg)), math.sin(math.radians(obj.obb_yaw_deg))
        corners = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
    else:
        (x0, y0), (x1, y1) = obj.bbox_min[:2], obj.bbox_max[:2]
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    ring = ", ".join(f"{wkt_number(x)} {wkt_number(y)}" for x, y in corners + corners[:1])
    return f"<{crs}> POLYGON(({ring}))"


def scan_graph(digest: str) -> str:
    """The named graph of the scan with this digest: ``…/graph/ingest/scan-DIGEST``."""
    return f"{INGEST_GRAPH_BASE}scan-{digest}"


def scan_base(digest: str) -> str:
    """The IRI prefix of a scan's observations and cells: ``data:scan/DIGEST/``."""
    return f"{DATA}scan/{digest}/"


def map_model(model, *, time: str, robot: str | None = None, scanner: str | None = None,
              robots: tuple[Robot, ...] = (), eps: float = EPS, identities: dict[int, str] | None = None,
              digest: str | None = None, footprints: dict[int, str] | None = None) -> MappedScan:
    """The quads of a semantic model: the scan, its observations, its space cells and their RCC8 relations.

    Parameters
    ----------
    model : SemanticModel
        What the extraction found.
    time : str
        When the scan was made, xsd:dateTime text.
    robot, scanner : str, optional
        IRIs of the robot that carried the scanner, and of the scanner.
    robots : tuple of Robot, optional
        Robots on the site as boxes, related to the objects and cells as well.
    eps : float, optional
        Bounds this close, in metres, are equal in the RCC8 relations.
    identities : dict, optional
        Object id to the IRI of the site's object it observes (:func:`sss_kb.site.fuse`); by default
        each object is new (:func:`sss_kb.site.object_identity`).
    digest, footprints : optional
        The model's :func:`scan_digest` and each object's :func:`footprint_wkt`, when the caller has them
        already.

    Returns
    -------
    mapped : MappedScan
        Every quad in the scan's graph (:func:`scan_graph`).

    Examples
    --------
    >>> from extractors.model import SemanticModel, SpaceCell
    >>> cell = SpaceCell(index=[0, 0, 0], bbox_min=[0, 0, 0], bbox_max=[10, 10, 10], status="dangerous",
    ...                  points=40, fill=0.2)
    >>> mapped = map_model(SemanticModel(source="scan.las", space_cells=[cell]), time="2026-01-01T10:00:00Z")
    >>> mapped.counts["space_cells"]
    {'free': 0, 'dangerous': 1, 'attention_needed': 0, 'unknown': 0}
    """
    digest = digest or scan_digest(model)
    w = _Writer(scan_graph(digest))
    base = scan_base(digest)
    if identities is None:
        identities = {o.id: object_identity(digest, o) for o in model.objects}
    scan = f"<{DATA}scan/{digest}>"
    _scan(w, scan, base, model, time=time, robot=robot, scanner=scanner)
    crs = crs_iri(model.crs_wkt)
    if crs.startswith(WKT_CRS):
        w.add(f"<{crs}>", DCTERMS_DESCRIPTION, literal(model.crs_wkt))
    if footprints is None:
        footprints = {o.id: footprint_wkt(o, crs) for o in model.objects}
    regions = model_regions(model, base=base, robots=robots)
    for obj, region in zip(model.objects, regions, strict=False):
        _observation(w, f"<{region.iri}>", obj, scan, footprints[obj.id], f"<{identities[obj.id]}>")
    for cell, region in zip(model.space_cells, regions[len(model.objects):], strict=False):
        node = f"<{region.iri}>"
        w.individual(node, S.SpaceCell)
        w.add(node, S.hasSpaceStatus, S[STATUS_INDIVIDUAL[cell.status]])
        w.add(node, S.pointCount, _count(cell.points))
        w.add(node, S.extractedFrom, scan)
        _box(w, node, cell.bbox_min, cell.bbox_max)
    if model.terrain is not None:
        _terrain(w, f"<{base}terrain>", model.terrain, scan, crs)
    relations = region_relations(regions, eps=eps)
    _relations(w, relations)
    counts = model.counts()
    counts["relations"] = len(relations)
    return MappedScan(scan=scan[1:-1], graph=w.graph, lines=w.lines, classes=w.classes, counts=counts,
                      identities=identities)


def map_site(objects: list[SiteObject], *, eps: float = EPS) -> MappedSite:
    """The site graph's quads: each object with its latest geometry, and their RCC8 relations.

    Parameters
    ----------
    objects : list of SiteObject
        The site's objects (:attr:`sss_kb.site.Fusion.objects`).
    eps : float, optional
        Bounds this close, in metres, are equal in the RCC8 relations.

    Returns
    -------
    site : MappedSite
        The triples of :data:`~sss_kb.vocab.SITE_GRAPH`.

    Examples
    --------
    >>> a = SiteObject("https://w3id.org/sss/data/building/a", "building", (0, 0, 0), (10, 8, 6), (5, 4, 3), 800,
    ...                "POLYGON((0 0, 10 0, 10 8, 0 8, 0 0))", "https://w3id.org/sss/data/scan/d/object-0",
    ...                "2026-01-01T10:00:00+00:00", height_loss=0.5)
    >>> b = SiteObject("https://w3id.org/sss/data/building/b", "building", (10, 0, 0), (20, 8, 6), (15, 4, 3), 800,
    ...                "POLYGON((10 0, 20 0, 20 8, 10 8, 10 0))", "https://w3id.org/sss/data/scan/d/object-1",
    ...                "2026-01-01T10:00:00+00:00")
    >>> quads = map_site([a, b]).quads
    >>> sorted({q.predicate.value.split("#")[-1] for q in quads if q.object.value.endswith("/b")})
    ['EC']
    """
    w = _Writer(SITE_GRAPH)
    for o in objects:
        node = f"<{o.iri}>"
        w.individual(node, S[CLASS_OF_AREA[o.area_class]])
        if o.kind in CLASS_OF_KIND:
            w.add(node, RDF_TYPE, S[CLASS_OF_KIND[o.kind]])
        w.add(node, S.hasAreaClass, S[AREA_INDIVIDUAL[o.area_class]])
        _geometry(w, node, o.points, o.bbox_min, o.bbox_max, o.centroid, o.footprint)
        w.add(node, S.latestObservation, f"<{o.latest}>")
        if o.height_loss is not None:
            w.add(node, S.heightLoss, _double(o.height_loss))
        if o.damage is not None and o.area_class == "building":
            w.add(node, S.estimatedDamageLevel, S[LEVEL_OF_STATE[o.damage]])
    regions = [Region(o.iri, "object", o.bbox_min, o.bbox_max) for o in objects]
    _relations(w, region_relations(regions, eps=eps))
    return MappedSite(lines=w.lines, classes=w.classes)


@dataclass
class MappedSite:
    """The site graph's triples (N-Triples statements without their final " ."), and its individuals."""

    lines: list[str] = field(default_factory=list)
    classes: dict[str, str] = field(default_factory=dict)   # individual IRI to its SSS class (local name)

    @property
    def quads(self) -> list[ox.Quad]:
        return as_quads(self.lines, SITE_GRAPH)


class _Writer:
    """Triples of one graph as N-Triples statements without their final " ."; terms are N-Triples terms."""

    def __init__(self, graph: str):
        self.graph = graph
        self.lines: list[str] = []
        self.classes: dict[str, str] = {}    # an individual (IRI) to its SSS class (local name)

    def add(self, s: str, p: str, o: str) -> None:
        self.lines.append(f"{s} {p} {o}")

    def individual(self, node: str, cls: str) -> None:
        self.lines.append(f"{node} {RDF_TYPE} {NAMED_INDIVIDUAL}")
        self.lines.append(f"{node} {RDF_TYPE} {cls}")
        if cls.startswith(_SSS_CLASS):   # for the report
            self.classes[node[1:-1]] = cls[len(_SSS_CLASS):-1]


def _relations(w: _Writer, relations) -> None:
    """RCC8 relations both ways."""
    for s, name, o in relations:
        w.add(f"<{s}>", S[name], f"<{o}>")
        w.add(f"<{o}>", S[CONVERSE_NAMES[name]], f"<{s}>")


def wkt_number(v: float) -> str:
    """A coordinate in WKT: millimetres, no trailing zeros."""
    text = f"{v:.3f}".rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


def _double(v: float) -> str:
    return f'"{float(v)!r}"^^{_DOUBLE}'


def _count(n: int) -> str:
    return f'"{int(n)}"^^{_COUNT}'


def _point(w: _Writer, node, cls, xyz) -> None:
    w.individual(node, cls)
    for axis, v in zip((S.x, S.y, S.z), xyz, strict=True):
        w.add(node, axis, _double(v))


def _box(w: _Writer, owner, lo, hi) -> None:
    box = owner[:-1] + "-bbox>"
    w.individual(box, S.BoundingBox)
    for p, v in zip((S.minX, S.minY, S.minZ, S.maxX, S.maxY, S.maxZ), (*lo, *hi), strict=True):
        w.add(box, p, _double(v))
    w.add(owner, S.hasBoundingBox, box)


def _observation(w: _Writer, node, obj, scan, footprint: str, identity) -> None:
    w.individual(node, S.ObjectObservation)
    w.add(node, HAS_FEATURE_OF_INTEREST, identity)
    w.add(node, S.extractedFrom, scan)
    w.add(identity, S.extractedFrom, scan)
    _geometry(w, node, obj.points, obj.bbox_min, obj.bbox_max, obj.centroid, footprint)


def _geometry_template() -> str:
    """The triples of :func:`_geometry` as one format string: ``{0}`` the node without its ">", ``{1}`` the
    point count, ``{2}`` to ``{7}`` the box's bounds, ``{8}`` to ``{10}`` the centroid, ``{11}`` the WKT literal.
    One ``str.format`` per object writes its 25 triples at a fraction of the cost of one call per triple."""
    def typed(node: str, cls: str) -> list[str]:
        return [f"{node} {RDF_TYPE} {NAMED_INDIVIDUAL}", f"{node} {RDF_TYPE} {cls}"]

    def double(k: int) -> str:
        return f'"{{{k}!r}}"^^{_DOUBLE}'

    box, centroid, footprint = "{0}-bbox>", "{0}-centroid>", "{0}-footprint>"
    lines = [f'{{0}}> {S.pointCount} "{{1}}"^^{_COUNT}']
    lines += typed(box, S.BoundingBox)
    lines += [f"{box} {p} {double(k)}" for k, p in enumerate((S.minX, S.minY, S.minZ, S.maxX, S.maxY, S.maxZ), 2)]
    lines += [f"{{0}}> {S.hasBoundingBox} {box}"]
    lines += typed(centroid, S.Point3D)
    lines += [f"{centroid} {p} {double(k)}" for k, p in enumerate((S.x, S.y, S.z), 8)]
    lines += [f"{{0}}> {S.hasCentroid} {centroid}"]
    lines += typed(footprint, G.Geometry)
    lines += [f"{footprint} {G.asWKT} {{11}}", f"{{0}}> {G.hasGeometry} {footprint}"]
    return "\n".join(lines)


_GEOMETRY = _geometry_template()
_BOX_CLASS, _CENTROID_CLASS = S.BoundingBox[len(_SSS_CLASS):-1], S.Point3D[len(_SSS_CLASS):-1]


def _geometry(w: _Writer, node, points: int, lo, hi, centroid, footprint: str) -> None:
    """Point count, box, centroid and footprint (WKT text) of an object or of one observation of it."""
    stem = node[:-1]
    (x0, y0, z0), (x1, y1, z1), (cx, cy, cz) = lo, hi, centroid
    w.lines.extend(_GEOMETRY.format(stem, int(points), float(x0), float(y0), float(z0), float(x1), float(y1),
                                    float(z1), float(cx), float(cy), float(cz),
                                    literal(footprint, G.wktLiteral)).split("\n"))
    w.classes[stem[1:] + "-bbox"] = _BOX_CLASS
    w.classes[stem[1:] + "-centroid"] = _CENTROID_CLASS


def _terrain(w: _Writer, node, coverage: dict, scan, crs: str) -> None:
    """The terrain grid: its box (z the range of its ground heights) and its cells as CoverageJSON text."""
    axes = coverage["domain"]["axes"]
    cell = float(coverage["sss:cellSize"])
    heights = [v for v in coverage["ranges"]["height"]["values"] if v is not None] or [0.0]
    lo = [axes["x"]["start"] - cell / 2, axes["y"]["start"] - cell / 2, min(heights)]
    hi = [axes["x"]["stop"] + cell / 2, axes["y"]["stop"] + cell / 2, max(heights)]
    domain = dict(coverage["domain"], referencing=[{"coordinates": ["x", "y"],
                                                    "system": {"type": "ProjectedCRS", "id": crs}}])
    text = json.dumps(dict(coverage, domain=domain), separators=(",", ":"))
    w.individual(node, S.TerrainGrid)
    w.add(node, S.extractedFrom, scan)
    w.add(node, S.cellSize, _double(cell))
    w.add(node, S.terrainCoverage, literal(text))
    _box(w, node, lo, hi)


def _scan(w: _Writer, scan, base: str, model, *, time: str, robot: str | None, scanner: str | None) -> None:
    w.individual(scan, S.Scan)
    name = re.split(r"[\\/]", model.source)[-1] if model.source else "a point cloud"
    w.add(scan, RDFS_LABEL, literal(f"scan {name}"))
    w.add(scan, S.scanTime, literal(time, _DATE_TIME))
    if model.source:
        w.add(scan, DCTERMS_SOURCE, literal(model.source))
    if scanner:
        w.individual(iri(scanner), S.LaserScanner)
        w.add(scan, S.scannedBy, iri(scanner))
    if robot:
        w.individual(iri(robot), S.Robot)
        if scanner:
            w.add(iri(robot), S.carriesScanner, iri(scanner))
    origins = model.scanner_origins or []
    for k, xyz in enumerate(origins):
        pose = f"<{base}station-{k}>"
        _point(w, pose, S.Pose, xyz)
        w.add(scan, S.scannerPose if len(origins) == 1 else S.stationPose, pose)


def class_counts(classes: dict[str, str]) -> Counter:
    """How many individuals of each SSS class a writer typed (for reports)."""
    return Counter(classes.values())
