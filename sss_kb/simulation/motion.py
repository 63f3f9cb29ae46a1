"""Actors moving through the site, and the RCC8 transitions their boxes go through: the simulator's shape
events.

The paper's simulator runs on PhysX, whose shapes report when a contact begins, persists and ends. Here
an actor is an axis-aligned box (a robot's, or a purely virtual shape) that moves along a polyline at a
speed, and the regions are the site's boxes (objects, space cells). At each time step the actor's RCC8
relation to every region near its path is computed from the boxes; a change of relation is an event:

- **begin** when the relation leaves DC (DC -> EC, the first touch);
- **persist** when it changes while in contact (EC -> PO -> TPP -> NTPP, ...);
- **end** when it returns to DC.

A contact the actor is already in at time 0 begins then.

A box moving continuously passes only between neighbours of RCC8's conceptual neighbourhood graph
(:data:`NEIGHBOURS`: DC-EC, EC-PO, PO-TPP, PO-TPPi, PO-EQ, TPP-NTPP, TPP-EQ, TPPi-NTPPi, TPPi-EQ). A
time step longer than the bands in which a relation holds (EC and TPP hold within ``eps`` of a face,
2 ``eps`` wide) can jump over one: DC straight to PO, or PO to NTPP. With ``refine`` (the default) the
simulator then bisects that step for that region until every transition is between neighbours; without
it, or when the bisection reaches ``min_step`` first, the jump is reported in
:attr:`SimulationResult.jumps` rather than hidden.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..qstrr.geometry import box_pair_relations
from ..qstrr.relations import DC, EC, EQ, NAMES, NTPP, NTPPI, PO, TPP, TPPI
from ..spatial_relations import EPS, Region

MAX_STEPS = 200_000          # a run longer than this is refused: a larger step, or a shorter path
MAX_PAIR_STEPS = 100_000_000  # steps times regions within reach, each a relation held in memory
NEIGHBOURS = frozenset(frozenset(p) for p in ((DC, EC), (EC, PO), (PO, TPP), (PO, TPPI), (PO, EQ), (TPP, NTPP),
                                              (TPP, EQ), (TPPI, NTPPI), (TPPI, EQ)))


def neighbours(a: int, b: int) -> bool:
    """Whether RCC8 base relations ``a`` and ``b`` (numbers) are the same or conceptual neighbours.

    Parameters
    ----------
    a, b : int
        Base relations, numbered as :data:`~sss_kb.qstrr.relations.NAMES`.

    Returns
    -------
    bool

    Examples
    --------
    >>> neighbours(DC, EC), neighbours(DC, NTPP), neighbours(TPP, TPP)
    (True, False, True)
    """
    return a == b or frozenset((a, b)) in NEIGHBOURS


@dataclass(frozen=True)
class Actor:
    """A box that moves: a robot's (``virtual`` False) or a shape that stands for nothing solid.

    Attributes
    ----------
    iri : str
    size : (3,) floats
        Length (x), width (y) and height of the box, m.
    path : (k, 3) float array
        The bottom centre of the box at each waypoint, site metres.
    speed : float
        Along the path, m/s.
    virtual : bool
        A purely virtual shape (a planned volume, a safety zone), not a robot.
    """

    iri: str
    size: tuple[float, float, float]
    path: np.ndarray
    speed: float = 1.0
    virtual: bool = False

    def __post_init__(self):
        path = np.asarray(self.path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1 or not np.isfinite(path).all():
            raise ValueError(f"an actor's path is one or more finite x, y, z points, got shape {path.shape}")
        if len(self.size) != 3 or not all(np.isfinite(v) and v > 0 for v in self.size):
            raise ValueError(f"an actor's size is three positive lengths, got {self.size}")
        if not (np.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"an actor's speed must be positive, got {self.speed}")
        object.__setattr__(self, "path", path)

    @property
    def length_m(self) -> float:
        return float(np.hypot.reduce(np.diff(self.path, axis=0), axis=1).sum()) if len(self.path) > 1 else 0.0

    @property
    def duration_s(self) -> float:
        return self.length_m / self.speed

    def waypoint_times(self) -> np.ndarray:
        """When the actor passes each waypoint, s."""
        if len(self.path) == 1:
            return np.array([0.0])
        return np.r_[0.0, np.cumsum(np.hypot.reduce(np.diff(self.path, axis=0), axis=1))] / self.speed

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """The bottom centre at time ``t`` (s; clamped to the path's ends)."""
        if len(self.path) == 1:
            return np.broadcast_to(self.path[0], np.shape(t) + (3,)).copy()
        run = np.r_[0.0, np.cumsum(np.hypot.reduce(np.diff(self.path, axis=0), axis=1))]
        s = np.clip(np.asarray(t, dtype=float) * self.speed, 0.0, run[-1])
        return np.stack([np.interp(s, run, self.path[:, d]) for d in range(3)], axis=-1)

    def box(self, t) -> tuple[np.ndarray, np.ndarray]:
        """The box's minimum and maximum corners at time ``t``."""
        p = self.position(t)
        half = np.array([self.size[0] / 2, self.size[1] / 2, 0.0])
        return p - half, p + half + np.array([0.0, 0.0, self.size[2]])


@dataclass(frozen=True)
class ContactEvent:
    """One change of an actor's RCC8 relation to a region."""

    time_s: float
    actor: str
    region: str
    region_kind: str
    before: str
    after: str
    phase: str                       # begin, persist or end
    position: tuple[float, float, float]


@dataclass
class SimulationResult:
    """What happened: the events in time order, the jumps the steps could not resolve, the parameters."""

    events: list[ContactEvent] = field(default_factory=list)
    jumps: list[ContactEvent] = field(default_factory=list)
    steps: int = 0
    step_m: float = 0.0
    duration_s: float = 0.0
    params: dict = field(default_factory=dict)

    def final_relations(self) -> dict[tuple[str, str], str]:
        """Each (actor, region) pair's relation at the end, leaving out the pairs that end DC."""
        last: dict[tuple[str, str], str] = {}
        for e in self.events:
            last[(e.actor, e.region)] = e.after
        return {k: v for k, v in last.items() if v != "DC"}


def _phase(before: int, after: int) -> str:
    return "begin" if before == DC else "end" if after == DC else "persist"


def simulate(actors: list[Actor], regions: list[Region], *, step: float = 0.25, eps: float = EPS,
             refine: bool = True, min_step: float | None = None) -> SimulationResult:
    """Move the actors along their paths together and record every RCC8 transition against the regions.

    Parameters
    ----------
    actors : list of Actor
    regions : list of Region
        The site's boxes (objects and space cells).
    step : float, optional
        How far (m) the fastest actor moves in one time step.
    eps : float, optional
        Bounds this close are equal (the width of the EC and TPP bands), m.
    refine : bool, optional
        Bisect a step whose transition skips a conceptual neighbour, for that region.
    min_step : float, optional
        The shortest bisected step, m (default ``eps / 4``); a jump still there is reported.

    Returns
    -------
    SimulationResult

    Examples
    --------
    A virtual 1 m box flown through a cell 10 m high at mid height:

    >>> cell = Region("urn:x:cell", "cell", (5.0, -5.0, 0.0), (15.0, 5.0, 10.0))
    >>> probe = Actor("urn:x:probe", (1.0, 1.0, 1.0), np.array([[0.0, 0, 4], [20.0, 0, 4]]), virtual=True)
    >>> print(" ".join(f"{e.after}({e.phase})" for e in simulate([probe], [cell], step=0.25).events))
    EC(begin) PO(persist) TPP(persist) NTPP(persist) TPP(persist) PO(persist) EC(persist) DC(end)
    >>> [(e.before, e.after) for e in simulate([probe], [cell], step=2.0, refine=False).jumps]
    [('DC', 'NTPP'), ('NTPP', 'DC')]
    """
    if not actors:
        raise ValueError("a simulation needs at least one actor")
    if not step > 0:
        raise ValueError(f"the time step's length must be positive, got {step} m")
    min_step = eps / 4 if min_step is None else min_step
    speed = max(a.speed for a in actors)
    dt = step / speed
    duration = max(a.duration_s for a in actors)
    times = np.r_[np.arange(0.0, duration, dt), duration] if duration > 0 else np.array([0.0])
    corners = [a.waypoint_times() for a in actors]   # each step a straight move: the waypoints are steps' ends
    times = np.unique(np.round(np.concatenate([times, *corners]), 9))
    if len(times) > MAX_STEPS:
        raise ValueError(f"a run of {duration * speed:.0f} m in steps of {step:g} m is {len(times):,} steps, more than "
                         f"{MAX_STEPS:,}: give a larger step")
    lo = np.array([r.bbox_min for r in regions], dtype=float).reshape(-1, 3)
    hi = np.array([r.bbox_max for r in regions], dtype=float).reshape(-1, 3)
    result = SimulationResult(steps=len(times) - 1, step_m=step, duration_s=duration,
                              params={"step_m": step, "eps_m": eps, "refine": refine, "min_step_m": min_step})
    found: list[ContactEvent] = []
    for actor in actors:
        # only regions within reach of the actor's swept box can ever touch it
        a_lo, a_hi = actor.box(times)
        reach = ((lo <= a_hi.max(axis=0) + 2 * eps) & (hi >= a_lo.min(axis=0) - 2 * eps)).all(axis=1)
        near = np.flatnonzero(reach)
        if not len(near):
            continue
        if len(times) * len(near) > MAX_PAIR_STEPS:
            raise ValueError(f"{len(near):,} regions within reach over {len(times):,} steps is too large a run: "
                             f"give a larger step or a shorter path")
        b_lo, b_hi = lo[near], hi[near]
        rel = np.empty((len(times), len(near)), dtype=np.uint8)
        for k in range(len(times)):
            rel[k] = box_pair_relations(np.broadcast_to(a_lo[k], b_lo.shape), np.broadcast_to(a_hi[k], b_hi.shape),
                                        b_lo, b_hi, eps=eps)
        # a contact already there at time 0 begins then, as a physics engine reports it on its first step
        for r in np.flatnonzero(rel[0] != DC).tolist():
            region = regions[near[r]]
            found.append(ContactEvent(0.0, actor.iri, region.iri, region.kind, "DC", NAMES[rel[0, r]], "begin",
                                      tuple(round(float(v), 4) for v in actor.position(0.0))))
        changed = rel[1:] != rel[:-1]
        if refine:
            # a region thinner than a step can be passed through between two DC steps: the swept box finds it
            s_lo, s_hi = np.minimum(a_lo[:-1], a_lo[1:]), np.maximum(a_hi[:-1], a_hi[1:])
            for r in range(len(near)):
                hidden = (rel[:-1, r] == DC) & (rel[1:, r] == DC) & ((s_lo <= b_hi[r] + eps)
                                                                     & (s_hi >= b_lo[r] - eps)).all(axis=1)
                changed[:, r] |= hidden
        changed_k, changed_r = np.nonzero(changed)
        for k, r in zip(changed_k.tolist(), changed_r.tolist(), strict=True):
            region = regions[near[r]]
            r_lo, r_hi = np.array([region.bbox_min], float), np.array([region.bbox_max], float)

            def relation(t, r_lo=r_lo, r_hi=r_hi, actor=actor):
                box_lo, box_hi = actor.box(t)
                return int(box_pair_relations(box_lo[None], box_hi[None], r_lo, r_hi, eps=eps)[0])

            def swept_touches(t0, t1, r_lo=r_lo, r_hi=r_hi, actor=actor):
                lo0, hi0 = actor.box(t0)
                lo1, hi1 = actor.box(t1)
                return bool(((np.minimum(lo0, lo1) <= r_hi[0] + eps) & (np.maximum(hi0, hi1) >= r_lo[0] - eps)).all())

            chain = [(times[k], int(rel[k, r])), (times[k + 1], int(rel[k + 1, r]))]
            if refine:
                chain = _refine(chain[0], chain[1], relation, swept_touches, min_step / actor.speed)
            for (_, r0), (t1, r1) in zip(chain[:-1], chain[1:], strict=True):
                if r0 == r1:
                    continue
                event = ContactEvent(round(float(t1), 6), actor.iri, region.iri, region.kind, NAMES[r0], NAMES[r1],
                                     _phase(r0, r1), tuple(round(float(v), 4) for v in actor.position(t1)))
                found.append(event)
                if not neighbours(r0, r1):
                    result.jumps.append(event)
    found.sort(key=lambda e: (e.time_s, e.actor, e.region))
    result.events = found
    return result


def _refine(a, b, relation, swept_touches, min_dt):
    """The relations between times a and b, bisected until each change is located within ``min_dt``: a
    change between non-neighbours finds the relations it skipped, and a step that starts and ends DC but
    whose swept box touches the region finds the contact it passed through."""
    (t0, r0), (t1, r1) = a, b
    if t1 - t0 <= min_dt or (r0 == r1 and (r0 != DC or not swept_touches(t0, t1))):
        return [a, b]
    tm = 0.5 * (t0 + t1)
    m = (tm, relation(tm))
    left = _refine(a, m, relation, swept_touches, min_dt)
    return left[:-1] + _refine(m, b, relation, swept_touches, min_dt)


__all__ = ["NEIGHBOURS", "Actor", "ContactEvent", "SimulationResult", "neighbours", "simulate"]
