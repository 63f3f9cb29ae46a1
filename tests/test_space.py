import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.space import ATTENTION_NEEDED, DANGEROUS, FREE, UNKNOWN, SpaceParams, classify_space


def test_paper_rules_on_a_wall_a_cable_and_far_air():
    rng = np.random.default_rng(0)
    ground = np.c_[rng.uniform(0, 60, (40000, 2)), rng.normal(0, 0.01, 40000)]
    wall = np.c_[np.full(20000, 15.0), rng.uniform(11, 19, 20000), rng.uniform(0, 19, 20000)]
    # a cable 25 m up, crossing the air from x=20 to x=50 along y=35
    t = rng.uniform(20, 50, 600)
    cable = np.c_[t, np.full(600, 35.0), np.full(600, 25.0)]
    xyz = np.vstack([ground, wall, cable])
    g = classify_space(xyz, origins=np.array([[30.0, 30.0, 1.5]]), params=SpaceParams(max_range=100.0))

    def ijk(p):
        return tuple(np.floor((np.asarray(p) - g.origin) / g.cell).astype(int))

    assert g.status[ijk([15, 15, 5])] == DANGEROUS            # the wall: thousands of points filling the cell
    assert g.status[ijk([35, 35, 25])] == ATTENTION_NEEDED     # the cable: few points, little volume, free around
    assert g.status[ijk([35, 45, 25])] == FREE                 # air next to it, within half the range
    assert g.status[ijk([35, 35, -15])] == UNKNOWN             # under the ground (z < 0 holds noise points)
    # farther than half the range (50 m) from the scanner, empty air is unknown
    assert g.status[ijk([65, 65, 25])] == UNKNOWN
    assert g.count[ijk([35, 35, 25])] < 2000 and g.fill[ijk([35, 35, 25])] < 0.05


def test_without_scanner_origins_empty_air_is_free():
    xyz = np.random.default_rng(1).uniform(0, 30, (5000, 3))
    g = classify_space(xyz)
    assert g.tally()["unknown"] == 0 or (g.status[g.count > 0] != UNKNOWN).all()
    assert (g.status[g.count == 0] != DANGEROUS).all()


def test_bad_input_is_refused():
    import pytest

    with pytest.raises(ValueError, match="NaN"):
        classify_space(np.array([[0.0, 0, np.nan]]))
    with pytest.raises(ValueError, match="points"):
        classify_space(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="too large"):
        classify_space(np.array([[0.0, 0, 0], [1e6, 1e6, 1e4]]), params=SpaceParams(cell=1.0))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.integers(1, 3000), st.floats(2.0, 12.0))
def test_every_cell_follows_the_rules(seed, n, cell):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, 40, (n, 3)) * [1, 1, 0.5]
    origins = rng.uniform(0, 40, (2, 3))
    p = SpaceParams(cell=cell, max_range=40.0)
    g = classify_space(xyz, origins, p)
    assert g.count.sum() == n
    s = g.status
    empty = g.count == 0
    assert ((s == FREE) <= empty).all() and ((s == DANGEROUS) <= ~empty).all()
    att = s == ATTENTION_NEEDED
    assert (g.count[att] < p.attention_max_points).all() or (g.count[att] <= p.dangerous_points).all()
    # every dangerous cell fails an attention rule; every attention cell touches a free cell
    free = np.pad(s == FREE, 1)
    touch = np.zeros_like(free)
    for ax in range(3):
        touch |= np.roll(free, 1, ax) | np.roll(free, -1, ax)
    touch = touch[1:-1, 1:-1, 1:-1]
    assert touch[att].all()
    dang = s == DANGEROUS
    assert (~touch[dang] | (g.count[dang] >= p.attention_max_points) | (g.fill[dang] > p.attention_max_fill)).all()
    # unknown empty cells are under the terrain or beyond half the range of every scanner
    centres = g.origin + (np.argwhere(s == UNKNOWN) + 0.5) * g.cell
    d = np.min(np.linalg.norm(centres[:, None] - origins[None], axis=2), axis=1) if len(centres) else np.zeros(0)
    below = np.zeros(len(centres), bool)
    occ = ~empty
    for t, (i, j, k) in enumerate(np.argwhere(s == UNKNOWN)):
        below[t] = occ[i, j, k + 1:].any()
    assert ((d > p.max_range / 2) | below).all()
