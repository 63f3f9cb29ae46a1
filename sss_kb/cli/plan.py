"""`sss plan`: a path for a ground robot across the site's terrain, or the reason there is none."""

from __future__ import annotations

import argparse
import json
import math
import sys

from .common import open_kb


def numbers(count: int, what: str):
    """An argparse type: ``count`` finite numbers separated by commas."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{what} must be {count} numbers separated by commas, not {text!r}")
        return values
    return parse


def cmd_plan(args) -> int:
    from ..planning import NoPath, no_path_feature, plan_on_site

    with open_kb(args, ontology=False) as kb:
        try:
            path = plan_on_site(kb, args.start, args.goal, robot=args.robot, max_slope_deg=args.max_slope,
                                footprint=args.footprint, max_step=args.max_step, max_roughness=args.max_roughness,
                                method=args.method, scan=args.scan, unknown_passable=args.unknown_passable)
        except NoPath as exc:
            if args.geojson:
                print(json.dumps(no_path_feature(str(exc), getattr(exc, "robot", None))))
            print(f"sss: no path: {exc}", file=sys.stderr)
            return 1
    if args.geojson:
        print(json.dumps(path.geojson()))
    else:
        robot = path.robot
        limits = "by label alone" if robot is None else (
            f"max slope {robot.max_slope_deg:g} degrees" + (f", footprint {robot.length:g} x {robot.width:g} m"
                                                            if robot.radius else ""))
        print(f"{path.method} path: {path.length_m:.1f} m (cost {path.cost_m:.1f} m, climb {path.climb_m:.1f} m), "
              f"{len(path.cells)} cells, {limits}")
        for x, y in path.xy:
            print(f"{x:.3f}\t{y:.3f}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("plan", help="a path for a ground robot between two points, on the terrain of the "
                       "ingested scans (latest on top), or the reason there is none; exits 1 without a path")
    p.add_argument("--from", dest="start", required=True, type=numbers(2, "--from"), metavar="X,Y",
                   help="start, site metres")
    p.add_argument("--to", dest="goal", required=True, type=numbers(2, "--to"), metavar="X,Y",
                   help="goal, site metres")
    p.add_argument("--robot", metavar="IRI", help="a robot in the knowledge base: its sss:maxSlope and footprint")
    p.add_argument("--max-slope", type=float, metavar="DEG", help="the robot's maximum slope, degrees (over the "
                   "robot's; without --robot or this, traversability is by label alone)")
    p.add_argument("--footprint", type=numbers(2, "--footprint"), metavar="L,W",
                   help="the robot's length and width, m (over the robot's): obstacles grow by half its diagonal")
    p.add_argument("--max-step", type=float, metavar="M", help="highest step between neighbouring cells, m")
    p.add_argument("--max-roughness", type=float, metavar="M", help="roughest ground (RMS from the plane), m")
    p.add_argument("--method", choices=("diffusion", "shortest"), default="diffusion",
                   help="the paper's harmonic potential field, or Dijkstra's shortest path (default diffusion)")
    p.add_argument("--scan", metavar="IRI", help="plan on this scan's terrain alone")
    p.add_argument("--unknown-passable", action="store_true", help="let the robot into cells no point fell in")
    p.add_argument("--geojson", action="store_true", help="print the path as a GeoJSON Feature (a LineString "
                   "with length_m, cost_m, climb_m; without a path, no geometry and the reason)")
    p.set_defaults(func=cmd_plan)
