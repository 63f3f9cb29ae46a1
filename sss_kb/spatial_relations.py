"""RCC8 relations between the regions of a scene, computed from their bounding boxes and asserted in RDF.

Two entry points: :func:`relate_model` takes a :class:`~extractors.model.SemanticModel`
(objects and space cells) plus the robots on the site; :func:`rcc8_triples_from_boxes`
takes an RDF graph whose individuals carry ``sss:hasBoundingBox``.

All boxes of one call are related in one network (one snapping of bounds,
see :mod:`sss_kb.qstrr.geometry`), so the relations are consistent with each other.

Only relations other than DC are stored: DC is implied wherever no RCC8
relation is stored, since storing every DC pair grows with the square of the
number of objects. Each stored relation is written in both directions (a TPP b
and b TPPi a), so that a SPARQL query may start from either region.

Examples
--------
>>> room = Region("https://w3id.org/sss/data/cell-0-0-0", "cell", (0, 0, 0), (10, 10, 10))
>>> car = Region("https://w3id.org/sss/data/object-3", "object", (1, 1, 0), (3, 2, 1.5))
>>> region_relations([room, car])
[('https://w3id.org/sss/data/cell-0-0-0', 'TPPi', 'https://w3id.org/sss/data/object-3')]
>>> relation_counts([room, car], region_relations([room, car]))
{('object', 'TPP', 'cell'): 1}
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from rdflib import Graph, URIRef

from . import formats
from .qstrr.geometry import box_relations
from .qstrr.relations import CONVERSE_NAMES, NAMES
from .vocab import DATA, SSS

# Which kinds of region are related to which by default: cells tile space, so relating
# cells to cells would only restate the grid.
DEFAULT_PAIRS = frozenset({("object", "object"), ("object", "cell"), ("robot", "cell"), ("robot", "object"),
                           ("robot", "robot")})
EPS = 0.01  # metres: bounds this close count as equal (touching is EC, equal is EQ)


@dataclass(frozen=True)
class Region:
    """A named box: an extracted object, a space cell or a robot."""

    iri: str
    kind: str                       # "object", "cell" or "robot"
    bbox_min: tuple[float, float, float]
    bbox_max: tuple[float, float, float]


@dataclass(frozen=True)
class Robot:
    """A robot on the site, as the box it occupies (its footprint at its pose, up to its height)."""

    iri: str
    bbox_min: tuple[float, float, float]
    bbox_max: tuple[float, float, float]


def object_iri(base: str, obj) -> str:
    """The IRI of an extracted object: ``{base}object-{id}``."""
    return f"{base}object-{obj.id}"


def cell_iri(base: str, cell) -> str:
    """The IRI of a space cell: ``{base}cell-{i}-{j}-{k}`` from its grid index."""
    return f"{base}cell-{'-'.join(str(int(k)) for k in cell.index)}"


def model_regions(model, *, base: str = str(DATA), robots=()) -> list[Region]:
    """The model's objects and space cells, and the robots, as regions with IRIs under ``base``."""
    regions = [Region(object_iri(base, o), "object", tuple(o.bbox_min), tuple(o.bbox_max)) for o in model.objects]
    regions += [Region(cell_iri(base, c), "cell", tuple(c.bbox_min), tuple(c.bbox_max)) for c in model.space_cells]
    regions += [Region(r.iri, "robot", tuple(r.bbox_min), tuple(r.bbox_max)) for r in robots]
    return regions


def region_relations(regions: list[Region], *, eps: float = EPS, pairs=DEFAULT_PAIRS) -> list[tuple[str, str, str]]:
    """The RCC8 relation of each pair of regions that is not DC, one direction each.

    Parameters
    ----------
    regions : list of Region
        The regions, all related in one network.
    eps : float, optional
        Bounds this close, in metres, are equal (see :func:`~sss_kb.qstrr.geometry.box_relations`).
    pairs : set of (str, str), optional
        The kinds of region to relate, e.g. ``("robot", "cell")`` (order does not matter).

    Returns
    -------
    relations : list of (str, str, str)
        ``(subject IRI, relation name, object IRI)``.
    """
    if not regions:
        return []
    wanted = {frozenset(p) for p in pairs}
    kinds = [r.kind for r in regions]
    lo = np.array([r.bbox_min for r in regions], dtype=float)
    hi = np.array([r.bbox_max for r in regions], dtype=float)
    i, j, rel = box_relations(lo, hi, eps=eps)
    out = []
    for a, b, r in zip(i.tolist(), j.tolist(), rel.tolist(), strict=True):
        if frozenset((kinds[a], kinds[b])) in wanted:
            out.append((regions[a].iri, NAMES[r], regions[b].iri))
    return out


