"""Live run events as server-sent events, for the dashboard pages."""

from typing import Annotated

from fastapi import APIRouter, Depends, Header, Query, Request
from fastapi.responses import StreamingResponse

from service.api.deps import TeacherDep, per_app
from service.dashboard.live import EventHub
from service.dashboard.sse import event_stream

router = APIRouter(prefix="/dashboard/api", tags=["dashboard"])


async def get_hub(request: Request, teacher: TeacherDep) -> EventHub:
    return per_app(request, "dashboard_hub", teacher, EventHub)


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
