"""The site across scans: one individual per object, however many scans saw it.

Each scan's graph holds what that scan saw: per object an
``sss:ObjectObservation`` with the box, centroid, footprint and point count
measured then, whose ``sosa:hasFeatureOfInterest`` is the object. The object
itself lives in the site graph (:data:`~sss_kb.vocab.SITE_GRAPH`): its class,
its area class, the geometry of its latest observation, ``sss:latestObservation``
and the RCC8 relations to the other objects, all from one geometry each, so the
site's network stays consistent however the boxes of two scans differ.

A new scan's objects are matched to the site's by the overlap of their
footprints, class by class, one to one (:func:`extractors.change.footprint_iou`,
at least ``min_iou``, the total overlap largest). A match is the same individual
with one more observation; an unmatched object is a new individual; an object
the scan did not see keeps its latest observation. A scan older than an
object's latest observation adds its observation but leaves the geometry.

When a later scan shows a building lower than its latest observation, the
fraction of height lost is recorded as ``sss:heightLoss`` (the damage update
rule reads it). Losses across several scans compound, ``1 - (1 - a)(1 - b)``:
a building does not grow back. A collapsed building seldom comes out of the
later scan as one object, so for a building not matched, the later points
inside its footprint tell how high it still reaches
(:func:`extractors.change.height_loss_in_footprints`), when the points are given.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from extractors.change import footprint_iou, height_loss_in_footprints
from extractors.model import SemanticModel, SemanticObject

from .vocab import DATA, GEO, SITE_GRAPH, SSS

MIN_IOU = 0.5     # the least footprint overlap of the same object in two scans
MIN_COVER = 0.6   # a footprint this much inside another's: the same object seen in part
SLIVER = 0.5      # metres: footprints are at least this wide when compared


@dataclass(frozen=True)
class SiteObject:
    """An object of the site with the geometry of its latest observation."""

    iri: str
    area_class: str                         # "ground", "building", "vegetation" or "other"
    bbox_min: tuple[float, float, float]
    bbox_max: tuple[float, float, float]
    centroid: tuple[float, float, float]
    points: int
    footprint: str                          # the geo:asWKT literal's text
    latest: str                             # IRI of its latest observation
    time: str                               # xsd:dateTime of the scan that made it
    height_loss: float | None = None

    @property
    def height(self) -> float:
        return self.bbox_max[2] - self.bbox_min[2]


@dataclass
class Fusion:
    """A scan's objects joined to the site.

    Attributes
    ----------
    identities : dict
        The scan's object id to the IRI of the site's individual it observes.
    objects : list of SiteObject
        The site after the scan, sorted by IRI.
    matched, new, unseen : int
        The scan's objects found on the site already and those new to it (a piece of a larger object, see
        :func:`fuse`, counted with it); the site's objects it did not see.
    height_loss : dict
        IRI to the fraction of height lost, for the buildings this scan found lower.
    """

    identities: dict[int, str]
    objects: list[SiteObject]
    matched: int = 0
    new: int = 0
    unseen: int = 0
    height_loss: dict[str, float] = field(default_factory=dict)


def object_identity(digest: str, obj) -> str:
    """The IRI of an object first seen in the scan with this digest: ``data:{area class}/{digest}-{id}``."""
    return f"{DATA}{obj.area_class}/{digest}-{obj.id}"


def _when(text: str) -> dt.datetime:
    t = dt.datetime.fromisoformat(text)
    return t if t.tzinfo else t.replace(tzinfo=dt.UTC)


def _compound(old: float | None, now: float) -> float:
    return 1.0 - (1.0 - (old or 0.0)) * (1.0 - now)


def fuse(site: list[SiteObject], model, *, observations: dict[int, str], new_iris: dict[int, str], time: str,
         footprints: dict[int, str], xyz: np.ndarray | None = None, min_iou: float = MIN_IOU,
         min_cover: float = MIN_COVER, min_loss: float = 0.05) -> Fusion:
    """Join a scan's objects to the site's.

    Parameters
    ----------
    site : list of SiteObject
        The site before the scan (:func:`read_site`).
    model : SemanticModel
        What the scan's extraction found, in the site's coordinates.
    observations : dict
        Object id to the IRI of its observation in the scan's graph.
    new_iris : dict
        Object id to the IRI it gets when it is new to the site (:func:`object_identity`).
    time : str
        The scan's time, xsd:dateTime.
    footprints : dict
        Object id to its footprint's WKT literal text.
    xyz : (n, 3) array, optional
        The scan's points in the model's coordinates, to measure the buildings it found in no object.
    min_iou : float, optional
        The least footprint overlap of the same object in two scans (pairs one to one).
    min_cover : float, optional
        An object whose footprint lies this much inside a larger one's of its class in the same scan is a
        piece of it (a fragment the segmentation cut off), one individual with it. An object left unpaired
        by IoU whose footprint lies this much inside a site object's (or holds this much of it) is that object
        seen in part: a view that occlusion cut short.
    min_loss : float, optional
        Height lost below this fraction is measurement noise, not recorded.

    Returns
    -------
    fusion : Fusion

    Examples
    --------
    >>> house = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[10, 8, 9], points=900,
    ...                        centroid=[5, 4, 4])
    >>> before = SiteObject("urn:b", "building", (0, 0, 0), (10, 8, 9), (5, 4, 4), 900, "POLYGON EMPTY",
    ...                     "urn:obs-0", "2026-01-01T10:00:00+00:00")
    >>> lower = replace(house, bbox_min=[0.4, 0, 0], bbox_max=[10, 8.2, 3])
    >>> f = fuse([before], SemanticModel("tuesday", [lower]), observations={0: "urn:obs-1"},
    ...          new_iris={0: "urn:new"}, time="2026-01-02T10:00:00+00:00", footprints={0: "POLYGON EMPTY"})
    >>> f.identities, f.matched, f.new, round(f.height_loss["urn:b"], 2)
    ({0: 'urn:b'}, 1, 0, 0.67)
    """
    when = _when(time)
    by_iri = {o.iri: o for o in site}
    identities: dict[int, str] = {}
    losses: dict[str, float] = {}
    views: dict[str, list] = {}          # site IRI to this scan's objects that observe it
    new = 0
    for area_class in sorted({o.area_class for o in model.objects}):
        parent = _pieces([o for o in model.objects if o.area_class == area_class], min_cover)
        ours = [o for o in model.objects if o.area_class == area_class and parent[o.id] == o.id]
        theirs = [o for o in site if o.area_class == area_class]
        same = _same_objects(theirs, ours, min_iou, min_cover) if theirs else {}
        for obj in ours:
            parts = [o for o in model.objects if o.area_class == area_class and parent[o.id] == obj.id]
            known = same.get(obj.id)
            if known is None:
                iri = new_iris[obj.id]
                by_iri[iri] = _observed(parts, observations, time, footprints, iri)
                new += 1
            else:
                iri = known.iri
                views.setdefault(iri, []).extend(parts)
            identities.update({o.id: iri for o in parts})
    for iri, objs in views.items():
        known = by_iri[iri]
        if when < _when(known.time):   # an older scan: more observations, the geometry stays
            continue
        observed = _observed(objs, observations, time, footprints, iri)
        total = known.height_loss
        loss = _loss(known.height, observed.height)
        if known.area_class == "building" and loss >= min_loss:
            total = losses[iri] = _compound(known.height_loss, loss)
        by_iri[iri] = replace(observed, height_loss=total)
    unseen = [o for o in site if o.iri not in views]
    if xyz is not None and len(xyz):
        later = [o for o in unseen if o.area_class == "building" and when >= _when(o.time)]
        measured = height_loss_in_footprints(_as_model(later), xyz)
        for k, loss in measured.items():
            o = later[k]
            if loss >= min_loss:
                losses[o.iri] = _compound(o.height_loss, loss)
                by_iri[o.iri] = replace(o, height_loss=losses[o.iri])
    objects = sorted(by_iri.values(), key=lambda o: o.iri)
    return Fusion(identities=identities, objects=objects, matched=len(model.objects) - new, new=new,
                  unseen=len(unseen), height_loss=losses)


def _pieces(objs: list, min_cover: float) -> dict[int, int]:
    """Each object's id to that of the larger object of its scan it is a piece of (its own when none).

    A segment whose footprint lies at least ``min_cover`` inside a larger one's of the same class is a
    fragment of it: a wall strip, a chimney, a branch cut off by the segmentation.
    """
    objs = sorted(objs, key=lambda o: -o.points)
    parent = {o.id: o.id for o in objs}
    if len(objs) < 2:
        return parent
    lo, hi = _flat(objs)
    cover = _inside(lo, hi, lo, hi)   # row k: how much of k lies inside each other one (a wall strip at its edge)
    inter = cover * np.prod(hi - lo, axis=1)[:, None]
    for k in range(1, len(objs)):
        inside = [m for m in range(k) if parent[objs[m].id] == objs[m].id and cover[k, m] >= min_cover]
        if inside:
            parent[objs[k].id] = objs[max(inside, key=lambda m: inter[k, m])].id
    return parent


def _same_objects(theirs: list[SiteObject], ours: list, min_iou: float, min_cover: float) -> dict[int, SiteObject]:
    """The scan's object id to the site object it is.

    First one to one by footprint IoU, the total overlap largest; then each object left over joins the site
    object it overlaps most, when either footprint lies at least ``min_cover`` inside the other.
    """
    a0, a1 = _flat(theirs)
    b0, b1 = _flat(ours)
    iou = footprint_iou(a0, a1, b0, b1)
    rows, cols = linear_sum_assignment(-iou)
    out = {ours[j].id: theirs[i] for i, j in zip(rows, cols, strict=True) if iou[i, j] >= min_iou}
    inter = np.prod(np.clip(np.minimum(a1[:, None], b1[None]) - np.maximum(a0[:, None], b0[None]), 0, None), axis=2)
    cover = np.maximum(_inside(b0, b1, a0, a1).T, _inside(a0, a1, b0, b1))   # either way round
    for j, obj in enumerate(ours):
        if obj.id not in out and cover[:, j].max() >= min_cover:
            out[obj.id] = theirs[int(np.argmax(np.where(cover[:, j] >= min_cover, inter[:, j], -1)))]
    return out


def _inside(lo: np.ndarray, hi: np.ndarray, lo2: np.ndarray, hi2: np.ndarray) -> np.ndarray:
    """(m, n): the share of footprint k of the first set inside footprint l of the second, grown by a sliver."""
    inter = np.prod(np.clip(np.minimum(hi[:, None], hi2[None] + SLIVER) - np.maximum(lo[:, None], lo2[None] - SLIVER),
                            0, None), axis=2)
    return inter / np.prod(hi - lo, axis=1)[:, None]


def _flat(objects) -> tuple[np.ndarray, np.ndarray]:
    """Footprint corners, widened to at least ``SLIVER`` so that a wall seen edge-on has an area."""
    lo = np.array([o.bbox_min[:2] for o in objects], dtype=float)
    hi = np.array([o.bbox_max[:2] for o in objects], dtype=float)
    pad = np.clip(SLIVER - (hi - lo), 0, None) / 2
    return lo - pad, hi + pad


def _observed(objs: list, observations: dict[int, str], time: str, footprints: dict[int, str],
              iri: str) -> SiteObject:
    """An object as one scan saw it, in one object of the scan or in several pieces (their union)."""
    lo = np.min([o.bbox_min for o in objs], axis=0)
    hi = np.max([o.bbox_max for o in objs], axis=0)
    points = np.array([o.points for o in objs], dtype=float)
    centroid = (np.array([o.centroid for o in objs], dtype=float) * points[:, None]).sum(axis=0) / max(points.sum(), 1)
    main = max(objs, key=lambda o: o.points)
    footprint = footprints[main.id] if len(objs) == 1 else _box_wkt(footprints[main.id], lo, hi)
    return SiteObject(iri=iri, area_class=main.area_class, bbox_min=tuple(map(float, lo)),
                      bbox_max=tuple(map(float, hi)), centroid=tuple(map(float, centroid)), points=int(points.sum()),
                      footprint=footprint, latest=observations[main.id], time=time)


def _box_wkt(like: str, lo, hi) -> str:
    """The axis-aligned outline of ``lo``-``hi`` as WKT, in the CRS that the literal ``like`` names."""
    from .mapping import wkt_number  # mapping writes the site, so it is imported late

    crs = like[:like.index(">") + 1] + " " if like.startswith("<") else ""
    corners = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]), (lo[0], lo[1])]
    return crs + "POLYGON((" + ", ".join(f"{wkt_number(x)} {wkt_number(y)}" for x, y in corners) + "))"


def _loss(before: float, after: float) -> float:
    return 0.0 if before <= 0 else float(max(0.0, min(1.0, (before - after) / before)))


def _as_model(objects: list[SiteObject]) -> SemanticModel:
    """Site objects as a model whose object ids are their positions in ``objects``."""
    return SemanticModel(source="site", objects=[
        SemanticObject(id=k, area_class=o.area_class, bbox_min=list(o.bbox_min), bbox_max=list(o.bbox_max),
                       points=o.points, centroid=list(o.centroid)) for k, o in enumerate(objects)])


_SITE_QUERY = f"""
PREFIX sss: <{SSS}>
PREFIX geo: <{GEO}>
SELECT ?o ?area ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 ?cx ?cy ?cz ?n ?wkt ?obs ?time ?loss WHERE {{
  GRAPH <{SITE_GRAPH}> {{
    ?o sss:hasAreaClass ?area ; sss:pointCount ?n ; sss:latestObservation ?obs ;
       sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ; sss:maxZ ?z1 ] ;
       sss:hasCentroid [ sss:x ?cx ; sss:y ?cy ; sss:z ?cz ] ;
       geo:hasGeometry [ geo:asWKT ?wkt ] .
    OPTIONAL {{ ?o sss:heightLoss ?loss }}
  }}
  ?obs sss:extractedFrom [ sss:scanTime ?time ] .
}}"""

AREA_OF_INDIVIDUAL = {"GroundArea": "ground", "BuildingArea": "building", "VegetationArea": "vegetation",
                      "OtherArea": "other"}


def read_site(kb) -> list[SiteObject]:
    """The site's objects as the knowledge base holds them, sorted by IRI."""
    out = []
    for row in kb.query(_SITE_QUERY):
        num = [float(row[k].value) for k in ("x0", "y0", "z0", "x1", "y1", "z1", "cx", "cy", "cz")]
        area = AREA_OF_INDIVIDUAL[row["area"].value.removeprefix(str(SSS))]
        loss = row["loss"]
        out.append(SiteObject(iri=row["o"].value, area_class=area, bbox_min=tuple(num[0:3]),
                              bbox_max=tuple(num[3:6]), centroid=tuple(num[6:9]), points=int(row["n"].value),
                              footprint=row["wkt"].value, latest=row["obs"].value, time=row["time"].value,
                              height_loss=None if loss is None else float(loss.value)))
    return sorted(out, key=lambda o: o.iri)


__all__ = ["MIN_IOU", "Fusion", "SiteObject", "fuse", "object_identity", "read_site"]
