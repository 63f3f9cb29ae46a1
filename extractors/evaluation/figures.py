"""PNG figures like the paper's figures 3 to 5: space cells, area classes (2D grid next to 3D grid), segments.

Each figure is drawn as a top view and as a perspective view. The top view
is an image of about one screen pixel per cell, each cell showing its highest
point: what a scatter plot of every point shows, drawn in a fraction of the
time. The perspective view scatters a seeded subsample of the points.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..grid import highest_per_cell
from ..pointcloud import ASPRS_BUILDING, ASPRS_GROUND, ASPRS_OTHER, ASPRS_VEGETATION
from ..space import STATUS_NAMES

FREE, DANGEROUS, ATTENTION_NEEDED, UNKNOWN = (STATUS_NAMES.index(name)
                                              for name in ("free", "dangerous", "attention_needed", "unknown"))

CLASS_COLOURS = {ASPRS_GROUND: ("ground", "#a0785a"), ASPRS_BUILDING: ("building", "#d62728"),
                 ASPRS_VEGETATION: ("vegetation", "#2ca02c"), ASPRS_OTHER: ("other", "#1f77b4")}
# the paper's colours: red dangerous, orange attention needed, green free
STATUS_COLOURS = {DANGEROUS: ("dangerous", "#d62728"), ATTENTION_NEEDED: ("attention needed", "#ff7f0e"),
                  FREE: ("free", "#2ca02c"), UNKNOWN: ("unknown", "#7f7f7f")}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


DPI = 110


def _save(plt, fig, path) -> Path:
    fig.tight_layout()
    # the engine tight_layout leaves behind would make savefig draw the figure twice
    fig.set_layout_engine(None)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return Path(path)


def _sample(n: int, limit: int) -> np.ndarray:
    if n <= limit:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).choice(n, limit, replace=False))


def _axes(fig, view: str, pos):
    if view == "top":
        ax = fig.add_subplot(*pos)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        return ax
    ax = fig.add_subplot(*pos, projection="3d")
    ax.view_init(elev=30, azim=-60)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    return ax


def _top_raster(ax, xyz, rgba):
    """The points seen from above as an image of about one screen pixel per cell, the highest on top.

    A scatter draws each marker on its own; the image is one array of every point, drawn at once.
    """
    if not len(xyz):
        return
    w, h = ax.figure.get_size_inches() * DPI * np.asarray(ax.get_position().size)
    lo = xyz[:, :2].min(axis=0)
    span = np.maximum(xyz[:, :2].max(axis=0) - lo, 1e-6)
    cell = max(span[0] / max(w, 1.0), span[1] / max(h, 1.0))
    shape = np.floor(span / cell).astype(np.int64) + 1
    ij = np.minimum(np.floor((xyz[:, :2] - lo) / cell).astype(np.int64), shape - 1)
    top = highest_per_cell(ij[:, 1] * shape[0] + ij[:, 0], np.ascontiguousarray(xyz[:, 2]), int(np.prod(shape)))
    top = top[top >= 0]
    image = np.zeros((shape[1], shape[0], 4))
    image[ij[top, 1], ij[top, 0]] = rgba[top]
    ax.imshow(image, origin="lower", interpolation="nearest",
              extent=(lo[0], lo[0] + shape[0] * cell, lo[1], lo[1] + shape[1] * cell))


def _rgba(colours, n: int) -> np.ndarray:
    c = np.broadcast_to(np.asarray(colours, dtype=float), (n, np.shape(colours)[-1]))
    return c if c.shape[1] == 4 else np.c_[c, np.ones(n)]


def _scatter(ax, view, xyz, colours, size=0.5, limit: int = 100_000):
    if view == "top":
        _top_raster(ax, xyz, _rgba(colours, len(xyz)))
    else:
        idx = _sample(len(xyz), limit)
        points = ax.scatter(xyz[idx, 0], xyz[idx, 1], xyz[idx, 2], c=_rgba(colours, len(xyz))[idx], s=size,
                            linewidths=0, depthshade=False, marker="s")
        points.set_in_layout(False)   # the layout would draw every point once more to measure them
        _equal_3d(ax, xyz)


def _class_rgba(codes: np.ndarray) -> np.ndarray:
    """Each point's class colour as RGBA rows: matplotlib reads an array at once, hex strings one by one."""
    from matplotlib.colors import to_rgba

    table = np.array([to_rgba(CLASS_COLOURS.get(v, ("", "#000000"))[1]) for v in range(256)])
    return table[np.asarray(codes, dtype=np.uint8)]


def _equal_3d(ax, xyz):
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    ax.set_box_aspect(np.maximum(hi - lo, 1e-3))


def _legend(ax, items):
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=c, label=name) for name, c in items], loc="upper right", fontsize=7)


