"""`sss`, the command line: one module per command group, each command a thin shell over a library call."""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
