"""PNG figures like the paper's figures 6 to 8, from the site the knowledge base holds: traversability by
label with a planned path, traversability for the 12, 18 and 45 degree robots, and the space around a
UAV on the verge of several cells.

``sss figures DIR`` writes all three (:func:`mission_figures`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from extractors.terrain import TERRAIN_CLASSES, TerrainGrid

# the colours of extractors.evaluation.figures: ground brown, building red, vegetation green, other blue
CLASS_COLOURS = ("#a0785a", "#d62728", "#2ca02c", "#1f77b4", "#d9d9d9")
STATUS_COLOURS = {"Free": "#2ca02c", "Dangerous": "#d62728", "AttentionNeeded": "#ff7f0e", "Unknown": "#7f7f7f"}
DPI = 110


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _offset(t: TerrainGrid) -> np.ndarray:
    """A round origin the axes count from, so that UTM-sized coordinates stay readable."""
    return np.floor(t.origin / 100.0) * 100.0


def _extent(t: TerrainGrid):
    ny, nx = t.shape
    x0, y0 = t.origin - _offset(t)
    return (x0, x0 + nx * t.cell, y0, y0 + ny * t.cell)


def _labels(ax, off, y=True):
    ax.set_xlabel(f"x − {off[0]:.0f} (m)" if off[0] else "x (m)")
    if y:
        ax.set_ylabel(f"y − {off[1]:.0f} (m)" if off[1] else "y (m)")


def _save(plt, fig, path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return Path(path)


def traversability_figure(path, terrain: TerrainGrid, free: np.ndarray, paths=()) -> Path:
    """Figure 6: the terrain by label, the traversability map, and the paths found on it.

    Parameters
    ----------
    path : str or path-like
        The PNG file.
    terrain : TerrainGrid
    free : (ny, nx) bool array
        The traversability map the paths were planned on.
    paths : sequence of PlannedPath, optional

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile
    >>> from extractors.terrain import terrain_grid
    >>> xy = np.mgrid[0:10:0.5, 0:10:0.5].reshape(2, -1).T
    >>> t = terrain_grid(np.c_[xy, 0 * xy[:, 0]], np.full(len(xy), 2))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     traversability_figure(Path(tmp) / "f.png", t, t.classes == 0).read_bytes()[:4]
    b'\\x89PNG'
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.2), sharex=True, sharey=True)
    ext = _extent(terrain)
    axes[0].imshow(terrain.classes, origin="lower", extent=ext, interpolation="nearest",
                   cmap=ListedColormap(CLASS_COLOURS), vmin=-0.5, vmax=len(CLASS_COLOURS) - 0.5)
    axes[0].set_title("traversability by label")
    axes[0].legend(handles=[Patch(color=c, label=n) for n, c in zip(TERRAIN_CLASSES, CLASS_COLOURS, strict=True)],
                   loc="upper right", fontsize=7)
    for ax in axes[1:]:
        ax.imshow(free, origin="lower", extent=ext, interpolation="nearest",
                  cmap=ListedColormap(["#222222", "#ffffff"]), vmin=0, vmax=1)
    axes[1].set_title("traversability map (white: passable)")
    styles = {"diffusion": ("#1f77b4", "-"), "shortest": ("#ff7f0e", "--")}
    off = _offset(terrain)
    for p in paths:
        colour, dash = styles.get(p.method, ("#9467bd", "-"))
        xy = p.xy - off
        axes[2].plot(xy[:, 0], xy[:, 1], dash, color=colour, lw=2, label=f"{p.method} {p.length_m:.1f} m")
    if paths:
        axes[2].plot(*(paths[0].xy[0] - off), "o", color="#2ca02c", ms=8, label="start")
        axes[2].plot(*(paths[0].xy[-1] - off), "*", color="#d62728", ms=12, label="goal")
        axes[2].legend(loc="upper right", fontsize=8)
    axes[2].set_title("path found")
    for k, ax in enumerate(axes):
        _labels(ax, off, y=k == 0)
        ax.set_aspect("equal")
    return _save(plt, fig, path)


