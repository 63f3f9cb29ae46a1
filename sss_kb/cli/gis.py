"""`sss gis load`: OpenStreetMap buildings and roads into the knowledge base as HDM individuals."""

from __future__ import annotations

import json

from .common import open_kb
from .plan import numbers


def cmd_load(args) -> int:
    from ..gis import load_osm

    with open_kb(args) as kb:
        report = load_osm(kb, args.file, bbox=args.bbox, graph=args.graph, replace=args.replace)
    if args.json:
        print(json.dumps(report.to_dict(), indent=1))
        return 0
    print(f"{report.buildings} buildings and {report.roads} roads from {args.file}: {report.triples} triples in "
          f"<{report.graph}>")
    print("classes: " + ", ".join(f"{k} {v}" for k, v in report.classes.items()))
    if report.cut_off:
        print(f"left out, cut off by the extract's edge: {len(report.cut_off)} ({', '.join(report.cut_off[:5])}"
              f"{', ...' if len(report.cut_off) > 5 else ''})")
    if report.ignored:
        print(f"values the ontology has no place for: {len(report.ignored)} ({'; '.join(report.ignored[:3])}"
              f"{'; ...' if len(report.ignored) > 3 else ''})")
    return 0


def register(sub) -> None:
    g = sub.add_parser("gis", help="GIS in: OpenStreetMap buildings and roads as HDM individuals")
    gsub = g.add_subparsers(dest="gis_command", required=True, metavar="ACTION")
    ld = gsub.add_parser("load", help="read an .osm.pbf, .osm or OSM GeoJSON file and store its buildings (use, "
                         "levels, material, name, address) and roads in one graph, in one transaction")
    ld.add_argument("file", metavar="FILE", help=".osm.pbf, .osm (.bz2, .gz) or .geojson")
    ld.add_argument("--bbox", type=numbers(4, "--bbox"), metavar="MINLON,MINLAT,MAXLON,MAXLAT",
                    help="only the features that meet this box")
    ld.add_argument("--graph", metavar="IRI", help="the graph (default: …/graph/ingest/osm-HASH of the file)")
    ld.add_argument("--replace", action="store_true", help="replace the graph when it holds data already")
    ld.add_argument("--json", action="store_true", help="print the report as JSON")
    ld.set_defaults(func=cmd_load)
