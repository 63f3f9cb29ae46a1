"""The site's objects as other USAR tools read them: listed and filtered, one with its facts, relations
and provenance, all as GeoJSON, and the space at a point.

Each function reads the knowledge base with SPARQL over the union of its graphs and returns plain
dicts, which the REST API (``/objects``, ``/objects.geojson``, ``/relations``, ``/space``) serves as
JSON. An object is an individual of an area class (``sss:Ground``, ``sss:Building``,
``sss:Vegetation``, ``sss:OtherObject`` or a subclass) with a bounding box; a building's damage is
the stated or inferred ``sss:hasDamageLevel`` beside the scan's ``sss:estimatedDamageLevel``, and
its victim probability the rules' ``sss:victimProbability``.

Examples
--------
>>> from sss_kb.demo import load_demo_scene
>>> from sss_kb.store import KnowledgeBase
>>> kb = KnowledgeBase()
>>> _ = load_demo_scene(kb)
>>> [o["id"] for o in list_objects(kb, area="building", damage="Collapsed")]
['building-2']
"""

from __future__ import annotations

import json
import math

from .qstrr.relations import CONVERSE_NAMES, NAMES
from .spatial_relations import EPS, Region, region_relations
from .store import KnowledgeBase, KnowledgeBaseError
from .vocab import CLASS_OF_KIND, DATA, INFERRED_PROVENANCE_GRAPH, SPARQL_PREFIXES, SSS, STAGING_GRAPH_BASE

AREA_CLASSES = {"ground": "Ground", "building": "Building", "vegetation": "Vegetation", "other": "OtherObject"}
DAMAGE_LEVELS = ("NoDamage", "LightDamage", "MediumDamage", "HeavyDamage", "Collapsed")
VICTIM_PROBABILITIES = ("HighVictimProbability", "MediumVictimProbability", "LowVictimProbability", "NoVictims")
MAX_OBJECTS = 100_000
LOCAL_CRS = "https://w3id.org/sss/crs/local"
OGC_EPSG = "http://www.opengis.net/def/crs/EPSG/0/"
WGS84 = "http://www.opengis.net/def/crs/OGC/1.3/CRS84"
_SSS = str(SSS)

_OBJECTS = """
SELECT ?o ?kind ?sub ?label ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 ?cx ?cy ?cz ?wkt ?points ?damage ?estimated ?victim ?checked
WHERE {
  { SELECT DISTINCT ?o ?kind WHERE {
      VALUES (?kind ?area) { %(areas)s }
      ?cls rdfs:subClassOf* ?area . ?o a ?cls .
  } }
  ?o sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ; sss:maxZ ?z1 ] .
  %(filters)s
  OPTIONAL { ?o a ?sub . VALUES ?sub { %(subclasses)s } }
  OPTIONAL { ?o rdfs:label ?label }
  OPTIONAL { ?o sss:hasCentroid [ sss:x ?cx ; sss:y ?cy ; sss:z ?cz ] }
  OPTIONAL { ?o geo:hasGeometry/geo:asWKT ?wkt }
  OPTIONAL { ?o sss:pointCount ?points }
  OPTIONAL { ?o sss:hasDamageLevel ?damage }
  OPTIONAL { ?o sss:estimatedDamageLevel ?estimated }
  OPTIONAL { ?o sss:victimProbability ?victim }
  OPTIONAL { ?o sss:isChecked ?checked }
} ORDER BY ?kind ?o LIMIT %(limit)d"""


def _local(iri: str | None) -> str | None:
    return iri[len(_SSS):] if iri and iri.startswith(_SSS) else iri


def _choice(value: str | None, allowed: tuple[str, ...], what: str) -> str | None:
    if value is None:
        return None
    for name in allowed:
        if name.lower() == value.lower():
            return name
    raise KnowledgeBaseError(f"unknown {what} {value!r}; use one of {', '.join(allowed)}")


def object_id(iri: str) -> str | None:
    """The id of an object in the REST API: its IRI after ``https://w3id.org/sss/data/`` (None for others)."""
    return iri[len(str(DATA)):] if iri.startswith(str(DATA)) else None