def model_relations(model, *, base: str = str(DATA), robots=(), eps: float = EPS,
                    pairs=DEFAULT_PAIRS) -> list[tuple[str, str, str]]:
    """RCC8 relations between a semantic model's objects, its space cells and the robots (see module notes)."""
    return region_relations(model_regions(model, base=base, robots=robots), eps=eps, pairs=pairs)


def relations_network(regions: list[Region], relations, *, implied_dc: bool = True):
    """The relations as an RCC8 :class:`~sss_kb.qstrr.network.Network` over the regions (node k = regions[k]).

    With ``implied_dc`` every pair without a relation is DC (the geometry's reading),
    otherwise unconstrained.
    """
    from .qstrr import calculus as cal
    from .qstrr.network import Network

    index = {r.iri: k for k, r in enumerate(regions)}
    net = Network.universal(len(regions), nodes=[r.iri for r in regions])
    if implied_dc:
        net.matrix[:] = cal.BASE[cal.DC]
        np.fill_diagonal(net.matrix, cal.BASE[cal.EQ])
    for s, name, o in relations:
        i, j = index[s], index[o]
        net.matrix[i, j] = cal.BASE[NAMES.index(name)]
        net.matrix[j, i] = cal.CONVERSE[net.matrix[i, j]]
    return net


def relation_triples(relations) -> list[tuple[URIRef, URIRef, URIRef]]:
    """Both directions of each relation, with the ontology's RCC8 properties.

    Examples
    --------
    >>> [p.n3() for _, p, _ in relation_triples([("urn:ex:a", "NTPP", "urn:ex:b")])]
    ['<https://w3id.org/sss/ontology#NTPP>', '<https://w3id.org/sss/ontology#NTPPi>']
    """
    triples = []
    for s, name, o in relations:
        triples.append((URIRef(s), SSS[name], URIRef(o)))
        triples.append((URIRef(o), SSS[CONVERSE_NAMES[name]], URIRef(s)))
    return triples


_BOXES = """
PREFIX sss: <https://w3id.org/sss/ontology#>
SELECT ?o ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {
  ?o sss:hasBoundingBox ?b .
  ?b sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ; sss:maxZ ?z1 .
} ORDER BY ?o
"""


def bounding_boxes(graph: Graph) -> tuple[list[URIRef], np.ndarray, np.ndarray]:
    """The individuals of ``graph`` that have a bounding box, with (n, 3) minima and maxima."""
    names, lo, hi = [], [], []
    for row in graph.query(_BOXES):
        names.append(row.o)
        lo.append([float(row.x0), float(row.y0), float(row.z0)])
        hi.append([float(row.x1), float(row.y1), float(row.z1)])
    return names, np.array(lo, dtype=float).reshape(-1, 3), np.array(hi, dtype=float).reshape(-1, 3)


def rcc8_triples_from_boxes(graph: Graph, *, eps: float = EPS) -> list[tuple[URIRef, URIRef, URIRef]]:
    """RCC8 triples, both directions, for each pair of boxed individuals of ``graph`` that are not DC."""
    names, lo, hi = bounding_boxes(graph)
    i, j, rel = box_relations(lo, hi, eps=eps)
    return relation_triples((str(names[a]), NAMES[r], str(names[b])) for a, b, r in zip(i, j, rel, strict=True))


_KIND_RANK = {"robot": 0, "object": 1, "cell": 2}


def relation_counts(regions: list[Region], relations) -> dict[tuple[str, str, str], int]:
    """How many relations hold between each pair of region kinds, e.g. ``("object", "PO", "cell"): 471``.

    Each relation is counted once, read from the kind that comes first among
    robot, object and cell (a cell TPPi an object counts as object TPP cell).
    """
    kinds = {r.iri: r.kind for r in regions}
    counts = Counter()
    for s, rel, o in relations:
        if _KIND_RANK[kinds[s]] <= _KIND_RANK[kinds[o]]:
            counts[(kinds[s], rel, kinds[o])] += 1
        else:
            counts[(kinds[o], CONVERSE_NAMES[rel], kinds[s])] += 1
    return dict(sorted(counts.items()))


