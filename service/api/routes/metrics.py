"""Prometheus metrics: request rates, latencies and refusals per transport; runs by status."""

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from prometheus_client import CONTENT_TYPE_LATEST

from service.api.deps import TeacherDep
from service.observability import exposition

router = APIRouter(tags=["operations"])


@router.get("/metrics", response_class=Response, name="metrics")
async def metrics(teacher: TeacherDep) -> Response:
    """The Prometheus text exposition format (scrape this)."""
    body = await run_in_threadpool(exposition, teacher.storage)
    return Response(content=body, media_type=CONTENT_TYPE_LATEST)