def list_objects(kb: KnowledgeBase, *, area: str | None = None, bbox: tuple[float, float, float, float] | None = None,
                 damage: str | None = None, victim: str | None = None, limit: int = 10_000) -> list[dict]:
    """The site's objects, filtered.

    Parameters
    ----------
    kb : KnowledgeBase
    area : str, optional
        ``ground``, ``building``, ``vegetation`` or ``other``.
    bbox : (min x, min y, max x, max y), optional
        Only objects whose box overlaps this rectangle (the model's coordinates).
    damage : str, optional
        A damage level's local name (``Collapsed``, ``HeavyDamage``, ...): stated or inferred, or else the
        scan's estimate.
    victim : str, optional
        A victim probability's local name (``HighVictimProbability``, ...).
    limit : int, optional
        At most this many objects (1 to :data:`MAX_OBJECTS`).

    Returns
    -------
    objects : list of dict
        Each with ``iri``, ``id``, ``kind`` (its area class), ``subclass`` (the class of its finer
        kind: ``Tree``, ``Bush``, ``Vehicle``, ``Pole``, ``Cable`` or ``DebrisHeap``; None for the
        others), ``label``, ``bbox_min``, ``bbox_max``, ``centroid``, ``footprint`` (WKT, with its CRS
        IRI first), ``points``, ``damage``, ``estimated_damage``, ``victim_probability``, ``checked``;
        unknown values are None.

    Raises
    ------
    KnowledgeBaseError
        An unknown area class, damage level or victim probability, a bad box or limit.
    """
    if area is not None and area not in AREA_CLASSES:
        raise KnowledgeBaseError(f"unknown area class {area!r}; use one of {', '.join(AREA_CLASSES)}")
    damage = _choice(damage, DAMAGE_LEVELS, "damage level")
    victim = _choice(victim, VICTIM_PROBABILITIES, "victim probability")
    if not 1 <= limit <= MAX_OBJECTS:
        raise KnowledgeBaseError(f"limit must be 1 to {MAX_OBJECTS}, not {limit}")
    kinds = {area: AREA_CLASSES[area]} if area else AREA_CLASSES
    filters = []
    if bbox is not None:
        x0, y0, x1, y1 = (float(v) for v in bbox)
        if not all(math.isfinite(v) for v in (x0, y0, x1, y1)) or x0 > x1 or y0 > y1:
            raise KnowledgeBaseError(f"bbox must be min x, min y, max x, max y with min <= max, not {bbox}")
        filters.append(f"FILTER (?x1 >= {x0!r} && ?x0 <= {x1!r} && ?y1 >= {y0!r} && ?y0 <= {y1!r})")
    if damage:
        filters.append(f"FILTER (EXISTS {{ ?o sss:hasDamageLevel sss:{damage} }} || (NOT EXISTS "
                       f"{{ ?o sss:hasDamageLevel ?any }} && EXISTS {{ ?o sss:estimatedDamageLevel sss:{damage} }}))")
    if victim:
        filters.append(f"?o sss:victimProbability sss:{victim} .")
    query = SPARQL_PREFIXES + _OBJECTS % {
        "areas": " ".join(f'("{k}" sss:{c})' for k, c in kinds.items()), "filters": "\n  ".join(filters),
        "subclasses": " ".join(f"sss:{c}" for c in CLASS_OF_KIND.values()),
        "limit": limit}
    seen: dict[str, dict] = {}
    for row in kb.query(query):
        iri = row["o"].value
        if iri in seen:   # a second value of an optional fact (which SHACL reports) does not repeat the object
            continue
        v = {k: (row[k].value if row[k] is not None else None) for k in
             ("sub", "label", "cx", "wkt", "points", "damage", "estimated", "victim", "checked")}
        seen[iri] = {
            "iri": iri, "id": object_id(iri), "kind": row["kind"].value, "subclass": _local(v["sub"]),
            "label": v["label"],
            "bbox_min": [float(row[k].value) for k in ("x0", "y0", "z0")],
            "bbox_max": [float(row[k].value) for k in ("x1", "y1", "z1")],
            "centroid": [float(row[k].value) for k in ("cx", "cy", "cz")] if v["cx"] is not None else None,
            "footprint": v["wkt"], "points": int(v["points"]) if v["points"] is not None else None,
            "damage": _local(v["damage"]), "estimated_damage": _local(v["estimated"]),
            "victim_probability": _local(v["victim"]),
            "checked": None if v["checked"] is None else v["checked"] == "true"}
    return list(seen.values())


