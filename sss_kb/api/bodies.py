"""Request bodies and SPARQL requests, read within the server's limits (413 beyond them)."""

from __future__ import annotations

from fastapi import HTTPException, Request

from ..formats import FORM_TYPE as FORM
from .deps import Limits


def content_type(request: Request) -> str:
    """The request's media type, lower case, without parameters ('' when none is given)."""
    return request.headers.get("content-type", "").split(";")[0].strip().lower()


async def read_body(request: Request, limit: int) -> bytes:
    """The whole request body; 413 as soon as it is declared or read to be over ``limit`` bytes."""
    declared = request.headers.get("content-length")
    if declared and int(declared) > limit:
        raise HTTPException(413, f"request body of {declared} bytes exceeds the limit of {limit} bytes")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise HTTPException(413, f"request body exceeds the limit of {limit} bytes")
        chunks.append(chunk)
    return b"".join(chunks)


def checked_request(text: str | None, field: str, limits: Limits) -> str:
    """A SPARQL request that is given (else 400) and within the length limit (else 413)."""
    if not text:
        raise HTTPException(400, f"missing '{field}' parameter")
    if len(text) > limits.max_query_chars:
        raise HTTPException(413, f"{field} of {len(text)} characters exceeds the limit of {limits.max_query_chars}")
    return text


def request_body_doc(field: str, media: str) -> dict:
    """The OpenAPI ``requestBody`` of a SPARQL request POSTed as ``media`` or as a form."""
    return {"required": True, "content": {
        media: {"schema": {"type": "string", "minLength": 1}},
        FORM: {"schema": {"type": "object", "properties": {field: {"type": "string", "minLength": 1}},
                          "required": [field]}},
    }}
