"""Terrain, traversability and the two planners: slopes measured against planes and the synthetic hill,
the paper's 12, 18 and 45 degree robots on an extracted scan, and the diffusion path against the
shortest one."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from extractors.pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_VEGETATION
from extractors.synthetic import hill_slope_deg
from extractors.terrain import BUILDING, GROUND, UNKNOWN, VEGETATION, terrain_grid
from sss_kb.planning import (
    NoPath,
    RobotLimits,
    diffusion_path,
    path_length,
    plan_path,
    robot_limits,
    shortest_path,
    traversable,
)
from sss_kb.planning.planners import harmonic_potential


def plane(slope_deg, azimuth_deg, size=12.0, step=0.2, noise=0.0, seed=0):
    xy = np.mgrid[0:size:step, 0:size:step].reshape(2, -1).T
    g = math.tan(math.radians(slope_deg))
    a = math.radians(azimuth_deg)
    z = g * (xy[:, 0] * math.cos(a) + xy[:, 1] * math.sin(a))
    z += np.random.default_rng(seed).normal(0, noise, len(z)) if noise else 0
    return np.c_[xy, z]


@settings(max_examples=30, deadline=None)
@given(st.floats(0, 60), st.floats(0, 360), st.sampled_from([0.5, 1.0, 2.0]))
def test_a_plane_measures_its_own_slope_in_every_cell(slope, azimuth, cell):
    pts = plane(slope, azimuth)
    t = terrain_grid(pts, np.full(len(pts), ASPRS_GROUND), cell=cell)
    measured = t.slope_deg[np.isfinite(t.slope_deg)]
    assert len(measured) >= 0.8 * t.ground_points.astype(bool).sum()
    assert np.abs(measured - slope).max() < 0.01
    assert np.nanmax(t.roughness) < 1e-6
    assert (t.classes[t.ground_points > 0] == GROUND).all()


def test_roughness_is_the_noise_and_steps_the_height_jumps():
    pts = plane(0, 0, noise=0.05, seed=1)
    t = terrain_grid(pts, np.full(len(pts), ASPRS_GROUND), cell=1.0)
    assert 0.04 < np.nanmedian(t.roughness) < 0.06
    kerb = plane(0, 0)
    kerb[kerb[:, 0] >= 6, 2] += 0.3   # a 30 cm kerb along x = 6
    t = terrain_grid(kerb, np.full(len(kerb), ASPRS_GROUND), cell=1.0)
    assert np.nanmax(t.step[:, 5:7]) == pytest.approx(0.3, abs=0.01) and np.nanmax(t.step[:, :4]) < 0.01
    assert traversable(t, RobotLimits(90, max_step=0.2))[:, 5:7].sum() == 0


def test_any_point_not_ground_blocks_its_cell_and_the_majority_names_it():
    pts = plane(0, 0, size=4, step=0.25)
    codes = np.full(len(pts), ASPRS_GROUND)
    in_cell = (pts[:, 0] < 1) & (pts[:, 1] < 1)
    codes[np.flatnonzero(in_cell)[:3]] = ASPRS_BUILDING
    codes[np.flatnonzero(in_cell)[3:4]] = ASPRS_VEGETATION
    lone = np.flatnonzero((pts[:, 0] >= 3) & (pts[:, 1] >= 3))[:1]
    codes[lone] = ASPRS_VEGETATION
    gap = np.array([[10.5, 0.5, 0.0]])   # a cell further off, with no point in between
    t = terrain_grid(np.r_[pts, gap], np.r_[codes, ASPRS_GROUND], cell=1.0)
    assert t.classes[0, 0] == BUILDING and t.classes[3, 3] == VEGETATION
    assert t.classes[0, 5] == UNKNOWN and t.classes[0, 10] == GROUND
    free = traversable(t)
    assert not free[0, 0] and not free[3, 3] and not free[0, 5] and free[1, 1]
    assert traversable(t, unknown_passable=True)[0, 5]


def test_terrain_refuses_what_it_cannot_grid():
    with pytest.raises(ValueError, match="empty"):
        terrain_grid(np.zeros((0, 3)), np.zeros(0, int))
    with pytest.raises(ValueError, match="N codes"):
        terrain_grid(np.zeros((3, 3)), np.zeros(2, int))
    with pytest.raises(ValueError, match="too large"):
        terrain_grid(np.array([[0, 0, 0], [1e5, 1e5, 0]]), np.full(2, ASPRS_GROUND), cell=0.01)
    with pytest.raises(ValueError, match="degrees"):
        RobotLimits(120)


@pytest.mark.slow
def test_the_papers_three_robots_on_the_extracted_hill(small_scan, small_extraction):
    """Figure 7: at 12 degrees the hill is not traversable, at 45 fully, at 18 partly."""
    hill = small_scan.scene.hill
    t = terrain_grid(small_extraction.xyz, small_extraction.codes, cell=1.0)
    ny, nx = t.shape
    centres = np.stack(np.meshgrid(t.origin[0] + (np.arange(nx) + 0.5), t.origin[1] + (np.arange(ny) + 0.5)), -1)
    r = np.hypot(centres[..., 0] - hill["x"], centres[..., 1] - hill["y"])
    truth = hill_slope_deg(r, hill)
    ground = (t.classes == GROUND) & np.isfinite(t.slope_deg)
    near = ground & (r < 2.5 * hill["sigma"])   # the scan sees the hill's western flank
    assert near.sum() > 150
    # the measured slope follows the hill's (the scene's undulation adds a little)
    assert np.median(np.abs(t.slope_deg[near] - truth[near])) < 1.0
    hillside = near & (truth >= 12)   # the hill, where it is steeper than the gentlest robot
    assert hillside.sum() > 100
    share = {s: traversable(t, RobotLimits(s))[hillside].mean() for s in (12, 18, 45)}
    assert share[12] < 0.02                  # 12 degrees: the hill is not traversable
    assert share[45] == 1.0                  # 45 degrees: all of it
    assert 0.1 < share[18] < 0.9             # 18 degrees: partly
    foot = near & (truth < 10)
    assert traversable(t, RobotLimits(12))[foot].mean() > 0.9


def obstacle_map(n, seed, boxes):
    rng = np.random.default_rng(seed)
    free = np.ones((n, n), bool)
    for _ in range(boxes):
        i, j = rng.integers(0, n, 2)
        h, w = rng.integers(2, max(3, n // 4), 2)
        free[i:i + h, j:j + w] = False
    return free


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 12))
def test_the_diffusion_path_reaches_the_goal_through_free_cells_and_is_near_the_shortest(seed, boxes):
    free = obstacle_map(40, seed, boxes)
    start, goal = (1, 1), (38, 38)
    free[start] = free[goal] = True
    try:
        best = shortest_path(free, start, goal)
    except NoPath as exc:
        with pytest.raises(NoPath, match=str(exc)):
            diffusion_path(free, start, goal)
        return
    path = diffusion_path(free, start, goal)
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    assert free[path[:, 0], path[:, 1]].all()
    steps = np.abs(np.diff(path, axis=0))
    assert (steps.max(axis=1) == 1).all()
    diagonal = (steps == 1).all(axis=1)   # no corner of a blocked cell is cut
    a, b = path[:-1][diagonal], path[1:][diagonal]
    assert free[a[:, 0], b[:, 1]].all() and free[b[:, 0], a[:, 1]].all()
    assert path_length(best) <= path_length(path) + 1e-9


def boxes_map(n, seed, density=1 / 4000):
    """Random boxes over an n x n map, as bench/planning.py draws them, with the corners' ends free."""
    rng = np.random.default_rng(seed)
    free = np.ones((n, n), bool)
    for _ in range(int(n * n * density)):
        i, j = rng.integers(0, n, 2)
        h, w = rng.integers(5, max(6, n // 15), 2)
        free[i:i + h, j:j + w] = False
    start, goal = (n // 20, n // 20), (n - 1 - n // 20, n - 1 - n // 20)
    free[start] = free[goal] = True
    return free, start, goal


@pytest.mark.parametrize("seed", range(4))
def test_on_a_map_of_scattered_obstacles_the_diffusion_path_is_within_a_tenth_of_the_shortest(seed):
    free, start, goal = boxes_map(200, seed)
    best, path = shortest_path(free, start, goal), diffusion_path(free, start, goal)
    assert path_length(best) <= path_length(path) <= 1.1 * path_length(best)


def test_the_potential_is_harmonic_and_has_no_minimum_but_the_goal():
    free = obstacle_map(30, 3, 6)
    start, goal = (0, 0), (29, 29)
    free[start] = free[goal] = True
    phi = harmonic_potential(free, goal, start)
    inner = np.isfinite(phi)
    inner[start] = inner[goal] = False
    pad = np.pad(np.where(np.isfinite(phi), phi, np.nan), 1, constant_values=np.nan)
    ii, jj = np.nonzero(inner)
    nbrs = np.stack([pad[ii + 1 + di, jj + 1 + dj] for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1))])
    mean = np.nanmean(nbrs, axis=0)
    assert np.abs(phi[ii, jj] - mean).max() < 1e-9        # each cell the mean of its free neighbours
    assert (np.nanmin(nbrs, axis=0) < phi[ii, jj] + 1e-12).all()   # a lower neighbour everywhere


def test_no_path_says_why():
    free = np.ones((10, 10), bool)
    free[:, 5] = False
    for planner in (shortest_path, diffusion_path):
        with pytest.raises(NoPath, match="no traversable cells connect"):
            planner(free, (0, 0), (0, 9))
        with pytest.raises(NoPath, match="goal lies in a cell"):
            planner(free, (0, 0), (0, 5))


def test_a_plan_in_site_metres_with_its_reasons():
    # flat ground, a 35 degree ramp across the middle, and a building on the far side
    xy = np.mgrid[0:30:0.25, 0:12:0.25].reshape(2, -1).T
    z = np.clip(xy[:, 0] - 10, 0, 4) * math.tan(math.radians(35))
    codes = np.where((xy[:, 0] > 24) & (xy[:, 1] > 8), ASPRS_BUILDING, ASPRS_GROUND)
    t = terrain_grid(np.c_[xy, z], codes, cell=1.0)
    lengths = {}
    for method in ("diffusion", "shortest"):
        p = plan_path(t, (2.2, 2.5), (27.5, 3.1), RobotLimits(45), method=method)
        assert p.xy[0].tolist() == [2.2, 2.5] and p.xy[-1].tolist() == [27.5, 3.1]
        assert free_cells(t, p.cells) and p.climb_m == pytest.approx(4 * math.tan(math.radians(35)), abs=0.3)
        feature = p.geojson()
        assert feature["geometry"]["type"] == "LineString" and feature["properties"]["method"] == method
        assert feature["properties"]["length_m"] == pytest.approx(p.length_m, abs=1e-3)
        lengths[method] = p.length_m
    assert 25.3 <= lengths["shortest"] < 1.1 * 25.3 and lengths["diffusion"] >= lengths["shortest"] - 0.5
    with pytest.raises(NoPath, match="no slope under 18 degrees connects"):
        plan_path(t, (2.2, 2.5), (27.5, 3.1), RobotLimits(18))
    with pytest.raises(NoPath, match="goal lies in a building cell"):
        plan_path(t, (2.2, 2.5), (27.5, 10.5), RobotLimits(45))
    with pytest.raises(NoPath, match="start lies in a cell the robot cannot enter: its slope is 35 degrees"):
        plan_path(t, (12.5, 5.5), (27.5, 3.1), RobotLimits(18))
    with pytest.raises(NoPath, match="off the terrain grid"):
        plan_path(t, (-5, 0), (27.5, 3.1))
    # a wide robot keeps off the building: its footprint grows the obstacle
    wide = plan_path(t, (20.5, 11.5), (20.5, 0.5), RobotLimits(45, length=4, width=4), method="shortest")
    assert wide.xy[:, 0].max() <= 25 - 2 * math.sqrt(2) + 0.5 + 1e-9


def free_cells(t, cells) -> bool:
    return bool(traversable(t, RobotLimits(45))[cells[:, 0], cells[:, 1]].all())


def test_a_robots_limits_come_from_the_knowledge_base():
    from sss_kb.site_demo import COMMAND_POST, UAV, UGV
    from sss_kb.store import KnowledgeBase

    with KnowledgeBase() as kb:
        kb.load_data(COMMAND_POST.encode(), "ttl", graph="https://w3id.org/sss/graph/ingest/command-post",
                     name="the command post's facts")
        ugv = robot_limits(kb, UGV)
        assert (ugv.max_slope_deg, ugv.length, ugv.width, ugv.iri) == (18.0, 0.8, 0.6, UGV)
        with pytest.raises(ValueError, match="no sss:maxSlope"):
            robot_limits(kb, UAV)
        with pytest.raises(ValueError, match="knows no robot"):
            robot_limits(kb, "https://w3id.org/sss/data/nobody")


@pytest.mark.slow
def test_the_terrain_stage_goes_into_the_model_and_the_knowledge_base(small_scan, small_extraction):
    from extractors.model import SemanticModel
    from extractors.terrain import TerrainGrid
    from sss_kb.ingest import ingest_model
    from sss_kb.mapping import crs_iri
    from sss_kb.planning import site_terrain
    from sss_kb.store import KnowledgeBase

    model = small_extraction.model
    grid = TerrainGrid.from_coverage(model.terrain)
    off = small_scan.cloud.offset
    assert np.allclose(grid.origin % 1.0, 0) and grid.cell == 1.0   # lines on whole metres of the world
    world = terrain_grid(small_extraction.xyz + off, small_extraction.codes, cell=1.0)
    assert np.array_equal(grid.classes, world.classes) and np.array_equal(grid.ground_points, world.ground_points)
    assert np.allclose(grid.height, world.height, atol=6e-4, equal_nan=True)
    assert np.allclose(grid.slope_deg, world.slope_deg, atol=6e-3, equal_nan=True)
    assert SemanticModel.from_json(model.to_json()).terrain == model.terrain
    with KnowledgeBase() as kb:
        ingest_model(kb, model, time="2026-01-01T10:00:00Z")
        stored = site_terrain(kb)
        assert stored.crs == crs_iri(model.crs_wkt)
        for name in ("height", "slope_deg", "roughness", "classes", "ground_points"):
            assert np.array_equal(getattr(stored, name), getattr(grid, name), equal_nan=name != "classes" and
                                  name != "ground_points")
        box = [float(r[0].value) for r in kb.query(
            "PREFIX sss: <https://w3id.org/sss/ontology#> SELECT ?v WHERE { ?t a sss:TerrainGrid ; "
            "sss:hasBoundingBox [ sss:minX ?v ] }")]
        assert box == [grid.origin[0]]


def test_a_mosaic_puts_the_later_scan_on_top_and_refuses_grids_that_do_not_line_up():
    from extractors.terrain import TerrainGrid, mosaic

    flat = plane(0, 0, size=6, step=0.25)
    early = terrain_grid(flat, np.full(len(flat), ASPRS_GROUND))
    later_pts = plane(0, 0, size=6, step=0.25) + [3, 0, 0]
    codes = np.full(len(later_pts), ASPRS_GROUND)
    codes[later_pts[:, 0] < 4] = ASPRS_BUILDING   # debris fell where the first scan saw ground
    later = terrain_grid(later_pts, codes)
    m = mosaic([early, later])
    assert m.shape == (6, 9) and m.origin.tolist() == [0.0, 0.0]
    assert (m.classes[:, :3] == GROUND).all() and (m.classes[:, 3] == BUILDING).all()
    assert (m.classes[:, 4:] == GROUND).all()
    assert (mosaic([later, early]).classes[:, 3] == GROUND).all()
    with pytest.raises(ValueError, match="do not line up|does not line up"):
        mosaic([early, terrain_grid(flat, np.full(len(flat), ASPRS_GROUND), anchor=(0.5, 0))])
    with pytest.raises(ValueError, match="cannot be joined"):
        mosaic([early, terrain_grid(flat, np.full(len(flat), ASPRS_GROUND), cell=2.0)])
    with pytest.raises(ValueError, match="not a terrain coverage"):
        TerrainGrid.from_coverage({"type": "Coverage"})
    cov = early.coverage()
    cov["ranges"]["height"]["values"] = cov["ranges"]["height"]["values"][:-1]
    with pytest.raises(ValueError, match="height range"):
        TerrainGrid.from_coverage(cov)


def test_the_diffusion_method_refuses_a_terrain_too_large_for_it():
    from extractors.terrain import TerrainGrid
    from sss_kb.planning.plan import MAX_DIFFUSION_CELLS

    n = int(np.sqrt(MAX_DIFFUSION_CELLS)) + 1
    flat = np.zeros((n, n), np.float32)
    t = TerrainGrid(origin=np.zeros(2), cell=1.0, height=flat, slope_deg=flat, roughness=flat, step=flat,
                    classes=np.zeros((n, n), np.int8), ground_points=np.ones((n, n), np.int32))
    with pytest.raises(ValueError, match="more than the diffusion method takes"):
        plan_path(t, (0.5, 0.5), (5.5, 0.5))