def class_figure(path, xyz, codes_2d, codes_3d, view: str = "top", limit: int = 100_000) -> Path:
    """Area classes on the 2D grid (left) and the 3D grid (right), like the paper's figure 4.

    Parameters
    ----------
    path : str or path-like
        The PNG file to write.
    xyz : (n, 3) float array
        The points, local metres.
    codes_2d, codes_3d : (n,) int arrays
        Each point's ASPRS area class on the 2D and on the 3D grid.
    view : str, optional
        "top" (from above, higher points drawn last) or "perspective".
    limit : int, optional
        At most this many points are drawn in the perspective view (a seeded subsample).

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> xyz = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 3]])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     png = class_figure(Path(tmp) / "area_top.png", xyz, np.array([2, 2, 6]), np.array([2, 6, 6]))
    ...     png.read_bytes()[:4]
    b'\\x89PNG'
    """
    plt = _plt()
    fig = plt.figure(figsize=(13, 6))
    for k, (codes, title) in enumerate(((codes_2d, "2D grid"), (codes_3d, "3D grid"))):
        ax = _axes(fig, view, (1, 2, k + 1))
        _scatter(ax, view, xyz, _class_rgba(codes), limit=limit)
        ax.set_title(f"area classes, {title}")
        _legend(ax, CLASS_COLOURS.values())
    return _save(plt, fig, path)


def space_figure(path, space, xyz, view: str = "top", limit: int = 100_000) -> Path:
    """Space cells by status over the points, like the paper's figure 3.

    The top view colours each column by its most severe status; the
    perspective view draws the dangerous and attention-needed cells as
    voxels (free and unknown cells left out).

    Parameters
    ----------
    path : str or path-like
        The PNG file to write.
    space : SpaceGrid
        The space cells (:func:`~extractors.space.classify_space`).
    xyz : (n, 3) float array
        The points, local metres, drawn in black.
    view : str, optional
        "top" or "perspective".
    limit : int, optional
        At most this many points are drawn in the perspective view (a seeded subsample).

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> from extractors.space import SpaceGrid
    >>> status = np.array([[[DANGEROUS], [FREE]], [[ATTENTION_NEEDED], [UNKNOWN]]], np.uint8)
    >>> grid = SpaceGrid(origin=np.zeros(3), cell=10.0, count=np.ones((2, 2, 1), np.int64),
    ...                  fill=np.zeros((2, 2, 1), np.float32), status=status)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     png = space_figure(Path(tmp) / "space_top.png", grid, np.array([[5.0, 5, 5], [15, 5, 5]]))
    ...     png.read_bytes()[:4]
    b'\\x89PNG'
    """
    plt = _plt()
    fig = plt.figure(figsize=(8, 7))
    ax = _axes(fig, view, (1, 1, 1))
    idx = _sample(len(xyz), limit)
    status = space.status
    if view == "top":
        # a column shows its most severe status: dangerous, then attention needed
        col = np.full(status.shape[:2], -1)
        col[(status == ATTENTION_NEEDED).any(axis=2)] = ATTENTION_NEEDED
        col[(status == DANGEROUS).any(axis=2)] = DANGEROUS
        col[(col < 0) & (status == FREE).any(axis=2)] = FREE
        col[col < 0] = UNKNOWN
        rgba = np.zeros(status.shape[:2] + (4,))
        from matplotlib.colors import to_rgba

        for code, (_, c) in STATUS_COLOURS.items():
            rgba[col == code] = to_rgba(c, 0.55)
        x0, y0 = space.origin[0], space.origin[1]
        ext = [x0, x0 + status.shape[0] * space.cell, y0, y0 + status.shape[1] * space.cell]
        ax.imshow(np.transpose(rgba, (1, 0, 2)), origin="lower", extent=ext, interpolation="nearest")
        _top_raster(ax, xyz, np.tile([0.0, 0.0, 0.0, 1.0], (len(xyz), 1)))
    else:
        ax.scatter(xyz[idx, 0], xyz[idx, 1], xyz[idx, 2], c="k", s=0.05, linewidths=0, depthshade=False)
        filled = (status == DANGEROUS) | (status == ATTENTION_NEEDED)
        colours = np.empty(status.shape, dtype=object)
        colours[status == DANGEROUS] = STATUS_COLOURS[DANGEROUS][1] + "55"
        colours[status == ATTENTION_NEEDED] = STATUS_COLOURS[ATTENTION_NEEDED][1] + "88"
        gx, gy, gz = (space.origin[a] + np.arange(status.shape[a] + 1) * space.cell for a in range(3))
        X, Y, Z = np.meshgrid(gx, gy, gz, indexing="ij")
        ax.voxels(X, Y, Z, filled, facecolors=colours, edgecolor="#00000022")
        _equal_3d(ax, np.c_[[gx[0], gy[0], gz[0]], [gx[-1], gy[-1], gz[-1]]].T)
    ax.set_title(f"space cells ({space.cell:g} m)")
    _legend(ax, [STATUS_COLOURS[k] for k in (DANGEROUS, ATTENTION_NEEDED, FREE)]
            + ([STATUS_COLOURS[UNKNOWN]] if view == "top" else []))
    return _save(plt, fig, path)


