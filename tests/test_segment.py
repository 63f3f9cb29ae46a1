import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from extractors.segment import SegmentParams, point_components, segment


def brute_components(xyz, d):
    pairs = cKDTree(xyz).query_pairs(d, output_type="ndarray")
    # query_pairs uses <= d; the seed-growth rule is strictly closer than d
    if len(pairs):
        dist = np.linalg.norm(xyz[pairs[:, 0]] - xyz[pairs[:, 1]], axis=1)
        pairs = pairs[dist < d]
    n = len(xyz)
    if len(pairs):
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    else:
        g = coo_matrix((n, n))
    return connected_components(g, directed=False)[1]


def same_partition(a, b):
    # two labelings describe the same partition when each label of one maps to exactly one of the other
    pairs = np.unique(np.c_[a, b], axis=0)
    return len(pairs) == len(np.unique(a)) == len(np.unique(b))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(2, 1500), st.floats(0.05, 0.6), st.sampled_from([0.5, 1.0, 3.0]))
def test_components_match_brute_force(seed, n, d, spread):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, spread, (n, 3))
    xyz[: n // 3, 2] = 0.0          # a flat patch: many points exactly on voxel faces
    assert same_partition(point_components(xyz, d), brute_components(xyz, d))


def test_components_on_a_synthetic_scan(small_scan):
    xyz = small_scan.cloud.xyz[::4]
    assert same_partition(point_components(xyz, 0.2), brute_components(xyz, 0.2))


def test_segments_keep_class_and_boxes():
    rng = np.random.default_rng(0)
    # two boxes of building points 2 m apart and one vegetation blob touching the first
    a = rng.uniform([0, 0, 0], [4, 2, 3], (3000, 3))
    b = rng.uniform([6, 0, 0], [10, 2, 3], (3000, 3))
    v = rng.uniform([0, 2.0, 0], [2, 3, 2], (1000, 3))
    xyz = np.vstack([a, b, v])
    codes = np.r_[np.full(6000, 6), np.full(1000, 5)]
    s = segment(xyz, codes, SegmentParams(distance=0.4, min_points=10))
    assert len(s) == 3
    assert sorted(s.area_class.tolist()) == [5, 6, 6]
    for obj in range(3):
        pts = xyz[s.labels == obj]
        assert np.allclose(s.bbox_min[obj], pts.min(0)) and np.allclose(s.bbox_max[obj], pts.max(0))
        assert np.allclose(s.centroid[obj], pts.mean(0))
        assert s.count[obj] == len(pts)


def test_oriented_box_follows_a_rotated_wall():
    rng = np.random.default_rng(1)
    t = rng.uniform(-5, 5, 4000)
    yaw = np.radians(30)
    xyz = np.c_[t * np.cos(yaw), t * np.sin(yaw), rng.uniform(0, 3, 4000)] + [10, 20, 0]
    s = segment(xyz, np.full(4000, 6), SegmentParams(distance=0.5))
    assert len(s) == 1
    assert abs(np.degrees(s.obb_yaw[0]) % 180 - 30) < 1
    assert abs(s.obb_half[0, 0] - 5) < 0.05 and s.obb_half[0, 1] < 0.01
    assert np.allclose(s.obb_centre[0, :2], [10, 20], atol=0.05)


def test_small_segments_are_left_out_but_keep_no_id():
    xyz = np.array([[0.0, 0, 0], [0.1, 0, 0], [5, 5, 5]])
    s = segment(xyz, np.array([6, 6, 6]), SegmentParams(distance=0.2, min_points=2))
    assert len(s) == 1 and s.labels.tolist() == [0, 0, -1]


def test_wall_pieces_join_across_a_door_but_not_across_the_street():
    rng = np.random.default_rng(5)

    def wall(x0, x1, y, n=3000):
        return np.c_[rng.uniform(x0, x1, n), np.full(n, y) + rng.normal(0, 0.01, n), rng.uniform(0, 6, n)]

    # one building's wall broken by a 2 m door, and a second building 6 m further along the street
    xyz = np.vstack([wall(0, 8, 0), wall(10, 18, 0), wall(24, 32, 0)])
    s = segment(xyz, np.full(len(xyz), 6), SegmentParams(distance=0.3))
    assert len(s) == 2
    assert len(np.unique(s.labels[:6000])) == 1 and s.labels[6000] != s.labels[0]
    off = segment(xyz, np.full(len(xyz), 6), SegmentParams(distance=0.3, wall_gap=0.0))
    assert len(off) == 3


def test_a_car_by_a_wall_stays_a_car():
    rng = np.random.default_rng(6)
    wall = np.c_[rng.uniform(0, 10, 6000), np.zeros(6000), rng.uniform(0, 6, 6000)]
    car = rng.uniform([3, 2, 0], [7.5, 3.8, 1.5], (3000, 3))      # 4.5 x 1.8 x 1.5 m, 2 m from the wall
    xyz = np.vstack([wall, car])
    s = segment(xyz, np.full(len(xyz), 6), SegmentParams(distance=0.3))
    assert sorted(s.area_class.tolist()) == [1, 6]
    assert (s.codes[6000:] == 1).all() and (s.codes[:6000] == 6).all()


def test_a_heap_takes_its_majority_class():
    rng = np.random.default_rng(7)
    pile = rng.uniform([0, 0, 0], [6, 6, 2], (8000, 3))
    crown = rng.normal([20, 20, 5], 1.0, (6000, 3))
    xyz = np.vstack([pile, crown])
    codes = np.r_[np.where(pile[:, 0] < 2, 5, 6), np.where(crown[:, 0] < 19.3, 6, 5)].astype(np.uint8)
    heap = np.ones(len(xyz), bool)
    s = segment(xyz, codes, SegmentParams(distance=0.5), heap=heap)
    assert (s.codes[:8000] == 6).all() and (s.codes[8000:] == 5).all()
    # without the heap mask the cell classes stand
    s0 = segment(xyz, codes, SegmentParams(distance=0.5))
    assert (s0.codes == codes).mean() > 0.99


def test_a_rough_tree_beside_rubble_stays_vegetation():
    rng = np.random.default_rng(8)
    pile = rng.uniform([0, 0, 0], [8, 8, 2], (12000, 3))
    tree = rng.normal([9.5, 4, 3], [0.8, 0.8, 1.2], (4000, 3))   # its crown reaches into the pile's box
    xyz = np.vstack([pile, tree])
    codes = np.r_[np.full(len(pile), 6), np.full(len(tree), 5)].astype(np.uint8)
    heap = np.ones(len(xyz), bool)
    rough = np.r_[rng.random(len(pile)) < 0.1, rng.random(len(tree)) < 0.6]
    # without roughness the larger rubble wins the heap and takes the tree
    s0 = segment(xyz, codes, SegmentParams(distance=0.5), heap=heap)
    assert (s0.codes[len(pile):] == 6).mean() > 0.9
    s = segment(xyz, codes, SegmentParams(distance=0.5), heap=heap, rough=rough)
    assert (s.codes[:len(pile)] == 6).all() and (s.codes[len(pile):] == 5).all()
    assert len(np.unique(s.labels[len(pile):])) == 1 and s.labels[0] != s.labels[-1]
    # a smooth vegetation piece of the same heap still joins the rubble
    s2 = segment(xyz, codes, SegmentParams(distance=0.5), heap=heap, rough=np.zeros(len(xyz), bool))
    assert (s2.codes == 6).all()


def test_ground_taken_for_building_does_not_glue_two_buildings():
    rng = np.random.default_rng(9)
    a = rng.uniform([0, 0, 0.4], [6, 6, 5], (6000, 3))
    b = rng.uniform([14, 0, 0.4], [20, 6, 5], (6000, 3))
    strip = np.c_[rng.uniform(6.6, 13.4, 3000), rng.uniform(2, 3, 3000), rng.normal(0, 0.02, 3000)]
    ground = np.c_[rng.uniform(-5, 25, (20000, 2)), rng.normal(0, 0.02, 20000)]
    ground = ground[~(((ground[:, 0] < 6.2) | (ground[:, 0] > 13.8)) & (ground[:, 1] < 6.2) & (ground[:, 1] > -0.2))]
    xyz = np.vstack([a, b, strip, ground])
    codes = np.r_[np.full(len(a) + len(b) + len(strip), 6), np.full(len(ground), 2)].astype(np.uint8)
    glued = segment(xyz, codes, SegmentParams(distance=0.5, ground_clearance=-1e9))
    assert glued.labels[0] == glued.labels[len(a)]
    s = segment(xyz, codes, SegmentParams(distance=0.5))
    assert s.labels[0] != s.labels[len(a)]
    assert len(np.unique(s.labels[:len(a)])) == 1 and len(np.unique(s.labels[len(a):2 * len(a)])) == 1


def test_a_pole_is_other_but_a_narrow_piece_of_wall_stays_building():
    rng = np.random.default_rng(10)
    t = rng.uniform(0, 2 * np.pi, 3000)
    # a pole of radius 0.12 m seen from one side (a half cylinder), 7 m tall
    t = t[np.cos(t) > 0]
    pole = np.c_[0.12 * np.cos(t), 0.12 * np.sin(t), rng.uniform(0, 7, len(t))]
    # a 1.1 m wide piece of a far wall, seen through a gap, 6 m tall
    wall = np.c_[rng.uniform(20, 21.1, 3000), rng.normal(5, 0.01, 3000), rng.uniform(0.5, 6.5, 3000)]
    xyz = np.vstack([pole, wall])
    s = segment(xyz, np.full(len(xyz), 6, np.uint8), SegmentParams(distance=0.3))
    assert (s.codes[:len(pole)] == 1).all()
    assert (s.codes[len(pole):] == 6).all()


def test_a_wall_joins_across_a_gap_only_where_no_scanner_could_see_it():
    rng = np.random.default_rng(11)

    def box(lo, hi, n):
        return rng.uniform(lo, hi, (n, 3))

    # a wall along y = 0 broken by a 5 m gap (more than wall_gap, less than three times it),
    # seen by a scanner 30 m in front of the gap
    walls = np.vstack([box([0, 0, 0], [8, 0.02, 6], 3000), box([13, 0, 0], [21, 0.02, 6], 3000)])
    car = box([9.5, -10, 0], [11.5, -8, 1.6], 2000) + [0, 0, 0]
    van = box([8.5, -10, 0], [12.5, -8, 7.0], 4000)     # tall enough to hide the whole gap
    origin = np.array([[10.5, -30.0, 1.5]])
    codes = np.full(6000, 6, np.uint8)

    def pieces(extra):
        xyz = np.vstack([walls, extra])
        c = np.r_[codes, np.full(len(extra), 1, np.uint8)]
        s = segment(xyz, c, SegmentParams(distance=0.3), origins=origin)
        return len(np.unique(s.labels[:6000]))

    assert pieces(car) == 2          # the scanner sees over the car into the gap: two buildings
    assert pieces(van) == 1          # the van hides the gap: one wall
    # without scanner origins nothing is known about the gap
    xyz = np.vstack([walls, van])
    s = segment(xyz, np.r_[codes, np.full(len(van), 1, np.uint8)], SegmentParams(distance=0.3))
    assert len(np.unique(s.labels[:6000])) == 2


def test_a_wall_joins_an_l_of_walls_on_its_line_only_across_a_hidden_gap():
    rng = np.random.default_rng(13)

    def box(lo, hi, n):
        return rng.uniform(lo, hi, (n, 3))

    # the far building seen through two openings: a piece of its front wall (y = 0, x 0..8) and,
    # 8 m along the same line, an L of the front wall's end and a side wall (x = 22)
    wall = box([0, 0, 0], [8, 0.02, 6], 3000)
    ell = np.vstack([box([16, 0, 0], [22, 0.02, 6], 2000), box([21.98, 0, 0], [22, 8, 6], 2500)])
    origin = np.array([[12.0, -30.0, 1.5]])
    car = box([10, -10, 0], [14, -8, 1.6], 2000)       # the scanner sees over it into the gap
    van = box([8.5, -10, 0], [15.5, -8, 7.0], 4000)    # hides the whole gap

    def pieces(far, extra):
        xyz = np.vstack([wall, far, extra])
        c = np.r_[np.full(len(wall) + len(far), 6, np.uint8), np.full(len(extra), 1, np.uint8)]
        s = segment(xyz, c, SegmentParams(distance=0.3), origins=origin)
        return len(np.unique(s.labels[:len(wall) + len(far)]))

    assert pieces(ell, van) == 1
    assert pieces(ell, car) == 2
    # a building whose roof the line crosses (points on both sides of it) is not that wall's face
    block = np.vstack([box([16, -4, 0], [16.02, 4, 6], 2500), box([16, -4, 5.98], [26, 4, 6], 6000)])
    assert pieces(block, van) == 2


def test_fragments_join_the_nearest_segment_of_their_class():
    rng = np.random.default_rng(14)
    hedge = np.c_[rng.uniform(0, 8, 3000), rng.uniform(0, 1, 3000), rng.uniform(0, 2, 3000)]

    def patch(x, n=10):   # a few points of a far surface, too few for an object of their own
        return np.c_[np.full(n, x), np.full(n, 0.5), np.linspace(0.5, 1.5, n)]

    xyz = np.vstack([hedge, patch(9.5), patch(11.5), patch(9.6)])
    codes = np.r_[np.full(3000, 5), np.full(20, 5), np.full(10, 1)].astype(np.uint8)
    s = segment(xyz, codes, SegmentParams(distance=0.3, merge_gap=1.0))
    assert len(s) == 1
    assert (s.labels[3000:3010] == s.labels[0]).all()        # 1.5 m from the hedge: joins it
    assert (s.labels[3010:3020] == -1).all()                 # 3.5 m: beyond fragment_reach
    assert (s.labels[3020:] == -1).all()                     # another class
    assert s.count[0] == 3010
    off = segment(xyz, codes, SegmentParams(distance=0.3, merge_gap=1.0, fragment_reach=0))
    assert off.count[0] == 3000 and (off.labels[3000:] == -1).all()


def test_a_cable_between_two_buildings_is_other_and_joins_neither():
    rng = np.random.default_rng(12)
    a = np.c_[rng.uniform(0, 0.05, 4000), rng.uniform(0, 8, 4000), rng.uniform(0, 6, 4000)]
    b = a + [10.05, 0, 0]
    # the scan loses the cable's last metre at each end (beyond the merge gap)
    t = rng.uniform(0, 1, 300)
    cable = np.c_[1.25 + 7.6 * t, np.full(300, 4.0), 5.0 - 1.0 * t * (1 - t) + rng.normal(0, 0.005, 300)]
    xyz = np.vstack([a, b, cable])
    s = segment(xyz, np.full(len(xyz), 6, np.uint8), SegmentParams(distance=0.3))
    assert s.labels[0] != s.labels[4000]
    assert (s.codes[8000:] == 1).mean() > 0.9 and (s.codes[:8000] == 6).all()


def test_a_pole_standing_in_rubble_is_split_off():
    rng = np.random.default_rng(13)
    rubble = rng.uniform([0, 0, 0], [12, 10, 2], (30000, 3))
    t = rng.uniform(0, 2 * np.pi, 2000)
    pole = np.c_[6 + 0.12 * np.cos(t), 5 + 0.12 * np.sin(t), rng.uniform(0, 8, 2000)]
    xyz = np.vstack([rubble, pole])
    codes = np.full(len(xyz), 6, np.uint8)
    heap = np.ones(len(xyz), bool)
    s = segment(xyz, codes, SegmentParams(distance=0.3), heap=heap)
    above = np.flatnonzero(pole[:, 2] > 2.5) + len(rubble)
    assert (s.codes[above] == 1).all()
    assert (s.codes[:len(rubble)] == 6).all()
    assert s.labels[above[0]] != s.labels[0]
    # without the heap mask nothing says it is rubble: one segment
    s0 = segment(xyz, codes, SegmentParams(distance=0.3))
    assert len(np.unique(s0.labels)) == 1


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(200, 3000))
def test_segment_measures_match_their_points(seed, n):
    # pieces are measured once and merged by their moments: every reported measure must equal
    # the one computed from the segment's points, whatever merged
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 30, (8, 3)) * [1, 1, 0.3]
    xyz = centres[rng.integers(0, 8, n)] + rng.normal(0, rng.uniform(0.2, 2.0), (n, 3))
    codes = rng.choice(np.array([1, 2, 5, 6], np.uint8), n)
    heap = rng.random(n) < 0.6
    s = segment(xyz, codes, SegmentParams(distance=0.6, min_points=5), heap=heap, rough=rng.random(n) < 0.4,
                origins=np.array([[0.0, 0.0, 1.5]]))
    assert len(s.labels) == n and s.labels.max() < len(s)
    for g in range(len(s)):
        pts = xyz[s.labels == g]
        assert len(pts) == s.count[g]
        assert np.allclose(pts.min(axis=0), s.bbox_min[g]) and np.allclose(pts.max(axis=0), s.bbox_max[g])
        assert np.allclose(pts.mean(axis=0), s.centroid[g], atol=1e-9)
        assert (s.codes[s.labels == g] == s.area_class[g]).all()
        # the oriented box holds every point
        c, sn = np.cos(s.obb_yaw[g]), np.sin(s.obb_yaw[g])
        d = pts[:, :2] - s.obb_centre[g][:2]
        u, v = c * d[:, 0] + sn * d[:, 1], -sn * d[:, 0] + c * d[:, 1]
        assert (np.abs(u) <= s.obb_half[g][0] + 1e-9).all() and (np.abs(v) <= s.obb_half[g][1] + 1e-9).all()