def object_detail(kb: KnowledgeBase, iri: str) -> dict | None:
    """One object's facts (with the graph each is in), its RCC8 relations, the scans that observed it and
    the rules that inferred facts about it; None when the knowledge base holds nothing about it.

    Returns
    -------
    detail : dict or None
        ``iri``, ``id``, ``facts`` (each ``predicate``, ``object``, ``graph``; ``graph`` None for the
        default graph), ``relations`` (each ``relation``, ``object``, ``graph``), ``observations`` (each
        ``observation``, ``scan``, ``time``, ``scanner``, ``robot``) and ``inferred`` (each ``predicate``,
        ``object``, ``rule``, ``why``).
    """
    node = f"<{_checked_iri(iri)}>"
    rows = kb.query(f"""SELECT ?p ?o ?g WHERE {{
        {{ GRAPH ?g {{ {node} ?p ?o }} FILTER (!STRSTARTS(STR(?g), "{STAGING_GRAPH_BASE}")) }}
        UNION {{ {node} ?p ?o }} }}""", union=False)
    facts, relations = [], []
    rcc8 = {_SSS + n for n in NAMES}
    for row in rows:
        p, o = row["p"].value, row["o"]
        graph = row["g"].value if row["g"] is not None else None
        if p in rcc8:
            relations.append({"relation": p[len(_SSS):], "object": o.value, "graph": graph})
        else:
            facts.append({"predicate": p, "object": o.value, "graph": graph})
    if not facts and not relations:
        return None
    observations = [{k: (r[k].value if r[k] is not None else None) for k in ("observation", "scan", "time", "scanner",
                                                                            "robot")}
                    for r in kb.query(SPARQL_PREFIXES + f"""
        SELECT DISTINCT ?observation ?scan ?time ?scanner ?robot WHERE {{
          ?observation sosa:hasFeatureOfInterest {node} ; sss:extractedFrom ?scan .
          OPTIONAL {{ ?scan sss:scanTime ?time }}
          OPTIONAL {{ ?scan sss:scannedBy ?scanner OPTIONAL {{ ?robot sss:carriesScanner ?scanner }} }}
        }} ORDER BY ?time ?observation""")]
    inferred = [{"predicate": r["p"].value, "object": r["v"].value, "rule": r["rule"].value,
                 "why": r["why"].value if r["why"] is not None else None}
                for r in kb.query(SPARQL_PREFIXES + f"""
        SELECT ?p ?v ?rule ?why WHERE {{ GRAPH <{INFERRED_PROVENANCE_GRAPH}> {{
          ?fact rdf:subject {node} ; rdf:predicate ?p ; rdf:object ?v ; sss:inferredBy ?rule .
          OPTIONAL {{ ?fact rdfs:comment ?why }} }} }} ORDER BY ?p""")]
    return {"iri": iri, "id": object_id(iri), "facts": facts, "relations": relations, "observations": observations,
            "inferred": inferred}


def relations_of(kb: KnowledgeBase, subject: str) -> list[dict]:
    """The stored RCC8 relations of ``subject`` (DC is implied where none is stored): each ``relation``,
    ``object`` and ``graph``."""
    node = f"<{_checked_iri(subject)}>"
    values = " ".join(f"sss:{n}" for n in NAMES)
    return [{"relation": r["r"].value[len(_SSS):], "object": r["o"].value, "graph": r["g"].value}
            for r in kb.query(SPARQL_PREFIXES + f"""SELECT ?r ?o ?g WHERE {{
                VALUES ?r {{ {values} }} GRAPH ?g {{ {node} ?r ?o }}
                FILTER (!STRSTARTS(STR(?g), "{STAGING_GRAPH_BASE}")) }} ORDER BY ?r ?o""", union=False)]


def _checked_iri(iri: str) -> str:
    import pyoxigraph as ox

    try:
        return ox.NamedNode(iri).value
    except ValueError as exc:
        raise KnowledgeBaseError(f"{iri!r} is not an absolute IRI: {exc}") from None


def robot_dimensions(kb: KnowledgeBase, iri: str) -> list[float] | None:
    """A robot's length, width (its ``sss:hasFootprint``) and ``sss:robotHeight``, m; None when the knowledge
    base gives it no footprint or no height.

    Parameters
    ----------
    kb : KnowledgeBase
    iri : str

    Returns
    -------
    list of float or None

    Raises
    ------
    KnowledgeBaseError
        For an IRI that is not one, or a robot the knowledge base does not know.

    Examples
    --------
    >>> from sss_kb.site_demo import COMMAND_POST, UGV
    >>> kb = KnowledgeBase()
    >>> _ = kb.load_data(COMMAND_POST.encode(), "ttl", graph="https://w3id.org/sss/graph/ingest/cp", name="facts")
    >>> robot_dimensions(kb, UGV)
    [0.8, 0.6, 0.5]
    """
    node = f"<{_checked_iri(iri)}>"
    rows = list(kb.query(SPARQL_PREFIXES + f"""SELECT ?type ?length ?width ?height WHERE {{
        {node} a ?type .
        OPTIONAL {{ {node} sss:hasFootprint ?f . ?f sss:footprintLength ?length ; sss:footprintWidth ?width }}
        OPTIONAL {{ {node} sss:robotHeight ?height }} }} LIMIT 1"""))
    if not rows:
        raise KnowledgeBaseError(f"the knowledge base knows no robot <{iri}>")
    row = rows[0]
    if row["length"] is None or row["height"] is None:
        return None
    return [float(row[k].value) for k in ("length", "width", "height")]


def latest_cell_scan(kb: KnowledgeBase) -> str | None:
    """The latest scan that has space cells (by its ``sss:scanTime``), or None.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    str or None

    Examples
    --------
    >>> latest_cell_scan(KnowledgeBase()) is None
    True
    """
    rows = list(kb.query(SPARQL_PREFIXES + """SELECT ?scan WHERE { ?c a sss:SpaceCell ; sss:extractedFrom ?scan .
        OPTIONAL { ?scan sss:scanTime ?t } } ORDER BY DESC(?t) LIMIT 1"""))
    return rows[0][0].value if rows else None


