"""``POST /ingest`` uploads a point cloud and queues its ingest; ``GET /jobs/{id}`` follows it."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Literal

from fastapi import APIRouter, Depends, HTTPException, Query, Request, Response
from fastapi.responses import JSONResponse

from ...jobs import JobQueue
from ..auth import require_write
from ..deps import Limits, get_limits
from ..errors import problems
from ..models import JobRecord

router = APIRouter(tags=["ingest"])

# the point cloud formats sss ingest reads, by the suffix the reader goes by
CLOUD_FORMATS = ("las", "laz", "ply", "pcd", "xyz", "txt", "pts", "e57", "json")


async def get_jobs(request: Request) -> JobQueue:
    return request.app.state.jobs


@router.post("/ingest", status_code=202, response_model=JobRecord, dependencies=[Depends(require_write)],
             responses={**problems(400, 401, 403, 413, 422)},
             openapi_extra={"requestBody": {"required": True, "content": {
                 "application/octet-stream": {"schema": {"type": "string", "format": "binary"}}}}})
async def ingest(request: Request, response: Response,
                 format: str = Query(..., description=f"the file's format: {', '.join(CLOUD_FORMATS)} "
                                                      "(json: a model.json from sss extract)"),
                 name: str | None = Query(None, description="the file's name, as the job records it"),
                 time: str | None = Query(None, description="when the scan was made (xsd:dateTime)"),
                 robot: str | None = None, scanner: str | None = None, units: str | None = None,
                 profile: Literal["auto", "terrestrial", "airborne"] = Query(
                     "auto", description="the extraction's parameter set: auto (chosen from the cloud), "
                                         "terrestrial or airborne"),
                 jobs: JobQueue = Depends(get_jobs), limits: Limits = Depends(get_limits)) -> JobRecord:
    """Upload a point cloud (or a ``model.json``) as the body and queue its extraction and ingest: 202 with
    the job, whose ``GET /jobs/{id}`` shows the stage, then the report or the error. The ingest commits all
    or nothing, so a failed job leaves the knowledge base as it was."""
    fmt = format.lower().lstrip(".")
    if fmt not in CLOUD_FORMATS:
        raise HTTPException(400, f"unknown format {format!r}; use one of {', '.join(CLOUD_FORMATS)}")
    folder = Path(tempfile.mkdtemp(prefix="sss-upload-"))
    path = folder / f"upload.{fmt}"
    size = 0
    try:
        with path.open("wb") as out:   # to disk as it comes: a cloud can be larger than the memory to spare
            async for chunk in request.stream():
                size += len(chunk)
                if size > limits.max_upload_bytes:
                    raise HTTPException(413, f"upload exceeds the limit of {limits.max_upload_bytes} bytes "
                                             "(sss serve --max-upload-mb)")
                out.write(chunk)
        if size == 0:
            raise HTTPException(400, "empty request body: send the point cloud file as the body")
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    job = jobs.submit_ingest(path, source=name or f"upload.{fmt}", cleanup=True, time=time, robot=robot,
                             scanner=scanner, units=units, profile=profile)
    response.headers["Location"] = f"/jobs/{job.id}"
    return JobRecord(**job.to_dict())


@router.get("/jobs", response_model=list[JobRecord])
def list_jobs(jobs: JobQueue = Depends(get_jobs)) -> list[JobRecord]:
    """The jobs the server keeps (the last 100), newest first."""
    return [JobRecord(**j.to_dict()) for j in jobs.jobs()]


@router.get("/jobs/{job_id}", response_model=JobRecord, responses=problems(404, 422))
def get_job(job_id: str, jobs: JobQueue = Depends(get_jobs)) -> JobRecord | JSONResponse:
    """One job: its status and stage, then its report or its error."""
    job = jobs.get(job_id)
    if job is None:
        raise HTTPException(404, f"no job {job_id!r} (the server keeps the last 100, in memory)")
    return JobRecord(**job.to_dict())
