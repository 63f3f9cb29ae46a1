"""`sss kb load|graphs|validate`, `sss export` and `sss consistency`: the stored knowledge."""

from __future__ import annotations

import sys
from pathlib import Path

from ..formats import rdf_formats
from .common import open_kb


def cmd_load(args) -> int:
    with open_kb(args) as kb:
        r = kb.load_file(args.file, graph=args.graph, fmt=args.format, robot=args.robot, scanner=args.scanner,
                         replace=args.replace)
    print(f"loaded {r.triples} triples from {r.source} into <{r.graph}>")
    return 0


def cmd_graphs(args) -> int:
    from ..results import table

    with open_kb(args) as kb:
        rows = [[i["g"], i["source"], i["time"], i["robot"] or "", i["n"] or ""] for i in kb.ingests()]
        print(f"{len(kb)} quads; ontology <{kb.ontology_version()}>")
        print(table(["graph", "source", "time", "robot", "triples"], rows))
    return 0


def cmd_validate(args) -> int:
    from ..rules import validate, validate_store

    with open_kb(args) as kb:
        if args.engine == "pyshacl":
            violations = validate(kb.data_graph(include_inferred=True))
        else:
            violations = validate_store(kb.store)
    for v in violations:
        print(v)
    print(f"SHACL: {len(violations)} violation(s)" if violations else "SHACL: the data conforms to rules/shapes.ttl")
    return 1 if violations else 0


def cmd_export(args) -> int:
    with open_kb(args) as kb:
        data = kb.export(args.format, graph=args.graph, include_ontology=not args.no_ontology)
    if args.out:
        Path(args.out).write_bytes(data)
        print(f"wrote {len(data)} bytes to {args.out}", file=sys.stderr)
    else:
        sys.stdout.buffer.write(data)
    return 0


def cmd_consistency(args) -> int:
    import json

    from ..consistency import check_consistency
    from ..results import shorten_iri

    with open_kb(args) as kb:
        report = check_consistency(kb, hermit=not args.no_hermit, implied_dc=args.implied_dc,
                                   max_conflicts=args.max_conflicts, short=shorten_iri)
    print(json.dumps(report.to_dict(), indent=1) if args.json else report.text(shorten_iri))
    return 0 if report.ok else 1


def register(sub) -> None:
    kb = sub.add_parser("kb", help="load data into the knowledge base, list its graphs")
    ksub = kb.add_subparsers(dest="kb_command", required=True, metavar="ACTION")
    ld = ksub.add_parser("load", help="load an RDF file as one ingest (all or nothing)")
    ld.add_argument("file", metavar="FILE")
    ld.add_argument("--graph", metavar="IRI", help="named graph to load into (default: a new ingest graph)")
    ld.add_argument("--format", metavar="FMT", help=", ".join("/".join(f.names) for f in rdf_formats())
                    + " (default: from the extension)")
    ld.add_argument("--robot", metavar="IRI", help="the robot the data came from (PROV-O)")
    ld.add_argument("--scanner", metavar="IRI", help="the scanner the data came from (PROV-O)")
    ld.add_argument("--replace", action="store_true", help="replace the graph if it already holds data")
    ld.set_defaults(func=cmd_load)
    gr = ksub.add_parser("graphs", help="list the ingests with their source, time and robot")
    gr.set_defaults(func=cmd_graphs)
    va = ksub.add_parser("validate", help="check the stored and inferred data against the SHACL shapes in "
                         "rules/shapes.ttl; exits 1 on a violation")
    va.add_argument("--engine", choices=["oxigraph", "pyshacl"], default="oxigraph",
                    help="run each constraint as SPARQL on the store (default), or pySHACL on a copy of the data")
    va.set_defaults(func=cmd_validate)

    e = sub.add_parser("export", help="write the knowledge base as RDF")
    e.add_argument("--format", default="ttl", choices=[f.name for f in rdf_formats(exportable=True)])
    e.add_argument("--out", metavar="PATH", help="output file (default: standard output)")
    e.add_argument("--graph", metavar="IRI", help="export only this named graph")
    e.add_argument("--no-ontology", action="store_true", help="leave the ontology graph out")
    e.set_defaults(func=cmd_export)

    cs = sub.add_parser("consistency", help="RCC8 network check over every asserted relation, and HermiT; "
                        "names each conflict's individuals and relations; exits 1 on a conflict")
    cs.add_argument("--no-hermit", action="store_true", help="skip HermiT (the RCC8 check alone)")
    cs.add_argument("--implied-dc", action="store_true",
                    help="read a pair of boxed individuals with no stored relation as DC (the computed relations' "
                    "convention) instead of as unconstrained")
    cs.add_argument("--max-conflicts", type=int, default=10, help="report at most this many conflicts (default 10)")
    cs.add_argument("--json", action="store_true", help="print the report as JSON")
    cs.set_defaults(func=cmd_consistency)