def robot_box(kb: KnowledgeBase, iri: str, at=None) -> dict:
    """The box a robot of the knowledge base takes up: its footprint and ``sss:robotHeight``, standing on
    ``at`` or, without it, under its scanner's pose in the latest scan it made (the last station of a scan
    from several), the scanner on its top.

    Parameters
    ----------
    kb : KnowledgeBase
    iri : str
        The robot.
    at : (3,) floats, optional
        Where it stands (x, y, z of the box's bottom centre).

    Returns
    -------
    box : dict
        ``robot``, ``size`` (length, width, height), ``at`` and ``pose_from`` (the scan whose pose placed
        it, or None when ``at`` was given).

    Examples
    --------
    >>> from sss_kb.site_demo import COMMAND_POST, UAV
    >>> kb = KnowledgeBase()
    >>> _ = kb.load_data(COMMAND_POST.encode(), "ttl", graph="https://w3id.org/sss/graph/ingest/cp", name="facts")
    >>> robot_box(kb, UAV, at=(10, 20, 30))["size"]
    [1.0, 1.0, 1.0]
    """
    node = f"<{_checked_iri(iri)}>"
    size = robot_dimensions(kb, iri)
    if size is None:
        raise KnowledgeBaseError(f"<{iri}> has no footprint (sss:hasFootprint) or no sss:robotHeight: give its "
                                 f"size")
    source = None
    if at is None:
        # a scan from several stations: the last station is where the robot stopped
        poses = list(kb.query(SPARQL_PREFIXES + f"""SELECT ?scan ?x ?y ?z WHERE {{
            {node} sss:carriesScanner ?scanner . ?scan sss:scannedBy ?scanner ; sss:scanTime ?time .
            {{ ?scan sss:scannerPose ?p }} UNION {{ ?scan sss:stationPose ?p }}
            ?p sss:x ?x ; sss:y ?y ; sss:z ?z .
            BIND (COALESCE(xsd:integer(STRAFTER(STR(?p), "/station-")), 0) AS ?station)
        }} ORDER BY DESC(?time) DESC(?station) LIMIT 1"""))
        if not poses:
            raise KnowledgeBaseError(f"no scan says where <{iri}> is: give its position")
        at = [float(poses[0][k].value) for k in ("x", "y", "z")]
        at[2] -= size[2]   # the scanner rides on top of the robot
        source = poses[0]["scan"].value
    return {"robot": iri, "size": size, "at": [float(v) for v in at], "pose_from": source}


def space_at(kb: KnowledgeBase, x: float, y: float, z: float, *, size: tuple[float, float, float] | None = None,
             eps: float = EPS) -> dict:
    """The space cells that hold the point (one per scan that saw it, latest first), and around a robot box
    of ``size`` (length, width, height) standing on the point: its RCC8 relations to the objects and cells,
    and the nearest dangerous and attention-needed cells.

    Parameters
    ----------
    kb : KnowledgeBase
    x, y, z : float
        The point, site metres.
    size : (3,) floats, optional
        A robot box standing on the point; without one, the point itself is measured from.
    eps : float, optional
        Bounds this close are equal in the RCC8 relations.

    Returns
    -------
    space : dict
        ``point``, ``cells`` (each ``cell``, ``status``, ``scan``, ``time``, ``bbox_min``, ``bbox_max``),
        ``nearest`` (for ``dangerous`` and ``attention_needed``: the ``cell``, its ``distance_m`` from the
        box or point, 0 when they touch, and ``scan``; None when the scan has none) and, with ``size``,
        ``robot_box`` and ``relations`` (each ``relation`` from the box to ``object``).

    Examples
    --------
    >>> from sss_kb.demo import load_demo_scene
    >>> kb = KnowledgeBase()
    >>> _ = load_demo_scene(kb)
    >>> found = space_at(kb, 30, 15, 9.5, size=(1, 1, 1))   # the paper's UAV, on the verge of four cells
    >>> sorted((r["relation"], r["object"].rsplit("/", 1)[1]) for r in found["relations"])
    [('PO', 'cell-2-1-0'), ('PO', 'cell-2-1-1'), ('PO', 'cell-3-1-0'), ('PO', 'cell-3-1-1')]
    >>> found["nearest"]["dangerous"]["distance_m"], found["nearest"]["attention_needed"]["cell"][-10:]
    (0.0, 'cell-3-1-0')
    """
    point = [float(v) for v in (x, y, z)]
    if not all(math.isfinite(v) for v in point):
        raise KnowledgeBaseError(f"the point must be finite numbers, not {x}, {y}, {z}")
    lo = hi = point
    if size is not None:
        dims = [float(v) for v in size]
        if len(dims) != 3 or not all(math.isfinite(v) and v > 0 for v in dims):
            raise KnowledgeBaseError(f"size must be three positive lengths in metres, not {size}")
        lo = [point[0] - dims[0] / 2, point[1] - dims[1] / 2, point[2]]
        hi = [point[0] + dims[0] / 2, point[1] + dims[1] / 2, point[2] + dims[2]]
    near = f"FILTER (?x1 >= {lo[0] - eps!r} && ?x0 <= {hi[0] + eps!r} && ?y1 >= {lo[1] - eps!r} && " \
           f"?y0 <= {hi[1] + eps!r} && ?z1 >= {lo[2] - eps!r} && ?z0 <= {hi[2] + eps!r})"
    rows = kb.query(SPARQL_PREFIXES + f"""
        SELECT ?r ?cell ?status ?scan ?time ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {{
          {{ ?r a sss:SpaceCell ; sss:hasSpaceStatus ?status . BIND (true AS ?cell)
             OPTIONAL {{ ?r sss:extractedFrom ?scan OPTIONAL {{ ?scan sss:scanTime ?time }} }} }}
          UNION
          {{ ?r a ?cls . ?cls rdfs:subClassOf* ?area . VALUES ?area {{ sss:Ground sss:Building sss:Vegetation
             sss:OtherObject }} BIND (false AS ?cell) }}
          ?r sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ;
                                  sss:maxZ ?z1 ] .
          {near}
        }} ORDER BY DESC(?time) ?r""")
    cells, regions = [], {}
    for row in rows:
        iri = row["r"].value
        box_lo = [float(row[k].value) for k in ("x0", "y0", "z0")]
        box_hi = [float(row[k].value) for k in ("x1", "y1", "z1")]
        is_cell = row["cell"].value == "true"
        regions.setdefault(iri, Region(iri, "cell" if is_cell else "object", tuple(box_lo), tuple(box_hi)))
        inside = all(a <= v <= b for a, v, b in zip(box_lo, point, box_hi, strict=True))
        if is_cell and inside and all(c["cell"] != iri for c in cells):
            cells.append({"cell": iri, "status": _local(row["status"].value),
                          "scan": row["scan"].value if row["scan"] is not None else None,
                          "time": row["time"].value if row["time"] is not None else None,
                          "bbox_min": box_lo, "bbox_max": box_hi})
    out = {"point": point, "cells": cells,
           "nearest": _nearest_cells(kb, lo, hi, cells[0]["scan"] if cells and cells[0]["scan"] else None)}
    if size is not None:
        robot = Region("urn:sss:robot-box", "robot", tuple(lo), tuple(hi))
        found = region_relations([robot, *regions.values()], eps=eps,
                                 pairs={("robot", "object"), ("robot", "cell")})
        out["robot_box"] = {"bbox_min": lo, "bbox_max": hi}
        out["relations"] = sorted(({"relation": r, "object": b} if a == robot.iri else
                                   {"relation": CONVERSE_NAMES[r], "object": a} for a, r, b in found),
                                  key=lambda d: (d["relation"], d["object"]))
    return out


