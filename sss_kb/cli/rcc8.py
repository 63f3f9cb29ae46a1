"""`sss rcc8 check` and `sss rcc8 relate`: the RCC8 reasoner on CSP networks and on a model's boxes."""

from __future__ import annotations

import sys
from pathlib import Path


def cmd_check(args) -> int:
    import time

    from ..qstrr.network import read_csp

    for net in read_csp(args.file):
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


def _robots(specs):
    from ..spatial_relations import Robot

    robots = []
    for spec in specs or []:
        iri, *coords = spec
        try:
            box = [float(c) for c in coords]
        except ValueError:
            raise ValueError(f"--robot {iri}: the box must be six numbers, got {' '.join(coords)}") from None
        robots.append(Robot(iri, tuple(box[:3]), tuple(box[3:])))
    return robots


def cmd_relate(args) -> int:
    from extractors.model import SemanticModel

    from ..spatial_relations import DEFAULT_PAIRS, relate_model
    from ..vocab import DATA

    pairs = DEFAULT_PAIRS | ({("cell", "cell")} if args.cells else set())
    scene = relate_model(SemanticModel.from_json(Path(args.model)), base=args.base or str(DATA),
                         robots=_robots(args.robot), eps=args.eps, pairs=pairs)
    print(scene.summary())
    if args.out:
        print(scene.write(args.out, name=Path(args.model).stem, implied_dc=not args.no_implied_dc))
    return 0


def register(sub) -> None:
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
    rk.set_defaults(func=cmd_check)
    rl = rcsub.add_parser("relate", help="RCC8 relations between a semantic model's objects, space cells and "
                          "robots, from their boxes; writes RDF (both directions) or a CSP network")
    rl.add_argument("model", metavar="MODEL.json", help="a semantic model written by sss extract --out")
    rl.add_argument("--out", metavar="FILE", help=".ttl/.nt/.owl/.jsonld: the relations as sss: RCC8 triples; "
                    ".csp: the network (pairs without a relation written as DC) and FILE.nodes.txt with node IRIs")
    rl.add_argument("--robot", nargs=7, action="append", metavar=("IRI", "MINX", "MINY", "MINZ", "MAXX", "MAXY",
                    "MAXZ"), help="a robot and the box it occupies (repeatable)")
    rl.add_argument("--base", metavar="IRI",
                    help="namespace for object and cell IRIs (default https://w3id.org/sss/data/)")
    rl.add_argument("--eps", type=float, default=0.01, help="bounds this close are equal, in m (default 0.01)")
    rl.add_argument("--cells", action="store_true", help="also relate space cells to each other")
    rl.add_argument("--no-implied-dc", action="store_true", help="in a .csp network, leave unrelated pairs "
                    "unconstrained instead of DC")
    rl.set_defaults(func=cmd_relate)
