"""The RCC8 calculus, algebraic closure, consistency search and the CSP format."""

import itertools

import numpy as np
import pytest
from conftest import run_sss
from hypothesis import given, settings
from hypothesis import strategies as st

from sss_kb.qstrr import calculus as cal
from sss_kb.qstrr.closure import algebraic_closure
from sss_kb.qstrr.geometry import box_pair_relations
from sss_kb.qstrr.network import CSPFormatError, Network, parse_csp, random_network, write_csp
from sss_kb.qstrr.search import solve


def grid_boxes(top: int = 5):
    """Every 2D box with integer corners in 0..top (no flat ones)."""
    spans = [(a, b) for a in range(top + 1) for b in range(a + 1, top + 1)]
    boxes = [(x0, y0, x1, y1) for (x0, x1), (y0, y1) in itertools.product(spans, spans)]
    return np.array(boxes, float)


@pytest.fixture(scope="module")
def box_table():
    b = grid_boxes()
    n = len(b)
    ii, jj = np.meshgrid(range(n), range(n), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    rel = box_pair_relations(b[ii, :2], b[ii, 2:], b[jj, :2], b[jj, 2:], eps=0).reshape(n, n)
    return rel


def test_composition_table_is_sound_and_every_entry_occurs_on_sampled_boxes(box_table):
    """For all box triples a, b, c: rel(a, c) lies in rel(a, b) o rel(b, c); and each entry is met."""
    r = box_table.astype(np.int64)
    seen = np.zeros((8, 8, 8), dtype=bool)
    for a in range(len(r)):
        ab = r[a][:, None]          # over b
        ac = r[a][None, :]          # over c
        bc = r                      # (b, c)
        seen[np.broadcast_to(ab, bc.shape), bc, np.broadcast_to(ac, bc.shape)] = True
    table = np.array([[[cal.BASE_COMPOSE[x, y] >> z & 1 for z in range(8)] for y in range(8)] for x in range(8)],
                     dtype=bool)
    assert not (seen & ~table).any(), "a box triple breaks the composition table"
    assert (seen == table).all(), "an entry of the composition table never occurs on boxes"


def test_converse_table_matches_boxes(box_table):
    assert (cal.CONVERSE[(1 << box_table.astype(np.int64))] == (1 << box_table.T.astype(np.int64))).all()
    for r in range(256):
        assert cal.CONVERSE[cal.CONVERSE[r]] == r
        for s in range(0, 256, 17):
            assert cal.CONVERSE[cal.COMPOSE[r, s]] == cal.COMPOSE[cal.CONVERSE[s], cal.CONVERSE[r]]


def test_h8_is_a_subalgebra_of_147_relations_and_splits_cover_exactly():
    h8 = [r for r in range(256) if cal.IN_H8[r]]
    assert len(h8) == 147 and all(cal.IN_H8[b] for b in cal.BASE) and cal.IN_H8[cal.UNIVERSAL]
    assert not cal.IN_H8[cal.parse_relation("EQ NTPP")] and not cal.IN_H8[cal.parse_relation("TPP TPPi")]
    for r in h8:
        assert cal.IN_H8[cal.CONVERSE[r]]
        for s in h8:
            assert cal.IN_H8[cal.COMPOSE[r, s]] and (r & s == 0 or cal.IN_H8[r & s])
    for r in range(1, 256):
        pieces = cal.SPLITS[r, :cal.SPLIT_COUNT[r]]
        assert np.bitwise_or.reduce(pieces) == r and all(cal.IN_H8[p] for p in pieces)
        assert (cal.SPLIT_COUNT[r] == 1) == bool(cal.IN_H8[r])


def test_relation_text_round_trips_and_refuses_unknown_names():
    assert cal.parse_relation("( TPP TPPI )") == cal.parse_relation("tpp tppi") == 0b110000
    assert cal.parse_relation("*") == cal.UNIVERSAL
    assert cal.format_relation(cal.parse_relation("DC NTPPi"), upper=True) == "( DC NTPPI )"
    with pytest.raises(ValueError, match="unknown RCC8 base relation 'XY'"):
        cal.parse_relation("DC XY")


ISSUE_EXAMPLE = """2 #issue
0 1 ( TPP DC )
1 2 ( TPP EC )
0 2 ( TPPI EQ )
.
"""


def test_the_issue_network_is_inconsistent():
    (net,) = parse_csp(ISSUE_EXAMPLE)
    assert net.solve() == (False, None)
    assert net.closure()[0] is False


def naive_closure(m):
    """Path consistency by sweeping every triangle until nothing changes (the definition, slowly)."""
    m = m.copy()
    n = len(m)
    changed = True
    while changed:
        changed = False
        for i, j, k in itertools.product(range(n), repeat=3):
            t = m[i, k] & cal.COMPOSE[m[i, j], m[j, k]]
            if t != m[i, k]:
                if t == 0:
                    return False, None
                m[i, k], changed = t, True
    return True, m


networks = st.integers(3, 7).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1), st.integers(1, 255)),
                         max_size=n * n)))