def slope_figure(path, terrain: TerrainGrid, masks: dict) -> Path:
    """Figure 7: where robots of each maximum slope can drive, over the terrain's slope.

    Parameters
    ----------
    path : str or path-like
    terrain : TerrainGrid
    masks : dict
        Maximum slope (degrees) to its traversability map.

    Returns
    -------
    Path
    """
    from matplotlib.colors import ListedColormap

    plt = _plt()
    fig, axes = plt.subplots(1, len(masks), figsize=(5 * len(masks) + 1, 5.4), sharex=True, sharey=True,
                             layout="constrained")
    axes = np.atleast_1d(axes)
    ext = _extent(terrain)
    ground = terrain.classes == 0
    for k, (ax, (slope, free)) in enumerate(zip(axes, masks.items(), strict=True)):
        shade = ax.imshow(np.where(ground, terrain.slope_deg, np.nan), origin="lower", extent=ext,
                          interpolation="nearest", cmap="Greys", vmin=0, vmax=60)
        ax.imshow(np.where(free, 1.0, np.nan), origin="lower", extent=ext, interpolation="nearest",
                  cmap=ListedColormap(["#2ca02c"]), alpha=0.6)
        share = free[ground].mean() if ground.any() else 0.0
        ax.set_title(f"max slope {slope:g}°\n{share:.0%} of the ground passable")
        _labels(ax, _offset(terrain), y=k == 0)
        ax.set_aspect("equal")
    fig.colorbar(shade, ax=list(axes), shrink=0.7, label="ground slope (degrees); green: passable")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return Path(path)


def space_figure(path, space: dict, cells: dict) -> Path:
    """Figure 8: a robot's box among the space cells it touches, coloured by status.

    Parameters
    ----------
    path : str or path-like
    space : dict
        :func:`~sss_kb.objects.space_at`'s answer for the box.
    cells : dict
        Cell IRI to (status, bbox_min, bbox_max); those the box touches are drawn.

    Returns
    -------
    Path
    """
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = _plt()
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=25, azim=-55)

    def cuboid(lo, hi, colour, alpha, edge):
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                      [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
        faces = [[v[i] for i in f] for f in ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5),
                                             (0, 3, 7, 4))]
        ax.add_collection3d(Poly3DCollection(faces, facecolors=colour, alpha=alpha, edgecolors=edge, linewidths=0.6))

    touched = {r["object"]: r["relation"] for r in space.get("relations") or []}
    shown = {iri: c for iri, c in cells.items() if iri in touched}
    box = space["robot_box"]
    off = np.floor(np.asarray(box["bbox_min"]) / 10.0) * 10.0
    for status, lo, hi in shown.values():
        cuboid(np.asarray(lo) - off, np.asarray(hi) - off, STATUS_COLOURS.get(status, "#7f7f7f"), 0.22, "#00000088")
    # the UAV drawn five times its size, or a 1 m box among 10 m cells is a speck
    centre = (np.asarray(box["bbox_min"]) + np.asarray(box["bbox_max"])) / 2 - off
    half = 2.5 * (np.asarray(box["bbox_max"]) - np.asarray(box["bbox_min"]))
    cuboid(centre - half / 2, centre + half / 2, "#00cc00", 0.95, "#004400")
    corners = np.array([c[1] for c in shown.values()] + [c[2] for c in shown.values()]) - off
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    for setter, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi, strict=True):
        setter(a, b)
    ax.set_box_aspect(hi - lo)
    ax.set_xlabel(f"x − {off[0]:.0f} (m)")
    ax.set_ylabel(f"y − {off[1]:.0f} (m)")
    ax.set_zlabel(f"z − {off[2]:.0f} (m)")
    counts = {}
    for iri in touched:
        if iri in cells:
            counts[cells[iri][0]] = counts.get(cells[iri][0], 0) + 1
    names = {"Free": "free", "Dangerous": "dangerous", "AttentionNeeded": "attention needed", "Unknown": "unknown"}
    ax.set_title("UAV on the verge of " + ", ".join(f"{n} {names[s]}" for s, n in sorted(counts.items())))
    ax.legend(handles=[Patch(color=c, label=names[s]) for s, c in STATUS_COLOURS.items()]
              + [Patch(color="#00cc00", label="UAV (drawn 5 times its size)")], loc="upper left", fontsize=8)
    return _save(plt, fig, path)


