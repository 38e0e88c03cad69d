"""Liveness and readiness: the store answers and the Zenoh session is open."""

from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse

from service.api.deps import TeacherDep

router = APIRouter(tags=["health"])


@router.get("/health")
async def health(request: Request, teacher: TeacherDep) -> JSONResponse:
    checks: dict[str, str] = {}
    try:
        checks.update(await run_in_threadpool(teacher.health))
    except Exception as exc:  # report, do not crash: this is the endpoint that says "down"
        checks["storage"] = f"error: {exc}"
    zenoh = request.app.state.zenoh
    checks["zenoh"] = "disabled" if zenoh is None else ("ok" if zenoh.is_open() else "closed")
    ok = all(value in {"ok", "disabled"} for value in checks.values())
    return JSONResponse(status_code=200 if ok else 503, content={"ok": ok, **checks})
