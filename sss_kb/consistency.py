"""The knowledge base's consistency check (`sss consistency`): its RCC8 facts as one network, and HermiT.

OWL cannot compose RCC8 relations (see ``ontology/rcc8.ttl``), so HermiT only
catches clashes between the relations' OWL axioms (a EC b and a PO b, which
are disjoint). The RCC8 check reads every asserted RCC8 fact, in any graph,
including those added by hand over SPARQL Update or the API, and decides them
with the RCC8 reasoner (:mod:`sss_kb.qstrr.conflicts`). When they are
inconsistent, each conflict is a minimal set of facts that cannot hold
together: drop any one and the rest are consistent.

Pairs without a stored relation are unconstrained by default, so that facts
added by hand are judged only against what is asserted. With
``implied_dc`` a pair of individuals that both have a bounding box and no
stored relation is DC, the convention of the computed relations (DC is not
stored); those implied facts then take part in conflicts like any other.

Examples
--------
>>> from sss_kb.results import shorten_iri
>>> from sss_kb.store import KnowledgeBase
>>> kb = KnowledgeBase()
>>> kb.update("PREFIX sss: <https://w3id.org/sss/ontology#> PREFIX data: <https://w3id.org/sss/data/> "
...           "INSERT DATA { data:a sss:TPP data:b . data:b sss:TPP data:c . data:a sss:DC data:c }")
>>> print(check_consistency(kb, hermit=False, short=shorten_iri).text(shorten_iri))
RCC8 network: 3 individuals, 3 asserted relations (3 in the default graph, e.g. added by hand); implied DC: off
  INCONSISTENT: 1 conflict(s)
  conflict 1: data:a, data:b, data:c
    data:a TPP data:b   [default graph]
    data:a DC data:c   [default graph]
    data:b TPP data:c   [default graph]
    because data:a TPP data:b and data:b TPP data:c leave only data:a {TPP NTPP} data:c,
    but data:a DC data:c is stated
HermiT (owlready2): not run
result: CONFLICTS
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .qstrr import calculus as cal
from .qstrr.conflicts import Conflict, Fact, find_conflicts
from .vocab import GEO_RCC8_PROPERTIES, RCC8_PROPERTIES, SSS

DEFAULT_GRAPH = "default graph"   # the source shown for a fact stated outside any named graph

# Every property whose assertion constrains a pair, with the relation it stands for.
PREDICATES: dict[str, int] = {}
for _b, (_sss, _geo) in enumerate(zip(RCC8_PROPERTIES, GEO_RCC8_PROPERTIES, strict=True)):
    PREDICATES[str(_sss)] = 1 << _b
    PREDICATES[str(_geo)] = 1 << _b
PREDICATES[str(SSS["connected"])] = cal.UNIVERSAL & ~cal.BASE[cal.DC]


def _angle_brackets(iri: str) -> str:
    return f"<{iri}>"


@dataclass
class RCC8Report:
    """What the RCC8 check found: the network's size, the verdict and the conflicts named."""

    individuals: int
    facts: int
    by_hand: int                          # facts stated in the default graph
    implied_dc: bool
    consistent: bool
    conflicts: list[Conflict] = field(default_factory=list)
    truncated: bool = False               # more conflicts may exist than were reported


_FACTS_QUERY = """
SELECT ?g ?s ?p ?o WHERE {
  { GRAPH ?g { ?s ?p ?o } } UNION { ?s ?p ?o }
  FILTER(isIRI(?s) && isIRI(?o))
  VALUES ?p { %s }
}"""

_BOXED_QUERY = """
SELECT DISTINCT ?s ?cell ?g WHERE {
  { GRAPH ?g { ?s <https://w3id.org/sss/ontology#hasBoundingBox> ?b } }
  UNION { ?s <https://w3id.org/sss/ontology#hasBoundingBox> ?b }
  BIND (EXISTS { { ?s a <https://w3id.org/sss/ontology#SpaceCell> }
                UNION { GRAPH ?h { ?s a <https://w3id.org/sss/ontology#SpaceCell> } } } AS ?cell) }"""


