"""`sss gis load|export`: OpenStreetMap buildings and roads in as HDM individuals, and out again with what
the knowledge base learnt of them."""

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


def cmd_export(args) -> int:
    import sys

    from ..gis.export import osm_change, osm_geojson

    with open_kb(args, ontology=False) as kb:
        if args.format == "geojson":
            data, what = json.dumps(osm_geojson(kb)).encode(), "features"
            count = data.count(b'"type": "Feature"')
        else:
            data, count = osm_change(kb)
            what = "modified buildings, for review in JOSM (SSS uploads nothing)"
    if args.out:
        with open(args.out, "wb") as f:
            f.write(data)
        print(f"wrote {count} {what} to {args.out}")
    else:
        sys.stdout.write(data.decode("utf-8"))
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
    ex = gsub.add_parser("export", help="the map's features as the knowledge base knows them now: GeoJSON with "
                         "their OSM tags, or an OSM change file (.osc) of the buildings whose damage or status "
                         "changed")
    ex.add_argument("--format", choices=("osm", "geojson"), default="osm",
                    help="osm: an osmChange document (.osc); geojson: every feature with its tags (default osm)")
    ex.add_argument("--out", metavar="FILE", help="write it here (default: standard output)")
    ex.set_defaults(func=cmd_export)