@dataclass
class SceneRelations:
    """A scene's regions and the RCC8 relations between them, as `sss rcc8 relate` reports them."""

    regions: list[Region]
    relations: list[tuple[str, str, str]]
    eps: float

    def summary(self) -> str:
        """How many regions of each kind, and the relations counted by kinds (see :func:`relation_counts`)."""
        kinds = Counter(r.kind for r in self.regions)
        lines = [f"{len(self.regions)} regions ({kinds['object']} objects, {kinds['cell']} space cells, "
                 f"{kinds['robot']} robots), {len(self.relations)} relations other than DC (eps {self.eps} m):"]
        lines += [f"  {a} {r} {b}: {k}" for (a, r, b), k in relation_counts(self.regions, self.relations).items()]
        return "\n".join(lines)

    def write(self, path, *, name: str = "", implied_dc: bool = True) -> str:
        """Write the relations as RDF or as a network (see :func:`write_relations`)."""
        return write_relations(path, self.regions, self.relations, name=name, implied_dc=implied_dc)


def relate_model(model, *, base: str = str(DATA), robots=(), eps: float = EPS,
                 pairs=DEFAULT_PAIRS) -> SceneRelations:
    """The RCC8 relations between a semantic model's objects, its space cells and the robots on the site.

    Parameters
    ----------
    model : extractors.model.SemanticModel
        The objects and space cells.
    base : str, optional
        The namespace of the objects' and cells' IRIs.
    robots : iterable of Robot, optional
        The robots and the boxes they occupy.
    eps, pairs
        As for :func:`region_relations`.

    Returns
    -------
    scene : SceneRelations
    """
    regions = model_regions(model, base=base, robots=robots)
    return SceneRelations(regions, region_relations(regions, eps=eps, pairs=pairs), eps)


def _rdf_suffixes() -> list[str]:
    """The suffixes of the formats that hold triples: relations are written as one graph."""
    return [x for f in formats.rdf_formats(quads=False) for x in f.suffixes]


def write_relations(path, regions: list[Region], relations, *, name: str = "", implied_dc: bool = True) -> str:
    """Write relations as RDF triples (both directions) or, for a ``.csp`` path, as an RCC8 network.

    Parameters
    ----------
    path : str or path-like
        The output file; its suffix picks the format: ``.csp``, or an RDF triple format of
        :mod:`sss_kb.formats` (``.ttl``, ``.nt``, ``.owl``, ``.jsonld``...).
    regions : list of Region
        The regions, node k of a network being ``regions[k]``.
    relations : iterable of (str, str, str)
        ``(subject IRI, relation name, object IRI)``, as :func:`region_relations` gives them.
    name : str, optional
        The network's name (``#name`` in the CSP file).
    implied_dc : bool, optional
        In a network, read unrelated pairs as DC (else unconstrained).

    Returns
    -------
    message : str
        A sentence saying what was written. A network goes with ``PATH.nodes.txt``,
        one line ``k IRI`` per node.
    """
    from pathlib import Path

    out = Path(path)
    if out.suffix == ".csp":
        from .qstrr.network import write_csp

        net = relations_network(regions, relations, implied_dc=implied_dc)
        net.name = f"#{name}"
        write_csp([net], out)
        nodes = out.with_suffix(".nodes.txt")
        nodes.write_text("".join(f"{k} {r.iri}\n" for k, r in enumerate(regions)))
        return f"wrote the network to {out} and its node IRIs to {nodes}"
    fmt = formats.rdf_format_for_suffix(out.suffix)
    if fmt is None or fmt.quads:
        raise ValueError(f"{out}: cannot tell what to write from the extension {out.suffix!r}; "
                         f"use .csp or one of {', '.join(_rdf_suffixes())}")
    g = Graph()
    g.bind("sss", str(SSS))
    for t in relation_triples(relations):
        g.add(t)
    g.serialize(out, format=fmt.rdflib)
    return f"wrote {len(g)} triples (each relation both ways) to {out}"
