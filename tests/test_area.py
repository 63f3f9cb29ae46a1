import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.area import AreaParams, _cell_index, bin_normals, bin_normals_both, classify_area, direction_bins
from extractors.ground import _disk, ground_seed, open_disk, surface_ground


def unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_direction_bins_cover_the_sphere_about_evenly():
    rng = np.random.default_rng(0)
    v = unit(rng.normal(size=(400_000, 3)))
    for turned in (False, True):
        b, n = bin_normals(v, 15.0, turned=turned)
        counts = np.bincount(b, minlength=n)
        assert n == direction_bins(15.0, shifted=turned)[1] and (counts > 0).all()
        inner = counts[1:-1]           # the two polar caps are larger on purpose
        assert inner.max() / inner.min() < 1.8


@settings(max_examples=50, deadline=None)
@given(st.floats(0, 360), st.floats(-80, 80))
def test_a_plane_is_a_major_group_in_one_of_the_two_binnings(azimuth, elevation):
    rng = np.random.default_rng(1)
    a, e = np.radians(azimuth), np.radians(elevation)
    n = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    v = unit(n + rng.normal(0, 0.01, (500, 3)))    # about 0.6 deg of noise
    # in one binning or the other the plane's normals fall in at most two bins (an azimuth edge can
    # still split them), so the larger half is a "major" group (C is 20 to 30 %)
    top = max(np.bincount(bin_normals(v, 15.0, turned=t)[0]).max() for t in (False, True))
    assert top / len(v) > 0.45


def test_ground_and_wall_on_both_grids():
    rng = np.random.default_rng(0)
    ground = np.c_[rng.uniform(0, 20, (20000, 2)), rng.normal(0, 0.002, 20000)]
    wall = np.c_[np.full(5000, 10.0), rng.uniform(2, 8, 5000), rng.uniform(0.5, 6, 5000)]
    n = np.r_[np.tile([0, 0, 1.0], (20000, 1)), np.tile([1.0, 0, 0], (5000, 1))]
    for grid in ("2d", "3d"):
        r = classify_area(np.vstack([ground, wall]), n, AreaParams(grid=grid))
        assert (r.codes[:20000] == 2).mean() > 0.99 and (r.codes[20000:] == 6).mean() > 0.99


def test_the_extension_leaves_the_flat_top_of_a_crushed_car_alone():
    rng = np.random.default_rng(5)
    ground = np.c_[rng.uniform(0, 30, (40000, 2)), rng.normal(0, 0.005, 40000)]
    top = np.c_[rng.uniform(13, 17, (3000, 2)) * [1, 0.5] + [0, 7.5], np.full(3000, 0.6)]   # 4 x 2 m at 0.6 m
    side = np.c_[np.full(1000, 13.0), rng.uniform(14, 16, 1000), rng.uniform(0, 0.6, 1000)]
    ground = ground[~((np.abs(ground[:, 0] - 15) < 2) & (np.abs(ground[:, 1] - 15) < 1))]
    xyz = np.vstack([ground, top, side])
    n = np.r_[np.tile([0, 0, 1.0], (len(ground) + 3000, 1)), np.tile([1.0, 0, 0], (1000, 1))]
    car = slice(len(ground), len(ground) + 3000)
    paper = classify_area(xyz, n, AreaParams(extension_height=None))
    assert (paper.codes[car] == 2).mean() > 0.9      # its normals agree with the ground around it
    r = classify_area(xyz, n, AreaParams())
    assert (r.codes[car] == 2).sum() == 0 and (r.codes[:len(ground)] == 2).mean() > 0.99


