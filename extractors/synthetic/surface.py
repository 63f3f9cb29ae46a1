"""Points drawn uniformly by area from the scene's surfaces: a cloud without occlusion or range fall-off."""

from __future__ import annotations

import numpy as np

from ..pointcloud import PointCloud
from .scene import WORLD_OFFSET, Scene


def surface_sample(scene: Scene, points: int, seed: int = 0) -> PointCloud:
    """``points`` points drawn uniformly by area from the scene's surfaces, with their labels.

    Unlike a scan there is no occlusion and no fall-off of density with range:
    every surface is sampled at the same density, the hardest case for a
    fixed-radius search.

    Parameters
    ----------
    scene : Scene
        The surfaces, with each triangle's class and instance.
    points : int
        Points to draw (at least 1).
    seed : int, optional
        Seed of the draw.

    Returns
    -------
    cloud : PointCloud
        At :data:`~extractors.synthetic.scene.WORLD_OFFSET`, with each point's
        ASPRS class and instance.

    Examples
    --------
    >>> from extractors.synthetic.scene import build_scene
    >>> cloud = surface_sample(build_scene(seed=0, size=60), 500, seed=1)
    >>> len(cloud), cloud.classification.dtype, cloud.source
    (500, dtype('uint8'), 'synthetic-surface:seed=0')
    """
    if points < 1:
        raise ValueError(f"ask for at least 1 point, got {points}")
    v = scene.vertices[scene.triangles]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    tri = rng.choice(len(area), points, p=area / area.sum())
    u, w = rng.random((2, points))
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    t = v[tri]
    xyz = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + w[:, None] * (t[:, 2] - t[:, 0])
    return PointCloud(xyz, offset=np.array(WORLD_OFFSET), classification=scene.tri_class[tri],
                      instance=scene.tri_instance[tri], source=f"synthetic-surface:seed={scene.seed}")
