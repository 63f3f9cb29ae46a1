"""The OpenStreetMap map that belongs to a synthetic scene, as a mapper would have drawn it before the
disaster: each building's footprint with its use, levels, name and address, in OSM XML.

The map is not the scene. Some buildings are drawn a metre or two off (``shifted``), as imagery that
is not quite aligned leaves them; ``missing`` buildings were never mapped; ``phantom`` map buildings
were never built (or were torn down before), on free ground. The truth returned says which, so that
matching a scan against the map can be scored. Coordinates: the scene's world metres (local plus
:data:`~extractors.synthetic.scene.WORLD_OFFSET`) taken as UTM zone 33 north (:data:`SCENE_CRS`), a
place in central Europe.
"""

from __future__ import annotations

from xml.etree import ElementTree

import numpy as np

from .scene import WORLD_OFFSET, Scene

SCENE_CRS = "EPSG:32633"
# the scene's uses (extractors.synthetic.buildings.USES) as OSM tags
OSM_TAGS_OF_USE = {"residential": {"building": "residential"}, "school": {"building": "school", "amenity": "school"},
                   "office": {"building": "office"}, "church": {"building": "church"},
                   "hospital": {"building": "hospital", "amenity": "hospital"},
                   "commercial": {"building": "commercial"}}


def scene_osm_map(scene: Scene, *, seed: int = 0, shifted: int = 3, max_shift: float = 2.0, missing: int = 1,
                  phantom: int = 1) -> tuple[bytes, dict]:
    """The scene's map as OSM XML, and the truth of how it differs from the scene.

    Parameters
    ----------
    scene : Scene
    seed : int, optional
        Seed of which buildings are shifted, missing, and where the phantoms stand.
    shifted : int, optional
        Buildings drawn off by 1 m to ``max_shift`` in a random direction.
    max_shift : float, optional
        Largest shift, m.
    missing : int, optional
        Buildings left off the map.
    phantom : int, optional
        Map buildings that stand on free ground in the scene.

    Returns
    -------
    xml : bytes
        An ``<osm version="0.6">`` document: nodes, and one closed way per building.
    truth : dict
        ``crs``, ``buildings`` (scene instance to its ``way`` id and ``shift`` [dx, dy] in m), ``missing``
        (instances) and ``phantom`` (way ids).

    Examples
    --------
    >>> from extractors.synthetic import build_scene
    >>> xml, truth = scene_osm_map(build_scene(0, size=90.0))
    >>> len(truth["missing"]), len(truth["phantom"]), xml[:38]
    (1, 1, b"<?xml version='1.0' encoding='utf-8'?>")
    """
    import pyproj

    rng = np.random.default_rng((seed, 7))
    buildings = [o for o in scene.objects if o.kind == "building"]
    if len(buildings) < shifted + missing + 1:
        raise ValueError(f"the scene has {len(buildings)} buildings: too few to shift {shifted} and leave out "
                         f"{missing}")
    order = rng.permutation(len(buildings))
    gone = {buildings[k].instance for k in order[:missing]}
    moved = {buildings[k].instance for k in order[missing:missing + shifted]}
    to_lonlat = pyproj.Transformer.from_crs(SCENE_CRS, "EPSG:4326", always_xy=True).transform
    root = ElementTree.Element("osm", version="0.6", generator="SSS synthetic scene")
    ways: list[ElementTree.Element] = []
    node_id = way_id = 0
    truth = {"crs": SCENE_CRS, "buildings": {}, "missing": sorted(gone), "phantom": []}

    def draw(x0, y0, x1, y1, tags) -> int:
        nonlocal node_id, way_id
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        refs = []
        for x, y in corners:
            node_id += 1
            lon, lat = to_lonlat(x + WORLD_OFFSET[0], y + WORLD_OFFSET[1])
            ElementTree.SubElement(root, "node", id=str(node_id), version="1", lat=f"{lat:.8f}", lon=f"{lon:.8f}")
            refs.append(node_id)
        way_id += 1
        way = ElementTree.Element("way", id=str(way_id), version="1")
        for ref in [*refs, refs[0]]:
            ElementTree.SubElement(way, "nd", ref=str(ref))
        for k, v in tags.items():
            ElementTree.SubElement(way, "tag", k=k, v=str(v))
        ways.append(way)
        return way_id

    for number, o in enumerate(buildings, start=1):
        if o.instance in gone:
            continue
        shift = [0.0, 0.0]
        if o.instance in moved:
            angle, length = rng.uniform(0, 2 * np.pi), rng.uniform(1.0, max_shift)
            shift = [round(length * np.cos(angle), 3), round(length * np.sin(angle), 3)]
        tags = {**OSM_TAGS_OF_USE.get(o.use, {"building": "yes"}), "name": f"Building {number}",
                "addr:street": "Synthetic Street", "addr:housenumber": number}
        if o.levels:
            tags["building:levels"] = o.levels
        (x0, y0), (x1, y1) = o.bbox_min[:2], o.bbox_max[:2]
        way = draw(x0 + shift[0], y0 + shift[1], x1 + shift[0], y1 + shift[1], tags)
        truth["buildings"][o.instance] = {"way": way, "shift": shift}
    taken = [(o.bbox_min[0], o.bbox_min[1], o.bbox_max[0], o.bbox_max[1]) for o in scene.objects if o.kind != "ground"]
    for k in range(phantom):
        for _ in range(10_000):
            w, d = rng.uniform(8, 14), rng.uniform(8, 12)
            x0, y0 = rng.uniform(5, scene.size - w - 5, 2)
            if all(x0 + w + 5 < a or x0 - 5 > c or y0 + d + 5 < b or y0 - 5 > e for a, b, c, e in taken):
                break
        else:
            raise ValueError("no free ground for a phantom building in the scene")
        taken.append((x0, y0, x0 + w, y0 + d))
        truth["phantom"].append(draw(x0, y0, x0 + w, y0 + d, {"building": "yes", "name": f"Demolished {k + 1}"}))
    root.extend(ways)   # OSM files hold their nodes before their ways
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="utf-8", xml_declaration=True), truth


__all__ = ["OSM_TAGS_OF_USE", "SCENE_CRS", "scene_osm_map"]
