"""RCC8 relations from axis-aligned boxes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sss_kb.qstrr.geometry import DC, EC, EQ, NTPP, NTPPI, PO, TPP, TPPI, box_pair_relations, box_relations
from sss_kb.qstrr.relations import CONVERSE_NAMES, NAMES

CONVERSE = np.array([NAMES.index(CONVERSE_NAMES[n]) for n in NAMES])


def rel(a, b, eps=1e-6):
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = len(a) // 2
    return int(box_pair_relations(a[None, :d], a[None, d:], b[None, :d], b[None, d:], eps)[0])


@pytest.mark.parametrize("a,b,expected", [
    ((0, 0, 1, 1), (2, 2, 3, 3), DC),
    ((0, 0, 1, 1), (1, 0, 2, 1), EC),
    ((0, 0, 1, 1), (1, 1, 2, 2), EC),           # corner contact
    ((0, 0, 2, 2), (1, 1, 3, 3), PO),
    ((0, 0, 1, 1), (0, 0, 1, 1), EQ),
    ((0, 0, 1, 1), (0, 0, 2, 2), TPP),
    ((0, 0, 2, 2), (0, 0, 1, 1), TPPI),
    ((0.5, 0.5, 1, 1), (0, 0, 2, 2), NTPP),
    ((0, 0, 2, 2), (0.5, 0.5, 1, 1), NTPPI),
    ((0, 0, 0, 1, 1, 1), (1, 0, 0, 2, 1, 1), EC),
    ((0, 0, 0, 1, 1, 1), (0.2, 0.2, 0.2, 0.8, 0.8, 0.8), NTPPI),
])
def test_known_cases(a, b, expected):
    assert rel(a, b) == expected


def test_eps_tolerance():
    assert rel((0, 0, 1, 1), (1.005, 0, 2, 1), eps=0.01) == EC
    assert rel((0, 0, 1, 1), (1.005, 0, 2, 1), eps=0.001) == DC
    assert rel((0, 0, 1, 1), (0.004, 0, 1.003, 1), eps=0.01) == EQ


def test_zero_thickness_wall_inside_a_room_is_a_proper_part():
    i, j, r = box_relations([[0, 0, 0], [5, 2, 0]], [[10, 10, 3], [5, 8, 3]], eps=0.01)
    assert list(r) == [TPPI]  # the wall touches floor and ceiling, so it is a tangential proper part


def test_bad_boxes_are_refused():
    with pytest.raises(ValueError, match="finite"):
        box_relations([[0, 0, np.nan]], [[1, 1, 1]])
    with pytest.raises(ValueError, match="maximum below"):
        box_relations([[0, 0, 2]], [[1, 1, 1]])


boxes = st.lists(st.tuples(*[st.integers(0, 6)] * 3, *[st.integers(1, 4)] * 3), min_size=2, max_size=8)


@settings(max_examples=200, deadline=None)
@given(boxes)
def test_relations_are_converse_symmetric(bs):
    lo = np.array([b[:3] for b in bs], float)
    hi = lo + np.array([b[3:] for b in bs], float)
    n = len(bs)
    ii, jj = np.meshgrid(range(n), range(n), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    r = box_pair_relations(lo[ii], hi[ii], lo[jj], hi[jj]).reshape(n, n)
    assert (r == CONVERSE[r.T]).all()
    assert (np.diag(r) == EQ).all()


@settings(max_examples=200, deadline=None)
@given(boxes)
def test_relations_agree_with_sampled_points(bs):
    """Sampled on a half-unit lattice, the relation's point-set meaning holds."""
    lo = np.array([b[:3] for b in bs], float)
    hi = lo + np.array([b[3:] for b in bs], float)
    grid = np.stack(np.meshgrid(*[np.arange(0, 11, 0.5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    inside = [((grid > a) & (grid < b)).all(1) for a, b in zip(lo, hi, strict=True)]       # interiors
    closed = [((grid >= a) & (grid <= b)).all(1) for a, b in zip(lo, hi, strict=True)]
    i, j, r = box_relations(lo, hi)
    found = {(a, b): c for a, b, c in zip(i, j, r, strict=True)}
    for a in range(len(bs)):
        for b in range(a + 1, len(bs)):
            c = found.get((a, b), DC)
            if c == DC:
                assert not (closed[a] & closed[b]).any()
            elif c == EC:
                assert (closed[a] & closed[b]).any() and not (inside[a] & inside[b]).any()
            else:
                assert (inside[a] & inside[b]).any()
                if c in (TPP, NTPP, EQ):
                    assert not (closed[a] & ~closed[b]).any()
                if c in (TPPI, NTPPI, EQ):
                    assert not (closed[b] & ~closed[a]).any()
                if c == PO:
                    assert (inside[a] & ~closed[b]).any() and (inside[b] & ~closed[a]).any()


def full_network(n, i, j, r):
    from sss_kb.qstrr import calculus as cal
    from sss_kb.qstrr.network import Network

    net = Network.from_constraints(n, [])
    net.matrix[:] = cal.BASE[DC]
    np.fill_diagonal(net.matrix, cal.BASE[EQ])
    for a, b, c in zip(i, j, r, strict=True):
        net.matrix[a, b] = 1 << int(c)
        net.matrix[b, a] = cal.CONVERSE[1 << int(c)]
    return net


# Bounds on a coarse lattice plus jitter below eps, and flat boxes, so that equal-within-eps chains occur.
jittered = st.lists(st.tuples(*[st.integers(0, 5)] * 3, *[st.integers(0, 3)] * 3,
                              *[st.floats(-0.004, 0.004)] * 6), min_size=2, max_size=10)


@settings(max_examples=200, deadline=None)
@given(jittered, st.sampled_from([2, 3]))
def test_every_network_from_boxes_is_closed_and_consistent(bs, dims):
    b = np.array(bs, float)
    lo = b[:, :3] + b[:, 6:9]
    hi = np.maximum(b[:, :3] + b[:, 3:6] + b[:, 9:12], lo)
    lo, hi = lo[:, :dims], hi[:, :dims]
    i, j, r = box_relations(lo, hi, eps=0.01)
    net = full_network(len(b), i, j, r)
    closed, again = net.closure()
    assert closed and (again.matrix == net.matrix).all(), "geometry gave a network that closure refines"
    assert net.solve()[0]


def test_bounds_within_eps_are_equal_even_along_a_chain():
    # a EQ b within eps and b EQ c within eps: all three are one box, never A PO C
    lo = [[0, 0, 0], [0.006, 0, 0], [0.012, 0, 0]]
    hi = [[1, 1, 1], [1.006, 1, 1], [1.012, 1, 1]]
    i, j, r = box_relations(lo, hi, eps=0.01)
    assert list(r) == [EQ, EQ, EQ]


def test_flat_wall_on_a_room_face_overlaps_and_inside_is_a_part():
    room = ([0, 0, 0], [10, 10, 3])
    on_face = ([10, 2, 0], [10, 8, 3])
    inside = ([5, 2, 0.5], [5, 8, 2.5])
    i, j, r = box_relations([room[0], on_face[0], inside[0]], [room[1], on_face[1], inside[1]], eps=0.01)
    got = {(a, b): c for a, b, c in zip(i, j, r, strict=True)}
    assert got[(0, 1)] == PO and got[(0, 2)] == NTPPI and (1, 2) not in got


def test_many_boxes_use_the_sweep_not_all_pairs():
    rng = np.random.default_rng(0)
    lo = rng.uniform(0, 1000, (3000, 3))
    hi = lo + rng.uniform(0.5, 3, (3000, 3))
    i, j, r = box_relations(lo, hi, eps=0.01)
    ref_i, ref_j = np.triu_indices(200, 1)
    sub = box_pair_relations(lo[ref_i], hi[ref_i], lo[ref_j], hi[ref_j], eps=0)
    mine = {(a, b): c for a, b, c in zip(i, j, r, strict=True) if b < 200}
    assert mine == {(a, b): c for a, b, c in zip(ref_i, ref_j, sub, strict=True) if c != DC}


def voxel_box(lo, size):
    g = np.stack(np.meshgrid(*[np.arange(a, a + s) for a, s in zip(lo, size, strict=True)], indexing="ij"), -1)
    return g.reshape(-1, 3)


@settings(max_examples=150, deadline=None)
@given(boxes)
def test_voxel_regions_that_are_boxes_relate_as_the_boxes(bs):
    """A block of voxels is the box it fills, so both routes give the same relation."""
    from sss_kb.qstrr.geometry import voxel_relations

    lo = np.array([b[:3] for b in bs])
    size = np.array([b[3:] for b in bs])
    vi, vj, vr = voxel_relations([voxel_box(a, s) for a, s in zip(lo, size, strict=True)])
    bi, bj, br = box_relations(lo.astype(float), (lo + size).astype(float), eps=0.01)
    assert list(zip(vi, vj, vr, strict=True)) == list(zip(bi, bj, br, strict=True))


def test_voxel_relations_of_shapes_boxes_cannot_tell_apart():
    from sss_kb.qstrr.geometry import voxel_relation, voxelise

    ring = np.array([(x, y, 0) for x in range(5) for y in range(5) if x in (0, 4) or y in (0, 4)])
    centre = np.array([[2, 2, 0]])
    assert voxel_relation(centre, ring) == DC                   # boxes would say NTPP
    assert voxel_relation(np.array([[1, 1, 0]]), ring) == EC    # touches the ring's inner corner
    assert voxel_relation(ring[:3], ring) == TPP
    pts = np.array([[0.05, 0.05, 0.05], [0.15, 0.05, 0.05], [0.12, 0.01, 0.09]])
    assert voxelise(pts, 0.1).tolist() == [[0, 0, 0], [1, 0, 0]]
    with pytest.raises(ValueError, match="finite"):
        voxelise(np.array([[0, 0, np.inf]]), 0.1)
    with pytest.raises(ValueError, match="positive"):
        voxelise(pts, 0)
