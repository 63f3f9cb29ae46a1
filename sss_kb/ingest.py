"""Ingest a scan: a point cloud (extracted here) or a saved semantic model into the knowledge base.

One scan is one named graph (:func:`~sss_kb.mapping.scan_graph`) holding what
it observed; the site graph holds each object once across scans
(:mod:`sss_kb.site`). Both are written in one Oxigraph transaction with the
scan's PROV-O record: an ingest commits entirely or not at all, so a process
killed halfway leaves the knowledge base as it was. The graph's name derives
from what the extraction found, so ingesting the same scan again replaces its
graph with the same individuals instead of adding a second copy.
"""

from __future__ import annotations

import time as _time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .mapping import class_counts, crs_iri, footprint_wkt, map_model, map_site, scan_base, scan_digest
from .site import MIN_IOU, fuse, object_identity, read_site
from .spatial_relations import object_iri
from .store.provenance import now
from .vocab import SITE_GRAPH, SSS


@dataclass
class IngestReport:
    """What one ingest added.

    Attributes
    ----------
    graph, scan : str
        The scan's named graph and its ``sss:Scan`` individual.
    triples : int
        Triples in the graph, the PROV-O record not counted.
    counts : dict
        Objects per area class, cells per space status and ``relations`` (RCC8 facts, one way each).
    classes : Counter
        Individuals per SSS class.
    replaced : bool
        True when the same scan was there already and its graph was replaced.
    identities : dict
        Each object id of the scan to the IRI of the site's object it observes.
    site : dict
        ``matched`` (objects seen before), ``new``, ``unseen`` (the site's objects this scan did not see) and
        ``height_loss`` (object IRI to the fraction of height it lost, for the buildings found lower).
    seconds : dict
        ``extract`` (when a cloud was given), ``map`` and ``store``.
    profile : dict or None
        The profile the extraction ran with and why (``model.stats["profile"]``); None for a model
        that records none.
    """

    graph: str
    scan: str
    triples: int
    counts: dict
    classes: Counter
    replaced: bool
    identities: dict[int, str] = field(default_factory=dict)
    site: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)
    profile: dict | None = None

    def text(self) -> str:
        """The report as the lines ``sss ingest`` prints."""
        verb = "replaced" if self.replaced else "added"
        lines = [f"{verb} scan <{self.scan}> in graph <{self.graph}>: {self.triples} triples",
                 "  objects: " + ", ".join(f"{k} {v}" for k, v in self.counts["objects"].items()),
                 "  space cells: " + ", ".join(f"{k} {v}" for k, v in self.counts["space_cells"].items()),
                 f"  RCC8 relations in the scan: {self.counts['relations']} (stored both ways; DC implied elsewhere)",
                 "  individuals: " + ", ".join(f"sss:{k} {v}" for k, v in sorted(self.classes.items())),
                 f"  site: {self.site['matched']} objects seen before, {self.site['new']} new, "
                 f"{self.site['unseen']} not seen in this scan"]
        lines += [f"  height lost: <{iri}> {loss:.0%}" for iri, loss in sorted(self.site["height_loss"].items())]
        lines.append("  seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in self.seconds.items()))
        return "\n".join(lines)


def ingest_model(kb, model, *, time: str | None = None, robot: str | None = None, scanner: str | None = None,
                 robots=(), graph: str | None = None, xyz=None, min_iou: float = MIN_IOU,
                 seconds: dict | None = None) -> IngestReport:
    """Map a semantic model to RDF and store it as one ingest, its objects joined to the site's.

    Parameters
    ----------
    kb : KnowledgeBase
        The store to write to.
    model : SemanticModel
        What the extraction found.
    time : str, optional
        When the scan was made (xsd:dateTime); the time of the ingest when None.
    robot, scanner : str, optional
        IRIs of the robot and its scanner, recorded on the scan and in the PROV-O record.
    robots : tuple of Robot, optional
        Robots on the site as boxes, related to the objects and cells by RCC8.
    graph : str, optional
        The named graph to write to, in place of the scan's own; it may hold only this same scan already.
    xyz : (n, 3) array, optional
        The scan's points in the model's coordinates: how high they reach inside the footprint of a building
        this scan found in no object tells the height it lost (:mod:`sss_kb.site`).
    min_iou : float, optional
        The least footprint overlap of the same object in two scans.
    seconds : dict, optional
        Earlier stages' times to report beside ``map`` and ``store``.

    Returns
    -------
    report : IngestReport

    Examples
    --------
    >>> from extractors.model import SemanticModel, SemanticObject
    >>> from sss_kb.store import KnowledgeBase
    >>> kb = KnowledgeBase()
    >>> hut = SemanticObject(id=0, area_class="building", bbox_min=[0, 0, 0], bbox_max=[6, 4, 3], points=800,
    ...                      centroid=[3, 2, 1.5])
    >>> first = ingest_model(kb, SemanticModel(source="scan.las", objects=[hut]), time="2026-01-01T10:00:00Z")
    >>> again = ingest_model(kb, SemanticModel(source="scan.las", objects=[hut]), time="2026-01-01T10:00:00Z")
    >>> first.classes["Building"], again.replaced, again.graph == first.graph, len(kb.ingests())
    (1, True, True, 1)
    >>> moved = SemanticObject(id=4, area_class="building", bbox_min=[0.2, 0, 0], bbox_max=[6, 4.1, 3], points=700,
    ...                        centroid=[3, 2, 1.5])
    >>> later = ingest_model(kb, SemanticModel(source="scan-2.las", objects=[moved]), time="2026-01-01T12:00:00Z")
    >>> later.site["matched"], later.site["new"], later.classes["Building"]
    (1, 0, 1)
    """
    seconds = dict(seconds or {})
    t0 = _time.perf_counter()
    time = _date_time(time) if time else now()
    digest = scan_digest(model)
    crs = crs_iri(model.crs_wkt)
    base = scan_base(digest)
    footprints = {o.id: footprint_wkt(o, crs) for o in model.objects}
    fusion = fuse(read_site(kb), model, observations={o.id: object_iri(base, o) for o in model.objects},
                  new_iris={o.id: object_identity(digest, o) for o in model.objects}, time=time,
                  footprints=footprints, crs=crs, xyz=xyz, min_iou=min_iou)
    mapped = map_model(model, time=time, robot=robot, scanner=scanner, robots=robots, identities=fusion.identities,
                       digest=digest, footprints=footprints)
    site = map_site(fusion.objects)
    seconds["map"] = _time.perf_counter() - t0
    t0 = _time.perf_counter()
    graph = graph or mapped.graph
    # the same scan again replaces its graph; a graph holding anything else is refused, never overwritten
    replaced = kb.holds_data(graph) and _holds_scan(kb, graph, mapped.scan)
    result = kb.ingest_lines(mapped.lines, source=mapped.scan, graph=graph, robot=robot, scanner=scanner,
                             replace=replaced, rewrite={SITE_GRAPH: site.lines})
    seconds["store"] = _time.perf_counter() - t0
    scanned = set(fusion.identities.values())
    classes = class_counts(mapped.classes) + class_counts(
        {node: cls for node, cls in site.classes.items() if node in scanned})
    return IngestReport(graph=graph, scan=mapped.scan, triples=result.triples, counts=mapped.counts,
                        classes=classes, replaced=replaced, seconds=seconds, identities=fusion.identities,
                        site={"matched": fusion.matched, "new": fusion.new, "unseen": fusion.unseen,
                              "height_loss": fusion.height_loss}, profile=(model.stats or {}).get("profile"))


def _holds_scan(kb, graph: str, scan: str) -> bool:
    return bool(kb.query(f"ASK {{ GRAPH <{graph}> {{ <{scan}> a <{SSS.Scan}> }} }}", union=False))


def _date_time(text: str) -> str:
    """``text`` as xsd:dateTime, or a ValueError that names it; a time without a zone is refused."""
    import datetime as dt

    try:
        t = dt.datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(f"scan time {text!r} is not an ISO 8601 date and time, e.g. 2026-05-04T09:30:00Z") from None
    if t.tzinfo is None:
        raise ValueError(f"scan time {text!r} has no time zone; add Z (UTC) or an offset such as +02:00")
    return t.isoformat()


def ingest_file(kb, path, *, params=None, profile: str = "auto", units: str | None = None, progress=None,
                **kwargs) -> IngestReport:
    """Ingest a point cloud, extracted with ``params``, or a semantic model saved as JSON (``.json``).

    Parameters
    ----------
    kb : KnowledgeBase
        The store to write to.
    path : str or path-like
        A cloud :func:`~extractors.io.read_cloud` reads, or a ``model.json`` from ``sss extract --out``.
    params : ExtractParams or callable, optional
        The pipeline's parameters for a cloud, or a function of the cloud as read that returns them with
        the choice of profile behind them (``(params, choice)``, as
        :func:`~extractors.extract.params_for` does). None: ``params_for(cloud, profile)``.
    profile : str
        With no ``params``: "auto" (chosen from the cloud), "terrestrial" or "airborne".
    units : str, optional
        The cloud's unit, as :func:`~extractors.io.read_cloud` takes it.
    progress : callable, optional
        Called with each stage's name as the extraction starts it.
    **kwargs
        ``time``, ``robot``, ``scanner`` and ``robots``, as :func:`ingest_model` takes them.

    Returns
    -------
    report : IngestReport

    Examples
    --------
    >>> import tempfile
    >>> from extractors.model import SemanticModel, SpaceCell
    >>> from sss_kb.store import KnowledgeBase
    >>> cell = SpaceCell(index=[0, 0, 0], bbox_min=[0, 0, 0], bbox_max=[10, 10, 10], status="free", points=0,
    ...                  fill=0.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "model.json"
    ...     _ = SemanticModel(source="scan.las", space_cells=[cell]).to_json(path)
    ...     report = ingest_file(KnowledgeBase(), path, time="2026-01-01T10:00:00Z")
    >>> report.counts["space_cells"]["free"], report.classes["SpaceCell"]
    (1, 1)
    """
    from extractors.model import SemanticModel

    path = Path(path)
    if kwargs.get("time"):
        _date_time(kwargs["time"])   # a bad time is named before a long extraction, not after it
    if path.suffix.lower() == ".json":
        model = SemanticModel.from_json(path)
        return ingest_model(kb, model, **kwargs)
    from extractors.extract import extract
    from extractors.io import read_cloud

    t0 = _time.perf_counter()
    cloud = read_cloud(path, units=units)
    choice = None
    if params is None:
        from extractors.extract import params_for

        params, choice = params_for(cloud, profile)
    elif callable(params):
        params, choice = params(cloud)
    ex = extract(cloud, params, progress=progress, profile=choice)
    world = ex.xyz + np.asarray(cloud.offset, dtype=float)
    return ingest_model(kb, ex.model, xyz=world, seconds={"extract": _time.perf_counter() - t0}, **kwargs)
