"""The eight RCC8 base relations: their names, their numbers and their converses.

A base relation is numbered by its place in :data:`NAMES`; the calculus
(:mod:`sss_kb.qstrr.calculus`) holds a set of them as an 8-bit mask with bit
``b`` for base relation ``b``. This module needs nothing but Python, so the
knowledge base's vocabulary can name the relations without loading the
calculus's tables.

Examples
--------
>>> NAMES[TPP], CONVERSE_NAMES["TPP"]
('TPP', 'TPPi')
"""

DC, EC, PO, EQ, TPP, TPPI, NTPP, NTPPI = range(8)

# Disconnected, externally connected, partial overlap, equal, tangential and non-tangential proper part,
# and the inverses of the proper parts.
NAMES = ("DC", "EC", "PO", "EQ", "TPP", "TPPi", "NTPP", "NTPPi")

# The converse of each base relation, by number: a TPP b exactly when b TPPi a.
CONVERSE_BASE = (DC, EC, PO, EQ, TPPI, TPP, NTPPI, NTPP)
CONVERSE_NAMES = {NAMES[b]: NAMES[c] for b, c in enumerate(CONVERSE_BASE)}