def space_around(kb: KnowledgeBase, *, at=None, size=None, robot: str | None = None, eps: float = EPS) -> dict:
    """:func:`space_at` for a robot of the knowledge base (its box from :func:`robot_box`, at ``at`` or where
    its latest scan put it), or for a box of ``size`` at ``at``.

    Parameters
    ----------
    kb : KnowledgeBase
    at : (3,) floats, optional
        Where the box stands; needed without ``robot``.
    size : (3,) floats, optional
        Length, width and height, over the robot's.
    robot : str, optional
        IRI of a robot with a footprint and an ``sss:robotHeight``.
    eps : float, optional
        As :func:`space_at`.

    Returns
    -------
    space : dict
        :func:`space_at`'s answer, with ``robot`` (:func:`robot_box`'s) when one was named.

    Examples
    --------
    >>> from sss_kb.demo import load_demo_scene
    >>> from sss_kb.site_demo import COMMAND_POST, UAV
    >>> kb = KnowledgeBase()
    >>> _ = load_demo_scene(kb)
    >>> _ = kb.load_data(COMMAND_POST.encode(), "ttl", graph="https://w3id.org/sss/graph/ingest/cp", name="facts")
    >>> found = space_around(kb, at=(30, 15, 9.5), robot=UAV)
    >>> found["robot_box"], found["robot"]["size"]
    ({'bbox_min': [29.5, 14.5, 9.5], 'bbox_max': [30.5, 15.5, 10.5]}, [1.0, 1.0, 1.0])
    """
    box = None
    if robot is not None:
        box = robot_box(kb, robot, at)
        at, size = box["at"], size or box["size"]
    if at is None:
        raise KnowledgeBaseError("give a position, or a robot whose latest scan says where it is")
    if len(at) != 3:
        raise KnowledgeBaseError(f"a position is three numbers x, y, z, not {list(at)}")
    out = space_at(kb, *at, size=size, eps=eps)
    if box is not None:
        out["robot"] = box
    return out


