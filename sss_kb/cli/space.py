"""`sss space`: what is around a robot, or a box, at a point: the space cells and objects it touches, their
status and RCC8 relations, and the nearest dangerous and attention-needed cells."""

from __future__ import annotations

import json

from .common import open_kb
from .plan import numbers


def cmd_space(args) -> int:
    from ..objects import space_around
    from ..results import shorten_iri, table

    with open_kb(args, ontology=False) as kb:
        found = space_around(kb, at=args.at, size=args.size, robot=args.robot)
    if args.json:
        print(json.dumps(found, indent=1))
        return 0
    robot = found.get("robot")
    if robot:
        where = f"from {shorten_iri(robot['pose_from'])}" if robot["pose_from"] else "given"
        print(f"{shorten_iri(robot['robot'])}: {' x '.join(f'{v:g}' for v in robot['size'])} m at "
              f"{', '.join(f'{v:.2f}' for v in robot['at'])} ({where})")
    x, y, z = found["point"]
    print(f"at {x:.2f}, {y:.2f}, {z:.2f}: " + (", ".join(f"{c['status']} ({shorten_iri(c['cell'])})"
                                                       for c in found["cells"]) or "no space cell"))
    for status, near in found["nearest"].items():
        label = status.replace("_", " ")
        print(f"nearest {label} cell: " + (f"{shorten_iri(near['cell'])}, {near['distance_m']:.2f} m" if near
                                            else "none"))
    if found.get("relations") is not None:
        statuses = {c["cell"]: c["status"] for c in found["cells"]}
        rows = [[r["relation"], shorten_iri(r["object"]), statuses.get(r["object"], "")] for r in found["relations"]]
        print(table(["relation", "to", "status"], rows) if rows else "the box touches nothing")
    return 0


def register(sub) -> None:
    p = sub.add_parser("space", help="the space around a robot or a box at a point: the cells and objects it "
                       "touches with their status and RCC8 relations, and the nearest dangerous and "
                       "attention-needed cells")
    p.add_argument("--at", type=numbers(3, "--at"), metavar="X,Y,Z",
                   help="where the box stands, site metres (default: where the robot's latest scan put it)")
    p.add_argument("--size", type=numbers(3, "--size"), metavar="L,W,H", help="the box's length, width and "
                   "height, m (over the robot's)")
    p.add_argument("--robot", metavar="IRI", help="a robot of the knowledge base: its footprint and sss:robotHeight")
    p.add_argument("--json", action="store_true", help="print the answer as GET /space gives it")
    p.set_defaults(func=cmd_space)
