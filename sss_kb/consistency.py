"""`sss consistency`: the RCC8 network over every asserted relation, and HermiT over the ontology and data.

OWL cannot compose RCC8 relations (see ``ontology/rcc8.ttl``), so HermiT only
catches clashes between the relations' OWL axioms (a EC b and a PO b, which
are disjoint). The RCC8 check builds the network of every asserted RCC8 fact,
in any graph, including those added by hand over SPARQL Update or the API, and
decides it with the RCC8 reasoner (:mod:`sss_kb.qstrr`). When it is
inconsistent, each conflict is a minimal set of facts that cannot hold
together (found by QuickXplain, Junker 2004): drop any one and the rest are
consistent.

Pairs without a stored relation are unconstrained by default, so that facts
added by hand are judged only against what is asserted. With
``implied_dc`` a pair of individuals that both have a bounding box and no
stored relation is DC, the convention of the computed relations (DC is not
stored); those implied facts then take part in conflicts like any other.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from .qstrr import calculus as cal
from .qstrr.consistency import solve
from .vocab import GEO, RCC8_NAMES, SSS

DEFAULT_GRAPH = "default graph"

# Every property whose assertion constrains a pair, with the relation it stands for.
PREDICATES: dict[str, int] = {}
for _b, _name in enumerate(RCC8_NAMES):
    PREDICATES[str(SSS[_name])] = 1 << _b
    PREDICATES[str(GEO["rcc8" + _name.lower()])] = 1 << _b
PREDICATES[str(SSS["connected"])] = cal.UNIVERSAL & ~cal.BASE[cal.DC]


@dataclass(frozen=True)
class Fact:
    """One asserted (or implied) RCC8 fact about an unordered pair, oriented subject -> object."""

    subject: str
    relation: int                       # mask, subject to object
    object: str
    sources: tuple[tuple[str, str], ...]  # (predicate IRI, graph) of each triple stating it

    @property
    def implied(self) -> bool:
        return not self.sources

    def text(self, short=lambda iri: f"<{iri}>") -> str:
        rel = _relation_text(self.relation)
        if self.implied:
            where = "implied: no relation stored"
        else:
            where = ", ".join(sorted({g for _, g in self.sources}))
        return f"{short(self.subject)} {rel} {short(self.object)}   [{where}]"


@dataclass
class Conflict:
    facts: list[Fact]
    reason: str = ""

    @property
    def individuals(self) -> list[str]:
        out: list[str] = []
        for f in self.facts:
            for x in (f.subject, f.object):
                if x not in out:
                    out.append(x)
        return out


@dataclass
class RCC8Report:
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
SELECT DISTINCT ?s WHERE { ?s <https://w3id.org/sss/ontology#hasBoundingBox> ?b }"""


