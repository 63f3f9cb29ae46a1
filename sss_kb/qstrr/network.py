r"""RCC8 constraint networks: building them, random instances, and the CSP text format.

The CSP format is the one qualitative reasoners such as GQR exchange::

    2 #example            <- largest node index, then the network's name
    0 1 ( TPP DC )        <- a constraint: node i, node j, the relation of i to j
    1 2 ( TPP EC )
    .                     <- ends the network; a file may hold several

Pairs without a line are unconstrained (the universal relation). Base
relation names are read in any case; they are written in upper case as GQR
writes them (TPPI, NTPPI).

Examples
--------
>>> (net,) = parse_csp("2 #example\n0 1 ( TPP NTPP )\n1 2 ( TPP NTPP )\n0 2 ( DC EC NTPP )\n.\n")
>>> net.n, net.name
(3, '#example')
>>> ok, closed = net.closure()
>>> print(closed.to_csp(), end="")
2 #example
0 1 ( TPP NTPP )
0 2 ( NTPP )
1 2 ( TPP NTPP )
.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import calculus as cal
from .closure import algebraic_closure
from .search import solve


class CSPFormatError(ValueError):
    """A CSP file that cannot be read, with the line that is wrong."""


@dataclass
class Network:
    """An RCC8 network over nodes ``0 .. n-1`` held as an ``(n, n)`` matrix of relation masks.

    Parameters
    ----------
    matrix : (n, n) uint8 array
        ``matrix[i, j]`` is the relation of node i to node j; EQ on the diagonal, converses across it.
    name : str, optional
        The network's name, ``#name`` in CSP files.
    nodes : list, optional
        A label per node (an IRI, a name).

    Examples
    --------
    >>> net = Network.from_constraints(3, [(0, 1, cal.BASE[cal.TPP]), (1, 2, cal.BASE[cal.DC])])
    >>> ok, scenario = net.solve(scenario=True)
    >>> ok, cal.relation_names(scenario.matrix[0, 2])
    (True, ['DC'])
    """

    matrix: np.ndarray
    name: str = ""
    nodes: list = field(default_factory=list)   # optional labels (IRIs, names) per node index

    @classmethod
    def universal(cls, n: int, name: str = "", nodes=None) -> Network:
        """A network of ``n`` nodes with nothing known: every pair universal, EQ on the diagonal."""
        if n < 0:
            raise ValueError(f"a network needs a non-negative node count, got {n}")
        m = np.full((n, n), cal.UNIVERSAL, dtype=np.uint8)
        np.fill_diagonal(m, cal.BASE[cal.EQ])
        return cls(m, name, list(nodes) if nodes is not None else [])

    @classmethod
    def from_constraints(cls, n: int, constraints, name: str = "", nodes=None) -> Network:
        """A network with each ``(i, j, mask)`` intersected into its pair (and the converse into ``(j, i)``)."""
        net = cls.universal(n, name, nodes)
        for i, j, r in constraints:
            net.constrain(i, j, r)
        return net

    @property
    def n(self) -> int:
        """The number of nodes."""
        return self.matrix.shape[0]

    def constrain(self, i: int, j: int, relation: int) -> None:
        """Intersect the relation of node ``i`` to node ``j`` with ``relation`` (and its converse the other way)."""
        n = self.n
        if not (0 <= i < n and 0 <= j < n):
            raise ValueError(f"constraint {i} {j} names a node outside 0..{n - 1}")
        if not 0 <= relation <= 255:
            raise ValueError(f"relation mask {relation} is not an 8-bit set")
        if i == j:
            self.matrix[i, i] &= relation & cal.BASE[cal.EQ]
            return
        self.matrix[i, j] &= relation
        self.matrix[j, i] = cal.CONVERSE[self.matrix[i, j]]

    def constraints(self) -> list[tuple[int, int, int]]:
        """The pairs ``i < j`` that are not universal, with their relation."""
        ii, jj = np.nonzero(np.triu(self.matrix != cal.UNIVERSAL, 1))
        return [(int(i), int(j), int(self.matrix[i, j])) for i, j in zip(ii, jj, strict=True)]

    def closure(self) -> tuple[bool, Network]:
        """(closed without an empty relation, the closed network)."""
        m = self.matrix.copy()
        ok = algebraic_closure(m)
        return ok, Network(m, self.name, self.nodes)

    def solve(self, *, scenario: bool = False) -> tuple[bool, Network | None]:
        """(consistent, a refinement in H8 or with ``scenario`` a solution)."""
        ok, m, _ = solve(self.matrix, scenario=scenario)
        return ok, (Network(m, self.name, self.nodes) if ok else None)

    def to_csp(self) -> str:
        """The network in the CSP text format: a header, one line per constrained pair ``i < j``, then ``.``."""
        lines = [f"{max(self.n - 1, 0)} {self.name or '#network'}"]
        lines += [f"{i} {j} {cal.format_relation(r, upper=True)}" for i, j, r in self.constraints()]
        lines.append(".")
        return "\n".join(lines) + "\n"


def random_network(n: int, degree: float, label_size: float | None, rng: np.random.Generator, name: str = "",
                   labels=None) -> Network:
    """A random RCC8 network of Renz and Nebel's model A(n, d, l).

    Each pair is constrained with probability d / (n - 1), and each base relation
    is in its label with probability l / 8 (an empty draw is drawn again); or,
    with ``labels``, each label is drawn from those.

    Parameters
    ----------
    n : int
        The number of nodes, at least 2.
    degree : float
        d, the average number of constrained pairs per node.
    label_size : float or None
        l, the average number of base relations per label; unused with ``labels``.
    rng : numpy.random.Generator
        The source of randomness.
    name : str, optional
        The network's name, ``#name`` in CSP files.
    labels : sequence of int, optional
        The relation masks to draw labels from (e.g. :data:`~sss_kb.qstrr.calculus.OUTSIDE_H8`).

    Returns
    -------
    net : Network

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> net = random_network(50, 4.0, 4.0, rng, name="#a")
    >>> net.n, net.name, all(r != cal.EMPTY for _, _, r in net.constraints())
    (50, '#a', True)

    With d = n - 1 every pair is constrained; here every label lies outside H8:

    >>> hard = random_network(20, 19.0, None, rng, labels=cal.OUTSIDE_H8)
    >>> len(hard.constraints()), any(cal.IN_H8[r] for _, _, r in hard.constraints())
    (190, False)
    """
    if n < 2:
        raise ValueError("a random network needs at least two nodes")
    net = Network.universal(n, name)
    ii, jj = np.triu_indices(n, 1)
    chosen = rng.random(len(ii)) < degree / (n - 1)
    ii, jj = ii[chosen], jj[chosen]
    if labels is not None:
        masks = rng.choice(np.asarray(labels, dtype=np.uint8), len(ii))
    else:
        masks = np.zeros(len(ii), dtype=np.int64)
        todo = np.arange(len(ii))
        while len(todo):
            bits = rng.random((len(todo), 8)) < label_size / 8
            masks[todo] = (bits * (1 << np.arange(8))).sum(1)
            todo = todo[masks[todo] == 0]
    net.matrix[ii, jj] = masks
    net.matrix[jj, ii] = cal.CONVERSE[masks]
    return net


_HEADER = re.compile(r"^\s*(\d+)\s*(#.*)?$")
_LINE = re.compile(r"^\s*(\d+)\s+(\d+)\s*\(([^()]*)\)\s*$")


def parse_csp(text: str, source: str = "<text>") -> list[Network]:
    r"""Every network in ``text``, in the CSP format.

    Parameters
    ----------
    text : str
        One or more networks (see the module notes).
    source : str, optional
        The name error messages give the text (a file name).

    Returns
    -------
    networks : list of Network

    Raises
    ------
    CSPFormatError
        Naming the line at fault.

    Examples
    --------
    >>> [(net.name, net.constraints()) for net in parse_csp("1 #a\n0 1 ( EC )\n.\n1\n.\n")]
    [('#a', [(0, 1, 2)]), ('#2', [])]
    """
    networks: list[Network] = []
    net = None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        where = f"{source}:{lineno}"
        if net is None:
            m = _HEADER.match(line)
            if not m:
                raise CSPFormatError(f"{where}: expected a network header '<max node index> #name', got {raw!r}")
            name = (m.group(2) or f"#{len(networks) + 1}").strip()
            size = int(m.group(1)) + 1
            if size > 20000:
                raise CSPFormatError(f"{where}: {size} nodes is more than this reasoner takes (20000)")
            net = Network.universal(size, name)
            continue
        if line == ".":
            networks.append(net)
            net = None
            continue
        m = _LINE.match(line)
        if not m:
            raise CSPFormatError(f"{where}: expected a constraint 'i j ( REL ... )' or '.', got {raw!r}")
        i, j = int(m.group(1)), int(m.group(2))
        if i >= net.n or j >= net.n:
            raise CSPFormatError(f"{where}: node {max(i, j)} is above the header's largest index {net.n - 1}")
        try:
            rel = cal.parse_relation(m.group(3))
        except ValueError as e:
            raise CSPFormatError(f"{where}: {e}") from None
        if rel == 0:
            raise CSPFormatError(f"{where}: empty relation between {i} and {j}")
        net.constrain(i, j, rel)
    if net is not None:
        raise CSPFormatError(f"{source}: network {net.name} has no closing '.' line (truncated file?)")
    return networks


def read_csp(path: str | Path) -> list[Network]:
    r"""Every network in a CSP file (see :func:`parse_csp`).

    Parameters
    ----------
    path : str or Path
        The file, in UTF-8.

    Returns
    -------
    networks : list of Network

    Raises
    ------
    CSPFormatError
        Naming the file and line at fault.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "rooms.csp").write_text("1 #rooms\n0 1 ( TPP NTPP )\n.\n")
    ...     (net,) = read_csp(Path(tmp) / "rooms.csp")
    >>> net.name, [(i, j, cal.relation_names(r)) for i, j, r in net.constraints()]
    ('#rooms', [(0, 1, ['TPP', 'NTPP'])])
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise CSPFormatError(f"{path}: not a text file") from None
    return parse_csp(text, str(path))


def write_csp(networks, path: str | Path | None = None) -> str:
    """The networks in the CSP format, also written to ``path`` when given.

    Parameters
    ----------
    networks : iterable of Network
        The networks, written one after the other.
    path : str or Path, optional
        The file to write (UTF-8, replaced).

    Returns
    -------
    text : str
        The networks in the CSP format.

    Examples
    --------
    >>> net = Network.from_constraints(3, [(0, 1, cal.parse_relation("TPP")), (1, 2, cal.parse_relation("DC EC"))],
    ...                                name="#rooms")
    >>> print(write_csp([net]), end="")
    2 #rooms
    0 1 ( TPP )
    1 2 ( DC EC )
    .
    """
    text = "".join(net.to_csp() for net in networks)
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text
