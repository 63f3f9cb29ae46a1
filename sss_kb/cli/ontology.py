"""`sss ontology build` and `sss ontology check`."""

from __future__ import annotations

from pathlib import Path

from .common import open_kb


def cmd_build(args) -> int:
    from ..ontology import build_release

    path = build_release(Path(args.out) if args.out else None)
    print(f"wrote {path}")
    return 0


def cmd_check(args) -> int:
    from ..ontology import check_ontology, data_graph_from_files

    data = None
    if args.with_files or args.kb:
        data = data_graph_from_files(args.with_files or [])
        if args.kb:
            with open_kb(args) as kb:
                data += kb.data_graph()
    report = check_ontology(data, reasoner=not args.no_reasoner, profile=not args.no_profile)
    print(report.text())
    return 0 if report.ok else 1


def register(sub) -> None:
    onto = sub.add_parser("ontology", help="build or check the OWL ontology")
    osub = onto.add_subparsers(dest="ontology_command", required=True, metavar="ACTION")
    b = osub.add_parser("build", help="write the merged single-file release in RDF/XML")
    b.add_argument("--out", metavar="PATH", help="output file (default: ontology/release/sss.owl)")
    b.set_defaults(func=cmd_build)
    c = osub.add_parser("check", help="parse, OWL 2 DL profile, simple-property rule and HermiT consistency; "
                        "exits 1 with a report on failure")
    c.add_argument("--with", dest="with_files", metavar="FILE", action="append",
                   help="also check the individuals in this RDF file (repeatable)")
    c.add_argument("--kb", action="store_true", help="also check the knowledge base's asserted data")
    c.add_argument("--no-reasoner", action="store_true", help="skip HermiT")
    c.add_argument("--no-profile", action="store_true", help="skip the OWL 2 DL profile check")
    c.set_defaults(func=cmd_check)
