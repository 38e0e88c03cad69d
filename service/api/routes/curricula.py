"""The curricula this teacher knows."""

from fastapi import APIRouter

from schemas import CurriculumSpec, CurriculumSummary
from service.api.deps import TeacherDep

router = APIRouter(prefix="/curricula", tags=["curricula"])


@router.get("")
async def list_curricula(teacher: TeacherDep) -> list[CurriculumSummary]:
    return teacher.list_curricula()


@router.get("/{name}")
async def get_curriculum(teacher: TeacherDep, name: str) -> CurriculumSpec:
    return teacher.curriculum(name)