def mission_figures(directory, kb, *, start=None, goal=None, uav=None) -> list[Path]:
    """Figures 6 to 8 of the site in the knowledge base.

    Parameters
    ----------
    directory : str or path-like
        Where ``traversability.png``, ``slopes.png`` and ``space_uav.png`` go.
    kb : KnowledgeBase
    start, goal : (2,) floats, optional
        The path of figure 6; by default two far-apart cells of the largest region a robot of 18 degrees
        can drive.
    uav : (3,) floats, optional
        Where the UAV's 1 m box stands in figure 8; by default on an edge of the latest scan's space grid
        between two free cells, one that needs attention and one that is dangerous (or as many of those
        kinds as an edge has).

    Returns
    -------
    list of Path
    """
    from ..objects import space_at
    from .plan import plan_path, site_terrain
    from .traversability import RobotLimits, traversable

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    terrain = site_terrain(kb)
    robot = RobotLimits(18)
    free = traversable(terrain, robot)
    if start is None or goal is None:
        start, goal = _far_ends(terrain, free)
    paths = [plan_path(terrain, start, goal, robot, method=m) for m in ("diffusion", "shortest")]
    files = [traversability_figure(out / "traversability.png", terrain, free, paths),
             slope_figure(out / "slopes.png", terrain, {s: traversable(terrain, RobotLimits(s)) for s in (12, 18, 45)})]
    cells = _latest_cells(kb)
    if uav is None:
        uav = _verge(cells)
    space = space_at(kb, *uav, size=(1.0, 1.0, 1.0))
    files.append(space_figure(out / "space_uav.png", space, cells))
    return files


def _far_ends(terrain: TerrainGrid, free: np.ndarray):
    from scipy import ndimage

    labels, n = ndimage.label(free)
    if n == 0:
        raise ValueError("no cell of the terrain is passable for an 18 degree robot")
    biggest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    cells = np.argwhere(labels == biggest)
    a = cells[0]
    b = cells[np.argmax(np.hypot(*(cells - a).T))]
    return terrain.centre(*a), terrain.centre(*b)


def _latest_cells(kb) -> dict:
    """The latest scan's space cells: IRI to (status local name, bbox_min, bbox_max)."""
    from ..objects import latest_cell_scan
    from ..vocab import SPARQL_PREFIXES

    scan = latest_cell_scan(kb)
    if scan is None:
        return {}
    rows = kb.query(SPARQL_PREFIXES + f"""SELECT ?c ?s ?x0 ?y0 ?z0 ?x1 ?y1 ?z1 WHERE {{ BIND (<{scan}> AS ?scan)
        ?c a sss:SpaceCell ; sss:extractedFrom ?scan ; sss:hasSpaceStatus ?s ;
           sss:hasBoundingBox [ sss:minX ?x0 ; sss:minY ?y0 ; sss:minZ ?z0 ; sss:maxX ?x1 ; sss:maxY ?y1 ;
                                sss:maxZ ?z1 ] }}""")
    return {r["c"].value: (r["s"].value.rsplit("#", 1)[-1], [float(r[k].value) for k in ("x0", "y0", "z0")],
                           [float(r[k].value) for k in ("x1", "y1", "z1")]) for r in rows}


def _verge(cells: dict) -> tuple[float, float, float]:
    """Where a 1 m box stands on an edge of the grid touching the most kinds of the paper's figure 8."""
    by_corner: dict[tuple, str] = {}
    for status, lo, _ in cells.values():
        by_corner[tuple(np.round(lo, 3))] = status
    size = next(iter(cells.values()))
    edge = np.round(np.asarray(size[2]) - np.asarray(size[1]), 3)
    wanted = ["AttentionNeeded", "Dangerous", "Free", "Free"]
    best, best_score = None, -1
    for corner in by_corner:
        c = np.asarray(corner)
        for axis in range(3):
            a, b = (d for d in range(3) if d != axis)
            statuses = []
            for da in (-1, 0):
                for db in (-1, 0):
                    k = c.copy()
                    k[a] += da * edge[a]
                    k[b] += db * edge[b]
                    statuses.append(by_corner.get(tuple(np.round(k, 3))))
            if None in statuses:
                continue
            score = sum(min(statuses.count(s), wanted.count(s)) for s in set(wanted))
            if score > best_score:
                middle = c.copy()
                middle[axis] += edge[axis] / 2
                best, best_score = middle, score
    if best is None:
        raise ValueError("the latest scan's space grid has no inner edge to put the UAV on")
    return float(best[0]), float(best[1]), float(best[2] - 0.5)


__all__ = ["mission_figures", "slope_figure", "space_figure", "traversability_figure"]
