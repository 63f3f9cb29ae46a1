"""`sss demo`: the main job on the built-in scene (or the hand-written example scene)."""

from __future__ import annotations

from .common import open_kb


def cmd_demo(args) -> int:
    with open_kb(args) as kb:
        if args.example:
            from ..demo import run_demo

            answers = run_demo(kb, check=not args.no_check)
            return 0 if answers.get("consistent", True) and answers.get("rcc8_consistent", True) else 1
        from ..site_demo import run_site_demo

        result = run_site_demo(kb, seed=args.seed, size=args.size, points=args.points, check=not args.no_check)
    ok = result["rcc8_consistent"] and result.get("consistent", True) and not result["violations"]
    return 0 if ok else 1


def register(sub) -> None:
    d = sub.add_parser("demo", help="scan a synthetic disaster site, extract, ingest, run the rules, validate, "
                       "check consistency and answer a command post's questions; exits 1 if a check fails")
    d.add_argument("--example", action="store_true",
                   help="load the hand-written example scene (ontology/examples/demo-scene.ttl) instead")
    d.add_argument("--seed", type=int, default=0, help="the synthetic site's seed (default 0)")
    d.add_argument("--size", type=float, default=90.0, help="the site's edge in metres, at least 60 (default 90)")
    d.add_argument("--points", type=int, default=200_000, help="points in the scan (default 200000)")
    d.add_argument("--no-check", action="store_true", help="skip the HermiT consistency check")
    d.set_defaults(func=cmd_demo)
