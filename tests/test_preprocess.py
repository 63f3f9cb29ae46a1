"""Radius filter and PCA normals against brute force, Open3D and analytic surfaces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from extractors.preprocess import PreprocessParams, estimate_normals, preprocess, radius_filter


def brute_keep(xyz, radius, k):
    tree = cKDTree(xyz)
    counts = np.array([len(v) for v in tree.query_ball_point(xyz, radius * (1 - 1e-12))]) - 1
    return counts >= k


@settings(max_examples=60, deadline=None)
@given(st.integers(20, 400), st.floats(0.05, 0.6), st.integers(1, 12), st.integers(0, 2 ** 31))
def test_radius_filter_matches_brute_force(n, radius, k, seed):
    rng = np.random.default_rng(seed)
    xyz = np.vstack([rng.normal(0, 0.3, (n, 3)), rng.uniform(-3, 3, (n // 4, 3))])
    assert np.array_equal(radius_filter(xyz, radius=radius, min_neighbours=k), brute_keep(xyz, radius, k))


def test_radius_filter_keeps_exactly_what_open3d_keeps():
    import open3d as o3d

    rng = np.random.default_rng(3)
    xyz = np.vstack([rng.normal(0, 0.5, (20000, 3)), rng.uniform(-5, 5, (3000, 3))])
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    for k, r in ((5, 0.1), (2, 0.3), (16, 0.2)):
        _, ind = pc.remove_radius_outlier(nb_points=k, radius=r)
        expected = np.zeros(len(xyz), bool)
        expected[ind] = True
        assert np.array_equal(radius_filter(xyz, radius=r, min_neighbours=k), expected)


def angles_deg(a, b):
    cos = np.abs(np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cos, 0, 1)))


def test_plane_normals():
    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, 10, (2, 40000))
    n = np.array([0.3, -0.2, 0.93])
    n /= np.linalg.norm(n)
    a = np.cross(n, [1, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    xyz = u[:, None] * a + v[:, None] * b + 7.0
    r = estimate_normals(xyz, radius=0.3, max_neighbours=30)
    assert r.valid.mean() > 0.99
    assert np.percentile(angles_deg(r.normals[r.valid], np.tile(n, (r.valid.sum(), 1))), 99) < 1.0


def test_sphere_normals():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(60000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    xyz = 5.0 * d + [3, -2, 10]
    r = estimate_normals(xyz, radius=0.4, max_neighbours=30)
    assert r.valid.all()
    assert np.percentile(angles_deg(r.normals, d), 99) < 1.0


def test_cylinder_normals():
    rng = np.random.default_rng(2)
    t = rng.uniform(0, 2 * np.pi, 50000)
    h = rng.uniform(0, 8, 50000)
    xyz = np.c_[2.0 * np.cos(t), 2.0 * np.sin(t), h]
    truth = np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]
    r = estimate_normals(xyz, radius=0.3, max_neighbours=30)
    inner = (h > 0.5) & (h < 7.5)   # away from the rims
    assert np.percentile(angles_deg(r.normals[inner], truth[inner]), 99) < 1.0


def test_normals_point_to_their_scanner_and_curvature_is_kept():
    rng = np.random.default_rng(4)
    xy = rng.uniform(-5, 5, (20000, 2))
    floor = np.c_[xy, np.zeros(len(xy))]
    ceiling = np.c_[xy, np.full(len(xy), 3.0)]
    xyz = np.vstack([floor, ceiling])
    origins = np.array([[0, 0, 1.5], [0, 0, 10.0]])
    scanner = np.r_[np.zeros(len(xy), int), np.ones(len(xy), int)]
    r = estimate_normals(xyz, origins=origins, scanner_index=scanner)
    assert (r.normals[: len(xy), 2] > 0.99).all()          # floor seen from above points up
    assert (r.normals[len(xy):, 2] > 0.99).all()           # ceiling seen from scanner 1 above it points up too
    r2 = estimate_normals(xyz, origins=origins[:1], scanner_index=np.zeros(len(xyz), int))
    assert (r2.normals[len(xy):, 2] < -0.99).all()         # seen from below it points down
    # far from the origin (the search works in its grid's frame; the scanners must follow it)
    shift = np.array([5000.0, -3000.0, 200.0])
    r3 = estimate_normals(xyz + shift, origins=origins[:1] + shift, scanner_index=np.zeros(len(xyz), int))
    assert (r3.normals[: len(xy), 2] > 0.99).all() and (r3.normals[len(xy):, 2] < -0.99).all()
    assert 0 <= r.curvature.min() and r.curvature.max() < 0.01 and np.median(r.planarity) > 0.5


def test_collinear_and_isolated_points_get_no_normal():
    line = np.c_[np.linspace(0, 5, 300), np.zeros(300), np.zeros(300)]
    lone = np.array([[50.0, 50, 50], [50.1, 50, 50]])
    r = estimate_normals(np.vstack([line, lone]))
    assert not r.valid.any()


def test_agrees_with_open3d_on_a_synthetic_scan(small_scan):
    import open3d as o3d

    xyz = small_scan.cloud.xyz
    r = estimate_normals(xyz, radius=0.3, max_neighbours=30)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.3, max_nn=30))
    ang = angles_deg(np.asarray(pc.normals)[r.valid], r.normals[r.valid].astype(float))
    assert np.median(ang) < 1.0


def test_preprocess_drops_outliers_and_records_parameters():
    rng = np.random.default_rng(5)
    plane = np.c_[rng.uniform(0, 10, (30000, 2)), rng.normal(0, 0.002, 30000)]
    outliers = rng.uniform(-50, 50, (50, 3)) + [0, 0, 60]
    params = PreprocessParams(min_neighbours=3)
    res = preprocess(np.vstack([plane, outliers]), params)
    assert res.keep[:30000].mean() > 0.99 and not res.keep[30000:].any()
    assert res.params is params and res.stats["input_points"] == 30050
    assert len(res.normals) == res.keep.sum() == res.stats["kept_points"]
    with pytest.raises(ValueError, match="positive"):
        PreprocessParams(filter_radius=0)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2 ** 31), st.floats(1e-6, 1.0), st.floats(1e-6, 1.0))
def test_eigen_solver_matches_numpy(seed, flat, thin):
    from extractors.preprocess.eigen import _eig3

    rng = np.random.default_rng(seed)
    m = rng.normal(size=(20, 3)) * np.array([1.0, flat, thin])
    rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    c = np.cov((m @ rot).T)
    l0, l1, l2, nx, ny, nz = _eig3(c[0, 0], c[0, 1], c[0, 2], c[1, 1], c[1, 2], c[2, 2])
    w, v = np.linalg.eigh(c)
    assert np.allclose([l0, l1, l2], w, rtol=1e-6, atol=1e-8 * w[2])   # absolute error ~ 1e-9 of the largest
    if w[1] - w[0] > 1e-3 * w[2]:   # a well separated smallest eigenvalue has a definite eigenvector
        assert abs(abs(np.dot([nx, ny, nz], v[:, 0])) - 1) < 1e-6


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2 ** 31))
def test_batched_eigen_solver_matches_the_single_one(seed):
    """The vectorised solver the normals use agrees with _eig3, or flags the matrix for it."""
    from extractors.preprocess.eigen import _eig3, _eig3_batch

    rng = np.random.default_rng(seed)
    n = 64
    cov = np.empty((6, n))
    for t in range(n):
        # a surface patch: a smallest eigenvalue well below the other two
        m = rng.normal(size=(20, 3)) * np.array([1.0, rng.uniform(0.3, 1.0), 10.0 ** rng.uniform(-6, -1)])
        if t % 16 == 0:
            m = rng.normal(size=(20, 3))      # nearly isotropic: may need the closed form
        rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        c = np.cov((m @ rot).T)
        cov[:, t] = c[0, 0], c[0, 1], c[0, 2], c[1, 1], c[1, 2], c[2, 2]
        if t % 16 == 1:
            cov[:, t] = 0.0                   # one point repeated: all zero
    out = np.empty((6, n))
    bad = np.empty(n, dtype=bool)
    _eig3_batch(cov, n, out, bad)
    assert bad[1::16].all()                   # a zero matrix has no eigenvector to give
    surfaces = np.arange(n) % 16 > 1
    assert not bad[surfaces].any()            # surfaces are solved in the batch
    for t in np.flatnonzero(~bad):
        single = np.array(_eig3(*cov[:, t]))
        assert np.allclose(out[:3, t], single[:3], rtol=1e-6, atol=1e-9 * single[2])
        gap = single[1] - single[0]
        if gap > 1e-3 * single[2]:
            assert abs(abs(np.dot(out[3:, t], single[3:])) - 1) < 1e-6


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(2, 3000), st.sampled_from([4, 20, 40, 62]))
def test_sort_keys_is_an_argsort(seed, n, key_bits):
    from extractors.grid import sort_keys

    # small keys take the packed value sort, keys too wide for the index bits fall back to
    # argsort; ties (a few distinct keys) keep the input order either way
    rng = np.random.default_rng(seed)
    keys = rng.choice(rng.integers(0, 2 ** key_bits, max(1, n // 10)), n)
    order, sorted_keys = sort_keys(keys)
    assert np.array_equal(order, np.argsort(keys, kind="stable"))
    assert np.array_equal(keys[order], sorted_keys)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(1, 90), st.floats(0.2, 3.0))
def test_every_point_is_searched_and_its_neighbourhood_lies_within_the_radius(seed, n, extent):
    # whatever grid level resolves a point, it is searched (it counts itself) and its
    # neighbourhood is a subset of the points within the radius; an isolated point has only itself
    xyz = np.random.default_rng(seed).uniform(0, extent, (n, 3))
    r = estimate_normals(xyz, radius=0.3, max_neighbours=30)
    d = np.linalg.norm(xyz[:, None] - xyz[None], axis=2)
    clear = ~(np.abs(d - 0.3) < 1e-5).any(axis=1)    # the kernel compares in float32
    within = (d < 0.3).sum(axis=1)
    assert (r.neighbours >= 1).all() and (r.neighbours[clear] <= within[clear]).all()
    assert (r.neighbours[clear & (within == 1)] == 1).all()


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(1, 400), st.integers(2, 40))
def test_cell_tables_find_every_cell_and_its_26_neighbours(seed, n, span):
    from extractors.grid import block_cells, morton, neighbour_cells
    from extractors.grid.bricks import _build_bricks

    # cells clustered in a small box (many share 4x4x4 bricks, many sit on block edges) and
    # some far away; coordinates start at 1 as on a grid, whose origin lies a cell below the points
    rng = np.random.default_rng(seed)
    xyz = rng.integers(1, span, (n, 3))
    xyz[: n // 4] += rng.integers(0, 5000, (n // 4, 1))
    keys = np.unique([morton(*c) for c in xyz])
    brk, brv, brick_cells = _build_bricks(keys)
    index = {int(k): i for i, k in enumerate(keys)}
    bricks = np.empty(27, np.int64)
    out = np.empty(27, np.int64)
    offsets = np.array(list(np.ndindex(3, 3, 3))) - 1
    for c in np.unique(xyz, axis=0)[:60]:
        block = [int(morton(*(c + d))) for d in offsets]
        m = neighbour_cells(int(morton(*c)), brk, brv, brick_cells, bricks, out)
        assert out[0] == index[int(morton(*c))]                   # own cell first
        assert sorted(out[:m]) == sorted(index[k] for k in block if k in index)
        bricks[:] = -2
        block_cells(*c, brk, brv, brick_cells, bricks, out)
        assert out.tolist() == [index.get(k, -1) for k in block]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(1, 3000), st.integers(1, 20), st.floats(0.05, 2.0))
def test_median_cell_count_is_the_median_over_the_sampled_points(seed, n, step, cell):
    from extractors.preprocess.levels import _median_cell_count

    xyz = np.random.default_rng(seed).normal(0, 1, (n, 3)) ** 3     # dense core, sparse tails
    sub = xyz[::step]
    ijk = np.floor((sub - sub.min(0)) / cell).astype(np.int64)
    _, inverse, counts = np.unique(ijk, axis=0, return_inverse=True, return_counts=True)
    assert _median_cell_count(xyz, step, cell) == np.median(counts[inverse.ravel()])


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(2, 3000),
       st.sampled_from([2.0 ** -4, 2.0 ** 9, 2.0 ** 13, 2.0 ** 14, 2.0 ** 16]),
       st.booleans())
def test_grid_points_are_in_stable_key_order(seed, n, extent, clustered):
    from extractors.grid import MortonGrid, morton

    # wide extents (in cells) leave fewer key bits for the value sort, whose runs are ordered
    # after it, or none (a stable argsort); clusters give runs with shared high bits and ties
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, extent, (n, 3))
    if clustered:
        xyz = xyz[rng.integers(0, max(1, n // 20), n)] + rng.normal(0, 2.0 ** -8, (n, 3))
    grid = MortonGrid(xyz, 1.0, depth=6)
    ijk = ((xyz - grid.origin) * (1.0 / grid.fine)).astype(np.int64)
    keys = np.array([morton(*c) for c in ijk])
    expected = np.argsort(keys, kind="stable")
    assert np.array_equal(grid.order, expected)
    assert np.array_equal(grid.keys, keys[expected])
    assert np.array_equal(grid.points, xyz[expected])
    # the float32 frame holds the same points, in the same order, as offsets from the origin
    local = MortonGrid(xyz, 1.0, depth=6, local=True)
    assert local.points is None and local.local.dtype == np.float32 and local.local.flags.c_contiguous
    assert np.array_equal(local.order, expected) and np.array_equal(local.keys, keys[expected])
    assert np.array_equal(local.local, (xyz[expected] - grid.origin).astype(np.float32).T)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(1, 2000), st.floats(2.0 ** -6, 2.0 ** 14), st.integers(0, 9))
def test_both_ways_of_packing_cell_keys_agree(seed, n, extent, shift):
    from extractors.grid.morton import _SPREAD3, FAST_PDEP, _pack_cells, _pack_cells_pdep, _spread, morton

    assert _SPREAD3.tolist() == [_spread(v) for v in range(8)]
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, extent, (n, 3))
    fine, bits = extent / 2 ** 15, 11
    origin = xyz.min(0) - fine      # cells up to 2**15 + 1 an axis: 48 key bits, 59 with the index
    portable = np.empty(n, np.int64)
    _pack_cells(xyz, origin, fine, shift, bits, portable)
    ijk = ((xyz - origin) * (1.0 / fine)).astype(np.int64)
    expected = np.array([(morton(*c) >> shift) << bits for c in ijk]) | np.arange(n)
    assert np.array_equal(portable, expected)
    if FAST_PDEP:       # the bit-deposit path gives the same keys
        deposit = np.empty(n, np.int64)
        _pack_cells_pdep(xyz, origin, fine, shift, bits, deposit)
        assert np.array_equal(deposit, portable)


def test_grid_pages_in_its_arrays_during_the_sort_without_changing_them(monkeypatch):
    import extractors.grid.memory as memory_module
    import extractors.grid.sort as sort_module
    from extractors.grid import MortonGrid

    rng = np.random.default_rng(5)
    xyz = rng.uniform(0, 300, (20000, 3))
    plain = MortonGrid(xyz, 1.0, depth=6, local=True)
    monkeypatch.setattr(sort_module, "PAGE_IN_POINTS", 1)      # the path big clouds take
    paged = MortonGrid(xyz, 1.0, depth=6, local=True)
    assert np.array_equal(paged.order, plain.order) and np.array_equal(paged.keys, plain.keys)
    assert np.array_equal(paged.local, plain.local)
    assert np.array_equal(MortonGrid(xyz, 1.0, depth=6).points, xyz[plain.order])
    # the caller's arrays are mapped too, by madvise or, without it, a write per page
    warm = [np.empty(30000, np.float32), np.empty((20000, 3), np.float32)]
    for libc in (memory_module._libc, None):
        monkeypatch.setattr(memory_module, "_libc", libc)
        again = MortonGrid(xyz, 1.0, depth=6, local=True, warm=warm)
        assert np.array_equal(again.order, plain.order) and np.array_equal(again.local, plain.local)
    # and the normals written into warmed outputs are the same
    ref = estimate_normals(xyz[:5000] * 0.01)
    monkeypatch.setattr(sort_module, "PAGE_IN_POINTS", 10 ** 9)
    cold = estimate_normals(xyz[:5000] * 0.01)
    assert np.array_equal(ref.normals, cold.normals) and np.array_equal(ref.valid, cold.valid)
    assert np.array_equal(ref.neighbours, cold.neighbours) and np.array_equal(ref.curvature, cold.curvature)


def test_grid_orders_a_long_run_of_shared_high_key_bits():
    from extractors.grid import MortonGrid, morton

    # 4,000 points in 8 x 8 x 8 fine cells, two far ones widening the keys so that 9 bits stay
    # out of the value sort: one run of about 4,000 points to put in key order after it
    rng = np.random.default_rng(3)
    xyz = np.vstack([rng.uniform(0, 8 / 64, (4000, 3)), [[2.0 ** 13] * 3, [0.5, 2.0 ** 13, 7.0]]])
    grid = MortonGrid(xyz, 1.0, depth=6)
    assert grid.fine == 1 / 64 and (8193 * 64).bit_length() == 20       # 60 key bits: 9 left out
    ijk = ((xyz - grid.origin) * (1.0 / grid.fine)).astype(np.int64)
    keys = np.array([morton(*c) for c in ijk])
    assert np.array_equal(grid.order, np.argsort(keys, kind="stable"))
    assert np.array_equal(grid.points, xyz[grid.order])
    local = MortonGrid(xyz, 1.0, depth=6, local=True)
    assert np.array_equal(local.local, (grid.points - grid.origin).astype(np.float32).T)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(0, 40000), st.integers(1, 5000), st.integers(0, 6))
def test_sorted_runs_match_numpy(seed, n, spread, shift):
    from extractors.grid import sorted_runs

    # the runs are counted and written in parallel chunks: runs crossing a chunk's edge count once
    keys = np.sort(np.random.default_rng(seed).integers(0, spread, n))
    cells, starts = sorted_runs(keys, shift)
    high = keys >> shift
    first = np.flatnonzero(np.r_[True, high[1:] != high[:-1]]) if n else np.zeros(0, np.int64)
    assert np.array_equal(starts, np.r_[first, n]) and np.array_equal(cells, high[first])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(0, 3000), st.integers(1, 50), st.booleans())
def test_the_highest_point_per_cell_is_the_first_of_a_stable_sort_by_height(seed, n, ncell, ties):
    from extractors.grid import highest_per_cell

    rng = np.random.default_rng(seed)
    cell = rng.integers(0, ncell, n)
    z = rng.integers(0, 4, n).astype(float) if ties else rng.normal(size=n)
    highest = highest_per_cell(cell, z, ncell)
    for c in range(ncell):
        members = np.flatnonzero(cell == c)
        expected = members[np.argsort(-z[members], kind="stable")[0]] if len(members) else -1
        assert highest[c] == expected


def test_a_pile_of_points_on_one_spot_is_searched_through_a_subsample():
    from extractors.preprocess.search import MAX_CANDIDATES

    # 20,000 returns on one spot (a scanner's zero-range pile) beside a plane: every pile point
    # would sweep the whole pile; a block searched at its points' own level offers MAX_CANDIDATES
    rng = np.random.default_rng(2)
    plane = np.c_[rng.uniform(0, 4, (40000, 2)), np.zeros(40000)]
    pile = np.full((20000, 3), 10.0) + rng.normal(0, 1e-5, (20000, 3))
    r = estimate_normals(np.vstack([plane, pile]))
    assert r.neighbours[40000:].max() <= MAX_CANDIDATES + 16
    assert r.valid[:40000].all() and np.allclose(np.abs(r.normals[:40000, 2]), 1, atol=1e-5)