def _nearest_cells(kb: KnowledgeBase, lo, hi, scan: str | None) -> dict:
    """The nearest dangerous and attention-needed cell to the box ``lo``-``hi``: of ``scan`` (the latest
    that holds the point) or, off every scan's grid, of all of them."""
    import numpy as np

    only = f"VALUES ?scan {{ <{scan}> }}" if scan else ""
    where = f"?c sss:extractedFrom ?scan . {only}" if scan else "OPTIONAL { ?c sss:extractedFrom ?scan }"
    rows = list(kb.query(SPARQL_PREFIXES + f"""SELECT ?status ?c ?scan ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {{
        VALUES ?status {{ sss:Dangerous sss:AttentionNeeded }}
        ?c a sss:SpaceCell ; sss:hasSpaceStatus ?status ;
           sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ;
                                sss:maxZ ?z1 ] . {where} }}"""))
    out = {"dangerous": None, "attention_needed": None}
    if not rows:
        return out
    status = np.array([r["status"].value.endswith("Dangerous") for r in rows])
    boxes = np.array([[float(r[k].value) for k in ("x0", "y0", "z0", "x1", "y1", "z1")] for r in rows])
    gap = np.maximum(0.0, np.maximum(boxes[:, :3] - np.asarray(hi), np.asarray(lo) - boxes[:, 3:]))
    distance = np.sqrt((gap ** 2).sum(axis=1))
    for name, mask in (("dangerous", status), ("attention_needed", ~status)):
        if mask.any():
            k = np.flatnonzero(mask)[np.argmin(distance[mask])]
            out[name] = {"cell": rows[k]["c"].value, "distance_m": round(float(distance[k]), 3),
                         "scan": None if rows[k]["scan"] is None else rows[k]["scan"].value}
    return out


def osm_tags(kb: KnowledgeBase, iris: list[str]) -> dict[str, dict[str, str]]:
    """The OpenStreetMap tags of objects, by the ontology's own annotations: the most specific class's
    ``sss:osmTag`` (``building=school``), each property value whose property has an ``sss:osmKey``
    (``name``, ``building:levels``, ``surface``, ``highway``, the material's ``building:material``), the
    damage level's OSM value (``damage=intact|damaged|destroyed``: the stated or inferred level, else the
    scan's estimate), and ``building:condition`` for a collapsed building (``ruins``).

    Parameters
    ----------
    kb : KnowledgeBase
    iris : list of str
        The objects.

    Returns
    -------
    tags : dict
        Each object's IRI to its tags (``{}`` when it has none).

    Examples
    --------
    >>> from sss_kb.demo import load_demo_scene
    >>> kb = KnowledgeBase()
    >>> _ = load_demo_scene(kb)
    >>> osm_tags(kb, ["https://w3id.org/sss/data/building-2"])["https://w3id.org/sss/data/building-2"]
    {'building': 'school', 'building:condition': 'ruins', 'building:levels': '2', 'building:material': 'brick', \
'damage': 'destroyed'}
    """
    out: dict[str, dict[str, str]] = {i: {} for i in iris}
    if not iris:
        return out
    values = " ".join(f"<{_checked_iri(i)}>" for i in iris)
    rows = kb.query(SPARQL_PREFIXES + f"""SELECT ?o ?tag ?depth ?c WHERE {{
        VALUES ?o {{ {values} }}
        {{ ?o a ?c . ?c sss:osmTag ?tag . FILTER (!CONTAINS(?tag, "*"))
           {{ SELECT ?c (COUNT(?up) AS ?depth) WHERE {{ ?c rdfs:subClassOf* ?up . ?up rdfs:subClassOf* sss:Building }}
             GROUP BY ?c }} }}
        UNION {{ ?o ?p ?v . ?p sss:osmKey ?key . FILTER (isLiteral(?v) && ?key != "addr:*")
                 BIND (CONCAT(?key, "=", STR(?v)) AS ?tag) }}
        UNION {{ ?o ?p ?i . ?p sss:osmKey ?key . ?i sss:osmTag ?tag . FILTER (STRSTARTS(?tag, CONCAT(?key, "="))) }}
        UNION {{ {{ ?o sss:hasDamageLevel ?level }} UNION {{ ?o sss:estimatedDamageLevel ?level
                   FILTER NOT EXISTS {{ ?o sss:hasDamageLevel ?stated }} }}
                 ?level sss:osmDamageState/sss:osmTag ?tag }}
    }}""")
    best_class: dict[str, tuple[tuple, str]] = {}
    for r in rows:
        iri, tag = r["o"].value, r["tag"].value
        key, _, value = tag.partition("=")
        if r["depth"] is not None:
            # the deepest class under sss:Building names the building; of its tags, the value its name
            # holds (school for SchoolBuilding, not university), else the shortest
            name = r["c"].value.rsplit("#", 1)[-1].lower()
            rank = (int(r["depth"].value), value in name, -len(value))
            if key == "building" and rank > best_class.get(iri, ((-1, False, 0), ""))[0]:
                best_class[iri] = (rank, value)
            continue
        out[iri].setdefault(key, value)
    for iri, (_, value) in best_class.items():
        out[iri]["building"] = value
    for tags in out.values():
        if tags.get("damage") == "destroyed":
            tags["building:condition"] = "ruins"
    return {i: dict(sorted(t.items(), key=lambda kv: (kv[0] != "building", kv[0]))) for i, t in out.items()}