def test_foliage_is_vegetation_and_a_heap_of_slabs_is_building():
    rng = np.random.default_rng(2)
    ground = np.c_[rng.uniform(0, 30, (30000, 2)), np.zeros(30000)]
    crown = rng.normal([8, 8, 5], 1.0, (6000, 3))
    heap = []
    for _ in range(150):   # rubble: small planar faces in many directions
        c = rng.uniform([18, 18, 0.5], [22, 22, 2.5])
        nrm = unit(rng.normal(size=(1, 3)))[0]
        u = unit(np.cross(nrm, rng.normal(size=3))[None])[0]
        w = np.cross(nrm, u)
        st_ = rng.uniform(-0.3, 0.3, (40, 2))
        heap.append((c + st_[:, :1] * u + st_[:, 1:] * w, np.tile(nrm, (40, 1))))
    xyz = np.vstack([ground, crown] + [h[0] for h in heap])
    normals = np.vstack([np.tile([0, 0, 1.0], (30000, 1)), unit(rng.normal(size=(6000, 3)))] + [h[1] for h in heap])
    curv = np.r_[np.zeros(30000), np.full(6000, 0.1), np.full(6000, 0.001)]
    r = classify_area(xyz, normals, AreaParams(), curvature=curv)
    assert (r.codes[30000:36000] == 5).mean() > 0.9
    assert (r.codes[36000:] == 6).mean() > 0.8
    # without curvatures the paper's rule alone calls the heap vegetation
    r0 = classify_area(xyz, normals, AreaParams())
    assert (r0.codes[36000:] == 5).mean() > 0.5


def _roof_and_crown_from_above(rng):
    """Ground, a flat roof and a crown seen from above: the crown's normals point up like the roof's
    (one direction group), but its points are curved and half of its pulses return again."""
    ground = np.c_[rng.uniform(0, 40, (40000, 2)), np.zeros(40000)]
    roof = np.c_[rng.uniform(4, 14, (8000, 2)), np.full(8000, 6.0)]
    crown = np.c_[rng.uniform(24, 34, (8000, 2)), 6.0 + rng.normal(0, 0.3, 8000)]
    xyz = np.vstack([ground, roof, crown])
    normals = np.vstack([np.tile([0, 0, 1.0], (48000, 1)), unit(np.c_[rng.normal(0, 0.15, (8000, 2)),
                                                                       np.ones(8000)])])
    curvature = np.r_[np.zeros(48000), rng.uniform(0.02, 0.2, 8000)]
    later = np.r_[np.zeros(48000, bool), rng.random(8000) < 0.5]
    return xyz, normals, curvature, later


def test_a_crown_seen_from_above_is_vegetation_with_the_canopy_rule():
    xyz, normals, curvature, later = _roof_and_crown_from_above(np.random.default_rng(5))
    air = AreaParams(cell=3.0, cell_height=3.0, min_cell_points=30, rough_measure="curvature",
                     rough_curvature=0.03, canopy_rough_fraction=0.6)
    r = classify_area(xyz, normals, air, curvature=curvature, later=later)
    assert (r.codes[40000:48000] == 6).mean() > 0.95          # the roof stays building
    assert (r.codes[48000:] == 5).mean() > 0.9                 # the crown is vegetation
    # without the rule the crown's one direction makes it a roof, the paper's rule alone
    off = classify_area(xyz, normals, AreaParams(cell=3.0, cell_height=3.0, min_cell_points=30,
                                                 rough_measure="curvature"), curvature=curvature, later=later)
    assert (off.codes[48000:] == 5).mean() < 0.05 and (off.codes[48000:] == 6).mean() > 0.5
    # the returns alone make the crown rough enough where its curvature is not measured as rough
    flat = np.r_[curvature[:48000], np.zeros(8000)]
    returns_only = classify_area(xyz, normals, AreaParams(**{**air.__dict__, "canopy_rough_fraction": 0.4}),
                                 curvature=flat, later=later)
    assert (returns_only.codes[48000:] == 5).mean() > 0.9
    no_returns = classify_area(xyz, normals, AreaParams(**{**air.__dict__, "canopy_rough_fraction": 0.4,
                                                           "rough_returns": False}), curvature=flat, later=later)
    assert (no_returns.codes[48000:] == 5).mean() < 0.05


