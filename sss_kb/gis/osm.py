"""OpenStreetMap features as plain records: the buildings (closed ways and multipolygons tagged
``building``) and roads (ways tagged ``highway``) of an ``.osm.pbf``, ``.osm`` (or compressed) file read
with pyosmium, or of a GeoJSON export of OSM data, with their tags, element, version and geometry in
WGS 84.

No RDF here: :mod:`sss_kb.gis.mapping` makes the individuals.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

OSM_SUFFIXES = (".osm.pbf", ".pbf", ".osm", ".osm.bz2", ".osm.gz", ".osc", ".osc.gz")
GEOJSON_SUFFIXES = (".geojson", ".json")


@dataclass
class OsmFeature:
    """One OSM building or road.

    Attributes
    ----------
    element : str
        ``way/N`` or ``relation/N``.
    version : int or None
    kind : str
        ``building`` or ``road``.
    tags : dict
    wkt : str
        Its geometry in WGS 84 longitude, latitude: a (MULTI)POLYGON for a building, a LINESTRING for a road.
    """

    element: str
    version: int | None
    kind: str
    tags: dict[str, str] = field(default_factory=dict)
    wkt: str = ""

    @property
    def url(self) -> str:
        """The element on openstreetmap.org."""
        return f"https://www.openstreetmap.org/{self.element}"


def read_osm(path, *, bbox: tuple[float, float, float, float] | None = None,
             cut_off: list[str] | None = None) -> list[OsmFeature]:
    """The buildings and roads of an OSM file or a GeoJSON export, inside ``bbox`` when given.

    Parameters
    ----------
    path : str or path-like
        ``.osm.pbf``, ``.osm`` (``.bz2``, ``.gz``), or ``.geojson`` whose features carry OSM tags as
        properties and their element as ``@id`` or ``id`` (``way/123``), as osmium export and
        overpass turbo write them.
    bbox : (min lon, min lat, max lon, max lat), optional
        Keep the features whose geometry meets it.
    cut_off : list, optional
        Gets the element of each building or road whose nodes the extract cut off at its edge: it has
        no whole geometry, and is left out.

    Returns
    -------
    list of OsmFeature
        In the file's order.

    Raises
    ------
    ValueError
        A file that is missing, of another kind, or that the reader cannot parse, named.

    Examples
    --------
    >>> import tempfile, os
    >>> doc = {"type": "FeatureCollection", "features": [{"type": "Feature", "id": "way/7",
    ...        "properties": {"building": "school", "name": "Koulu"},
    ...        "geometry": {"type": "Polygon", "coordinates": [[[24.9, 60.1], [24.91, 60.1], [24.91, 60.11],
    ...                                                          [24.9, 60.1]]]}}]}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     p = os.path.join(tmp, "map.geojson")
    ...     _ = open(p, "w").write(json.dumps(doc))
    ...     [(f.element, f.kind, f.tags["name"]) for f in read_osm(p)]
    [('way/7', 'building', 'Koulu')]
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: no such file")
    name = p.name.lower()
    if name.endswith(GEOJSON_SUFFIXES):
        features = _read_geojson(p)
    elif name.endswith(OSM_SUFFIXES):
        features = _read_osm_file(p, [] if cut_off is None else cut_off)
    else:
        raise ValueError(f"{p}: not an OSM file ({', '.join(OSM_SUFFIXES)}) or a GeoJSON export "
                         f"({', '.join(GEOJSON_SUFFIXES)})")
    if bbox is not None:
        from shapely import box, from_wkt, intersects

        if not (len(bbox) == 4 and bbox[0] < bbox[2] and bbox[1] < bbox[3]):
            raise ValueError(f"a bbox is min lon, min lat, max lon, max lat, the minima first; got {bbox}")
        window = box(*bbox)
        features = [f for f in features if intersects(window, from_wkt(f.wkt))]
    return features


def _kind(tags) -> str | None:
    if "building" in tags and tags["building"] != "no":
        return "building"
    if "highway" in tags:
        return "road"
    return None


def _read_osm_file(p: Path, cut_off: list[str]) -> list[OsmFeature]:
    import osmium

    wkt = osmium.geom.WKTFactory()
    out = []
    try:
        for obj in osmium.FileProcessor(str(p)).with_areas().with_locations():
            if obj.is_area():
                tags = dict(obj.tags)
                if _kind(tags) != "building":
                    continue
                element = f"{'way' if obj.from_way() else 'relation'}/{obj.orig_id()}"
                try:
                    shape = wkt.create_multipolygon(obj)
                except (RuntimeError, osmium.InvalidLocationError):   # an outline the extract cut off
                    continue
                out.append(OsmFeature(element, obj.version or None, "building", tags, shape))
            elif obj.is_way():
                tags = dict(obj.tags)
                kind = _kind(tags)
                if kind is None or len(obj.nodes) < 2:
                    continue
                whole = all(n.location.valid() for n in obj.nodes)
                if kind == "building":   # its area came, or did not, from the area assembler above
                    if not whole and obj.is_closed():
                        cut_off.append(f"way/{obj.id}")
                    continue
                try:
                    line = wkt.create_linestring(obj)
                except (RuntimeError, osmium.InvalidLocationError):
                    cut_off.append(f"way/{obj.id}")
                    continue
                out.append(OsmFeature(f"way/{obj.id}", obj.version or None, "road", tags, line))
    except RuntimeError as exc:
        raise ValueError(f"{p}: not a readable OSM file: {exc}") from None
    return out


def _read_geojson(p: Path) -> list[OsmFeature]:
    from shapely.geometry import shape

    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{p}: not GeoJSON: {exc}") from None
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise ValueError(f"{p}: a GeoJSON FeatureCollection is needed, not {type(doc).__name__}")
    out = []
    for k, f in enumerate(doc.get("features") or []):
        props = dict(f.get("properties") or {})
        element = str(props.pop("@id", None) or f.get("id") or "")
        if "/" not in element:
            raise ValueError(f"{p}: feature {k} has no OSM element as its id (way/123)")
        tags = {str(a): str(b) for a, b in props.items() if not str(a).startswith("@") and b is not None}
        kind = _kind(tags)
        if kind is None or not f.get("geometry"):
            continue
        try:
            geometry = shape(f["geometry"])
        except (KeyError, ValueError, TypeError, AttributeError) as exc:
            raise ValueError(f"{p}: feature {k} ({element}) has a malformed geometry: {exc}") from None
        version = props.get("@version")
        out.append(OsmFeature(element, int(version) if version is not None else None, kind, tags, geometry.wkt))
    return out


__all__ = ["OsmFeature", "read_osm"]
