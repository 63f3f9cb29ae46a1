"""`sss demo`: the example scene and a command post's first questions."""

from __future__ import annotations

from .common import open_kb


def cmd_demo(args) -> int:
    from ..demo import run_demo

    with open_kb(args) as kb:
        answers = run_demo(kb, check=not args.no_check)
    return 0 if answers.get("consistent", True) else 1


def register(sub) -> None:
    d = sub.add_parser("demo", help="load the example scene and answer a command post's first questions")
    d.add_argument("--no-check", action="store_true", help="skip the HermiT consistency check")
    d.set_defaults(func=cmd_demo)