@settings(max_examples=150, deadline=None)
@given(networks)
def test_closure_kernel_equals_the_definition(spec):
    n, cons = spec
    net = Network.from_constraints(n, cons)
    ok, closed = net.closure()
    ok_ref, ref = naive_closure(net.matrix)
    assert ok == ok_ref
    if ok:
        assert (closed.matrix == ref).all()


def brute_force(m) -> bool:
    """Consistency by trying base relations on each pair in turn (closure decides base-relation networks)."""
    ok, m = naive_closure(m)
    if not ok:
        return False
    n = len(m)
    for i in range(n):
        for j in range(i + 1, n):
            if cal.SIZE[m[i, j]] > 1:
                for b in range(8):
                    if m[i, j] >> b & 1:
                        m2 = m.copy()
                        m2[i, j], m2[j, i] = 1 << b, cal.CONVERSE[1 << b]
                        if brute_force(m2):
                            return True
                return False
    return True


@settings(max_examples=120, deadline=None)
@given(networks)
def test_search_agrees_with_brute_force_and_its_scenario_is_a_solution(spec):
    n, cons = spec
    net = Network.from_constraints(n, cons)
    ok, scen = net.solve(scenario=True)
    assert ok == brute_force(net.matrix)
    if ok:
        s = scen.matrix
        assert (cal.SIZE[s] == 1).all(), "a scenario holds one base relation per pair"
        assert (s & ~net.matrix == 0).all(), "a scenario refines the network"
        closed, again = Network(s.copy()).closure()
        assert closed and (again.matrix == s).all(), "a scenario of base relations is algebraically closed"


def test_closed_but_inconsistent_random_networks_are_decided_correctly():
    """Closure passes these, the search refutes them, and the search over base relations agrees.

    That search relies only on closure deciding base-relation networks (the closure
    kernel is checked against the definition above), not on the H8 tables. It can
    take very long on a few networks, so it gets a node budget; most are decided.
    """
    rng = np.random.default_rng(7)
    traps = checked = 0
    for _ in range(150):
        net = random_network(20, 12, None, rng, labels=cal.OUTSIDE_H8)
        closed = net.closure()[0]
        ok, _, _ = solve(net.matrix)
        ok_base, _, _ = solve(net.matrix, split="base", max_nodes=20_000)
        if ok_base is not None:
            assert ok == ok_base
            checked += 1
        if closed and not ok:
            traps += 1
    assert checked >= 140
    assert traps >= 5, f"only {traps} closed but inconsistent networks in the sample"


def test_random_networks_follow_a_n_d_l():
    assert len(cal.OUTSIDE_H8) == 108 and not cal.IN_H8[cal.OUTSIDE_H8].any()
    rng = np.random.default_rng(0)
    net = random_network(200, 9.5, 4.0, rng)
    cons = net.constraints()
    assert abs(2 * len(cons) / 200 - 9.5) < 1.0
    assert abs(np.mean([cal.SIZE[r] for _, _, r in cons]) - 4.0) < 0.3
    assert (net.matrix == cal.CONVERSE[net.matrix.T]).all()


