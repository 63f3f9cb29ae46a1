"""The site across scans: one individual per object, however many scans saw it.

Each scan's graph holds what that scan saw: per object an
``sss:ObjectObservation`` with the box, centroid, footprint and point count
measured then, whose ``sosa:hasFeatureOfInterest`` is the object. The object
itself lives in the site graph (:data:`~sss_kb.vocab.SITE_GRAPH`): its class,
its area class, the geometry of its latest observation, ``sss:latestObservation``
and the RCC8 relations to the other objects, all from one geometry each, so the
site's network stays consistent however the boxes of two scans differ.

A new scan's objects are matched to the site's by the overlap of their
footprints, class by class, one to one (IoU at least ``min_iou``, the total
overlap largest). A match is the same individual
with one more observation; an unmatched object is a new individual; an object
the scan did not see keeps its latest observation. A scan older than an
object's latest observation adds its observation but leaves the geometry.

When a later scan shows a building lower than its latest observation, the
fraction of height lost is recorded as ``sss:heightLoss`` (the damage update
rule reads it). Losses across several scans compound, ``1 - (1 - a)(1 - b)``:
a building does not grow back. A collapsed building seldom comes out of the
later scan as one object of its own: its rubble may be joined to a neighbour,
or cut into pieces. So the later points inside its footprint tell how high it
still reaches too (:func:`extractors.change.height_loss_in_footprints`), when
the points are given, and the larger of the two losses counts.

A building's damage state estimated from a scan's geometry (:mod:`extractors.damage`) is recorded as
``sss:estimatedDamageLevel``, the least level the state spans (intact: none; damaged: medium;
collapsed: collapsed), the most severe that any of its observations showed: the damage update rule
raises it with the height lost, and a team's own statement overrules both.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from extractors.change import height_loss, height_loss_in_footprints
from extractors.model import DAMAGE_STATES, SemanticModel, SemanticObject

from .qstrr.geometry import footprints_meeting
from .vocab import CLASS_OF_KIND, DATA, GEO, SITE_GRAPH, SSS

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
    damage: str | None = None               # the most severe state its observations' geometry showed
    kind: str | None = None                 # its finer kind (extractors.kinds), from its latest observation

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
         footprints: dict[int, str], crs: str | None = None, xyz: np.ndarray | None = None,
         min_iou: float = MIN_IOU, min_cover: float = MIN_COVER, min_loss: float = 0.05) -> Fusion:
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
    crs : str, optional
        The CRS IRI of the footprint of an object seen in several pieces (their union's box); the local
        frame's when None.
    xyz : (n, 3) array, optional
        The scan's points in the model's coordinates, to measure each building inside its footprint.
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
        members = [o for o in model.objects if o.area_class == area_class]
        parent = _pieces(members, min_cover)
        pieces: dict[int, list] = {}
        for o in members:
            pieces.setdefault(parent[o.id], []).append(o)
        ours = [o for o in members if parent[o.id] == o.id]
        theirs = [o for o in site if o.area_class == area_class]
        same = _same_objects(theirs, ours, min_iou, min_cover) if theirs else {}
        for obj in ours:
            parts = pieces[obj.id]
            known = same.get(obj.id)
            if known is None:
                iri = new_iris[obj.id]
                by_iri[iri] = _observed(parts, observations, time, footprints, iri, crs)
                new += 1
            else:
                iri = known.iri
                views.setdefault(iri, []).extend(parts)
            identities.update({o.id: iri for o in parts})
    # the later points inside each building's footprint: a building whose rubble the segmentation
    # joined to a neighbour is matched to an object as high as the neighbour
    later = [o for o in site if o.area_class == "building" and when >= _when(o.time)]
    in_footprint = {}
    if xyz is not None and len(xyz) and later:
        in_footprint = {later[k].iri: loss for k, loss in height_loss_in_footprints(_as_model(later), xyz).items()}
    for iri, objs in views.items():
        known = by_iri[iri]
        damage = worst_damage([known.damage, *(o.damage and o.damage["state"] for o in objs)])
        if when < _when(known.time):   # an older scan: more observations, the geometry stays
            by_iri[iri] = replace(known, damage=damage)
            continue
        observed = _observed(objs, observations, time, footprints, iri, crs)
        total = known.height_loss
        loss = max(height_loss(known.height, observed.height), in_footprint.get(iri, 0.0))
        if known.area_class == "building" and loss >= min_loss:
            total = losses[iri] = _compound(known.height_loss, loss)
        by_iri[iri] = replace(observed, height_loss=total, damage=damage)
    unseen = [o for o in site if o.iri not in views]
    for o in unseen:
        loss = in_footprint.get(o.iri, 0.0)
        if loss >= min_loss:
            losses[o.iri] = _compound(o.height_loss, loss)
            by_iri[o.iri] = replace(o, height_loss=losses[o.iri])
    objects = sorted(by_iri.values(), key=lambda o: o.iri)
    return Fusion(identities=identities, objects=objects, matched=len(model.objects) - new, new=new,
                  unseen=len(unseen), height_loss=losses)


def worst_damage(states) -> str | None:
    """The most severe of damage states (None among them ignored): damage a scan saw stays, as rubble does.

    >>> worst_damage([None, "intact", "collapsed", "damaged"]), worst_damage([None])
    ('collapsed', None)
    """
    seen = [s for s in states if s is not None]
    return max(seen, key=DAMAGE_STATES.index) if seen else None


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
    k, m = _meeting(lo, hi, lo, hi)
    keep = m < k                                  # only a larger object can hold a piece
    k, m = k[keep], m[keep]
    inter = _overlap(lo[k], hi[k], lo[m] - SLIVER, hi[m] + SLIVER)   # a wall strip just outside counts
    cover = inter / np.prod(hi[k] - lo[k], axis=1)
    held: dict[int, list] = {}
    for a, b, c, v in zip(k.tolist(), m.tolist(), cover.tolist(), inter.tolist(), strict=True):
        if c >= min_cover:
            held.setdefault(a, []).append((v, b))
    for a in range(1, len(objs)):
        inside = [(v, b) for v, b in held.get(a, ()) if parent[objs[b].id] == objs[b].id]
        if inside:
            parent[objs[a].id] = objs[max(inside)[1]].id
    return parent


def _same_objects(theirs: list[SiteObject], ours: list, min_iou: float, min_cover: float) -> dict[int, SiteObject]:
    """The scan's object id to the site object it is.

    First one to one by footprint IoU (at least ``min_iou``), the total overlap largest; then each object left
    over joins the site object it overlaps most, when either footprint lies at least ``min_cover`` inside the
    other. Only footprints that meet are compared (an R-tree), so a site of many thousand buildings costs
    what its neighbours do, not the square of its size.
    """
    a0, a1 = _flat(theirs)
    b0, b1 = _flat(ours)
    i, j = _meeting(a0, a1, b0, b1)
    inter = _overlap(a0[i], a1[i], b0[j], b1[j])
    area_a, area_b = np.prod(a1 - a0, axis=1), np.prod(b1 - b0, axis=1)
    iou = inter / (area_a[i] + area_b[j] - inter)
    out = {ours[c].id: theirs[r] for r, c in _assignment(i, j, iou, min_iou, len(theirs))}
    cover = np.maximum(_overlap(b0[j], b1[j], a0[i] - SLIVER, a1[i] + SLIVER) / area_b[j],
                       _overlap(a0[i], a1[i], b0[j] - SLIVER, b1[j] + SLIVER) / area_a[i])   # either way round
    best: dict[int, tuple[float, int]] = {}
    for r, c, v, cv in zip(i.tolist(), j.tolist(), inter.tolist(), cover.tolist(), strict=True):
        if cv >= min_cover and ours[c].id not in out and (c not in best or v > best[c][0]):
            best[c] = (v, r)
    out.update({ours[c].id: theirs[r] for c, (_, r) in best.items()})
    return out


def _assignment(i: np.ndarray, j: np.ndarray, iou: np.ndarray, min_iou: float, n_rows: int):
    """One-to-one pairs (row, column) of IoU at least ``min_iou``, the total largest, solved per connected group."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ok = iou >= min_iou
    i, j, iou = i[ok], j[ok], iou[ok]
    if not len(i):
        return []
    cols, jj = np.unique(j, return_inverse=True)
    n = n_rows + len(cols)
    _, label = connected_components(coo_matrix((np.ones(len(i)), (i, jj + n_rows)), shape=(n, n)), directed=False)
    order = np.argsort(label[i], kind="stable")
    groups = np.split(order, np.flatnonzero(np.diff(label[i][order])) + 1)   # each group's pairs, in one pass
    out = []
    for sel in groups:
        if len(sel) == 1:   # most buildings: one candidate, nothing to solve
            out.append((int(i[sel[0]]), int(j[sel[0]])))
            continue
        rows, r_idx = np.unique(i[sel], return_inverse=True)
        cs, c_idx = np.unique(j[sel], return_inverse=True)
        m = np.zeros((len(rows), len(cs)))
        m[r_idx, c_idx] = iou[sel]
        for r, c in zip(*linear_sum_assignment(-m), strict=True):
            if m[r, c] >= min_iou:
                out.append((int(rows[r]), int(cs[c])))
    return out


