"""Ingest jobs: a point cloud uploaded to the server is extracted and ingested in the background.

An extraction takes seconds to minutes, longer than an HTTP request should wait, so ``POST
/ingest`` only queues a job and answers at once; the job's record tells its status (queued,
running, done, failed), the pipeline stage it is at, and then its report or its error. Jobs run
one at a time, in the order they came: two ingests would only wait for each other's commit. An
ingest commits all or nothing, so a failed job leaves the knowledge base as it was. The records
live in the server's memory (the last :data:`KEEP` of them); the knowledge base records every
ingest that committed.

Examples
--------
>>> import tempfile, time
>>> from pathlib import Path
>>> from extractors.model import SemanticModel
>>> from sss_kb.store import KnowledgeBase
>>> queue = JobQueue(KnowledgeBase())
>>> folder = Path(tempfile.mkdtemp())
>>> _ = SemanticModel(source="scan.las").to_json(folder / "model.json")
>>> job = queue.submit_ingest(folder / "model.json", time="2026-01-01T10:00:00Z")
>>> queue.wait(job.id, timeout=30).status
'done'
"""

from __future__ import annotations

import shutil
import threading
import uuid
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .store.provenance import now

KEEP = 100   # job records kept in memory


@dataclass
class Job:
    """One background ingest, as ``GET /jobs/{id}`` shows it."""

    id: str
    source: str                          # the uploaded file's name, as the client gave it
    status: str = "queued"               # queued, running, done, failed
    stage: str | None = None             # the pipeline stage it is at
    stages_done: int = 0
    stages_total: int = 0
    created: str = field(default_factory=now)
    started: str | None = None
    finished: str | None = None
    result: dict | None = None           # the ingest report, when done
    error: str | None = None             # what went wrong, when failed

    def to_dict(self) -> dict:
        return asdict(self)


class JobQueue:
    """Ingest jobs on one knowledge base, run one at a time on a worker thread.

    Parameters
    ----------
    kb : KnowledgeBase
        Where the jobs ingest.
    """

    def __init__(self, kb):
        self.kb = kb
        self._jobs: OrderedDict[str, Job] = OrderedDict()
        self._lock = threading.Lock()
        self._done: dict[str, threading.Event] = {}
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sss-ingest")

    def submit_ingest(self, path: str | Path, *, source: str | None = None, cleanup: bool = False,
                      **kwargs) -> Job:
        """Queue the ingest of a cloud or ``model.json`` at ``path`` (:func:`sss_kb.ingest.ingest_file`).

        Parameters
        ----------
        path : str or Path
            The file; its suffix names its format.
        source : str, optional
            What the job calls the file (the upload's name); the path's name when None.
        cleanup : bool, optional
            Remove the file's folder when the job ends (an upload's temporary folder).
        **kwargs
            ``params``, ``profile``, ``units``, ``time``, ``robot``, ``scanner``, as
            :func:`~sss_kb.ingest.ingest_file` takes.
        """
        from extractors.params import STAGES

        path = Path(path)
        job = Job(id=uuid.uuid4().hex, source=source or path.name,
                  stages_total=0 if path.suffix.lower() == ".json" else len(STAGES))
        with self._lock:
            self._jobs[job.id] = job
            self._done[job.id] = threading.Event()
            while len(self._jobs) > KEEP:
                old, _ = self._jobs.popitem(last=False)
                self._done.pop(old, None)
        self._pool.submit(self._run, job, path, cleanup, kwargs)
        return job

    def _run(self, job: Job, path: Path, cleanup: bool, kwargs: dict) -> None:
        from .ingest import ingest_file

        job.status, job.started = "running", now()

        def progress(stage: str) -> None:
            if job.stage is not None:
                job.stages_done += 1
            job.stage = stage

        try:
            report = ingest_file(self.kb, path, progress=progress, **kwargs)
            job.result = {"graph": report.graph, "scan": report.scan, "triples": report.triples,
                          "replaced": report.replaced, "counts": report.counts, "classes": dict(report.classes),
                          "site": {k: v for k, v in report.site.items() if k != "height_loss"},
                          "seconds": {k: round(v, 3) for k, v in report.seconds.items()},
                          "profile": report.profile}
            job.stages_done, job.stage, job.status = job.stages_total, None, "done"
        except Exception as exc:   # the job's record says what went wrong; the server goes on
            job.error = f"{type(exc).__name__}: {exc}" if not isinstance(exc, ValueError) else str(exc)
            job.status = "failed"
        finally:
            job.finished = now()
            if cleanup:
                shutil.rmtree(path.parent, ignore_errors=True)
            self._done[job.id].set()

    def get(self, job_id: str) -> Job | None:
        """The job's record, or None when there is no such job (or it is too old to be kept)."""
        with self._lock:
            return self._jobs.get(job_id)

    def jobs(self) -> list[Job]:
        """The kept jobs, newest first."""
        with self._lock:
            return list(reversed(self._jobs.values()))

    def wait(self, job_id: str, timeout: float | None = None) -> Job | None:
        """Block until the job ends (or ``timeout`` seconds pass); its record."""
        event = self._done.get(job_id)
        if event is not None:
            event.wait(timeout)
        return self.get(job_id)

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

