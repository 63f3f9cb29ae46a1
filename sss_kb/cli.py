"""`sss`: the command line, a thin shell over the library functions."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import __version__


def _kb(args, *, ontology: bool = True):
    from .store import KnowledgeBase, data_dir_from_env

    kb = KnowledgeBase(data_dir_from_env(args.data))
    if ontology:
        kb.ensure_ontology()
    return kb


def cmd_ontology_build(args) -> int:
    from .ontology import build_release

    path = build_release(Path(args.out) if args.out else None)
    print(f"wrote {path}")
    return 0


def cmd_ontology_check(args) -> int:
    import rdflib

    from .ontology_check import check_ontology
    from .store import LoadError

    data = None
    if args.with_files or args.kb:
        data = rdflib.Graph()
        for f in args.with_files or []:
            try:
                data.parse(f, format=rdflib.util.guess_format(f) or "turtle")
            except FileNotFoundError:
                raise LoadError(f"{f}: no such file") from None
            except Exception as exc:
                raise LoadError(f"{f}: cannot parse: {exc}") from None
        if args.kb:
            with _kb(args) as kb:
                data += kb.data_graph()
    report = check_ontology(data, reasoner=not args.no_reasoner, profile=not args.no_profile)
    print(report.text())
    return 0 if report.ok else 1


def cmd_kb_load(args) -> int:
    with _kb(args) as kb:
        r = kb.load_file(args.file, graph=args.graph, fmt=args.format, robot=args.robot, scanner=args.scanner,
                         replace=args.replace)
    print(f"loaded {r.triples} triples from {r.source} into <{r.graph}>")
    return 0


def cmd_kb_graphs(args) -> int:
    from .results import table

    with _kb(args) as kb:
        rows = [[i["g"], i["source"], i["time"], i["robot"] or "", i["n"] or ""] for i in kb.ingests()]
        print(f"{len(kb)} quads; ontology <{kb.ontology_version()}>")
        print(table(["graph", "source", "time", "robot", "triples"], rows))
    return 0


def cmd_kb_validate(args) -> int:
    from .shapes import validate

    with _kb(args) as kb:
        violations = validate(kb.data_graph())
    for v in violations:
        print(v)
    print(f"SHACL: {len(violations)} violation(s)" if violations else "SHACL: the data conforms to rules/shapes.ttl")
    return 1 if violations else 0


def _read_sparql(args) -> str:
    if args.file:
        return Path(args.file).read_text(encoding="utf-8")
    if args.sparql == "-":
        return sys.stdin.read()
    if not args.sparql:
        raise SystemExit("sss: give a SPARQL string, '-' for standard input, or --file")
    return args.sparql


def cmd_query(args) -> int:
    from .results import serialize_result
    from .vocab import SPARQL_PREFIXES

    sparql = _read_sparql(args)
    if args.prefixes:
        sparql = SPARQL_PREFIXES + sparql
    with _kb(args) as kb:
        text = serialize_result(kb.query(sparql, union=not args.default_graph_only), args.format)
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


def cmd_update(args) -> int:
    from .vocab import SPARQL_PREFIXES

    sparql = _read_sparql(args)
    with _kb(args) as kb:
        before = len(kb)
        kb.update(SPARQL_PREFIXES + sparql if args.prefixes else sparql)
        print(f"update applied: {len(kb) - before:+d} quads")
    return 0


def cmd_export(args) -> int:
    with _kb(args) as kb:
        data = kb.export(args.format, graph=args.graph, include_ontology=not args.no_ontology)
    if args.out:
        Path(args.out).write_bytes(data)
        print(f"wrote {len(data)} bytes to {args.out}", file=sys.stderr)
    else:
        sys.stdout.buffer.write(data)
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    with _kb(args) as kb:
        answers = run_demo(kb, check=not args.no_check)
    return 0 if answers.get("consistent", True) else 1


def cmd_scene_synth(args) -> int:
    import time

    from extractors.io import write_cloud
    from extractors.synthetic import synthetic_scan, write_ground_truth

    t0 = time.perf_counter()
    scan = synthetic_scan(points=args.points, seed=args.seed, size=args.size, scanners=args.scanners,
                          model=None if args.step is None else _scanner_model(args.step))
    out = Path(args.out)
    write_cloud(scan.cloud, out, **({"processing": {"stage": "synthetic scan", "params": scan.params}}
                                    if out.suffix.lower() in (".las", ".laz") else {}))
    truth = out.with_suffix(".truth.json")
    write_ground_truth(scan, truth)
    counts = {int(k): int(v) for k, v in zip(*np.unique(scan.cloud.classification, return_counts=True))}
    print(f"wrote {len(scan.cloud)} points to {out} and ground truth to {truth} in {time.perf_counter() - t0:.1f} s")
    print(f"  scanners: {len(scan.cloud.scanner_origins)}, angular step {scan.model.angular_step_deg:.4f} deg, "
          f"classes (ASPRS code: points) {counts}")
    return 0


def _scanner_model(step):
    from extractors.synthetic import ScannerModel

    return ScannerModel(angular_step_deg=step)


def cmd_preprocess(args) -> int:
    import json

    from extractors.io import read_cloud, write_cloud
    from extractors.preprocess import PreprocessParams, preprocess

    params = PreprocessParams(filter_radius=args.radius, min_neighbours=args.min_neighbours,
                              normal_radius=args.normal_radius, normal_neighbours=args.normal_neighbours,
                              min_normal_neighbours=args.min_normal_neighbours)
    cloud = read_cloud(args.input, units=args.units)
    print(f"read {len(cloud)} points from {args.input}" + (f" (x{cloud.unit_factor} to metres)" if cloud.unit_factor != 1 else ""))
    print("parameters: " + json.dumps(params.to_dict()))
    result = preprocess(cloud.xyz, params, origins=cloud.scanner_origins, scanner_index=cloud.scanner_index)
    kept = cloud.subset(result.keep)
    kept.normals = result.normals
    kept.extra = {**kept.extra, "curvature": result.curvature, "planarity": result.planarity}
    out = Path(args.out)
    record = {"stage": "preprocess", "source": str(args.input), "params": params.to_dict(), "stats": result.stats}
    write_cloud(kept, out, **({"processing": record} if out.suffix.lower() in (".las", ".laz") else {}))
    st = result.stats
    print(f"radius filter kept {st['after_radius_filter']} of {st['input_points']} ({st['radius_filter_seconds']} s); "
          f"{st['without_normal']} without a normal dropped ({st['normals_seconds']} s)")
    print(f"wrote {st['kept_points']} points with normals to {out}")
    return 0


def _override_flags(parser, params) -> None:
    """One --GROUP-NAME option per pipeline parameter, typed by its default."""
    import dataclasses

    for group in dataclasses.fields(params):
        obj = getattr(params, group.name)
        g = parser.add_argument_group(f"{group.name} parameters")
        for f in dataclasses.fields(obj):
            flag = f"--{group.name}-{f.name.replace('_', '-')}"
            default = getattr(obj, f.name)
            dest = f"set__{group.name}__{f.name}"
            doc = f"(default {default})"
            if isinstance(default, bool):
                g.add_argument(flag, dest=dest, action=argparse.BooleanOptionalAction, default=None, help=doc)
            elif default is None or isinstance(default, float):
                g.add_argument(flag, dest=dest, type=_float_or_none, default=None, metavar="X", help=doc)
            else:
                g.add_argument(flag, dest=dest, type=type(default), default=None, metavar="V", help=doc)


def _float_or_none(text: str):
    return None if text.lower() == "none" else float(text)


def cmd_extract(args) -> int:
    import json

    from extractors.extract import STAGES, ExtractParams, extract
    from extractors.io import read_cloud, write_cloud

    overrides = {k[5:].replace("__", "."): v for k, v in vars(args).items() if k.startswith("set__") and v is not None}
    if args.grid:
        overrides["area.grid"] = args.grid
    params = ExtractParams.profile(args.profile).with_overrides(overrides)
    cloud = read_cloud(args.input, units=args.units)
    print(f"read {len(cloud)} points from {args.input}" + (f" (x{cloud.unit_factor} to metres)" if cloud.unit_factor != 1 else ""))
    print("parameters: " + json.dumps(params.to_dict()))
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(STAGES), desc="extract", unit="stage", file=sys.stderr, leave=False)

    def progress(stage):
        if bar is not None:
            bar.set_postfix_str(stage)
            if stage != STAGES[0]:
                bar.update(1)

    try:
        ex = extract(cloud, params, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    st = ex.model.stats
    print(f"kept {st['kept_points']} of {st['input_points']} points; classes "
          + ", ".join(f"{k} {v}" for k, v in st["points_per_class"].items()))
    print("objects: " + ", ".join(f"{k} {v}" for k, v in ex.model.counts()["objects"].items()))
    print(f"space cells ({params.space.cell:g} m): " + ", ".join(f"{k} {v}" for k, v in st["space"].items()))
    print("seconds: " + ", ".join(f"{k} {v}" for k, v in st["seconds"].items()))
    if args.out:
        ex.model.to_json(args.out)
        print(f"wrote the semantic model to {args.out}")
    if args.labels_out:
        kept = cloud.subset(ex.keep)
        kept.classification = ex.codes.astype(np.uint8)
        kept.instance = (ex.segment_ids + 1).astype(np.uint32)   # 0: in no object
        kept.normals = ex.normals
        record = {"stage": "extract", "source": str(args.input), "params": params.to_dict(), "stats": st}
        out = Path(args.labels_out)
        write_cloud(kept, out, **({"processing": record} if out.suffix.lower() in (".las", ".laz") else {}))
        print(f"wrote {len(kept)} labelled points to {out}")
    if args.figures:
        from dataclasses import replace

        from extractors.area import classify_area
        from extractors.figures import write_figures

        other = replace(params.area, grid="2d" if params.area.grid == "3d" else "3d", major_fraction=None)
        alt = classify_area(ex.xyz, ex.normals, other, curvature=ex.prep.curvature,
                            planarity=ex.prep.planarity).codes
        c2, c3 = (alt, ex.area.codes) if params.area.grid == "3d" else (ex.area.codes, alt)
        files = write_figures(args.figures, ex, c2, c3)
        print(f"wrote {len(files)} figures to {args.figures}")
    return 0


def cmd_rcc8_check(args) -> int:
    import time

    from .qstrr.network import read_csp

    networks = read_csp(args.file)
    for net in networks:
        t0 = time.perf_counter()
        if args.closure_only:
            ok, result = net.closure()
        else:
            ok, result = net.solve(scenario=args.scenario)
        took = time.perf_counter() - t0
        print(f"{net.name}: {int(ok)}")
        if args.stats:
            print(f"  {net.n} nodes, {len(net.constraints())} constraints, {took * 1e3:.2f} ms", file=sys.stderr)
        if ok and (args.scenario or args.print_closure) and result is not None:
            sys.stdout.write(result.to_csp())
    return 0


def cmd_rcc8_relate(args) -> int:
    from collections import Counter

    from extractors.model import SemanticModel

    from .qstrr.network import write_csp
    from .spatial_relations import (DEFAULT_PAIRS, Robot, model_regions, region_relations, relation_triples,
                                    relations_network)
    from .vocab import DATA

    model = SemanticModel.from_json(Path(args.model))
    robots = []
    for spec in args.robot or []:
        iri, *coords = spec
        try:
            box = [float(c) for c in coords]
        except ValueError:
            raise ValueError(f"--robot {iri}: the box must be six numbers, got {' '.join(coords)}") from None
        robots.append(Robot(iri, tuple(box[:3]), tuple(box[3:])))
    pairs = DEFAULT_PAIRS | ({("cell", "cell")} if args.cells else set())
    regions = model_regions(model, base=args.base or str(DATA), robots=robots)
    relations = region_relations(regions, eps=args.eps, pairs=pairs)
    from .vocab import RCC8_CONVERSE

    kinds = {r.iri: r.kind for r in regions}
    rank = {"robot": 0, "object": 1, "cell": 2}
    counts = Counter((kinds[s], r, kinds[o]) if rank[kinds[s]] <= rank[kinds[o]]
                     else (kinds[o], RCC8_CONVERSE[r], kinds[s]) for s, r, o in relations)
    print(f"{len(regions)} regions ({len(model.objects)} objects, {len(model.space_cells)} space cells, "
          f"{len(robots)} robots), {len(relations)} relations other than DC (eps {args.eps} m):")
    for (a, r, b), k in sorted(counts.items()):
        print(f"  {a} {r} {b}: {k}")
    if args.out:
        out = Path(args.out)
        if out.suffix == ".csp":
            net = relations_network(regions, relations, implied_dc=not args.no_implied_dc)
            net.name = f"#{Path(args.model).stem}"
            write_csp([net], out)
            out.with_suffix(".nodes.txt").write_text("".join(f"{k} {r.iri}\n" for k, r in enumerate(regions)))
            print(f"wrote the network to {out} and its node IRIs to {out.with_suffix('.nodes.txt')}")
        else:
            import rdflib

            formats = {".ttl": "turtle", ".nt": "nt", ".owl": "xml", ".rdf": "xml", ".jsonld": "json-ld"}
            fmt = formats.get(out.suffix.lower())
            if fmt is None:
                raise ValueError(f"{out}: cannot tell what to write from the extension {out.suffix!r}; "
                                 f"use .csp or one of {', '.join(formats)}")
            g = rdflib.Graph()
            g.bind("sss", "https://w3id.org/sss/ontology#")
            for t in relation_triples(relations):
                g.add(t)
            g.serialize(out, format=fmt)
            print(f"wrote {len(g)} triples (each relation both ways) to {out}")
    return 0


def cmd_consistency(args) -> int:
    import json

    import pyoxigraph as ox

    from .consistency import check_consistency
    from .results import shorten

    def short(iri):
        return shorten(ox.NamedNode(iri))

    with _kb(args) as kb:
        report = check_consistency(kb, hermit=not args.no_hermit, implied_dc=args.implied_dc,
                                   max_conflicts=args.max_conflicts, short=short)
    print(json.dumps(report.to_dict(), indent=1) if args.json else report.text(short))
    return 0 if report.ok else 1


def cmd_serve(args) -> int:
    import uvicorn

    from .api import create_app
    from .store import data_dir_from_env

    app = create_app(data_dir_from_env(args.data), max_body_bytes=args.max_body_mb * 1024 * 1024)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sss", description="Semantic Support System for USAR: a semantic model of a "
                                "disaster area in an OWL knowledge base, from robots' laser scans.")
    p.add_argument("--version", action="version", version=f"sss {__version__}")
    p.add_argument("--data", metavar="DIR", help="knowledge base directory (default: $SSS_DATA or ./sss-data)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    onto = sub.add_parser("ontology", help="build or check the OWL ontology")
    osub = onto.add_subparsers(dest="ontology_command", required=True, metavar="ACTION")
    b = osub.add_parser("build", help="write the merged single-file release in RDF/XML")
    b.add_argument("--out", metavar="PATH", help="output file (default: ontology/release/sss.owl)")
    b.set_defaults(func=cmd_ontology_build)
    c = osub.add_parser("check", help="parse, OWL 2 DL profile, simple-property rule and HermiT consistency; "
                        "exits 1 with a report on failure")
    c.add_argument("--with", dest="with_files", metavar="FILE", action="append",
                   help="also check the individuals in this RDF file (repeatable)")
    c.add_argument("--kb", action="store_true", help="also check the knowledge base's asserted data")
    c.add_argument("--no-reasoner", action="store_true", help="skip HermiT")
    c.add_argument("--no-profile", action="store_true", help="skip the OWL 2 DL profile check")
    c.set_defaults(func=cmd_ontology_check)

    kb = sub.add_parser("kb", help="load data into the knowledge base, list its graphs")
    ksub = kb.add_subparsers(dest="kb_command", required=True, metavar="ACTION")
    ld = ksub.add_parser("load", help="load an RDF file as one ingest (all or nothing)")
    ld.add_argument("file", metavar="FILE")
    ld.add_argument("--graph", metavar="IRI", help="named graph to load into (default: a new ingest graph)")
    ld.add_argument("--format", metavar="FMT", help="ttl, nt, owl/rdf/xml, jsonld, n3 (default: from the extension)")
    ld.add_argument("--robot", metavar="IRI", help="the robot the data came from (PROV-O)")
    ld.add_argument("--scanner", metavar="IRI", help="the scanner the data came from (PROV-O)")
    ld.add_argument("--replace", action="store_true", help="replace the graph if it already holds data")
    ld.set_defaults(func=cmd_kb_load)
    gr = ksub.add_parser("graphs", help="list the ingests with their source, time and robot")
    gr.set_defaults(func=cmd_kb_graphs)
    va = ksub.add_parser("validate", help="check the stored data against the SHACL shapes in rules/shapes.ttl")
    va.set_defaults(func=cmd_kb_validate)

    for name, func, helptext in (("query", cmd_query, "run a SPARQL 1.1 query on Oxigraph"),
                                 ("update", cmd_update, "run a SPARQL 1.1 Update (one transaction)")):
        q = sub.add_parser(name, help=helptext)
        q.add_argument("sparql", nargs="?", metavar="SPARQL", help="the request, or '-' to read standard input")
        q.add_argument("--file", metavar="PATH", help="read the request from a file")
        q.add_argument("--prefixes", action="store_true", help="prepend the sss:, geo:, sosa:, prov:, rdfs: ... prefixes")
        if name == "query":
            q.add_argument("--format", default="json", choices=["json", "csv", "tsv", "xml", "table"],
                           help="result format (default: SPARQL 1.1 JSON results)")
            q.add_argument("--default-graph-only", action="store_true",
                           help="query the default graph alone instead of the union of all graphs")
        q.set_defaults(func=func)

    e = sub.add_parser("export", help="write the knowledge base as RDF")
    e.add_argument("--format", default="ttl", choices=["ttl", "owl", "jsonld", "nt", "nq", "trig"])
    e.add_argument("--out", metavar="PATH", help="output file (default: standard output)")
    e.add_argument("--graph", metavar="IRI", help="export only this named graph")
    e.add_argument("--no-ontology", action="store_true", help="leave the ontology graph out")
    e.set_defaults(func=cmd_export)

    d = sub.add_parser("demo", help="load the example scene and answer a command post's first questions")
    d.add_argument("--no-check", action="store_true", help="skip the HermiT consistency check")
    d.set_defaults(func=cmd_demo)

    sc = sub.add_parser("scene", help="synthetic disaster scenes with ground truth")
    scsub = sc.add_subparsers(dest="scene_command", required=True, metavar="ACTION")
    sy = scsub.add_parser("synth", help="ray-cast a synthetic disaster scene like a terrestrial laser scanner")
    sy.add_argument("--out", required=True, metavar="FILE", help="output cloud (.las, .laz or .ply); the ground "
                    "truth goes next to it as FILE.truth.json")
    sy.add_argument("--points", type=int, default=1_000_000, help="points in the scan (default 1,000,000)")
    sy.add_argument("--seed", type=int, default=0, help="scene and noise seed (default 0)")
    sy.add_argument("--size", type=float, default=150.0, help="scene edge in metres (default 150)")
    sy.add_argument("--scanners", type=int, default=3, help="scanner positions (default 3)")
    sy.add_argument("--step", type=float, default=None, help="angular step in degrees (default: from --points)")
    sy.set_defaults(func=cmd_scene_synth)

    from extractors.preprocess import PreprocessParams

    dp = PreprocessParams()
    pp = sub.add_parser("preprocess", help="radius filter and PCA normals; writes the kept points with normals")
    pp.add_argument("input", metavar="INPUT", help="LAS/LAZ, PLY, PCD, XYZ/PTS or E57")
    pp.add_argument("--out", required=True, metavar="OUT", help="output .las, .laz or .ply")
    pp.add_argument("--radius", type=float, default=dp.filter_radius,
                    help=f"radius filter radius in m (default {dp.filter_radius})")
    pp.add_argument("--min-neighbours", type=int, default=dp.min_neighbours,
                    help=f"drop points with fewer other points within --radius (default {dp.min_neighbours})")
    pp.add_argument("--normal-radius", type=float, default=dp.normal_radius,
                    help=f"largest neighbour distance for normals in m (default {dp.normal_radius})")
    pp.add_argument("--normal-neighbours", type=int, default=dp.normal_neighbours,
                    help=f"neighbours for normals (default {dp.normal_neighbours})")
    pp.add_argument("--min-normal-neighbours", type=int, default=dp.min_normal_neighbours,
                    help=f"fewer neighbours than this: no normal, point dropped (default {dp.min_normal_neighbours})")
    pp.add_argument("--units", default=None, help="input unit (m, ft, us-ft, cm, mm or metres per unit); "
                    "default: the LAS CRS unit, else metres")
    pp.set_defaults(func=cmd_preprocess)

    from extractors.extract import PROFILES, ExtractParams

    ex = sub.add_parser("extract", help="point cloud to semantic model: filter, normals, space cells, area "
                        "classes, segments", description="Run the paper's pipeline on a point cloud. Every "
                        "parameter can be overridden with --GROUP-NAME; the values used are printed and saved.")
    ex.add_argument("input", metavar="INPUT", help="LAS/LAZ, PLY, PCD, XYZ/PTS or E57")
    ex.add_argument("--out", metavar="MODEL.json", help="write the semantic model as JSON")
    ex.add_argument("--labels-out", metavar="OUT.las", help="write the kept points with ASPRS classes "
                    "(2 ground, 6 building, 5 vegetation, 1 other), object ids and normals")
    ex.add_argument("--figures", metavar="DIR", help="write PNG figures (space cells, area classes on the 2D "
                    "and 3D grids, segments; top and perspective views)")
    ex.add_argument("--grid", choices=("2d", "3d"), help="area classification grid (default 3d)")
    ex.add_argument("--profile", choices=tuple(PROFILES), default="terrestrial",
                    help="parameter set: terrestrial (the paper's defaults) or airborne (larger radii and cells, "
                    "ground as the lowest surface); --GROUP-NAME options override it")
    ex.add_argument("--units", default=None, help="input unit (m, ft, us-ft, cm, mm or metres per unit)")
    ex.add_argument("--quiet", action="store_true", help="no progress bar")
    _override_flags(ex, ExtractParams())
    ex.set_defaults(func=cmd_extract)

    rc = sub.add_parser("rcc8", help="the RCC8 reasoner on networks in the CSP format qualitative reasoners exchange")
    rcsub = rc.add_subparsers(dest="rcc8_command", required=True, metavar="ACTION")
    rk = rcsub.add_parser("check", help="print '#name: 1' (consistent) or '#name: 0' for each network in FILE")
    rk.add_argument("file", metavar="FILE", help="networks as '<max node index> #name', lines 'i j ( DC EC )', '.'")
    rk.add_argument("--closure-only", action="store_true",
                    help="algebraic closure only: 1 means closed without an empty relation, not consistent")
    rk.add_argument("--scenario", action="store_true",
                    help="after each consistent network, print a solution (one base relation per pair) in CSP form")
    rk.add_argument("--print-closure", action="store_true",
                    help="after each network that closes, print the refined network in CSP form")
    rk.add_argument("--stats", action="store_true", help="print size and time per network on standard error")
    rk.set_defaults(func=cmd_rcc8_check)
    rl = rcsub.add_parser("relate", help="RCC8 relations between a semantic model's objects, space cells and "
                          "robots, from their boxes; writes RDF (both directions) or a CSP network")
    rl.add_argument("model", metavar="MODEL.json", help="a semantic model written by sss extract --out")
    rl.add_argument("--out", metavar="FILE", help=".ttl/.nt/.owl/.jsonld: the relations as sss: RCC8 triples; "
                    ".csp: the network (pairs without a relation written as DC) and FILE.nodes.txt with node IRIs")
    rl.add_argument("--robot", nargs=7, action="append", metavar=("IRI", "MINX", "MINY", "MINZ", "MAXX", "MAXY",
                    "MAXZ"), help="a robot and the box it occupies (repeatable)")
    rl.add_argument("--base", metavar="IRI", help="namespace for object and cell IRIs (default https://w3id.org/sss/data/)")
    rl.add_argument("--eps", type=float, default=0.01, help="bounds this close are equal, in m (default 0.01)")
    rl.add_argument("--cells", action="store_true", help="also relate space cells to each other")
    rl.add_argument("--no-implied-dc", action="store_true", help="in a .csp network, leave unrelated pairs "
                    "unconstrained instead of DC")
    rl.set_defaults(func=cmd_rcc8_relate)

    cs = sub.add_parser("consistency", help="RCC8 network check over every asserted relation, and HermiT; "
                        "names each conflict's individuals and relations; exits 1 on a conflict")
    cs.add_argument("--no-hermit", action="store_true", help="skip HermiT (the RCC8 check alone)")
    cs.add_argument("--implied-dc", action="store_true",
                    help="read a pair of boxed individuals with no stored relation as DC (the computed relations' "
                    "convention) instead of as unconstrained")
    cs.add_argument("--max-conflicts", type=int, default=10, help="report at most this many conflicts (default 10)")
    cs.add_argument("--json", action="store_true", help="print the report as JSON")
    cs.set_defaults(func=cmd_consistency)

    s = sub.add_parser("serve", help="serve the SPARQL 1.1 Protocol and REST API over HTTP")
    s.add_argument("--host", default="127.0.0.1")
    s.add_argument("--port", type=int, default=8000)
    s.add_argument("--max-body-mb", type=int, default=64, help="largest request body accepted, in MiB")
    s.add_argument("--log-level", default="info")
    s.set_defaults(func=cmd_serve)
    return p


def main(argv: list[str] | None = None) -> int:
    from extractors.pointcloud import PointCloudError

    from .ontology import OntologyError
    from .owl_tools import ReasonerError
    from .store import KnowledgeBaseError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (KnowledgeBaseError, OntologyError, ReasonerError, PointCloudError, ValueError) as exc:
        print(f"sss: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
