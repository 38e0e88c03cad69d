"""Trainer workers: claim a started run; see who holds what."""

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from schemas.lease import ClaimReply, ClaimRequest, WorkerPublic
from service.api.deps import Authorized, TeacherDep

router = APIRouter(prefix="/workers", tags=["workers"])


@router.post("/claim", dependencies=[Authorized])
async def claim(teacher: TeacherDep, request: ClaimRequest) -> ClaimReply:
    return await run_in_threadpool(teacher.claim_run, request)


@router.get("")
async def workers(teacher: TeacherDep) -> list[WorkerPublic]:
    return await run_in_threadpool(teacher.workers)
