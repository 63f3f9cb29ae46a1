"""A building collapsing into a rubble heap, in a real physics engine (pybullet's Bullet).

The hypothesis "building B collapses into a heap H metres high" becomes rigid blocks of rubble: they
fill six tenths of the slots of a loose grid over B's footprint up to H (each block turned at random
by up to half a radian), and fall under gravity onto the ground at B's base, with the site's other
buildings as fixed boxes they pile against. Bullet runs at 120 Hz until the blocks are at rest (the
95th percentile of their speeds under 0.1 m/s) or ``max_seconds`` of simulated time have passed.
Rubble keeps high friction and damping, so that it slumps and spreads rather than rolls away. What
comes out is each block's axis-aligned box, the heap the later steps try paths against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REST_SPEED = 0.1   # m/s: the 95th percentile of the blocks' speeds under this is at rest
HZ = 120


@dataclass
class Debris:
    """The settled heap.

    Attributes
    ----------
    bbox_min, bbox_max : (n, 3) float arrays
        Each block's axis-aligned box, site metres.
    ground_z : float
        The ground the heap lies on.
    seconds : float
        Simulated time until rest (or the limit).
    at_rest : bool
        Whether the blocks came to rest within the limit.
    params : dict
        The parameters it ran with.
    """

    bbox_min: np.ndarray
    bbox_max: np.ndarray
    ground_z: float
    seconds: float
    at_rest: bool
    params: dict

    @property
    def height_m(self) -> float:
        """The heap's top above the ground."""
        return float(self.bbox_max[:, 2].max() - self.ground_z) if len(self.bbox_max) else 0.0

    def extent(self) -> tuple[list[float], list[float]]:
        """The box around the whole heap."""
        return self.bbox_min.min(axis=0).tolist(), self.bbox_max.max(axis=0).tolist()


def collapse(bbox_min, bbox_max, *, heap_height: float = 5.0, block: float = 1.5, obstacles=(),
             seed: int = 0, max_seconds: float = 8.0, max_blocks: int = 400) -> Debris:
    """Let a building's box fall into a rubble heap and return where its blocks come to rest.

    Parameters
    ----------
    bbox_min, bbox_max : (3,) floats
        The building's box; the heap lies on the ground at its ``bbox_min[2]``.
    heap_height : float, optional
        Height (m) of the loose heap the blocks start as, over the footprint.
    block : float, optional
        Edge of a rubble block, m (grown when the heap would need more than ``max_blocks``).
    obstacles : sequence of ((3,), (3,)) boxes, optional
        Other buildings, fixed: the rubble piles against them.
    seed : int, optional
        Seed of the blocks' places and turns.
    max_seconds : float, optional
        Simulated time after which the heap is taken as it is.
    max_blocks : int, optional
        Most blocks simulated.

    Returns
    -------
    Debris

    Examples
    --------
    >>> heap = collapse([0, 0, 0], [10, 8, 12], heap_height=4, block=2.0)
    >>> 2 < heap.height_m < 6, len(heap.bbox_min) > 10
    (True, True)
    """
    pybullet = _pybullet()
    lo, hi = np.asarray(bbox_min, dtype=float), np.asarray(bbox_max, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,) or not (np.isfinite(lo).all() and np.isfinite(hi).all()) \
            or not (hi[:2] > lo[:2]).all():
        raise ValueError(f"a building to collapse needs a box with a footprint, got {lo.tolist()} to {hi.tolist()}")
    if not heap_height > 0:
        raise ValueError(f"a heap's height must be positive, got {heap_height}")
    area = float(np.prod(hi[:2] - lo[:2]))
    block = max(float(block), (0.6 * area * heap_height / max_blocks) ** (1 / 3))
    rng = np.random.default_rng(seed)
    gap = 1.1 * block
    axes = [np.arange(lo[d] + block / 2, hi[d] - block / 2 + 1e-9, gap) if hi[d] - lo[d] >= block
            else np.array([(lo[d] + hi[d]) / 2]) for d in range(2)]
    axes.append(np.arange(lo[2] + block / 2 + 0.05, lo[2] + heap_height, gap))
    if not len(axes[2]):
        axes[2] = np.array([lo[2] + block / 2 + 0.05])
    slots = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    chosen = slots[np.sort(rng.choice(len(slots), max(1, int(round(0.6 * len(slots)))), replace=False))]

    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(fixedTimeStep=1.0 / HZ, numSolverIterations=10, physicsClientId=client)
        plane = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=client)
        ground = pybullet.createMultiBody(0, plane, basePosition=[0, 0, lo[2]], physicsClientId=client)
        pybullet.changeDynamics(ground, -1, lateralFriction=0.9, physicsClientId=client)
        for o_lo, o_hi in obstacles:
            o_lo, o_hi = np.asarray(o_lo, float), np.asarray(o_hi, float)
            shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=((o_hi - o_lo) / 2).tolist(),
                                                  physicsClientId=client)
            pybullet.createMultiBody(0, shape, basePosition=((o_hi + o_lo) / 2).tolist(), physicsClientId=client)
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[block / 2] * 3, physicsClientId=client)
        bodies = []
        for xyz in chosen:
            turn = pybullet.getQuaternionFromEuler(rng.uniform(-0.5, 0.5, 3).tolist())
            body = pybullet.createMultiBody(2000.0 * block ** 3, shape, basePosition=xyz.tolist(),
                                            baseOrientation=turn, physicsClientId=client)
            pybullet.changeDynamics(body, -1, lateralFriction=0.9, rollingFriction=0.05, spinningFriction=0.05,
                                    linearDamping=0.3, angularDamping=0.6, physicsClientId=client)
            bodies.append(body)
        steps, at_rest = int(max_seconds * HZ), False
        for k in range(1, steps + 1):
            pybullet.stepSimulation(physicsClientId=client)
            if k % (HZ // 4) == 0:
                speeds = [np.linalg.norm(pybullet.getBaseVelocity(b, physicsClientId=client)[0]) for b in bodies]
                if np.percentile(speeds, 95) < REST_SPEED:
                    at_rest = True
                    break
        boxes = np.array([np.r_[pybullet.getAABB(b, physicsClientId=client)] .ravel() for b in bodies])
    finally:
        pybullet.disconnect(physicsClientId=client)
    return Debris(bbox_min=boxes[:, :3], bbox_max=boxes[:, 3:], ground_z=float(lo[2]), seconds=k / HZ,
                  at_rest=at_rest, params={"heap_height_m": heap_height, "block_m": round(block, 3), "seed": seed,
                                           "max_seconds": max_seconds, "engine": f"pybullet {_version()}"})


def _pybullet():
    """pybullet, imported with its C library's banner on standard error silenced."""
    import os
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


def _version() -> str:
    from importlib.metadata import version

    return version("pybullet")


__all__ = ["Debris", "collapse"]
