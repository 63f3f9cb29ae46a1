"""The RCC8 calculus: base relations, converse, composition, and the tractable subclass H8.

A relation is a set of base relations held as an 8-bit mask, bit ``b`` for
base relation ``b`` in the order of :data:`sss_kb.qstrr.relations.NAMES`
(DC=0, EC=1, PO=2, EQ=3, TPP=4, TPPi=5, NTPP=6, NTPPi=7). ``0`` is the empty
relation (a contradiction) and ``255`` the universal one (nothing known).

:data:`CONVERSE` and :data:`COMPOSE` extend the base tables to every one of
the 256 relations, so the reasoners look a composition up instead of
computing it.

:data:`IN_H8` marks Renz and Nebel's maximal tractable subclass H8 (147
relations, 148 when the empty one is counted as they do): a network whose
labels all lie in H8 is consistent exactly when algebraic closure does not
derive the empty relation, so a search only has to split the other labels
(:data:`SPLITS`) into H8 pieces.

Examples
--------
>>> relation_names(compose(BASE[TPP], BASE[NTPP]))
['NTPP']
>>> format_relation(converse(parse_relation("TPP EC")))
'( EC TPPi )'
"""

from __future__ import annotations

import re

import numpy as np

from .relations import CONVERSE_BASE, CONVERSE_NAMES, DC, EC, EQ, NAMES, NTPP, NTPPI, PO, TPP, TPPI

__all__ = [
    "DC", "EC", "PO", "EQ", "TPP", "TPPI", "NTPP", "NTPPI", "NAMES", "CONVERSE_NAMES", "BASE", "EMPTY", "UNIVERSAL",
    "BASE_COMPOSE", "CONVERSE", "COMPOSE", "SIZE", "IN_H8", "OUTSIDE_H8", "SPLITS", "SPLIT_COUNT",
    "parse_relation", "relation_names", "format_relation", "converse", "compose",
]

BASE = tuple(1 << b for b in range(8))   # the mask of each base relation
EMPTY = 0
UNIVERSAL = 0xFF

# Composition of base relations: row = relation of a to b, column = relation of b to c,
# entry = the possible relations of a to c (Randell, Cui and Cohn; Egenhofer's table).
_ALL = "DC EC PO EQ TPP TPPi NTPP NTPPi"
_TABLE = {
    "DC":    ["*", "DC EC PO TPP NTPP", "DC EC PO TPP NTPP", "DC", "DC EC PO TPP NTPP", "DC",
              "DC EC PO TPP NTPP", "DC"],
    "EC":    ["DC EC PO TPPi NTPPi", "DC EC PO EQ TPP TPPi", "DC EC PO TPP NTPP", "EC", "EC PO TPP NTPP",
              "DC EC", "PO TPP NTPP", "DC"],
    "PO":    ["DC EC PO TPPi NTPPi", "DC EC PO TPPi NTPPi", "*", "PO", "PO TPP NTPP",
              "DC EC PO TPPi NTPPi", "PO TPP NTPP", "DC EC PO TPPi NTPPi"],
    "EQ":    ["DC", "EC", "PO", "EQ", "TPP", "TPPi", "NTPP", "NTPPi"],
    "TPP":   ["DC", "DC EC", "DC EC PO TPP NTPP", "TPP", "TPP NTPP", "DC EC PO EQ TPP TPPi",
              "NTPP", "DC EC PO TPPi NTPPi"],
    "TPPi":  ["DC EC PO TPPi NTPPi", "EC PO TPPi NTPPi", "PO TPPi NTPPi", "TPPi", "PO EQ TPP TPPi",
              "TPPi NTPPi", "PO TPP NTPP", "NTPPi"],
    "NTPP":  ["DC", "DC", "DC EC PO TPP NTPP", "NTPP", "NTPP", "DC EC PO TPP NTPP", "NTPP", "*"],
    "NTPPi": ["DC EC PO TPPi NTPPi", "PO TPPi NTPPi", "PO TPPi NTPPi", "NTPPi", "PO TPPi NTPPi",
              "NTPPi", "PO EQ TPP TPPi NTPP NTPPi", "NTPPi"],
}
_INDEX = {name.upper(): b for b, name in enumerate(NAMES)}


def parse_relation(text: str) -> int:
    """The mask of a relation written as base-relation names.

    Parameters
    ----------
    text : str
        Names in any case, separated by spaces, commas or ``|`` and optionally in brackets
        (``"DC EC"``, ``"( TPP TPPI )"``); ``"*"`` is the universal relation.

    Returns
    -------
    mask : int

    Examples
    --------
    >>> parse_relation("( DC ec )"), parse_relation("*")
    (3, 255)
    """
    words = [w for w in re.split(r"[\s,(){}|]+", text) if w]
    if words == ["*"]:
        return UNIVERSAL
    mask = 0
    for w in words:
        b = _INDEX.get(w.upper())
        if b is None:
            raise ValueError(f"unknown RCC8 base relation {w!r}; expected one of {', '.join(NAMES)}")
        mask |= 1 << b
    return mask


def relation_names(mask: int) -> list[str]:
    """The base-relation names in a relation, in calculus order.

    Parameters
    ----------
    mask : int
        The relation, a set of base relations (bit ``b`` for base relation ``b``).

    Returns
    -------
    names : list of str
        From DC, EC, PO, EQ, TPP, TPPi, NTPP, NTPPi; empty for the empty relation.

    Examples
    --------
    >>> relation_names(0b10010)
    ['EC', 'TPP']
    """
    return [NAMES[b] for b in range(8) if mask >> b & 1]


