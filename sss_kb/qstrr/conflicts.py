"""Conflicts in a set of RCC8 facts: each a minimal set of facts that cannot hold together, and why.

A fact relates two named regions. The facts are decided as one RCC8 network
by the search of :mod:`sss_kb.qstrr.search`. When they are inconsistent,
each conflict is found by QuickXplain (Junker 2004): a minimal subset that is
inconsistent, so dropping any one of its facts leaves the rest consistent.
One fact of the conflict is then set aside and the search goes on, so the
conflicts reported are different ones.

Pairs without a fact are unconstrained, unless DC is implied: then a pair of
*boxed* regions (regions with a known extent) without a fact is DC, and those
implied facts take part in conflicts like the stated ones.

Examples
--------
>>> from sss_kb.qstrr.calculus import BASE, DC, TPP
>>> facts = [Fact("a", BASE[TPP], "b", (("stated", "g"),)), Fact("b", BASE[TPP], "c", (("stated", "g"),)),
...          Fact("a", BASE[DC], "c", (("stated", "g"),))]
>>> found = find_conflicts(facts)
>>> found.consistent, len(found.conflicts[0].facts)
(False, 3)
>>> print(found.conflicts[0].reason)
<a> TPP <b> and <b> TPP <c> leave only <a> {TPP NTPP} <c>, but <a> DC <c> is stated
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import calculus as cal
from .search import solve


def _angle_brackets(name: str) -> str:
    return f"<{name}>"


@dataclass(frozen=True)
class Fact:
    """One stated (or implied) RCC8 fact about an unordered pair, oriented subject -> object.

    Parameters
    ----------
    subject, object : str
        The two regions' names (IRIs in the knowledge base).
    relation : int
        The relation mask, of subject to object.
    sources : tuple of (str, str)
        Where the fact is stated, as (how, where) pairs: in the knowledge base (predicate IRI, graph)
        of each triple stating it. Empty for an implied fact.
    """

    subject: str
    relation: int
    object: str
    sources: tuple[tuple[str, str], ...]

    @property
    def implied(self) -> bool:
        """True for a DC implied between boxed regions, not stated anywhere."""
        return not self.sources

    def flipped(self) -> Fact:
        """The same fact read from the object: ``b TPPi a`` for ``a TPP b``."""
        return Fact(self.object, int(cal.CONVERSE[self.relation]), self.subject, self.sources)

    def text(self, short: Callable[[str], str] = _angle_brackets) -> str:
        """``<a> TPP <b>   [graph]``: the fact and where it is stated, names shortened by ``short``."""
        rel = relation_text(self.relation)
        if self.implied:
            where = "implied: no relation stored"
        else:
            where = ", ".join(sorted({g for _, g in self.sources}))
        return f"{short(self.subject)} {rel} {short(self.object)}   [{where}]"


@dataclass
class Conflict:
    """A minimal inconsistent set of facts, and for a triangle the composition it breaks."""

    facts: list[Fact]
    reason: str = ""

    @property
    def individuals(self) -> list[str]:
        """The regions the facts name, in the order they first appear."""
        out: list[str] = []
        for f in self.facts:
            for x in (f.subject, f.object):
                if x not in out:
                    out.append(x)
        return out


@dataclass
class ConflictSearch:
    """What :func:`find_conflicts` found: the verdict, the conflicts, and whether more may exist."""

    consistent: bool
    conflicts: list[Conflict] = field(default_factory=list)
    truncated: bool = False


def relation_text(mask: int) -> str:
    """A relation as a report writes it: ``TPP`` for a base relation, ``{TPP NTPP}`` for a set.

    Examples
    --------
    >>> relation_text(cal.BASE[cal.EC]), relation_text(cal.BASE[cal.EC] | cal.BASE[cal.PO])
    ('EC', '{EC PO}')
    """
    words = " ".join(cal.relation_names(mask))
    return words if cal.SIZE[mask] == 1 else "{" + words + "}"


class _Oracle:
    """Decides sets of stated facts, with DC implied (optionally) between the boxed individuals they mention.

    A boxed individual that no fact of the set mentions is left out: a region DC
    from all others can always be added far away, so it never matters.
    """

    def __init__(self, stated: list[Fact], boxed: set[str], implied_dc: bool, grid: set[str] = frozenset(),
                 frame: dict[str, str] | None = None):
        self.implied_dc = implied_dc
        self.boxed = boxed
        self.grid = grid
        self.frame = frame or {}
        self.stated = stated

    def _same_frame(self, a: str, b: str) -> bool:
        return self.frame.get(a) == self.frame.get(b)

    def matrix(self, facts: list[Fact], implied: bool) -> np.ndarray:
        names = sorted({x for f in facts for x in (f.subject, f.object)})
        index = {x: k for k, x in enumerate(names)}
        n = len(names)
        m = np.full((n, n), cal.UNIVERSAL, dtype=np.uint8)
        if implied:
            b = np.array([x in self.boxed for x in names], dtype=bool)
            frames = [self.frame.get(x) for x in names]
            for fr in {frames[k] for k in np.flatnonzero(b)}:   # DC only within one frame
                sel = b & np.array([f == fr for f in frames], dtype=bool)
                m[np.ix_(sel, sel)] = cal.BASE[cal.DC]
            g = np.array([x in self.grid for x in names], dtype=bool)
            m[np.ix_(g, g)] = cal.UNIVERSAL   # cells of one grid: neighbours are EC, and no fact says which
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
                if (a, b) not in stated and not (a in self.grid and b in self.grid) and self._same_frame(a, b)]


def quickxplain(consistent: Callable[[list], bool], background: list, candidates: list) -> list:
    """A minimal subset X of ``candidates`` with ``background + X`` inconsistent (Junker's QuickXplain).

    Parameters
    ----------
    consistent : callable
        Decides a list of items.
    background : list
        Items every answer is read together with.
    candidates : list
        Items to choose from; ``background + candidates`` is inconsistent.

    Returns
    -------
    core : list
        Empty when ``background`` alone is inconsistent or there are no candidates.

    Examples
    --------
    >>> quickxplain(lambda xs: sum(xs) < 10, [], [1, 2, 8, 3])
    [2, 8]
    """

    def qx(base: list, added: bool, cs: list) -> list:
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


def triangle_reason(facts: list[Fact], short: Callable[[str], str] = _angle_brackets) -> str:
    """For a conflict of three facts, the composition that the third contradicts (fewest facts turned round).

    Empty for any other number of facts, or when no composition explains it.
    """
    if len(facts) != 3:
        return ""
    best = None
    for a, b, c in itertools.permutations(facts):
        for fa, a_ in ((0, a), (1, a.flipped())):
            for fb, b_ in ((0, b), (1, b.flipped())):
                if a_.object != b_.subject or a_.subject == b_.object:
                    continue
                x, z = a_.subject, b_.object
                fc, c_ = (0, c) if (c.subject, c.object) == (x, z) else (1, c.flipped())
                comp = int(cal.COMPOSE[a_.relation, b_.relation])
                if comp & c_.relation == 0 and (best is None or fa + fb + fc < best[0]):
                    best = (fa + fb + fc, a_, b_, c_, comp)
    if best is None:
        return ""
    _, a_, b_, c_, comp = best
    x, y, z = short(a_.subject), short(a_.object), short(b_.object)
    return (f"{x} {relation_text(a_.relation)} {y} and {y} {relation_text(b_.relation)} {z} leave only "
            f"{x} {relation_text(comp)} {z}, but {x} {relation_text(c_.relation)} {z} is "
            + ("implied (no relation stored)" if c_.implied else "stated"))


def find_conflicts(facts: list[Fact], *, boxed: set[str] = frozenset(), implied_dc: bool = False,
                   grid: set[str] = frozenset(), frame: dict[str, str] | None = None, max_conflicts: int = 10,
                   short: Callable[[str], str] = _angle_brackets) -> ConflictSearch:
    """Decide a set of RCC8 facts; name a minimal set of facts for each conflict found.

    Networks are decided per connected group of stated facts: groups share no
    stated fact, and with implied DC between them one group's regions can be
    placed far from another's, so the whole is consistent when every group is.

    Parameters
    ----------
    facts : list of Fact
        The stated facts, one per unordered pair and relation.
    boxed : set of str, optional
        The regions between which DC is implied where no fact is stated (with ``implied_dc``).
    implied_dc : bool, optional
        Read a pair of boxed regions without a fact as DC (else as unconstrained).
    grid : set of str, optional
        Cells of a grid, whose relations to each other are not stored: a pair of them is never implied DC.
    frame : dict, optional
        Boxed region to the frame its box belongs to (the graph whose relations were computed from it): DC is
        implied only between regions of one frame. One frame for all when None.
    max_conflicts : int, optional
        Stop after this many conflicts (the result says it is truncated).
    short : callable, optional
        Writes a region's name in the triangle explanations.

    Returns
    -------
    found : ConflictSearch

    Examples
    --------
    a TPP b and b TPP c hold together, but not with a DC c implied between boxed regions:

    >>> from sss_kb.qstrr.calculus import BASE, TPP
    >>> facts = [Fact("a", BASE[TPP], "b", (("stated", "g"),)), Fact("b", BASE[TPP], "c", (("stated", "g"),))]
    >>> find_conflicts(facts).consistent
    True
    >>> found = find_conflicts(facts, boxed={"a", "b", "c"}, implied_dc=True)
    >>> found.consistent, [f.implied for f in found.conflicts[0].facts]
    (False, [False, False, True])
    >>> print(found.conflicts[0].reason)
    <a> TPP <b> and <b> TPP <c> leave only <a> {TPP NTPP} <c>, but <a> DC <c> is implied (no relation stored)
    """
    oracle = _Oracle(facts, boxed, implied_dc, grid, frame)
    found = ConflictSearch(consistent=True)
    for component in _components(facts):
        remaining = list(component)
        while not oracle.consistent(remaining):
            found.consistent = False
            if len(found.conflicts) >= max_conflicts:
                found.truncated = True
                break
            core = quickxplain(oracle.consistent, [], remaining)
            if not core:
                break
            stated_core = core
            if implied_dc and oracle.consistent(core, implied=False):
                # the stated facts clash only with implied DCs: name the fewest of those too
                core = core + quickxplain(lambda fs: oracle.consistent(fs, implied=False), core,
                                          oracle.implied_facts(core))
            found.conflicts.append(Conflict(core, triangle_reason(core, short)))
            drop = stated_core[-1]
            remaining = [f for f in remaining if f is not drop]
    return found