def test_ground_seed_is_the_ground_under_a_wide_roof():
    rng = np.random.default_rng(3)
    ground = np.c_[rng.uniform(0, 10, (2000, 2)), rng.normal(0, 0.01, 2000)]
    roof = np.c_[rng.uniform(10, 80, (30000, 2)), 12 + rng.normal(0, 0.01, 30000)]
    xyz = np.vstack([ground, roof])
    up = np.tile([0, 0, 1.0], (len(xyz), 1))
    bins = bin_normals(up, 15.0)[0]
    seed, n, d = ground_seed(xyz, up, bins, distance=0.3)
    assert seed[:2000].mean() > 0.95 and not seed[2000:].any()
    assert abs(d) < 0.1 and n[2] > 0.999


@pytest.mark.slow
def test_surface_ground_keeps_the_hillside_and_drops_a_house():
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 100, (60000, 2))
    z = 0.3 * xy[:, 1] + 2 * np.sin(xy[:, 0] / 15)              # a 17 deg slope with waves
    house = (np.abs(xy[:, 0] - 50) < 8) & (np.abs(xy[:, 1] - 50) < 6)
    z = z + np.where(house, 7.0, 0.0)
    g = surface_ground(np.c_[xy, z])
    assert g[~house].mean() > 0.97 and g[house].mean() < 0.05


def _reflect(i, n):
    i %= 2 * n
    return i if i < n else 2 * n - 1 - i


def _brute_opening(z, r):
    """Erosion then dilation over the disk, edges reflected (d c b a | a b c d), point by point."""
    disk = np.argwhere(_disk(r)) - r

    def step(a, pick):
        m, n = a.shape
        return np.array([[pick(a[_reflect(i + dy, m), _reflect(j + dx, n)] for dy, dx in disk)
                          for j in range(n)] for i in range(m)])

    return step(step(z, min), max)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(1, 9), st.integers(1, 11), st.integers(0, 2**31))
def test_open_disk_is_the_grey_opening_with_the_disk(m, n, r, seed):
    z = np.random.default_rng(seed).normal(size=(m, n)).round(1)   # ties too
    assert np.array_equal(open_disk(z, r), _brute_opening(z, r))


def test_open_disk_matches_scipy_where_the_disk_fits():
    from scipy import ndimage

    z = np.random.default_rng(3).normal(size=(60, 45)).cumsum(axis=0)
    for r in (1, 2, 5, 9):
        assert np.array_equal(open_disk(z, r), ndimage.grey_opening(z, footprint=_disk(r)))


@pytest.mark.slow
def test_surface_ground_hardly_depends_on_where_the_grid_starts():
    # cropping the west edge moves where every cell starts; averaging the surface over shifted
    # grids (phases) is what keeps the labels from following the grid
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 100, (40000, 2))
    z = 0.3 * xy[:, 1] + 2 * np.sin(xy[:, 0] / 15) + rng.normal(0, 0.1, len(xy))
    houses = np.zeros(len(xy), bool)
    for cx, cy in ((25, 30), (60, 50), (75, 80), (40, 75)):
        houses |= (np.abs(xy[:, 0] - cx) < 6) & (np.abs(xy[:, 1] - cy) < 5)
    shrubs = ~houses & (rng.random(len(xy)) < 0.05)
    z = z + np.where(houses, 6.0, 0.0) + np.where(shrubs, rng.uniform(0.2, 3.0, len(xy)), 0.0)
    xyz = np.c_[xy, z]

    def flips(phases):
        whole = surface_ground(xyz, phases=phases)
        total = 0
        for d in (0.25, 0.75):
            m = xy[:, 0] >= d
            total += int((whole[m] != surface_ground(xyz[m], phases=phases)).sum())
        return total, whole

    one, g1 = flips(1)
    three, g3 = flips(3)
    assert one >= 80 and three <= one / 3          # measured: 136 against 17
    assert g3[~(houses | shrubs)].mean() > 0.999 and g3[houses].mean() < 0.01


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.sampled_from([10.0, 15.0, 22.5]))
def test_both_binnings_in_one_pass_match_each_alone(seed, bin_deg):
    v = unit(np.random.default_rng(seed).normal(size=(2000, 3)))
    v[:50, :2] = 0.0                               # straight up and down: the polar caps
    v[50:100, 2] = 0.0                             # on the horizon
    v = unit(v)
    b, b2, n = bin_normals_both(v, bin_deg)
    assert np.array_equal(b, bin_normals(v, bin_deg)[0])
    assert np.array_equal(b2, bin_normals(v, bin_deg, turned=True)[0])
    assert n == max(bin_normals(v, bin_deg)[1], bin_normals(v, bin_deg, turned=True)[1])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.sampled_from([0.5, 2.0, 3.0]), st.booleans())
