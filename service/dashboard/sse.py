"""Server-sent events: one client's stream of run events in the `text/event-stream` format.

Streams end after `lifetime` seconds and the browser's EventSource reconnects at once with
`Last-Event-ID` (the hub replays the gap). That bounds how long a graceful shutdown of the
teacher waits for open dashboards, which uvicorn would otherwise wait for forever.
"""

import asyncio
from collections.abc import AsyncIterator

from service.dashboard.live import Client, Delivery, EventHub

RETRY_MS = 500
"""How soon the browser reconnects after a stream ends."""


def format_delivery(delivery: Delivery) -> str:
    if delivery.event is None:
        return f"id: {delivery.id}\nevent: resync\ndata: {{}}\n\n"
    return f"id: {delivery.id}\nevent: run\ndata: {delivery.event.model_dump_json()}\n\n"


async def event_stream(
    hub: EventHub, client: Client, heartbeat: float = 5.0, lifetime: float = 10.0
) -> AsyncIterator[str]:
    """Yield the client's deliveries, a comment every `heartbeat` s; unregister at the end."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + lifetime
    try:
        yield f"retry: {RETRY_MS}\n: connected {hub.boot}\n\n"
        while (remaining := deadline - loop.time()) > 0:
            try:
                delivery = await asyncio.wait_for(
                    client.queue.get(), timeout=min(heartbeat, remaining)
                )
            except TimeoutError:
                yield ": keepalive\n\n"
                continue
            if delivery.event is None:
                client.caught_up()
            yield format_delivery(delivery)
    finally:
        hub.disconnect(client)
