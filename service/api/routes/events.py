"""Live run events as server-sent events, for the dashboard pages."""

from typing import Annotated

from fastapi import APIRouter, Depends, Header, Query, Request
from fastapi.responses import StreamingResponse

from service.api.deps import TeacherDep
from service.dashboard.live import EventHub
from service.dashboard.sse import event_stream

router = APIRouter(prefix="/dashboard/api", tags=["dashboard"])


async def get_hub(request: Request, teacher: TeacherDep) -> EventHub:
    """One hub per app and core, made on first use (async: on the loop, so made once)."""
    hub: EventHub | None = getattr(request.app.state, "dashboard_hub", None)
    if hub is None or hub.teacher is not teacher:
        hub = request.app.state.dashboard_hub = EventHub(teacher)
    return hub


HubDep = Annotated[EventHub, Depends(get_hub)]


@router.get("/events", response_class=StreamingResponse)
async def events(
    hub: HubDep,
    run: Annotated[list[str], Query(description="Only these runs; repeat. All if absent.")] = [],  # noqa: B006
    last_event_id: Annotated[str | None, Header()] = None,
) -> StreamingResponse:
    """`RunEvent`s as `event: run` messages (and `event: resync` when the page must refetch)."""
    client = hub.connect(frozenset(run) or None, last_event_id)
    return StreamingResponse(
        event_stream(hub, client),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )
