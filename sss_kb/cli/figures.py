"""`sss figures`: the paper's figures 6 to 8 for the site in the knowledge base."""

from __future__ import annotations

from .common import open_kb
from .plan import numbers


def cmd_figures(args) -> int:
    from ..planning.figures import mission_figures

    with open_kb(args, ontology=False) as kb:
        files = mission_figures(args.out, kb, start=args.start, goal=args.goal, uav=args.uav)
    for f in files:
        print(f"wrote {f}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("figures", help="the paper's figures 6 to 8 for the site in the knowledge base: "
                       "traversability by label and a path, traversability at 12, 18 and 45 degrees, the space "
                       "around a UAV")
    p.add_argument("out", metavar="DIR", help="where traversability.png, slopes.png and space_uav.png go")
    p.add_argument("--from", dest="start", type=numbers(2, "--from"), metavar="X,Y",
                   help="the path's start (default: two far-apart cells an 18 degree robot can reach)")
    p.add_argument("--to", dest="goal", type=numbers(2, "--to"), metavar="X,Y", help="the path's goal")
    p.add_argument("--uav", type=numbers(3, "--uav"), metavar="X,Y,Z", help="where the UAV's 1 m box stands "
                   "(default: on an edge between free, attention-needed and dangerous cells)")
    p.set_defaults(func=cmd_figures)