def asserted_facts(kb) -> list[Fact]:
    """Every RCC8 fact in the knowledge base's graphs, one per unordered pair and relation.

    A triple and its converse (a TPP b, b TPPi a) are one fact with two sources,
    each a (predicate IRI, graph IRI or :data:`DEFAULT_GRAPH`) pair.

    Parameters
    ----------
    kb : KnowledgeBase

    Returns
    -------
    facts : list of sss_kb.qstrr.conflicts.Fact
    """
    values = " ".join(f"<{p}>" for p in PREDICATES)
    merged: dict[tuple[str, str, int], list[tuple[str, str]]] = {}
    shown: dict[tuple[str, str, int], bool] = {}   # whether to show the pair the other way round
    for row in kb.query(_FACTS_QUERY % values, union=False):
        s, p, o = row["s"].value, row["p"].value, row["o"].value
        g = row["g"].value if row["g"] is not None else DEFAULT_GRAPH
        rel = PREDICATES[p]
        flipped = o < s
        if flipped:
            s, o, rel = o, s, int(cal.CONVERSE[rel])
        key = (s, o, rel)
        merged.setdefault(key, []).append((p, g))
        # show a fact the way it was stated, preferring TPP/NTPP over their inverses
        if key not in shown or (shown[key] != flipped and not p.lower().endswith("i")):
            shown[key] = flipped
    facts = []
    for key, src in sorted(merged.items()):
        f = Fact(key[0], key[2], key[1], tuple(sorted(set(src))))
        facts.append(f.flipped() if shown[key] else f)
    return facts


MAX_IMPLIED_DC = 5000   # boxed individuals: --implied-dc checks every pair of them


def check_rcc8(kb, *, implied_dc: bool = False, max_conflicts: int = 10,
               short: Callable[[str], str] = _angle_brackets) -> RCC8Report:
    """Decide the network of every RCC8 fact in ``kb``; name a minimal set of facts for each conflict found.

    Parameters
    ----------
    kb : KnowledgeBase
    implied_dc : bool, optional
        Read a pair of individuals with bounding boxes in one graph and no stored relation as DC; two space
        cells excepted, whose relations to each other are the grid's and not stored. Boxes in two graphs (two
        scans' observations, or a scan's and the site's) were never related, so no DC is implied between them.
    max_conflicts : int, optional
        Report at most this many conflicts.
    short : callable, optional
        Writes an IRI in the conflicts' explanations.

    Returns
    -------
    report : RCC8Report

    Raises
    ------
    ValueError
        With ``implied_dc``, when more than :data:`MAX_IMPLIED_DC` individuals have a bounding box.
    """
    facts = asserted_facts(kb)
    individuals = {x for f in facts for x in (f.subject, f.object)}
    boxed: set[str] = set()
    cells: set[str] = set()
    frame: dict[str, str] = {}
    if implied_dc:
        rows = [(row["s"].value, row["cell"].value == "true", row["g"].value if row["g"] is not None else "")
                for row in kb.query(_BOXED_QUERY, union=False)]
        boxed = {s for s, _, _ in rows}
        # the space cells' relations to each other are the grid's, not stored: never implied DC
        cells = {s for s, cell, _ in rows if cell}
        # each graph's relations come from its own boxes (one scan's, the site's): DC is implied within one
        frame = {s: g for s, _, g in rows}
        if len(boxed) > MAX_IMPLIED_DC:
            raise ValueError(f"implied DC over {len(boxed)} individuals with bounding boxes is too large a check "
                             f"(at most {MAX_IMPLIED_DC}: it reads every pair); run it without implied DC")
        individuals |= boxed
    found = find_conflicts(facts, boxed=boxed, implied_dc=implied_dc, grid=cells, frame=frame if implied_dc else None,
                           max_conflicts=max_conflicts, short=short)
    return RCC8Report(individuals=len(individuals), facts=len(facts),
                      by_hand=sum(any(g == DEFAULT_GRAPH for _, g in f.sources) for f in facts),
                      implied_dc=implied_dc, consistent=found.consistent, conflicts=found.conflicts,
                      truncated=found.truncated)


