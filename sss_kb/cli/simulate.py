"""`sss simulate`: a robot or a virtual box moved through the site, its RCC8 contact events stored in their
own graph; or, with `--collapse`, a hypothesis tried on a copy of the site."""

from __future__ import annotations

import json
from collections import Counter

from .common import open_kb
from .plan import numbers


def cmd_simulate(args) -> int:
    from ..results import shorten_iri, table
    from ..simulation.run import collapse_hypothesis, simulate_on_site

    if args.collapse:
        if args.waypoint or not (args.start and args.goal):
            raise ValueError("a collapse hypothesis needs --from and --to: the path it asks about")
        with open_kb(args, ontology=False) as kb:
            answer = collapse_hypothesis(kb, args.collapse, start=args.start, goal=args.goal, robot=args.robot,
                                         max_slope_deg=args.max_slope, heap_height=args.heap_height,
                                         block=args.block, method=args.method, step=args.step, seed=args.seed)
        if args.json:
            print(json.dumps(answer, indent=1))
            return 0
        building = shorten_iri(args.collapse)
        if answer["open"] is None:
            print(f"if {building} collapses: {answer['reason']}")
            return 1
        d = answer["debris"]
        print(f"if {building} collapses into a heap of {args.heap_height:g} m: {d['blocks']} blocks settle "
              f"{d['height_m']:.1f} m high in {d['seconds']:.1f} s ({'at rest' if d['at_rest'] else 'still moving'})")
        length = answer["path"]["properties"]["length_m"]
        if answer["open"]:
            print(f"the path ({length:.1f} m) stays open")
        else:
            x, y, _ = answer["blocked_at"]
            print(f"the path ({length:.1f} m) is blocked by the debris of {building} at {x:.2f}, {y:.2f}, "
                  f"{answer['time_s']:.1f} s along it")
        around = answer["alternative"]["properties"]
        print(f"a way around the debris: {around['length_m']:.1f} m" if around["found"]
              else f"no way around the debris: {around['reason']}")
        return 0
    waypoints = [list(w) for w in args.waypoint] if args.waypoint else None
    with open_kb(args, ontology=False) as kb:
        run = simulate_on_site(kb, robot=args.robot, start=args.start, goal=args.goal, waypoints=waypoints,
                               size=args.size, speed=args.speed, step=args.step, method=args.method,
                               max_slope_deg=args.max_slope, virtual=args.virtual, store=not args.no_store,
                               start_time=args.time)
    if args.json:
        print(json.dumps(run, indent=1))
        return 0
    phases = Counter(e["phase"] for e in run["events"])
    print(f"{shorten_iri(run['actor'])} ({' x '.join(f'{v:g}' for v in run['size'])} m): {len(run['events'])} "
          f"events (begin {phases['begin']}, persist {phases['persist']}, end {phases['end']}) over "
          f"{run['duration_s']:.1f} s in {run['steps']} steps of {run['params']['step_m']:g} m; "
          f"{len(run['jumps'])} jumps past a conceptual neighbour")
    rows = [[f"{e['time_s']:.2f}", e["phase"], f"{e['before']} -> {e['after']}", shorten_iri(e["region"])]
            for e in run["events"]]
    if rows:
        print(table(["s", "phase", "RCC8", "region"], rows))
    print(f"stored in {run['graph']}" if run["graph"] else "not stored (--no-store)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("simulate", help="move a robot (or a virtual box) along a planned path or waypoints and "
                       "store its RCC8 contact events (begin, persist, end) in their own graph; with --collapse, "
                       "ask whether a path stays open if a building collapses (writes nothing)")
    p.add_argument("--robot", metavar="IRI", help="a robot of the knowledge base: its box and its limits")
    p.add_argument("--from", dest="start", type=numbers(2, "--from"), metavar="X,Y",
                   help="plan the path from here (site metres)")
    p.add_argument("--to", dest="goal", type=numbers(2, "--to"), metavar="X,Y", help="... to here")
    p.add_argument("--waypoint", type=numbers(3, "--waypoint"), action="append", metavar="X,Y,Z",
                   help="the path itself instead: the box's bottom centre, in order (repeat it; a UAV's flight)")
    p.add_argument("--size", type=numbers(3, "--size"), metavar="L,W,H", help="the box, m (over the robot's)")
    p.add_argument("--speed", type=float, default=1.0, metavar="M/S", help="along the path (default 1)")
    p.add_argument("--step", type=float, default=0.25, metavar="M",
                   help="how far the box moves in one time step (default 0.25); steps that skip an RCC8 "
                        "neighbour are bisected")
    p.add_argument("--method", choices=("diffusion", "shortest"), default="diffusion", help="the planner")
    p.add_argument("--max-slope", type=float, metavar="DEG", help="the robot's maximum slope, for the planner")
    p.add_argument("--virtual", action="store_true", help="the box is a virtual shape, not the robot")
    p.add_argument("--no-store", action="store_true", help="print the events without storing them")
    p.add_argument("--time", metavar="ISO", help="the run's start time (default now)")
    p.add_argument("--collapse", metavar="BUILDING", help="the hypothesis: this building (IRI) collapses; is the "
                   "path from --from to --to still open?")
    p.add_argument("--heap-height", type=float, default=5.0, metavar="M", help="the rubble heap's height "
                   "(default 5)")
    p.add_argument("--block", type=float, default=1.5, metavar="M", help="edge of a rubble block (default 1.5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the rubble's fall (default 0)")
    p.add_argument("--json", action="store_true", help="print the answer as JSON, as POST /simulate gives it")
    p.set_defaults(func=cmd_simulate)