def test_closure_input_checks():
    with pytest.raises(ValueError, match="square uint8"):
        algebraic_closure(np.zeros((2, 3), np.uint8))
    m = Network.universal(2).matrix
    m[0, 1] = 0
    assert algebraic_closure(m) is False


def test_csp_round_trip_and_several_networks():
    rng = np.random.default_rng(3)
    nets = [random_network(12, 5, 3, rng, name=f"#r{k}") for k in range(3)]
    back = parse_csp(write_csp(nets))
    assert [b.name for b in back] == ["#r0", "#r1", "#r2"]
    assert all((a.matrix == b.matrix).all() for a, b in zip(nets, back, strict=True))


@pytest.mark.parametrize("text,message", [
    ("2 #a\n0 1 ( DC FOO )\n.\n", r"<text>:2: unknown RCC8 base relation 'FOO'"),
    ("2 #a\n0 1 ( DC )\n", r"no closing '\.' line"),
    ("2 #a\n0 3 ( DC )\n.\n", r"<text>:2: node 3 is above the header's largest index 2"),
    ("#a\n0 1 ( DC )\n.\n", r"<text>:1: expected a network header"),
    ("2 #a\n0 1 DC\n.\n", r"<text>:2: expected a constraint"),
    ("2 #a\n0 1 ( )\n.\n", r"<text>:2: empty relation"),
])
def test_csp_errors_name_the_line(text, message):
    with pytest.raises(CSPFormatError, match=message):
        parse_csp(text)


@pytest.mark.e2e
@pytest.mark.slow
def test_rcc8_check_command(tmp_path):
    f = tmp_path / "nets.csp"
    f.write_text(ISSUE_EXAMPLE + "2 #chain\n0 1 ( NTPP )\n1 2 ( TPP NTPP )\n.\n")
    p = run_sss("rcc8", "check", str(f))
    assert p.returncode == 0 and p.stdout.splitlines() == ["#issue: 0", "#chain: 1"]
    p = run_sss("rcc8", "check", str(f), "--scenario", in_process=True)
    (scen,) = parse_csp(p.stdout.split("\n", 2)[2])
    assert scen.matrix[0, 2] == cal.BASE[cal.NTPP] and (cal.SIZE[scen.matrix] == 1).all()
    assert run_sss("rcc8", "check", str(f), "--closure-only",
                   in_process=True).stdout.splitlines() == ["#issue: 0", "#chain: 1"]
    bad = tmp_path / "bad.csp"
    bad.write_text("2 #x\n0 1 ( FOO )\n.\n")
    p = run_sss("rcc8", "check", str(bad), in_process=True)
    assert p.returncode == 1 and "bad.csp:2: unknown RCC8 base relation 'FOO'" in p.stderr


@pytest.mark.e2e
def test_qstrr_is_pure_maths_and_the_vocabulary_needs_no_kernels():
    """The RCC8 reasoner imports no RDF module, and the knowledge base's vocabulary names the relations
    without loading the reasoner's numba kernels."""
    import subprocess
    import sys

    code = ("import importlib, sys\n"
            "import sss_kb.qstrr as q\n"
            "for m in ('relations', 'calculus', 'closure', 'search', 'conflicts', 'network', 'geometry'):\n"
            "    importlib.import_module('sss_kb.qstrr.' + m)\n"
            "assert q.Network and q.box_relations and q.find_conflicts\n"
            "rdf = ('rdflib', 'pyoxigraph')\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in rdf or m == 'sss_kb.vocab'))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.strip().splitlines()[-1] == "[]"
    code = ("import sys, sss_kb.vocab, sss_kb.store\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'numba' or m == 'sss_kb.qstrr.calculus'))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.strip().splitlines()[-1] == "[]"
