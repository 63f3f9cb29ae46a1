"""`sss rules list|run|swrl`: the inference rules over the stored knowledge."""

from __future__ import annotations

import json

from .common import open_kb


def cmd_list(args) -> int:
    from ..results import shorten_iri, table
    from ..rules import load_rules

    rows = [[f"{r.order:g}", r.label, shorten_iri(r.iri), " ".join(shorten_iri(t) for t in r.targets)]
            for r in load_rules()]
    print(table(["order", "rule", "IRI", "targets"], rows))
    return 0


def cmd_run(args) -> int:
    from ..rules import run_rules

    with open_kb(args) as kb:
        report = run_rules(kb)
    print(json.dumps(report.to_dict(), indent=1) if args.json else report.text())
    return 0


def cmd_swrl(args) -> int:
    from ..ontology import merged_graph
    from ..results import shorten_iri
    from ..rules.swrl import run_swrl_pellet

    with open_kb(args) as kb:
        graph = kb.data_graph()
    found = run_swrl_pellet(merged_graph() + graph)
    for building, probability in sorted(found.items()):
        print(f"{shorten_iri(building)}\t{shorten_iri(probability)}")
    print(f"Pellet with rules/swrl: {len(found)} building(s) with a victim probability")
    return 0


def register(sub) -> None:
    r = sub.add_parser("rules", help="run the inference rules (victim probability, damage update, triage, "
                       "UGV passability) into the inferred graph")
    rsub = r.add_subparsers(dest="rules_command", required=True, metavar="ACTION")
    ls = rsub.add_parser("list", help="the SHACL-AF rules of rules/inference, in the order they run")
    ls.set_defaults(func=cmd_list)
    run = rsub.add_parser("run", help="run the SHACL-AF rules to their fixpoint; replaces the inferred graph "
                          "and its provenance in one transaction")
    run.add_argument("--json", action="store_true", help="print the report as JSON")
    run.set_defaults(func=cmd_run)
    sw = rsub.add_parser("swrl", help="run the SWRL victim probability rule with Pellet and print what it infers "
                         "(writes nothing)")
    sw.set_defaults(func=cmd_swrl)