def format_relation(mask: int, *, upper: bool = False) -> str:
    """A relation written as CSP files write it: ``"( DC EC )"``.

    Parameters
    ----------
    mask : int
        The relation, a set of base relations.
    upper : bool, optional
        Write TPPi and NTPPi in upper case, TPPI and NTPPI, as GQR does.

    Returns
    -------
    text : str
        The base-relation names in calculus order, in brackets; ``"(  )"`` for the empty relation.

    Examples
    --------
    >>> format_relation(BASE[DC] | BASE[NTPPI], upper=True)
    '( DC NTPPI )'
    """
    names = relation_names(mask)
    return "( " + " ".join(n.upper() if upper else n for n in names) + " )"


def _base_tables() -> np.ndarray:
    comp = np.zeros((8, 8), dtype=np.uint8)
    for a, row in _TABLE.items():
        for b, entry in enumerate(row):
            comp[_INDEX[a.upper()], b] = parse_relation(_ALL if entry == "*" else entry)
    return comp


BASE_COMPOSE = _base_tables()


def _converse_table() -> np.ndarray:
    conv = np.zeros(256, dtype=np.uint8)
    for r in range(256):
        conv[r] = sum(1 << CONVERSE_BASE[b] for b in range(8) if r >> b & 1)
    return conv


def _compose_table() -> np.ndarray:
    # Composition distributes over union: build row by row from single base relations.
    single = np.zeros((8, 256), dtype=np.uint8)
    for a in range(8):
        for r in range(256):
            acc = 0
            for b in range(8):
                if r >> b & 1:
                    acc |= int(BASE_COMPOSE[a, b])
            single[a, r] = acc
    comp = np.zeros((256, 256), dtype=np.uint8)
    for r in range(256):
        for a in range(8):
            if r >> a & 1:
                comp[r] |= single[a]
    return comp


CONVERSE = _converse_table()      # CONVERSE[r]: the relation of b to a when r is that of a to b
COMPOSE = _compose_table()        # COMPOSE[r, s]: what a to c can be when a r b and b s c
SIZE = np.array([bin(r).count("1") for r in range(256)], dtype=np.uint8)   # base relations in each relation


def converse(mask: int) -> int:
    """The converse of a relation: the relation of b to a when ``mask`` is that of a to b.

    Parameters
    ----------
    mask : int
        The relation of a to b, a set of base relations.

    Returns
    -------
    converse : int
        The relation of b to a: TPP and NTPP become TPPi and NTPPi and back, the others stay.

    Examples
    --------
    >>> relation_names(converse(parse_relation("TPP NTPPi DC")))
    ['DC', 'TPPi', 'NTPP']
    """
    return int(CONVERSE[mask])


def compose(r: int, s: int) -> int:
    """The composition of two relations: what a to c can be when a ``r`` b and b ``s`` c.

    Parameters
    ----------
    r : int
        The relation of a to b.
    s : int
        The relation of b to c.

    Returns
    -------
    composition : int
        Every base relation that a to c can hold; the universal relation when nothing follows.

    Examples
    --------
    >>> relation_names(compose(BASE[EC], BASE[NTPP]))
    ['PO', 'TPP', 'NTPP']
    >>> compose(BASE[DC], BASE[DC]) == UNIVERSAL
    True
    """
    return int(COMPOSE[r, s])


def _in_h8(r: int) -> bool:
    """Renz and Nebel's H8: the relations whose propositional encoding is Horn.

    Outside it are the relations holding EQ and NTPP but not TPP (or their
    converses), and those holding a part and an inverse part but not PO.
    """
    def has(b: int) -> bool:
        return bool(r >> b & 1)

    if has(EQ) and has(NTPP) and not has(TPP):
        return False
    if has(EQ) and has(NTPPI) and not has(TPPI):
        return False
    if (has(TPP) or has(NTPP)) and (has(TPPI) or has(NTPPI)) and not has(PO):
        return False
    return r != EMPTY


IN_H8 = np.array([_in_h8(r) for r in range(256)], dtype=np.bool_)
OUTSIDE_H8 = (np.flatnonzero(~IN_H8[1:]) + 1).astype(np.uint8)   # the 108 relations a search has to split


def _splits() -> tuple[np.ndarray, np.ndarray]:
    """For each relation, the fewest maximal H8 relations whose union it is (largest first)."""
    h8 = [r for r in range(256) if IN_H8[r]]
    pieces = np.zeros((256, 8), dtype=np.uint8)
    count = np.zeros(256, dtype=np.uint8)
    for r in range(1, 256):
        if IN_H8[r]:
            pieces[r, 0], count[r] = r, 1
            continue
        maximal = [s for s in h8 if s & ~r == 0 and not any(t != s and t & s == s and t & ~r == 0 for t in h8)]
        best = None
        for k in range(1, len(maximal) + 1):
            best = _cover(r, maximal, k)
            if best:
                break
        best.sort(key=lambda s: -int(SIZE[s]))
        pieces[r, :len(best)], count[r] = best, len(best)
    return pieces, count


def _cover(r: int, options: list[int], k: int, start: int = 0, acc: int = 0, chosen=()) -> list[int] | None:
    if k == 0:
        return list(chosen) if acc == r else None
    for i in range(start, len(options)):
        found = _cover(r, options, k - 1, i + 1, acc | options[i], chosen + (options[i],))
        if found:
            return found
    return None


SPLITS, SPLIT_COUNT = _splits()