def test_coarse_cells_from_one_pass_match_their_own_grids(seed, cell, columns):
    xyz = np.random.default_rng(seed).uniform(-20, 35, (3000, 3))
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    height = None if columns else 1.5
    flats, shapes = _cell_index(xyz, lo, cell, height, hi, factors=(1, 2, 4))
    for k, f in enumerate((1, 2, 4)):
        h = None if height is None else height * f
        ijk = np.floor((xyz - lo) / np.array([cell * f, cell * f, h or 1.0])).astype(np.int64)
        shape = np.floor((hi - lo) / np.array([cell * f, cell * f, h or 1.0])).astype(np.int64) + 1
        if height is None:
            ijk[:, 2], shape[2] = 0, 1
        ijk = np.minimum(ijk, shape - 1)
        assert np.array_equal(shapes[k], shape)
        assert np.array_equal(flats[k], (ijk[:, 0] * shape[1] + ijk[:, 1]) * shape[2] + ijk[:, 2])


def test_bad_parameters_name_themselves():
    with pytest.raises(ValueError, match="ground_method"):
        AreaParams(ground_method="flood")
    with pytest.raises(ValueError, match="cell"):
        AreaParams(cell=0)
    with pytest.raises(ValueError, match="phases"):
        surface_ground(np.random.default_rng(0).uniform(0, 10, (100, 3)), phases=0)
    with pytest.raises(ValueError, match="normals shape"):
        classify_area(np.zeros((5, 3)), np.zeros((4, 3)))


def test_the_dimmest_points_count_as_rough_only_where_asked():
    from dataclasses import replace

    from extractors.area import dim_points
    from extractors.params import ExtractParams

    rng = np.random.default_rng(0)
    ground = np.c_[rng.uniform(0, 40, (16000, 2)), rng.normal(0, 0.02, 16000)]
    roof = np.c_[rng.uniform(12, 24, (6000, 2)), 6 + rng.normal(0, 0.02, 6000)]
    xyz = np.vstack([ground, roof])
    normals = np.tile([0, 0, 1.0], (len(xyz), 1))
    # a flat, smooth crown-like top that returned little light: dim, and nothing else says rough
    intensity = np.r_[rng.integers(800, 1200, 16000), np.full(6000, 150)]
    p = replace(ExtractParams.profile("airborne").area, rough_intensity=0.25)
    dim = dim_points(intensity, p.rough_intensity)
    assert dim[16000:].all() and not dim[:16000].any()
    flat = np.zeros(len(xyz))
    off = classify_area(xyz, normals, replace(p, rough_intensity=None), curvature=flat, dim=dim)
    on = classify_area(xyz, normals, p, curvature=flat, dim=dim)
    assert (off.codes[16000:] == 6).all() and (on.codes[16000:] == 5).all()
    assert (on.codes[:16000] == 2).all()
    assert dim_points(np.full(10, 7), 0.25) is None and dim_points(None, 0.25) is None