def _meeting(lo: np.ndarray, hi: np.ndarray, lo2: np.ndarray, hi2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (k, l) of footprints of the two sets that meet once the first is grown by a sliver."""
    return footprints_meeting(lo - SLIVER, hi + SLIVER, lo2, hi2)


def _overlap(lo: np.ndarray, hi: np.ndarray, lo2: np.ndarray, hi2: np.ndarray) -> np.ndarray:
    """The area two rows of boxes share, row by row."""
    return np.prod(np.clip(np.minimum(hi, hi2) - np.maximum(lo, lo2), 0, None), axis=1)


def _flat(objects) -> tuple[np.ndarray, np.ndarray]:
    """Footprint corners, widened to at least ``SLIVER`` so that a wall seen edge-on has an area."""
    lo = np.array([o.bbox_min[:2] for o in objects], dtype=float)
    hi = np.array([o.bbox_max[:2] for o in objects], dtype=float)
    pad = np.clip(SLIVER - (hi - lo), 0, None) / 2
    return lo - pad, hi + pad


def _observed(objs: list, observations: dict[int, str], time: str, footprints: dict[int, str],
              iri: str, crs: str | None) -> SiteObject:
    """An object as one scan saw it, in one object of the scan or in several pieces (their union)."""
    main = max(objs, key=lambda o: o.points)
    if len(objs) == 1:   # most objects: no union to take, and numpy would cost more than the object
        lo, hi, centroid, points = main.bbox_min, main.bbox_max, main.centroid, main.points
        footprint = footprints[main.id]
    else:
        lo = np.min([o.bbox_min for o in objs], axis=0)
        hi = np.max([o.bbox_max for o in objs], axis=0)
        counts = np.array([o.points for o in objs], dtype=float)
        centroid = (np.array([o.centroid for o in objs], dtype=float) * counts[:, None]).sum(axis=0) / max(
            counts.sum(), 1)
        points, footprint = counts.sum(), _box_wkt(lo, hi, crs)
    # the main piece's estimate: a fragment's few points tell little about the building
    damage = main.damage["state"] if main.damage else None
    return SiteObject(iri=iri, area_class=main.area_class, bbox_min=tuple(map(float, lo)),
                      bbox_max=tuple(map(float, hi)), centroid=tuple(map(float, centroid)), points=int(points),
                      footprint=footprint, latest=observations[main.id], time=time, damage=damage,
                      kind=main.kind)


def _box_wkt(lo, hi, crs: str | None) -> str:
    """The axis-aligned outline of ``lo``-``hi`` as a WKT literal's text (:func:`~sss_kb.mapping.footprint_wkt`)."""
    from .mapping import footprint_wkt  # mapping writes the site, so it is imported late

    box = SemanticObject(id=-1, area_class="other", bbox_min=list(lo), bbox_max=list(hi), points=0,
                         centroid=list((np.asarray(lo) + np.asarray(hi)) / 2))
    return footprint_wkt(box, crs) if crs else footprint_wkt(box)


def _as_model(objects: list[SiteObject]) -> SemanticModel:
    """Site objects as a model whose object ids are their positions in ``objects``."""
    return SemanticModel(source="site", objects=[
        SemanticObject(id=k, area_class=o.area_class, bbox_min=list(o.bbox_min), bbox_max=list(o.bbox_max),
                       points=o.points, centroid=list(o.centroid)) for k, o in enumerate(objects)])


KIND_OF_CLASS = {c: k for k, c in CLASS_OF_KIND.items()}

_SITE_QUERY = f"""
PREFIX sss: <{SSS}>
PREFIX geo: <{GEO}>
SELECT ?o ?area ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 ?cx ?cy ?cz ?n ?wkt ?obs ?loss ?damage ?kind WHERE {{
  GRAPH <{SITE_GRAPH}> {{
    ?o sss:hasAreaClass ?area ; sss:pointCount ?n ; sss:latestObservation ?obs ;
       sss:hasBoundingBox ?box ; sss:hasCentroid ?c ; geo:hasGeometry ?g .
    ?box sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ; sss:maxZ ?z1 .
    ?c sss:x ?cx ; sss:y ?cy ; sss:z ?cz .
    ?g geo:asWKT ?wkt .
    OPTIONAL {{ ?o sss:heightLoss ?loss }}
    OPTIONAL {{ ?o sss:estimatedDamageLevel ?damage }}
    OPTIONAL {{ ?o a ?kind . VALUES ?kind {{ {" ".join(f"sss:{c}" for c in CLASS_OF_KIND.values())} }} }}
  }}
}}"""

# when each observation was made: its scan's time, in the scan's graph
_OBSERVATION_TIMES = f"""
PREFIX sss: <{SSS}>
SELECT ?obs ?time WHERE {{
  GRAPH ?g {{ ?obs a sss:ObjectObservation ; sss:extractedFrom ?scan . ?scan sss:scanTime ?time }}
}}"""

# a damage state is recorded as the least level it spans: intact (none or light), damaged (medium or heavy)
LEVEL_OF_STATE = {"intact": "NoDamage", "damaged": "MediumDamage", "collapsed": "Collapsed"}
STATE_OF_LEVEL = {level: state for state, level in LEVEL_OF_STATE.items()}

AREA_OF_INDIVIDUAL = {"GroundArea": "ground", "BuildingArea": "building", "VegetationArea": "vegetation",
                      "OtherArea": "other"}


def read_site(kb) -> list[SiteObject]:
    """The site's objects as the knowledge base holds them, sorted by IRI."""
    times = {row["obs"].value: row["time"].value for row in kb.query(_OBSERVATION_TIMES, union=False)}
    out = []
    for row in kb.query(_SITE_QUERY, union=False):
        num = [float(row[k].value) for k in ("x0", "y0", "z0", "x1", "y1", "z1", "cx", "cy", "cz")]
        area = AREA_OF_INDIVIDUAL[row["area"].value.removeprefix(str(SSS))]
        loss, damage, kind = row["loss"], row["damage"], row["kind"]
        out.append(SiteObject(iri=row["o"].value, area_class=area, bbox_min=tuple(num[0:3]),
                              bbox_max=tuple(num[3:6]), centroid=tuple(num[6:9]), points=int(row["n"].value),
                              footprint=row["wkt"].value, latest=row["obs"].value, time=times[row["obs"].value],
                              height_loss=None if loss is None else float(loss.value),
                              damage=None if damage is None else STATE_OF_LEVEL.get(
                                  damage.value.removeprefix(str(SSS))),
                              kind=None if kind is None else KIND_OF_CLASS[kind.value.removeprefix(str(SSS))]))
    return sorted(out, key=lambda o: o.iri)


__all__ = ["LEVEL_OF_STATE", "MIN_IOU", "Fusion", "SiteObject", "fuse", "object_identity", "read_site", "worst_damage"]