def asserted_facts(kb) -> list[Fact]:
    """Every RCC8 fact in the knowledge base's graphs, one per unordered pair and relation.

    A triple and its converse (a TPP b, b TPPi a) are one fact with two sources.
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
        facts.append(_flip(f) if shown[key] else f)
    return facts


class _Oracle:
    """Decides sets of stated facts, with DC implied (optionally) between the boxed individuals they mention.

    A boxed individual that no fact of the set mentions is left out: a region DC
    from all others can always be added far away, so it never matters.
    """

    def __init__(self, stated: list[Fact], boxed: set[str], implied_dc: bool):
        self.implied_dc = implied_dc
        self.boxed = boxed
        self.stated = stated

    def matrix(self, facts: list[Fact], implied: bool) -> np.ndarray:
        names = sorted({x for f in facts for x in (f.subject, f.object)})
        index = {x: k for k, x in enumerate(names)}
        n = len(names)
        m = np.full((n, n), cal.UNIVERSAL, dtype=np.uint8)
        if implied:
            b = np.array([x in self.boxed for x in names], dtype=bool)
            m[np.ix_(b, b)] = cal.BASE[cal.DC]
            for f in self.stated:   # a pair with a stored relation is never implied DC
                i, j = index.get(f.subject), index.get(f.object)
                if i is not None and j is not None:
                    m[i, j] = m[j, i] = cal.UNIVERSAL
        np.fill_diagonal(m, cal.BASE[cal.EQ])
        for f in facts:
            i, j = index[f.subject], index[f.object]
            if i == j:
                m[i, i] &= f.relation & cal.BASE[cal.EQ]
                continue
            m[i, j] &= f.relation
            m[j, i] = cal.CONVERSE[m[i, j]]
        return m

    def consistent(self, facts: list[Fact], implied: bool | None = None) -> bool:
        if not facts:
            return True
        m = self.matrix(facts, self.implied_dc if implied is None else implied)
        return not (m == 0).any() and bool(solve(m)[0])

    def implied_facts(self, facts: list[Fact]) -> list[Fact]:
        """The implied DC facts between the boxed individuals that ``facts`` mention."""
        names = sorted({x for f in facts for x in (f.subject, f.object)} & self.boxed)
        stated = {(f.subject, f.object) for f in self.stated} | {(f.object, f.subject) for f in self.stated}
        return [Fact(a, cal.BASE[cal.DC], b, ()) for k, a in enumerate(names) for b in names[k + 1:]
                if (a, b) not in stated]


def _quickxplain(consistent, background: list[Fact], candidates: list[Fact]) -> list[Fact]:
    """A minimal subset X of ``candidates`` with background + X inconsistent (background + candidates is)."""

    def qx(base: list[Fact], added: bool, cs: list[Fact]) -> list[Fact]:
        if added and not consistent(base):
            return []
        if len(cs) == 1:
            return cs
        half = len(cs) // 2
        c1, c2 = cs[:half], cs[half:]
        d2 = qx(base + c1, bool(c1), c2)
        d1 = qx(base + d2, bool(d2), c1)
        return d1 + d2

    if not candidates or not consistent(background):
        return []
    return qx(background, False, candidates)


def _components(facts: list[Fact]) -> list[list[Fact]]:
    parent: dict[str, str] = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for f in facts:
        if f.relation != cal.UNIVERSAL:
            parent[find(f.subject)] = find(f.object)
    groups: dict[str, list[Fact]] = {}
    for f in facts:
        groups.setdefault(find(f.subject), []).append(f)
    return list(groups.values())


def _reason(facts: list[Fact], short) -> str:
    """For a triangle of three facts, the composition that the third contradicts (fewest facts turned round)."""
    if len(facts) != 3:
        return ""
    best = None
    for a, b, c in itertools.permutations(facts):
        for fa, a_ in ((0, a), (1, _flip(a))):
            for fb, b_ in ((0, b), (1, _flip(b))):
                if a_.object != b_.subject or a_.subject == b_.object:
                    continue
                x, z = a_.subject, b_.object
                fc, c_ = (0, c) if (c.subject, c.object) == (x, z) else (1, _flip(c))
                comp = int(cal.COMPOSE[a_.relation, b_.relation])
                if comp & c_.relation == 0 and (best is None or fa + fb + fc < best[0]):
                    best = (fa + fb + fc, a_, b_, c_, comp)
    if best is None:
        return ""
    _, a_, b_, c_, comp = best
    x, y, z = short(a_.subject), short(a_.object), short(b_.object)
    return (f"{x} {_relation_text(a_.relation)} {y} and {y} {_relation_text(b_.relation)} {z} leave only "
            f"{x} {_relation_text(comp)} {z}, but {x} {_relation_text(c_.relation)} {z} is "
            + ("implied (no relation stored)" if c_.implied else "stated"))


def _relation_text(mask: int) -> str:
    words = " ".join(cal.relation_names(mask))
    return words if cal.SIZE[mask] == 1 else "{" + words + "}"


def _flip(f: Fact) -> Fact:
    return Fact(f.object, int(cal.CONVERSE[f.relation]), f.subject, f.sources)


MAX_IMPLIED_DC = 5000   # boxed individuals: --implied-dc checks every pair of them


def check_rcc8(kb, *, implied_dc: bool = False, max_conflicts: int = 10, short=lambda iri: f"<{iri}>") -> RCC8Report:
    """Decide the network of every RCC8 fact in ``kb``; name a minimal set of facts for each conflict found.

    Networks are decided per connected group of stated facts: groups share no
    stated fact, and with implied DC between them one group's regions can be
    placed far from another's, so the whole is consistent when every group is.
    """
    facts = asserted_facts(kb)
    individuals = {x for f in facts for x in (f.subject, f.object)}
    boxed: set[str] = set()
    if implied_dc:
        boxed = {row["s"].value for row in kb.query(_BOXED_QUERY)}
        if len(boxed) > MAX_IMPLIED_DC:
            raise ValueError(f"implied DC over {len(boxed)} individuals with bounding boxes is too large a check "
                             f"(at most {MAX_IMPLIED_DC}: it reads every pair); run it without implied DC")
        individuals |= boxed
    oracle = _Oracle(facts, boxed, implied_dc)
    report = RCC8Report(individuals=len(individuals), facts=len(facts),
                        by_hand=sum(any(g == DEFAULT_GRAPH for _, g in f.sources) for f in facts),
                        implied_dc=implied_dc, consistent=True)
    for component in _components(facts):
        remaining = list(component)
        while not oracle.consistent(remaining):
            report.consistent = False
            if len(report.conflicts) >= max_conflicts:
                report.truncated = True
                break
            core = _quickxplain(oracle.consistent, [], remaining)
            if not core:
                break
            stated_core = core
            if implied_dc and oracle.consistent(core, implied=False):
                # the stated facts clash only with implied DCs: name the fewest of those too
                core = core + _quickxplain(lambda fs: oracle.consistent(fs, implied=False), core,
                                           oracle.implied_facts(core))
            report.conflicts.append(Conflict(core, _reason(core, short)))
            drop = stated_core[-1]
            remaining = [f for f in remaining if f is not drop]
    return report


@dataclass
class ConsistencyReport:
    rcc8: RCC8Report
    hermit_consistent: bool | None = None       # None when HermiT was not run
    hermit_findings: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.rcc8.consistent and self.hermit_consistent is not False

    def text(self, short=lambda iri: f"<{iri}>") -> str:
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
                      short=lambda iri: f"<{iri}>") -> ConsistencyReport:
    """Both checks of `sss consistency` over the knowledge base ``kb``."""
    report = ConsistencyReport(check_rcc8(kb, implied_dc=implied_dc, max_conflicts=max_conflicts, short=short))
    if hermit:
        from .ontology_check import check_ontology

        h = check_ontology(kb.data_graph(), profile=False)
        report.hermit_consistent = h.consistent
        report.hermit_findings = [f for f in h.findings if f.check in ("consistency", "simple-property")]
    return report