@dataclass
class ConsistencyReport:
    """Both checks of `sss consistency`: the RCC8 network's, and HermiT's when it ran."""

    rcc8: RCC8Report
    hermit_consistent: bool | None = None       # None when HermiT was not run
    hermit_findings: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when neither check found a conflict."""
        return self.rcc8.consistent and self.hermit_consistent is not False

    def text(self, short: Callable[[str], str] = _angle_brackets) -> str:
        """The report as `sss consistency` prints it, IRIs written by ``short``."""
        r = self.rcc8
        implied = "on" if r.implied_dc else "off"
        lines = [f"RCC8 network: {r.individuals} individuals, {r.facts} asserted relations "
                 f"({r.by_hand} in the default graph, e.g. added by hand); implied DC: {implied}"]
        lines.append("  " + ("consistent" if r.consistent else f"INCONSISTENT: {len(r.conflicts)} conflict(s)"
                             + (" reported, more may exist" if r.truncated else "")))
        for k, c in enumerate(r.conflicts, 1):
            lines.append(f"  conflict {k}: {', '.join(short(x) for x in c.individuals)}")
            lines += [f"    {f.text(short)}" for f in c.facts]
            if c.reason:
                lines.append(f"    because {c.reason}")
        if self.hermit_consistent is None:
            lines.append("HermiT (owlready2): not run")
        else:
            lines.append("HermiT (owlready2) on ontology + data: " + ("consistent" if self.hermit_consistent
                                                                      else "INCONSISTENT"))
            lines += [f"  - {f}" for f in self.hermit_findings]
        lines.append("result: " + ("OK" if self.ok else "CONFLICTS"))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The report as JSON-ready data (`sss consistency --json`, ``GET /consistency``)."""
        r = self.rcc8
        return {
            "ok": self.ok,
            "rcc8": {"consistent": r.consistent, "individuals": r.individuals, "facts": r.facts,
                     "by_hand": r.by_hand, "implied_dc": r.implied_dc, "truncated": r.truncated,
                     "conflicts": [{"individuals": c.individuals, "reason": c.reason,
                                    "facts": [{"subject": f.subject, "object": f.object,
                                               "relation": cal.relation_names(f.relation),
                                               "implied": f.implied,
                                               "sources": [{"predicate": p, "graph": g} for p, g in f.sources]}
                                              for f in c.facts]} for c in r.conflicts]},
            "hermit": {"consistent": self.hermit_consistent,
                       "findings": [{"check": f.check, "message": f.message, "subjects": f.subjects}
                                    for f in self.hermit_findings]},
        }


def check_consistency(kb, *, hermit: bool = True, implied_dc: bool = False, max_conflicts: int = 10,
                      short: Callable[[str], str] = _angle_brackets) -> ConsistencyReport:
    """Both checks of `sss consistency` over the knowledge base ``kb``.

    Parameters
    ----------
    kb : KnowledgeBase
    hermit : bool, optional
        Also run HermiT on the ontology and the asserted data (Java).
    implied_dc, max_conflicts, short
        As for :func:`check_rcc8`.

    Returns
    -------
    report : ConsistencyReport
    """
    report = ConsistencyReport(check_rcc8(kb, implied_dc=implied_dc, max_conflicts=max_conflicts, short=short))
    if hermit:
        from .ontology import check_ontology

        h = check_ontology(kb.data_graph(), profile=False)
        report.hermit_consistent = h.consistent
        report.hermit_findings = [f for f in h.findings if f.check in ("consistency", "simple-property")]
    return report