def objects_geojson(kb: KnowledgeBase, **filters) -> dict:
    """The objects of :func:`list_objects` (same filters) as a GeoJSON FeatureCollection of footprints.

    A footprint in a CRS (an EPSG code, or the WKT the scan's file held) is reprojected to WGS 84
    longitude and latitude with pyproj, as RFC 7946 wants, and QGIS opens the document as it is. A scan
    with no CRS is in a local metric frame: its footprints keep their coordinates in metres, and the
    collection says so (``"sss:crs"``). An object without a footprint gets its box's outline.
    """
    import shapely
    from shapely import wkt as shapely_wkt
    from shapely.geometry import box, mapping

    features, local = [], False
    transformers: dict[str, object] = {}
    found = list_objects(kb, **filters)
    tags = osm_tags(kb, [o["iri"] for o in found])
    for obj in found:
        crs, shape = LOCAL_CRS, None
        if obj["footprint"]:
            text = obj["footprint"].strip()
            if text.startswith("<"):
                crs, _, text = text[1:].partition(">")
            shape = shapely_wkt.loads(text)
        else:
            shape = box(obj["bbox_min"][0], obj["bbox_min"][1], obj["bbox_max"][0], obj["bbox_max"][1])
        project = _transformer(kb, crs, transformers)
        if project is None:
            local = True
        else:
            shape = shapely.transform(shape, project, interleaved=False)
        props = {k: obj[k] for k in ("iri", "id", "kind", "subclass", "label", "damage", "estimated_damage",
                                     "victim_probability", "checked", "points")}
        props["osm"] = tags.get(obj["iri"], {})
        props["height"] = round(obj["bbox_max"][2] - obj["bbox_min"][2], 3)
        features.append({"type": "Feature", "id": obj["iri"], "geometry": json.loads(json.dumps(mapping(shape))),
                         "properties": props})
    collection = {"type": "FeatureCollection", "features": features}
    if local:
        collection["sss:crs"] = LOCAL_CRS
    return collection


def cells_geojson(kb: KnowledgeBase, *, scan: str | None = None) -> dict:
    """The space cells of the latest scan (or of ``scan``) as a GeoJSON FeatureCollection of squares seen
    from above, each with its ``status``, ``z_min``, ``z_max``, ``index`` and ``points``; in WGS 84 when the
    scan has a CRS, else in its local metres (``"sss:crs"``), as :func:`objects_geojson`.

    Parameters
    ----------
    kb : KnowledgeBase
    scan : str, optional
        The scan whose cells are given.

    Returns
    -------
    collection : dict

    Examples
    --------
    >>> from extractors.model import SemanticModel, SpaceCell
    >>> from sss_kb.ingest import ingest_model
    >>> kb = KnowledgeBase()
    >>> cell = SpaceCell(index=[0, 0, 1], bbox_min=[0, 0, 10], bbox_max=[10, 10, 20], status="dangerous",
    ...                  points=40, fill=0.2)
    >>> _ = ingest_model(kb, SemanticModel(source="scan.las", space_cells=[cell]), time="2026-01-01T10:00:00Z")
    >>> f = cells_geojson(kb)["features"][0]
    >>> f["properties"]["status"], f["properties"]["z_min"], f["geometry"]["coordinates"][0][:2]
    ('Dangerous', 10.0, [[0.0, 0.0], [10.0, 0.0]])
    """
    scan = scan or latest_cell_scan(kb)
    if scan is None:
        return {"type": "FeatureCollection", "features": [], "sss:crs": LOCAL_CRS}
    node = f"<{_checked_iri(scan)}>"
    crs_rows = list(kb.query(SPARQL_PREFIXES + f"""SELECT ?wkt WHERE {{ ?c sss:extractedFrom {node} ;
        geo:hasGeometry/geo:asWKT ?wkt }} LIMIT 1"""))
    crs = LOCAL_CRS
    if crs_rows and crs_rows[0][0].value.startswith("<"):
        crs = crs_rows[0][0].value[1:].partition(">")[0]
    project = _transformer(kb, crs, {})
    rows = [[r[k] for k in ("c", "s", "n", "x0", "y0", "z0", "x1", "y1", "z1")]
            for r in kb.query(SPARQL_PREFIXES + f"""SELECT ?c ?s ?n ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {{
            ?c a sss:SpaceCell ; sss:extractedFrom {node} ; sss:hasSpaceStatus ?s ;
               sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ;
                                    sss:maxZ ?z1 ] . OPTIONAL {{ ?c sss:pointCount ?n }} }}""")]
    import numpy as np

    box = np.array([[float(v.value) for v in r[3:]] for r in rows]).reshape(-1, 6)
    # each square's ring, counter-clockwise from its south-west corner; reprojected in one call of pyproj
    xs = box[:, [0, 3, 3, 0, 0]]
    ys = box[:, [1, 1, 4, 4, 1]]
    if project is not None and len(box):
        xs, ys = (np.asarray(a).reshape(xs.shape) for a in project(xs.ravel(), ys.ravel()))
    rings = np.stack([xs, ys], axis=-1).round(8 if project is not None else 3).tolist()
    features = []
    for r, v, ring in zip(rows, box.tolist(), rings, strict=True):
        iri = r[0].value
        index = [int(k) for k in iri.rsplit("/cell-", 1)[-1].split("-")] if "/cell-" in iri else None
        features.append({"type": "Feature", "id": iri, "geometry": {"type": "Polygon", "coordinates": [ring]},
                         "properties": {"iri": iri, "status": _local(r[1].value), "z_min": v[2], "z_max": v[5],
                                        "index": index, "points": int(r[2].value) if r[2] is not None else None}})
    out = {"type": "FeatureCollection", "features": features, "sss:scan": scan}
    if project is None:
        out["sss:crs"] = LOCAL_CRS
    return out


