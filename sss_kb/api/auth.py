"""Bearer tokens: writes need the write token, reads the read token when one is set.

A server started without a write token (``--token`` or ``SSS_TOKEN``) is read-only: a rescue team's
model is never rewritten by whoever can reach the port. Reads are open unless ``--read-token`` (or
``SSS_READ_TOKEN``) is set; the write token reads as well. ``GET /health`` stays open for monitors.
Tokens are compared in constant time.
"""

from __future__ import annotations

import secrets
from dataclasses import dataclass

from fastapi import HTTPException, Request

_CHALLENGE = {"WWW-Authenticate": 'Bearer realm="sss"'}


@dataclass(frozen=True)
class Tokens:
    """The server's tokens; None for a write token means read-only, for a read token open reads."""

    write: str | None = None
    read: str | None = None


def _bearer(request: Request) -> str | None:
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() if scheme.lower() == "bearer" and token.strip() else None


def _matches(given: str, expected: str | None) -> bool:
    return expected is not None and secrets.compare_digest(given.encode(), expected.encode())


async def require_write(request: Request) -> None:
    """A route that changes the knowledge base: 403 on a read-only server, 401 without a token, 403 with a
    wrong one."""
    tokens: Tokens = request.app.state.tokens
    if tokens.write is None:
        raise HTTPException(403, "this server is read-only: start sss serve with --token (or SSS_TOKEN) to "
                                 "allow writes")
    given = _bearer(request)
    if given is None:
        raise HTTPException(401, "a write needs the header 'Authorization: Bearer <token>'", headers=_CHALLENGE)
    if not _matches(given, tokens.write):
        raise HTTPException(403, "the token is not the server's write token")


def may_read(tokens: Tokens, request: Request) -> bool:
    """Whether the request may read: reads are open, or it carries the read or the write token."""
    if tokens.read is None:
        return True
    given = _bearer(request)
    return given is not None and (_matches(given, tokens.read) or _matches(given, tokens.write))


async def require_read(request: Request) -> None:
    """A route that reads the knowledge base: open unless a read token is set; then the read or the write
    token (401 without, 403 with another)."""
    tokens: Tokens = request.app.state.tokens
    if tokens.read is None:
        return
    given = _bearer(request)
    if given is None:
        raise HTTPException(401, "this server needs the header 'Authorization: Bearer <token>' to read",
                            headers=_CHALLENGE)
    if not (_matches(given, tokens.read) or _matches(given, tokens.write)):
        raise HTTPException(403, "the token is neither the server's read token nor its write token")
