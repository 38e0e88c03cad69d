"""The dashboard: its pages at `/`, their assets, and the data endpoints they fetch.

Thin adapters: each data route calls one function of `service.dashboard.data`, which reads
through the core. Mutations (start, stop, policy swap) go through the ordinary run routes.
"""

from typing import Annotated

from fastapi import APIRouter, Depends, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, HTMLResponse, Response

from schemas import RunStatus
from schemas.dashboard import CompareView, DashboardConfig, RunsOverview, RunView
from service.api.deps import SettingsDep, TeacherDep, parse_labels, per_app
from service.api.routes import events
from service.dashboard import assets, data
from service.dashboard.columns import ColumnCache
from service.dashboard.downsample import DEFAULT_MAX_POINTS
from service.errors import SafestepError

router = APIRouter(tags=["dashboard"])
router.include_router(events.router)

LabelQuery = Annotated[list[str], Query(description="key=value; repeat to AND")]
PointsQuery = Annotated[int, Query(ge=50, le=20_000, description="Points per series, about.")]


async def get_columns(request: Request, teacher: TeacherDep) -> ColumnCache:
    return per_app(request, "dashboard_columns", teacher, ColumnCache)


ColumnsDep = Annotated[ColumnCache, Depends(get_columns)]


class AssetNotFound(SafestepError):
    """No such dashboard asset."""

    status = 404
    code = "not_found"


# -- pages ----------------------------------------------------------------------------


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
async def runs_page() -> HTMLResponse:
    return HTMLResponse(assets.page("runs"))


@router.get("/dashboard/runs/{run_id}", response_class=HTMLResponse, include_in_schema=False)
async def run_page(run_id: str) -> HTMLResponse:
    return HTMLResponse(assets.page("run"))


@router.get("/dashboard/compare", response_class=HTMLResponse, include_in_schema=False)
async def compare_page() -> HTMLResponse:
    return HTMLResponse(assets.page("compare"))


@router.get("/dashboard/static/{name}", include_in_schema=False)
async def static(name: str) -> FileResponse:
    found = assets.static_file(name)
    if found is None:
        raise AssetNotFound(f"no dashboard asset {name!r}")
    path, media = found
    cache = "public, max-age=86400" if name == "plotly.min.js" else "no-cache"
    return FileResponse(path, media_type=media, headers={"Cache-Control": cache})


# -- data -----------------------------------------------------------------------------


@router.get("/dashboard/api/config", tags=["dashboard"])
async def dashboard_config(settings: SettingsDep) -> DashboardConfig:
    return data.config(token_required=settings.api_token is not None)


@router.get("/dashboard/api/runs", tags=["dashboard"])
async def runs_overview(
    teacher: TeacherDep,
    status: RunStatus | None = None,
    label: LabelQuery = [],  # noqa: B006
) -> RunsOverview:
    return await run_in_threadpool(data.runs_overview, teacher, status, parse_labels(label))


@router.get("/dashboard/api/runs/{run_id}", tags=["dashboard"])
async def run_view(
    teacher: TeacherDep, run_id: str, max_points: PointsQuery = DEFAULT_MAX_POINTS
) -> RunView:
    return await run_in_threadpool(data.run_view, teacher, run_id, max_points)


@router.get("/dashboard/api/compare", tags=["dashboard"])
async def compare(
    teacher: TeacherDep,
    cache: ColumnsDep,
    group_by: str = "policy",
    status: RunStatus | None = None,
    label: LabelQuery = [],  # noqa: B006
    max_points: PointsQuery = DEFAULT_MAX_POINTS,
) -> CompareView:
    return await run_in_threadpool(
        data.compare, teacher, group_by, status, parse_labels(label), max_points, cache
    )


@router.get("/dashboard/api/curricula/{name}/tasks/{task_id}.svg", tags=["dashboard"])
async def task_picture(teacher: TeacherDep, name: str, task_id: int) -> Response:
    svg = await run_in_threadpool(data.task_picture, teacher, name, task_id)
    return Response(svg, media_type="image/svg+xml", headers={"Cache-Control": "no-cache"})