def list_robots(kb: KnowledgeBase) -> list[dict]:
    """The robots the knowledge base knows: ``iri``, ``label``, ``type`` (``UGV``, ``UAV`` or ``Robot``),
    ``max_slope``, ``size`` (length, width, height, or None) and ``position`` (where its latest scan put
    it, or None) with ``pose_from``.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    robots : list of dict

    Examples
    --------
    >>> from sss_kb.site_demo import COMMAND_POST
    >>> kb = KnowledgeBase()
    >>> _ = kb.load_data(COMMAND_POST.encode(), "ttl", graph="https://w3id.org/sss/graph/ingest/cp", name="facts")
    >>> [(r["type"], r["max_slope"], r["size"]) for r in list_robots(kb)]
    [('UAV', None, [1.0, 1.0, 1.0]), ('UGV', 18.0, [0.8, 0.6, 0.5])]
    """
    rows = kb.query(SPARQL_PREFIXES + """SELECT ?r (SAMPLE(?l) AS ?label) (SAMPLE(?t) AS ?type)
        (SAMPLE(?m) AS ?slope) WHERE {
          ?r a ?t . VALUES ?t { sss:UGV sss:UAV sss:Robot }
          OPTIONAL { ?r rdfs:label ?l } OPTIONAL { ?r sss:maxSlope ?m }
          FILTER NOT EXISTS { ?r a ?sub . ?sub rdfs:subClassOf sss:Robot . FILTER (?t = sss:Robot && ?sub != ?t) }
        } GROUP BY ?r ORDER BY ?r""")
    robots = []
    for row in rows:
        iri = row["r"].value
        slope = row["slope"]
        entry = {"iri": iri, "label": row["label"].value if row["label"] is not None else None,
                 "type": _local(row["type"].value), "max_slope": float(slope.value) if slope is not None else None,
                 "size": None, "position": None, "pose_from": None}
        entry["size"] = robot_dimensions(kb, iri)
        if entry["size"] is not None:
            try:
                box = robot_box(kb, iri)
                entry.update(position=box["at"], pose_from=box["pose_from"])
            except KnowledgeBaseError:   # no scan says where it is
                pass
        robots.append(entry)
    return robots


def _transformer(kb: KnowledgeBase, crs: str, cache: dict, *, inverse: bool = False):
    """A function from the CRS's x, y to WGS 84 longitude, latitude (``inverse``: back); None for the local
    frame."""
    key = (crs, inverse)
    if key in cache:
        return cache[key]
    import pyproj

    source = None
    if crs.startswith(OGC_EPSG):
        source = pyproj.CRS.from_epsg(int(crs[len(OGC_EPSG):]))
    elif crs == WGS84:
        source = pyproj.CRS.from_epsg(4326)
    elif crs != LOCAL_CRS:
        described = [r[0].value for r in kb.query(
            f"SELECT ?wkt WHERE {{ <{crs}> <http://purl.org/dc/terms/description> ?wkt }} LIMIT 1")]
        source = pyproj.CRS.from_wkt(described[0]) if described else None
    fn = None
    if source is not None:
        ends = (source, pyproj.CRS.from_epsg(4326))
        fn = pyproj.Transformer.from_crs(*(ends[::-1] if inverse else ends), always_xy=True).transform
    cache[key] = fn
    return fn


def site_transform(kb: KnowledgeBase, crs: str | None, *, to_wgs84: bool = True):
    """The function between a scan's CRS (an IRI) and WGS 84 longitude, latitude, ``(x, y) -> (x', y')``;
    None for the local frame, which has no place on the Earth.

    Parameters
    ----------
    kb : KnowledgeBase
    crs : str or None
        The CRS IRI (as :func:`~sss_kb.mapping.crs_iri` gives it).
    to_wgs84 : bool, optional
        From the scan's CRS to WGS 84, or back.

    Returns
    -------
    callable or None

    Examples
    --------
    >>> to = site_transform(KnowledgeBase(), "http://www.opengis.net/def/crs/EPSG/0/2154")
    >>> [round(v, 3) for v in to(652000.0, 6862000.0)]
    [2.346, 48.856]
    """
    return _transformer(kb, crs or LOCAL_CRS, {}, inverse=not to_wgs84)
