"""HDM/OSM out: the map's buildings and roads as the knowledge base knows them now, for the rescue teams'
GIS and for OpenStreetMap.

- :func:`osm_geojson`: every feature that came from a map, as a GeoJSON FeatureCollection in WGS 84
  whose properties are OSM tags (``@id`` its element): the tags its individual carries now
  (:func:`~sss_kb.objects.osm_tags`, the damage a scan, a rule or the command post gave included),
  over the map's own tags read again from the source file when it is at hand. ``sss gis load`` reads
  it back.
- :func:`osm_change`: an osmChange document (``.osc``) that modifies each building whose damage or
  operational status the knowledge base gives otherwise than the map: the element from the source
  file, its nodes and all its tags, with the new ``damage=*`` and ``building:condition``. It is for
  review in JOSM; SSS never uploads it.
"""

from __future__ import annotations

import json
from pathlib import Path
from xml.etree import ElementTree

from ..objects import osm_tags
from ..vocab import SPARQL_PREFIXES, STAGING_GRAPH_BASE
from .osm import read_osm

CHANGED_KEYS = ("damage", "building:condition", "operational_status")


def map_features(kb) -> list[dict]:
    """Every individual that came from a map: ``iri``, ``element``, ``version``, ``wkt`` (WGS 84) and
    ``source`` (the file it was loaded from)."""
    rows = kb.query(SPARQL_PREFIXES + f"""SELECT ?o ?id ?v ?wkt ?source WHERE {{
        GRAPH ?g {{ ?o sss:osmId ?id OPTIONAL {{ ?o sss:osmVersion ?v }}
                   OPTIONAL {{ ?o geo:hasGeometry/geo:asWKT ?wkt }} OPTIONAL {{ ?g prov:wasDerivedFrom ?source }} }}
        FILTER (!STRSTARTS(STR(?g), "{STAGING_GRAPH_BASE}")) }} ORDER BY ?id""", union=False)
    out, seen = [], set()
    for r in rows:
        iri = r["o"].value
        if iri in seen:
            continue
        seen.add(iri)
        wkt = r["wkt"].value if r["wkt"] is not None else None
        out.append({"iri": iri, "element": r["id"].value, "version": int(r["v"].value) if r["v"] is not None else None,
                    "wkt": wkt.split("> ", 1)[-1] if wkt else None,
                    "source": r["source"].value if r["source"] is not None else None})
    return out


def _source_tags(features: list[dict]) -> dict[str, dict]:
    """The map's own tags of each element, read again from the files the features were loaded from."""
    from urllib.parse import unquote, urlparse

    found: dict[str, dict] = {}
    for source in {f["source"] for f in features if f["source"] and f["source"].startswith("file:")}:
        path = Path(unquote(urlparse(source).path))
        if path.is_file():
            for f in read_osm(path):
                found[f.element] = f.tags
    return found


def osm_geojson(kb) -> dict:
    """The map's features with the tags the knowledge base gives them now.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    collection : dict
        A GeoJSON FeatureCollection; each feature's ``id`` and ``@id`` are its OSM element.

    Examples
    --------
    >>> import json, os, tempfile
    >>> from sss_kb.gis import load_osm
    >>> from sss_kb.store import KnowledgeBase
    >>> doc = {"type": "FeatureCollection", "features": [{"type": "Feature", "id": "way/7",
    ...        "properties": {"building": "school", "name": "Koulu"},
    ...        "geometry": {"type": "Polygon", "coordinates": [[[24.9, 60.1], [24.91, 60.1], [24.91, 60.11],
    ...                                                          [24.9, 60.1]]]}}]}
    >>> kb = KnowledgeBase()
    >>> _ = kb.ensure_ontology()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "map.geojson")
    ...     _ = open(path, "w").write(json.dumps(doc))
    ...     _ = load_osm(kb, path)
    ...     f = osm_geojson(kb)["features"][0]
    >>> f["id"], f["properties"]["building"], f["properties"]["name"]
    ('way/7', 'school', 'Koulu')
    """
    from shapely import from_wkt
    from shapely.geometry import mapping

    features = map_features(kb)
    original = _source_tags(features)
    now = osm_tags(kb, [f["iri"] for f in features])
    out = []
    for f in features:
        # the map's own values stand (building=cathedral, not the class's building=yes), but for what the
        # knowledge base learnt: the damage and the status
        learnt = {k: v for k, v in now[f["iri"]].items() if k in CHANGED_KEYS}
        tags = {**now[f["iri"]], **original.get(f["element"], {}), **learnt}
        if f["version"] is not None:
            tags["@version"] = f["version"]
        geometry = json.loads(json.dumps(mapping(from_wkt(f["wkt"])))) if f["wkt"] else None
        out.append({"type": "Feature", "id": f["element"], "geometry": geometry,
                    "properties": {"@id": f["element"], **tags}})
    return {"type": "FeatureCollection", "features": out}


def osm_change(kb) -> tuple[bytes, int]:
    """An osmChange document modifying each building whose damage or status the knowledge base gives
    otherwise than its map, and how many it modifies.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    document, modified : bytes, int
        UTF-8 XML (``<osmChange version="0.6">``), and the number of elements in its ``<modify>``.

    Raises
    ------
    ValueError
        When a changed element's source file is not at hand: a modify needs its nodes.
    """
    import osmium

    features = [f for f in map_features(kb) if f["element"].startswith(("way/", "relation/"))]
    now = osm_tags(kb, [f["iri"] for f in features])
    original = _source_tags(features)
    changed = []
    for f in features:
        new = {k: v for k, v in now[f["iri"]].items() if k in CHANGED_KEYS}
        old = original.get(f["element"])
        if not new:
            continue
        if old is None:
            raise ValueError(f"{f['element']}: its map ({f['source']}) is not at hand to take its nodes and tags from")
        if any(old.get(k) != v for k, v in new.items()):
            changed.append((f, {**old, **new}))
    root = ElementTree.Element("osmChange", version="0.6", generator="SSS")
    modify = ElementTree.SubElement(root, "modify")
    wanted = {f["element"]: (f, tags) for f, tags in changed}
    sources = {f["source"] for f, _ in changed}
    from urllib.parse import unquote, urlparse

    for source in sources:
        path = str(Path(unquote(urlparse(source).path)))
        for obj in osmium.FileProcessor(path, osmium.osm.WAY | osmium.osm.RELATION):
            element = f"{'way' if obj.is_way() else 'relation'}/{obj.id}"
            if element not in wanted:
                continue
            f, tags = wanted[element]
            node = ElementTree.SubElement(modify, "way" if obj.is_way() else "relation", id=str(obj.id),
                                          version=str(obj.version))
            if obj.is_way():
                for n in obj.nodes:
                    ElementTree.SubElement(node, "nd", ref=str(n.ref))
            else:
                for m in obj.members:
                    ElementTree.SubElement(node, "member", type={"n": "node", "w": "way", "r": "relation"}[m.type],
                                           ref=str(m.ref), role=m.role)
            for k, v in sorted(tags.items()):
                ElementTree.SubElement(node, "tag", k=k, v=v)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="utf-8", xml_declaration=True), len(modify)


__all__ = ["map_features", "osm_change", "osm_geojson"]