def segment_figure(path, xyz, labels, view: str = "top", limit: int = 100_000) -> Path:
    """Segments in random colours (points of no segment in grey), like the paper's figure 5.

    Parameters
    ----------
    path : str or path-like
        The PNG file to write.
    xyz : (n, 3) float array
        The points, local metres.
    labels : (n,) int array
        Each point's segment; -1 for none.
    view : str, optional
        "top" or "perspective".
    limit : int, optional
        At most this many points are drawn in the perspective view (a seeded subsample).

    Returns
    -------
    path : Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> xyz = np.array([[0.0, 0, 0], [1, 0, 0], [5, 5, 1]])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     png = segment_figure(Path(tmp) / "segments_top.png", xyz, np.array([0, 0, -1]))
    ...     png.read_bytes()[:4]
    b'\\x89PNG'
    """
    plt = _plt()
    m = int(labels.max()) + 1 if len(labels) and labels.max() >= 0 else 0
    palette = np.random.default_rng(1).uniform(0.15, 0.95, (max(m, 1), 3))
    colours = np.where(labels[:, None] >= 0, palette[np.maximum(labels, 0)], 0.8)
    fig = plt.figure(figsize=(8, 7))
    ax = _axes(fig, view, (1, 1, 1))
    _scatter(ax, view, xyz, colours, limit=limit)
    ax.set_title(f"segments ({m})")
    return _save(plt, fig, path)


def write_figures(directory, extraction, codes_2d: np.ndarray, codes_3d: np.ndarray) -> list[Path]:
    """All figures of an extraction, top and perspective views.

    Parameters
    ----------
    directory : str or path-like
        Where the PNG files go (made if missing): ``space_{view}.png``,
        ``area_{view}.png`` and ``segments_{view}.png`` for the views "top"
        and "perspective".
    extraction : Extraction
        What :func:`~extractors.extract.extract` returned.
    codes_2d, codes_3d : (n,) int arrays
        Each kept point's area class on the 2D and on the 3D grid.

    Returns
    -------
    files : list of Path
        The six files written.

    See Also
    --------
    write_extraction_figures : the same, with the area classes on the other grid computed.

    Examples
    --------
    >>> import tempfile
    >>> from extractors.extract import extract
    >>> from extractors.pointcloud import PointCloud
    >>> rng = np.random.default_rng(0)
    >>> ex = extract(PointCloud(np.c_[rng.uniform(0, 10, (2000, 2)), rng.normal(0, 0.005, 2000)]))
    >>> flat_2d = np.full(len(ex.xyz), ASPRS_GROUND)   # a flat ground is ground on the 2D grid too
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     files = write_figures(tmp, ex, flat_2d, ex.area.codes)
    ...     [f.name for f in files]
    ['space_top.png', 'area_top.png', 'segments_top.png',
     'space_perspective.png', 'area_perspective.png', 'segments_perspective.png']
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    xyz = extraction.xyz
    written = []
    for view in ("top", "perspective"):
        written.append(space_figure(out / f"space_{view}.png", extraction.space, xyz, view))
        written.append(class_figure(out / f"area_{view}.png", xyz, codes_2d, codes_3d, view))
        written.append(segment_figure(out / f"segments_{view}.png", xyz, extraction.segment_ids, view))
    return written


def write_extraction_figures(directory, extraction) -> list[Path]:
    """All figures of an extraction, with the area classes on the other grid computed for the comparison.

    The paper's figure 4 sets the 2D grid beside the 3D grid, so the area
    stage runs once more with the other grid (and the C that goes with it).

    Parameters
    ----------
    directory : str or path-like
        Where the PNG files go (see :func:`write_figures`).
    extraction : Extraction
        What :func:`~extractors.extract.extract` returned.

    Returns
    -------
    files : list of Path
        The six files written.

    Examples
    --------
    >>> import tempfile
    >>> from extractors.extract import extract
    >>> from extractors.pointcloud import PointCloud
    >>> rng = np.random.default_rng(0)
    >>> ex = extract(PointCloud(np.c_[rng.uniform(0, 10, (2000, 2)), rng.normal(0, 0.005, 2000)]))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     files = write_extraction_figures(Path(tmp) / "figures", ex)
    ...     len(files), all(f.read_bytes()[:4] == b"\\x89PNG" for f in files)
    (6, True)
    """
    from dataclasses import replace

    from ..area import classify_area

    params = extraction.params.area
    other = replace(params, grid="2d" if params.grid == "3d" else "3d", major_fraction=None)
    alt = classify_area(extraction.xyz, extraction.normals, other, curvature=extraction.prep.curvature,
                        planarity=extraction.prep.planarity).codes
    c2, c3 = (alt, extraction.area.codes) if params.grid == "3d" else (extraction.area.codes, alt)
    return write_figures(directory, extraction, c2, c3)
