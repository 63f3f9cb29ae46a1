"""`sss ingest`: a scan (a point cloud, or a semantic model from `sss extract`) into the knowledge base."""

from __future__ import annotations

import json
from pathlib import Path

from .common import open_kb
from .extract import pipeline_options, pipeline_setup, progress_bar


def cmd_ingest(args) -> int:
    from ..ingest import ingest_file

    params = None
    bar = progress = None
    if Path(args.input).suffix.lower() != ".json":
        setup = pipeline_setup(args)

        def params(cloud):
            chosen = setup(cloud)
            print("parameters: " + json.dumps(chosen[0].to_dict()))
            return chosen

        bar, progress = progress_bar(args.quiet)
    try:
        with open_kb(args) as kb:
            report = ingest_file(kb, args.input, params=params, units=args.units, progress=progress, time=args.time,
                                 robot=args.robot, scanner=args.scanner, graph=args.graph)
    finally:
        if bar is not None:
            bar.close()
    print(report.text())
    return 0


def register(sub) -> None:
    ig = sub.add_parser("ingest", help="a point cloud or a semantic model into the knowledge base, one graph per "
                        "scan (all or nothing)", description="Extract a point cloud (or read a model.json from "
                        "`sss extract --out`) and store its scan, objects, space cells and RCC8 relations as OWL "
                        "individuals in one named graph, all or nothing. The same scan again replaces its graph.")
    ig.add_argument("input", metavar="INPUT", help="LAS/LAZ, PLY, PCD, XYZ/PTS or E57, or a semantic model (.json)")
    ig.add_argument("--robot", metavar="IRI", help="the robot that carried the scanner")
    ig.add_argument("--scanner", metavar="IRI", help="the laser scanner that made the scan")
    ig.add_argument("--time", metavar="ISO", help="when the scan was made, ISO 8601 with a time zone "
                    "(default: now)")
    ig.add_argument("--graph", metavar="IRI", help="named graph to write (default: the scan's own, from what was "
                    "extracted)")
    pipeline_options(ig)   # for a cloud: the extraction's parameters
    ig.set_defaults(func=cmd_ingest)
