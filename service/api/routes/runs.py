"""Runs: CRUD, lifecycle, policy swap, reporting, progression. Thin adapters over the core."""

from typing import Annotated

from fastapi import APIRouter, Body, Query, Response
from fastapi.concurrency import run_in_threadpool
from pydantic import Field

from schemas import (
    Assignment,
    CurriculumSpec,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    PolicySpec,
    Progression,
    RunCreate,
    RunPublic,
    RunsPublic,
    RunStatus,
    RunUpdate,
)
from schemas._base import WireModel
from schemas.lease import Heartbeat, LeaseGrant
from service.api.deps import Authorized, TeacherDep, parse_labels
from service.teacher import check_same_run

router = APIRouter(prefix="/runs", tags=["runs"])


class StopRequest(WireModel):
    """Why the run stops (shown in its history)."""

    reason: str = Field(default="stopped by user", max_length=500)


class FailRequest(WireModel):
    """Why the trainer gave up."""

    reason: str = Field(min_length=1, max_length=2000)


@router.post("", status_code=201, dependencies=[Authorized])
async def create_run(teacher: TeacherDep, spec: RunCreate) -> RunPublic:
    return await run_in_threadpool(teacher.create_run, spec)


@router.get("")
async def list_runs(
    teacher: TeacherDep,
    status: RunStatus | None = None,
    label: Annotated[list[str], Query(description="key=value; repeat to AND")] = [],  # noqa: B006
) -> RunsPublic:
    return await run_in_threadpool(teacher.list_runs, status, parse_labels(label))


@router.get("/{run_id}")
async def get_run(teacher: TeacherDep, run_id: str) -> RunPublic:
    return await run_in_threadpool(teacher.get_run, run_id)


@router.get("/{run_id}/curriculum")
async def run_curriculum(teacher: TeacherDep, run_id: str) -> CurriculumSpec:
    return await run_in_threadpool(teacher.run_curriculum, run_id)


@router.patch("/{run_id}", dependencies=[Authorized])
async def update_run(teacher: TeacherDep, run_id: str, update: RunUpdate) -> RunPublic:
    return await run_in_threadpool(teacher.update_run, run_id, update)


@router.delete("/{run_id}", status_code=204, dependencies=[Authorized])
async def delete_run(teacher: TeacherDep, run_id: str) -> None:
    await run_in_threadpool(teacher.delete_run, run_id)


@router.post("/{run_id}/start", dependencies=[Authorized])
async def start_run(teacher: TeacherDep, run_id: str) -> RunPublic:
    return await run_in_threadpool(teacher.start_run, run_id)


@router.post("/{run_id}/stop", dependencies=[Authorized])
async def stop_run(
    teacher: TeacherDep, run_id: str, request: Annotated[StopRequest | None, Body()] = None
) -> RunPublic:
    reason = (request or StopRequest()).reason
    return await run_in_threadpool(teacher.stop_run, run_id, reason)


@router.post("/{run_id}/fail", dependencies=[Authorized])
async def fail_run(teacher: TeacherDep, run_id: str, request: FailRequest) -> RunPublic:
    return await run_in_threadpool(teacher.fail_run, run_id, request.reason)


@router.patch("/{run_id}/policy", dependencies=[Authorized])
async def swap_policy(
    teacher: TeacherDep, run_id: str, policy: Annotated[PolicySpec, Body()]
) -> RunPublic:
    return await run_in_threadpool(teacher.swap_policy, run_id, policy)


@router.post("/{run_id}/epochs", dependencies=[Authorized], response_model=Assignment)
async def report_epoch(teacher: TeacherDep, run_id: str, summary: EpochSummary) -> Response:
    """The hot path: the core's answer is serialised once, not validated again."""
    check_same_run(run_id, summary.run_id)
    assignment = await run_in_threadpool(teacher.record_epoch, summary)
    return Response(assignment.model_dump_json(), media_type="application/json")


@router.post("/{run_id}/evaluations", dependencies=[Authorized])
async def report_evaluation(
    teacher: TeacherDep, run_id: str, summary: EvaluationSummary
) -> EvaluationAck:
    check_same_run(run_id, summary.run_id)
    return await run_in_threadpool(teacher.record_evaluation, summary)


@router.post("/{run_id}/heartbeat", dependencies=[Authorized])
async def heartbeat(teacher: TeacherDep, run_id: str, beat: Heartbeat) -> LeaseGrant:
    check_same_run(run_id, beat.run_id)
    return await run_in_threadpool(teacher.heartbeat, beat)


@router.post("/{run_id}/release", dependencies=[Authorized])
async def release(teacher: TeacherDep, run_id: str, beat: Heartbeat) -> RunPublic:
    check_same_run(run_id, beat.run_id)
    return await run_in_threadpool(teacher.release_run, beat)


@router.get("/{run_id}/assignment")
async def current_assignment(teacher: TeacherDep, run_id: str) -> Assignment:
    return await run_in_threadpool(teacher.current_assignment, run_id)


@router.get("/{run_id}/progression")
async def progression(teacher: TeacherDep, run_id: str) -> Progression:
    return await run_in_threadpool(teacher.progression, run_id)
